"""End to end: rendered RGB-D frames of a nodding face -> HeadFusion -> the shipped detector -> event F in
metrics.json (task nod_test). About 25 s: 150 frames at 320x240, a small TSDF volume."""

from __future__ import annotations

import json

import numpy as np

from nodgaze.core.pose_csv import Gesture, PoseSequence, write_gestures_csv, write_pose_csv
from nodgaze.core.runner import run_task
from nodgaze.geometry import FRONTAL_R
from nodgaze.synth.motion.conversation import body_head_pose

W, H, N = 320, 240, 150
TRACKER = {"detector": "oracle", "oracle_noise_px": 1.0, "fitting_synchronous": True, "variant": "headfusion",
           "tsdf": {"resolution": [64, 64, 64], "min_weight": 5}, "fitting": {"schedule": [8.0, 2.0, 1.0]}}
NODS = [(35, 58), (95, 118)]  # two 2-cycle nods at 2.5 Hz, 8 deg, during a slow +-6 deg head turn


def _nodding_poses():
    pitch = np.zeros(N)
    yaw = 6.0 * np.sin(np.linspace(0.0, 2 * np.pi, N))
    for a, b in NODS:
        tau = np.arange(b - a + 1) / (b - a)
        pitch[a:b + 1] = -8.0 * 0.5 * (1 - np.cos(2 * np.pi * 2 * tau))
    R_bh, t_bh = body_head_pose(yaw, pitch, np.zeros(N), np.zeros(N))  # about the neck, as a real head
    return [(FRONTAL_R @ R_bh[i], FRONTAL_R @ t_bh[i] + [0.0, 0.0, 750.0]) for i in range(N)]


def test_rgbd_frames_through_headfusion_and_the_shipped_detector(shared_dir, compose_cfg, tmp_path):
    from nodgaze.headpose.facemodel import load_face_model
    from nodgaze.headpose.render import default_intrinsics, render_face_sequence
    from nodgaze.headpose.tracker import build_tracker

    fm = load_face_model(shared_dir)
    seq = render_face_sequence(fm, fm.mean, _nodding_poses(), default_intrinsics(W, H), W, H)
    with build_tracker(TRACKER) as tr:
        res = tr.run(seq)
    assert res.tracked.sum() >= N - 2
    f = np.arange(N)
    folder = tmp_path / "tracked"
    folder.mkdir()
    write_pose_csv(folder / "face.pose.csv", PoseSequence(f, f / 30.0, res.tracked, res.R, res.t, "face"))
    write_gestures_csv(folder / "face.gestures.csv", [Gesture(a, b, "nod", "obvious") for a, b in NODS])

    cfg = compose_cfg("evaluate", ["experiment=nod_test", f"data.root={folder}"])
    run_task(cfg, cfg.task.fn, run_dir=tmp_path / "run")
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["model_path"].endswith("nod_default.skops") and m["n_true_events"] == 2
    assert len(m["model_path_sha256"]) == 64  # metrics.json names the model file that ran, and its hash
    import csv

    rows = list(csv.DictReader(open(m["per_file_csv"])))
    assert m["event_recall"] == 1.0 and m["event_f1"] >= 0.8, rows
    assert [r["file"] for r in rows] == ["face"] and rows[0]["shake_detected"] == "0"
