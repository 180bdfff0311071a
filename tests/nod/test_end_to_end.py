"""End to end on the scanned real head: rendered RGB-D frames of the BIWI person-01 head template (a head
that does not come from the SFM; docs/headpose.md) nodding, shaking, turning past 90° and talking ->
HeadFusion -> the shipped nod + shake detector -> event scores in metrics.json (task nod_test).

About 40-60 s on the shared machine: 210 frames at 320x240 rendered once into tmp_path, a 64³ TSDF, the
oracle detector (1 px) so that the run is reproducible."""

from __future__ import annotations

import csv
import json

import numpy as np

from nodgaze.posedata.pose_csv import Gesture, PoseSequence, write_gestures_csv, write_pose_csv
from nodgaze.core.runner import run_task

W, H, N, FPS = 320, 240, 210, 30.0
TRACKER = {"detector": "oracle", "oracle_noise_px": 1.0, "fitting_synchronous": True, "variant": "headfusion",
           "tsdf": {"resolution": [64, 64, 64], "min_weight": 5}, "fitting": {"schedule": [8.0, 2.0, 1.0]}}
NODS = [(24, 47), (160, 183)]  # two 2-cycle nods at 2.5 Hz, 10°
SHAKE = (128, 151)  # a 2-cycle head shake at 2.5 Hz, ±14°
TURN = (55, 115)  # a turn to 100° yaw (past the profile) and back


def _trajectory():
    from nodgaze.geometry import euler_to_rotation_matrix
    from nodgaze.synth.rgbd.generator import NECK_PIVOT_HEAD, Trajectory

    f = np.arange(N, dtype=np.float64)
    yaw, pitch = np.zeros(N), np.zeros(N)
    for a, b in NODS:
        tau = (f[a:b + 1] - a) / (b - a)
        pitch[a:b + 1] = -10.0 * 0.5 * (1 - np.cos(2 * np.pi * 2 * tau))
    a, b = SHAKE
    yaw[a:b + 1] = 14.0 * np.sin(2 * np.pi * 2 * (f[a:b + 1] - a) / (b - a))
    a, b = TURN
    yaw[a:b + 1] = 100.0 * 0.5 * (1 - np.cos(2 * np.pi * (f[a:b + 1] - a) / (b - a)))
    R = euler_to_rotation_matrix(*np.radians(np.stack([yaw, pitch, np.zeros(N)])))
    pivot = np.array([0.0, 60.0, 800.0])
    t = pivot - R @ NECK_PIVOT_HEAD
    tt = f / FPS
    speaking = (10, 200)
    jaw, expr = np.zeros(N), np.zeros((N, 6))
    k = np.arange(speaking[0], speaking[1] + 1)
    syl = np.clip(np.sin(2 * np.pi * 4.2 * tt[k]), 0, None) ** 1.5  # syllables at 4.2 Hz
    jaw[k] = 0.22 * syl
    expr[k, 5] = 0.35 * syl
    return Trajectory(R=R, t=t, jaw=jaw, expression=expr, hand=np.zeros(N), body_yaw=np.radians(0.25 * yaw),
                      segments=[(speaking[0], speaking[1], "speaking")])


def test_scanned_head_through_headfusion_and_the_shipped_detector(shared_dir, compose_cfg, tmp_path):
    from nodgaze.headpose import metrics as M
    from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder
    from nodgaze.headpose.tracker import build_detector, build_tracker, tracker_config
    from nodgaze.synth.rgbd.generator import RGBDSynthConfig, generate_sequence

    cfg = RGBDSynthConfig(frames=N, width=W, height=H, fps=FPS)
    folder = generate_sequence(tmp_path / "biwi_gestures", "gestures@biwi01", cfg, shared_dir, seq_seed=5,
                               trajectory=_trajectory())
    seq = read_rgbd_folder(folder)
    assert json.loads((folder / "meta.json").read_text())["head"] == "biwi01"  # the scan, not an SFM face
    tc = tracker_config(TRACKER)
    with build_tracker(tc, shared_dir, detector=build_detector(tc, True)) as tr:
        res = tr.run(seq)
    m = M.headpose_metrics(res.R, res.tracked, seq.gt_R, seq.segments)
    # through the turn past 90°: nothing lost, and the error stays small on this non-SFM head
    assert m["lost_ratio"] <= 0.01 and m["acc10_all_frames"] >= 0.97, m
    assert m["mean_error_deg"] < 2.5, m
    turn = slice(*TURN)
    assert np.nanmax(M.frame_mean_error_deg(M.euler_errors_deg(res.R[turn], seq.gt_R[turn]))) < 10.0

    f = np.arange(N)
    tracked_dir = tmp_path / "tracked"
    tracked_dir.mkdir()
    write_pose_csv(tracked_dir / "head.pose.csv", PoseSequence(f, f / FPS, res.tracked, res.R, res.t, "head"))
    write_gestures_csv(tracked_dir / "head.gestures.csv",
                       [Gesture(a, b, "nod", "obvious") for a, b in NODS] + [Gesture(*SHAKE, "shake", "obvious")])
    ecfg = compose_cfg("evaluate", ["experiment=nod_test", f"data.root={tracked_dir}"])
    run_task(ecfg, ecfg.task.fn, run_dir=tmp_path / "run")
    out = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert out["model_path"].endswith("nod_default.skops") and out["n_true_events"] == 2
    rows = list(csv.DictReader(open(out["per_file_csv"])))
    print("tracking:", {k: round(m[k], 3) for k in ("mean_error_deg", "acc10_all_frames", "lost_ratio")},
          "nod/shake:", {k: out[k] for k in ("event_f1", "event_recall", "shake_event_f1", "shake_event_recall")})
    assert out["event_recall"] == 1.0 and out["event_f1"] >= 0.8, (out, rows)  # both nods, at most one extra
    assert out["shake_event_recall"] == 1.0 and out["shake_event_f1"] >= 0.66, (out, rows)  # the shake
