"""Frame and event P/R/F (thesis §4.5.4, eq. 4.12) on hand-made intervals."""

from __future__ import annotations

import numpy as np

from nodgaze.nod.detector import causal_min_length
from nodgaze.nod.metrics import (event_counts, event_prf, frame_prf, intervals_to_mask, mask_to_intervals,
                                 onset_latency, overlap_fscore, prf_from_counts, remove_short)


def test_overlap_fscore_by_hand():
    # gt [0, 9] (10 frames), det [5, 24] (20 frames): overlap 5 -> F = 2*5/(10+20) = 1/3
    F = overlap_fscore([[0, 9]], [[5, 24], [30, 40]])
    np.testing.assert_allclose(F, [[1 / 3, 0.0]])


def test_event_prf_thresholds():
    gt = [[0, 9], [50, 69], [100, 119]]
    det = [[5, 24],    # F 1/3 with gt0
           [66, 80],   # overlap 4 with gt1 (20) and det 15: F = 8/35 = 0.2286
           [200, 210]]  # false positive
    e = event_prf(gt, det, 0.1)
    assert (e.precision, e.recall) == (2 / 3, 2 / 3)
    np.testing.assert_allclose(e.f1, 2 / 3)
    e25 = event_prf(gt, det, 0.25)  # only the first pair (1/3) passes
    assert (e25.precision, e25.recall) == (1 / 3, 1 / 3)
    e5 = event_prf(gt, det, 0.5)
    assert e5.f1 == 0.0
    assert event_counts(gt, det, 0.1) == (2, 3, 2, 3)
    assert prf_from_counts(2, 3, 2, 3).f1 == event_prf(gt, det).f1


def test_one_long_detection_matches_multi_nod_parts():
    # a long multi-nod annotated as 3 parts, detected as one run: threshold 0.1 matches all three
    gt = [[0, 9], [10, 19], [20, 29]]
    e = event_prf(gt, [[0, 29]], 0.1)   # F = 2*10/40 = 0.5 for each
    assert (e.precision, e.recall) == (1.0, 1.0)
    assert event_prf(gt, [[0, 29]], 0.5).recall == 0.0  # strict threshold: no match (F = 0.5, not > 0.5)


def test_frame_prf_and_masks():
    yt = intervals_to_mask([[2, 5]], 10)
    yp = intervals_to_mask([[4, 7]], 10)
    f = frame_prf(yt, yp)
    assert (f.precision, f.recall) == (0.5, 0.5)
    np.testing.assert_array_equal(mask_to_intervals(yp), [[4, 7]])
    assert frame_prf(yt, np.zeros(10, bool)).f1 == 0.0


def test_smoothing_removes_short_runs():
    m = np.zeros(40, bool)
    m[2:8] = True     # 6 frames: removed
    m[10:17] = True   # 7 frames: kept
    np.testing.assert_array_equal(mask_to_intervals(remove_short(m, 7)), [[10, 16]])
    # causal: positive from the 7th frame of a run on, using only the past
    c = causal_min_length(m, 7)
    np.testing.assert_array_equal(mask_to_intervals(c), [[16, 16]])


def test_onset_latency():
    gt = [[10, 40]]
    online = intervals_to_mask([[18, 40]], 60)
    np.testing.assert_array_equal(onset_latency(gt, online), [8.0])
