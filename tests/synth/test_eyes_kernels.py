"""The compiled renderer backend (nodgaze.synth.eyeimages.kernels) against the Open3D reference path
(docs/eyes.md, "Speed"): the hand-written rasteriser gives the ray-casting hits, the shadow test gives
Open3D's occlusions, and the images agree with the previous renderer's."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.eyes.eyeball import FOCAL_PX
from nodgaze.synth.eyeimages import EyeRenderer
from nodgaze.synth.eyeimages import kernels
from nodgaze.synth.eyeimages.sampling import plan_samples


@pytest.fixture(scope="module")
def batch(shared_dir):
    r = EyeRenderer(shared_dir)
    plan = plan_samples("synthetic", 24, 1, 24, (40.0, 45.0), (25.0, 35.0), 4, None, (0.05, 0.1), r.assets)
    params = plan["params"]
    geoms = r.geometries(params)
    boxes = [r.crop_box(g.full_landmarks_2d, p.crop_jitter) for p, g in zip(params, geoms)]
    return r, params, geoms, boxes


def test_batched_geometry_is_the_per_sample_geometry(batch):
    r, params, geoms, _ = batch
    for p, g in zip(params[:6], geoms[:6]):
        one = r.geometry(p)
        np.testing.assert_allclose(g.fine, one.fine, atol=1e-9)
        np.testing.assert_allclose(g.full_landmarks_2d, one.full_landmarks_2d, atol=1e-9)
        np.testing.assert_allclose(g.landmarks_3d, one.landmarks_3d, atol=1e-9)
        np.testing.assert_allclose(g.optical_axis, one.optical_axis, atol=1e-12)


def test_raster_gives_the_ray_casting_hits(batch):
    """raster_skin's triangle, barycentrics and distance = Open3D's cast_rays through the same points."""
    import open3d as o3d

    r, params, geoms, boxes = batch
    k_n, h, w, s = 6, r.height, r.width, 2
    c = r._compiled_context(params[:k_n], geoms[:k_n], boxes[:k_n])
    tri = np.empty((k_n, h * s, w * s), np.int32)
    bary = np.empty((k_n, h * s, w * s, 2))
    z = np.empty((k_n, h * s, w * s))
    kernels.raster_skin(c["fine"], c["R_ca"], c["t"], c["box"], c["keep"], np.ones((k_n, h, w), bool), r.tris_i64,
                        FOCAL_PX, r.K[0, 2], r.K[1, 2], h, w, s, tri, bary, z)
    agree, n_hit = 0, 0
    for k in range(k_n):
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(o3d.core.Tensor.from_numpy(c["fine"][k].astype(np.float32)),
                            o3d.core.Tensor.from_numpy(r.tris_u32[c["keep"][k]]))
        kept = np.nonzero(c["keep"][k])[0]
        jj, ii = np.meshgrid((np.arange(w * s) + 0.5) / s, (np.arange(h * s) + 0.5) / s)
        box = c["box"][k]
        d = np.stack([(box[0] + jj * box[2] / w - r.K[0, 2]) / FOCAL_PX,
                      (box[1] + ii * box[3] / h - r.K[1, 2]) / FOCAL_PX, np.ones_like(jj)], -1).reshape(-1, 3)
        norm = np.linalg.norm(d, axis=1)
        d_asset = (d / norm[:, None]) @ c["R_ca"][k]
        rays = np.concatenate([np.broadcast_to(c["cam"][k], d_asset.shape), d_asset], 1).astype(np.float32)
        hit = scene.cast_rays(o3d.core.Tensor.from_numpy(rays))
        t_ref = hit["t_hit"].numpy()
        ids = hit["primitive_ids"].numpy()
        ref_tri = np.where(np.isfinite(t_ref), kept[np.minimum(ids, len(kept) - 1)], -1)
        ours = tri[k].ravel()
        assert np.mean(ours == ref_tri) > 0.998
        same = (ours == ref_tri) & (ours >= 0)
        np.testing.assert_allclose(z[k].ravel()[same] * norm[same], t_ref[same], rtol=1e-5)
        np.testing.assert_allclose(bary[k].reshape(-1, 2)[same], hit["primitive_uvs"].numpy()[same], atol=2e-3)
        agree += same.sum()
        n_hit += (ref_tri >= 0).sum()
    assert agree / n_hit > 0.998 and n_hit > 0.8 * k_n * h * w * s * s


def test_shadow_test_gives_open3d_occlusions(batch):
    """The light-view grid test of kernels._shadows = Open3D's test_occlusions (0 < t < 4 mm)."""
    import open3d as o3d

    r, params, geoms, boxes = batch
    c = r._compiled_context(params[:4], geoms[:4], boxes[:4])
    rng = np.random.default_rng(0)
    for k in range(4):
        verts = c["fine"][k]
        l = c["l_dir"][k]
        # points near the skin, up to 3 mm behind it as seen from the light: many are shadowed, many not
        q = verts[rng.integers(0, len(verts), 4000)] - l * rng.uniform(-1.0, 3.0, (4000, 1)) \
            + rng.normal(0.0, 0.3, (4000, 3))
        occ = np.zeros(len(q), bool)
        kernels._shadows(verts, r.tris_i64, c["keep"][k], l, q, np.arange(len(q)), len(q), 4.0, occ)
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(o3d.core.Tensor.from_numpy(verts.astype(np.float32)),
                            o3d.core.Tensor.from_numpy(r.tris_u32[c["keep"][k]]))
        rays = np.concatenate([q, np.broadcast_to(l, q.shape)], 1).astype(np.float32)
        ref = scene.test_occlusions(o3d.core.Tensor.from_numpy(rays), tfar=4.0).numpy()
        assert 400 < ref.sum() < 3600  # both outcomes are tested
        assert np.mean(occ == ref) > 0.997


@pytest.mark.parametrize("antialias", ["adaptive", "uniform"])
def test_compiled_images_match_the_open3d_renderer(shared_dir, batch, antialias):
    """Same distribution as the previous renderer: 0.005 grey levels apart on average (measured), a few
    pixels on silhouettes differ (a different triangle or shadow decision at a sub-pixel boundary)."""
    _, params, geoms, boxes = batch
    imgs = {}
    for backend in ("compiled", "open3d"):
        r = EyeRenderer(shared_dir, antialias=antialias, backend=backend)
        imgs[backend] = r.render_batch(params, geoms, boxes) * 255.0
    d = np.abs(imgs["compiled"] - imgs["open3d"])
    assert d.mean() < 0.05
    assert np.mean(d > 5.0) < 5e-4
    assert abs(imgs["compiled"].mean() - imgs["open3d"].mean()) < 0.02
