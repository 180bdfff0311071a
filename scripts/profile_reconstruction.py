"""Thread-CPU profile inside HeadFusion's reconstruction during an ``analyze.py`` run (docs/analysis.md
"Speed", issue 23's start-up): the TSDF fusion kernel, the surface-point search, the head-model update as a
whole (fusion + surface points + the samples' draw), and the bias correction (its marching cubes separately).

    PYTHONPATH=src .venv/bin/python scripts/profile_reconstruction.py input=<session>/p1 analysis.video=false \\
        analysis.progress=false headpose.fitting_synchronous=true

The arguments are ``analyze.py``'s (Hydra overrides; the run writes under ``outputs/`` as usual). Each part is
timed with ``time.thread_time`` of the thread that runs it (the reconstruction thread's own where it is on),
so the other jobs on a shared machine do not count; the stages of the loop are in the run's ``metrics.json``
(``cpu_ms_per_frame/<stage>``). Prints one ``PROFILE {...}`` line (ms in all, calls, ms a call) at exit.
"""

from __future__ import annotations

import atexit
import collections
import json
import runpy
import sys
import threading
import time
from pathlib import Path

from nodgaze.headpose import tracker, tsdf

_ms = collections.defaultdict(float)
_calls = collections.Counter()
_lock = threading.Lock()


def _timed(owner, name: str, key: str) -> None:
    f = getattr(owner, name)

    def wrapper(*args, **kwargs):
        c0 = time.thread_time()
        try:
            return f(*args, **kwargs)
        finally:
            with _lock:
                _ms[key] += (time.thread_time() - c0) * 1e3
                _calls[key] += 1

    setattr(owner, name, wrapper)


def _report() -> None:
    out = {k: {"ms": round(v, 1), "calls": _calls[k], "ms_per_call": round(v / max(_calls[k], 1), 2)}
           for k, v in _ms.items()}
    print("PROFILE", json.dumps(out), flush=True)


if __name__ == "__main__":
    _timed(tsdf.TSDFVolume, "fuse", "fusion_kernel")
    _timed(tsdf.TSDFVolume, "surface_points", "surface_points")
    _timed(tsdf.TSDFVolume, "mesh", "correction_marching_cubes")
    _timed(tracker.HeadFusionTracker, "_update_model", "model_update")
    _timed(tracker.HeadFusionTracker, "_correct_bias", "correction")
    atexit.register(_report)
    root = Path(__file__).resolve().parents[1]
    sys.argv = [str(root / "analyze.py")] + sys.argv[1:]
    runpy.run_path(str(root / "analyze.py"), run_name="__main__")
