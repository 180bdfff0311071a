"""GI4E iris-centre database (Villanueva et al. 2013; thesis §5.7.4, Tab. 5.1), evaluation only.

Format::

    <root>/images/xxx_yy.png        xxx = subject (001-103), yy = image (01-12), 800x600
    <root>/labels/*.txt             one line per image: "xxx_yy.png x1 y1 x2 y2 ... x6 y6"
                                    (12 coordinates, whitespace-separated: 6 points, 3 per eye, the
                                    iris centre between the two corners of its eye)

Each eye is cropped with the project's one crop function (:func:`nodgaze.eyes.crop.crop_eye`: eye
centred between its corners, eye width half the crop width, aspect 0.6, thesis §5.7.4) and histogram
equalised (§5.7.4). Which triple is which eye is decided by the image position: the eye on the image
right is the person's left. Landmarks in the crop: index 16 = iris centre, 0 and 8 = the eye corners
(the UnityEyes corner indices), the other lid points NaN, so ``has_landmarks`` is False and the iris
evaluation reads index 16; gaze is unknown (``has_gaze`` False, NaN) and the head is taken as frontal (0, 0),
as the thesis evaluates it. :func:`read_gi4e_labels` gives the raw points (image pixels) for
inter-ocular normalisation.
"""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np

from nodgaze.core.errors import DataError, read_text
from nodgaze.core.samples import NUM_LANDMARKS
from nodgaze.data.common import EYE_HW, SampleCollector, check_eyes, mirror_eye, parse_floats, read_image, require_dir, subset

LAYOUT = """\
<root>/images/001_01.png ... 103_12.png
<root>/labels/<any>.txt   lines "001_01.png x1 y1 x2 y2 x3 y3 x4 y4 x5 y5 x6 y6" (6 points: corner, iris
                          centre, corner of one eye, then of the other)"""

NAME_RE = re.compile(r"^(\d{3})_(\d{2})\.png$", re.IGNORECASE)


def read_gi4e_labels(path: Path) -> dict[str, np.ndarray]:
    """``{"xxx_yy.png": points (6, 2)}`` in image pixels (pixel-corner convention: file value + 0.5)."""
    out = {}
    lines = read_text(path, "labels file").splitlines()
    for row, line in enumerate(lines, start=1):
        parts = line.split()
        if not parts:
            continue
        if not NAME_RE.match(parts[0]):
            raise DataError(path, f"expected 'xxx_yy.png' then 12 coordinates, got {line.strip()[:60]!r}", row)
        vals = parse_floats(" ".join(parts[1:]), None, path, row, expected=12)
        out[parts[0]] = vals.reshape(6, 2) + 0.5
    return out


def _label_files(root: Path, labels_file) -> list[Path]:
    if labels_file:
        p = Path(labels_file)
        p = p if p.is_absolute() else root / p
        if not p.is_file():
            raise DataError(p, f"labels file not found. Expected layout:\n{LAYOUT}")
        return [p]
    found = []
    for p in sorted(root.rglob("*.txt")):
        first = next((ln for ln in p.read_text(errors="replace").splitlines() if ln.strip()), "")
        if first.split() and NAME_RE.match(first.split()[0]):
            found.append(p)
    if not found:
        raise DataError(root, f"no GI4E label file (lines 'xxx_yy.png' + 12 coordinates). Expected layout:\n{LAYOUT}")
    return found


def read_gi4e(root, subjects=None, eyes=("left", "right"), mirror_right: bool = True, labels_file=None,
              equalize: bool = True, on_error: str = "raise"):
    """Read GI4E as 36x60 eye crops with the iris centre at landmark 16 (subjects ``xxx``)."""
    from nodgaze.eyes.crop import crop_eye

    root = Path(root)
    eyes = check_eyes(eyes)
    require_dir(root, "GI4E", LAYOUT)
    images = {p.name: p for p in root.rglob("*") if NAME_RE.match(p.name)}
    col = SampleCollector(on_error=on_error)
    labels: dict[str, tuple[np.ndarray, Path]] = {}
    for lf in _label_files(root, labels_file):
        col.add_source(lf)
        try:
            for name, pts in read_gi4e_labels(lf).items():
                labels[name] = (pts, lf)
        except DataError as e:
            col.fail(e)
    people = subset(sorted({n[:3] for n in labels}), subjects, "data.subjects")
    for name in sorted(labels):
        pts, lf = labels[name]
        if name[:3] not in people:
            continue
        try:
            if name not in images:
                raise DataError(lf, f"image {name} not found under {root}")
            col.add_source(images[name])
            gray = read_image(images[name])
            h, w = gray.shape[:2]
            if not (np.all((pts >= 0) & (pts <= (w, h)))):  # also bounds the crop's border padding
                raise DataError(lf, f"{name}: a labelled point lies outside the {w}x{h} image")
            for a, b in ((0, 2), (3, 5)):
                if np.hypot(*(pts[a] - pts[b])) < 1.0:
                    raise DataError(lf, f"{name}: the two corners of an eye coincide")
        except DataError as e:
            col.fail(e, count=len(eyes))
            continue
        triples = sorted([pts[0:3], pts[3:6]], key=lambda t: t[1, 0])  # image-left first = person's right
        for eye in eyes:
            t = triples[1] if eye == "left" else triples[0]
            crop, lm = crop_eye(gray, np.stack([t[0], t[2], t[1]]), out_hw=EYE_HW, corners=(0, 1))
            if equalize:
                crop = cv2.equalizeHist(crop)
            full = np.full((NUM_LANDMARKS, 2), np.nan)
            full[0], full[8], full[16] = lm[0], lm[1], lm[2]
            g, h = np.array([np.nan, np.nan]), np.zeros(2)
            if eye == "right" and mirror_right:
                crop, g, h, full = mirror_eye(crop, g, h, full)
            col.add(crop, g, h, subject=name[:3], landmarks=full)
    out = col.build("gi4e", EYE_HW, f" under {root}", root=str(root), eyes=",".join(eyes),
                    mirror_right=bool(mirror_right))
    out.has_gaze[:] = False
    return out
