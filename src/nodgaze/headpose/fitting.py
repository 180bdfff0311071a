"""Online multi-instance 3DMM fitting (thesis §3.5.1, eq. 3.7-3.9; Funes-Mora & Odobez 2012,
Amberg et al. 2008).

The face model ``m(alpha, beta)`` (eq. 3.6; optionally + expression blendshapes ``delta`` for the SFM-EXP
variant) is fitted jointly to a sample set ``J`` of depth frames, each with its own rigid pose, by
minimising eq. 3.9:

    sum_j E_j(alpha, beta, R^j, t^j) + gamma_1 |alpha|^2 + gamma_2 |beta|^2
        + gamma_3 sum_k (v_x[k] + v_x[s(k)])^2 + (v_y[k] - v_y[s(k)])^2 + (v_z[k] - v_z[s(k)])^2

(the symmetry term on the identity deformation ``v - v_mu``, which is eq. 3.9 for a symmetric mean; the
SFM mean's pairs are 0.4 mm off; expression coefficients, SFM-EXP only, are regularised by
``gamma_exp |delta|^2`` alone because the SFM blendshapes are asymmetric captured expressions), with
``E_j`` the robust point-to-plane cost of eq. 3.8 (normal-shooting correspondences and weights of
§3.4.1). Gauss-Newton alternates, per iteration, (a) a rigid ICP refinement of every sample pose with the
current shape and (b) one Gauss-Newton step on the coefficients: with the correspondences and normals
fixed the residual ``(R n_k)^T (R v_k(c) + t - q)`` is linear in the coefficients, with the Jacobian row
``n_k^T B_k`` (head-frame normal times the vertex's basis rows). The stiffness ``gamma`` is multiplied by a
decreasing schedule along the iterations (Amberg et al.), and by the ablation factor ``c`` (§3.7.3). The
data term grows with the number of samples, so the relative stiffness decreases as ``J`` grows (§3.5.1,
"as the number of samples increases, the value of gamma further decreases").

The sample set is filled online (Fig. 3.4): a tracked frame whose pose is within
``neighbourhood_deg`` of one of 9 predefined poses whose slot is still empty is added, and the fit is
re-run in a background worker (:class:`FittingWorker`, a one-thread ``concurrent.futures`` executor, so
tracking never waits for it; numpy's BLAS releases the GIL).
"""

from __future__ import annotations

import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import NamedTuple, Tuple

import numpy as np

from nodgaze.geometry import euler_to_rotation_matrix, relative_rotation_angle_deg
from nodgaze.headpose.depth import DepthMap
from nodgaze.headpose.facemodel import FaceModel, mesh_vertex_normals
from nodgaze.headpose.icp import ICPConfig, correspondences, icp_point_to_plane, robust_weights

__all__ = ["FittingConfig", "FitSample", "FitResult", "PREDEFINED_POSES_DEG", "fit_multi_instance",
           "SampleSelector", "FittingWorker"]

# (yaw, pitch, roll) degrees of the 9 sample-set poses (after Fig. 3.4: frontal, left/right, up/down and
# the four diagonals; the figure's exact values are not in the text, these are ours)
PREDEFINED_POSES_DEG = np.array([(0, 0, 0), (-25, 0, 0), (25, 0, 0), (0, -15, 0), (0, 15, 0),
                                 (-25, -15, 0), (25, -15, 0), (-25, 15, 0), (25, 15, 0)], dtype=np.float64)


@dataclass
class FittingConfig:
    """Fitting parameters (ours where the thesis gives no value; the thesis fixes N_b = N_l = 50)."""

    gamma1: float = 100.0  # identity coefficients (alpha ~ N(0, 1)) stiffness
    gamma2: float = 100.0  # Laplacian coefficients (beta = 1 -> 1 mm RMS) stiffness
    gamma3: float = 5.0  # symmetry regulariser, per vertex pair and axis (mm^-2 units of the data term)
    gamma_exp: float = 100.0  # expression coefficients (SFM-EXP)
    c: float = 1.0  # stiffness factor of the §3.7.3 sweep, multiplies gamma1..3
    schedule: Tuple[float, ...] = (16.0, 8.0, 4.0, 2.0, 1.0, 1.0)  # stiffness multipliers along Gauss-Newton iterations
    pose_iterations: int = 3  # rigid ICP iterations per sample per Gauss-Newton iteration
    use_laplacian: bool = True
    use_symmetry: bool = True
    use_expressions: bool = False
    neighbourhood_deg: float = 8.0  # a frame within this of an empty predefined pose joins the sample set
    min_fitness_ratio: float = 0.5  # ... if its tracking weights average at least this

    def __post_init__(self):
        self.schedule = tuple(float(v) for v in self.schedule)


class FitSample(NamedTuple):
    """One sample frame of the set J: its depth and its current pose estimate (head -> camera)."""

    depth_map: DepthMap
    R: np.ndarray
    t: np.ndarray


class FitResult(NamedTuple):
    """Fitted coefficients, the shape ``(N, 3)``, refined sample poses, and the weighted RMS point-to-plane
    residual (mm) before and after the fit."""

    alpha: np.ndarray
    beta: np.ndarray
    delta: np.ndarray
    vertices: np.ndarray
    poses: list
    rms_before: float
    rms_after: float
    num_samples: int
    coeffs: np.ndarray  # the stacked coefficient vector (warm start of the next fit)


def _basis_blocks(fm: FaceModel, cfg: FittingConfig):
    """Per-vertex basis ``(N, 3, C)`` over the active coefficients [alpha, beta_x, beta_y, beta_z, delta]
    and the regulariser diagonal ``(C,)`` (before stiffness scaling)."""
    N = fm.n_vertices
    blocks = [fm.shape_basis]
    reg = [np.full(fm.n_shape, cfg.gamma1)]
    if cfg.use_laplacian and fm.n_laplacian:
        L = fm.laplacian_basis
        z = np.zeros_like(L)
        blocks.append(np.stack([np.concatenate([L, z, z], 1), np.concatenate([z, L, z], 1),
                                np.concatenate([z, z, L], 1)], axis=1))
        reg.append(np.full(3 * fm.n_laplacian, cfg.gamma2))
    if cfg.use_expressions and fm.n_expression:
        blocks.append(fm.expression_basis)
        reg.append(np.full(fm.n_expression, cfg.gamma_exp))
    B = np.concatenate(blocks, axis=2).reshape(N, 3, -1)
    return B, np.concatenate(reg)


_OPERATORS: dict = {}


def _operators(fm: FaceModel, cfg: FittingConfig):
    """Basis, regulariser diagonal and the symmetry normal equations ``S^T S`` and right-hand side (eq.
    3.9's last terms as ``|S c|^2``), cached per face model and basis choice: they do not change between fits."""
    key = (id(fm), cfg.use_laplacian, cfg.use_expressions, cfg.gamma1, cfg.gamma2, cfg.gamma_exp)
    hit = _OPERATORS.get(key)
    if hit is not None and hit[0] is fm:
        return hit[1:]
    B_all, reg = _basis_blocks(fm, cfg)
    C = B_all.shape[2]
    M = np.array([-1.0, 1.0, 1.0])
    S = (B_all * M[None, :, None] - B_all[fm.symmetry]).reshape(-1, C)
    if cfg.use_expressions and fm.n_expression:
        # the symmetry term constrains the identity (alpha, beta) only: the SFM expression blendshapes are
        # captured expressions, ~20% asymmetric, and penalising them kept a smile at 0.28 of its value
        S[:, C - fm.n_expression:] = 0.0
    # the deformation's asymmetry S c is penalised, not the mean's: under the symmetry map the SFM mean
    # is off by 0.4 mm (median) per pair, which the fit should not "repair"; for a symmetric mean (the
    # thesis's BFM) this is eq. 3.9 exactly
    out = (B_all, reg, S.T @ S, np.zeros(C))
    if len(_OPERATORS) > 8:
        _OPERATORS.clear()
    _OPERATORS[key] = (fm,) + out
    return out


def _split(c: np.ndarray, fm: FaceModel, cfg: FittingConfig):
    nb, nl = fm.n_shape, fm.n_laplacian if cfg.use_laplacian else 0
    alpha = c[:nb]
    beta = c[nb:nb + 3 * nl].reshape(3, nl).T if nl else np.zeros((fm.n_laplacian, 3))
    delta = c[nb + 3 * nl:] if cfg.use_expressions else np.zeros(fm.n_expression)
    return alpha, beta, delta


def _residuals(P, Nh, sample, icp_cfg):
    """Weights, residuals ``(M,)`` of one sample at its pose (eq. 3.8's terms)."""
    R, t = sample.R, sample.t
    Pc = P @ R.T + t
    Nc = Nh @ R.T
    q, nq, ok = correspondences(Pc, Nc, sample.depth_map, icp_cfg.shooting_steps)
    ok &= np.sum(Nc * Pc, axis=1) < 0
    w = np.where(ok, robust_weights(np.linalg.norm(Pc - q, axis=1), np.sum(Nc * nq, axis=1), icp_cfg), 0.0)
    r = np.where(w > 0, np.sum(Nc * (Pc - q), axis=1), 0.0)
    return w, r


def fit_multi_instance(fm: FaceModel, samples: list, cfg: FittingConfig = FittingConfig(),
                       icp_cfg: ICPConfig = ICPConfig(), vertex_subset: np.ndarray | None = None,
                       init: np.ndarray | None = None) -> FitResult:
    """Fit the 3DMM to ``samples`` (list of :class:`FitSample`) by Gauss-Newton on eq. 3.9 (module
    docstring). ``vertex_subset``: the vertices of the data term (default ``fm.subset``); ``init``: a
    starting coefficient vector. The symmetry term runs over all vertices."""
    idx = fm.subset if vertex_subset is None else np.asarray(vertex_subset)
    B_all, reg, StS, Sts0 = _operators(fm, cfg)
    C = B_all.shape[2]
    c = np.zeros(C) if init is None or len(init) != C else np.asarray(init, dtype=np.float64).copy()
    B = B_all[idx]
    mean = fm.mean
    samples = [FitSample(s.depth_map, np.asarray(s.R, float), np.asarray(s.t, float)) for s in samples]
    pose_cfg = ICPConfig(**{**icp_cfg.__dict__, "max_iterations": cfg.pose_iterations})

    def shape(cv):
        return mean + B_all @ cv

    def rms(v):
        Nh = mesh_vertex_normals(v, fm.triangles)[idx]
        num = den = 0.0
        for s in samples:
            w, r = _residuals(v[idx], Nh, s, icp_cfg)
            num += float(np.sum(w * r**2))
            den += float(np.sum(w))
        return np.sqrt(num / den) if den > 0 else float("inf")

    v = shape(c)
    rms_before = rms(v)
    for mult in cfg.schedule:
        stiff = cfg.c * mult
        Nh_all = mesh_vertex_normals(v, fm.triangles)
        P, Nh = v[idx], Nh_all[idx]
        # (a) rigid pose of each sample with the current shape
        samples = [FitSample(s.depth_map, *icp_point_to_plane(P, Nh, s.depth_map, s.R, s.t, pose_cfg)[:2])
                   for s in samples]
        # (b) Gauss-Newton step on the coefficients
        JtJ = np.zeros((C, C))
        Jtr = np.zeros(C)
        for s in samples:
            w, r = _residuals(P, Nh, s, icp_cfg)
            sel = w > 0
            J = np.einsum("mi,mic->mc", Nh[sel], B[sel])
            Jw = J * w[sel, None]
            JtJ += Jw.T @ J
            Jtr += Jw.T @ r[sel]
        A = JtJ + stiff * np.diag(reg)
        g = Jtr + stiff * reg * c
        if cfg.use_symmetry and cfg.gamma3 > 0:
            A += stiff * cfg.gamma3 * StS
            g += stiff * cfg.gamma3 * (StS @ c + Sts0)
        try:
            c = c - np.linalg.solve(A, g)
        except np.linalg.LinAlgError:
            break
        v = shape(c)
    alpha, beta, delta = _split(c, fm, cfg)
    return FitResult(alpha=alpha, beta=beta, delta=delta, vertices=v, poses=[(s.R, s.t) for s in samples],
                     rms_before=rms_before, rms_after=rms(v), num_samples=len(samples), coeffs=c)


class SampleSelector:
    """Online sample-set selection (§3.5.1, Fig. 3.4): one frame per predefined pose, taken when a
    well-tracked frame comes within ``neighbourhood_deg`` of an empty slot."""

    def __init__(self, cfg: FittingConfig = FittingConfig(), poses_deg: np.ndarray = PREDEFINED_POSES_DEG):
        self.cfg = cfg
        p = np.radians(np.asarray(poses_deg, dtype=np.float64))
        self.poses_R = euler_to_rotation_matrix(p[:, 0], p[:, 1], p[:, 2])
        self.slots: list[FitSample | None] = [None] * len(self.poses_R)

    def offer(self, depth_map: DepthMap, R: np.ndarray, t: np.ndarray, fitness_ratio: float) -> bool:
        """Add the frame to the set if it fills an empty slot; True when the set changed."""
        if fitness_ratio < self.cfg.min_fitness_ratio:
            return False
        ang = relative_rotation_angle_deg(self.poses_R, np.asarray(R)[None])
        k = int(np.argmin(ang))
        if ang[k] > self.cfg.neighbourhood_deg or self.slots[k] is not None:
            return False
        self.slots[k] = FitSample(DepthMap(depth_map.depth.copy(), depth_map.K, depth_map.normal_step,
                                           depth_map.max_jump_mm), np.asarray(R).copy(), np.asarray(t).copy())
        return True

    @property
    def samples(self) -> list:
        return [s for s in self.slots if s is not None]


class FittingWorker:
    """Runs :func:`fit_multi_instance` off the tracking thread; ``submit`` while busy queues the newest
    sample set, ``poll`` returns a finished :class:`FitResult` once. ``synchronous=True`` fits in the
    caller's thread (reproducible runs, tests)."""

    def __init__(self, fm: FaceModel, cfg: FittingConfig, icp_cfg: ICPConfig = ICPConfig(),
                 synchronous: bool = False):
        self.fm, self.cfg, self.icp_cfg = fm, cfg, icp_cfg
        self.synchronous = synchronous
        self._pool = None if synchronous else ThreadPoolExecutor(max_workers=1, thread_name_prefix="3dmm-fit")
        self._future: Future | None = None
        self._pending: list | None = None
        self._ready: FitResult | None = None
        self._coeffs: np.ndarray | None = None
        self.num_fits = 0
        self.last_error: str = ""
        self.cpu_s = 0.0  # CPU seconds of the fits (their own thread's time; the analysis's per-stage profile)

    def _run(self, samples):
        c0 = time.thread_time()
        try:
            return fit_multi_instance(self.fm, samples, self.cfg, self.icp_cfg, init=self._coeffs)
        finally:
            self.cpu_s += time.thread_time() - c0

    def submit(self, samples: list) -> None:
        if self.synchronous:
            self._accept(self._run(samples))
        elif self._future is not None and not self._future.done():
            self._pending = list(samples)
        else:
            self._future = self._pool.submit(self._run, list(samples))

    def _accept(self, res: FitResult) -> None:
        self.num_fits += 1
        self._coeffs = res.coeffs
        self._ready = res

    def poll(self) -> FitResult | None:
        if self._future is not None and self._future.done():
            fut, self._future = self._future, None
            try:
                self._accept(fut.result())
            except Exception as e:  # a failed fit keeps the previous shape; tracking goes on
                self.last_error = repr(e)
            if self._pending is not None:
                pending, self._pending = self._pending, None
                self.submit(pending)
        res, self._ready = self._ready, None
        return res

    def wait(self) -> FitResult | None:
        """Block until running and queued fits are done; return the newest result (if not yet polled)."""
        newest = None
        while self._future is not None:
            self._future.result()
            newest = self.poll() or newest
        return self.poll() or newest

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
