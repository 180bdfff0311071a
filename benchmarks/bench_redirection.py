"""Gaze redirection and RedFTAdap speed (thesis §6.5-6.6), with the default (CPU) network sizes.

Writes outputs/bench/redirection.json:
- ``redirected_per_s``: redirected eye images per second for one person's batch at n = 9, t = 10
  (90 redirections: the net's field + the bilinear sampler, eq. 6.1-6.3), best of 5 (target >= 450/s,
  i.e. the 90 samples in under 0.2 s); ``redirect_90_s`` the time of that batch;
- ``redftadap_person_s``: one person's RedFTAdap (90 redirections + 5 + 5 full-batch epochs of the
  default GazeNet) at n = 9, t = 10, best of 3, and ``predict_200_s`` (200 test images after it);
- both with 1 torch thread and with the default thread count, and the load average: on a shared
  machine the wall clock mostly measures the other jobs.
Speed does not depend on the weights, so untrained networks of the configured sizes are timed.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
__import__("sys").path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402  (benchmarks/_checks.py: the targets, checked by run.py)


def _nets():
    from omegaconf import OmegaConf

    from nodgaze.gaze.gazenet import GazeNet
    from nodgaze.redirection.net import RedirectionNet

    red_cfg = OmegaConf.load(ROOT / "conf" / "redirection" / "default.yaml").net
    gz_cfg = OmegaConf.load(ROOT / "conf" / "model" / "gazenet.yaml").net
    red = RedirectionNet(channels=red_cfg.channels, cond_features=red_cfg.cond_features).eval()
    gz = GazeNet(width=gz_cfg.width, blocks=list(gz_cfg.blocks), hidden=gz_cfg.hidden).eval()
    return red, gz


def _time(fn, repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> dict:
    from nodgaze.adaptation.methods import RedFTAdap
    from nodgaze.core.samples import GazeSamples
    from nodgaze.redirection.angles import dg_range

    red, gz = _nets()
    rng = np.random.default_rng(0)
    refs = GazeSamples(images=rng.integers(0, 255, (9, 36, 60), dtype=np.uint8), gaze=rng.uniform(-0.3, 0.3, (9, 2)),
                       head=rng.uniform(-0.3, 0.3, (9, 2)), subject=np.zeros(9))
    test = GazeSamples(images=rng.integers(0, 255, (200, 36, 60), dtype=np.uint8), gaze=np.zeros((200, 2)),
                       head=np.zeros((200, 2)), subject=np.zeros(200))
    img = torch.rand(90, 1, 36, 60)
    head = torch.zeros(90, 2)
    dg = torch.from_numpy(dg_range().sample(90, rng))
    out: dict = {"cpu_count": os.cpu_count(), "machine": platform.processor() or platform.machine(),
                 "load_average_1min": os.getloadavg()[0], "torch": torch.__version__,
                 "redirection_channels": red.image_encoder.stage1[0][0].out_channels, "gazenet_width_hidden": gz.hidden}
    default_threads = torch.get_num_threads()
    for threads in sorted({1, default_threads}):
        torch.set_num_threads(threads)
        sfx = "" if threads == 1 else f"_{threads}threads"

        def redirect():
            with torch.no_grad():
                red.redirect(img, dg, head)

        redirect()
        t = _time(redirect, 5)
        out[f"redirect_90_s{sfx}"] = t
        out[f"redirected_per_s{sfx}"] = 90 / t
        adapter = RedFTAdap(gz, red, dg_range(), t=10)
        out[f"redftadap_person_s{sfx}"] = _time(lambda: adapter.fit(refs), 3)
        out[f"predict_200_s{sfx}"] = _time(lambda: adapter.predict(test), 3)
    torch.set_num_threads(default_threads)
    out["load_average_1min_end"] = os.getloadavg()[0]
    out["checks"] = [check("redirected_per_s", out["redirected_per_s"], ">=", 450, "/s")]
    path = ROOT / "outputs" / "bench" / "redirection.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
