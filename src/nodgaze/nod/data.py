"""Folders of pose/gesture CSV pairs for nod detection (formats: docs/ARCHITECTURE.md).

A folder holds ``<name>.pose.csv`` + ``<name>.gestures.csv`` pairs. Each pair is one person, unless an
optional ``manifest.csv`` (header ``file,person``; ``file`` = ``<name>`` or ``<name>.pose.csv``) groups
several files under one person (leave-one-person-out then holds out all of that person's files). Files
not listed in the manifest are their own person. An optional ``<name>.gaze.csv`` (camera-frame gaze
directions, :func:`nodgaze.posedata.pose_csv.read_gaze_csv`) becomes the pose sequence's ``gaze``, the input of
the detector's gaze features (``nod.gaze_features``).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

from nodgaze.core.errors import DataError
from nodgaze.posedata.pose_csv import Gesture, PoseSequence, read_gaze_csv, read_gestures_csv, read_pose_csv

__all__ = ["Record", "load_folder", "read_manifest"]


@dataclass
class Record:
    """One annotated pose sequence: ``name`` (file stem), ``person``, ``pose``, ``gestures``."""

    name: str
    person: str
    pose: PoseSequence
    gestures: list[Gesture]


def read_manifest(path: Path, names: set[str]) -> dict[str, str]:
    """``manifest.csv`` -> ``{name: person}``; unknown files or missing columns raise :class:`DataError`."""
    out: dict[str, str] = {}
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows or [c.strip() for c in rows[0]][:2] != ["file", "person"]:
        raise DataError(path, "header must be 'file,person'", row=1)
    for ln, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) < 2 or not row[1].strip():
            raise DataError(path, "expected 'file,person'", row=ln)
        name = row[0].strip().removesuffix(".pose.csv")
        if name not in names:
            raise DataError(path, f"file '{row[0].strip()}' has no {name}.pose.csv in the folder", row=ln)
        out[name] = row[1].strip()
    return out


def load_folder(root: str | Path, require_gestures: bool = True) -> list[Record]:
    """All pairs of a folder, sorted by name (see the module docstring)."""
    root = Path(root)
    if not root.is_dir():
        raise DataError(root, "not a folder (expected <name>.pose.csv + <name>.gestures.csv pairs)")
    poses = sorted(root.glob("*.pose.csv"))
    if not poses:
        raise DataError(root, "no *.pose.csv files")
    names = {p.name[:-len(".pose.csv")] for p in poses}
    manifest = read_manifest(root / "manifest.csv", names) if (root / "manifest.csv").exists() else {}
    out = []
    for p in poses:
        name = p.name[:-len(".pose.csv")]
        g = root / f"{name}.gestures.csv"
        if not g.exists():
            if require_gestures:
                raise DataError(g, "missing: every pose file needs its gesture annotations")
            gestures = []
        else:
            gestures = read_gestures_csv(g)
        pose = read_pose_csv(p)
        gz = root / f"{name}.gaze.csv"
        if gz.exists():
            pose.gaze = read_gaze_csv(gz, pose.frame)
        out.append(Record(name, manifest.get(name, name), pose, gestures))
    return out
