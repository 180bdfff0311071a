"""What each reader does with each mutation class: the table of docs/RELIABILITY.md, measured.

For every target of tests/fuzz/targets.py, every file a mutation may touch and every mutation class of
its kind, ``--cases`` inputs with exactly that one mutation go through :func:`targets.run_case` (the
fuzz property); the outcomes are counted and written to ``outputs/fuzz/outcomes.json`` and, as the
markdown table, ``outputs/fuzz/outcomes.md``. A property failure is counted as ``FAIL`` (and its input
saved under outputs/fuzz/crashes/). Run: ``.venv/bin/python fuzz/outcomes.py --cases 10``.
"""

from __future__ import annotations

import argparse
import collections
import json
import logging
import sys
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT / "tests" / "fuzz", ROOT / "tests" / "data"):
    sys.path.insert(0, str(p))

import mutators  # noqa: E402
import targets  # noqa: E402

WORDS = {"valid": "valid data", "error": "DataError(file)", "error_located": "DataError(file+row/byte)",
         "skip": "skipped+counted", "lost": "frame lost", "FAIL": "**FAIL**"}


def _words(label: str, target: str) -> str:
    if "|" in label:
        r, s = label.split("|")
        mode = "sequence" if target == "biwi_frame" else "skip mode"
        return f"{WORDS[r]}; {mode}: {WORDS[s]}"
    return WORDS.get(label, label)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10)
    ap.add_argument("--targets", nargs="*", default=None)
    ap.add_argument("--format-only", action="store_true", help="rewrite outcomes.md from outcomes.json")
    args = ap.parse_args(argv)
    logging.disable(logging.WARNING)
    out = ROOT / "outputs" / "fuzz"
    table: dict = {}
    if (args.targets or args.format_only) and (out / "outcomes.json").is_file():  # remeasure some targets, keep the others
        table = json.loads((out / "outcomes.json").read_text())
    for name, t in targets.TARGETS.items():
        if args.format_only or (args.targets and name not in args.targets):
            continue
        for fname, kind in sorted(t.kinds.items()):
            ops = mutators.OPS[kind] + ((mutators.delete,) if fname in t.optional else ())
            for op in dict.fromkeys(ops):
                counts = collections.Counter()
                for k in range(args.cases):
                    src = mutators.RandomSource(zlib.crc32(f"{name}/{fname}/{op.__name__}/{k}".encode()))
                    seed = src.int(0, len(t.seed_files) - 1)
                    files = dict(t.seed_files[seed])
                    files[fname] = op(files[fname], kind, src, t.boundaries.get(fname))
                    case = targets.Case(name, seed, files, [(fname, op.__name__)])
                    try:
                        counts[targets.run_case(t, case).label] += 1
                    except targets.FuzzFailure as e:
                        counts["FAIL"] += 1
                        print(str(e).splitlines()[0], flush=True)
                table.setdefault(name, {}).setdefault(fname, {})[op.__name__] = dict(counts)
        table[name] = {f: table[name][f] for f in sorted(table[name])}
        print(f"{name}: done", flush=True)
    out.mkdir(parents=True, exist_ok=True)
    table = {n: table[n] for n in targets.TARGETS if n in table}
    (out / "outcomes.json").write_text(json.dumps(table, indent=1) + "\n")
    lines = ["| target | reader |", "|---|---|"]
    lines += [f"| {n} | `{targets.TARGETS[n].reader}` |" for n in table]
    lines += ["", "| target | file | mutation class | result (of %d inputs each) |" % args.cases, "|---|---|---|---|"]
    for name, files in table.items():
        for fname, ops in files.items():
            for op, counts in ops.items():
                res = ", ".join(f"{_words(k, name)} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
                lines.append(f"| {name} | `{fname}` | {op} | {res} |")
    (out / "outcomes.md").write_text("\n".join(lines) + "\n")
    fails = sum(c.get("FAIL", 0) for f in table.values() for o in f.values() for c in o.values())
    print(f"{fails} property failures")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
