"""Online multi-instance 3DMM fitting (thesis §3.5.1, eq. 3.7-3.9), sample-set selection, worker."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.geometry import euler_to_rotation_matrix
from nodgaze.headpose.depth import DepthMap, render_mesh
from nodgaze.headpose.facemodel import load_face_model
from nodgaze.headpose.fitting import (PREDEFINED_POSES_DEG, FitSample, FittingConfig, FittingWorker, SampleSelector,
                                      fit_multi_instance)

W, H = 320, 240
K = np.array([[575.0, 0, 159.5], [0, 575.0, 119.5], [0, 0, 1]])


@pytest.fixture(scope="module")
def fm(shared_dir):
    return load_face_model(shared_dir)


@pytest.fixture(scope="module")
def truth(fm):
    rng = np.random.default_rng(1)
    alpha = np.zeros(50)
    alpha[:10] = rng.normal(0.0, 1.0, 10)
    return alpha, fm.shape(alpha)


def _samples(fm, V, poses_deg):
    out = []
    for yaw, pitch in poses_deg:
        R = euler_to_rotation_matrix(np.radians(yaw), np.radians(pitch), 0.0)
        t = np.array([0.0, 0.0, 700.0])
        depth, _ = render_mesh(V @ R.T + t, fm.triangles, K, W, H)
        out.append(FitSample(DepthMap(depth, K), R, t))
    return out


def test_fit_reduces_the_residual_on_a_known_shape(fm, truth):
    alpha, V = truth
    samples = _samples(fm, V, [(0, 0), (25, 0), (-25, 0), (0, 15)])
    res = fit_multi_instance(fm, samples, FittingConfig())
    assert res.num_samples == 4 and res.vertices.shape == (3448, 3)
    assert res.rms_before > 1.0 and res.rms_after < 0.3 * res.rms_before
    S = fm.subset
    err0 = np.linalg.norm(fm.mean[S] - V[S], axis=1).mean()
    err1 = np.linalg.norm(res.vertices[S] - V[S], axis=1).mean()
    assert err1 < 0.8 * err0
    # the recovered identity coefficients correlate with the true ones
    assert np.corrcoef(res.alpha[:10], alpha[:10])[0, 1] > 0.5
    assert res.beta.shape == (50, 3) and res.delta.shape == (6,)


def test_stiffness_factor_keeps_the_mean(fm, truth):
    _, V = truth
    samples = _samples(fm, V, [(0, 0)])
    quick = (8.0, 2.0, 1.0)
    stiff = fit_multi_instance(fm, samples, FittingConfig(c=1e6, use_symmetry=False, schedule=quick))
    soft = fit_multi_instance(fm, samples, FittingConfig(c=1.0, use_symmetry=False, schedule=quick))
    assert np.abs(stiff.coeffs).max() < 0.01
    assert soft.rms_after < 0.5 * stiff.rms_after
    # the symmetry term penalises the deformation's asymmetry: the stiff limit is still the mean
    sym = fit_multi_instance(fm, samples, FittingConfig(c=1e6, schedule=quick))
    assert np.abs(sym.coeffs).max() < 0.01


def test_symmetry_regulariser_against_a_profile_sample(fm, truth):
    _, V = truth
    samples = _samples(fm, V, [(40, 0)])  # one side of the face only (Fig. 3.3)
    M = np.array([-1.0, 1.0, 1.0])

    def asym(v):
        return np.linalg.norm(v * M - v[fm.symmetry], axis=1).mean()

    free = fit_multi_instance(fm, samples, FittingConfig(use_symmetry=False, gamma2=10.0))
    sym = fit_multi_instance(fm, samples, FittingConfig(use_symmetry=True, gamma2=10.0, gamma3=50.0))
    assert asym(sym.vertices) < 0.7 * asym(free.vertices)


def test_sample_selector_fills_each_pose_once(fm, truth):
    _, V = truth
    sel = SampleSelector(FittingConfig())
    dm = _samples(fm, V, [(0, 0)])[0].depth_map
    t = np.array([0.0, 0.0, 700.0])

    def R(yaw, pitch):
        return euler_to_rotation_matrix(np.radians(yaw), np.radians(pitch), 0.0)

    assert sel.offer(dm, R(2, 1), t, 0.9)
    assert not sel.offer(dm, R(-1, 0), t, 0.9)  # frontal slot already taken
    assert not sel.offer(dm, R(12, 0), t, 0.9)  # between poses
    assert not sel.offer(dm, R(25, 0), t, 0.1)  # badly tracked
    assert sel.offer(dm, R(24, 2), t, 0.9)
    assert len(sel.samples) == 2 and len(PREDEFINED_POSES_DEG) == 9


def test_background_worker(fm, truth):
    _, V = truth
    samples = _samples(fm, V, [(0, 0), (25, 0)])
    worker = FittingWorker(fm, FittingConfig(schedule=(4.0, 1.0)))
    try:
        worker.submit(samples[:1])
        worker.submit(samples)  # queued while the first runs
        res = worker.wait()
        assert res is not None and worker.num_fits == 2 and res.num_samples == 2
        assert worker.poll() is None
    finally:
        worker.close()


def test_expression_blendshapes_are_recovered(fm):
    """SFM-EXP: a face with a known expression (happiness = blendshape 3) is fitted with the expression
    coefficients switched on."""
    delta = np.zeros(6)
    delta[3] = 1.0
    V = fm.shape(delta=delta)
    samples = _samples(fm, V, [(0, 0), (20, 0)])
    cfg = FittingConfig(use_expressions=True, use_laplacian=False, schedule=(8.0, 2.0, 1.0, 1.0))
    res = fit_multi_instance(fm, samples, cfg)
    assert res.delta[3] > 0.5 and np.abs(np.delete(res.delta, 3)).max() < 0.5 * res.delta[3]
    assert res.rms_after < 0.5 * res.rms_before
