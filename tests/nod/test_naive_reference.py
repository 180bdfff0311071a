"""The per-window naive reference (tests/nod/naive_reference.py) and the batched detector give the same
decisions on an SVM of the cross-generator recipe (RelRot-AxisDist, linear, nod + shake, a tuned decoder:
the pair whose speed benchmarks/bench_nod.py compares; the shipped model is the temporal CNN)."""

from __future__ import annotations

import numpy as np

from nodgaze.nod.detector import NodDetector
from nodgaze.synth.motion import TrackerNoise, generate_conversation, generate_dataset
from nodgaze.synth.motion.settings import setting_config

from .naive_reference import naive_decisions, naive_predict


def test_naive_per_window_detector_equals_the_batched_one():
    train = generate_dataset(4, setting_config("conversation", duration_s=60.0), seed=1)
    det = NodDetector(features="relrot_axisdist", kernel="linear", classes=("nod", "shake"), cv=3, positives="all",
                      smooth=5, threshold_on=0.5, threshold_off=-0.25).fit([d.pose for d in train],
                                                                           [d.gestures for d in train])
    cfg = setting_config("conversation", duration_s=60.0,
                         params={"noise": TrackerNoise(lost_per_min=0.0).__dict__})
    seq = generate_conversation(cfg, seed=5)
    pose, gestures = seq.pose, seq.gestures
    assert len(gestures) >= 3  # the stretch holds gestures to decide on
    fast = det.decision_function(pose)
    slow = naive_decisions(det, pose.R, pose.t)
    assert np.array_equal(np.isnan(fast), np.isnan(slow))
    ok = np.isfinite(fast)
    assert ok.sum() > 0.9 * len(pose.R)
    np.testing.assert_allclose(slow[ok], fast[ok], rtol=1e-7, atol=1e-7)
    lab_fast = det.predict(pose)
    lab_slow = naive_predict(det, pose.R, pose.t)
    np.testing.assert_array_equal(lab_slow, lab_fast)
    assert (lab_fast > 0).sum() > 30  # some frames are detected as gestures, so equality is not trivial
