"""Guard: a trained nod detector beats a detector that ignores the poses and fires periodically.

The periodic detector (an event of L frames every P frames from phase φ) is tuned on the *same training
sequences* for the best pooled event F (overlap 0.1, eq. 4.12); both are scored on the held-out persons.
A detector that learnt nothing about head motion reaches 0.24-0.44 on these conversations (issue 19), so
the old bounds "F > 0.2-0.3" could not tell. ``NODGAZE_GUARD_SWAP=1`` replaces the trained detector's
output by the periodic one (the check that this guard can fail).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from nodgaze.nod.data import Record
from nodgaze.nod.metrics import event_counts, intervals_to_mask, mask_to_intervals, prf_from_counts
from nodgaze.nod.protocols import _truth
from nodgaze.synth.motion import MotionConfig, generate_dataset
from .helpers import nod_defaults

SWAP = bool(os.environ.get("NODGAZE_GUARD_SWAP"))


def _periodic(n: int, period: int, length: int, phase: int) -> np.ndarray:
    starts = np.arange(phase, n, period)
    iv = np.stack([starts, np.minimum(starts + length - 1, n - 1)], axis=1)
    return intervals_to_mask(iv, n)


def _pooled_f(truths, preds) -> float:
    c = np.zeros(4, dtype=np.int64)
    for (gt, _), pred in zip(truths, preds):
        c += np.asarray(event_counts(gt, mask_to_intervals(pred), 0.1))
    return prf_from_counts(*c).f1


def tune_periodic(records) -> tuple[tuple[int, int, int], float]:
    """The (period, length, phase) with the best pooled event F on ``records``."""
    truths = [_truth(r, "nod") for r in records]
    best, best_f = None, -1.0
    for period in range(20, 301, 10):
        for length in (8, 12, 16, 24, 32, 48):
            if length >= period:
                continue
            for phase in range(0, period, max(1, period // 6)):
                f = _pooled_f(truths, [_periodic(len(r.pose), period, length, phase) for r in records])
                if f > best_f:
                    best, best_f = (period, length, phase), f
    return best, best_f


@pytest.fixture(scope="module")
def split():
    ds = generate_dataset(5, MotionConfig(duration_s=75.0), seed=11)
    recs = [Record(d.person, d.person, d.pose, d.gestures) for d in ds]
    return recs[:3], recs[3:]


def test_trained_detector_beats_a_tuned_periodic_detector(split):
    train, test = split
    s = nod_defaults(kernels=("linear",), primary_kernel="linear", max_pos=800,
                     grid={"linear": {"C": [0.01, 0.1]}})
    det = s.detector("relrot_axisdist", "linear").fit([r.pose for r in train], [r.gestures for r in train])
    (period, length, phase), f_train_periodic = tune_periodic(train)
    truths = [_truth(r, "nod") for r in test]
    periodic = [_periodic(len(r.pose), period, length, phase) for r in test]
    preds = []
    for r in test:
        b = det.bank(r.pose)
        preds.append(det.decoder().decode(det.margins(r.pose, b), b.rate_ratio) == 1)
    if SWAP:
        preds = periodic
    f_model, f_periodic = _pooled_f(truths, preds), _pooled_f(truths, periodic)
    n_nods = sum(len(t[0]) for t in truths)
    print(f"event F: trained {f_model:.3f}, periodic {f_periodic:.3f} (train {f_train_periodic:.3f}, {period}/{length}/{phase}), {n_nods} nods")
    assert n_nods >= 10, n_nods
    # a clear margin: 0.2 event F above the periodic detector (it reaches 0.2-0.45 here) and above 0.5
    assert f_model > f_periodic + 0.2 and f_model > 0.5, (f_model, f_periodic, (period, length, phase),
                                                          f_train_periodic)
