"""Sampling of synthetic eye sets: subjects, per-sample parameters and labels, drawn in the parent process.

Thesis §5.3 (UnityEyes samples), §5.6.3 (label bias), §1.2.3 (kappa), §5.6.4 (random crops), §6.4.1
(groups). What is drawn and what each domain injects: :mod:`nodgaze.synth.eyeimages.dataset` and docs/eyes.md.
Every draw comes from ``numpy.random.default_rng`` streams of the seed, so a set does not depend on how
it is rendered afterwards (:mod:`nodgaze.synth.eyeimages.pool`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nodgaze.eyes.crop import sample_crop_jitter
from nodgaze.eyes.eyeball import eyeball_rotation, optical_axis_pitchyaw
from nodgaze.geometry import euler_to_rotation_matrix, pitchyaw_to_vector, vector_to_pitchyaw
from nodgaze.synth.eyeimages.assets import IRIS_NAMES, SKIN_NAMES, load_assets
from nodgaze.synth.eyeimages.render import EyeParams

__all__ = ["DOMAINS", "PERSON_EFFECTS", "DEFAULT_EFFECTS", "Subject", "draw_subjects", "plan_samples",
           "eye_params_fields", "optical_from_visual", "annotated_gaze"]

DOMAINS = ("synthetic", "real_like")
# How real_like subjects differ from each other beyond appearance (docs/eyes.md, "Person effects"):
# "physical" (default): kappa as a rotation in the eyeball's frame with adult statistics, per-person lid
# aperture, and an annotation bias made geometrically (a per-person error in the 3D eye centre and the
# target position); "linear": the earlier emulation, kappa U(-2°, 2°) added to the eye-in-head angles and
# `label = a * true + b` on the camera-frame angles (the model CLGM's correction and LinAdap fit).
PERSON_EFFECTS = ("physical", "linear")
# Adult angle kappa / alpha between the visual and the optical axis: ~5° nasal horizontally and ~1.5°
# vertically (Guestrin & Eizenman 2006, IEEE TBME 53(6); Hansen & Ji 2010, IEEE TPAMI 32(3), §2),
# with a person-to-person spread of 1-2° (Le Grand & El Hage, Physiological Optics, 1980).
KAPPA_YAW_DEG = (5.0, 1.5)      # mean, std; positive = nasal (the caruncle side, image left)
KAPPA_PITCH_DEG = (0.0, 1.5)    # the sign varies across people: zero-mean, |.| ~ 1.5°
LID_APERTURE_DEG = 3.0          # std of the per-person extra opening of the upper lid (clipped at 2 std)
EYE_CENTRE_ERROR_MM = 3.0       # std per axis of the labelled 3D eye centre (head frame, fixed per person)
TARGET_ERROR_MM = 5.0           # std per axis of the labelled target position (camera frame, per person)
TARGET_DISTANCE_MM = (450.0, 650.0)  # eye-to-target distance of a sample (screen-based recording)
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
    lid_aperture: float = 0.0                                            # extra upper-lid opening (rad)
    eye_centre_error: np.ndarray = field(default_factory=lambda: np.zeros(3))  # mm, head frame
    target_error: np.ndarray = field(default_factory=lambda: np.zeros(3))      # mm, camera frame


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


def draw_subjects(num_subjects: int, seed: int, domain: str, assets=None,
                  person_effects: str = "physical") -> list[Subject]:
    """The subjects of a ``real_like`` set (module docstring); deterministic from ``seed``.

    ``person_effects="linear"`` draws exactly the subjects of the earlier emulation (same streams)."""
    if person_effects not in PERSON_EFFECTS:
        raise ValueError(f"person_effects must be one of {PERSON_EFFECTS}, got {person_effects!r}")
    assets = assets if assets is not None else load_assets()
    rng = np.random.default_rng([int(seed), 1])
    phys = np.random.default_rng([int(seed), 4])  # the physical effects' own stream
    out = []
    for _ in range(int(num_subjects)):
        s = Subject(**_draw_person(rng, assets))
        if domain == "real_like":
            if person_effects == "linear":
                s.kappa = np.radians(rng.uniform(-2.0, 2.0, 2))
                s.bias_slope = rng.uniform(0.9, 1.1, 2)
                s.bias_offset = np.radians(rng.uniform(-3.0, 3.0, 2))
            else:
                s.kappa = np.radians([phys.normal(*KAPPA_PITCH_DEG), phys.normal(*KAPPA_YAW_DEG)])
                s.lid_aperture = float(np.radians(np.clip(phys.normal(0.0, LID_APERTURE_DEG),
                                                          -2 * LID_APERTURE_DEG, 2 * LID_APERTURE_DEG)))
                s.eye_centre_error = phys.normal(0.0, EYE_CENTRE_ERROR_MM, 3)
                s.target_error = phys.normal(0.0, TARGET_ERROR_MM, 3)
        out.append(s)
    return out


def _asset_pitchyaw(v: np.ndarray) -> np.ndarray:
    """Eye-in-head pitch/yaw of asset-frame directions ``(..., 3)`` (inverse of ``eyeball_rotation @ -y``)."""
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    return np.stack([np.arcsin(np.clip(v[..., 2], -1.0, 1.0)), np.arctan2(-v[..., 0], -v[..., 1])], axis=-1)


def optical_from_visual(visual: np.ndarray, kappa: np.ndarray) -> np.ndarray:
    """The eye-in-head optical axis ``(N, 2)`` whose eyeball, rotated to it, has its visual axis along ``visual``.

    ``kappa (N, 2)`` is the visual axis in the eyeball's own frame (pitch, yaw from the optical axis): the
    eyeball rotation ``R(o)`` must satisfy ``R(o) @ R(kappa) @ f = R(visual) @ f`` (``f`` the optical axis
    at rest). Solved by fixed-point iteration on the angles (converges to 1e-12 rad in < 20 steps for
    |kappa| < 15°); the camera-frame angle between the axes then depends on the gaze and the head pose.
    """
    visual, kappa = np.atleast_2d(visual).astype(np.float64), np.atleast_2d(kappa).astype(np.float64)
    k_dir = eyeball_rotation(kappa[:, 0], kappa[:, 1]) @ np.array([0.0, -1.0, 0.0])   # (N, 3)
    opt = visual - kappa
    for _ in range(50):
        got = _asset_pitchyaw(np.einsum("nij,nj->ni", eyeball_rotation(opt[:, 0], opt[:, 1]), k_dir))
        step = visual - got
        opt = opt + step
        if np.max(np.abs(step)) < 1e-12:
            break
    return opt


def annotated_gaze(gaze_true: np.ndarray, R_cam_head: np.ndarray, eye_centre_error: np.ndarray,
                   target_error: np.ndarray, distance_mm: np.ndarray) -> np.ndarray:
    """Camera-frame label of a dataset that computes gaze as *target - eye centre* from imperfect 3D points.

    The person looks at a target ``distance_mm`` along the true visual axis from the eyeball centre; the
    label uses the eye centre off by ``R_cam_head @ eye_centre_error`` (a head-fixed error, like a face-model
    fit) and the target off by ``target_error`` (camera frame): MPIIGaze / UTMultiview-style labelling.
    """
    g = pitchyaw_to_vector(gaze_true)
    e_c = np.einsum("nij,nj->ni", np.asarray(R_cam_head, np.float64).reshape(-1, 3, 3), eye_centre_error)
    return vector_to_pitchyaw(np.asarray(distance_mm)[:, None] * g + target_error - e_c)


def _light_dir(elev: float, azim: float) -> np.ndarray:
    """Unit vector towards the light in the asset frame (face direction = -y, up = +z)."""
    return np.array([np.sin(azim) * np.cos(elev), -np.cos(azim) * np.cos(elev), np.sin(elev)])


def _camera_pitchyaw(R_cam_head: np.ndarray, eye_pitchyaw: np.ndarray) -> np.ndarray:
    """Camera-frame pitch/yaw of an eye-in-head direction (eyeball rotation convention of render.py)."""
    return optical_axis_pitchyaw(R_cam_head, eye_pitchyaw)


def plan_samples(domain, num_samples, num_subjects, samples_per_subject, gaze_range, head_range, seed, groups,
          crop_jitter, assets, person_effects: str = "physical"):
    """All per-sample parameters, drawn in the parent (independent of the worker count)."""
    rng = np.random.default_rng([int(seed), 2])
    physical = domain == "real_like" and person_effects == "physical"
    if domain == "real_like":
        subjects = draw_subjects(num_subjects, seed, domain, assets, person_effects)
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
    kappa = np.zeros((n, 2))
    if domain == "real_like":
        kappa = np.stack([s.kappa for s in subjects])[subj]
    optical = optical_from_visual(visual, kappa) if physical else visual - kappa
    aperture = np.array([s.lid_aperture for s in subjects])[subj] if domain == "real_like" else np.zeros(n)
    params = []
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
        else:
            if first_of_group:
                base = _draw_person(rng, assets)
        params.append(EyeParams(shape=base["shape"], skin=base["skin"], iris=base["iris"],
                                iris_size=base["iris_size"], pupil_size=base["pupil_size"],
                                eye_pitchyaw=optical[i], head_pitchyaw=head[i], lid_aperture=float(aperture[i]),
                                light_dir=_light_dir(base["light_elev"], base["light_azim"]),
                                light_intensity=base["light_intensity"], ambient=base["ambient"], lash=base["lash"],
                                skin_gain=np.asarray(base["skin_gain"]), crop_jitter=jit[i]))
    R = euler_to_rotation_matrix(head[:, 1], head[:, 0], 0.0)
    gaze_true = _camera_pitchyaw(R, visual)
    gaze_optical = _camera_pitchyaw(R, optical)
    labels = gaze_true.copy()
    distance = np.zeros(n)
    if physical:
        distance = np.random.default_rng([int(seed), 5]).uniform(*TARGET_DISTANCE_MM, n)
        labels = annotated_gaze(gaze_true, R, np.stack([s.eye_centre_error for s in subjects])[subj],
                                np.stack([s.target_error for s in subjects])[subj], distance)
    elif domain == "real_like":
        slope = np.stack([s.bias_slope for s in subjects])[subj]
        offset = np.stack([s.bias_offset for s in subjects])[subj]
        labels = slope * gaze_true + offset
    return dict(params=params, subjects=subjects, subject=subj, visual=visual, head=head, group=group,
                R=R, gaze_true=gaze_true, gaze_optical=gaze_optical, labels=labels, effect_seeds=effect_seeds,
                optical=optical, target_distance=distance)


def eye_params_fields(p: EyeParams) -> dict:
    """The fields of ``p`` as a dict (no deep copy, unlike dataclasses.asdict)."""
    return {f: getattr(p, f) for f in p.__dataclass_fields__}
