"""Sampling of synthetic eye sets: subjects, per-sample parameters and labels, drawn in the parent process.

Thesis §5.3 (UnityEyes samples), §5.6.3 (label bias), §1.2.3 (kappa), §5.6.4 (random crops), §6.4.1
(groups). What is drawn and what each domain injects: :mod:`nodgaze.synth.eyes.dataset` and docs/eyes.md.
Every draw comes from ``numpy.random.default_rng`` streams of the seed, so a set does not depend on how
it is rendered afterwards (:mod:`nodgaze.synth.eyes.pool`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nodgaze.eyes.crop import sample_crop_jitter
from nodgaze.eyes.eyeball import optical_axis_pitchyaw
from nodgaze.synth.eyes.assets import IRIS_NAMES, SKIN_NAMES, load_assets
from nodgaze.synth.eyes.render import EyeParams

__all__ = ["DOMAINS", "DEFAULT_EFFECTS", "Subject", "draw_subjects", "plan_samples", "eye_params_fields"]

DOMAINS = ("synthetic", "real_like")
DEFAULT_EFFECTS = {
    "synthetic": {},
    "real_like": {"blur_sigma": (0.0, 0.8), "noise_std": (1.0, 4.0), "jpeg_quality": (60.0, 95.0),
                  "gamma": (0.8, 1.25)},
}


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


def plan_samples(domain, num_samples, num_subjects, samples_per_subject, gaze_range, head_range, seed, groups,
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


def eye_params_fields(p: EyeParams) -> dict:
    """The fields of ``p`` as a dict (no deep copy, unlike dataclasses.asdict)."""
    return {f: getattr(p, f) for f in p.__dataclass_fields__}
