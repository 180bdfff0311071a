"""Training-data augmentation of pose sequences (nodgaze.nod.augment): each transform does what it claims,
measured on a generated nod."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.posedata.pose_csv import Gesture, PoseSequence
from nodgaze.geometry import rotation_matrix_to_rodrigues
from nodgaze.nod.augment import Augment, augment_sequences, jitter_axes, scale_amplitude, time_warp
from nodgaze.nod.features import relative_transform
from nodgaze.synth.motion.conversation import body_head_pose

FPS, N = 30.0, 240


def _nod_sequence(hz=2.0, amp=8.0):
    pitch = np.zeros(N)
    a, b = 60, 60 + int(round(3 / hz * FPS))  # three cycles
    tau = np.arange(b - a) / FPS
    pitch[a:b] = -amp * 0.5 * (1 - np.cos(2 * np.pi * hz * tau))
    R, t = body_head_pose(np.zeros(N), pitch, np.zeros(N), np.zeros(N))
    t = t + [0.0, 0.0, 900.0]
    f = np.arange(N)
    return PoseSequence(f, f / FPS, np.ones(N, bool), R, t, "nod"), [Gesture(a, b - 1, "nod", "obvious")], pitch


def _pitch_of(seq):
    return np.degrees(rotation_matrix_to_rodrigues(seq.R)[:, 0])


def _dominant_hz(x, fps):
    x = x - x.mean()
    f = np.fft.rfftfreq(len(x), 1 / fps)
    return f[np.argmax(np.abs(np.fft.rfft(x))[1:]) + 1]


def test_time_warp_slows_the_nod_and_scales_its_frames():
    seq, ges, _ = _nod_sequence(hz=2.0)
    w, g = time_warp(seq, ges, 1.25)
    assert abs(len(w) - round((N - 1) * 1.25) - 1) <= 1
    assert g[0].start_frame == round(ges[0].start_frame * 1.25) and abs(g[0].end_frame - ges[0].end_frame * 1.25) <= 1
    a, b = g[0].start_frame, g[0].end_frame
    hz = _dominant_hz(_pitch_of(w)[a:b + 1], FPS)
    assert abs(hz - 2.0 / 1.25) < 0.12, hz


def test_amplitude_scaling_about_the_neck_pivot():
    seq, ges, pitch = _nod_sequence(amp=8.0)
    s = scale_amplitude(seq, 1.5)
    # excursion from the mean orientation scales by 1.5 (the mean is near the rest pose)
    ex0 = np.ptp(_pitch_of(seq))
    ex1 = np.ptp(_pitch_of(s))
    assert abs(ex1 / ex0 - 1.5) < 0.02, (ex0, ex1)
    p = np.array([0.0, -100.0, -90.0])  # the neck pivot stays where it was in the camera frame
    np.testing.assert_allclose(seq.R @ p + seq.t, s.R @ p + s.t, atol=1e-9)


def test_axis_jitter_rotates_the_relative_rotation_axis_keeps_its_angle():
    from scipy.spatial.transform import Rotation

    seq, _, _ = _nod_sequence()
    Q = Rotation.from_rotvec(np.radians([0.0, 8.0, 5.0])).as_matrix()
    j = jitter_axes(seq, Q)
    R0, _ = relative_transform(seq.R, seq.t, 3)
    R1, _ = relative_transform(j.R, j.t, 3)
    ok = np.isfinite(R0).all(axis=(1, 2))
    a0 = np.linalg.norm(rotation_matrix_to_rodrigues(R0[ok]), axis=1)
    a1 = np.linalg.norm(rotation_matrix_to_rodrigues(R1[ok]), axis=1)
    np.testing.assert_allclose(a0, a1, atol=1e-9)
    np.testing.assert_allclose(R1[ok], np.swapaxes(Q, 0, 1) @ R0[ok] @ Q, atol=1e-9)


def test_augment_sequences_copies_and_bad_ranges():
    seq, ges, _ = _nod_sequence()
    aug = Augment(copies=2, time_warp=(0.8, 1.25), amp_scale=(0.7, 1.4), axis_jitter_deg=10.0)
    s, g = augment_sequences([seq], [ges], aug, np.random.default_rng(0))
    assert len(s) == 2 and all(len(x) == 1 and x[0].label == "nod" for x in g)
    assert not np.allclose(s[0].R[:200], s[1].R[:200])
    with pytest.raises(ValueError, match="time_warp"):
        Augment(copies=1, time_warp=(1.2, 0.8))
