"""Pose-sequence and gesture-annotation CSV files, exactly as docs/conventions.md fixes them.

Pose CSV (``*.pose.csv``), one row per frame, frames ascending::

    frame,time_s,tracked,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz

``R = [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]]`` maps head to camera coordinates
(``X_cam = R @ X_head + t``, docs/conventions.md), ``t`` in millimetres, ``tracked`` 0/1. Any tracker writes it
(HeadFusion calls :func:`write_pose_csv`); the nod detector reads it (thesis §4).

Gesture CSV (``*.gestures.csv``)::

    start_frame,end_frame,label,strength

end inclusive, ``label`` in {nod, shake}, ``strength`` in {obvious, subtle}.

Gaze CSV (``*.gaze.csv``, optional beside a pose CSV; the nod detector's gaze features)::

    frame,gx,gy,gz

the unit gaze direction in the camera frame (docs/conventions.md), ``nan`` where there is no estimate;
read by :func:`read_gaze_csv` onto a pose sequence's frames.

Handling of imperfect pose files (documented contract, tested in ``tests/posedata/test_pose_csv.py``):

- a missing column, a value that is not a number, a tracked row with a NaN/inf value, a tracked row whose
  rotation is not orthonormal with det +1 (tolerance ``rot_atol``), ``tracked`` other than 0/1, a
  non-finite ``time_s``, frames not strictly ascending -> :class:`~nodgaze.core.errors.DataError` naming
  the file and the 1-based line of the file (the header is line 1);
- untracked rows (``tracked = 0``) may hold anything numeric or ``nan``; their ``R`` and ``t`` are read as
  NaN so that nothing downstream can use them;
- tracked rotations within ``rot_atol`` of a rotation are re-orthonormalised (the CSV's decimal rounding);
- gaps in the frame numbers: with ``gaps="fill"`` (default) the missing frames are inserted as untracked
  rows (time interpolated linearly), so every consumer sees a contiguous frame grid and a gap behaves like
  a tracking loss; with ``gaps="error"`` a gap raises.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, NamedTuple, Sequence

import numpy as np

from nodgaze.core.errors import DataError, read_text
from nodgaze.geometry import is_rotation_matrix, orthonormalize

__all__ = [
    "pose_rows_as_read",
    "read_gaze_csv",
    "write_gaze_csv",
    "POSE_COLUMNS",
    "GESTURE_COLUMNS",
    "GESTURE_LABELS",
    "GESTURE_STRENGTHS",
    "PoseSequence",
    "Gesture",
    "read_pose_csv",
    "write_pose_csv",
    "PoseCsvAppender",
    "read_gestures_csv",
    "write_gestures_csv",
]

MAX_GAP_FRAMES = 16_384  # frames between two rows of a pose CSV, at most (module docstring)
POSE_COLUMNS = ("frame", "time_s", "tracked",
                "r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22",
                "tx", "ty", "tz")
GESTURE_COLUMNS = ("start_frame", "end_frame", "label", "strength")
GESTURE_LABELS = ("nod", "shake")
GESTURE_STRENGTHS = ("obvious", "subtle")


@dataclass
class PoseSequence:
    """A head-pose sequence (docs/conventions.md).

    frame:   ``(N,)`` int64 frame numbers, strictly ascending.
    time_s:  ``(N,)`` float64 seconds.
    tracked: ``(N,)`` bool.
    R:       ``(N, 3, 3)`` float64 ``R_cam_head``; NaN on untracked frames.
    t:       ``(N, 3)`` float64 ``t_cam_head`` in mm; NaN on untracked frames.
    name:    a label (the file stem without ``.pose``), used in reports.
    gaze:    optional ``(N, 3)`` float64 unit gaze directions in the camera frame (NaN where unknown): the
             input of the nod detector's gaze features (``nod.gaze_features``, docs/nod.md); not in the CSV.
    """

    frame: np.ndarray
    time_s: np.ndarray
    tracked: np.ndarray
    R: np.ndarray
    t: np.ndarray
    name: str = ""
    gaze: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.frame)
        self.frame = np.asarray(self.frame, dtype=np.int64).reshape(n)
        self.time_s = np.asarray(self.time_s, dtype=np.float64).reshape(n)
        self.tracked = np.asarray(self.tracked, dtype=bool).reshape(n)
        self.R = np.asarray(self.R, dtype=np.float64).reshape(n, 3, 3)
        self.t = np.asarray(self.t, dtype=np.float64).reshape(n, 3)
        if self.gaze is not None:
            self.gaze = np.asarray(self.gaze, dtype=np.float64).reshape(n, 3)

    def __len__(self) -> int:
        return len(self.frame)

    @property
    def fps(self) -> float:
        """Frame rate estimated from ``time_s`` and ``frame`` (30 when it cannot be estimated)."""
        if len(self) < 2:
            return 30.0
        dt = (self.time_s[-1] - self.time_s[0]) / max(self.frame[-1] - self.frame[0], 1)
        return float(1.0 / dt) if dt > 0 else 30.0

    def select(self, index) -> "PoseSequence":
        """Rows by boolean mask, slice or integer index."""
        return PoseSequence(self.frame[index], self.time_s[index], self.tracked[index],
                            self.R[index], self.t[index], self.name,
                            None if self.gaze is None else self.gaze[index])


class Gesture(NamedTuple):
    """One annotated or detected gesture; ``end_frame`` inclusive (docs/conventions.md)."""

    start_frame: int
    end_frame: int
    label: str = "nod"
    strength: str = "obvious"


def _read_text(path: Path) -> str:
    return read_text(path)


def _header(path: Path, text: str, required: Sequence[str]) -> tuple[list[str], dict[str, int]]:
    first = text.split("\n", 1)[0].strip().lstrip("\ufeff")
    if not first:
        raise DataError(path, "empty file (expected a header " + ",".join(required) + ")", row=1)
    cols = [c.strip() for c in first.split(",")]
    missing = [c for c in required if c not in cols]
    if missing:
        raise DataError(path, f"missing column(s) {', '.join(missing)}; header is '{first}', expected "
                              + ",".join(required), row=1)
    return cols, {c: cols.index(c) for c in required}


def _parse_numeric(path: Path, text: str, ncols: int) -> tuple[np.ndarray, np.ndarray]:
    """All data rows as floats ``(M, ncols)`` and their 1-based file line numbers ``(M,)``."""
    lines = text.split("\n")
    data_lines, lineno = [], []
    for i, line in enumerate(lines[1:], start=2):
        if line.strip():
            data_lines.append(line)
            lineno.append(i)
    if not data_lines:
        return np.zeros((0, ncols)), np.zeros(0, dtype=np.int64)
    try:
        arr = np.loadtxt(io.StringIO("\n".join(data_lines)), delimiter=",", dtype=np.float64, ndmin=2)
        if arr.shape[1] != ncols:
            raise ValueError("column count")
        return arr, np.asarray(lineno, dtype=np.int64)
    except ValueError:
        pass
    # Slow path only to name the offending line.
    out = np.empty((len(data_lines), ncols))
    for k, (line, ln) in enumerate(zip(data_lines, lineno)):
        cells = line.split(",")
        if len(cells) != ncols:
            raise DataError(path, f"expected {ncols} values, found {len(cells)}", row=ln)
        for j, c in enumerate(cells):
            c = c.strip()
            try:
                out[k, j] = float(c) if c else np.nan
            except ValueError:
                raise DataError(path, f"value '{c}' in column {j + 1} is not a number", row=ln) from None
    return out, np.asarray(lineno, dtype=np.int64)


def read_pose_csv(path: str | Path, gaps: str = "fill", rot_atol: float = 1e-3,
                  max_gap: int | None = None) -> PoseSequence:
    """Read a ``*.pose.csv`` (docs/conventions.md) into a :class:`PoseSequence`; see the module docstring for
    the handling of untracked rows, rounding and gaps (``gaps`` = "fill" | "error"; ``max_gap`` frames at
    most between two rows, default ``MAX_GAP_FRAMES``)."""
    path = Path(path)
    if gaps not in ("fill", "error"):
        raise ValueError(f"gaps must be 'fill' or 'error', got {gaps!r}")
    return _sequence_from_text(path, _read_text(path), gaps, rot_atol, max_gap)


def _sequence_from_text(path: Path, text: str, gaps: str = "fill", rot_atol: float = 1e-3,
                        max_gap: int | None = None) -> PoseSequence:
    cols, idx = _header(path, text, POSE_COLUMNS)
    raw, lineno = _parse_numeric(path, text, len(cols))
    a = raw[:, [idx[c] for c in POSE_COLUMNS]]
    name = path.name[:-len(".pose.csv")] if path.name.endswith(".pose.csv") else path.stem
    if len(a) == 0:
        raise DataError(path, "no data rows")

    def fail(mask: np.ndarray, msg: str) -> None:
        if np.any(mask):
            raise DataError(path, msg, row=int(lineno[np.argmax(mask)]))

    frame_f, time_s, tracked_f = a[:, 0], a[:, 1], a[:, 2]
    fail(~np.isfinite(frame_f) | (frame_f != np.round(frame_f)), "frame is not an integer")
    fail(np.abs(frame_f) > 2.0**53, "frame number out of range (|frame| > 2^53)")
    fail(~np.isfinite(time_s), "time_s is not a finite number")
    fail(~np.isin(tracked_f, (0.0, 1.0)), "tracked must be 0 or 1")
    frame = frame_f.astype(np.int64)
    d = np.diff(frame)
    bad_order = np.concatenate([[False], d <= 0])
    fail(bad_order, "frame numbers must be strictly ascending (duplicate or earlier frame)")
    if gaps == "error":
        fail(np.concatenate([[False], d > 1]), "gap in frame numbers (frames are missing before this row)")
    limit = MAX_GAP_FRAMES if max_gap is None else int(max_gap)
    fail(np.concatenate([[False], d > limit]),
         f"frame number jumps by more than {limit} frames (max_gap); a mistyped frame number?")
    tracked = tracked_f == 1.0
    R = a[:, 3:12].reshape(-1, 3, 3).copy()
    t = a[:, 12:15].copy()
    fail(tracked & ~(np.isfinite(R).all(axis=(1, 2)) & np.isfinite(t).all(axis=1)),
         "tracked row with a missing/NaN/inf rotation or translation value")
    if tracked.any():
        ok = np.ones(len(a), dtype=bool)
        ok[tracked] = is_rotation_matrix(R[tracked], atol=rot_atol)
        fail(~ok, f"rotation r00..r22 is not orthonormal with det +1 (tolerance {rot_atol})")
        R[tracked] = orthonormalize(R[tracked])
    R[~tracked] = np.nan
    t[~tracked] = np.nan
    seq = PoseSequence(frame, time_s, tracked, R, t, name)
    if gaps == "fill" and np.any(d > 1):
        seq = _fill_gaps(seq)
    return seq


def _fill_gaps(seq: PoseSequence) -> PoseSequence:
    """Insert missing frame numbers as untracked rows (time interpolated)."""
    full = np.arange(seq.frame[0], seq.frame[-1] + 1, dtype=np.int64)
    pos = full - seq.frame[0]
    have = np.zeros(len(full), dtype=bool)
    have[seq.frame - seq.frame[0]] = True
    R = np.full((len(full), 3, 3), np.nan)
    t = np.full((len(full), 3), np.nan)
    tracked = np.zeros(len(full), dtype=bool)
    src = seq.frame - seq.frame[0]
    R[src], t[src], tracked[src] = seq.R, seq.t, seq.tracked
    gaze = None
    if seq.gaze is not None:
        gaze = np.full((len(full), 3), np.nan)
        gaze[src] = seq.gaze
    time_s = np.interp(pos, src, seq.time_s)
    return PoseSequence(full, time_s, tracked, R, t, seq.name, gaze)


def pose_rows_as_read(frame, time_s, tracked, R, t) -> PoseSequence:
    """The rows as :func:`read_pose_csv` returns them once written to a pose CSV (the file's rounding and
    orthonormalisation), without the file: what a reader of the growing pose CSV would see (the analysis's
    inline nod labels, :mod:`nodgaze.nod.streaming`)."""
    frame = np.asarray(frame, dtype=np.int64).reshape(-1)
    n = len(frame)
    text = ",".join(POSE_COLUMNS) + "\n" + _format_rows(frame, time_s, tracked, np.asarray(R).reshape(n, 3, 3),
                                                         np.asarray(t).reshape(n, 3))
    return _sequence_from_text(Path("<pose rows>"), text)


def write_pose_csv(path: str | Path, frame=None, time_s=None, tracked=None, R=None, t=None, *,
                   fps: float = 30.0) -> Path:
    """Write a pose sequence in the exact docs/conventions.md format.

    Either ``write_pose_csv(path, seq)`` with a :class:`PoseSequence`, or arrays:
    ``write_pose_csv(path, frame=(N,), time_s=(N,), tracked=(N,), R=(N, 3, 3), t=(N, 3))``. Only ``R``
    and ``t`` are required with arrays: ``frame`` defaults to ``0..N-1``, ``time_s`` to ``frame / fps``,
    ``tracked`` to "R and t finite". Non-finite values of untracked rows are written as ``nan``.
    Rotations get 9 significant digits, so a written rotation reads back orthonormal to ~1e-9.
    """
    path = Path(path)
    if isinstance(frame, PoseSequence):
        seq = frame
        frame, time_s, tracked, R, t = seq.frame, seq.time_s, seq.tracked, seq.R, seq.t
    if R is None or t is None:
        raise ValueError("write_pose_csv needs R (N, 3, 3) and t (N, 3), or a PoseSequence")
    R = np.asarray(R, dtype=np.float64)
    n = R.shape[0]
    R = R.reshape(n, 3, 3)
    t = np.asarray(t, dtype=np.float64).reshape(n, 3)
    frame = np.arange(n, dtype=np.int64) if frame is None else np.asarray(frame, dtype=np.int64).reshape(n)
    time_s = frame / float(fps) if time_s is None else np.asarray(time_s, dtype=np.float64).reshape(n)
    if tracked is None:
        tracked = np.isfinite(R).all(axis=(1, 2)) & np.isfinite(t).all(axis=1)
    tracked = np.asarray(tracked, dtype=bool).reshape(n)
    if n > 1 and np.any(np.diff(frame) <= 0):
        raise ValueError("frame numbers must be strictly ascending")
    if np.any(tracked & ~(np.isfinite(R).all(axis=(1, 2)) & np.isfinite(t).all(axis=1))):
        raise ValueError("tracked rows must have finite R and t")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(",".join(POSE_COLUMNS) + "\n" + _format_rows(frame, time_s, tracked, R, t))
    return path


def _format_rows(frame, time_s, tracked, R, t) -> str:
    """Data rows of a pose CSV (checked arrays; ``R (n, 3, 3)``, ``t (n, 3)``)."""
    n = len(frame)
    table = np.column_stack([np.asarray(R, dtype=np.float64).reshape(n, 9), np.asarray(t, dtype=np.float64)])
    # One vectorised formatting pass per column group keeps HeadFusion's per-sequence write cheap.
    fr = np.asarray(frame, dtype=np.int64).astype(str)
    ts = np.char.mod("%.6f", np.asarray(time_s, dtype=np.float64))
    tr = np.asarray(tracked, dtype=bool).astype(np.int64).astype(str)
    rs = np.char.mod("%.9g", table[:, :9])
    txs = np.char.mod("%.4f", table[:, 9:])
    return "".join(f"{fr[i]},{ts[i]},{tr[i]},{','.join(rs[i])},{','.join(txs[i])}\n" for i in range(n))


class PoseCsvAppender:
    """A ``*.pose.csv`` written as a tracker goes: the header at once, then :meth:`append` adds rows and
    flushes them, so the file holds every frame appended so far (a killed run keeps them) without being
    rewritten. Rows are checked as in :func:`write_pose_csv` (frames strictly ascending across calls)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "w", newline="")
        self._fh.write(",".join(POSE_COLUMNS) + "\n")
        self._fh.flush()
        self._last: int | None = None

    def append(self, frame, time_s, tracked, R, t) -> None:
        frame = np.asarray(frame, dtype=np.int64).reshape(-1)
        n = len(frame)
        if n == 0:
            return
        R = np.asarray(R, dtype=np.float64).reshape(n, 3, 3)
        t = np.asarray(t, dtype=np.float64).reshape(n, 3)
        tracked = np.asarray(tracked, dtype=bool).reshape(n)
        if np.any(np.diff(frame) <= 0) or (self._last is not None and frame[0] <= self._last):
            raise ValueError("frame numbers must be strictly ascending")
        if np.any(tracked & ~(np.isfinite(R).all(axis=(1, 2)) & np.isfinite(t).all(axis=1))):
            raise ValueError("tracked rows must have finite R and t")
        self._fh.write(_format_rows(frame, time_s, tracked, R, t))
        self._fh.flush()
        self._last = int(frame[-1])

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.close()


def read_gestures_csv(path: str | Path) -> list[Gesture]:
    """Read a ``*.gestures.csv`` (docs/conventions.md) -> list of :class:`Gesture`, sorted by start frame.

    Errors (:class:`DataError` with the 1-based file line): missing columns, non-integer frames,
    ``end_frame < start_frame``, unknown label or strength.
    """
    path = Path(path)
    text = _read_text(path)
    cols, idx = _header(path, text, GESTURE_COLUMNS)
    out: list[Gesture] = []
    for ln, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        if ln == 1 or not any(c.strip() for c in row):
            continue
        if len(row) != len(cols):
            raise DataError(path, f"expected {len(cols)} values, found {len(row)}", row=ln)
        try:
            s, e = int(row[idx["start_frame"]]), int(row[idx["end_frame"]])
        except ValueError:
            raise DataError(path, "start_frame/end_frame must be integers", row=ln) from None
        label = row[idx["label"]].strip()
        strength = row[idx["strength"]].strip()
        if e < s:
            raise DataError(path, f"end_frame {e} < start_frame {s}", row=ln)
        if label not in GESTURE_LABELS:
            raise DataError(path, f"label '{label}' not in {GESTURE_LABELS}", row=ln)
        if strength not in GESTURE_STRENGTHS:
            raise DataError(path, f"strength '{strength}' not in {GESTURE_STRENGTHS}", row=ln)
        out.append(Gesture(s, e, label, strength))
    return sorted(out, key=lambda g: (g.start_frame, g.end_frame))


def write_gestures_csv(path: str | Path, gestures: Iterable[Gesture | tuple]) -> Path:
    """Write gestures (``Gesture`` or ``(start, end, label, strength)`` tuples) in the docs/conventions.md format."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = [Gesture(*g) for g in gestures]
    for g in rows:
        if g.end_frame < g.start_frame or g.label not in GESTURE_LABELS or g.strength not in GESTURE_STRENGTHS:
            raise ValueError(f"invalid gesture {g}")
    lines = [",".join(GESTURE_COLUMNS)]
    lines += [f"{int(g.start_frame)},{int(g.end_frame)},{g.label},{g.strength}" for g in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


GAZE_COLUMNS = ("frame", "gx", "gy", "gz")


def write_gaze_csv(path: str | Path, frame, gaze) -> Path:
    """Write ``frame (N,)`` and camera-frame gaze directions ``gaze (N, 3)`` (NaN rows: no estimate)."""
    path = Path(path)
    frame = np.asarray(frame, dtype=np.int64)
    gaze = np.asarray(gaze, dtype=np.float64).reshape(len(frame), 3)
    rows = "".join(f"{f}," + ",".join("nan" if not np.isfinite(v) else f"{v:.6f}" for v in g) + "\n"
                   for f, g in zip(frame, gaze))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(",".join(GAZE_COLUMNS) + "\n" + rows)
    return path


def read_gaze_csv(path: str | Path, frames: np.ndarray) -> np.ndarray:
    """``(len(frames), 3)`` gaze directions of a gaze CSV at ``frames`` (NaN where the file has none);
    a wrong header or a non-number raises :class:`DataError` naming the file and line."""
    path = Path(path)
    text = _read_text(path)
    names, col = _header(path, text, GAZE_COLUMNS)
    vals, _ = _parse_numeric(path, text, len(names))
    out = np.full((len(frames), 3), np.nan)
    if len(vals):
        f = vals[:, col["frame"]].astype(np.int64)
        g = vals[:, [col["gx"], col["gy"], col["gz"]]]
        pos = np.searchsorted(np.asarray(frames), f)
        ok = (pos < len(frames)) & (np.asarray(frames)[np.clip(pos, 0, len(frames) - 1)] == f)
        out[pos[ok]] = g[ok]
    return out
