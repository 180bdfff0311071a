"""MPIIGaze normalized eye images (Zhang et al. 2015; thesis §2.3.4, §6.6.1: 15-fold leave-one-person-out).

Format (MATLAB v5 ``.mat``, read with :func:`scipy.io.loadmat`)::

    <root>/Data/Normalized/pXX/dayYY.mat      variables:
        data.left.gaze   (N, 3)  gaze unit vectors, normalized camera frame
        data.left.image  (N, 36, 60) uint8, histogram-equalised eye images
        data.left.pose   (N, 3)  head rotation vectors (Rodrigues), normalized camera frame
        data.right.*     the same for the right eye
        filenames        (N,)    cell of image names ("0001.jpg", ...), optional
    <root>/Evaluation Subset/sample list for eye image/pXX.txt   lines "dayYY/NNNN.jpg left|right"

Conventions (pinned in ``tests/data/test_mpiigaze.py``):

- gaze: MPIIGaze's own ``theta = asin(-g_y), phi = atan2(-g_x, -g_z)`` is docs/conventions.md's gaze pitch/yaw.
- head: ``M = Rodrigues(pose)``; MPIIGaze's head z axis ``M[:, 2]`` points *into* the face (a frontal
  head has M = I), so the face direction is ``-M[:, 2]`` and ``R_cam_head = M @ diag(1, -1, -1)`` in
  docs/conventions.md's head frame: pitch = asin(M[1, 2]), yaw = atan2(M[0, 2], M[2, 2]), 0 for a frontal head.
- right eyes are mirrored (image flipped, gaze and head yaw negated) with ``mirror_right=True``, as is
  customary, so that one model sees left-eye appearance only.
"""

from __future__ import annotations

import io
import re
import struct
import zlib
from pathlib import Path

import numpy as np
import scipy.io

from nodgaze.core.errors import DataError, read_text
from nodgaze.data.common import (EYE_HW, SampleCollector, check_eyes, check_image_hw, mirror_eye,
                                 require_dir, subset)
from nodgaze.geometry import FRONTAL_R, rodrigues_to_rotation_matrix, rotation_to_head_pitchyaw, vector_to_pitchyaw

LAYOUT = """\
<root>/Data/Normalized/p00/day01.mat ... p14/dayNN.mat   (data.left|right.{gaze,image,pose}, filenames)
<root>/Evaluation Subset/sample list for eye image/p00.txt ... p14.txt   ("day01/0001.jpg left")"""

EVAL_DIR = Path("Evaluation Subset") / "sample list for eye image"
MAX_MAT_BYTES = 512 * 1024 * 1024  # a day file is a few MB
MAX_MAT_INFLATED = 128 * 1024 * 1024  # all compressed variables of one file together, inflated


def mpiigaze_head_pitchyaw(pose) -> np.ndarray:
    """MPIIGaze head rotation vectors ``(..., 3)`` -> docs/conventions.md head pitch/yaw ``(..., 2)`` (module docstring)."""
    M = rodrigues_to_rotation_matrix(pose)
    return rotation_to_head_pitchyaw(M @ FRONTAL_R)


def _unwrap(x):
    """loadmat wraps structs and scalars in (1, 1) object arrays; take the element."""
    while isinstance(x, np.ndarray) and x.dtype == object and x.size == 1:
        x = x.reshape(-1)[0]
    return x


def _field(obj, name: str, path: Path):
    obj = _unwrap(obj)
    try:
        return _unwrap(getattr(obj, name)) if not isinstance(obj, dict) else _unwrap(obj[name])
    except (AttributeError, KeyError):
        raise DataError(path, f"no field '{name}' (expected data.left|right.{{gaze,image,pose}})") from None


def _filenames(mat: dict, n: int, path: Path) -> list[str] | None:
    if "filenames" not in mat:
        return None
    raw = np.asarray(mat["filenames"], dtype=object).reshape(-1)
    names = [str(np.asarray(_unwrap(x)).reshape(-1)[0]) if isinstance(_unwrap(x), np.ndarray) else str(_unwrap(x))
             for x in raw]
    if len(names) != n:
        raise DataError(path, f"filenames has {len(names)} entries but data has {n} samples")
    return [Path(s.strip()).name for s in names]


def _mat_in_memory(path: Path) -> io.BytesIO:
    """The file's bytes, its compressed (miCOMPRESSED) variables inflated, with bounds checked first.

    scipy allocates what an element's tag announces before reading it; from memory (not a file) a read
    never returns more than there is, so a lying tag cannot allocate past the file, and compressed
    variables are inflated here at most ``MAX_MAT_INFLATED`` bytes (a zlib bomb stops there).
    """
    size = path.stat().st_size
    if size > MAX_MAT_BYTES:
        raise DataError(path, f"{size} bytes; a MPIIGaze day file is a few MB (limit {MAX_MAT_BYTES})")
    data = path.read_bytes()
    endian = {b"IM": "<", b"MI": ">"}.get(data[126:128])
    if len(data) < 128 or endian is None:  # not a v5 file: scipy reads v4 from memory the same bounded way
        return io.BytesIO(data)
    out, pos, inflated = [data[:128]], 128, 0
    while pos + 8 <= len(data):
        kind, n = struct.unpack(endian + "II", data[pos:pos + 8])
        end = pos + 8 + (0 if kind >> 16 else n)
        if kind == 15:  # miCOMPRESSED: one zlib stream holding one whole element
            z = zlib.decompressobj()
            try:
                body = z.decompress(data[pos + 8:end], MAX_MAT_INFLATED - inflated + 1)
            except zlib.error as e:
                raise DataError(path, f"corrupt compressed variable at byte {pos} ({e})") from None
            inflated += len(body)
            if inflated > MAX_MAT_INFLATED:
                raise DataError(path, f"compressed variable at byte {pos} inflates past {MAX_MAT_INFLATED} bytes")
            if len(body) >= 8:
                _check_element(body, 0, endian, path, f"in the compressed variable at byte {pos}: ")
            out.append(body)
        else:
            _check_element(data, pos, endian, path, "")
            out.append(data[pos:end])
        pos = end
    out.append(data[pos:])
    return io.BytesIO(b"".join(out))


def _check_element(buf: bytes, pos: int, endian: str, path: Path, where: str) -> None:
    """The top-level data element at ``pos`` fits the data, and so does everything inside it.

    scipy allocates what a tag announces before reading it (MAT-file v5: 8-byte tags ``type, size``,
    or 4-byte "small" tags; ``miMATRIX`` = flags, dims, name, then data or child arrays)."""
    kind, n = struct.unpack(endian + "II", buf[pos:pos + 8])
    if kind >> 16:
        return
    if n > len(buf) - pos - 8:
        raise DataError(path, f"{where}element at byte {pos} declares {n} bytes, {len(buf) - pos - 8} are left")
    if kind == 14:
        _check_matrix(buf, pos + 8, pos + 8 + n, endian, path, where, 1)


def _check_matrix(buf: bytes, start: int, end: int, endian: str, path: Path, where: str, depth: int) -> None:
    if depth > 32:
        raise DataError(path, f"{where}arrays nested more than 32 deep at byte {start}")
    pos, subs = start, []
    while pos + 8 <= end:
        kind, n = struct.unpack(endian + "II", buf[pos:pos + 8])
        if kind >> 16:
            subs.append((kind & 0xFFFF, pos + 4, kind >> 16, pos))
            pos += 8
            continue
        if n > end - pos - 8:
            raise DataError(path, f"{where}element at byte {pos} declares {n} bytes, {end - pos - 8} are left "
                                  "in its array")
        subs.append((kind, pos + 8, n, pos))
        if kind == 14:
            _check_matrix(buf, pos + 8, pos + 8 + n, endian, path, where, depth + 1)
        pos += 8 + n + (-n % 8)
    if len(subs) >= 2 and subs[1][0] == 5:  # array flags, then int32 dims
        (flags,) = struct.unpack(endian + "I", buf[subs[0][1]:subs[0][1] + 4]) if subs[0][2] >= 4 else (0,)
        k, off, n, at = subs[1]
        dims = struct.unpack(f"{endian}{n // 4}i", buf[off:off + 4 * (n // 4)])
        count = 1
        for v in dims:
            count *= v
        if min(dims, default=0) < 0 or ((flags & 0xFF) != 5 and count > end - start):  # 5 = sparse: no dense array
            raise DataError(path, f"{where}array at byte {at} declares dimensions {list(dims)}, more elements "
                                  f"than its {end - start} bytes can hold")


def _real(x, path: Path, what: str) -> np.ndarray:
    arr = np.asarray(x)
    if arr.dtype.kind not in "biuf":
        raise DataError(path, f"{what} is not a real numeric array (got {arr.dtype} {arr.shape})")
    return arr.astype(np.float64)


def load_day(path: Path) -> dict:
    """One ``dayYY.mat`` as ``{"left"|"right": (images (N,36,60) uint8, gaze (N,3), pose (N,3)), "filenames"}``.

    Truncated or malformed files, missing fields and wrong shapes raise :class:`DataError` naming the
    file (and the first bad row for non-finite or zero-length labels).
    """
    try:
        mat = scipy.io.loadmat(_mat_in_memory(path), struct_as_record=False, squeeze_me=False)
    except DataError as e:  # a bound of _mat_in_memory
        raise DataError(path, f"not a readable MATLAB .mat file ({e.message})") from None
    except Exception as e:  # noqa: BLE001 — scipy raises many types for a damaged file
        raise DataError(path, f"not a readable MATLAB .mat file ({type(e).__name__}: {e})") from None
    if "data" not in mat:
        raise DataError(path, "no variable 'data' (expected data.left|right.{gaze,image,pose})")
    out: dict = {}
    n = None
    for eye in ("left", "right"):
        node = _field(mat["data"], eye, path)
        img = np.asarray(_field(node, "image", path))
        gaze = _real(_field(node, "gaze", path), path, f"data.{eye}.gaze")
        pose = _real(_field(node, "pose", path), path, f"data.{eye}.pose")
        if img.ndim == 2:  # a one-sample day
            img, gaze, pose = img[None], gaze.reshape(1, -1), pose.reshape(1, -1)
        if img.ndim != 3 or img.shape[1:] != EYE_HW:
            raise DataError(path, f"data.{eye}.image has shape {img.shape}, expected (N, 36, 60)")
        if img.dtype != np.uint8:
            raise DataError(path, f"data.{eye}.image is {img.dtype}, expected uint8")
        if gaze.shape != (len(img), 3) or pose.shape != (len(img), 3):
            raise DataError(path, f"data.{eye}: gaze {gaze.shape} and pose {pose.shape} must be ({len(img)}, 3)")
        with np.errstate(over="ignore"):
            gn, pn = np.linalg.norm(gaze, axis=1), np.linalg.norm(pose, axis=1)
        bad = ~np.isfinite(gaze).all(1) | ~np.isfinite(pose).all(1) | ~((gn > 1e-9) & (gn < 1e100)) | ~(pn <= 2 * np.pi)
        if bad.any():
            raise DataError(path, f"data.{eye}: non-finite, zero or out-of-range gaze/pose (a rotation vector "
                                  "is at most 2 pi long)", int(np.argmax(bad)) + 1)
        if n is not None and len(img) != n:
            raise DataError(path, f"left has {n} samples, right has {len(img)}")
        n = len(img)
        out[eye] = (img, gaze, pose)
    out["filenames"] = _filenames(mat, n, path)
    return out


def _eye_sample(day: dict, eye: str, index: int, mirror_right: bool):
    img, gaze, pose = day[eye]
    g = vector_to_pitchyaw(gaze[index])
    h = mpiigaze_head_pitchyaw(pose[index])
    image = img[index]
    if eye == "right" and mirror_right:
        image, g, h, _ = mirror_eye(image, g, h)
    return image, g, h


def read_mpiigaze(root, subjects=None, eyes=("left", "right"), use_eval_subset: bool = True,
                  mirror_right: bool = True, on_error: str = "raise"):
    """Read MPIIGaze ``Data/Normalized`` (thesis §6.6.1) as :class:`~nodgaze.core.GazeSamples`.

    ``use_eval_subset``: only the samples of the evaluation subset lists (1500 left + 1500 right per
    person in the original), in list order; otherwise every sample of every day, both ``eyes``.
    ``subjects``: e.g. ``["p00", "p01"]`` (None = all). Subjects are named ``pXX``.
    """
    root = Path(root)
    eyes = check_eyes(eyes)
    norm = require_dir(root / "Data" / "Normalized", "MPIIGaze", LAYOUT)
    people = sorted(p.name for p in norm.iterdir() if p.is_dir() and re.fullmatch(r"p\d+", p.name))
    people = subset(people, subjects, "data.subjects")
    if use_eval_subset:
        require_dir(root / EVAL_DIR, "MPIIGaze evaluation subset", LAYOUT)
    col = SampleCollector(on_error=on_error)
    for person in people:
        days = sorted((norm / person).glob("day*.mat"))
        if not days:
            col.fail(DataError(norm / person, "no dayYY.mat files"))
            continue
        loaded: dict[str, dict] = {}
        for path in days:
            col.add_source(path)
            try:
                loaded[path.stem] = load_day(path)
            except DataError as e:
                col.fail(e)
        if not use_eval_subset:
            for day in loaded.values():
                n = len(day["left"][0])
                for i in range(n):
                    for eye in eyes:
                        col.add(*_eye_sample(day, eye, i, mirror_right), subject=person)
            continue
        list_path = root / EVAL_DIR / f"{person}.txt"
        col.add_source(list_path)
        if not list_path.is_file():
            col.fail(DataError(list_path, "evaluation list missing"))
            continue
        try:
            list_lines = read_text(list_path, "evaluation list").splitlines()
        except DataError as e:
            col.fail(e)
            continue
        seen: dict[tuple[str, str], int] = {}
        for row, line in enumerate(list_lines, start=1):
            if not line.strip():
                continue
            try:
                parts = line.split()
                if len(parts) != 2 or parts[1] not in ("left", "right") or "/" not in parts[0]:
                    raise DataError(list_path, f"expected 'dayYY/NNNN.jpg left|right', got {line.strip()!r}", row)
                day_name, image_name = parts[0].split("/", 1)
                eye = parts[1]
                if eye not in eyes:
                    continue
                if (parts[0], eye) in seen:  # a sample counted twice would bias the evaluation
                    raise DataError(list_path, f"{parts[0]} {eye} is listed twice (first at row {seen[parts[0], eye]})",
                                    row)
                seen[parts[0], eye] = row
                if day_name not in loaded:
                    raise DataError(list_path, f"{day_name}.mat missing or unreadable for {parts[0]}", row)
                day = loaded[day_name]
                names = day["filenames"]
                if names is not None:
                    if image_name not in names:
                        raise DataError(list_path, f"{image_name} not among the filenames of {day_name}.mat", row)
                    index = names.index(image_name)
                else:  # without a filenames variable, NNNN.jpg is the 1-based row
                    index = int(Path(image_name).stem) - 1
                    if not 0 <= index < len(day["left"][0]):
                        raise DataError(list_path, f"{image_name}: {day_name}.mat has {len(day['left'][0])} samples", row)
                image, g, h = _eye_sample(day, eye, index, mirror_right)
                col.add(check_image_hw(image, EYE_HW, list_path, row), g, h, subject=person)
            except (DataError, ValueError) as e:
                col.fail(e if isinstance(e, DataError) else DataError(list_path, str(e), row))
    return col.build("mpiigaze", EYE_HW, f" under {norm}", root=str(root), mirror_right=bool(mirror_right),
                     eyes=",".join(eyes), use_eval_subset=bool(use_eval_subset))
