"""The analysis's speed paths change no output: the video encoded in a background thread holds the same
frames as one encoded in turn, the frames read ahead come in order with an unreadable one handed over as
its error, and the per-stage CPU profile of the frame loop adds up (docs/analysis.md "Speed")."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from nodgaze.analysis.render import AnnotatedVideo
from nodgaze.analysis.video import read_ahead as _read_ahead


def test_background_encoding_writes_the_same_video(tmp_path, video_frames):
    rng = np.random.default_rng(0)
    K = np.array([[100.0, 0, 80], [0, 100.0, 60], [0, 0, 1]])
    videos = {}
    for bg in (False, True):
        vid = AnnotatedVideo(tmp_path / f"v{bg}.mp4", 15.0, background=bg)
        for i in range(24):
            rgb = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8) if i != 5 else None  # 5: a lost frame
            vid.add(rgb, K, index=i, time_s=i / 15, tracked=False, status="lost" if i == 5 else "no_face")
        vid.close()
        videos[bg] = video_frames(tmp_path / f"v{bg}.mp4")
        rng = np.random.default_rng(0)
    assert len(videos[True]) == len(videos[False]) == 24
    for a, b in zip(videos[False], videos[True]):
        np.testing.assert_array_equal(a, b)
    assert videos[True][0].std() > 20  # the random pictures, not black frames


def test_background_encoding_error_is_raised_at_close(tmp_path):
    vid = AnnotatedVideo(tmp_path / "v.mp4", 15.0)
    vid.add(np.zeros((60, 80, 3), np.uint8), np.eye(3), index=0, time_s=0.0, tracked=False, status="x")

    class Broken:
        def write(self, img):
            raise OSError("disk full")

        def release(self):
            pass

    vid.writer = Broken()
    # the encoder thread may reach the first frame before or after the writer breaks: the error surfaces at
    # the next add() or, at the latest, at close() — never lost (a fresh clone's suite hit the first case)
    with pytest.raises(OSError, match="disk full"):
        vid.add(np.zeros((60, 80, 3), np.uint8), np.eye(3), index=1, time_s=0.1, tracked=False, status="x")
        vid.close()


@pytest.mark.parametrize("ahead", [0, 2])
def test_read_ahead_keeps_order_and_hands_over_errors(ahead):
    class Frames:
        def __getitem__(self, i):
            if i == 6:
                raise ValueError("unreadable")
            return i * 10

    got = list(_read_ahead(Frames(), range(0, 12, 2), ahead))
    assert got[:3] == [0, 20, 40] and got[4:] == [80, 100]
    assert isinstance(got[3], ValueError)


def test_the_bench_pingpong_recording_plays_forward_and_back(tmp_path):
    """benchmarks/bench_analysis.py's longer recording: the source's frames forward, back, forward (linked),
    its truth pose re-indexed to the new frame numbers."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    from bench_analysis import pingpong

    src = tmp_path / "src"
    for sub in ("rgb", "depth"):
        (src / sub).mkdir(parents=True)
        for i in range(4):
            (src / sub / f"{i:06d}.png").write_text(f"{sub}{i}")
    (src / "intrinsics.yaml").write_text("fx: 1\nfps: 10.0\n")
    (src / "src.pose.csv").write_text("frame,time_s,tracked,r\n" + "".join(f"{i},{i / 10},1,{i}.5\n" for i in range(4)))
    out = pingpong(src, tmp_path / "long", 9)
    got = [(out / "rgb" / f"{i:06d}.png").read_text() for i in range(9)]
    assert got == [f"rgb{k}" for k in (0, 1, 2, 3, 2, 1, 0, 1, 2)]
    assert (out / "depth" / "000004.png").read_text() == "depth2"
    rows = (out / "long.pose.csv").read_text().splitlines()
    assert rows[0] == "frame,time_s,tracked,r" and len(rows) == 10
    assert rows[5] == "4,0.400000,1,2.5" and rows[9] == "8,0.800000,1,2.5"


def test_the_channel_swap_is_the_numpy_flip():
    """The readers' and the videos' RGB <-> BGR swap (cv2.cvtColor, not a strided numpy copy): the same pixels,
    a new array; other dtypes through the numpy copy."""
    from nodgaze.headpose.outputs import rgb_to_bgr

    img = np.random.default_rng(1).integers(0, 256, (48, 64, 3), dtype=np.uint8)
    out = rgb_to_bgr(img)
    np.testing.assert_array_equal(out, img[:, :, ::-1])
    assert out.flags.c_contiguous and not np.shares_memory(out, img)
    np.testing.assert_array_equal(cv2.cvtColor(img, cv2.COLOR_BGR2RGB), img[:, :, ::-1])
    f = img.astype(np.float32)
    np.testing.assert_array_equal(rgb_to_bgr(f), f[:, :, ::-1])
