"""Mutations of valid input files, driven by any source of choices (hypothesis or atheris).

Every mutation takes the current bytes of one file, its kind (``binary``, ``text``, ``json``, ``zip``,
``image``, ``npy``, ``mat``) and a :class:`Source`; it returns the new bytes, or ``None`` to delete the file.
The mutation classes (named in docs/RELIABILITY.md) are:

- ``truncate_boundary``: cut at a structural boundary of the format (header end, row/record/run boundary,
  zip local header, JSON bracket), give or take a few bytes;
- ``truncate_random``: cut at any offset;
- ``bitflip``: flip 1-8 bits anywhere;
- ``extreme_number``: a size/count field (binary: an int32/int16 at a boundary) or a number token (text)
  replaced by a huge, negative, zero, NaN/inf or non-numeric value;
- ``rows``: a row/line duplicated, deleted, swapped with another, or all rows reversed (out-of-order and
  duplicate frames);
- ``empty``: a 0-byte file; ``delete``: the file removed;
- ``encoding``: UTF-16 with BOM, a UTF-8 BOM, Latin-1 bytes, NUL bytes, CRLF line ends;
- ``wrong_type`` (JSON): a node replaced by a value of another type, a huge number, deep nesting;
- ``insert``: random bytes inserted at a boundary;
- ``zip_entry`` / ``zip_bomb`` (zip): the archive rebuilt with one entry's image mutated and deflated, or
  with an entry that inflates far past the entry limit;
- ``image_variant`` / ``image_dims`` (image): re-encoded in another format, size, depth or channel count,
  or the header's width/height set huge (PNG with a valid CRC);
- ``mat_variant`` (MATLAB): fields removed or replaced by values of another type, shape or dtype.
"""

from __future__ import annotations

import functools
import io
import json
import re
import struct
import zipfile
import zlib
from typing import Callable, Protocol, Sequence

import numpy as np


class Source(Protocol):
    """Where the mutation choices come from."""

    def int(self, lo: int, hi: int) -> int: ...

    def bytes(self, n: int) -> bytes: ...


def choice(src: Source, seq: Sequence):
    return seq[src.int(0, len(seq) - 1)]


class RandomSource:
    """A seeded numpy source (for scripts and the corpus writer)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def int(self, lo: int, hi: int) -> int:
        return int(self.rng.integers(lo, hi + 1))

    def bytes(self, n: int) -> bytes:
        return self.rng.integers(0, 256, n, dtype=np.uint8).tobytes()


EXTREME_INTS = (0, -1, 1, 2**31 - 1, -(2**31), 2**16, 2**24, 65535, 32767, -32768, 10_000_000, 640 * 480 + 1)
EXTREME_TOKENS = ("nan", "NaN", "inf", "-inf", "1e309", "-1e309", "1e300", "-1e300", "0", "-0", "-1",
                  "99999999999999999999", "9" * 5000, "-2147483648", "1e-320", "0x10", "abc", "", "1.2.3",
                  "true", "null", "١٢", "1_000", "+.5", "--1", "1e", ".")
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


# ---------------------------------------------------------------- structural boundaries

def text_boundaries(data: bytes) -> list[int]:
    """Line ends, separators and bracket positions of a text file."""
    out = {0, len(data)}
    for i, b in enumerate(data[:200_000]):
        if b in b"\n,;:[]{}()\t ":
            out.add(i)
            out.add(i + 1)
    return sorted(out)


def zip_boundaries(data: bytes) -> list[int]:
    """Starts of local headers, central directory records and the end record, and their size fields."""
    out = {0, len(data)}
    for sig, fields in ((b"PK\x03\x04", (14, 18, 22, 26, 28, 30)), (b"PK\x01\x02", (16, 20, 24, 28, 42, 46)),
                        (b"PK\x05\x06", (8, 10, 12, 16, 20, 22))):
        for m in re.finditer(re.escape(sig), data):
            out.add(m.start())
            out.update(m.start() + f for f in fields)
    return sorted(o for o in out if o <= len(data))


def png_boundaries(data: bytes) -> list[int]:
    out, pos = {0, 8, len(data)}, 8
    while pos + 8 <= len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        out.update((pos, pos + 4, pos + 8))
        pos += 12 + n
        out.add(min(pos, len(data)))
    return sorted(out)


def mat_boundaries(data: bytes) -> list[int]:
    """MATLAB v5: the 128-byte header, then each data element's 8-byte tag (type, size)."""
    out, pos = {0, 116, 124, 128, len(data)}, 128
    while pos + 8 <= len(data):
        out.update((pos, pos + 4, pos + 8))
        t, n = struct.unpack("<II", data[pos:pos + 8])
        if t >> 16:  # small data element
            pos += 8
        else:
            pos += 8 + n + (-n % 8)
        out.add(min(pos, len(data)))
    sub = 136  # the first matrix's sub-element tags (array flags, dims, name, ...)
    while sub + 8 <= min(len(data), 4096):
        out.update((sub, sub + 4))
        t, n = struct.unpack("<II", data[sub:sub + 8])
        sub += 8 if (t >> 16 or n >= 4096) else 8 + n + (-n % 8)
    return sorted(out)


def npy_boundaries(data: bytes) -> list[int]:
    out = {0, 6, 8, 10, len(data)}
    if len(data) >= 10:
        (hl,) = struct.unpack("<H", data[8:10])
        out.add(min(10 + hl, len(data)))
    return sorted(out)


def boundaries(data: bytes, kind: str, extra: Callable[[bytes], list[int]] | None = None) -> list[int]:
    if extra is not None:
        b = extra(data)
    elif kind == "zip":
        b = zip_boundaries(data)
    elif kind == "image" and data.startswith(b"\x89PNG"):
        b = png_boundaries(data)
    elif kind == "mat":
        b = mat_boundaries(data)
    elif kind == "npy":
        b = npy_boundaries(data)
    elif kind in ("text", "json"):
        b = text_boundaries(data)
    else:
        b = [0, len(data)]
    return b or [0]


# ---------------------------------------------------------------- generic byte mutations

def truncate_boundary(data, kind, src, bfun=None):
    cut = choice(src, boundaries(data, kind, bfun)) + src.int(-2, 2)
    return data[:max(0, min(len(data), cut))]


def truncate_random(data, kind, src, bfun=None):
    return data[:src.int(0, max(0, len(data) - 1))] if data else data


def bitflip(data, kind, src, bfun=None):
    if not data:
        return data
    b = bytearray(data)
    for _ in range(src.int(1, 8)):
        i = src.int(0, len(b) - 1)
        b[i] ^= 1 << src.int(0, 7)
    return bytes(b)


def extreme_number(data, kind, src, bfun=None):
    if kind in ("text", "json", "npy"):
        tokens = list(_NUMBER.finditer(data[:200_000]))
        if tokens:
            m = choice(src, tokens)
            return data[:m.start()] + choice(src, EXTREME_TOKENS).encode() + data[m.end():]
        return data
    if len(data) < 4:
        return data
    b = boundaries(data, kind, bfun)
    pos = choice(src, b) if src.int(0, 3) else src.int(0, len(data) - 4)
    pos = max(0, min(pos, len(data) - 4))
    v = choice(src, EXTREME_INTS)
    fmt = choice(src, ("<i", "<i", ">i", "<h"))
    if fmt == "<h":
        v = max(-32768, min(32767, v))
    packed = struct.pack(fmt, v)
    return data[:pos] + packed + data[pos + len(packed):]


def rows(data, kind, src, bfun=None):
    lines = data.splitlines(keepends=True)
    if len(lines) < 2:
        return data + data
    op = src.int(0, 4)
    i, j = src.int(0, len(lines) - 1), src.int(0, len(lines) - 1)
    if op == 0:
        lines.insert(j, lines[i])  # duplicate
    elif op == 1:
        del lines[i]
    elif op == 2:
        lines[i], lines[j] = lines[j], lines[i]
    elif op == 3:
        lines = lines[:1] + lines[1:][::-1]  # data rows reversed (out of order)
    else:
        lines = lines[: i + 1] + [lines[i]] * src.int(2, 50) + lines[i + 1:]
    if lines and not lines[-1].endswith(b"\n"):
        lines[-1] += b"\n"
    return b"".join(lines)


def empty(data, kind, src, bfun=None):
    return b""


def delete(data, kind, src, bfun=None):
    return None


def encoding(data, kind, src, bfun=None):
    op = src.int(0, 5)
    text = data.decode("utf-8", errors="replace")
    if op == 0:
        return text.encode("utf-16")
    if op == 1:
        return b"\xef\xbb\xbf" + data
    pos = choice(src, boundaries(data, kind, bfun))
    if op == 2:
        return data[:pos] + b"\xe9\xff" + data[pos:]  # Latin-1 bytes, invalid UTF-8
    if op == 3:
        return data[:pos] + b"\x00" * src.int(1, 4) + data[pos:]
    if op == 4:
        return data.replace(b"\n", b"\r\n")
    return text.replace("0", "\u0660").encode("utf-8")  # Arabic-Indic digits: int() and float() take them


def insert(data, kind, src, bfun=None):
    pos = choice(src, boundaries(data, kind, bfun))
    return data[:pos] + src.bytes(src.int(1, 16)) + data[pos:]


# ---------------------------------------------------------------- JSON

_WRONG = (None, True, 0, -1, 1e308, -1e308, "", "()", "(1, 2)", "(nan, 0, 0)", "(1e999, 0, 0, 0)",
          "(0, 0, 0, 0)", "(1,, 2, 3)", "((1, 2, 3))", "(" + "1, " * 3000 + "1)", [], {}, [1, 2], {"a": 1},
          "x" * 10_000)


def _nodes(obj, path=()):
    yield path
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _nodes(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _nodes(v, path + (i,))


def wrong_type(data, kind, src, bfun=None):
    try:
        obj = json.loads(data)
    except (ValueError, RecursionError):
        return bitflip(data, kind, src)
    op = src.int(0, 9)
    if op == 0:
        return b"[" * 100_000 + b"]" * 100_000  # nesting deeper than the recursion limit
    if op == 1:
        return b'{"head_pose": ' + b"9" * 5000 + b"}"  # more digits than int() takes
    paths = list(_nodes(obj))
    path = choice(src, paths)
    new = choice(src, _WRONG)
    if op == 2 and path:  # delete the node
        parent = obj
        for k in path[:-1]:
            parent = parent[k]
        del parent[path[-1]]
        return json.dumps(obj).encode()
    if op == 3 and path:  # a list of the node's value: one element / many
        new = [] if src.int(0, 1) else None
    if not path:
        return json.dumps(new).encode()
    parent = obj
    for k in path[:-1]:
        parent = parent[k]
    parent[path[-1]] = new
    return json.dumps(obj, allow_nan=True).encode()


# ---------------------------------------------------------------- zip

def _entries(data):
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        return [(i.filename, zf.read(i)) for i in zf.infolist()]


def zip_entry(data, kind, src, bfun=None):
    try:
        entries = _entries(data)
    except Exception:  # noqa: BLE001 — an earlier mutation broke the archive: mutate bytes instead
        return bitflip(data, kind, src)
    if not entries:
        return data
    k = src.int(0, len(entries) - 1)
    name, content = entries[k]
    op = src.int(0, 4)
    if op == 0:
        name = choice(src, ("../evil.bmp", "/abs.bmp", "C:evil.bmp", "dir/" + name, name.upper()))
    elif op == 1:
        entries.append(entries[k])  # duplicate entry name
    elif op == 2:
        del entries[k]
    else:
        content = mutate_bytes(content, "image", src)
    if op != 1 and op != 2:
        entries[k] = (name, content if content is not None else b"")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for n, c in entries:
            zf.writestr(n, c)
    out = buf.getvalue()
    if src.int(0, 2) == 0:  # corrupt the deflate stream of one entry, keep the headers intact
        m = list(re.finditer(re.escape(b"PK\x03\x04"), out))
        if m:
            st = choice(src, m).start()
            nlen, xlen = struct.unpack("<HH", out[st + 26:st + 30])
            p = st + 30 + nlen + xlen
            out = out[:p] + bytes(b ^ 0x55 for b in out[p:p + 8]) + out[p + 8:]
    return out


@functools.lru_cache(maxsize=32)
def _bomb(data: bytes, k: int) -> bytes:
    try:
        entries = _entries(data)
    except Exception:  # noqa: BLE001
        entries = []
    entries = entries or [("00000000.bmp", b"")]
    k = min(k, len(entries) - 1)
    entries[k] = (entries[k][0], b"\0" * (20 * 1024 * 1024))  # 20 MB of zeros deflate to ~20 kB
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for n, c in entries:
            zf.writestr(n, c)
    return buf.getvalue()


def zip_bomb(data, kind, src, bfun=None):
    out = bytearray(_bomb(data, src.int(0, 2)))
    if src.int(0, 1):  # and lie about its size in the central directory (declared small, actual large)
        for m in re.finditer(re.escape(b"PK\x01\x02"), out):
            out[m.start() + 24:m.start() + 28] = struct.pack("<I", 1000)
    return bytes(out)


# ---------------------------------------------------------------- images

def _png_chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def image_dims(data, kind, src, bfun=None):
    w, h = choice(src, ((2**20, 2**20), (65535, 65535), (1 << 30, 1), (0, 0), (1, 1), (46341, 46341)))
    if data.startswith(b"\x89PNG") and len(data) >= 33:
        ihdr = struct.pack(">II", w, h) + data[24:29]
        return data[:8] + _png_chunk(b"IHDR", ihdr) + data[33:]
    if data.startswith(b"BM") and len(data) >= 26:
        return data[:18] + struct.pack("<ii", min(w, 2**31 - 1), min(h, 2**31 - 1)) + data[26:]
    if data.startswith(b"\xff\xd8"):
        m = re.search(b"\xff[\xc0\xc2]", data)
        if m and m.start() + 9 <= len(data):
            p = m.start() + 5
            return data[:p] + struct.pack(">HH", min(h, 65535), min(w, 65535)) + data[p + 4:]
    return extreme_number(data, "binary", src)


def image_variant(data, kind, src, bfun=None):
    import cv2

    h, w = choice(src, ((1, 1), (36, 60), (60, 36), (2, 3), (120, 200)))
    ch = choice(src, (1, 3, 4))
    depth = choice(src, (np.uint8, np.uint16, np.float32))
    rng = np.random.default_rng(src.int(0, 1000))
    img = rng.integers(0, 255, (h, w, ch) if ch > 1 else (h, w)).astype(depth)
    ext = choice(src, (".png", ".jpg", ".bmp", ".tiff", ".pgm", ".webp", ".exr" if depth == np.float32 else ".png"))
    if ext in (".jpg", ".bmp", ".pgm", ".webp") and depth != np.uint8:
        img = img.astype(np.uint8)
    if ext == ".pgm" and ch > 1:
        img = img[..., 0]
    try:
        ok, buf = cv2.imencode(ext, img)
    except cv2.error:
        ok = False
    return buf.tobytes() if ok else data


# ---------------------------------------------------------------- MATLAB

def mat_variant(data, kind, src, bfun=None):
    """A fresh .mat with one field replaced (the bytes given are ignored)."""
    import scipy.io

    n = src.int(0, 3)
    rng = np.random.default_rng(src.int(0, 100))
    gaze = rng.normal(size=(max(n, 1), 3))
    eye = {"gaze": gaze[:n], "image": rng.integers(0, 255, (n, 36, 60)).astype(np.uint8),
           "pose": rng.normal(size=(n, 3)) * 0.1}
    data_d = {"left": dict(eye), "right": dict(eye)}
    side = choice(src, ("left", "right"))
    field = choice(src, ("gaze", "image", "pose"))
    bad = choice(src, ("missing", "string", "struct", "empty", "wrong_shape", "nan", "inf", "complex", "int16",
                       "float_image", "cell", "huge_value", "transposed", "one_sample"))
    v = eye[field]
    if bad == "missing":
        data_d[side] = {k: x for k, x in eye.items() if k != field}
    else:
        data_d[side][field] = {
            "string": "not an array", "struct": {"a": 1.0}, "empty": np.zeros((0, 0)),
            "wrong_shape": np.ones((max(n, 1), 5, 7)), "nan": np.full(v.shape, np.nan),
            "inf": np.full(v.shape, np.inf), "complex": v.astype(np.complex128) + 1j,
            "int16": v.astype(np.int16), "float_image": v.astype(np.float64) + 0.5,
            "cell": np.array([[v]], dtype=object) if n else np.empty((1, 1), dtype=object),
            "huge_value": np.full(v.shape, 1e308), "transposed": np.asarray(v).T,
            "one_sample": np.asarray(v)[:1].reshape(np.asarray(v).shape[1:]) if n else v,
        }[bad]
    mat = {"data": data_d}
    fn = choice(src, ("ok", "missing", "numbers", "short", "bytes"))
    if fn == "ok":
        mat["filenames"] = np.array([f"{i + 1:04d}.jpg" for i in range(n)], dtype=object).reshape(-1, 1)
    elif fn == "numbers":
        mat["filenames"] = np.arange(n, dtype=np.float64)
    elif fn == "short":
        mat["filenames"] = np.array(["0001.jpg"], dtype=object)
    elif fn == "bytes":
        mat["filenames"] = np.array([[b"\xff\xfe"]], dtype=object)
    buf = io.BytesIO()
    try:
        scipy.io.savemat(buf, mat, do_compression=bool(src.int(0, 1)))
    except Exception:  # noqa: BLE001 — savemat refuses some of our values: keep the old bytes
        return data
    return buf.getvalue()


# ---------------------------------------------------------------- dispatch

COMMON = (truncate_boundary, truncate_random, bitflip, extreme_number, empty, insert)
TEXT = COMMON + (rows, encoding)
OPS: dict[str, tuple] = {
    "binary": COMMON,
    "text": TEXT,
    "json": TEXT + (wrong_type, wrong_type, wrong_type),
    "zip": COMMON + (zip_entry, zip_entry, zip_entry, zip_bomb),
    "image": COMMON + (image_variant, image_dims, image_dims),
    "npy": COMMON,
    "mat": COMMON + (mat_variant, mat_variant, mat_variant),
}


def mutate_bytes(data: bytes, kind: str, src: Source, bfun=None, allow_delete: bool = False) -> bytes | None:
    ops = OPS[kind] + ((delete,) if allow_delete else ())
    op = choice(src, ops)
    return op(data, kind, src, bfun)


def op_names(kind: str, allow_delete: bool = False) -> list[str]:
    return [f.__name__ for f in OPS[kind] + ((delete,) if allow_delete else ())]
