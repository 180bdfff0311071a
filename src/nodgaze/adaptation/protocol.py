"""The few-shot adaptation protocol (thesis §6.6.4-6.6.5).

For every test subject and each of ``rounds`` rounds: draw ``n`` references at random (the same ones
for every method, so methods are compared on paired draws), adapt each method on them, measure the
mean angular error (degrees) on the subject's remaining samples. A subject's error is the mean over
rounds; a method's error is the mean over subjects. The share of subjects improved (§6.7.2) counts
the subjects whose RedFTAdap error is below the lower of their FTAdap and DiffNet errors.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.stats import wilcoxon

from nodgaze.adaptation.methods import Adapter
from nodgaze.core.samples import GazeSamples
from nodgaze.geometry import pitchyaw_angular_error_deg

log = logging.getLogger(__name__)


@dataclass
class ProtocolResult:
    """``errors[method][n]``: ``(subjects, rounds)`` mean errors in degrees (NaN where not run)."""

    subjects: list[str]
    ns: list[int]
    rounds: int
    errors: dict = field(default_factory=dict)

    def mean(self, method: str, n: int) -> float:
        return float(np.nanmean(self.errors[method][n]))

    def round_std(self, method: str, n: int) -> float:
        """Spread over rounds: std of the per-round means over subjects."""
        per_round = np.nanmean(self.errors[method][n], axis=0)
        return float(np.std(per_round, ddof=1)) if len(per_round) > 1 else 0.0

    def per_subject(self, method: str, n: int) -> np.ndarray:
        return np.nanmean(self.errors[method][n], axis=1)

    def improved_share(self, n: int, method: str = "redftadap", over=("ftadap", "diffnet")) -> float:
        best_other = np.min(np.stack([self.per_subject(m, n) for m in over]), axis=0)
        return float(np.mean(self.per_subject(method, n) < best_other))

    def metrics(self, prefix: str = "") -> dict:
        out: dict = {}
        for m, by_n in self.errors.items():
            for n in by_n:
                if np.isfinite(by_n[n]).any():
                    out[f"{prefix}{m}_n{n}_deg"] = self.mean(m, n)
                    out[f"{prefix}{m}_n{n}_round_std_deg"] = self.round_std(m, n)
        return out

    def paired(self, a: str, b: str, n: int) -> dict:
        """Method ``a`` against ``b`` at ``n`` on the same subjects and rounds (the same references):
        mean and std of the per-(subject, round) difference ``a - b`` (degrees), the share of cells where
        ``a`` is lower, and the two-sided Wilcoxon signed-rank p-value (SciPy; NaN under 6 cells)."""
        d = (self.errors[a][n] - self.errors[b][n]).ravel()
        d = d[np.isfinite(d)]
        if not len(d):
            return {}
        p = float(wilcoxon(d).pvalue) if len(d) >= 6 and np.any(d != 0) else float("nan")
        return {"mean_diff_deg": float(d.mean()), "std_diff_deg": float(d.std(ddof=1)) if len(d) > 1 else 0.0,
                "share_lower": float(np.mean(d < 0)), "p_wilcoxon": p, "num_pairs": int(len(d))}

    def paired_metrics(self, pairs=(("redftadap", "ftadap"), ("redftadap", "redftadap_noda"),
                                    ("redftadap_noda", "ftadap"), ("redftadap", "diffnet"), ("ftadap", "diffnet"),
                                    ("linadap", "ftadap"))) -> dict:
        """``paired_<a>_vs_<b>_n<n>_<stat>`` for every pair of methods that both ran (:meth:`paired`)."""
        out = {}
        for a, b in pairs:
            if a in self.errors and b in self.errors:
                for n in self.ns:
                    for k, v in self.paired(a, b, n).items():
                        out[f"paired_{a}_vs_{b}_n{n}_{k}"] = v
        return out

    def round_rows(self) -> list[dict]:
        """Per-(subject, round) rows (method, n, subject, round, error) for a CSV: the paired cells."""
        return [{"method": m, "n": n, "subject": s, "round": r, "error_deg": float(arr[si, r])}
                for m, by_n in self.errors.items() for n, arr in by_n.items()
                for si, s in enumerate(self.subjects) for r in range(arr.shape[1]) if np.isfinite(arr[si, r])]

    def rows(self) -> list[dict]:
        """Per-subject rows (method, n, subject, error) for a CSV."""
        return [{"method": m, "n": n, "subject": s, "error_deg": float(e)}
                for m, by_n in self.errors.items() for n, arr in by_n.items()
                for s, e in zip(self.subjects, np.nanmean(arr, axis=1)) if np.isfinite(e)]


def run_protocol(test: GazeSamples, methods: dict[str, Callable[[int], Adapter]], ns=(1, 5, 9), rounds: int = 10,
                 seed: int = 0, on_round: Callable | None = None) -> ProtocolResult:
    """Run every method factory (``factory(round_seed) -> Adapter``) on every subject of ``test``.

    A method whose ``min_references`` exceeds n is skipped for that n (LinAdap/SVRAdap at n = 1, as
    "-" in Tab. 6.1/6.2). Subjects with fewer than ``max(ns) + 1`` samples are skipped with a warning.
    """
    ns = [int(n) for n in ns]
    subj_ids = [s for s in sorted(set(test.subject.tolist())) if s >= 0]
    names = [test.subject_names[s] for s in subj_ids]
    keep = [(s, nm) for s, nm in zip(subj_ids, names) if (test.subject == s).sum() > max(ns)]
    for s, nm in zip(subj_ids, names):
        if (s, nm) not in keep:
            log.warning("subject %s: fewer than %d samples, skipped", nm, max(ns) + 1)
    res = ProtocolResult([nm for _, nm in keep], ns, int(rounds))
    for m in methods:
        res.errors[m] = {n: np.full((len(keep), int(rounds)), np.nan) for n in ns}
    for si, (s, nm) in enumerate(keep):
        idx = np.flatnonzero(test.subject == s)
        for r in range(int(rounds)):
            rng = np.random.default_rng([int(seed), si, r])
            for n in ns:
                refs = rng.choice(idx, size=n, replace=False)
                rest = np.setdiff1d(idx, refs)
                ref_s, rest_s = test.select(refs), test.select(rest)
                for m, factory in methods.items():
                    adapter = factory(int(rng.integers(2**31)))
                    if n < adapter.min_references:
                        continue
                    pred = adapter.fit(ref_s).predict(rest_s)
                    res.errors[m][n][si, r] = float(np.mean(pitchyaw_angular_error_deg(pred, rest_s.gaze)))
            if on_round is not None:
                on_round(nm, r, res)
        log.info("subject %s: %s", nm, {m: round(float(np.nanmean(res.errors[m][max(ns)][si])), 2) for m in methods})
    return res
