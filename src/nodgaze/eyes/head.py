"""The two eyes on a head (docs/analysis.md, "Eye model"): which iBUG landmarks are whose eye corners, the
eye-in-head gaze convention, and the renderer's lid corners. Shared by the analysis's eye crops
(:mod:`nodgaze.analysis.eyemodel`) and the eye compositor of the embedded conversation
(:mod:`nodgaze.synth.rgbd.conversation`); where the eyeball centre sits on a head is the renderer's
(:mod:`nodgaze.synth.eyeimages.placement`)."""

from __future__ import annotations

import numpy as np

from nodgaze.eyes.layout import EYE_CORNERS, NUM_MARGIN
from nodgaze.geometry import FRONTAL_R, pitchyaw_to_vector, vector_to_pitchyaw

__all__ = ["EYES", "MIRROR", "CORNER_IBUG", "eye_corners_head", "eye_in_head_to_head_vector",
           "head_vector_to_eye_in_head", "margin_corners"]

# (name, iBUG outer corner, iBUG inner corner, mirrored): the person's right eye is on the image left
EYES = (("right", 36, 39, True), ("left", 45, 42, False))
MIRROR = np.diag([-1.0, 1.0, 1.0])
CORNER_IBUG = (36, 39, 42, 45)  # the four eye-corner landmarks


def eye_in_head_to_head_vector(pitchyaw) -> np.ndarray:
    """Eye-in-head pitch/yaw ``(..., 2)`` -> unit direction in the head frame: a frontal camera
    (``FRONTAL_R``) sees exactly that pitch/yaw (docs/eyes.md, "Gaze")."""
    return pitchyaw_to_vector(pitchyaw) @ FRONTAL_R.T


def head_vector_to_eye_in_head(v_head) -> np.ndarray:
    """Inverse of :func:`eye_in_head_to_head_vector`."""
    v = np.asarray(v_head, dtype=np.float64)
    return vector_to_pitchyaw(v @ FRONTAL_R.T)


def eye_corners_head(landmarks68_head: np.ndarray) -> np.ndarray:
    """``(2, 2, 3)`` head-frame (outer, inner) corners of the (right, left) eye from 68 iBUG points."""
    lm = np.asarray(landmarks68_head, dtype=np.float64)
    return np.stack([lm[[outer, inner]] for _, outer, inner, _ in EYES])


def margin_corners(full_landmarks_2d: np.ndarray) -> np.ndarray:
    """The renderer's two lid corners (margin landmarks 0 and 8) of 55 full-image landmarks."""
    return np.asarray(full_landmarks_2d)[:NUM_MARGIN][list(EYE_CORNERS)]
