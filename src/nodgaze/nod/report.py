"""Tab. 4.2-style table and Fig. 4.10 (event F against m) from an m sweep.

``python -m nodgaze.nod.report <sweep_dir>`` after ``python evaluate.py -m experiment=nod_synthetic
nod.m=1,3,5,7``: runs :func:`nodgaze.core.aggregate.aggregate_multirun` (the shared tables of
:mod:`nodgaze.report`: ``summary.csv``/``summary.md``, ``plots/nod.m.png``), then writes ``nod_table.md`` (per m, kernel and feature set: event P/R/F and frame P/R/F, mean ± std when
a group holds several runs) and ``f_vs_m.png``.

``python -m nodgaze.nod.report --seeds <run_dir> ...``: mean ± std over runs that differ only in the seed
(:func:`seed_table`; the seed spread of the cross-generator and test numbers, docs/nod.md).
"""

from __future__ import annotations

import json
import fnmatch
import sys
from pathlib import Path

import numpy as np

from nodgaze.core.aggregate import aggregate_multirun
from nodgaze.nod.features import FEATURE_SETS
from nodgaze.nod.plots import f_vs_m_figure

__all__ = ["nod_table", "seed_table", "main"]

COLS = ("event_precision", "event_recall", "event_f1", "frame_precision", "frame_recall", "frame_f1")


def nod_table(sweep_dir: str | Path) -> str:
    """Aggregate the sweep and return the Markdown table (also written to ``nod_table.md``)."""
    sweep = Path(sweep_dir)
    pats = [f"{f}_{k}_{c}" for f in FEATURE_SETS for k in ("linear", "rbf") for c in COLS]
    pats += ["viewpoint20_*_event_f1", "shake_event_f1", "online_event_f1", "online_latency_frames"]
    t = aggregate_multirun(sweep, metrics=pats)
    gk = [k for k in t.group_keys if k != "nod.m"]
    lines = ["| m | kernel | features | " + " | ".join(COLS) + " |", "|" + "---|" * (3 + len(COLS))]

    def cell(g, key):
        if key not in g:
            return ""
        return f"{g[key]:.2f}" if g["n_runs"] == 1 else f"{g[key]:.2f} ± {g[key + '_std']:.2f}"

    groups = sorted(t.groups, key=lambda g: float(g.get("nod.m", 0) or 0))
    for g in groups:
        for k in ("linear", "rbf"):
            for f in FEATURE_SETS:
                if f"{f}_{k}_event_f1" not in g:
                    continue
                extra = "".join(f" {key}={g[key]}" for key in gk)
                lines.append(f"| {g.get('nod.m', '')}{extra} | {k} | {f} | "
                             + " | ".join(cell(g, f"{f}_{k}_{c}") for c in COLS) + " |")
    text = "\n".join(lines) + "\n"
    (sweep / "nod_table.md").write_text(text)
    if any("nod.m" in r for r in t.runs):
        fig = f_vs_m_figure([r for r in t.runs if "nod.m" in r])
        fig.savefig(sweep / "f_vs_m.png", dpi=120, bbox_inches="tight")
    return text


def seed_table(run_dirs, keys=None) -> str:
    """Mean ± std (sample std, ddof 1) over runs of the same experiment with different seeds
    (``nod_crossgen`` or ``nod_test`` run folders, each with a metrics.json) of every numeric metric
    matching ``keys`` (fnmatch patterns; default: the event and frame F/P/R keys). Markdown."""
    keys = keys or ["*event_f1", "*event_precision", "*event_recall", "*frame_f1", "*tuned_event_f1"]
    runs = [json.loads((Path(d) / "metrics.json").read_text()) for d in run_dirs]
    names = sorted({k for r in runs for k, v in r.items() if isinstance(v, (int, float)) and not isinstance(v, bool)
                    and any(fnmatch.fnmatch(k, p) for p in keys) and "_ov" not in k})
    lines = [f"| metric | mean ± std over {len(runs)} runs | runs |", "|---|---|---|"]
    for k in names:
        v = np.array([r[k] for r in runs if isinstance(r.get(k), (int, float))], dtype=float)
        sd = f" ± {v.std(ddof=1):.3f}" if len(v) > 1 else ""
        lines.append(f"| {k} | {v.mean():.3f}{sd} | {' / '.join(f'{x:.3f}' for x in v)} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--seeds"] and len(argv) >= 2:
        try:
            print(seed_table(argv[1:]))
        except FileNotFoundError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        return 0
    if len(argv) != 1:
        print("usage: python -m nodgaze.nod.report <sweep_dir> | --seeds <run_dir> <run_dir> ...", file=sys.stderr)
        return 2
    try:
        print(nod_table(argv[0]))
    except FileNotFoundError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
