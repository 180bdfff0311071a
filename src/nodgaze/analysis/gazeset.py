"""Eye crops made the way ``python analyze.py`` makes them, with gaze truth (docs/analysis.md, "The
analysis gaze model").

The shipped gaze model was first trained on the renderer's own 36x60 crops: eyes ~30 px wide, drawn by a
camera looking at the eyeball centre. In a recording the eye is ~20 px wide at a Kinect's distance, drawn
into the frame, blurred and noisy, and the analysis crop is *resampled* from it through the
data-normalisation warp (:func:`nodgaze.analysis.eyemodel.normalized_crop`) at eye corners that come from
the tracked head, not from the person. :func:`make_analysis_eye_set` makes exactly those crops:

1. a person of the renderer's ``synthetic`` domain (:func:`nodgaze.synth.eyeimages.sampling.draw_subjects`,
   one seed per person: ``seed + i``; the embedded conversations' persons are seeds 1 and 3, kept out by
   ``seed >= 100``), an eye-corner geometry from the SFM mean face's iBUG corners, scaled and displaced
   per person (an identity's eyes are not the mean's);
2. a head pose (yaw / pitch / roll ranges) at a distance and focal length of a webcam or Kinect
   (``distance_mm``, ``focal_px``: eyes 12-30 px wide), an eye-in-head gaze inside ``gaze_range_deg``;
3. the eye rendered and composited into a skin-coloured frame exactly as the embedded conversation does
   (:class:`nodgaze.synth.rgbd.conversation._EyeCompositor`: a render of the virtual camera at the eyeball
   centre, warped into the frame, feathered);
4. sensor effects of a colour camera (optical blur, noise, sometimes JPEG);
5. the analysis crop with *tracking errors*: corners displaced by ``corner_noise_mm`` (head frame) and the
   head rotated by ``rotation_noise_deg`` before the eyeball centre and the normalisation are computed —
   as the tracked 3DMM's corners and pose are (docs/analysis.md, "Measured": 3-5 px, ~2° pitch); the
   gaze label is the true visual axis in that (estimated) normalised camera, the right eye mirrored.

The result is a :class:`nodgaze.core.GazeSamples` (no landmarks: the composite has none in crop pixels),
cached under ``data/cache/analysis_eye_set/<key>/`` (:mod:`nodgaze.core.cache`).
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
import logging
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path
from typing import Tuple

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from nodgaze.analysis.eyemodel import normalized_crop

from nodgaze.core.cache import CacheEntry, code_fingerprint

from nodgaze.core.errors import ConfigError

from nodgaze.core.paths import default_cache_dir, resolve_shared_dir

from nodgaze.core.samples import GazeSamples

from nodgaze.eyes.head import EYES, MIRROR, eye_corners_head, eye_in_head_to_head_vector

from nodgaze.geometry import FRONTAL_R, vector_to_pitchyaw

from nodgaze.headpose.facemodel import load_face_model

from nodgaze.synth.eyeimages.cache import CODE as EYES_CODE

from nodgaze.synth.eyeimages.placement import eyeball_centres_head

from nodgaze.synth.rgbd.conversation import _EyeCompositor

from nodgaze.synth.rgbd.generator import CODE as RGBD_CODE
from nodgaze.synth.rgbd.generator import LABEL_FACE, LABEL_SKULL, RGBDSynthConfig, make_identity

from nodgaze.synth.rgbd.head import load_sfm

from nodgaze.synth.rgbd.render import Camera, Mesh, render

log = logging.getLogger(__name__)

__all__ = ["AnalysisEyeSetConfig", "make_analysis_eye_set", "render_analysis_eyes"]

CANVAS_HW = (120, 160)  # the frame region around the eye that is rendered (the rest of a frame is unused)
CONTEXTS = ("face", "flat")  # AnalysisEyeSetConfig.context


@dataclass
class AnalysisEyeSetConfig:
    """What an analysis-like eye set is made of (its cache key is a hash of this)."""

    num_subjects: int = 48
    samples_per_subject: int = 160  # eye images per person (both eyes, alternately)
    seed: int = 100  # person i is draw_subjects(1, seed + i, "synthetic")[0]; seeds < 100 are the conversations'
    distance_mm: Tuple[float, float] = (400.0, 900.0)
    focal_px: Tuple[float, float] = (500.0, 620.0)  # 640x480 webcam / Kinect v1 (525)
    head_yaw_deg: float = 40.0  # uniform in +-, about the direction to the camera
    head_pitch_deg: float = 25.0
    head_roll_deg: float = 12.0
    gaze_range_deg: Tuple[float, float] = (25.0, 35.0)  # |eye-in-head pitch|, |yaw| (the conversation's range)
    corner_noise_mm: float = 1.5  # per-corner tracking error (head frame, sd per axis)
    rotation_noise_deg: float = 1.5  # head-rotation tracking error (sd per axis)
    shape_scale: Tuple[float, float] = (0.92, 1.08)  # the person's eye-corner geometry vs the mean face's
    shape_noise_mm: float = 1.0  # per-person corner displacement (sd per axis)
    blur_sigma_px: Tuple[float, float] = (0.0, 0.8)  # optical blur of the camera
    noise_sigma: Tuple[float, float] = (0.0, 4.0)  # grey levels
    jpeg_p: float = 0.3  # share of frames JPEG-compressed (quality 60-95)
    # what the eye is composited into: "face" = a rendered RGB-D head of the person (nodgaze.synth.rgbd: brow,
    # lid shading, nose side inside the crop, as in a recording); "flat" = a skin-coloured patch (the set of
    # model 2026.12.3)
    context: str = "face"
    version: int = 1  # bump when what this module writes changes


def _rot(axis: int, a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    R = np.eye(3)
    i, j = [(1, 2), (0, 2), (0, 1)][axis]
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def _small_rotation(rng, sd_deg: float) -> np.ndarray:
    return Rotation.from_rotvec(np.radians(rng.normal(0.0, sd_deg, 3))).as_matrix()


def _mean_landmarks(shared_dir: str) -> np.ndarray:
    fm = load_face_model(shared_dir)
    return fm.landmarks_68(fm.mean)


def _sensor(rgb: np.ndarray, rng, cfg: AnalysisEyeSetConfig) -> np.ndarray:
    img = rgb.astype(np.float32)
    s = rng.uniform(*cfg.blur_sigma_px)
    if s > 0.05:
        img = cv2.GaussianBlur(img, (0, 0), s)
    img = img + rng.normal(0.0, rng.uniform(*cfg.noise_sigma), img.shape)
    img = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    if rng.random() < cfg.jpeg_p:
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(60, 96))])
        img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    return img


@lru_cache(maxsize=2)
def _sfm(shared_dir: str):
    return load_sfm(str(Path(shared_dir) / "facemodel" / "sfm"))


def _face_canvas(head, K: np.ndarray, R: np.ndarray, t: np.ndarray, rng) -> np.ndarray:
    """The ``CANVAS_HW`` region of a frame showing ``head`` at pose ``R, t`` through ``K``, rendered by the
    RGB-D generator's renderer (:func:`nodgaze.synth.rgbd.render.render`: face and skull/hair, Lambert +
    ambient + camera fill; the light's direction and the ambient level drawn around the generator's
    defaults, an expression drawn from the SFM blendshapes); a plain wall where no head is hit."""
    expr = np.zeros(head.blendshapes.shape[0])
    expr[:] = rng.normal(0.0, 0.15, len(expr)) * (rng.random() < 0.5)
    fV = head.face_vertices(expr)
    meshes = [Mesh(fV @ R.T + t, head.F, head.face_albedo, LABEL_FACE),
              Mesh(head.skull_V @ R.T + t, head.skull_F, head.skull_albedo, LABEL_SKULL)]
    cam = Camera(float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]), CANVAS_HW[1], CANVAS_HW[0])
    light = np.array([-0.3, -0.5, -0.8]) + rng.normal(0.0, 0.3, 3)
    rgb, _, label, _, _ = render(meshes, cam, light_dir=light, ambient=float(rng.uniform(0.25, 0.45)))
    rgb[label < 0] = np.clip(rng.uniform(40, 200) * rng.uniform(0.85, 1.15, 3), 0, 255).astype(np.uint8)
    return rgb


def render_analysis_eyes(cfg: AnalysisEyeSetConfig, shared_dir: str, subject_index: int) -> dict:
    """The ``samples_per_subject`` crops of person ``subject_index`` (module docstring): ``images``
    ``(n, 36, 60)`` uint8, ``gaze`` / ``head`` ``(n, 2)`` rad in the (mirrored) normalised camera, ``eye``
    ``(n,)`` (0 right, 1 left), ``eye_width_px`` ``(n,)``."""
    seed = int(cfg.seed) + int(subject_index)
    if cfg.context not in CONTEXTS:
        raise ConfigError("data.source.context", f"unknown context {cfg.context!r}; one of {', '.join(CONTEXTS)}")
    rng = np.random.default_rng([seed, 23])
    face = None
    if cfg.context == "face":
        # the person's own head (an out-of-model SFM identity, as the embedded conversation's, from its own
        # random stream): its eye corners are where the eyes go, its face is what surrounds them
        face = make_identity(RGBDSynthConfig(), _sfm(shared_dir), np.random.default_rng([seed, 29]), shared_dir)
        lm = face.face_V[face.landmarks68].astype(np.float64)
    else:
        lm = _mean_landmarks(shared_dir).copy()
        ok = np.isfinite(lm).all(1)
        centroid = lm[ok].mean(0)
        lm[ok] = centroid + (lm[ok] - centroid) * rng.uniform(*cfg.shape_scale)
        lm[[36, 39, 42, 45]] += rng.normal(0.0, cfg.shape_noise_mm, (4, 3))
    comp = _EyeCompositor(shared_dir, seed, lm)
    lim = np.radians(np.asarray(cfg.gaze_range_deg, float))
    images, gaze, head, eyes, widths = [], [], [], [], []
    tries = 0
    while len(images) < cfg.samples_per_subject and tries < 4 * cfg.samples_per_subject:
        tries += 1
        k = len(images) % 2
        mirrored = EYES[k][3]
        # head pose: facing the camera, then yaw / pitch / roll about the head (an upright FRONTAL_R face)
        R = FRONTAL_R @ _rot(1, np.radians(rng.uniform(-1, 1) * cfg.head_yaw_deg)) \
            @ _rot(0, np.radians(rng.uniform(-1, 1) * cfg.head_pitch_deg)) @ _rot(2, np.radians(rng.uniform(-1, 1) * cfg.head_roll_deg))
        d = rng.uniform(*cfg.distance_mm)
        t = np.array([rng.uniform(-0.25, 0.25) * d, rng.uniform(-0.2, 0.2) * d, d])
        f = rng.uniform(*cfg.focal_px)
        E = R @ comp.centres_head[k] + t
        # the principal point puts this eye in the middle of the rendered region (the eye keeps its ray)
        K = np.array([[f, 0.0, CANVAS_HW[1] / 2 - f * E[0] / E[2]], [0.0, f, CANVAS_HW[0] / 2 - f * E[1] / E[2]],
                      [0.0, 0.0, 1.0]])
        py = rng.uniform(-lim, lim)
        if face is not None:
            rgb = _face_canvas(face, K, R, t, rng)
        else:
            skin = rng.uniform(0.35, 0.85) * np.array([1.0, rng.uniform(0.7, 0.85), rng.uniform(0.55, 0.75)]) * 255
            yy, xx = np.mgrid[:CANVAS_HW[0], :CANVAS_HW[1]] / np.array(CANVAS_HW)[:, None, None]
            grad = 1.0 + rng.uniform(-0.15, 0.15) * (xx - 0.5) + rng.uniform(-0.15, 0.15) * (yy - 0.5)
            rgb = np.clip(skin[None, None, :] * grad[..., None], 0, 255).astype(np.uint8)
        if not comp.composite(rgb, K, R, t, k, py):
            continue
        rgb = _sensor(rgb, rng, cfg)
        # the analysis's view of it: tracked corners and rotation, with their errors
        R_est = R @ _small_rotation(rng, cfg.rotation_noise_deg)
        lm_est = lm.copy()
        lm_est[[36, 39, 42, 45]] += rng.normal(0.0, cfg.corner_noise_mm, (4, 3))
        t_est = t + (R @ lm[[36, 39, 42, 45]].mean(0) + t) - (R_est @ lm[[36, 39, 42, 45]].mean(0) + t)
        centre = eyeball_centres_head(lm_est, shared_dir)[k] @ R_est.T + t_est
        corners = eye_corners_head(lm_est)[k] @ R_est.T + t_est
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        nc = normalized_crop(gray, K, R_est, centre, corners, mirrored)
        if nc is None:
            continue
        g = nc.R_norm @ (R @ eye_in_head_to_head_vector(py))
        if mirrored:
            g = MIRROR @ g
        images.append(nc.crop)
        gaze.append(vector_to_pitchyaw(g))
        head.append(nc.head)
        eyes.append(k)
        c2 = comp.corners_head[k] @ R.T + t
        uv = c2 @ K.T
        uv = uv[:, :2] / uv[:, 2:]
        widths.append(float(np.linalg.norm(uv[0] - uv[1])))
    return {"images": np.stack(images), "gaze": np.asarray(gaze, np.float32), "head": np.asarray(head, np.float32),
            "eye": np.asarray(eyes, np.int8), "eye_width_px": np.asarray(widths, np.float32)}


def _one(args):
    cfg, shared_dir, i = args
    return render_analysis_eyes(cfg, shared_dir, i)


def _code() -> tuple[str, ...]:
    return ("analysis/gazeset.py", "synth/rgbd/conversation.py", "analysis/eyemodel.py", "eyes/head.py", "synth/eyeimages/placement.py", "data/normalize.py",
            "eyes/crop.py", *EYES_CODE, *RGBD_CODE)


def make_analysis_eye_set(cfg: AnalysisEyeSetConfig, shared_dir: str | Path, cache_dir: str | Path,
                          workers: int = 1):
    """The cached :class:`~nodgaze.core.GazeSamples` of ``cfg`` (module docstring) and its ``eye`` /
    ``eye_width_px`` arrays."""
    entry = CacheEntry(cache_dir, "analysis_eye_set", asdict(cfg), [code_fingerprint(*_code())], key_length=12)
    reason = entry.verify()
    if reason is not None:
        if reason != "no cache":
            log.warning("analysis eye set %s rebuilt: %s", entry.folder, reason)
        log.info("rendering %d x %d analysis-like eye crops into %s", cfg.num_subjects, cfg.samples_per_subject,
                 entry.folder)
        jobs = [(cfg, str(shared_dir), i) for i in range(cfg.num_subjects)]
        if workers > 1:
            with ProcessPoolExecutor(workers) as ex:
                parts = list(ex.map(_one, jobs))
        else:
            parts = [_one(j) for j in jobs]
        with entry.build() as tmp:
            arrays = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
            arrays["subject"] = np.concatenate([np.full(len(p["images"]), i, np.int32) for i, p in enumerate(parts)])
            np.savez(tmp / "set.npz", **arrays)
    z = np.load(entry.folder / "set.npz")
    n = len(z["images"])
    samples = GazeSamples(images=z["images"], gaze=z["gaze"], head=z["head"], subject=z["subject"],
                          landmarks=np.full((n, 17, 2), np.nan, np.float32), has_gaze=np.ones(n, bool),
                          has_landmarks=np.zeros(n, bool),
                          subject_names=[f"analysis{cfg.seed + i}" for i in range(cfg.num_subjects)])
    return samples, z["eye"], z["eye_width_px"]


def analysis_eye_samples(num_subjects: int = 48, samples_per_subject: int = 160, seed: int = 100,
                         distance_mm: Tuple[float, float] = (400.0, 900.0), corner_noise_mm: float = 1.5,
                         rotation_noise_deg: float = 1.5, context: str = "face", shared_dir: str | None = None,
                         cache_dir: str | None = None, workers: int = 1):
    """The data source of ``data=analysis_eyes`` (a :class:`~nodgaze.data.GazeDataModule` ``source``):
    :func:`make_analysis_eye_set` as :class:`~nodgaze.core.GazeSamples`."""
    cfg = AnalysisEyeSetConfig(num_subjects=int(num_subjects), samples_per_subject=int(samples_per_subject),
                               seed=int(seed), distance_mm=tuple(float(v) for v in distance_mm),
                               corner_noise_mm=float(corner_noise_mm), rotation_noise_deg=float(rotation_noise_deg),
                               context=str(context))
    samples, _, _ = make_analysis_eye_set(cfg, str(resolve_shared_dir(shared_dir)),
                                                cache_dir if cache_dir is not None else default_cache_dir(),
                                                workers=int(workers))
    samples.meta.update({"source": "analysis_eye_set", "domain": "synthetic"})
    return samples
