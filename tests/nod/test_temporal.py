"""The temporal CNN (nodgaze.nod.temporal): it learns nods, its online twin is causal, and it survives a
model file (skops, no pickle) bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.nod.metrics import event_prf, mask_to_intervals
from nodgaze.nod.model_io import load_model, save_model
from nodgaze.nod.temporal import TemporalNodDetector
from nodgaze.synth.motion import generate_dataset
from nodgaze.synth.motion.settings import setting_config


@pytest.fixture(scope="module")
def test_set():
    return generate_dataset(3, setting_config("conversation", duration_s=90.0), seed=11)


@pytest.fixture(scope="module")
def data(test_set):
    train = generate_dataset(12, setting_config("conversation", duration_s=90.0), seed=3)
    return train, test_set


@pytest.fixture(scope="module")
def cnns(data):
    train, _ = data
    poses, ges = [d.pose for d in train], [d.gestures for d in train]
    off = TemporalNodDetector(epochs=30, positives="all").fit(poses, ges)
    on = TemporalNodDetector(epochs=30, positives="all", causal=True).fit(poses, ges)
    return off, on


@pytest.fixture(scope="module")
def quick_cnns(test_set):
    """Briefly trained twins (2 persons, 3 epochs) for the tests of structure, not of learning: causality and
    the model file do not depend on how well the network has learnt."""
    train = generate_dataset(2, setting_config("conversation", duration_s=60.0), seed=5)
    poses, ges = [d.pose for d in train], [d.gestures for d in train]
    off = TemporalNodDetector(epochs=3, positives="all").fit(poses, ges)
    on = TemporalNodDetector(epochs=3, positives="all", causal=True).fit(poses, ges)
    return off, on


def _nod_f(det, test) -> float:
    tp = npred = ntrue = 0
    for d in test:
        f0 = int(d.pose.frame[0])
        gt = [(g.start_frame - f0, g.end_frame - f0) for g in d.gestures if g.label == "nod"]
        e = event_prf(gt, mask_to_intervals(det.predict(d.pose) == 1), 0.1)
        tp += round(e.precision * e.n_pred)
        npred += e.n_pred
        ntrue += e.n_true
        assert e.n_true > 0
    p, r = tp / max(npred, 1), tp / max(ntrue, 1)
    return 2 * p * r / max(p + r, 1e-9)


@pytest.mark.slow  # ~55 s of training on an idle machine; the structure tests below stay in the default suite
def test_cnn_finds_the_nods_of_new_persons(data, cnns):
    # measured: offline 0.78, online 0.52 (12 x 90 s training, 30 epochs, 3 new persons x 90 s)
    off, on = cnns
    assert _nod_f(off, data[1]) >= 0.7
    assert _nod_f(on, data[1]) >= 0.4


def test_online_twin_is_causal(test_set, quick_cnns):
    """Margins up to frame t do not change when every frame after t is replaced."""
    off, on = quick_cnns
    seq = test_set[0].pose
    t = 700
    other = test_set[1].pose
    from nodgaze.posedata.pose_csv import PoseSequence

    R, tt = seq.R.copy(), seq.t.copy()
    R[t + 1:], tt[t + 1:] = other.R[t + 1:len(seq)], other.t[t + 1:len(seq)]
    mixed = PoseSequence(seq.frame, seq.time_s, seq.tracked, R, tt, seq.name)
    a, b = on.margins(seq), on.margins(mixed)
    # frames before t - max_gap: gap bridging and the relative transform look at most max_gap frames ahead
    k = t - on.max_gap
    np.testing.assert_allclose(a[:k], b[:k], atol=1e-5)
    assert on.decoder().causal and not off.decoder().causal
    # the offline network does look ahead (its receptive field is centred)
    c, d = off.margins(seq), off.margins(mixed)
    assert np.nanmax(np.abs(c[k - 40:k] - d[k - 40:k])) > 1e-3


def test_model_file_roundtrip_and_damaged_weights(test_set, quick_cnns, tmp_path):
    import skops.io as sio

    off, on = quick_cnns
    p = save_model(tmp_path / "cnn.skops", off, {"m": 3}, online=on, info={"trained_on": "test"})
    assert not sio.get_untrusted_types(file=p)  # plain types only: no torch object, no pickle
    back = load_model(p, bundle=True)
    seq = test_set[0].pose
    np.testing.assert_array_equal(back["detector"].margins(seq), off.margins(seq))
    np.testing.assert_array_equal(back["online"].margins(seq), on.margins(seq))
    assert back["online"].causal and back["detector"].kernel == "temporal_cnn"
    assert [g.start_frame for g in back["detector"].detect(seq)] == [g.start_frame for g in off.detect(seq)]

    state = off.to_state()
    state["weights"]["0.weight"] = state["weights"]["0.weight"][:, :2]  # a misshapen tensor
    sio.dump({"format": "nodgaze.nod/3", "detector": state, "online": None}, tmp_path / "bad.skops")
    with pytest.raises(DataError, match="bad.skops.*temporal-CNN"):
        load_model(tmp_path / "bad.skops")


def test_fit_leaves_torch_threads_as_they_were(test_set):
    import torch

    before = torch.get_num_threads()
    train = test_set[:1]
    TemporalNodDetector(epochs=1).fit([d.pose for d in train], [d.gestures for d in train])
    assert torch.get_num_threads() == before

