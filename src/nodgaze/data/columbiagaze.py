"""ColumbiaGaze (Smith et al. 2013; thesis §6.6.1-6.6.2: 5-fold by subject), eye crops from dlib landmarks.

Format::

    <root>/SSSS/SSSS_2m_{P}P_{V}V_{H}H.jpg    subject SSSS (0001-0056), 2 m distance, head pose P
                                             (-30, -15, 0, 15, 30), vertical gaze V (-10, 0, 10),
                                             horizontal gaze H (-15 ... 15), all degrees

Eyes are found with dlib (frontal face detector + the 68-point predictor of the face-recognition-models
package, located without importing that package) and cropped with the project's one crop function
(:func:`nodgaze.eyes.crop.crop_eye`: eye centred, eye width half the crop width, aspect 0.6,
thesis §5.7.4) around points 36-41 (the person's right eye) and 42-47 (the person's left eye).

Sign conventions (chosen here, pinned in ``tests/data/test_columbiagaze.py``): the set was recorded for
gaze *locking* (Smith et al. 2013): the head rests in a chin rest, the camera stands at P degrees around
it, and the 7x3 grid of gaze targets is centred on the camera, so 0V 0H is eye contact with the camera at
every head pose. V and H are therefore gaze angles relative to the eye-camera line, i.e. already the
gaze pitch/yaw in the camera frame, and P is the head's yaw in that camera:

    gaze = (p V, s H),  head = (0, s P)      (radians; s = ``yaw_sign``, p = ``pitch_sign``)

with positive V = up and, for s = +1, positive H and P towards the camera's -x (positive yaw of docs/conventions.md).
The dataset documentation fixes the magnitudes, not the mapping of its signs to a camera frame, so
``yaw_sign`` flips H and P together (a public loader negates both) and ``pitch_sign`` flips V.
"""

from __future__ import annotations

import functools
import importlib.util
import re
from pathlib import Path

import dlib
import cv2
import numpy as np

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.data.common import (EYE_HW, SampleCollector, check_eyes, mirror_eye, read_image, require_dir,
                                 subset)
from nodgaze.eyes.crop import crop_eye

LAYOUT = """\
<root>/0001/0001_2m_-15P_10V_-5H.jpg ... <root>/0056/0056_2m_30P_-10V_15H.jpg
(SSSS_2m_{P}P_{V}V_{H}H.jpg: head pose P, vertical gaze V, horizontal gaze H, degrees)"""

# ASCII digits, at most 3 per number (int() refuses 5000-digit strings; angles are checked in the reader)
NAME_RE = re.compile(r"^(\d{4})_(\d{1,3})m_(-?\d{1,3})P_(-?\d{1,3})V_(-?\d{1,3})H$", re.ASCII)
# dlib 68-point indices: 36-41 the right eye of the person (image left), 42-47 the left eye
DLIB_EYE = {"right": (slice(36, 42), (0, 3)), "left": (slice(42, 48), (3, 0))}
DETECT_MAX_SIDE = 1600  # full 5184x3456 frames are searched at this size, landmarks fitted at full size


def parse_name(name: str):
    """``"0003_2m_-15P_10V_5H"`` -> (subject, distance_m, P, V, H) or None."""
    m = NAME_RE.match(Path(name).stem)
    if not m:
        return None
    return m.group(1), int(m.group(2)), int(m.group(3)), int(m.group(4)), int(m.group(5))


def columbia_labels(P, V, H, yaw_sign: float = 1.0, pitch_sign: float = 1.0):
    """Filename angles (degrees) -> (gaze, head) pitch/yaw radians, docs/conventions.md (module docstring)."""
    head = np.radians([0.0, yaw_sign * P])
    gaze = np.radians([pitch_sign * V, yaw_sign * H])
    return gaze, head


def default_predictor_path() -> Path:
    """The 68-point model in face-recognition-models, found without importing the package (scripts/install.sh)."""
    spec = importlib.util.find_spec("face_recognition_models")
    if spec is None or spec.origin is None:
        raise ConfigError("data.predictor_path", "package face-recognition-models not installed; give the path "
                                                 "of shape_predictor_68_face_landmarks.dat")
    return Path(spec.origin).parent / "models" / "shape_predictor_68_face_landmarks.dat"


@functools.lru_cache(maxsize=2)
def _dlib_models(predictor_path: str):
    if not Path(predictor_path).is_file():
        raise ConfigError("data.predictor_path", f"no such file: {predictor_path}")
    return dlib.get_frontal_face_detector(), dlib.shape_predictor(predictor_path)


def dlib_landmarks(gray: np.ndarray, predictor_path: str | Path, upsample: int = 1, path=None) -> np.ndarray:
    """68 landmarks ``(68, 2)`` of the largest face, pixel-corner convention (dlib's centre + 0.5)."""
    detector, predictor = _dlib_models(str(predictor_path))
    scale = min(1.0, DETECT_MAX_SIDE / max(gray.shape[:2]))
    small = gray if scale == 1.0 else cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    faces = detector(small, int(upsample))
    if len(faces) == 0:
        raise DataError(path or "image", "dlib found no face")
    f = max(faces, key=lambda r: r.width() * r.height())
    rect = dlib.rectangle(int(f.left() / scale), int(f.top() / scale), int(f.right() / scale), int(f.bottom() / scale))
    shape = predictor(gray, rect)
    return np.array([[shape.part(i).x + 0.5, shape.part(i).y + 0.5] for i in range(68)], dtype=np.float64)


def read_columbiagaze(root, subjects=None, eyes=("left", "right"), mirror_right: bool = True,
                      yaw_sign: float = 1.0, pitch_sign: float = 1.0, predictor_path=None, upsample: int = 1,
                      on_error: str = "raise"):
    """Read ColumbiaGaze images as 36x60 eye crops with labels from the filenames (subjects ``SSSS``)."""
    root = Path(root)
    eyes = check_eyes(eyes)
    require_dir(root, "ColumbiaGaze", LAYOUT)
    files = sorted(p for p in root.rglob("*.jpg") if parse_name(p.name) is not None)
    if not files:
        raise DataError(root, f"no SSSS_2m_{{P}}P_{{V}}V_{{H}}H.jpg images. Expected layout:\n{LAYOUT}")
    people = subset(sorted({parse_name(p.name)[0] for p in files}), subjects, "data.subjects")
    predictor = Path(predictor_path) if predictor_path else default_predictor_path()
    col = SampleCollector(on_error=on_error)
    for path in files:
        subject, _, P, V, H = parse_name(path.name)
        if subject not in people:
            continue
        col.add_source(path)
        try:
            if max(abs(P), abs(V), abs(H)) > 90:
                raise DataError(path, f"angles in the file name out of range (P {P}, V {V}, H {H}; at most 90 degrees)")
            gray = read_image(path)
            lm68 = dlib_landmarks(gray, predictor, upsample, path)
        except DataError as e:
            col.fail(e, count=len(eyes))
            continue
        gaze, head = columbia_labels(P, V, H, yaw_sign, pitch_sign)
        for eye in eyes:
            sl, corners = DLIB_EYE[eye]
            crop, _ = crop_eye(gray, lm68[sl], out_hw=EYE_HW, corners=corners)
            g, h = gaze, head
            if eye == "right" and mirror_right:
                crop, g, h, _ = mirror_eye(crop, g, h)
            col.add(crop, g, h, subject=subject)
    return col.build("columbiagaze", EYE_HW, f" under {root}", root=str(root), eyes=",".join(eyes),
                     mirror_right=bool(mirror_right), yaw_sign=float(yaw_sign), pitch_sign=float(pitch_sign))
