"""TSDF head reconstruction (thesis §3.5.2, eq. 3.10-3.13) and marching cubes."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.geometry import euler_to_rotation_matrix
from nodgaze.headpose.tsdf import TSDFConfig, TSDFVolume

W, H = 160, 120
K = np.array([[150.0, 0, 79.5], [0, 150.0, 59.5], [0, 0, 1]])


def sphere_depth(center_cam, radius):
    """Analytic depth image of a sphere (ray-sphere intersection)."""
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    d = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], -1)
    a = np.sum(d * d, -1)
    b = -2 * d @ center_cam
    c = center_cam @ center_cam - radius**2
    disc = b * b - 4 * a * c
    s = (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a)
    return np.where(disc > 0, s, 0.0).astype(np.float32)  # d has z = 1, so s is the depth


CFG = TSDFConfig(size_mm=(120.0, 120.0, 120.0), resolution=(48, 48, 48), origin_mm=(-60.0, -60.0, -60.0),
                 tau_mm=8.0, min_weight=5.0)


def test_sphere_surface_within_one_voxel():
    vol = TSDFVolume(CFG)
    radius, t = 40.0, np.array([0.0, 0.0, 400.0])
    center_head = np.zeros(3)
    views = [(yaw, pitch) for pitch in (-55, 0, 55) for yaw in range(-180, 180, 45)]
    for yaw, pitch in views:  # all around, so that every part of the surface is seen near-frontally
        R = euler_to_rotation_matrix(np.radians(yaw + pitch / 5), np.radians(pitch), 0.0)
        # the sphere centre sits at the head origin: camera sees it at t whatever R
        n = vol.fuse(sphere_depth(R @ center_head + t, radius), K, R, t)
        assert n > 0
    mesh = vol.mesh()
    assert mesh is not None and len(mesh.vertices) > 500
    r = np.linalg.norm(mesh.vertices - center_head, axis=1)
    voxel = CFG.size_mm[0] / CFG.resolution[0]
    assert np.abs(r - radius).max() < voxel
    assert abs(np.median(r) - radius) < 0.3 * voxel
    # outward normals
    assert np.median(np.sum(mesh.normals * mesh.vertices / r[:, None], 1)) > 0.95


def test_surface_points_are_the_marching_cubes_vertices():
    """The head model's samples (``surface_points``) are the marching-cubes vertex set of ``mesh`` (same
    edges, same interpolation), with outward normals from the TSDF gradient in mm; anisotropic voxels."""
    cfg = TSDFConfig(size_mm=(90.0, 120.0, 120.0), resolution=(36, 40, 48), origin_mm=(-45.0, -60.0, -60.0),
                     tau_mm=8.0, min_weight=5.0)
    vol = TSDFVolume(cfg)
    assert vol.surface_points() is None
    radius, t = 35.0, np.array([0.0, 0.0, 400.0])
    for pitch in (-55, 0, 55):
        for yaw in range(-180, 180, 45):
            R = euler_to_rotation_matrix(np.radians(yaw + pitch / 5), np.radians(pitch), 0.0)
            vol.fuse(sphere_depth(t, radius), K, R, t)
    mesh = vol.mesh()
    assert mesh is not None
    pts, nrm = vol.surface_points()
    assert len(pts) == len(mesh.vertices) > 500
    from scipy.spatial import cKDTree

    dist, idx = cKDTree(mesh.vertices).query(pts)
    assert dist.max() < 1e-4  # mm
    assert len(np.unique(idx)) == len(pts)
    r = np.linalg.norm(pts, axis=1)
    assert np.abs(r - radius).max() < max(vol.voxel)
    # outward unit normals, radial on a sphere
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-9)
    assert np.median(np.sum(nrm * pts / r[:, None], 1)) > 0.99
    # a higher weight threshold keeps a subset; reset forgets everything
    assert len(vol.surface_points(min_weight=9.0)[0]) < len(pts)
    vol.reset()
    assert vol.surface_points(min_weight=0.0) is None


def test_update_rule_eq_3_10_to_3_13():
    vol = TSDFVolume(CFG)
    R, t = np.diag([1.0, -1.0, -1.0]), np.array([0.0, 0.0, 400.0])
    # voxel on the optical axis at head z = z_h -> camera depth 400 - z_h
    k = 30
    z_h = vol.voxel_to_head(np.array([23.5, 23.5, k]))[2]
    z_cam = 400.0 - z_h
    i, j = 23, 23  # voxel centres at x = y = -1.25 mm: still the central pixels
    for plane in (z_cam + 4.0, z_cam - 2.0, z_cam - 20.0, z_cam + 30.0):
        vol.fuse(np.full((H, W), plane, np.float32), K, R, t)
    # tsdf = (plane - z)/tau: +0.5, -0.25, -2.5 (not fused: behind by more than tau), +3.75 -> 1 (truncated)
    assert vol.weight[i, j, k] == 3
    assert vol.tsdf[i, j, k] == pytest.approx((0.5 - 0.25 + 1.0) / 3, abs=0.02)
    # all-zero or NaN depth fuses nothing
    assert vol.fuse(np.zeros((H, W), np.float32), K, R, t) == 0
    assert vol.fuse(np.full((H, W), np.nan, np.float32), K, R, t) == 0
    assert vol.num_fused == 6 and vol.weight[i, j, k] == 3 and np.isfinite(vol.tsdf).all()


def test_mesh_needs_observations():
    vol = TSDFVolume(CFG)
    assert vol.mesh() is None
    R, t = np.diag([1.0, -1.0, -1.0]), np.array([0.0, 0.0, 400.0])
    for _ in range(3):  # fewer than min_weight observations
        vol.fuse(sphere_depth(t, 40.0), K, R, t)
    assert vol.mesh() is None
    assert vol.mesh(min_weight=2) is not None


def test_head_model_sampling_threshold_is_below_the_mesh_threshold():
    from nodgaze.core.errors import ConfigError

    # the tracker samples surfaces seen > sample_min_weight times; the mesh keeps the thesis's 25
    assert TSDFConfig().head_model_min_weight == 10.0 and TSDFConfig().min_weight == 25.0
    assert TSDFConfig(min_weight=5.0).head_model_min_weight == 5.0  # never stricter than the mesh's
    with pytest.raises(ConfigError, match="sample_min_weight"):
        TSDFConfig(sample_min_weight=-1.0)
    # a surface observed 7 times: in the head-model samples at threshold 6, not in the thesis mesh at 25
    vol = TSDFVolume(TSDFConfig(size_mm=(120.0, 120.0, 120.0), resolution=(48, 48, 48), origin_mm=(-60.0, -60.0, -60.0),
                                tau_mm=8.0, min_weight=25.0, sample_min_weight=6.0))
    depth = sphere_depth(np.array([0.0, 0.0, 400.0]), 40.0)
    for _ in range(7):
        vol.fuse(depth, K, np.eye(3), np.array([0.0, 0.0, 400.0]))
    assert vol.mesh() is None and vol.surface_points() is None
    pts = vol.surface_points(vol.cfg.head_model_min_weight)[0]
    assert len(pts) > 100 and np.abs(np.linalg.norm(pts, axis=1) - 40.0).max() < 3.0


def _fuse_reference(tsdf, weight, depth, vol, R, t, tau):
    """Eq. 3.10-3.13 over the whole volume in float64 numpy: the kernel's reference."""
    g = np.stack(np.meshgrid(*[a.astype(np.float64) for a in vol._axes], indexing="ij"), -1)
    X = g @ R.T + t
    z = X[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.floor(X[..., 0] / z * K[0, 0] + K[0, 2] + 0.5)
        v = np.floor(X[..., 1] / z * K[1, 1] + K[1, 2] + 0.5)
    ok = (z > 1) & (u >= 0) & (u < depth.shape[1]) & (v >= 0) & (v < depth.shape[0])
    d = np.where(ok, depth[np.clip(v, 0, depth.shape[0] - 1).astype(int), np.clip(u, 0, depth.shape[1] - 1).astype(int)], 0)
    sdf = (d - z) / tau
    ok &= (d > 0) & (sdf >= -1)
    w = weight + ok
    new = np.where(ok, tsdf + (np.minimum(sdf, 1) - tsdf) / np.where(ok, w, 1), tsdf)
    return new, w, ok


def test_fuse_kernel_matches_the_update_rule_everywhere():
    """The vectorised kernel (projection, gather and update in separate passes per voxel column) against a
    plain float64 evaluation of eq. 3.10-3.13 on every voxel of a sphere seen from three poses: the same
    voxels updated, the same weights, values within float32 rounding, and the negative-voxel box exact."""
    vol = TSDFVolume(CFG)
    ref_t, ref_w = vol.tsdf.astype(np.float64), vol.weight.astype(np.float64)
    t = np.array([3.0, -2.0, 380.0])
    for yaw, pitch in ((0, 0), (40, -20), (-70, 25)):
        R = euler_to_rotation_matrix(np.radians(yaw), np.radians(pitch), np.radians(5.0))
        depth = sphere_depth(t, 38.0)
        depth[::7, ::5] = np.nan  # holes
        ref_t, ref_w, ok = _fuse_reference(ref_t, ref_w, np.nan_to_num(depth), vol, R, t, CFG.tau_mm)
        n = vol.fuse(depth, K, R, t)
        assert n == int(ok.sum()) > 5000
    np.testing.assert_array_equal(vol.weight, ref_w)
    np.testing.assert_allclose(vol.tsdf, ref_t, atol=1e-5)
    neg = np.argwhere(vol.tsdf < 0)
    assert len(neg) > 100
    np.testing.assert_array_equal(vol._neg_box, [neg.min(0), neg.max(0)])


def test_surface_search_in_the_columns_negative_ranges_finds_what_the_box_scan_finds():
    """The surface search visits, per voxel column, only the k range where a crossing can start (the
    columns' ranges of negative voxels, kept by the fusion). Against the full scan of the negative box (every
    column's range set to the whole axis): the same points and normals in the same order, after each of
    several fusions of a sphere moving through the volume (voxels turning negative and back), at three
    observation thresholds; and every column's range holds its negative voxels."""
    vol = TSDFVolume(CFG)
    t = np.array([3.0, -2.0, 380.0])
    checked = 0
    for step, (yaw, pitch, dx) in enumerate(((0, 0, 0), (40, -20, 6), (-70, 25, -9), (10, 5, 14), (0, 0, -4),
                                              (25, 0, 0), (-15, 10, 3))):
        R = euler_to_rotation_matrix(np.radians(yaw), np.radians(pitch), np.radians(5.0))
        vol.fuse(sphere_depth(t + [dx, 0.0, 0.0], 38.0 - step), K, R, t)
        neg = vol.tsdf < 0
        cols = np.argwhere(neg.any(axis=2))
        for i, j in cols:
            ks = np.flatnonzero(neg[i, j])
            assert vol._neg_cols[0, i, j] <= ks[0] and ks[-1] <= vol._neg_cols[1, i, j]
        full = vol._neg_cols.copy()
        full[0], full[1] = 0, vol.res[2] - 1
        for mw in (0.5, 2.0, 4.0):
            got = vol.surface_points(mw)
            ref = _surface_with_columns(vol, mw, full)
            assert (got is None) == (ref is None)
            if got is not None:
                np.testing.assert_array_equal(got[0], ref[0])
                np.testing.assert_array_equal(got[1], ref[1])
                checked += len(got[0])
    assert checked > 5000
    # the ranges are a strict saving: fewer voxels than the box's columns
    box_k = vol._neg_box[1, 2] - vol._neg_box[0, 2] + 1
    has = vol._neg_cols[1] >= vol._neg_cols[0]
    assert np.mean((vol._neg_cols[1] - vol._neg_cols[0] + 1)[has]) < 0.8 * box_k


def _surface_with_columns(vol, mw, cols):
    from nodgaze.headpose.tsdf import _surface_kernel

    pts, nrm = _surface_kernel(vol.tsdf, vol.weight, float(mw), vol.voxel, vol.origin, vol._neg_box, cols)
    return None if len(pts) == 0 else (pts, nrm)
