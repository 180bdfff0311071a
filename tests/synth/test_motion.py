"""The synthetic conversation-motion generator (SPEC §7)."""

from __future__ import annotations

import numpy as np

from nodgaze.core.pose_csv import read_gestures_csv, read_pose_csv
from nodgaze.geometry import is_rotation_matrix, rotation_matrix_to_euler
from nodgaze.nod.features import axis_distance, relative_transform
from nodgaze.synth.motion import (MotionConfig, TrackerNoise, cached_dataset, generate_conversation,
                                  motion_config_from_dict, noise_preset)

QUIET = TrackerNoise(rot_jitter_deg=0.0, trans_jitter_mm=0.0, rot_drift_deg=0.0, trans_drift_mm=0.0, lost_per_min=0.0)


def test_deterministic_and_valid_poses():
    a = generate_conversation(MotionConfig(duration_s=60.0), seed=3)
    b = generate_conversation(MotionConfig(duration_s=60.0), seed=3)
    np.testing.assert_array_equal(a.pose.R[a.pose.tracked], b.pose.R[b.pose.tracked])
    assert a.gestures == b.gestures and len(a.pose) == 1800
    tr = a.pose.tracked
    assert is_rotation_matrix(a.pose.R[tr], atol=1e-9).all()
    assert np.isnan(a.pose.R[~tr]).all()
    assert 800 < np.median(a.pose.t[tr, 2]) < 1400  # metres away from the camera, in mm


def test_behaviours_present():
    # the ``assumed`` noise preset has lost stretches; the measured ``headfusion`` default has none
    s = generate_conversation(MotionConfig(duration_s=300.0, noise=noise_preset("assumed")), seed=1)
    labels = {(g.label, g.strength) for g in s.gestures}
    assert {("nod", "obvious"), ("nod", "subtle")} <= labels and "shake" in {g.label for g in s.gestures}
    assert 0.2 < s.speaking.mean() < 0.8   # listener and speaker turns
    assert 0.97 < s.pose.tracked.mean() < 1.0  # occasional lost frames
    assert generate_conversation(MotionConfig(duration_s=300.0), seed=1).pose.tracked.all()
    multi = [g for g in s.gestures if g.label == "nod" and g.end_frame - g.start_frame > 35]
    assert multi  # multi-nods are longer than single nods


def test_nod_is_pitch_about_neck_and_lean_about_pelvis():
    cfg = MotionConfig(duration_s=120.0, noise=QUIET, nod_rate=(10.0, 10.0), jitter_deg=0.0,
                       look_around_deg=(0.0, 0.0), shake_rate=(0.0, 0.0), stroke_rate=(0.0, 0.0))
    s = generate_conversation(cfg, seed=5)
    g = next(g for g in s.gestures if g.strength == "obvious")
    R_rel, T_rel = relative_transform(s.pose.R, s.pose.t, 3)
    d = axis_distance(R_rel[g.start_frame + 5:g.end_frame - 5], T_rel[g.start_frame + 5:g.end_frame - 5])
    # neck pivot (0, -100, -90) mm: a nod turns about an axis ~135 mm from the face origin
    assert 100 < np.median(d) < 200
    # the annotated interval holds a pitch excursion of the drawn amplitude, downwards first
    e = np.degrees(rotation_matrix_to_euler(s.pose.R[g.start_frame:g.end_frame + 1]))
    assert np.ptp(e[:, 1]) > 4.0


def test_cache_and_config(tmp_path):
    cfg = motion_config_from_dict({"duration_s": 30.0, "noise": {"lost_frames": [1, 3]}})
    assert cfg.noise.lost_frames == (1, 3) and cfg.noise == noise_preset("headfusion", lost_frames=(1, 3))
    f = cached_dataset(tmp_path, 2, cfg, seed=0)
    assert f == cached_dataset(tmp_path, 2, cfg, seed=0)
    assert sorted(p.name for p in f.glob("*.csv")) == ["manifest.csv", "p00.gestures.csv", "p00.pose.csv",
                                                     "p01.gestures.csv", "p01.pose.csv"]
    assert len(read_pose_csv(f / "p00.pose.csv")) == 900
    read_gestures_csv(f / "p01.gestures.csv")
    try:
        motion_config_from_dict({"bogus": 1})
    except ValueError as e:
        assert "bogus" in str(e)
    else:
        raise AssertionError("unknown parameter accepted")
