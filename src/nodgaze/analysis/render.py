"""The analysis pictures: the annotated MP4 (head axes and the fitted model projected with the estimated
pose, gaze rays, event labels, tracking state) and the summary PNG (pose traces with events shaded, gaze).

Video through OpenCV's ``VideoWriter`` (MPEG-4 part 2, ``mp4v``), which needs no external program;
``ffprobe`` (Debian ``ffmpeg``, scripts/install.sh) checks it in the tests when it is installed.
"""

from __future__ import annotations

import queue
import threading
import time
from pathlib import Path

import cv2
import numpy as np

from nodgaze.headpose.outputs import rgb_to_bgr

__all__ = ["AnnotatedVideo", "summary_figure", "EVENT_COLOURS"]

EVENT_COLOURS = {"nod": (0.12, 0.47, 0.71), "shake": (1.0, 0.5, 0.05)}
AXIS_MM = 70.0
RAY_MM = 180.0


def _project(K, X):
    X = np.asarray(X, dtype=np.float64)
    z = np.maximum(X[..., 2:3], 1e-6)
    return X[..., :2] / z * [K[0, 0], K[1, 1]] + K[:2, 2]


class AnnotatedVideo:
    """``<run>/<name>_analysis.mp4``: one annotated frame per input frame (every ``every``-th)."""

    def __init__(self, path: Path, fps: float, every: int = 1, max_width: int = 960, background: bool = True):
        self.path, self.fps, self.every, self.max_width = Path(path), float(fps), max(int(every), 1), int(max_width)
        self.writer, self.size, self.frames = None, None, 0
        # background: the frames are encoded in a thread of their own (cv2 releases the GIL while encoding),
        # in order, while the next ones are drawn; a bounded queue keeps memory flat
        self.background = bool(background)
        self._queue: queue.Queue | None = None
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self.encode_cpu_s = 0.0  # CPU seconds of the encoder thread (the frame loop's profile, inline video)
        self.last = None

    def _encode(self) -> None:
        while True:
            img = self._queue.get()
            if img is None:
                return
            if self._error is None:
                c0 = time.thread_time()
                try:
                    self.writer.write(img)
                except BaseException as e:  # noqa: BLE001 — raised in the drawing thread
                    self._error = e
                self.encode_cpu_s += time.thread_time() - c0  # only this thread writes it

    def _write(self, img: np.ndarray) -> None:
        if self._error is not None:
            raise self._error
        if not self.background:
            self.writer.write(img)
            return
        if self._thread is None:
            self._queue = queue.Queue(maxsize=8)
            self._thread = threading.Thread(target=self._encode, name="video-encoder", daemon=True)
            self._thread.start()
        self._queue.put(img)

    def add(self, rgb: np.ndarray, K: np.ndarray, *, index: int, **drawn) -> None:
        """Frame ``index`` drawn (:meth:`picture`) and encoded; a frame off the ``every`` grid is skipped."""
        if index % self.every:
            return
        img = self.picture(rgb, K, index=index, **drawn)
        if self.writer is None:
            self.size = (img.shape[1], img.shape[0])
            self.writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps / self.every,
                                          self.size)
            if not self.writer.isOpened():
                raise OSError(f"{self.path}: OpenCV could not open an mp4v video writer")
        if (img.shape[1], img.shape[0]) != self.size:
            img = cv2.resize(img, self.size)
        self._write(img)
        self.frames += 1
        self.last = img

    def picture(self, rgb: np.ndarray, K: np.ndarray, *, index: int, time_s: float, tracked: bool, status: str,
                R=None, t=None, vertices=None, landmarks=None, gaze_origin=None, gaze_dir=None, true_gaze=None,
                labels=(), legend: str = "") -> np.ndarray:
        """The annotated BGR picture of one frame (at the video's size once it has one; a pure function of
        its arguments, so a frame drawn again is the same picture)."""
        img = rgb_to_bgr(rgb) if rgb is not None else None
        if img is None:  # an unreadable frame: a black picture that says so
            h, w = self.size[::-1] if self.size else (480, 640)
            img = np.zeros((h, w, 3), np.uint8)
        H, W = img.shape[:2]
        K = np.asarray(K, np.float64)
        if tracked and R is not None:
            if vertices is not None:
                P = vertices[::9] @ R.T + t
                uv = np.rint(_project(K, P[P[:, 2] > 1])).astype(int)
                ok = (uv[:, 0] >= 0) & (uv[:, 0] < W) & (uv[:, 1] >= 0) & (uv[:, 1] < H)
                img[uv[ok, 1], uv[ok, 0]] = (0.55 * img[uv[ok, 1], uv[ok, 0]] + [0, 110, 0]).astype(np.uint8)
            if landmarks is not None:
                for u, v in np.asarray(landmarks):
                    if np.isfinite(u) and np.isfinite(v):
                        cv2.circle(img, (int(round(u)), int(round(v))), 1, (0, 0, 255), -1)
            o = _project(K, t[None])[0]
            for k, col in enumerate(((0, 0, 255), (0, 255, 0), (255, 0, 0))):  # head x, y, z axes: red, green, blue
                e = _project(K, (t + AXIS_MM * R[:, k])[None])[0]
                if np.isfinite(e).all() and np.isfinite(o).all():
                    cv2.line(img, tuple(np.rint(o).astype(int)), tuple(np.rint(e).astype(int)), col, 2, cv2.LINE_AA)
        for rays, col, width in ((true_gaze, (255, 255, 255), 1), ((gaze_origin, gaze_dir), (0, 255, 255), 2)):
            if rays is None or rays[0] is None:
                continue
            for o3, d3 in zip(*rays):
                if np.isfinite(o3).all() and np.isfinite(d3).all():
                    a, b = _project(K, np.stack([o3, o3 + RAY_MM * d3]))
                    cv2.line(img, tuple(np.rint(a).astype(int)), tuple(np.rint(b).astype(int)), col, width, cv2.LINE_AA)
        cv2.rectangle(img, (0, 0), (W, 24), (0, 0, 0), -1)
        cv2.putText(img, f"{index:5d}  {time_s:7.2f} s  {status[:28]}", (6, 17), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (255, 255, 255) if tracked else (80, 80, 255), 1, cv2.LINE_AA)
        x = W - 8
        for text, rgbcol in reversed(list(labels)):
            bgr = tuple(int(255 * c) for c in rgbcol[::-1])
            (tw, _), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.55, 2)
            x -= tw
            cv2.putText(img, text, (x, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.55, bgr, 2, cv2.LINE_AA)
            x -= 12
        if legend:
            cv2.putText(img, legend, (6, H - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (230, 230, 230), 1, cv2.LINE_AA)
        if W > self.max_width:
            img = cv2.resize(img, (self.max_width, int(round(H * self.max_width / W))), interpolation=cv2.INTER_AREA)
        if self.size is not None and (img.shape[1], img.shape[0]) != self.size:
            img = cv2.resize(img, self.size)
        return img

    def close(self) -> None:
        """Encode what is queued, close the file; an encoding error is raised here."""
        if self._thread is not None:
            self._queue.put(None)
            self._thread.join()
            self._thread = None
        if self.writer is not None:
            self.writer.release()
            self.writer = None
        if self._error is not None:
            err, self._error = self._error, None
            raise err


def _shade(ax, events, n_frames, fps, truth=False):
    for e in events:
        col = EVENT_COLOURS[e["label"]]
        a, b = e["start_frame"] / fps, (e["end_frame"] + 1) / fps
        if truth:
            ax.axvspan(a, b, ymin=0.0, ymax=0.06, color=col, alpha=0.9, lw=0)
        else:
            if e["mode"] == "offline":
                ax.axvspan(a, b, facecolor=col, alpha=0.18, lw=0)
            else:
                ax.axvspan(a, b, facecolor="none", hatch="///", edgecolor=col, alpha=0.5, lw=0)


def summary_figure(time_s, tracked, euler_deg, gaze_pitchyaw_deg, events, fps, true_euler_deg=None,
                   true_gaze_deg=None, true_events=None, title=""):
    """Head yaw / pitch / roll and gaze pitch / yaw (mean of the two eyes) against time; detected nods
    (blue) and shakes (orange) shaded (offline filled, online hatched), annotated ones as bars at the bottom,
    lost frames grey; dashed = ground truth where known."""
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    n = len(time_s)
    fig, axes = plt.subplots(5, 1, figsize=(11, 8.2), sharex=True)
    names = ["head yaw", "head pitch", "head roll", "gaze pitch", "gaze yaw"]
    series = [euler_deg[:, 0], euler_deg[:, 1], euler_deg[:, 2], gaze_pitchyaw_deg[:, 0], gaze_pitchyaw_deg[:, 1]]
    truths = [None] * 5
    if true_euler_deg is not None:
        truths[:3] = [true_euler_deg[:, 0], true_euler_deg[:, 1], true_euler_deg[:, 2]]
    if true_gaze_deg is not None:
        truths[3:] = [true_gaze_deg[:, 0], true_gaze_deg[:, 1]]
    lost = ~np.asarray(tracked, bool)
    for ax, name, y, yt in zip(axes, names, series, truths):
        _shade(ax, events, n, fps)
        if true_events:
            _shade(ax, true_events, n, fps, truth=True)
        if lost.any():
            ax.fill_between(time_s, 0, 1, where=lost, transform=ax.get_xaxis_transform(), color="0.6", alpha=0.4, lw=0)
        if yt is not None:
            ax.plot(time_s, yt, "k--", lw=0.8, label="truth")
        ax.plot(time_s, y, color="k" if yt is None else "tab:red", lw=1.0, label="estimated")
        ax.set_ylabel(f"{name} (°)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    handles = [Patch(color=EVENT_COLOURS["nod"], alpha=0.35, label="nod (detected)"),
               Patch(color=EVENT_COLOURS["shake"], alpha=0.35, label="shake (detected)"),
               Patch(facecolor="white", edgecolor="0.3", hatch="///", label="online detection"),
               Patch(color="0.6", alpha=0.4, label="lost")]
    if true_events:
        handles.append(Patch(color="0.2", label="annotated (bottom bars)"))
    if any(t is not None for t in truths):
        handles += [plt.Line2D([], [], color="tab:red", label="estimated"),
                    plt.Line2D([], [], color="k", ls="--", label="truth")]
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=7, frameon=False,
               bbox_to_anchor=(0.5, 0.965))
    if title:
        fig.suptitle(title, fontsize=10, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig
