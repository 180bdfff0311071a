"""Nod features on analytic motions (thesis §4.3-4.4)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.geometry import euler_to_rotation_matrix, rodrigues_to_rotation_matrix, rot_x, rot_z
from nodgaze.nod.features import (axis_distance, bridge_gaps, feature_bank, feature_columns, gaussian_window,
                                  relative_euler, relative_transform, windowed_dft_magnitudes, PoseFeatures,
                                  FeatureSelector)

from .naive_reference import naive_feature_bank

FPS = 30.0


def nod_about_pivot(n=300, amp_deg=8.0, k_bin=3, pivot=(0.0, -100.0, -90.0), view=(20.0, -10.0, 3.0), L=31):
    """A sinusoidal nod (pitch about a neck pivot) with a frequency exactly on DFT bin ``k_bin`` of an
    ``L``-frame window, seen from a camera viewpoint (yaw, pitch, roll deg)."""
    f = np.arange(n)
    pitch = np.radians(amp_deg) * np.sin(2 * np.pi * k_bin * f / L)
    R_n = rot_x(-pitch)
    c = np.asarray(pivot)
    t_b = c - (R_n @ c[:, None])[..., 0]
    R_cb = euler_to_rotation_matrix(*np.radians(view))
    R = R_cb @ R_n
    t = (R_cb @ t_b[..., None])[..., 0] + np.array([30.0, -20.0, 1000.0])
    return R, t


def test_relative_transform_eq_4_4_and_frame_point_consistency():
    rng = np.random.default_rng(0)
    R = rodrigues_to_rotation_matrix(rng.normal(0, 0.3, (20, 3)))
    t = rng.normal(0, 100, (20, 3))
    Rr, Tr = relative_transform(R, t, 3)
    assert np.isnan(Rr[:3]).all()
    # A point fixed in the head frame: X_{t1}^f(P_{t2}) = R_rel X + T_rel (eq. 4.3)
    X = np.array([10.0, -20.0, 30.0])
    for k in range(3, 20):
        world = R[k] @ X + t[k]
        in_prev = R[k - 3].T @ (world - t[k - 3])
        np.testing.assert_allclose(Rr[k] @ X + Tr[k], in_prev, atol=1e-9)


def test_dft_peak_at_nod_frequency_bin():
    R, t = nod_about_pivot(k_bin=3)
    bank = feature_bank(R, t, m=3)
    rot = bank.X[:, feature_columns("relrot")].reshape(len(R), 3, 16)
    c = 150
    pitch_spec = rot[c, 1]
    assert np.argmax(pitch_spec) == 3
    # pitch only: roll and yaw spectra are ~0
    assert rot[c, 0].max() < 1e-9 * pitch_spec.max() + 1e-12
    assert rot[c, 2].max() < 1e-9 * pitch_spec.max() + 1e-12
    assert bank.valid[15 + 3:-15].all() and not bank.valid[:15 + 3].any() and not bank.valid[-15:].any()


def test_gaussian_window_eq_4_6():
    w = gaussian_window(15, sigma=5.0)
    assert w.shape == (31,) and w[15] == 1.0
    np.testing.assert_allclose(w[15 + 5], np.exp(-0.5), rtol=1e-12)
    wc = gaussian_window(15, causal=True)
    assert np.argmax(wc) == 30


def test_windowed_dft_matches_numpy_fft_for_one_window():
    rng = np.random.default_rng(1)
    s = rng.normal(size=(50, 3))
    out = windowed_dft_magnitudes(s, 15)
    w = gaussian_window(15)
    ref = np.abs(np.fft.fft(s[10:41, 2] * w))[:16]
    np.testing.assert_allclose(out[25, 2], ref, atol=1e-12)
    causal = windowed_dft_magnitudes(s, 15, causal=True)
    assert np.isnan(causal[29]).all() and np.isfinite(causal[30]).all()


def test_relrot_invariant_to_fixed_viewpoint_rotation():
    R, t = nod_about_pivot()
    rng = np.random.default_rng(2)
    R = R @ rodrigues_to_rotation_matrix(rng.normal(0, 0.01, (len(R), 3)))  # not a pure pitch
    R_vp = euler_to_rotation_matrix(0.3, -0.35, 0.2)
    a = feature_bank(R, t, m=3)
    b = feature_bank(R_vp @ R, (R_vp @ t[..., None])[..., 0], m=3)
    cols = feature_columns("relrot_axisdist")
    np.testing.assert_allclose(a.X[a.valid][:, cols], b.X[b.valid][:, cols], atol=1e-9)
    base = feature_columns("baseline")
    assert np.abs(a.X[a.valid][:, base] - b.X[b.valid][:, base]).max() > 1e-3  # the Baseline is not invariant


@pytest.mark.parametrize("axis_point,axis_dir", [((0.0, -100.0, -90.0), (1.0, 0.0, 0.0)),
                                                  ((50.0, 20.0, 0.0), (0.0, 0.0, 1.0)),
                                                  ((0.0, -650.0, -150.0), (0.6, 0.8, 0.0))])
def test_axis_distance_of_rotation_about_known_axis(axis_point, axis_dir):
    c = np.asarray(axis_point)
    u = np.asarray(axis_dir) / np.linalg.norm(axis_dir)
    angles = np.radians([0.5, 3.0, 20.0, 120.0, 179.9])
    R = rodrigues_to_rotation_matrix(angles[:, None] * u)
    T = c - (R @ c[:, None])[..., 0]  # X -> R (X - c) + c
    expected = np.linalg.norm(np.cross(c, u))
    np.testing.assert_allclose(axis_distance(R, T, eps=1e-12), expected, rtol=1e-6)
    # the thesis's eps = 1e-4 only shifts P* along a line through the axis direction: distance still close
    np.testing.assert_allclose(axis_distance(R[1:], T[1:]), expected, rtol=2e-2)


def test_axis_distance_identity_cases():
    I = np.eye(3)[None]
    assert axis_distance(I, np.zeros((1, 3)))[0] == 0.0
    assert axis_distance(I, np.array([[0.0, 0.0, 5.0]]), d_max=777.0)[0] == 777.0
    assert np.isnan(axis_distance(np.full((1, 3, 3), np.nan), np.zeros((1, 3))))[0]


def test_nod_axis_near_neck_and_lean_axis_far():
    R, t = nod_about_pivot(pivot=(0.0, -100.0, -90.0))
    bank = feature_bank(R, t, m=3)
    ax = bank.X[bank.valid][:, feature_columns("relrot_axisdist")[-2:]]
    np.testing.assert_allclose(ax[:, 0], np.hypot(100.0, 90.0), rtol=1e-3)  # rotation about x: d = |c_yz|
    R2, t2 = nod_about_pivot(pivot=(0.0, -650.0, -150.0))
    b2 = feature_bank(R2, t2, m=3)
    ax2 = b2.X[b2.valid][:, feature_columns("relrot_axisdist")[-2:]]
    assert ax2[:, 1].mean() > 4 * ax[:, 1].mean()


def test_vectorised_features_equal_naive_per_frame():
    rng = np.random.default_rng(3)
    R, t = nod_about_pivot(n=120)
    R = R @ rodrigues_to_rotation_matrix(rng.normal(0, 0.004, (len(R), 3)))
    t = t + rng.normal(0, 0.5, t.shape)
    fast = feature_bank(R, t, m=3).X
    slow = naive_feature_bank(R, t, m=3)
    assert np.array_equal(np.isnan(fast).all(1), np.isnan(slow).all(1))
    ok = ~np.isnan(slow).all(1)
    np.testing.assert_allclose(fast[ok], slow[ok], rtol=1e-9, atol=1e-9)


def test_untracked_stretches_bridge_short_gaps_only():
    R, t = nod_about_pivot(n=200)
    tracked = np.ones(200, dtype=bool)
    tracked[50:52] = False     # 2 frames: bridged
    tracked[120:130] = False   # 10 frames: not bridged
    Rn, tn = R.copy(), t.copy()
    Rn[~tracked], tn[~tracked] = np.nan, np.nan
    Rb, tb, usable = bridge_gaps(Rn, tn, tracked, max_gap=3)
    assert usable[50:52].all() and not usable[120:130].any()
    from nodgaze.geometry import relative_rotation_angle_deg

    # SLERP between frames 49 and 52 of a 2.9 Hz, 8° nod: within the motion over 3 frames
    assert relative_rotation_angle_deg(Rb[50], R[50]) < 0.5 * relative_rotation_angle_deg(R[49], R[52])
    bank = feature_bank(Rn, tn, tracked, m=3, max_gap=3)
    assert bank.valid[60] and not bank.valid[125] and not bank.valid[120 - 15] and not bank.valid[129 + 3 + 15]
    assert bank.valid[50]


def test_transformers_in_pipeline_shape():
    R, t = nod_about_pivot(n=100)
    arr = np.column_stack([np.ones(100), R.reshape(100, 9), t])
    X = PoseFeatures(m=3).fit().transform(arr)
    assert X.shape == (100, 3 * 16 * 2 + 2)
    sel = FeatureSelector("relrot_axisdist").fit(X)
    assert sel.transform(X).shape == (100, 50)
    assert list(sel.get_feature_names_out()[-2:]) == ["axis_max", "axis_mean"]
    assert FeatureSelector("baseline").fit(X).transform(X).shape == (100, 48)


def test_relative_euler_signs():
    R = euler_to_rotation_matrix(0.0, 0.2, 0.0)
    R0 = euler_to_rotation_matrix(0.0, 0.0, 0.0)
    ang = relative_euler((R0.T @ R)[None])[0]
    np.testing.assert_allclose(ang, [0.0, 0.2, 0.0], atol=1e-12)  # (roll, pitch, yaw): face turned up


def test_causal_features_use_past_frames_only():
    R, t = nod_about_pivot(n=200)
    tracked = np.ones(200, dtype=bool)
    tracked[100:102] = False
    Rn, tn = R.copy(), t.copy()
    Rn[~tracked], tn[~tracked] = np.nan, np.nan
    a = feature_bank(Rn, tn, tracked, m=3, causal=True)
    # changing the future (frames > 90) does not change the causal features up to frame 90
    R2, t2 = Rn.copy(), tn.copy()
    R2[91:] = R2[91:] @ rot_z(0.3)
    b = feature_bank(R2, t2, tracked, m=3, causal=True)
    np.testing.assert_array_equal(a.X[:91], b.X[:91])
    assert not a.valid[100:102].any() and a.valid[102]  # no decision on bridged frames
    assert not a.valid[:30 + 3].any() and a.valid[33]


def test_other_frame_rates_are_resampled_to_the_model_rate():
    """A 30 fps sequence upsampled to 60 fps gives (nearly) the 30 fps features on the matching frames."""
    from nodgaze.posedata.pose_csv import PoseSequence
    from nodgaze.nod.features import PoseFeatures, resample_pose
    from nodgaze.synth.motion import MotionConfig, generate_conversation

    seq = generate_conversation(MotionConfig(duration_s=30.0), seed=4).pose
    R2, t2, tr2, tt = resample_pose(seq.R, seq.t, seq.tracked, seq.time_s, 60.0)
    s60 = PoseSequence(np.arange(len(tt)), tt, tr2, R2, t2, "x60")
    feat = PoseFeatures(m=3)
    b30, b60 = feat.bank(seq), feat.bank(s60)
    assert b30.rate_ratio == 1.0 and b60.rate_ratio == pytest.approx(2.0)
    ok = b30.valid & b60.valid[::2][:len(seq)]
    assert ok.mean() > 0.9
    a, b = b30.X[ok], b60.X[::2][:len(seq)][ok]
    assert np.median(np.abs(a - b) / (np.abs(a) + 1e-3)) < 0.02
