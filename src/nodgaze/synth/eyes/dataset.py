"""Synthetic eye datasets: domains, subjects, groups, parallel rendering and the on-disk cache.

Thesis §5.3 (UnityEyes samples), §5.6.3 (systematic label bias that CLGM's correction removes),
§1.2.3 (person-specific kappa), §5.6.4 (random crops), §6.4.1 (groups of aligned samples).

What is drawn (all angles uniform unless said otherwise)
    - Gaze: the *visual axis* relative to the head, pitch in ``±gaze_range_deg[0]``, yaw in
      ``±gaze_range_deg[1]``. The rendered eyeball follows the *optical axis* = visual - kappa.
    - Head pose: the camera on a sphere around the eyeball centre, head pitch in ``±head_range_deg[0]``,
      yaw in ``±head_range_deg[1]``, no roll. Labels (gaze and head) are in that camera's frame (SPEC §1).
    - Person: 20 shape coefficients ``mean + N(0, 1) * std`` (clipped at 3 std), one of the 20 skin and
      5 iris textures, iris size ``U(0.9, 1.05)``, pupil/iris radius ``U(0.25, 0.5)``, skin tint, lash
      darkness ``U(0.3, 0.7)``.
    - Lighting: direction towards the light at elevation ``U(-5°, 40°)``, azimuth ``U(-60°, 60°)`` about
      the face direction (head-fixed), intensity ``U(0.35, 0.85)``, ambient ``U(0.35, 0.7)``.

Domains
    ``synthetic``: a new person and lighting per sample, no kappa, labels = the rendered visual axis,
    no sensor effects unless asked; subject = -1.
    ``real_like``: ``num_subjects`` subjects, each with a fixed person (shape, textures, iris size, tint)
    and lighting style (per-sample jitter: light direction ±10°, intensity x U(0.9, 1.1), pupil ±0.05), a
    kappa offset (visual - optical axis) with pitch and yaw each ``U(-2°, 2°)``, and a per-subject linear
    label bias ``label = a * true + b`` on the camera-frame pitch and yaw separately, ``a ~ U(0.9, 1.1)``,
    ``b ~ U(-3°, 3°)``. ``gaze`` holds the biased labels; the unbiased visual axis (``gaze_true``), the
    optical axis, kappa and the bias are kept in the extras. Default sensor effects: blur sigma
    ``U(0, 0.8)`` px, noise std ``U(1, 4)`` grey levels, JPEG quality ``U(60, 95)``, gamma ``U(0.8, 1.25)``
    (override any with keyword arguments, e.g. ``equalize=True``; pass ``blur_sigma=None`` to disable).

Determinism and parallelism
    Every per-sample parameter and a per-sample effects seed are drawn in the parent process from
    ``numpy.random.default_rng(seed)`` streams, then chunks are rendered by a process pool; the result
    does not depend on ``num_workers``.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.samples import GazeSamples

from nodgaze.core.paths import default_cache_dir as _default_cache_dir
from nodgaze.synth.eyes.assets import IRIS_NAMES, SKIN_NAMES, load_assets, resolve_shared_dir
from nodgaze.eyes.crop import sample_crop_jitter
from nodgaze.synth.eyes.effects import apply_effects, check_effects
from nodgaze.eyes.eyeball import optical_axis_pitchyaw
from nodgaze.eyes.layout import NUM_CARUNCLE, NUM_LIMBUS, NUM_MARGIN
from nodgaze.synth.eyes.render import EyeParams, EyeRenderer
from nodgaze.eyes.segmentation import segmentation_from_landmarks

__all__ = ["DOMAINS", "DEFAULT_EFFECTS", "Subject", "EyeSampleSet", "render_samples", "make_gaze_set",
           "default_cache_dir", "draw_subjects"]

DOMAINS = ("synthetic", "real_like")
DEFAULT_EFFECTS = {
    "synthetic": {},
    "real_like": {"blur_sigma": (0.0, 0.8), "noise_std": (1.0, 4.0), "jpeg_quality": (60.0, 95.0),
                  "gamma": (0.8, 1.25)},
}
CACHE_VERSION = "eyes-v2"
CHUNK = 128
RENDER_BATCH = 32
NUM_LM = NUM_MARGIN + NUM_CARUNCLE + NUM_LIMBUS


@dataclass
class Subject:
    """A person's fixed appearance, lighting style and label biases (angles in radians)."""

    shape: np.ndarray
    skin: str
    iris: str
    iris_size: float
    pupil_size: float
    skin_gain: np.ndarray
    light_elev: float
    light_azim: float
    light_intensity: float
    ambient: float
    lash: float = 0.5
    kappa: np.ndarray = field(default_factory=lambda: np.zeros(2))       # visual - optical (pitch, yaw)
    bias_slope: np.ndarray = field(default_factory=lambda: np.ones(2))   # label = slope * true + offset
    bias_offset: np.ndarray = field(default_factory=lambda: np.zeros(2))


@dataclass
class EyeSampleSet:
    """A rendered set: the :class:`GazeSamples` contract plus the richer per-sample arrays.

    landmarks55 ``(N, 55, 2)`` output pixels (16 margin, 7 caruncle, 32 limbus); iris_center ``(N, 2)``;
    landmarks3d ``(N, 55, 3)`` and iris_center3d ``(N, 3)`` camera mm; full_landmarks55 ``(N, 55, 2)`` in
    the 640x480 virtual image; gaze_true (unbiased visual axis) and gaze_optical ``(N, 2)`` camera-frame
    pitch/yaw; eye_pitchyaw ``(N, 2)`` visual axis relative to the head; R_cam_head ``(N, 3, 3)``;
    group ``(N,)`` (-1 outside groups mode); kappa / bias_slope / bias_offset ``(S, 2)`` per subject.
    """

    samples: GazeSamples
    arrays: dict

    def __getattr__(self, name):
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def segmentation(self, index=None) -> np.ndarray:
        """Segmentation maps ``(N, H, W)`` uint8 (0 skin, 1 sclera, 2 iris+pupil) from the landmarks."""
        lm = self.arrays["landmarks55"] if index is None else self.arrays["landmarks55"][index]
        lm = lm.reshape(-1, NUM_LM, 2)
        h, w = self.samples.image_shape
        return np.stack([segmentation_from_landmarks(x, (h, w)) for x in lm])


def default_cache_dir() -> Path:
    """``<repo>/data/cache/synth_eyes`` (conf/paths: ``cache_dir`` = ``data/cache``)."""
    return _default_cache_dir("synth_eyes")


def _draw_person(rng: np.random.Generator, assets) -> dict:
    z = np.clip(rng.standard_normal(len(assets.coeff_std)), -3.0, 3.0)
    return dict(shape=assets.coeff_mean + z * assets.coeff_std,
                skin=SKIN_NAMES[int(rng.integers(len(SKIN_NAMES)))],
                iris=IRIS_NAMES[int(rng.integers(len(IRIS_NAMES)))],
                iris_size=float(rng.uniform(0.9, 1.05)), pupil_size=float(rng.uniform(0.25, 0.5)),
                skin_gain=rng.uniform(0.85, 1.15) * rng.uniform(0.95, 1.05, 3),
                light_elev=float(np.radians(rng.uniform(-5.0, 40.0))),
                light_azim=float(np.radians(rng.uniform(-60.0, 60.0))),
                light_intensity=float(rng.uniform(0.35, 0.85)), ambient=float(rng.uniform(0.35, 0.7)),
                lash=float(rng.uniform(0.3, 0.7)))


def draw_subjects(num_subjects: int, seed: int, domain: str, assets=None) -> list[Subject]:
    """The subjects of a ``real_like`` set (module docstring); deterministic from ``seed``."""
    assets = assets if assets is not None else load_assets()
    rng = np.random.default_rng([int(seed), 1])
    out = []
    for _ in range(int(num_subjects)):
        s = Subject(**_draw_person(rng, assets))
        if domain == "real_like":
            s.kappa = np.radians(rng.uniform(-2.0, 2.0, 2))
            s.bias_slope = rng.uniform(0.9, 1.1, 2)
            s.bias_offset = np.radians(rng.uniform(-3.0, 3.0, 2))
        out.append(s)
    return out


def _light_dir(elev: float, azim: float) -> np.ndarray:
    """Unit vector towards the light in the asset frame (face direction = -y, up = +z)."""
    return np.array([np.sin(azim) * np.cos(elev), -np.cos(azim) * np.cos(elev), np.sin(elev)])


def _camera_pitchyaw(R_cam_head: np.ndarray, eye_pitchyaw: np.ndarray) -> np.ndarray:
    """Camera-frame pitch/yaw of an eye-in-head direction (eyeball rotation convention of render.py)."""
    return optical_axis_pitchyaw(R_cam_head, eye_pitchyaw)


def _plan(domain, num_samples, num_subjects, samples_per_subject, gaze_range, head_range, seed, groups,
          crop_jitter, assets):
    """All per-sample parameters, drawn in the parent (independent of the worker count)."""
    from nodgaze.geometry import euler_to_rotation_matrix

    rng = np.random.default_rng([int(seed), 2])
    if domain == "real_like":
        subjects = draw_subjects(num_subjects, seed, domain, assets)
        subj = np.repeat(np.arange(num_subjects), samples_per_subject)
    else:
        subjects = []
        subj = np.full(num_samples, -1, dtype=np.int64)
    n = len(subj)
    gp, gy = np.radians(gaze_range)
    hp, hy = np.radians(head_range)
    visual = np.stack([rng.uniform(-gp, gp, n), rng.uniform(-gy, gy, n)], axis=1)
    head = np.stack([rng.uniform(-hp, hp, n), rng.uniform(-hy, hy, n)], axis=1)
    group = np.full(n, -1, dtype=np.int64)
    if groups:
        k = int(groups)
        group = np.arange(n) // k
        head = head[group * k]  # one head pose per group
    jit = np.zeros((n, 3))
    if crop_jitter is not None:
        c, s = (crop_jitter, crop_jitter) if np.isscalar(crop_jitter) else crop_jitter
        jit = sample_crop_jitter(rng, float(c), float(s), size=n)
        if groups:
            jit = jit[group * int(groups)]
    effect_seeds = rng.integers(0, 2**63 - 1, n)
    params, kappa = [], np.zeros((n, 2))
    base: dict = {}
    for i in range(n):
        first_of_group = not groups or i % int(groups) == 0  # a §6.4.1 group keeps its first draw
        if domain == "real_like":
            if first_of_group:
                s = subjects[subj[i]]
                base = dict(shape=s.shape, skin=s.skin, iris=s.iris, iris_size=s.iris_size,
                            pupil_size=float(np.clip(s.pupil_size + rng.uniform(-0.05, 0.05), 0.2, 0.55)),
                            skin_gain=s.skin_gain,
                            light_elev=s.light_elev + np.radians(rng.uniform(-10, 10)),
                            light_azim=s.light_azim + np.radians(rng.uniform(-10, 10)),
                            light_intensity=s.light_intensity * rng.uniform(0.9, 1.1), ambient=s.ambient,
                            lash=s.lash)
            kappa[i] = subjects[subj[i]].kappa
        else:
            if first_of_group:
                base = _draw_person(rng, assets)
        params.append(EyeParams(shape=base["shape"], skin=base["skin"], iris=base["iris"],
                                iris_size=base["iris_size"], pupil_size=base["pupil_size"],
                                eye_pitchyaw=visual[i] - kappa[i], head_pitchyaw=head[i],
                                light_dir=_light_dir(base["light_elev"], base["light_azim"]),
                                light_intensity=base["light_intensity"], ambient=base["ambient"], lash=base["lash"],
                                skin_gain=np.asarray(base["skin_gain"]), crop_jitter=jit[i]))
    R = euler_to_rotation_matrix(head[:, 1], head[:, 0], 0.0)
    gaze_true = _camera_pitchyaw(R, visual)
    gaze_optical = _camera_pitchyaw(R, visual - kappa)
    labels = gaze_true.copy()
    if domain == "real_like":
        slope = np.stack([s.bias_slope for s in subjects])[subj]
        offset = np.stack([s.bias_offset for s in subjects])[subj]
        labels = slope * gaze_true + offset
    return dict(params=params, subjects=subjects, subject=subj, visual=visual, head=head, group=group,
                R=R, gaze_true=gaze_true, gaze_optical=gaze_optical, labels=labels, effect_seeds=effect_seeds)


_WORKER: dict = {}


def _worker_init(shared_dir, height, width, supersample, eye_width_frac, antialias, pool=False):
    if pool:
        # One process per core: library thread pools would only oversubscribe the cores.
        import cv2
        from threadpoolctl import threadpool_limits

        cv2.setNumThreads(1)
        threadpool_limits(1)
    _WORKER["renderer"] = EyeRenderer(shared_dir, height, width, supersample, eye_width_frac, antialias=antialias)


def _render_chunk(job):
    params, seeds, groups_box, color, effects, images = job
    r: EyeRenderer = _WORKER["renderer"]
    n = len(params)
    h, w = r.height, r.width
    out_img = np.zeros((n, h, w, 3) if color else (n, h, w), np.uint8) if images else None
    lm = np.zeros((n, NUM_LM, 2), np.float32)
    iris = np.zeros((n, 2), np.float32)
    lm3 = np.zeros((n, NUM_LM, 3), np.float32)
    iris3 = np.zeros((n, 3), np.float32)
    full = np.zeros((n, NUM_LM, 2), np.float32)
    import cv2

    geoms, boxes = [], []
    for i, p in enumerate(params):
        g = r.geometry(p)
        box = groups_box[i] if groups_box is not None else r.crop_box(g.full_landmarks_2d, p.crop_jitter)
        scale = np.array([w / box[2], h / box[3]])
        lm[i] = (g.full_landmarks_2d - box[:2]) * scale
        iris[i] = (g.full_iris_center_2d - box[:2]) * scale
        lm3[i] = g.landmarks_3d
        iris3[i] = g.landmarks_3d[NUM_MARGIN + NUM_CARUNCLE:].mean(axis=0)
        full[i] = g.full_landmarks_2d
        geoms.append(g)
        boxes.append(box)
    if images:
        # Batches of a fixed size inside a fixed-size chunk: the pixels never depend on the worker count.
        for s in range(0, n, RENDER_BATCH):
            sl = slice(s, s + RENDER_BATCH)
            for j, img in enumerate(r.render_batch(params[sl], geoms[sl], boxes[sl]), start=s):
                if not color:
                    img = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
                out_img[j] = apply_effects(img, effects, np.random.default_rng(int(seeds[j])))
    return out_img, lm, iris, lm3, iris3, full


def _group_boxes(plan, renderer, groups):
    """One crop per group, from the landmarks at the group's neutral gaze (aligned pairs, §6.4.1)."""
    boxes = np.zeros((len(plan["params"]), 4))
    k = int(groups)
    for start in range(0, len(boxes), k):
        p = plan["params"][start]
        neutral = EyeParams(**{**_fields(p), "eye_pitchyaw": np.zeros(2)})
        g = renderer.geometry(neutral)
        boxes[start:start + k] = renderer.crop_box(g.full_landmarks_2d, p.crop_jitter)
    return boxes


def _fields(p: EyeParams) -> dict:
    """The fields of ``p`` as a dict (no deep copy, unlike dataclasses.asdict)."""
    return {f: getattr(p, f) for f in p.__dataclass_fields__}


def _code_fingerprint() -> str:
    """Hash of the modules that decide the pixels and labels: a code change never serves stale caches."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in ("assets.py", "render.py", "dataset.py", "effects.py", "../../eyes/crop.py",
                 "../../eyes/eyeball.py", "../../eyes/layout.py"):
        h.update((here / name).resolve().read_bytes())
    return h.hexdigest()[:12]


def _hash(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:20]


def render_samples(num_samples: int | None = None, domain: str = "real_like", num_subjects: int = 12,
                   samples_per_subject: int = 300, height: int = 36, width: int = 60,
                   gaze_range_deg=(30.0, 40.0), head_range_deg=(20.0, 30.0), seed: int = 0,
                   groups: int | None = None, cache_dir=None, cache: bool = True, color: bool = False,
                   num_workers: int | None = None, crop_jitter=None, supersample: int = 2,
                   eye_width_frac: float = 0.5, images: bool = True, shared_dir=None,
                   antialias: str = "adaptive", **effects) -> EyeSampleSet:
    """Render a synthetic eye set with everything per sample (module docstring; thesis §5.3, §6.4.1).

    ``num_samples`` is used by ``synthetic`` (default ``num_subjects * samples_per_subject``); ``real_like``
    renders ``samples_per_subject`` per subject. ``groups=K``: consecutive runs of K samples share person,
    lighting, head pose and crop and differ in gaze (thesis §6.4.1). ``crop_jitter``: None (fixed crop) or
    ``(center, scale)`` amplitudes (thesis §5.6.4). ``images=False`` skips the pixels (landmarks and
    labels only). ``antialias``: ``adaptive`` (default) or ``uniform`` supersampling (:class:`EyeRenderer`). ``effects``: sensor effects (:mod:`nodgaze.synth.eyes.effects`) over the domain defaults.
    """
    try:
        gaze_range_deg = tuple(float(v) for v in gaze_range_deg)
        head_range_deg = tuple(float(v) for v in head_range_deg)
    except (TypeError, ValueError):
        raise ConfigError("eyes.gaze_range_deg", "gaze/head ranges must be pairs of numbers (degrees)") from None
    if antialias not in ("adaptive", "uniform"):
        raise ConfigError("eyes.antialias", f"must be 'adaptive' or 'uniform', got {antialias!r}")
    if domain not in DOMAINS:
        raise ConfigError("eyes.domain", f"must be one of {DOMAINS}, got {domain!r}")
    if int(height) < 4 or int(width) < 4:
        raise ConfigError("eyes.height", f"image size must be at least 4x4, got {height}x{width}")
    if domain == "real_like" and (int(num_subjects) < 1 or int(samples_per_subject) < 1):
        raise ConfigError("eyes.num_subjects", "real_like needs num_subjects >= 1 and samples_per_subject >= 1")
    n_total = int(num_subjects) * int(samples_per_subject) if (domain == "real_like" or num_samples is None) \
        else int(num_samples)
    if n_total < 1:
        raise ConfigError("eyes.num_samples", "must be >= 1")
    if groups is not None and (int(groups) < 1 or n_total % int(groups) or (
            domain == "real_like" and int(samples_per_subject) % int(groups))):
        raise ConfigError("eyes.groups", f"group size {groups} must divide the samples per subject / total")
    for key, rng_ in (("gaze_range_deg", gaze_range_deg), ("head_range_deg", head_range_deg)):
        if len(tuple(rng_)) != 2 or not all(0 <= float(v) <= 89 for v in rng_):
            raise ConfigError(f"eyes.{key}", f"must be (max |pitch|, max |yaw|) in degrees within 0..89, got {rng_}")
    eff = check_effects({**DEFAULT_EFFECTS[domain], **effects})
    shared = resolve_shared_dir(shared_dir)
    assets = load_assets(shared)
    key_obj = dict(version=CACHE_VERSION, code=_code_fingerprint(), domain=domain, n=n_total, num_subjects=int(num_subjects),
                   samples_per_subject=int(samples_per_subject), height=int(height), width=int(width),
                   gaze_range=[float(v) for v in gaze_range_deg], head_range=[float(v) for v in head_range_deg],
                   seed=int(seed), groups=None if groups is None else int(groups), color=bool(color),
                   crop_jitter=None if crop_jitter is None else np.atleast_1d(crop_jitter).tolist(),
                   supersample=int(supersample), eye_width_frac=float(eye_width_frac), images=bool(images),
                   antialias=str(antialias),
                   effects=eff)
    key = _hash(key_obj)
    cdir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    base = cdir / f"{domain}_{key}"
    if cache and base.with_suffix(".npz").exists() and base.with_suffix(".extra.npz").exists():
        return _load_cached(base)

    t0 = time.perf_counter()
    plan = _plan(domain, n_total, int(num_subjects), int(samples_per_subject), gaze_range_deg, head_range_deg,
                 seed, groups, crop_jitter, assets)
    init = (str(shared), int(height), int(width), int(supersample), float(eye_width_frac), str(antialias))
    boxes = None
    if groups:
        _worker_init(*init)
        boxes = _group_boxes(plan, _WORKER["renderer"], groups)
    jobs = []
    for s in range(0, n_total, CHUNK):
        sl = slice(s, s + CHUNK)
        jobs.append((plan["params"][sl], plan["effect_seeds"][sl], None if boxes is None else boxes[sl],
                     bool(color), eff, bool(images)))
    import multiprocessing as mp

    workers = int(num_workers) if num_workers else (os.cpu_count() or 1)
    workers = max(1, min(workers, len(jobs)))
    if mp.current_process().daemon:
        workers = 1  # a daemonic process (e.g. a DataLoader worker) may not start a pool
    if workers == 1:
        _worker_init(*init)
        results = [_render_chunk(j) for j in jobs]
    else:
        if images:
            import open3d  # noqa: F401  (imported once here, inherited by the forked workers: ~0.5 s each otherwise)
        ctx = mp.get_context("fork")
        with ctx.Pool(workers, initializer=_worker_init, initargs=init + (True,)) as pool:
            results = pool.map(_render_chunk, jobs, chunksize=1)
    cat = lambda i: np.concatenate([r[i] for r in results])  # noqa: E731
    imgs = cat(0) if images else np.zeros((n_total, int(height), int(width)) + ((3,) if color else ()), np.uint8)
    lm55, iris = cat(1), cat(2)
    landmarks17 = np.concatenate([lm55[:, :NUM_MARGIN], iris[:, None]], axis=1)
    head_py = plan["head"]  # rotation_to_head_pitchyaw(R) == head by construction (tested)
    names = [f"s{i:02d}" for i in range(len(plan["subjects"]))]
    samples = GazeSamples(images=imgs, gaze=plan["labels"], head=head_py, subject=plan["subject"],
                          landmarks=landmarks17, has_gaze=np.ones(n_total, bool),
                          has_landmarks=np.ones(n_total, bool), subject_names=names,
                          meta={"source": "nodgaze.synth.eyes", "domain": domain, "key": key})
    subs = plan["subjects"]
    arrays = dict(landmarks55=lm55, iris_center=iris, landmarks3d=cat(3), iris_center3d=cat(4),
                  full_landmarks55=cat(5), gaze_true=plan["gaze_true"].astype(np.float32),
                  gaze_optical=plan["gaze_optical"].astype(np.float32),
                  eye_pitchyaw=plan["visual"].astype(np.float32), R_cam_head=plan["R"].astype(np.float32),
                  group=plan["group"],
                  kappa=np.array([s.kappa for s in subs]).reshape(-1, 2),
                  bias_slope=np.array([s.bias_slope for s in subs]).reshape(-1, 2),
                  bias_offset=np.array([s.bias_offset for s in subs]).reshape(-1, 2),
                  render_seconds=np.array(time.perf_counter() - t0))
    out = EyeSampleSet(samples=samples, arrays=arrays)
    if cache:
        _save_cached(base, out, key_obj)
    return out


def _save_cached(base: Path, s: EyeSampleSet, key_obj: dict) -> None:
    base.parent.mkdir(parents=True, exist_ok=True)
    tag = f".tmp{os.getpid()}"
    tmp_main = base.parent / (base.name + tag + ".npz")
    tmp_extra = base.parent / (base.name + tag + ".extra.npz")
    s.samples.save_npz(tmp_main)
    np.savez_compressed(tmp_extra, **s.arrays, meta=np.array(json.dumps(s.samples.meta)))
    tmp_extra.replace(base.with_suffix(".extra.npz"))
    tmp_main.replace(base.with_suffix(".npz"))
    (base.parent / (base.name + ".json")).write_text(json.dumps(key_obj, indent=1, sort_keys=True) + "\n")


def _load_cached(base: Path) -> EyeSampleSet:
    samples = GazeSamples.load_npz(base.with_suffix(".npz"))
    path = base.with_suffix(".extra.npz")
    try:
        z = np.load(path, allow_pickle=False)
        arrays = {k: z[k] for k in z.files if k != "meta"}
        samples.meta = json.loads(str(z["meta"]))
    except (OSError, KeyError, ValueError) as e:
        raise DataError(path, f"not a readable synthetic-eyes cache ({e})") from e
    samples.meta["cache"] = str(base.with_suffix(".npz"))
    return EyeSampleSet(samples=samples, arrays=arrays)


def make_gaze_set(domain: str = "real_like", num_subjects: int = 12, samples_per_subject: int = 300,
                  height: int = 36, width: int = 60, gaze_range_deg=(30.0, 40.0), head_range_deg=(20.0, 30.0),
                  seed: int = 0, cache_dir=None, color: bool = False, num_workers: int | None = None,
                  **effects) -> GazeSamples:
    """The gaze-set contract: ``GazeSamples`` of 36x60 eyes with 16 lid landmarks + iris centre (thesis §5.3).

    ``domain="real_like"``: subjects ``s00..`` with kappa and label bias (module docstring); ``"synthetic"``:
    ``num_subjects * samples_per_subject`` samples (or ``num_samples=``), subject -1. Extra keyword
    arguments go to :func:`render_samples` (``num_samples``, ``crop_jitter``, ``groups``, ``cache``,
    ``supersample``, ...) or are sensor effects. Cached under ``cache_dir`` (default
    ``data/cache/synth_eyes``) by a hash of every parameter.
    """
    return render_samples(domain=domain, num_subjects=num_subjects, samples_per_subject=samples_per_subject,
                          height=height, width=width, gaze_range_deg=gaze_range_deg, head_range_deg=head_range_deg,
                          seed=seed, cache_dir=cache_dir, color=color, num_workers=num_workers, **effects).samples
