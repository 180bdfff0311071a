"""make bench — runs every benchmarks/bench_*.py (or those named on the command line) in turn.

Each benchmark writes outputs/bench/<name>.json itself; ratios are measured side by side in one run.
Each runs in its own Python process, so no state of one (torch's thread count, worker pools, caches
in memory) changes another's figures.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> int:
    names = argv or sorted(p.stem.removeprefix("bench_") for p in HERE.glob("bench_*.py"))
    failed = []
    for name in names:
        path = HERE / f"bench_{name}.py"
        if not path.exists():
            print(f"no benchmark {path}", file=sys.stderr)
            return 2
        print(f"== bench {name}", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call([sys.executable, str(path)], cwd=HERE.parent)
        if rc != 0:  # one failing benchmark does not lose the others' results
            print(f"bench {name} failed (exit status {rc})", file=sys.stderr)
            failed.append(name)
        print(f"== bench {name} took {time.perf_counter() - t0:.1f} s", flush=True)
    if failed:
        print("failed:", ", ".join(failed), file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
