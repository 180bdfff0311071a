"""UTMultiview eye images (Sugano et al. 2014; thesis §5.7.1: 3-fold cross validation by subject).

Format::

    <root>/sXX/{test,synth}/NNN_{left,right}.csv   one row per image; the first 9 comma-separated floats
                                                    are gaze (x, y, z), head rotation vector (3), head
                                                    translation (3); further columns are ignored
    <root>/sXX/{test,synth}/NNN_{left,right}.zip   %08d.bmp eye images (36x60 grayscale), row i = i.bmp

Conventions (pinned in ``tests/data/test_utmultiview.py``): the data follow the normalisation of Sugano
et al. that MPIIGaze later adopted, so gaze pitch/yaw = ``asin(-g_y), atan2(-g_x, -g_z)`` and the head
rotation vector's matrix ``M`` has its z axis into the face: face direction ``-M[:, 2]``, frontal -> 0
(see :mod:`nodgaze.data.mpiigaze`). Right eyes are mirrored with ``mirror_right=True``. Entries are read
from the archive in memory, never extracted; an entry whose name escapes its folder is refused.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np

from nodgaze.core.errors import ConfigError, DataError, read_text
from nodgaze.data.common import (EYE_HW, SampleCollector, check_eyes, check_image_hw, decode_image,
                                 mirror_eye, parse_floats, read_zip_entry, require_dir, safe_zip_names,
                                 subset)
from nodgaze.data.mpiigaze import mpiigaze_head_pitchyaw
from nodgaze.geometry import vector_to_pitchyaw

LAYOUT = """\
<root>/s00/test/000_left.csv, 000_left.zip (00000000.bmp, 00000001.bmp, ...), 000_right.csv, ...
<root>/s00/synth/000_left.csv, 000_left.zip, ...
... <root>/s49/..."""

FOLDERS = ("test", "synth", "raw")


def read_label_csv(path: Path, on_bad_row=None) -> np.ndarray:
    """``(N, 9)`` rows of gaze xyz, head rotation vector, translation; errors name file and row.

    With ``on_bad_row`` a bad row is passed to it and kept as a NaN row, so row i still pairs with
    image ``%08d.bmp`` i.
    """
    text = read_text(path, "label csv")
    rows = []
    for row, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            vals = parse_floats(line, ",", path, row, minimum=9)
            if not 1e-9 < np.linalg.norm(vals[:3]) < 1e100:  # a huge one overflows the angle conversion
                raise DataError(path, "zero or out-of-range gaze vector", row)
            if not np.linalg.norm(vals[3:6]) <= 2 * np.pi:
                raise DataError(path, "head rotation vector longer than 2 pi", row)
        except DataError as e:
            if on_bad_row is None:
                raise
            on_bad_row(e)
            vals = np.full(9, np.nan)
        rows.append(vals[:9])
    if not rows:
        raise DataError(path, "empty label file")
    return np.stack(rows)


def read_utmultiview(root, subjects=None, folders=("test",), eyes=("left", "right"),
                     mirror_right: bool = True, on_error: str = "raise"):
    """Read UTMultiview ``sXX/<folder>/NNN_<eye>.{csv,zip}`` pairs as GazeSamples (subjects ``sXX``).

    ``folders``: ``test`` (real images) and/or ``synth`` (the 3D-reconstruction renderings Sugano et al.
    train on). A row without its image, an image that is not 36x60, a truncated csv or zip is a
    :class:`DataError` naming the file and row.
    """
    root = Path(root)
    eyes = check_eyes(eyes)
    folders = [str(f) for f in ([folders] if isinstance(folders, str) else folders)]
    bad = [f for f in folders if f not in FOLDERS]
    if bad or not folders:
        raise ConfigError("data.folders", f"must be a subset of {list(FOLDERS)}, got {folders}")
    require_dir(root, "UTMultiview", LAYOUT)
    people = sorted(p.name for p in root.iterdir() if p.is_dir() and re.fullmatch(r"s\d+", p.name))
    if not people:
        require_dir(root / "s00", "UTMultiview", LAYOUT)
    people = subset(people, subjects, "data.subjects")
    col = SampleCollector(on_error=on_error)
    for person in people:
        for folder in folders:
            d = root / person / folder
            if not d.is_dir():
                col.fail(DataError(d, f"folder missing. Expected layout:\n{LAYOUT}"))
                continue
            for eye in eyes:
                for csv_path in sorted(d.glob(f"*_{eye}.csv")):
                    _read_pair(csv_path, person, eye, mirror_right, col)
    return col.build("utmultiview", EYE_HW, f" under {root} for folders {folders}", root=str(root),
                     folders=",".join(folders), eyes=",".join(eyes), mirror_right=bool(mirror_right))


def _read_pair(csv_path: Path, person: str, eye: str, mirror_right: bool, col: SampleCollector) -> None:
    zip_path = csv_path.with_suffix(".zip")
    col.add_source(csv_path)
    col.add_source(zip_path)
    try:
        labels = read_label_csv(csv_path, col.fail if col.on_error == "skip" else None)
    except DataError as e:
        col.fail(e)
        return
    try:
        zf = zipfile.ZipFile(zip_path)
    except (OSError, zipfile.BadZipFile, EOFError, ValueError, NotImplementedError) as e:
        col.fail(DataError(zip_path, f"not a readable zip archive ({e})"), count=len(labels))
        return
    with zf:
        try:
            names = {Path(n).name: n for n in safe_zip_names(zf, zip_path) if not n.endswith("/")}
        except DataError as e:
            col.fail(e, count=len(labels))
            return
        for i, lab in enumerate(labels):
            row = i + 1
            if not np.isfinite(lab).all():
                continue  # a bad csv row, already counted
            entry = f"{i:08d}.bmp"
            try:
                if entry not in names:
                    raise DataError(zip_path, f"no {entry} for csv row {row} of {csv_path.name}", row)
                data = read_zip_entry(zf, names[entry], zip_path, row)
                img = check_image_hw(decode_image(data), EYE_HW, f"{zip_path}:{entry}", row)
                g = vector_to_pitchyaw(lab[:3])
                h = mpiigaze_head_pitchyaw(lab[3:6])
                if eye == "right" and mirror_right:
                    img, g, h, _ = mirror_eye(img, g, h)
                col.add(img, g, h, subject=person)
            except DataError as e:
                col.fail(e)
