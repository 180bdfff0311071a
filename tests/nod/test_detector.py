"""The detector and the protocols on small generated conversations (thesis §4.5-4.6)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import ConfigError
from nodgaze.nod.data import Record
from nodgaze.nod.detector import NodDetector, frame_labels, training_mask
from nodgaze.nod.protocols import loso_folds, rotate_viewpoint, run_folds
from .helpers import nod_defaults
from nodgaze.synth.motion import MotionConfig, generate_dataset

SMALL_GRID = {"linear": {"C": [0.01, 0.1]}, "rbf": {"C": [1.0], "gamma": [0.005, 0.02]}}


@pytest.fixture(scope="module")
def records():
    ds = generate_dataset(4, MotionConfig(duration_s=75.0, shake_rate=(3.0, 3.0)), seed=7)
    return [Record(d.person, d.person, d.pose, d.gestures) for d in ds]


@pytest.fixture(scope="module")
def loso_metrics(records):
    s = nod_defaults(feature_sets=("baseline", "relrot_axisdist"), kernels=("linear",), primary_kernel="linear",
                    grid=SMALL_GRID, viewpoint_angles=(20.0,), viewpoint_axes=("pitch",), max_pos=600)
    metrics, outs = run_folds(loso_folds(records), s, log=lambda *_: None)
    return metrics, outs


def test_training_selection_section_4_5_6(records):
    r = records[0]
    n = len(r.pose)
    y, obvious, annotated = frame_labels(0, n, r.gestures)
    ok = training_mask(0, n, r.gestures, 7)
    g = next(g for g in r.gestures if g.label == "nod")
    assert not ok[g.start_frame - 7:g.start_frame + 8].any() and not ok[g.end_frame - 7:g.end_frame + 8].any()
    det = NodDetector(neg_ratio=2.0, max_pos=10_000)
    banks = [det.bank(x.pose) for x in records[:2]]
    X, yy, groups = det.training_samples(banks, [x.pose for x in records[:2]], [x.gestures for x in records[:2]])
    assert (yy == 0).sum() == 2 * (yy == 1).sum()
    assert np.isfinite(X).all() and set(np.unique(groups)) == {0, 1}


def test_subtle_positives_and_augmented_copies(records):
    """positives="all" adds exactly the subtle-gesture frames; augmented copies keep their original's CV group."""
    from nodgaze.nod.detector import frame_labels

    seqs, ges = [x.pose for x in records[:2]], [x.gestures for x in records[:2]]
    banks = [NodDetector().bank(s) for s in seqs]
    big = dict(neg_ratio=0.5, max_pos=100_000)
    _, y_ob, _ = NodDetector(**big).training_samples(banks, seqs, ges)
    _, y_all, _ = NodDetector(positives="all", **big).training_samples(banks, seqs, ges)
    n_subtle = 0
    for b, s, g in zip(banks, seqs, ges):
        y, obvious, _ = frame_labels(0, len(s), g)
        ok = b.valid & training_mask(0, len(s), g, 7)
        n_subtle += int((ok & (y > 0) & ~obvious).sum())
    assert n_subtle > 50 and (y_all == 1).sum() == (y_ob == 1).sum() + n_subtle
    plain = NodDetector(kernel="linear", grid=SMALL_GRID, cv=2, max_pos=5000).fit(seqs, ges, banks=banks)
    det = NodDetector(kernel="linear", grid=SMALL_GRID, cv=2, max_pos=5000,
                      augment={"copies": 1, "time_warp": (0.8, 1.25), "amp_scale": (0.7, 1.4), "axis_jitter_deg": 10.0})
    det.fit(seqs, ges, banks=banks)
    # one copy of every sequence: about twice the positives (time warping changes the gestures' lengths)
    assert 1.6 < det.n_train_["pos"] / plain.n_train_["pos"] < 2.4, (det.n_train_, plain.n_train_)


def test_loso_event_f1_above_bound(loso_metrics):
    m, _ = loso_metrics
    assert m["relrot_axisdist_linear_event_f1"] > 0.6
    assert m["relrot_axisdist_linear_frame_f1"] > 0.45
    assert m["relrot_axisdist_linear_n_true_events"] > 30


def test_viewpoint_change_leaves_relrot_unchanged(loso_metrics):
    m, _ = loso_metrics
    assert m["viewpoint20_relrot_axisdist_event_f1"] == m["relrot_axisdist_linear_event_f1"]
    assert m["viewpoint_pitch20_relrot_axisdist_linear_frame_f1"] == m["relrot_axisdist_linear_frame_f1"]


def test_shake_and_online_outputs(loso_metrics):
    m, outs = loso_metrics
    assert 0.2 < m["shake_event_f1"] <= 1.0
    assert m["online_event_f1"] > 0.3
    assert 0 <= m["online_latency_frames"] <= 40
    assert ("relrot_axisdist", "linear") in outs.scores and len(outs.linear_coefs["relrot_axisdist"]) == 4


def test_linear_weights_favour_pitch_band(loso_metrics):
    _, outs = loso_metrics
    w = np.mean(outs.linear_coefs["relrot_axisdist"], axis=0)
    pitch = w[16:32]
    # relative pitch at 1-4 Hz (bins 1..4 of a 31-frame window at 30 fps) votes for a nod (Fig. 4.13)
    assert pitch[1:5].max() > 0 and pitch[1:5].max() >= np.abs(w[:16]).max()


def test_rotate_viewpoint(records):
    seq = records[0].pose
    r = rotate_viewpoint(seq, "pitch", 20.0)
    ok = seq.tracked
    np.testing.assert_allclose(np.linalg.norm(r.t[ok], axis=1), np.linalg.norm(seq.t[ok], axis=1))


def test_bad_settings_raise_config_error():
    for bad in ({"m": 0}, {"kernels": ["poly"]}, {"neg_ratio": -1}, {"feature_sets": ["x"]},
                {"thresholds": [0.5]}, {"grid": {"linear": {"C": []}, "rbf": {"C": [1], "gamma": [1]}}}):
        with pytest.raises(ConfigError) as e:
            nod_defaults(**bad)
        assert "nod." in str(e.value)



def test_linear_fast_decision_equals_the_svc(records):
    """The primal-weight decision values of a linear detector equal scikit-learn's (binary and 3-class)."""
    seqs, ges = [x.pose for x in records[:3]], [x.gestures for x in records[:3]]
    for classes in (("nod",), ("nod", "shake")):
        det = NodDetector(kernel="linear", grid=SMALL_GRID, cv=2, max_pos=400, classes=classes).fit(seqs, ges)
        b = det.bank(records[3].pose)
        ref = det.classifier_.decision_function(b.X[b.valid])
        np.testing.assert_allclose(det.decision_function(records[3].pose, b)[b.valid], ref, atol=1e-9)
