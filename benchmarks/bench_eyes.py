"""Speed of nodgaze.synth.eyeimages: 36x60 real_like samples per second on all cores (make bench).

Writes outputs/bench/eyes.json. Both renderer backends (docs/eyes.md, "Speed") render the same
``BENCH_EYES_SAMPLES`` (12,000) real_like samples (images, labels, 55 landmarks 2D + 3D, sensor effects,
cache off) with one worker per core, side by side in this run:

- ``samples_per_s``: the default ``compiled`` backend, wall clock including the pool's start-up;
  ``samples_per_s_reference``: the previous ``open3d`` backend (Open3D ray casting + numpy shading, the
  real previous code path, still selectable with ``backend="open3d"``); ``speedup`` = their ratio.
- ``*_cpu_bound``: cores / (worker CPU seconds per sample), what the cores give when they are ours (the
  machine is shared: read the wall-clock figures with the load average, also recorded).
- ``single_cpu_*_ms``: one process, CPU time per sample split into geometry / render (in the workers'
  batches: 128 compiled, 32 open3d) / effects, for both backends.
- ``first_call_s``: loading the compiled kernels in a fresh process (from numba's cache, which
  ``scripts/install.sh`` fills; the bench warms it first, so a compilation is never counted);
  ``pool_start_s``: a 2-sample set once the forkserver runs (the per-set cost of starting the workers;
  the first set of a process also starts the forkserver, which ``samples_per_s`` includes).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
__import__("sys").path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402  (benchmarks/_checks.py: the targets, checked by run.py)
NUM_SAMPLES = int(os.environ.get("BENCH_EYES_SAMPLES", "12000"))


def _single_process_breakdown(backend: str, n: int = 256) -> dict:
    import cv2

    from nodgaze.synth.eyeimages.assets import load_assets
    from nodgaze.synth.eyeimages.effects import apply_effects, check_effects
    from nodgaze.synth.eyeimages.pool import RENDER_BATCH
    from nodgaze.synth.eyeimages.render import EyeRenderer
    from nodgaze.synth.eyeimages.sampling import DEFAULT_EFFECTS, plan_samples

    assets = load_assets()
    r = EyeRenderer(assets=assets, backend=backend)
    plan = plan_samples("real_like", n, 4, n // 4, (30.0, 40.0), (20.0, 30.0), 1, None, None, assets)
    eff = check_effects(DEFAULT_EFFECTS["real_like"])
    params = plan["params"]
    g = r.geometries(params[:8])
    r.render_batch(params[:8], g, [r.crop_box(x.full_landmarks_2d) for x in g])
    # CPU time of this thread: on a shared machine wall time measures the neighbours too.
    clock = time.thread_time
    t0 = clock()
    geoms = r.geometries(params)
    boxes = [r.crop_box(g.full_landmarks_2d, p.crop_jitter) for p, g in zip(params, geoms)]
    t1 = clock()
    bs = RENDER_BATCH[backend]
    imgs = np.concatenate([r.render_batch(params[i:i + bs], geoms[i:i + bs], boxes[i:i + bs])
                           for i in range(0, n, bs)])
    t2 = clock()
    for i, img in enumerate(imgs):
        apply_effects(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), eff, np.random.default_rng(i))
    t3 = clock()
    sfx = "" if backend == "compiled" else "_reference"
    t_geo, t_ren, t_eff = t1 - t0, t2 - t1, t3 - t2
    return {f"single_cpu_geometry_ms{sfx}": 1e3 * t_geo / n, f"single_cpu_render_ms{sfx}": 1e3 * t_ren / n,
            f"single_cpu_effects_ms{sfx}": 1e3 * t_eff / n,
            f"single_cpu_total_ms{sfx}": 1e3 * (t_geo + t_ren + t_eff) / n}


def _pool_run(backend: str, workers: int) -> dict:
    from nodgaze.synth.eyeimages import render_samples

    spp = max(1, NUM_SAMPLES // 12)
    t0 = time.perf_counter()
    s = render_samples(domain="real_like", num_subjects=12, samples_per_subject=spp, seed=123, cache=False,
                       num_workers=workers, backend=backend)
    wall = time.perf_counter() - t0
    n = len(s.samples)
    cpu = float(s.arrays["render_cpu_seconds"])
    sfx = "" if backend == "compiled" else "_reference"
    return {f"samples_per_s{sfx}": n / wall, f"wall_s{sfx}": wall, f"worker_cpu_s{sfx}": cpu,
            f"cpu_ms_per_sample{sfx}": 1e3 * cpu / n, f"samples_per_s_cpu_bound{sfx}": workers * n / cpu,
            "num_samples": n, "image_hw": list(s.samples.image_shape)}


def main() -> dict:
    import subprocess
    import sys

    import cv2
    from threadpoolctl import threadpool_limits

    from nodgaze.synth.eyeimages import kernels, render_samples
    from nodgaze.synth.eyeimages.assets import load_assets

    cv2.setNumThreads(1)   # as in the pool workers
    threadpool_limits(1)
    kernels.warm()         # compiles once on a fresh install (numba cache), then loads from the cache
    code = "import time; t = time.perf_counter(); from nodgaze.synth.eyeimages import kernels; kernels.warm(); " \
           "print(time.perf_counter() - t)"
    first_call = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                      check=True).stdout.strip().splitlines()[-1])
    load_assets()
    workers = os.cpu_count() or 1
    load_before = os.getloadavg()
    out = {"num_workers": workers, "cpu_count": os.cpu_count(), "supersample": 2, "domain": "real_like",
           "backend": "compiled", "reference_backend": "open3d", "first_call_s": first_call}
    out.update(_pool_run("compiled", workers))
    out.update(_pool_run("open3d", workers))
    t0 = time.perf_counter()
    render_samples(domain="real_like", num_subjects=2, samples_per_subject=1, seed=5, cache=False, num_workers=workers)
    out["pool_start_s"] = time.perf_counter() - t0
    out["speedup"] = out["samples_per_s"] / out["samples_per_s_reference"]
    out["speedup_cpu"] = out["cpu_ms_per_sample_reference"] / out["cpu_ms_per_sample"]
    out["load_avg_before_1min"] = load_before[0]
    out["load_avg_after_1min"] = os.getloadavg()[0]
    out.update(_single_process_breakdown("compiled"))
    out.update(_single_process_breakdown("open3d"))
    out["checks"] = [check("samples_per_s", out["samples_per_s"], ">=", 1500, "samples/s")]
    out["command"] = "make bench ARGS=eyes  (= .venv/bin/python benchmarks/run.py eyes)"
    path = ROOT / "outputs" / "bench" / "eyes.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2, sort_keys=True) + "\n")
    print(json.dumps(out, indent=2, sort_keys=True))
    return out


if __name__ == "__main__":
    main()
