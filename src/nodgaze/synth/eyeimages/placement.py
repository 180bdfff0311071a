"""Where the renderer's eyeball sits on a head (docs/analysis.md, "Eye model", ours): each eyeball centre at
a fixed offset from the midpoint of its two eye-corner landmarks, the offset being the renderer's (its
eyeball centre relative to its lid corners on the mean shape at frontal pose), scaled by the ratio of the
head's eye width to the renderer's. The analysis places the eyes of a tracked head with it
(:mod:`nodgaze.analysis.eyemodel`), the embedded conversation composites rendered eyes there
(:mod:`nodgaze.synth.rgbd.conversation`)."""

from __future__ import annotations

import functools

import numpy as np

from nodgaze.eyes.head import EYES, MIRROR, eye_corners_head
from nodgaze.eyes.layout import EYE_CORNERS
from nodgaze.geometry import FRONTAL_R
from nodgaze.synth.eyeimages.assets import load_assets
from nodgaze.synth.eyeimages.render import EyeParams, EyeRenderer

__all__ = ["asset_eye_offset", "eyeball_centres_head"]


@functools.lru_cache(maxsize=2)
def asset_eye_offset(shared_dir: str | None = None) -> tuple[np.ndarray, float]:
    """The renderer's eyeball centre minus its corner midpoint, head frame mm, and its eye width (mm):
    mean eye shape, frontal head, gaze straight ahead."""
    assets = load_assets(shared_dir)
    r = EyeRenderer(assets=assets)
    g = r.geometry(EyeParams(shape=np.asarray(assets.coeff_mean, dtype=np.float64)))
    corners = g.landmarks_3d[list(EYE_CORNERS)]
    mid = corners.mean(0)
    offset_cam = g.t - mid  # camera frame of the frontal render: R_cam_head = FRONTAL_R
    return FRONTAL_R.T @ offset_cam, float(np.linalg.norm(corners[0] - corners[1]))


def eyeball_centres_head(landmarks68_head: np.ndarray, shared_dir: str | None = None) -> np.ndarray:
    """``(2, 3)`` head-frame eyeball centres of the (right, left) eye (module docstring)."""
    off, width = asset_eye_offset(shared_dir)
    c = eye_corners_head(landmarks68_head)
    out = []
    for k, (_, _, _, mirrored) in enumerate(EYES):
        w = float(np.linalg.norm(c[k, 0] - c[k, 1]))
        o = off * (w / width)
        if mirrored:  # the asset is a left eye; the right one is its mirror image across the face
            o = MIRROR @ o
        out.append(c[k].mean(0) + o)
    return np.stack(out)
