"""Results as code: every table of docs/RESULTS.md declared once, run, aggregated and rendered by one command.

``python -m nodgaze.report results [--quick] [--only TABLE ...] [--render-only] [--check]`` (= ``make results``):

1. **run** — each table's *blocks* (one Hydra multirun each: entry point, experiment(s) by config name,
   sweep overrides, seeds) under ``outputs/results/<commit>/<size>/<table>/<block>/``. A rerun at the same
   commit reuses the finished jobs (``skip_finished``, the runner's check that a job completed with the same
   overrides); progress is printed per run. A failed job does not stop the others: its cells show "—".
2. **aggregate** — each row's metrics over its replicates (seeds): per-seed values, mean, population std
   (ddof 0), into ``docs/results/<table>.json`` (small; what ran, with which command, at which commit).
3. **render** — the table and its *findings* (machine-checked claims, e.g. "CrtCLGM < CLGM, paired over
   seeds": holds / not distinguishable / reversed, with the paired differences and the spread) between the
   markers ``<!-- results:begin TABLE -->`` / ``<!-- results:end TABLE -->`` of docs/RESULTS.md, stamped with
   the commit, date, machine load and the exact command. A claim whose verdict differs from the one stored in
   the previous JSON is printed as ``CHANGED`` (and makes ``--check`` exit 1); a metric key no run wrote is
   shown as "—" and listed as ``missing`` (never a crash).

``--render-only`` re-renders from the stored JSON without running anything, and prints a diff of the
generated text against the file (the stamps excepted). The rendered text depends on the JSON only, so a
rerun at the same commit (finished jobs reused) leaves RESULTS.md unchanged except the stamp lines.

The tables themselves are declared in :mod:`nodgaze.report.specs`.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import os
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import yaml

__all__ = ["Block", "Row", "Col", "Claim", "Table", "aggregate", "evaluate_claim", "render_table",
           "replace_section", "run_tables", "main"]

VERDICTS = ("holds", "not distinguishable", "reversed")


# ----------------------------------------------------------------------------------------------- specs
@dataclass
class Block:
    """One Hydra multirun: ``python <entry> -m <fixed> <k>=<v1,v2,...> ...``. ``quick`` / ``full`` are the
    size overrides of each mode (a sweep key there replaces the same key of ``sweep``)."""

    name: str
    entry: str                       # train.py | evaluate.py
    sweep: dict[str, list]           # swept keys -> values (experiment=..., seed=0,1,2, ...)
    fixed: list[str] = field(default_factory=list)
    quick: list[str] = field(default_factory=list)
    full: list[str] = field(default_factory=list)
    quick_sweep: dict[str, list] = field(default_factory=dict)
    replicate: str = "seed"          # the override key averaged over (paired claims pair on it)

    def sweep_for(self, size: str) -> dict[str, list]:
        return {**self.sweep, **(self.quick_sweep if size == "quick" else {})}

    def overrides(self, size: str) -> list[str]:
        out = list(self.fixed) + list(self.quick if size == "quick" else self.full)
        for k, vals in self.sweep_for(size).items():
            out.append(f"{k}={','.join(_ov(v) for v in vals)}")
        return out

    def command(self, size: str, sweep_dir: str | Path) -> list[str]:
        return ["python", self.entry, "-m", *self.overrides(size), f"hydra.sweep.dir={sweep_dir}"]

    def n_jobs(self, size: str) -> int:
        return math.prod(len(v) for v in self.sweep_for(size).values())


@dataclass
class Row:
    """A table row: the runs of ``block`` whose overrides match ``match`` (key -> value, compared as
    strings); ``vars`` fill the ``{...}`` of the column keys (e.g. a row per n: ``{"n": 5}``)."""

    label: str
    block: str
    match: dict[str, object] = field(default_factory=dict)
    vars: dict[str, object] = field(default_factory=dict)


@dataclass
class Col:
    """A column: the metric ``key`` (may hold ``{var}``), shown as mean ± std over the replicates x ``scale``
    with ``digits`` decimals (``unit`` appended: "%", "°")."""

    key: str
    label: str
    digits: int = 2
    scale: float = 1.0
    unit: str = ""
    per_seed: bool = False           # a second column "per seed" with the replicate values
    not_for: tuple = ()              # row labels that cannot have this metric (shown "n/a", not flagged)
    full_only: bool = False          # the quick size does not compute it (shown "full size", not flagged)


@dataclass
class Claim:
    """``a`` < ``b`` (``less=True``) or ``a`` > ``b`` on a metric, paired over the replicates. A side is
    ``(row label, metric key)``. Verdict: the mean paired difference d (a − b), its std over the pairs; the
    spread is the larger seed-to-seed std of the two sides. |mean d| ≤ spread -> "not distinguishable";
    else "holds" if d has the claimed sign, "reversed" if not. ``threshold``: ``a`` against a constant
    (e.g. a target), same rule with the spread of ``a``. ``text``: the claim in words (thesis wording)."""

    text: str
    a: tuple[str, str]
    b: tuple[str, str] | None = None
    less: bool = True
    threshold: float | None = None
    digits: int = 2
    unit: str = ""


@dataclass
class Table:
    name: str
    title: str
    blocks: list[Block]
    rows: list[Row]
    cols: list[Col]
    claims: list[Claim] = field(default_factory=list)
    note: str = ""                   # one generated sentence under the table (sizes, what a cell is)
    full_minutes: str = ""           # the documented full-size cost on this 2-core machine


# ----------------------------------------------------------------------------------------------- helpers
def _ov(v) -> str:
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_ov(x) for x in v) + "]"
    return str(v)


def _num(v):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _fmt(v, digits: int) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def _mean_std(vals: list[float]) -> tuple[float | None, float | None]:
    if not vals:
        return None, None
    m = sum(vals) / len(vals)
    return m, math.sqrt(sum((x - m) ** 2 for x in vals) / len(vals))


CODE_PATHS = ["src", "conf", "train.py", "evaluate.py", "analyze.py", ":(exclude)src/nodgaze/report"]


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=True).stdout.strip()


def git_commit(root: Path) -> str:
    """HEAD, short (``-dirty`` when tracked files differ from it)."""
    try:
        return _git(root, "rev-parse", "--short=7", "HEAD") + ("-dirty" if _git(root, "status", "--porcelain",
                                                                                  "--untracked-files=no") else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def code_commit(root: Path) -> str:
    """The last commit that changed what the runs execute (src/ except this report, conf/, the entry points),
    ``-dirty`` when those files differ from HEAD: the key under which finished runs are reused, so a
    commit of docs or of the report code alone reruns nothing."""
    try:
        c = _git(root, "log", "-1", "--format=%h", "--abbrev=7", "--", *CODE_PATHS)
        dirty = _git(root, "status", "--porcelain", "--untracked-files=no", "--", *CODE_PATHS)
        return (c or "none") + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine_load() -> str:
    try:
        return " / ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "?"


# ----------------------------------------------------------------------------------------------- running
def _read_overrides(job: Path) -> dict[str, str]:
    p = job / ".hydra" / "overrides.yaml"
    out: dict[str, str] = {}
    if p.is_file():
        for s in yaml.safe_load(p.read_text()) or []:
            k, _, v = str(s).partition("=")
            out[k.lstrip("+~")] = v
    return out


def read_jobs(sweep_dir: Path) -> list[dict]:
    """``[{"overrides": {...}, "metrics": {...}, "complete": bool, "path": str}]`` for the job folders of a
    multirun folder (a bad metrics.json is reported and skipped, never fatal)."""
    jobs = []
    if not sweep_dir.is_dir():
        return jobs
    for mp in sorted(sweep_dir.glob("*/metrics.json")):
        try:
            m = json.loads(mp.read_text())
        except (OSError, json.JSONDecodeError) as e:
            print(f"  warning: {mp}: unreadable metrics.json ({e}); left out", file=sys.stderr)
            continue
        jobs.append({"overrides": _read_overrides(mp.parent), "metrics": m, "complete": m.get("complete") is True,
                     "path": str(mp.parent)})
    return jobs


def _relative(p: Path, root: Path) -> Path:
    try:
        return Path(p).resolve().relative_to(root)
    except ValueError:
        return Path(p).resolve()


def runs_wall_s(sweep_dir: Path) -> float:
    """Wall time of a multirun's jobs from their folders: the last ``metrics.json`` written minus the first
    job's start (its ``.hydra/config.yaml``), so a reused multirun still reports the time it took."""
    starts = [p.stat().st_mtime for p in sweep_dir.glob("*/.hydra/config.yaml")]
    ends = [p.stat().st_mtime for p in sweep_dir.glob("*/metrics.json")]
    return max(ends) - min(starts) if starts and ends else 0.0


def run_block(block: Block, size: str, rel_dir: Path, root: Path, log_dir: Path) -> tuple[int, float]:
    """Run one multirun (finished jobs skipped by the runner) in ``root``, into ``rel_dir`` (relative to
    ``root``), printing per-run progress; returns (exit status, wall seconds)."""
    sweep_dir = root / rel_dir
    n = block.n_jobs(size)
    done0 = sum(j["complete"] for j in read_jobs(sweep_dir))
    cmd = block.command(size, rel_dir)
    print(f"  [{block.name}] {n} runs ({done0} already finished at this commit): {shlex.join(cmd)}", flush=True)
    if done0 >= n:
        return 0, 0.0
    log_dir.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
    src = str(root / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    t0 = time.time()
    with open(log_dir / f"{block.name}.log", "w") as log:
        p = subprocess.Popen([sys.executable, *cmd[1:]], cwd=root, stdout=log, stderr=subprocess.STDOUT, env=env)
        last = done0
        while p.poll() is None:
            time.sleep(3)
            done = sum(j["complete"] for j in read_jobs(sweep_dir))
            if done != last:
                print(f"    {block.name}: {done}/{n} runs finished ({time.time() - t0:.0f} s)", flush=True)
                last = done
    done = sum(j["complete"] for j in read_jobs(sweep_dir))
    wall = time.time() - t0
    status = "ok" if p.returncode == 0 else f"exit {p.returncode} (log: {log_dir / (block.name + '.log')})"
    print(f"    {block.name}: {done}/{n} runs finished in {wall:.0f} s, {status}", flush=True)
    return p.returncode, wall


# ----------------------------------------------------------------------------------------------- aggregating
def _matches(ov: dict[str, str], match: dict) -> bool:
    return all(ov.get(k) == _ov(v) for k, v in match.items())


def aggregate(table: Table, jobs: dict[str, list[dict]], size: str = "full") -> dict:
    """Rows x columns of per-replicate values, mean and std; the metric keys no run wrote (``missing``)."""
    rows, missing = {}, []
    for r in table.rows:
        block = next(b for b in table.blocks if b.name == r.block)
        sel = [j for j in jobs.get(r.block, []) if j["complete"] and _matches(j["overrides"], r.match)]
        cells = {}
        for c in table.cols:
            key = c.key.format(**r.vars)
            per = {}
            for j in sel:
                v = _num(j["metrics"].get(key))
                if v is not None:
                    per[j["overrides"].get(block.replicate, "-")] = v * c.scale
            per = dict(sorted(per.items(), key=lambda kv: (_num(kv[0]) is None, _num(kv[0]) or 0, kv[0])))
            m, s = _mean_std(list(per.values()))
            cells[c.label] = {"key": key, "values": per, "mean": m, "std": s}
            if sel and not per and r.label not in c.not_for and not (c.full_only and size == "quick"):
                missing.append(f"{r.label}: {key}")
        rows[r.label] = {"runs": len(sel), "cells": cells}
    return {"rows": rows, "missing": missing}


def _side(agg: dict, table: Table, side: tuple[str, str]) -> dict:
    label, key = side
    row = agg["rows"].get(label, {"cells": {}})
    spec_row = next((r for r in table.rows if r.label == label), None)
    for c in table.cols:
        k = c.key.format(**(spec_row.vars if spec_row else {}))
        if k == key or c.label == key:
            return row["cells"].get(c.label, {"values": {}})
    return {"values": {}}


def evaluate_claim(claim: Claim, agg: dict, table: Table) -> dict:
    a = _side(agg, table, claim.a)
    av = a.get("values", {})
    if claim.b is not None:
        bv = _side(agg, table, claim.b).get("values", {})
        common = [s for s in av if s in bv]
        d = [av[s] - bv[s] for s in common]
        spread = max(_mean_std(list(av.values()))[1] or 0.0, _mean_std(list(bv.values()))[1] or 0.0)
    else:
        common = list(av)
        d = [av[s] - claim.threshold for s in common]
        spread = _mean_std(list(av.values()))[1] or 0.0
    out = {"text": claim.text, "pairs": dict(zip(common, d)), "spread": spread}
    if not d:
        out.update(verdict="no data", mean_diff=None, std_diff=None)
        return out
    md, sd = _mean_std(d)
    right_sign = md < 0 if claim.less else md > 0
    verdict = "not distinguishable" if abs(md) <= spread else ("holds" if right_sign else "reversed")
    if claim.b is not None and len(d) < 2:
        verdict = "not distinguishable"  # one seed: no seed-to-seed spread to compare the difference with
        out["note"] = "one seed"
    out.update(verdict=verdict, mean_diff=md, std_diff=sd,
               same_sign=sum((x < 0) == claim.less and x != 0 for x in d))
    return out


def finding_line(claim: Claim, res: dict) -> str:
    dg, u = claim.digits, claim.unit
    if res["verdict"] == "no data":
        return f"- {claim.text}: **no data** (a side has no value; see missing keys)"
    same_row = claim.b is not None and claim.a[0] == claim.b[0]
    this = f"{claim.a[0]} {claim.a[1]}" if same_row else claim.a[0]
    other = (f"{claim.b[0]} {claim.b[1]}" if same_row else claim.b[0]) if claim.b else f"{claim.threshold:g}{u}"
    pairs = ", ".join(f"{x:+.{dg}f}" for x in res["pairs"].values())
    n = len(res["pairs"])
    paired = f"paired over {n} seed{'s' if n != 1 else ''}: " if claim.b else f"over {n} seed{'s' if n != 1 else ''}: "
    if res.get("note"):
        paired = f"{res['note']}: "
    return (f"- {claim.text}: **{res['verdict']}** — {this} − {other} = {res['mean_diff']:+.{dg}f}{u} "
            f"± {res['std_diff']:.{dg}f} ({paired}{pairs}; claimed direction in {res['same_sign']}/{n}; "
            f"seed-to-seed spread {res['spread']:.{dg}f}{u})")


# ----------------------------------------------------------------------------------------------- rendering
def render_table(table: Table, data: dict) -> str:
    """The generated markdown of one table (no stamp: it depends on ``data`` only)."""
    agg = data["aggregate"]
    lines = [f"#### {table.title}", ""]
    head = ["configuration"]
    for c in table.cols:
        head.append(c.label)
        if c.per_seed:
            head.append("per seed")
    lines += ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in table.rows:
        row = agg["rows"].get(r.label, {"runs": 0, "cells": {}})
        cells = [r.label + (f" (n={row['runs']})" if row["runs"] and "seed" not in data.get("replicate", "seed")
                            else "")]
        for c in table.cols:
            cell = row["cells"].get(c.label, {"mean": None, "values": {}})
            if cell["mean"] is None and r.label in c.not_for:
                cells.append("n/a")
            elif cell["mean"] is None and c.full_only and data["size"] == "quick":
                cells.append("full size")
            elif cell["mean"] is None:
                cells.append("—")
            elif len(cell["values"]) == 1:
                cells.append(f"{_fmt(cell['mean'], c.digits)}{c.unit}")
            else:
                cells.append(f"{_fmt(cell['mean'], c.digits)}{c.unit} ± {_fmt(cell['std'], c.digits)}")
            if c.per_seed:
                cells.append(" / ".join(_fmt(v, c.digits) for v in cell["values"].values()) or "—")
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    nseeds = sorted({s for row in agg["rows"].values() for c in row["cells"].values() for s in c["values"]},
                    key=lambda s: (_num(s) is None, _num(s) or 0, s))
    lines.append(f"Cells: mean ± std (population, ddof 0) over {data.get('replicate', 'seed')} = "
                 f"{', '.join(nseeds) or '—'}; size `{data['size']}`. {table.note}".rstrip())
    if agg["missing"]:
        lines += ["", "Not written by these runs (shown as —): " + "; ".join(f"`{m}`" for m in agg["missing"])]
    if data.get("claims"):
        lines += ["", "Findings (generated; rule: |mean paired difference| ≤ the larger seed-to-seed std -> not "
                      "distinguishable):", ""]
        lines += [finding_line(c, res) for c, res in zip(table.claims, data["claims"])]
    return "\n".join(lines)


def stamp_lines(data: dict) -> str:
    cmds = "\n".join(data["commands"])
    return (f"<!-- generated by `{data['report_command']}` — do not edit between the markers -->\n"
            f"*Generated at commit `{data['commit']}` (runs of code commit `{data.get('code_commit', data['commit'])}`), {data['date']}, load average {data['load']} "
            f"(1/5/15 min), size `{data['size']}`, {data['wall_s']:.0f} s of runs (from their job folders; "
            f"finished runs of the same code are reused).*"
            f"\n\n```\n{cmds}\n```")


_STAMP = re.compile(r"^(<!-- generated by .*-->|\*Generated at commit .*\*)$", re.M)


def section_text(table: Table, data: dict) -> str:
    return stamp_lines(data) + "\n\n" + render_table(table, data)


def replace_section(text: str, name: str, body: str) -> str:
    b, e = f"<!-- results:begin {name} -->", f"<!-- results:end {name} -->"
    if b not in text or e not in text:
        raise KeyError(f"docs/RESULTS.md: no markers {b} ... {e}")
    i, j = text.index(b) + len(b), text.index(e)
    return text[:i] + "\n" + body.rstrip() + "\n" + text[j:]


def strip_stamps(text: str) -> str:
    return _STAMP.sub("<stamp>", text)


# ----------------------------------------------------------------------------------------------- driver
def run_tables(tables: list[Table], root: Path, size: str, render_only: bool, results_md: Path,
               json_dir: Path, argv_str: str, outputs: Path, check: bool = False) -> int:
    commit, code = git_commit(root), code_commit(root)
    changed_claims, missing_total, failed = [], [], []
    for t in tables:
        jp = json_dir / f"{t.name}.json"
        old = json.loads(jp.read_text()) if jp.is_file() else None
        if render_only:
            if old is None:
                print(f"{t.name}: no {jp}; run without --render-only first", file=sys.stderr)
                failed.append(t.name)
                continue
            data = old
        else:
            print(f"== {t.name}: {t.title} ({size})", flush=True)
            rel = _relative(outputs, root) / code / size / t.name  # commands name it relative to the repository
            jobs, cmds, wall = {}, [], 0.0
            for b in t.blocks:
                rc, _ = run_block(b, size, rel / b.name, root, root / rel / "logs")
                wall += runs_wall_s(root / rel / b.name)
                if rc != 0:
                    failed.append(f"{t.name}/{b.name}")
                jobs[b.name] = read_jobs(root / rel / b.name)
                cmds.append("OMP_NUM_THREADS=1 " + shlex.join(b.command(size, rel / b.name)))
            agg = aggregate(t, jobs, size)
            data = {"table": t.name, "title": t.title, "size": size, "commit": commit, "code_commit": code,
                    "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "load": machine_load(),
                    "wall_s": wall, "commands": cmds,
                    "report_command": f"python -m nodgaze.report results{' --quick' if size == 'quick' else ''} "
                                      f"--only {t.name}",
                    "replicate": t.blocks[0].replicate, "aggregate": agg}
            data["claims"] = [evaluate_claim(c, agg, t) for c in t.claims]
            json_dir.mkdir(parents=True, exist_ok=True)
            jp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
        if old is not None and not render_only:
            for c_old, c_new in zip(old.get("claims", []), data.get("claims", [])):
                if c_old.get("text") == c_new.get("text") and c_old.get("verdict") != c_new.get("verdict"):
                    changed_claims.append(f"{t.name}: {c_new['text']}: {c_old['verdict']} -> {c_new['verdict']}")
        missing_total += [f"{t.name}: {m}" for m in data["aggregate"]["missing"]]
        text = results_md.read_text()  # read per table: a long run does not overwrite edits made meanwhile
        new_text = replace_section(text, t.name, section_text(t, data))
        if render_only:
            diff = list(difflib.unified_diff(strip_stamps(text).splitlines(), strip_stamps(new_text).splitlines(),
                                             "RESULTS.md", f"RESULTS.md ({t.name} re-rendered)", lineterm="", n=1))
            print(f"{t.name}: " + ("unchanged (stamps excepted)" if not diff else "differs:\n" + "\n".join(diff)))
        results_md.write_text(new_text)
        for c, res in zip(t.claims, data.get("claims", [])):
            print("  " + finding_line(c, res)[2:])
    for m in missing_total:
        print(f"MISSING (shown as —): {m}")
    for c in changed_claims:
        print(f"CHANGED: {c}")
    for f in failed:
        print(f"FAILED: {f}", file=sys.stderr)
    print(f"wrote {results_md} and {json_dir}/*.json")
    return 1 if failed or (check and changed_claims) else 0


def main(argv: list[str] | None, TABLES: dict[str, Table]) -> int:
    """The command line over ``TABLES`` (name -> :class:`Table`; :data:`nodgaze.report.specs.TABLES`, which
    imports this module's types: handed in by ``python -m nodgaze.report results`` so the two do not form a
    circle)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog="python -m nodgaze.report results", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="the CI sizes (each table's `quick` overrides)")
    ap.add_argument("--only", nargs="*", default=None, metavar="TABLE", help=f"tables: {', '.join(TABLES)}")
    ap.add_argument("--render-only", action="store_true", help="re-render from docs/results/*.json, run nothing")
    ap.add_argument("--check", action="store_true", help="exit 1 when a finding's verdict changed")
    ap.add_argument("--root", default=".", help="the repository (default: the current folder)")
    ap.add_argument("--outputs", default="outputs/results", help="where the runs go")
    a = ap.parse_args(argv)
    root = Path(a.root).resolve()
    names = a.only or list(TABLES)
    unknown = [n for n in names if n not in TABLES]
    if unknown:
        print(f"error: --only {' '.join(unknown)}: no such table; tables: {', '.join(TABLES)}", file=sys.stderr)
        return 2
    md = root / "docs" / "RESULTS.md"
    if not md.is_file():
        print(f"error: {md}: not found (run from the repository root or pass --root)", file=sys.stderr)
        return 2
    size = "quick" if a.quick else "full"
    argv_str = "python -m nodgaze.report results" + (" " + shlex.join(argv) if argv else "")
    try:
        rc = run_tables([TABLES[n] for n in names], root, size, a.render_only, md, root / "docs" / "results",
                        argv_str, root / a.outputs, check=a.check)
    except KeyError as e:
        print(f"error: {e.args[0]}", file=sys.stderr)
        return 2
    return rc
