"""Gaze as a nod feature (nod.gaze_features; docs/nod.md "Gaze as a nod feature")."""

import dataclasses

import numpy as np
import pytest

from nodgaze.posedata.pose_csv import PoseSequence, read_gaze_csv, write_gaze_csv
from nodgaze.geometry import rot_x
from nodgaze.nod.detector import NodDetector
from nodgaze.nod.features import GAZE_FEATURE_NAMES, FeatureSelector, PoseFeatures, feature_bank, gaze_stability
from nodgaze.synth.motion.conversation import MotionConfig, generate_conversation

FPS = 30.0


def _head_and_gaze(kind: str, n: int = 120):
    """A frontal head (camera 800 mm in front) making a 10-deg pitch nod (gaze kept on the camera) or a
    20-deg look-down whose gaze drops twice as far (head/gaze ratio 0.5)."""
    tt = np.arange(n)
    prof = np.zeros(n)
    a, b = 40, 80
    prof[a:b] = 0.5 * (1 - np.cos(2 * np.pi * (tt[a:b] - a) / (b - a)))
    if kind == "nod":
        head, gaze = -10.0 * prof, np.zeros(n)
    else:
        head = -20.0 * prof
        gaze = 2.0 * head
    flip = np.diag([1.0, -1.0, -1.0])  # head facing the camera (docs/conventions.md)
    R = flip @ rot_x(-np.radians(head))
    G = (flip @ rot_x(-np.radians(gaze)))[:, :, 2]
    t = np.tile([0.0, 0.0, 800.0], (n, 1))
    return R, t, G


def test_gaze_option_adds_columns_that_tell_a_nod_from_a_look_down():
    feats = {}
    for kind in ("nod", "lookdown"):
        R, t, G = _head_and_gaze(kind)
        plain = feature_bank(R, t)
        with_gaze = feature_bank(R, t, gaze=G)
        assert with_gaze.X.shape[1] == plain.X.shape[1] + len(GAZE_FEATURE_NAMES)
        np.testing.assert_array_equal(np.nan_to_num(with_gaze.X[:, :plain.X.shape[1]]), np.nan_to_num(plain.X))
        feats[kind] = with_gaze.X[60, -4:]  # the window centred on the gesture
    nod, down = feats["nod"], feats["lookdown"]
    # the nod's gaze stays on its point; the look-down's gaze moves (std, range) and twice the head's pitch (slope)
    assert nod[0] < 0.01 and nod[2] < 0.01 and abs(nod[3]) < 0.01
    assert down[0] > 5.0 and down[2] > 30.0 and 1.8 < down[3] < 2.05


def test_selector_and_detector_take_the_gaze_columns_only_when_asked():
    R, t, G = _head_and_gaze("nod")
    X = feature_bank(R, t, gaze=G).X
    off = FeatureSelector("relrot_axisdist", 15, gaze=False).fit(X).transform(X)
    on = FeatureSelector("relrot_axisdist", 15, gaze=True).fit(X).transform(X)
    assert on.shape[1] == off.shape[1] + 4
    assert list(FeatureSelector("relrot", 15, gaze=True).get_feature_names_out()[-4:]) == list(GAZE_FEATURE_NAMES)
    seq = PoseSequence(np.arange(len(R)), np.arange(len(R)) / FPS, np.ones(len(R), bool), R, t, "x")
    with pytest.raises(ValueError, match="carries no gaze"):
        PoseFeatures(gaze=True).bank(seq)
    seq.gaze = G
    assert PoseFeatures(gaze=True).bank(seq).X.shape[1] == X.shape[1]


def test_gaze_resampled_with_the_pose_and_interpolated_over_gaps():
    R, t, G = _head_and_gaze("lookdown", 90)
    G = G.copy()
    G[10:13] = np.nan  # a blink
    seq = PoseSequence(np.arange(90), np.arange(90) / 15.0, np.ones(90, bool), R, t, "x", G)
    b = PoseFeatures(gaze=True, fps=30.0).bank(seq)  # 15 fps sequence, 30 fps model: resampled
    assert b.rate_ratio == pytest.approx(0.5)
    assert np.isfinite(b.X[b.valid]).all() and b.valid.sum() > 40
    direct = gaze_stability(G, R, 7)
    assert np.isfinite(direct[20:70]).all()  # the blink is bridged


def test_gaze_csv_round_trip(tmp_path):
    g = np.array([[0.0, 0.0, -1.0], [np.nan] * 3, [0.6, 0.0, -0.8]])
    p = write_gaze_csv(tmp_path / "a.gaze.csv", [0, 1, 2], g)
    back = read_gaze_csv(p, np.array([0, 1, 2, 3]))
    np.testing.assert_allclose(back[[0, 2]], g[[0, 2]], atol=1e-6)
    assert np.isnan(back[[1, 3]]).all()


def test_generator_gaze_stays_on_its_point_through_nods():
    cfg = dataclasses.replace(MotionConfig(), gaze_noise_deg=0.0, gaze_missing_p=0.0, duration_s=60.0)
    c = generate_conversation(cfg, seed=2)
    pose = c.pose
    ok = pose.tracked
    head_p = np.degrees(np.arcsin(-np.where(ok[:, None], pose.R[:, :, 2], np.nan)[:, 1]))
    gaze_p = np.degrees(np.arcsin(-pose.gaze[:, 1]))
    ratios = []
    for g in c.gestures:
        if g.label == "nod" and g.strength == "obvious":
            s = slice(g.start_frame, g.end_frame + 1)
            if ok[s].all():
                ratios.append(np.ptp(gaze_p[s]) / np.ptp(head_p[s]))
    assert len(ratios) >= 3
    # the eyes counter-rotate: over a nod the gaze moves less than half the head (look-around and the
    # camera's view angle move it some); uncompensated it would move 1 / head_gaze_ratio >= 1.25 times the head
    assert np.median(ratios) < 0.6


def test_detector_with_gaze_fits_and_predicts():
    cfg = dataclasses.replace(MotionConfig(), duration_s=90.0)
    seqs = [generate_conversation(cfg, seed=k, person=f"p{k}") for k in range(3)]
    det = NodDetector(kernel="linear", gaze=True, cv=2, grid={"linear": {"C": [0.1]}})
    det.fit([c.pose for c in seqs[:2]], [c.gestures for c in seqs[:2]])
    assert det.classifier_[0].columns_.size == 3 * 16 + 2 + 4
    assert det.predict(seqs[2].pose).shape == (len(seqs[2].pose),)


def test_detection_in_blocks_equals_one_call_on_the_whole_sequence():
    """The analysis detects nods on 10-minute blocks (memory bounded); with the context margin the events
    are those of one call on the whole recording (the shipped CNN and its online twin)."""
    from nodgaze.nod.detector import detect_in_blocks
    from nodgaze.nod.model_io import load_model, shipped_model_path

    c = generate_conversation(dataclasses.replace(MotionConfig(), duration_s=300.0), seed=4)
    bundle = load_model(shipped_model_path(), bundle=True)
    for det in (bundle["detector"], bundle["online"]):
        whole = det.detect(c.pose)
        blocks = detect_in_blocks(det, c.pose, block_s=60.0, margin_s=20.0)
        assert len(whole) > 10
        assert [tuple(g) for g in blocks] == [tuple(g) for g in whole]
