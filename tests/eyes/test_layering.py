"""The eye model sits at the bottom: ``eyes/`` imports only geometry and core; ``data/`` never imports ``synth/``."""

import ast
from pathlib import Path

import numpy as np

import nodgaze
from nodgaze.eyes import LIMBUS, MARGIN, NUM_LANDMARKS, optical_axis_pitchyaw
from nodgaze.geometry import euler_to_rotation_matrix

PKG = Path(nodgaze.__file__).parent


def _imports(folder: str) -> set[str]:
    found = set()
    for path in (PKG / folder).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                found.add(node.module)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
    return {m for m in found if m.startswith("nodgaze")}


def test_eyes_imports_only_the_bottom_layers():
    bad = {m for m in _imports("eyes") if not m.startswith(("nodgaze.eyes", "nodgaze.geometry", "nodgaze.core"))}
    assert not bad, bad


def test_data_does_not_import_synth():
    bad = {m for m in _imports("data") if m.startswith("nodgaze.synth")}
    assert not bad, bad


def test_layout_indices_cover_55_points_once():
    idx = np.concatenate([np.arange(NUM_LANDMARKS)[s] for s in (MARGIN, slice(MARGIN.stop, LIMBUS.start), LIMBUS)])
    np.testing.assert_array_equal(idx, np.arange(55))


def test_optical_axis_of_a_frontal_head_is_the_eye_in_head_angle():
    R = euler_to_rotation_matrix(0.0, 0.0, 0.0)
    py = np.array([[0.2, -0.3], [-0.1, 0.4]])
    np.testing.assert_allclose(optical_axis_pitchyaw(np.broadcast_to(R, (2, 3, 3)), py), py, atol=1e-12)
