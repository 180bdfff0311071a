"""Point-to-plane ICP with projective normal-shooting correspondences and robust weights (thesis §3.4.1,
eq. 3.1), and the tracking-failure test of §3.4.3 (eq. 3.4).

Correspondences (Park & Subbarao 2003, "contractive projection point"): a model vertex ``p'`` (in the
camera frame) is projected into the depth image, the observed point ``q`` there is projected back onto
the normal line ``p' + s n'`` of the vertex, and the foot is projected again; after ``shooting_steps``
rounds ``q`` approximates where the vertex's normal pierces the observed surface, at the price of a few
pixel look-ups instead of a nearest-neighbour search.

Robust weights (§3.4.1): ``w = 0`` if the model and data normals differ by more than 45° or the distance
``delta > 4 cm``; ``w = 1`` for ``delta < 1 cm``; ``w = r1 / (delta - r2)^2`` in between, with
``r1 = (1 cm - r2)^2`` so that ``w`` is continuous at 1 cm (the 4 cm cut is a hard rejection, as in the
thesis). Default ``r2 = 5 mm`` gives ``w(4 cm) = 0.02``.

Optimisation: Gauss-Newton on a left SE(3) increment ``(omega, dt)``, ``R <- exp(omega) R``,
``t <- exp(omega) t + dt``, of the eq. 3.1 residual ``(R n)^T (R v + t - q)``; with the model normal
rotated too, its Jacobian w.r.t. ``omega`` is ``q x (R n)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from nodgaze.headpose.depth import DepthMap, project

__all__ = ["ICPConfig", "ICPResult", "robust_weights", "correspondences", "icp_point_to_plane",
           "is_tracking_failure", "so3_exp"]


@dataclass
class ICPConfig:
    """ICP parameters (thesis values where the thesis gives one)."""

    max_iterations: int = 10
    d_full_mm: float = 10.0  # weight 1 below 1 cm (thesis)
    d_max_mm: float = 40.0  # weight 0 beyond 4 cm (thesis)
    r2_mm: float = 5.0  # decay r1 / (d - r2)^2; r1 = (d_full - r2)^2 (ours: the thesis gives no value)
    max_normal_angle_deg: float = 45.0  # weight 0 beyond 45° (thesis)
    shooting_steps: int = 2  # normal-shooting refinements of the projective correspondence
    tol_rad: float = 5e-4  # stop when the update is below 0.03° (the pixel-grid floor is ~0.02°)
    tol_mm: float = 5e-2  # ... and 0.05 mm
    min_valid: int = 12  # fewer weighted correspondences -> stop, pose unchanged
    failure_ratio: float = 0.01  # eq. 3.4


class ICPResult(NamedTuple):
    """Result of :func:`icp_point_to_plane` (in the style of Open3D's ``RegistrationResult``).

    R, t: the pose ``X_cam = R X_model + t``; fitness: sum of the robust weights of the visible model
    points (eq. 3.4's left side); num_visible: visible points (facing the camera, inside the image);
    num_valid: points with a non-zero weight; rmse: weighted RMS point-to-plane residual (mm);
    iterations: Gauss-Newton iterations run; weights: per-model-point weights ``(M,)`` at the end.
    """

    R: np.ndarray
    t: np.ndarray
    fitness: float
    num_visible: int
    num_valid: int
    rmse: float
    iterations: int
    weights: np.ndarray


def so3_exp(omega: np.ndarray) -> np.ndarray:
    """Rotation matrix ``exp([omega]_x)`` of a rotation vector ``(3,)`` (Rodrigues)."""
    th = float(np.linalg.norm(omega))
    Kx = np.array([[0.0, -omega[2], omega[1]], [omega[2], 0.0, -omega[0]], [-omega[1], omega[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + Kx
    return np.eye(3) + np.sin(th) / th * Kx + (1.0 - np.cos(th)) / th**2 * (Kx @ Kx)


def robust_weights(delta_mm: np.ndarray, cos_normals: np.ndarray, cfg: ICPConfig = ICPConfig()) -> np.ndarray:
    """Robust ICP weights of §3.4.1 for distances ``delta_mm`` and cosines of the normal angle (same shape)."""
    d = np.asarray(delta_mm, dtype=np.float64)
    r2 = cfg.r2_mm
    r1 = (cfg.d_full_mm - r2) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(d < cfg.d_full_mm, 1.0, r1 / (d - r2) ** 2)
    ok = (d <= cfg.d_max_mm) & (np.asarray(cos_normals) >= np.cos(np.radians(cfg.max_normal_angle_deg)))
    return np.where(ok & np.isfinite(d), w, 0.0)


def correspondences(points_cam: np.ndarray, normals_cam: np.ndarray, depth_map: DepthMap, steps: int = 2):
    """Normal-shooting projective correspondences of camera-frame model points ``(M, 3)`` with unit
    normals ``(M, 3)``: returns data points ``q (M, 3)``, data normals ``(M, 3)`` and a validity mask."""
    margin = depth_map.normal_step
    ui, vi, ok = depth_map.pixels(project(points_cam, depth_map.K), margin)
    q = depth_map._point(ui, vi)
    ok &= q[:, 2] > 0
    for _ in range(steps):
        s = np.einsum("ij,ij->i", q - points_cam, normals_cam)
        foot = points_cam + s[:, None] * normals_cam
        foot[:, 2] = np.maximum(foot[:, 2], 1.0)
        ui2, vi2, ok2 = depth_map.pixels(project(foot, depth_map.K), margin)
        q2 = depth_map._point(ui2, vi2)
        take = ok & ok2 & (q2[:, 2] > 0)
        ui, vi = np.where(take, ui2, ui), np.where(take, vi2, vi)
        q = np.where(take[:, None], q2, q)
    nq, valid = depth_map.normals_at_pixels(ui, vi, q)
    return q, nq, ok & valid


def _visible(points_cam: np.ndarray, normals_cam: np.ndarray, depth_map: DepthMap) -> np.ndarray:
    uv = project(points_cam, depth_map.K)
    with np.errstate(invalid="ignore"):
        inside = (points_cam[:, 2] > 1.0) & (uv[:, 0] >= 0) & (uv[:, 0] <= depth_map.W - 1) \
            & (uv[:, 1] >= 0) & (uv[:, 1] <= depth_map.H - 1)
    return inside & (np.sum(normals_cam * points_cam, axis=1) < 0)


def _evaluate(Pc, Nc, depth_map, cfg):
    vis = _visible(Pc, Nc, depth_map)
    q, nq, ok = correspondences(Pc, Nc, depth_map, cfg.shooting_steps)
    ok &= vis
    delta = np.linalg.norm(Pc - q, axis=1)
    w = np.where(ok, robust_weights(delta, np.sum(Nc * nq, axis=1), cfg), 0.0)
    return vis, q, w


def icp_point_to_plane(model_points: np.ndarray, model_normals: np.ndarray, depth_map: DepthMap,
                       R0: np.ndarray, t0: np.ndarray, cfg: ICPConfig = ICPConfig()) -> ICPResult:
    """Register model points/normals ``(M, 3)`` (head frame) to ``depth_map`` from the pose ``R0, t0``
    by minimising eq. 3.1 with the robust weights, re-finding correspondences at every iteration."""
    P = np.asarray(model_points, dtype=np.float64)
    N = np.asarray(model_normals, dtype=np.float64)
    R = np.asarray(R0, dtype=np.float64).copy()
    t = np.asarray(t0, dtype=np.float64).reshape(3).copy()
    it = 0
    for it in range(1, cfg.max_iterations + 1):
        Pc = P @ R.T + t
        Nc = N @ R.T
        vis, q, w = _evaluate(Pc, Nc, depth_map, cfg)
        sel = w > 0
        if np.count_nonzero(sel) < cfg.min_valid:
            break
        n_s, q_s, w_s = Nc[sel], q[sel], w[sel]
        r = np.sum(n_s * (Pc[sel] - q_s), axis=1)
        J = np.concatenate([np.cross(q_s, n_s), n_s], axis=1)
        Jw = J * w_s[:, None]
        H = Jw.T @ J
        g = Jw.T @ r
        try:
            dx = -np.linalg.solve(H + 1e-9 * np.trace(H) * np.eye(6), g)
        except np.linalg.LinAlgError:
            break
        dR = so3_exp(dx[:3])
        R = dR @ R
        t = dR @ t + dx[3:]
        if np.linalg.norm(dx[:3]) < cfg.tol_rad and np.linalg.norm(dx[3:]) < cfg.tol_mm:
            break
    Pc = P @ R.T + t
    Nc = N @ R.T
    vis, q, w = _evaluate(Pc, Nc, depth_map, cfg)
    sel = w > 0
    r = np.sum(Nc[sel] * (Pc[sel] - q[sel]), axis=1)
    rmse = float(np.sqrt(np.sum(w[sel] * r**2) / np.sum(w[sel]))) if np.any(sel) else float("inf")
    return ICPResult(R=R, t=t, fitness=float(np.sum(w[vis])), num_visible=int(np.count_nonzero(vis)),
                     num_valid=int(np.count_nonzero(sel)), rmse=rmse, iterations=it, weights=w)


def is_tracking_failure(result: ICPResult, ratio: float = 0.01) -> bool:
    """Eq. 3.4: the visible points' weight sum below ``ratio`` x their number (or nothing visible)."""
    return result.num_visible == 0 or result.fitness < ratio * result.num_visible
