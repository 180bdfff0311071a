"""What ``analyze.py input=...`` reads (docs/analysis.md): an RGB-D sequence folder, a BIWI sequence
folder, or a video file, with the ground truth a folder may carry.

- a folder with ``intrinsics.yaml``: the generic RGB-D layout (:mod:`nodgaze.headpose.io.rgbd_folder`);
  ground truth from its ``*.pose.csv`` (head pose), ``<name>.gestures.csv`` (nods, shakes) and
  ``gaze.csv`` (the embedded conversation's gaze, :mod:`nodgaze.synth.rgbd.conversation`);
- a folder with ``depth.cal``: a BIWI sequence (:mod:`nodgaze.headpose.io.biwi`; head-pose truth, rotation
  only);
- a file (``.mp4 .avi .mov .mkv .webm .m4v``): frames through OpenCV's ``VideoCapture``, no depth; the
  camera intrinsics are ``analysis.camera``, else a sidecar ``<stem>.intrinsics.yaml`` (fx, fy, cx, cy),
  else focal length = image width with a centred principal point; truth, where present, from the
  sidecars ``<stem>.pose.csv`` (head pose) and ``<stem>.gestures.csv``
  (:func:`video_from_rgbd_folder` writes an RGB-D folder's frames as such a video).

Unreadable frames are not fatal: the readers turn them into frames marked ``bad_frame: ...`` (RGB-D,
BIWI) or the video reader raises for that frame, which the frame loop records as lost.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
import shutil

import cv2
import numpy as np
import yaml

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.headpose.io.biwi import read_biwi_sequence
from nodgaze.headpose.io.rgbd_folder import read_intrinsics, read_rgbd_folder
from nodgaze.headpose.types import RGBDFrame, RGBDSequence
from nodgaze.posedata.pose_csv import read_gestures_csv, read_pose_csv

__all__ = ["Recording", "VideoFrames", "open_input", "video_from_rgbd_folder", "VIDEO_SUFFIXES"]

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v")


@dataclass
class Recording:
    """An opened input: the frames (an :class:`RGBDSequence`), whether they carry depth, and the truth."""

    name: str
    kind: str  # "rgbd_folder" | "biwi" | "video"
    path: Path
    sequence: RGBDSequence
    has_depth: bool
    gestures: list | None = None  # annotated nods / shakes (nodgaze.posedata.pose_csv.Gesture)
    gaze_folder: Path | None = None  # holds gaze.csv
    extra: dict = field(default_factory=dict)


class VideoFrames:
    """Frames of a video file, read in order through ``cv2.VideoCapture`` (random access seeks)."""

    def __init__(self, path: Path, K: np.ndarray | None, max_frames: int | None = None, fps: float | None = None):
        self.path = Path(path)
        cap = cv2.VideoCapture(str(self.path))
        if not cap.isOpened():
            raise DataError(self.path, "OpenCV cannot open this video file")
        ok, first = cap.read()
        if not ok or first is None:
            cap.release()
            raise DataError(self.path, "no frame could be decoded")
        self.height, self.width = first.shape[:2]
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        if n <= 0:  # some containers do not say: count by decoding
            n = 1
            while cap.grab():
                n += 1
        self.fps = float(fps or cap.get(cv2.CAP_PROP_FPS) or 30.0)
        cap.release()
        self.n = min(n, int(max_frames)) if max_frames else n
        f = float(self.width)
        self.K = np.asarray(K, dtype=np.float64) if K is not None else \
            np.array([[f, 0.0, self.width / 2.0], [0.0, f, self.height / 2.0], [0.0, 0.0, 1.0]])
        self._cap, self._next = None, 0

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, i: int) -> RGBDFrame:
        if not 0 <= i < self.n:
            raise IndexError(i)
        if self._cap is None or i != self._next:
            if self._cap is None:
                self._cap = cv2.VideoCapture(str(self.path))
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, i)
        ok, bgr = self._cap.read()
        self._next = i + 1
        if not ok or bgr is None:
            raise DataError(self.path, f"frame {i} could not be decoded")
        return RGBDFrame(index=i, time_s=i / self.fps, rgb=cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB),
                         depth=np.zeros(bgr.shape[:2], np.float32), K=self.K, source=f"{self.path.name}#{i}")

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


def _camera_K(camera) -> np.ndarray | None:
    if camera is None or camera.get("fx") is None:
        return None
    vals = {k: camera.get(k) for k in ("fx", "fy", "cx", "cy")}
    if any(v is None for v in vals.values()):
        raise ConfigError("analysis.camera", "give all of fx, fy, cx, cy (pixels), or fx: null for the default")
    return np.array([[vals["fx"], 0.0, vals["cx"]], [0.0, vals["fy"], vals["cy"]], [0.0, 0.0, 1.0]], dtype=np.float64)


def open_input(path: str | Path, max_frames: int | None = None, camera=None, fps: float | None = None) -> Recording:
    """The :class:`Recording` of ``path`` (module docstring); a :class:`DataError` naming it otherwise."""
    p = Path(str(path)).expanduser()
    if not p.exists():
        raise DataError(p, "input not found (an RGB-D folder with intrinsics.yaml, a BIWI sequence folder with "
                           "depth.cal, or a video file)")
    if p.is_dir() and (p / "intrinsics.yaml").is_file():
        seq = read_rgbd_folder(p, max_frames=max_frames)
        g = p / f"{seq.name}.gestures.csv"
        return Recording(seq.name, "rgbd_folder", p, seq, True, read_gestures_csv(g) if g.is_file() else None,
                         p if (p / "gaze.csv").is_file() else None)
    if p.is_dir() and (p / "depth.cal").is_file():
        seq = read_biwi_sequence(p, max_frames=max_frames)
        return Recording(seq.name, "biwi", p, seq, True)
    if p.is_file() and p.suffix.lower() in VIDEO_SUFFIXES:
        K = _camera_K(camera)
        side = p.with_name(p.stem + ".intrinsics.yaml")
        if K is None and side.is_file():  # the sidecar camera (analysis.camera wins when given)
            ci = read_intrinsics(side)
            K = np.asarray(ci.K, dtype=np.float64)
        frames = VideoFrames(p, K, max_frames, fps)
        gt_R = gt_t = None
        truth = p.with_name(p.stem + ".pose.csv")
        if truth.is_file():  # head-pose truth beside the video (docs/conventions.md; frame = 0-based)
            ps = read_pose_csv(truth)
            n = len(frames)
            gt_R, gt_t = np.full((n, 3, 3), np.nan), np.full((n, 3), np.nan)
            sel = (ps.frame >= 0) & (ps.frame < n) & ps.tracked
            gt_R[ps.frame[sel]], gt_t[ps.frame[sel]] = ps.R[sel], ps.t[sel]
        seq = RGBDSequence(name=p.stem, frames=frames, fps=frames.fps, gt_R=gt_R, gt_t=gt_t)
        g = p.with_name(p.stem + ".gestures.csv")
        return Recording(p.stem, "video", p, seq, False, read_gestures_csv(g) if g.is_file() else None)
    if p.is_dir():
        raise DataError(p, "not a sequence folder: neither intrinsics.yaml (RGB-D layout, docs/headpose.md) nor "
                           "depth.cal (BIWI) is in it")
    raise DataError(p, f"unknown input type {p.suffix!r}: expected a folder or a video file ({', '.join(VIDEO_SUFFIXES)})")


def video_from_rgbd_folder(seq_dir: str | Path, out: str | Path, fourcc: str = "mp4v") -> Path:
    """Write the RGB frames of an RGB-D folder (docs/headpose.md) as a video ``out`` with its sidecars:
    ``<stem>.intrinsics.yaml`` (the RGB camera), ``<stem>.pose.csv`` and ``<stem>.gestures.csv`` where the
    folder has them, so that ``analyze.py input=<out>`` measures the RGB-only pose on the *same frames*
    HeadFusion sees with depth. Returns ``out``.

    ``python -m nodgaze.analysis.inputs SEQ_DIR OUT.mp4``."""
    seq_dir, out = Path(seq_dir), Path(out)
    seq = read_rgbd_folder(seq_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    first = np.asarray(seq.frames[0].rgb)
    h, w = first.shape[:2]
    vw = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*fourcc), float(seq.fps), (w, h))
    if not vw.isOpened():
        raise DataError(out, f"OpenCV cannot write a {fourcc} video here")
    try:
        for i in range(len(seq)):
            vw.write(np.ascontiguousarray(np.asarray(seq.frames[i].rgb, dtype=np.uint8)[:, :, ::-1]))
    finally:
        vw.release()
    K = np.asarray(seq.frames[0].K, dtype=float)
    (out.with_name(out.stem + ".intrinsics.yaml")).write_text(yaml.safe_dump(
        {"fx": float(K[0, 0]), "fy": float(K[1, 1]), "cx": float(K[0, 2]), "cy": float(K[1, 2]), "width": int(w),
         "height": int(h), "fps": float(seq.fps)}))
    poses = sorted(seq_dir.glob("*.pose.csv"))
    if poses:
        shutil.copyfile(poses[0], out.with_name(out.stem + ".pose.csv"))
    g = seq_dir / f"{seq.name}.gestures.csv"
    if g.is_file():
        shutil.copyfile(g, out.with_name(out.stem + ".gestures.csv"))
    return out


if __name__ == "__main__":
    import sys

    if len(sys.argv) != 3:
        sys.exit("usage: python -m nodgaze.analysis.inputs RGBD_SEQUENCE_DIR OUT.mp4")
    print(video_from_rgbd_folder(sys.argv[1], sys.argv[2]))
