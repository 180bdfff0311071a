"""Model-based feature tracking for the RGB-only head pose (``analysis.video_pose=identity_fit``, docs/analysis.md).

The RGB counterpart of HeadFusion's KLT step (thesis §3.4.1, eq. 3.2) and of the classic model-based
trackers (La Cascia et al. 2000's cylinder, Vacchetti et al. 2004's keyframe mesh tracker): corners of the
face texture (OpenCV's ``goodFeaturesToTrack``, Shi-Tomasi) are back-projected onto the fitted 3DMM
identity at the current pose (Open3D ray casting: the mesh gives every pixel its depth), so each feature
carries a fixed point of the head frame; pyramidal Lucas-Kanade (forward-backward checked) follows it into
the next frame, and the pose comes from ``solvePnPRansac`` on those 3D-2D pairs. The 68 dlib landmarks are
only a weak drift anchor in the joint refinement (:func:`refine_pose`: robust, Huber-weighted
reprojection residuals of the features and of the landmarks x ``landmark_weight``, SciPy's
``least_squares`` with OpenCV's projection Jacobian), so dlib's frame-to-frame landmark jitter (2-3 px on an
80-px face) no longer becomes rotation jitter; when dlib finds no face (a hand over it, a tilted face) the
features alone carry the pose for up to ``max_coast_frames``.

Features are spawned only on frames with landmarks whose pose fits them (not on a hand), only on the rigid
part of the face (above the nose bottom, outside the eye openings, where the iris and lids move) and only
where the mesh faces the camera (no grazing silhouette points).
"""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np
import open3d as o3d
from scipy.optimize import least_squares

__all__ = ["ModelFeatureTracker", "FeaturePairs", "NeckPrior", "neck_centre", "refine_pose"]


class FeaturePairs(NamedTuple):
    """Tracked features: head-frame points ``X (M, 3)`` mm and their image positions ``uv (M, 2)`` px."""

    X: np.ndarray
    uv: np.ndarray


class NeckPrior(NamedTuple):
    """The head-on-neck motion model of :func:`refine_pose`: the head turns about a pivot ``pivot`` (3,) mm
    of the head frame (the neck joint, behind and below the face) whose camera position moves little from
    frame to frame; ``centre`` (3,) mm is its camera position at the last pose and ``sigma_mm`` the motion
    since that costs as much as one feature 1 px off. A rotation then brings its translation with it (a nod
    swings the face down and back), so pitch and yaw can no longer trade against the translation that
    mimics them on a small face (the monocular rotation-translation ambiguity)."""

    pivot: np.ndarray
    centre: np.ndarray
    sigma_mm: float


def neck_centre(rvec, tvec, pivot) -> np.ndarray:
    """The pivot's camera position ``R(rvec) pivot + tvec`` (3,) mm."""
    return cv2.Rodrigues(np.asarray(rvec, np.float64))[0] @ np.asarray(pivot, np.float64) + np.ravel(tvec)


def refine_pose(rvec, tvec, K, groups, huber_px: float = 1.5, max_nfev: int = 20, prior: NeckPrior | None = None):
    """Perspective pose minimising ``sum_g w_g sum_i rho(|proj(X_gi) - uv_gi|)`` (Huber ``rho`` at
    ``huber_px``) from ``(rvec, tvec)``; ``groups``: ``[(X (M, 3), uv (M, 2), w), ...]``; with ``prior``
    (:class:`NeckPrior`) three more residuals ``(R pivot + t - centre) / sigma_mm`` (robust alike). SciPy's
    trust-region ``least_squares`` with the projection Jacobian of ``cv2.projectPoints``.
    Returns ``(rvec (3, 1), tvec (3, 1))``."""
    groups = [(np.asarray(X, np.float64), np.asarray(uv, np.float64), float(w)) for X, uv, w in groups if len(X)]
    X = np.concatenate([g[0] for g in groups])
    uv = np.concatenate([g[1] for g in groups])
    sw = np.concatenate([np.full(len(g[0]), np.sqrt(g[2])) for g in groups])
    sw2 = np.repeat(sw, 2)
    if prior is not None:
        pv, c0, s = np.asarray(prior.pivot, np.float64), np.asarray(prior.centre, np.float64), float(prior.sigma_mm)

    def fun(p):
        proj, _ = cv2.projectPoints(X, p[:3], p[3:], K, None)
        r = ((proj[:, 0] - uv) * sw[:, None]).ravel()
        if prior is None:
            return r
        return np.concatenate([r, (cv2.Rodrigues(p[:3])[0] @ pv + p[3:] - c0) / s])

    def jac(p):
        _, J = cv2.projectPoints(X, p[:3], p[3:], K, None)
        J = J[:, :6] * sw2[:, None]
        if prior is None:
            return J
        dR = cv2.Rodrigues(p[:3])[1].reshape(3, 3, 3)  # dR[k, i, j] = d R_ij / d rvec_k
        return np.concatenate([J, np.concatenate([np.einsum("kij,j->ik", dR, pv), np.eye(3)], 1) / s])

    x0 = np.concatenate([np.ravel(rvec), np.ravel(tvec)]).astype(np.float64)
    res = least_squares(fun, x0, jac=jac, loss="huber", f_scale=huber_px, method="trf", max_nfev=max_nfev)
    return res.x[:3].reshape(3, 1), res.x[3:].reshape(3, 1)


class ModelFeatureTracker:
    """Face-texture features on the fitted mesh, tracked frame to frame (module docstring).

    ``cfg``: the :class:`~nodgaze.analysis.rgbpose.RGBFitConfig` (``features``, ``feature_quality``,
    ``feature_min_distance_px``, ``klt_fb_max_px``, ``ransac_px``, ``min_inliers``)."""

    def __init__(self, cfg, triangles: np.ndarray):
        self.cfg = cfg
        self.triangles = np.asarray(triangles, dtype=np.uint32)
        self._scene = None
        self.reset()

    def reset(self) -> None:
        self.pairs = FeaturePairs(np.zeros((0, 3)), np.zeros((0, 2)))
        self._gray = None

    def _select(self, idx) -> None:
        """Keep the features ``idx`` (indices or a mask)."""
        self.pairs = FeaturePairs(self.pairs.X[idx], self.pairs.uv[idx])

    def __len__(self) -> int:
        return len(self.pairs.X)

    def set_mesh(self, vertices: np.ndarray, nose_bottom_y: float, eyes: list[tuple[np.ndarray, float]]) -> None:
        """The head-frame mesh features are back-projected onto (the fitted identity), the height below
        which the face is not rigid (the mouth and jaw move when talking) and the eye openings
        (centre (2,), radius mm in the head frame's x-y plane) where the iris and lids move."""
        self._scene = o3d.t.geometry.RaycastingScene()
        self._scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, np.float32)), o3d.core.Tensor(self.triangles))
        self._vertices = np.asarray(vertices, np.float64)
        self._nose_y = float(nose_bottom_y)
        self._eyes = eyes
        rigid = np.flatnonzero(self._vertices[:, 1] > self._nose_y)
        self._fill_order = np.random.default_rng(0).permutation(rigid)

    def track(self, gray: np.ndarray) -> FeaturePairs | None:
        """LK of the features from the previous frame into ``gray`` (forward-backward checked); the pairs
        that survive, or None when fewer than ``min_inliers`` do."""
        c = self.cfg
        if self._gray is None or len(self) == 0 or self._gray.shape != gray.shape:
            return None
        crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 20, 0.03)
        w = int(c.klt_window_px)
        lk = {"winSize": (w, w), "maxLevel": int(c.klt_levels), "criteria": crit}
        uv0 = self.pairs.uv.astype(np.float32).reshape(-1, 1, 2)
        uv1, st1, _ = cv2.calcOpticalFlowPyrLK(self._gray, gray, uv0, None, **lk)
        uvb, st2, _ = cv2.calcOpticalFlowPyrLK(gray, self._gray, uv1, None, **lk)
        ok = st1.ravel().astype(bool) & st2.ravel().astype(bool) \
            & (np.linalg.norm((uvb - uv0).reshape(-1, 2), axis=1) < c.klt_fb_max_px)
        self.last_kept = np.flatnonzero(ok)
        self.pairs = FeaturePairs(self.pairs.X[ok], uv1.reshape(-1, 2)[ok].astype(np.float64))
        return self.pairs if len(self) >= c.min_inliers else None

    def ransac(self, K, rvec, tvec):
        """``solvePnPRansac`` on the tracked pairs from the previous pose; drops the outliers (occluder,
        background, a slipped track). ``(rvec, tvec, n_inliers)`` or None."""
        c = self.cfg
        X, uv = self.pairs
        ok, r, t, inl = cv2.solvePnPRansac(X, uv, K, None, rvec=rvec.copy(), tvec=tvec.copy(), useExtrinsicGuess=True,
                                           iterationsCount=60, reprojectionError=c.ransac_px, confidence=0.99,
                                           flags=cv2.SOLVEPNP_ITERATIVE)
        if not ok or inl is None or len(inl) < c.min_inliers:
            return None
        inl = inl.ravel()
        self._select(inl)
        return r, t, len(inl)

    def residual_px(self, K, rvec, tvec) -> float:
        """RMS reprojection error of the features at a pose."""
        proj, _ = cv2.projectPoints(self.pairs.X, rvec, tvec, K, None)
        return float(np.sqrt(np.mean(np.sum((proj[:, 0] - self.pairs.uv) ** 2, 1))))

    def keep(self, gray: np.ndarray) -> None:
        self._gray = gray

    def spawn(self, gray: np.ndarray, K: np.ndarray, R: np.ndarray, t: np.ndarray) -> int:
        """New corners on the face at pose ``(R, t)`` up to ``features``, back-projected onto the mesh;
        returns how many were added."""
        c = self.cfg
        need = c.features - len(self)
        if self._scene is None or need < max(1, c.features // 10):
            return 0
        h, w = gray.shape
        pc = self._vertices @ R.T + t
        if np.any(pc[:, 2] <= 0):
            return 0
        uv = pc[:, :2] / pc[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]
        x0, y0 = np.clip(np.floor(uv.min(0)).astype(int), 0, [w - 1, h - 1])
        x1, y1 = np.clip(np.ceil(uv.max(0)).astype(int), 0, [w - 1, h - 1])
        if x1 - x0 < 8 or y1 - y0 < 8:
            return 0
        mask = np.zeros((h, w), np.uint8)
        mask[y0:y1 + 1, x0:x1 + 1] = 255
        for p in self.pairs.uv:
            cv2.circle(mask, (int(round(p[0])), int(round(p[1]))), int(c.feature_min_distance_px), 0, -1)
        corners = cv2.goodFeaturesToTrack(gray, maxCorners=3 * need, qualityLevel=c.feature_quality,
                                          minDistance=c.feature_min_distance_px, mask=mask, blockSize=5)
        corners = np.zeros((0, 2)) if corners is None else corners.reshape(-1, 2).astype(np.float64)
        if c.feature_fill:  # then the face's own vertices, spread evenly (shading gradients LK can follow)
            for p in corners:
                cv2.circle(mask, (int(round(p[0])), int(round(p[1]))), int(c.feature_min_distance_px), 0, -1)
            order = self._fill_order
            q = np.round(uv[order]).astype(int)
            inside = (q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)
            fill = []
            for (x, y), uvq in zip(q[inside], uv[order][inside]):
                if mask[y, x]:
                    fill.append(uvq)
                    cv2.circle(mask, (int(x), int(y)), int(c.feature_min_distance_px), 0, -1)
                    if len(fill) >= 2 * need:
                        break
            if fill:
                corners = np.concatenate([corners, np.asarray(fill)])
        if not len(corners):
            return 0
        # rays in the head frame: origin the camera centre, direction R^T K^-1 (u, v, 1)
        o = -R.T @ t
        d = np.stack([(corners[:, 0] - K[0, 2]) / K[0, 0], (corners[:, 1] - K[1, 2]) / K[1, 1],
                      np.ones(len(corners))], 1) @ R
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        rays = np.concatenate([np.broadcast_to(o, d.shape), d], 1).astype(np.float32)
        ans = self._scene.cast_rays(o3d.core.Tensor(rays))
        th = ans["t_hit"].numpy().astype(np.float64)
        n = ans["primitive_normals"].numpy().astype(np.float64)
        hit = np.isfinite(th)
        X = o + th[:, None] * d
        facing = np.abs(np.einsum("ij,ij->i", n, d)) > c.feature_min_facing  # winding-agnostic
        keep = hit & facing & (X[:, 1] > self._nose_y)
        for centre, radius in self._eyes:
            keep &= np.linalg.norm(X[:, :2] - centre, axis=1) > radius
        idx = np.flatnonzero(keep)[:need]
        self.pairs = FeaturePairs(np.concatenate([self.pairs.X, X[idx]]), np.concatenate([self.pairs.uv, corners[idx]]))
        return len(idx)
