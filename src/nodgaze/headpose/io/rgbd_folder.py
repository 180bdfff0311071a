"""A generic RGB-D sequence folder (docs/headpose.md "Data"; what any RGB-D camera recording can be turned into).

Layout::

    <seq>/
      intrinsics.yaml      fx, fy, cx, cy, width, height of the RGB camera (pixels); optional:
                           fps (default 30),
                           depth_registered (default true: depth pixels are already in the RGB grid),
                           depth_intrinsics {fx, fy, cx, cy, width, height} and
                           depth_to_rgb {R: 3x3 rows, t: [x, y, z] mm} with X_rgb = R @ X_depth + t
                           (needed when depth_registered is false; registration as for BIWI)
      rgb/<stem>.png       8-bit colour frames; frame order = sorted file names
      depth/<stem>.png     16-bit depth in millimetres, 0 = no measurement, same stems as rgb/
      *.pose.csv           optional ground truth, docs/conventions.md format (``nodgaze.posedata.pose_csv``); ``frame`` =
                           0-based position in the sorted frame list; rows with tracked = 0 mean "no GT";
                           R, t map the SFM head frame to the RGB camera (docs/conventions.md)
      segments.csv         optional annotations ``start_frame,end_frame,label`` (end inclusive), label e.g.
                           ``occlusion`` (at least half of the face hidden, thesis §3.6.3) or ``speaking``
      landmarks_2d.npy     optional ``(N, 68, 2)`` float iBUG landmarks in pixels, NaN = not visible
                           (the synthetic generator writes them; an oracle detector can use them)

The synthetic generator (:mod:`nodgaze.synth.rgbd`) writes exactly this layout. Frames load lazily; an
unreadable frame becomes an empty (lost) frame with ``source = "bad_frame: ..."`` unless
``on_error="raise"``. Folder-level problems (no intrinsics, NaN intrinsics, rgb/depth stems that do not
match, a malformed pose CSV or segments file) raise :class:`~nodgaze.core.errors.DataError`.
"""

from __future__ import annotations

import logging
import tokenize
from pathlib import Path

import cv2
import numpy as np
import yaml

from nodgaze.core.errors import DataError, read_text
from nodgaze.geometry import is_rotation_matrix
from nodgaze.headpose.io.registration import register_depth
from nodgaze.headpose.types import RGBDFrame, RGBDSequence, Segment
from nodgaze.posedata.pose_csv import read_pose_csv

log = logging.getLogger(__name__)

MAX_PIXELS = 1 << 26  # width x height of intrinsics.yaml at most (an 8K frame is 2^25)

__all__ = ["RGBDFolderIntrinsics", "read_intrinsics", "read_segments", "write_segments", "read_rgbd_folder",
           "write_rgbd_frame"]


class RGBDFolderIntrinsics:
    """Parsed ``intrinsics.yaml``: ``K (3, 3)``, ``width``, ``height``, ``fps``, and for unregistered depth
    ``K_depth``, ``depth_size (h, w)``, ``R``, ``t``."""

    def __init__(self, K, width, height, fps=30.0, registered=True, K_depth=None, depth_size=None, R=None, t=None):
        self.K, self.width, self.height, self.fps = K, int(width), int(height), float(fps)
        self.registered = registered
        self.K_depth, self.depth_size, self.R, self.t = K_depth, depth_size, R, t


def _num(path, d, key, positive=False):
    if key not in d:
        raise DataError(path, f"missing key '{key}'")
    try:
        v = float(d[key])
    except (TypeError, ValueError, OverflowError):
        raise DataError(path, f"'{key}' is not a number: {str(d[key])[:80]!r}") from None
    if not np.isfinite(v) or (positive and v <= 0):
        raise DataError(path, f"'{key}' must be {'positive and ' if positive else ''}finite, got {d[key]!r}")
    return v


def _pinhole(path, d):
    fx, fy = _num(path, d, "fx", True), _num(path, d, "fy", True)
    cx, cy = _num(path, d, "cx"), _num(path, d, "cy")
    w, h = _num(path, d, "width", True), _num(path, d, "height", True)
    if w != int(w) or h != int(h) or w * h > MAX_PIXELS:
        raise DataError(path, f"width, height must be whole pixels, at most {MAX_PIXELS} in all; got {w} x {h}")
    return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]]), int(w), int(h)


def read_intrinsics(path: str | Path) -> RGBDFolderIntrinsics:
    """Read ``intrinsics.yaml`` (module docstring); :class:`DataError` names the key that is wrong."""
    path = Path(path)
    if not path.is_file():
        raise DataError(path, "intrinsics file not found")
    try:
        d = yaml.safe_load(read_text(path, "intrinsics file"))
    except (yaml.YAMLError, ValueError, RecursionError) as e:  # ValueError: an int too long for int()
        raise DataError(path, f"not valid YAML ({str(e)[:300] or type(e).__name__})") from None
    if not isinstance(d, dict):
        raise DataError(path, "expected a mapping fx, fy, cx, cy, width, height")
    K, w, h = _pinhole(path, d)
    fps = _num(path, d, "fps", True) if "fps" in d else 30.0
    if bool(d.get("depth_registered", True)):
        return RGBDFolderIntrinsics(K, w, h, fps)
    if not isinstance(d.get("depth_intrinsics"), dict) or not isinstance(d.get("depth_to_rgb"), dict):
        raise DataError(path, "depth_registered is false: depth_intrinsics and depth_to_rgb {R, t} are required")
    Kd, wd, hd = _pinhole(path, d["depth_intrinsics"])
    try:
        R = np.asarray(d["depth_to_rgb"]["R"], dtype=np.float64).reshape(3, 3)
        t = np.asarray(d["depth_to_rgb"]["t"], dtype=np.float64).reshape(3)
    except (KeyError, TypeError, ValueError):
        raise DataError(path, "depth_to_rgb needs R (3x3) and t (3 values)") from None
    if not (np.isfinite(R).all() and np.isfinite(t).all()) or not is_rotation_matrix(R, atol=1e-3):
        raise DataError(path, "depth_to_rgb R must be a finite rotation and t finite")
    return RGBDFolderIntrinsics(K, w, h, fps, False, Kd, (hd, wd), R, t)


def read_segments(path: str | Path) -> list[Segment]:
    """``segments.csv`` (``start_frame,end_frame,label``, end inclusive) -> list of :class:`Segment`."""
    path = Path(path)
    lines = read_text(path, "segments file").splitlines()
    if not lines or [c.strip() for c in lines[0].split(",")][:3] != ["start_frame", "end_frame", "label"]:
        raise DataError(path, "header must be start_frame,end_frame,label", row=1)
    segs = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        parts = [p.strip() for p in line.split(",")]
        try:
            a, b = int(parts[0]), int(parts[1])
            label = parts[2]
        except (ValueError, IndexError):
            raise DataError(path, f"expected start_frame,end_frame,label, got {line!r}", row=n) from None
        if b < a or a < 0 or not label:
            raise DataError(path, f"bad segment {a}..{b} '{label}' (needs 0 <= start <= end and a label)", row=n)
        segs.append(Segment(a, b, label))
    return segs


def write_segments(path: str | Path, segments) -> Path:
    """Write ``segments.csv`` from :class:`Segment`s or ``(start, end, label)`` tuples."""
    path = Path(path)
    rows = [(s.start, s.end, s.label) if isinstance(s, Segment) else tuple(s) for s in segments]
    path.write_text("start_frame,end_frame,label\n" + "".join(f"{a},{b},{c}\n" for a, b, c in rows))
    return path


def write_rgbd_frame(seq_dir: str | Path, stem: str, rgb: np.ndarray, depth_mm: np.ndarray) -> None:
    """Write one frame (``rgb (H, W, 3)`` uint8 RGB, ``depth_mm (H, W)``) into a folder of this layout."""
    seq_dir = Path(seq_dir)
    (seq_dir / "rgb").mkdir(parents=True, exist_ok=True)
    (seq_dir / "depth").mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(seq_dir / "rgb" / f"{stem}.png"), np.ascontiguousarray(rgb[:, :, ::-1]))
    d = np.clip(np.nan_to_num(np.asarray(depth_mm, np.float64)), 0, 65535)
    cv2.imwrite(str(seq_dir / "depth" / f"{stem}.png"), np.round(d).astype(np.uint16))


def _imread(path: Path, flags: int, row: int):
    """cv2.imread, with OpenCV's refusals (a header past its pixel limit, ...) as a DataError."""
    try:
        return cv2.imread(str(path), flags)
    except cv2.error as e:
        raise DataError(path, f"unreadable image ({str(e).strip().splitlines()[-1][:120]})", row=row) from None


class FolderFrames:
    """Lazily loading frames of an RGB-D folder (``len``, ``[i]``)."""

    def __init__(self, seq_dir: Path, stems: list[str], intr: RGBDFolderIntrinsics, landmarks=None,
                 on_error: str = "lost"):
        if on_error not in ("lost", "raise"):
            raise ValueError("on_error must be 'lost' or 'raise'")
        self.seq_dir, self.stems, self.intr, self.landmarks, self.on_error = seq_dir, stems, intr, landmarks, on_error

    def __len__(self) -> int:
        return len(self.stems)

    def _rgb(self, i: int) -> tuple[Path, np.ndarray]:
        """Frame ``i``'s RGB image (decoded as RGB: no channel swap after it), checked against
        intrinsics.yaml's size."""
        rp = self.seq_dir / "rgb" / f"{self.stems[i]}.png"
        rgb = _imread(rp, cv2.IMREAD_COLOR_RGB, i)
        if rgb is None:
            raise DataError(rp, "missing or unreadable RGB image", row=i)
        if rgb.shape[:2] != (self.intr.height, self.intr.width):
            raise DataError(rp, f"size {rgb.shape[1]}x{rgb.shape[0]} differs from intrinsics.yaml's "
                                f"{self.intr.width}x{self.intr.height}", row=i)
        return rp, rgb

    def _load(self, i: int) -> RGBDFrame:
        rp, rgb = self._rgb(i)
        dp = self.seq_dir / "depth" / f"{self.stems[i]}.png"
        d = _imread(dp, cv2.IMREAD_UNCHANGED, i)
        if d is None:
            raise DataError(dp, "missing or unreadable depth image", row=i)
        if d.dtype != np.uint16 or d.ndim != 2:
            raise DataError(dp, f"depth must be a single-channel 16-bit PNG in mm, got {d.dtype} {d.shape}", row=i)
        depth = d.astype(np.float32)
        if self.intr.registered:
            if depth.shape != rgb.shape[:2]:
                raise DataError(dp, "registered depth must have the RGB image's size", row=i)
        else:
            if depth.shape != tuple(self.intr.depth_size):
                raise DataError(dp, f"depth size {depth.shape} differs from depth_intrinsics", row=i)
            depth = register_depth(depth, self.intr.K_depth, self.intr.K, self.intr.R, self.intr.t, rgb.shape[:2])
        lm = None if self.landmarks is None else np.asarray(self.landmarks[i], dtype=np.float64)
        return RGBDFrame(index=i, time_s=i / self.intr.fps, rgb=rgb, depth=depth,
                         K=self.intr.K.copy(), landmarks_2d=lm, source=str(rp))

    def rgb_frame(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """``(rgb (H, W, 3) uint8, K)`` of frame ``i`` without decoding its depth (the analysis's video pass);
        an unreadable image raises :class:`DataError`."""
        return self._rgb(i)[1], self.intr.K.copy()

    def __getitem__(self, i: int) -> RGBDFrame:
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(i)
        try:
            return self._load(i)
        except DataError as e:
            if self.on_error == "raise":
                raise
            log.warning("frame %d unreadable, reported as lost: %s", i, e)
            return RGBDFrame(index=i, time_s=i / self.intr.fps,
                             rgb=np.zeros((self.intr.height, self.intr.width, 3), np.uint8),
                             depth=np.zeros((self.intr.height, self.intr.width), np.float32),
                             K=self.intr.K.copy(), source=f"bad_frame: {e}")


def read_rgbd_folder(seq_dir: str | Path, on_error: str = "lost", max_frames: int | None = None,
                     name: str | None = None) -> RGBDSequence:
    """An RGB-D folder (module docstring) -> :class:`RGBDSequence` (lazy frames, GT and segments if present)."""
    seq_dir = Path(seq_dir)
    if not seq_dir.is_dir():
        raise DataError(seq_dir, "RGB-D sequence folder not found")
    intr = read_intrinsics(seq_dir / "intrinsics.yaml")
    rgb_stems = sorted(p.stem for p in (seq_dir / "rgb").glob("*.png")) if (seq_dir / "rgb").is_dir() else []
    if not rgb_stems:
        raise DataError(seq_dir / "rgb", "no PNG frames")
    depth_stems = set(p.stem for p in (seq_dir / "depth").glob("*.png")) if (seq_dir / "depth").is_dir() else set()
    missing = [s for s in rgb_stems if s not in depth_stems]
    if missing:
        raise DataError(seq_dir / "depth", f"{len(missing)} RGB frame(s) without a depth PNG, first: {missing[0]}.png")
    if max_frames is not None:
        rgb_stems = rgb_stems[: int(max_frames)]
    n = len(rgb_stems)
    gt_R = gt_t = None
    pose_files = sorted(seq_dir.glob("*.pose.csv"))
    if len(pose_files) > 1:
        raise DataError(seq_dir, f"more than one *.pose.csv: {[p.name for p in pose_files]}")
    if pose_files:
        ps = read_pose_csv(pose_files[0])
        gt_R, gt_t = np.full((n, 3, 3), np.nan), np.full((n, 3), np.nan)
        sel = (ps.frame >= 0) & (ps.frame < n) & ps.tracked
        gt_R[ps.frame[sel]] = ps.R[sel]
        gt_t[ps.frame[sel]] = ps.t[sel]
    segments = read_segments(seq_dir / "segments.csv") if (seq_dir / "segments.csv").is_file() else []
    landmarks = None
    lp = seq_dir / "landmarks_2d.npy"
    if lp.is_file():
        try:
            landmarks = np.load(lp, mmap_mode="r", allow_pickle=False)
        except (OSError, ValueError, EOFError, OverflowError, SyntaxError, TypeError, tokenize.TokenError) as e:
            raise DataError(lp, f"not a readable .npy ({str(e)[:200] or type(e).__name__})") from None
        if landmarks.ndim != 3 or landmarks.shape[1:] != (68, 2) or len(landmarks) < n:
            raise DataError(lp, f"expected ({n}, 68, 2) landmarks, got {landmarks.shape}")
    return RGBDSequence(name=name or seq_dir.name, frames=FolderFrames(seq_dir, rgb_stems, intr, landmarks, on_error),
                        gt_R=gt_R, gt_t=gt_t, segments=segments, fps=intr.fps)
