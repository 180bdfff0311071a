"""``make fuzz``: run every atheris target (fuzz/fuzz_*.py) for ``--seconds`` each.

Per target: the corpus grows in ``outputs/fuzz/corpus/<target>/`` (seeded with the valid files of
tests/fuzz/targets.py on the first run), crash inputs land in ``outputs/fuzz/crashes/<target>/`` (the raw
libFuzzer input ``crash-*``, and the decoded files of the case), the fuzzer's log in
``outputs/fuzz/logs/<target>.log``; ``outputs/fuzz/summary.json`` lists executions, coverage and the
exit status of each. Exit status 1 when any target found a failing input. Nothing is written outside
``outputs/fuzz/``.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "outputs" / "fuzz"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=int, default=60, help="fuzzing time per target (FUZZ_SECONDS)")
    ap.add_argument("--targets", nargs="*", default=None, help="e.g. biwi utmultiview (default: all)")
    args = ap.parse_args(argv)
    scripts = sorted((ROOT / "fuzz").glob("fuzz_*.py"))
    if args.targets:
        scripts = [s for s in scripts if s.stem[len("fuzz_"):] in args.targets]
    summary = {}
    for script in scripts:
        name = script.stem[len("fuzz_"):]
        corpus, crashes, logs = OUT / "corpus" / name, OUT / "crashes" / name, OUT / "logs"
        for d in (corpus, crashes, logs):
            d.mkdir(parents=True, exist_ok=True)
        if not any(corpus.iterdir()):
            subprocess.run([sys.executable, str(script), "--write-seeds", str(corpus)], check=True, cwd=ROOT)
        cmd = [sys.executable, str(script), str(corpus), f"-max_total_time={args.seconds}",
               f"-artifact_prefix={crashes}/", "-timeout=20", "-rss_limit_mb=4096", "-print_final_stats=1"]
        t0 = time.time()
        with open(logs / f"{name}.log", "w") as log:
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT).returncode
        text = (logs / f"{name}.log").read_text(errors="replace")
        execs = re.findall(r"stat::number_of_executed_units:\s*(\d+)", text)
        cov = re.findall(r"cov: (\d+) ft: (\d+)", text)
        summary[name] = {"exit_status": rc, "seconds": round(time.time() - t0, 1),
                         "executions": int(execs[-1]) if execs else None,
                         "coverage_edges": int(cov[-1][0]) if cov else None,
                         "corpus_files": sum(1 for _ in corpus.iterdir()),
                         "crash_files": sorted(p.name for p in crashes.glob("crash-*"))}
        status = "ok" if rc == 0 else f"FAILED (exit {rc}; see {logs / (name + '.log')})"
        print(f"{name:14s} {summary[name]['executions']} runs, cov {summary[name]['coverage_edges']}: {status}",
              flush=True)
    (OUT / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return 0 if all(v["exit_status"] == 0 for v in summary.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
