"""Deterministic eye segmentation from landmark polygons (thesis §6.4.2).

Classes: 0 background/skin, 1 sclera (inside the lid polygon), 2 iris+pupil (lid polygon ∩ limbus
polygon). A pixel belongs to a polygon when its centre ``(i + 0.5, j + 0.5)`` (the convention of
:mod:`nodgaze.eyes.crop`) is inside it (skimage's exact point-in-polygon fill).
"""

from __future__ import annotations

import numpy as np
from skimage.draw import polygon

__all__ = ["SKIN", "SCLERA", "IRIS", "segmentation_from_landmarks"]

SKIN, SCLERA, IRIS = 0, 1, 2


def _poly_mask(points: np.ndarray, hw) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64) - 0.5  # skimage puts pixel centres at integers
    mask = np.zeros(hw, bool)
    rr, cc = polygon(pts[:, 1], pts[:, 0], shape=hw)
    mask[rr, cc] = True
    return mask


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
