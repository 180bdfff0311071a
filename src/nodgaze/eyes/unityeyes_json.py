"""The UnityEyes JSON format, written and read exactly (thesis §2.3.4, §5.3; fixtures/README.md).

Format facts (checked on ``fixtures/unityeyes/1.json`` and ``fixtures/unityeyes2/*.json``):

- 2D landmarks (``interior_margin_2d`` 16, ``caruncle_2d`` 7, ``iris_2d`` 32) are strings ``"(x, y, z)"``
  with 4 decimals: x right, y counted from the image *bottom* (``y_image = H - y``), z the depth from the
  camera in Unity units (cm; the camera is 10 units from the eyeball centre).
- ``eye_details.look_vec`` is ``"(x, y, z, 0.0000)"`` in Unity camera coordinates (x right, y up, z forward);
  the project (docs/conventions.md) wants y down, so the reader flips y. Scalars are C# float strings (7 significant digits).
- ``head_pose`` is the camera's Euler angles ``"(x, y, z)"`` in degrees in [0, 360); the frontal camera is
  (0, 180, 0). As a head pose (docs/conventions.md): ``pitch = -wrap(x)``, ``yaw = -wrap(y - 180)`` (wrap to (-180, 180];
  the convention the public UnityEyes readers use: a camera below the eye, x < 0, sees the face turned up).
- Layout: ``"{ \\n"``, items joined by ``", \\n"``, two spaces more per level, closing bracket at the items'
  indentation, no final newline.
- The ``unityeyes2`` fork writes only ``ground_truth.iris_center`` (``"(x, y, z)"``, kept as given) and
  ``ground_truth.gaze_vec`` (same frame as look_vec).

The image height: ``image_height`` argument, else the height of a sibling image with the same stem
(``N.jpg`` / ``N.png``), else UnityEyes' default 480 (640x480 captures).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from nodgaze.core.errors import DataError, read_text
from nodgaze.eyes.layout import NUM_CARUNCLE, NUM_LIMBUS, NUM_MARGIN
from nodgaze.geometry import vector_to_pitchyaw

__all__ = ["UnityEyesRecord", "read_unityeyes_json", "write_unityeyes_json", "dumps_unityeyes",
           "record_from_render", "unity_head_pose_to_pitchyaw", "pitchyaw_to_unity_head_pose"]

DEFAULT_HEIGHT = 480
# one number, matched on its own (never a whole tuple at once: that regex backtracks exponentially on
# malformed input); unambiguous, so it runs in linear time
_NUM = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?")
MAX_TUPLE_CHARS = 4096
_LANDMARK_KEYS = (("interior_margin_2d", "interior_margin"), ("caruncle_2d", "caruncle"), ("iris_2d", "iris"))
_COUNTS = {"interior_margin_2d": NUM_MARGIN, "caruncle_2d": NUM_CARUNCLE, "iris_2d": NUM_LIMBUS}  # as UnityEyes writes


@dataclass
class UnityEyesRecord:
    """One UnityEyes JSON, converted to the project conventions (docs/conventions.md; angles radians, 2D in image pixels, y down).

    interior_margin / caruncle / iris: ``(N, 2)`` image coordinates (None if absent), with their Unity
    depths in ``*_depth`` ``(N,)``. look_vec: ``(3,)`` unit-ish gaze vector in the camera frame, y down;
    gaze: its pitch/yaw. head_pose_deg: the raw camera Euler angles in [0, 360); head: the project head
    pitch/yaw. lighting: the ``lighting_details`` strings as written. iris_center_raw: the unityeyes2
    ``ground_truth.iris_center`` triple as given (its frame is not documented). extra: other keys, raw.
    """

    image_height: int = DEFAULT_HEIGHT
    interior_margin: np.ndarray | None = None
    caruncle: np.ndarray | None = None
    iris: np.ndarray | None = None
    interior_margin_depth: np.ndarray | None = None
    caruncle_depth: np.ndarray | None = None
    iris_depth: np.ndarray | None = None
    look_vec: np.ndarray | None = None
    head_pose_deg: np.ndarray | None = None
    pupil_size: float | None = None
    iris_size: float | None = None
    iris_texture: str | None = None
    skin_texture: str | None = None
    shape_coeffs: np.ndarray | None = None
    lighting: dict = field(default_factory=dict)
    iris_center_raw: np.ndarray | None = None
    fmt: str = "unityeyes"
    extra: dict = field(default_factory=dict)
    path: str | None = None

    @property
    def gaze(self) -> np.ndarray | None:
        """Gaze pitch/yaw (radians, docs/conventions.md) of ``look_vec``."""
        return None if self.look_vec is None else vector_to_pitchyaw(self.look_vec)

    @property
    def head(self) -> np.ndarray | None:
        """Head pitch/yaw (radians, docs/conventions.md) of ``head_pose_deg``."""
        return None if self.head_pose_deg is None else unity_head_pose_to_pitchyaw(self.head_pose_deg)

    @property
    def iris_center(self) -> np.ndarray | None:
        """Iris centre in the image = mean of the 32 iris contour points (thesis §5.3)."""
        return None if self.iris is None else self.iris.mean(axis=0)

    @property
    def landmarks17(self) -> np.ndarray | None:
        """16 interior-margin landmarks + iris centre ``(17, 2)`` (the GazeSamples layout)."""
        if self.interior_margin is None or self.iris is None:
            return None
        return np.concatenate([self.interior_margin, self.iris_center[None]], axis=0)


def _wrap180(deg):
    return (np.asarray(deg, dtype=np.float64) + 180.0) % 360.0 - 180.0


def unity_head_pose_to_pitchyaw(head_pose_deg) -> np.ndarray:
    """UnityEyes camera Euler angles (degrees) -> head pitch/yaw (radians) (module docstring)."""
    h = np.asarray(head_pose_deg, dtype=np.float64)
    return np.radians(np.array([-_wrap180(h[0]), -_wrap180(h[1] - 180.0)]))


def pitchyaw_to_unity_head_pose(head_pitchyaw) -> np.ndarray:
    """Head pitch/yaw (radians) -> UnityEyes camera Euler angles in [0, 360) degrees (no roll)."""
    p, y = np.degrees(np.asarray(head_pitchyaw, dtype=np.float64))
    out = np.array([(-p) % 360.0, (180.0 - y) % 360.0, 0.0])
    out[out >= 360.0] -= 360.0
    return out


def _cs_float(x: float) -> str:
    """A float the way UnityEyes (C# ``float.ToString()``) writes it: 7 significant digits."""
    return f"{float(x):.7G}"


def _fmt(values, decimals: int) -> str:
    return "(" + ", ".join(f"{float(v) + 0.0:.{decimals}f}" for v in values) + ")"


def _dump(obj, indent: int) -> str:
    pad = " " * indent
    if isinstance(obj, dict):
        items = [f"{pad}{json.dumps(k)}: {_dump(v, indent + 2)}" for k, v in obj.items()]
        return "{ \n" + ", \n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list):
        return "[ \n" + ", \n".join(pad + _dump(v, indent + 2) for v in obj) + "\n" + pad + "]"
    return json.dumps(obj)


def _to_json_obj(r: UnityEyesRecord) -> dict:
    h = float(r.image_height)
    if r.fmt == "unityeyes2":
        gt = {}
        if r.iris_center_raw is not None:
            gt["iris_center"] = _fmt(r.iris_center_raw, 4)
        if r.look_vec is not None:
            v = np.asarray(r.look_vec, dtype=np.float64)
            gt["gaze_vec"] = _fmt([v[0], -v[1], v[2], 0.0], 4)
        return {"ground_truth": gt, **r.extra}
    out: dict = {}
    for key, attr in _LANDMARK_KEYS:
        pts = getattr(r, attr)
        if pts is None:
            continue
        depth = getattr(r, attr + "_depth")
        depth = np.zeros(len(pts)) if depth is None else depth
        out[key] = [_fmt([x, h - y, z], 4) for (x, y), z in zip(np.asarray(pts, dtype=np.float64), depth)]
    details: dict = {}
    if r.look_vec is not None:
        v = np.asarray(r.look_vec, dtype=np.float64)
        details["look_vec"] = _fmt([v[0], -v[1], v[2], 0.0], 4)
    if r.pupil_size is not None:
        details["pupil_size"] = _cs_float(r.pupil_size)
    if r.iris_size is not None:
        details["iris_size"] = _cs_float(r.iris_size)
    if r.iris_texture is not None:
        details["iris_texture"] = r.iris_texture
    if details:
        out["eye_details"] = details
    if r.lighting:
        out["lighting_details"] = dict(r.lighting)
    region: dict = {}
    if r.shape_coeffs is not None:
        region["pca_shape_coeffs"] = [_cs_float(c) for c in r.shape_coeffs]
    if r.skin_texture is not None:
        region["primary_skin_texture"] = r.skin_texture
    if region:
        out["eye_region_details"] = region
    if r.head_pose_deg is not None:
        out["head_pose"] = _fmt(r.head_pose_deg, 4)
    out.update(r.extra)
    return out


def dumps_unityeyes(record: UnityEyesRecord) -> str:
    """The JSON text UnityEyes would write for ``record`` (module docstring: layout and number formats)."""
    return _dump(_to_json_obj(record), 2)


def write_unityeyes_json(path, record: UnityEyesRecord) -> Path:
    """Write ``record`` as a UnityEyes JSON file (exact format; ``read_unityeyes_json`` inverts it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dumps_unityeyes(record))
    return path


def _tuple(path, key, text, n: int | None = None) -> np.ndarray:
    """``"(x, y, ...)"`` -> floats; split on commas, each item matched alone (linear time)."""
    body = text.strip() if isinstance(text, str) else ""
    items = body[1:-1].split(",") if len(body) >= 2 and body[0] == "(" and body[-1] == ")" else []
    if (not items or len(body) > MAX_TUPLE_CHARS
            or not all(_NUM.fullmatch(item.strip()) for item in items)):
        shown = text if not isinstance(text, str) or len(text) <= 80 else text[:80] + "..."
        raise DataError(path, f"{key}: expected a string '(x, y, ...)', got {shown!r}")
    vals = np.array([float(v) for v in items])
    if n is not None and len(vals) != n:
        raise DataError(path, f"{key}: expected {n} numbers, got {len(vals)}")
    if not np.isfinite(vals).all():  # e.g. 1e999
        raise DataError(path, f"{key}: a number out of range in {text[:80]!r}")
    return vals


def _scalar(path, key, text) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError, OverflowError):
        v = None
    if v is None or not np.isfinite(v):
        shown = text if not isinstance(text, str) or len(text) <= 80 else text[:80] + "..."
        raise DataError(path, f"{key}: expected a finite number string, got {shown!r}")
    return v


def _look_vec(path, key, v) -> np.ndarray:
    """Unity camera (y up) -> the project camera frame (y down); a zero vector has no direction."""
    if np.linalg.norm(v) < 1e-9:
        raise DataError(path, f"{key}: a zero vector has no gaze direction")
    return np.array([v[0], -v[1], v[2]])


def _sibling_height(path: Path) -> int | None:
    for ext in (".jpg", ".png", ".jpeg"):
        img = path.with_suffix(ext)
        if img.is_file():
            try:
                with Image.open(img) as im:
                    return int(im.size[1])
            except OSError:
                return None
    return None


def read_unityeyes_json(path, image_height: int | None = None) -> UnityEyesRecord:
    """Read a UnityEyes (or unityeyes2) JSON into a :class:`UnityEyesRecord` (docs/conventions.md).

    ``image_height``: for the y flip; default from a sibling image, else 480. A file that is not valid
    JSON, or a value in the wrong form, raises ``DataError`` naming the file (and the key).
    """
    path = Path(path)
    text = read_text(path, "UnityEyes JSON")
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError) as e:  # JSONDecodeError, a number too long for int(), deep nesting
        msg = "nested too deeply" if isinstance(e, RecursionError) else str(e)[:200]
        raise DataError(path, f"not a valid UnityEyes JSON ({msg})") from None
    if not isinstance(obj, dict):
        raise DataError(path, "not a UnityEyes JSON (top level is not an object)")
    h = int(image_height) if image_height is not None else (_sibling_height(path) or DEFAULT_HEIGHT)
    rec = UnityEyesRecord(image_height=h, path=str(path))
    if "ground_truth" in obj and not any(k in obj for k, _ in _LANDMARK_KEYS):
        gt = obj["ground_truth"]
        if not isinstance(gt, dict):
            raise DataError(path, "ground_truth: expected an object")
        rec.fmt = "unityeyes2"
        if "iris_center" in gt:
            rec.iris_center_raw = _tuple(path, "ground_truth.iris_center", gt["iris_center"], 3)
        if "gaze_vec" in gt:
            v = _tuple(path, "ground_truth.gaze_vec", gt["gaze_vec"], 4)[:3]
            rec.look_vec = _look_vec(path, "ground_truth.gaze_vec", v)
        rec.extra = {k: v for k, v in obj.items() if k != "ground_truth"}
        if rec.look_vec is None:
            raise DataError(path, "ground_truth has no gaze_vec")
        return rec
    known = {"interior_margin_2d", "caruncle_2d", "iris_2d", "eye_details", "lighting_details",
             "eye_region_details", "head_pose"}
    if not known & set(obj):
        raise DataError(path, f"not a UnityEyes JSON (none of the keys {sorted(known)})")
    for key, attr in _LANDMARK_KEYS:
        if key not in obj:
            continue
        items = obj[key]
        if not isinstance(items, list) or not items:
            raise DataError(path, f"{key}: expected a non-empty list of '(x, y, z)' strings")
        pts = np.stack([_tuple(path, f"{key}[{i}]", s, 3) for i, s in enumerate(items)])
        if len(items) != _COUNTS[key]:
            raise DataError(path, f"{key}: expected {_COUNTS[key]} points, got {len(items)}")
        setattr(rec, attr, np.stack([pts[:, 0], h - pts[:, 1]], axis=1))
        setattr(rec, attr + "_depth", pts[:, 2])
    det = obj.get("eye_details", {})
    if not isinstance(det, dict):
        raise DataError(path, "eye_details: expected an object")
    if "look_vec" in det:
        v = _tuple(path, "eye_details.look_vec", det["look_vec"], 4)[:3]
        rec.look_vec = _look_vec(path, "eye_details.look_vec", v)
    if "pupil_size" in det:
        rec.pupil_size = _scalar(path, "eye_details.pupil_size", det["pupil_size"])
    if "iris_size" in det:
        rec.iris_size = _scalar(path, "eye_details.iris_size", det["iris_size"])
    rec.iris_texture = det.get("iris_texture")
    light = obj.get("lighting_details", {})
    if not isinstance(light, dict):
        raise DataError(path, "lighting_details: expected an object")
    rec.lighting = dict(light)
    reg = obj.get("eye_region_details", {})
    if not isinstance(reg, dict):
        raise DataError(path, "eye_region_details: expected an object")
    if "pca_shape_coeffs" in reg:
        cs = reg["pca_shape_coeffs"]
        if not isinstance(cs, list):
            raise DataError(path, "eye_region_details.pca_shape_coeffs: expected a list")
        rec.shape_coeffs = np.array([_scalar(path, f"pca_shape_coeffs[{i}]", c) for i, c in enumerate(cs)])
    rec.skin_texture = reg.get("primary_skin_texture")
    if "head_pose" in obj:
        hp = _tuple(path, "head_pose", obj["head_pose"], 3)
        if np.any(hp < 0) or np.any(hp >= 360):
            raise DataError(path, f"head_pose: angles must be in [0, 360), got {obj['head_pose']!r}")
        rec.head_pose_deg = hp
    rec.extra = {k: v for k, v in obj.items() if k not in known}
    return rec


def record_from_render(render, params, image_height: int = DEFAULT_HEIGHT) -> UnityEyesRecord:
    """A UnityEyes record for one render (:class:`~nodgaze.synth.eyeimages.render.EyeRender` + its params).

    Landmarks in the 640x480 virtual image, depths in Unity units (cm), look_vec = the rendered optical
    axis, head_pose from the camera pose, lighting as the renderer used it.
    """
    lm = render.full_landmarks_2d
    depth = render.landmarks_3d[:, 2] / 10.0
    m, c = NUM_MARGIN, NUM_MARGIN + NUM_CARUNCLE
    ld = np.asarray(params.light_dir, dtype=np.float64)
    ld = ld / np.linalg.norm(ld)
    light_rot = (np.degrees(np.arcsin(np.clip(ld[2], -1, 1))) % 360.0,
                 np.degrees(np.arctan2(ld[0], -ld[1])) % 360.0, 0.0)
    return UnityEyesRecord(
        image_height=int(image_height),
        interior_margin=lm[:m], caruncle=lm[m:c], iris=lm[c:],
        interior_margin_depth=depth[:m], caruncle_depth=depth[m:c], iris_depth=depth[c:],
        look_vec=np.asarray(render.optical_axis, dtype=np.float64),
        head_pose_deg=pitchyaw_to_unity_head_pose(params.head_pitchyaw),
        pupil_size=float(params.pupil_size), iris_size=float(params.iris_size),
        iris_texture=f"eyeball_{params.iris}", skin_texture=f"{params.skin}_color",
        shape_coeffs=np.asarray(params.shape, dtype=np.float64),
        lighting={"skybox_texture": "none", "skybox_exposure": "1", "skybox_rotation": "0",
                  "ambient_intensity": _cs_float(params.ambient),
                  "light_rotation": _fmt(light_rot, 1),
                  "light_intensity": _cs_float(params.light_intensity)})
