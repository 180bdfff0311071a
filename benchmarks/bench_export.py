"""Deployment speed: PyTorch vs onnxruntime on CPU for each exported gaze net, measured side by side.

Each net of ``conf/model/{baseline,clgm,mtl,mpiigaze,gazenet}.yaml`` (the CPU default sizes, random weights,
eval mode) is exported by :func:`nodgaze.export.export_net` (the graph of ``python -m nodgaze.export``,
CLGM with its decoder) into ``outputs/bench/export/<net>.onnx``, then timed at batch 256 on 36x60 crops:

- ``<net>_torch_eyes_per_s``: the PyTorch path of ``nodgaze.gaze.load(...).predict`` (conv-BN fused,
  channels-last, ``torch.inference_mode``);
- ``<net>_onnxruntime_eyes_per_s``: an onnxruntime CPU session with as many intra-op threads as torch uses;
- ``<net>_ort_over_torch``: the ratio; ``<net>_max_abs_diff``: the largest output difference of the two;
- ``clgm_1thread_*``: the CLGM pair again with one thread each (``OMP_NUM_THREADS=1``-style; on a loaded
  machine two spinning threads lose, docs/BENCHMARKS.md).

The two are timed in alternation (A, B, A, B, ...), best of ``repeats`` passes of 8 batches after a warm-up,
so that load from other jobs affects both alike; CPU-time figures (``*_per_cpu_s``) are given too.
Writes outputs/bench/export.json.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
__import__("sys").path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402  (benchmarks/_checks.py: the targets, checked by run.py)
NETS = ("baseline", "clgm", "mtl", "mpiigaze", "gazenet")


def _net(name: str, clgm):
    from hydra.utils import get_class
    from omegaconf import OmegaConf

    cfg = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "model" / f"{name}.yaml"))["net"]
    cls = get_class(cfg.pop("_target_"))
    if "clgm" in cfg:
        cfg["clgm"] = clgm
    return cls(**cfg).eval()


def _time(fn, batch: int, batches: int = 8) -> tuple[float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(batches):
        fn()
    return time.perf_counter() - t0, time.process_time() - c0


def main(repeats: int = 5, batch: int = 256) -> dict:
    import torch

    from nodgaze.export import ExportedNet, export_net, onnx_session
    from nodgaze.gaze.clgm import load_or_build
    from nodgaze.gaze.loading import inference_net

    clgm = load_or_build(cache_dir=ROOT / "data" / "cache", num_samples=5000, gaze_range_deg=(30.0, 40.0))
    threads = torch.get_num_threads()
    out: dict = {"cpu_count": os.cpu_count(), "torch_threads": threads, "ort_threads": threads, "batch": batch,
                 "machine": platform.processor() or platform.machine(), "loadavg_before": os.getloadavg()[0]}
    rng = np.random.default_rng(0)
    x = rng.random((batch, 1, 36, 60), dtype=np.float32)
    h = (rng.uniform(-1, 1, (batch, 2)) * np.deg2rad([30, 40])).astype(np.float32)
    for name in NETS + ("clgm_1thread",):
        one = name.endswith("_1thread")
        torch.set_num_threads(1 if one else threads)
        net = _net(name.removesuffix("_1thread"), clgm)
        outputs = ("gaze", "landmarks") if name.startswith(("clgm", "mtl")) else ("gaze",)
        path = export_net(ExportedNet(net, name, (36, 60), outputs, None), ROOT / "outputs" / "bench" / "export" / f"{name}.onnx")
        sess = onnx_session(path, threads=1 if one else threads)
        tnet = inference_net(net)
        xt = torch.from_numpy(x).contiguous(memory_format=torch.channels_last)
        ht = torch.from_numpy(h)
        feeds = {"image": x, "head": h}
        with torch.inference_mode():
            ref = tnet(xt, ht)
            ref = ref if isinstance(ref, dict) else {"gaze": ref}
            got = dict(zip(outputs, sess.run(list(outputs), feeds)))
            best = {"torch": (np.inf, np.inf), "ort": (np.inf, np.inf)}
            for _ in range(repeats):  # alternating, so that load hits both alike
                for key, fn in (("torch", lambda: tnet(xt, ht)), ("ort", lambda: sess.run(list(outputs), feeds))):
                    w, c = _time(fn, batch)
                    best[key] = (min(best[key][0], w), min(best[key][1], c))
        n = batch * 8
        out[f"{name}_torch_eyes_per_s"] = n / best["torch"][0]
        out[f"{name}_onnxruntime_eyes_per_s"] = n / best["ort"][0]
        out[f"{name}_torch_eyes_per_cpu_s"] = n / best["torch"][1]
        out[f"{name}_onnxruntime_eyes_per_cpu_s"] = n / best["ort"][1]
        out[f"{name}_ort_over_torch"] = best["torch"][0] / best["ort"][0]
        out[f"{name}_max_abs_diff"] = max(float(np.abs(got[k] - ref[k].numpy()).max()) for k in outputs)
        print(f"{name}: torch {out[f'{name}_torch_eyes_per_s']:.0f} eyes/s, onnxruntime "
              f"{out[f'{name}_onnxruntime_eyes_per_s']:.0f} eyes/s (x{out[f'{name}_ort_over_torch']:.2f}), "
              f"max diff {out[f'{name}_max_abs_diff']:.1e}", flush=True)
    torch.set_num_threads(threads)
    out["loadavg_after"] = os.getloadavg()[0]
    # the exported nets must compute what the PyTorch ones do (no speed target in the issue)
    out["checks"] = [check(k, v, "<=", 1e-4) for k, v in sorted(out.items()) if k.endswith("_max_abs_diff")]
    text = json.dumps(out, indent=1)
    (ROOT / "outputs" / "bench").mkdir(parents=True, exist_ok=True)
    (ROOT / "outputs" / "bench" / "export.json").write_text(text + "\n")
    print(text)
    return out


if __name__ == "__main__":
    main()
