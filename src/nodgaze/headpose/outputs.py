"""What a HeadFusion run writes per sequence (thesis §3.6.3): poses, per-frame errors, meshes, overlay video.

- ``<seq>.pose.csv`` (format in docs/conventions.md), appended and flushed every ``flush_every`` frames, so a
  failure keeps the frames done;
- ``<seq>.errors.csv``: per-frame yaw/pitch/roll/mean errors, the GT pose indicator and the status (read
  back by :mod:`nodgaze.headpose.report` for the paired z-tests);
- ``<seq>_reconstruction.ply`` (the reconstruction **r**, §3.5.2) and ``<seq>_3dmm.ply`` (the fitted
  3DMM **m**);
- ``<seq>_overlay.mp4``: the fitted 3DMM projected with the estimated pose.

:class:`SequenceWriter` is an observer of :meth:`nodgaze.headpose.tracker.HeadFusionTracker.run`.
"""

from __future__ import annotations

import csv
from pathlib import Path

import cv2
import numpy as np

from nodgaze.headpose import metrics as M
from nodgaze.headpose.types import FrameResult, RGBDSequence
from nodgaze.posedata.pose_csv import PoseCsvAppender


def rgb_to_bgr(rgb) -> np.ndarray:
    """A new contiguous BGR copy of an RGB image for OpenCV's drawing and video writing: ``cv2.cvtColor``
    for 8-bit 3-channel images (0.04 ms at 640x480, where the strided numpy copy of ``rgb[:, :, ::-1]`` took
    2 ms; the same pixels), that copy otherwise."""
    a = np.asarray(rgb)
    if a.dtype == np.uint8 and a.ndim == 3 and a.shape[2] == 3:
        return cv2.cvtColor(np.ascontiguousarray(a), cv2.COLOR_RGB2BGR)
    return np.ascontiguousarray(a[:, :, ::-1]).copy()

__all__ = ["write_errors_csv", "read_errors_csv", "write_ply", "Overlay", "SequenceWriter"]


def write_errors_csv(path: Path, frames, tracked, err, status, pose_deg) -> None:
    """Per-frame errors; ``pose_deg`` = the GT pose indicator max(|yaw|, |pitch|, |roll|) of Fig. 3.10b."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "tracked", "yaw_err_deg", "pitch_err_deg", "roll_err_deg", "mean_err_deg", "pose_deg",
                    "status"])
        for f, tr, e, p, s in zip(frames, tracked, err, pose_deg, status):
            w.writerow([int(f), int(tr)] + [f"{x:.4f}" if np.isfinite(x) else "nan" for x in (*e, np.mean(e), p)]
                       + [s])


def read_errors_csv(run_dir: Path, column: str = "mean_err_deg") -> dict:
    """``{(sequence, frame): value}`` of one column of a run's ``*.errors.csv`` files."""
    out = {}
    for p in sorted(Path(run_dir).glob("*.errors.csv")):
        seq = p.name[: -len(".errors.csv")]
        with open(p) as fh:
            for row in csv.DictReader(fh):
                if column in row:
                    out[(seq, int(row["frame"]))] = float(row[column])
    return out


def write_ply(path: Path, vertices: np.ndarray, triangles: np.ndarray) -> bool:
    """A triangle mesh as PLY (Open3D); False when there is nothing to write."""
    if len(vertices) == 0 or len(triangles) == 0:
        return False
    # in function: open3d adds ~1.0 s to start-up (python -X importtime)
    import open3d as o3d

    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(vertices, np.float64)),
                                     o3d.utility.Vector3iVector(np.asarray(triangles, np.int32)))
    mesh.compute_vertex_normals()
    return bool(o3d.io.write_triangle_mesh(str(path), mesh))


class Overlay:
    """``<seq>_overlay.mp4``: the fitted 3DMM's vertices (green) and landmarks (red) projected with the
    estimated pose, ground-truth landmarks (blue) when known, tracking status in the corner."""

    def __init__(self, path: Path, fps: float, every: int = 1):
        self.path, self.fps, self.every, self.writer = path, fps, max(int(every), 1), None

    def add(self, frame, result: FrameResult, vertices: np.ndarray | None) -> None:
        if frame.index % self.every:
            return
        img = rgb_to_bgr(frame.rgb)
        H, W = img.shape[:2]
        if self.writer is None:
            self.writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (W, H))
        K = np.asarray(frame.K, np.float64)
        if result.tracked and vertices is not None:
            P = vertices[::7] @ result.R_cam_head.T + result.t_cam_head
            P = P[P[:, 2] > 1]
            uv = np.rint(P[:, :2] / P[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]).astype(int)
            ok = (uv[:, 0] >= 0) & (uv[:, 0] < W) & (uv[:, 1] >= 0) & (uv[:, 1] < H)
            img[uv[ok, 1], uv[ok, 0]] = (0, 255, 0)
        for pts, col in ((frame.landmarks_2d, (255, 128, 0)), (result.landmarks_2d if result.tracked else None, (0, 0, 255))):
            if pts is None:
                continue
            for u, v in np.asarray(pts):
                if np.isfinite(u) and np.isfinite(v):
                    cv2.circle(img, (int(round(u)), int(round(v))), 2, col, -1)
        cv2.putText(img, f"{frame.index} {result.status[:40]}", (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (255, 255, 255) if result.tracked else (0, 0, 255), 1)
        self.writer.write(img)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()


class SequenceWriter:
    """Observer of one sequence's tracking (module docstring): ``writer(i, frame, result)`` per frame,
    :meth:`close` (always: flushes the poses done so far, closes the video), :meth:`finish` (after a
    complete run: errors CSV and meshes). ``writer`` (a ResultsWriter) gets ``<seq>/error_deg`` scalars."""

    def __init__(self, seq: RGBDSequence, tracker, out_dir: Path, writer=None, flush_every: int = 25,
                 video: bool = True, video_every: int = 1, keep_frames: bool = True):
        n = len(seq)
        self.seq, self.tracker, self.out_dir, self.writer = seq, tracker, Path(out_dir), writer
        self.flush_every = int(flush_every)
        # keep_frames=False (the analysis): only the rows not yet in the pose CSV are held (a buffer of
        # flush_every rows, indexed modulo its length), so memory does not grow with the recording;
        # finish() (errors CSV over all frames) then is not available
        self.keep_frames = bool(keep_frames) or not self.flush_every
        rows = n if self.keep_frames else max(self.flush_every, 1)
        self._rows = rows
        self.R = np.full((rows, 3, 3), np.nan)
        self.t = np.full((rows, 3), np.nan)
        self.tracked = np.zeros(rows, bool)
        self.gt_landmarks = np.full((n, 68, 2), np.nan) if self.keep_frames else None
        self.gt_R = seq.gt_R if seq.gt_R is not None else None
        self.overlay = Overlay(self.out_dir / f"{seq.name}_overlay.mp4", seq.fps, video_every) if video else None
        self.done = 0
        self.written = 0  # rows already in the pose CSV (appended, never rewritten)
        self.poses = None  # the pose CSV appender, opened at the first flush

    def __call__(self, i: int, frame, res: FrameResult) -> None:
        ok = bool(res.tracked) and np.isfinite(res.R_cam_head).all() and np.isfinite(res.t_cam_head).all()
        j = i % self._rows
        self.tracked[j] = ok
        self.R[j], self.t[j] = (res.R_cam_head, res.t_cam_head) if ok else (np.nan, np.nan)
        if self.gt_landmarks is not None and frame is not None and frame.landmarks_2d is not None:
            self.gt_landmarks[i] = frame.landmarks_2d
        if self.writer is not None and ok and self.gt_R is not None and np.isfinite(self.gt_R[i]).all():
            e = M.euler_errors_deg(self.R[j], self.gt_R[i])[0]
            self.writer.add_scalar(f"{self.seq.name}/error_deg", float(e.mean()), i)
        if self.overlay is not None and frame is not None:
            self.overlay.add(frame, res, getattr(self.tracker, "vertices", None) if ok else None)
        self.done = i + 1
        if self.flush_every and self.done % self.flush_every == 0:
            self._flush(self.done)

    def _flush(self, upto: int) -> None:
        if self.poses is None:
            self.poses = PoseCsvAppender(self.out_dir / f"{self.seq.name}.pose.csv")
        idx = np.arange(self.written, upto)
        j = idx % self._rows
        self.poses.append(idx, idx / self.seq.fps, self.tracked[j], self.R[j], self.t[j])
        self.written = upto

    def close(self) -> None:
        self._flush(self.done)
        self.poses.close()
        if self.writer is not None:  # an interrupted run still says how far it got
            self.writer.write_metrics({f"{self.seq.name}/frames_done": self.done}, tensorboard=False)
        if self.overlay is not None:
            self.overlay.close()
            self.overlay = None

    def finish(self, status: list) -> np.ndarray:
        """Errors CSV and meshes; returns the per-frame ``(N, 3)`` yaw/pitch/roll errors."""
        n = len(self.seq)
        if not self.keep_frames:
            raise RuntimeError("SequenceWriter(keep_frames=False) keeps no per-frame poses: finish() needs them")
        gt_R = self.gt_R if self.gt_R is not None else np.full((n, 3, 3), np.nan)
        err = M.euler_errors_deg(np.where(self.tracked[:, None, None], self.R, np.nan), gt_R)
        write_errors_csv(self.out_dir / f"{self.seq.name}.errors.csv", np.arange(n), self.tracked, err, status,
                         M.pose_indicator_deg(gt_R))
        tracker = self.tracker
        if hasattr(tracker, "wait_for_fitting"):
            tracker.wait_for_fitting()
        rv, rf = tracker.mesh()
        write_ply(self.out_dir / f"{self.seq.name}_reconstruction.ply", rv, rf)
        fm = getattr(tracker, "fm", None)
        if fm is not None and getattr(tracker, "vertices", None) is not None:
            write_ply(self.out_dir / f"{self.seq.name}_3dmm.ply", tracker.vertices, fm.triangles)
        return err
