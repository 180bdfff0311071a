"""Tables from a Hydra multirun: one row per job, mean ± std per group (Tab. 4.2-style summaries).

``aggregate_multirun(sweep_dir)`` reads every ``<sweep_dir>/<n>/metrics.json`` and
``<sweep_dir>/<n>/.hydra/overrides.yaml``, and writes

- ``summary.csv``: a ``kind`` column (``run`` | ``mean`` | ``std``), ``run`` (job number), ``n_runs``,
  the override keys, then the numeric metrics — per-run rows first, then mean and std per group;
- ``summary.md``: the same as two Markdown tables (runs, then ``mean ± std`` per group).

Groups are the distinct values of the ``group_by`` override keys; by default every override key that
varies across the jobs except the replicate keys (``seed``, ``*.seed``, ``fold``, ``*.fold``), so a sweep
``nod.m=1,3,5,7 seed=1,2,3`` gives one group per m with mean ± std over seeds. Generic: any part's sweep
(head-pose eta, nod m, gaze folds) works. CLI: ``python -m nodgaze.core.aggregate <sweep_dir>``.
"""

from __future__ import annotations

import argparse
import csv
import fnmatch
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["SweepTable", "aggregate_multirun", "read_overrides", "main"]

REPLICATE_KEYS = ("seed", "*.seed", "fold", "*.fold")


@dataclass
class SweepTable:
    """runs: one dict per job (``run``, override keys, metrics); groups: one dict per group with
    ``n_runs``, the group keys and ``<metric>`` (mean) / ``<metric>_std``."""

    runs: list[dict]
    groups: list[dict]
    override_keys: list[str]
    group_keys: list[str]
    metric_keys: list[str]
    paths: dict = field(default_factory=dict)


def read_overrides(job_dir: Path) -> dict[str, str]:
    """``.hydra/overrides.yaml`` of a job -> ``{key: value}`` (strings; ``+``/``~`` prefixes dropped)."""
    p = job_dir / ".hydra" / "overrides.yaml"
    if not p.exists():
        return {}
    from omegaconf import OmegaConf

    items = OmegaConf.to_container(OmegaConf.load(p)) or []
    out = {}
    for it in items:
        k, _, v = str(it).partition("=")
        out[k.lstrip("+~")] = v
    return out


def _num(v):
    if isinstance(v, bool) or v is None:
        return None
    if isinstance(v, (int, float)):
        return float(v) if math.isfinite(float(v)) else None
    return None


def _sort_key(v: str):
    try:
        return (0, float(v), "")
    except (TypeError, ValueError):
        return (1, 0.0, str(v))


def _match(key: str, patterns) -> bool:
    return any(fnmatch.fnmatchcase(key, p) for p in patterns)


def aggregate_multirun(sweep_dir: str | Path, group_by: list[str] | None = None, metrics: list[str] | None = None,
                       write: bool = True, replicate_keys=REPLICATE_KEYS) -> SweepTable:
    """Aggregate a multirun folder (see the module docstring). ``metrics``: glob patterns of the metric
    keys to keep (default: all numeric ones). Raises ``FileNotFoundError`` when no job has metrics."""
    sweep = Path(sweep_dir)
    jobs = sorted([d for d in sweep.iterdir() if d.is_dir() and (d / "metrics.json").exists()],
                  key=lambda d: _sort_key(d.name)) if sweep.is_dir() else []
    if not jobs:
        raise FileNotFoundError(f"{sweep}: no <n>/metrics.json in this folder (is it a Hydra multirun folder?)")
    runs, okeys, mkeys = [], [], []
    for d in jobs:
        try:
            m = json.loads((d / "metrics.json").read_text())
        except json.JSONDecodeError:
            continue
        ov = read_overrides(d)
        row = {"run": d.name, **ov}
        for k, v in m.items():
            x = _num(v)
            if x is not None and (metrics is None or _match(k, metrics)):
                row[k] = x
                if k not in mkeys:
                    mkeys.append(k)
        for k in ov:
            if k not in okeys:
                okeys.append(k)
        runs.append(row)
    mkeys = sorted(mkeys)
    if group_by is None:
        group_by = [k for k in okeys if len({r.get(k) for r in runs}) > 1 and not _match(k, replicate_keys)]
    groups: dict[tuple, list[dict]] = {}
    for r in runs:
        groups.setdefault(tuple(r.get(k, "") for k in group_by), []).append(r)
    grows = []
    for key in sorted(groups, key=lambda t: [_sort_key(v) for v in t]):
        rs = groups[key]
        g = {"n_runs": len(rs), **dict(zip(group_by, key))}
        for mk in mkeys:
            vals = [r[mk] for r in rs if mk in r]
            if vals:
                mean = sum(vals) / len(vals)
                g[mk] = mean
                g[mk + "_std"] = math.sqrt(sum((v - mean) ** 2 for v in vals) / len(vals)) if len(vals) > 1 else 0.0
        grows.append(g)
    table = SweepTable(runs, grows, okeys, list(group_by), mkeys)
    if write:
        table.paths = {"csv": _write_csv(sweep / "summary.csv", table), "md": _write_md(sweep / "summary.md", table)}
    return table


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def _write_csv(path: Path, t: SweepTable) -> Path:
    cols = ["kind", "run", "n_runs"] + t.override_keys + t.metric_keys
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in t.runs:
            w.writerow(["run", r["run"], 1] + [r.get(k, "") for k in t.override_keys + t.metric_keys])
        for kind in ("mean", "std"):
            for g in t.groups:
                vals = [g.get(k if kind == "mean" else k + "_std", "") for k in t.metric_keys]
                w.writerow([kind, "", g["n_runs"]] + [g.get(k, "") for k in t.override_keys] + vals)
    return path


def _write_md(path: Path, t: SweepTable) -> Path:
    lines = ["## Runs", "", "| " + " | ".join(["run"] + t.override_keys + t.metric_keys) + " |",
             "|" + "---|" * (1 + len(t.override_keys) + len(t.metric_keys))]
    for r in t.runs:
        lines.append("| " + " | ".join(_fmt(r.get(k, "")) for k in ["run"] + t.override_keys + t.metric_keys) + " |")
    lines += ["", "## Mean ± std per group" + (f" ({', '.join(t.group_keys)})" if t.group_keys else ""), "",
              "| " + " | ".join(t.group_keys + ["n_runs"] + t.metric_keys) + " |",
              "|" + "---|" * (len(t.group_keys) + 1 + len(t.metric_keys))]
    for g in t.groups:
        cells = [_fmt(g.get(k, "")) for k in t.group_keys] + [str(g["n_runs"])]
        cells += [f"{g[k]:.3f} ± {g[k + '_std']:.3f}" if k in g else "" for k in t.metric_keys]
        lines.append("| " + " | ".join(cells) + " |")
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m nodgaze.core.aggregate", description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("--group-by", nargs="*", default=None, help="override keys defining the groups")
    ap.add_argument("--metrics", nargs="*", default=None, help="glob patterns of metric keys to keep")
    a = ap.parse_args(argv)
    try:
        t = aggregate_multirun(a.sweep_dir, a.group_by, a.metrics)
    except FileNotFoundError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(Path(t.paths["md"]).read_text())
    print(f"wrote {t.paths['csv']} and {t.paths['md']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
