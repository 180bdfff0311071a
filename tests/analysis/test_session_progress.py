"""A session's progress (one bar per participant, fed by the participants' progress files) and the frame loop's
eye-corner detection in the tracked box (docs/analysis.md "Speed")."""

import json
import time

from nodgaze.analysis.session import PROGRESS_FILE, _with_progress_bars
from nodgaze.analysis.tasks import _Progress


def test_participant_progress_files_feed_one_bar_each(tmp_path, capsys):
    files = [(f"p{k}", tmp_path / f"p{k}" / PROGRESS_FILE) for k in (1, 2)]
    for _, f in files:
        f.parent.mkdir()

    def run():  # two "participants" writing their progress as the frame loop does
        bars = [_Progress(50, name, True, log_every=10, progress_file=f) for name, f in files]
        for i in range(50):
            for b in bars:
                b(i, None, None)
            time.sleep(0.004)
        return ["done"]

    assert _with_progress_bars(run, files, poll_s=0.05) == ["done"]
    for _, f in files:
        assert json.loads(f.read_text())["done"] == 50
    out = capsys.readouterr().out
    assert "analyse p1" in out and "analyse p2" in out and "50/50" in out


def test_eye_corners_in_the_tracked_box_skip_the_face_search():
    """analysis.eye_corner_box=tracked: the first detection is a full one (dlib's face search), which places
    dlib's face box relative to the tracked landmarks' box; later ones run the shape predictor alone in the
    box placed that way (moving with the tracked face) and the face detector is not called; detect: the face
    search every time; off the image: the face search."""
    import numpy as np
    from types import SimpleNamespace

    from nodgaze.analysis.tasks import FrameCollector

    class Det:
        last_box = None

        def __init__(self):
            self.calls = []

        def detect(self, frame):
            self.calls.append("detect")
            self.last_box = (240, 160, 400, 360)  # 10 px left/right, 20 px above/below the tracked box
            return np.zeros((68, 2))

        def landmarks_in_box(self, frame, box):
            self.calls.append(("box", tuple(round(float(v)) for v in box)))
            return np.zeros((68, 2))

    frame = SimpleNamespace(rgb=np.zeros((480, 640, 3), np.uint8))
    lm = np.stack(np.meshgrid(np.linspace(250, 390, 17), np.linspace(180, 340, 4)), -1).reshape(-1, 2)[:68]
    lm[:17] = np.nan  # the 3DMM has no jaw-contour vertices
    res = SimpleNamespace(landmarks_2d=lm)
    moved = SimpleNamespace(landmarks_2d=lm + [20, 0])
    d = Det()
    col = FrameCollector(1, None, None, corner_detector=d, corner_box="tracked")
    for r in (res, res, moved):
        col._detect_corners(frame, r)
    assert d.calls == ["detect", ("box", (240, 160, 400, 360)), ("box", (260, 160, 420, 360))]
    d = Det()
    col = FrameCollector(1, None, None, corner_detector=d, corner_box="detect")
    col._detect_corners(frame, res), col._detect_corners(frame, res)
    assert d.calls == ["detect", "detect"]
    d = Det()  # the placed box leaves the image: the full detection
    col = FrameCollector(1, None, None, corner_detector=d, corner_box="tracked")
    col._detect_corners(frame, res)
    col._detect_corners(frame, SimpleNamespace(landmarks_2d=lm + [250, 0]))
    assert d.calls == ["detect", "detect"]
