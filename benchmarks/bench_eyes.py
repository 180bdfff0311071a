"""Speed of nodgaze.synth.eyes: 36x60 real_like samples per second on all cores (make bench).

Writes outputs/bench/eyes.json: samples_per_s (all cores, wall clock, images + labels + landmarks, cache off,
including the forkserver pool's start-up), the parent's CPU seconds, the single-process CPU time per sample
split into geometry / render (batches of 32, as the workers do) / effects, the machine's load average around the run (the machine is
shared: read the wall-clock number with it), and the settings. BENCH_EYES_SAMPLES sets the size (3000).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
NUM_SAMPLES = int(os.environ.get("BENCH_EYES_SAMPLES", "3000"))


def _single_process_breakdown(n: int = 256) -> dict:
    from nodgaze.synth.eyes.sampling import plan_samples as _plan
    from nodgaze.synth.eyes.assets import load_assets
    from nodgaze.synth.eyes.effects import apply_effects, check_effects
    from nodgaze.synth.eyes.sampling import DEFAULT_EFFECTS
    from nodgaze.synth.eyes.render import EyeRenderer

    import cv2

    assets = load_assets()
    r = EyeRenderer(assets=assets)
    plan = _plan("real_like", n, 4, n // 4, (30.0, 40.0), (20.0, 30.0), 1, None, None, assets)
    eff = check_effects(DEFAULT_EFFECTS["real_like"])
    for p in plan["params"][:10]:
        r.render(p)
    # CPU time of this thread: on a shared machine wall time measures the neighbours too.
    clock = time.thread_time
    params = plan["params"]
    t0 = clock()
    geoms = [r.geometry(p) for p in params]
    boxes = [r.crop_box(g.full_landmarks_2d, p.crop_jitter) for p, g in zip(params, geoms)]
    t1 = clock()
    imgs = np.concatenate([r.render_batch(params[i:i + 32], geoms[i:i + 32], boxes[i:i + 32])
                           for i in range(0, n, 32)])
    t2 = clock()
    for i, img in enumerate(imgs):
        apply_effects(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), eff, np.random.default_rng(i))
    t3 = clock()
    t_geo, t_ren, t_eff = t1 - t0, t2 - t1, t3 - t2
    return {"single_cpu_geometry_ms": 1e3 * t_geo / n, "single_cpu_render_ms": 1e3 * t_ren / n,
            "single_cpu_effects_ms": 1e3 * t_eff / n, "single_cpu_total_ms": 1e3 * (t_geo + t_ren + t_eff) / n}


def main() -> dict:
    import cv2
    from threadpoolctl import threadpool_limits

    from nodgaze.synth.eyes import render_samples
    from nodgaze.synth.eyes.assets import load_assets

    cv2.setNumThreads(1)   # as in the pool workers
    threadpool_limits(1)
    import open3d  # noqa: F401  (import cost, ~0.5 s once per process, is not per-sample work)

    load_assets()  # read once in the parent; the forked workers inherit it
    workers = os.cpu_count() or 1
    load_before = os.getloadavg()
    spp = max(1, NUM_SAMPLES // 12)
    c0 = os.times()
    t0 = time.perf_counter()
    s = render_samples(domain="real_like", num_subjects=12, samples_per_subject=spp, seed=123, cache=False,
                       num_workers=workers)
    wall = time.perf_counter() - t0
    c1 = os.times()
    cpu = (c1.user - c0.user) + (c1.system - c0.system) + (c1.children_user - c0.children_user) + (
        c1.children_system - c0.children_system)
    n = len(s.samples)
    # the workers are children of the forkserver, not of this process: their CPU time is not in os.times()
    out = {"samples_per_s": n / wall, "num_samples": n, "wall_s": wall, "num_workers": workers,
           "parent_cpu_s": cpu,
           "cpu_count": os.cpu_count(), "image_hw": list(s.samples.image_shape), "supersample": 2,
           "domain": "real_like", "load_avg_before_1min": load_before[0], "load_avg_after_1min": os.getloadavg()[0],
           "command": "make bench ARGS=eyes  (= .venv/bin/python benchmarks/run.py eyes)"}
    out.update(_single_process_breakdown())
    path = ROOT / "outputs" / "bench" / "eyes.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2, sort_keys=True) + "\n")
    print(json.dumps(out, indent=2, sort_keys=True))
    return out


if __name__ == "__main__":
    main()
