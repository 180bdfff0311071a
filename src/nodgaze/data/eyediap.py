"""Eyediap sessions (Funes Mora et al. 2014; thesis §5.7.1): eyes rectified to a frontal virtual camera.

Format (one folder per session ``P_C_T_H``: participant 1-16, condition A/B, target CS (continuous
screen) / DS (discrete screen) / FT (floating ball), head S (static) / M (mobile))::

    <root>/Data/P_C_T_H/rgb_vga.mov               RGB video (OpenCV VideoCapture)
    <root>/Data/P_C_T_H/rgb_vga_calibration.txt   [resolution] w;h  [intrinsics] 3 rows  [R] 3 rows  [T] 3 rows
    <root>/Data/P_C_T_H/head_pose.txt             header, then "frame;r11;...;r33;tx;ty;tz" (metres)
    <root>/Data/P_C_T_H/eye_tracking.txt          header, then "frame;...;lx;ly;lz;rx;ry;rz" (last 6 = 3D eyeball
                                                  centres of the left and right eye, metres)
    <root>/Data/P_C_T_H/screen_coordinates.txt    header, then "frame;...;x;y;z" (CS/DS target, last 3 = 3D)
    <root>/Data/P_C_T_H/ball_tracking.txt         header, then "frame;...;x;y;z" (FT target, last 3 = 3D)

All files are ``;``-separated with the frame number first. 3D quantities are in the world (depth camera)
frame; the RGB calibration's ``R, T`` give the camera in that frame, ``X_cam = R^T (X_world - T)``
(``extrinsics="camera_to_world"``, as in the scripts adapted from EYEDIAP's; ``"world_to_camera"`` reads
``X_cam = R X_world + T``). Every session checks this: the 3D eyeball centres are projected into the
RGB image and compared with the 2D eye positions of eye_tracking.txt (its first 4 values); the median
error is ``meta["eye_reprojection_px_median"]`` (reported by ``inspect_data``, a warning above 10 px).
Likewise the head frame: our head x axis (docs/conventions.md) points from the right eye to the left one, and
``meta["head_x_to_left_eye"]`` is the share of frames where it does (a warning below one half).
A label row of zeros marks a frame without annotation; such frames are counted in
``meta["num_unlabelled"]``, not read.

Rectification (§5.7.1): every eye is warped by data normalisation (:mod:`nodgaze.data.normalize`) so the
virtual camera looks at the eyeball centre from ``distance_norm`` mm with no head roll; gaze
``= target - eye`` and head pose rotate with it. Head frame: Eyediap's head model frame is taken as a
3DMM frame (x across the face, y up, z out of the face, as docs/conventions.md); ``head_axes`` flips its axes if a
release differs. Pinned in ``tests/data/test_eyediap.py``: a frontal head looking at a target straight
ahead of the eye gives gaze (0, 0) and head (0, 0) after rectification.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import cv2
import numpy as np

from nodgaze.core.errors import ConfigError, DataError, read_text
from nodgaze.data.common import EYE_HW, SampleCollector, check_eyes, mirror_eye, parse_floats, require_dir, subset, to_gray
from nodgaze.data.normalize import normalize_eye
from nodgaze.geometry import rotation_to_head_pitchyaw, vector_to_pitchyaw

log = logging.getLogger(__name__)

LAYOUT = """\
<root>/Data/1_A_CS_S/{rgb_vga.mov, rgb_vga_calibration.txt, head_pose.txt, eye_tracking.txt,
                      screen_coordinates.txt}   (FT sessions: ball_tracking.txt)
... one folder per session P_C_T_H (participant, condition A|B, target CS|DS|FT, head S|M)"""

EXTRINSICS = ("camera_to_world", "world_to_camera")
REPROJECTION_WARN_PX = 10.0
MAX_DISTANCE_MM = 100_000.0  # eyes and targets are within a few metres of the camera
SESSION_RE = re.compile(r"^(\d+)_([AB])_(CS|DS|FT)_([SM])$")
SESSION_KIND_RE = re.compile(r"^([SM])P-(CS|DS|FT)$")


def parse_session_kinds(sessions) -> list[tuple[str, str]]:
    """``["SP-CS", "MP-CS"]`` -> ``[("S", "CS"), ("M", "CS")]`` (head S|M, target CS|DS|FT)."""
    sessions = [sessions] if isinstance(sessions, str) else list(sessions)
    out = []
    for s in sessions:
        m = SESSION_KIND_RE.match(str(s))
        if not m:
            raise ConfigError("data.sessions", f"{s!r} is not one of SP-CS, MP-CS, SP-DS, MP-DS, SP-FT, MP-FT")
        out.append((m.group(1), m.group(2)))
    if not out:
        raise ConfigError("data.sessions", "no session kind selected")
    return out


def read_calibration(path: Path) -> dict:
    """``{"size": (w, h), "K": (3,3), "R": (3,3), "T": (3,)}`` from a ``[section]`` calibration file."""
    lines = [ln.strip() for ln in read_text(path, "calibration").splitlines()]
    sections: dict[str, list[tuple[int, np.ndarray]]] = {}
    current = None
    for row, line in enumerate(lines, start=1):
        if not line:
            continue
        if line.startswith("[") and line.endswith("]"):
            current = line[1:-1].strip().lower()
            sections[current] = []
        elif current is not None:
            sections[current].append((row, parse_floats(line, ";", path, row)))
    need = {"resolution": (1, 2), "intrinsics": (3, 3), "r": (3, 3), "t": (3, 1)}
    out = {}
    for name, (rows, cols) in need.items():
        vals = sections.get(name)
        if vals is None:
            raise DataError(path, f"no [{name}] section (expected [resolution] [intrinsics] [R] [T])")
        if len(vals) != rows or any(len(v) != cols for _, v in vals):
            row = vals[0][0] if vals else None
            raise DataError(path, f"[{name}] must be {rows} row(s) of {cols} value(s)", row)
        out[name] = np.stack([v for _, v in vals])
    return {"size": tuple(int(v) for v in out["resolution"][0]), "K": out["intrinsics"], "R": out["r"],
            "T": out["t"].reshape(3)}


def read_frame_table(path: Path, min_values: int, on_bad_row=None) -> dict[int, np.ndarray]:
    """``{frame: values}`` of a ``;``-separated file with a header line and the frame number first.

    A bad row raises :class:`DataError` (file and row), or is passed to ``on_bad_row`` and left out.
    """
    lines = read_text(path).splitlines()
    if not lines:
        raise DataError(path, "empty file (expected a header line and ';'-separated rows)")
    table: dict[int, np.ndarray] = {}
    for row, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        try:
            vals = parse_floats(line.rstrip(";"), ";", path, row, minimum=min_values + 1)
            frame = int(round(vals[0]))
            if frame in table:
                raise DataError(path, f"frame {frame} appears twice", row)
        except DataError as e:
            if on_bad_row is None:
                raise
            on_bad_row(e)
            continue
        table[frame] = vals[1:]
    return table


def _sessions(root: Path, kinds, subjects, conditions) -> list[Path]:
    data = root / "Data" if (root / "Data").is_dir() else root
    require_dir(data, "Eyediap", LAYOUT)
    found = sorted((p for p in data.iterdir() if p.is_dir() and SESSION_RE.match(p.name)),
                   key=lambda p: (int(p.name.split("_")[0]), p.name))
    if not found:
        raise DataError(data, f"no Eyediap session folders P_C_T_H. Expected layout:\n{LAYOUT}")
    people = sorted({f"p{int(p.name.split('_')[0]):02d}" for p in found})
    people = set(subset(people, subjects, "data.subjects"))
    out = []
    for p in found:
        pid, cond, target, head = SESSION_RE.match(p.name).groups()
        if (head, target) in kinds and f"p{int(pid):02d}" in people and (conditions is None or cond in conditions):
            out.append(p)
    return out


def read_eyediap(root, sessions=("SP-CS",), subjects=None, conditions=None, eyes=("left", "right"),
                 frame_step: int = 15, mirror_right: bool = True, focal_norm: float = 960.0,
                 distance_norm: float = 600.0, head_axes=(1.0, 1.0, 1.0), extrinsics: str = "camera_to_world",
                 on_error: str = "raise"):
    """Read Eyediap sessions of the given kinds (``SP-CS`` ...) as rectified 36x60 eye samples.

    Subjects are named ``pNN`` (participant number). ``frame_step``: every n-th labelled video frame.
    ``conditions``: ``["A"]``, ``["B"]`` or None (both). Person-independent protocols pick subjects;
    cross-session protocols read the test split with other ``sessions`` (thesis §5.7.1).
    """
    root = Path(root)
    eyes = check_eyes(eyes)
    kinds = parse_session_kinds(sessions)
    if int(frame_step) < 1:
        raise ConfigError("data.frame_step", f"must be >= 1, got {frame_step}")
    axes = np.diag(np.asarray(head_axes, dtype=np.float64).reshape(3))
    if not np.allclose(np.abs(np.diag(axes)), 1.0) or np.linalg.det(axes) < 0:
        raise ConfigError("data.head_axes", f"must be three +-1 values with an even number of -1, got {head_axes}")
    if extrinsics not in EXTRINSICS:
        raise ConfigError("data.extrinsics", f"must be one of {list(EXTRINSICS)}, got {extrinsics!r}")
    conditions = None if conditions is None else [str(c) for c in conditions]
    col = SampleCollector(on_error=on_error)
    unlabelled, reproj, axis_ok = 0, [], []
    for folder in _sessions(root, kinds, subjects, conditions):
        try:
            n, errs, oks = _read_session(folder, eyes, int(frame_step), mirror_right, focal_norm, distance_norm,
                                         axes, extrinsics, col)
            unlabelled += n
            reproj += errs
            axis_ok += oks
            if oks and np.mean(oks) < 0.5:
                log.warning("%s: the head x axis points to the right eye in %.0f%% of frames; check data.head_axes",
                            folder, 100 * (1 - np.mean(oks)))
            med = float(np.median(errs)) if errs else float("nan")
            if med > REPROJECTION_WARN_PX:
                log.warning("%s: the 3D eye positions reproject %.1f px (median) from the 2D annotations; "
                            "check data.extrinsics (now %s)", folder, med, extrinsics)
        except DataError as e:
            col.fail(e)
    return col.build("eyediap", EYE_HW, f" under {root} for sessions {list(sessions)}", root=str(root),
                     sessions=",".join(map(str, sessions)), num_unlabelled=int(unlabelled),
                     frame_step=int(frame_step), eyes=",".join(eyes), mirror_right=bool(mirror_right),
                     extrinsics=extrinsics,
                     eye_reprojection_px_median=float(np.median(reproj)) if reproj else float("nan"),
                     head_x_to_left_eye=float(np.mean(axis_ok)) if axis_ok else float("nan"))


def camera_from_world(cal: dict, extrinsics: str = "camera_to_world") -> tuple[np.ndarray, np.ndarray]:
    """``(R_cam_world, t_cam_world)`` (mm) from a calibration's ``R, T`` (module docstring)."""
    R, T = cal["R"], cal["T"] * 1000.0
    if extrinsics == "camera_to_world":  # R, T place the camera in the world: X_w = R X_cam + T
        return R.T, -R.T @ T
    return R, T  # world_to_camera: X_cam = R X_w + T


def _read_session(folder: Path, eyes, frame_step, mirror_right, focal_norm, distance_norm, axes, extrinsics,
                  col: SampleCollector) -> tuple[int, list[float], list[float]]:
    pid, _, target, _ = SESSION_RE.match(folder.name).groups()
    person = f"p{int(pid):02d}"
    files = {k: folder / k for k in ("rgb_vga_calibration.txt", "head_pose.txt", "eye_tracking.txt", "rgb_vga.mov")}
    files["target"] = folder / ("ball_tracking.txt" if target == "FT" else "screen_coordinates.txt")
    for p in files.values():
        if not p.is_file():
            raise DataError(p, f"missing. Expected layout:\n{LAYOUT}")
        col.add_source(p)
    cal = read_calibration(files["rgb_vga_calibration.txt"])
    bad_rows = []
    heads, eyes_tab, targets = (read_frame_table(files[k], n, bad_rows.append)
                                for k, n in (("head_pose.txt", 12), ("eye_tracking.txt", 6), ("target", 3)))
    for e in bad_rows:  # a bad label row is one skipped frame (both eyes), reported, never silent
        col.fail(e, count=len(eyes))
    R_cw, t_cw = camera_from_world(cal, extrinsics)

    def to_cam(x_world_m):
        return R_cw @ (np.asarray(x_world_m) * 1000.0) + t_cw

    wanted, unlabelled, reproj, axis_ok = {}, 0, [], []
    for frame in sorted(eyes_tab):
        if frame % frame_step:
            continue
        e, t, h = eyes_tab[frame], targets.get(frame), heads.get(frame)
        if t is None or h is None:
            continue  # its row in another table was bad: already counted as skipped
        if not np.any(e[-6:]) or not np.any(t[-3:]) or not np.any(h[:12]):
            unlabelled += 1
            continue
        eyes_cam, target_cam = (to_cam(e[-6:-3]), to_cam(e[-3:])), to_cam(t[-3:])
        if not all(np.all(np.abs(x) < MAX_DISTANCE_MM) for x in (target_cam, *eyes_cam)) or not all(
                np.linalg.norm(target_cam - x) > 1e-6 for x in eyes_cam):
            col.fail(DataError(files["target"], f"frame {frame}: the target is not a finite point apart from the "
                                                f"eyes (eye_tracking.txt), within {MAX_DISTANCE_MM / 1000:.0f} m",
                               frame), count=len(eyes))
            continue
        wanted[frame] = (e[-6:], t[-3:], h[:12])
        x_head = R_cw @ h[:9].reshape(3, 3) @ axes[:, 0]
        axis_ok.append(float(np.dot(x_head, to_cam(e[-6:-3]) - to_cam(e[-3:])) > 0))
        if len(e) >= 10 and np.all(e[:4]):  # 2D eye centres in the RGB image: check the 3D ones project there
            for xy, x3 in ((e[0:2], e[-6:-3]), (e[2:4], e[-3:])):
                p = cal["K"] @ to_cam(x3)
                if p[2] > 0:
                    reproj.append(float(np.hypot(*(p[:2] / p[2] - xy))))
    if not wanted:
        return unlabelled, reproj, axis_ok
    cap = cv2.VideoCapture(str(files["rgb_vga.mov"]))
    if not cap.isOpened():
        raise DataError(files["rgb_vga.mov"], "cannot open video")
    try:
        last, index = max(wanted), 0
        while index <= last:
            ok, frame_img = cap.read()
            if not ok:
                break
            if index in wanted:
                e, t, h = wanted.pop(index)
                _add_frame(frame_img, index, e, t, h, to_cam, R_cw, cal, eyes, person, mirror_right,
                           focal_norm, distance_norm, axes, files["rgb_vga.mov"], col)
            index += 1
    finally:
        cap.release()
    for frame in sorted(wanted):
        col.fail(DataError(files["rgb_vga.mov"], f"video ends after {index} frames; labelled frame {frame} missing",
                           frame), count=len(eyes))
    return unlabelled, reproj, axis_ok


def _add_frame(frame_img, frame, e, t, h, to_cam, R_cw, cal, eyes, person, mirror_right, focal_norm,
               distance_norm, axes, video, col: SampleCollector) -> None:
    if frame_img.shape[1::-1] != cal["size"]:
        col.fail(DataError(video, f"frame is {frame_img.shape[1]}x{frame_img.shape[0]}, calibration says "
                                  f"{cal['size'][0]}x{cal['size'][1]}", frame), count=len(eyes))
        return
    gray = to_gray(frame_img)
    R_cam_head = R_cw @ h[:9].reshape(3, 3) @ axes
    target_cam = to_cam(t)
    for eye in eyes:
        center = to_cam(e[:3] if eye == "left" else e[3:6])
        if center[2] <= 0:
            col.fail(DataError(video, f"{eye} eye behind the camera", frame))
            continue
        ne = normalize_eye(gray, cal["K"], center, R_cam_head, EYE_HW, focal_norm, distance_norm)
        g = vector_to_pitchyaw(ne.R_norm_cam @ (target_cam - center))
        hp = rotation_to_head_pitchyaw(ne.R_norm_cam @ R_cam_head)
        img = ne.image
        if eye == "right" and mirror_right:
            img, g, hp, _ = mirror_eye(img, g, hp)
        col.add(img, g, hp, subject=person)
