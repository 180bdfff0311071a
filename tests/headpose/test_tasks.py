"""HeadFusion Hydra tasks end to end on tiny data (nodgaze.headpose.tasks)."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from nodgaze.core.runner import run_task

TINY = ["data.frames=60", "data.max_frames=14", "data.width=320", "data.height=240", "data.scripts=[speech]", "task.flush_every=5"]


def test_headfusion_synthetic_tiny_run_writes_everything(compose_cfg, tmp_path):
    # the oracle keeps this test of the run's outputs fast and independent of dlib (test_benchmark_validity.py
    # covers the dlib default)
    cfg = compose_cfg("evaluate", ["experiment=headfusion_synthetic", f"data.root={tmp_path / 'cache'}", *TINY,
                                   "headpose.detector=oracle"])
    assert cfg.task_name == "headfusion_synthetic" and cfg.headpose.variant == "headfusion"
    run = tmp_path / "run"
    out = run_task(cfg, cfg.task.fn, run_dir=run)
    m = json.loads((run / "metrics.json").read_text())
    for k in ("mean_error_deg", "yaw_error_deg", "pitch_error_deg", "roll_error_deg", "std_error_deg", "acc10",
              "acc10_all_frames", "00_speech/acc10_all_frames",
              "lost_ratio", "occlusion_lost_ratio", "speaking_mean_error_deg", "fps", "klt_ms", "icp_ms",
              "reconstruction_ms"):
        assert k in m, k
    assert m["frames"] == 14 and m["variant"] == "headfusion"
    # what actually ran: the oracle (named by headpose.detector=oracle), the model file
    assert m["detector"] == "oracle(noise_px=2)" and m["00_speech/detector"] == m["detector"]
    assert m["face_model"].endswith("sfm_shape_3448.bin") and len(m["face_model_sha256"]) == 64
    assert m["complete"] is True and m["provenance/data_fingerprint"]
    assert m["mean_error_deg"] < 5.0 and m["lost_ratio"] < 0.5 and out["acc10"] > 0.5
    seq = "00_speech"
    from nodgaze.posedata.pose_csv import read_pose_csv

    poses = read_pose_csv(run / f"{seq}.pose.csv")
    assert len(poses) == 14 and poses.tracked.sum() >= 7
    assert (run / f"{seq}_overlay.mp4").stat().st_size > 0
    assert (run / f"{seq}_3dmm.ply").is_file()
    assert (run / "error_cdf.png").is_file() and (run / "error_per_pose_bin.png").is_file()
    assert any((run / "tensorboard").iterdir())
    # the comparison table reads runs back (one run -> no z-test, still a row)
    from nodgaze.headpose.report import compare_runs

    table = compare_runs([run])
    assert "| headfusion |" in table
    from nodgaze.headpose.report import compare_plots

    figs = compare_plots([run], tmp_path)
    assert [p.name for p in figs] == ["compare_error_cdf.png", "compare_error_per_pose_bin.png"]
    header = (run / f"{seq}.errors.csv").read_text().splitlines()[0]
    assert header.startswith("frame,tracked,yaw_err_deg") and "pose_deg" in header


def test_rgbd_folder_with_a_zero_depth_frame_and_no_gt(compose_cfg, tmp_path):
    """A generic folder (written by the generator), one frame's depth all zero, GT removed: the run
    finishes, that frame is lost, lost_ratio is over all frames."""
    cfg = compose_cfg("evaluate", ["experiment=headfusion_synthetic", f"data.root={tmp_path / 'cache'}",
                                   *TINY[:-2], "data.max_frames=8", "data.scripts=[fast]"])
    from nodgaze.headpose.io.sequences import load_sequences

    src = load_sequences(cfg.data, cfg.paths.shared_dir)[0].frames.seq_dir
    folder = tmp_path / "rgbd" / "clip"
    shutil.copytree(src, folder)
    (folder / "00_fast.pose.csv").unlink()
    import cv2

    cv2.imwrite(str(folder / "depth" / "000004.png"), np.zeros((240, 320), np.uint16))
    cfg2 = compose_cfg("evaluate", ["experiment=headfusion_rgbd", f"data.root={tmp_path / 'rgbd'}",
                                    "headpose.variant=mean_shape", "headpose.detector=oracle", "task.video=false",
                                    "data.max_frames=8"])
    run = tmp_path / "run2"
    m = run_task(cfg2, cfg2.task.fn, run_dir=run)
    assert m["frames"] == 8 and m["frames_with_gt"] == 0
    rows = (run / "clip.errors.csv").read_text().splitlines()
    assert rows[5].split(",")[1] == "0" and "bad_frame" in rows[5]
    assert 0 < m["lost_ratio"] < 1


def test_biwi_nan_calibration_is_a_clear_error(compose_cfg, tmp_path, shared_dir):
    bad = tmp_path / "hpdb" / "01"
    shutil.copytree(shared_dir / "fixtures" / "biwi" / "hpdb" / "01", bad)
    (bad / "depth.cal").chmod(0o644)
    (bad / "depth.cal").write_text("575.8 0 320\n0 nan 240\n0 0 1\n\n0 0 0 0\n\n1 0 0\n0 1 0\n0 0 1\n\n0 0 0\n\n640 480\n")
    cfg = compose_cfg("evaluate", ["experiment=headfusion_biwi", f"data.root={tmp_path / 'hpdb'}"])
    with pytest.raises(SystemExit) as e:
        run_task(cfg, cfg.task.fn, run_dir=tmp_path / "run")
    assert e.value.code == 2
    err = json.loads((tmp_path / "run" / "metrics.json").read_text())["error"]
    assert "depth.cal (row 2)" in err


def test_biwi_fixture_frame_a_few_degrees(compose_cfg, tmp_path, shared_dir):
    """The real BIWI frame: dlib face -> landmark init -> ICP; rotation error against GT of a few degrees."""
    cfg = compose_cfg("evaluate", ["experiment=headfusion_biwi",
                                   f"data.root={shared_dir / 'fixtures' / 'biwi' / 'hpdb'}", "task.video=false"])
    m = run_task(cfg, cfg.task.fn, run_dir=tmp_path / "run")
    assert m["frames"] == 1 and m["lost_ratio"] == 0.0
    assert m["mean_error_deg"] < 5.0
