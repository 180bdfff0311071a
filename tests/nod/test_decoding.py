"""Event decoding (nodgaze.nod.decoding): the thesis's rule as a special case, hysteresis, and the three
cases a carried-over detector must survive — with the shipped model (docs/nod.md, "Event decoding")."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.posedata.pose_csv import PoseSequence
from nodgaze.geometry import FRONTAL_R, rodrigues_to_rotation_matrix
from nodgaze.nod.decoding import Decoder, class_margins, hysteresis, moving_average
from nodgaze.nod.metrics import event_prf, remove_short
from nodgaze.synth.motion.conversation import body_head_pose


def test_thesis_rule_is_the_special_case():
    rng = np.random.default_rng(0)
    dec = np.convolve(rng.standard_normal(600), np.ones(9) / 3, mode="same")
    out = Decoder(1, 0.0, 0.0, 7).decode(dec)
    np.testing.assert_array_equal(out == 1, remove_short(dec > 0, 7))


def test_hysteresis_and_smoothing():
    s = np.array([-1, 0.2, 0.3, 0.2, -1, 0.2, 0.8, 0.2, 0.1, -1.0])
    np.testing.assert_array_equal(hysteresis(s, 0.5, 0.0), [0, 0, 0, 0, 0, 1, 1, 1, 1, 0])
    np.testing.assert_array_equal(hysteresis(s, 0.5, 0.0, causal=True), [0, 0, 0, 0, 0, 0, 1, 1, 1, 0])
    x = np.array([0.0, 3.0, 0.0, np.nan, 0.0])
    np.testing.assert_allclose(moving_average(x, 3)[:3], [1.5, 1.0, 1.5])
    assert np.isnan(moving_average(x, 3)[3])
    np.testing.assert_allclose(moving_average(x, 2, causal=True)[:3], [0.0, 1.5, 1.5])
    # one-vs-rest scores -> margins: positive exactly where the class wins
    m = class_margins(np.array([[2.2, 1.1, -0.3], [0.1, 2.3, 0.9]]))
    np.testing.assert_allclose(m, [[-1.1, -2.5], [1.4, -1.4]])
    with pytest.raises(ValueError, match="threshold_off"):
        Decoder(1, 0.0, 0.5, 7)


FPS = 30.0


def _sequence(yaw, pitch, seed=0):
    """Poses of a seated person seen frontally at 1 m, with the measured HeadFusion jitter (0.21 deg, 0.3 mm)."""
    n = len(yaw)
    rng = np.random.default_rng(seed)
    R_bh, t_bh = body_head_pose(yaw, pitch, np.zeros(n), np.zeros(n))
    R = FRONTAL_R @ R_bh @ rodrigues_to_rotation_matrix(np.radians(0.21) * rng.standard_normal((n, 3)))
    t = (FRONTAL_R @ t_bh[..., None])[..., 0] + [0.0, 0.0, 1000.0] + 0.3 * rng.standard_normal((n, 3))
    f = np.arange(n)
    return PoseSequence(f, f / FPS, np.ones(n, bool), R, t, "case")


def _nod(n_frames, cycles, amp):
    tau = np.arange(n_frames) / (n_frames - 1)
    return -amp * 0.5 * (1 - np.cos(2 * np.pi * cycles * tau))


@pytest.fixture(scope="module")
def shipped():
    from nodgaze.nod.model_io import load_model, shipped_model_path

    return load_model(shipped_model_path())


def _events(det, seq, label):
    return [(g.start_frame, g.end_frame) for g in det.detect(seq) if g.label == label]


def test_nod_shorter_than_the_window(shipped):
    n = 300
    pitch = np.zeros(n)
    pitch[150:161] = _nod(11, 1, 10.0)  # one 11-frame (0.37 s) nod; the window is 31 frames
    nods = _events(shipped, _sequence(np.zeros(n), pitch), "nod")
    assert event_prf([(150, 160)], nods, 0.1).f1 == 1.0
    assert _events(shipped, _sequence(np.zeros(n), pitch), "shake") == []


def test_two_nods_close_together(shipped):
    n = 360
    pitch = np.zeros(n)
    pitch[120:144] = _nod(24, 2, 8.0)   # two 2-cycle nods at 2.5 Hz, 0.8 s apart
    pitch[168:192] = _nod(24, 2, 8.0)
    nods = _events(shipped, _sequence(np.zeros(n), pitch, seed=1), "nod")
    e = event_prf([(120, 143), (168, 191)], nods, 0.1)
    assert e.recall == 1.0 and e.precision == 1.0, nods


def test_shake_inside_a_turn(shipped):
    n = 420
    yaw = np.zeros(n)
    t = np.arange(n)
    up = np.clip((t - 90) / 24, 0, 1)
    back = np.clip((t - 300) / 30, 0, 1)
    yaw += 40.0 * 0.5 * (1 - np.cos(np.pi * up)) * (1 - 0.5 * (1 - np.cos(np.pi * back)))  # turn, hold, return
    tau = np.arange(30) / 29
    yaw[180:210] += 8.0 * np.sin(2 * np.pi * 3 * tau) * np.sin(np.pi * tau) ** 0.5  # 3-cycle shake, 3 Hz
    seq = _sequence(yaw, np.zeros(n), seed=2)
    shakes = _events(shipped, seq, "shake")
    assert event_prf([(180, 209)], shakes, 0.1).f1 == 1.0, shakes
    assert _events(shipped, seq, "nod") == []


def test_moving_average_on_sequences_shorter_than_the_window():
    """A 5-frame input with a 9-frame smoothing (the shipped decoder's) used to fail on a shape mismatch."""
    from nodgaze.nod.decoding import moving_average

    x = np.array([1.0, 2.0, np.nan, 4.0, 5.0])
    for causal in (False, True):
        y = moving_average(x, 9, causal)
        assert y.shape == (5,) and np.isnan(y[2])
    np.testing.assert_allclose(moving_average(x, 9)[[0, 4]], [3.0, 3.0])  # the window covers all 4 values
    np.testing.assert_allclose(moving_average(x, 9, True)[[0, 1, 4]], [1.0, 1.5, 3.0])
    # long inputs: identical to numpy's centred "same" convolution
    z = np.random.default_rng(0).normal(size=50)
    np.testing.assert_allclose(moving_average(z, 5), np.convolve(z, np.ones(5), mode="same") / np.convolve(
        np.ones(50), np.ones(5), mode="same"))
