"""Frame- and event-level precision / recall / F-score of nod detection (thesis §4.5.4, eq. 4.12)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["PRF", "frame_prf", "event_counts", "prf_from_counts", "mask_to_intervals", "intervals_to_mask", "overlap_fscore",
           "event_prf", "remove_short", "onset_latency"]


class PRF(NamedTuple):
    precision: float
    recall: float
    f1: float
    n_pred: int
    n_true: int


def _f(p: float, r: float) -> float:
    return 2 * p * r / (p + r) if p + r > 0 else 0.0


def frame_prf(y_true, y_pred) -> PRF:
    """Standard frame-level P/R/F of boolean masks (§4.5.4). Empty predictions give precision 0."""
    yt = np.asarray(y_true, dtype=bool)
    yp = np.asarray(y_pred, dtype=bool)
    tp = int(np.sum(yt & yp))
    p = tp / yp.sum() if yp.sum() else 0.0
    r = tp / yt.sum() if yt.sum() else 0.0
    return PRF(float(p), float(r), float(_f(p, r)), int(yp.sum()), int(yt.sum()))


def mask_to_intervals(mask) -> np.ndarray:
    """Runs of True in a boolean mask -> ``(K, 2)`` int array of ``[start, end]`` indices, end inclusive."""
    m = np.asarray(mask, dtype=bool).astype(np.int8)
    d = np.diff(np.concatenate([[0], m, [0]]))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return np.stack([starts, ends], axis=1) if len(starts) else np.zeros((0, 2), dtype=np.int64)


def intervals_to_mask(intervals, n: int) -> np.ndarray:
    """``(K, 2)`` inclusive intervals -> boolean mask of length ``n`` (clipped)."""
    mask = np.zeros(n, dtype=bool)
    for s, e in np.asarray(intervals, dtype=np.int64).reshape(-1, 2):
        mask[max(s, 0):min(e, n - 1) + 1] = True
    return mask


def remove_short(mask, min_len: int = 7) -> np.ndarray:
    """Smoothing of §4.4.3: drop detection runs shorter than ``min_len`` frames."""
    mask = np.asarray(mask, dtype=bool)
    out = mask.copy()
    for s, e in mask_to_intervals(mask):
        if e - s + 1 < min_len:
            out[s:e + 1] = False
    return out


def overlap_fscore(gt, det) -> np.ndarray:
    """Matching F-score ``F^ov_{i,j}`` of every ground-truth interval i and detection j (eq. 4.12).

    ``P^ov = |I_gt ∩ I_d| / |I_gt|``, ``R^ov = |I_gt ∩ I_d| / |I_d|``, ``F^ov = 2 P R / (P + R)``
    (= ``2 |∩| / (|I_gt| + |I_d|)``). Intervals ``(K, 2)`` inclusive -> ``(K_gt, K_det)``.
    """
    g = np.asarray(gt, dtype=np.int64).reshape(-1, 2)
    d = np.asarray(det, dtype=np.int64).reshape(-1, 2)
    inter = np.minimum(g[:, None, 1], d[None, :, 1]) - np.maximum(g[:, None, 0], d[None, :, 0]) + 1
    inter = np.clip(inter, 0, None).astype(np.float64)
    lg = (g[:, 1] - g[:, 0] + 1).astype(np.float64)
    ld = (d[:, 1] - d[:, 0] + 1).astype(np.float64)
    return 2 * inter / (lg[:, None] + ld[None, :])


def event_counts(gt, det, threshold: float = 0.1) -> tuple[int, int, int, int]:
    """``(correct detections, detections, detected ground-truth events, ground-truth events)`` (eq. 4.12),
    to pool events over several sequences."""
    g = np.asarray(gt, dtype=np.int64).reshape(-1, 2)
    d = np.asarray(det, dtype=np.int64).reshape(-1, 2)
    if len(g) == 0 or len(d) == 0:
        return 0, len(d), 0, len(g)
    match = overlap_fscore(g, d) > threshold
    return int(match.any(axis=0).sum()), len(d), int(match.any(axis=1).sum()), len(g)


def prf_from_counts(correct: int, n_det: int, detected: int, n_gt: int) -> PRF:
    """Event P/R/F from pooled :func:`event_counts`."""
    p = correct / n_det if n_det else 0.0
    r = detected / n_gt if n_gt else 0.0
    return PRF(float(p), float(r), float(_f(p, r)), int(n_det), int(n_gt))


def event_prf(gt, det, threshold: float = 0.1) -> PRF:
    """Event-level P/R/F (eq. 4.12): a detection is correct and a ground-truth event detected when
    some pair has ``F^ov > threshold``. ``gt``, ``det``: ``(K, 2)`` inclusive intervals."""
    g = np.asarray(gt, dtype=np.int64).reshape(-1, 2)
    d = np.asarray(det, dtype=np.int64).reshape(-1, 2)
    if len(g) == 0 or len(d) == 0:
        return PRF(0.0, 0.0, 0.0, len(d), len(g))
    match = overlap_fscore(g, d) > threshold
    p = match.any(axis=0).mean()
    r = match.any(axis=1).mean()
    return PRF(float(p), float(r), float(_f(p, r)), len(d), len(g))


def onset_latency(gt, online_mask, threshold: float = 0.1) -> np.ndarray:
    """Latency (frames) of an online detector: for each ground-truth event matched by a detected run
    (``F^ov > threshold``), the first frame at which the causal output is positive inside the run minus
    the event onset. Negative values mean a run that started before the annotated onset.
    """
    g = np.asarray(gt, dtype=np.int64).reshape(-1, 2)
    d = mask_to_intervals(online_mask)
    if len(g) == 0 or len(d) == 0:
        return np.zeros(0)
    F = overlap_fscore(g, d)
    lat = []
    for i in range(len(g)):
        js = np.flatnonzero(F[i] > threshold)
        if len(js):
            lat.append(d[js, 0].min() - g[i, 0])
    return np.asarray(lat, dtype=np.float64)
