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

Each iteration's visibility test, correspondences, weights and 6x6 normal equations are one compiled
pass over the points (:func:`_icp_pass`, numba); :func:`correspondences` and :func:`robust_weights` are
the same steps vectorised in numpy (used by the fitting, and the reference the tests compare the pass
with). Projective look-ups need no nearest-neighbour search, so the cost is linear in the number of
points: on the benchmark frames faster than Open3D's ``registration_icp`` at 1k and 15k points, at a
lower error (docs/headpose.md, "Speed").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numba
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


def icp_point_to_plane(model_points: np.ndarray, model_normals: np.ndarray, depth_map: DepthMap,
                       R0: np.ndarray, t0: np.ndarray, cfg: ICPConfig = ICPConfig()) -> ICPResult:
    """Register model points/normals ``(M, 3)`` (head frame) to ``depth_map`` from the pose ``R0, t0``
    by minimising eq. 3.1 with the robust weights, re-finding correspondences at every iteration.

    Each iteration is one compiled pass over the points (:func:`_icp_pass`: visibility, the
    correspondences of :func:`correspondences`, the weights of :func:`robust_weights` and the 6x6 normal
    equations), so the cost is linear in M with no per-iteration array temporaries (docs/headpose.md,
    "Speed")."""
    P = np.ascontiguousarray(model_points, dtype=np.float64)
    N = np.ascontiguousarray(model_normals, dtype=np.float64)
    R = np.asarray(R0, dtype=np.float64).copy()
    t = np.asarray(t0, dtype=np.float64).reshape(3).copy()
    w = np.zeros(len(P))
    r2 = float(cfg.r2_mm)
    args = (depth_map.depth, depth_map._xf, depth_map._yf, float(depth_map._fx), float(depth_map._fy),
            float(depth_map._cx), float(depth_map._cy), int(depth_map.normal_step), float(depth_map.max_jump_mm),
            int(cfg.shooting_steps), float(cfg.d_full_mm), float(cfg.d_max_mm), r2, float((cfg.d_full_mm - r2) ** 2),
            float(np.cos(np.radians(cfg.max_normal_angle_deg))), w)
    it = 0
    for it in range(1, cfg.max_iterations + 1):
        H, g, _, _, n_valid, _ = _icp_pass(P, N, R, t, *args)
        if n_valid < cfg.min_valid:
            break
        try:
            dx = -np.linalg.solve(H + 1e-9 * np.trace(H) * np.eye(6), g)
        except np.linalg.LinAlgError:
            break
        dR = so3_exp(dx[:3])
        R = dR @ R
        t = dR @ t + dx[3:]
        if np.linalg.norm(dx[:3]) < cfg.tol_rad and np.linalg.norm(dx[3:]) < cfg.tol_mm:
            break
    _, _, fitness, n_vis, n_valid, wr2 = _icp_pass(P, N, R, t, *args)
    rmse = float(np.sqrt(wr2 / fitness)) if n_valid > 0 else float("inf")
    return ICPResult(R=R, t=t, fitness=float(fitness), num_visible=int(n_vis), num_valid=int(n_valid), rmse=rmse,
                     iterations=it, weights=w)


@numba.njit(cache=True, nogil=True)
def _icp_pass(P, N, R, t, depth, xf, yf, fx, fy, cx, cy, margin, max_jump, steps, d_full, d_max, r2, r1, cos_min,
              w_out):  # pragma: no cover (compiled)
    """One ICP evaluation at the pose ``(R, t)``, per point: visible (in front, facing the camera,
    projecting into the image), the normal-shooting correspondence of :func:`correspondences` (``steps``
    rounds) and its data normal (``DepthMap.normals_at_pixels``: neighbours ``margin`` pixels away,
    rejected across ``max_jump`` mm), the §3.4.1 weight into ``w_out``, and the weighted Gauss-Newton sums
    of eq. 3.1. Returns ``(H (6, 6), g (6,), weight sum, number visible, number weighted, sum w r^2)``."""
    H_img, W_img = depth.shape
    Hm = np.zeros((6, 6))
    g = np.zeros(6)
    J = np.empty(6)
    fitness, wr2 = 0.0, 0.0
    n_vis, n_valid = 0, 0
    for m in range(P.shape[0]):
        w_out[m] = 0.0
        px, py, pz = P[m, 0], P[m, 1], P[m, 2]
        mx, my, mz = N[m, 0], N[m, 1], N[m, 2]
        x = R[0, 0] * px + R[0, 1] * py + R[0, 2] * pz + t[0]
        y = R[1, 0] * px + R[1, 1] * py + R[1, 2] * pz + t[1]
        z = R[2, 0] * px + R[2, 1] * py + R[2, 2] * pz + t[2]
        nx = R[0, 0] * mx + R[0, 1] * my + R[0, 2] * mz
        ny = R[1, 0] * mx + R[1, 1] * my + R[1, 2] * mz
        nz = R[2, 0] * mx + R[2, 1] * my + R[2, 2] * mz
        # visible: in front, inside the image, facing the camera
        if not (z > 1.0):
            continue
        u = fx * x / z + cx
        v = fy * y / z + cy
        if not (u >= 0.0 and u <= W_img - 1 and v >= 0.0 and v <= H_img - 1) or nx * x + ny * y + nz * z >= 0.0:
            continue
        n_vis += 1
        # projective correspondence, refined by normal shooting
        uf, vf = np.rint(u), np.rint(v)
        if not (uf >= margin and uf < W_img - margin and vf >= margin and vf < H_img - margin):
            continue
        ui, vi = int(uf), int(vf)
        qz = depth[vi, ui]
        if not (qz > 0.0):
            continue
        qx, qy = xf[ui] * qz, yf[vi] * qz
        for _ in range(steps):
            s = (qx - x) * nx + (qy - y) * ny + (qz - z) * nz
            fz = max(z + s * nz, 1.0)
            u2 = np.rint(fx * (x + s * nx) / fz + cx)
            v2 = np.rint(fy * (y + s * ny) / fz + cy)
            if not (u2 >= margin and u2 < W_img - margin and v2 >= margin and v2 < H_img - margin):
                continue
            z2 = depth[int(v2), int(u2)]
            if z2 > 0.0:
                ui, vi, qz = int(u2), int(v2), z2
                qx, qy = xf[ui] * qz, yf[vi] * qz
        # data normal: (right - left) x (down - up), oriented towards the camera
        zl, zr = depth[vi, ui - margin], depth[vi, ui + margin]
        zu, zd = depth[vi - margin, ui], depth[vi + margin, ui]
        if not (min(min(zl, zr), min(zu, zd)) > 0.0):
            continue
        ax, ay, az = xf[ui + margin] * zr - xf[ui - margin] * zl, yf[vi] * (zr - zl), zr - zl
        bx, by, bz = xf[ui] * (zd - zu), yf[vi + margin] * zd - yf[vi - margin] * zu, zd - zu
        if not (abs(az) < max_jump and abs(bz) < max_jump):
            continue
        cnx, cny, cnz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        norm = np.sqrt(cnx * cnx + cny * cny + cnz * cnz)
        if not (norm > 0.0):
            continue
        if cnx * qx + cny * qy + cnz * qz > 0.0:
            norm = -norm
        cnx, cny, cnz = cnx / norm, cny / norm, cnz / norm
        # robust weight (§3.4.1)
        dx, dy, dz = x - qx, y - qy, z - qz
        delta = np.sqrt(dx * dx + dy * dy + dz * dz)
        if not (delta <= d_max) or nx * cnx + ny * cny + nz * cnz < cos_min:
            continue
        w = 1.0 if delta < d_full else r1 / ((delta - r2) * (delta - r2))
        if not (w > 0.0):
            continue
        w_out[m] = w
        n_valid += 1
        fitness += w
        # eq. 3.1 residual (R n)^T (R v + t - q) and its Jacobian [q x (R n), R n]
        r = nx * dx + ny * dy + nz * dz
        J[0], J[1], J[2] = qy * nz - qz * ny, qz * nx - qx * nz, qx * ny - qy * nx
        J[3], J[4], J[5] = nx, ny, nz
        for a in range(6):
            wa = w * J[a]
            g[a] += wa * r
            for b in range(a, 6):
                Hm[a, b] += wa * J[b]
        wr2 += w * r * r
    for a in range(6):
        for b in range(a):
            Hm[a, b] = Hm[b, a]
    return Hm, g, fitness, n_vis, n_valid, wr2


def is_tracking_failure(result: ICPResult, ratio: float = 0.01) -> bool:
    """Eq. 3.4: the visible points' weight sum below ``ratio`` x their number (or nothing visible)."""
    return result.num_visible == 0 or result.fitness < ratio * result.num_visible
