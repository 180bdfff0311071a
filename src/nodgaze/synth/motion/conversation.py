"""Synthetic conversation head motion with annotated nods and shakes (docs/nod.md; behaviours of thesis §4.5-4.6).

One person sits in front of a camera and alternates listener and speaker turns. The head is a rigid
body moved by two joints:

- the neck (pivot ``neck_pivot_mm`` in the rest head frame, below and behind the face origin): slow
  look-around, nods (pitch; 1 cycle or ``multi_nod_cycles``, amplitude declining over the cycles; down
  first, or up first with ``up_first_p``; single "acknowledgement" dips — fast down, hold, slow return —
  with ``ack_p``; made during a slow head turn with ``nod_in_turn_p``; obvious or subtle), shakes (yaw,
  ``shake_cycles``), look-down / look-up strokes (a single pitch stroke with a small damped overshoot,
  held, then a slow return — the false positives of §4.6.1's error analysis), turns to a second person
  (``turn_rate``: yaw 20-60° in 0.4-1 s, held 1-4 s, turned back), speech jitter (small 2-8 Hz motion
  while speaking);
- the pelvis (pivot ``pelvis_pivot_mm``): body leaning and back-and-forth rocking, whose pitch looks like a
  nod in the angles but whose rotation axis is far from the face (§4.4.2, Fig. 4.5), and posture shifts
  (``posture_rate``: a lasting lean and yaw step).

With the default :class:`MotionConfig` (the ``classic`` setting) the new behaviours are off and the
random draws are those of the original generator, so the embedded benchmark is unchanged; the named
settings of :mod:`nodgaze.synth.motion.settings` switch them on (docs/nod.md, "Training data").

The camera sees the body from a per-person viewpoint (yaw, pitch, roll, distance). Tracker noise:
per-frame rotation and translation jitter (white Gaussian), drift (Gaussian random walk), and occasional
lost stretches (Poisson bursts) written as ``tracked = 0``. Its parameters are a named preset of
:mod:`nodgaze.synth.motion.noise_presets`: by default ``headfusion``, measured from our HeadFusion on the
synthetic RGB-D benchmark by :mod:`nodgaze.synth.motion.noise_fit`; ``assumed`` is the earlier
documented assumption.

Poses follow the project conventions (nodgaze.geometry, docs/ARCHITECTURE.md) (``X_cam = R @ X_head + t``, head frame x across, y up, z out of the face, mm).
Gestures are annotated from the generated motion itself (start/end frames of the nod/shake, strength
from the drawn class). Deterministic given the seed.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from nodgaze.core.cache import CacheEntry, code_fingerprint
from nodgaze.posedata.pose_csv import Gesture, PoseSequence, write_gaze_csv, write_gestures_csv, write_pose_csv
from nodgaze.geometry import euler_to_rotation_matrix, rodrigues_to_rotation_matrix, rot_x, rot_y, rot_z
from nodgaze.synth.motion.noise_presets import DEFAULT_NOISE, NOISE_PRESETS

__all__ = ["MotionConfig", "TrackerNoise", "noise_preset", "ConversationSequence", "generate_conversation",
           "body_head_pose",
           "motion_config_from_dict", "generate_dataset", "write_dataset", "cached_dataset"]


_DEF = NOISE_PRESETS[DEFAULT_NOISE]


@dataclass
class TrackerNoise:
    """Tracker-noise model; the defaults are the ``headfusion`` preset (measured from HeadFusion on the
    synthetic RGB-D benchmark, :mod:`nodgaze.synth.motion.noise_presets`; thesis §4.6.1).

    rot_jitter_deg / trans_jitter_mm: std per axis of white per-frame noise (rotation vector in head
    axes, right-multiplied; translation in camera axes).
    rot_drift_deg / trans_drift_mm: std per axis of the per-frame step of a random-walk drift.
    lost_per_min: rate of lost stretches; lost_frames: (min, max) length in frames.
    rot_jitter_ar / trans_jitter_ar: lag-one correlation ``a`` of the jitter, a stationary AR(1) process
    ``w_k = a w_{k-1} + sqrt(1 - a^2) sigma z_k`` of the same std (0 = white; measured from HeadFusion by
    :func:`nodgaze.synth.motion.noise_fit.fit_ar_variogram`).
    """

    rot_jitter_deg: float = _DEF["rot_jitter_deg"]
    trans_jitter_mm: float = _DEF["trans_jitter_mm"]
    rot_drift_deg: float = _DEF["rot_drift_deg"]
    trans_drift_mm: float = _DEF["trans_drift_mm"]
    lost_per_min: float = _DEF["lost_per_min"]
    lost_frames: tuple = tuple(_DEF["lost_frames"])
    rot_jitter_ar: float = _DEF.get("rot_jitter_ar", 0.0)
    trans_jitter_ar: float = _DEF.get("trans_jitter_ar", 0.0)


def noise_preset(name: str = DEFAULT_NOISE, **overrides) -> TrackerNoise:
    """The named :class:`TrackerNoise` preset (``headfusion``: measured, the default; ``assumed``), with
    field ``overrides``; unknown names or fields raise ``ValueError``."""
    if name not in NOISE_PRESETS:
        raise ValueError(f"unknown tracker-noise preset {name!r}; known: {sorted(NOISE_PRESETS)}")
    fields = set(TrackerNoise.__dataclass_fields__)
    bad = set(overrides) - fields
    if bad:
        raise ValueError(f"unknown tracker-noise parameter(s): {sorted(bad)}")
    d = {**NOISE_PRESETS[name], **overrides}
    return TrackerNoise(**{k: tuple(v) if isinstance(v, (list, tuple)) else v for k, v in d.items()})


@dataclass
class MotionConfig:
    """Parameters of one generated conversation (angles in degrees, rates per minute)."""

    fps: float = 30.0
    duration_s: float = 120.0
    turn_s: tuple = (5.0, 20.0)
    # event rates (per minute) as listener / as speaker
    nod_rate: tuple = (9.0, 3.0)
    shake_rate: tuple = (1.0, 1.0)
    stroke_rate: tuple = (1.5, 3.0)
    rock_rate: tuple = (1.0, 1.0)
    multi_nod_p: float = 0.4
    multi_nod_cycles: tuple = (2, 4)   # cycles of a multi nod (inclusive); a single nod has 1
    up_first_p: float = 0.0            # share of nods that go up first (then down, back to rest)
    ack_p: float = 0.0                 # share of single nods that are acknowledgement dips (fast down, hold, slow up)
    nod_in_turn_p: float = 0.0         # share of nods made during a slow head turn (yaw ramp under the nod)
    shake_cycles: tuple = (2, 3)       # cycles of a shake (inclusive)
    turn_rate: tuple = (0.0, 0.0)      # turns to a second person (yaw 20-60 deg, hold, return) per minute
    posture_rate: tuple = (0.0, 0.0)   # posture shifts (a lasting lean and yaw step) per minute
    obvious_p: float = 0.5
    obvious_amp_deg: tuple = (5.0, 12.0)
    subtle_amp_deg: tuple = (1.5, 4.0)
    nod_hz: tuple = (1.0, 2.2)
    shake_hz: tuple = (2.0, 3.5)
    stroke_amp_deg: tuple = (5.0, 15.0)
    rock_amp_deg: tuple = (2.0, 5.0)
    rock_hz: tuple = (0.8, 2.0)
    jitter_deg: float = 0.8
    look_around_deg: tuple = (12.0, 5.0)  # yaw, pitch std of the slow look-around
    neck_pivot_mm: tuple = (0.0, -100.0, -90.0)
    pelvis_pivot_mm: tuple = (0.0, -650.0, -150.0)
    view_yaw_deg: tuple = (-35.0, 35.0)
    view_yaw_mirror: bool = False      # draw |view yaw| from view_yaw_deg and a random side (side views)
    view_pitch_deg: tuple = (-25.0, 5.0)
    view_roll_deg: tuple = (-5.0, 5.0)
    distance_mm: tuple = (800.0, 1300.0)
    noise: TrackerNoise = field(default_factory=TrackerNoise)
    noise_scale: tuple = (1.0, 1.0)    # per-person factor on jitter and drift, log-uniform in this range (domain randomisation)
    # gaze (the nod detector's optional gaze features; drawn from their own random stream, so the poses
    # above are the same with or without it): the eyes stay on the fixation point through nods, shakes,
    # speech jitter and body rocking (vestibulo-ocular reflex), and lead the head in gaze shifts
    # (look-around, look-down strokes, turns, posture yaw): gaze shift = head shift / head_gaze_ratio.
    head_gaze_ratio: tuple = (0.5, 0.8)   # per person, uniform (Freedman & Sparks 1997; 0.7 / 0.5 in Ba & Odobez)
    gaze_noise_deg: float = 4.0           # per-axis std of the gaze estimate's error (AR(1), gaze_noise_ar)
    gaze_noise_ar: float = 0.6
    gaze_missing_p: float = 0.05          # share of frames without a gaze estimate (blinks, eyes not found)


@dataclass
class ConversationSequence:
    """A generated sequence: the noisy tracked ``pose`` (with ``pose.gaze``, the noisy camera-frame gaze
    estimate), its ``gestures``, ``speaking (N,)`` and the camera viewpoint (yaw, pitch, roll degrees)."""

    pose: PoseSequence
    gestures: list
    speaking: np.ndarray
    viewpoint_deg: tuple
    person: str


def _smooth_noise(rng, n: int, fps: float, cutoff_hz: float) -> np.ndarray:
    """Unit-std Gaussian noise low-passed at ``cutoff_hz`` (FFT mask)."""
    x = rng.standard_normal(n)
    X = np.fft.rfft(x)
    f = np.fft.rfftfreq(n, 1.0 / fps)
    X[f > cutoff_hz] = 0
    y = np.fft.irfft(X, n)
    s = y.std()
    # a sequence shorter than 1 / cutoff_hz keeps only the constant: no slow component to draw (dividing
    # by its ~0 std blew the rounding error up to angles of 100+ degrees)
    return y / s if s > 1e-9 * max(1.0, float(np.abs(y).max())) and s > 1e-12 else np.zeros(n)


def _band_noise(rng, n: int, fps: float, lo: float, hi: float) -> np.ndarray:
    x = rng.standard_normal(n)
    X = np.fft.rfft(x)
    f = np.fft.rfftfreq(n, 1.0 / fps)
    X[(f < lo) | (f > hi)] = 0
    y = np.fft.irfft(X, n)
    s = y.std()
    return y / s if s > 1e-12 else np.zeros(n)  # no frequency bin inside the band: nothing to draw


def _ar1(z: np.ndarray, a: float) -> np.ndarray:
    """Unit-std white noise ``z (N, 3)`` -> a stationary unit-std AR(1) process of lag-one correlation ``a``
    along axis 0 (``a = 0``: ``z`` itself, so white jitter draws exactly what it drew before)."""
    if a == 0:
        return z

    out = np.empty_like(z)
    out[0] = z[0]
    out[1:] = lfilter([np.sqrt(1.0 - a * a)], [1.0, -a], z[1:], axis=0, zi=a * z[:1])[0]
    return out


def body_head_pose(yaw, pitch, roll, lean, neck_pivot_mm=(0.0, -100.0, -90.0), pelvis_pivot_mm=(0.0, -650.0, -150.0)):
    """Rigid composition of the generator: neck rotation (yaw, pitch, roll in degrees, the head-pose
    decomposition, positive pitch = face up) about the neck pivot, then body lean (degrees, about x) about
    the pelvis pivot. Returns ``(R (N, 3, 3), t (N, 3))`` of the head in the body frame (mm)."""
    yaw, pitch, roll, lean = (np.asarray(a, dtype=np.float64) for a in (yaw, pitch, roll, lean))
    R_n = rot_y(-np.radians(yaw)) @ rot_x(-np.radians(pitch)) @ rot_z(np.radians(roll))
    R_l = rot_x(np.radians(lean))
    c_n = np.asarray(neck_pivot_mm, dtype=np.float64)
    c_p = np.asarray(pelvis_pivot_mm, dtype=np.float64)
    R_bh = R_l @ R_n
    t_bh = (R_l @ (c_n - (R_n @ c_n) - c_p)[..., None])[..., 0] + c_p
    return R_bh, t_bh


def _gesture_profile(rng, kind: int, cycles: int, hz: float, fps: float, f: int, n: int, ack: bool):
    """``(end, profile)`` of a nod (kind 0: unit ``0.5 (1 - cos)`` per cycle, amplitude declining over the
    cycles, Mori et al. 2025) or shake (kind 1: sine under a half-sine envelope) starting at frame ``f``;
    ``ack``: a single acknowledgement dip — a fast down stroke (35 % of the time), a short hold (15 %)
    and a slower return (50 %)."""
    L = max(int(round(cycles / hz * fps)), 6)
    tau = np.arange(L) / (L - 1)
    end = min(f + L, n)
    env = 1.0 - 0.5 * tau if cycles > 1 else np.ones(L)
    if kind == 1:
        return end, (env * np.sin(2 * np.pi * cycles * tau) * np.sin(np.pi * tau) ** 0.5)[:end - f]
    if ack:
        L = max(int(round(1.5 / hz * fps)), 8)
        tau = np.arange(L) / (L - 1)
        down = 0.5 * (1 - np.cos(np.pi * np.clip(tau / 0.35, 0, 1)))
        up = 0.5 * (1 - np.cos(np.pi * np.clip((tau - 0.5) / 0.5, 0, 1)))
        end = min(f + L, n)
        return end, (down * (1 - up))[:end - f]
    return end, (env * 0.5 * (1 - np.cos(2 * np.pi * cycles * tau)))[:end - f]


def _add_turn(rng, yaw: np.ndarray, a: int, b: int, amp: float) -> None:
    """A slow head turn of ``amp`` degrees (random side) spread over frames ``a..b``, held afterwards."""
    a, b = max(a, 0), min(b, len(yaw))
    if b - a < 2:
        return
    sgn = 1 if rng.random() < 0.5 else -1
    ramp = 0.5 * (1 - np.cos(np.pi * np.arange(b - a) / (b - a - 1)))
    yaw[a:b] += sgn * amp * ramp
    yaw[b:] += sgn * amp


def generate_conversation(cfg: MotionConfig | None = None, seed: int = 0, person: str = "p00") -> ConversationSequence:
    """One person's conversation: noisy tracked poses + annotated nods/shakes (docs/nod.md; thesis §4.5-4.6;
    behaviours and noise model in the module docstring)."""
    cfg = cfg or MotionConfig()
    rng = np.random.default_rng(seed)
    fps = cfg.fps
    n = int(round(cfg.duration_s * fps))
    u = lambda lo_hi: rng.uniform(*lo_hi)  # noqa: E731

    # Turns: alternate listener (0) and speaker (1).
    speaking = np.zeros(n, dtype=bool)
    k, role = 0, int(rng.integers(2))
    while k < n:
        length = int(u(cfg.turn_s) * fps)
        speaking[k:k + length] = bool(role)
        k += length
        role = 1 - role

    yaw = cfg.look_around_deg[0] * _smooth_noise(rng, n, fps, 0.15)
    pitch = cfg.look_around_deg[1] * _smooth_noise(rng, n, fps, 0.15)
    att_yaw, att_pitch = yaw.copy(), pitch.copy()  # the head's share of gaze shifts (the gaze follows these)
    roll = 1.5 * _smooth_noise(rng, n, fps, 0.1)
    lean = 2.0 * _smooth_noise(rng, n, fps, 0.05)
    jit = cfg.jitter_deg * speaking[:, None] * np.stack([_band_noise(rng, n, fps, 2.0, 8.0) for _ in range(3)], 1)
    yaw, pitch, roll = yaw + jit[:, 0], pitch + jit[:, 1], roll + 0.5 * jit[:, 2]

    gestures: list[Gesture] = []
    f = int(rng.integers(int(fps), int(3 * fps)))
    while f < n - 2 * fps:
        sp = int(speaking[f])
        rates = np.array([cfg.nod_rate[sp], cfg.shake_rate[sp], cfg.stroke_rate[sp], cfg.rock_rate[sp],
                          cfg.turn_rate[sp], cfg.posture_rate[sp]])
        kind = int(rng.choice(len(rates), p=rates / rates.sum()))
        if kind in (0, 1):  # nod or shake, annotated
            obvious = rng.random() < cfg.obvious_p
            amp = u(cfg.obvious_amp_deg if obvious else cfg.subtle_amp_deg)
            ack = False
            if kind == 0:
                multi = rng.random() < cfg.multi_nod_p
                cycles = int(rng.integers(cfg.multi_nod_cycles[0], cfg.multi_nod_cycles[1] + 1)) if multi else 1
                hz = u(cfg.nod_hz)
                ack = cycles == 1 and cfg.ack_p > 0 and rng.random() < cfg.ack_p
            else:
                cycles = int(rng.integers(cfg.shake_cycles[0], cfg.shake_cycles[1] + 1))
                hz = u(cfg.shake_hz)
            end, prof = _gesture_profile(rng, kind, cycles, hz, fps, f, n, ack)
            if kind == 0:
                sign = 1.0 if (cfg.up_first_p > 0 and rng.random() < cfg.up_first_p) else -1.0
                pitch[f:end] += sign * amp * prof  # -1: down first, back up: (1 - cos) per cycle
                if cfg.nod_in_turn_p > 0 and rng.random() < cfg.nod_in_turn_p:
                    y0 = yaw.copy()
                    _add_turn(rng, yaw, f - int(0.3 * fps), end + int(0.3 * fps), u((10.0, 30.0)))
                    att_yaw += yaw - y0
            else:
                yaw[f:end] += amp * prof
            gestures.append(Gesture(f, end - 1, "nod" if kind == 0 else "shake", "obvious" if obvious else "subtle"))
        elif kind == 2:  # look-down / look-up stroke: ramp with a damped overshoot, hold, slow return
            amp = u(cfg.stroke_amp_deg) * (1 if rng.random() < 0.5 else -1)
            ramp = int(u((0.25, 0.5)) * fps)
            hold = int(u((0.5, 3.0)) * fps)
            back = int(u((1.0, 3.0)) * fps)
            L = ramp + hold + back
            tt = np.arange(L, dtype=np.float64)
            s = np.clip(tt / ramp, 0, 1)
            prof = 0.5 * (1 - np.cos(np.pi * s))
            over = 0.15 * np.exp(-(tt - ramp) / (0.15 * fps)) * np.sin(2 * np.pi * 3.0 * (tt - ramp) / fps)
            prof = prof + np.where(tt >= ramp, over, 0.0)
            ret = np.clip((tt - ramp - hold) / back, 0, 1)
            prof = prof * (1 - 0.5 * (1 - np.cos(np.pi * ret)))
            end = min(f + L, n)
            pitch[f:end] -= (amp * prof)[:end - f]
            att_pitch[f:end] -= (amp * prof)[:end - f]
        elif kind == 3:  # body rocking about the pelvis
            cycles = int(rng.integers(2, 5))
            hz = u(cfg.rock_hz)
            L = int(round(cycles / hz * fps))
            tau = np.arange(L) / max(L - 1, 1)
            end = min(f + L, n)
            lean[f:end] += u(cfg.rock_amp_deg) * (0.5 * (1 - np.cos(2 * np.pi * cycles * tau)))[:end - f]
        elif kind == 4:  # turn to a second person: yaw 20-60 deg in 0.4-1 s, hold 1-4 s, turn back
            a = u((20.0, 60.0)) * (1 if rng.random() < 0.5 else -1)
            up, hold, back = int(u((0.4, 1.0)) * fps), int(u((1.0, 4.0)) * fps), int(u((0.5, 1.2)) * fps)
            end = min(f + up + hold + back, n)
            tt = np.arange(end - f, dtype=np.float64)
            prof = 0.5 * (1 - np.cos(np.pi * np.clip(tt / up, 0, 1)))
            prof *= 1 - 0.5 * (1 - np.cos(np.pi * np.clip((tt - up - hold) / back, 0, 1)))
            yaw[f:end] += a * prof
            dp = u((-5.0, 5.0)) * prof
            pitch[f:end] += dp
            att_yaw[f:end] += a * prof
            att_pitch[f:end] += dp
        else:  # posture shift: a lasting lean and yaw step over 0.6-1.5 s
            L = int(u((0.6, 1.5)) * fps)
            end = min(f + L, n)
            step = 0.5 * (1 - np.cos(np.pi * np.clip(np.arange(n - f) / L, 0, 1)))
            lean[f:] += u((3.0, 8.0)) * (1 if rng.random() < 0.5 else -1) * step
            dy = u((-8.0, 8.0)) * step
            yaw[f:] += dy
            att_yaw[f:] += dy
        f = end + int(rng.exponential(60.0 * fps / rates.sum() * 0.5)) + int(0.5 * fps)

    R_bh, t_bh = body_head_pose(yaw, pitch, roll, lean, cfg.neck_pivot_mm, cfg.pelvis_pivot_mm)

    vy = u(cfg.view_yaw_deg)
    if cfg.view_yaw_mirror and rng.random() < 0.5:
        vy = -vy
    vp = (vy, u(cfg.view_pitch_deg), u(cfg.view_roll_deg))
    R_cb = euler_to_rotation_matrix(*np.radians(vp))
    t_cb = np.array([rng.uniform(-150, 150), rng.uniform(-100, 100), u(cfg.distance_mm)])
    R = R_cb @ R_bh
    t = (R_cb @ t_bh[..., None])[..., 0] + t_cb

    # Tracker noise (white jitter + random-walk drift + Poisson lost stretches; parameters: cfg.noise).
    nz = cfg.noise
    lo, hi = cfg.noise_scale
    sc = float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) if hi > lo else float(lo)
    rv = sc * np.radians(nz.rot_jitter_deg) * _ar1(rng.standard_normal((n, 3)), nz.rot_jitter_ar) \
        + np.cumsum(sc * np.radians(nz.rot_drift_deg) * rng.standard_normal((n, 3)), axis=0)
    R = R @ rodrigues_to_rotation_matrix(rv)
    t = t + sc * nz.trans_jitter_mm * _ar1(rng.standard_normal((n, 3)), nz.trans_jitter_ar) \
        + np.cumsum(sc * nz.trans_drift_mm * rng.standard_normal((n, 3)), axis=0)
    tracked = np.ones(n, dtype=bool)
    n_lost = rng.poisson(nz.lost_per_min * cfg.duration_s / 60.0)
    for s in rng.integers(0, n, size=n_lost):
        tracked[s:s + int(rng.integers(nz.lost_frames[0], nz.lost_frames[1] + 1))] = False
    R[~tracked], t[~tracked] = np.nan, np.nan
    gaze = _gaze_estimate(cfg, seed, att_yaw, att_pitch, R_cb, tracked)
    frame = np.arange(n)
    pose = PoseSequence(frame, frame / fps, tracked, R, t, person, gaze)
    return ConversationSequence(pose, gestures, speaking, vp, person)


def _gaze_estimate(cfg: MotionConfig, seed: int, att_yaw: np.ndarray, att_pitch: np.ndarray, R_cb: np.ndarray,
                   tracked: np.ndarray) -> np.ndarray:
    """The camera-frame gaze estimate ``(N, 3)`` (NaN where missing): the body-frame gaze angles are the
    head's gaze-shift share divided by a per-person head/gaze ratio (gestures leave the gaze on its
    point), plus AR(1) estimation noise; drawn from ``default_rng([seed, 71])``, not the pose stream."""
    rng = np.random.default_rng([int(seed), 71])
    n = len(att_yaw)
    k = rng.uniform(*cfg.head_gaze_ratio)
    noise = cfg.gaze_noise_deg * _ar1(rng.standard_normal((n, 2)), cfg.gaze_noise_ar)
    gy, gp = att_yaw / k + noise[:, 0], att_pitch / k + noise[:, 1]
    d = (rot_y(-np.radians(gy)) @ rot_x(-np.radians(gp)))[:, :, 2]  # the face direction of a head at (gy, gp)
    g = (R_cb @ d[..., None])[..., 0]
    g[~tracked | (rng.random(n) < cfg.gaze_missing_p)] = np.nan
    return g



def motion_config_from_dict(d: dict | None) -> MotionConfig:
    """Build a :class:`MotionConfig` from a plain (Hydra) mapping; unknown keys raise ``ValueError``.

    ``noise`` is a preset name (``headfusion``, the default, or ``assumed``) or a mapping of
    :class:`TrackerNoise` fields applied on top of the preset named by its optional ``preset`` key."""
    d = dict(d or {})
    nz = d.pop("noise", None)
    if nz is None or isinstance(nz, str):
        noise = noise_preset(nz or DEFAULT_NOISE)
    else:
        nz = dict(nz)
        noise = noise_preset(nz.pop("preset", None) or DEFAULT_NOISE, **nz)
    known = {f for f in MotionConfig.__dataclass_fields__}
    bad = set(d) - known
    if bad:
        raise ValueError(f"unknown motion generator parameter(s): {sorted(bad)}")
    d = {k: tuple(v) if isinstance(v, (list, tuple)) else v for k, v in d.items()}
    return MotionConfig(**d, noise=noise)


def generate_dataset(n_persons: int = 8, cfg: MotionConfig | None = None, seed: int = 0) -> list[ConversationSequence]:
    """``n_persons`` independent conversations (one person each, own viewpoint), seeds derived from ``seed``."""
    seeds = np.random.SeedSequence(seed).generate_state(n_persons)
    return [generate_conversation(cfg, int(s), person=f"p{i:02d}") for i, s in enumerate(seeds)]


def write_dataset(folder: str | Path, sequences: list[ConversationSequence]) -> Path:
    """Write ``<person>.pose.csv`` + ``<person>.gestures.csv`` pairs (formats: docs/ARCHITECTURE.md), the
    gaze estimate as ``<person>.gaze.csv`` (:func:`nodgaze.posedata.pose_csv.write_gaze_csv`) and a ``manifest.csv``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for s in sequences:
        write_pose_csv(folder / f"{s.person}.pose.csv", s.pose)
        write_gestures_csv(folder / f"{s.person}.gestures.csv", s.gestures)
        if s.pose.gaze is not None:
            write_gaze_csv(folder / f"{s.person}.gaze.csv", s.pose.frame, s.pose.gaze)
    (folder / "manifest.csv").write_text("file,person\n" + "".join(f"{s.person},{s.person}\n" for s in sequences))
    return folder


# modules (relative to src/nodgaze) whose code decides the generated conversations
CODE = ("synth/motion/conversation.py", "synth/motion/noise_presets.py", "geometry/__init__.py", "posedata/pose_csv.py")


def cached_dataset(cache_dir: str | Path, n_persons: int = 8, cfg: MotionConfig | None = None, seed: int = 0) -> Path:
    """Generate (once) and cache a dataset folder under ``cache_dir/nod_synthetic/<key>/`` with
    :class:`nodgaze.core.cache.CacheEntry`: the key is a hash of the generator parameters, the seed and the
    generator's code; the manifest is verified on reuse (a changed or truncated file rebuilds the entry)."""
    cfg = cfg or MotionConfig()
    config = {"n": n_persons, "seed": seed, "cfg": asdict(cfg), "v": 1}
    entry = CacheEntry(cache_dir, "nod_synthetic", config, [code_fingerprint(*CODE)], key_length=12)
    reason = entry.verify()
    if reason is not None:
        with entry.build(n_persons=n_persons) as tmp:
            write_dataset(tmp, generate_dataset(n_persons, cfg, seed))
            (tmp / "generator.json").write_text(json.dumps(config, sort_keys=True, default=str) + "\n")
    return entry.folder
