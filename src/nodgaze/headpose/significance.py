"""Seed-aware comparison of HeadFusion runs: mean ± std over seeds and a block bootstrap over sequences.

Per-frame errors of one sequence are strongly correlated in time (a drifting pose stays wrong for
hundreds of frames), so the paired per-frame z-test of §3.6.3 (``metrics.paired_z_test``) treats
thousands of dependent frames as independent and overstates the evidence. Here the unit of
resampling is a whole sequence: for two configurations ``a`` and ``b`` run on the same generated
data (same seed -> same sequences), each unit ``u = (seed, sequence)`` gives the paired difference
``d_u = mean_f(err_a) - mean_f(err_b)`` over the frames both track; the bootstrap (Efron & Tibshirani
1993; a block bootstrap whose blocks are the sequences, Künsch 1989) resamples units with replacement
and gives a percentile confidence interval for ``mean_u d_u``; the p-value is that of the paired
sign-flip (randomisation) test on the same per-sequence differences (exact over all 2^n sign patterns
for n <= 16 units), which unlike a bootstrap p does not reach 0 with a handful of units (n = 4 units
of one sign give p = 2/16).

Verdict (docs/RESULTS.md convention): a gap between the seed-means of the two configurations smaller
than the seed-to-seed spread (the larger std over seeds of the two) is **not distinguishable**, as is
a gap with p >= 0.05 or whose confidence interval contains 0; otherwise the lower error is
significantly better.

``seed_table`` builds the markdown table for a sweep folder (``python -m nodgaze.headpose.report
<sweep_dir> --seeds``): runs are grouped by their Hydra overrides without ``seed=`` (e.g.
``headpose.variant=no_sym``), each column is mean ± std over seeds.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from nodgaze.core.errors import DataError
from nodgaze.headpose.outputs import read_errors_csv

__all__ = ["Comparison", "unit_means", "block_bootstrap", "sign_flip_p", "compare", "RunGroup", "group_runs",
           "seed_table"]


@dataclass
class Comparison:
    """``a`` vs ``b``: ``diff`` = mean over units of err_a - err_b (deg; negative = ``a`` better), its
    ``ci`` (1 - alpha percentile interval), bootstrap two-sided ``p_value``, ``n_units``, the gap of the
    seed-means ``gap`` and the seed-to-seed ``spread``, and the ``verdict``."""

    diff: float
    ci: tuple[float, float]
    p_value: float
    n_units: int
    gap: float
    spread: float
    verdict: str


def unit_means(errors_a: dict, errors_b: dict, seed_a=0) -> dict:
    """Paired per-sequence means ``{(seed, seq): (mean_a, mean_b)}`` of two ``{(seq, frame): err}`` maps
    (``outputs.read_errors_csv``) over the frames where both are finite (both tracked)."""
    acc = defaultdict(lambda: ([], []))
    for key in set(errors_a) & set(errors_b):
        ea, eb = errors_a[key], errors_b[key]
        if np.isfinite(ea) and np.isfinite(eb):
            acc[key[0]][0].append(ea)
            acc[key[0]][1].append(eb)
    return {(seed_a, s): (float(np.mean(a)), float(np.mean(b))) for s, (a, b) in acc.items() if a}


def block_bootstrap(diffs, n_boot: int = 10000, alpha: float = 0.05,
                    rng: np.random.Generator | int | None = 0) -> tuple[float, tuple[float, float], float]:
    """``(mean, (lo, hi), p)`` of the mean of the per-unit differences ``diffs`` (one value per sequence =
    block) by resampling units with replacement; ``p`` = two-sided bootstrap p of mean = 0."""
    d = np.asarray(diffs, np.float64)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return float("nan"), (float("nan"), float("nan")), float("nan")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    boots = d[rng.integers(0, d.size, (n_boot, d.size))].mean(1)
    lo, hi = np.quantile(boots, [alpha / 2, 1 - alpha / 2])
    m = float(d.mean())
    if np.all(d == d[0]):  # no spread at all: the bootstrap distribution is a point
        p = 1.0 if m == 0 else 0.0
    else:
        p = float(min(1.0, 2 * min(np.mean(boots <= 0), np.mean(boots >= 0))))
    return m, (float(lo), float(hi)), p


def sign_flip_p(diffs, n_mc: int = 20000, rng: np.random.Generator | int | None = 0) -> float:
    """Two-sided p of the paired sign-flip test of mean(``diffs``) = 0: the share of sign patterns whose
    |mean| reaches the observed one (all 2^n patterns for n <= 16, else ``n_mc`` random ones)."""
    d = np.asarray(diffs, np.float64)
    d = d[np.isfinite(d)]
    n = d.size
    if n == 0:
        return float("nan")
    obs = abs(d.mean()) - 1e-12 * max(1.0, float(np.abs(d).max()))
    if n <= 16:
        signs = ((np.arange(2 ** n)[:, None] >> np.arange(n)) & 1) * 2.0 - 1.0
    else:
        rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        signs = rng.choice([-1.0, 1.0], (n_mc, n))
    return float(np.mean(np.abs(signs @ d) / n >= obs))


def compare(units: dict, seed_means_a, seed_means_b, alpha: float = 0.05, n_boot: int = 10000,
            rng=0) -> Comparison:
    """The :class:`Comparison` (bootstrap CI, sign-flip p) of paired ``units``
    ``{(seed, seq): (mean_a, mean_b)}`` and the run-level mean
    errors of each seed ``seed_means_a`` / ``seed_means_b`` (module docstring's verdict)."""
    d = [units[k][0] - units[k][1] for k in sorted(units, key=str)]  # a fixed order: reproducible resamples
    diff, ci, _ = block_bootstrap(d, n_boot, alpha, rng)
    p = sign_flip_p(d)
    ma, mb = np.asarray(seed_means_a, float), np.asarray(seed_means_b, float)
    gap = float(np.mean(ma) - np.mean(mb))
    spread = float(max(np.std(ma, ddof=1) if ma.size > 1 else 0.0, np.std(mb, ddof=1) if mb.size > 1 else 0.0))
    if not np.isfinite(diff) or abs(gap) <= spread or (ci[0] <= 0 <= ci[1]) or not p < alpha:
        verdict = "not distinguishable"
    else:
        verdict = "better" if diff < 0 else "worse"
    return Comparison(diff, ci, p, len(d), gap, spread, verdict)


@dataclass
class RunGroup:
    """The runs of one configuration: ``label``, ``runs`` ``{seed: run_dir}``, ``metrics`` ``{seed: dict}``."""

    label: str
    runs: dict
    metrics: dict


def _overrides(run_dir: Path) -> list[str]:
    p = run_dir / ".hydra" / "overrides.yaml"
    if not p.is_file():
        return []

    return [str(o) for o in (yaml.safe_load(p.read_text()) or [])]


def group_runs(run_dirs) -> list[RunGroup]:
    """Group run folders by their Hydra overrides without ``seed=`` / ``hydra.*`` (fallback: metrics.json's
    variant); the seed comes from the ``seed=`` override (else 0)."""
    groups: dict[str, RunGroup] = {}
    for d in run_dirs:
        d = Path(d)
        mp = d / "metrics.json"
        if not mp.is_file():
            continue
        m = json.loads(mp.read_text())
        if "mean_error_deg" not in m:
            continue
        ov = _overrides(d)
        seed = next((int(o.split("=", 1)[1]) for o in ov if o.startswith("seed=")), 0)
        keep = [o for o in ov if not o.startswith(("seed=", "hydra.", "experiment=", "data.frames=", "task.video"))]
        label = " ".join(o.replace("headpose.", "") for o in keep) or str(m.get("variant", d.name))
        g = groups.setdefault(label, RunGroup(label, {}, {}))
        g.runs[seed], g.metrics[seed] = d, m
    return list(groups.values())


def _ms(values, fmt="{:.2f}", pct=False):
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], float)
    if v.size == 0:
        return "n/a"
    k = 100.0 if pct else 1.0
    s = (fmt.format(k * v.mean()) + (f" ± {fmt.format(k * v.std(ddof=1))}" if v.size > 1 else ""))
    return s + ("%" if pct else "")


def seed_table(run_dirs, reference: str = "variant=headfusion", n_boot: int = 10000) -> str:
    """Markdown table, one row per configuration (mean ± std over seeds) with the block bootstrap of each
    row against the ``reference`` row (module docstring), and a per-sequence mean-error table."""
    groups = group_runs(run_dirs)
    if not groups:
        raise DataError(str(next(iter(run_dirs), ".")), "no HeadFusion run with metrics.json found")
    ref = next((g for g in groups if g.label == reference), groups[0])
    errs = {(g.label, s): read_errors_csv(d) for g in groups for s, d in g.runs.items()}
    cols = [("yaw", "yaw_error_deg", False), ("pitch", "pitch_error_deg", False), ("roll", "roll_error_deg", False),
            ("mean", "mean_error_deg", False), ("S-mean", "speaking_mean_error_deg", False),
            ("ACC10", "acc10", True), ("LR", "lost_ratio", True), ("O-LR", "occlusion_lost_ratio", True)]
    lines = [f"| configuration | seeds | {' | '.join(c[0] for c in cols)} | Δmean vs {ref.label} [95% CI], p "
             "(per-sequence units: block bootstrap CI, sign-flip p) | verdict |",
             "| --- | --- | " + " | ".join("---" for _ in cols) + " | --- | --- |"]
    for g in groups:
        seeds = sorted(g.metrics)
        cells = [_ms([g.metrics[s].get(k) for s in seeds], "{:.1f}" if pct else "{:.2f}", pct) for _, k, pct in cols]
        if g is ref:
            cmp_s, verdict = "—", "reference"
        else:
            units = {}
            for s in sorted(set(seeds) & set(ref.metrics)):
                units.update(unit_means(errs[(g.label, s)], errs[(ref.label, s)], seed_a=s))
            c = compare(units, [g.metrics[s]["mean_error_deg"] for s in seeds],
                        [ref.metrics[s]["mean_error_deg"] for s in sorted(ref.metrics)], n_boot=n_boot)
            cmp_s = f"{c.diff:+.2f} [{c.ci[0]:+.2f}, {c.ci[1]:+.2f}], p={c.p_value:.2g}, n={c.n_units}"
            verdict = (c.verdict if c.verdict == "not distinguishable"
                       else f"{c.verdict} (gap {abs(c.gap):.2f} > spread {c.spread:.2f})")
        det = sorted({str(g.metrics[s].get("detector", "?")).split("(")[0] for s in seeds})
        lines.append(f"| {g.label} [{','.join(det)}] | {','.join(map(str, seeds))} | {' | '.join(cells)} | {cmp_s} "
                     f"| {verdict} |")
    # per sequence: mean error, mean ± std over seeds
    seqs = sorted({k.split("/", 1)[0] for g in groups for m in g.metrics.values() for k in m
                   if k.endswith("/mean_error_deg")})
    if seqs:
        lines += ["", "| configuration | " + " | ".join(seqs) + " |",
                  "| --- | " + " | ".join("---" for _ in seqs) + " |"]
        for g in groups:
            seeds = sorted(g.metrics)
            lines.append(f"| {g.label} | " + " | ".join(
                _ms([g.metrics[s].get(f"{q}/mean_error_deg") for s in seeds]) for q in seqs) + " |")
    return "\n".join(lines)
