"""Fitting the conversation generator's tracker-noise model back from known noise."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.posedata.pose_csv import PoseSequence, write_pose_csv
from nodgaze.geometry import rodrigues_to_rotation_matrix
from nodgaze.synth.motion import (NOISE_PRESETS, MotionConfig, TrackerNoise, generate_conversation,
                                  motion_config_from_dict, noise_preset)
from nodgaze.synth.motion.noise_fit import fit_tracker_noise, main

QUIET = TrackerNoise(rot_jitter_deg=0.0, trans_jitter_mm=0.0, rot_drift_deg=0.0, trans_drift_mm=0.0, lost_per_min=0.0)
KNOWN = TrackerNoise(rot_jitter_deg=0.3, trans_jitter_mm=1.0, rot_drift_deg=0.03, trans_drift_mm=0.1,
                     lost_per_min=3.0, lost_frames=(2, 8))


def _pair(noise: TrackerNoise, seed: int, duration_s: float = 600.0):
    # motion is drawn before the noise, so the same seed gives the same motion: QUIET = ground truth
    truth = generate_conversation(MotionConfig(duration_s=duration_s, noise=QUIET), seed=seed).pose
    tracked = generate_conversation(MotionConfig(duration_s=duration_s, noise=noise), seed=seed).pose
    return tracked, truth


@pytest.fixture(scope="module")
def known_pairs():
    return [_pair(KNOWN, s) for s in (11, 12)]


def test_recovers_known_noise(known_pairs):
    # the random walk wanders past the 10° gross threshold in 10 min: no gross exclusion here
    fit = fit_tracker_noise([p[0] for p in known_pairs], [p[1] for p in known_pairs], gross_deg=180.0)
    nz = fit.noise
    assert nz.rot_jitter_deg == pytest.approx(0.3, rel=0.05)
    assert nz.trans_jitter_mm == pytest.approx(1.0, rel=0.05)
    assert nz.rot_drift_deg == pytest.approx(0.03, rel=0.25)
    assert nz.trans_drift_mm == pytest.approx(0.1, rel=0.25)
    for a in range(3):  # isotropic model: every axis alone too
        assert fit.rot_jitter_deg_axis[a] == pytest.approx(0.3, rel=0.1)
    # 20 min at 3 per minute: about 60 stretches of 2-8 frames (two may merge into one longer)
    assert 1.5 < nz.lost_per_min < 4.5 and fit.n_lost_stretches == len(fit.lost_lengths)
    assert nz.lost_frames[0] >= 2 and nz.lost_frames[1] <= 16
    assert fit.n_gross_frames == 0 and fit.duration_min == pytest.approx(20.0)
    # the first-difference estimate folds the drift step into the jitter: slightly larger
    assert fit.rot_first_diff_jitter_deg > nz.rot_jitter_deg * 0.99


def test_white_only_gives_no_drift_and_no_loss():
    tr, gt = _pair(TrackerNoise(rot_jitter_deg=0.2, trans_jitter_mm=0.5, rot_drift_deg=0.0, trans_drift_mm=0.0,
                                lost_per_min=0.0), seed=3, duration_s=300.0)
    fit = fit_tracker_noise([tr], [gt])
    assert fit.noise.rot_jitter_deg == pytest.approx(0.2, rel=0.05)
    assert fit.noise.rot_drift_deg < 0.005 and fit.noise.trans_drift_mm < 0.01
    assert fit.noise.lost_per_min == 0.0 and fit.n_lost_stretches == 0
    assert fit.noise.lost_frames == tuple(NOISE_PRESETS["assumed"]["lost_frames"])  # unused default
    assert fit.lost_per_min_upper95 == pytest.approx(3.689 / 5.0, rel=1e-3)  # 0 events in 5 min


def test_gross_failures_excluded_and_reported():
    tr, gt = _pair(TrackerNoise(rot_jitter_deg=0.2, trans_jitter_mm=0.5, rot_drift_deg=0.0, trans_drift_mm=0.0,
                                lost_per_min=0.0), seed=4, duration_s=120.0)
    clean = fit_tracker_noise([tr], [gt]).noise.rot_jitter_deg
    tr.R[1000:1030] = tr.R[1000:1030] @ rodrigues_to_rotation_matrix(np.radians([0.0, 25.0, 0.0]))
    fit = fit_tracker_noise([tr], [gt], gross_deg=10.0)
    assert fit.n_gross_frames == 30 and fit.gross_stretches[0][1:3] == [1000, 1029]
    assert fit.noise.rot_jitter_deg == pytest.approx(clean, rel=0.02)
    # a pose-range restriction leaves frames out of the fit and counts them
    fit60 = fit_tracker_noise([tr], [gt], max_pose_deg=20.0)
    assert fit60.n_out_of_range_frames > 0 and fit60.n_valid_frames < fit.n_valid_frames


def test_bad_input_raises_data_error():
    tr, gt = _pair(KNOWN, seed=5, duration_s=30.0)
    with pytest.raises(DataError, match="frames must match"):
        fit_tracker_noise([tr.select(slice(0, 800))], [gt])
    with pytest.raises(DataError, match="as many truth"):
        fit_tracker_noise([tr, tr], [gt])
    with pytest.raises(DataError):
        fit_tracker_noise([], [])
    k = int(np.flatnonzero(tr.tracked)[10])
    R = tr.R.copy()
    R[k, 0, 0] = np.nan
    with pytest.raises(DataError, match="NaN"):
        fit_tracker_noise([PoseSequence(tr.frame, tr.time_s, tr.tracked, R, tr.t, "x")], [gt])
    lost = PoseSequence(tr.frame, tr.time_s, np.zeros(len(tr), bool), tr.R * np.nan, tr.t * np.nan, "x")
    with pytest.raises(DataError, match="nothing to fit"):
        fit_tracker_noise([lost], [gt])


def test_cli_pairs_by_name_and_writes_json(tmp_path, capsys):
    tr, gt = _pair(KNOWN, seed=6, duration_s=60.0)
    (tmp_path / "run").mkdir()
    write_pose_csv(tmp_path / "run" / "seq_a.pose.csv", tr)
    write_pose_csv(tmp_path / "cache" / "seq_a" / "seq_a.pose.csv", gt)
    out = tmp_path / "fit.json"
    assert main(["--tracked", str(tmp_path / "run"), "--truth", str(tmp_path / "cache"), "--out", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["noise"]["rot_jitter_deg"] == pytest.approx(0.3, rel=0.15) and d["n_sequences"] == 1
    assert d["provenance"]["truth_files"][0].endswith("seq_a.pose.csv") and "seq_a" in d["per_sequence"]
    assert "rotation:" in capsys.readouterr().out
    write_pose_csv(tmp_path / "run" / "seq_b.pose.csv", tr)  # no truth for seq_b -> one-line error, status 2
    assert main(["--tracked", str(tmp_path / "run"), "--truth", str(tmp_path / "cache"), "--out", str(out)]) == 2
    assert "seq_b" in capsys.readouterr().err


def test_presets():
    assert MotionConfig().noise == noise_preset("headfusion") == TrackerNoise()
    assert motion_config_from_dict({"noise": "assumed"}).noise.rot_jitter_deg == 0.25
    cfg = motion_config_from_dict({"noise": {"preset": "assumed", "lost_frames": [1, 3]}})
    assert cfg.noise.lost_frames == (1, 3) and cfg.noise.lost_per_min == 0.5
    with pytest.raises(ValueError, match="preset"):
        noise_preset("kinect")
    with pytest.raises(ValueError, match="bogus"):
        noise_preset("assumed", bogus=1)
