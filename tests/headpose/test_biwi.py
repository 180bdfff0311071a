"""BIWI reader (nodgaze.headpose.io.biwi) on the real fixture frame and on broken copies of it."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.geometry import FRONTAL_R, relative_rotation_angle_deg
from nodgaze.headpose.io.biwi import (BIWI_TO_SFM, link_repeated_frame, read_biwi_depth, read_biwi_frame,
                                      read_biwi_pose, read_biwi_sequence, read_calibration)


@pytest.fixture(scope="module")
def seq_dir(shared_dir) -> Path:
    return shared_dir / "fixtures" / "biwi" / "hpdb" / "01"


def test_depth_decodes_exactly(seq_dir):
    path = seq_dir / "frame_00003_depth.bin"
    assert path.stat().st_size == 116_280
    depth, runs = read_biwi_depth(path, return_runs=True)
    assert depth.shape == (480, 640) and depth.dtype == np.float32
    assert runs == 450
    valid = depth[depth > 0]
    assert valid.min() == 782 and valid.max() == 997
    assert abs(np.mean(depth > 0) - 0.183) < 0.0005


def test_calibration_values(seq_dir):
    d = read_calibration(seq_dir / "depth.cal")
    r = read_calibration(seq_dir / "rgb.cal")
    assert d.K[0, 0] == pytest.approx(575.816) and d.K[1, 2] == pytest.approx(240)
    assert r.K[0, 0] == pytest.approx(517.679) and r.K[1, 2] == pytest.approx(240.5)
    assert np.allclose(d.R, np.eye(3)) and np.allclose(d.t, 0)
    assert r.t == pytest.approx([-24.0198, 5.8896, -13.2308])
    assert (r.width, r.height) == (640, 480)


def test_registration_puts_nose_depth_under_dlib_nose_tip(seq_dir):
    frame, gt_R, gt_t = read_biwi_frame(seq_dir, 3)
    assert frame.rgb.shape == (480, 640, 3) and frame.depth.shape == (480, 640)
    assert np.allclose(frame.K, read_calibration(seq_dir / "rgb.cal").K)
    # dlib's nose tip (fixtures/README.md) is at (341, 272): the registered depth there is the face's
    # nearest region (the nose), i.e. within a few mm of the minimum depth of the face patch around it
    u, v = 341, 272
    win = frame.depth[v - 3:v + 4, u - 3:u + 4]
    assert np.all(win > 0)
    face = frame.depth[226:316, 295:385]
    nose_z = np.median(win)
    assert nose_z - face[face > 0].min() < 6.0
    # the nose is the local minimum: 20 px to either side the surface is farther away
    for du in (-20, 20):
        assert np.median(frame.depth[v - 2:v + 3, u + du - 2:u + du + 3]) > nose_z + 5
    # back-projecting the nose pixel lands near the GT head centre's x/y (the head centre lies ~10 cm behind)
    K = frame.K
    X = np.array([(u - K[0, 2]) / K[0, 0] * nose_z, (v - K[1, 2]) / K[1, 1] * nose_z, nose_z])
    assert np.linalg.norm(X[:2] - gt_t[:2]) < 45 and 40 < gt_t[2] - X[2] < 140


def test_ground_truth_in_sfm_frame(seq_dir):
    frame, gt_R, gt_t = read_biwi_frame(seq_dir, 3)
    R_biwi, T_biwi = read_biwi_pose(seq_dir / "frame_00003_pose.txt")
    rgb = read_calibration(seq_dir / "rgb.cal")
    assert np.allclose(gt_R, rgb.R @ R_biwi @ BIWI_TO_SFM)
    assert np.allclose(gt_t, rgb.R @ T_biwi + rgb.t)
    assert np.allclose(gt_R.T @ gt_R, np.eye(3), atol=1e-5)
    # a near-frontal subject: within ~15 deg of the frontal pose diag(1, -1, -1)
    assert relative_rotation_angle_deg(gt_R, FRONTAL_R) < 15


def test_sequence_lazy_and_bad_frames(seq_dir, tmp_path):
    seq = read_biwi_sequence(seq_dir)
    assert len(seq) == 1 and seq.gt_R.shape == (1, 3, 3) and seq.name == "biwi_01"
    assert seq.frames[0].depth.max() > 0
    # truncated depth.bin -> DataError naming file and byte; in a sequence: a lost (empty) frame
    bad = tmp_path / "01"
    shutil.copytree(seq_dir, bad)
    (bad / "frame_00003_depth.bin").chmod(0o644)
    data = (seq_dir / "frame_00003_depth.bin").read_bytes()
    (bad / "frame_00003_depth.bin").write_bytes(data[:50_000])
    with pytest.raises(DataError, match=r"frame_00003_depth.bin.*truncated at byte \d+"):
        read_biwi_frame(bad, 3)
    s = read_biwi_sequence(bad)
    f = s.frames[0]
    assert f.source.startswith("bad_frame:") and not np.any(f.depth)
    with pytest.raises(DataError):
        read_biwi_sequence(bad, on_error="raise").frames[0]


@pytest.mark.parametrize("content,match", [
    (b"", "truncated"),
    (b"\x80\x02\x00\x00", "truncated"),
    (np.array([640, 480, 10, 5], "<i4").tobytes(), "truncated at byte 16"),
    (np.array([640, 480, 307199, 5], "<i4").tobytes(), "bad run at byte 8"),
    (np.array([-1, 480], "<i4").tobytes(), "implausible size"),
    (np.array([10000, 10000, 0, 1], "<i4").tobytes(), "implausible size 10000x10000"),
    (np.array([640, 480, 0, 0], "<i4").tobytes(), "an empty run"),
])
def test_depth_bad_bytes(tmp_path, content, match):
    p = tmp_path / "frame_00001_depth.bin"
    p.write_bytes(content)
    with pytest.raises(DataError, match=match):
        read_biwi_depth(p)


def test_missing_depth_and_nan_calibration(seq_dir, tmp_path):
    with pytest.raises(DataError, match="not found"):
        read_biwi_depth(tmp_path / "nope_depth.bin")
    bad = tmp_path / "01"
    shutil.copytree(seq_dir, bad)
    (bad / "rgb.cal").chmod(0o644)
    lines = (seq_dir / "rgb.cal").read_text().splitlines()
    lines[0] = "nan 0 320"
    (bad / "rgb.cal").write_text("\n".join(lines) + "\n")
    with pytest.raises(DataError, match=r"rgb.cal \(row 1\).*NaN"):
        read_biwi_sequence(bad)
    with pytest.raises(DataError, match=r"rgb.cal"):
        read_biwi_frame(bad, 3)


def test_all_zero_depth_frame_is_lost_not_a_crash(seq_dir, tmp_path):
    """An all-zero depth frame reads fine (zeros) and the tracker reports it lost (bad_frame)."""
    from nodgaze.headpose.tracker import _check_frame

    bad = tmp_path / "01"
    shutil.copytree(seq_dir, bad)
    p = bad / "frame_00003_depth.bin"
    p.chmod(0o644)
    p.write_bytes(np.array([640, 480, 640 * 480, 0], "<i4").tobytes())
    frame, _, _ = read_biwi_frame(bad, 3)
    assert not np.any(frame.depth)
    problem, _ = _check_frame(frame)
    assert "no valid pixel" in problem


def test_huge_header_is_refused_before_any_allocation(tmp_path, monkeypatch):
    """Regression: a 10000x10000 header used to allocate 400 MB before any other check."""
    p = tmp_path / "frame_00001_depth.bin"
    p.write_bytes(np.array([4000, 1000, 0, 4_000_000], "<i4").tobytes())  # within the pixel cap, truncated
    zeros = np.zeros
    calls = []
    monkeypatch.setattr(np, "zeros", lambda *a, **k: calls.append(a) or zeros(*a, **k))
    with pytest.raises(DataError, match="truncated at byte 16: 4000000 depth values announced"):
        read_biwi_depth(p)
    assert calls == []  # the run table was checked first
    with pytest.raises(DataError, match=r"header size 4000x1000 \(byte 0\) differs from the calibration's 640x480"):
        read_biwi_depth(p, expected_hw=(480, 640))


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_biwi.py)

def _copy_seq(seq_dir, tmp_path):
    bad = tmp_path / "01"
    shutil.copytree(seq_dir, bad)
    for p in bad.iterdir():
        p.chmod(0o644)
    return bad


def test_fuzz_regression_latin1_calibration_is_a_data_error_with_byte_and_row(seq_dir, tmp_path):
    """Was a raw UnicodeDecodeError from Path.read_text."""
    bad = _copy_seq(seq_dir, tmp_path)
    data = (seq_dir / "rgb.cal").read_bytes()
    (bad / "rgb.cal").write_bytes(data.replace(b"0 0 1", b"0 0 1\xe9", 1))
    with pytest.raises(DataError, match=r"rgb.cal \(row 3\): not UTF-8 text: byte \d+ is 0xe9"):
        read_calibration(bad / "rgb.cal")
    (bad / "frame_00003_pose.txt").write_bytes((seq_dir / "frame_00003_pose.txt").read_text().encode("utf-16"))
    with pytest.raises(DataError, match=r"frame_00003_pose.txt \(row 1\): UTF-16"):
        read_biwi_pose(bad / "frame_00003_pose.txt")


def test_fuzz_regression_a_shear_with_det_1_is_not_a_rotation(seq_dir, tmp_path):
    """det(R) = 1 passed a shear [[1, 99999, 0], [0, 1, 0], [0, 0, 1]] as a rotation."""
    bad = _copy_seq(seq_dir, tmp_path)
    lines = (seq_dir / "frame_00003_pose.txt").read_text().splitlines()
    lines[:3] = ["1 99999 0", "0 1 0", "0 0 1"]
    (bad / "frame_00003_pose.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(DataError, match=r"pose.txt \(row 1\): R is not a rotation \(orthonormal"):
        read_biwi_pose(bad / "frame_00003_pose.txt")
    cal = (seq_dir / "depth.cal").read_text().replace("1 0 0 \n0 1 0", "1 99999 0 \n0 1 0")
    (bad / "depth.cal").write_text(cal)
    with pytest.raises(DataError, match=r"depth.cal \(row 7\): R is not a rotation"):
        read_calibration(bad / "depth.cal")


def test_fuzz_regression_rgb_header_past_opencv_limit_is_a_lost_frame(seq_dir, tmp_path):
    """A PNG whose IHDR announces 65535x65535 made cv2.imread raise cv2.error (not return None)."""
    import struct
    import zlib

    bad = _copy_seq(seq_dir, tmp_path)
    png = (seq_dir / "frame_00003_rgb.png").read_bytes()
    ihdr = struct.pack(">II", 65535, 65535) + png[24:29]
    png = png[:8] + struct.pack(">I", 13) + b"IHDR" + ihdr + struct.pack(">I", zlib.crc32(b"IHDR" + ihdr)) + png[33:]
    (bad / "frame_00003_rgb.png").write_bytes(png)
    with pytest.raises(DataError, match=r"frame_00003_rgb.png: not a readable image"):
        read_biwi_frame(bad, 3)
    assert read_biwi_sequence(bad).frames[0].source.startswith("bad_frame:")


def test_link_repeated_frame_is_a_readable_sequence_of_n_frames(seq_dir, tmp_path):
    """The long recording of the memory soak test and benchmark: one real frame linked n times reads back
    through the BIWI reader as n frames, each with the fixture frame's depth and pose."""
    out = link_repeated_frame(seq_dir, tmp_path / "long" / "01", 7)
    assert out == tmp_path / "long" / "01" and all(p.is_symlink() for p in out.iterdir())
    seq = read_biwi_sequence(out)
    assert len(seq.frames) == 7 and seq.gt_R.shape == (7, 3, 3) and np.isfinite(seq.gt_R).all()
    ref = read_biwi_frame(seq_dir, 3)[0]
    for i in (0, 6):
        f = seq.frames[i]
        assert f.index == i and f.depth.shape == (480, 640) and (f.depth > 0).sum() > 10_000
        assert np.array_equal(f.depth, ref.depth) and np.array_equal(f.rgb, ref.rgb)
    assert np.allclose(seq.gt_R[0], seq.gt_R[6])
    with pytest.raises(DataError, match="not empty"):
        link_repeated_frame(seq_dir, out, 3)
    with pytest.raises(DataError, match="frame_00009_rgb.png"):
        link_repeated_frame(seq_dir, tmp_path / "other", 3, frame_number=9)


def test_rgb_frame_is_the_frames_image_without_its_depth(seq_dir, tmp_path):
    """The analysis's video pass reads the RGB image and K only (``BiwiFrames.rgb_frame``): the same pixels
    and K as the whole frame; an unreadable image is a DataError (drawn as a lost frame)."""
    seq = read_biwi_sequence(link_repeated_frame(seq_dir, tmp_path / "long" / "01", 2))
    rgb, K = seq.frames.rgb_frame(1)
    f = seq.frames[1]
    assert np.array_equal(rgb, f.rgb) and np.array_equal(K, f.K)
    (tmp_path / "long" / "01" / "frame_00001_rgb.png").unlink()
    with pytest.raises(DataError, match="frame_00001_rgb.png"):
        seq.frames.rgb_frame(1)
