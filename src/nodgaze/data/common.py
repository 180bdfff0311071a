"""What every dataset reader shares: layout checks, the on-error policy, safe zip access, eye images.

Readers convert each dataset's own convention to docs/conventions.md (gaze pitch/yaw in the (normalized) camera
frame, head pose as the face direction's pitch/yaw) and return :class:`~nodgaze.core.GazeSamples`.
Bad input raises :class:`~nodgaze.core.errors.DataError` naming the file and, where there is one, the
row; with ``on_error="skip"`` a bad record (one sample, or a whole file that cannot be opened) is
skipped, counted in ``meta["num_skipped"]`` and listed in ``meta["skipped"]`` — never dropped silently.
"""

from __future__ import annotations

import logging
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
import zlib

import cv2
import numpy as np

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.samples import NUM_LANDMARKS, GazeSamples

log = logging.getLogger(__name__)

EYE_HW = (36, 60)  # thesis §5.6.4: network input 36x60
EYES = ("left", "right")
MAX_LISTED_ERRORS = 50


def check_on_error(on_error: str) -> str:
    if on_error not in ("raise", "skip"):
        raise ConfigError("data.on_error", f"must be 'raise' or 'skip', got {on_error!r}")
    return on_error


def check_eyes(eyes) -> tuple[str, ...]:
    eyes = tuple(str(e) for e in eyes)
    bad = [e for e in eyes if e not in EYES]
    if not eyes or bad:
        raise ConfigError("data.eyes", f"must be a non-empty subset of {list(EYES)}, got {list(eyes)}")
    return eyes


def require_dir(path: Path, dataset: str, layout: str) -> Path:
    """``path`` as a folder, or a :class:`DataError` that shows the layout the reader expects."""
    path = Path(path)
    if not path.is_dir():
        raise DataError(path, f"{dataset} folder not found. Expected layout:\n{layout.rstrip()}\n"
                              f"(see data/README.md; set data.root=<folder>)")
    return path


@dataclass
class SampleCollector:
    """Accumulates decoded samples and applies the ``on_error`` policy to bad records."""

    on_error: str = "raise"
    images: list = field(default_factory=list)
    gaze: list = field(default_factory=list)
    head: list = field(default_factory=list)
    subject: list = field(default_factory=list)
    landmarks: list = field(default_factory=list)
    subject_names: list = field(default_factory=list)
    sources: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    num_skipped: int = 0

    def __post_init__(self) -> None:
        check_on_error(self.on_error)

    def subject_index(self, name: str) -> int:
        if name not in self.subject_names:
            self.subject_names.append(name)
        return self.subject_names.index(name)

    def add_source(self, path: Path) -> None:
        self.sources.append(str(path))

    def add(self, image: np.ndarray, gaze, head, subject: str, landmarks=None) -> None:
        self.images.append(np.ascontiguousarray(image, dtype=np.uint8))
        self.gaze.append(np.asarray(gaze, dtype=np.float64))
        self.head.append(np.asarray(head, dtype=np.float64))
        self.subject.append(self.subject_index(subject))
        lm = np.full((NUM_LANDMARKS, 2), np.nan) if landmarks is None else np.asarray(landmarks, np.float64)
        self.landmarks.append(lm)

    def fail(self, error: DataError, count: int = 1) -> None:
        """Raise ``error`` (``on_error=raise``) or record it as ``count`` skipped samples."""
        if self.on_error == "raise":
            raise error
        self.num_skipped += count
        if len(self.skipped) < MAX_LISTED_ERRORS:
            self.skipped.append(str(error))
        log.warning("skipped: %s", error)

    def build(self, dataset: str, image_hw: tuple[int, int], empty_hint: str, **meta) -> GazeSamples:
        if not self.images:
            raise DataError(meta.pop("root", "."), f"no {dataset} samples found{empty_hint}"
                            + (f" ({self.num_skipped} skipped: {self.skipped[0]})" if self.skipped else ""))
        out = GazeSamples(images=np.stack(self.images), gaze=np.stack(self.gaze), head=np.stack(self.head),
                          subject=np.asarray(self.subject), landmarks=np.stack(self.landmarks),
                          subject_names=list(self.subject_names))
        out.meta.update(dataset=dataset, image_height=int(image_hw[0]), image_width=int(image_hw[1]),
                        num_skipped=int(self.num_skipped), skipped=list(self.skipped),
                        sources=list(self.sources), **meta)
        return out


def to_gray(image: np.ndarray) -> np.ndarray:
    """uint8 grayscale from gray, BGR or BGRA."""
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY)
    if img.ndim == 3:
        return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    return img.astype(np.uint8, copy=False)


def check_image_hw(image: np.ndarray, image_hw, path, row: int | None = None) -> np.ndarray:
    """The image as it is when its size is ``image_hw``; else a :class:`DataError` naming file and row."""
    h, w = int(image_hw[0]), int(image_hw[1])
    if image is None or image.ndim < 2 or image.shape[:2] != (h, w):
        got = "undecodable" if image is None else "x".join(map(str, image.shape[:2]))
        raise DataError(path, f"eye image is {got}, expected {h}x{w} (height x width)", row)
    return image


def mirror_eye(image: np.ndarray, gaze, head, landmarks=None):
    """A right eye as a left one: flip the image horizontally, negate gaze and head yaw (MPIIGaze custom).

    Mirroring about the camera's y-z plane maps a vector (x, y, z) to (-x, y, z), so pitch is kept and
    yaw = atan2(-x, -z) changes sign; landmark x becomes ``W - x`` (pixel-corner coordinates, origin at the
    top-left corner of the top-left pixel, as :mod:`nodgaze.eyes.crop`).
    """
    img = np.ascontiguousarray(image[:, ::-1])
    g = np.array([gaze[0], -gaze[1]], dtype=np.float64)
    h = np.array([head[0], -head[1]], dtype=np.float64)
    lm = None
    if landmarks is not None:
        lm = np.array(landmarks, dtype=np.float64, copy=True)
        lm[:, 0] = image.shape[1] - lm[:, 0]
    return img, g, h, lm


def safe_zip_names(zf: zipfile.ZipFile, path: Path) -> list[str]:
    """Names of a zip's entries; any entry that would escape its folder (absolute, ``..``) is refused."""
    names = []
    for info in zf.infolist():
        name = info.filename
        p = PurePosixPath(name.replace("\\", "/"))
        if name.startswith(("/", "\\")) or p.is_absolute() or ".." in p.parts or (len(name) > 1 and name[1] == ":"):
            raise DataError(path, f"zip entry {name!r} escapes its folder; refusing to read this archive")
        names.append(name)
    return names


MAX_ZIP_ENTRY_BYTES = 16 * 1024 * 1024  # an eye image is a few kB; larger entries are refused


def read_zip_entry(zf: zipfile.ZipFile, name: str, path: Path, row: int | None = None,
                   max_bytes: int = MAX_ZIP_ENTRY_BYTES) -> bytes:
    """One entry's bytes, bounded: the declared size is checked before reading and the actual size while
    reading (a zip bomb or a lying header stops at ``max_bytes``); a damaged entry (bad CRC, corrupt
    deflate stream, truncation) becomes a :class:`DataError` naming the archive, the entry and ``row``."""
    try:
        info = zf.getinfo(name)
    except KeyError:
        raise DataError(path, f"no entry {name!r}", row) from None
    if info.file_size > max_bytes:
        raise DataError(path, f"{name}: declared size {info.file_size} bytes exceeds the limit {max_bytes}", row)
    try:
        with zf.open(info) as f:
            data = f.read(max_bytes + 1)
    except (zipfile.BadZipFile, zlib.error, OSError, EOFError, ValueError, NotImplementedError) as e:
        raise DataError(path, f"{name}: damaged entry ({type(e).__name__}: {e})", row) from None
    if len(data) > max_bytes:
        raise DataError(path, f"{name}: more than {max_bytes} bytes when decompressed (declared "
                              f"{info.file_size}); refusing it", row)
    return data


def decode_image(data: bytes, gray: bool = True) -> np.ndarray | None:
    """Decode image bytes with OpenCV (None if they are not an image).

    OpenCV checks the header's size before allocating (at most 2^30 pixels) and raises ``cv2.error`` for
    a header past it, as for some damaged files: all of them are "not an image" here.
    """
    buf = np.frombuffer(data, dtype=np.uint8)
    if buf.size == 0:
        return None
    try:
        img = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE if gray else cv2.IMREAD_COLOR)
    except cv2.error:
        return None
    return img if img is not None and img.size > 0 else None


def read_image(path: Path, gray: bool = True, row: int | None = None) -> np.ndarray:
    """Read an image file (OpenCV); a :class:`DataError` naming the file if it cannot be decoded."""
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise DataError(path, f"cannot read image ({e.strerror or e})", row) from e
    img = decode_image(data, gray)
    if img is None:
        raise DataError(path, "not a decodable image (truncated or wrong format)", row)
    return img


def parse_floats(text: str, sep: str | None, path, row: int, expected: int | None = None,
                 minimum: int | None = None) -> np.ndarray:
    """One row of numbers; a :class:`DataError` with file and row when a field is not a number."""
    parts = [p for p in (text.split(sep) if sep else text.split()) if p.strip() != ""]
    try:
        vals = np.array([float(p) for p in parts], dtype=np.float64)
    except ValueError as e:
        raise DataError(path, f"not a number in {text.strip()[:80]!r} ({e})", row) from None
    if expected is not None and len(vals) != expected:
        raise DataError(path, f"expected {expected} values, found {len(vals)}", row)
    if minimum is not None and len(vals) < minimum:
        raise DataError(path, f"expected at least {minimum} values, found {len(vals)} (truncated?)", row)
    if not np.all(np.isfinite(vals)):
        raise DataError(path, "non-finite value", row)
    return vals


def subset(names, wanted, key: str) -> list:
    """``names`` filtered to ``wanted`` (None = all); unknown wanted names are a :class:`ConfigError`."""
    names = list(names)
    if wanted is None:
        return names
    wanted = [str(w) for w in wanted]
    missing = [w for w in wanted if w not in names]
    if missing:
        raise ConfigError(key, f"unknown {missing}; available: {names}")
    return [n for n in names if n in wanted]
