"""IGT (nodgaze.headpose.igt, §3.6.2/§3.6.4): exact on clean data, a few degrees on the real BIWI frame."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.geometry import euler_to_rotation_matrix, relative_rotation_angle_deg
from nodgaze.headpose.igt import IGT_IBUG, igt_pose


def _scene(R, t, pts_head, K, H=480, W=640):
    """A depth image with small planar patches through the given head points (enough for look-ups)."""
    depth = np.zeros((H, W), np.float32)
    P = pts_head @ R.T + t
    uv = P[:, :2] / P[:, 2:] * [K[0, 0], K[1, 1]] + K[:2, 2]
    for (u, v), z in zip(uv, P[:, 2]):
        depth[int(round(v)) - 3:int(round(v)) + 4, int(round(u)) - 3:int(round(u)) + 4] = z
    return depth, uv


def test_recovers_pose_from_six_landmarks():
    K = np.array([[1000.0, 0, 319.5], [0, 1000, 239.5], [0, 0, 1]])  # long focal: patches far apart
    pts = np.array([[-45, 35, -35], [-19, 32, -30], [19, 32, -30], [45, 35, -35], [0, -2, 3], [0, 40, -17.0]])
    R = euler_to_rotation_matrix(np.radians(20), np.radians(-10), np.radians(5))
    t = np.array([15.0, -10, 800])
    depth, uv = _scene(R, t, pts, K)
    # exact pixel centres -> the depth look-up is exact up to rounding of the pixel position
    res = igt_pose(uv, depth, K, pts)
    assert res.num_points == 6 and relative_rotation_angle_deg(res.R, R) < 0.5
    # missing annotations (NaN) are skipped; fewer than 3 -> None
    uv2 = uv.copy()
    uv2[[0, 3]] = np.nan
    assert igt_pose(uv2, depth, K, pts).num_points == 4
    uv2[[1, 2, 4]] = np.nan
    assert igt_pose(uv2, depth, K, pts) is None
    # no depth -> None, never an exception
    assert igt_pose(uv, np.zeros_like(depth), K, pts) is None
    with pytest.raises(ValueError):
        igt_pose(uv[:5], depth, K, pts)


def test_igt_on_real_biwi_frame(shared_dir):
    """dlib's landmarks as the annotations, SFM mean shape as the person's model: a few degrees (§3.6.4)."""
    from nodgaze.headpose.facemodel import load_face_model
    from nodgaze.headpose.init import DlibLandmarkDetector
    from nodgaze.headpose.io.biwi import read_biwi_frame

    frame, gt_R, _ = read_biwi_frame(shared_dir / "fixtures" / "biwi" / "hpdb" / "01", 3)
    lm = DlibLandmarkDetector().detect(frame)
    assert lm is not None and np.allclose(lm[30], [341, 272], atol=3)
    fm = load_face_model(shared_dir)
    res = igt_pose(lm[IGT_IBUG], frame.depth, frame.K, fm.landmarks_68(fm.mean)[IGT_IBUG])
    assert res.num_points == 6
    assert relative_rotation_angle_deg(res.R, gt_R) < 5.0
