"""Point-to-plane ICP with normal-shooting correspondences and robust weights (thesis §3.4.1, eq. 3.1, 3.4)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.geometry import euler_to_rotation_matrix, relative_rotation_angle_deg, rodrigues_to_rotation_matrix
from nodgaze.headpose.depth import DepthMap, backproject, depth_normals, render_mesh
from nodgaze.headpose.facemodel import load_face_model
from nodgaze.headpose.icp import ICPConfig, icp_point_to_plane, is_tracking_failure, robust_weights

K = np.array([[575.0, 0, 319.5], [0, 575.0, 239.5], [0, 0, 1]])


@pytest.fixture(scope="module")
def fm(shared_dir):
    return load_face_model(shared_dir)


@pytest.fixture(scope="module")
def scene(fm):
    R = euler_to_rotation_matrix(np.radians(12), np.radians(-6), np.radians(4))
    t = np.array([15.0, -20.0, 800.0])
    depth, _ = render_mesh(fm.mean @ R.T + t, fm.triangles, K, 640, 480)
    return R, t, DepthMap(depth, K)


def test_robust_weights_at_the_boundaries():
    c = ICPConfig()
    cos_ok = np.ones(7)
    d = np.array([0.0, 9.999, 10.0, 10.001, 25.0, 40.0, 40.001])
    w = robust_weights(d, cos_ok, c)
    assert w[0] == 1.0 and w[1] == 1.0
    assert w[2] == pytest.approx(1.0) and w[3] == pytest.approx(1.0, abs=1e-3)  # continuous at 1 cm
    assert w[4] == pytest.approx(25.0 / 20.0**2)  # r1 / (d - r2)^2 with r2 = 5, r1 = 25
    assert 0 < w[5] == pytest.approx(25.0 / 35.0**2) and w[6] == 0.0  # hard cut beyond 4 cm
    assert np.all(np.diff(w) <= 0)
    ang = np.radians([0.0, 44.9, 45.1, 90.0])
    assert list(robust_weights(np.full(4, 5.0), np.cos(ang), c)) == [1.0, 1.0, 0.0, 0.0]
    assert robust_weights(np.array([np.nan]), np.ones(1), c)[0] == 0.0


def test_depth_normals_of_a_tilted_plane():
    # plane z = 800 + 0.5 x (mm): normal ~ (0.5, 0, -1), facing the camera
    u, v = np.meshgrid(np.arange(160.0), np.arange(120.0))
    Kp = np.array([[150.0, 0, 79.5], [0, 150.0, 59.5], [0, 0, 1]])
    xr = (u - Kp[0, 2]) / Kp[0, 0]
    depth = (800.0 / (1 - 0.5 * xr)).astype(np.float32)
    n = depth_normals(depth, Kp)
    expect = np.array([0.5, 0.0, -1.0]) / np.linalg.norm([0.5, 0.0, -1.0])
    inner = n[5:-5, 5:-5].reshape(-1, 3)
    assert np.degrees(np.arccos(np.clip(inner @ expect, -1, 1))).max() < 0.5
    P = backproject(depth, Kp)
    np.testing.assert_allclose(P[..., 2], depth)
    dm = DepthMap(depth, Kp)
    q, nq, ok = dm.points_normals_at(np.array([[80.0, 60.0], [-5.0, 3.0]]))
    assert ok.tolist() == [True, False] and np.degrees(np.arccos(nq[0] @ expect)) < 0.5


def test_icp_recovers_a_5deg_20mm_perturbation(fm, scene):
    R, t, dm = scene
    axis = np.array([1.0, 2.0, -1.0]) / np.sqrt(6.0)
    dt = np.array([12.0, -10.0, 13.0])
    dt *= 20.0 / np.linalg.norm(dt)
    R0 = rodrigues_to_rotation_matrix(axis * np.radians(5.0)) @ R
    res = icp_point_to_plane(fm.mean[fm.subset], fm.normals()[fm.subset], dm, R0, t + dt, ICPConfig(max_iterations=30))
    assert relative_rotation_angle_deg(res.R, R) < 0.1
    assert np.linalg.norm(res.t - t) < 0.5
    assert res.rmse < 0.5 and res.num_valid > 0.8 * res.num_visible
    assert not is_tracking_failure(res)


def test_failure_when_the_model_is_far_from_the_data(fm, scene):
    R, t, dm = scene
    res = icp_point_to_plane(fm.mean[fm.subset], fm.normals()[fm.subset], dm, R, t + np.array([0, 0, 200.0]))
    assert res.num_visible > 0 and res.fitness < 0.01 * res.num_visible
    assert is_tracking_failure(res)
    empty = DepthMap(np.zeros((480, 640), np.float32), K)
    res = icp_point_to_plane(fm.mean[fm.subset], fm.normals()[fm.subset], empty, R, t)
    assert is_tracking_failure(res) and res.num_valid == 0
    np.testing.assert_allclose(res.R, R)  # nothing to register: the pose is left alone


def test_compiled_pass_matches_the_numpy_correspondences_and_weights(fm, scene):
    """The compiled ICP pass gives the weights of ``correspondences`` + ``robust_weights`` + the visibility
    test, and the eq. 3.1 normal equations built from them in numpy, at a perturbed pose."""
    from nodgaze.headpose.depth import project
    from nodgaze.headpose.icp import _icp_pass, correspondences

    R, t, dm = scene
    cfg = ICPConfig()
    R0 = rodrigues_to_rotation_matrix(np.radians(3.0) * np.array([0.6, 0.0, 0.8])) @ R
    t0 = t + np.array([4.0, -6.0, 9.0])
    P, N = fm.mean, fm.normals()  # all 3448 vertices: back-facing and off-surface ones too
    Pc, Nc = P @ R0.T + t0, N @ R0.T
    uv = project(Pc, K)
    vis = (Pc[:, 2] > 1) & (uv[:, 0] >= 0) & (uv[:, 0] <= 639) & (uv[:, 1] >= 0) & (uv[:, 1] <= 479) \
        & (np.sum(Nc * Pc, axis=1) < 0)
    q, nq, ok = correspondences(Pc, Nc, dm, cfg.shooting_steps)
    ok &= vis
    w_ref = np.where(ok, robust_weights(np.linalg.norm(Pc - q, axis=1), np.sum(Nc * nq, axis=1), cfg), 0.0)
    sel = w_ref > 0
    r = np.sum(Nc[sel] * (Pc[sel] - q[sel]), axis=1)
    J = np.concatenate([np.cross(q[sel], Nc[sel]), Nc[sel]], axis=1)
    w = np.zeros(len(P))
    H, g, fitness, n_vis, n_valid, wr2 = _icp_pass(
        P, N, R0, t0, dm.depth, dm._xf, dm._yf, dm._fx, dm._fy, dm._cx, dm._cy, dm.normal_step, dm.max_jump_mm,
        cfg.shooting_steps, cfg.d_full_mm, cfg.d_max_mm, cfg.r2_mm, (cfg.d_full_mm - cfg.r2_mm) ** 2,
        np.cos(np.radians(cfg.max_normal_angle_deg)), w)
    assert n_vis == np.count_nonzero(vis) and n_valid == np.count_nonzero(sel) > 500
    assert 0 < np.count_nonzero(w_ref < 1.0)  # some points in the decaying part of the weight
    np.testing.assert_allclose(w, w_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(H, (J * w_ref[sel, None]).T @ J, rtol=1e-8)
    np.testing.assert_allclose(g, (J * w_ref[sel, None]).T @ r, rtol=1e-8, atol=1e-6)
    assert fitness == pytest.approx(w_ref.sum()) and wr2 == pytest.approx(np.sum(w_ref[sel] * r**2))
