"""python analyze.py end to end on a short embedded conversation (10 s at 10 fps, cached under data/cache),
the real BIWI frame, a video file, a corrupt frame and an interrupt (docs/analysis.md).

The bounds come from measured runs with margin (docs/analysis.md, "Tests"); the shuffled-truth checks show
that the same numbers fail when estimate and truth do not belong together."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from nodgaze.core.runner import run_task

ROOT = Path(__file__).resolve().parents[2]
# the short test conversation's gaze bounds, from measured runs with margin (docs/analysis.md, "Tests")
GAZE_MAX_DEG_SHORT = 8.5  # measured 5.74 (gaze model 2026.12.4; 6.62 with 2026.12.3, 7.70 with 2026.12.2)
YAW_BIAS_MAX_DEG_SHORT = 3.0  # measured +0.29 / -0.19 (2026.12.4; -0.59 / -2.26 with 2026.12.3)
# the short conversation's gaze against the constant 'looking at the camera': issue 23's "below half",
# measured 0.39 of it with the defaults (5.74 / 14.56 deg, model 2026.12.4; 0.45 with 2026.12.3, 0.53 before the pixel-convention fix and its
# retrained model), 0.19 on the 24-s conversation (the slow test below; docs/analysis.md)
CONSTANT_RATIO_MAX_SHORT = 0.5
CONV = ["analysis.conversation.duration_s=10", "analysis.conversation.fps=10", "analysis.conversation.seed=3"]
# reproducible fitting; a 64^3 TSDF (as tests/nod/test_end_to_end.py) keeps the default suite short
FAST = ["headpose.fitting_synchronous=true", "analysis.progress=false", "headpose.tsdf.resolution=[64,64,64]",
        "headpose.tsdf.min_weight=5"]


def _compose(overrides, out_dir: Path):
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import open_dict

    from nodgaze.configs import register_configs

    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="analyze", overrides=list(overrides))
    GlobalHydra.instance().clear()
    with open_dict(cfg):
        cfg.paths.output_dir = str(out_dir)
    return cfg


def _analyze(overrides, out_dir: Path) -> dict:
    cfg = _compose(overrides, out_dir)
    run_task(cfg, cfg.task.fn, run_dir=out_dir)
    return json.loads((out_dir / "metrics.json").read_text())


@pytest.fixture(scope="module")
def embedded(tmp_path_factory, shared_dir):
    out = tmp_path_factory.mktemp("embedded")
    m = _analyze(CONV + FAST, out)
    return out, m


def _timeline(run: Path) -> dict:
    return json.loads((run / "timeline.json").read_text())


def test_embedded_conversation_numbers(embedded):
    run, m = embedded
    assert m["complete"] is True and m["input_kind"] == "embedded" and m["pose_method"] == "headfusion"
    assert m["frames"] == 100 and m["tracked_ratio"] >= 0.95
    # measured (docs/analysis.md): nod F1 1.0, pose 0.3 deg, gaze ~10 deg
    assert m["true_nod_events"] == 2 and m["nod_event_f1"] >= 0.66
    assert m["pose_mean_error_deg"] < 1.5
    assert m["gaze_coverage"] >= 0.9 and m["gaze_mean_error_deg"] < 16.0
    assert m["nod_events"] + m["shake_events"] >= 2
    for name in ("timeline.json", "timeline.csv", "conversation.pose.csv", "conversation.gestures.csv",
                 "conversation_analysis.mp4", "summary.png", "analysis_frame.png"):
        assert (run / name).is_file() and (run / name).stat().st_size > 0, name
    assert len(m["gaze_model_sha256"]) == 64 and len(m["nod_model_sha256"]) == 64
    from nodgaze.analysis.ship import GAZE_MODEL_VERSION
    from nodgaze.analysis.tasks import SHIPPED_GAZE_MODEL, SHIPPED_GAZE_MODEL_SHA256

    assert m["gaze_model"].endswith(SHIPPED_GAZE_MODEL) and m["nod_model"].endswith("nod_default.skops")
    assert m["gaze_model_sha256"] == SHIPPED_GAZE_MODEL_SHA256  # the pinned file is the one that ran
    assert m["gaze_model_version"] == GAZE_MODEL_VERSION and m["nod_model_version"]
    assert "provenance/commit" in m and "provenance/data_fingerprint" in m


def test_numbers_fail_when_estimate_and_truth_do_not_belong_together(embedded):
    """The same error measures on time-shuffled truth: far worse, so the bounds above can fail."""
    from nodgaze.synth.rgbd.conversation import read_gaze_truth
    from nodgaze.geometry import angular_error_deg
    from nodgaze.nod.metrics import event_prf

    run, m = embedded
    tl = _timeline(run)
    n = len(tl["frames"])
    _, G, vis = read_gaze_truth(Path(m["input"]), n)
    est = np.array([[f["gaze"][e]["direction"] if f["gaze"][e] else [np.nan] * 3 for e in ("right", "left")]
                    for f in tl["frames"]])
    ok = vis & np.isfinite(est).all(-1)
    err = angular_error_deg(est[ok], G[ok]).mean()
    assert abs(err - m["gaze_mean_error_deg"]) < 1e-3  # the metric is what the timeline says (5 decimals)
    perm = np.random.default_rng(0).permutation(n)
    ok2 = vis[perm] & np.isfinite(est).all(-1)
    shuffled = angular_error_deg(est[ok2], G[perm][ok2]).mean()
    assert shuffled > err + 5.0, (err, shuffled)
    # events shifted by 3 s no longer match the annotations
    gt = [(int(r["start_frame"]), int(r["end_frame"])) for r in csv.DictReader(open(Path(m["input"]) / "conversation.gestures.csv"))
          if r["label"] == "nod"]
    det = [(e["start_frame"] + 30, e["end_frame"] + 30) for e in tl["events"] if e["label"] == "nod" and e["mode"] == "offline"]
    assert event_prf(gt, det).f1 < m["nod_event_f1"]


def _gaze_against_truth(run: Path, m: dict):
    """Per-eye estimates of the timeline, the truth, and the constant 'looking at the camera' predictor
    (from the true eyeball centre), on the eye-frames where both exist."""
    from nodgaze.synth.rgbd.conversation import read_gaze_truth
    from nodgaze.geometry import angular_error_deg, vector_to_pitchyaw

    tl = _timeline(run)
    n = len(tl["frames"])
    O, G, vis = read_gaze_truth(Path(m["input"]), n)
    est = np.array([[f["gaze"][e]["direction"] if f["gaze"][e] else [np.nan] * 3 for e in ("right", "left")]
                    for f in tl["frames"]])
    ok = vis & np.isfinite(est).all(-1)
    const = -O / np.linalg.norm(O, axis=-1, keepdims=True)
    e_model = angular_error_deg(est[ok], G[ok]).mean()
    e_const = angular_error_deg(const[ok], G[ok]).mean()
    yaw_bias = []
    for k in range(2):
        d = np.degrees(vector_to_pitchyaw(est[ok[:, k], k]) - vector_to_pitchyaw(G[ok[:, k], k]))
        yaw_bias.append(float(d[:, 1].mean()))
    return tl, e_model, e_const, yaw_bias


def test_gaze_beats_half_the_constant_camera_predictor(embedded):
    """The analysis guard (issues 19, 23): on the same eye-frames, the gaze model's error is well below the
    error of always answering 'looking at the camera', computed here (below half of it, issue 23); the
    per-eye yaw biases are small and the binocular ray is no worse than the eyes alone."""
    run, m = embedded
    tl, e_model, e_const, yaw_bias = _gaze_against_truth(run, m)
    assert abs(e_model - m["gaze_mean_error_deg"]) < 1e-3
    assert abs(e_const - m["gaze_camera_constant_error_deg"]) < 1e-3
    assert e_model < CONSTANT_RATIO_MAX_SHORT * e_const, (e_model, e_const)
    assert e_model < GAZE_MAX_DEG_SHORT, e_model
    assert all(abs(b) < YAW_BIAS_MAX_DEG_SHORT for b in yaw_bias), yaw_bias
    assert [round(m[f"gaze_{e}_yaw_bias_deg"], 3) for e in ("right", "left")] == [round(b, 3) for b in yaw_bias]
    assert m["gaze_binocular_frames"] > 0.9 * m["tracked_frames"]
    assert m["gaze_binocular_mean_error_deg"] <= m["gaze_mean_error_deg"] + 0.5
    b = next(f["gaze"]["binocular"] for f in tl["frames"] if f["gaze"].get("binocular"))
    assert b["eyes"] == 2 and abs(np.linalg.norm(b["direction"]) - 1) < 1e-3


@pytest.mark.slow
def test_the_default_conversation_meets_the_gaze_bounds(tmp_path, shared_dir):
    """``python analyze.py`` with its defaults (the 24-s embedded conversation, HeadFusion, dlib): gaze error
    at most 8 deg, each per-eye yaw bias within +-2 deg, below half the constant predictor (issue 23).
    Measured with the shipped model 2026.12.4 (training eyes composited into rendered faces): 4.12 deg,
    constant 22.03, yaw biases +0.96 / -0.10 (2026.12.3, eyes on a flat skin patch: 4.24, -1.03 / +2.12, the
    left eye over the bound; 2026.12.2: -0.51 / +2.22; docs/analysis.md, "The per-eye yaw bias")."""
    run = tmp_path / "run"
    m = _analyze(["analysis.video=false", "analysis.progress=false"], run)
    _, e_model, e_const, yaw_bias = _gaze_against_truth(run, m)
    assert e_model <= 8.0 and e_model < 0.5 * e_const, (e_model, e_const)
    assert all(abs(b) <= 2.0 for b in yaw_bias), yaw_bias


def test_timeline_follows_the_schema(embedded):
    jsonschema = pytest.importorskip("jsonschema")
    from nodgaze.analysis.timeline import CSV_COLUMNS, SCHEMA

    run, m = embedded
    tl = _timeline(run)
    jsonschema.validate(tl, SCHEMA)
    assert tl["complete"] is True and len(tl["frames"]) == m["frames"] == tl["input"]["frames"]
    f0 = next(f for f in tl["frames"] if f["tracked"])
    R = np.array(f0["head"]["R"])
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-4)
    g = np.array(f0["gaze"]["left"]["direction"])
    assert abs(np.linalg.norm(g) - 1) < 1e-3 and g[2] < 0  # a gaze towards the camera side
    off = [e for e in tl["events"] if e["mode"] == "offline"]
    rows = list(csv.DictReader(open(run / "conversation.gestures.csv")))
    assert [(int(r["start_frame"]), int(r["end_frame"]), r["label"]) for r in rows] == \
        [(e["start_frame"], e["end_frame"], e["label"]) for e in off]
    with open(run / "timeline.csv") as fh:
        table = list(csv.reader(fh))
    assert tuple(table[0]) == CSV_COLUMNS and len(table) == m["frames"] + 1
    bad = dict(tl, frames=[dict(f0, tracked="yes")])
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, SCHEMA)


def _video_frames(path: Path) -> int:
    if shutil.which("ffprobe"):
        out = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                              "stream=nb_read_frames,codec_name", "-of", "json", str(path)],
                             capture_output=True, text=True, check=True)
        return int(json.loads(out.stdout)["streams"][0]["nb_read_frames"])
    import cv2

    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    return n


def test_the_annotated_video_plays(embedded):
    run, m = embedded
    assert _video_frames(run / "conversation_analysis.mp4") == m["frames"] == m["video_frames"]


def test_the_frame_loop_profile_adds_up(embedded):
    """metrics.json's per-stage CPU profile (docs/analysis.md "Speed"): every stage of the loop measured, the
    measured stages within the process's CPU time of the loop (``other`` is the rest, never negative), the
    video pass timed. (No order between stages is asserted: CPU time per stage moves with the machine's load —
    an ICP above the reconstruction at load 19 failed this test; the profile's sizes are the bench's job.)"""
    _, m = embedded
    st = {k.split("/", 1)[1]: v for k, v in m.items() if k.startswith("cpu_ms_per_frame/")}
    assert set(st) == {"frame_read", "prepare", "detection", "klt", "icp", "reconstruction", "fitting",
                       "eye_corners", "eye_crops", "gaze", "video", "other"}
    assert all(v >= 0 for v in st.values())
    for k in ("frame_read", "prepare", "icp", "reconstruction", "eye_crops", "gaze"):
        assert st[k] > 0, k
    # the last gaze batch runs after the loop: in its stage, not in the loop's CPU time
    assert sum(v for k, v in st.items() if k != "other") <= 1.05 * m["cpu_ms_per_frame"] + st["gaze"] + 0.5
    if st["other"] > 0:
        assert sum(st.values()) - st["gaze"] <= m["cpu_ms_per_frame"] * 1.001 + 1e-6
    # the loop's own thread: part of the process's time (the frame readers, the 3DMM fits, the model update and
    # the corner detections run beside it)
    assert 0.1 * m["cpu_ms_per_frame"] < m["main_thread_cpu_ms_per_frame"] < m["cpu_ms_per_frame"]
    # the inline video's threads during the loop (here, with 256-crop gaze batches, every frame still waits at
    # the end of 100 frames: drawn after the loop)
    assert m["video_mode"] == "inline" and (st["video"] > 0) == (m["video_inline_frames"] > 0)
    assert m["video_cpu_ms_per_frame"] > 0 and m["video_wall_s"] > 0


def _short_copy(src: Path, dst: Path, n: int) -> Path:
    dst.mkdir(parents=True)
    for name in ("intrinsics.yaml", "conversation.pose.csv", "conversation.gestures.csv", "gaze.csv",
                 "landmarks_2d.npy", "segments.csv"):
        shutil.copy(src / name, dst / name)
    for sub in ("rgb", "depth"):
        (dst / sub).mkdir()
        for i in range(n):
            shutil.copy(src / sub / f"{i:06d}.png", dst / sub / f"{i:06d}.png")
    return dst


def test_a_corrupt_frame_is_lost_and_the_run_completes(embedded, tmp_path):
    _, m0 = embedded
    folder = _short_copy(Path(m0["input"]), tmp_path / "conversation", 30)
    (folder / "rgb" / "000010.png").write_bytes(b"\x89PNG\r\n\x1a\n this is not an image")
    run = tmp_path / "run"
    m = _analyze([f"input={folder}", "analysis.video=false"] + FAST, run)
    tl = _timeline(run)
    assert m["complete"] is True and m["frames"] == 30 and m["bad_frames"] == 1
    f10 = tl["frames"][10]
    assert f10["tracked"] is False and f10["status"].startswith("bad_frame") and f10["head"] is None
    assert f10["gaze"] == {"right": None, "left": None, "binocular": None}
    assert all(f["tracked"] for f in tl["frames"][12:])  # re-detected after the bad frame
    assert m["tracked_ratio"] >= 0.9 and m["pose_mean_error_deg"] < 1.5


def test_an_interrupt_writes_what_was_done(embedded, tmp_path, monkeypatch):
    import nodgaze.analysis.tasks as T

    _, m0 = embedded
    orig = T.FrameCollector.__call__

    def interrupted(self, i, frame, res):
        orig(self, i, frame, res)
        if i == 11:
            raise KeyboardInterrupt("test")

    monkeypatch.setattr(T.FrameCollector, "__call__", interrupted)
    run = tmp_path / "run"
    cfg = _compose([f"input={m0['input']}", "analysis.max_frames=40", "analysis.video=false"] + FAST, run)
    with pytest.raises(SystemExit) as e:
        run_task(cfg, cfg.task.fn, run_dir=run)
    assert e.value.code == 130
    tl = _timeline(run)
    m = json.loads((run / "metrics.json").read_text())
    assert tl["complete"] is False and len(tl["frames"]) == 12 and tl["input"]["frames"] == 40
    assert m["complete"] is False and m["interrupted"] is True and m["frames"] == 12
    assert sum(1 for _ in open(run / "conversation.pose.csv")) == 12 + 1


def test_the_real_biwi_frame(shared_dir, tmp_path):
    jsonschema = pytest.importorskip("jsonschema")
    from nodgaze.analysis.timeline import SCHEMA

    run = tmp_path / "run"
    m = _analyze([f"input={shared_dir / 'fixtures' / 'biwi' / 'hpdb' / '01'}"] + FAST, run)
    assert m["input_kind"] == "biwi" and m["frames"] == 1 and m["tracked_ratio"] == 1.0
    assert m["detector"].startswith("dlib")
    assert m["pose_mean_error_deg"] < 5.0  # measured 1.4 deg (docs/headpose.md: 1.36)
    assert m["nod_detection"].startswith("skipped") and m["nod_events"] == 0
    assert m["gaze_eye_frames"] == 2  # both eyes of the real face get a gaze
    tl = _timeline(run)
    jsonschema.validate(tl, SCHEMA)
    g = tl["frames"][0]["gaze"]
    assert all(abs(g[e]["pitch_deg"]) < 45 and abs(g[e]["yaw_deg"]) < 60 for e in ("right", "left"))
    assert _video_frames(run / "biwi_01_analysis.mp4") == 1


def test_a_video_file_goes_through_the_rgb_only_pose(embedded, tmp_path):
    import cv2

    from nodgaze.posedata.pose_csv import read_pose_csv
    from nodgaze.headpose.metrics import euler_errors_deg

    _, m0 = embedded
    src = Path(m0["input"])
    n = 60
    path = tmp_path / "talk.mp4"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 10.0, (640, 480))
    for i in range(n):
        w.write(cv2.imread(str(src / "rgb" / f"{i:06d}.png")))
    w.release()
    shutil.copyfile(src / "conversation.pose.csv", tmp_path / "talk.pose.csv")  # the truth, as a sidecar
    run = tmp_path / "run"
    m = _analyze([f"input={path}", "analysis.camera.fx=525", "analysis.camera.fy=525", "analysis.camera.cx=319.5",
                  "analysis.camera.cy=239.5", "analysis.video=false", "headpose.dlib_upsample=0"] + FAST, run)
    assert m["input_kind"] == "video" and m["pose_method"] == "rgb_identity_fit" and m["frames"] == n
    assert m["tracked_ratio"] >= 0.8 and "less accurate" in m["pose_note"]
    est, gt = read_pose_csv(run / "talk.pose.csv"), read_pose_csv(src / "conversation.pose.csv")
    ok = est.tracked
    err = euler_errors_deg(est.R[ok], gt.R[:n][ok]).mean()
    assert err < 5.0, err
    assert m["pose_mean_error_deg"] == pytest.approx(err, abs=1e-6)  # the sidecar truth scored in metrics.json
    # the mean-face PnP contrast ran on the same detections; the person's model + model-based features + rigid
    # landmarks + smoothing make the frame-to-frame rotation (what the nod detector reads) clearly steadier
    # (measured 1.25 vs 2.75° with the neck prior at its default pivot, the Oculus neck model's, and outvoted
    # landmarks; 1.22° with the pivot at (0, -95, -95), near this head's own; 1.35° before them with the 4-Hz
    # smoothing cutoff; the 1-Hz cutoff: 1.76 vs 2.94°) and the absolute error lower (1.06 vs 2.37°, either pivot;
    # 0.85° before the neck prior; 1.13 vs 2.19° with the 1-Hz cutoff, 2.08° before the features; with the optional
    # chin jaw correction, rgb_fit.chin_jaw_gain=1: 1.28° frame to frame, 1.13° absolute)
    c = "contrast_mean_face_pnp/"
    assert m[c + "pose_method"] == "rgb_pnp" and m[c + "pose_mean_error_deg"] < 5.0
    print({k: round(m[k], 3) for k in ("pose_mean_error_deg", c + "pose_mean_error_deg", "pose_frame_to_frame_error_deg",
                                        c + "pose_frame_to_frame_error_deg")})
    assert m["pose_frame_to_frame_error_deg"] < 0.8 * m[c + "pose_frame_to_frame_error_deg"]
    assert m["pose_mean_error_deg"] < 0.8 * m[c + "pose_mean_error_deg"]
    assert any(k.startswith("pose_yaw_bin_") and k.endswith("_error_deg") for k in m)
    assert m["gaze_eye_frames"] >= 30


def test_bad_input_and_bad_config(tmp_path, shared_dir):
    from nodgaze.analysis.config import analysis_config
    from nodgaze.analysis.inputs import open_input
    from nodgaze.core.errors import ConfigError, DataError

    with pytest.raises(DataError, match="nope"):
        open_input(tmp_path / "nope")
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(DataError, match="unknown input type"):
        open_input(tmp_path / "notes.txt")
    with pytest.raises(ConfigError, match="analysis.video_every"):
        analysis_config({"video_every": 0})
    with pytest.raises(ConfigError, match="analysis"):
        analysis_config({"vidoe": True})


def test_the_command_line_says_what_is_wrong(tmp_path):
    import sys

    def run(*args):
        return subprocess.run([sys.executable, str(ROOT / "analyze.py"), f"hydra.run.dir={tmp_path / 'run'}", *args],
                              cwd=tmp_path, capture_output=True, text=True, timeout=600)

    # one process start (a wrong analysis.* value is checked in-process above)
    r = run(f"input={tmp_path / 'missing.mp4'}")
    assert r.returncode == 2 and "missing.mp4" in r.stderr and "input not found" in r.stderr
    assert "Traceback" not in r.stderr


def test_the_eye_corner_source_changes_the_crops(embedded, tmp_path):
    """The test conversation's head is out of the 3DMM's span (nodgaze.synth.rgbd, the default identity):
    the fitted model's eye corners are mm off the person's, and dlib's measured ones are off too, by other
    amounts. The default crops sit at the measured corners (analysis.eye_corners=detected); with the model's
    (analysis.eye_corners=model) the error differs by more than 1 deg — here it is lower (4.7 against
    7.7 deg), on the 24-s conversation higher (9.1 against 4.5 deg; docs/analysis.md, "Measured") — and
    beats half the constant predictor."""
    _, base = embedded
    m = _analyze(CONV + FAST + ["analysis.video=false", "analysis.eye_corners=model"], tmp_path / "model")
    assert base["eye_corners"] == "detected" and base["eye_corner_detections"] == 10  # analysis.eye_corner_samples
    assert m["eye_corners"] == "model" and m["eye_corner_detections"] == 0
    assert m["gaze_coverage"] >= 0.9
    assert abs(base["gaze_mean_error_deg"] - m["gaze_mean_error_deg"]) > 1.0
    assert m["gaze_mean_error_deg"] < 0.5 * m["gaze_camera_constant_error_deg"]


def test_the_corner_thread_gives_the_loops_results(embedded, tmp_path):
    """analysis.eye_corner_thread (the default): the corner detections run beside the frame loop and each
    frame's crops wait for the detections asked for up to it, so the gaze, the calibration and the poses
    are those of the detections in the loop's thread, to the last digit (docs/analysis.md "Speed")."""
    _, m0 = embedded
    base = [f"input={m0['input']}", "analysis.max_frames=40", "analysis.video=false"] + FAST
    runs = {v: _analyze(base + [f"analysis.eye_corner_thread={v}"], tmp_path / v) for v in ("true", "false")}
    for name in ("conversation.gaze.csv", "conversation.pose.csv"):
        assert (tmp_path / "true" / name).read_text() == (tmp_path / "false" / name).read_text(), name
    on, off = runs["true"], runs["false"]
    assert on["eye_corner_detections"] == off["eye_corner_detections"] >= 5
    assert on["gaze_eye_frames"] == off["gaze_eye_frames"] >= 60
    assert on["cpu_ms_per_frame/eye_corners"] > 0 and off["cpu_ms_per_frame/eye_corners"] > 0
    assert on["reconstruction_thread"] is True  # analyze.py's default
    assert on["reconstruction_thread"] is True  # analyze.py's default


def test_the_converged_corner_calibration_stops_the_same_in_the_thread(embedded, tmp_path):
    """analysis.eye_corner_stop_se_px: the detections stop once the running median's standard error is small
    enough (here a loose 3 px over >= 3 samples, to stop within 60 frames); the stop is decided on the
    detections asked before the last one, so the worker thread and the loop's thread make the same
    detections and give the same gaze to the last digit, and fewer than without the stop."""
    _, m0 = embedded
    base = [f"input={m0['input']}", "analysis.max_frames=60", "analysis.video=false",
            "analysis.eye_corner_stop_se_px=3.0", "analysis.eye_corner_min_samples=3"] + FAST
    runs = {v: _analyze(base + [f"analysis.eye_corner_thread={v}"], tmp_path / v) for v in ("true", "false")}
    assert (tmp_path / "true" / "conversation.gaze.csv").read_text() == \
        (tmp_path / "false" / "conversation.gaze.csv").read_text()
    on, off = runs["true"], runs["false"]
    assert on["eye_corner_detections"] == off["eye_corner_detections"]
    assert 3 <= on["eye_corner_detections"] < 12  # 60 tracked frames: 12 detections without the stop
