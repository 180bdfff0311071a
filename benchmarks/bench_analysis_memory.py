"""Peak memory of ``python analyze.py`` against the recording's length (docs/analysis.md, "Memory on long
recordings"): a BIWI-format sequence of N frames (the real fixture frame linked N times; tracked throughout,
so every per-frame path runs), each N in its own process, peak RSS read by GNU ``time -f %M``.

    .venv/bin/python benchmarks/run.py analysis_memory                 # N = 450, 4500
    NODGAZE_BENCH_FRAMES=450,4500,18000 .venv/bin/python benchmarks/run.py analysis_memory

Writes outputs/bench/analysis_memory.json: per N the peak RSS (MB = 2^20 bytes), frames, wall time; the
slope (KB a frame) between the two longest; ``hour_peak_mb`` = the longest run's peak plus the slope times
the frames up to one participant-hour at 30 fps (108,000) — an extrapolation, labelled so; ``checks``:
slope < 4 KB a frame (what the 1.5-GB hour allows) and the extrapolated hour < 1,536 MB (the issue's 1.5 GB).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402

from nodgaze.headpose.io.biwi import link_repeated_frame  # noqa: E402

HOUR = 108_000


def peak_rss_mb(seq: Path, out: Path) -> tuple[float, dict, float]:
    t0 = time.perf_counter()
    r = subprocess.run(["/usr/bin/time", "-f", "RSS_KB %M", sys.executable, str(ROOT / "analyze.py"), f"input={seq}",
                        "analysis.progress=false", "analysis.video=false", f"hydra.run.dir={out}"],
                       capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-2000:])
    kb = [ln for ln in r.stderr.splitlines() if ln.startswith("RSS_KB")][-1].split()[1]
    return int(kb) / 1024.0, json.loads((out / "metrics.json").read_text()), time.perf_counter() - t0


def main() -> int:
    shared = Path(os.environ.get("NODGAZE_SHARED", ROOT.parent / "shared"))
    sizes = [int(x) for x in os.environ.get("NODGAZE_BENCH_FRAMES", "450,4500").split(",")]
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            seq = link_repeated_frame(shared / "fixtures" / "biwi" / "hpdb" / "01", Path(tmp) / f"s{n}" / "01", n)
            mb, m, wall = peak_rss_mb(seq, Path(tmp) / f"run{n}")
            runs.append({"frames": n, "peak_rss_mb": mb, "frames_analysed": m["frames"], "tracked_ratio": m["tracked_ratio"],
                         "wall_s": wall, "fps": m["fps"]})
            print(json.dumps(runs[-1]), flush=True)
    a, b = runs[-2], runs[-1]
    slope = (b["peak_rss_mb"] - a["peak_rss_mb"]) * 1024.0 / (b["frames"] - a["frames"])
    hour = b["peak_rss_mb"] + max(slope, 0.0) * (HOUR - b["frames"]) / 1024.0
    out = {"runs": runs, "slope_kb_per_frame": slope, "slope_between": [a["frames"], b["frames"]],
           "hour_peak_mb": hour, "hour_note": "extrapolated: the longest run's peak + slope x the frames to 108,000",
           "load_avg_1min": os.getloadavg()[0],
           "checks": [check("slope_kb_per_frame", slope, "<", 4.0, "KB/frame"),
                      check("hour_peak_mb", hour, "<", 1536.0, "MB")]}
    path = ROOT / "outputs" / "bench" / "analysis_memory.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(json.dumps({k: v for k, v in out.items() if k != "runs"}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
