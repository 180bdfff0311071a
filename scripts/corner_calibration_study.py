"""The eye-corner calibration's cost against its benefit (docs/analysis.md "Speed", issue 23): gaze error as a
function of the calibration's stop rule and the face search's upsampling, on several persons, from ONE
tracking run per person.

    PYTHONPATH=src .venv/bin/python scripts/corner_calibration_study.py OUT.json INPUT [INPUT ...]

``INPUT`` is an RGB-D folder with gaze truth (a session participant, e.g. ``<session>/p1``) or ``embedded``
(the default conversation of ``python analyze.py``). Each is analysed once with the defaults (video off) but
the old default's 60 accepted corner detections:
that run's tracked poses, fitted 3DMM landmarks and grey images are kept, and the calibration is replayed on
them for every rule, with the same crop and gaze code as :class:`nodgaze.analysis.tasks.FrameCollector`
(detections on every ``eye_corner_every``-th tracked frame, each applied before that frame's crops, the
crops with the calibration as it stands). The tracking is the same for every rule, so the differences
between rules are the calibration's alone; the replay of the default rule must give the run's own
``gaze_mean_error_deg`` (checked, written as ``replay_check``). Detections are made once per frame and
upsampling (dlib is deterministic) and counted for the CPU estimate.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("PROJECT_ROOT", str(ROOT))

from nodgaze.analysis import tasks  # noqa: E402
from nodgaze.analysis.eyemodel import EyeCornerCalibration  # noqa: E402
from nodgaze.headpose.init import DlibLandmarkDetector  # noqa: E402

EVERY = 5
COUNTS = (5, 10, 20, 30, 60)
SE_RULES = ((0.25, 10), (0.5, 10), (1.0, 10), (0.5, 5))  # (threshold px, at least n) with a 60 cap


class _Recorder(tasks.FrameCollector):
    """The analysis's own collector, also keeping what the replay needs of every tracked frame."""

    log: list = []

    def __call__(self, i, frame, res):
        super().__call__(i, frame, res)
        if not self.tracked[i] or frame is None or getattr(self.tracker, "vertices", None) is None:
            return
        lm_head = self.tracker.fm.landmarks_68(self.tracker.vertices)
        gray = cv2.cvtColor(np.ascontiguousarray(frame.rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
        k = len(_Recorder.log)
        rgb = np.array(frame.rgb) if k % EVERY == 0 else None  # a detection frame
        _Recorder.log.append((i, self.R[i].copy(), self.t[i].copy(), lm_head, gray, np.asarray(frame.K, float), rgb,
                              frame))


def _run(inp: str, out: Path) -> dict:
    """``python analyze.py [input=inp] analysis.video=false`` in-process, with the recording collector."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import open_dict

    from nodgaze.configs import register_configs
    from nodgaze.core.runner import run_task

    register_configs()
    # the old default's 60 accepted detections: the replay of that rule must give this run's gaze (replay_check)
    ov = ["analysis.video=false", "analysis.progress=false", "analysis.eye_corner_samples=60"] + \
        ([] if inp == "embedded" else [f"input={inp}"])
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="analyze", overrides=ov)
    GlobalHydra.instance().clear()
    with open_dict(cfg):
        cfg.paths.output_dir = str(out)
    _Recorder.log = []
    orig = tasks.FrameCollector
    tasks.FrameCollector = _Recorder
    try:
        run_task(cfg, cfg.task.fn, run_dir=out)
    finally:
        tasks.FrameCollector = orig
    return json.loads((out / "metrics.json").read_text())


def _replay(log, dets, rule, shared, model, n, truth) -> dict:
    """The gaze error and the detections made under one stop rule (``("count", N)``, ``("se", thr, nmin)``,
    ``("none",)``)."""
    col = tasks.FrameCollector(n, None, shared, None, gaze_model=model)
    cal = EyeCornerCalibration()
    col.corners = cal
    per_det: list[int] = []  # samples after each detection
    calls = 0
    for k, (i, R, t, lm_head, gray, K, _rgb, _f) in enumerate(log):
        if rule[0] != "none" and k % EVERY == 0:
            if rule[0] == "count":
                settled = len(cal.samples) >= rule[1]
            else:  # the SE of the detections but the last one asked (it may still be in the worker thread)
                m = per_det[-2] if len(per_det) >= 2 else 0
                settled = len(cal.samples) >= 60 or (m >= rule[2] and cal.median_se_px(K, R, t, m) <= rule[1])
            if not settled:
                calls += 1
                det = dets.get(i)
                if det is not None:
                    cal.add(det, K, R, t, lm_head)
                per_det.append(len(cal.samples))
        col._crop(i, None, R, t, lm_head, gray, K)
    G = col.predict_gaze(model)
    gm, _ = tasks._gaze_truth_metrics(G, truth, n)
    keys = ("gaze_mean_error_deg", "gaze_right_mean_error_deg", "gaze_left_mean_error_deg",
            "gaze_right_yaw_bias_deg", "gaze_left_yaw_bias_deg", "gaze_binocular_mean_error_deg")
    return {"detections": calls, "accepted": len(cal.samples), **{k: gm.get(k) for k in keys}}


def main(out_json: str, inputs: list[str]) -> None:
    import nodgaze.gaze
    from nodgaze.analysis.inputs import open_input

    shared = os.environ.get("NODGAZE_SHARED", str(ROOT.parent / "shared"))
    model = nodgaze.gaze.load(tasks.shipped_gaze_model_path())
    dlib = {u: DlibLandmarkDetector(upsample=u, fallback_upsample=None if u == 1 else 1) for u in (0, 1)}
    res = {}
    if Path(out_json).exists():
        res = json.loads(Path(out_json).read_text())
    for inp in inputs:
        if inp in res:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            m = _run(inp, Path(tmp))
        log = list(_Recorder.log)
        n = int(m["frames"])
        truth = open_input(m["input"], None).gaze_folder
        dets, cpu = {0: {}, 1: {}}, {0: [], 1: []}
        for k, (i, *_rest, rgb, frame) in enumerate(log):
            if rgb is None:
                continue
            for u, d in dlib.items():
                c0 = time.thread_time()
                dets[u][i] = d.detect(frame)
                cpu[u].append(time.thread_time() - c0)
        r = {"frames": n, "tracked": len(log), "run_gaze_mean_error_deg": m.get("gaze_mean_error_deg"),
             "run_eye_corner_detections": m.get("eye_corner_detections"),
             "detect_cpu_ms": {str(u): 1e3 * float(np.mean(c)) for u, c in cpu.items()}, "rules": {}}
        rules = [("none",)] + [("count", c) for c in COUNTS] + [("se", thr, nm) for thr, nm in SE_RULES]
        for u in (0, 1):
            for rule in rules:
                if rule[0] == "none" and u == 0:
                    continue
                name = "none" if rule[0] == "none" else f"up{u}_" + "_".join(str(x) for x in rule)
                r["rules"][name] = _replay(log, dets[u], rule, shared, model, n, truth)
                if rule[0] != "none":
                    r["rules"][name]["cpu_ms_per_frame"] = (r["rules"][name]["detections"]
                                                            * r["detect_cpu_ms"][str(u)] / n)
        r["replay_check"] = r["rules"]["up1_count_60"]["gaze_mean_error_deg"] - (m.get("gaze_mean_error_deg") or np.nan)
        res[inp] = r
        print(inp, json.dumps({k: (v["gaze_mean_error_deg"], v["detections"]) for k, v in r["rules"].items()}),
              "replay_check", r["replay_check"], flush=True)
        Path(out_json).write_text(json.dumps(res, indent=1))
        _Recorder.log = []


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
