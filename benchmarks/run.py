"""make bench — runs every benchmarks/bench_*.py (or those named on the command line) in turn, then checks
every target.

    make bench                                   # all
    make bench ARGS="eyes clgm"                  # some
    make bench ARGS="--target clgm.eyes_per_s=1e9"   # a target changed (here: out of reach -> exit 1)

Each benchmark writes outputs/bench/<name>.json itself, with its ``checks`` (benchmarks/_checks.py);
ratios are measured side by side in one run. Each runs in its own Python process, so no state of one
(torch's thread count, worker pools, caches in memory) changes another's figures. At the end one summary
table lists every check (measured, target, pass/FAIL); the exit status is 1 when a check failed, a
benchmark crashed or wrote no result, 2 on a bad command line.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _checks import evaluate  # noqa: E402


def _targets(items: list[str]) -> dict[str, float]:
    out = {}
    for it in items:
        name, sep, val = it.partition("=")
        try:
            if not sep:
                raise ValueError
            out[name.strip()] = float(val)
        except ValueError:
            raise SystemExit(f"error: --target {it!r}: expected BENCH.CHECK=NUMBER, e.g. clgm.eyes_per_s=5000")
    return out


def summary(rows: list[tuple[str, dict]]) -> str:
    lines = ["| bench | check | measured | target | result |", "| --- | --- | --- | --- | --- |"]
    for bench, c in rows:
        m = c.get("measured")
        ms = "—" if m is None else f"{m:,.4g}{(' ' + c['unit']) if c.get('unit') else ''}"
        lines.append(f"| {bench} | {c['name']} | {ms} | {c['op']} {c['target']:,.4g} | "
                     f"{'pass' if c['passed'] else '**FAIL**'} |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="benchmarks/run.py", description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="*", help="benchmarks (default: every benchmarks/bench_*.py)")
    ap.add_argument("--target", action="append", default=[], metavar="BENCH.CHECK=VALUE",
                    help="override a check's target (repeatable)")
    a = ap.parse_args(argv)
    overrides = _targets(a.target)
    names = a.names or sorted(p.stem.removeprefix("bench_") for p in HERE.glob("bench_*.py"))
    for name in names:
        if not (HERE / f"bench_{name}.py").exists():
            print(f"error: no benchmark {HERE / f'bench_{name}.py'}", file=sys.stderr)
            return 2
    failed, rows, used = [], [], set()
    for name in names:
        path = HERE / f"bench_{name}.py"
        out = HERE.parent / "outputs" / "bench" / f"{name}.json"
        print(f"== bench {name}", flush=True)
        t0 = time.time()
        rc = subprocess.call([sys.executable, str(path)], cwd=HERE.parent)
        print(f"== bench {name} took {time.time() - t0:.1f} s", flush=True)
        if rc != 0:  # one failing benchmark does not lose the others' results
            failed.append(f"{name}: the benchmark exited with status {rc}")
            continue
        if not out.is_file() or out.stat().st_mtime < t0:
            failed.append(f"{name}: wrote no {out}")
            continue
        checks = json.loads(out.read_text()).get("checks")
        if not isinstance(checks, list) or not checks:
            failed.append(f"{name}: {out} has no checks")
            continue
        for c in checks:
            key = f"{name}.{c['name']}"
            used.add(key)
            r = evaluate(c, overrides.get(key))
            rows.append((name, r))
            if not r["passed"]:
                failed.append(f"{key}: measured {r['measured']:.4g} {r.get('unit', '')}, target {r['op']} "
                              f"{r['target']:.4g}".replace("  ", " "))
    unknown = sorted(set(overrides) - used)
    if unknown:
        failed.append(f"--target {', '.join(unknown)}: no such check in the benchmarks run")
    print(f"\nmake bench summary (load average {' / '.join(f'{x:.1f}' for x in os.getloadavg())}):")
    print(summary(rows))
    for f in failed:
        print(f"FAILED {f}", file=sys.stderr)
    print(f"{sum(r['passed'] for _, r in rows)}/{len(rows)} checks passed"
          + (f"; {len(failed)} failure(s)" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
