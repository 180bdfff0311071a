"""``evaluate.py task=inspect_data`` on tiny files of every reader and on the embedded synthetic set."""

from __future__ import annotations

import json

import numpy as np
import pytest
from writers import write_columbia, write_eyediap_session, write_gi4e, write_mpiigaze, write_utmultiview

from nodgaze.core.runner import run_task

KEYS = ["num_samples", "num_subjects", "image_height", "image_width", "gaze_pitch_mean_deg", "gaze_yaw_mean_deg",
        "head_pitch_mean_deg", "head_yaw_mean_deg", "num_skipped"]


def _inspect(compose_cfg, tmp_path, name, root, extra=()):
    cfg = compose_cfg("evaluate", ["task=inspect_data", f"data={name}", f"data.root={root}",
                                   f"data.source.cache_dir={tmp_path / 'cache'}", *extra])
    run = tmp_path / f"run_{name}"
    run_task(cfg, cfg.task.fn, run_dir=run)
    m = json.loads((run / "metrics.json").read_text())
    assert all(k in m for k in KEYS), m
    assert (run / "samples.png").stat().st_size > 1000
    return m


def test_inspect_mpiigaze(compose_cfg, tmp_path):
    write_mpiigaze(tmp_path / "mpii")
    m = _inspect(compose_cfg, tmp_path, "mpiigaze", tmp_path / "mpii")
    # gaze pitch per day: 0.05 i - 0.1 (i = 0..3) -> mean -0.025 rad; yaws cancel by mirroring up to 0.01/2
    assert m["num_samples"] == 32 and m["num_subjects"] == 2 and (m["image_height"], m["image_width"]) == (36, 60)
    assert np.isclose(m["gaze_pitch_mean_deg"], np.degrees(-0.025), atol=1e-4)
    assert np.isclose(m["head_pitch_mean_deg"], 0.0, atol=1e-5) and m["num_skipped"] == 0


def test_inspect_utmultiview_and_skip_count(compose_cfg, tmp_path):
    write_utmultiview(tmp_path / "ut", folder="synth", groups=1)
    csv = tmp_path / "ut" / "s01" / "synth" / "000_left.csv"
    csv.write_text(csv.read_text().replace(",", ";", 3))  # a corrupt first row
    with pytest.raises(SystemExit):
        _inspect(compose_cfg, tmp_path, "utmultiview", tmp_path / "ut")
    assert "000_left.csv (row 1)" in json.loads((tmp_path / "run_utmultiview" / "metrics.json").read_text())["error"]
    m = _inspect(compose_cfg, tmp_path, "utmultiview", tmp_path / "ut", ["data.on_error=skip"])
    assert m["num_samples"] == 3 * 3 * 2 - 1 and m["num_skipped"] == 1  # just that row
    assert np.isclose(m["head_yaw_mean_deg"], 0.0, atol=1e-4)  # +-yaw of mirrored right eyes cancel


def test_inspect_columbiagaze(compose_cfg, tmp_path, shared_dir):
    write_columbia(tmp_path / "cg", shared_dir)
    m = _inspect(compose_cfg, tmp_path, "columbiagaze", tmp_path / "cg")
    assert m["num_samples"] == 2 and m["num_subjects"] == 1
    assert np.isclose(m["gaze_pitch_mean_deg"], 10.0, atol=1e-4) and np.isclose(m["gaze_yaw_mean_deg"], 0.0, atol=1e-4)
    assert np.isclose(m["head_yaw_mean_deg"], 0.0, atol=1e-4)  # 15P, mirrored for the right eye


def test_inspect_eyediap(compose_cfg, tmp_path):
    write_eyediap_session(tmp_path / "ed", "1_A_CS_S", frames=31)
    m = _inspect(compose_cfg, tmp_path, "eyediap", tmp_path / "ed")
    assert m["num_samples"] == 2 * 3 and m["num_subjects"] == 1  # frames 0, 15, 30 at frame_step 15


def test_inspect_gi4e(compose_cfg, tmp_path):
    write_gi4e(tmp_path / "gi")
    # drawn eyes, not faces: the labelled corners place the crops (the dlib default: tests/data/test_gi4e.py)
    m = _inspect(compose_cfg, tmp_path, "gi4e", tmp_path / "gi", ["data.source.reader.crop_from=labels"])
    assert m["num_samples"] == 4 and m["gaze_pitch_mean_deg"] is None  # no gaze labels: null, not 0


def test_inspect_synthetic(compose_cfg, tmp_path):
    m = _inspect(compose_cfg, tmp_path, "synthetic", tmp_path / "synth",
                 ["data.source.num_subjects=2", "data.source.samples_per_subject=4"])
    assert m["num_samples"] == 8 and m["num_subjects"] == 2 and m["num_with_landmarks"] == 8


def test_missing_root_lists_layout(compose_cfg, tmp_path):
    with pytest.raises(SystemExit):
        _inspect(compose_cfg, tmp_path, "eyediap", tmp_path / "absent")
    err = json.loads((tmp_path / "run_eyediap" / "metrics.json").read_text())["error"]
    assert "Eyediap folder not found. Expected layout:" in err and "head_pose.txt" in err


def test_inspect_unityeyes_real_fixture(compose_cfg, tmp_path, shared_dir):
    m = _inspect(compose_cfg, tmp_path, "unityeyes", shared_dir / "fixtures" / "unityeyes2")
    assert m["num_samples"] == 10 and m["head_pitch_mean_deg"] is None  # the fork JSON has no head pose
    assert -60 < m["gaze_pitch_mean_deg"] < 60
