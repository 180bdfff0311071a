"""Runs found under an outputs folder -> one table: overrides as columns, metrics as values, mean ± std.

A *run* is a folder holding ``metrics.json`` (written by :func:`nodgaze.core.runner.run_task`); its
overrides are read from ``.hydra/overrides.yaml`` (Hydra writes it for single runs and for every
multirun job), else from the ``provenance/overrides`` entry of ``metrics.json``. Overrides of Hydra
itself (``hydra.*``, ``hydra/launcher=...``) are not columns.

Groups: by default every override key that varies across the runs except the replicate keys
(``seed``, ``*.seed``, ``fold``, ``*.fold``, ``*.sequence_index``); the replicate keys that vary inside a
group are *averaged* (each group's row gives mean ± std over its runs, the population std, ddof 0, so a
group of one run has std 0). ``by`` names the group keys explicitly; every other varying key is then
averaged. Runs whose ``metrics.json`` says ``"complete": false`` (interrupted or failed) are left out by
default and listed.
"""

from __future__ import annotations

import csv
import fnmatch
import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

from omegaconf import OmegaConf

log = logging.getLogger(__name__)

__all__ = ["REPLICATE_KEYS", "Run", "SweepTable", "find_runs", "read_overrides", "build_table", "write_csv",
           "write_md", "fmt", "sort_key", "match"]

REPLICATE_KEYS = ("seed", "*.seed", "fold", "*.fold", "*.sequence_index")


@dataclass
class Run:
    """One run folder: ``name`` (its path relative to the searched folder), overrides and numeric metrics."""

    name: str
    path: Path
    overrides: dict[str, str]
    metrics: dict[str, float]
    complete: bool = True


@dataclass
class SweepTable:
    """runs: one dict per run (``run``, override keys, metrics); groups: one dict per group with
    ``n_runs``, the group keys, ``<metric>`` (mean) / ``<metric>_std`` and ``averaged`` (the replicate
    values it averages, e.g. ``seed=1,2,3``). ``averaged_keys``: the override keys varying inside groups."""

    runs: list[dict]
    groups: list[dict]
    override_keys: list[str]
    group_keys: list[str]
    metric_keys: list[str]
    averaged_keys: list[str] = field(default_factory=list)
    constant: dict[str, str] = field(default_factory=dict)
    incomplete: list[str] = field(default_factory=list)
    paths: dict = field(default_factory=dict)


def sort_key(v):
    """Numbers in numeric order, then strings."""
    try:
        return (0, float(v), "")
    except (TypeError, ValueError):
        return (1, 0.0, str(v))


def match(key: str, patterns) -> bool:
    return any(fnmatch.fnmatchcase(key, p) for p in patterns)


def _num(v):
    if isinstance(v, bool) or v is None:
        return None
    if isinstance(v, (int, float)):
        return float(v) if math.isfinite(float(v)) else None
    return None


def _hydra_key(k: str) -> bool:
    return k == "hydra" or k.startswith("hydra.") or k.startswith("hydra/")


def read_overrides(job_dir: Path) -> dict[str, str]:
    """``.hydra/overrides.yaml`` of a run -> ``{key: value}`` (strings; ``+``/``~`` prefixes dropped)."""
    p = Path(job_dir) / ".hydra" / "overrides.yaml"
    if not p.exists():
        return {}

    items = OmegaConf.to_container(OmegaConf.load(p)) or []
    out = {}
    for it in items:
        k, _, v = str(it).partition("=")
        out[k.lstrip("+~")] = v
    return out


def _overrides(d: Path, metrics: dict) -> dict[str, str]:
    ov = read_overrides(d)
    if not ov and isinstance(metrics.get("provenance/overrides"), str):
        for it in metrics["provenance/overrides"].split():
            k, _, v = it.partition("=")
            ov[k.lstrip("+~")] = v
    return {k: v for k, v in ov.items() if not _hydra_key(k)}


def _walk(root: Path, max_depth: int | None, skip: set[Path]):
    stack = [(root, 0)]
    while stack:
        d, depth = stack.pop()
        if d in skip:
            continue
        if (d / "metrics.json").is_file():
            yield d
        if max_depth is not None and depth >= max_depth:
            continue
        try:
            kids = [c for c in d.iterdir() if c.is_dir() and not c.name.startswith(".") and not c.is_symlink()]
        except OSError:
            continue
        for c in sorted(kids, reverse=True):
            stack.append((c, depth + 1))


def find_runs(root: str | Path, metrics: list[str] | None = None, max_depth: int | None = None,
              skip: list[Path] | tuple = (), include_incomplete: bool = False) -> tuple[list[Run], list[str]]:
    """Every run folder under ``root`` (``root`` itself included; ``max_depth`` 1 = its children only),
    sorted by path (numeric job numbers in numeric order). ``metrics``: glob patterns of the metric
    keys to keep (default: every numeric value except ``provenance/*``). Returns ``(runs, incomplete)``:
    the names of the runs left out for ``"complete": false``. Unreadable ``metrics.json`` files are
    skipped with a warning."""
    root = Path(root)
    skip_set = {Path(s).resolve() for s in skip}
    runs, incomplete = [], []
    for d in _walk(root.resolve(), max_depth, skip_set):
        try:
            m = json.loads((d / "metrics.json").read_text())
        except (OSError, json.JSONDecodeError) as e:
            log.warning("%s: unreadable metrics.json (%s), skipped", d, e)
            continue
        if not isinstance(m, dict):
            log.warning("%s: metrics.json is not a JSON object, skipped", d)
            continue
        name = d.relative_to(root.resolve()).as_posix() or "."
        complete = m.get("complete", True) is not False
        if not complete and not include_incomplete:
            incomplete.append(name)
            continue
        vals = {k: x for k, v in m.items() if (x := _num(v)) is not None and not k.startswith("provenance/")
                and (metrics is None or match(k, metrics))}
        runs.append(Run(name, d, _overrides(d, m), vals, complete))
    runs.sort(key=lambda r: [sort_key(p) for p in r.name.split("/")])
    return runs, incomplete


def build_table(runs: list[Run], group_by: list[str] | None = None, replicate_keys=REPLICATE_KEYS,
                incomplete: list[str] | None = None) -> SweepTable:
    """Group ``runs`` (module docstring) into mean ± std rows."""
    okeys, mkeys, rows = [], [], []
    for r in runs:
        row = {"run": r.name, **r.overrides, **r.metrics}
        okeys += [k for k in r.overrides if k not in okeys]
        mkeys += [k for k in r.metrics if k not in mkeys]
        rows.append(row)
    mkeys = sorted(mkeys)
    varying = [k for k in okeys if len({row.get(k) for row in rows}) > 1]
    if group_by is None:
        group_by = [k for k in varying if not match(k, replicate_keys)]
    group_by = list(group_by)
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(row.get(k, "") for k in group_by), []).append(row)
    averaged = [k for k in varying if k not in group_by
                and any(len({row.get(k) for row in rs}) > 1 for rs in groups.values())]
    grows = []
    for key in sorted(groups, key=lambda t: [sort_key(v) for v in t]):
        rs = groups[key]
        g = {"n_runs": len(rs), **dict(zip(group_by, key))}
        g["averaged"] = " ".join(f"{k}={','.join(sorted({str(row.get(k, '')) for row in rs}, key=sort_key))}"
                                 for k in averaged if len({row.get(k) for row in rs}) > 1)
        for mk in mkeys:
            vals = [row[mk] for row in rs if mk in row]
            if vals:
                mean = math.fsum(vals) / len(vals)
                g[mk] = mean
                g[mk + "_std"] = math.sqrt(math.fsum((v - mean) ** 2 for v in vals) / len(vals))
                g[mk + "_n"] = len(vals)
        grows.append(g)
    constant = {k: str(rows[0].get(k)) for k in okeys if k not in varying and rows}
    return SweepTable(rows, grows, okeys, group_by, mkeys, averaged, constant, list(incomplete or []))


def fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def _mean_std(g: dict, k: str, digits: int = 3) -> str:
    if k not in g:
        return ""
    return f"{g[k]:.{digits}f} ± {g[k + '_std']:.{digits}f}"


def write_csv(path: Path, t: SweepTable) -> Path:
    """One CSV of runs and groups: a ``kind`` column (``run`` | ``mean`` | ``std``), ``run`` (its path),
    ``n_runs``, ``averaged`` (the replicate values a group averages), the override keys, then the metrics:
    per-run rows first, then the mean rows and the std rows of the groups."""
    cols = ["kind", "run", "n_runs", "averaged"] + t.override_keys + t.metric_keys
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in t.runs:
            w.writerow(["run", r["run"], 1, ""] + [r.get(k, "") for k in t.override_keys + t.metric_keys])
        for kind in ("mean", "std"):
            for g in t.groups:
                vals = [g.get(k if kind == "mean" else k + "_std", "") for k in t.metric_keys]
                w.writerow([kind, "", g["n_runs"], g["averaged"]] + [g.get(k, "") for k in t.override_keys] + vals)
    return path


def write_md(path: Path, t: SweepTable, title: str | None = None, runs_first: bool = False) -> Path:
    """The groups table (mean ± std), preceded by what is averaged, and the per-run table."""
    groups = ["## Mean ± std per group" + (f" ({', '.join(t.group_keys)})" if t.group_keys else ""), ""]
    avg = ", ".join(t.averaged_keys) if t.averaged_keys else "nothing (one run per group)"
    groups += [f"Averaged over: {avg}; std is the population std (ddof 0) over the runs of a group.", ""]
    if t.constant:
        groups += ["Same in every run: " + ", ".join(f"`{k}={v}`" for k, v in t.constant.items()), ""]
    groups += ["| " + " | ".join(t.group_keys + ["n_runs"] + t.metric_keys) + " |",
               "|" + "---|" * (len(t.group_keys) + 1 + len(t.metric_keys))]
    for g in t.groups:
        cells = [fmt(g.get(k, "")) for k in t.group_keys] + [str(g["n_runs"])]
        groups.append("| " + " | ".join(cells + [_mean_std(g, k) for k in t.metric_keys]) + " |")
    okeys = [k for k in t.override_keys if k not in t.constant]  # the constant ones are listed once above
    runs = ["## Runs", "", "| " + " | ".join(["run"] + okeys + t.metric_keys) + " |",
            "|" + "---|" * (1 + len(okeys) + len(t.metric_keys))]
    for r in t.runs:
        runs.append("| " + " | ".join(fmt(r.get(k, "")) for k in ["run"] + okeys + t.metric_keys) + " |")
    lines = [f"# {title}", ""] if title else []
    lines += (runs + [""] + groups) if runs_first else (groups + [""] + runs)
    if t.incomplete:
        lines += ["", "Left out (metrics.json says complete: false): " + ", ".join(t.incomplete)]
    path.write_text("\n".join(lines) + "\n")
    return path
