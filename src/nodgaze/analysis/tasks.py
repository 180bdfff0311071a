"""``python analyze.py [input=PATH] hydra.run.dir=D`` — from a recording to a timeline (docs/analysis.md).

:func:`analyze_recording` (the task ``fn(cfg, writer)`` of :mod:`nodgaze.core.runner`):

1. the input (:mod:`nodgaze.analysis.inputs`): an RGB-D folder, a BIWI sequence, a video file, or with no
   ``input`` the embedded synthetic conversation (:mod:`nodgaze.synth.rgbd.conversation`, generated once);
   a folder with ``session.yaml`` is a multi-party session (:mod:`nodgaze.analysis.session`: each
   participant through the steps below, in parallel, then merged);
2. head pose per frame: HeadFusion (:class:`~nodgaze.headpose.tracker.HeadFusionTracker`, thesis ch. 3)
   where there is depth, else dlib landmarks + a PnP fit of the SFM mean face
   (:mod:`nodgaze.analysis.rgbpose`, less accurate); the pose CSV through the tracker's own writer;
3. per-eye gaze: the eye crops normalised with the head pose (:mod:`nodgaze.analysis.eyemodel`) through
   the gaze model (``analysis.gaze_model``, default the shipped CLGM of ``src/nodgaze/gaze/models``; thesis
   ch. 5), rotated back into the camera frame;
4. nods and shakes: the nod model (``analysis.nod_model``, default the shipped ``nod_default.skops``,
   thesis ch. 4), offline and online, on the tracked poses;
5. outputs in the run folder: ``timeline.json`` / ``timeline.csv`` (:mod:`nodgaze.analysis.timeline`),
   ``<name>.pose.csv``, ``<name>.gestures.csv`` (offline events; ``<name>.online.gestures.csv`` the online
   ones), ``<name>_analysis.mp4``, ``summary.png``, ``analysis_frame.png`` and ``metrics.json``.

Robustness: a frame that cannot be read or processed, or has no face, is a lost frame (timeline
``tracked: false`` with its ``status``) and the loop carries on; interrupted (Ctrl-C, SIGTERM) or failing
mid-way, everything above is still written from the frames done (``complete: false`` in the timeline,
and the runner keeps ``metrics.json`` marked incomplete).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import sys
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np
from omegaconf import DictConfig
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from nodgaze.analysis.binocular import binocular_gaze
from nodgaze.analysis.config import analysis_config
from nodgaze.analysis.eyemodel import EyeCornerCalibration, gaze_to_camera, normalized_crop
from nodgaze.analysis.inputs import open_input
from nodgaze.analysis.render import summary_figure
from nodgaze.analysis.rgbpose import CachedDetector, make_rgb_tracker, pose_detail_metrics, run_contrast
from nodgaze.analysis.session import analyze_session, is_session, load_session
from nodgaze.analysis.timeline import build_timeline, write_timeline_csv
from nodgaze.analysis.video import InlineVideo, ShapeLog, VideoDrawing, write_video_after
from nodgaze.core.cache import sha256_file, tree_hash
from nodgaze.core.checkpoints import read_checkpoint
from nodgaze.core.errors import DataError
from nodgaze.core.provenance import file_provenance
from nodgaze.core.results import ResultsWriter
from nodgaze.eyes.head import EYES, eye_corners_head
import nodgaze.gaze
from nodgaze.geometry import angular_error_deg, rotation_matrix_to_euler, vector_to_pitchyaw
from nodgaze.headpose import metrics as HM
from nodgaze.headpose.facemodel import load_face_model
from nodgaze.headpose.init import DlibLandmarkDetector
from nodgaze.headpose.outputs import SequenceWriter
from nodgaze.headpose.tracker import build_detector, build_tracker, tracker_config
from nodgaze.nod.detector import detect_in_blocks
from nodgaze.nod.metrics import event_prf
from nodgaze.nod.model_io import load_model, shipped_model_path
from nodgaze.posedata.pose_csv import Gesture, read_pose_csv, write_gaze_csv, write_gestures_csv
from nodgaze.synth.eyeimages.placement import eyeball_centres_head
from nodgaze.synth.rgbd.conversation import ensure_conversation, read_gaze_truth

log = logging.getLogger(__name__)

__all__ = ["analyze_recording", "shipped_gaze_model_path", "FrameCollector", "SHIPPED_GAZE_MODEL", "SHIPPED_GAZE_MODEL_SHA256"]

# the shipped analysis gaze model (docs/analysis.md, "Shipped models": experiment=clgm_analysis, then
# python -m nodgaze.analysis.ship) and its SHA-256, pinned in the one list of every shipped gaze model's
# digest, src/nodgaze/gaze/models/SHA256SUMS (tests/gaze/test_shipped_model_pin.py): a changed file is a new model
SHIPPED_GAZE_MODEL = "clgm_analysis.pt"


def _pinned_sha256(name: str) -> str:
    sums = Path(__file__).resolve().parents[1] / "gaze" / "models" / "SHA256SUMS"
    for line in sums.read_text().splitlines():
        digest, _, file = line.partition("  ")
        if file.strip() == name:
            return digest
    raise KeyError(f"{sums}: no pin for {name}")


SHIPPED_GAZE_MODEL_SHA256 = _pinned_sha256(SHIPPED_GAZE_MODEL)


def shipped_gaze_model_path() -> Path:
    """The shipped default gaze model (package data; docs/analysis.md says how it was trained)."""
    p = Path(__file__).resolve().parents[1] / "gaze" / "models" / SHIPPED_GAZE_MODEL
    if not p.is_file():
        raise DataError(p, "the shipped gaze model is missing from the package; set analysis.gaze_model=<ckpt>")
    return p


class FrameCollector:
    """Frame-loop observer: keeps the pose, status and landmarks of every frame and the two normalised eye
    crops of every tracked one; with a ``gaze_model`` the crops are put through it every ``gaze_batch``
    crops and dropped (memory bounded on long recordings), else all at the end (:meth:`predict_gaze`). With a ``corner_detector``
    the eye corners are calibrated from its detections every ``corner_every`` tracked frames
    (:class:`~nodgaze.analysis.eyemodel.EyeCornerCalibration`), else the tracked 3DMM's are used."""

    def __init__(self, n: int, tracker, shared_dir: str | None, corner_detector=None, corner_every: int = 5,
                 gaze_model=None, gaze_batch: int = 256, keep_landmarks: bool = True, corner_samples: int = 0,
                 corner_box: str = "detect", corner_thread: bool = False, corner_backlog: int = 64,
                 corner_stop_se_px: float | None = None, corner_min_samples: int = 10):
        self.n, self.tracker, self.shared_dir = n, tracker, shared_dir
        self.gaze_model, self.gaze_batch = gaze_model, int(gaze_batch)
        self.G = np.full((n, 2, 3), np.nan)
        self.corner_detector, self.corner_every = corner_detector, int(corner_every)
        self.corner_samples = int(corner_samples)  # stop detecting after this many accepted (0: never)
        # ... or once the running median's standard error is at most this many px (EyeCornerCalibration.median_se_px)
        # over at least corner_min_samples accepted ones; decided on the detections asked before the last one
        # (the last may still be in the worker thread), in the loop's thread too: the same detections either way
        self.corner_stop_se_px = None if corner_stop_se_px is None else float(corner_stop_se_px)
        self.corner_min_samples = int(corner_min_samples)
        self._samples_after: list[int] = []  # accepted samples after each detection applied, in asking order
        self._stopped = False
        self.corner_box = corner_box
        self.corner_box_calls = 0  # detections made in the tracked box (no face search)
        self._box_offset = None  # dlib's face box relative to the tracked inner-face box, from the first detection
        self.corners = EyeCornerCalibration()
        self.corner_calls = 0
        self._n_tracked = 0
        self.R = np.full((n, 3, 3), np.nan)
        self.t = np.full((n, 3), np.nan)
        self.tracked = np.zeros(n, bool)
        self.status = ["not processed"] * n
        self.time_s = np.full(n, np.nan)
        # the detected 2D landmarks are drawn in the video only: without it they are not kept (0.5 KB a frame)
        self.landmarks = np.full((n if keep_landmarks else 1, 68, 2), np.nan, np.float32)
        self.keep_landmarks = bool(keep_landmarks)
        self.origin = np.full((n, 2, 3), np.nan)
        self.crops: list[tuple[int, int, object]] = []  # (frame, eye, NormalizedCrop)
        self.done = 0
        self.width = self.height = 0
        # CPU seconds (this thread's) of the collector's stages: the frame-loop profile (docs/analysis.md "Speed")
        self.cpu_s = {"eye_corners": 0.0, "eye_crops": 0.0, "gaze": 0.0}
        # the tracker's per-stage CPU times, summed over the frames (FrameResult.timings_ms "<stage>_cpu")
        self.tracker_cpu_ms: dict[str, float] = {}
        # corner_thread: the detections run in one worker thread (dlib releases the GIL) in the order they were
        # asked for; a frame's crops wait (in _pending, at most corner_backlog frames) until every detection
        # asked for up to that frame is in the calibration, so the crops and the gaze are the same as with
        # the detections in the loop (docs/analysis.md "Speed")
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="eye-corners") \
            if corner_thread and corner_detector is not None else None
        self.corner_backlog = max(int(corner_backlog), 1)
        self._asked: list = []  # futures of the detections not yet in the calibration, in order
        self._pending: list = []  # (frame index, asked-for count, crop inputs) waiting for those detections
        self._applied = 0  # detections asked for that are in the calibration (accepted or not)
        self._failed: set = set()  # numbers (1-based, in asking order) of the detections that raised

    def __call__(self, i: int, frame, res) -> None:
        for key, ms in (getattr(res, "timings_ms", None) or {}).items():
            if key.endswith("_cpu"):
                self.tracker_cpu_ms[key[:-4]] = self.tracker_cpu_ms.get(key[:-4], 0.0) + float(ms)
        self.status[i] = sys.intern(str(res.status))  # a few distinct strings, one object each
        self.time_s[i] = float(res.time_s)
        ok = bool(res.tracked) and np.isfinite(res.R_cam_head).all() and np.isfinite(res.t_cam_head).all()
        self.tracked[i] = ok
        self.done = i + 1
        if frame is not None and not self.width:
            self.height, self.width = np.asarray(frame.rgb).shape[:2]
        if not ok:
            return
        R, t = np.asarray(res.R_cam_head, float), np.asarray(res.t_cam_head, float)
        self.R[i], self.t[i] = R, t
        if res.landmarks_2d is not None and self.keep_landmarks:
            self.landmarks[i] = res.landmarks_2d
        vertices = getattr(self.tracker, "vertices", None)
        if frame is None or vertices is None:
            return
        try:
            lm_head = self.tracker.fm.landmarks_68(vertices)
            own = False  # this frame asked for a detection
            if self.corner_detector is not None and self._n_tracked % self.corner_every == 0 \
                    and not self._settled(frame.K, R, t):
                self.corner_calls += 1
                own = True
                if self._pool is None:
                    c0 = time.thread_time()
                    try:
                        det = self._detect_corners(frame, res)
                        if det is not None:
                            self.corners.add(det, frame.K, R, t, lm_head)
                    finally:
                        self._samples_after.append(len(self.corners.samples))
                    self.cpu_s["eye_corners"] += time.thread_time() - c0
                else:
                    self._asked.append(self._pool.submit(self._detect_job, frame, res, R, t, lm_head))
            self._n_tracked += 1
        except Exception as e:  # noqa: BLE001 — an eye that cannot be cropped has no gaze; the frame stays tracked
            log.debug("frame %d: no eye crops (%s)", i, e)
            return
        if self._pool is None or not (self._asked or self._pending):
            self._crop(i, frame, R, t, lm_head)
            return
        c0 = time.thread_time()
        gray = cv2.cvtColor(np.ascontiguousarray(frame.rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
        self._pending.append((i, self._applied + len(self._asked), own, (R, t, lm_head, gray, frame.K)))
        self.cpu_s["eye_crops"] += time.thread_time() - c0
        self._drain(block=len(self._pending) > self.corner_backlog)

    def _settled(self, K=None, R=None, t=None) -> bool:
        """The calibration has ``corner_samples`` accepted detections, or (``corner_stop_se_px``) its median's
        standard error on this frame is small enough over the detections asked before the last one. With
        detections in flight (the worker thread) their outcome is waited for where it decides the answer,
        so the same detections run; the waiting frames' crops are cut first, each with the detections asked
        up to it (applying a later one first made their crops depend on the detections' timing)."""
        if self._stopped:
            return True
        if self.corner_samples:
            while self._asked and len(self.corners.samples) + len(self._asked) >= self.corner_samples:
                if self._pending:
                    self._drain(block=True)
                    continue
                self._apply(self._asked.pop(0).result())
            self._stopped = len(self.corners.samples) >= self.corner_samples
        if not self._stopped and self.corner_stop_se_px is not None and R is not None:
            while len(self._asked) > 1:  # all but the last one asked
                if self._pending:
                    self._drain(block=True)
                    continue
                self._apply(self._asked.pop(0).result())
            asked = len(self._samples_after) + len(self._asked)
            m = self._samples_after[asked - 2] if asked >= 2 else 0
            self._stopped = m >= self.corner_min_samples and \
                self.corners.median_se_px(K, R, t, m) <= self.corner_stop_se_px
        return self._stopped

    def _detect_job(self, frame, res, R, t, lm_head):
        """One detection in the worker thread: ``(landmarks or None, K, R, t, lm_head, error)``."""
        c0 = time.thread_time()
        try:
            return self._detect_corners(frame, res), frame.K, R, t, lm_head, None
        except Exception as e:  # noqa: BLE001 — as in the loop: that frame gets no crops
            return None, frame.K, R, t, lm_head, e
        finally:
            self.cpu_s["eye_corners"] += time.thread_time() - c0  # only this thread writes it while the pool runs

    def _apply(self, job) -> None:
        det, K, R, t, lm_head, err = job
        self._applied += 1
        if err is not None:
            self._failed.add(self._applied)
        elif det is not None:
            self.corners.add(det, K, R, t, lm_head)
        self._samples_after.append(len(self.corners.samples))

    def _drain(self, block: bool = False) -> None:
        """The waiting frames' crops, in frame order, as far as their detections are in (all with ``block``
        for the oldest)."""
        while self._pending:
            i, need, own, inputs = self._pending[0]
            while self._applied < need:
                if not (block or self._asked[0].done()):
                    return
                self._apply(self._asked.pop(0).result())
            self._pending.pop(0)
            block = False
            if own and need in self._failed:
                continue  # the detection on this very frame failed: no crops (the loop's behaviour)
            self._crop(i, None, *inputs)

    def _crop(self, i: int, frame, R, t, lm_head, gray=None, K=None) -> None:
        """Frame ``i``'s two normalised eye crops with the calibration as it stands."""
        try:
            c0 = time.thread_time()
            lm_head = self.corners.landmarks(lm_head)
            centres = eyeball_centres_head(lm_head, self.shared_dir) @ R.T + t
            corners = eye_corners_head(lm_head)
            if gray is None:
                gray = cv2.cvtColor(np.ascontiguousarray(frame.rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
                K = frame.K
            for k, (_, _, _, mirrored) in enumerate(EYES):
                nc = normalized_crop(gray, K, R, centres[k], corners[k] @ R.T + t, mirrored)
                if nc is not None:
                    self.origin[i, k] = centres[k]
                    self.crops.append((i, k, nc))
            self.cpu_s["eye_crops"] += time.thread_time() - c0
        except Exception as e:  # noqa: BLE001 — an eye that cannot be cropped has no gaze; the frame stays tracked
            log.debug("frame %d: no eye crops (%s)", i, e)
        if self.gaze_model is not None and len(self.crops) >= self.gaze_batch:
            self._flush(self.gaze_model)

    def gaze_final_until(self) -> int:
        """Frames before this one have their final gaze (their crops went through the model, or they have
        none): the inline video draws them (:mod:`nodgaze.analysis.video`)."""
        first = self.done
        if self._pending:
            first = min(first, self._pending[0][0])
        if self.crops:
            first = min(first, self.crops[0][0])
        return first

    def finish(self) -> None:
        """Every detection in flight applied and every waiting frame cropped; the worker thread stopped."""
        if self._pool is not None:
            while self._pending:
                self._drain(block=True)
            while self._asked:  # detections after the last waiting frame: in the calibration's counts too
                self._apply(self._asked.pop(0).result())
            self._pool.shutdown(wait=True)

    def _detect_corners(self, frame, res):
        """The 68 landmarks for the corner calibration. With ``corner_box="tracked"`` and a detector that can
        (dlib's ``landmarks_in_box``): the first detection is a full one (dlib's face search), which fixes where
        dlib's face box sits relative to the box of the tracked model's projected landmarks (the 3DMM has no
        vertex for the jaw contour, so that box is the inner face); every later one runs the shape predictor
        alone in the box placed that way — the head is tracked, so the face search over the whole upsampled
        frame (most of the frame loop's time) is not repeated. Else (or off the image) a full detection."""
        lm = None if res.landmarks_2d is None else np.asarray(res.landmarks_2d, dtype=np.float64)
        ok = None if lm is None else np.isfinite(lm).all(axis=1)
        inner = None
        if self.corner_box == "tracked" and hasattr(self.corner_detector, "landmarks_in_box") and lm is not None \
                and ok.sum() >= 20:
            (x0, y0), (x1, y1) = lm[ok].min(axis=0), lm[ok].max(axis=0)
            if x1 - x0 >= 20 and y1 - y0 >= 20:
                inner = np.array([x0, y0, x1, y1])
        if inner is not None and self._box_offset is not None:
            size = np.array([inner[2] - inner[0], inner[3] - inner[1]] * 2)
            box = inner + self._box_offset * size
            h, w = np.asarray(frame.rgb).shape[:2]
            if box[0] >= 0 and box[1] >= 0 and box[2] < w and box[3] < h:
                self.corner_box_calls += 1
                return self.corner_detector.landmarks_in_box(frame, tuple(box))
        det = self.corner_detector.detect(frame)
        found = getattr(self.corner_detector, "last_box", None)
        if det is not None and inner is not None and found is not None and self._box_offset is None:
            size = np.array([inner[2] - inner[0], inner[3] - inner[1]] * 2)
            self._box_offset = (np.asarray(found, dtype=np.float64) - inner) / size  # dlib's box around the inner one
        return det

    def _flush(self, model) -> None:
        if not self.crops:
            return
        c0 = time.thread_time()
        out = model.predict(np.stack([c.crop for _, _, c in self.crops]), np.stack([c.head for _, _, c in self.crops]))
        for (i, k, c), py in zip(self.crops, out["gaze"]):
            self.G[i, k] = gaze_to_camera(py, c.R_norm, c.mirrored)
        self.crops = []
        self.cpu_s["gaze"] += time.thread_time() - c0

    def predict_gaze(self, model) -> np.ndarray:
        """``(n, 2, 3)`` camera-frame gaze directions (NaN where no crop)."""
        self.finish()
        self._flush(model)
        return self.G


class _Progress:
    """A rich progress bar over the frame loop (a no-op when ``enabled`` is false); ``log_every``: instead a
    log line every that many frames (a session's participants, analysed in parallel processes)."""

    def __init__(self, n: int, name: str, enabled: bool, log_every: int | None = None, progress_file=None):
        self.bar = None
        self.n, self.name, self.log_every, self.t0 = n, name, log_every, time.perf_counter()
        # a session participant (its own process): frames done written here for the parent's bar per participant
        self.progress_file = Path(progress_file) if progress_file else None
        self.file_every = max(n // 100, 1)
        if enabled and not log_every:
            self.bar = Progress(TextColumn(f"analyse {name}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[fps]}"),
                                TimeRemainingColumn(), transient=False)
            self.task = self.bar.add_task("frames", total=n, fps="")
            self.t0 = time.perf_counter()
            self.bar.start()

    def __call__(self, i, frame, res) -> None:
        if self.progress_file is not None and ((i + 1) % self.file_every == 0 or i + 1 == self.n):
            fps = (i + 1) / max(time.perf_counter() - self.t0, 1e-6)
            tmp = self.progress_file.with_name(self.progress_file.name + ".tmp")
            tmp.write_text(json.dumps({"done": i + 1, "n": self.n, "fps": fps}))
            os.replace(tmp, self.progress_file)
        if self.log_every and ((i + 1) % self.log_every == 0 or i + 1 == self.n):
            fps = (i + 1) / max(time.perf_counter() - self.t0, 1e-6)
            log.info("%s: %d/%d frames, %.1f fps", self.name, i + 1, self.n, fps)
        if self.bar is not None:
            fps = (i + 1) / max(time.perf_counter() - self.t0, 1e-6)
            self.bar.update(self.task, completed=i + 1, fps=f"{fps:.1f} fps")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()
            self.bar = None


def _events(det, seq, mode: str) -> list:
    # 2-minute blocks: memory bounded on long recordings
    return [{"label": g.label, "start_frame": int(g.start_frame), "end_frame": int(g.end_frame), "mode": mode}
            for g in detect_in_blocks(det, seq, block_s=120.0, margin_s=30.0)]


def _detect_gestures(pose_csv: Path, bundle: dict, tracked: np.ndarray, gaze: np.ndarray | None = None) -> tuple[list, str]:
    """Offline and online events on the tracked poses (lost frames are NaN rows, as in the nod benchmark's
    "noisy" setting); ``gaze (m, 3)``: the binocular camera-frame gaze per frame, handed to a nod model
    trained with gaze features (``nod.gaze_features``)."""
    det = bundle["detector"]
    need = 2 * int(getattr(det, "half_window", 15)) + 1
    if tracked.sum() < need:
        return [], f"skipped: {int(tracked.sum())} tracked frames, the nod detector needs at least {need}"
    seq = read_pose_csv(pose_csv)
    if gaze is not None:
        g = np.full((len(seq), 3), np.nan)
        k = np.clip(seq.frame - seq.frame[0], 0, None)
        ok = k < len(gaze)
        g[ok] = gaze[k[ok]]
        seq.gaze = g
    events = _events(det, seq, "offline")
    if bundle.get("online") is not None:
        events += _events(bundle["online"], seq, "online")
    return events, "ran"


def _gaze_truth_metrics(G, truth_dir: Path, n: int) -> tuple[dict, tuple]:
    """Gaze error against the embedded conversation's truth; also returns the true (origins, directions)."""
    O, Gt, vis = read_gaze_truth(truth_dir, n)
    have = vis & np.isfinite(G).all(-1)
    out = {"gaze_truth_eye_frames": int(vis.sum()), "gaze_coverage": float(have.sum() / max(vis.sum(), 1))}
    if have.any():
        err = angular_error_deg(G[have], Gt[have])
        # the trivial baseline on the same eye-frames: always "looking at the camera" (from the true eyeball)
        const = angular_error_deg(-O[have] / np.linalg.norm(O[have], axis=-1, keepdims=True), Gt[have])
        out.update({"gaze_mean_error_deg": float(err.mean()), "gaze_median_error_deg": float(np.median(err)),
                    "gaze_std_error_deg": float(err.std()), "gaze_camera_constant_error_deg": float(const.mean())})
        # the binocular estimate against the binocular truth (both eyes visible in the truth)
        both = vis.all(1)
        _, Gb, nb, _ = binocular_gaze(np.where(both[:, None, None], O, np.nan), np.where(both[:, None, None], G, np.nan))
        _, Gtb, _, _ = binocular_gaze(np.where(both[:, None, None], O, np.nan), np.where(both[:, None, None], Gt, np.nan))
        hb = both & (nb == 2)
        if hb.any():
            out["gaze_binocular_mean_error_deg"] = float(angular_error_deg(Gb[hb], Gtb[hb]).mean())
            d = np.degrees(vector_to_pitchyaw(Gb[hb]) - vector_to_pitchyaw(Gtb[hb]))
            d[:, 1] = (d[:, 1] + 180.0) % 360.0 - 180.0
            out["gaze_binocular_pitch_bias_deg"], out["gaze_binocular_yaw_bias_deg"] = (float(v) for v in d.mean(0))
        for k, (name, *_) in enumerate(EYES):
            hk = have[:, k]
            if hk.any():
                out[f"gaze_{name}_mean_error_deg"] = float(angular_error_deg(G[hk, k], Gt[hk, k]).mean())
                # mean signed error, estimate - truth (docs/conventions.md pitch/yaw; yaw wrapped to +-180)
                d = np.degrees(vector_to_pitchyaw(G[hk, k]) - vector_to_pitchyaw(Gt[hk, k]))
                d[:, 1] = (d[:, 1] + 180.0) % 360.0 - 180.0
                out[f"gaze_{name}_pitch_bias_deg"], out[f"gaze_{name}_yaw_bias_deg"] = (float(v) for v in d.mean(0))
    return out, (np.where(vis[..., None], O, np.nan), np.where(vis[..., None], Gt, np.nan))


def _gesture_metrics(events: list, truth: list, prefix: str = "") -> dict:
    out = {}
    for label in ("nod", "shake"):
        gt = [(g.start_frame, g.end_frame) for g in truth if g.label == label]
        for mode in ("offline", "online"):
            dd = [(e["start_frame"], e["end_frame"]) for e in events if e["label"] == label and e["mode"] == mode]
            e = event_prf(gt, dd, 0.1)
            key = f"{label}_event" if mode == "offline" else f"online_{label}_event"
            out.update({f"{prefix}{key}_f1": e.f1, f"{prefix}{key}_precision": e.precision,
                        f"{prefix}{key}_recall": e.recall})
        out[f"{prefix}true_{label}_events"] = len(gt)
    return out


def _gaze_model_version(path: Path) -> str | None:
    """The shipped model's version (``nodgaze.analysis.ship``), else the CLGM artefact's, else None."""
    meta = read_checkpoint(path)["nodgaze"]
    v = meta.get("shipped_version") or (meta.get("clgm") or {}).get("version")
    return None if v is None else str(v)


def _input_fingerprint(path: Path) -> str:
    return tree_hash(path)[:16] if path.is_dir() else sha256_file(path)[:16]


def analyze_recording(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """The analysis (module docstring)."""
    a = analysis_config(cfg.get("analysis"))
    tc = tracker_config(cfg.headpose)
    if tc.reconstruction_thread is None:  # analyze.py's choice (the tracker's default, for evaluate.py, is off)
        tc = dataclasses.replace(tc, reconstruction_thread=True)
    if tc.schedule.startup_fuse_every is None:  # analyze.py's choice: the start-up fuses every 2nd frame (thesis: 1)
        tc = dataclasses.replace(tc, schedule=dataclasses.replace(tc.schedule, startup_fuse_every=2))
    shared, cache = str(cfg.paths.shared_dir), str(cfg.paths.cache_dir)
    out_dir = writer.run_dir
    inp = cfg.get("input")

    if inp and is_session(inp):  # a session folder: every participant, then who looks at whom (analysis/session.py)
        return analyze_session(cfg, writer, load_session(inp, cache, shared), a, analyze_recording)
    if inp:
        rec = open_input(inp, a.max_frames, dataclasses.asdict(a.camera), a.fps)
    else:
        folder = ensure_conversation(cache, shared, a.conversation)
        rec = open_input(folder, a.max_frames)
        rec.kind = "embedded"
    seq = rec.sequence
    n = len(seq)
    gaze_path = Path(a.gaze_model) if a.gaze_model else shipped_gaze_model_path()
    gaze_model = nodgaze.gaze.load(gaze_path)
    nod_path = Path(a.nod_model) if a.nod_model else shipped_model_path()
    bundle = load_model(nod_path, bundle=True)
    if rec.has_depth:
        has_lm = getattr(seq.frames, "landmarks", None) is not None
        detector = build_detector(tc, has_lm, seed=int(cfg.seed))
        tracker = build_tracker(tc, shared, detector=detector, cache_dir=cache)
        method = "headfusion"
        ran = getattr(detector, "describe", lambda: type(detector).__name__)()
    else:  # RGB only: analysis.video_pose (identity_fit, or the mean_face_pnp contrast)
        fm = load_face_model(shared, n_laplacian=0, with_expressions=True, cache_dir=cache)
        rgb_detector = DlibLandmarkDetector(upsample=tc.dlib_upsample)
        if a.video_pose_contrast and seq.gt_R is not None:  # the contrast reuses these detections
            rgb_detector = CachedDetector(rgb_detector)
        tracker, method = make_rgb_tracker(a.video_pose, fm, rgb_detector, shared, a.rgb_fit, a.rgb_max_rms_px)
        ran = tracker.describe()
    models = {"nod": {"path": str(nod_path), "sha256": file_provenance("m", nod_path)["m_sha256"],
                      "version": str(bundle.get("version"))},
              "gaze": {"path": str(gaze_path), "sha256": file_provenance("m", gaze_path)["m_sha256"],
                       "kind": gaze_model.kind, "version": _gaze_model_version(gaze_path)}}
    facts = {"input": str(rec.path), "input_kind": rec.kind, "input_name": rec.name, "frames_in_input": n,
             "pose_method": method, "detector": ran, "reconstruction_thread": bool(tc.reconstruction_thread),
             "startup_fuse_every": int(tc.schedule.startup_fuse_every),
             "provenance/data_fingerprint": _input_fingerprint(rec.path),
             **file_provenance("nod_model", nod_path), "nod_model_version": models["nod"]["version"],
             **file_provenance("gaze_model", gaze_path), "gaze_model_kind": gaze_model.kind,
             "gaze_model_version": models["gaze"]["version"],
             **file_provenance("face_model", Path(shared) / "facemodel" / "sfm" / "sfm_shape_3448.bin")}
    if method == "rgb_pnp":
        facts["pose_note"] = "RGB only: dlib landmarks + PnP of the SFM mean face, less accurate than HeadFusion"
    elif method == "rgb_identity_fit":
        facts["pose_note"] = ("RGB only: dlib landmarks + the person's SFM identity (eos, keyframes) by PnP, smoothed; "
                              "less accurate than HeadFusion")
    writer.write_metrics(facts, tensorboard=False)
    log.info("analysing %s (%s, %d frames) with %s", rec.path, rec.kind, n, method)

    corner_detector = None
    if method == "headfusion" and a.eye_corners == "detected":  # its own detector: the tracker's draws stay as they were
        corner_detector = build_detector(tc, has_lm, seed=int(cfg.seed) + 1)
        if a.eye_corner_upsample is not None and isinstance(corner_detector, DlibLandmarkDetector):
            corner_detector = DlibLandmarkDetector(corner_detector.predictor_path, upsample=a.eye_corner_upsample,
                                                   fallback_upsample=tc.dlib_upsample)
    col = FrameCollector(n, tracker, shared, corner_detector, a.eye_corner_every, gaze_model=gaze_model, gaze_batch=a.gaze_batch,
                         keep_landmarks=bool(a.video), corner_samples=a.eye_corner_samples,
                         corner_box=a.eye_corner_box, corner_thread=a.eye_corner_thread,
                         corner_stop_se_px=a.eye_corner_stop_se_px, corner_min_samples=a.eye_corner_min_samples)
    sw = SequenceWriter(seq, tracker, out_dir, writer, flush_every=a.flush_every, video=False, keep_frames=False)
    shapes = ShapeLog(n, tracker) if a.video else None  # the 3DMM shape drawn on each frame
    drawing = video = None
    if a.video:
        truth = None
        if rec.gaze_folder is not None:
            O_t, G_t, vis = read_gaze_truth(rec.gaze_folder, n)
            truth = (np.where(vis[..., None], O_t, np.nan), np.where(vis[..., None], G_t, np.nan))
        legend = f"{method}: head axes x/y/z red/green/blue, model green, gaze yellow" + \
                 (", true gaze white" if truth is not None else "")
        drawing = VideoDrawing(col, shapes, float(seq.fps), legend, truth)
        gaze_nod = any(getattr(bundle.get(k), "gaze", False) for k in ("detector", "online"))
        if a.video_mode == "inline" and not gaze_nod:  # a nod model with gaze features: after the loop
            video = InlineVideo(out_dir / f"{rec.name}_analysis.mp4", seq, col, drawing, bundle, a.video_every,
                                a.video_buffer_mb)
    part = cfg.get("session_participant")
    bar = _Progress(n, rec.name, a.progress, max(n // 10, 1) if part else None,
                    out_dir / "progress.json" if part and a.progress else None)  # session.PROGRESS_FILE
    t0, c0, m0 = time.perf_counter(), time.process_time(), time.thread_time()
    complete = False
    stages: dict = {}
    try:
        try:
            observers = [sw, col] + [o for o in (shapes, video) if o is not None] + [bar]
            tracker.run(seq, observers=observers, keep_frames=False)  # the observers keep what is needed
            complete = col.done == n
        finally:
            col.finish()  # the detections still in the corner thread and the crops waiting for them
            bar.close()
            sw.close()  # the poses of the frames done so far are in <name>.pose.csv
            wall = time.perf_counter() - t0
            cpu = time.process_time() - c0  # all threads (fitting, frame readers): the work, whatever the load
            stages = _stage_cpu_ms(tracker, col, cpu, video.cpu_s() if video is not None else 0.0)
            stages["main_thread"] = 1e3 * (time.thread_time() - m0)  # the loop's own thread (not a stage: not summed)
            if hasattr(tracker, "wait_for_fitting"):
                tracker.wait_for_fitting()
    finally:
        try:
            metrics = _finish(cfg, a, writer, _Run(rec, tracker, col, bundle, gaze_model, models, method, wall, complete,
                                                    cpu, stages, drawing, video))
        finally:
            tracker.close()
            close = getattr(seq.frames, "close", None)
            if close is not None:
                close()
    return metrics


@dataclasses.dataclass(frozen=True)
class _Run:
    """What one recording's frame loop leaves for :func:`_finish`."""

    rec: object  # the opened input (nodgaze.analysis.inputs)
    tracker: object  # HeadFusion or the RGB-only tracker
    col: FrameCollector  # per-frame poses, eye crops and corners of the frames done
    bundle: dict  # the nod detector bundle (nodgaze.nod.model_io.load_model)
    gaze_model: object
    models: dict  # path, sha256, version of the nod and gaze models (timeline.json)
    method: str  # pose method: headfusion | rgb_identity_fit | rgb_pnp
    wall: float  # seconds of the frame loop
    complete: bool  # every frame of the input was processed
    cpu: float = float("nan")  # process CPU seconds of the frame loop (all threads)
    stages: dict = dataclasses.field(default_factory=dict)  # CPU ms of each stage of the loop, summed (_stage_cpu_ms)
    drawing: object = None  # what the video's pictures share (nodgaze.analysis.video), with analysis.video
    video: object = None  # the video written during the loop (analysis.video_mode=inline)


# the frame loop's stages in the order they run (docs/analysis.md "Speed"): the tracker's (its thread's CPU,
# FrameResult.timings_ms), the 3DMM fitting thread, frame reading (the reader threads), the collector's
_STAGES = ("frame_read", "prepare", "detection", "klt", "icp", "reconstruction", "fitting", "eye_corners",
           "eye_crops", "gaze", "video")


def _stage_cpu_ms(tracker, col: FrameCollector, cpu_s: float, video_cpu_s: float = 0.0) -> dict:
    """CPU ms of each stage of the frame loop, summed over its frames, each measured with the CPU time of
    the thread that ran it (so the other processes on the machine do not count), and ``other``: the
    process's CPU time of the loop minus them (the pose/progress writers, the loop itself)."""
    st = {k: 0.0 for k in _STAGES}
    st.update({k: float(v) for k, v in col.tracker_cpu_ms.items()})
    st["frame_read"] = 1e3 * float(getattr(tracker, "read_cpu_s", 0.0) or 0.0)
    worker = getattr(tracker, "worker", None)
    st["fitting"] = 1e3 * float(getattr(worker, "cpu_s", 0.0) or 0.0)
    st.update({k: 1e3 * v for k, v in col.cpu_s.items()})
    st["video"] = 1e3 * video_cpu_s  # the inline video's drawing and encoding threads
    st["other"] = max(1e3 * cpu_s - sum(st.values()), 0.0) if np.isfinite(cpu_s) else float("nan")
    return st


def _finish(cfg, a, writer, run: _Run):
    """Everything written from the frames done (also after an interrupt or a failure)."""
    rec, tracker, col, bundle, gaze_model = run.rec, run.tracker, run.col, run.bundle, run.gaze_model
    models, method, wall, complete, cpu = run.models, run.method, run.wall, run.complete, run.cpu
    out_dir = writer.run_dir
    seq = rec.sequence
    m = col.done  # frames processed
    fps_in = float(seq.fps)
    G = col.predict_gaze(gaze_model)[:m]
    stages = dict(run.stages)
    if stages:  # the last gaze batch (predict_gaze) counted with its stage
        stages["gaze"] = 1e3 * col.cpu_s["gaze"]
    main_ms = stages.pop("main_thread", float("nan"))
    stage_ms = {f"cpu_ms_per_frame/{k}": v / max(m, 1) for k, v in stages.items()}
    # the loop's thread alone (the tracker, the collector, the writers; not the frame readers nor the 3DMM fits)
    stage_ms["main_thread_cpu_ms_per_frame"] = main_ms / max(m, 1)
    O = col.origin[:m]
    O = np.where(np.isfinite(G), O, np.nan)
    binocular = binocular_gaze(O, G)  # (origin, direction, eyes used, vergence): both eyes' rays combined
    tracked = col.tracked[:m]
    pose_csv = out_dir / f"{rec.name}.pose.csv"
    write_gaze_csv(out_dir / f"{rec.name}.gaze.csv", np.arange(m), binocular[1])  # the nod detector's gaze input
    events, nod_state = ([], "no frames") if m == 0 else _detect_gestures(pose_csv, bundle, tracked, binocular[1])
    events = [e for e in events if e["start_frame"] < m]
    write_gestures_csv(out_dir / f"{rec.name}.gestures.csv",
                       [Gesture(e["start_frame"], e["end_frame"], e["label"], "obvious") for e in events
                        if e["mode"] == "offline"])
    write_gestures_csv(out_dir / f"{rec.name}.online.gestures.csv",
                       [Gesture(e["start_frame"], e["end_frame"], e["label"], "obvious") for e in events
                        if e["mode"] == "online"])
    time_s = np.where(np.isfinite(col.time_s[:m]), col.time_s[:m], np.arange(m) / fps_in)
    tl_args = dict(name=rec.name, kind=rec.kind, path=str(rec.path), fps=fps_in, width=col.width,
                   height=col.height, pose_method=method, time_s=time_s, tracked=tracked,
                   status=col.status[:m], R=col.R[:m], t=col.t[:m], gaze_origin=O, gaze_dir=G,
                   models=models, complete=complete, frames_total=len(seq))
    _write_timeline_chunked(out_dir, tl_args, events, m)

    bad = [s for s in col.status[:m] if s.startswith("bad_frame")]
    off = [e for e in events if e["mode"] == "offline"]
    on = [e for e in events if e["mode"] == "online"]
    gaze_ok = np.isfinite(G).all(-1)
    metrics = {"frames": m, "tracked_frames": int(tracked.sum()),
               "tracked_ratio": float(tracked.mean()) if m else 0.0, "lost_frames": int(m - tracked.sum()),
               "bad_frames": len(bad), "no_face_frames": int(sum(s == "no_face" for s in col.status[:m])),
               "nod_events": sum(e["label"] == "nod" for e in off), "shake_events": sum(e["label"] == "shake" for e in off),
               "online_nod_events": sum(e["label"] == "nod" for e in on),
               "online_shake_events": sum(e["label"] == "shake" for e in on), "nod_detection": nod_state,
               "gaze_eye_frames": int(gaze_ok.sum()), "gaze_binocular_frames": int((binocular[2] == 2).sum()),
               "gaze_monocular_frames": int((binocular[2] == 1).sum()), "fps": m / wall if wall > 0 else float("nan"),
               "wall_s": wall, "frame_loop_cpu_s": cpu, "cpu_ms_per_frame": 1e3 * cpu / m if m else float("nan"),
               "input_fps": fps_in, "timeline_complete": complete,
               "eye_corners": "detected" if col.corner_detector is not None else "model",
               "eye_corner_detector": getattr(col.corner_detector, "describe", lambda: "none")(),
               "eye_corner_detections": len(col.corners.samples), "eye_corner_box_calls": col.corner_box_calls, "eye_corner_rejected": col.corners.rejected, **stage_ms}
    gt_R = seq.gt_R[:m] if seq.gt_R is not None else None
    true_euler = None
    if gt_R is not None and np.isfinite(gt_R).all(axis=(1, 2)).any():
        hm = HM.headpose_metrics(col.R[:m], tracked, gt_R, [])
        metrics.update({"pose_mean_error_deg": hm["mean_error_deg"], "pose_yaw_error_deg": hm["yaw_error_deg"],
                        "pose_pitch_error_deg": hm["pitch_error_deg"], "pose_roll_error_deg": hm["roll_error_deg"],
                        "pose_acc10": hm["acc10"], "pose_frames_with_gt": hm["frames_with_gt"]})

        metrics.update(pose_detail_metrics("", col.R[:m], tracked, gt_R))
        if method.startswith("rgb_") and a.video_pose_contrast:  # the other RGB backend, same frames and detections
            metrics.update(run_contrast(a, tracker, rec.sequence, m, gt_R, str(cfg.paths.shared_dir)))
        ok = np.isfinite(gt_R).all(axis=(1, 2))
        Rg = np.where(ok[:, None, None], gt_R, np.eye(3))
        true_euler = np.where(ok[:, None], np.degrees(rotation_matrix_to_euler(Rg)), np.nan)
    true_events = None
    if rec.gestures is not None:
        truth = [g for g in rec.gestures if g.start_frame < m]
        metrics.update(_gesture_metrics(events, truth))
        true_events = [{"label": g.label, "start_frame": g.start_frame, "end_frame": g.end_frame, "mode": "truth"}
                       for g in truth]
    truth_gaze = None
    if rec.gaze_folder is not None:
        gm, truth_gaze = _gaze_truth_metrics(G, rec.gaze_folder, m)
        metrics.update(gm)
    Gt = truth_gaze[1] if truth_gaze is not None else None
    # figures
    Rf = np.where(tracked[:, None, None], col.R[:m], np.eye(3))
    euler = np.where(tracked[:, None], np.degrees(rotation_matrix_to_euler(Rf)), np.nan)

    def mean_py(Gx):  # pitch/yaw (deg) of the mean of the two eyes' directions, NaN where neither has one
        if Gx is None:
            return None
        g = np.nanmean(Gx, axis=1)
        ok = np.isfinite(g).all(-1) & (np.linalg.norm(np.nan_to_num(g), axis=-1) > 1e-9)
        out = np.full((len(g), 2), np.nan)
        if ok.any():
            out[ok] = np.degrees(vector_to_pitchyaw(g[ok]))
        return out

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # nanmean of frames without gaze
        fig = summary_figure(time_s, tracked, euler, mean_py(G), events, fps_in, true_euler, mean_py(Gt), true_events,
                             title=f"{rec.name} ({rec.kind}, {method}): {metrics['nod_events']} nods, "
                                   f"{metrics['shake_events']} shakes, tracked {100 * metrics['tracked_ratio']:.0f}%")
    writer.save_figure(fig, "summary.png", tag="analysis/summary")
    if a.video and m:
        try:
            w0, c0 = time.perf_counter(), time.process_time()
            drawing = run.drawing
            path = out_dir / f"{rec.name}_analysis.mp4"
            ahead = max(int(getattr(tracker.cfg, "prefetch_frames", 0) or 0), 0) if hasattr(tracker, "cfg") else 0
            if run.video is not None:  # written during the loop: the frames still waiting, the checks
                metrics.update(run.video.finish(a, ahead, G, O, events, out_dir, m))
            else:
                metrics.update(write_video_after(a, seq, ahead, drawing, G, O, events, out_dir, m, path))
                metrics["video_mode"] = "after"
            # the video's work after the loop (inline: the frames still waiting; after: the whole pass)
            metrics.update({"video_wall_s": time.perf_counter() - w0,
                            "video_cpu_ms_per_frame": 1e3 * (time.process_time() - c0) / m})
        except Exception as e:  # noqa: BLE001 — a video failure must not lose the timeline and metrics
            log.error("annotated video not written: %s", e)
            metrics["video_error"] = str(e)
    writer.write_metrics(metrics, tensorboard=False)  # also when interrupted: the runner then re-raises
    return metrics


TIMELINE_CHUNK = 2000  # frames per block of the streamed timeline


def _write_timeline_chunked(out_dir: Path, args: dict, events: list, m: int) -> None:
    """``timeline.json`` / ``timeline.csv`` written block by block (:data:`TIMELINE_CHUNK` frames) with the
    one timeline builder and CSV writer, so the per-frame objects of a long recording never exist all at
    once; both are written to temporary files and renamed (a reader never sees half a file)."""
    per_frame = ("time_s", "tracked", "status", "R", "t", "gaze_origin", "gaze_dir")
    head = build_timeline(**{**args, **{k: args[k][:0] for k in per_frame}}, events=events)
    text = json.dumps(head, separators=(",", ":"))
    cut = text.index('"frames":[]') + len('"frames":[')
    jpath, cpath = out_dir / "timeline.json", out_dir / "timeline.csv"
    jtmp, ctmp, btmp = (p.with_name(p.name + ".tmp") for p in (jpath, cpath, out_dir / "timeline.block.csv"))
    with open(jtmp, "w") as jf, open(ctmp, "w", newline="") as cf:
        jf.write(text[:cut])
        for a in range(0, m, TIMELINE_CHUNK):
            b = min(a + TIMELINE_CHUNK, m)
            ev = [{**e, "start_frame": e["start_frame"] - a, "end_frame": e["end_frame"] - a} for e in events
                  if e["end_frame"] >= a and e["start_frame"] < b]
            block = build_timeline(**{**args, **{k: args[k][a:b] for k in per_frame}}, events=ev)
            for f in block["frames"]:
                f["frame"] += a
            jf.write(("," if a else "") + json.dumps(block["frames"], separators=(",", ":"))[1:-1])
            write_timeline_csv(btmp, {"frames": block["frames"], "events": ev})
            with open(btmp) as bf:
                lines = bf.readlines()
            cf.writelines(lines if a == 0 else lines[1:])
        if m == 0:
            write_timeline_csv(btmp, {"frames": [], "events": []})
            cf.write(btmp.read_text())
        jf.write(text[cut:])
    if btmp.exists():
        os.unlink(btmp)
    os.replace(jtmp, jpath)
    os.replace(ctmp, cpath)
