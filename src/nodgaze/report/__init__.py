"""A report over runs: ``python -m nodgaze.report <outputs dir> [--metrics GLOB ...] [--by KEY ...] [--out DIR]``.

``python -m nodgaze.report results [--quick] [--only TABLE ...] [--render-only]`` (= ``make results``) is the
other command of this package: it reruns the tables of docs/RESULTS.md (:mod:`nodgaze.report.results`,
tables declared in :mod:`nodgaze.report.specs`); a folder literally named ``results`` is reported with
``python -m nodgaze.report ./results``.

Finds every run (a folder with ``metrics.json``) under the folder, single runs and multirun jobs alike,
and writes into ``<dir>/report/`` (or ``--out``):

- ``report.md``: mean ± std per group (overrides as columns, metrics as values; which override keys are
  averaged — seeds, folds, sequences — is said above the table), then one row per run;
- ``report.csv``: the same rows, ``kind`` = ``run`` | ``mean`` | ``std`` (:func:`nodgaze.report.table.write_csv`);
- ``plots/<param>.png``: each metric against each swept numeric parameter (eta, m, t, ...).

Grouping and averaging: :mod:`nodgaze.report.table`. This is the one implementation behind the per-part
commands ``python -m nodgaze.core.aggregate`` (one multirun folder), ``python -m nodgaze.headpose.report``
(+ the paired z-tests and error CDFs of Tab. 3.2) and ``python -m nodgaze.nod.report`` (+ Tab. 4.2, Fig. 4.10).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nodgaze.report.plots import numeric_params, plot_against_params
from nodgaze.report.table import REPLICATE_KEYS, Run, SweepTable, build_table, find_runs, read_overrides, write_csv, write_md

__all__ = ["REPLICATE_KEYS", "Run", "SweepTable", "find_runs", "build_table", "read_overrides", "report",
           "write_csv", "write_md", "plot_against_params", "numeric_params", "main"]


def report(root: str | Path, metrics: list[str] | None = None, by: list[str] | None = None,
           out: str | Path | None = None, plots: bool = True, max_depth: int | None = None,
           include_incomplete: bool = False, md_name: str = "report.md", csv_name: str = "report.csv",
           runs_first: bool = False, replicate_keys=REPLICATE_KEYS, write: bool = True) -> SweepTable:
    """Collect, group and write (module docstring). Raises ``FileNotFoundError`` when ``root`` holds no run."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: not a folder")
    out_dir = Path(out) if out is not None else root / "report"
    skip = [out_dir] if out_dir.resolve() != root.resolve() else []
    runs, incomplete = find_runs(root, metrics, max_depth=max_depth, skip=skip,
                                 include_incomplete=include_incomplete)
    if max_depth is not None:  # a multirun folder: its jobs, not the folder itself
        runs = [r for r in runs if r.name != "."]
    if not runs:
        raise FileNotFoundError(f"{root}: no run folder (with a complete metrics.json) under this folder"
                                + (f"; incomplete: {', '.join(incomplete)}" if incomplete else ""))
    t = build_table(runs, by, replicate_keys, incomplete=incomplete)
    if by:
        missing = [k for k in by if k not in t.override_keys]
        if missing:
            raise KeyError(f"--by {' '.join(missing)}: no run has this override; overrides: {', '.join(t.override_keys)}")
    if not write:
        return t
    out_dir.mkdir(parents=True, exist_ok=True)
    t.paths = {"csv": write_csv(out_dir / csv_name, t),
               "md": write_md(out_dir / md_name, t, title=None if runs_first else f"Runs under {root}",
                              runs_first=runs_first)}
    if plots:
        t.paths["plots"] = plot_against_params(t, out_dir / "plots")
    return t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m nodgaze.report", description=__doc__.split("\n")[0])
    ap.add_argument("root", help="an outputs folder: runs, multiruns, or one multirun folder")
    ap.add_argument("--metrics", nargs="*", default=None, help="glob patterns of the metric keys to keep")
    ap.add_argument("--by", nargs="*", default=None, help="override keys defining the groups (default: every "
                                                          "varying override except seed/fold/sequence_index)")
    ap.add_argument("--out", default=None, help="output folder (default: <root>/report)")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--include-incomplete", action="store_true", help="keep runs marked complete: false")
    a = ap.parse_args(argv)
    try:
        t = report(a.root, a.metrics, a.by, a.out, plots=not a.no_plots, include_incomplete=a.include_incomplete)
    except (FileNotFoundError, KeyError) as e:
        print(f"error: {e.args[0] if e.args else e}", file=sys.stderr)
        return 2
    print(Path(t.paths["md"]).read_text())
    print(f"{len(t.runs)} runs, {len(t.groups)} groups; wrote {t.paths['md']}, {t.paths['csv']}"
          + (f" and {len(t.paths.get('plots', []))} plots in {Path(t.paths['md']).parent / 'plots'}"
             if t.paths.get("plots") else ""))
    return 0
