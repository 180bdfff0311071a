"""Depth-to-RGB registration shared by the RGB-D readers (thesis §3.6.1: the tracker works in the RGB camera)."""

from __future__ import annotations

import numpy as np

__all__ = ["register_depth"]


def register_depth(depth: np.ndarray, K_depth: np.ndarray, K_rgb: np.ndarray, R: np.ndarray, t: np.ndarray,
                   rgb_shape: tuple[int, int]) -> np.ndarray:
    """Depth image of the depth camera ``(h, w)`` mm -> depth ``(H, W)`` float32 mm in the RGB pixel grid.

    Each valid pixel is back-projected with ``K_depth``, moved by ``X_rgb = R @ X_depth + t``, projected with
    ``K_rgb`` (rounded to the nearest pixel) and z-buffered: the nearest surface wins where several land
    on one pixel. Pixels nothing lands on stay 0 (no measurement).
    """
    H, W = rgb_shape
    v, u = np.nonzero(depth > 0)
    z = depth[v, u].astype(np.float64)
    X = np.stack([(u - K_depth[0, 2]) * z / K_depth[0, 0], (v - K_depth[1, 2]) * z / K_depth[1, 1], z], axis=1)
    Xr = X @ np.asarray(R, np.float64).T + np.asarray(t, np.float64)
    ok = Xr[:, 2] > 0
    Xr = Xr[ok]
    zr = Xr[:, 2]
    ur = np.rint(K_rgb[0, 0] * Xr[:, 0] / zr + K_rgb[0, 2]).astype(np.int64)
    vr = np.rint(K_rgb[1, 1] * Xr[:, 1] / zr + K_rgb[1, 2]).astype(np.int64)
    ok = (ur >= 0) & (ur < W) & (vr >= 0) & (vr < H)
    out = np.full(H * W, np.inf)
    np.minimum.at(out, vr[ok] * W + ur[ok], zr[ok])
    out[~np.isfinite(out)] = 0.0
    return out.reshape(H, W).astype(np.float32)
