"""Head pose from RGB alone (a video file): dlib's 68 landmarks + a rigid fit of the SFM 3DMM's mean
landmarks by perspective-n-point (docs/analysis.md).

**Less accurate than HeadFusion** (thesis §3.2 makes the case: without depth the distance, and with it
the scale, is ambiguous, and 2D landmark noise becomes rotation noise, most of all in pitch): the 49
landmarks the SFM defines (:attr:`FaceModel.landmark_ibug`) are fitted with OpenCV's ``solvePnP``
(SQPnP, then Levenberg-Marquardt refinement from the previous frame's pose when it was tracked), a mean
face shape (no identity fit), and the camera intrinsics of ``analysis.camera`` (default: focal length =
image width). A frame is lost when dlib finds no face, the fit fails, the face is behind the camera or
the landmark reprojection RMS exceeds ``max_rms_px``.

:class:`RGBPoseTracker` has the parts of :class:`~nodgaze.headpose.tracker.HeadFusionTracker`'s interface
the analysis uses (``run(sequence, observers)``, ``fm``, ``vertices``, ``mesh()``, ``close()``), so the
analysis runs one frame loop for both.
"""

from __future__ import annotations

import time

import numpy as np

from nodgaze.headpose.tracker import TrackResult
from nodgaze.headpose.types import FrameResult, RGBDSequence

__all__ = ["RGBPoseTracker"]


class RGBPoseTracker:
    """dlib landmarks + SFM-mean PnP per frame (module docstring)."""

    def __init__(self, face_model, detector, max_rms_px: float = 8.0):
        self.fm = face_model
        self.vertices = face_model.mean.reshape(-1, 3) if face_model.mean.ndim == 1 else face_model.mean
        self.detector = detector
        self.max_rms_px = float(max_rms_px)
        lm = face_model.landmarks_68(self.vertices)
        self.ibug = np.flatnonzero(np.isfinite(lm).all(1))
        self.model_points = lm[self.ibug]
        self._prev = None

    def describe(self) -> str:
        return f"rgb_pnp[{getattr(self.detector, 'describe', lambda: type(self.detector).__name__)()}]"

    def process(self, frame) -> FrameResult:
        import cv2

        t0 = time.perf_counter()
        nan = FrameResult(frame.index, frame.time_s, False, np.full((3, 3), np.nan), np.full(3, np.nan))
        if str(frame.source).startswith("bad_frame"):
            self._prev = None
            nan.status = frame.source
            return nan
        lm2 = self.detector.detect(frame)
        timings = {"detection": 1e3 * (time.perf_counter() - t0)}
        nan.timings_ms = timings
        if lm2 is None:
            self._prev, nan.status = None, "no_face"
            return nan
        img = np.asarray(lm2, np.float64)[self.ibug]
        ok_pts = np.isfinite(img).all(1)
        K = np.asarray(frame.K, np.float64)
        obj, im = self.model_points[ok_pts], img[ok_pts]
        ok, rvec, tvec = cv2.solvePnP(obj, im, K, None, flags=cv2.SOLVEPNP_SQPNP)
        if ok and self._prev is not None:  # refine from the previous pose (temporal continuity)
            ok2, r2, t2 = cv2.solvePnP(obj, im, K, None, rvec=self._prev[0].copy(), tvec=self._prev[1].copy(),
                                       useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE)
            if ok2:
                rvec, tvec = r2, t2
        if not ok:
            self._prev, nan.status = None, "lost"
            return nan
        rvec, tvec = cv2.solvePnPRefineLM(obj, im, K, None, rvec, tvec)
        proj, _ = cv2.projectPoints(obj, rvec, tvec, K, None)
        rms = float(np.sqrt(np.mean(np.sum((proj[:, 0] - im) ** 2, 1))))
        R = cv2.Rodrigues(rvec)[0]
        t = tvec.ravel()
        timings["pnp"] = 1e3 * (time.perf_counter() - t0) - timings["detection"]
        if t[2] <= 0 or rms > self.max_rms_px:
            self._prev, nan.status = None, "lost"
            return nan
        self._prev = (rvec, tvec)
        lm_all = self.fm.landmarks_68(self.vertices) @ R.T + t
        lm_proj = lm_all[:, :2] / lm_all[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]
        return FrameResult(frame.index, frame.time_s, True, R, t, landmarks_2d=lm_proj, timings_ms=timings,
                           status="tracked")

    def run(self, sequence: RGBDSequence, observers=(), keep_frames: bool = True) -> TrackResult:
        """The frame loop of :meth:`HeadFusionTracker.run`: an unreadable or failing frame is lost, never fatal
        (``keep_frames=False``: results to the observers only)."""
        out, wall = [], 0.0
        for i in range(len(sequence.frames)):
            try:
                frame = sequence.frames[i]
            except Exception as e:  # noqa: BLE001 — a frame that cannot be decoded is a lost frame
                frame = None
                res = FrameResult(i, i / sequence.fps, False, np.full((3, 3), np.nan), np.full(3, np.nan),
                                  status=f"bad_frame: {type(e).__name__}: {e}")
                self._prev = None
            if frame is not None:
                t0 = time.perf_counter()
                try:
                    res = self.process(frame)
                except Exception as e:  # noqa: BLE001
                    res = FrameResult(i, frame.time_s, False, np.full((3, 3), np.nan), np.full(3, np.nan),
                                      status=f"bad_frame: {type(e).__name__}: {e}")
                    frame, self._prev = None, None
                wall += time.perf_counter() - t0
            if keep_frames:
                out.append(res)
            for observe in observers:
                observe(i, frame, res)
        return TrackResult(out, wall)

    def mesh(self):
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
