"""Eyediap sessions: calibration/label parsing, rectification (thesis §5.7.1), session kinds, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from writers import write_eyediap_session

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.data.eyediap import parse_session_kinds, read_calibration, read_eyediap
from nodgaze.geometry import rot_x, rot_y


def test_calibration_sections(tmp_path):
    d = write_eyediap_session(tmp_path, frames=2)
    cal = read_calibration(d / "rgb_vga_calibration.txt")
    assert cal["size"] == (640, 480) and np.allclose(cal["K"][0], [500, 0, 320]) and np.allclose(cal["R"], np.eye(3))


def test_rectified_gaze_and_head_known_values(tmp_path):
    # frontal head, eyes 60 cm away at x = +-3 cm, target = the camera centre: the gaze runs along the
    # normalised camera's axis, so gaze = (0, 0) exactly; the head is frontal to the real camera, which
    # the normalised camera sees rotated by atan(30/600) about y: head yaw = -2.862 deg for the left eye
    # (and, mirrored, for the right eye too)
    write_eyediap_session(tmp_path, frames=6, target_m=(0.0, 0.0, 0.0))
    s = read_eyediap(tmp_path, frame_step=1)
    assert len(s) == 2 * 5 and s.meta["num_unlabelled"] == 1 and s.subject_names == ["p01"]
    assert np.allclose(s.gaze, 0.0, atol=1e-6)
    assert np.allclose(s.head[:, 0], 0.0, atol=1e-6)
    assert np.allclose(np.degrees(s.head[:, 1]), -np.degrees(np.arctan2(30.0, 600.0)), atol=1e-4)
    assert s.meta["eye_reprojection_px_median"] < 0.01  # 3D eyes project onto the 2D annotations
    assert s.meta["head_x_to_left_eye"] == 1.0  # the head frame agrees with the eye positions
    # the eye (a dark disc in the video) lands in the centre of the 36x60 patch
    left = s.images[0].astype(float)
    assert left[14:22, 26:34].mean() < 40 and left[:, :10].mean() > 150


def test_session_selection_and_frame_step(tmp_path):
    write_eyediap_session(tmp_path, "1_A_CS_S", frames=6)
    write_eyediap_session(tmp_path, "1_A_CS_M", frames=6)
    write_eyediap_session(tmp_path, "2_A_FT_S", frames=6)
    assert len(read_eyediap(tmp_path, sessions=["SP-CS"], frame_step=1)) == 10
    assert len(read_eyediap(tmp_path, sessions=["SP-CS", "MP-CS"], frame_step=1)) == 20
    ft = read_eyediap(tmp_path, sessions=["SP-FT"], frame_step=2, eyes=["left"])
    assert ft.subject_names == ["p02"] and len(ft) == 3  # frames 0, 2, 4
    with pytest.raises(ConfigError, match="data.sessions"):
        parse_session_kinds(["CS"])


def test_bad_rows_and_missing_files(tmp_path):
    with pytest.raises(DataError, match=r"(?s)Eyediap folder not found. Expected layout:.*head_pose\.txt"):
        read_eyediap(tmp_path / "none")
    d = write_eyediap_session(tmp_path, frames=4)
    hp = d / "head_pose.txt"
    lines = hp.read_text().splitlines()
    hp.write_text("\n".join(lines[:3] + [lines[3][:30]]) + "\n")
    with pytest.raises(DataError, match=r"head_pose\.txt \(row 4\): expected at least 13 values"):
        read_eyediap(tmp_path)
    s = read_eyediap(tmp_path, on_error="skip", frame_step=1)  # frame 2's row is skipped, both eyes counted
    assert len(s) == 2 * 2 and s.meta["num_skipped"] == 2 and "head_pose.txt (row 4)" in s.meta["skipped"][0]
    (d / "rgb_vga_calibration.txt").write_text("[resolution]\n640;480\n[intrinsics]\n1;0;0\n")
    with pytest.raises(DataError, match=r"rgb_vga_calibration\.txt.*\[intrinsics\] must be 3 row"):
        read_eyediap(tmp_path)


def test_short_video_names_video_and_frame(tmp_path):
    import cv2

    d = write_eyediap_session(tmp_path, frames=6)
    video = d / "rgb_vga.mov"
    cap = cv2.VideoCapture(str(video))
    frames = [cap.read()[1] for _ in range(2)]
    cap.release()
    vw = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (640, 480))
    for f in frames:
        vw.write(f)
    vw.release()
    with pytest.raises(DataError, match=r"rgb_vga\.mov \(row 2\): video ends after 2 frames; labelled frame 2 missing"):
        read_eyediap(tmp_path, frame_step=1)
    s = read_eyediap(tmp_path, frame_step=1, on_error="skip")
    assert len(s) == 4 and s.meta["num_skipped"] == 3 * 2  # frames 2, 4, 5 (3 is unlabelled), both eyes


def test_rotated_world_frame_and_extrinsics_check(tmp_path, caplog):
    # the world frame is rotated against the camera: labels must not change, since they are taken
    # back to the camera frame first (X_cam = R^T (X_world - T))
    R = rot_y(0.4) @ rot_x(-0.2)
    write_eyediap_session(tmp_path, frames=3, target_m=(0.0, 0.0, 0.0), cam_R=R, cam_T_m=(0.2, -0.1, 0.3))
    s = read_eyediap(tmp_path, frame_step=1)
    assert np.allclose(s.gaze, 0.0, atol=1e-6)
    assert np.allclose(np.degrees(s.head[:, 1]), -np.degrees(np.arctan2(30.0, 600.0)), atol=1e-3)
    assert s.meta["eye_reprojection_px_median"] < 0.01
    w = read_eyediap(tmp_path, frame_step=1, extrinsics="world_to_camera")  # the other reading is caught
    assert w.meta["eye_reprojection_px_median"] > 10 and "check data.extrinsics" in caplog.text
    f = read_eyediap(tmp_path, frame_step=1, head_axes=[-1, 1, -1])  # a flipped head frame is caught too
    assert f.meta["head_x_to_left_eye"] == 0.0 and "check data.head_axes" in caplog.text
    with pytest.raises(ConfigError, match="data.extrinsics"):
        read_eyediap(tmp_path, extrinsics="guess")


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_eyediap.py)

def test_fuzz_regression_target_on_the_eye_is_a_skipped_frame(tmp_path):
    """A target at the eyeball centre (or at 1e300 m: inf in mm) made vector_to_pitchyaw raise ValueError."""
    d = write_eyediap_session(tmp_path, frames=3)
    et = (d / "eye_tracking.txt").read_text().splitlines()
    left = et[2].split(";")[-6:-3]  # frame 1's left eyeball centre (world frame, metres)
    sc = (d / "screen_coordinates.txt").read_text().splitlines()
    sc[2] = ";".join(["1", "0", "0", *left])
    sc[3] = ";".join(["2", "0", "0", "1e300", "0", "1"])
    (d / "screen_coordinates.txt").write_text("\n".join(sc) + "\n")
    with pytest.raises(DataError, match=r"screen_coordinates.txt \(row 1\): frame 1: the target is not a finite point"):
        read_eyediap(tmp_path, frame_step=1)
    s = read_eyediap(tmp_path, frame_step=1, on_error="skip")
    assert len(s) == 2 and s.meta["num_skipped"] == 4  # frames 1 and 2, both eyes


def test_fuzz_regression_utf16_calibration(tmp_path):
    d = write_eyediap_session(tmp_path, frames=2)
    p = d / "rgb_vga_calibration.txt"
    p.write_bytes(p.read_text().encode("utf-16"))
    with pytest.raises(DataError, match=r"rgb_vga_calibration.txt \(row 1\): UTF-16"):
        read_calibration(p)


def test_test_errors_per_session_type(tmp_path):
    """``data.test_breakdown`` (conf/data/eyediap.yaml): the tested model on the SP and on the MP part of
    the held-out person's test sessions, each read and tested like the whole split (Fig. 5.6b's columns)."""
    import torch

    from nodgaze.configs import compose
    from nodgaze.core.results import ResultsWriter
    from nodgaze.core.training import build
    from nodgaze.gaze.tasks import test_breakdown

    for p in (1, 2, 3):
        write_eyediap_session(tmp_path, f"{p}_A_CS_S", frames=6, target_m=(0.0, 0.0, 0.0))
        write_eyediap_session(tmp_path, f"{p}_A_CS_M", frames=9, target_m=(0.05, 0.02, 0.0))
    cfg = compose("train", ["experiment=baseline_eyediap", f"data.root={tmp_path}", "data.source.reader.frame_step=1",
                            "data.fold=0", "data.mix=false", "data.batch_size=8", "trainer.max_epochs=1",
                            "callbacks=none", "logger=none", "~pretrain", f"paths.output_dir={tmp_path / 'run'}"])
    assert dict(cfg.data.test_breakdown) == {"SP": {"sessions": ["SP-CS"]}, "MP": {"sessions": ["MP-CS"]}}
    torch.manual_seed(0)
    dm, model, trainer = build(cfg)
    trainer.fit(model=model, datamodule=dm)
    trainer.test(model=model, datamodule=dm, verbose=False)
    whole = float(trainer.callback_metrics["test/angular_error_deg"])
    m = test_breakdown(cfg, ResultsWriter(tmp_path / "run", tensorboard=False), model, trainer)
    # the held-out person: 2 eyes x 5 labelled SP frames, 2 x 8 MP frames
    assert m["test_SP_num_samples"] == 10 and m["test_MP_num_samples"] == 16
    both = (10 * m["test_SP_angular_error_deg"] + 16 * m["test_MP_angular_error_deg"]) / 26
    assert both == pytest.approx(whole, rel=1e-4)  # the two parts are exactly the whole test split
    assert abs(m["test_SP_angular_error_deg"] - m["test_MP_angular_error_deg"]) > 0.5  # other targets, other errors
