"""The embedded multi-party session (docs/analysis.md, "Sessions"): 3-4 people seated around a table, one
RGB-D camera each (the thesis's 4-party layout, §4.6), with the truth of who looks at whom.

Room frame (ours): origin at the centre of the table top, ``y`` up, ``x`` and ``z`` horizontal, mm. Seat
``k`` of ``n`` is at azimuth ``360 k / n`` degrees on a circle of ``seat_radius_mm``, the head's rest
position ``head_height_mm`` above the table top, the body facing the table centre; the person's camera
stands on the table ``camera_distance_mm`` in front of the face and ``camera_drop_mm`` below it, looking at
the face (camera-to-room extrinsics :func:`session_layout`). A small object (``cup``) stands at the table
centre: the named target of the session.

Behaviour (generated here; the motion primitives are the nod benchmark's, :mod:`nodgaze.synth.motion`):

- **turn-taking**: one speaker at a time, turns of ``turn_s`` seconds, the next speaker another person;
- **listeners** look at the speaker with probability ``listener_at_speaker_p`` per fixation (re-fixating a
  new speaker after a reaction delay), else glance at another listener or the cup; while looking at the
  speaker they **nod** (``nod_rate``; the motion generator's nod profile, 1-3 cycles, 5-12 degrees, annotated);
- **the speaker's gaze** moves among the listeners (holds of ``speaker_hold_s``), glancing at the cup;
- **look-downs** (``lookdown_rate``) at one's notes on the table: a head pitch stroke that is *not* a nod
  (not annotated), the attention target then "elsewhere";
- **head and eyes**: a fixation turns the head by a per-person fraction of the gaze shift (head/gaze
  ratio drawn per person from ``head_ratio_yaw`` / ``head_ratio_pitch``, the range reported by Freedman &
  Sparks 1997 and used by Stiefelhagen / Ba & Odobez; the analysis's head-only VFOA assumes fixed ratios,
  so it is not handed the truth), with a smooth 0.25-0.4 s head movement about the neck joint
  (:func:`nodgaze.synth.motion.conversation.body_head_pose`), slow look-around and speech jitter; the eyes
  make up the rest (2-frame saccades), rendered and composited by the embedded conversation's eye
  compositor (handed in by the analysis layer, :func:`nodgaze.analysis.session.ensure_embedded_session`) onto frames of
  :func:`nodgaze.synth.rgbd.generator.generate_sequence`; jaw and lip motion while speaking.

Written under ``data/cache/session_synthetic/<key>/session/`` (:mod:`nodgaze.core.cache`): one RGB-D
folder per person (``<name>/``, with ``<name>.gestures.csv`` = the nods, ``gaze.csv`` = per-eye gaze truth,
``speech.csv`` = ``start_s,end_s`` of the person's turns), ``truth.csv`` (``frame, time_s, person, target,
speaking``; target = a person's name, ``cup`` or ``elsewhere``) and ``layout.json``. Deterministic from the
seed; the people are generated in parallel processes (joblib).
"""

from __future__ import annotations

import csv
import json
import logging
from dataclasses import asdict, dataclass
import os
from pathlib import Path
from typing import Tuple

from joblib import Parallel, delayed
import numpy as np

from nodgaze.core.cache import CacheEntry, code_fingerprint

from nodgaze.core.errors import ConfigError

from nodgaze.geometry import rotation_matrix_to_euler

from nodgaze.posedata.pose_csv import Gesture, write_gestures_csv

from nodgaze.synth.eyeimages.cache import CODE as EYES_CODE

from nodgaze.synth.motion.conversation import _band_noise, _gesture_profile, _smooth_noise, body_head_pose

from nodgaze.synth.rgbd.generator import CODE as RGBD_CODE, RGBDSynthConfig, Trajectory, generate_sequence

log = logging.getLogger(__name__)

__all__ = ["SessionConfig", "SessionLayout", "session_layout", "session_schedule", "ensure_session",
           "ELSEWHERE", "TRUTH_COLUMNS"]

ELSEWHERE = "elsewhere"
TRUTH_COLUMNS = ("frame", "time_s", "person", "target", "speaking")
OBJECT_NAME = "cup"


@dataclass
class SessionConfig:
    """What the embedded session is made of (its cache key is a hash of this)."""

    seed: int = 0
    people: int = 4
    duration_s: float = 20.0
    fps: float = 15.0
    width: int = 640
    height: int = 480
    seat_radius_mm: float = 800.0
    head_height_mm: float = 450.0  # rest head position above the table top
    camera_distance_mm: float = 550.0  # face to camera: eyes ~20 px wide at 640x480, as the conversation
    camera_drop_mm: float = 80.0
    object_height_mm: float = 40.0  # the cup's centre above the table top
    # one's notes on the table, horizontally from the head: 300 mm puts them ~29 deg below the cup seen from
    # the eyes, so a look-down is decidable as 'elsewhere' (at 480 mm they were 16 deg from the cup, inside the
    # VFOA's 22-deg elsewhere radius: even the true gaze read the cup; docs/analysis.md)
    notes_distance_mm: float = 300.0
    turn_s: Tuple[float, float] = (4.0, 7.0)
    listener_at_speaker_p: float = 0.8
    listener_hold_s: Tuple[float, float] = (1.5, 4.0)
    speaker_hold_s: Tuple[float, float] = (1.0, 2.5)
    glance_s: Tuple[float, float] = (0.7, 1.4)
    object_glance_p: float = 0.15  # a fixation goes to the cup
    reaction_s: Tuple[float, float] = (0.2, 0.6)  # a listener's delay to look at a new speaker
    nod_rate: float = 20.0  # per minute, while a listener looks at the speaker
    lookdown_rate: float = 3.0  # per minute, everyone
    lookdown_s: Tuple[float, float] = (1.0, 2.0)
    head_ratio_yaw: Tuple[float, float] = (0.55, 0.8)
    head_ratio_pitch: Tuple[float, float] = (0.45, 0.65)
    head_move_s: Tuple[float, float] = (0.25, 0.4)
    gaze_range_deg: Tuple[float, float] = (25.0, 35.0)  # |eye-in-head pitch|, |yaw| (inside the gaze model's range)
    identity: str = "out_of_model"
    version: int = 1  # bump when what this module writes changes

    def __post_init__(self):
        if not 2 <= int(self.people) <= 6:
            raise ConfigError("session.synthetic.people", f"must be 2..6, got {self.people}")
        if self.duration_s < 4 or self.fps <= 0:
            raise ConfigError("session.synthetic", f"duration_s must be >= 4 and fps > 0, got "
                                                   f"{self.duration_s} s at {self.fps} fps")


@dataclass
class SessionLayout:
    """The room: ``names``, rest head positions ``head_mm (n, 3)``, body rotations ``R_room_body (n, 3, 3)``
    (columns: x across, y up, z towards the table centre), camera-to-room ``T_room_cam (n, 4, 4)``, named
    targets ``{name: (3,)}`` and each person's notes point ``notes_mm (n, 3)``."""

    names: list
    head_mm: np.ndarray
    R_room_body: np.ndarray
    T_room_cam: np.ndarray
    targets: dict
    notes_mm: np.ndarray


def _look_at(eye: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Rotation (columns x, y, z) of an OpenCV camera at ``eye`` looking at ``at``, image rows downwards."""
    z = at - eye
    z /= np.linalg.norm(z)
    down = np.array([0.0, -1.0, 0.0])
    y = down - (down @ z) * z
    y /= np.linalg.norm(y)
    return np.stack([np.cross(y, z), y, z], axis=1)


def session_layout(cfg: SessionConfig) -> SessionLayout:
    """Seats, cameras and targets of the session (module docstring)."""
    n = int(cfg.people)
    names = [f"p{k + 1}" for k in range(n)]
    heads, Rs, Ts, notes = [], [], [], []
    up = np.array([0.0, 1.0, 0.0])
    for k in range(n):
        a = 2 * np.pi * k / n
        P = np.array([cfg.seat_radius_mm * np.sin(a), cfg.head_height_mm, cfg.seat_radius_mm * np.cos(a)])
        z = -np.array([np.sin(a), 0.0, np.cos(a)])  # towards the centre
        R_body = np.stack([np.cross(up, z), up, z], axis=1)
        C = P + cfg.camera_distance_mm * z - np.array([0.0, cfg.camera_drop_mm, 0.0])
        T = np.eye(4)
        T[:3, :3] = _look_at(C, P)
        T[:3, 3] = C
        heads.append(P), Rs.append(R_body), Ts.append(T)
        notes.append(np.array([P[0], 0.0, P[2]]) + cfg.notes_distance_mm * z)
    return SessionLayout(names, np.array(heads), np.array(Rs), np.array(Ts),
                         {OBJECT_NAME: np.array([0.0, cfg.object_height_mm, 0.0])}, np.array(notes))


def _yaw_pitch_deg(v: np.ndarray) -> np.ndarray:
    """Head-frame-convention yaw / pitch (degrees) of body-frame directions ``(..., 3)``: positive yaw turns
    the face towards -x, positive pitch up (as :func:`nodgaze.synth.motion.conversation.body_head_pose`)."""
    v = np.asarray(v, dtype=np.float64)
    return np.degrees(np.stack([np.arctan2(-v[..., 0], v[..., 2]), np.arctan2(v[..., 1], np.hypot(v[..., 0], v[..., 2]))],
                               -1))


def session_schedule(cfg: SessionConfig) -> dict:
    """The behaviour (module docstring), without pixels: per person the target per frame (index into
    ``labels``: people, then the cup, then ``notes``), speaking ``(P, n)``, head yaw / pitch / roll
    ``(P, n)`` degrees in the body frame, the annotated nods (``Gesture`` lists) and the head/gaze ratios."""
    lay = session_layout(cfg)
    P, fps = int(cfg.people), float(cfg.fps)
    n = int(round(cfg.duration_s * fps))
    rng = np.random.default_rng([cfg.seed, 23])
    labels = list(lay.names) + [OBJECT_NAME, "notes"]
    OBJ, NOTES = P, P + 1
    # turns
    speaker = np.zeros(n, dtype=int)
    f, cur = 0, int(rng.integers(P))
    while f < n:
        L = int(rng.uniform(*cfg.turn_s) * fps)
        speaker[f:f + L] = cur
        f += L
        cur = int(rng.choice([q for q in range(P) if q != cur]))
    speaking = np.stack([speaker == p for p in range(P)])
    # fixations
    target = np.zeros((P, n), dtype=int)
    for p in range(P):
        r = np.random.default_rng([cfg.seed, 29, p])
        f, pending_switch = 0, None
        cur = int(speaker[0]) if speaker[0] != p else int(r.choice([q for q in range(P) if q != p]))
        hold = 0
        while f < n:
            sp = int(speaker[f])
            if f > 0 and sp != speaker[f - 1] and sp != p and pending_switch is None:
                pending_switch = f + int(r.uniform(*cfg.reaction_s) * fps)  # a new speaker: look at them soon
            if pending_switch is not None and f >= pending_switch:
                cur, hold, pending_switch = sp if sp != p else cur, int(r.uniform(*cfg.listener_hold_s) * fps), None
            if hold <= 0:
                others = [q for q in range(P) if q != p]
                if r.random() < cfg.object_glance_p:
                    cur, hold = OBJ, int(r.uniform(*cfg.glance_s) * fps)
                elif sp == p:  # the speaker moves among the listeners
                    cur = int(r.choice([q for q in others if q != cur] or others))
                    hold = int(r.uniform(*cfg.speaker_hold_s) * fps)
                elif r.random() < cfg.listener_at_speaker_p:
                    cur, hold = sp, int(r.uniform(*cfg.listener_hold_s) * fps)
                else:
                    cur = int(r.choice([q for q in others if q != sp] or others))
                    hold = int(r.uniform(*cfg.glance_s) * fps)
            if cur == p:  # cannot look at oneself (the speaker changed to the person)
                cur = int(r.choice([q for q in range(P) if q != p]))
            target[p, f] = cur
            hold -= 1
            f += 1
        # look-downs at one's notes: Poisson starts, held lookdown_s
        k = int(r.integers(int(fps), int(3 * fps)))
        while k < n - fps:
            if r.random() < cfg.lookdown_rate / 60.0 / fps * 10:  # tested every 10 frames
                L = int(r.uniform(*cfg.lookdown_s) * fps)
                target[p, k:k + L] = NOTES
                k += L + int(fps)
            k += 10
    # head angles per person: a fraction of the gaze direction (from the rest head position), smoothed
    yaw = np.zeros((P, n))
    pitch = np.zeros((P, n))
    roll = np.zeros((P, n))
    ratios = np.zeros((P, 2))
    gestures = []
    for p in range(P):
        r = np.random.default_rng([cfg.seed, 31, p])
        ky, kp = r.uniform(*cfg.head_ratio_yaw), r.uniform(*cfg.head_ratio_pitch)
        ratios[p] = ky, kp
        pts = np.concatenate([lay.head_mm, np.array([lay.targets[OBJECT_NAME]]), lay.notes_mm[p:p + 1]])
        d = (pts - lay.head_mm[p]) @ lay.R_room_body[p]  # body frame
        ang = _yaw_pitch_deg(d)  # (P + 2, 2)
        want = ang[target[p]] * [ky, kp]
        y, pt = np.zeros(n), np.zeros(n)
        y[0], pt[0] = want[0]
        start, frm, to, L = 0, want[0].copy(), want[0].copy(), 1
        for i in range(1, n):
            if (want[i] != want[i - 1]).any():
                start, frm, to = i, np.array([y[i - 1], pt[i - 1]]), want[i]
                L = max(int(r.uniform(*cfg.head_move_s) * fps), 2)
            s = min((i - start + 1) / L, 1.0)
            w = s * s * (3 - 2 * s)  # smooth step
            y[i], pt[i] = frm + w * (to - frm)
        y += 2.0 * _smooth_noise(r, n, fps, 0.15)
        pt += 1.5 * _smooth_noise(r, n, fps, 0.15)
        jit = 0.6 * speaking[p][:, None] * np.stack([_band_noise(r, n, fps, 2.0, 8.0) for _ in range(3)], 1)
        y, pt = y + jit[:, 0], pt + jit[:, 1]
        roll[p] = 1.5 * _smooth_noise(r, n, fps, 0.1) + 0.5 * jit[:, 2]
        # nods: a listener looking at the speaker for the whole nod (the eyes stay on the speaker)
        g = []
        i = int(r.integers(int(fps), int(2 * fps)))
        while i < n - fps:
            look = target[p, i] == speaker[i] and speaker[i] != p
            if look and r.random() < cfg.nod_rate / 60.0 / fps * 5:  # tested every 5 frames
                cycles = int(r.integers(1, 4))
                hz = r.uniform(1.2, 2.0)
                end, prof = _gesture_profile(r, 0, cycles, hz, fps, i, n, False)
                if (target[p, i:end] == target[p, i]).all() and end < n:
                    pt[i:end] -= r.uniform(5.0, 12.0) * prof
                    g.append(Gesture(i, end - 1, "nod", "obvious"))
                    i = end + int(fps)
                    continue
            i += 5
        yaw[p], pitch[p] = y, pt
        gestures.append(g)
    return {"layout": lay, "labels": labels, "target": target, "speaking": speaking, "speaker": speaker,
            "yaw": yaw, "pitch": pitch, "roll": roll, "gestures": gestures, "ratios": ratios, "n": n}


def _head_poses(cfg: SessionConfig, sched: dict):
    """Per person ``(R_room_head (n, 3, 3), t_room_head (n, 3))`` and ``(R_cam_head, t_cam_head)``."""
    lay = sched["layout"]
    out = []
    for p in range(int(cfg.people)):
        R_bh, t_bh = body_head_pose(sched["yaw"][p], sched["pitch"][p], sched["roll"][p], np.zeros(sched["n"]))
        R_room = lay.R_room_body[p] @ R_bh
        t_room = t_bh @ lay.R_room_body[p].T + lay.head_mm[p]
        T = lay.T_room_cam[p]
        R_cam = T[:3, :3].T @ R_room
        t_cam = (t_room - T[:3, 3]) @ T[:3, :3]
        out.append((R_room, t_room, R_cam, t_cam))
    return out


def _trajectory(cfg: SessionConfig, sched: dict, p: int, R_cam, t_cam):
    n = sched["n"]
    rng = np.random.default_rng([cfg.seed, 37, p])
    tt = np.arange(n) / cfg.fps
    sp = sched["speaking"][p]
    syl = np.clip(np.sin(2 * np.pi * 4.0 * tt + rng.uniform(0, 2 * np.pi)), 0, None) ** 1.5 * sp
    expr = np.zeros((n, 6))
    expr[:, 5] = 0.3 * syl
    edges = np.flatnonzero(np.diff(np.r_[0, sp.astype(int), 0]))
    segs = [(int(a), int(b - 1), "speaking") for a, b in zip(edges[::2], edges[1::2])]
    yaw = rotation_matrix_to_euler(R_cam)[:, 0]
    return Trajectory(R=R_cam, t=t_cam, jaw=0.2 * syl, expression=expr, hand=np.zeros(n),
                      body_yaw=0.25 * (yaw - np.median(yaw)), segments=segs)


def _render_person(folder: str, cfg: SessionConfig, p: int, shared_dir: str) -> str:
    sched = session_schedule(cfg)
    _, _, R_cam, t_cam = _head_poses(cfg, sched)[p]
    name = sched["layout"].names[p]
    rc = RGBDSynthConfig(seed=cfg.seed, scripts=(name,), frames=sched["n"], width=cfg.width, height=cfg.height,
                         fps=cfg.fps, distance_mm=cfg.camera_distance_mm, identity=cfg.identity)
    generate_sequence(Path(folder) / name, name, rc, shared_dir, seq_seed=cfg.seed * 1000 + 101 + p,
                      trajectory=_trajectory(cfg, sched, p, R_cam, t_cam))
    return name


def _eyes_person(folder: str, cfg: SessionConfig, p: int, shared_dir: str, targets_room: np.ndarray,
                 composite_eyes) -> None:
    sched = session_schedule(cfg)
    _, _, R_cam, t_cam = _head_poses(cfg, sched)[p]
    T = sched["layout"].T_room_cam[p]
    tgt_cam = (targets_room - T[:3, 3]) @ T[:3, :3]
    composite_eyes(Path(folder) / sched["layout"].names[p], cfg.seed * 100 + p + 1, cfg.fps,
                   tuple(cfg.gaze_range_deg), shared_dir, R_cam, t_cam, tgt_cam)


def _fixation_points(cfg: SessionConfig, sched: dict, poses, mids: list) -> np.ndarray:
    """``(P, n, 3)`` room-frame fixation point per person and frame: a person's eye midpoint (moving with
    their head), the cup, or one's notes; a saccade takes 2 frames (halfway on the first)."""
    lay = sched["layout"]
    P, n = int(cfg.people), sched["n"]
    eyes = np.stack([poses[q][1] + np.einsum("nij,j->ni", poses[q][0], mids[q]) for q in range(P)])  # (P, n, 3)
    out = np.zeros((P, n, 3))
    for p in range(P):
        tg = sched["target"][p]
        for i in range(n):
            j = tg[i]
            out[p, i] = eyes[j, i] if j < P else (lay.targets[OBJECT_NAME] if j == P else lay.notes_mm[p])
        sw = np.flatnonzero(np.diff(tg)) + 1
        prev = out[p].copy()
        for i in sw:
            out[p, i] = 0.5 * (prev[i - 1] + prev[i])
    return out


def _code() -> tuple[str, ...]:
    return ("synth/session.py", "synth/rgbd/conversation.py", "eyes/head.py", "synth/eyeimages/placement.py", "synth/motion/conversation.py",
            *RGBD_CODE, *EYES_CODE)


def _write_truth(folder: Path, cfg: SessionConfig, sched: dict) -> None:
    lay, P, n = sched["layout"], int(cfg.people), sched["n"]
    labels = [*lay.names, OBJECT_NAME, ELSEWHERE]
    with open(folder / "truth.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(TRUTH_COLUMNS)
        for i in range(n):
            for p in range(P):
                w.writerow([i, f"{i / cfg.fps:.6f}", lay.names[p], labels[sched["target"][p, i]],
                            int(sched["speaking"][p, i])])
    for p, name in enumerate(lay.names):
        write_gestures_csv(folder / name / f"{name}.gestures.csv", sched["gestures"][p])
        sp = sched["speaking"][p].astype(int)
        edges = np.flatnonzero(np.diff(np.r_[0, sp, 0]))
        (folder / name / "speech.csv").write_text(
            "start_s,end_s\n" + "".join(f"{a / cfg.fps:.4f},{b / cfg.fps:.4f}\n" for a, b in zip(edges[::2], edges[1::2])))
    (folder / "layout.json").write_text(json.dumps({
        "config": asdict(cfg), "names": lay.names, "head_mm": lay.head_mm.tolist(),
        "T_room_cam": lay.T_room_cam.tolist(), "targets": {k: v.tolist() for k, v in lay.targets.items()},
        "head_gaze_ratio_yaw_pitch": sched["ratios"].tolist()}, indent=1))


def ensure_session(cache_dir: str | Path, shared_dir: str | Path, cfg: SessionConfig | None = None,
                   n_jobs: int | None = None, *, composite_eyes, eyeball_centres) -> Path:
    """Generate (once, cached) and return the folder of the embedded session (module docstring).

    The eyes are the analysis layer's, handed in (synth/ imports nothing above it): ``composite_eyes(folder,
    seed, fps, gaze_range_deg, shared_dir, R_cam (n, 3, 3), t_cam (n, 3), targets_cam (n, 3))`` renders and
    composites both eyes fixating the targets and writes ``gaze.csv`` (a picklable module-level function:
    it runs in worker processes); ``eyeball_centres(landmarks68_head, shared_dir) -> (2, 3)``."""
    cfg = cfg or SessionConfig()
    entry = CacheEntry(cache_dir, "session_synthetic", asdict(cfg), [code_fingerprint(*_code())], key_length=12)
    reason = entry.verify()
    if reason is not None:
        if reason != "no cache":
            log.warning("session cache %s rebuilt: %s", entry.folder, reason)
        P = int(cfg.people)
        jobs = n_jobs or min(P, os.cpu_count() or 1)
        log.info("generating the embedded session (%d people, %.0f s at %g fps) into %s with %d processes",
                 P, cfg.duration_s, cfg.fps, entry.folder, jobs)
        sched = session_schedule(cfg)
        with entry.build(people=sched["layout"].names) as tmp:
            folder = tmp / "session"
            folder.mkdir()
            Parallel(n_jobs=jobs)(delayed(_render_person)(str(folder), cfg, p, str(shared_dir)) for p in range(P))
            poses = _head_poses(cfg, sched)
            mids = [eyeball_centres(np.load(folder / name / "landmarks_3d_head.npy"), str(shared_dir)).mean(0)
                    for name in sched["layout"].names]
            fix = _fixation_points(cfg, sched, poses, mids)
            Parallel(n_jobs=jobs)(delayed(_eyes_person)(str(folder), cfg, p, str(shared_dir), fix[p], composite_eyes)
                                  for p in range(P))
            _write_truth(folder, cfg, sched)
    return entry.folder / "session"
