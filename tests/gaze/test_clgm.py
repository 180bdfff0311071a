"""The CLGM artefact (thesis §5.5, §5.6.3) and its geometric decoder (eq. 5.4-5.5)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from nodgaze.core.errors import ConfigError
from nodgaze.gaze.clgm import CLGM, build_clgm, fit_linear_maps, load_or_build
from nodgaze.gaze.decoder import GeometricDecoder, head_rotation
from nodgaze.geometry.torch import pitchyaw_to_vector, vector_to_pitchyaw

SMALL = dict(num_samples=300, gaze_range_deg=(30.0, 40.0), seed=3)


@pytest.fixture(scope="module")
def clgm(tmp_path_factory) -> CLGM:
    return load_or_build(cache_dir=tmp_path_factory.mktemp("cache"), **SMALL)


def test_pca_is_of_the_landmark_gaze_vectors(clgm):
    M = clgm.data
    assert M.shape == (300, 36) and clgm.bases.shape == (36, 36)
    np.testing.assert_allclose(clgm.mean, M.mean(0), atol=1e-9)
    np.testing.assert_allclose(clgm.bases @ clgm.bases.T, np.eye(36), atol=1e-8)
    # the gaze part spans the build range (frontal: eye-in-head = camera frame), radians
    g = np.rad2deg(M[:, -2:])
    assert 20 < np.abs(g[:, 0]).max() <= 30.001 and 30 < np.abs(g[:, 1]).max() <= 40.001
    # aligned on the eyeball centre: the iris centre (landmark 17) sits within a few mm of it
    assert np.abs(M[:, 16]).mean() < 6 and np.abs(M[:, 33]).mean() < 6
    # all components: projection then reconstruction is exact
    np.testing.assert_allclose(clgm.shape(clgm.project(M[:5])), M[:5], atol=1e-8)
    # most variance in few modes (landmarks and gaze correlate, §5.3)
    assert clgm.meta["explained_variance_ratio_10"] > 0.9


def test_mean_at_identity_pose_decodes_to_the_mean_shape(clgm):
    dec = GeometricDecoder(clgm).double()
    lm, g = dec(torch.zeros(1, 36, dtype=torch.float64), torch.ones(1, dtype=torch.float64),
                torch.zeros(1, 2, dtype=torch.float64), torch.zeros(1, 2, dtype=torch.float64))
    np.testing.assert_allclose(lm[0, :, 0].numpy(), clgm.mean[17:34], atol=1e-5)
    np.testing.assert_allclose(lm[0, :, 1].numpy(), clgm.mean[:17], atol=1e-5)
    np.testing.assert_allclose(g[0].numpy(), clgm.mean[34:], atol=1e-6)


def test_gaze_is_invariant_to_scale_and_translation(clgm):
    dec = GeometricDecoder(clgm)
    gen = torch.Generator().manual_seed(0)
    alpha = torch.randn(8, 36, generator=gen)
    head = (torch.rand(8, 2, generator=gen) - 0.5) * 0.8
    lm1, g1 = dec(alpha, torch.full((8,), 1.2), torch.zeros(8, 2), head)
    lm2, g2 = dec(alpha, torch.full((8,), 3.5), torch.full((8, 2), 17.0), head)
    torch.testing.assert_close(g1, g2)
    assert (lm1 - lm2).abs().max() > 1.0  # the landmarks do move with s and t
    # and a scale/translation change is exactly s, t on the landmarks
    torch.testing.assert_close(lm2, (lm1 - 0.0) * (3.5 / 1.2) + 17.0, atol=1e-4, rtol=1e-4)


def test_decoder_gradcheck(clgm):
    dec = GeometricDecoder(clgm).double()
    gen = torch.Generator().manual_seed(1)
    args = (torch.randn(3, 36, generator=gen, dtype=torch.float64) * 0.5,
            torch.rand(3, generator=gen, dtype=torch.float64) + 1.0,
            torch.randn(3, 2, generator=gen, dtype=torch.float64),
            (torch.rand(3, 2, generator=gen, dtype=torch.float64) - 0.5) * 0.6)
    args = tuple(a.requires_grad_() for a in args)
    assert torch.autograd.gradcheck(lambda *a: torch.cat([o.flatten(1) for o in dec(*a)], 1), args)


def test_head_rotation_matches_the_renderer():
    """Eq. 5.5 with the project conventions: R(h) applied to the eye-in-head gaze gives the renderer's label."""
    from nodgaze.synth.eyeimages import render_samples

    s = render_samples(num_samples=64, domain="synthetic", head_range_deg=(25.0, 35.0), images=False, cache=False,
                       num_workers=1, seed=5)
    head = torch.as_tensor(s.samples.head, dtype=torch.float64)
    eye = torch.as_tensor(s.arrays["eye_pitchyaw"], dtype=torch.float64)
    g = vector_to_pitchyaw((head_rotation(head) @ pitchyaw_to_vector(eye)[..., None])[..., 0])
    np.testing.assert_allclose(g.numpy(), s.samples.gaze, atol=2e-4)
    assert np.abs(s.samples.head).max() > np.deg2rad(15)  # the test does exercise head rotations


def test_frontal_landmarks_decode_to_the_virtual_image(clgm):
    """Eq. 5.4 at frontal pose: alpha of a build sample, s = f / d, t = image centre -> its 640x480 landmarks."""
    from nodgaze.eyes.eyeball import CAMERA_DISTANCE_MM, FOCAL_PX
    from nodgaze.synth.eyeimages import render_samples

    s = render_samples(num_samples=300, domain="synthetic", gaze_range_deg=(30.0, 40.0), head_range_deg=(0.0, 0.0),
                       seed=3, images=False, cache=False, num_workers=1)
    full = s.arrays["full_landmarks55"][:4]
    truth = np.concatenate([full[:, :16], s.arrays["full_landmarks55"][:4, 23:].mean(1, keepdims=True)], 1)
    dec = GeometricDecoder(clgm).double()
    alpha = torch.as_tensor(clgm.project(clgm.data[:4]))
    lm, g = dec(alpha, torch.full((4,), FOCAL_PX / CAMERA_DISTANCE_MM, dtype=torch.float64),
                torch.tensor([[320.0, 240.0]] * 4, dtype=torch.float64), torch.zeros(4, 2, dtype=torch.float64))
    np.testing.assert_allclose(lm.numpy(), truth, atol=1e-3)
    np.testing.assert_allclose(g.numpy(), s.samples.gaze[:4], atol=1e-6)


def test_artefact_cache_and_mismatch(tmp_path, clgm):
    a = load_or_build(cache_dir=tmp_path, **SMALL)
    files = sorted((tmp_path / "clgm").glob("clgm_*.npz"))
    assert len(files) == 1 and (tmp_path / "clgm" / (files[0].stem + ".json")).is_file()
    mtime = files[0].stat().st_mtime_ns
    b = load_or_build(cache_dir=tmp_path, **SMALL)  # same config: served from the cache, not rebuilt
    assert files[0].stat().st_mtime_ns == mtime and a.key == b.key
    np.testing.assert_array_equal(a.bases, b.bases)
    c = load_or_build(cache_dir=tmp_path, **{**SMALL, "num_samples": 200})  # another config: another artefact
    assert c.key != a.key and len(list((tmp_path / "clgm").glob("clgm_*.npz"))) == 2
    with pytest.raises(ConfigError, match=r"clgm.gaze_range_deg.*built with gaze_range_deg=\[30.0, 40.0\]"):
        load_or_build(path=files[0], **{**SMALL, "gaze_range_deg": (20.0, 20.0)})
    with pytest.raises(ConfigError, match="clgm.source"):
        load_or_build(cache_dir=tmp_path, source="blender")
    with pytest.raises(ConfigError, match="clgm.root"):
        load_or_build(cache_dir=tmp_path, source="unityeyes")


def test_fit_linear_maps_recovers_the_bias():
    rng = np.random.default_rng(0)
    pred = rng.uniform(-0.5, 0.5, (200, 2))
    subj = np.repeat([0, 1], 100)
    true = pred.copy()
    true[subj == 0] = pred[subj == 0] * [1.1, 0.9] + [0.05, -0.03]
    true[subj == 1] = pred[subj == 1] * [0.95, 1.05] + [-0.02, 0.04]
    maps = fit_linear_maps(pred, true + rng.normal(0, 1e-3, true.shape), subj, ["a", "b"])
    np.testing.assert_allclose(maps["a"], [[1.1, 0.05], [0.9, -0.03]], atol=5e-3)
    np.testing.assert_allclose(maps["b"], [[0.95, -0.02], [1.05, 0.04]], atol=5e-3)


def test_correction_rebuilds_the_pca_with_corrected_gaze(clgm):
    ident = {"x": np.array([[1.0, 0.0], [1.0, 0.0]])}
    same = clgm.corrected(ident)
    np.testing.assert_allclose(same.mean, clgm.mean, atol=1e-9)
    maps = {"x": np.array([[1.0, 0.05], [1.0, -0.02]]), "y": np.array([[1.0, 0.01], [1.0, 0.04]])}
    cor = clgm.corrected(maps)
    # eq. 5.7: the stacked M_j shift the mean gaze by the mean offset; the landmark mean is unchanged
    np.testing.assert_allclose(cor.mean[-2:], clgm.mean[-2:] + [0.03, 0.01], atol=1e-9)
    np.testing.assert_allclose(cor.mean[:-2], clgm.mean[:-2], atol=1e-9)
    assert cor.meta["corrected"] and cor.meta["correction_subjects"] == ["x", "y"] and cor.key != clgm.key


def test_unityeyes_folder_source(tmp_path, shared_dir):
    """clgm.source=unityeyes reads a UnityEyes folder; only frontal samples in the gaze range are used."""
    import shutil

    from nodgaze.core.errors import DataError
    from nodgaze.eyes.unityeyes_json import read_unityeyes_json

    js = shared_dir / "fixtures" / "unityeyes" / "1.json"  # head yaw -24 deg, gaze (23, -22) deg
    for n in range(1, 41):
        shutil.copy(js, tmp_path / f"{n}.json")
    rec = read_unityeyes_json(js)
    c = build_clgm(source="unityeyes", root=tmp_path, gaze_range_deg=(30, 30), frontal_tol_deg=30)
    lm = (rec.landmarks17 - [320.0, 240.0]) * 0.2  # aligned on the image centre, mm at 100 mm (f = 500 px)
    np.testing.assert_allclose(c.mean[17:34], lm[:, 0], atol=1e-6)
    np.testing.assert_allclose(c.mean[:17], lm[:, 1], atol=1e-6)
    np.testing.assert_allclose(c.mean[34:], rec.gaze, atol=1e-9)
    with pytest.raises(DataError, match="only 0 samples with a frontal head pose"):
        build_clgm(source="unityeyes", root=tmp_path, gaze_range_deg=(30, 30), frontal_tol_deg=5)
