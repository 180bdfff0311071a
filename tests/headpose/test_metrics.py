"""§3.6.3 metrics on hand-made errors (nodgaze.headpose.metrics)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.geometry import euler_to_rotation_matrix
from nodgaze.headpose import metrics as M
from nodgaze.headpose.types import Segment


def _R(ypr_deg):
    ypr = np.radians(np.asarray(ypr_deg, float))
    return euler_to_rotation_matrix(ypr[..., 0], ypr[..., 1], ypr[..., 2])


def test_euler_errors_and_wrap():
    gt = _R([[0, 0, 0], [170, 10, 0], [30, -20, 5]])
    est = _R([[3, -4, 1], [-175, 12, -2], [30, -20, 5]])
    e = M.euler_errors_deg(est, gt)
    assert e[0] == pytest.approx([3, 4, 1], abs=1e-6)
    assert e[1] == pytest.approx([15, 2, 2], abs=1e-6)  # 170 vs -175 wraps to 15
    assert e[2] == pytest.approx([0, 0, 0], abs=1e-6)
    assert np.isnan(M.euler_errors_deg(np.full((1, 3, 3), np.nan), gt[:1])).all()


def test_acc10_uses_l2_norm():
    err = np.array([[5, 5, 5], [6, 6, 6], [9.9, 0, 0], [10, 0, 0]])  # norms 8.66, 10.39, 9.9, 10
    assert M.acc10(err) == pytest.approx(0.5)
    assert np.isnan(M.acc10(np.zeros((0, 3))))


def test_headpose_metrics_lr_olr_smean():
    n = 20
    gt = _R(np.zeros((n, 3)))
    est_ypr = np.zeros((n, 3))
    est_ypr[:, 0] = 3.0  # 3 deg yaw error everywhere -> mean over 3 angles = 1
    est_ypr[10:15, 1] = 6.0  # speaking frames: + 6 deg pitch -> mean 3
    est = _R(est_ypr)
    tracked = np.ones(n, bool)
    tracked[[2, 3, 17]] = False
    est[~tracked] = np.nan
    segs = [Segment(0, 4, "occlusion"), Segment(6, 8, "occlusion"), Segment(10, 14, "speaking")]
    m = M.headpose_metrics(est, tracked, gt, segs)
    assert m["lost_ratio"] == pytest.approx(3 / 20)
    assert m["occlusion_lost_ratio"] == pytest.approx(0.5)  # 1 of 2 occlusion segments had a failure
    assert m["occlusion_lost_frame_ratio"] == pytest.approx(2 / 8)
    assert m["speaking_mean_error_deg"] == pytest.approx(3.0, abs=1e-6)
    assert m["yaw_error_deg"] == pytest.approx(3.0, abs=1e-6)
    expected = (12 * 1.0 + 5 * 3.0) / 17
    assert m["mean_error_deg"] == pytest.approx(expected, abs=1e-6)
    assert m["frames_evaluated"] == 17 and m["acc10"] == 1.0
    # over all frames a lost frame is a miss: 17 of 20 frames within 10°
    assert m["acc10_all_frames"] == pytest.approx(17 / 20)
    # frame-to-frame: the estimate's constant 3° yaw offset cancels; the 6° pitch step at 10 and 15 does not
    d = M.frame_to_frame_error_deg(est, tracked, gt)
    assert np.isnan(d[[1, 2, 3, 16, 17]]).all() and d[10] == pytest.approx(0.0, abs=1e-6)
    assert d[9] == pytest.approx(6.0, abs=0.05) and d[14] == pytest.approx(6.0, abs=0.05)
    assert m["frame_to_frame_error_deg"] == pytest.approx(np.nanmean(d))
    # no ground truth at all: nothing evaluated, no crash
    m2 = M.headpose_metrics(est, tracked, np.full((n, 3, 3), np.nan))
    assert m2["frames_with_gt"] == 0 and np.isnan(m2["mean_error_deg"])


def test_pose_bins_and_cdf():
    gt = _R([[5, 0, 0], [15, 0, 0], [0, -25, 0], [0, 0, 12]])
    pose = M.pose_indicator_deg(gt)
    assert pose == pytest.approx([5, 15, 25, 12], abs=1e-6)
    rows = M.error_per_pose_bin(np.array([1.0, 2.0, np.nan, 4.0]), pose, np.array([1, 1, 0, 1], bool))
    by = {r["lo_deg"]: r for r in rows}
    assert by[0.0]["mean_error_deg"] == 1.0
    assert by[10.0]["mean_error_deg"] == pytest.approx(3.0) and by[10.0]["frames"] == 2
    assert by[20.0]["lost_ratio"] == 1.0 and np.isnan(by[20.0]["mean_error_deg"])
    x, y = M.error_cdf(np.array([1.0, 2.0, 3.0, np.nan]), max_deg=4, step=1)
    assert list(y) == pytest.approx([0, 1 / 3, 2 / 3, 1, 1])


def test_paired_z_test():
    rng = np.random.default_rng(0)
    a = rng.normal(2.0, 1.0, 2000)
    b = a + 0.5 + rng.normal(0, 0.5, 2000)
    z = M.paired_z_test(a, b)
    assert z.n == 2000 and z.mean_diff == pytest.approx(-0.5, abs=0.05)
    assert z.z < -20 and z.p_value < 1e-10
    same = M.paired_z_test(a, a + rng.normal(0, 0.5, 2000))
    assert same.p_value > 0.01
    # hand check: d = [1, 2, 3] -> mean 2, sd 1, z = 2 / (1 / sqrt(3)) = 3.4641
    h = M.paired_z_test([2, 3, 4], [1, 1, 1])
    assert h.z == pytest.approx(2 * np.sqrt(3)) and h.p_value == pytest.approx(0.000532, abs=1e-5)
    nanp = M.paired_z_test([1.0, np.nan, 2.0], [0.5, 1.0, np.nan])
    assert nanp.n == 1 and np.isnan(nanp.z)
    with pytest.raises(ValueError):
        M.paired_z_test([1, 2], [1, 2, 3])


def test_landmark_and_translation_errors():
    pred = np.zeros((2, 3, 2))
    gt = np.zeros((2, 3, 2))
    gt[0, 0] = [3, 4]
    gt[1, 2] = np.nan
    mean, per = M.landmark_error_px(pred, gt)
    assert mean == pytest.approx(5 / 5) and per[0] == pytest.approx(2.5) and per[2] == 0
    R = _R(np.zeros((3, 3)))
    t_gt = np.array([[0, 0, 900.0], [10, 0, 900], [20, 0, 900]])
    offset_head = np.array([0, 0, 100.0])  # estimate = SFM origin, GT = a point 100 mm behind it
    t_est = t_gt - R @ offset_head
    assert M.translation_error_mm(R, t_est, t_gt) == pytest.approx([100, 100, 100])
    assert M.translation_error_mm(R, t_est, t_gt, align_first=True) == pytest.approx([0, 0, 0], abs=1e-9)
