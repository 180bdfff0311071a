"""Synthetic RGB-D head sequences with ground truth (docs/headpose.md; the embedded stand-in for BIWI/UbiPose, §3.6.1).

A sequence = one random SFM identity (:mod:`nodgaze.synth.rgbd.head`) with skull, hair and neck, a torso,
a textured back wall, a Kinect-like depth sensor (:mod:`nodgaze.synth.rgbd.render`), and a scripted
trajectory. The three default scripts cover what §3.6-§3.7 stress:

- ``speech``: near-frontal head motion (|yaw| <= 45°) with speaking segments (jaw + blendshapes) and one
  hand occlusion;
- ``profile_back``: a yaw sweep to both profiles and on to a back view (|yaw| up to ~170°, the 360°
  case HeadFusion's reconstruction is for), with speaking at the start;
- ``fast``: fast accelerations (up to ~300°/s turns, translation jumps) and two hand occlusions.

Ground truth per frame: ``R_cam_head, t_cam_head`` in the SFM head frame (docs/conventions.md; the head rotates
about a neck pivot, so translation follows rotation as on a real body), the 68 iBUG landmarks projected
into the image (NaN where self-occluded, hidden by the hand, or outside the image), segments
"occlusion" (a hand covers the face centre; at least half of the face hidden, §3.6.3) and "speaking".

Every sequence is written as a generic RGB-D folder (:mod:`nodgaze.headpose.io.rgbd_folder` reads it):
``intrinsics.yaml``, ``rgb/%06d.png``, ``depth/%06d.png`` (uint16 mm, registered), ``<name>.pose.csv``
(docs/conventions.md), ``segments.csv``, ``landmarks_2d.npy`` ``(N, 68, 2)``, ``landmarks_3d_head.npy`` ``(68, 3)``
(the person's neutral landmarks in the head frame), ``meta.json``. Deterministic from
the seed; :func:`ensure_synthetic_sequences` caches the set under ``data/cache/rgbd_synthetic/<key>/``
keyed by the configuration and the generator's code (:mod:`nodgaze.core.cache`).
"""

from __future__ import annotations

import json
import logging
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Tuple

import cv2
import numpy as np
from scipy.interpolate import PchipInterpolator

from nodgaze.core.cache import CacheEntry, code_fingerprint, sha256_file
from nodgaze.geometry import FRONTAL_R, euler_to_rotation_matrix, rot_y
from nodgaze.posedata.pose_csv import write_pose_csv
from nodgaze.synth.rgbd.head import (HeadModel, cylinder_mesh, ellipsoid_mesh, load_sfm, make_head,
                                     make_scan_head, vertex_normals)
from nodgaze.synth.rgbd.identity import SCAN_HEADS, SCAN_PHOTOS, sfm_fit_residual_mm
from nodgaze.synth.rgbd.render import Camera, Mesh, kinect_depth, point_visibility, render

log = logging.getLogger(__name__)

__all__ = ["RGBDSynthConfig", "Trajectory", "SCRIPTS", "make_trajectory", "generate_sequence",
           "ensure_synthetic_sequences", "cache_entry", "LABEL_FACE", "LABEL_SKULL", "LABEL_HAND"]

LABEL_FACE, LABEL_SKULL, LABEL_NECK, LABEL_TORSO, LABEL_HAND, LABEL_WALL = 1, 2, 3, 4, 5, 6
NECK_PIVOT_HEAD = np.array([0.0, -95.0, -95.0])  # head-frame point the head turns about (neck joint)


@dataclass
class RGBDSynthConfig:
    """What a synthetic set is made of (the cache key is a hash of this)."""

    seed: int = 0
    # see SCRIPTS; "<script>@<scan>" = that script with a scanned (non-SFM) head (identity.SCAN_HEADS)
    scripts: Tuple[str, ...] = ("speech", "profile_back", "fast", "speech@biwi01")
    frames: int = 150  # per sequence
    width: int = 640
    height: int = 480
    focal: float = 525.0  # at 640 px width (Kinect-like); scaled with the width
    fps: float = 30.0
    distance_mm: float = 950.0  # camera to head
    noise_scale: float = 1.0  # x Kinect axial noise 1.425e-6 z^2 mm
    hole_scale: float = 1.0  # x hole probabilities (edges, grazing angles, hair, dropouts)
    shape_std: float = 0.8  # identity coefficient std (in units of the SFM eigenvalues)
    # out_of_model (default): SFM sample + a smooth displacement outside the SFM span, asymmetric, skull
    # with bumps and a hair layer (nodgaze.synth.rgbd.identity); in_model: an exact SFM sample (eq. 3.5)
    identity: str = "out_of_model"
    deform_mm: float = 3.0  # RMS of the out-of-span displacement (out_of_model)
    asymmetry_mm: float = 2.0  # RMS of its one-sided (left/right differing) part (out_of_model)
    skull_bump_mm: float = 5.0  # RMS of the skull's radial bumps (out_of_model)
    version: int = 3  # bump when the generator changes what it writes


@dataclass
class Trajectory:
    """Per-frame ground truth of a script: ``R (N, 3, 3)``, ``t (N, 3)``, jaw ``(N,)`` rad, expression
    ``(N, B)``, hand placement ``(N,)`` in [0, 1] (0 = out of view), torso yaw ``(N,)`` rad, segments."""

    R: np.ndarray
    t: np.ndarray
    jaw: np.ndarray
    expression: np.ndarray
    hand: np.ndarray
    body_yaw: np.ndarray
    segments: list = field(default_factory=list)


# keyframes: (fraction of the sequence, yaw, pitch, roll) in degrees; segments as fractions
SCRIPTS = {
    "speech": {
        "keys": [(0.0, 0, 0, 0), (0.12, 0, 0, 0), (0.25, 35, 10, 5), (0.40, -40, -10, -10), (0.50, -5, 0, 0),
                 (0.58, 0, 20, 0), (0.72, 25, -25, 15), (0.86, -30, 5, -5), (1.0, 0, 0, 0)],
        "speaking": [(0.14, 0.36), (0.60, 0.84)],
        "occlusion": [(0.44, 0.54)],
        "sway": 1.0,
    },
    "profile_back": {
        "keys": [(0.0, 0, 0, 0), (0.10, 0, 0, 0), (0.30, 95, 5, 0), (0.42, 0, -5, 0), (0.60, -100, 0, 5),
                 (0.72, -170, 5, 0), (0.82, -100, 0, 0), (1.0, 0, 0, 0)],
        "speaking": [(0.02, 0.22)],
        "occlusion": [],
        "sway": 0.6,
    },
    # UbiPose-like (§3.6.1): a seated speaker who turns to a second person on the side and holds the profile
    # for seconds, fast turns back, a long hand-over-face occlusion, talking throughout; meant for
    # frames >= 300 (experiment headfusion_ubipose: 2 s profiles, ~1.8 s occlusion at 30 fps)
    "ubipose": {
        "keys": [(0.0, 0, 0, 0), (0.10, 0, 0, 0), (0.135, 80, 5, 0), (0.20, 86, 0, 4), (0.30, 84, 6, -3),
                 (0.335, 0, -5, 0), (0.38, -12, 10, 0), (0.46, 8, -6, 4), (0.54, -6, 4, -4), (0.62, 0, 0, 0),
                 (0.655, 84, -5, 0), (0.72, 88, 3, 3), (0.82, 86, 6, 0), (0.855, -35, 0, 0), (0.88, -30, 8, 0),
                 (0.92, 0, 0, 0), (1.0, 0, 0, 0)],
        "speaking": [(0.02, 0.98)],
        "occlusion": [(0.40, 0.60)],
        "sway": 0.5,
    },
    "fast": {
        "keys": [(0.0, 0, 0, 0), (0.10, 0, 0, 0), (0.14, 45, 0, 0), (0.18, -40, 10, 0), (0.22, 0, -25, 0),
                 (0.40, 0, 0, 0), (0.44, 30, 20, 10), (0.47, -35, -15, -10), (0.50, 0, 0, 0), (0.52, 0, 0, 0),
                 (0.58, 55, 0, 0), (0.61, 15, 0, 0), (0.64, -45, 10, 0), (0.68, 0, 0, 0), (0.88, 20, -20, 0),
                 (0.92, -20, 20, 0), (1.0, 0, 0, 0)],
        "speaking": [(0.50, 0.66)],
        "occlusion": [(0.28, 0.37), (0.72, 0.82)],
        "jumps": [(0.40, 0.44, 90.0), (0.86, 0.90, -80.0)],
        "sway": 1.5,
    },
}


def _smooth(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def make_trajectory(script: str, n: int, fps: float, rng: np.random.Generator, n_blendshapes: int = 6,
                    distance_mm: float = 950.0) -> Trajectory:
    """The ground-truth motion of one script (module docstring) over ``n`` frames."""
    if script not in SCRIPTS:
        raise ValueError(f"unknown script {script!r}; known: {sorted(SCRIPTS)}")
    s = SCRIPTS[script]
    keys = np.array(s["keys"], dtype=np.float64)
    amp = rng.uniform(0.85, 1.1, 3)
    fr = keys[:, 0] * (n - 1)
    ang = keys[:, 1:] * amp
    ang[0] = ang[1] = 0.0  # every script starts frontal: the tracker initialises there (§3.4.2)
    f = np.arange(n, dtype=np.float64)
    ypr = PchipInterpolator(fr, ang, axis=0)(f)
    ypr += rng.normal(0.0, 0.25, ypr.shape)  # tremor
    ypr[: int(0.1 * n)] = 0.0
    tt = f / fps
    sway = s.get("sway", 1.0)
    ph = rng.uniform(0, 2 * np.pi, 3)
    P = np.stack([35 * sway * np.sin(2 * np.pi * 0.11 * tt + ph[0]),
                  15 * sway * np.sin(2 * np.pi * 0.17 * tt + ph[1]) + 60.0,
                  distance_mm + 60 * sway * np.sin(2 * np.pi * 0.07 * tt + ph[2])], -1)
    for a, b, dx in s.get("jumps", []):
        P[:, 0] += dx * _smooth((f - a * (n - 1)) / max((b - a) * (n - 1), 1.0))
    P -= P[0] - [0.0, 60.0, distance_mm]
    R = euler_to_rotation_matrix(*np.radians(ypr).T)
    t = P - R @ NECK_PIVOT_HEAD
    jaw = np.zeros(n)
    expr = np.zeros((n, n_blendshapes))
    segs = []
    for a, b in s["speaking"]:
        i0, i1 = int(round(a * (n - 1))), int(round(b * (n - 1)))
        segs.append((i0, i1, "speaking"))
        k = np.arange(i0, i1 + 1)
        syl = np.clip(np.sin(2 * np.pi * rng.uniform(3.5, 5.0) * tt[k] + rng.uniform(0, 6.3)), 0, None) ** 1.5
        env = np.clip(np.sin(np.pi * (k - i0) / max(i1 - i0, 1)), 0.0, 1.0) ** 0.3
        jaw[k] = 0.22 * syl * env * rng.uniform(0.8, 1.2)
        if n_blendshapes >= 6:
            expr[k, 5] = 0.35 * syl * env  # surprise: lips open and round
            expr[k, 3] = 0.25 * (0.5 + 0.5 * np.sin(2 * np.pi * 0.5 * tt[k])) * env  # happiness: smile
    hand = np.zeros(n)
    for a, b in s["occlusion"]:
        i0, i1 = int(round(a * (n - 1))), int(round(b * (n - 1)))
        k = np.arange(n)
        ramp = 5.0
        hand = np.maximum(hand, np.minimum(_smooth((k - (i0 - ramp)) / ramp), _smooth(((i1 + ramp) - k) / ramp)))
        segs.append((i0, i1, "occlusion"))
    segs.sort()
    return Trajectory(R=R, t=t, jaw=jaw, expression=expr, hand=hand, body_yaw=np.radians(0.25 * ypr[:, 0]),
                      segments=segs)


def _wall(cam: Camera, z: float, rng: np.random.Generator) -> Mesh:
    gw, gh = 24, 18
    xs = np.linspace(-1.4, 1.4, gw) * z * cam.width / (2 * cam.fx)
    ys = np.linspace(-1.4, 1.4, gh) * z * cam.height / (2 * cam.fy)
    X, Y = np.meshgrid(xs, ys)
    V = np.stack([X.ravel(), Y.ravel(), np.full(X.size, z) + rng.normal(0, 3, X.size)], -1)
    F = []
    for i in range(gh - 1):
        for j in range(gw - 1):
            a, b, c, d = i * gw + j, i * gw + j + 1, (i + 1) * gw + j, (i + 1) * gw + j + 1
            F += [[a, c, b], [b, c, d]]
    base = rng.uniform(0.35, 0.75, 3)
    alb = np.clip(base + rng.normal(0, 0.08, (len(V), 3)), 0, 1)
    return Mesh(V, np.asarray(F, np.int64), alb, LABEL_WALL)


def _hand_mesh(rng: np.random.Generator):
    pV, pF = ellipsoid_mesh([0, 0, 0], [48, 62, 16], 12, 24)
    fV, fF = cylinder_mesh(np.array([0.0, -40.0, 10.0]), (32, 30), 320.0, 16)  # forearm, going down (-y)
    V = np.vstack([pV, fV])
    F = np.vstack([pF, fF + len(pV)])
    # built with y up; turned into camera axes (y down) at placement
    return V * [1, -1, 1], F[:, ::-1].copy()


def _torso_mesh():
    V, F = cylinder_mesh(np.array([0.0, -70.0, -20.0]), (190, 110), 650.0, 40)
    sV, sF = ellipsoid_mesh([0, -120, -20], [200, 70, 115], 10, 40)  # shoulders
    return np.vstack([V, sV]), np.vstack([F, sF + len(V)])


IDENTITIES = ("out_of_model", "in_model")


def split_script(script: str) -> tuple[str, str | None]:
    """``"speech@biwi01"`` -> ``("speech", "biwi01")``: a script run with a scanned head
    (:data:`nodgaze.synth.rgbd.identity.SCAN_HEADS`); plain ``"speech"`` -> ``("speech", None)``."""
    name, _, scan = str(script).partition("@")
    if name not in SCRIPTS:
        raise ValueError(f"unknown script {name!r}; known: {sorted(SCRIPTS)}")
    if scan and scan not in SCAN_HEADS:
        raise ValueError(f"unknown scanned head {scan!r} in script {script!r}; known: {sorted(SCAN_HEADS)}")
    return name, scan or None


def make_identity(cfg: RGBDSynthConfig, sfm, rng: np.random.Generator, shared_dir, scan: str | None = None) -> HeadModel:
    """The person of one sequence: a scanned head (``scan``), or an SFM sample that is out of the model
    (``cfg.identity = out_of_model``, the default) or exactly in it (``in_model``)."""
    if scan:
        return make_scan_head(scan, shared_dir, sfm, rng)
    if cfg.identity == "in_model":
        return make_head(sfm, rng, cfg.shape_std)
    if cfg.identity == "out_of_model":
        return make_head(sfm, rng, cfg.shape_std, deform_mm=cfg.deform_mm, asymmetry_mm=cfg.asymmetry_mm,
                         skull_bump_mm=cfg.skull_bump_mm)
    raise ValueError(f"data.identity: unknown identity {cfg.identity!r}; one of {', '.join(IDENTITIES)}")


def generate_sequence(out_dir: str | Path, script: str, cfg: RGBDSynthConfig, shared_dir: str | Path,
                      seq_seed: int, trajectory: Trajectory | None = None) -> Path:
    """Render one scripted sequence into ``out_dir`` (layout in the module docstring); returns ``out_dir``.
    ``trajectory``: a motion made elsewhere (``cfg.frames`` frames; e.g. the conversation of
    :mod:`nodgaze.synth.rgbd.conversation`) instead of the script's; ``script`` then only names it."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    (out / "rgb").mkdir(parents=True, exist_ok=True)
    (out / "depth").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seq_seed)
    sfm = load_sfm(str(Path(shared_dir) / "facemodel" / "sfm"))
    if trajectory is None:
        script, scan = split_script(script)
    else:  # the motion comes from elsewhere: the name only labels it (a scanned head may still be named)
        script, _, scan = str(script).partition("@")
        scan = scan or None
    head = make_identity(cfg, sfm, rng, shared_dir, scan)
    n = int(cfg.frames)
    traj = trajectory if trajectory is not None else make_trajectory(script, n, cfg.fps, rng, sfm.blendshapes.shape[0],
                                                                     cfg.distance_mm)
    scale = cfg.width / 640.0
    cam = Camera(cfg.focal * scale, cfg.focal * scale, (cfg.width - 1) / 2.0, (cfg.height - 1) / 2.0,
                 cfg.width, cfg.height)
    rays = cam.ray_dirs()
    wall = _wall(cam, rng.uniform(1900, 2600), rng)
    background = render([wall], cam, rays)[:4]
    hand_V, hand_F = _hand_mesh(rng)
    hand_alb = np.tile(head.face_albedo[head.landmarks68[30]] * 0.95, (len(hand_V), 1))
    torso_V, torso_F = _torso_mesh()
    torso_alb = np.tile(np.clip(rng.uniform(0.1, 0.8, 3), 0, 1), (len(torso_V), 1))
    hand_side = rng.choice([-1.0, 1.0])
    landmarks = np.full((n, 68, 2), np.nan, np.float32)
    write_opts = [cv2.IMWRITE_PNG_COMPRESSION, 1]
    # PNG encoding releases the GIL: one writer thread overlaps it with the next frame's rendering
    pool = ThreadPoolExecutor(max_workers=1)
    pending = []
    for i in range(n):
        R, t = traj.R[i], traj.t[i]
        fV = head.face_vertices(traj.expression[i], traj.jaw[i])
        tex = {"texture": head.texture, "tex_uv": head.tex_uv, "tex_weight": head.tex_weight}
        meshes = [Mesh(fV @ R.T + t, head.F, head.face_albedo, LABEL_FACE, **tex),
                  Mesh(head.skull_V @ R.T + t, head.skull_F, head.skull_albedo, LABEL_SKULL, **tex),
                  Mesh(head.neck_V @ R.T + t, head.neck_F, np.tile(head.skull_albedo[-1], (len(head.neck_V), 1)) * 0
                       + head.face_albedo[head.landmarks68[8]] * 0.9, LABEL_NECK)]
        pivot = R @ NECK_PIVOT_HEAD + t
        R_body = FRONTAL_R @ rot_y(-traj.body_yaw[i])
        meshes.append(Mesh(torso_V @ R_body.T + pivot, torso_F, torso_alb, LABEL_TORSO))
        if traj.hand[i] > 0.0:
            nose = R @ fV[head.landmarks68[30]] + t
            target = nose * (1.0 - 75.0 / np.linalg.norm(nose))
            start = target + np.array([hand_side * 120.0, 330.0, -40.0])
            pos = start + (target - start) * traj.hand[i]
            meshes.append(Mesh(hand_V + pos, hand_F, hand_alb, LABEL_HAND))
        rgb, depth, label, normal, scene = render(meshes, cam, rays, rng=rng, background=background)
        hair = (label == LABEL_SKULL) & (rgb.mean(-1) < 80)
        d = kinect_depth(depth, normal, rays, rng, hair, cfg.noise_scale, cfg.hole_scale)
        # landmarks: projected, NaN when hidden (self-occlusion, hand) or facing away
        L = fV[head.landmarks68] @ R.T + t
        nrm = vertex_normals(fV, head.F)[head.landmarks68] @ R.T
        facing = (nrm * L).sum(1) / np.linalg.norm(L, axis=1) < 0.05
        vis = point_visibility(scene, L) & facing
        uv = L[:, :2] / L[:, 2:3] * [cam.fx, cam.fy] + [cam.cx, cam.cy]
        inside = (uv[:, 0] >= 0) & (uv[:, 0] <= cam.width - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= cam.height - 1)
        landmarks[i] = np.where((vis & inside)[:, None], uv, np.nan)
        pending.append(pool.submit(cv2.imwrite, str(out / "rgb" / f"{i:06d}.png"),
                                   np.ascontiguousarray(rgb[:, :, ::-1]), write_opts))
        pending.append(pool.submit(cv2.imwrite, str(out / "depth" / f"{i:06d}.png"), d.astype(np.uint16), write_opts))
    pool.shutdown(wait=True)
    if not all(p.result() for p in pending):
        raise OSError(f"could not write the frames of {out}")
    name = out.name
    write_pose_csv(out / f"{name}.pose.csv", frame=np.arange(n), time_s=np.arange(n) / cfg.fps,
                   tracked=np.ones(n, bool), R=traj.R, t=traj.t)
    (out / "segments.csv").write_text("start_frame,end_frame,label\n"
                                      + "".join(f"{a},{b},{lab}\n" for a, b, lab in traj.segments))
    np.save(out / "landmarks_2d.npy", landmarks)
    # the person's neutral 3D landmarks in the head frame: the "3DMM fitted beforehand" of the IGT (§3.6.2)
    np.save(out / "landmarks_3d_head.npy", head.face_V[head.landmarks68])
    (out / "intrinsics.yaml").write_text(
        f"# pinhole intrinsics of the RGB camera; depth is registered to it\n"
        f"fx: {cam.fx}\nfy: {cam.fy}\ncx: {cam.cx}\ncy: {cam.cy}\nwidth: {cam.width}\nheight: {cam.height}\n"
        f"fps: {cfg.fps}\ndepth_registered: true\n")

    (out / "meta.json").write_text(json.dumps({
        "script": script, "seed": seq_seed, "config": asdict(cfg), "head": scan or f"sfm:{cfg.identity}",
        "shape_alpha": head.alpha.tolist(),
        # how far the neutral face is from the SFM's best reconstruction (0 for in_model; None for a scan)
        "sfm_fit_residual_mm": None if scan else sfm_fit_residual_mm(head.face_V, sfm.mean, sfm.basis)},
        indent=1))
    log.info("synthetic sequence %s: %d frames in %.1f s", name, n, time.perf_counter() - t0)
    return out


# modules (relative to src/nodgaze) whose code decides the generated sequences
CODE = ("synth/rgbd/generator.py", "synth/rgbd/head.py", "synth/rgbd/identity.py", "synth/rgbd/render.py",
        "geometry/__init__.py", "posedata/pose_csv.py")


def cache_entry(cache_dir: str | Path, cfg: RGBDSynthConfig, shared_dir: str | Path | None = None) -> CacheEntry:
    """The cache entry ``cache_dir/rgbd_synthetic/<key>/`` of the set ``cfg``: keyed by the configuration
    (identity kind included), the generator's code and, where a script uses a scanned head, that mesh
    file's SHA-256 (:mod:`nodgaze.core.cache`)."""
    prints = [code_fingerprint(*CODE)]
    scans = sorted({split_script(s)[1] for s in cfg.scripts} - {None})
    if scans and shared_dir is not None:
        for name in scans:
            files = [Path(shared_dir) / SCAN_HEADS[name]]
            if name in SCAN_PHOTOS:  # the photo that textures it, its pose and camera
                seq, stem = SCAN_PHOTOS[name]
                files += [Path(shared_dir) / seq / f for f in (f"{stem}_rgb.png", f"{stem}_pose.txt", "rgb.cal")]
            prints.append(f"{name}:" + ",".join(sha256_file(f) if f.is_file() else "missing" for f in files))
    return CacheEntry(cache_dir, "rgbd_synthetic", asdict(cfg), prints, key_length=12)


def ensure_synthetic_sequences(cache_dir: str | Path, shared_dir: str | Path,
                               cfg: RGBDSynthConfig | None = None) -> list[Path]:
    """Generate (once) and return the folders of the synthetic set ``cfg`` under
    ``cache_dir/rgbd_synthetic/<key>/<k>_<script>/`` (built in a staging folder and verified on reuse)."""
    cfg = cfg or RGBDSynthConfig()
    if cfg.identity not in IDENTITIES:
        raise ValueError(f"data.identity: unknown identity {cfg.identity!r}; one of {', '.join(IDENTITIES)}")
    entry = cache_entry(cache_dir, cfg, shared_dir)
    names = [f"{k:02d}_{str(script).replace('@', '_')}" for k, script in enumerate(cfg.scripts)]
    reason = entry.verify()
    if reason is not None:
        if reason != "no cache":
            log.warning("synthetic RGB-D cache %s rebuilt: %s", entry.folder, reason)
        with entry.build(sequences=names) as tmp:
            for k, (name, script) in enumerate(zip(names, cfg.scripts)):
                generate_sequence(tmp / name, script, cfg, shared_dir, seq_seed=cfg.seed * 1000 + k)
    return [entry.folder / name for name in names]
