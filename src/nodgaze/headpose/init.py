"""Tracking initialisation from facial landmarks (thesis §3.4.2, "Tracking Initialization").

dlib's frontal face detector + the 68-point shape predictor (Kazemi & Sullivan 2014) give iBUG landmarks
in the RGB image; they are back-projected with the registered depth and paired with the 3DMM landmark
vertices (``ibug_to_sfm.txt``); the rigid transform is the least-squares fit of those pairs
(:func:`nodgaze.geometry.rigid_fit`, Besl & McKay 1992), with one round of outlier rejection because a
landmark on the face contour or a depth hole easily lands on the background.

The landmark detector is pluggable: anything with ``detect(frame) -> (68, 2) array | None``;
:func:`make_detector` builds the one ``headpose.detector`` names:

- ``dlib`` (default, on every data source): :class:`DlibLandmarkDetector`. Fallback policy: when dlib
  finds no face (or too few landmarks have depth) the frame is reported not initialised (status
  ``no_face``, not tracked) and detection runs again on the next frame; there is never a silent
  switch to ground-truth landmarks.
- ``oracle`` (explicit only): :class:`OracleLandmarkDetector`, the frames' ground-truth landmarks
  (synthetic ``landmarks_2d.npy``) + Gaussian pixel noise.
- ``given`` (explicit only): :class:`GivenLandmarkDetector`, a folder's ``landmarks_2d.npy`` as they are
  (e.g. landmarks computed beforehand by another detector).

A folder that contains ``landmarks_2d.npy`` is therefore tracked from dlib unless the config asks for
``oracle`` or ``given``; its landmarks are still used as ground truth for the landmark error.
Every detector counts its calls and its hits (``calls``, ``found``), so a run can report its detection rate.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import NamedTuple, Protocol, runtime_checkable

import dlib
import numpy as np

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.geometry import rigid_fit
from nodgaze.headpose.types import RGBDFrame

__all__ = ["LandmarkDetector", "DlibLandmarkDetector", "OracleLandmarkDetector", "GivenLandmarkDetector",
           "DETECTORS", "make_detector", "InitResult", "landmarks_to_3d", "pose_from_landmarks",
           "dlib_predictor_path"]

DETECTORS = ("dlib", "oracle", "given")


@runtime_checkable
class LandmarkDetector(Protocol):
    """Finds the 68 iBUG landmarks ``(68, 2)`` (pixels, RGB image) of one face, or None."""

    def detect(self, frame: RGBDFrame) -> np.ndarray | None: ...


def dlib_predictor_path() -> Path:
    """``shape_predictor_68_face_landmarks.dat`` of the face-recognition-models package, located without
    importing it (its ``__init__`` needs ``pkg_resources``; scripts/install.sh)."""
    spec = importlib.util.find_spec("face_recognition_models")
    if spec is None or spec.origin is None:
        raise DataError("face_recognition_models", "package not installed (pip install face-recognition-models)")
    path = Path(spec.origin).parent / "models" / "shape_predictor_68_face_landmarks.dat"
    if not path.is_file():
        raise DataError(path, "missing: the 68-point dlib shape predictor is expected here")
    return path


class DlibLandmarkDetector:
    """dlib HOG frontal face detector + 68-point shape predictor; the largest face wins.

    ``upsample``: detector upsampling passes (1 finds faces down to ~40 px at 640x480, 0 down to ~80 px at
    a quarter of the cost); ``fallback_upsample``: when that search finds no face, one more at this many
    passes (None: none).
    """

    def __init__(self, predictor_path: str | Path | None = None, upsample: int = 1,
                 fallback_upsample: int | None = None):
        self.predictor_path = Path(predictor_path) if predictor_path is not None else dlib_predictor_path()
        self.upsample = int(upsample)
        self.fallback_upsample = None if fallback_upsample is None or int(fallback_upsample) == self.upsample \
            else int(fallback_upsample)
        self._detector = dlib.get_frontal_face_detector()
        self._predictor = dlib.shape_predictor(str(self.predictor_path))
        self.last_box: tuple[int, int, int, int] | None = None

    def describe(self) -> str:
        """What ran, for metrics.json."""
        fb = "" if self.fallback_upsample is None else f", then upsample={self.fallback_upsample} where none found"
        return f"dlib(upsample={self.upsample}{fb}, predictor={self.predictor_path.name})"

    calls = 0
    found = 0

    def landmarks_in_box(self, frame: RGBDFrame, box: tuple[int, int, int, int]) -> np.ndarray:
        """The 68-point predictor alone on ``box`` (left, top, right, bottom): a face followed from the
        previous frame's box where the frontal detector no longer fires (e.g. turned towards a profile)."""
        rgb = np.ascontiguousarray(frame.rgb, dtype=np.uint8)
        shape = self._predictor(rgb, dlib.rectangle(*(int(round(v)) for v in box)))
        return np.array([[shape.part(i).x, shape.part(i).y] for i in range(68)], dtype=np.float64)

    def detect(self, frame: RGBDFrame) -> np.ndarray | None:
        self.calls += 1
        rgb = np.ascontiguousarray(frame.rgb, dtype=np.uint8)
        boxes = self._detector(rgb, self.upsample)
        if len(boxes) == 0 and self.fallback_upsample is not None:
            boxes = self._detector(rgb, self.fallback_upsample)
        if len(boxes) == 0:
            self.last_box = None
            return None
        self.found += 1
        box = max(boxes, key=lambda b: b.width() * b.height())
        self.last_box = (box.left(), box.top(), box.right(), box.bottom())
        shape = self._predictor(rgb, box)
        return np.array([[shape.part(i).x, shape.part(i).y] for i in range(68)], dtype=np.float64)


class OracleLandmarkDetector:
    """Ground-truth landmarks ``frame.landmarks_2d`` plus Gaussian noise of ``noise_px`` (synthetic runs);
    None where the frame carries none or fewer than ``min_points`` are finite (face not visible)."""

    def __init__(self, noise_px: float = 2.0, rng: np.random.Generator | int | None = 0, min_points: int = 20):
        self.noise_px = float(noise_px)
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.min_points = int(min_points)

    def describe(self) -> str:
        """What ran, for metrics.json: ground-truth landmarks, not a detector."""
        return f"oracle(noise_px={self.noise_px:g})"

    calls = 0
    found = 0

    def detect(self, frame: RGBDFrame) -> np.ndarray | None:
        self.calls += 1
        lm = frame.landmarks_2d
        if lm is None:
            return None
        lm = np.asarray(lm, dtype=np.float64)
        if lm.shape != (68, 2) or np.count_nonzero(np.all(np.isfinite(lm), axis=1)) < self.min_points:
            return None
        self.found += 1
        return lm + self.rng.normal(0.0, self.noise_px, lm.shape) if self.noise_px > 0 else lm.copy()


class GivenLandmarkDetector(OracleLandmarkDetector):
    """A folder's own ``landmarks_2d.npy`` as they are (``headpose.detector=given``): no noise."""

    def __init__(self, min_points: int = 20):
        super().__init__(noise_px=0.0, rng=None, min_points=min_points)

    def describe(self) -> str:
        return "given(landmarks_2d.npy)"


def make_detector(name: str, has_landmarks: bool | None = None, noise_px: float = 2.0, seed: int | None = 0,
                  dlib_upsample: int = 1) -> LandmarkDetector:
    """The detector ``name`` of :data:`DETECTORS` (module docstring); ``oracle`` and ``given`` need frames
    that carry landmarks (``has_landmarks``; None = not known here, not checked), else a ConfigError
    naming ``headpose.detector``."""
    if name not in DETECTORS:
        raise ConfigError("headpose.detector", f"unknown detector {name!r}; one of {', '.join(DETECTORS)}")
    if name in ("oracle", "given") and has_landmarks is False:
        raise ConfigError("headpose.detector", f"{name!r} needs frames with landmarks (landmarks_2d.npy); "
                                               "this data has none: use headpose.detector=dlib")
    if name == "oracle":
        return OracleLandmarkDetector(noise_px, np.random.default_rng(seed))
    if name == "given":
        return GivenLandmarkDetector()
    return DlibLandmarkDetector(upsample=dlib_upsample)


def landmarks_to_3d(landmarks_2d: np.ndarray, depth: np.ndarray, K: np.ndarray, radius: int = 2) -> np.ndarray:
    """Back-project ``(L, 2)`` pixels with the median valid depth of a ``(2 radius + 1)^2`` window
    (robust to holes and to landing a pixel off the face); rows without depth are NaN."""
    H, W = depth.shape
    out = np.full((len(landmarks_2d), 3), np.nan)
    for i, (u, v) in enumerate(landmarks_2d):
        if not (np.isfinite(u) and np.isfinite(v)):
            continue
        ui, vi = int(round(u)), int(round(v))
        win = depth[max(vi - radius, 0):min(vi + radius + 1, H), max(ui - radius, 0):min(ui + radius + 1, W)]
        z = win[win > 0]
        if z.size == 0:
            continue
        z = float(np.median(z))
        out[i] = [(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z]
    return out


class InitResult(NamedTuple):
    """Initial pose ``X_cam = R X_head + t`` and the landmark pairs used / their RMS residual (mm)."""

    R: np.ndarray
    t: np.ndarray
    num_points: int
    rmse_mm: float


def pose_from_landmarks(landmarks_2d: np.ndarray, depth: np.ndarray, K: np.ndarray, model_vertices: np.ndarray,
                        landmark_ibug: np.ndarray, landmark_vertices: np.ndarray, min_points: int = 6,
                        outlier_mm: float = 15.0) -> InitResult | None:
    """Rigid fit of the 3DMM landmarks to the back-projected 2D landmarks (§3.4.2); None if too few pairs.

    ``landmark_ibug`` (0-based iBUG numbers) and ``landmark_vertices`` come from the face model; pairs
    whose residual after the first fit exceeds ``max(outlier_mm, 2.5 x median)`` are dropped and the fit
    is repeated.
    """
    lm = np.asarray(landmarks_2d, dtype=np.float64)
    if lm.shape != (68, 2):
        return None
    dst = landmarks_to_3d(lm[landmark_ibug], depth, K)
    src = np.asarray(model_vertices)[landmark_vertices]
    ok = np.all(np.isfinite(dst), axis=1)
    if np.count_nonzero(ok) < min_points:
        return None
    src, dst = src[ok], dst[ok]
    R, t = rigid_fit(src, dst)
    res = np.linalg.norm(src @ R.T + t - dst, axis=1)
    keep = res <= max(outlier_mm, 2.5 * float(np.median(res)))
    if np.count_nonzero(keep) >= min_points and not np.all(keep):
        src, dst = src[keep], dst[keep]
        R, t = rigid_fit(src, dst)
        res = np.linalg.norm(src @ R.T + t - dst, axis=1)
    return InitResult(R=R, t=t, num_points=len(src), rmse_mm=float(np.sqrt(np.mean(res**2))))
