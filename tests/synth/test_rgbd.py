"""Synthetic RGB-D head sequences (nodgaze.synth.rgbd): determinism, ground-truth consistency, sensor model."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from nodgaze.geometry import rotation_matrix_to_euler
from nodgaze.synth.rgbd import RGBDSynthConfig, generate_sequence, make_trajectory
from nodgaze.synth.rgbd.generator import ensure_synthetic_sequences
from nodgaze.synth.rgbd.render import kinect_depth

SMALL = RGBDSynthConfig(frames=24, width=200, height=150)


@pytest.fixture(scope="module")
def small_seq(tmp_path_factory, shared_dir) -> Path:
    return generate_sequence(tmp_path_factory.mktemp("syn") / "00_speech", "speech", SMALL, shared_dir, seq_seed=7)


def _digest(d: Path) -> str:
    h = hashlib.sha1()
    for p in sorted(d.rglob("*")):
        if p.is_file() and p.name != "meta.json":
            h.update(p.name.encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def test_deterministic_from_seed(small_seq, tmp_path, shared_dir):
    again = generate_sequence(tmp_path / "00_speech", "speech", SMALL, shared_dir, seq_seed=7)
    assert _digest(again) == _digest(small_seq)
    other = generate_sequence(tmp_path / "x" / "00_speech", "speech", SMALL, shared_dir, seq_seed=8)
    assert _digest(other) != _digest(small_seq)


def test_folder_reads_back_with_consistent_ground_truth(small_seq):
    from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder

    seq = read_rgbd_folder(small_seq)
    assert len(seq) == SMALL.frames and seq.gt_R.shape == (SMALL.frames, 3, 3)
    labels = {s.label for s in seq.segments}
    assert {"occlusion", "speaking"} <= labels
    lm3 = np.load(small_seq / "landmarks_3d_head.npy")
    speaking = seq.in_segment("speaking")
    checked = 0
    for i in range(len(seq)):
        f = seq.frames[i]
        assert f.rgb.shape == (150, 200, 3) and f.depth.shape == (150, 200)
        assert f.landmarks_2d.shape == (68, 2)
        if speaking[i]:
            continue  # the jaw and blendshapes move the mouth landmarks away from the neutral ones
        P = lm3 @ seq.gt_R[i].T + seq.gt_t[i]
        uv = P[:, :2] / P[:, 2:] * [f.K[0, 0], f.K[1, 1]] + f.K[:2, 2]
        ok = np.isfinite(f.landmarks_2d).all(1)
        assert np.allclose(uv[ok], f.landmarks_2d[ok], atol=1e-3)
        checked += 1
    assert checked >= 5


def test_occlusion_hides_face_and_landmarks(small_seq):
    from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder

    seq = read_rgbd_folder(small_seq)
    occ = [s for s in seq.segments if s.label == "occlusion"][0]
    mid = (occ.start + occ.end) // 2
    f = seq.frames[mid]
    lm3 = np.load(small_seq / "landmarks_3d_head.npy")
    nose = lm3[30] @ seq.gt_R[mid].T + seq.gt_t[mid]
    u, v = (nose[:2] / nose[2] * [f.K[0, 0], f.K[1, 1]] + f.K[:2, 2]).round().astype(int)
    win = f.depth[v - 2:v + 3, u - 2:u + 3]
    assert np.median(win[win > 0]) < nose[2] - 30  # the hand is in front of the nose
    assert np.isnan(f.landmarks_2d[30]).all()  # and the nose-tip landmark is hidden
    # frontal start: every inner landmark (iBUG 18-68) is visible; the fixed contour vertices (1-17) sit on
    # the face mesh's rim, partly inside the skull volume, so some of them are hidden
    assert np.isfinite(seq.frames[0].landmarks_2d[17:]).all()


def test_trajectories_reach_back_views_and_fast_motion():
    rng = np.random.default_rng(0)
    tr = make_trajectory("profile_back", 300, 30.0, rng)
    yaw = np.degrees(rotation_matrix_to_euler(tr.R)[:, 0])
    assert np.max(np.abs(yaw)) > 150 and yaw.max() > 80 and yaw.min() < -80
    assert np.allclose(np.degrees(rotation_matrix_to_euler(tr.R[:20])), 0, atol=1e-6)  # frontal start
    fast = make_trajectory("fast", 300, 30.0, np.random.default_rng(0))
    from nodgaze.geometry import relative_rotation_angle_deg

    speed = relative_rotation_angle_deg(fast.R[1:], fast.R[:-1]) * 30.0
    assert speed.max() > 150  # deg/s
    assert any(s[2] == "occlusion" for s in fast.segments) and any(s[2] == "speaking" for s in fast.segments)


def test_kinect_noise_grows_with_z_squared_and_makes_holes():
    rng = np.random.default_rng(0)
    H, W = 120, 160
    rays = np.dstack([np.zeros((H, W)), np.zeros((H, W)), np.ones((H, W))]).astype(np.float32)
    normal = np.dstack([np.zeros((H, W)), np.zeros((H, W)), -np.ones((H, W))]).astype(np.float32)
    stds = []
    for z in (1000.0, 2000.0):
        d = kinect_depth(np.full((H, W), z, np.float32), normal, rays, rng, hole_scale=0.0)
        assert np.all(d > 0) and np.all(d == np.round(d))
        stds.append(d.std())
    assert 2.5 < stds[1] / stds[0] < 6.0  # ~4x (z^2), blurred by the disparity quantisation
    step = np.diff(np.unique(kinect_depth(np.full((H, W), 800.0, np.float32), normal, rays, rng, hole_scale=0)))
    assert np.median(step) == pytest.approx(2.0, abs=1.0)  # the 2 mm steps of the real BIWI frame at 0.8 m
    edge = np.full((H, W), 1000.0, np.float32)
    edge[:, W // 2:] = 2000.0
    d = kinect_depth(edge, normal, rays, rng)
    assert (d[:, W // 2 - 2:W // 2 + 2] == 0).mean() > 0.5  # holes at the depth discontinuity
    far = kinect_depth(np.full((H, W), 5000.0, np.float32), normal, rays, rng)
    assert not far.any()  # out of range


def test_cache_reuses_sequences(tmp_path, shared_dir):
    cfg = RGBDSynthConfig(frames=6, width=80, height=60, scripts=("fast",))
    a = ensure_synthetic_sequences(tmp_path, shared_dir, cfg)
    stamp = (a[0] / "depth" / "000000.png").stat().st_mtime_ns
    b = ensure_synthetic_sequences(tmp_path, shared_dir, cfg)
    assert a == b and (b[0] / "depth" / "000000.png").stat().st_mtime_ns == stamp
    assert a[0].parent.parent.name == "rgbd_synthetic"


def test_dlib_finds_the_synthetic_frontal_face(tmp_path, shared_dir):
    import dlib

    cfg = RGBDSynthConfig(frames=30)  # long enough that the hand stays out of the frontal start
    d = generate_sequence(tmp_path / "00_speech", "speech", cfg, shared_dir, seq_seed=0)
    import cv2

    rgb = np.ascontiguousarray(cv2.imread(str(d / "rgb" / "000000.png"))[:, :, ::-1])
    boxes = dlib.get_frontal_face_detector()(rgb, 1)
    assert len(boxes) == 1
    lm = np.load(d / "landmarks_2d.npy")[0]
    b = boxes[0]
    assert b.left() <= lm[30, 0] <= b.right() and b.top() <= lm[30, 1] <= b.bottom()
