"""Deterministic eye segmentation from landmark polygons (thesis §6.4.2).

Classes: 0 background/skin, 1 sclera (inside the lid polygon), 2 iris+pupil (lid polygon ∩ limbus
polygon). Polygons are rasterised with cv2.fillPoly at 1/16-pixel precision, pixel centres at
``i + 0.5`` (the convention of :mod:`nodgaze.synth.eyes.crop`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SKIN", "SCLERA", "IRIS", "segmentation_from_landmarks"]

SKIN, SCLERA, IRIS = 0, 1, 2
_SHIFT = 4


def _poly_mask(points: np.ndarray, hw) -> np.ndarray:
    import cv2

    mask = np.zeros(hw, np.uint8)
    # fillPoly treats integer coordinates as pixel centres; ours have centres at i + 0.5.
    pts = np.rint((np.asarray(points, dtype=np.float64) - 0.5) * (1 << _SHIFT)).astype(np.int32)
    cv2.fillPoly(mask, [pts.reshape(-1, 1, 2)], 1, lineType=cv2.LINE_8, shift=_SHIFT)
    return mask.astype(bool)


def segmentation_from_landmarks(landmarks, hw, margin=slice(0, 16), limbus=slice(23, 55)) -> np.ndarray:
    """``(H, W)`` uint8 map from ``landmarks (55, 2)`` (16 margin, 7 caruncle, 32 limbus) in image pixels."""
    lm = np.asarray(landmarks, dtype=np.float64)
    if lm.ndim != 2 or lm.shape[1] != 2 or lm.shape[0] < limbus.stop:
        raise ValueError(f"landmarks must be (55, 2), got {lm.shape}")
    lid = _poly_mask(lm[margin], hw)
    iris = _poly_mask(lm[limbus], hw)
    seg = np.zeros(hw, np.uint8)
    seg[lid] = SCLERA
    seg[lid & iris] = IRIS
    return seg
