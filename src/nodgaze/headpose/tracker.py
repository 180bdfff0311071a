"""The HeadFusion tracker (thesis §3.3-3.5, Fig. 3.2): pose estimation + 3DMM fitting + reconstruction.

Per frame (:meth:`HeadFusionTracker.process`):

1. not tracking: landmark detection -> back-projection -> rigid fit to the 3DMM landmarks (§3.4.2),
   refined by ICP; accepted unless eq. 3.4 flags it;
2. tracking: KLT coarse alignment from the previous frame (eq. 3.2-3.3), then point-to-plane ICP of the
   head model **h** (eq. 3.1); eq. 3.4 -> lost, and detection runs again from the next frame (§3.4.3);
3. tracked frames: sample-set selection and background 3DMM fitting (§3.5.1); TSDF fusion in the head
   frame every frame for the first 300 reconstruction frames, then every 5 (§3.5.2) -> **r**; head model
   **h** = the fitted 3DMM's vertex subset + eta x N_m samples of **r**'s surface points (§3.5.3; the
   marching-cubes vertices, :meth:`TSDFVolume.surface_points`; the mesh is extracted only for the
   correction and the outputs); pose bias correction every 100 frames (§3.5.4, eq. 3.14).

Frames are never fatal: an unusable frame gives ``FrameResult(tracked=False, status="bad_frame: ...")``
and tracking restarts with detection. Component flags come from a variant preset (:mod:`.variants`).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Callable, Iterable, NamedTuple, Optional

import cv2
import numpy as np
from omegaconf import DictConfig, OmegaConf

from nodgaze.core.config import structured_config
from nodgaze.core.errors import ConfigError
from nodgaze.core.signals import check_interrupt
from nodgaze.geometry import relative_rotation_angle_deg
from nodgaze.headpose.depth import DepthMap, project, render_mesh, valid_intrinsics
from nodgaze.headpose.facemodel import FaceModel, load_face_model, mesh_vertex_normals
from nodgaze.headpose.fitting import FittingConfig, FittingWorker, SampleSelector
from nodgaze.headpose.icp import ICPConfig, icp_point_to_plane, is_tracking_failure
from nodgaze.headpose.init import LandmarkDetector, make_detector, pose_from_landmarks
from nodgaze.headpose.klt import KLTConfig, klt_align, landmark_feature_vertices
from nodgaze.headpose.tsdf import TSDFConfig, TSDFVolume
from nodgaze.headpose.types import FrameResult, RGBDFrame, RGBDSequence
from nodgaze.headpose.variants import FLAGS, resolve_variant

log = logging.getLogger(__name__)

__all__ = ["ModelConfig", "ScheduleConfig", "Detector", "TrackerConfig", "TrackResult", "HeadFusionTracker",
           "build_tracker", "build_detector", "tracker_config"]


@dataclass
class ModelConfig:
    """3DMM construction (§3.5.1, §3.6.5)."""

    n_shape: int = 50  # N_b identity bases (thesis)
    n_laplacian: int = 50  # N_l Laplacian bases (thesis)
    laplacian_scale_mm: float = 1.0  # lambda_l: RMS vertex displacement of beta = 1 (ours)
    n_subset: int = 1000  # N_m: 3DMM vertices of the head model, denser on rigid regions (ours)


@dataclass
class ScheduleConfig:
    """When reconstruction and correction run (§3.5.2, §3.5.4)."""

    fuse_all_until: int = 300  # fuse every frame for the first 300 reconstruction frames (thesis)
    fuse_every: int = 5  # then every 5th frame (thesis)
    # within the first fuse_all_until frames: fuse every N-th frame only (ours; 1 = every frame, the thesis).
    # null = the entry point decides: 1 in train/evaluate (the ch. 3 tables), 2 in analyze.py (its start-up
    # cost; measured on the session's p1, p2, the conversation and a BIWI-format run: docs/analysis.md "Speed")
    startup_fuse_every: Optional[int] = None
    # within the first fuse_all_until frames: the head model's reconstruction samples (surface points of r,
    # §3.5.3) recomputed after every N-th fusion only (ours; 1 = after each, the thesis; afterwards after each).
    # Measured and not used by default: 3 lost the session's p2 (docs/analysis.md "Speed")
    startup_surface_every: int = 1
    correction_every: int = 100  # pose bias correction period, frames (thesis)
    correction_max_deg: float = 10.0  # larger estimated biases are rejected as failed registrations (ours)
    correction_max_mm: float = 30.0  # (ours)
    fhm_init_frames: int = 25  # FHM: 3DMM only during the first 25 frames (thesis)
    init_min_points: int = 6  # landmark pairs needed for an initial rigid fit (ours)


class Detector(str, Enum):
    """``headpose.detector``: the landmark detector for (re)initialisation (§3.4.2)."""

    dlib = "dlib"  # dlib's 68-landmark detector (§3.4.2), the default everywhere
    oracle = "oracle"  # the frames' ground-truth landmarks + Gaussian pixel noise (synthetic data; explicit only)
    given = "given"  # the folder's landmarks_2d.npy as they are (explicit only)


@dataclass
class TrackerConfig:
    """The ``headpose`` config group (registered in Hydra's ConfigStore as its schema, so every default
    lives here; ``conf/headpose/default.yaml`` selects it). ``flags`` are resolved from ``variant`` and
    the component flags set to true/false (null = the variant's value; :mod:`.variants`)."""

    # system preset (§3.6.5, Tab. 3.2-3.6): mean_shape | 3dmm | sfm_id | sfm_exp | fhm | headfusion |
    # no_correction | no_klt | no_sym | no_fitting | no_klt_lap_sym
    variant: str = "headfusion"
    use_fitting: Optional[bool] = None  # online multi-instance 3DMM fitting (§3.5.1)
    use_laplacian: Optional[bool] = None  # 50 Laplacian eigenvector bases in the fit (eq. 3.6)
    use_symmetry: Optional[bool] = None  # symmetry regulariser (eq. 3.9)
    use_expressions: Optional[bool] = None  # SFM expression blendshapes in the fit (SFM-EXP, FWH-EXP's role)
    use_reconstruction: Optional[bool] = None  # TSDF head reconstruction in the head model (§3.5.2-3.5.3)
    use_correction: Optional[bool] = None  # pose bias correction between reconstruction and 3DMM (§3.5.4)
    use_klt: Optional[bool] = None  # KLT coarse temporal alignment (eq. 3.2-3.3)
    fhm: Optional[bool] = None  # head model from the reconstruction only after schedule.fhm_init_frames
    eta: float = 1.5  # N_r / N_m, reconstruction samples per 3DMM vertex in the head model (thesis 1.5)
    c: Optional[float] = None  # stiffness factor on gamma_1..3 (thesis sweep 0.001 .. 1000, §3.7.3); null = fitting.c
    seed: int = 0  # random feature/sample choices
    fitting_synchronous: bool = False  # True: fit in the tracking thread (reproducible; the thesis uses a thread)
    # BLAS threads while a tracker lives (None = leave as is); small matrices, threads only spin (ours)
    blas_threads: Optional[int] = 1
    detector: Detector = Detector.dlib  # no face found -> frame not initialised, retry next frame (init.py)
    oracle_noise_px: float = 2.0  # oracle detector's Gaussian pixel noise (ours)
    dlib_upsample: int = 1  # dlib detector upsampling passes (ours)
    # frames read (PNG/depth decoded) ahead of the frame loop in this many threads (cv2 releases the GIL;
    # ours): 0 = read each frame when its turn comes
    prefetch_frames: int = 2
    # the model update (TSDF fusion, surface points, head-model resampling; §3.5.2-3.5.3) in a worker thread
    # beside the tracking (the kernels release the GIL): frame t's fusion runs while frame t+1 is tracked, so
    # t+1's ICP registers against the model as of t-1 (one fused frame older than the thesis's order);
    # deterministic (the results are adopted at fixed frames). null = the entry point decides: off for
    # train/evaluate (the ch. 3 tables), on in analyze.py (docs/analysis.md "Speed"); ours
    reconstruction_thread: Optional[bool] = None
    model: ModelConfig = field(default_factory=ModelConfig)
    icp: ICPConfig = field(default_factory=ICPConfig)
    klt: KLTConfig = field(default_factory=KLTConfig)
    fitting: FittingConfig = field(default_factory=FittingConfig)
    tsdf: TSDFConfig = field(default_factory=TSDFConfig)
    schedule: ScheduleConfig = field(default_factory=ScheduleConfig)

    def __post_init__(self):
        self.detector = Detector(self.detector) if not isinstance(self.detector, Detector) else self.detector
        if self.eta < 0:
            raise ConfigError("headpose.eta", f"must be >= 0, got {self.eta}")
        c = self.fitting.c if self.c is None else float(self.c)
        if not (c > 0 and math.isfinite(c)):  # NaN compares False: refused too (found by tests/fuzz/test_fuzz_configs.py)
            raise ConfigError("headpose.c" if self.c is not None else "headpose.fitting.c",
                              f"must be a finite number > 0, got {c}")
        sc = self.schedule
        for key in ("fuse_all_until", "fuse_every", "startup_fuse_every", "startup_surface_every", "correction_every"):
            low = 0 if key == "fuse_all_until" else 1
            if getattr(sc, key) is not None and int(getattr(sc, key)) < low:
                raise ConfigError(f"headpose.schedule.{key}", f"must be >= {low}, got {getattr(sc, key)}")
        flags = self.flags  # checks the variant name
        # the fit follows the flags and the stiffness factor
        self.fitting = dataclasses.replace(self.fitting, use_laplacian=flags["use_laplacian"],
                                           use_symmetry=flags["use_symmetry"],
                                           use_expressions=flags["use_expressions"], c=c)

    @property
    def flags(self) -> dict:
        return resolve_variant(self.variant, {k: getattr(self, k) for k in FLAGS})


def tracker_config(cfg=None) -> TrackerConfig:
    """A :class:`TrackerConfig` from the ``headpose`` section (a dict, a DictConfig or a TrackerConfig),
    validated against the schema: an unknown key or a value of the wrong type raises
    :class:`~nodgaze.core.errors.ConfigError` naming ``headpose.<key>``."""
    if isinstance(cfg, TrackerConfig):
        return cfg

    if isinstance(cfg, DictConfig):  # interpolations (headpose.seed: ${seed}) resolve against the whole config
        cfg = OmegaConf.to_container(cfg, resolve=True)
    return structured_config(TrackerConfig, cfg, "headpose")


class _Clock:
    """Wall time (``timings_ms[key]``) and this thread's CPU time (``timings_ms[key + "_cpu"]``) of a
    stage; the CPU time stays meaningful when other processes share the cores."""

    def __init__(self):
        self.wall, self.cpu = time.perf_counter(), time.thread_time()

    def stop(self, timings: dict, key: str) -> None:
        timings[key] = (time.perf_counter() - self.wall) * 1e3
        timings[key + "_cpu"] = (time.thread_time() - self.cpu) * 1e3


def _check_frame(frame: RGBDFrame) -> tuple[str, np.ndarray | None]:
    """'' and a clean depth (NaN -> 0), or the reason the frame cannot be used."""
    rgb = np.asarray(frame.rgb)
    depth = np.asarray(frame.depth)
    if depth.ndim != 2 or depth.size == 0:
        return f"depth must be (H, W), got {depth.shape}", None
    if rgb.ndim != 3 or rgb.shape[:2] != depth.shape or rgb.shape[2] != 3:
        return f"rgb {rgb.shape} does not match depth {depth.shape}", None
    if not valid_intrinsics(frame.K):
        return "K is not a finite pinhole matrix", None
    depth = np.nan_to_num(np.array(depth, dtype=np.float32), copy=False, nan=0.0, posinf=0.0, neginf=0.0)  # one copy
    depth[depth < 0] = 0.0
    if not np.any(depth > 0):
        return "depth has no valid pixel", None
    return "", depth


def _lost(index: int, time_s: float, status: str, timings: dict | None = None) -> FrameResult:
    return FrameResult(index=index, time_s=time_s, tracked=False, R_cam_head=np.full((3, 3), np.nan),
                       t_cam_head=np.full(3, np.nan), landmarks_2d=None, timings_ms=dict(timings or {}), status=status)


class HeadFusionTracker:
    """HeadFusion (module docstring). ``detector``: a :class:`~nodgaze.headpose.init.LandmarkDetector`."""

    def __init__(self, config: TrackerConfig, face_model: FaceModel, detector: LandmarkDetector):
        self.cfg = config
        # The tracker's matrices are small (6x6 to 9000x206): multi-threaded BLAS only synchronises, and
        # on a loaded machine its spinning threads made a 3DMM fit 9x slower (1.75 s vs 0.2 s measured).
        # Set once here, before the fitting thread starts, and restored by close().
        self._blas_limit = None
        if config.blas_threads is not None:
            try:
                # in function: imported where its ImportError is handled
                from threadpoolctl import threadpool_limits

                self._blas_limit = threadpool_limits(limits=int(config.blas_threads), user_api="blas")
            except ImportError:  # threadpoolctl comes with scikit-learn; without it BLAS is left alone
                pass
        self.fm = face_model
        self.detector = detector
        self.flags = dict(config.flags)
        self.rng = np.random.default_rng(config.seed)
        self.worker = FittingWorker(face_model, config.fitting, config.icp, synchronous=config.fitting_synchronous) \
            if self.flags["use_fitting"] else None
        self.selector = SampleSelector(config.fitting) if self.flags["use_fitting"] else None
        self.volume = TSDFVolume(config.tsdf) if self.flags["use_reconstruction"] else None
        self._feature_vertices = landmark_feature_vertices(face_model, config.klt.n_landmarks)
        self.read_cpu_s = 0.0  # CPU seconds of reading the frames of the last run() (all reader threads)
        # reconstruction_thread: one worker; its jobs' futures in order (at most two: adopted a frame later)
        self._recon_pool = ThreadPoolExecutor(1, thread_name_prefix="reconstruction") \
            if config.reconstruction_thread and self.volume is not None else None
        self._recon_jobs: list = []
        self._recon_cpu_ms = 0.0
        self.reset()

    # ---------------------------------------------------------------- state
    def reset(self) -> None:
        """Forget the pose and all learned models (a new person)."""
        self._join_reconstruction(adopt=False)
        self.tracking = False
        self.R = np.full((3, 3), np.nan)
        self.t = np.full(3, np.nan)
        self._prev_gray = None
        self._set_shape(self.fm.mean.copy())
        self.C_R, self.C_t = np.eye(3), np.zeros(3)  # reconstruction frame -> 3DMM head frame (§3.5.4)
        self._rec_points = np.zeros((0, 3))
        self._rec_normals = np.zeros((0, 3))
        self._has_reconstruction = False  # r has an observed surface (the volume only grows)
        self._n_frames = 0  # tracked frames since the first initialisation
        self._n_recon = 0  # frames considered for fusion
        self._n_fused = 0  # fusions made
        self._n_init = 0
        # the reconstruction thread's own generator for the head-model samples (the tracking thread's draws
        # for KLT stay in self.rng): the same sequence whatever the threads' timing
        self._recon_rng = np.random.default_rng([int(self.cfg.seed), 1])
        if self.volume is not None:
            self.volume.reset()
        if self.selector is not None:
            self.selector.slots = [None] * len(self.selector.slots)

    def _set_shape(self, vertices: np.ndarray) -> None:
        self.vertices = vertices
        self.vnormals = mesh_vertex_normals(vertices, self.fm.triangles)
        s = self.fm.subset
        self._m_points, self._m_normals = vertices[s], self.vnormals[s]

    def _head_model(self) -> tuple[np.ndarray, np.ndarray]:
        """Head model **h** (§3.5.3): 3DMM subset + reconstruction samples mapped by the correction."""
        rec = len(self._rec_points) > 0
        rp = self._rec_points @ self.C_R.T + self.C_t if rec else self._rec_points
        rn = self._rec_normals @ self.C_R.T if rec else self._rec_normals
        if self.flags["fhm"] and rec and self._n_frames >= self.cfg.schedule.fhm_init_frames:
            return rp, rn
        if not rec:
            return self._m_points, self._m_normals
        return np.concatenate([self._m_points, rp]), np.concatenate([self._m_normals, rn])

    # ---------------------------------------------------------------- per frame
    def process(self, frame: RGBDFrame) -> FrameResult:
        """Track one frame; never raises for bad input (see the module docstring)."""
        timings = {k: 0.0 for k in ("prepare", "klt", "icp", "reconstruction", "detection", "prepare_cpu",
                                    "klt_cpu", "icp_cpu", "reconstruction_cpu", "detection_cpu")}
        clock = _Clock()
        problem, depth = _check_frame(frame)
        if problem:
            self.tracking = False
            self._prev_gray = None
            return self._result(frame, False, f"bad_frame: {problem}", timings)
        K = np.asarray(frame.K, dtype=np.float64)
        dm = DepthMap(depth, K)
        gray = cv2.cvtColor(np.ascontiguousarray(frame.rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
        gray_klt = gray if self.flags["use_klt"] else None  # the previous image of the next KLT step
        if self._prev_gray is not None and self._prev_gray.shape != gray.shape:
            self._prev_gray = None  # the frame size changed: no KLT step across it
        clock.stop(timings, "prepare")  # the frame's checks, grey image and depth map

        self._poll_fitting()
        self._adopt_reconstruction(keep=1)  # the model as of the frame before last (reconstruction_thread)
        P, N = self._head_model()
        status = "tracked"
        if not self.tracking:
            clock = _Clock()
            init = self._initialise(frame, depth, K, dm)
            clock.stop(timings, "detection")
            if init is None:
                self._prev_gray = gray_klt
                return self._result(frame, False, "no_face", timings)
            R0, t0_ = init
            status = "init" if self._n_init == 0 else "redetected"
        else:
            R0, t0_ = self.R, self.t
            if self.flags["use_klt"] and self._prev_gray is not None:
                clock = _Clock()
                coarse = self._klt(gray_klt, dm, P, N)
                clock.stop(timings, "klt")
                if coarse is not None:
                    R0, t0_ = coarse
        clock = _Clock()
        res = icp_point_to_plane(P, N, dm, R0, t0_, self.cfg.icp)
        if status == "tracked" and R0 is not self.R and is_tracking_failure(res, self.cfg.icp.failure_ratio):
            # a wrong KLT prediction (ours): retry from the previous pose before declaring the track lost
            res = icp_point_to_plane(P, N, dm, self.R, self.t, self.cfg.icp)
        clock.stop(timings, "icp")
        self._prev_gray = gray_klt
        if is_tracking_failure(res, self.cfg.icp.failure_ratio) or not np.all(np.isfinite(res.t)):
            self.tracking = False
            return self._result(frame, False, "lost" if status == "tracked" else "no_face", timings)
        if status != "tracked":
            self._n_init += 1
        self.tracking = True
        self.R, self.t = res.R, res.t
        self._n_frames += 1
        ratio = res.fitness / max(res.num_visible, 1)
        if self.selector is not None and self.selector.offer(dm, self.R, self.t, ratio):
            self.worker.submit(self.selector.samples)
            self._poll_fitting()
        if self.volume is not None:
            clock = _Clock()
            self._reconstruct(depth, K, dm)
            clock.stop(timings, "reconstruction")
            timings["reconstruction_cpu"] += self._recon_cpu_ms  # the worker's share (reconstruction_thread)
            self._recon_cpu_ms = 0.0
        return self._result(frame, True, status, timings)

    def _initialise(self, frame, depth, K, dm):
        lm = self.detector.detect(frame)
        if lm is None:
            return None
        init = pose_from_landmarks(lm, depth, K, self.vertices, self.fm.landmark_ibug, self.fm.landmark_vertices,
                                   min_points=self.cfg.schedule.init_min_points)
        if init is None:
            return None
        return init.R, init.t

    def _klt(self, gray, dm, P, N):
        kc = self.cfg.klt
        fv = self._feature_vertices
        pts, nrm = [self.vertices[fv]], [self.vnormals[fv]]
        if kc.n_random > 0 and len(P):
            pick = self.rng.choice(len(P), size=min(kc.n_random, len(P)), replace=False)
            pts.append(P[pick])
            nrm.append(N[pick])
        res = klt_align(self._prev_gray, gray, dm, self.R, self.t, np.concatenate(pts), np.concatenate(nrm), kc)
        return None if res is None else (res.R, res.t)

    def _poll_fitting(self) -> None:
        if self.worker is None:
            return
        fit = self.worker.poll()
        if fit is not None and np.all(np.isfinite(fit.vertices)):
            self._set_shape(fit.vertices)

    # ---------------------------------------------------------------- reconstruction
    def _reconstruct(self, depth, K, dm) -> None:
        """Fusion on the §3.5.2 schedule, meshing and head-model resampling after each fusion, and the
        bias correction every ``correction_every`` tracked frames (independent of the fusion schedule)."""
        sc = self.cfg.schedule
        n = self._n_recon
        self._n_recon += 1
        startup = n < sc.fuse_all_until
        stride = sc.startup_fuse_every or 1  # null: the thesis's every frame (train/evaluate)
        if (startup and n % stride == 0) or (not startup and n % sc.fuse_every == 0):
            R_map = self.R @ self.C_R  # volumetric mapping = pose composed with the correction (§3.5.4)
            t_map = self.R @ self.C_t + self.t
            # the head model's samples after this fusion (start-up: every startup_surface_every-th fusion)
            surface = not startup or self._n_fused % sc.startup_surface_every == 0 \
                or n + stride >= sc.fuse_all_until  # the start-up's last fusion: the model up to date
            self._n_fused += 1
            if self._recon_pool is None:
                self._use_update(self._update_model(depth, K, R_map, t_map, self.rng, surface=surface))
            else:
                self._recon_jobs.append(self._recon_pool.submit(self._update_model, depth, K, R_map, t_map,
                                                                self._recon_rng, True, surface))
        correct = (self.flags["use_correction"] and not self.flags["fhm"]
                   and self._n_frames % sc.correction_every == 0)
        if correct and self._recon_jobs:
            self._join_reconstruction()  # the correction reads the volume: every fusion so far first
        if correct and self._has_reconstruction:
            self._correct_bias(K, dm.W, dm.H)

    def _update_model(self, depth, K, R_map, t_map, rng, timed: bool = False, surface: bool = True):
        """One fusion and the head model's new reconstruction samples ``(points, normals)``, or None when
        no surface was observed often enough yet or ``surface`` is false (the samples stay as they are; the
        tracking thread's :meth:`_use_update` adopts them)."""
        c0 = time.thread_time()
        self.volume.fuse(depth, K, R_map, t_map)
        # the head model samples r's surface points (the marching-cubes vertex set, without the
        # triangles); the mesh itself is extracted only where it is used (correction, outputs)
        surface = self.volume.surface_points(self.volume.cfg.head_model_min_weight) if surface else None
        out = None
        if surface is not None:
            n_r = int(round(self.cfg.eta * len(self.fm.subset)))
            points, normals = surface
            if n_r > 0:
                pick = rng.choice(len(points), size=min(n_r, len(points)), replace=False)
                out = (points[pick], normals[pick])
            else:
                out = (None, None)
        return (out, (time.thread_time() - c0) * 1e3) if timed else out

    def _use_update(self, update) -> None:
        if update is None:
            return
        self._has_reconstruction = True
        if update[0] is not None:
            self._rec_points, self._rec_normals = update

    def _adopt_reconstruction(self, keep: int = 0) -> None:
        """The reconstruction thread's results adopted in order, waiting for them, until ``keep`` jobs are
        left in flight; their CPU time (the worker thread's) is counted in the reconstruction stage."""
        while len(self._recon_jobs) > keep:
            try:
                update, cpu_ms = self._recon_jobs.pop(0).result()
            except Exception as e:  # noqa: BLE001 — one failed model update; the model stays as it was
                log.warning("reconstruction update failed: %s: %s", type(e).__name__, e)
                continue
            self._use_update(update)
            self._recon_cpu_ms += cpu_ms  # added to the next tracked frame's timings["reconstruction_cpu"]

    def _join_reconstruction(self, adopt: bool = True) -> None:
        """Every model update in flight finished (and adopted, or with ``adopt=False`` dropped)."""
        jobs = getattr(self, "_recon_jobs", None)
        if not jobs:
            return
        if adopt:
            self._adopt_reconstruction()
            return
        for f in jobs:
            if not f.cancel():
                f.exception()  # wait: it writes into the volume about to be reset
        jobs.clear()

    def _correct_bias(self, K, W, H) -> None:
        """§3.5.4: render **r** into the camera with its volumetric mapping, ICP the 3DMM to that depth
        image, and compose the correction ``C <- P_m^-1 P C`` (eq. 3.14 then maps **r** into **m**'s frame).

        The thesis projects the reconstruction's vertices; we ray-cast its marching-cubes mesh instead
        (Open3D), because a z-buffer of vertex splats is biased towards the camera by the splat size."""
        mesh = self.volume.mesh()
        if mesh is None:
            return
        R_map, t_map = self.R @ self.C_R, self.R @ self.C_t + self.t
        synth, _ = render_mesh(mesh.vertices @ R_map.T + t_map, mesh.triangles, K, W, H)
        res = icp_point_to_plane(self._m_points, self._m_normals, DepthMap(synth, K), self.R, self.t,
                                 dataclasses.replace(self.cfg.icp, max_iterations=20))
        if is_tracking_failure(res, 0.3) or res.num_valid < 50:
            return
        Rm_inv = res.R.T
        C_R = Rm_inv @ R_map
        C_t = Rm_inv @ (t_map - res.t)
        if relative_rotation_angle_deg(C_R, self.C_R) > self.cfg.schedule.correction_max_deg \
                or np.linalg.norm(C_t - self.C_t) > self.cfg.schedule.correction_max_mm:
            return
        self.C_R, self.C_t = C_R, C_t

    # ---------------------------------------------------------------- outputs
    def _result(self, frame, tracked, status, timings) -> FrameResult:
        if not tracked:
            return _lost(frame.index, frame.time_s, status, timings)
        lm3 = self.fm.landmarks_68(self.vertices) @ self.R.T + self.t
        lm2 = project(lm3, np.asarray(frame.K, dtype=np.float64))
        return FrameResult(index=frame.index, time_s=frame.time_s, tracked=True, R_cam_head=self.R.copy(),
                           t_cam_head=self.t.copy(), landmarks_2d=lm2, timings_ms=timings, status=status)

    def run(self, sequence: RGBDSequence, observers: Iterable[Callable] = (), keep_frames: bool = True) -> "TrackResult":
        """Track every frame of ``sequence`` — the one frame loop of the package. A frame that cannot be
        read or processed gives a lost result with ``status="bad_frame: <reason>"`` and tracking restarts
        from detection; a frame the reader marked bad (``frame.source = "bad_frame: ..."``) keeps that
        status. After each frame every ``observer(index, frame or None, result)`` is called (the task's
        writers: pose CSV, overlay video, TensorBoard). Returns a :class:`TrackResult`; ``wall_s`` is the
        time spent in :meth:`process`. ``keep_frames=False``: the results go to the observers only
        (``frames`` is empty), so memory does not grow with the recording (the analysis of long ones)."""
        out: list[FrameResult] = []
        wall = 0.0
        n = len(sequence.frames)
        ahead = max(int(getattr(self.cfg, "prefetch_frames", 0) or 0), 0)
        pool = ThreadPoolExecutor(ahead, thread_name_prefix="frame-reader") if ahead and n > 1 else None
        pending: dict = {}
        self.read_cpu_s = 0.0  # CPU seconds of reading (decoding) the frames, whichever thread read them
        lock = threading.Lock()

        def timed(k: int):
            c0 = time.thread_time()
            try:
                return sequence.frames[k]
            finally:
                with lock:
                    self.read_cpu_s += time.thread_time() - c0

        def read(i: int):
            if pool is None:
                return timed(i)
            for k in range(i, min(i + ahead + 1, n)):  # keep `ahead` frames decoding behind this one
                if k not in pending:
                    pending[k] = pool.submit(timed, k)
            return pending.pop(i).result()

        try:
            return self._run_frames(sequence, observers, keep_frames, read, out, wall)
        finally:
            self._join_reconstruction()  # the last frames' model updates
            if pool is not None:
                for f in pending.values():
                    f.cancel()
                pool.shutdown(wait=True)

    def _run_frames(self, sequence, observers, keep_frames, read, out, wall) -> "TrackResult":
        for i in range(len(sequence.frames)):
            try:
                frame = read(i)
            except Exception as e:  # a lazily read frame may fail to load in ways the reader did not foresee
                frame, res = None, _lost(i, i / sequence.fps, f"bad_frame: {type(e).__name__}: {e}")
            if frame is not None:
                t0 = time.perf_counter()
                try:
                    res = self.process(frame)
                except Exception as e:
                    res = _lost(getattr(frame, "index", i), getattr(frame, "time_s", i / sequence.fps),
                                f"bad_frame: {type(e).__name__}: {e}")
                    frame = None
                wall += time.perf_counter() - t0
                if frame is not None and str(frame.source).startswith("bad_frame"):
                    res.status = frame.source
            if frame is None:
                self.tracking, self._prev_gray = False, None
            if keep_frames:
                out.append(res)
            for observe in observers:
                observe(i, frame, res)
            check_interrupt()  # a SIGTERM whose exception C code swallowed still stops the run here
        return TrackResult(out, wall)

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """The reconstruction **r** as ``(vertices (V, 3), triangles (T, 3))`` in the 3DMM head frame
        (correction applied); empty arrays before anything was reconstructed."""
        if self.volume is None:
            return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
        self._join_reconstruction()
        mesh = self.volume.mesh()
        if mesh is None:
            return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
        return mesh.vertices @ self.C_R.T + self.C_t, mesh.triangles

    def wait_for_fitting(self) -> None:
        """Block until queued 3DMM fits are done and adopt the newest shape."""
        if self.worker is not None:
            fit = self.worker.wait()
            if fit is not None:
                self._set_shape(fit.vertices)

    def close(self) -> None:
        """Stop the fitting and reconstruction threads and restore the BLAS thread count."""
        if self._recon_pool is not None:
            self._join_reconstruction()
            self._recon_pool.shutdown(wait=True)
        if self.worker is not None:
            self.worker.close()
        if self._blas_limit is not None:
            self._blas_limit.restore_original_limits()
            self._blas_limit = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class TrackResult(NamedTuple):
    """What :meth:`HeadFusionTracker.run` returns: one :class:`FrameResult` per frame and the tracking
    time; the per-frame arrays are derived from them."""

    frames: list
    wall_s: float

    @property
    def tracked(self) -> np.ndarray:
        """``(N,)`` bool: tracked with a finite pose."""
        return np.array([bool(r.tracked) and np.isfinite(r.R_cam_head).all() and np.isfinite(r.t_cam_head).all()
                         for r in self.frames], dtype=bool)

    @property
    def R(self) -> np.ndarray:
        """``(N, 3, 3)`` R_cam_head, NaN where not tracked."""
        tr = self.tracked
        return np.stack([r.R_cam_head if ok else np.full((3, 3), np.nan) for r, ok in zip(self.frames, tr)]) \
            if self.frames else np.zeros((0, 3, 3))

    @property
    def t(self) -> np.ndarray:
        """``(N, 3)`` t_cam_head mm, NaN where not tracked."""
        tr = self.tracked
        return np.stack([r.t_cam_head if ok else np.full(3, np.nan) for r, ok in zip(self.frames, tr)]) \
            if self.frames else np.zeros((0, 3))

    @property
    def landmarks_2d(self) -> np.ndarray:
        """``(N, 68, 2)`` the model's landmarks projected with the estimated pose, NaN where not tracked."""
        return np.stack([r.landmarks_2d if ok and r.landmarks_2d is not None else np.full((68, 2), np.nan)
                         for r, ok in zip(self.frames, self.tracked)]) if self.frames else np.zeros((0, 68, 2))

    @property
    def status(self) -> list:
        return [r.status for r in self.frames]

    @property
    def timings(self) -> list:
        return [dict(r.timings_ms or {}) for r in self.frames]


def build_detector(cfg: TrackerConfig, has_landmarks: bool | None = None, seed: int | None = None) -> LandmarkDetector:
    """The detector of ``cfg.detector`` (:func:`nodgaze.headpose.init.make_detector`): dlib unless the config
    names ``oracle`` or ``given``, which need frames that carry landmarks (``has_landmarks``). The
    oracle's noise generator is seeded with ``seed`` (default ``cfg.seed``)."""
    return make_detector(cfg.detector.value, has_landmarks, noise_px=cfg.oracle_noise_px,
                         seed=cfg.seed if seed is None else seed, dlib_upsample=cfg.dlib_upsample)


def build_tracker(cfg_headpose=None, shared_dir: str | Path | None = None,
                  detector: LandmarkDetector | None = None, cache_dir: str | Path | None = None) -> HeadFusionTracker:
    """A tracker from the ``headpose`` config section (:class:`TrackerConfig`; a dict, a DictConfig or the
    dataclass); the face model is loaded from ``<shared_dir>/facemodel/sfm``; ``detector`` overrides the
    configured one (:func:`build_detector`)."""
    cfg = tracker_config(cfg_headpose)
    fm = load_face_model(shared_dir, n_shape=cfg.model.n_shape, n_laplacian=cfg.model.n_laplacian,
                         laplacian_scale_mm=cfg.model.laplacian_scale_mm, n_subset=cfg.model.n_subset,
                         with_expressions=cfg.flags["use_expressions"], cache_dir=cache_dir, seed=cfg.seed)
    return HeadFusionTracker(cfg, fm, detector if detector is not None else build_detector(cfg))
