"""KLT coarse temporal alignment between frames i-1 and i (thesis §3.4.2, "Temporal Coarse Alignment",
eq. 3.2-3.3).

3D features of the head model — 70 points at the 3DMM landmarks and 80 random head-model points,
§3.4.2 — are placed with the pose of frame i-1, projected into image i-1, tracked into image i with
OpenCV's pyramidal Lucas-Kanade (``cv2.calcOpticalFlowPyrLK``) and lifted back to 3D with the depth of
frame i. The "robust KLT" confidence is the forward-backward check (Kalal et al. 2010): a feature tracked
i-1 -> i -> i-1 must come back within ``fb_max_px``; its weight is ``exp(-(fb / fb_sigma_px)^2)``.

The relative motion minimises eq. 3.2,

    sum_l w[l] ((R~ n_f[l])^T (R~ f[l] + t~ - f~[l]))^2 + gamma ||R~ - I||_F^2,

by Gauss-Newton on a left SO(3) increment (``||R - I||_F^2 = 4 (1 - cos theta) ~ 2 ||omega||^2``), and
the coarse pose is eq. 3.3: ``R^i = R~ R^{i-1}``, ``t^i = R~ t^{i-1} + t~``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np

from nodgaze.geometry import rotation_matrix_to_rodrigues
from nodgaze.headpose.depth import DepthMap, project
from nodgaze.headpose.icp import so3_exp

__all__ = ["KLTConfig", "KLTResult", "landmark_feature_vertices", "klt_align"]


@dataclass
class KLTConfig:
    """KLT coarse-alignment parameters (thesis values where given)."""

    n_landmarks: int = 70  # landmark features (thesis)
    n_random: int = 80  # random head-model features (thesis)
    win_size: int = 11  # LK window, pixels (ours)
    max_level: int = 3  # pyramid levels above the base (ours)
    fb_max_px: float = 2.0  # forward-backward error beyond which a feature is dropped (ours)
    fb_sigma_px: float = 1.0  # confidence exp(-(fb / sigma)^2) (ours)
    max_depth_jump_mm: float = 80.0  # lifted feature farther than this from its predicted depth -> dropped
    gamma: float = 2.0e4  # rotation regulariser of eq. 3.2, mm^2 (ours; the thesis gives no value)
    iterations: int = 6
    min_features: int = 8


class KLTResult(NamedTuple):
    """Coarse pose of frame i (eq. 3.3), the relative motion (eq. 3.2), and how many features were used."""

    R: np.ndarray
    t: np.ndarray
    R_rel: np.ndarray
    t_rel: np.ndarray
    num_features: int
    weight_sum: float


def landmark_feature_vertices(face_model, n: int = 70) -> np.ndarray:
    """``n`` vertex indices for the landmark features: the iBUG-mapped vertices (49 in the SFM), padded
    with the vertices nearest to them on the mean shape (the SFM has no contour landmarks)."""
    lm = np.asarray(face_model.landmark_vertices)
    if n <= len(lm):
        return lm[:n]
    mean = face_model.mean
    d = np.linalg.norm(mean[:, None, :] - mean[None, lm, :], axis=2).min(axis=1)
    d[lm] = np.inf
    extra = np.argsort(d)[: n - len(lm)]
    return np.concatenate([lm, extra])


def _so3_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of ``R`` in closed form (``theta / (2 sin theta)`` times the skew part; scipy's
    ``from_matrix`` costs ~60 us a call, 6 calls a frame); near 180° scipy's robust path."""
    c = 0.5 * (np.trace(R) - 1.0)
    if c < -0.99:
        return rotation_matrix_to_rodrigues(R)
    th = np.arccos(min(c, 1.0))
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return v * (0.5 if th < 1e-6 else th / (2.0 * np.sin(th)))


def _lk(img_a, img_b, pts, cfg):
    # OpenCV 5's Python binding no longer takes prebuilt pyramids (buildOpticalFlowPyramid's tuple), so
    # each call builds its own
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 10, 0.03)
    nxt, st, _ = cv2.calcOpticalFlowPyrLK(img_a, img_b, pts, None, winSize=(cfg.win_size, cfg.win_size),
                                          maxLevel=cfg.max_level, criteria=crit)
    return nxt, st.reshape(-1).astype(bool)


def klt_align(gray_prev: np.ndarray, gray_cur: np.ndarray, depth_map: DepthMap, R_prev: np.ndarray, t_prev: np.ndarray,
              points_head: np.ndarray, normals_head: np.ndarray, cfg: KLTConfig = KLTConfig()) -> KLTResult | None:
    """Coarse pose of the current frame from KLT-tracked features (eq. 3.2-3.3), or None if fewer than
    ``min_features`` features survive. ``gray_prev, gray_cur``: uint8 ``(H, W)`` images of frames i-1, i;
    ``points_head, normals_head (L, 3)``: the features on the head model."""
    f = points_head @ R_prev.T + t_prev
    n = normals_head @ R_prev.T
    uv0 = project(f, depth_map.K)
    with np.errstate(invalid="ignore"):
        vis = (f[:, 2] > 1) & (np.sum(f * n, axis=1) < 0) & (uv0[:, 0] >= 0) & (uv0[:, 0] < depth_map.W) \
            & (uv0[:, 1] >= 0) & (uv0[:, 1] < depth_map.H)
    if np.count_nonzero(vis) < cfg.min_features:
        return None
    f, n, uv0 = f[vis], n[vis], uv0[vis]
    # LK on the face's bounding box only (plus the search range of the pyramid): the pyramids OpenCV
    # builds per call then cover ~1/10 of a 640x480 frame
    reach = (cfg.win_size // 2 + 2) * 2 ** cfg.max_level + cfg.win_size
    x0, y0 = (max(int(v) - reach, 0) for v in uv0.min(axis=0))
    x1 = min(int(uv0[:, 0].max()) + reach + 1, depth_map.W)
    y1 = min(int(uv0[:, 1].max()) + reach + 1, depth_map.H)
    a, b = gray_prev[y0:y1, x0:x1], gray_cur[y0:y1, x0:x1]
    off = np.array([x0, y0], dtype=np.float32)
    p0 = (uv0.astype(np.float32) - off).reshape(-1, 1, 2)
    p1, st1 = _lk(a, b, p0, cfg)
    p0b, st2 = _lk(b, a, p1, cfg)
    fb = np.linalg.norm((p0b - p0).reshape(-1, 2), axis=1)
    ok = st1 & st2 & (fb < cfg.fb_max_px)
    f_new, has_depth = depth_map.points_at((p1.reshape(-1, 2) + off).astype(np.float64))
    ok &= has_depth & (np.abs(f_new[:, 2] - f[:, 2]) < cfg.max_depth_jump_mm)
    if np.count_nonzero(ok) < cfg.min_features:
        return None
    f, n, q = f[ok], n[ok], f_new[ok]
    w = np.exp(-((fb[ok] / cfg.fb_sigma_px) ** 2))
    R = np.eye(3)
    # start from the centroid shift: the point-to-plane cost alone barely constrains tangential motion
    t = (w @ (q - f)) / w.sum()
    for _ in range(cfg.iterations):
        p = f @ R.T + t
        nr = n @ R.T
        r = np.sum(nr * (p - q), axis=1)
        J = np.concatenate([np.cross(q, nr), nr], axis=1)
        Jw = J * w[:, None]
        H = Jw.T @ J
        g = Jw.T @ r
        omega = _so3_log(R)
        H[:3, :3] += 2.0 * cfg.gamma * np.eye(3)
        g[:3] += 2.0 * cfg.gamma * omega
        try:
            dx = -np.linalg.solve(H + 1e-9 * np.trace(H) * np.eye(6), g)
        except np.linalg.LinAlgError:
            return None
        dR = so3_exp(dx[:3])
        R = dR @ R
        t = dR @ t + dx[3:]
        if np.linalg.norm(dx) < 1e-6:
            break
    return KLTResult(R=R @ R_prev, t=R @ t_prev + t, R_rel=R, t_rel=t, num_features=len(f),
                     weight_sum=float(w.sum()))
