"""Tables from one Hydra multirun folder: one row per job, mean ± std per group (Tab. 4.2-style summaries).

A thin entry point over :mod:`nodgaze.report` (the one implementation of the run tables, which also
reports over a whole outputs tree): ``aggregate_multirun(sweep_dir)`` reads every
``<sweep_dir>/<n>/metrics.json`` and ``<sweep_dir>/<n>/.hydra/overrides.yaml``, and writes into the
sweep folder

- ``summary.csv``: a ``kind`` column (``run`` | ``mean`` | ``std``), ``run`` (job number), ``n_runs``,
  ``averaged``, the override keys, then the numeric metrics — per-run rows first, then mean and std per group;
- ``summary.md``: the same as two Markdown tables (runs, then ``mean ± std`` per group);
- ``plots/<param>.png``: each metric against each swept numeric parameter.

Groups are the distinct values of the ``group_by`` override keys; by default every override key that
varies across the jobs except the replicate keys (``seed``, ``*.seed``, ``fold``, ``*.fold``,
``*.sequence_index``), so a sweep ``nod.m=1,3,5,7 seed=1,2,3`` gives one group per m with mean ± std
over seeds. CLI: ``python -m nodgaze.core.aggregate <sweep_dir>``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nodgaze.report import REPLICATE_KEYS, SweepTable, read_overrides, report

__all__ = ["SweepTable", "aggregate_multirun", "read_overrides", "main"]


def aggregate_multirun(sweep_dir: str | Path, group_by: list[str] | None = None, metrics: list[str] | None = None,
                       write: bool = True, replicate_keys=REPLICATE_KEYS, plots: bool = True) -> SweepTable:
    """Aggregate a multirun folder (see the module docstring). ``metrics``: glob patterns of the metric
    keys to keep (default: all numeric ones). Raises ``FileNotFoundError`` when no job has metrics."""
    sweep = Path(sweep_dir)
    if not sweep.is_dir():
        raise FileNotFoundError(f"{sweep}: no <n>/metrics.json in this folder (is it a Hydra multirun folder?)")
    try:
        return report(sweep, metrics, group_by, out=sweep, plots=plots, max_depth=1, md_name="summary.md",
                      csv_name="summary.csv", runs_first=True, replicate_keys=replicate_keys, write=write)
    except FileNotFoundError:
        raise FileNotFoundError(f"{sweep}: no <n>/metrics.json in this folder (is it a Hydra multirun folder?)") from None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m nodgaze.core.aggregate", description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("--group-by", nargs="*", default=None, help="override keys defining the groups")
    ap.add_argument("--metrics", nargs="*", default=None, help="glob patterns of metric keys to keep")
    a = ap.parse_args(argv)
    try:
        t = aggregate_multirun(a.sweep_dir, a.group_by, a.metrics)
    except (FileNotFoundError, KeyError) as e:
        print(f"error: {e.args[0] if e.args else e}", file=sys.stderr)
        return 2
    print(Path(t.paths["md"]).read_text())
    print(f"wrote {t.paths['csv']} and {t.paths['md']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
