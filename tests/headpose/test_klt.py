"""KLT coarse temporal alignment (thesis §3.4.2, eq. 3.2-3.3)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from nodgaze.geometry import euler_to_rotation_matrix, relative_rotation_angle_deg
from nodgaze.headpose.depth import DepthMap
from nodgaze.headpose.facemodel import load_face_model
from nodgaze.headpose.klt import KLTConfig, klt_align, landmark_feature_vertices
from nodgaze.headpose.render import default_intrinsics, render_face_sequence

W, H = 320, 240
K = default_intrinsics(W, H)


@pytest.fixture(scope="module")
def fm(shared_dir):
    return load_face_model(shared_dir)


@pytest.fixture(scope="module")
def pair(fm):
    R0 = euler_to_rotation_matrix(np.radians(5), np.radians(3), 0.0)
    t0 = np.array([0.0, 0.0, 700.0])
    # a fast motion: 6° yaw, 3° pitch and 25 mm sideways in one frame
    R1 = euler_to_rotation_matrix(np.radians(11), np.radians(0), 0.0)
    t1 = t0 + np.array([25.0, -8.0, 5.0])
    return render_face_sequence(fm, fm.mean, [(R0, t0), (R1, t1)], K, W, H)


def _features(fm, rng):
    fv = landmark_feature_vertices(fm, 70)
    rnd = rng.choice(fm.subset, 80, replace=False)
    idx = np.concatenate([fv, rnd])
    return fm.mean[idx], fm.normals()[idx]


def test_landmark_features(fm):
    fv = landmark_feature_vertices(fm, 70)
    assert len(fv) == 70 and len(np.unique(fv)) == 70
    assert set(fm.landmark_vertices.tolist()) <= set(fv.tolist())


def test_klt_recovers_a_fast_motion(fm, pair):
    f0, f1 = pair.frames
    g0 = cv2.cvtColor(f0.rgb, cv2.COLOR_RGB2GRAY)
    g1 = cv2.cvtColor(f1.rgb, cv2.COLOR_RGB2GRAY)
    P, N = _features(fm, np.random.default_rng(0))
    res = klt_align(g0, g1, DepthMap(f1.depth, K), pair.gt_R[0], pair.gt_t[0], P, N, KLTConfig(gamma=1e3))
    assert res is not None and res.num_features > 100
    before = relative_rotation_angle_deg(pair.gt_R[0], pair.gt_R[1])
    after = relative_rotation_angle_deg(res.R, pair.gt_R[1])
    assert before > 6.0 and after < 1.0
    assert np.linalg.norm(res.t - pair.gt_t[1]) < 4.0  # from 27 mm
    # eq. 3.3 composition
    np.testing.assert_allclose(res.R, res.R_rel @ pair.gt_R[0], atol=1e-12)
    np.testing.assert_allclose(res.t, res.R_rel @ pair.gt_t[0] + res.t_rel, atol=1e-9)


def test_rotation_regulariser_favours_identity(fm, pair):
    f0, f1 = pair.frames
    g0 = cv2.cvtColor(f0.rgb, cv2.COLOR_RGB2GRAY)
    g1 = cv2.cvtColor(f1.rgb, cv2.COLOR_RGB2GRAY)
    P, N = _features(fm, np.random.default_rng(0))
    dm = DepthMap(f1.depth, K)
    soft = klt_align(g0, g1, dm, pair.gt_R[0], pair.gt_t[0], P, N, KLTConfig(gamma=1e3))
    stiff = klt_align(g0, g1, dm, pair.gt_R[0], pair.gt_t[0], P, N, KLTConfig(gamma=1e9))
    assert relative_rotation_angle_deg(stiff.R_rel, np.eye(3)) < 0.05
    assert relative_rotation_angle_deg(soft.R_rel, np.eye(3)) > 5.0
    # with the rotation locked, the motion is explained by a translation
    assert np.linalg.norm(stiff.t_rel) > 20.0


def test_too_few_features_gives_none(fm, pair):
    blank = np.zeros((H, W), np.uint8)
    P, N = _features(fm, np.random.default_rng(0))
    dm = DepthMap(np.zeros((H, W), np.float32), K)
    assert klt_align(blank, blank, dm, pair.gt_R[0], pair.gt_t[0], P, N) is None


def test_closed_form_rotation_log_matches_scipy():
    from nodgaze.geometry import rodrigues_to_rotation_matrix
    from nodgaze.headpose.klt import _so3_log

    rng = np.random.default_rng(3)
    for angle in (0.0, 1e-8, 1e-4, 0.05, 1.0, 2.5, 3.1, np.pi - 1e-3):
        w = rng.normal(size=3)
        w *= angle / np.linalg.norm(w)
        np.testing.assert_allclose(_so3_log(rodrigues_to_rotation_matrix(w)), w, atol=1e-9)
