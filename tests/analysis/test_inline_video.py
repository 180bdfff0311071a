"""The annotated video written during the frame loop (analysis.video_mode=inline, the default; docs/analysis.md
"The video during the frame loop") is the after-the-loop pass's video, frame for frame; a full buffer, a
failing inline path and a failing encoder keep the timeline (and, where possible, the video)."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from test_analyze import CONV, FAST, _analyze  # the one compose-and-run helper of the analysis tests

from nodgaze.analysis import render, video

# a 16-crop gaze batch: on the 100-frame test conversation frames are drawn during the loop (with the default
# 256 crops the first batch would only be full after the loop)
BASE = CONV + FAST + ["analysis.gaze_batch=16"]
NAME = "conversation_analysis.mp4"


@pytest.fixture(scope="module")
def runs(tmp_path_factory, shared_dir):
    out = tmp_path_factory.mktemp("inline")
    return {mode: (out / mode, _analyze(BASE + [f"analysis.video_mode={mode}"], out / mode)) for mode in ("inline", "after")}


def test_the_inline_video_is_the_after_pass_video(runs, video_frames):
    (ri, mi), (ra, ma) = runs["inline"], runs["after"]
    assert mi["video_mode"] == "inline" and ma["video_mode"] == "after"
    assert mi["video_label_mismatch_frames"] == 0
    for name in ("timeline.json", "conversation.gestures.csv", "conversation.online.gestures.csv", "conversation.gaze.csv"):
        assert (ri / name).read_text() == (ra / name).read_text(), name
    # frames drawn during the loop, events among them (the labels decided while the poses arrived)
    k = mi["video_inline_frames"]
    assert k >= 30 and 0 < mi["video_max_lag_frames"] < 70  # when the corner thread's detections come in varies
    events = json.loads((ri / "timeline.json").read_text())["events"]
    assert any(e["start_frame"] < k for e in events)
    a, b = video_frames(ri / NAME), video_frames(ra / NAME)
    assert len(a) == len(b) == mi["frames"] == 100
    for i, (x, y) in enumerate(zip(a, b)):
        np.testing.assert_array_equal(x, y, err_msg=f"frame {i}")
    np.testing.assert_array_equal(cv2.imread(str(ri / "analysis_frame.png")), cv2.imread(str(ra / "analysis_frame.png")))
    # no second decode: the inline run's video work after the loop is the frames still waiting
    assert mi["video_cpu_ms_per_frame"] < ma["video_cpu_ms_per_frame"]
    assert mi["cpu_ms_per_frame/video"] > 0 and ma["cpu_ms_per_frame/video"] == 0


@pytest.mark.slow  # a third 100-frame analysis (~30 s at load 12)
def test_a_full_buffer_writes_the_rest_after_the_loop(runs, tmp_path, video_frames):
    ra, _ = runs["after"]
    m = _analyze(BASE + ["analysis.video_buffer_mb=2"], tmp_path)  # ~2 frames of 640x480 wait at most
    assert m["video_mode"].startswith("inline until frame ") and m["video_mode"].endswith(", then after")
    assert m["video_buffer_peak_mb"] <= 2 + 1
    a, b = video_frames(tmp_path / NAME), video_frames(ra / NAME)
    assert len(a) == len(b) == 100
    for i, (x, y) in enumerate(zip(a, b)):
        np.testing.assert_array_equal(x, y, err_msg=f"frame {i}")


SHORT = CONV + FAST + ["analysis.max_frames=30"]


@pytest.mark.slow  # one more analysis; the fallback's drawing is the after pass's, tested above
def test_a_failing_inline_path_writes_the_video_after_the_loop(tmp_path, monkeypatch, shared_dir, video_frames):
    def broken(self):
        raise RuntimeError("a bug in the label stream")

    monkeypatch.setattr(video.InlineVideo, "_feed", broken)
    m = _analyze(SHORT, tmp_path)
    assert m["video_mode"] == "after (inline failed)" and m["video_frames"] == 30 and m["timeline_complete"]
    assert len(video_frames(tmp_path / NAME)) == 30


def test_a_failing_encoder_keeps_the_timeline(tmp_path, monkeypatch, shared_dir):
    def full_disk(self, img):
        raise OSError("disk full")

    monkeypatch.setattr(render.AnnotatedVideo, "_write", full_disk)
    m = _analyze(SHORT, tmp_path)
    assert "disk full" in m["video_error"] and m["timeline_complete"] and m["frames"] == 30
    tl = json.loads((tmp_path / "timeline.json").read_text())
    assert tl["complete"] and len(tl["frames"]) == 30 and (tmp_path / "conversation.pose.csv").exists()
