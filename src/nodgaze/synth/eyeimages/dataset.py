"""Synthetic eye datasets: the public entry points that validate, plan, render and cache a set.

Thesis §5.3 (UnityEyes samples), §5.6.3 (systematic label bias that CLGM's correction removes),
§1.2.3 (person-specific kappa), §5.6.4 (random crops), §6.4.1 (groups of aligned samples).

What is drawn (all angles uniform unless said otherwise)
    - Gaze: the *visual axis* relative to the head, pitch in ``±gaze_range_deg[0]``, yaw in
      ``±gaze_range_deg[1]``. The rendered eyeball follows the *optical axis* = visual - kappa.
    - Head pose: the camera on a sphere around the eyeball centre, head pitch in ``±head_range_deg[0]``,
      yaw in ``±head_range_deg[1]``, no roll. Labels (gaze and head) are in that camera's frame (docs/conventions.md).
    - Person: 20 shape coefficients ``mean + N(0, 1) * std`` (clipped at 3 std), one of the 20 skin and
      5 iris textures, iris size ``U(0.9, 1.05)``, pupil/iris radius ``U(0.25, 0.5)``, skin tint, lash
      darkness ``U(0.3, 0.7)``.
    - Lighting: direction towards the light at elevation ``U(-5°, 40°)``, azimuth ``U(-60°, 60°)`` about
      the face direction (head-fixed), intensity ``U(0.35, 0.85)``, ambient ``U(0.35, 0.7)``.

Domains
    ``synthetic``: a new person and lighting per sample, no kappa, labels = the rendered visual axis,
    no sensor effects unless asked; subject = -1.
    ``real_like``: ``num_subjects`` subjects, each with a fixed person (shape, textures, iris size, tint)
    and lighting style (per-sample jitter: light direction ±10°, intensity x U(0.9, 1.1), pupil ±0.05),
    and person effects (``person_effects``):
    ``physical`` (default): kappa as a fixed rotation of the visual axis in the eyeball's own frame,
    horizontal ``N(5°, 1.5°)`` nasal, vertical ``N(0°, 1.5°)`` (adult statistics, docs/eyes.md), so its
    camera-frame effect varies with gaze and head pose; an upper-lid aperture ``N(0, 3°)``; and labels
    made as a dataset makes them, *target - eye centre*, with a per-person error ``N(0, 3 mm)`` per axis
    in the 3D eye centre (head frame) and ``N(0, 5 mm)`` in the target (camera frame), targets
    ``U(450, 650)`` mm away. ``linear``: the earlier emulation, kappa ``U(-2°, 2°)`` subtracted from the
    eye-in-head angles and ``label = a * true + b`` on the camera-frame pitch and yaw, ``a ~ U(0.9, 1.1)``,
    ``b ~ U(-3°, 3°)``. ``gaze`` holds the labels; the unbiased visual axis (``gaze_true``), the
    optical axis, kappa and the bias are kept in the extras. Default sensor effects: blur sigma
    ``U(0, 0.8)`` px, noise std ``U(1, 4)`` grey levels, JPEG quality ``U(60, 95)``, gamma ``U(0.8, 1.25)``
    (override any with keyword arguments, e.g. ``equalize=True``; pass ``blur_sigma=None`` to disable).

Determinism and parallelism
    Every per-sample parameter and a per-sample effects seed are drawn in the parent process from
    ``numpy.random.default_rng(seed)`` streams, then chunks are rendered by a process pool; the result
    does not depend on ``num_workers``.

Where each part lives: sampling (:mod:`.sampling`), rendering (:mod:`.render`, :mod:`.effects`), the
worker pool (:mod:`.pool`), the set cache (:mod:`.cache`), the set type (:mod:`.sampleset`).
"""

from __future__ import annotations

import time

import numpy as np

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.eyes.layout import NUM_MARGIN
from nodgaze.synth.eyeimages.assets import load_assets, resolve_shared_dir
from nodgaze.synth.eyeimages.cache import cache_entry, default_cache_dir, load_cached, save_cached
from nodgaze.synth.eyeimages.effects import check_effects
from nodgaze.synth.eyeimages.pool import render_plan
from nodgaze.synth.eyeimages.render import BACKENDS
from nodgaze.synth.eyeimages.sampleset import EyeSampleSet
from nodgaze.synth.eyeimages.sampling import (DEFAULT_EFFECTS, DOMAINS, PERSON_EFFECTS, Subject, draw_subjects,
                                         plan_samples)
from nodgaze.synth.eyeimages.effects import EFFECT_CONSTRAINTS, EFFECT_KEYS
from nodgaze.core.constraints import SEED, SIZE, Interval, Options, constrain

__all__ = ["DOMAINS", "DEFAULT_EFFECTS", "Subject", "EyeSampleSet", "render_samples", "make_gaze_set",
           "default_cache_dir", "draw_subjects"]


@constrain(num_samples=SIZE, domain=Options(DOMAINS), num_subjects=Interval(1, 100_000), samples_per_subject=SIZE,
           height=Interval(4, 4096), width=Interval(4, 4096), gaze_range_deg=Interval(0, 89, lo_open=True),
           head_range_deg=Interval(0, 89), seed=SEED, num_workers=Interval(0, 256), supersample=Interval(1, 16),
           eye_width_frac=Interval(0, 1, lo_open=True), antialias=Options(("adaptive", "uniform")),
           person_effects=Options(PERSON_EFFECTS), **EFFECT_CONSTRAINTS)
def render_samples(num_samples: int | None = None, domain: str = "real_like", num_subjects: int = 12,
                   samples_per_subject: int = 300, height: int = 36, width: int = 60,
                   gaze_range_deg=(30.0, 40.0), head_range_deg=(20.0, 30.0), seed: int = 0,
                   groups: int | None = None, cache_dir=None, cache: bool = True, color: bool = False,
                   num_workers: int | None = None, crop_jitter=None, supersample: int = 2,
                   eye_width_frac: float = 0.5, images: bool = True, shared_dir=None,
                   antialias: str = "adaptive", backend: str = "compiled", person_effects: str = "physical",
                   **effects) -> EyeSampleSet:
    """Render a synthetic eye set with everything per sample (module docstring; thesis §5.3, §6.4.1).

    ``num_samples`` is used by ``synthetic`` (default ``num_subjects * samples_per_subject``); ``real_like``
    renders ``samples_per_subject`` per subject. ``groups=K``: consecutive runs of K samples share person,
    lighting, head pose and crop and differ in gaze (thesis §6.4.1). ``crop_jitter``: None (fixed crop) or
    ``(center, scale)`` amplitudes (thesis §5.6.4). ``images=False`` skips the pixels (landmarks and
    labels only). ``antialias``: ``adaptive`` (default) or ``uniform`` supersampling (:class:`EyeRenderer`). ``backend``:
    ``compiled`` (default; numba kernels) or ``open3d`` (the previous Open3D ray-casting path, kept as the
    reference; they agree to 0.005 grey levels on average, 0.08 after the real_like JPEG, docs/eyes.md).
    ``person_effects``: how ``real_like`` subjects differ (``physical``, default, or ``linear``; module
    docstring, :data:`~nodgaze.synth.eyeimages.sampling.PERSON_EFFECTS`). ``effects``: sensor effects (:mod:`nodgaze.synth.eyeimages.effects`) over the domain defaults.
    """
    try:
        gaze_range_deg = tuple(float(v) for v in gaze_range_deg)
        head_range_deg = tuple(float(v) for v in head_range_deg)
    except (TypeError, ValueError):
        raise ConfigError("eyes.gaze_range_deg", "gaze/head ranges must be pairs of numbers (degrees)") from None
    if antialias not in ("adaptive", "uniform"):
        raise ConfigError("eyes.antialias", f"must be 'adaptive' or 'uniform', got {antialias!r}")

    if backend not in BACKENDS:
        raise ConfigError("eyes.backend", f"must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if domain not in DOMAINS:
        raise ConfigError("eyes.domain", f"must be one of {DOMAINS}, got {domain!r}")
    if person_effects not in PERSON_EFFECTS:
        raise ConfigError("eyes.person_effects", f"must be one of {PERSON_EFFECTS}, got {person_effects!r}")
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
    params = dict(domain=domain, n=n_total, num_subjects=int(num_subjects),
                  samples_per_subject=int(samples_per_subject), height=int(height), width=int(width),
                  gaze_range=[float(v) for v in gaze_range_deg], head_range=[float(v) for v in head_range_deg],
                  seed=int(seed), groups=None if groups is None else int(groups), color=bool(color),
                  crop_jitter=None if crop_jitter is None else np.atleast_1d(crop_jitter).tolist(),
                  supersample=int(supersample), eye_width_frac=float(eye_width_frac), images=bool(images),
                  antialias=str(antialias), backend=str(backend), effects=eff)
    if domain == "real_like":
        params["person_effects"] = str(person_effects)
    entry = cache_entry(cache_dir, domain, params)
    key = entry.key
    if cache:
        cached = load_cached(entry)
        if cached is not None:
            return cached

    t0 = time.perf_counter()
    plan = plan_samples(domain, n_total, int(num_subjects), int(samples_per_subject), gaze_range_deg,
                        head_range_deg, seed, groups, crop_jitter, assets, person_effects)
    init = (str(shared), int(height), int(width), int(supersample), float(eye_width_frac), str(antialias),
            str(backend))
    results = render_plan(plan, init, groups, color, eff, images, num_workers)
    cat = lambda i: np.concatenate([r[i] for r in results])  # noqa: E731
    imgs = cat(0) if images else np.zeros((n_total, int(height), int(width)) + ((3,) if color else ()), np.uint8)
    lm55, iris = cat(1), cat(2)
    landmarks17 = np.concatenate([lm55[:, :NUM_MARGIN], iris[:, None]], axis=1)
    head_py = plan["head"]  # rotation_to_head_pitchyaw(R) == head by construction (tested)
    names = [f"s{i:02d}" for i in range(len(plan["subjects"]))]
    samples = GazeSamples(images=imgs, gaze=plan["labels"], head=head_py, subject=plan["subject"],
                          landmarks=landmarks17, has_gaze=np.ones(n_total, bool),
                          has_landmarks=np.ones(n_total, bool), subject_names=names,
                          meta={"source": "nodgaze.synth.eyeimages", "domain": domain, "key": key,
                                "person_effects": str(person_effects) if domain == "real_like" else "none"})
    subs = plan["subjects"]
    arrays = dict(landmarks55=lm55, iris_center=iris, landmarks3d=cat(3), iris_center3d=cat(4),
                  full_landmarks55=cat(5), gaze_true=plan["gaze_true"].astype(np.float32),
                  gaze_optical=plan["gaze_optical"].astype(np.float32),
                  eye_pitchyaw=plan["visual"].astype(np.float32), R_cam_head=plan["R"].astype(np.float32),
                  group=plan["group"],
                  kappa=np.array([s.kappa for s in subs]).reshape(-1, 2),
                  bias_slope=np.array([s.bias_slope for s in subs]).reshape(-1, 2),
                  bias_offset=np.array([s.bias_offset for s in subs]).reshape(-1, 2),
                  lid_aperture=np.array([s.lid_aperture for s in subs]).reshape(-1),
                  eye_centre_error=np.array([s.eye_centre_error for s in subs]).reshape(-1, 3),
                  target_error=np.array([s.target_error for s in subs]).reshape(-1, 3),
                  target_distance=plan["target_distance"].astype(np.float32),
                  eye_pitchyaw_optical=plan["optical"].astype(np.float32),
                  render_seconds=np.array(time.perf_counter() - t0),
                  render_cpu_seconds=np.array(sum(r[6] for r in results)))  # in the workers, chunks only
    out = EyeSampleSet(samples=samples, arrays=arrays)
    if cache:
        save_cached(entry, out)
    return out


def make_gaze_set(domain: str = "real_like", num_subjects: int = 12, samples_per_subject: int = 300,
                  height: int = 36, width: int = 60, gaze_range_deg=(30.0, 40.0), head_range_deg=(20.0, 30.0),
                  seed: int = 0, cache_dir=None, color: bool = False, num_workers: int | None = None,
                  **effects) -> GazeSamples:
    """The gaze-set contract: ``GazeSamples`` of 36x60 eyes with 16 lid landmarks + iris centre (thesis §5.3).

    ``domain="real_like"``: subjects ``s00..`` with kappa and label bias (module docstring); ``"synthetic"``:
    ``num_subjects * samples_per_subject`` samples (or ``num_samples=``), subject -1. Extra keyword
    arguments go to :func:`render_samples` (``num_samples``, ``crop_jitter``, ``groups``, ``cache``,
    ``supersample``, ...) or are sensor effects. Cached under ``cache_dir`` (default
    ``data/cache/synth_eyes``) by a hash of every parameter (:mod:`.cache`).
    """
    return render_samples(domain=domain, num_subjects=num_subjects, samples_per_subject=samples_per_subject,
                          height=height, width=width, gaze_range_deg=gaze_range_deg, head_range_deg=head_range_deg,
                          seed=seed, cache_dir=cache_dir, color=color, num_workers=num_workers, **effects).samples


# the config check follows make_gaze_set's **render keywords to render_samples and the sensor effects
make_gaze_set._forwards_to = ("nodgaze.synth.eyeimages.dataset.render_samples",)
make_gaze_set._forwarded_names = EFFECT_KEYS
