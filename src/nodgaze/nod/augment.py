"""Training-data augmentation of pose sequences for the nod detectors (beyond the thesis; docs/nod.md,
"Augmentation").

Three label-preserving transforms of a tracked pose sequence ``(R_t, t_t)`` and its gesture intervals,
each drawn per copy from the ranges of :class:`Augment`:

- **time warping** by a factor ``r`` (``time_warp``): the motion is replayed ``r`` times slower
  (``r > 1``: nods of lower frequency and longer duration), resampled to the sequence's own frame rate
  (SLERP of R, linear t: :func:`nodgaze.nod.features.resample_pose`); gesture frames are scaled by ``r``;
- **amplitude scaling** by ``s`` (``amp_scale``): every rotation is moved ``s`` times as far from the
  sequence's mean head orientation ``R_ref`` on the geodesic, ``R'_t = R_ref exp(s log(R_ref^T R_t))``,
  and the translation is changed so that a pivot point ``p`` in head coordinates (the neck pivot of
  :mod:`nodgaze.synth.motion`, 100 mm below and 90 mm behind the face origin) stays where it was,
  ``t'_t = t_t + (R_t - R'_t) p`` — a head rotating about its neck with larger or smaller excursions;
- **axis jitter** by a random rotation ``Q`` of angle ``<= axis_jitter_deg`` (``axis_jitter_deg``):
  ``R'_t = R_t Q``, i.e. the tracker's head frame is tilted by ``Q`` relative to the anatomical one;
  the relative rotations of eq. 4.4 become ``Q^T R_{t-m,t} Q``, a nod about a slightly different axis.

Untracked frames stay untracked. The transforms are hand-written here: no library augments rigid-pose
sequences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from nodgaze.nod.features import resample_gaze, resample_pose, sequence_fps
from nodgaze.posedata.pose_csv import Gesture, PoseSequence

__all__ = ["Augment", "time_warp", "scale_amplitude", "jitter_axes", "augment_sequences"]

NECK_PIVOT_MM = (0.0, -100.0, -90.0)


@dataclass
class Augment:
    """Ranges of the augmentation (``nod.augment``); ``copies = 0`` disables it."""

    copies: int = 0
    time_warp: tuple = (1.0, 1.0)
    amp_scale: tuple = (1.0, 1.0)
    axis_jitter_deg: float = 0.0

    def __post_init__(self):
        self.copies = int(self.copies)
        self.time_warp = tuple(float(x) for x in self.time_warp)
        self.amp_scale = tuple(float(x) for x in self.amp_scale)
        if self.copies < 0:
            raise ValueError(f"copies must be >= 0, got {self.copies}")
        if len(self.time_warp) != 2 or not 0 < self.time_warp[0] <= self.time_warp[1]:
            raise ValueError(f"time_warp must be (lo, hi) with 0 < lo <= hi, got {self.time_warp}")
        if len(self.amp_scale) != 2 or not 0 < self.amp_scale[0] <= self.amp_scale[1]:
            raise ValueError(f"amp_scale must be (lo, hi) with 0 < lo <= hi, got {self.amp_scale}")
        if not 0 <= float(self.axis_jitter_deg) < 90:
            raise ValueError(f"axis_jitter_deg must be in [0, 90), got {self.axis_jitter_deg}")


def time_warp(seq: PoseSequence, gestures, r: float) -> tuple[PoseSequence, list]:
    """The sequence replayed ``r`` times slower at its own frame rate; gesture frames scaled by ``r``."""
    fps = sequence_fps(seq.time_s, 30.0)
    time_s = (seq.time_s - seq.time_s[0]) * r
    R, t, ok, new_t = resample_pose(seq.R, seq.t, seq.tracked, time_s, fps)
    n = len(new_t)
    frame = np.arange(n)
    f0 = int(seq.frame[0])
    ges = []
    for g in gestures:
        a = int(round((g.start_frame - f0) * r))
        b = min(int(round((g.end_frame - f0) * r)), n - 1)
        if b > a:
            ges.append(Gesture(a, b, g.label, g.strength))
    gaze = None if seq.gaze is None else resample_gaze(seq.gaze, time_s, new_t)
    return PoseSequence(frame, frame / fps, ok, R, t, seq.name, gaze), ges


def _mean_rotation(R: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(R).mean().as_matrix()


def scale_amplitude(seq: PoseSequence, s: float, pivot_mm=NECK_PIVOT_MM) -> PoseSequence:
    """``R' = R_ref exp(s log(R_ref^T R))`` about the mean orientation, the head-frame ``pivot_mm`` kept fixed."""
    ok = seq.tracked & np.isfinite(seq.R).all(axis=(1, 2))
    R, t = seq.R.copy(), seq.t.copy()
    if ok.sum() >= 1:
        R_ref = _mean_rotation(seq.R[ok])
        rv = Rotation.from_matrix(np.einsum("ji,njk->nik", R_ref, seq.R[ok])).as_rotvec()
        R[ok] = R_ref @ Rotation.from_rotvec(s * rv).as_matrix()
        p = np.asarray(pivot_mm, dtype=np.float64)
        t[ok] = seq.t[ok] + (seq.R[ok] - R[ok]) @ p
    return PoseSequence(seq.frame, seq.time_s, seq.tracked, R, t, seq.name, seq.gaze)


def jitter_axes(seq: PoseSequence, Q: np.ndarray) -> PoseSequence:
    """``R' = R Q``: the head frame tilted by ``Q`` (relative rotations become ``Q^T R_rel Q``)."""
    return PoseSequence(seq.frame, seq.time_s, seq.tracked, seq.R @ Q, seq.t.copy(), seq.name, seq.gaze)


def _random_rotation(rng: np.random.Generator, max_deg: float) -> np.ndarray:
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    return Rotation.from_rotvec(axis * np.radians(rng.uniform(0.0, max_deg))).as_matrix()


def augment_sequences(sequences, gestures, aug: Augment, rng: np.random.Generator) -> tuple[list, list]:
    """``aug.copies`` augmented copies of every sequence (time warp, then amplitude, then axis jitter, each
    drawn uniformly from its range); returns the copies only ``(sequences, gestures)``."""
    out_s, out_g = [], []
    for _ in range(aug.copies):
        for seq, ges in zip(sequences, gestures):
            r = rng.uniform(*aug.time_warp)
            s = rng.uniform(*aug.amp_scale)
            q = _random_rotation(rng, float(aug.axis_jitter_deg))
            a, g = time_warp(seq, ges, r) if aug.time_warp != (1.0, 1.0) else (seq, list(ges))
            if aug.amp_scale != (1.0, 1.0):
                a = scale_amplitude(a, s)
            if aug.axis_jitter_deg > 0:
                a = jitter_axes(a, q)
            out_s.append(a)
            out_g.append(g)
    return out_s, out_g
