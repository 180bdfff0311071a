"""Generic RGB-D folder reader (nodgaze.headpose.io.rgbd_folder): layout, registration, bad input."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.posedata.pose_csv import write_pose_csv
from nodgaze.geometry import FRONTAL_R
from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder, read_segments, write_rgbd_frame, write_segments
from nodgaze.headpose.types import Segment

INTR = "fx: 100.0\nfy: 100.0\ncx: 31.5\ncy: 23.5\nwidth: 64\nheight: 48\nfps: 15\n"


def _make(tmp_path: Path, n: int = 4, intr: str = INTR) -> Path:
    d = tmp_path / "seq"
    d.mkdir(parents=True)
    (d / "intrinsics.yaml").write_text(intr)
    for i in range(n):
        rgb = np.full((48, 64, 3), 10 * i, np.uint8)
        rgb[..., 0] = 200
        depth = np.full((48, 64), 1000.0 + i)
        depth[0, 0] = 0
        write_rgbd_frame(d, f"{i:04d}", rgb, depth)
    return d


def test_reads_layout_with_gt_segments_landmarks(tmp_path):
    d = _make(tmp_path)
    R = np.repeat(FRONTAL_R[None], 4, 0)
    t = np.array([[0, 0, 900.0]] * 4)
    write_pose_csv(d / "seq.pose.csv", frame=np.arange(4), tracked=np.array([1, 1, 0, 1], bool),
                   R=np.where(np.array([1, 1, 0, 1], bool)[:, None, None], R, np.nan), t=t)
    write_segments(d / "segments.csv", [Segment(1, 2, "occlusion"), (3, 3, "speaking")])
    lm = np.random.default_rng(0).uniform(0, 60, (4, 68, 2)).astype(np.float32)
    np.save(d / "landmarks_2d.npy", lm)
    seq = read_rgbd_folder(d)
    assert len(seq) == 4 and seq.fps == 15 and seq.name == "seq"
    f = seq.frames[2]
    assert f.rgb.shape == (48, 64, 3) and f.rgb[0, 0, 0] == 200  # RGB order kept
    assert f.depth.dtype == np.float32 and f.depth[5, 5] == 1002 and f.depth[0, 0] == 0
    assert f.K[0, 2] == 31.5 and f.time_s == pytest.approx(2 / 15)
    assert np.allclose(f.landmarks_2d, lm[2])
    assert np.allclose(seq.gt_R[0], FRONTAL_R) and np.isnan(seq.gt_R[2]).all()
    assert seq.in_segment("occlusion").tolist() == [False, True, True, False]
    assert [s.label for s in read_segments(d / "segments.csv")] == ["occlusion", "speaking"]


def test_unregistered_depth_is_registered(tmp_path):
    intr = INTR + ("depth_registered: false\n"
                   "depth_intrinsics: {fx: 100.0, fy: 100.0, cx: 31.5, cy: 23.5, width: 64, height: 48}\n"
                   "depth_to_rgb: {R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], t: [20.0, 0, 0]}\n")
    d = _make(tmp_path, 1, intr)
    f = read_rgbd_folder(d).frames[0]
    # a 20 mm shift at 1 m with f = 100 px moves the image by 2 px: the left 2 columns get nothing
    assert np.all(f.depth[:, :2] == 0) and np.all(f.depth[5:, 10:60] == 1000)


@pytest.mark.parametrize("intr,match", [
    ("fx: .nan\nfy: 1\ncx: 1\ncy: 1\nwidth: 64\nheight: 48\n", "'fx' must be positive and finite"),
    ("fy: 1\ncx: 1\ncy: 1\nwidth: 64\nheight: 48\n", "missing key 'fx'"),
    (INTR + "depth_registered: false\n", "depth_intrinsics and depth_to_rgb"),
    ("[1, 2]\n", "expected a mapping"),
])
def test_bad_intrinsics(tmp_path, intr, match):
    d = _make(tmp_path, 1, intr)
    with pytest.raises(DataError, match=match):
        read_rgbd_folder(d)


def test_bad_frames_are_lost_not_fatal(tmp_path):
    d = _make(tmp_path, 3)
    cv2.imwrite(str(d / "depth" / "0001.png"), np.zeros((48, 64), np.uint8))  # 8-bit depth
    (d / "rgb" / "0002.png").write_bytes(b"not a png")
    seq = read_rgbd_folder(d)
    assert seq.frames[0].depth.max() > 0
    assert seq.frames[1].source.startswith("bad_frame:") and "16-bit" in seq.frames[1].source
    assert seq.frames[2].source.startswith("bad_frame:") and not seq.frames[2].depth.any()
    with pytest.raises(DataError, match="16-bit"):
        read_rgbd_folder(d, on_error="raise").frames[1]


def test_folder_level_errors(tmp_path):
    with pytest.raises(DataError, match="not found"):
        read_rgbd_folder(tmp_path / "none")
    d = _make(tmp_path, 2)
    (d / "depth" / "0001.png").unlink()
    with pytest.raises(DataError, match="without a depth PNG"):
        read_rgbd_folder(d)
    d2 = _make(tmp_path / "b", 1)
    (d2 / "segments.csv").write_text("start_frame,end_frame,label\n5,2,occlusion\n")
    with pytest.raises(DataError, match=r"row 2"):
        read_rgbd_folder(d2)
    (d2 / "segments.csv").unlink()
    np.save(d2 / "landmarks_2d.npy", np.zeros((1, 5, 2)))
    with pytest.raises(DataError, match="landmarks"):
        read_rgbd_folder(d2)


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_rgbd_folder.py)

@pytest.mark.parametrize("intr,match", [
    ("fx: " + "9" * 5000 + "\n", "not valid YAML"),  # was a raw ValueError (int max str digits)
    (INTR.replace("width: 64", "width: +.5"), "whole pixels"),  # was read as width 0
    (INTR.replace("width: 64", "width: 1e12"), "at most"),  # a lost frame then allocated 1e12 x 48 x 3
    (INTR + "depth_registered: false\ndepth_intrinsics: {fx: 1, fy: 1, cx: 1, cy: 1, width: 64, height: 48}\n"
     "depth_to_rgb: {R: [[1, 5, 0], [0, 1, 0], [0, 0, 1]], t: [0, 0, 0]}\n", "must be a finite rotation"),  # shear
    ("fx: \xe9\n".encode("latin-1"), r"row 1\): not UTF-8 text: byte 4"),  # was UnicodeDecodeError
])
def test_fuzz_regression_bad_intrinsics(tmp_path, intr, match):
    d = _make(tmp_path, 1)
    p = d / "intrinsics.yaml"
    p.write_bytes(intr if isinstance(intr, bytes) else intr.encode())
    with pytest.raises(DataError, match=match):
        read_rgbd_folder(d)


def test_fuzz_regression_segments_and_landmarks_bytes(tmp_path):
    d = _make(tmp_path, 2)
    (d / "segments.csv").write_bytes("start_frame,end_frame,label\n0,1,occlusion\n".encode("utf-16"))
    with pytest.raises(DataError, match=r"segments.csv \(row 1\): UTF-16"):  # was UnicodeDecodeError
        read_rgbd_folder(d)
    (d / "segments.csv").unlink()
    np.save(d / "landmarks_2d.npy", np.zeros((2, 68, 2)))
    good = (d / "landmarks_2d.npy").read_bytes()
    # EOFError; tokenize.TokenError from a broken header; OverflowError from mmap for a negative shape
    for data in (b"", good.replace(b"}", b"(", 1), good.replace(b"(2, 68, 2), }" + b" " * 10, b"(-2147483648, 68, 2), }", 1)):
        (d / "landmarks_2d.npy").write_bytes(data)
        with pytest.raises(DataError, match="landmarks_2d.npy: not a readable .npy"):
            read_rgbd_folder(d)


def test_fuzz_regression_frame_header_past_opencv_limit_is_lost(tmp_path):
    """A BMP announcing 2^31-1 x 2^31-1 pixels made cv2.imread raise cv2.error inside the frame loader."""
    import struct

    d = _make(tmp_path, 1)
    ok, bmp = cv2.imencode(".bmp", np.zeros((48, 64, 3), np.uint8))
    bmp = bmp.tobytes()
    (d / "rgb" / "0000.png").write_bytes(bmp[:18] + struct.pack("<ii", 2**31 - 1, 2**31 - 1) + bmp[26:])
    f = read_rgbd_folder(d).frames[0]
    assert f.source.startswith("bad_frame:") and "0000.png" in f.source and f.rgb.shape == (48, 64, 3)
    with pytest.raises(DataError, match="0000.png"):
        read_rgbd_folder(d, on_error="raise").frames[0]


def test_rgb_frame_is_the_frames_image_without_its_depth(tmp_path):
    """``FolderFrames.rgb_frame`` (the analysis's video pass): the frame's pixels and K, no depth decoded; an
    unreadable image is a DataError."""
    seq = read_rgbd_folder(_make(tmp_path))
    rgb, K = seq.frames.rgb_frame(2)
    assert np.array_equal(rgb, seq.frames[2].rgb) and np.array_equal(K, seq.frames[2].K)
    (tmp_path / "seq" / "rgb" / f"{seq.frames.stems[2]}.png").write_bytes(b"not a png")
    with pytest.raises(DataError, match="unreadable RGB image"):
        seq.frames.rgb_frame(2)
