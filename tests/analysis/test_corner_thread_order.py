"""The eye-corner worker thread (analysis.eye_corner_thread) gives every frame's crops the calibration of
the detections asked for up to that frame, however long the detections take (nodgaze.analysis.tasks)."""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest

from nodgaze.analysis.tasks import FrameCollector


class _Calibration:
    def __init__(self):
        self.samples = []

    def add(self, det, K, R, t, lm_head):
        self.samples.append(det)

    def landmarks(self, lm_head):
        return lm_head


def _calibration_sizes(thread: bool, delay_s: float, n: int = 40, every: int = 2, samples: int = 6):
    """For each frame cropped: (frame, detections in the calibration when its crops were cut)."""
    tracker = SimpleNamespace(vertices=np.zeros((5, 3)), fm=SimpleNamespace(landmarks_68=lambda v: np.zeros((68, 3))))
    col = FrameCollector(n, tracker, None, corner_detector=object(), corner_every=every, corner_samples=samples,
                         corner_thread=thread, corner_backlog=64)
    col.corners = _Calibration()
    got, asked = [], []

    def detect(frame, res):
        asked.append(frame.index)
        if frame.index % 3 == 1:
            return None  # some detections find no face: not accepted
        return frame.index

    def job(frame, res, R, t, lm_head):
        if delay_s:
            time.sleep(delay_s * (1 + frame.index % 4))  # in flight when the 6th accepted one is decided
        return detect(frame, res), frame.K, R, t, lm_head, None

    col._detect_corners = detect
    col._detect_job = job
    col._crop = lambda i, *a, **k: got.append((i, len(col.corners.samples)))
    for i in range(n):
        frame = SimpleNamespace(index=i, rgb=np.zeros((8, 8, 3), np.uint8), K=np.eye(3))
        res = SimpleNamespace(timings_ms={}, status="tracked", time_s=i / 15, tracked=True, R_cam_head=np.eye(3),
                              t_cam_head=np.zeros(3), landmarks_2d=None)
        col(i, frame, res)
    col._drain(block=True)
    while col._pending:
        col._drain(block=True)
    if col._pool is not None:
        col._pool.shutdown(wait=True)
    return got, asked


@pytest.mark.parametrize("delay_s", [0.0, 0.004])
def test_crops_get_the_calibration_of_the_loop_whatever_the_detections_take(delay_s):
    ref, ref_asked = _calibration_sizes(thread=False, delay_s=0.0)
    got, asked = _calibration_sizes(thread=True, delay_s=delay_s)
    assert [i for i, _ in ref] == list(range(40))  # every frame cropped once, in order
    assert max(k for _, k in ref) == 6 and ref[-1][1] == 6  # the calibration settled within the recording
    assert asked == ref_asked  # the same detections asked for
    assert got == ref  # and each frame's crops cut with the same detections in the calibration
