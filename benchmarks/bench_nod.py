"""Nod detection speed: features + prediction + event decoding for one hour of 30 fps poses (108,000 frames).

Writes outputs/bench/nod.json:
- ``hour_total_s``: the **shipped default model** (nodgaze/nod/models/nod_default.skops: features, SVM,
  event decoder, nod + shake) on the hour; ``hour_total_linear_s`` the same with a linear-kernel twin
  (same features and decoder, trained on the same settings) for the kernel contrast;
- ``hour_total_cnn_s``: the temporal CNN contrast (nodgaze.nod.temporal, one CPU thread) on the hour;
- ``naive_ratio``: speed-up over the NAIVE reference (tests/nod/naive_reference.py): a straightforward
  per-window implementation — one frame at a time, one ``rfft`` per window, ``np.linalg.eig`` per frame —
  followed by one batch prediction and the same decoder, measured in this run on ``naive_frames`` frames
  and scaled to the hour (its per-frame cost is constant).
Wall-clock (``*_s``, best of 3) and process CPU time (``*_cpu_s``) are both written, with the load
average: on a shared machine the wall clock mostly measures the other jobs.
"""

from __future__ import annotations

import importlib.util
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _naive_module():
    spec = importlib.util.spec_from_file_location("naive_reference", ROOT / "tests" / "nod" / "naive_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main() -> dict:
    from nodgaze.nod.model_io import load_model, shipped_model_path
    from nodgaze.synth.motion import TrackerNoise, generate_conversation
    from nodgaze.synth.motion.settings import setting_config

    bundle = load_model(shipped_model_path(), bundle=True)
    shipped = bundle["detector"]
    hour = generate_conversation(setting_config("conversation", duration_s=3600.0, params={"noise": TrackerNoise(
        lost_per_min=0.0).__dict__}), seed=99).pose
    n = len(hour)
    out: dict = {"n_frames": n, "cpu_count": os.cpu_count(), "machine": platform.processor() or platform.machine(),
                 "model": str(shipped_model_path()), "model_version": bundle.get("version"),
                 "model_features": shipped.features, "model_kernel": shipped.kernel}
    from sklearn.base import clone

    from nodgaze.synth.motion import generate_dataset

    train = generate_dataset(4, setting_config("conversation", duration_s=120.0), seed=0)
    twin = shipped.get_params()
    twin.update(kernel="linear" if shipped.kernel == "rbf" else "rbf", grid=None)
    other = clone(shipped).set_params(**twin).fit([d.pose for d in train], [d.gestures for d in train])
    dets = {"": shipped, "_" + other.kernel: other}
    for sfx, det in dets.items():
        times = []
        for _ in range(3):  # best of 3: the machine is shared
            c0, t0 = time.process_time(), time.perf_counter()
            bank = det.bank(hour)
            t1 = time.perf_counter()
            det.predict(hour, bank)
            t2, c2 = time.perf_counter(), time.process_time()
            times.append((t2 - t0, t1 - t0, t2 - t1, c2 - c0))
        tot, feat, pred, cpu = min(times)
        out[f"hour_total{sfx}_s"] = tot
        out[f"hour_total{sfx}_cpu_s"] = min(t[3] for t in times)
        out[f"hour_features{sfx}_s"] = feat
        out[f"hour_predict{sfx}_s"] = pred
        out[f"n_support_vectors{sfx}"] = int(det.classifier_[-1].support_vectors_.shape[0])

    # the temporal CNN (nodgaze.nod.temporal): inference time for the hour (weights from a short training:
    # the cost of a forward pass does not depend on how well it was trained)
    from nodgaze.nod.temporal import TemporalNodDetector

    cnn = TemporalNodDetector(epochs=2).fit([d.pose for d in train], [d.gestures for d in train])
    times = []
    for _ in range(3):
        c0, t0 = time.process_time(), time.perf_counter()
        cnn.predict(hour)
        times.append((time.perf_counter() - t0, time.process_time() - c0))
    out["hour_total_cnn_s"], out["hour_total_cnn_cpu_s"] = min(t[0] for t in times), min(t[1] for t in times)

    naive = _naive_module()
    k = 1500
    sub_R, sub_t = hour.R[:k], hour.t[:k]
    det = shipped
    c0, t0 = time.process_time(), time.perf_counter()
    X = naive.naive_feature_bank(sub_R, sub_t, m=det.m)
    ok = np.isfinite(X).all(axis=1)
    dec = np.full((k, len(det.classifier_[-1].classes_)), np.nan)
    dec[ok] = det.classifier_.decision_function(X[ok])  # one batch call over the per-window features
    from nodgaze.nod.decoding import class_margins

    det.decoder().decode(class_margins(dec))
    naive_s = time.perf_counter() - t0
    out["naive_cpu_s"] = time.process_time() - c0
    out["naive_frames"] = k
    out["naive_s"] = naive_s
    out["naive_hour_est_s"] = naive_s * n / k
    out["naive_ratio"] = out["naive_hour_est_s"] / out["hour_total_s"]
    out["naive_ratio_cpu"] = out["naive_cpu_s"] * n / k / out["hour_total_cpu_s"]
    out["load_average_1min"] = os.getloadavg()[0]
    # the vectorised and the naive features agree on the same frames
    fast = det.bank(hour.select(slice(0, k))).X
    ok = np.isfinite(X).all(1) & np.isfinite(fast).all(1)
    out["naive_max_abs_diff"] = float(np.abs(fast[ok] - X[ok]).max())
    path = ROOT / "outputs" / "bench" / "nod.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
