"""The analysis timeline: ``timeline.json`` (per frame head pose, tracking state, per-eye gaze; a list of
events) and its flat twin ``timeline.csv`` (docs/analysis.md has the field list; the JSON Schema is
``timeline.schema.json`` next to this module, :data:`SCHEMA`).

Conventions (docs/conventions.md): camera frame OpenCV (x right, y down, z forward), mm; head pose
``X_cam = R @ X_head + t`` in the SFM head frame, yaw/pitch/roll of
``R = diag(1,-1,-1) Ry(-yaw) Rx(-pitch) Rz(roll)`` in degrees; gaze = unit visual-axis direction in the
camera frame from the eyeball centre, with its pitch/yaw (``pitch = asin(-g_y)``, ``yaw = atan2(-g_x, -g_z)``)
in degrees. Eyes are the person's own (``right`` = image left in a frontal view).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from nodgaze.analysis.binocular import binocular_gaze
from nodgaze.geometry import rotation_matrix_to_euler, vector_to_pitchyaw

__all__ = ["SCHEMA_PATH", "SCHEMA", "SCHEMA_ID", "build_timeline", "write_timeline", "write_timeline_csv",
           "CSV_COLUMNS"]

SCHEMA_ID = "nodgaze.timeline/1"
SCHEMA_PATH = Path(__file__).with_name("timeline.schema.json")
SCHEMA = json.loads(SCHEMA_PATH.read_text())
EYE_NAMES = ("right", "left")
CSV_COLUMNS = tuple(["frame", "time_s", "tracked", "status", "yaw_deg", "pitch_deg", "roll_deg", "tx_mm", "ty_mm", "tz_mm"]
               + [f"{e}_{k}" for e in EYE_NAMES for k in ("ox_mm", "oy_mm", "oz_mm", "gx", "gy", "gz", "pitch_deg",
                                                           "yaw_deg")]
               + [f"binocular_{k}" for k in ("ox_mm", "oy_mm", "oz_mm", "gx", "gy", "gz", "pitch_deg", "yaw_deg", "eyes",
                                             "vergence_deg")]
               + ["event_offline", "event_online"])


def _r(x, nd=4):
    x = float(x)
    return round(x, nd) if math.isfinite(x) else None


def build_timeline(*, name: str, kind: str, path: str, fps: float, width: int, height: int, pose_method: str,
                   time_s: np.ndarray, tracked: np.ndarray, status: list, R: np.ndarray, t: np.ndarray,
                   gaze_origin: np.ndarray, gaze_dir: np.ndarray, events: list, models: dict,
                   complete: bool, frames_total: int, binocular=None) -> dict:
    """The ``timeline.json`` object (module docstring). ``gaze_origin``/``gaze_dir``: ``(N, 2, 3)`` NaN where
    no gaze; ``events``: dicts with ``label, start_frame, end_frame, mode``; ``binocular``: the
    ``(origin, direction, eyes, vergence_deg)`` of :func:`nodgaze.analysis.binocular.binocular_gaze`
    (computed from the per-eye rays when not given)."""
    if binocular is None:
        binocular = binocular_gaze(gaze_origin, gaze_dir)
    bo, bd, beyes, bverg = binocular
    n = len(tracked)
    Rf = np.array(R, dtype=np.float64, copy=True)
    Rf[~np.isfinite(Rf).all(axis=(1, 2))] = np.eye(3)
    eul = np.degrees(rotation_matrix_to_euler(Rf))
    frames = []
    for i in range(n):
        head = None
        if tracked[i]:
            head = {"R": [[_r(v, 6) for v in row] for row in R[i]], "t_mm": [_r(v, 2) for v in t[i]],
                    "yaw_deg": _r(eul[i, 0], 3), "pitch_deg": _r(eul[i, 1], 3), "roll_deg": _r(eul[i, 2], 3)}
        gaze = {}
        for k, eye in enumerate(EYE_NAMES):
            g = gaze_dir[i, k]
            if np.isfinite(g).all():
                py = np.degrees(vector_to_pitchyaw(g))
                gaze[eye] = {"origin_mm": [_r(v, 2) for v in gaze_origin[i, k]], "direction": [_r(v, 5) for v in g],
                             "pitch_deg": _r(py[0], 3), "yaw_deg": _r(py[1], 3)}
            else:
                gaze[eye] = None
        if np.isfinite(bd[i]).all():
            py = np.degrees(vector_to_pitchyaw(bd[i]))
            gaze["binocular"] = {"origin_mm": [_r(v, 2) for v in bo[i]], "direction": [_r(v, 5) for v in bd[i]],
                                 "pitch_deg": _r(py[0], 3), "yaw_deg": _r(py[1], 3), "eyes": int(beyes[i]),
                                 "vergence_deg": _r(bverg[i], 3)}
        else:
            gaze["binocular"] = None
        frames.append({"frame": i, "time_s": _r(time_s[i], 4), "tracked": bool(tracked[i]), "status": str(status[i]),
                       "head": head, "gaze": gaze})
    ev = [{"label": e["label"], "mode": e["mode"], "start_frame": int(e["start_frame"]), "end_frame": int(e["end_frame"]),
           "start_s": _r(e["start_frame"] / fps, 4), "end_s": _r((e["end_frame"] + 1) / fps, 4)} for e in events]
    return {"schema": SCHEMA_ID, "complete": bool(complete),
            "input": {"name": name, "kind": kind, "path": str(path), "fps": float(fps), "width": int(width),
                      "height": int(height), "frames": int(frames_total)},
            "pose_method": pose_method, "models": models, "frames": frames, "events": ev}


def write_timeline(path: str | Path, timeline: dict) -> Path:
    """Write ``timeline.json`` atomically (a reader never sees half a file)."""
    path = Path(path)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(timeline, separators=(",", ":")))
    tmp.replace(path)
    return path


def _event_per_frame(n: int, events: list, mode: str) -> list:
    lab = [""] * n
    for e in events:
        if e["mode"] == mode:
            for f in range(max(0, int(e["start_frame"])), min(n, int(e["end_frame"]) + 1)):
                lab[f] = e["label"]
    return lab


def write_timeline_csv(path: str | Path, timeline: dict) -> Path:
    """One row per frame (:data:`CSV_COLUMNS`; empty cells where unknown)."""
    path = Path(path)
    fr = timeline["frames"]
    off = _event_per_frame(len(fr), timeline["events"], "offline")
    on = _event_per_frame(len(fr), timeline["events"], "online")
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for i, f in enumerate(fr):
            h = f["head"] or {}
            row = [f["frame"], f["time_s"], int(f["tracked"]), f["status"], h.get("yaw_deg"), h.get("pitch_deg"),
                   h.get("roll_deg"), *(h.get("t_mm") or [None] * 3)]
            for eye in EYE_NAMES:
                g = f["gaze"].get(eye) or {}
                row += [*(g.get("origin_mm") or [None] * 3), *(g.get("direction") or [None] * 3), g.get("pitch_deg"),
                        g.get("yaw_deg")]
            b = f["gaze"].get("binocular") or {}
            row += [*(b.get("origin_mm") or [None] * 3), *(b.get("direction") or [None] * 3), b.get("pitch_deg"),
                    b.get("yaw_deg"), b.get("eyes"), b.get("vergence_deg")]
            row += [off[i], on[i]]
            w.writerow(["" if v is None else v for v in row])
    return path
