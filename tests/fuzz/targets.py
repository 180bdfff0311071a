"""The fuzz harness shared by the hypothesis tests (tests/fuzz/test_fuzz_*.py) and the atheris targets
(fuzz/fuzz_*.py): one :class:`Target` per reader of outside files, with valid seed inputs, the files a
mutation may touch, and the property every input must satisfy (:func:`run_case`):

    the reader returns valid data (the target's invariants: shapes, dtypes, finiteness, ranges), or raises
    :class:`~nodgaze.core.errors.DataError` whose message names a file of the input (and the byte offset
    where the target's format has one), within ``TIME_LIMIT_S`` of CPU time and ``MEMORY_LIMIT_BYTES``
    of peak traced memory (tracemalloc; numpy reports its buffers to it).

Seeds come from the writers the reader tests use (tests/data/writers.py, the RGB-D folder writer) and from
the real fixtures in ../shared/fixtures (BIWI frame, UnityEyes JSONs). A failing input is written to
``outputs/fuzz/crashes/<target>/<hash>/`` (its files, and ``case.txt`` with the mutations and the error).
"""

from __future__ import annotations

import functools
import hashlib
import io
import os
import shutil
import sys
import tempfile
import time
import tracemalloc
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
for p in (HERE, ROOT / "tests" / "data"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

import mutators  # noqa: E402
from mutators import Source, choice  # noqa: E402

from nodgaze.core.errors import DataError  # noqa: E402

SHARED = Path(os.environ.get("NODGAZE_SHARED", ROOT.parent / "shared"))
FIXTURES = SHARED / "fixtures"
OUT = ROOT / "outputs" / "fuzz"
TIME_LIMIT_S = 1.0
MEMORY_LIMIT_BYTES = 200 * 1024 * 1024
MAX_IMAGE_PIXELS = 1 << 26


class FuzzFailure(AssertionError):
    """An input that broke the property (raw exception, wrong data, too slow, too much memory)."""


@dataclass
class Target:
    """One reader under fuzzing.

    seeds: builds the valid inputs, each ``{relative path: bytes}`` (a folder); kinds: the files a
    mutation may change, with their kind (mutators.OPS); optional: files a mutation may delete;
    read(folder) -> result; check(result, folder) -> outcome label (None = "valid") or AssertionError;
    located(error): whether the DataError gives the place in the file (byte/row) where required.
    """

    name: str
    reader: str
    seeds: Callable[[], list[dict[str, bytes]]]
    kinds: dict[str, str]
    read: Callable[[Path], Any]
    check: Callable[[Any, Path], str | None]
    optional: tuple[str, ...] = ()
    located: Callable[[DataError], bool] | None = None
    examples: int = 200
    boundaries: dict[str, Callable[[bytes], list[int]]] = field(default_factory=dict)

    @functools.cached_property
    def seed_files(self) -> list[dict[str, bytes]]:
        return self.seeds()


@dataclass
class Case:
    target: str
    seed: int
    files: dict[str, bytes | None]
    mutations: list[tuple[str, str]]


@dataclass
class Outcome:
    label: str  # valid | error | error_located | skip | lost | ...
    mutations: list[tuple[str, str]]
    error: str = ""
    seconds: float = 0.0
    peak_bytes: int = 0


# ---------------------------------------------------------------- the case generator and the property

def make_case(target: Target, src: Source, max_mutations: int = 3) -> Case:
    seed = src.int(0, len(target.seed_files) - 1)
    files: dict[str, bytes | None] = dict(target.seed_files[seed])
    muts = []
    names = sorted(target.kinds)
    for _ in range(src.int(1, max_mutations)):
        name = choice(src, names)
        kind = target.kinds[name]
        ops = mutators.OPS[kind] + ((mutators.delete,) if name in target.optional else ())
        op = choice(src, ops)
        if files.get(name) is None:
            continue
        files[name] = op(files[name], kind, src, target.boundaries.get(name))
        muts.append((name, op.__name__))
    return Case(target.name, seed, files, muts)


def write_files(folder: Path, files: dict[str, bytes | None]) -> None:
    for rel, data in files.items():
        if data is None:
            continue
        p = folder / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)


def names_input(e: DataError, folder: Path) -> bool:
    """The error's message names a file (or the folder) of this input."""
    return str(folder) in str(e)


def _save_crash(case: Case, message: str) -> Path:
    h = hashlib.sha1(repr(sorted((k, v) for k, v in case.files.items() if v is not None)).encode()).hexdigest()[:12]
    d = OUT / "crashes" / case.target / h
    if d.exists():
        shutil.rmtree(d)
    write_files(d / "input", case.files)
    (d / "case.txt").write_text(f"target: {case.target}\nseed: {case.seed}\nmutations: {case.mutations}\n"
                                f"deleted: {[k for k, v in case.files.items() if v is None]}\n\n{message}\n")
    return d


READER_MODULES = ("nodgaze.headpose.io.biwi", "nodgaze.headpose.io.rgbd_folder", "nodgaze.data.mpiigaze",
                  "nodgaze.data.utmultiview", "nodgaze.data.eyediap", "nodgaze.data.gi4e", "nodgaze.data.columbiagaze",
                  "nodgaze.data.unityeyes", "nodgaze.eyes.unityeyes_json", "nodgaze.eyes.crop", "nodgaze.posedata.pose_csv",
                  "nodgaze.data.common", "nodgaze.data.normalize", "scipy.io", "yaml", "PIL.Image")


@functools.lru_cache(maxsize=1)
def _warm() -> None:
    """Import every reader before the first timed case (the first import of nodgaze.data loads torch)."""
    import importlib

    for m in READER_MODULES:
        importlib.import_module(m)


def run_case(target: Target, case: Case, workdir: Path | None = None) -> Outcome:
    """Write the case's files into a fresh folder, run the reader, check the property (module docstring)."""
    _warm()
    base = Path(workdir) if workdir is not None else OUT / "work"
    base.mkdir(parents=True, exist_ok=True)
    folder = Path(tempfile.mkdtemp(prefix=f"{target.name}_", dir=base))
    try:
        write_files(folder, case.files)
        error, result, raw = None, None, None
        tracemalloc.start()
        t0 = time.process_time()
        try:
            result = target.read(folder)
        except DataError as e:
            error = e
        except Exception as e:  # noqa: BLE001 — exactly what the property forbids
            raw = e
        finally:
            seconds = time.process_time() - t0
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
        problem = None
        label = "error"
        if raw is not None:
            problem = f"raw {type(raw).__name__}: {str(raw)[:500]}"
        elif error is not None:
            if not names_input(error, folder):
                problem = f"DataError does not name the input's file: {error}"
            elif target.located is not None:
                if not target.located(error):
                    problem = f"DataError does not give the byte/row: {error}"
                label = "error_located"
            elif error.row is not None or " byte " in str(error):
                label = "error_located"
        else:
            try:
                label = target.check(result, folder) or "valid"
            except AssertionError as e:
                import traceback

                line = traceback.extract_tb(e.__traceback__)[-1].line
                problem = f"invalid data returned: {e or line}"
        if problem is None and seconds > TIME_LIMIT_S:
            # timed once more before it counts: a one-time cost inside the call (a full garbage collection of
            # the suite's heap, a first use) once took an intrinsics.yaml read to 1.27 s in a fresh clone and not
            # on Hypothesis's replay; a reader that is really slow on this input is slow twice
            t0 = time.process_time()
            try:
                target.read(folder)
            except Exception:  # noqa: BLE001 — the outcome is the first call's; only its time is measured again
                pass
            seconds = min(seconds, time.process_time() - t0)
        if problem is None and seconds > TIME_LIMIT_S:
            problem = f"took {seconds:.2f} s CPU (limit {TIME_LIMIT_S} s)"
        if problem is None and peak > MEMORY_LIMIT_BYTES:
            problem = f"peak traced memory {peak / 2**20:.0f} MB (limit {MEMORY_LIMIT_BYTES / 2**20:.0f} MB)"
        if problem is not None:
            d = _save_crash(case, problem)
            raise FuzzFailure(f"{target.name}: {problem}\n  mutations: {case.mutations} (seed {case.seed})\n"
                              f"  input saved to {d}") from raw
        return Outcome(label, case.mutations, "" if error is None else str(error), seconds, peak)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


# ---------------------------------------------------------------- invariants shared by several readers

def _files_of(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _built(build: Callable[[Path], None]) -> dict[str, bytes]:
    """Run a writer into a scratch folder and return what it wrote."""
    (OUT / "seeds").mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=OUT / "seeds") as d:
        build(Path(d))
        return _files_of(Path(d))


def assert_rotation(R, tol=1e-2, what="R"):
    R = np.asarray(R)
    assert R.shape == (3, 3) and np.isfinite(R).all(), f"{what} not a finite 3x3"
    assert np.allclose(R @ R.T, np.eye(3), atol=tol) and abs(np.linalg.det(R) - 1) < tol, f"{what} not a rotation"


def check_samples(s, folder: Path, max_n: int, gaze_nan_ok: bool = False, head_nan_ok: bool = False) -> str:
    from nodgaze.core.samples import GazeSamples

    assert isinstance(s, GazeSamples)
    n = len(s)
    assert 0 < n <= max_n, f"{n} samples from an input that has at most {max_n}"
    assert s.images.shape == (n, 36, 60) and s.images.dtype == np.uint8, f"images {s.images.shape} {s.images.dtype}"
    assert s.gaze.shape == (n, 2) and s.head.shape == (n, 2)
    assert np.isfinite(s.gaze).all() or gaze_nan_ok, "non-finite gaze"
    assert np.isfinite(s.head).all() or head_nan_ok, "non-finite head pose"
    assert np.all(np.abs(s.gaze[np.isfinite(s.gaze)]) <= np.pi + 1e-9), "gaze angle out of range"
    assert np.all(np.abs(s.head[np.isfinite(s.head)]) <= np.pi + 1e-9), "head angle out of range"
    assert s.landmarks.shape == (n, 17, 2)
    lm = s.landmarks[np.isfinite(s.landmarks)]
    assert np.all(np.abs(lm) < 1e4), "landmarks far outside the crop"
    for msg in s.meta.get("skipped", []):
        assert str(folder) in msg, f"skip reason does not name a file: {msg}"
    return "skip" if s.meta.get("num_skipped") else "valid"


def _skip_then_raise(fn: Callable[[str], Any]):
    """Read with on_error="skip" and with "raise"; each returns samples or raises DataError."""
    out = []
    for mode in ("skip", "raise"):
        try:
            out.append(fn(mode))
        except DataError as e:
            out.append(e)
    return tuple(out)


def _error_label(e: DataError, folder: Path) -> str:
    if str(folder) not in str(e):
        raise AssertionError(f"DataError does not name the input: {e}")
    return "error_located" if e.row is not None or " byte " in str(e) else "error"


def _check_skip_raise(check_one):
    """Outcome ``"<raise-mode outcome>|<skip-mode outcome>"``, e.g. ``error_located|skip``."""
    def check(res, folder):
        skipped, raised = res
        s = "error" if isinstance(skipped, DataError) else check_one(skipped, folder)
        if isinstance(skipped, DataError):
            _error_label(skipped, folder)
        r = _error_label(raised, folder) if isinstance(raised, DataError) else check_one(raised, folder)
        if s == "error" and r == "valid":
            raise AssertionError("skip mode failed where raise mode read everything")
        return f"{r}|{s}"
    return check


# ---------------------------------------------------------------- BIWI

BIWI = FIXTURES / "biwi" / "hpdb" / "01"


def encode_biwi_depth(depth: np.ndarray) -> bytes:
    """BIWI run-length depth (headpose/io/biwi.py docstring) of an ``(H, W)`` int16 image."""
    h, w = depth.shape
    flat = depth.reshape(-1).astype("<i2")
    out = [np.array([w, h], "<i4").tobytes()]
    p = 0
    while p < flat.size:
        e = p
        while e < flat.size and flat[e] == 0:
            e += 1
        f = e
        while f < flat.size and flat[f] != 0:
            f += 1
        out.append(np.array([e - p, f - e], "<i4").tobytes() + flat[e:f].tobytes())
        p = f
    return b"".join(out)


def biwi_run_boundaries(data: bytes) -> list[int]:
    """Header end and every run header / run end of a BIWI depth file."""
    out, pos = [0, 4, 8], 8
    n_pix = 0
    if len(data) >= 8:
        w, h = (int(x) for x in np.frombuffer(data, "<i4", 2))
        n_pix = w * h if 0 < w and 0 < h and w * h <= 1 << 24 else 0
    p = 0
    while pos + 8 <= len(data) and p < n_pix and len(out) < 5000:
        ne, nf = (int(x) for x in np.frombuffer(data, "<i4", 2, pos))
        if ne < 0 or nf < 0:
            break
        out += [pos, pos + 4, pos + 8]
        pos += 8 + 2 * nf
        p += ne + nf
    out.append(min(pos, len(data)))
    return sorted(set(o for o in out if o <= len(data)))


def _small_biwi(d: Path) -> None:
    """A 64x48 BIWI sequence folder: a sphere-ish face 800-900 mm away, the fixture's pose."""
    yy, xx = np.mgrid[0:48, 0:64]
    r2 = (xx - 32.0) ** 2 + (yy - 24.0) ** 2
    depth = np.where(r2 < 15**2, 800 + np.sqrt(r2) * 5, 0).astype(np.int16)
    depth[::7, ::5] = 0
    (d / "frame_00003_depth.bin").write_bytes(encode_biwi_depth(depth))
    (d / "depth.cal").write_text("57.58 0 32\n0 57.58 24\n0 0 1\n\n0 0 0 0\n\n1 0 0\n0 1 0\n0 0 1\n\n0 0 0\n\n64 48\n")
    rgb_lines = (BIWI / "rgb.cal").read_text().splitlines()
    rgb_lines[:3] = ["51.77 0 32", "0 51.77 24", "0 0 1"]
    rgb_lines[-1] = "64 48"
    (d / "rgb.cal").write_text("\n".join(rgb_lines) + "\n")
    img = np.random.default_rng(3).integers(0, 255, (48, 64, 3)).astype(np.uint8)
    cv2.imwrite(str(d / "frame_00003_rgb.png"), img)
    shutil.copy(BIWI / "frame_00003_pose.txt", d / "frame_00003_pose.txt")


def _biwi_seeds(names=None) -> list[dict[str, bytes]]:
    small = _built(_small_biwi)
    real = {p.name: p.read_bytes() for p in sorted(BIWI.iterdir())}
    if names:
        return [{n: s[n] for n in names} for s in (small, real)]
    return [small, real]


def _read_depth(d: Path):
    from nodgaze.headpose.io.biwi import read_biwi_depth

    return read_biwi_depth(d / "frame_00003_depth.bin")


def _check_depth(depth, folder):
    assert depth.dtype == np.float32 and depth.ndim == 2 and depth.size > 0
    assert depth.size <= 2048 * 2048
    assert np.isfinite(depth).all() and depth.min() >= 0 and depth.max() <= 32767


def _read_cal(d: Path):
    from nodgaze.headpose.io.biwi import read_calibration

    return read_calibration(d / "rgb.cal")


def _check_cal(cal, folder):
    assert cal.K.shape == (3, 3) and np.isfinite(cal.K).all() and cal.K[0, 0] > 0 and cal.K[1, 1] > 0
    assert_rotation(cal.R, 1e-3)
    assert cal.t.shape == (3,) and np.isfinite(cal.t).all() and cal.dist.shape == (4,)
    assert 0 < cal.width * cal.height <= 2048 * 2048


def _read_pose(d: Path):
    from nodgaze.headpose.io.biwi import read_biwi_pose

    return read_biwi_pose(d / "frame_00003_pose.txt")


def _check_pose(res, folder):
    R, T = res
    assert_rotation(R, 2e-2)
    assert T.shape == (3,) and np.isfinite(T).all()


def _check_frame_obj(f, shape):
    assert f.rgb.dtype == np.uint8 and f.rgb.shape == (*shape, 3)
    assert f.depth.dtype == np.float32 and f.depth.shape == shape
    assert np.isfinite(f.depth).all() and f.depth.min() >= 0
    assert np.isfinite(f.K).all()


def _read_biwi_frame(d: Path):
    from nodgaze.headpose.io.biwi import read_biwi_frame, read_biwi_sequence

    out = []
    for fn in (lambda: read_biwi_frame(d, 3), lambda: (lambda s: (s, s.frames[0]))(read_biwi_sequence(d))):
        try:
            out.append(fn())
        except DataError as e:
            out.append(e)
    return tuple(out)


def _check_biwi_frame(res, folder):
    """Outcome ``"<read_biwi_frame outcome>|<sequence (on_error='lost') outcome>"``."""
    frame_out, seq_out = res
    if isinstance(frame_out, DataError):
        r = _error_label(frame_out, folder)
    else:
        frame, gt_R, gt_t = frame_out
        _check_frame_obj(frame, frame.depth.shape)
        assert frame.depth.shape == frame.rgb.shape[:2]
        assert np.isnan(gt_R).all() or np.isfinite(gt_R).all()
        r = "valid"
    if isinstance(seq_out, DataError):
        s = _error_label(seq_out, folder)
    else:
        seq, f = seq_out
        assert seq.gt_R.shape == (1, 3, 3)
        s = "valid"
        if f.source.startswith("bad_frame:"):
            assert str(folder) in f.source and not f.depth.any()
            s = "lost"
        _check_frame_obj(f, f.depth.shape)
    if r == "valid":
        assert s == "valid", "the sequence lost a frame that read_biwi_frame reads"
    return f"{r}|{s}"


# ---------------------------------------------------------------- RGB-D folder

INTR = "fx: 40.0\nfy: 40.0\ncx: 15.5\ncy: 11.5\nwidth: 32\nheight: 24\nfps: 15\n"
INTR_UNREG = INTR + ("depth_registered: false\n"
                     "depth_intrinsics: {fx: 40.0, fy: 40.0, cx: 15.5, cy: 11.5, width: 32, height: 24}\n"
                     "depth_to_rgb: {R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], t: [20.0, 0, 0]}\n")


def _rgbd_folder(d: Path, intr: str = INTR, n: int = 3) -> None:
    from nodgaze.posedata.pose_csv import write_pose_csv
    from nodgaze.geometry import FRONTAL_R
    from nodgaze.headpose.io.rgbd_folder import write_rgbd_frame, write_segments

    (d / "intrinsics.yaml").write_text(intr)
    for i in range(n):
        rgb = np.full((24, 32, 3), 20 * i, np.uint8)
        depth = np.full((24, 32), 900.0 + i)
        depth[0, :5] = 0
        write_rgbd_frame(d, f"{i:04d}", rgb, depth)
    tr = np.array([1, 0, 1][:n], bool)
    write_pose_csv(d / "seq.pose.csv", frame=np.arange(n), tracked=tr,
                   R=np.where(tr[:, None, None], np.repeat(FRONTAL_R[None], n, 0), np.nan),
                   t=np.array([[0, 0, 900.0]] * n))
    write_segments(d / "segments.csv", [(0, 1, "occlusion"), (2, 2, "speaking")])
    np.save(d / "landmarks_2d.npy", np.random.default_rng(0).uniform(0, 30, (n, 68, 2)).astype(np.float32))


def _rgbd_seeds():
    return [_built(_rgbd_folder), _built(lambda d: _rgbd_folder(d, INTR_UNREG, 2))]


def _read_intrinsics(d: Path):
    from nodgaze.headpose.io.rgbd_folder import read_intrinsics

    return read_intrinsics(d / "intrinsics.yaml")


def _check_intrinsics(intr, folder):
    assert intr.K.shape == (3, 3) and np.isfinite(intr.K).all() and intr.K[0, 0] > 0 and intr.K[1, 1] > 0
    assert 0 < intr.width and 0 < intr.height and intr.width * intr.height <= MAX_IMAGE_PIXELS
    assert np.isfinite(intr.fps) and intr.fps > 0
    if not intr.registered:
        assert_rotation(intr.R, 1e-3)
        assert np.isfinite(intr.t).all() and np.isfinite(intr.K_depth).all()
        assert intr.depth_size[0] * intr.depth_size[1] <= MAX_IMAGE_PIXELS


def _read_segments(d: Path):
    from nodgaze.headpose.io.rgbd_folder import read_segments

    return read_segments(d / "segments.csv")


def _check_segments(segs, folder):
    for s in segs:
        assert isinstance(s.start, int) and isinstance(s.end, int) and 0 <= s.start <= s.end and s.label


def _read_rgbd(d: Path):
    from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder

    seq = read_rgbd_folder(d)
    return seq, [seq.frames[i] for i in range(len(seq))]


def _check_rgbd(res, folder):
    seq, frames = res
    n = len(frames)
    assert 0 < n <= 3 and np.isfinite(seq.fps) and seq.fps > 0
    label = "valid"
    for f in frames:
        _check_frame_obj(f, frames[0].depth.shape)
        if f.source.startswith("bad_frame:"):
            assert str(folder) in f.source, f.source
            label = "lost"
    if seq.gt_R is not None:
        assert seq.gt_R.shape == (n, 3, 3) and seq.gt_t.shape == (n, 3)
        for R in seq.gt_R:
            if np.isfinite(R).all():
                assert_rotation(R, 1e-6)
    _check_segments(seq.segments, folder)
    return label


# ---------------------------------------------------------------- MPIIGaze

def _mpii_root(d: Path, with_filenames: bool = True) -> None:
    from writers import write_mpiigaze

    write_mpiigaze(d, people=("p00",), days=("day01",), n=3, with_filenames=with_filenames)


def _mpii_seeds():
    import scipy.io

    seeds = [_built(_mpii_root), _built(lambda d: _mpii_root(d, False))]
    # a compressed copy of the first seed's day
    mat = scipy.io.loadmat(io.BytesIO(seeds[0]["Data/Normalized/p00/day01.mat"]))
    buf = io.BytesIO()
    scipy.io.savemat(buf, {k: v for k, v in mat.items() if not k.startswith("__")}, do_compression=True)
    seeds.append({**seeds[0], "Data/Normalized/p00/day01.mat": buf.getvalue()})
    return seeds


MPII_MAT = "Data/Normalized/p00/day01.mat"
MPII_LIST = "Evaluation Subset/sample list for eye image/p00.txt"


def _read_mat(d: Path):
    from nodgaze.data.mpiigaze import load_day

    return load_day(d / MPII_MAT)


def _check_mat(day, folder):
    n = None
    for eye in ("left", "right"):
        img, gaze, pose = day[eye]
        n = len(img) if n is None else n
        assert img.dtype == np.uint8 and img.shape == (n, 36, 60) and n == len(img)
        assert gaze.shape == (n, 3) and pose.shape == (n, 3)
        assert np.isfinite(gaze).all() and np.isfinite(pose).all()
    assert day["filenames"] is None or len(day["filenames"]) == n


def _read_mpii(d: Path):
    from nodgaze.data.mpiigaze import read_mpiigaze

    return _skip_then_raise(lambda oe: read_mpiigaze(d, on_error=oe))


# ---------------------------------------------------------------- UTMultiview

UT_CSV, UT_ZIP = "s00/test/000_left.csv", "s00/test/000_left.zip"


def _ut_seeds():
    from writers import write_utmultiview

    plain = _built(lambda d: write_utmultiview(d, people=("s00",), groups=1, rows=3))
    plain = {k: v for k, v in plain.items() if "left" in k}
    entries = mutators._entries(plain[UT_ZIP])
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for n, c in entries:
            zf.writestr(n, c)
    return [plain, {**plain, UT_ZIP: buf.getvalue()}]


def _read_ut(d: Path):
    from nodgaze.data.utmultiview import read_utmultiview

    return _skip_then_raise(lambda oe: read_utmultiview(d, eyes=("left",), on_error=oe))


# ---------------------------------------------------------------- Eyediap

EYEDIAP = "Data/1_A_CS_S/"


def _eyediap_seeds():
    from writers import write_eyediap_session

    return [_built(lambda d: write_eyediap_session(d, frames=4, size=(160, 120)))]


def _read_eyediap_cal(d: Path):
    from nodgaze.data.eyediap import read_calibration

    return read_calibration(d / (EYEDIAP + "rgb_vga_calibration.txt"))


def _check_eyediap_cal(cal, folder):
    assert cal["K"].shape == (3, 3) and cal["R"].shape == (3, 3) and cal["T"].shape == (3,)
    for k in ("K", "R", "T"):
        assert np.isfinite(cal[k]).all()
    assert len(cal["size"]) == 2


def _read_eyediap_table(d: Path):
    from nodgaze.data.eyediap import read_frame_table

    return read_frame_table(d / (EYEDIAP + "head_pose.txt"), 12)


def _check_eyediap_table(table, folder):
    for k, v in table.items():
        assert isinstance(k, int) and v.ndim == 1 and len(v) >= 12 and np.isfinite(v).all()


def _read_eyediap(d: Path):
    from nodgaze.data.eyediap import read_eyediap

    return _skip_then_raise(lambda oe: read_eyediap(d, frame_step=1, on_error=oe))


# ---------------------------------------------------------------- GI4E

GI4E_LABELS, GI4E_IMAGE = "labels/image_labels.txt", "images/001_01.png"


def _gi4e_seeds():
    from writers import write_gi4e

    return [_built(lambda d: write_gi4e(d, names=("001_01.png",)))]


def _read_gi4e_labels(d: Path):
    from nodgaze.data.gi4e import read_gi4e_labels

    return read_gi4e_labels(d / GI4E_LABELS)


def _check_gi4e_labels(labels, folder):
    for name, pts in labels.items():
        assert pts.shape == (6, 2) and np.isfinite(pts).all()


def _read_gi4e(d: Path):
    from nodgaze.data.gi4e import read_gi4e

    # the seed images are drawn eyes, not faces: the labelled corners place the crops (the dlib path
    # shares its detector with the ColumbiaGaze target)
    return _skip_then_raise(lambda oe: read_gi4e(d, on_error=oe, crop_from="labels"))


# ---------------------------------------------------------------- ColumbiaGaze

COLUMBIA_IMAGE = "0001/0001_2m_15P_10V_-5H.jpg"


def _columbia_seeds():
    from writers import write_columbia

    _dlib_loaded()
    return [_built(lambda d: write_columbia(d, SHARED))]


@functools.lru_cache(maxsize=1)
def _dlib_loaded() -> None:
    """Load dlib's models once, outside the timed read (about 1 s and 100 MB, as on a reader's first image)."""
    from nodgaze.data.columbiagaze import _dlib_models, default_predictor_path

    _dlib_models(str(default_predictor_path()))


def _read_columbia(d: Path):
    from nodgaze.data.columbiagaze import read_columbiagaze

    return read_columbiagaze(d, upsample=0)  # the face fills the frame; dlib's upsampling costs 4x


# ---------------------------------------------------------------- UnityEyes

def _unity_seeds():
    j1 = (FIXTURES / "unityeyes" / "1.json").read_bytes()
    j2 = (FIXTURES / "unityeyes2" / "30.json").read_bytes()
    ok, jpg = cv2.imencode(".jpg", np.random.default_rng(1).integers(60, 200, (480, 640)).astype(np.uint8))
    return [{"imgs/1.json": j1, "imgs/1.jpg": jpg.tobytes()},
            {"imgs/1.json": j2, "imgs/1.jpg": (FIXTURES / "unityeyes2" / "30.jpg").read_bytes()}]


def _read_unity_json(d: Path):
    from nodgaze.eyes.unityeyes_json import read_unityeyes_json

    return read_unityeyes_json(d / "imgs" / "1.json", image_height=480)


def _check_unity_json(rec, folder):
    from nodgaze.eyes.layout import NUM_CARUNCLE, NUM_LIMBUS, NUM_MARGIN

    for attr, n in (("interior_margin", NUM_MARGIN), ("caruncle", NUM_CARUNCLE), ("iris", NUM_LIMBUS)):
        pts = getattr(rec, attr)
        if pts is not None:
            assert pts.shape == (n, 2), f"{attr} {pts.shape}"
            assert np.isfinite(pts).all() and np.isfinite(getattr(rec, attr + "_depth")).all()
    if rec.look_vec is not None:
        assert rec.look_vec.shape == (3,) and np.isfinite(rec.look_vec).all() and np.linalg.norm(rec.look_vec) > 0
        assert np.isfinite(rec.gaze).all()
    if rec.head_pose_deg is not None:
        assert np.all((0 <= rec.head_pose_deg) & (rec.head_pose_deg < 360)) and np.isfinite(rec.head).all()
    for v in (rec.pupil_size, rec.iris_size):
        assert v is None or np.isfinite(v)
    if rec.shape_coeffs is not None:
        assert np.isfinite(rec.shape_coeffs).all()


def _read_unity(d: Path):
    from nodgaze.data.unityeyes import read_unityeyes

    return _skip_then_raise(lambda oe: read_unityeyes(d, on_error=oe))


# ---------------------------------------------------------------- pose / gesture CSV

def _pose_seeds():
    from nodgaze.posedata.pose_csv import write_gestures_csv, write_pose_csv
    from nodgaze.geometry import FRONTAL_R, rot_y

    def build(d: Path):
        R = np.stack([rot_y(0.05 * i) @ FRONTAL_R for i in range(6)])
        tr = np.array([1, 1, 0, 1, 1, 1], bool)
        write_pose_csv(d / "a.pose.csv", frame=np.array([0, 1, 2, 3, 5, 6]), tracked=tr,
                       R=np.where(tr[:, None, None], R, np.nan), t=np.array([[1.0, 2.0, 600.0]] * 6))
        write_gestures_csv(d / "a.gestures.csv", [(1, 3, "nod", "obvious"), (4, 6, "shake", "subtle")])

    return [_built(build)]


def _read_pose_csv(d: Path):
    from nodgaze.posedata.pose_csv import read_pose_csv

    return read_pose_csv(d / "a.pose.csv")


def _check_pose_csv(seq, folder):
    from nodgaze.posedata.pose_csv import MAX_GAP_FRAMES

    n = len(seq)
    assert 0 < n <= 60 * (MAX_GAP_FRAMES + 1)
    assert np.all(np.diff(seq.frame) == 1), "frame grid not contiguous after gap filling"
    assert np.isfinite(seq.time_s).all()
    assert seq.R.shape == (n, 3, 3) and seq.t.shape == (n, 3)
    tr = seq.tracked
    assert np.isnan(seq.R[~tr]).all() and np.isnan(seq.t[~tr]).all()
    assert np.isfinite(seq.R[tr]).all() and np.isfinite(seq.t[tr]).all()
    for R in seq.R[tr]:
        assert_rotation(R, 1e-6)


def _read_gestures(d: Path):
    from nodgaze.posedata.pose_csv import read_gestures_csv

    return read_gestures_csv(d / "a.gestures.csv")


def _check_gestures(gs, folder):
    from nodgaze.posedata.pose_csv import GESTURE_LABELS, GESTURE_STRENGTHS

    for g in gs:
        assert isinstance(g.start_frame, int) and g.start_frame <= g.end_frame
        assert g.label in GESTURE_LABELS and g.strength in GESTURE_STRENGTHS


# ---------------------------------------------------------------- images

def _image_seeds():
    from writers import eye_image

    gray = eye_image(0)
    color = np.random.default_rng(2).integers(0, 255, (48, 64, 3)).astype(np.uint8)
    out = []
    for ext, img in ((".png", gray), (".jpg", color), (".bmp", gray), (".png", color)):
        ok, buf = cv2.imencode(ext, img)
        out.append({"img.bin": buf.tobytes()})
    return out


def _read_image(d: Path):
    from nodgaze.data.common import read_image

    data = (d / "img.bin").read_bytes()
    return read_image(d / "img.bin", gray=True), read_image(d / "img.bin", gray=False), len(data)


def _check_image(res, folder):
    gray, color, _ = res
    assert gray.dtype == np.uint8 and gray.ndim == 2 and gray.size > 0
    assert color.dtype == np.uint8 and color.ndim == 3 and color.shape[2] == 3
    assert gray.size <= MAX_IMAGE_PIXELS and color.shape[:2] == gray.shape


# ---------------------------------------------------------------- the registry

def _byte_located(e: DataError) -> bool:
    return "byte" in str(e) or "not found" in str(e)


def _row_located(e: DataError) -> bool:
    return e.row is not None or "not found" in str(e) or "empty" in str(e) or "no data rows" in str(e)


def _targets() -> dict[str, Target]:
    ut_check = _check_skip_raise(lambda s, f: check_samples(s, f, 3))
    mp_check = _check_skip_raise(lambda s, f: check_samples(s, f, 6))
    ed_check = _check_skip_raise(lambda s, f: check_samples(s, f, 8))
    gi_check = _check_skip_raise(lambda s, f: check_samples(s, f, 2, gaze_nan_ok=True))
    ue_check = _check_skip_raise(lambda s, f: check_samples(s, f, 1, head_nan_ok=True))
    rgbd_kinds = {"intrinsics.yaml": "text", "rgb/0000.png": "image", "depth/0001.png": "image",
                  "seq.pose.csv": "text", "segments.csv": "text", "landmarks_2d.npy": "npy"}
    ts = [
        Target("biwi_depth", "headpose.io.biwi.read_biwi_depth (frame_XXXXX_depth.bin)",
               lambda: _biwi_seeds(["frame_00003_depth.bin"]), {"frame_00003_depth.bin": "binary"},
               _read_depth, _check_depth, located=_byte_located, examples=300,
               boundaries={"frame_00003_depth.bin": biwi_run_boundaries}),
        Target("biwi_cal", "headpose.io.biwi.read_calibration (depth.cal, rgb.cal)",
               lambda: _biwi_seeds(["rgb.cal"]), {"rgb.cal": "text"}, _read_cal, _check_cal, examples=250),
        Target("biwi_pose", "headpose.io.biwi.read_biwi_pose (frame_XXXXX_pose.txt)",
               lambda: _biwi_seeds(["frame_00003_pose.txt"]), {"frame_00003_pose.txt": "text"},
               _read_pose, _check_pose, examples=250),
        Target("biwi_frame", "headpose.io.biwi.read_biwi_frame / read_biwi_sequence(on_error='lost')",
               _biwi_seeds, {"frame_00003_depth.bin": "binary", "depth.cal": "text", "rgb.cal": "text",
                             "frame_00003_pose.txt": "text", "frame_00003_rgb.png": "image"},
               _read_biwi_frame, _check_biwi_frame, optional=("frame_00003_pose.txt", "frame_00003_depth.bin"),
               examples=200, boundaries={"frame_00003_depth.bin": biwi_run_boundaries}),
        Target("rgbd_intrinsics", "headpose.io.rgbd_folder.read_intrinsics (intrinsics.yaml)",
               lambda: [{"intrinsics.yaml": s["intrinsics.yaml"]} for s in _rgbd_seeds()],
               {"intrinsics.yaml": "text"}, _read_intrinsics, _check_intrinsics, examples=250),
        Target("rgbd_segments", "headpose.io.rgbd_folder.read_segments (segments.csv)",
               lambda: [{"segments.csv": _rgbd_seeds()[0]["segments.csv"]}], {"segments.csv": "text"},
               _read_segments, _check_segments, examples=200),
        Target("rgbd_folder", "headpose.io.rgbd_folder.read_rgbd_folder + every frame",
               _rgbd_seeds, rgbd_kinds, _read_rgbd, _check_rgbd,
               optional=("seq.pose.csv", "segments.csv", "landmarks_2d.npy", "depth/0001.png", "rgb/0000.png"),
               examples=250),
        Target("mpiigaze_mat", "data.mpiigaze.load_day (dayYY.mat)",
               lambda: [{MPII_MAT: s[MPII_MAT]} for s in _mpii_seeds()], {MPII_MAT: "mat"},
               _read_mat, _check_mat, examples=250),
        Target("mpiigaze", "data.mpiigaze.read_mpiigaze (day .mat + evaluation list), skip and raise",
               _mpii_seeds, {MPII_MAT: "mat", MPII_LIST: "text"}, _read_mpii, mp_check,
               optional=(MPII_LIST,), examples=200),
        Target("utmultiview", "data.utmultiview.read_utmultiview (csv + zip), skip and raise",
               _ut_seeds, {UT_CSV: "text", UT_ZIP: "zip"}, _read_ut, ut_check, optional=(UT_ZIP,), examples=250),
        Target("eyediap_calibration", "data.eyediap.read_calibration (rgb_vga_calibration.txt)",
               lambda: [{k: v for k, v in s.items() if k.endswith("calibration.txt")} for s in _eyediap_seeds()],
               {EYEDIAP + "rgb_vga_calibration.txt": "text"}, _read_eyediap_cal, _check_eyediap_cal, examples=200),
        Target("eyediap_table", "data.eyediap.read_frame_table (head_pose.txt, eye_tracking.txt, ...)",
               lambda: [{k: v for k, v in s.items() if k.endswith("head_pose.txt")} for s in _eyediap_seeds()],
               {EYEDIAP + "head_pose.txt": "text"}, _read_eyediap_table, _check_eyediap_table, examples=200),
        Target("eyediap", "data.eyediap.read_eyediap (a whole session), skip and raise",
               _eyediap_seeds, {EYEDIAP + n: "text" for n in ("rgb_vga_calibration.txt", "head_pose.txt",
                                                              "eye_tracking.txt", "screen_coordinates.txt")}
               | {EYEDIAP + "rgb_vga.mov": "binary"}, _read_eyediap, ed_check,
               optional=(EYEDIAP + "screen_coordinates.txt",), examples=150),
        Target("gi4e_labels", "data.gi4e.read_gi4e_labels (labels/*.txt)",
               lambda: [{GI4E_LABELS: s[GI4E_LABELS]} for s in _gi4e_seeds()], {GI4E_LABELS: "text"},
               _read_gi4e_labels, _check_gi4e_labels, examples=200),
        Target("gi4e", "data.gi4e.read_gi4e (labels + images), skip and raise",
               _gi4e_seeds, {GI4E_LABELS: "text", GI4E_IMAGE: "image"}, _read_gi4e, gi_check,
               optional=(GI4E_IMAGE,), examples=200),
        Target("columbiagaze", "data.columbiagaze.read_columbiagaze (image mutations; dlib is slow)",
               _columbia_seeds, {COLUMBIA_IMAGE: "image"}, _read_columbia,
               lambda s, f: check_samples(s, f, 2), examples=15),
        Target("unityeyes_json", "eyes.unityeyes_json.read_unityeyes_json (N.json)",
               lambda: [{"imgs/1.json": s["imgs/1.json"]} for s in _unity_seeds()], {"imgs/1.json": "json"},
               _read_unity_json, _check_unity_json, examples=300),
        Target("unityeyes", "data.unityeyes.read_unityeyes (N.json + N.jpg), skip and raise",
               _unity_seeds, {"imgs/1.json": "json", "imgs/1.jpg": "image"}, _read_unity, ue_check,
               optional=("imgs/1.jpg",), examples=250),
        Target("pose_csv", "posedata.pose_csv.read_pose_csv (*.pose.csv)",
               lambda: [{"a.pose.csv": s["a.pose.csv"]} for s in _pose_seeds()], {"a.pose.csv": "text"},
               _read_pose_csv, _check_pose_csv, located=_row_located, examples=300),
        Target("gestures_csv", "posedata.pose_csv.read_gestures_csv (*.gestures.csv)",
               lambda: [{"a.gestures.csv": s["a.gestures.csv"]} for s in _pose_seeds()],
               {"a.gestures.csv": "text"}, _read_gestures, _check_gestures, located=_row_located, examples=250),
        Target("image", "data.common.read_image / decode_image (PNG, JPEG, BMP, ...)",
               _image_seeds, {"img.bin": "image"}, _read_image, _check_image, examples=250),
    ]
    return {t.name: t for t in ts}


TARGETS = _targets()


# ---------------------------------------------------------------- ColumbiaGaze file names (no files)

def parse_name_property(name: str) -> None:
    """``parse_name`` returns None or (subject 4 digits, distance, P, V, H ints) without raising."""
    from nodgaze.data.columbiagaze import parse_name

    out = parse_name(name)
    if out is not None:
        subject, dist, P, V, H = out
        assert len(subject) == 4 and subject.isdigit()
        assert all(isinstance(v, int) for v in (dist, P, V, H))


NAME_SEEDS = ("0001_2m_15P_10V_-5H.jpg", "0056_2m_-30P_-10V_15H.jpg", "0003_2m_0P_0V_0H.JPG")


def mutate_name(src: Source) -> str:
    name = choice(src, NAME_SEEDS).encode()
    for _ in range(src.int(1, 3)):
        op = choice(src, (mutators.truncate_boundary, mutators.bitflip, mutators.extreme_number, mutators.insert,
                          mutators.encoding))
        name = op(name, "text", src)
    return name.decode("utf-8", errors="replace")
