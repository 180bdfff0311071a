"""The annotated video ``<name>_analysis.mp4`` (docs/analysis.md, "The video during the frame loop").

A frame's picture (:meth:`nodgaze.analysis.render.AnnotatedVideo.picture`) needs its RGB image, its pose,
status and model landmarks (known when the frame is tracked), the 3DMM shape the tracker had then
(:class:`ShapeLog`), its gaze (known once its eye crops went through the gaze model: batches of 256 crops,
after the eye-corner detections they wait for) and the nod / shake labels of the events that cover it
(decided on the poses around it: :class:`nodgaze.nod.streaming.StreamingLabels`). Two ways to write it
(``analysis.video_mode``):

- ``inline`` (default, :class:`InlineVideo`): during the frame loop, from the frame the loop decoded, each
  frame once its gaze and labels are final (a lag of 130-165 frames measured, mostly the gaze batch), drawn
  in a thread of its own and encoded in another; the frames waiting are bounded by ``analysis.video_buffer_mb`` (beyond it, the rest of
  the video is written after the loop). After the loop the frames still waiting are drawn with the final
  events, and the labels drawn during the loop are compared with them: where one differs (a margin within
  rounding of a threshold, :mod:`nodgaze.nod.streaming`) or the inline path failed, the video is written
  again after the loop.
- ``after`` (:func:`write_video_after`): after the loop, every frame read again, drawn and encoded.

Both draw the same picture of a frame (tested): the same labels on the same frames, pixel for pixel.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np

from nodgaze.analysis.render import AnnotatedVideo, EVENT_COLOURS
from nodgaze.headpose.types import RGBDFrame
from nodgaze.nod.streaming import StreamingLabels
from nodgaze.posedata.pose_csv import pose_rows_as_read

log = logging.getLogger(__name__)

__all__ = ["ShapeLog", "VideoDrawing", "InlineVideo", "write_video_after", "event_labels", "read_ahead", "VideoFrames"]


def _label(name: str, mode: str) -> tuple:
    """One drawn label: its text (``NOD``, ``SHAKE (online)``) and colour."""
    return f"{name.upper()}{'' if mode == 'offline' else ' (online)'}", EVENT_COLOURS[name]


def event_labels(events: list, i: int) -> list:
    """The labels drawn on frame ``i``: every event that covers it, in the order of ``events``."""
    return [_label(e["label"], e["mode"]) for e in events if e["start_frame"] <= i <= e["end_frame"]]


class ShapeLog:
    """Frame-loop observer: the 3DMM shape (vertices) the tracker had at each frame, drawn as the mesh on
    that frame (the model landmarks drawn, and the eye crops, come from the same shape). A few distinct
    shapes per recording (a new one at each 3DMM refit), one index a frame."""

    def __init__(self, n: int, tracker):
        self.tracker = tracker
        self.index = np.full(max(n, 1), -1, np.int32)
        self.shapes: list = []

    def __call__(self, i: int, frame, res) -> None:
        v = getattr(self.tracker, "vertices", None)
        if v is None:
            return
        if not self.shapes or v is not self.shapes[-1]:
            self.shapes.append(v)
        self.index[i] = len(self.shapes) - 1

    def at(self, i: int):
        k = int(self.index[i])
        return None if k < 0 else self.shapes[k]


class VideoFrames:
    """What the video reads of a frame: its RGB image and K, through the reader's ``rgb_frame`` where it
    has one (RGB-D folder, BIWI: the depth is not decoded again), else the whole frame."""

    def __init__(self, frames):
        self.frames = frames
        self.rgb_frame = getattr(frames, "rgb_frame", None)

    def __getitem__(self, i: int):
        if self.rgb_frame is None:
            return self.frames[i]
        rgb, K = self.rgb_frame(i)
        return RGBDFrame(index=i, time_s=float("nan"), rgb=rgb, depth=None, K=K)


def read_ahead(frames, indices, ahead: int):
    """``frames[i]`` for each of ``indices`` in order, ``ahead`` of them decoding in threads meanwhile (0: in
    turn); a frame that cannot be read is yielded as its exception (the caller draws it as lost)."""
    def get(i):
        try:
            return frames[i]
        except Exception as e:  # noqa: BLE001 — handed to the caller
            return e

    if ahead <= 0:
        for i in indices:
            yield get(i)
        return
    idx = list(indices)
    with ThreadPoolExecutor(ahead, thread_name_prefix="video-reader") as pool:
        pending = [pool.submit(get, i) for i in idx[:ahead + 1]]
        for k in range(len(idx)):
            if k + ahead + 1 < len(idx):
                pending.append(pool.submit(get, idx[k + ahead + 1]))
            yield pending.pop(0).result()


class VideoDrawing:
    """What every picture of one recording shares: the collector's per-frame results, the shapes, the
    gaze and its truth, the legend (``gaze``: ``(G, O)``, the final per-eye directions and origins)."""

    def __init__(self, col, shapes: ShapeLog, fps: float, legend: str, truth_gaze=None):
        self.col, self.shapes, self.fps, self.legend, self.truth = col, shapes, float(fps), legend, truth_gaze

    def args(self, i: int, G, O, labels) -> dict:
        col = self.col
        return dict(index=i, time_s=i / self.fps, tracked=bool(col.tracked[i]), status=col.status[i],
                    R=col.R[i].copy(), t=col.t[i].copy(), vertices=self.shapes.at(i), landmarks=col.landmarks[i].copy(),
                    gaze_origin=np.array(O), gaze_dir=np.array(G),
                    true_gaze=(self.truth[0][i], self.truth[1][i]) if self.truth is not None else None,
                    labels=labels, legend=self.legend)


def _draw_frames(vid, frames, todo, drawing: VideoDrawing, G, O, events, snap, out_dir) -> None:
    """The after-the-loop drawing of the frames ``todo`` (read by ``frames``) into ``vid``."""
    K0 = None
    for i in todo:
        try:
            frame = next(frames)
            if isinstance(frame, BaseException):
                raise frame
            rgb, K = frame.rgb, frame.K
            K0 = K
        except Exception:  # noqa: BLE001 — drawn as a black "lost" frame
            rgb, K = None, K0 if K0 is not None else np.eye(3)
        vid.add(rgb, K, **drawing.args(i, G[i], O[i], event_labels(events, i)))
        if i == snap and vid.last is not None and i % vid.every == 0:
            cv2.imwrite(str(out_dir / "analysis_frame.png"), vid.last)


def snapshot_frame(a, events: list, m: int) -> int:
    """``analysis_frame.png``'s frame: ``analysis.snapshot_frame``, else the middle of the first offline nod,
    else the middle of the frames done."""
    snap = a.snapshot_frame
    if snap is None:
        nods = [e for e in events if e["mode"] == "offline" and e["label"] == "nod"]
        snap = (nods[0]["start_frame"] + nods[0]["end_frame"]) // 2 if nods else m // 2
    return int(np.clip(snap, 0, m - 1))


def write_video_after(a, seq, frames_ahead: int, drawing: VideoDrawing, G, O, events, out_dir: Path, m: int,
                      path: Path, vid: AnnotatedVideo | None = None, start: int = 0) -> dict:
    """The video after the loop: frames ``start..m-1`` (every ``analysis.video_every``-th) read again (in
    ``frames_ahead`` threads), drawn and encoded, into ``vid`` (its frames before ``start`` already there)
    or a new file."""
    vid = vid if vid is not None else AnnotatedVideo(path, float(seq.fps), a.video_every)
    snap = snapshot_frame(a, events, m)
    first = start + (-start) % vid.every
    todo = range(first, m, vid.every)  # a frame not in the video is not decoded at all
    frames = read_ahead(VideoFrames(seq.frames), todo, frames_ahead)
    try:
        _draw_frames(vid, frames, todo, drawing, G, O, events, snap, out_dir)
    finally:
        frames.close()
        vid.close()
    return {"video": str(path), "video_frames": vid.frames, "snapshot_frame": snap}


class InlineVideo:
    """Frame-loop observer that writes the video while the loop runs (module docstring). Put it after the
    :class:`~nodgaze.analysis.tasks.FrameCollector` and the :class:`ShapeLog` in the observers."""

    def __init__(self, path: Path, seq, col, drawing: VideoDrawing, bundle: dict, every: int, buffer_mb: float,
                 update_every: int | None = None):
        self.path, self.seq, self.col, self.drawing = Path(path), seq, col, drawing
        self.fps = float(seq.fps)
        self.vid = AnnotatedVideo(self.path, self.fps, every)
        self.every = self.vid.every
        self.limit = float(buffer_mb) * 2**20
        dets = [(bundle["detector"], "offline")] + ([(bundle["online"], "online")] if bundle.get("online") else [])
        # the labels are updated about once a second of the recording (the window's cost: past context + new
        # frames + future context, ~5 frames of margins a frame at 30 fps)
        update_every = max(int(round(self.fps)), 8) if update_every is None else int(update_every)
        self.streams = [(StreamingLabels(d, update_every), mode, d) for d, mode in dets]
        self.need = 2 * int(getattr(bundle["detector"], "half_window", 15)) + 1  # as _detect_gestures
        self.update_every = update_every
        self._rows: list = []  # (frame, tracked, R, t) not yet given to the label streams
        self.buffer: deque = deque()  # (frame, rgb, K) waiting for their gaze and labels
        self.bytes = self.peak_bytes = 0
        self.max_lag = 0  # frames between the loop's frame and the one drawn
        self.n_tracked = 0
        self.K0 = None
        self.fallback_from: int | None = None  # frames from here on: written after the loop (buffer full)
        self.failed: BaseException | None = None  # the inline path itself failed: the video is written after
        self.error: BaseException | None = None  # drawing or encoding failed (the video is not written)
        # the label codes drawn on each frame during the loop (-1: not drawn then); 2-3 bytes a frame
        self.drawn = np.full((max(len(seq), 1), len(self.streams)), -1, np.int8)
        self.inline_frames = 0
        self.draw_cpu_s = 0.0
        self._q: queue.Queue = queue.Queue(maxsize=16)
        self._thread: threading.Thread | None = None
        self.active = True

    # ------------------------------------------------------------------ during the loop
    def __call__(self, i: int, frame, res) -> None:
        if not self.active:
            return
        try:
            self._observe(i, frame, res)
        except Exception as e:  # noqa: BLE001 — the frame loop goes on; the video is then written after it
            log.warning("inline video stopped at frame %d (%s: %s); the video is written after the loop",
                        i, type(e).__name__, e)
            self.failed = e
            self._stop()

    def _observe(self, i: int, frame, res) -> None:
        ok = bool(res.tracked) and np.isfinite(res.R_cam_head).all() and np.isfinite(res.t_cam_head).all()
        self.n_tracked += ok
        self._rows.append((i, ok, res.R_cam_head if ok else np.full((3, 3), np.nan),
                           res.t_cam_head if ok else np.full(3, np.nan)))
        if i % self.every == 0:
            rgb, K = (frame.rgb, frame.K) if frame is not None else self._reread(i)
            if rgb is not None:
                self.K0 = K
            else:
                K = self.K0 if self.K0 is not None else np.eye(3)
            self.buffer.append((i, rgb, K))
            self.bytes += 0 if rgb is None else np.asarray(rgb).nbytes
            self.peak_bytes = max(self.peak_bytes, self.bytes)
        if len(self._rows) >= self.update_every:
            self._feed()
        self._release(i)
        if self.bytes > self.limit:
            self.fallback_from = self.buffer[0][0]
            log.info("inline video: %d frames (%.0f MB) wait for their gaze and labels, above "
                     "analysis.video_buffer_mb; frames from %d on are written after the loop",
                     len(self.buffer), self.bytes / 2**20, self.fallback_from)
            self._stop()

    def _reread(self, i: int):
        """A frame the loop has no picture of (it failed in the tracker): read again, as the after pass does."""
        try:
            f = VideoFrames(self.seq.frames)[i]
            return f.rgb, f.K
        except Exception:  # noqa: BLE001 — drawn black, as the after pass draws it
            return None, None

    def _feed(self) -> None:
        """The pose rows as the pose CSV holds them, to the label streams."""
        fr = np.array([r[0] for r in self._rows])
        rows = pose_rows_as_read(fr, fr / self.fps, np.array([r[1] for r in self._rows]),
                                 np.stack([r[2] for r in self._rows]), np.stack([r[3] for r in self._rows]))
        self._rows = []
        for s, _, _ in self.streams:
            s.add(rows)
            s.update()

    def _release(self, now: int) -> None:
        ready = self.col.gaze_final_until()
        labels = min(s.final for s, _, _ in self.streams) if self.n_tracked >= self.need else 0
        ready = min(ready, labels)
        while self.buffer and self.buffer[0][0] < ready:
            i, rgb, K = self.buffer.popleft()
            self.bytes -= 0 if rgb is None else np.asarray(rgb).nbytes
            codes = tuple(s.label(i) for s, _, _ in self.streams)
            self.drawn[i] = codes
            self.inline_frames += 1
            self.max_lag = max(self.max_lag, now - i)
            labels = [_label(str(d.classes_[c]), mode) for (_, mode, d), c in zip(self.streams, codes) if c > 0]
            G = self.col.G[i]
            O = np.where(np.isfinite(G), self.col.origin[i], np.nan)
            self._put((rgb, K, self.drawing.args(i, G, O, labels)))
        for s, _, _ in self.streams:
            s.release(ready)

    def _put(self, item) -> None:
        if self.error is not None:
            raise self.error
        if self._thread is None:
            self._thread = threading.Thread(target=self._draw, name="video-drawing", daemon=True)
            self._thread.start()
        self._q.put(item)

    def _draw(self) -> None:
        while True:
            item = self._q.get()
            if item is None:
                return
            if self.error is None:
                c0 = time.thread_time()
                try:
                    rgb, K, args = item
                    self.vid.add(rgb, K, **args)
                except BaseException as e:  # noqa: BLE001 — reported after the loop
                    self.error = e
                self.draw_cpu_s += time.thread_time() - c0  # only this thread writes it

    def _stop(self) -> None:
        self.active = False
        self.buffer.clear()
        self.bytes = 0

    def cpu_s(self) -> float:
        """CPU seconds of the drawing and encoding threads so far."""
        return self.draw_cpu_s + self.vid.encode_cpu_s

    # ------------------------------------------------------------------ after the loop
    def finish(self, a, frames_ahead: int, G, O, events: list, out_dir: Path, m: int) -> dict:
        """The frames still waiting drawn with the final gaze and events, the rest after a full buffer
        written as the after pass does, the drawn labels checked against the events, ``analysis_frame.png``.
        Returns the metrics; ``video_mode`` says what ran (``after`` when the video had to be written again)."""
        if self.failed is None and self.error is None:
            for i, rgb, K in self.buffer:
                if i < m:
                    self._put((rgb, K, self.drawing.args(i, G[i], O[i], event_labels(events, i))))
        self.buffer.clear()
        if self._thread is not None:
            self._q.put(None)
            self._thread.join()
        if self.error is not None:
            try:
                self.vid.close()
            finally:
                raise self.error
        out = {"video_inline_frames": self.inline_frames, "video_buffer_peak_mb": self.peak_bytes / 2**20,
               "video_max_lag_frames": self.max_lag}
        if self.failed is None:
            mismatch = self._mismatched(events, m)
            out["video_label_mismatch_frames"] = mismatch
            if not mismatch:
                mode = "inline"
                if self.fallback_from is not None:  # the frames after a full buffer: read again, as after
                    write_video_after(a, self.seq, frames_ahead, self.drawing, G, O, events, out_dir, m, self.path,
                                      self.vid, self.fallback_from)
                    mode = f"inline until frame {self.fallback_from}, then after"
                self.vid.close()
                snap = snapshot_frame(a, events, m)
                if snap % self.vid.every == 0:
                    f = VideoFrames(self.seq.frames)
                    try:
                        fr = f[snap]
                        rgb, K = fr.rgb, fr.K
                    except Exception:  # noqa: BLE001 — as the after pass: a black "lost" picture
                        rgb, K = None, self.K0 if self.K0 is not None else np.eye(3)
                    img = self.vid.picture(rgb, K, **self.drawing.args(snap, G[snap], O[snap], event_labels(events, snap)))
                    cv2.imwrite(str(out_dir / "analysis_frame.png"), img)
                out.update({"video": str(self.path), "video_frames": self.vid.frames, "snapshot_frame": snap,
                            "video_mode": mode})
                return out
            log.warning("inline video: the labels drawn on %d frames differ from the final events; "
                        "the video is written again after the loop", mismatch)
        self.vid.close()
        out.update(write_video_after(a, self.seq, frames_ahead, self.drawing, G, O, events, out_dir, m, self.path))
        out["video_mode"] = "after (inline " + ("failed)" if self.failed is not None else "labels differed)")
        return out

    def _mismatched(self, events: list, m: int) -> int:
        """Frames drawn during the loop whose labels differ from those of the final events."""
        if not self.inline_frames:
            return 0
        names = [[str(x) for x in d.classes_] for _, _, d in self.streams]
        final = np.zeros((m, len(self.streams)), np.int64)
        for e in events:
            k = next((j for j, (_, mode, _) in enumerate(self.streams) if mode == e["mode"]), None)
            if k is not None and e["label"] in names[k]:
                final[e["start_frame"]:min(e["end_frame"], m - 1) + 1, k] = names[k].index(e["label"])
        drawn = self.drawn[:m].astype(np.int64)
        was = drawn[:, 0] >= 0
        return int((final[was] != drawn[was]).any(axis=1).sum())
