"""Nod detection speed: features + prediction + event decoding for one hour of 30 fps poses (108,000 frames).

Writes outputs/bench/nod.json:
- ``hour_total_s``: the **shipped default model** — the file ``nodgaze.nod.model_io.shipped_model_path()``
  loaded with ``load_model`` as ``nod_apply`` does (its path, sha256, version, kind and training recipe are
  recorded: a retrained ``nod_default.skops`` is benchmarked automatically) — offline detector (signals /
  features, temporal CNN or SVM, event decoder, nod + shake) on the hour; ``hour_total_online_s`` the same
  for its causal (online) twin;
- ``hour_total_cnn_s`` / ``hour_total_svm_s``: both detector families side by side on the hour — the
  temporal CNN (nodgaze.nod.temporal, torch's default threads) and the RelRot-AxisDist linear SVM; the one
  that is not shipped comes from a short fit in the bench (the cost of a forward pass or of the
  primal-weight decisions does not depend on how well it was trained; ``cnn_from`` / ``svm_from`` say which);
- ``naive_ratio``: speed-up of the SVM detector (``hour_total_svm_s``) over the NAIVE reference
  (tests/nod/naive_reference.py): a straightforward per-window streaming implementation — frame by frame,
  each frame's relative pose / Euler angles / axis distance (``np.linalg.eig``) once, then each window's
  features by one ``np.fft.rfft`` per signal and its SVM scores computed from the support vectors — with
  the same event decoder; measured in this run on ``naive_frames`` frames and scaled to the hour (its cost
  per frame is constant; tests/nod/test_naive_reference.py checks that both give the same decisions).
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
__import__("sys").path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402  (benchmarks/_checks.py: the targets, checked by run.py)


def _naive_module():
    spec = importlib.util.spec_from_file_location("naive_reference", ROOT / "tests" / "nod" / "naive_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _time_detector(det, hour) -> tuple:
    times = []
    for _ in range(3):  # best of 3: the machine is shared
        c0, t0 = time.process_time(), time.perf_counter()
        bank = det.bank(hour)
        t1 = time.perf_counter()
        det.predict(hour, bank)
        t2, c2 = time.perf_counter(), time.process_time()
        times.append((t2 - t0, t1 - t0, t2 - t1, c2 - c0))
    tot, feat, pred, _ = min(times)
    return tot, min(t[3] for t in times), feat, pred


def main() -> dict:
    import hashlib

    from nodgaze.nod.detector import NodDetector
    from nodgaze.nod.model_io import load_model, shipped_model_path
    from nodgaze.nod.temporal import TemporalNodDetector
    from nodgaze.synth.motion import TrackerNoise, generate_conversation, generate_dataset
    from nodgaze.synth.motion.settings import setting_config

    path = shipped_model_path()
    bundle = load_model(path, bundle=True)   # the nod_apply route: the default model file
    shipped, online = bundle["detector"], bundle.get("online")
    hour = generate_conversation(setting_config("conversation", duration_s=3600.0, params={"noise": TrackerNoise(
        lost_per_min=0.0).__dict__}), seed=99).pose
    n = len(hour)
    trained = (bundle.get("info") or {}).get("trained_on", {})
    out: dict = {"n_frames": n, "cpu_count": os.cpu_count(), "machine": platform.processor() or platform.machine(),
                 "model": str(path), "model_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                 "model_version": bundle.get("version"), "model_trained_on": trained,
                 "model_training_sequences": len(trained.get("settings", [])) * int(trained.get("n_persons_per_setting", 0)),
                 "model_features": shipped.features, "model_kernel": shipped.kernel,
                 "model_classes": list(shipped.classes_),
                 "online_model_kernel": getattr(online, "kernel", None)}
    if isinstance(shipped, NodDetector):
        out["n_support_vectors"] = int(shipped.classifier_[-1].support_vectors_.shape[0])
    tot, cpu, feat, pred = _time_detector(shipped, hour)
    out.update(hour_total_s=tot, hour_total_cpu_s=cpu, hour_features_s=feat, hour_predict_s=pred)
    if online is not None:
        tot, cpu, feat, pred = _time_detector(online, hour)
        out.update(hour_total_online_s=tot, hour_total_online_cpu_s=cpu, hour_features_online_s=feat,
                   hour_predict_online_s=pred)

    # both detector families side by side, whichever ships: the temporal CNN (nodgaze.nod.temporal) and the
    # RelRot-AxisDist linear SVM, each from a short fit here when it is not the shipped one (the cost of a
    # forward pass / of the primal-weight decisions does not depend on how well they were trained)
    train = generate_dataset(4, setting_config("conversation", duration_s=120.0), seed=0)
    poses, gestures = [d.pose for d in train], [d.gestures for d in train]
    cnn = shipped if isinstance(shipped, TemporalNodDetector) else TemporalNodDetector(epochs=2).fit(poses, gestures)
    svm = shipped if isinstance(shipped, NodDetector) else NodDetector(
        features="relrot_axisdist", kernel="linear", classes=("nod", "shake"), cv=3).fit(poses, gestures)
    out["cnn_from"] = "shipped" if cnn is shipped else "short fit in the bench"
    out["svm_from"] = "shipped" if svm is shipped else "short fit in the bench (RelRot-AxisDist linear)"
    for name, det in (("cnn", cnn), ("svm", svm)):
        tot, cpu, _, _ = _time_detector(det, hour)
        out[f"hour_total_{name}_s"], out[f"hour_total_{name}_cpu_s"] = tot, cpu

    naive = _naive_module()
    k = int(os.environ.get("BENCH_NOD_NAIVE_FRAMES", "3000"))
    sub = hour.select(slice(0, k))
    c0, t0 = time.process_time(), time.perf_counter()
    lab_naive = naive.naive_predict(svm, sub.R, sub.t)
    naive_s = time.perf_counter() - t0
    out["naive_cpu_s"] = time.process_time() - c0
    out["naive_frames"] = k
    out["naive_s"] = naive_s
    out["naive_hour_est_s"] = naive_s * n / k
    out["naive_ratio"] = out["naive_hour_est_s"] / out["hour_total_svm_s"]
    out["naive_ratio_cpu"] = out["naive_cpu_s"] * n / k / out["hour_total_svm_cpu_s"]
    out["naive_ratio_extrapolated_from_frames"] = k
    # the same decisions on the same frames (also a unit test)
    lab_fast = svm.predict(sub)
    out["naive_same_labels"] = bool(np.array_equal(lab_naive, lab_fast))
    out["naive_max_abs_score_diff"] = float(np.nanmax(np.abs(naive.naive_decisions(svm, sub.R[:600], sub.t[:600])
                                                            - svm.decision_function(sub.select(slice(0, 600))))))
    out["load_average_1min"] = os.getloadavg()[0]
    out["checks"] = [check("hour_total_s", out["hour_total_s"], "<", 2.0, "s"),
                     check("naive_same_labels", float(out["naive_same_labels"]), ">=", 1.0)]
    out["command"] = "make bench ARGS=nod  (= .venv/bin/python benchmarks/run.py nod)"
    dest = ROOT / "outputs" / "bench" / "nod.json"
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
