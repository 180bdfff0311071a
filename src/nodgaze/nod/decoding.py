"""Per-frame classifier scores -> gesture events: smoothing, hysteresis, minimum length (thesis §4.4.3).

The thesis removes detections shorter than 7 frames from the per-frame SVM output (§4.4.3). On motion
the detector was not trained on, three cases break that rule (docs/nod.md, "Event decoding"): a nod
shorter than the window (its positive run is short and ragged), two nods close together (one long run or
two fragments), and a shake inside a head turn (the turn flips frames between nod, shake and none). The
decoder works on the per-class **margin** ``s_c(t)``: the decision value of class ``c`` minus the largest
of the other classes (binary detector: the SVM decision value itself), so ``s_c > 0`` is exactly "the
classifier says c" and the thesis's rule is the special case ``smooth = 1``, both thresholds 0:

1. ``smooth``: moving average of ``s_c`` over ``smooth`` frames (centred offline, trailing online);
2. hysteresis: a run of frames with ``s_c > threshold_off`` is an event iff it reaches
   ``s_c > threshold_on`` somewhere (online: from the first frame where it has reached it);
   ``threshold_off <= threshold_on``;
3. runs shorter than ``min_len`` frames are dropped (online: a frame is reported once its run has lasted
   ``min_len`` frames, :func:`nodgaze.nod.detector.causal_min_length`); where two classes are active, the
   larger margin wins.

All lengths are in frames at the model rate and scaled by ``rate_ratio`` (sequence fps / model fps).
The shipped model's values were tuned on held-out generator settings (docs/nod.md), never on the test
setting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nodgaze.nod.metrics import mask_to_intervals, remove_short

__all__ = ["Decoder", "class_margins", "moving_average", "hysteresis", "causal_min_length"]


def causal_min_length(mask, min_len: int = 7) -> np.ndarray:
    """Causal smoothing: frame t is positive iff the positive run ending at t has >= ``min_len`` frames."""
    mask = np.asarray(mask, dtype=bool)
    idx = np.arange(len(mask))
    last_neg = np.maximum.accumulate(np.where(~mask, idx, -1))
    return mask & (idx - last_neg >= min_len)


def class_margins(dec: np.ndarray) -> np.ndarray:
    """``(N,)`` binary decision values or ``(N, C)`` one-vs-rest scores -> ``(N, C - 1)`` margins of the
    gesture classes (columns 1..C-1 of ``dec``; column 0 is "none"); NaN stays NaN."""
    dec = np.asarray(dec, dtype=np.float64)
    if dec.ndim == 1:
        return dec[:, None]
    out = np.empty((len(dec), dec.shape[1] - 1))
    for c in range(1, dec.shape[1]):
        others = np.delete(dec, c, axis=1)
        out[:, c - 1] = dec[:, c] - others.max(axis=1)
    return out


def moving_average(x: np.ndarray, w: int, causal: bool = False) -> np.ndarray:
    """NaN-aware moving average over ``w`` frames (centred, or trailing when ``causal``); NaN frames stay NaN."""
    x = np.asarray(x, dtype=np.float64)
    if w <= 1:
        return x.copy()
    ok = np.isfinite(x)
    v = np.where(ok, x, 0.0)
    k = np.ones(w)
    # full convolutions cut to len(x) (np.convolve's mode="same" returns w values when w > len(x))
    start = 0 if causal else (w - 1) // 2
    num = np.convolve(v, k)[start:start + len(x)]
    den = np.convolve(ok.astype(float), k)[start:start + len(x)]
    out = np.where(den > 0, num / np.maximum(den, 1), np.nan)
    out[~ok] = np.nan
    return out


def hysteresis(s: np.ndarray, on: float, off: float, causal: bool = False) -> np.ndarray:
    """Frames of runs with ``s > off`` that reach ``s > on`` (online: from the frame they reach it)."""
    s = np.where(np.isfinite(s), s, -np.inf)
    out = np.zeros(len(s), dtype=bool)
    high = s > on
    for a, b in mask_to_intervals(s > off):
        hit = np.flatnonzero(high[a:b + 1])
        if len(hit):
            out[(a + hit[0] if causal else a):b + 1] = True
    return out


@dataclass
class Decoder:
    """Margins ``(N, K)`` -> labels ``(N,)`` (0 none, ``k + 1`` for column k); see the module docstring."""

    smooth: int = 1
    threshold_on: float = 0.0
    threshold_off: float = 0.0
    min_len: int = 7
    causal: bool = False

    def __post_init__(self):
        if int(self.smooth) < 1 or int(self.min_len) < 1:
            raise ValueError(f"smooth and min_len must be >= 1, got {self.smooth}, {self.min_len}")
        if self.threshold_off > self.threshold_on:
            raise ValueError(f"threshold_off ({self.threshold_off}) must be <= threshold_on ({self.threshold_on})")

    def _stages(self, margins: np.ndarray, rate_ratio: float):
        """``(smoothed (N, K), active (N, K), labels before the minimum length (N,), labels (N,), w, L)``."""
        margins = np.asarray(margins, dtype=np.float64)
        if margins.ndim == 1:
            margins = margins[:, None]
        w = max(1, int(round(self.smooth * rate_ratio)))
        L = max(1, int(round(self.min_len * rate_ratio)))
        sm = np.stack([moving_average(margins[:, k], w, self.causal) for k in range(margins.shape[1])], 1)
        active = np.stack([hysteresis(sm[:, k], self.threshold_on, self.threshold_off, self.causal) for k in range(sm.shape[1])], 1)
        score = np.where(active, np.where(np.isfinite(sm), sm, -np.inf), -np.inf)
        best = np.argmax(score, axis=1)
        lab = np.where(active.any(axis=1), best + 1, 0)
        out = np.zeros(len(lab), dtype=np.int64)
        for c in range(1, margins.shape[1] + 1):
            m = lab == c
            m = causal_min_length(m, L) if self.causal else remove_short(m, L)
            out[m] = c
        return sm, active, lab, out, w, L

    def decode(self, margins: np.ndarray, rate_ratio: float = 1.0) -> np.ndarray:
        return self._stages(margins, rate_ratio)[3]

    def decode_prefix(self, margins: np.ndarray, rate_ratio: float = 1.0) -> tuple[np.ndarray, int, int]:
        """Decoding a recording as it grows: ``margins`` are the final margins of its first frames, more may
        follow. Returns ``(labels, final, cut)``: the labels of these frames, how many leading ones no later
        frame can change, and the first frame whose margin a later call still needs (every frame before it
        is final and is separated from the rest by a frame where no class is above ``threshold_off``, so
        decoding from ``cut`` on gives the same labels after it). Offline, a label waits for (1) the forward
        half of the smoothing window, (2) a run above ``threshold_off`` that has not yet reached
        ``threshold_on`` (it may still become an event: the hysteresis has no bounded lag, the run's length is
        the lag) and (3) a run of one label shorter than the minimum length (it may still grow or be dropped).
        Causal (online), every label is final once its margin is."""
        sm, active, lab, out, w, L = self._stages(margins, rate_ratio)
        n = len(out)
        off = np.where(np.isfinite(sm), sm, -np.inf) > self.threshold_off  # (N, K): inside a run
        final = n
        if not self.causal and n:
            final = max(n - (w - 1 - (w - 1) // 2), 0)  # the centred average's forward reach
            if final:
                on = np.where(np.isfinite(sm), sm, -np.inf) > self.threshold_on
                for k in range(sm.shape[1]):
                    if off[final - 1, k]:  # an open run: undecided unless it has reached threshold_on
                        a = final - 1
                        while a > 0 and off[a - 1, k]:
                            a -= 1
                        if not on[a:final, k].any():
                            final = min(final, a)
            if final and lab[final - 1] > 0:  # an open run of one label shorter than L may still grow or go
                a = final - 1
                while a > 0 and lab[a - 1] == lab[final - 1]:
                    a -= 1
                if final - a < L:
                    final = a
        sep = np.flatnonzero(~off[:final].any(axis=1))  # frames that no run crosses
        cut = max(int(sep[-1]) - (w - 1), 0) if len(sep) else 0
        return out, final, cut
