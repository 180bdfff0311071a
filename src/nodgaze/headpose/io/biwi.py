"""BIWI Kinect Head Pose Database reader (Fanelli et al. 2013; thesis §3.6.1-§3.6.2).

Layout of one sequence folder ``hpdb/XX/``::

    frame_%05d_rgb.png     640x480 colour image
    frame_%05d_depth.bin   run-length-coded depth (below), millimetres, in the *depth* camera's grid
    frame_%05d_pose.txt    3 rows of R then one row T: ``X_depth = R @ X_model + T`` (T = head centre, mm)
    depth.cal, rgb.cal     K (3 rows), blank, 4 distortion values, blank, R (3 rows), blank, t, blank,
                           width height; rgb.cal's R, t map depth-camera points to the RGB camera
                           (``X_rgb = R @ X_depth + t``)

``depth.bin``: little-endian int32 width, int32 height, then until width*height pixels are filled:
int32 number of empty (zero) pixels, int32 number of full pixels, that many int16 depths; row-major.

Registration. The tracker works in the RGB camera (docs/conventions.md, :mod:`nodgaze.headpose.types`), so every
valid depth pixel is back-projected with the depth K, moved into the RGB camera with rgb.cal's R, t,
projected with the RGB K and z-buffered (nearest surface wins) into the RGB pixel grid. Lens distortion
is zero in the BIWI calibration files and is ignored.

Ground truth and head-frame alignment protocol. BIWI's model frame relates to the SFM head frame by
``D = diag(1, -1, -1)`` (``X_model = D @ X_sfm`` up to a translation), so

    gt_R = R_rgb @ R_biwi @ D        (R_cam_head in the RGB camera, SFM head axes)
    gt_t = R_rgb @ T_biwi + t_rgb    (the BIWI head centre in the RGB camera)

The rotation is used as given. The translation is the BIWI head *centre*, while the SFM origin lies near
the nose tip (about 10 cm in front of it), so BIWI results are evaluated on **rotation only**
(yaw/pitch/roll errors, as in thesis Tab. 3.2); ``gt_t`` is kept for reference and plots, and
:func:`nodgaze.headpose.metrics.translation_error_mm` offers the optional fixed-offset alignment estimated
at the first tracked frame for anyone who wants a translation figure.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import cv2
import numba
import numpy as np

from nodgaze.core.errors import DataError, read_text
from nodgaze.geometry import is_rotation_matrix
from nodgaze.headpose.io.registration import register_depth
from nodgaze.headpose.types import RGBDFrame, RGBDSequence

log = logging.getLogger(__name__)

MAX_DEPTH_PIXELS = 2048 * 2048  # a BIWI frame is 640x480; anything past this is a damaged header

__all__ = [
    "BIWI_TO_SFM",
    "BIWI_FPS",
    "BiwiCalibration",
    "read_biwi_depth",
    "read_biwi_depth_reference",
    "read_calibration",
    "read_biwi_pose",
    "register_depth_to_rgb",
    "biwi_pose_to_sfm",
    "read_biwi_frame",
    "read_biwi_sequence",
    "BiwiFrames",
    "link_repeated_frame",
]

BIWI_TO_SFM = np.diag([1.0, -1.0, -1.0])  # X_model(BIWI) = BIWI_TO_SFM @ X_head(SFM)
BIWI_FPS = 30.0  # Kinect 1 frame rate (the database has no time stamps)

_FRAME_RE = re.compile(r"frame_(\d{5})_rgb\.png$")


class BiwiCalibration:
    """One ``*.cal`` file: ``K (3, 3)``, ``dist (4,)``, ``R (3, 3)``, ``t (3,)``, ``width``, ``height``."""

    def __init__(self, K, dist, R, t, width: int, height: int):
        self.K = np.asarray(K, dtype=np.float64)
        self.dist = np.asarray(dist, dtype=np.float64)
        self.R = np.asarray(R, dtype=np.float64)
        self.t = np.asarray(t, dtype=np.float64)
        self.width = int(width)
        self.height = int(height)

    def __repr__(self) -> str:
        return f"BiwiCalibration(fx={self.K[0, 0]:.3f}, size={self.width}x{self.height})"


def _read_rows(path: Path) -> list[tuple[int, list[float]]]:
    """Non-blank lines of a text file as (1-based line number, floats); NaN/inf -> DataError."""
    if not path.is_file():
        raise DataError(path, "file not found")
    rows = []
    for n, line in enumerate(read_text(path).splitlines(), start=1):
        if not line.strip():
            continue
        try:
            vals = [float(v) for v in line.split()]
        except ValueError:
            raise DataError(path, f"not a row of numbers: {line.strip()!r}", row=n) from None
        if not all(np.isfinite(vals)):
            raise DataError(path, f"non-finite value (NaN/inf) in {line.strip()!r}", row=n)
        rows.append((n, vals))
    return rows


def read_calibration(path: str | Path) -> BiwiCalibration:
    """Read a BIWI ``depth.cal`` / ``rgb.cal`` (layout in the module docstring)."""
    path = Path(path)
    rows = _read_rows(path)
    expect = [3, 3, 3, 4, 3, 3, 3, 3, 2]  # K rows, distortion, R rows, t, width height
    if len(rows) != len(expect):
        raise DataError(path, f"expected {len(expect)} non-blank rows (K, distortion, R, t, size), got {len(rows)}")
    for (n, vals), k in zip(rows, expect):
        if len(vals) != k:
            raise DataError(path, f"expected {k} numbers, got {len(vals)}", row=n)
    v = [r[1] for r in rows]
    K = np.array(v[0:3])
    R = np.array(v[4:7])
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise DataError(path, "focal lengths must be positive", row=rows[0][0])
    if not is_rotation_matrix(R, atol=1e-3):  # det alone passes a shear
        raise DataError(path, f"R is not a rotation (orthonormal, det +1; det {np.linalg.det(R):.4f})",
                        row=rows[4][0])
    w, h = v[8]
    if w <= 0 or h <= 0 or w != int(w) or h != int(h) or w * h > MAX_DEPTH_PIXELS:
        raise DataError(path, f"bad image size {w} {h} (positive integers, at most {MAX_DEPTH_PIXELS} pixels)",
                        row=rows[8][0])
    return BiwiCalibration(K, v[3], R, v[7], int(w), int(h))


def read_biwi_depth(path: str | Path, return_runs: bool = False, expected_hw: tuple[int, int] | None = None):
    """Decode a run-length ``frame_XXXXX_depth.bin`` -> ``(H, W)`` float32 mm in the depth camera, 0 = none.

    With ``return_runs`` returns ``(depth, number of (empty, full) runs)``. ``expected_hw``: the size the
    calibration announces; a header that differs is refused before decoding.

    Nothing is allocated before the whole run table has been checked against the header and the file
    length (a first pass reads only the 8-byte run headers), and the header may announce at most
    ``MAX_DEPTH_PIXELS``. Raises :class:`DataError` naming the file and the byte offset for a missing,
    truncated or inconsistent file.

    Both passes are compiled (numba, ``nogil``: the decoding runs in the frame-reader threads beside the
    frame loop); :func:`read_biwi_depth_reference` is the same decoding in numpy and Python, the reference
    the tests compare it with (the same array, the same errors).
    """
    path, buf, width, height = _depth_header(path, expected_hw)
    b = np.frombuffer(buf, dtype=np.uint8)
    status, pos, p, n_empty, n_full, runs = _scan_runs(b, width * height)  # pass 1: the run table only
    if status:
        _run_error(path, buf, width, height, status, pos, p, n_empty, n_full)
    if pos != len(buf):
        log.warning("%s: %d trailing bytes after the last run", path, len(buf) - pos)
    depth = _fill_runs(b, height, width)  # pass 2: every run is known to fit
    return (depth, int(runs)) if return_runs else depth


def _depth_header(path, expected_hw):
    """The file's bytes and its checked ``width, height`` (the 8-byte header)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(path, "depth file not found")
    buf = path.read_bytes()
    if len(buf) < 8:
        raise DataError(path, f"truncated: {len(buf)} bytes, the 8-byte width/height header is incomplete")
    width, height = (int(x) for x in np.frombuffer(buf, dtype="<i4", count=2))
    if not (0 < width and 0 < height and width * height <= MAX_DEPTH_PIXELS):
        raise DataError(path, f"implausible size {width}x{height} in the header (byte 0; at most "
                              f"{MAX_DEPTH_PIXELS} pixels)")
    if expected_hw is not None and (height, width) != tuple(int(v) for v in expected_hw):
        raise DataError(path, f"header size {width}x{height} (byte 0) differs from the calibration's "
                              f"{expected_hw[1]}x{expected_hw[0]}")
    return path, buf, width, height


_TRUNCATED_HEADER, _BAD_RUN, _EMPTY_RUN, _TRUNCATED_VALUES = 1, 2, 3, 4


def _run_error(path, buf, width, height, status, pos, p, n_empty, n_full):
    """The :class:`DataError` of a run table that does not fit (both decoders raise the same)."""
    n_pix = width * height
    if status == _TRUNCATED_HEADER:
        raise DataError(path, f"truncated at byte {pos}: run header missing after {p} of {n_pix} pixels "
                              f"(file has {len(buf)} bytes)")
    if status == _BAD_RUN:
        raise DataError(path, f"bad run at byte {pos}: {n_empty} empty + {n_full} full pixels from pixel "
                              f"{p} overflow the {width}x{height} image")
    if status == _EMPTY_RUN:
        raise DataError(path, f"bad run at byte {pos}: an empty run (0 + 0 pixels) never ends the image")
    raise DataError(path, f"truncated at byte {pos}: {n_full} depth values announced, "
                          f"{(len(buf) - pos) // 2} present")


@numba.njit(cache=True, nogil=True, inline="always")
def _i32(b, o):  # pragma: no cover (compiled) little-endian int32 at byte o
    x = np.int64(b[o]) | (np.int64(b[o + 1]) << 8) | (np.int64(b[o + 2]) << 16) | (np.int64(b[o + 3]) << 24)
    return x - (np.int64(1) << 32) if x >= (np.int64(1) << 31) else x


@numba.njit(cache=True, nogil=True)
def _scan_runs(b, n_pix):  # pragma: no cover (compiled)
    """Pass 1 over the run headers: ``(status, byte, pixel, n_empty, n_full, runs)``, status 0 = the table
    fills the image exactly within the file (else one of the ``_TRUNCATED_HEADER``... codes, at ``byte``)."""
    nb = b.size
    pos, p, runs = np.int64(8), np.int64(0), np.int64(0)
    while p < n_pix:
        if pos + 8 > nb:
            return _TRUNCATED_HEADER, pos, p, np.int64(0), np.int64(0), runs
        n_empty, n_full = _i32(b, pos), _i32(b, pos + 4)
        if n_empty < 0 or n_full < 0 or p + n_empty + n_full > n_pix:
            return _BAD_RUN, pos, p, n_empty, n_full, runs
        if n_empty + n_full == 0:
            return _EMPTY_RUN, pos, p, n_empty, n_full, runs
        pos += 8
        runs += 1
        p += n_empty
        if n_full:
            if pos + 2 * n_full > nb:
                return _TRUNCATED_VALUES, pos, p, n_empty, n_full, runs
            pos += 2 * n_full
            p += n_full
    return 0, pos, p, np.int64(0), np.int64(0), runs


@numba.njit(cache=True, nogil=True)
def _fill_runs(b, height, width):  # pragma: no cover (compiled)
    """Pass 2 (after :func:`_scan_runs` accepted the table): the depths as float32, negative ones 0."""
    out = np.zeros(height * width, np.float32)
    pos, p = 8, 0
    while p < out.size:
        n_empty, n_full = _i32(b, pos), _i32(b, pos + 4)
        pos += 8
        p += n_empty
        for k in range(n_full):
            v = np.int32(b[pos]) | (np.int32(b[pos + 1]) << 8)
            v = v - 65536 if v >= 32768 else v  # int16
            out[p + k] = np.float32(v) if v > 0 else np.float32(0.0)
            pos += 2
        p += n_full
    return out.reshape(height, width)


def read_biwi_depth_reference(path: str | Path, return_runs: bool = False,
                              expected_hw: tuple[int, int] | None = None):
    """:func:`read_biwi_depth` in numpy and Python (the decoder before the compiled one): the reference
    the tests compare it with, array-equal, with the same :class:`DataError` for a damaged file."""
    path, buf, width, height = _depth_header(path, expected_hw)
    n_pix = width * height
    pos, p, runs, full_runs = 8, 0, 0, []
    while p < n_pix:  # pass 1: the run table only
        if pos + 8 > len(buf):
            _run_error(path, buf, width, height, _TRUNCATED_HEADER, pos, p, 0, 0)
        n_empty, n_full = (int(x) for x in np.frombuffer(buf, dtype="<i4", count=2, offset=pos))
        if n_empty < 0 or n_full < 0 or p + n_empty + n_full > n_pix:
            _run_error(path, buf, width, height, _BAD_RUN, pos, p, n_empty, n_full)
        if n_empty + n_full == 0:
            _run_error(path, buf, width, height, _EMPTY_RUN, pos, p, n_empty, n_full)
        pos += 8
        runs += 1
        p += n_empty
        if n_full:
            if pos + 2 * n_full > len(buf):
                _run_error(path, buf, width, height, _TRUNCATED_VALUES, pos, p, n_empty, n_full)
            full_runs.append((p, pos, n_full))
            pos += 2 * n_full
            p += n_full
    if pos != len(buf):
        log.warning("%s: %d trailing bytes after the last run", path, len(buf) - pos)
    out = np.zeros(n_pix, dtype=np.float32)  # pass 2: every run is known to fit
    for p, off, n_full in full_runs:
        out[p:p + n_full] = np.frombuffer(buf, dtype="<i2", count=n_full, offset=off)
    out[out < 0] = 0.0
    depth = out.reshape(height, width)
    return (depth, runs) if return_runs else depth


def read_biwi_pose(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``frame_XXXXX_pose.txt`` -> BIWI ``(R (3, 3), T (3,))`` with ``X_depth = R @ X_model + T``."""
    path = Path(path)
    rows = _read_rows(path)
    if len(rows) != 4 or any(len(r[1]) != 3 for r in rows):
        raise DataError(path, "expected 3 rows of R and one row of T, 3 numbers each")
    R = np.array([r[1] for r in rows[:3]])
    if not is_rotation_matrix(R, atol=1e-2):  # det alone passes a shear
        raise DataError(path, f"R is not a rotation (orthonormal, det +1; det {np.linalg.det(R):.4f})",
                        row=rows[0][0])
    return R, np.array(rows[3][1])


def register_depth_to_rgb(depth: np.ndarray, depth_cal: BiwiCalibration, rgb_cal: BiwiCalibration,
                          rgb_shape: tuple[int, int] | None = None) -> np.ndarray:
    """Depth image of the depth camera -> depth image ``(H, W)`` float32 mm in the RGB camera's grid.

    Back-project with the depth K, ``X_rgb = R @ X_depth + t`` (rgb.cal), project with the RGB K, keep
    the nearest depth per RGB pixel (z-buffer). Pixels with no depth stay 0.
    """
    shape = rgb_shape if rgb_shape is not None else (rgb_cal.height, rgb_cal.width)
    return register_depth(depth, depth_cal.K, rgb_cal.K, rgb_cal.R, rgb_cal.t, shape)


def biwi_pose_to_sfm(R_biwi: np.ndarray, T_biwi: np.ndarray, rgb_cal: BiwiCalibration) -> tuple[np.ndarray, np.ndarray]:
    """BIWI ground truth (depth camera, BIWI model axes) -> ``(R_cam_head, t)`` in the RGB camera, SFM axes.

    ``t`` is the BIWI head centre, not the SFM origin (module docstring: rotation-only protocol).
    """
    return rgb_cal.R @ R_biwi @ BIWI_TO_SFM, rgb_cal.R @ T_biwi + rgb_cal.t


def _read_rgb(path: Path) -> np.ndarray:
    if not path.is_file():
        raise DataError(path, "RGB image not found")
    try:
        rgb = cv2.imread(str(path), cv2.IMREAD_COLOR_RGB)  # decoded as RGB: no channel swap after it
    except cv2.error as e:  # e.g. a header announcing more pixels than OpenCV allows
        raise DataError(path, f"not a readable image ({str(e).strip().splitlines()[-1][:120]})") from None
    if rgb is None:
        raise DataError(path, "not a readable image")
    return rgb


def _load_cals(seq_dir: Path) -> tuple[BiwiCalibration, BiwiCalibration]:
    return read_calibration(seq_dir / "depth.cal"), read_calibration(seq_dir / "rgb.cal")


def _frame(seq_dir: Path, frame_number: int, index: int, cals,
           with_pose: bool = True) -> tuple[RGBDFrame, np.ndarray | None, np.ndarray | None]:
    """One frame and its ground truth; ``with_pose=False``: ``(frame, None, None)`` without reading the pose
    file (the sequence reads every frame's pose once, at its start)."""
    depth_cal, rgb_cal = cals
    stem = seq_dir / f"frame_{frame_number:05d}"
    rgb = _read_rgb(Path(f"{stem}_rgb.png"))
    depth = read_biwi_depth(f"{stem}_depth.bin", expected_hw=(depth_cal.height, depth_cal.width))
    if depth.shape != (depth_cal.height, depth_cal.width):
        raise DataError(f"{stem}_depth.bin", f"size {depth.shape[1]}x{depth.shape[0]} differs from depth.cal's "
                                             f"{depth_cal.width}x{depth_cal.height}")
    reg = register_depth_to_rgb(depth, depth_cal, rgb_cal, rgb.shape[:2])
    pose_path = Path(f"{stem}_pose.txt")
    if not with_pose:
        gt_R = gt_t = None
    elif pose_path.is_file():
        gt_R, gt_t = biwi_pose_to_sfm(*read_biwi_pose(pose_path), rgb_cal)
    else:
        gt_R, gt_t = np.full((3, 3), np.nan), np.full(3, np.nan)
    frame = RGBDFrame(index=index, time_s=frame_number / BIWI_FPS, rgb=rgb, depth=reg, K=rgb_cal.K.copy(),
                      source=str(stem))
    return frame, gt_R, gt_t


def read_biwi_frame(seq_dir: str | Path, frame_number: int) -> tuple[RGBDFrame, np.ndarray, np.ndarray]:
    """One BIWI frame -> ``(RGBDFrame, gt_R (3, 3), gt_t (3,))`` (registered depth; GT as in the module
    docstring, NaN when the frame has no pose file). ``frame.index`` is the BIWI frame number."""
    seq_dir = Path(seq_dir)
    return _frame(seq_dir, int(frame_number), int(frame_number), _load_cals(seq_dir))


class BiwiFrames:
    """Lazily loading list of the frames of one BIWI sequence (``len``, ``[i]``).

    ``on_error="lost"`` turns an unreadable frame into an empty one (zero depth, black image, ``source``
    starting with ``"bad_frame:"``) so the tracker reports it lost instead of the run crashing;
    ``"raise"`` re-raises the :class:`DataError`.
    """

    def __init__(self, seq_dir: Path, frame_numbers: list[int], cals, on_error: str = "lost"):
        if on_error not in ("lost", "raise"):
            raise ValueError("on_error must be 'lost' or 'raise'")
        self.seq_dir = seq_dir
        self.frame_numbers = frame_numbers
        self.cals = cals
        self.on_error = on_error

    def __len__(self) -> int:
        return len(self.frame_numbers)

    def rgb_frame(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """``(rgb (H, W, 3) uint8, K)`` of frame ``i`` without reading and registering its depth (the
        analysis's video pass); an unreadable image raises :class:`DataError`."""
        return _read_rgb(self.seq_dir / f"frame_{self.frame_numbers[i]:05d}_rgb.png"), self.cals[1].K.copy()

    def __getitem__(self, i: int) -> RGBDFrame:
        n = self.frame_numbers[i]
        try:
            return _frame(self.seq_dir, n, i, self.cals, with_pose=False)[0]  # the poses: read_biwi_sequence
        except DataError as e:
            if self.on_error == "raise":
                raise
            log.warning("BIWI frame %d unreadable, reported as lost: %s", n, e)
            rgb_cal = self.cals[1]
            return RGBDFrame(index=i, time_s=n / BIWI_FPS,
                             rgb=np.zeros((rgb_cal.height, rgb_cal.width, 3), np.uint8),
                             depth=np.zeros((rgb_cal.height, rgb_cal.width), np.float32),
                             K=rgb_cal.K.copy(), source=f"bad_frame: {e}")


def read_biwi_sequence(seq_dir: str | Path, on_error: str = "lost", max_frames: int | None = None) -> RGBDSequence:
    """A BIWI sequence folder -> :class:`RGBDSequence` with lazily loaded frames and per-frame GT.

    Frames are the ``frame_XXXXX_rgb.png`` files in ascending order (``frame.index`` = position,
    ``frame.time_s`` = frame number / 30); ground truth is read eagerly (small files), NaN rows where a
    pose file is missing. Calibration errors raise :class:`DataError` at once.
    """
    seq_dir = Path(seq_dir)
    if not seq_dir.is_dir():
        raise DataError(seq_dir, "BIWI sequence folder not found")
    cals = _load_cals(seq_dir)
    numbers = sorted(int(m.group(1)) for p in seq_dir.iterdir() if (m := _FRAME_RE.search(p.name)))
    if max_frames is not None:
        numbers = numbers[: int(max_frames)]
    if not numbers:
        raise DataError(seq_dir, "no frame_XXXXX_rgb.png files")
    gt_R = np.full((len(numbers), 3, 3), np.nan)
    gt_t = np.full((len(numbers), 3), np.nan)
    for i, n in enumerate(numbers):
        pose_path = seq_dir / f"frame_{n:05d}_pose.txt"
        if pose_path.is_file():
            gt_R[i], gt_t[i] = biwi_pose_to_sfm(*read_biwi_pose(pose_path), cals[1])
    return RGBDSequence(name=f"biwi_{seq_dir.name}", frames=BiwiFrames(seq_dir, numbers, cals, on_error),
                        gt_R=gt_R, gt_t=gt_t, segments=[], fps=BIWI_FPS)


def link_repeated_frame(seq_dir: str | Path, out_dir: str | Path, n: int, frame_number: int | None = None) -> Path:
    """A BIWI-format sequence of ``n`` frames in ``out_dir`` (created; must not exist or be empty), each one
    the frame ``frame_number`` of ``seq_dir`` (default its first), symlinked ``n`` times with its calibration
    files: a long recording at no disk cost, tracked throughout (the soak test of the analysis's memory,
    ``benchmarks/bench_analysis_memory.py``). Returns ``out_dir``."""
    seq_dir, out = Path(seq_dir).resolve(), Path(out_dir)
    if int(n) < 1:
        raise ValueError(f"link_repeated_frame: n must be >= 1, got {n}")
    if not seq_dir.is_dir():
        raise DataError(seq_dir, "BIWI sequence folder not found")
    if frame_number is None:
        numbers = sorted(int(m.group(1)) for p in seq_dir.iterdir() if (m := _FRAME_RE.search(p.name)))
        if not numbers:
            raise DataError(seq_dir, "no frame_XXXXX_rgb.png files")
        frame_number = numbers[0]
    names = ["depth.cal", "rgb.cal"] + [f"frame_{int(frame_number):05d}_{suf}" for suf in ("rgb.png", "depth.bin", "pose.txt")]
    for name in names:
        if not (seq_dir / name).is_file():
            raise DataError(seq_dir / name, "missing (needed to link a repeated BIWI frame)")
    if out.exists() and any(out.iterdir()):
        raise DataError(out, "exists and is not empty (the linked sequence needs a fresh folder)")
    out.mkdir(parents=True, exist_ok=True)
    for c in names[:2]:
        (out / c).symlink_to(seq_dir / c)
    for i in range(int(n)):
        for name, suf in zip(names[2:], ("rgb.png", "depth.bin", "pose.txt")):
            (out / f"frame_{i:05d}_{suf}").symlink_to(seq_dir / name)
    return out
