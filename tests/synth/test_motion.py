"""The synthetic conversation-motion generator."""

from __future__ import annotations

import numpy as np

from nodgaze.posedata.pose_csv import read_gestures_csv, read_pose_csv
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
    # each person: pose, gestures and the gaze track (nod.gaze_features; docs/nod.md)
    assert sorted(p.name for p in f.glob("*.csv")) == ["manifest.csv", "p00.gaze.csv", "p00.gestures.csv",
                                                     "p00.pose.csv", "p01.gaze.csv", "p01.gestures.csv",
                                                     "p01.pose.csv"]
    assert len(read_pose_csv(f / "p00.pose.csv")) == 900
    read_gestures_csv(f / "p01.gestures.csv")
    # the one cache (nodgaze.core.cache): a manifest, verified on reuse; a damaged file rebuilds the entry
    import json

    man = json.loads((f / "manifest.json").read_text())
    assert man["kind"] == "nod_synthetic" and {"p00.pose.csv", "generator.json"} <= {o["path"] for o in man["outputs"]}
    good = (f / "p00.pose.csv").read_text()
    (f / "p00.pose.csv").write_text(good[: len(good) // 2])
    assert cached_dataset(tmp_path, 2, cfg, seed=0) == f and (f / "p00.pose.csv").read_text() == good
    assert cached_dataset(tmp_path, 2, cfg, seed=1) != f
    try:
        motion_config_from_dict({"bogus": 1})
    except ValueError as e:
        assert "bogus" in str(e)
    else:
        raise AssertionError("unknown parameter accepted")


# -- widened generator and named settings (issue: a nod detector that carries over) -------------------

def _quiet(**kw):
    """A setting's config without tracker noise, so the clean motion can be read back from the poses."""
    from nodgaze.synth.motion.settings import setting_config

    params = {"noise": {"rot_jitter_deg": 0.0, "trans_jitter_mm": 0.0, "rot_drift_deg": 0.0,
                        "trans_drift_mm": 0.0, "lost_per_min": 0.0}, **kw.pop("params", {})}
    return setting_config(kw.pop("setting", "conversation"), duration_s=kw.pop("duration_s", 120.0), params=params)


def _nod_pitch(seq, g):
    """Relative pitch (deg) over a nod, from the frame before it."""
    R = seq.pose.R[g.start_frame - 1:g.end_frame + 1]
    rel = np.einsum("ji,njk->nik", R[0], R)
    return np.degrees(np.arcsin(np.clip(rel[:, 1, 2], -1, 1)))  # about the head x axis, + = face up


def test_classic_setting_is_the_embedded_benchmark_generator():
    from nodgaze.synth.motion.settings import setting_config

    a = generate_conversation(setting_config("classic", duration_s=60.0), seed=3)
    b = generate_conversation(MotionConfig(duration_s=60.0), seed=3)
    np.testing.assert_array_equal(a.pose.R, b.pose.R)
    assert a.gestures == b.gestures


def test_settings_cover_frequency_amplitude_and_cycle_ranges():
    durs = {}
    for name in ("fast_small", "slow_large"):
        seqs = [generate_conversation(_quiet(setting=name, params={"multi_nod_p": 0.0, "ack_p": 0.0}), seed=s)
                for s in range(3)]
        nods = [(q, g) for q in seqs for g in q.gestures if g.label == "nod"]
        assert len(nods) >= 10
        durs[name] = np.array([(g.end_frame - g.start_frame + 1) / 30.0 for _, g in nods])
        amps = np.array([np.ptp(_nod_pitch(q, g)) for q, g in nods])
        if name == "fast_small":  # single nods at 2.5-4 Hz last 0.25-0.4 s; 2-8 deg
            assert durs[name].max() <= 0.45 and amps.max() <= 8.5
        else:                     # 1.5-2 Hz: 0.5-0.67 s; obvious ones up to 20 deg
            assert durs[name].min() >= 0.45 and amps.max() >= 10.0
    multi = generate_conversation(_quiet(params={"multi_nod_p": 1.0, "multi_nod_cycles": (5, 5), "nod_hz": (2.0, 2.0)}), 1)
    lens = [(g.end_frame - g.start_frame + 1) / 30.0 for g in multi.gestures if g.label == "nod"]
    np.testing.assert_allclose(lens, 2.5, atol=0.05)  # 5 cycles at 2 Hz


def test_up_first_nods_and_acknowledgement_dips():
    still = {"ack_p": 0.0, "nod_in_turn_p": 0.0, "jitter_deg": 0.0}  # no speech motion on top
    up = generate_conversation(_quiet(params={"up_first_p": 1.0, **still}), 2)
    down = generate_conversation(_quiet(params={"up_first_p": 0.0, **still}), 2)
    first = lambda q: [np.sign(_nod_pitch(q, g)[np.argmax(np.abs(_nod_pitch(q, g)) > 1.0)])  # noqa: E731
                       for g in q.gestures if g.label == "nod"]
    assert set(first(up)) == {1.0} and set(first(down)) == {-1.0}
    ack = generate_conversation(_quiet(params={**still, "ack_p": 1.0, "multi_nod_p": 0.0, "up_first_p": 0.0}), 4)
    for g in [g for g in ack.gestures if g.label == "nod"][:5]:
        p = _nod_pitch(ack, g)
        low = np.flatnonzero(p <= 0.9 * p.min())
        assert p.min() < -1.0 and low[0] < len(p) - low[-1]  # a dip: fast down, (hold,) slower return


def test_side_views_turns_and_frame_rates():
    side = [generate_conversation(_quiet(setting="side_view"), seed=s).viewpoint_deg[0] for s in range(8)]
    assert all(45 <= abs(v) <= 75 for v in side) and min(side) < 0 < max(side)
    busy = generate_conversation(_quiet(setting="busy"), 0)
    yaw = np.degrees(np.arctan2(busy.pose.R[:, 0, 2], busy.pose.R[:, 2, 2]))
    assert np.ptp(yaw) > 30  # turns to a second person
    for name, fps in (("fps15", 15.0), ("fps60", 60.0)):
        q = generate_conversation(_quiet(setting=name, duration_s=30.0), 0)
        np.testing.assert_allclose(np.diff(q.pose.time_s), 1 / fps)
        assert len(q.pose) == int(30 * fps)


def test_unknown_setting_or_parameter_is_refused():
    import pytest

    from nodgaze.synth.motion.settings import setting_config

    with pytest.raises(ValueError, match="unknown generator setting"):
        setting_config("kinect")
    with pytest.raises(ValueError, match="nod_rte"):
        setting_config("conversation", params={"nod_rte": (1.0, 1.0)})


def test_short_sequences_keep_plausible_angles():
    """A sequence shorter than the slow look-around's period (0.1-0.15 Hz) has no slow component to draw;
    the low-passed noise was divided by its ~0 std and gave head rolls of 100+ degrees (found by analyze.py)."""
    for seed in range(4):
        s = generate_conversation(MotionConfig(duration_s=6.0, noise=QUIET), seed=seed)
        tr = s.pose.tracked
        euler = np.degrees(rotation_matrix_to_euler(s.pose.R[tr]))
        assert np.abs(euler).max() < 80.0, (seed, np.abs(euler).max(axis=0))
