"""Where the eyes are on a tracked head, and the eye crops a gaze model reads (docs/analysis.md).

Eye model (ours; the thesis's analysis pipeline, §1.1 / §5.8, takes eye crops from a head tracker but
gives no eyeball placement): each eyeball centre sits at a fixed offset from the midpoint of its two
eye-corner landmarks of the tracked 3DMM (iBUG 36/39 for the person's right eye, 42/45 for the left),
the offset being the one of the eye-region model of :mod:`nodgaze.synth.eyeimages` (its eyeball centre
relative to its lid corners, measured on the mean shape at frontal pose and scaled by the ratio of the
two models' eye widths). The crop a gaze model reads is then the project's normalised eye image:

1. a virtual camera looks at the eyeball centre from ``distance_norm`` mm with its x axis in the plane of
   the head's x axis (data normalisation of Sugano et al. 2014 / Zhang et al. 2018,
   :func:`nodgaze.data.normalize.normalize_eye`, thesis §5.7.1): head roll is removed and the eye
   images look like the renderer's, whose camera also looks at the eyeball centre (docs/eyes.md);
2. the one crop function (:func:`nodgaze.eyes.crop.crop_eye`, eye width half the crop, §5.7.4) around the
   two corners warped into that image; the person's right eye is mirrored to look like a left one, as
   the dataset readers do (docs/datasets.md), its yaw negated.

The gaze model returns pitch/yaw in the normalised camera; :func:`gaze_to_camera` rotates it back.

Eye corners (ours): the tracked 3DMM is fitted to depth and spans only the SFM's shapes, so on a head
outside that span its corner landmarks can sit 3-5 mm from the person's (docs/analysis.md, "Measured":
the embedded conversation's out-of-model head). :class:`EyeCornerCalibration` replaces them by the
person's own corners seen in the image: every detection of the configured landmark detector
(``headpose.detector``) is lifted onto the ray through each detected corner at the depth of the model's
corner, taken into the tracked head frame, and the running median of those head-frame points (a rigid
part of the face) is used from then on.
The eyes on a head are :mod:`nodgaze.eyes.head`, the eyeball placement
:mod:`nodgaze.synth.eyeimages.placement`; the same geometry composites rendered eyes into the embedded
synthetic conversation (:mod:`nodgaze.synth.rgbd.conversation`), so that there the gaze has a ground truth.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from nodgaze.data.normalize import normalize_eye
from nodgaze.eyes.crop import crop_eye
from nodgaze.eyes.head import CORNER_IBUG, MIRROR
from nodgaze.geometry import pitchyaw_to_vector, rotation_to_head_pitchyaw

# the eyes on a head (EYES, eye_corners_head, the eye-in-head convention) are nodgaze.eyes.head, the eyeball
# centres nodgaze.synth.eyeimages.placement: the conversation generator below shares them
__all__ = ["EyeCornerCalibration", "NormalizedCrop", "normalized_crop", "gaze_to_camera"]

NORM_HW = (120, 200)  # normalised eye image before the crop (ours)
FOCAL_NORM = 500.0  # the renderer's focal length (docs/eyes.md) ...
DISTANCE_NORM = 200.0  # ... at twice its 100 mm distance: an eye ~75 px wide, a 150 px crop window


class EyeCornerCalibration:
    """The person's eye corners in the head frame from 2D detections over the frames (module docstring).

    ``max_offset_frac``: a detection whose lifted corner lies farther than this fraction of the model's eye
    width from the model's corner is a detector failure and is ignored."""

    def __init__(self, max_offset_frac: float = 0.5):
        self.max_offset_frac = float(max_offset_frac)
        self.samples: list[np.ndarray] = []  # (4, 3) head-frame corners, CORNER_IBUG order
        self.rejected = 0

    def add(self, landmarks2d: np.ndarray, K, R_cam_head, t_cam_head, landmarks68_head: np.ndarray) -> bool:
        """One detection (``(68, 2)`` image landmarks) on a frame tracked at ``R, t`` with the model's
        ``landmarks68_head``; False when it was not used."""
        d = np.asarray(landmarks2d, dtype=np.float64)[list(CORNER_IBUG)]
        model = np.asarray(landmarks68_head, dtype=np.float64)[list(CORNER_IBUG)]
        R, t = np.asarray(R_cam_head, dtype=np.float64), np.asarray(t_cam_head, dtype=np.float64)
        z = (model @ R.T + t)[:, 2]
        if not (np.isfinite(d).all() and np.isfinite(model).all() and (z > 1).all()):
            return False
        ray = np.c_[d, np.ones(4)] @ np.linalg.inv(np.asarray(K, dtype=np.float64)).T
        X = (ray * (z / ray[:, 2])[:, None] - t) @ R  # camera -> head frame
        width = np.linalg.norm(model[[0, 3]] - model[[1, 2]], axis=1)  # right, left eye widths
        if (np.linalg.norm(X - model, axis=1) > self.max_offset_frac * np.repeat(width, 2)).any():
            self.rejected += 1
            return False
        self.samples.append(X)
        return True

    def median_se_px(self, K, R_cam_head, t_cam_head, n: int | None = None) -> float:
        """How settled the running median is: the largest of the four corners' standard errors of the median
        (1.2533 sd / sqrt(n), the asymptotic value for a normal sample, per head-frame axis, as one 3D
        length), in image pixels at the corner's depth on a frame tracked at ``R, t``, over the first ``n``
        samples (all: None); inf with fewer than 3."""
        S = np.stack(self.samples[:n] if n is not None else self.samples) if self.samples else np.zeros((0, 4, 3))
        if len(S) < 3:
            return float("inf")
        se_mm = np.linalg.norm(1.2533 * S.std(axis=0, ddof=1) / np.sqrt(len(S)), axis=1)  # (4,)
        z = (np.median(S, axis=0) @ np.asarray(R_cam_head, dtype=np.float64).T + t_cam_head)[:, 2]
        return float(np.max(float(np.asarray(K, dtype=np.float64)[0, 0]) * se_mm / np.maximum(z, 1.0)))

    def landmarks(self, landmarks68_head: np.ndarray) -> np.ndarray:
        """``landmarks68_head`` with the eye corners replaced by the median of the detections so far
        (unchanged before the first one)."""
        out = np.array(landmarks68_head, dtype=np.float64)
        if self.samples:
            if getattr(self, "_median_of", 0) != len(self.samples):  # recomputed only after a new detection
                self._median = np.median(np.stack(self.samples), axis=0)
                self._median_of = len(self.samples)
            out[list(CORNER_IBUG)] = self._median
        return out


class NormalizedCrop(NamedTuple):
    crop: np.ndarray  # (36, 60) uint8, a left-eye-looking crop
    head: np.ndarray  # (2,) head pitch/yaw in the (mirrored) normalised camera
    R_norm: np.ndarray  # (3, 3) camera -> normalised camera
    mirrored: bool


def _project(K, X):
    x = np.asarray(X, dtype=np.float64) @ np.asarray(K, dtype=np.float64).T
    return x[..., :2] / x[..., 2:3]


def normalized_crop(gray: np.ndarray, K, R_cam_head, centre_cam, corners_cam, mirrored: bool,
                    out_hw=(36, 60)) -> NormalizedCrop | None:
    """The gaze model's input for one eye (module docstring); None if the eye is behind the camera or the
    corners do not project."""
    if centre_cam[2] <= 1 or (corners_cam[:, 2] <= 1).any():
        return None
    ne = normalize_eye(gray, K, centre_cam, R_cam_head, out_hw=NORM_HW, focal_norm=FOCAL_NORM,
                       distance_norm=DISTANCE_NORM)
    uv = _project(K, corners_cam)
    h = np.c_[uv, np.ones(2)] @ ne.warp.T
    # the warp (OpenCV) puts pixel centres at whole coordinates; the crop function puts them at i + 0.5
    # (its module docstring): without this half pixel the crop sat 0.5 px off the corners, and the mirrored
    # (right) eye the other way after the flip -- an opposite per-eye yaw bias (docs/analysis.md)
    pts = h[:, :2] / h[:, 2:3] + 0.5
    img = ne.image
    R_v = ne.R_norm_cam @ np.asarray(R_cam_head, dtype=np.float64)
    if mirrored:
        img = img[:, ::-1]
        pts = np.c_[NORM_HW[1] - pts[:, 0], pts[:, 1]]  # pixel i <-> W - 1 - i: x -> W - x at corner coordinates
        R_v = MIRROR @ R_v @ MIRROR
    if not np.isfinite(pts).all() or np.linalg.norm(pts[0] - pts[1]) < 2:
        return None
    crop, _ = crop_eye(np.ascontiguousarray(img), pts, out_hw=out_hw, corners=(0, 1))
    return NormalizedCrop(crop, rotation_to_head_pitchyaw(R_v), ne.R_norm_cam, mirrored)


def gaze_to_camera(pitchyaw_norm, R_norm, mirrored: bool) -> np.ndarray:
    """A gaze model's pitch/yaw in the (mirrored) normalised camera -> unit vector in the camera frame."""
    g = pitchyaw_to_vector(np.asarray(pitchyaw_norm, dtype=np.float64))
    if mirrored:
        g = MIRROR @ g
    return np.asarray(R_norm).T @ g
