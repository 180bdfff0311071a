"""Depth-to-RGB registration shared by the RGB-D readers (thesis §3.6.1: the tracker works in the RGB camera).

Each valid depth pixel ``(u, v, z)`` of the depth camera is back-projected with ``K_depth``,
``x = (u - cx) z / fx``, ``y = (v - cy) z / fy``, moved into the RGB camera by ``X_rgb = R @ X + t``,
projected with ``K_rgb`` and rounded to the nearest pixel (half to even), and z-buffered: the nearest
surface wins where several land on one pixel. Pixels nothing lands on stay 0 (no measurement).

Two implementations of the same float64 arithmetic:

- :func:`register_depth` — a compiled pass over the pixels (numba, ``nogil``: it runs in the analysis's
  frame-reader threads beside the frame loop, docs/analysis.md "Speed"); the one the readers use;
- :func:`register_depth_reference` — the documented numpy reference the tests compare it with, array-equal.

``R @ X + t`` is written out as ``((x R[j, 0] + y R[j, 1]) + z R[j, 2]) + t[j]``, each product rounded
(no fused multiply-add), in both. A BLAS ``X @ R.T`` (the version before) orders and fuses these sums as its
kernel for the CPU at hand chooses, so its last bits differ between machines; the explicit order is the same
everywhere and the compiled pass reproduces it bit for bit.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["register_depth", "register_depth_reference"]


def _args(K_depth, K_rgb, R, t):
    Kd, Kr = np.asarray(K_depth, np.float64), np.asarray(K_rgb, np.float64)
    return Kd, Kr, np.ascontiguousarray(R, np.float64).reshape(3, 3), np.ascontiguousarray(t, np.float64).reshape(3)


def register_depth(depth: np.ndarray, K_depth: np.ndarray, K_rgb: np.ndarray, R: np.ndarray, t: np.ndarray,
                   rgb_shape: tuple[int, int]) -> np.ndarray:
    """Depth image of the depth camera ``(h, w)`` mm -> depth ``(H, W)`` float32 mm in the RGB pixel grid
    (module docstring; compiled, releases the GIL; equal to :func:`register_depth_reference`)."""
    H, W = (int(v) for v in rgb_shape)
    Kd, Kr, R, t = _args(K_depth, K_rgb, R, t)
    d = np.ascontiguousarray(depth, dtype=np.float32) if depth.dtype != np.float64 else np.ascontiguousarray(depth)
    return _register_kernel(d, Kd[0, 0], Kd[1, 1], Kd[0, 2], Kd[1, 2], Kr[0, 0], Kr[1, 1], Kr[0, 2], Kr[1, 2],
                            R, t, H, W)


@numba.njit(cache=True, nogil=True)
def _register_kernel(depth, fxd, fyd, cxd, cyd, fxr, fyr, cxr, cyr, R, t, H, W):  # pragma: no cover (compiled)
    # the z-buffer is the float32 output itself, NaN = nothing landed yet: rounding to float32 keeps the order,
    # so the nearest float32 depth is the float32 of the nearest depth (the reference's minimum, then its cast);
    # an infinite depth never wins a minimum there and is skipped here
    out = np.full((H, W), np.nan, np.float32)
    flat = out.reshape(H * W)
    h, w = depth.shape
    for v in range(h):
        for u in range(w):
            dv = depth[v, u]
            if not dv > 0:  # 0 = no measurement (NaN too)
                continue
            z = np.float64(dv)
            x = (u - cxd) * z / fxd
            y = (v - cyd) * z / fyd
            zr = ((x * R[2, 0] + y * R[2, 1]) + z * R[2, 2]) + t[2]
            if not (zr > 0 and zr < np.inf):
                continue
            xr = ((x * R[0, 0] + y * R[0, 1]) + z * R[0, 2]) + t[0]
            yr = ((x * R[1, 0] + y * R[1, 1]) + z * R[1, 2]) + t[1]
            fu = np.rint(fxr * xr / zr + cxr)
            fv = np.rint(fyr * yr / zr + cyr)
            if fu >= 0 and fu < W and fv >= 0 and fv < H:  # NaN fails every comparison
                k = int(fv) * W + int(fu)
                z32 = np.float32(zr)
                if not flat[k] <= z32:  # nothing yet (NaN) or farther
                    flat[k] = z32
    for k in range(H * W):
        if flat[k] != flat[k]:
            flat[k] = 0.0
    return out


def register_depth_reference(depth: np.ndarray, K_depth: np.ndarray, K_rgb: np.ndarray, R: np.ndarray,
                             t: np.ndarray, rgb_shape: tuple[int, int]) -> np.ndarray:
    """The numpy reference of :func:`register_depth` (module docstring): the same result, array-equal."""
    H, W = rgb_shape
    Kd, Kr, R, t = _args(K_depth, K_rgb, R, t)
    v, u = np.nonzero(depth > 0)
    z = depth[v, u].astype(np.float64)
    x, y = (u - Kd[0, 2]) * z / Kd[0, 0], (v - Kd[1, 2]) * z / Kd[1, 1]
    xr, yr, zr = (((x * R[j, 0] + y * R[j, 1]) + z * R[j, 2]) + t[j] for j in range(3))
    ok = zr > 0
    xr, yr, zr = xr[ok], yr[ok], zr[ok]
    ur = np.rint(Kr[0, 0] * xr / zr + Kr[0, 2]).astype(np.int64)
    vr = np.rint(Kr[1, 1] * yr / zr + Kr[1, 2]).astype(np.int64)
    ok = (ur >= 0) & (ur < W) & (vr >= 0) & (vr < H)
    out = np.full(H * W, np.inf)
    np.minimum.at(out, vr[ok] * W + ur[ok], zr[ok])
    out[~np.isfinite(out)] = 0.0
    return out.reshape(H, W).astype(np.float32)
