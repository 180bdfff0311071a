"""Inferred ground truth (IGT): head pose from up to 6 annotated landmarks + depth (thesis §3.6.2, §3.6.4).

UbiPose has no motion capture, so its ground truth was inferred: 6 rigid landmarks annotated on the RGB
frames whenever visible — the corners of both eyes, the nose tip and the nasal root — were back-projected
with the depth image, paired with the same landmarks of a 3DMM fitted to the person beforehand, and the
rigid transform fitted to the pairs (Besl & McKay 1992). §3.6.4 measured the IGT against BIWI's ground
truth (Tab. 3.1: ~3° mean error). :func:`igt_pose` is that inference; the ``igt`` task
(:func:`nodgaze.headpose.tasks.evaluate_igt`) repeats the §3.6.4 evaluation on the embedded synthetic
sequences (annotations = projected ground-truth landmarks + annotation noise) or on BIWI (annotations
= dlib's landmarks).

The 6 landmarks, named as in the thesis with the eyes as seen in the image ("left eye" = image left =
the subject's right eye), and their iBUG numbers (1-based): l-l 37, r-l 40 (corners of the image-left
eye), l-r 43, r-r 46 (corners of the image-right eye), n-t 31 (nose tip), n-r 28 (nasal root).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from nodgaze.geometry import rigid_fit

__all__ = ["IGT_LANDMARKS", "IGT_IBUG", "IGTResult", "backproject_landmarks", "igt_pose"]

IGT_LANDMARKS = ("l-l", "r-l", "l-r", "r-r", "n-t", "n-r")
IGT_IBUG = np.array([37, 40, 43, 46, 31, 28]) - 1  # 0-based iBUG indices of IGT_LANDMARKS


class IGTResult(NamedTuple):
    """Inferred pose ``X_cam = R X_head + t``, landmarks used, RMS 3D residual (mm)."""

    R: np.ndarray
    t: np.ndarray
    num_points: int
    rmse_mm: float


def backproject_landmarks(points_2d: np.ndarray, depth: np.ndarray, K: np.ndarray, radius: int = 2) -> np.ndarray:
    """``(L, 2)`` pixels -> ``(L, 3)`` camera points with the median valid depth in a ``(2r+1)^2`` window
    (annotations sit on depth edges: the nose tip's silhouette, eye corners near holes); NaN rows where a
    point is NaN or has no depth nearby."""
    H, W = depth.shape
    pts = np.asarray(points_2d, dtype=np.float64).reshape(-1, 2)
    out = np.full((len(pts), 3), np.nan)
    for i, (u, v) in enumerate(pts):
        if not (np.isfinite(u) and np.isfinite(v)):
            continue
        ui, vi = int(round(u)), int(round(v))
        if not (0 <= ui < W and 0 <= vi < H):
            continue
        win = depth[max(vi - radius, 0):vi + radius + 1, max(ui - radius, 0):ui + radius + 1]
        z = win[win > 0]
        if z.size == 0:
            continue
        # the nearest surface in the window: an annotation on the nose silhouette belongs to the nose
        z = float(np.median(z[z <= z.min() + 15.0]))
        out[i] = [(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z]
    return out


def igt_pose(points_2d: np.ndarray, depth: np.ndarray, K: np.ndarray, model_points: np.ndarray,
             min_points: int = 3, radius: int = 2, max_rmse_mm: float | None = 10.0) -> IGTResult | None:
    """IGT pose (§3.6.2) from annotated 2D points ``(L, 2)`` (NaN = not annotated, L <= 6 in the thesis),
    the registered depth ``(H, W)`` mm, intrinsics ``K`` and the person's 3DMM points ``(L, 3)`` (head frame)
    of the same landmarks. None when fewer than ``min_points`` (>= 3, non-collinear) pairs have depth, or
    when the fit's RMS residual exceeds ``max_rmse_mm`` — our automatic stand-in for the thesis's visual
    validation, which dropped frames whose IGT-posed model did not match the image (a landmark on the
    silhouette whose depth comes from the background gives residuals of centimetres)."""
    if min_points < 3:
        raise ValueError("a rigid fit needs at least 3 point pairs")
    dst = backproject_landmarks(points_2d, depth, K, radius)
    src = np.asarray(model_points, dtype=np.float64).reshape(-1, 3)
    if src.shape != dst.shape:
        raise ValueError(f"{len(dst)} annotations but {len(src)} model points")
    ok = np.isfinite(dst).all(1) & np.isfinite(src).all(1)
    if ok.sum() < min_points:
        return None
    s, d = src[ok], dst[ok]
    # collinear triples (e.g. only the 4 eye corners on one line) give no rotation about that line
    if np.linalg.svd(s - s.mean(0), compute_uv=False)[1] < 1e-3 * max(np.ptp(s, axis=0).max(), 1.0):
        return None
    R, t = rigid_fit(s, d)
    rmse = float(np.sqrt(np.mean(np.sum((s @ R.T + t - d) ** 2, axis=1))))
    if max_rmse_mm is not None and rmse > max_rmse_mm:
        return None
    return IGTResult(R, t, int(ok.sum()), rmse)
