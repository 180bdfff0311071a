"""CLGM gaze speed: batched CPU inference of the CLGM net + geometric decoder, training throughput, and the
MPIIGaze net (Zhang et al. 2015) measured in the same run.

Writes outputs/bench/clgm.json:
- ``eyes_per_s``: 36x60 eye crops per second through the CLGM net (default config, ``conf/model/clgm.yaml``)
  and its decoder (eq. 5.4-5.5), eval mode, batch 256, ``torch.no_grad``; best of 5 timed passes over 8
  batches after a warm-up; target >= 5,000 on 2 cores;
- ``mpiigaze_net_eyes_per_s`` the same for the MPIIGaze net, ``mtl_eyes_per_s`` / ``baseline_eyes_per_s``
  for the other contrasts; ``clgm_over_mpiigaze`` the ratio;
- ``train_samples_per_s``: mixed-batch training steps of the CLGM net (batch 64 = 32 real + 32 synthetic,
  forward + eq. 5.6 + backward + Adam), best of 3;
- ``*_eyes_per_cpu_s``: the same per second of process CPU time (all threads): on a loaded shared machine
  the wall figure measures the other jobs, ``cpu_count * eyes_per_cpu_s / torch_threads`` bounds an idle one;
- torch threads, cpu count and load average.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
__import__("sys").path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402  (benchmarks/_checks.py: the targets, checked by run.py)


def _net(name: str, clgm=None):
    from omegaconf import OmegaConf

    from nodgaze.gaze import nets

    cfg = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "model" / f"{name}.yaml"))["net"]
    target = cfg.pop("_target_").rsplit(".", 1)[1]
    if "clgm" in cfg:
        cfg["clgm"] = clgm
    return getattr(nets, target)(**cfg)


def _eyes_per_s(net, batch: int = 256, batches: int = 8, repeats: int = 5) -> tuple[float, float]:
    """(wall, CPU-time) eyes per second through ``nodgaze.gaze.loading.inference_net(net)`` (the path of
    ``nodgaze.gaze.load(...).predict``: fused conv-BN-ReLU, channels-last)."""
    import torch

    from nodgaze.gaze.loading import inference_net

    net = inference_net(net)
    x = torch.rand(batch, 1, 36, 60).contiguous(memory_format=torch.channels_last)
    h = (torch.rand(batch, 2) - 0.5) * 0.6
    best, best_cpu = float("inf"), float("inf")
    with torch.inference_mode():
        net(x, h)
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(batches):
                net(x, h)
            best, best_cpu = min(best, time.perf_counter() - t0), min(best_cpu, time.process_time() - c0)
    return batch * batches / best, batch * batches / best_cpu


def _train_samples_per_s(net, steps: int = 10, repeats: int = 3) -> float:
    import torch

    from nodgaze.gaze.losses import multitask_loss

    net.train()
    opt = torch.optim.Adam(net.parameters(), lr=1e-4)
    b = 64
    batch = {"image": torch.rand(b, 1, 36, 60), "head": (torch.rand(b, 2) - 0.5) * 0.6,
             "gaze": (torch.rand(b, 2) - 0.5) * 0.6, "landmarks": torch.rand(b, 17, 2) * 30 + 10,
             "has_gaze": torch.arange(b) < b // 2, "has_landmarks": torch.arange(b) >= b // 2}
    best = float("inf")
    for r in range(repeats + 1):
        t0 = time.perf_counter()
        for _ in range(steps):
            out = net(batch["image"], batch["head"])
            loss, _ = multitask_loss(out, batch, 0.05, 1.0)
            opt.zero_grad()
            loss.backward()
            opt.step()
        if r:  # the first pass warms up
            best = min(best, time.perf_counter() - t0)
    return b * steps / best


def main() -> dict:
    import torch

    from nodgaze.gaze.clgm import load_or_build

    clgm = load_or_build(cache_dir=ROOT / "data" / "cache", num_samples=5000, gaze_range_deg=(30.0, 40.0))
    load0 = os.getloadavg()[0]
    out: dict = {"cpu_count": os.cpu_count(), "torch_threads": torch.get_num_threads(),
                 "machine": platform.processor() or platform.machine(), "batch": 256, "loadavg_before": load0}
    for key, name in (("eyes_per_s", "clgm"), ("mpiigaze_net_eyes_per_s", "mpiigaze"), ("mtl_eyes_per_s", "mtl"),
                      ("baseline_eyes_per_s", "baseline")):
        out[key], out[key.replace("_per_s", "_per_cpu_s")] = _eyes_per_s(_net(name, clgm))
    torch.set_num_threads(1)  # one thread: no contention between the threads on a loaded 2-core machine
    out["eyes_per_s_1thread"], out["eyes_per_cpu_s_1thread"] = _eyes_per_s(_net("clgm", clgm))
    torch.set_num_threads(out["torch_threads"])
    out["clgm_over_mpiigaze"] = out["eyes_per_s"] / out["mpiigaze_net_eyes_per_s"]
    out["train_samples_per_s"] = _train_samples_per_s(_net("clgm", clgm))
    out["loadavg_after"] = os.getloadavg()[0]
    out["target_eyes_per_s"] = 5000
    out["checks"] = [check("eyes_per_s", out["eyes_per_s"], ">=", 5000, "eyes/s"),
                     check("clgm_over_mpiigaze", out["clgm_over_mpiigaze"], ">=", 1.0, "x")]
    dest = ROOT / "outputs" / "bench" / "clgm.json"
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
