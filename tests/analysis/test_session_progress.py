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
    """analysis.eye_corner_box=tracked: on a tracked frame the shape predictor runs in the box of the tracked
    model's projected landmarks and the face detector is not called; detect: the face search as before."""
    import numpy as np
    from types import SimpleNamespace

    from nodgaze.analysis.tasks import FrameCollector

    class Det:
        def __init__(self):
            self.calls = []

        def detect(self, frame):
            self.calls.append("detect")
            return np.zeros((68, 2))

        def landmarks_in_box(self, frame, box):
            self.calls.append(("box", tuple(round(float(v)) for v in box)))
            return np.zeros((68, 2))

    frame = SimpleNamespace(rgb=np.zeros((480, 640, 3), np.uint8))
    lm = np.stack(np.meshgrid(np.linspace(250, 390, 17), np.linspace(180, 330, 4)), -1).reshape(-1, 2)[:68]
    res = SimpleNamespace(landmarks_2d=lm)
    for box, want in (("tracked", ("box", (250, 180, 390, 330))), ("detect", "detect")):
        d = Det()
        col = FrameCollector(1, None, None, corner_detector=d, corner_box=box)
        col._detect_corners(frame, res)
        assert d.calls == [want]
    d = Det()  # no usable tracked landmarks (off the image): the full detection
    FrameCollector(1, None, None, corner_detector=d, corner_box="tracked")._detect_corners(
        frame, SimpleNamespace(landmarks_2d=lm + [400, 0]))
    assert d.calls == ["detect"]
