"""The correlated (AR(1)) tracker-jitter model of the motion generator and its fit (noise_fit): a generated
noise process is recovered by the fit, and the white model stays what it was."""

from __future__ import annotations

import numpy as np

from nodgaze.synth.motion import MotionConfig, generate_conversation, noise_preset
from nodgaze.synth.motion.noise_fit import fit_tracker_noise


def _truth_and_noisy(noise, seed=3, duration_s=300.0):
    """The same conversation without and with tracker noise (same random draws for the motion)."""
    clean = generate_conversation(MotionConfig(duration_s=duration_s, noise=noise_preset("headfusion", rot_jitter_deg=0.0,
                                   trans_jitter_mm=0.0, rot_drift_deg=0.0, trans_drift_mm=0.0)), seed).pose
    noisy = generate_conversation(MotionConfig(duration_s=duration_s, noise=noise), seed).pose
    return noisy, clean


def test_ar1_jitter_is_recovered_by_the_variogram_fit():
    nz = noise_preset("headfusion", rot_jitter_deg=0.3, rot_jitter_ar=0.6, rot_drift_deg=0.01,
                      trans_jitter_mm=0.5, trans_jitter_ar=0.4, trans_drift_mm=0.01)
    noisy, clean = _truth_and_noisy(nz)
    fit = fit_tracker_noise([noisy], [clean], max_lag=30)
    ar = fit.ar_noise
    assert abs(ar["rot_jitter_ar"] - 0.6) < 0.08, ar
    assert abs(ar["rot_jitter_deg"] - 0.3) / 0.3 < 0.1, ar
    assert abs(ar["trans_jitter_ar"] - 0.4) < 0.1, ar
    assert abs(ar["trans_jitter_mm"] - 0.5) / 0.5 < 0.1, ar
    # the AR model explains the variogram better than the white one on correlated noise
    assert ar["rot_rel_residual"] < 0.5 * ar["white_rot_rel_residual"], ar


def test_white_jitter_fits_a_near_zero_and_flat_spectrum():
    nz = noise_preset("headfusion", rot_jitter_deg=0.3, rot_drift_deg=0.0, trans_drift_mm=0.0)
    noisy, clean = _truth_and_noisy(nz, duration_s=200.0)
    fit = fit_tracker_noise([noisy], [clean], max_lag=20)
    assert fit.ar_noise["rot_jitter_ar"] <= 0.05, fit.ar_noise
    # first differences of white noise: power rises with frequency, most of it above 4 Hz at 30 fps
    sp = fit.rot_diff_band_power
    assert abs(sum(sp.values()) - 1.0) < 1e-3 and sp["0-1Hz"] < sp["8-infHz"], sp


def test_zero_ar_draws_exactly_the_white_jitter():
    a = generate_conversation(MotionConfig(duration_s=30.0), 5).pose
    b = generate_conversation(MotionConfig(duration_s=30.0, noise=noise_preset("headfusion", rot_jitter_ar=0.0)), 5).pose
    np.testing.assert_array_equal(a.R, b.R)
