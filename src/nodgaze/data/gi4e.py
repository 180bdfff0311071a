"""GI4E iris-centre database (Villanueva et al. 2013; thesis §5.7.4, Tab. 5.1), evaluation only.

Format::

    <root>/images/xxx_yy.png        xxx = subject (001-103), yy = image (01-12), 800x600
    <root>/labels/*.txt             one line per image: "xxx_yy.png x1 y1 x2 y2 ... x6 y6"
                                    (12 coordinates, whitespace-separated: 6 points, 3 per eye, the
                                    iris centre between the two corners of its eye)

Each eye is cropped with the project's one crop function (:func:`nodgaze.eyes.crop.crop_eye`: eye
centred between its corners, eye width half the crop width, aspect 0.6, thesis §5.7.4) and histogram
equalised (§5.7.4). The corners that place the crop are dlib's (``crop_from="dlib"``, the default and
the thesis's protocol: the 68-point landmarks 36/39 and 42/45 of the detected face) or the labelled ones
(``crop_from="labels"``); an image where dlib finds no face has no crop and is counted
(``dlib_miss_count``). Which triple is which eye is decided by the image position: the eye on the image
right is the person's left. Landmarks in the crop: index 16 = iris centre, 0 and 8 = the eye corners
(the UnityEyes corner indices), the other lid points NaN, so ``has_landmarks`` is False and the iris
evaluation reads index 16; gaze is unknown (``has_gaze`` False, NaN) and the head is taken as frontal (0, 0),
as the thesis evaluates it. :func:`read_gi4e_labels` gives the raw points (image pixels) for
inter-ocular normalisation.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import cv2
import numpy as np

from nodgaze.core.errors import ConfigError, DataError, read_text
from nodgaze.core.samples import NUM_LANDMARKS
from nodgaze.data.columbiagaze import DLIB_EYE, default_predictor_path, dlib_landmarks
from nodgaze.data.common import EYE_HW, SampleCollector, check_eyes, mirror_eye, parse_floats, read_image, require_dir, subset
from nodgaze.eyes.crop import crop_eye

log = logging.getLogger(__name__)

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


CROP_FROM = ("dlib", "labels")


@dataclass
class GI4EEyes:
    """The eye crops of GI4E images and where each came from (:func:`read_gi4e_eyes`).

    Per crop ``i``: ``crops[i] (36, 60)`` uint8, ``names[i]`` its image, ``eyes[i]`` ``left``/``right``
    (the person's), ``landmarks[i] (17, 2)`` the labelled corners (0, 8) and iris centre (16) mapped into
    the crop (other points NaN), and the crop's transform: a crop point ``c`` is the image point
    ``(c' / scale[i]) + origin[i]``, ``c'`` = ``c`` with ``x`` mirrored back (``W - x``) where ``mirrored[i]``.
    ``labels``: ``{image: (6, 2)}`` labelled points in image pixels; ``missed``: images where dlib found no
    face (or a face whose eyes are not the labelled ones, more than one labelled eye width away): no crop,
    counted, not dropped silently.
    """

    crops: np.ndarray
    names: list
    eyes: list
    landmarks: np.ndarray
    origin: np.ndarray
    scale: np.ndarray
    mirrored: np.ndarray
    labels: dict
    iris: np.ndarray = None  # (N, 2) the labelled iris centre of each crop's eye, image pixels
    missed: list = field(default_factory=list)
    crop_from: str = "dlib"
    predictor: str | None = None
    collector: object = None

    def to_image(self, points: np.ndarray) -> np.ndarray:
        """Crop points ``(N, [K,] 2)`` (one row per crop) -> image pixels through each crop's transform."""
        p = np.array(points, dtype=np.float64, copy=True)
        squeeze = p.ndim == 2
        if squeeze:
            p = p[:, None]
        w = self.crops.shape[2]
        p[self.mirrored, :, 0] = w - p[self.mirrored, :, 0]
        out = p / self.scale[:, None] + self.origin[:, None]
        return out[:, 0] if squeeze else out


def _crop_transform(mapped_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(origin, scale)`` of a crop from the images of the points (0, 0) and (1, 1) under it
    (the crop is ``c = (p - origin) * scale``, :func:`nodgaze.eyes.crop.crop_eye`)."""
    c0, c1 = np.asarray(mapped_unit[0], np.float64), np.asarray(mapped_unit[1], np.float64)
    scale = c1 - c0
    return -c0 / scale, scale


def read_gi4e_eyes(root, subjects=None, eyes=("left", "right"), mirror_right: bool = True, labels_file=None,
                   equalize: bool = True, on_error: str = "raise",
                   crop_from: Literal["dlib", "labels"] = "dlib", predictor_path=None,
                   upsample: int = 1) -> GI4EEyes:
    """The eye crops of GI4E (module docstring) with their transforms back to the image.

    ``crop_from``: ``dlib`` — the eye corners of dlib's 68-point landmarks (points 36/39, 42/45) place
    the crop, as the thesis evaluates GI4E (§5.7.4); ``labels`` — the labelled eye corners. The crop
    itself is :func:`nodgaze.eyes.crop.crop_eye` in both cases, then histogram equalisation
    (``equalize``). ``predictor_path``: dlib's ``shape_predictor_68_face_landmarks.dat`` (default: the
    face-recognition-models package's, :func:`nodgaze.data.columbiagaze.default_predictor_path`).
    """
    if crop_from not in CROP_FROM:
        raise ConfigError("data.source.reader.crop_from", f"must be one of {', '.join(CROP_FROM)}, got {crop_from!r}")
    root = Path(root)
    eyes = check_eyes(eyes)
    require_dir(root, "GI4E", LAYOUT)
    predictor = None
    if crop_from == "dlib":
        predictor = Path(predictor_path) if predictor_path else default_predictor_path()
        if not predictor.is_file():
            raise ConfigError("data.source.reader.predictor_path", f"dlib 68-point predictor not found: {predictor}")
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
    out = dict(crops=[], names=[], eyes=[], landmarks=[], origin=[], scale=[], mirrored=[], iris=[])
    missed: list[str] = []
    unit = np.array([[0.0, 0.0], [1.0, 1.0]])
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
        # image-left first = the person's right eye
        triples = dict(zip(("right", "left"), sorted([pts[0:3], pts[3:6]], key=lambda t: t[1, 0])))
        placing = {e: np.stack([triples[e][0], triples[e][2]]) for e in eyes}
        if crop_from == "dlib":
            try:
                lm68 = dlib_landmarks(gray, predictor, upsample, images[name])
            except DataError:
                missed.append(name)
                continue
            placing = {e: lm68[DLIB_EYE[e][0]][list(DLIB_EYE[e][1])] for e in eyes}
            if any(np.linalg.norm(placing[e].mean(0) - np.stack([triples[e][0], triples[e][2]]).mean(0))
                   > np.linalg.norm(triples[e][0] - triples[e][2]) for e in eyes):
                missed.append(name)  # dlib's face is not the labelled one
                continue
        for eye in eyes:
            t = triples[eye]
            pts_in = np.concatenate([placing[eye], t[[0, 2, 1]], unit])
            crop, lm = crop_eye(gray, pts_in, out_hw=EYE_HW, corners=(0, 1))
            if equalize:
                crop = cv2.equalizeHist(crop)
            origin, scale = _crop_transform(lm[5:7])
            full = np.full((NUM_LANDMARKS, 2), np.nan)
            full[0], full[8], full[16] = lm[2], lm[3], lm[4]
            mirrored = eye == "right" and mirror_right
            if mirrored:
                crop, _, _, full = mirror_eye(crop, (np.nan, np.nan), (0.0, 0.0), full)
            for k, v in (("crops", crop), ("names", name), ("eyes", eye), ("landmarks", full),
                         ("origin", origin), ("scale", scale), ("mirrored", mirrored), ("iris", t[1])):
                out[k].append(v)
            col.add(crop, (np.nan, np.nan), (0.0, 0.0), subject=name[:3], landmarks=full)
    if missed:
        log.warning("GI4E: dlib found no (labelled) face in %d of %d images, e.g. %s; counted as dlib misses",
                    len(missed), len(missed) + len(set(out["names"])), missed[0])
    n = len(out["crops"])
    return GI4EEyes(crops=np.stack(out["crops"]) if n else np.zeros((0, *EYE_HW), np.uint8), names=out["names"],
                    eyes=out["eyes"], landmarks=np.array(out["landmarks"]).reshape(n, NUM_LANDMARKS, 2),
                    origin=np.array(out["origin"]).reshape(n, 2), scale=np.array(out["scale"]).reshape(n, 2),
                    mirrored=np.array(out["mirrored"], dtype=bool).reshape(n),
                    iris=np.array(out["iris"], dtype=np.float64).reshape(n, 2),
                    labels={k: v[0] for k, v in labels.items() if k[:3] in people}, missed=missed,
                    crop_from=crop_from, predictor=str(predictor) if predictor else None, collector=col)


def read_gi4e(root, subjects=None, eyes=("left", "right"), mirror_right: bool = True, labels_file=None,
              equalize: bool = True, on_error: str = "raise", crop_from: Literal["dlib", "labels"] = "dlib",
              predictor_path=None, upsample: int = 1):
    """Read GI4E as 36x60 eye crops with the iris centre at landmark 16 (subjects ``xxx``); the crops of
    :func:`read_gi4e_eyes` (``crop_from``: ``dlib`` or ``labels``), ``meta["dlib_miss_count"]`` the images
    dlib found no face in."""
    e = read_gi4e_eyes(root, subjects, eyes, mirror_right, labels_file, equalize, on_error, crop_from,
                       predictor_path, upsample)
    out = e.collector.build("gi4e", EYE_HW, f" under {root}" + (f" (dlib found no face in {len(e.missed)} images)"
                                                                if e.missed else ""),
                            root=str(root), eyes=",".join(check_eyes(eyes)), mirror_right=bool(mirror_right),
                            crop_from=crop_from, dlib_miss_count=len(e.missed))
    out.has_gaze[:] = False
    return out
