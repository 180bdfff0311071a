"""docs/conventions.md conventions: known values, round trips, bad shapes, torch twins and their gradients."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from nodgaze import geometry as G
from nodgaze.geometry import torch as GT

angles = st.floats(min_value=-1.5, max_value=1.5, allow_nan=False)
full = st.floats(min_value=-3.1, max_value=3.1, allow_nan=False)


def test_known_gaze_values():
    # towards the camera: -z
    np.testing.assert_allclose(G.pitchyaw_to_vector([0.0, 0.0]), [0, 0, -1], atol=1e-12)
    # looking up (camera y is down): g_y < 0 and pitch > 0
    up = G.pitchyaw_to_vector([np.radians(30), 0.0])
    assert up[1] < 0 and np.isclose(np.degrees(np.arcsin(-up[1])), 30)
    # positive yaw turns the gaze towards the camera's -x
    assert G.pitchyaw_to_vector([0.0, 0.3])[0] < 0
    np.testing.assert_allclose(np.degrees(G.vector_to_pitchyaw([0, 0, -2.0])), [0, 0], atol=1e-12)
    np.testing.assert_allclose(np.degrees(G.vector_to_pitchyaw([-1.0, 0, -1.0])), [0, 45], atol=1e-12)


@given(angles, full)
@settings(max_examples=200, deadline=None)
def test_pitchyaw_round_trip(p, y):
    py = G.vector_to_pitchyaw(G.pitchyaw_to_vector([p, y]))
    np.testing.assert_allclose(py, [p, y], atol=1e-9)
    assert np.isclose(np.linalg.norm(G.pitchyaw_to_vector([p, y])), 1.0)


def test_angular_error_known_and_small():
    assert np.isclose(G.angular_error_deg([1, 0, 0], [0, 1, 0]), 90.0)
    assert np.isclose(G.angular_error_deg([1, 0, 0], [-1, 0, 0]), 180.0)
    tiny = np.radians(1e-4)
    assert np.isclose(G.angular_error_deg([0, 0, 1], [np.sin(tiny), 0, np.cos(tiny)]), 1e-4, rtol=1e-6)
    a = G.pitchyaw_to_vector(np.zeros((4, 5, 2)))
    assert G.angular_error_deg(a, a).shape == (4, 5)
    np.testing.assert_allclose(G.pitchyaw_angular_error_deg([0.0, 0.0], [np.radians(10), 0.0]), 10.0)


def test_bad_shapes_and_values():
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        G.pitchyaw_to_vector([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 3\)"):
        G.rotation_matrix_to_euler(np.eye(4))
    with pytest.raises(ValueError, match="non-zero"):
        G.vector_to_pitchyaw([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="N >= 3"):
        G.rigid_fit(np.zeros((2, 3)), np.zeros((2, 3)))


def test_frontal_and_head_angles():
    np.testing.assert_allclose(G.euler_to_rotation_matrix(0, 0, 0), G.FRONTAL_R, atol=1e-12)
    # face direction of the frontal pose points at the camera, like a gaze at the camera
    np.testing.assert_allclose(G.rotation_to_head_pitchyaw(G.FRONTAL_R), [0, 0], atol=1e-12)
    # face turned up by 20 deg: head pitch = +20 deg and the face direction has gaze pitch +20 deg
    R = G.euler_to_rotation_matrix(0.0, np.radians(20), 0.0)
    np.testing.assert_allclose(np.degrees(G.rotation_to_head_pitchyaw(R)), [20, 0], atol=1e-9)
    R = G.euler_to_rotation_matrix(np.radians(-35), 0.0, 0.0)
    np.testing.assert_allclose(np.degrees(G.rotation_to_head_pitchyaw(R)), [0, -35], atol=1e-9)
    # pitch is a rotation about the head x axis: it leaves that axis unchanged
    R = G.euler_to_rotation_matrix(0.0, 0.4, 0.0)
    np.testing.assert_allclose(R @ [1, 0, 0], G.FRONTAL_R @ [1, 0, 0], atol=1e-12)
    assert G.is_rotation_matrix(R)


@given(full, angles, full)
@settings(max_examples=200, deadline=None)
def test_euler_round_trip(yaw, pitch, roll):
    R = G.euler_to_rotation_matrix(yaw, pitch, roll)
    assert G.is_rotation_matrix(R)
    np.testing.assert_allclose(G.rotation_matrix_to_euler(R), [yaw, pitch, roll], atol=1e-8)


def test_euler_batched_and_gimbal_lock():
    yaw = np.linspace(-3, 3, 7)
    R = G.euler_to_rotation_matrix(yaw, 0.2, -0.1)
    assert R.shape == (7, 3, 3)
    np.testing.assert_allclose(G.rotation_matrix_to_euler(R)[:, 0], yaw, atol=1e-9)
    R = G.euler_to_rotation_matrix(0.7, np.pi / 2, 0.0)
    e = G.rotation_matrix_to_euler(R)
    np.testing.assert_allclose(G.euler_to_rotation_matrix(*e), R, atol=1e-7)


@given(st.lists(st.floats(-3, 3), min_size=3, max_size=3))
@settings(max_examples=100, deadline=None)
def test_rodrigues_round_trip(r):
    r = np.asarray(r)
    if np.linalg.norm(r) > 3.1:
        r = r / np.linalg.norm(r) * 3.0
    R = G.rodrigues_to_rotation_matrix(r)
    assert G.is_rotation_matrix(R)
    np.testing.assert_allclose(G.rotation_matrix_to_rodrigues(R), r, atol=1e-8)
    np.testing.assert_allclose(G.rotation_angle_deg(R), np.degrees(np.linalg.norm(r)), atol=1e-7)


def test_rodrigues_known_value():
    R = G.rodrigues_to_rotation_matrix([0, 0, np.pi / 2])
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_orthonormalize_and_relative_angle():
    rng = np.random.default_rng(0)
    R = G.euler_to_rotation_matrix(0.3, -0.2, 0.1)
    noisy = R + rng.normal(0, 1e-3, (3, 3))
    Rn = G.orthonormalize(noisy)
    assert G.is_rotation_matrix(Rn, atol=1e-10)
    assert G.relative_rotation_angle_deg(R, Rn) < 0.2
    assert not G.is_rotation_matrix(noisy, atol=1e-6)


def test_rigid_fit_recovers_transform():
    rng = np.random.default_rng(1)
    src = rng.normal(size=(50, 3)) * 50
    R = G.euler_to_rotation_matrix(0.5, 0.2, -0.3)
    t = np.array([10.0, -20.0, 600.0])
    dst = src @ R.T + t + rng.normal(0, 0.01, src.shape)
    R_est, t_est = G.rigid_fit(src, dst)
    assert G.relative_rotation_angle_deg(R, R_est) < 0.01
    np.testing.assert_allclose(t_est, t, atol=0.05)


def test_torch_matches_numpy_and_has_gradients():
    py = torch.tensor([[0.1, -0.4], [-0.3, 0.7]], dtype=torch.float64, requires_grad=True)
    v = GT.pitchyaw_to_vector(py)
    np.testing.assert_allclose(v.detach().numpy(), G.pitchyaw_to_vector(py.detach().numpy()), atol=1e-12)
    np.testing.assert_allclose(GT.vector_to_pitchyaw(v).detach().numpy(), py.detach().numpy(), atol=1e-9)
    target = torch.tensor([[0.0, 0.0], [0.0, 0.0]], dtype=torch.float64)
    err = GT.pitchyaw_angular_error_deg(py, target)
    np.testing.assert_allclose(err.detach().numpy(),
                               G.pitchyaw_angular_error_deg(py.detach().numpy(), target.numpy()), atol=1e-9)
    err.sum().backward()
    assert py.grad is not None and torch.isfinite(py.grad).all() and py.grad.abs().sum() > 0
    assert torch.autograd.gradcheck(lambda x: GT.pitchyaw_angular_error_deg(x, target), (py,))
    with pytest.raises(ValueError):
        GT.pitchyaw_to_vector(torch.zeros(3))


def test_rotation_angle_precise_near_zero_and_pi():
    for a in (3.5e-9, 1e-5, 0.3, np.pi - 1e-6):
        R = G.rodrigues_to_rotation_matrix([0.0, a, 0.0])
        assert np.isclose(G.rotation_angle_deg(R), np.degrees(a), rtol=1e-6, atol=1e-12)
