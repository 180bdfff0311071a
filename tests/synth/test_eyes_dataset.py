"""Eye crops, sensor effects, segmentation and the real_like injections (thesis §5.6.3-5.6.4, §6.4.2)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import ConfigError
from nodgaze.eyes import crop_eye, eye_crop_box
from nodgaze.synth.eyeimages import EyeParams, EyeRenderer, render_samples
from nodgaze.synth.eyeimages.dataset import draw_subjects
from nodgaze.synth.eyeimages.effects import apply_effects, check_effects
from nodgaze.eyes.segmentation import IRIS, SCLERA, SKIN, segmentation_from_landmarks


def _landmarks():
    t = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    lid = np.stack([300 + 60 * np.cos(t + np.pi), 200 + 20 * np.sin(t)], 1)  # corners at index 0 and 8
    return np.concatenate([lid, [[310.0, 195.0]]])


def test_crop_box_and_landmarks_exact():
    lm = _landmarks()
    box = eye_crop_box(lm, (36, 60))
    np.testing.assert_allclose(box, [300 - 120, 200 - 72, 240, 144])  # eye width 120 = half the crop; aspect 0.6
    img = np.zeros((480, 640), np.uint8)
    img[194:196, 309:311] = 255  # a 2x2 spot whose centre is (310, 195)
    crop, lm2 = crop_eye(img, lm, (36, 60))
    assert crop.shape == (36, 60) and lm2.shape == (17, 2)
    y, x = np.unravel_index(np.argmax(crop), crop.shape)
    assert abs(x + 0.5 - lm2[16, 0]) <= 0.5 and abs(y + 0.5 - lm2[16, 1]) <= 0.5
    np.testing.assert_allclose(lm2[16], [(310 - 180) / 4, (195 - 128) / 4])


def test_crop_jitter_is_random_but_reproducible():
    lm = _landmarks()
    img = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    a = crop_eye(img, lm, jitter=(0.1, 0.1), rng=np.random.default_rng(5))
    b = crop_eye(img, lm, jitter=(0.1, 0.1), rng=np.random.default_rng(5))
    c = crop_eye(img, lm, jitter=(0.1, 0.1), rng=np.random.default_rng(6))
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.allclose(a[1], c[1])
    assert a[0].shape == (36, 60, 3)
    with pytest.raises(ValueError):
        crop_eye(img, lm[:5])


def test_segmentation_from_polygons():
    lm = np.zeros((55, 2))
    t = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    lm[:16] = np.stack([30 + 20 * np.cos(t), 18 + 8 * np.sin(t)], 1)
    t32 = np.linspace(0, 2 * np.pi, 32, endpoint=False)
    lm[23:] = np.stack([30 + 6 * np.cos(t32), 18 + 6 * np.sin(t32)], 1)
    seg = segmentation_from_landmarks(lm, (36, 60))
    assert seg[18, 30] == IRIS and seg[18, 45] == SCLERA and seg[2, 2] == SKIN
    assert abs((seg == IRIS).sum() - np.pi * 36) < 12


def test_effects_checked_and_deterministic():
    with pytest.raises(ConfigError, match="eyes.sparkle"):
        check_effects({"sparkle": 1})
    with pytest.raises(ConfigError):
        check_effects({"jpeg_quality": 150})
    eff = check_effects({"blur_sigma": (0.5, 1.0), "noise_std": 3, "jpeg_quality": 70, "gamma": 0.9,
                         "downscale": 1.5, "equalize": True})
    img = np.linspace(0.2, 0.6, 36 * 60, dtype=np.float32).reshape(36, 60)
    a = apply_effects(img, eff, np.random.default_rng(1))
    b = apply_effects(img, eff, np.random.default_rng(1))
    np.testing.assert_array_equal(a, b)
    assert a.dtype == np.uint8 and a.min() < 10 and a.max() > 245  # equalised to the full range
    plain = apply_effects(img, {}, np.random.default_rng(1))
    assert plain.min() == round(0.2 * 255) and plain.max() == round(0.6 * 255)


def test_linear_person_effects_are_as_documented(tmp_path):
    subs = draw_subjects(6, seed=4, domain="real_like", person_effects="linear")
    for s in subs:
        assert np.all(np.abs(np.degrees(s.kappa)) <= 2.0)
        assert np.all((s.bias_slope >= 0.9) & (s.bias_slope <= 1.1))
        assert np.all(np.abs(np.degrees(s.bias_offset)) <= 3.0)
    e = render_samples(domain="real_like", num_subjects=3, samples_per_subject=4, seed=4, cache=False,
                       num_workers=1, head_range_deg=(0.0, 0.0), person_effects="linear")
    subj = e.samples.subject
    want = e.bias_slope[subj] * e.gaze_true + e.bias_offset[subj]
    np.testing.assert_allclose(e.samples.gaze, want, atol=1e-6)
    # frontal head: the rendered optical axis = visual axis - kappa
    np.testing.assert_allclose(e.gaze_optical, e.gaze_true - e.kappa[subj], atol=1e-6)
    np.testing.assert_allclose(e.kappa, np.stack([s.kappa for s in draw_subjects(3, 4, "real_like",
                                                                                  person_effects="linear")]))


def test_physical_kappa_is_a_rotation_in_the_eyeball_frame():
    from nodgaze.eyes.eyeball import eyeball_rotation
    from nodgaze.synth.eyeimages.sampling import optical_from_visual

    rng = np.random.default_rng(0)
    visual = np.radians(rng.uniform(-30, 30, (200, 2)))
    kappa = np.radians(np.tile([1.5, 5.0], (200, 1)))
    opt = optical_from_visual(visual, kappa)
    f = np.array([0.0, -1.0, 0.0])
    got = eyeball_rotation(opt[:, 0], opt[:, 1]) @ eyeball_rotation(kappa[:, 0], kappa[:, 1]) @ f
    want = eyeball_rotation(visual[:, 0], visual[:, 1]) @ f
    np.testing.assert_allclose(got, want, atol=1e-10)
    # straight ahead the optical axis is kappa away on the other side (to 0.01°: Fick angles do not add
    # exactly); elsewhere the offset is not a constant: an additive model (visual - kappa) is off by tenths of a degree
    np.testing.assert_allclose(optical_from_visual(np.zeros((1, 2)), kappa[:1]), -kappa[:1], atol=2e-4)
    additive_gap = np.degrees(np.abs(opt - (visual - kappa))).max()
    assert 0.1 < additive_gap < 2.0
    # positive kappa yaw is nasal: a positive eye yaw moves the iris towards the caruncle (inner corner)
    r = EyeRenderer()
    shape = r.assets.coeff_mean
    g0, g1 = (r.geometry(EyeParams(shape=shape, eye_pitchyaw=np.radians([0.0, y]))) for y in (0.0, 5.0))
    caruncle_x = g0.full_landmarks_2d[16:23, 0].mean()
    assert caruncle_x < g0.full_landmarks_2d[:16, 0].mean()
    assert g1.full_iris_center_2d[0] < g0.full_iris_center_2d[0] - 3.0


def test_physical_person_effects_vary_with_pose_and_label_errors_are_geometric():
    from nodgaze.geometry import pitchyaw_angular_error_deg
    from nodgaze.synth.eyeimages.sampling import annotated_gaze

    subs = draw_subjects(40, seed=4, domain="real_like")
    k = np.degrees(np.stack([s.kappa for s in subs]))
    assert 3.5 < k[:, 1].mean() < 6.5 and 0.7 < k[:, 1].std() < 2.5      # nasal, adult spread
    assert abs(k[:, 0].mean()) < 1.0 and 0.7 < k[:, 0].std() < 2.5
    assert np.all(np.stack([s.bias_slope for s in subs]) == 1) and np.all(np.stack([s.bias_offset for s in subs]) == 0)
    # zero errors: the label is the visual axis; 5 mm lateral eye-centre error at 500 mm: atan(5/500)
    g = np.radians([[0.0, 0.0]])
    R = np.eye(3)[None]
    np.testing.assert_allclose(annotated_gaze(g, R, np.zeros((1, 3)), np.zeros((1, 3)), np.array([500.0])), g,
                               atol=1e-12)
    off = annotated_gaze(g, R, np.array([[5.0, 0, 0]]), np.zeros((1, 3)), np.array([500.0]))
    np.testing.assert_allclose(pitchyaw_angular_error_deg(off, g), np.degrees(np.arctan(0.01)), rtol=1e-6)
    e = render_samples(domain="real_like", num_subjects=2, samples_per_subject=40, seed=4, cache=False,
                       num_workers=1, images=False)
    subj = e.samples.subject
    d = np.degrees(e.gaze_true - e.gaze_optical)
    lab = np.degrees(e.samples.gaze - e.gaze_true)
    for s in range(2):
        m = subj == s
        assert 0.15 < d[m, 1].std() < 1.5        # kappa's camera-frame effect varies with gaze and head
        assert np.abs(lab[m]).max() < 3.0        # a few mm at 450-650 mm: tenths of a degree to ~2°
        assert lab[m].std(0).max() > 0.05        # and not a constant offset
    with pytest.raises(ConfigError, match="eyes.person_effects"):
        render_samples(domain="real_like", num_subjects=1, samples_per_subject=1, person_effects="affine",
                       cache=False, images=False)


def test_synthetic_labels_are_the_rendered_axis_and_pupil_is_dark(shared_dir):
    e = render_samples(domain="synthetic", num_samples=8, seed=2, cache=False, num_workers=1)
    np.testing.assert_allclose(e.samples.gaze, e.gaze_true, atol=1e-6)
    np.testing.assert_allclose(e.gaze_optical, e.gaze_true, atol=1e-6)
    assert np.all(e.samples.subject == -1)
    imgs = e.samples.images.astype(float)
    seg = e.segmentation()
    darker = 0
    for img, c, m in zip(imgs, e.iris_center, seg):
        x, y = int(c[0]), int(c[1])
        if m[y, x] == IRIS and (m == SCLERA).sum() > 10:
            darker += img[y, x] < np.median(img[m == SCLERA])
    assert darker >= 6  # the iris centre landmark sits on the dark pupil


def test_cache_key_follows_parameters(tmp_path):
    a = render_samples(domain="synthetic", num_samples=3, seed=0, cache_dir=tmp_path, num_workers=1)
    b = render_samples(domain="synthetic", num_samples=3, seed=1, cache_dir=tmp_path, num_workers=1)
    assert a.samples.meta["key"] != b.samples.meta["key"]
    again = render_samples(domain="synthetic", num_samples=3, seed=0, cache_dir=tmp_path, num_workers=1)
    assert again.samples.meta["key"] == a.samples.meta["key"] and "cache" in again.samples.meta
    np.testing.assert_array_equal(again.landmarks55, a.landmarks55)
    # a damaged entry is not served: it is rendered again, with the same result
    extra = next((tmp_path / "synthetic").glob(f"{a.samples.meta['key']}/extra.npz"))
    extra.write_bytes(extra.read_bytes()[:-8] + b"01234567")
    fresh = render_samples(domain="synthetic", num_samples=3, seed=0, cache_dir=tmp_path, num_workers=1)
    assert "cache" not in fresh.samples.meta
    np.testing.assert_array_equal(fresh.landmarks55, a.landmarks55)
    with pytest.raises(ConfigError, match="groups"):
        render_samples(domain="synthetic", num_samples=5, groups=2, cache=False)


def test_renderer_landmarks_are_projections(shared_dir):
    r = EyeRenderer(shared_dir)
    out = r.render(EyeParams(shape=np.zeros(20), head_pitchyaw=np.radians([10.0, -15.0])))
    np.testing.assert_allclose(r.project(out.landmarks_3d), out.full_landmarks_2d, atol=1e-9)
    assert np.all(out.landmarks_3d[:, 2] > 80) and np.all(out.landmarks_3d[:, 2] < 100)


def test_real_like_groups_share_person_light_and_head():
    e = render_samples(domain="real_like", num_subjects=1, samples_per_subject=6, groups=3, seed=9,
                       cache=False, num_workers=1, blur_sigma=None, noise_std=None, jpeg_quality=None, gamma=None)
    np.testing.assert_allclose(e.samples.head[0], e.samples.head[2])
    assert not np.allclose(e.samples.head[0], e.samples.head[3])
    # same crop within a group: the eye corners land on the same output pixels
    np.testing.assert_allclose(e.landmarks55[0, [0, 8]], e.landmarks55[2, [0, 8]], atol=0.3)


def _render_in_worker(num_samples):
    e = render_samples(domain="synthetic", num_samples=num_samples, seed=0, cache=False, num_workers=2,
                       images=False)
    return e.landmarks55


def test_render_pool_runs_inside_a_joblib_loky_worker(shared_dir):
    """Hydra's joblib launcher runs each job in a loky worker; the render pool's forkserver workers must start
    there too (they failed with "cannot find context for 'loky'" and the multirun died)."""
    from joblib import Parallel, delayed  # in function: only this test needs joblib

    from nodgaze.synth.eyeimages.pool import CHUNK

    n = CHUNK + 3  # two chunks: the pool path, not the single-process one
    (inside,) = Parallel(n_jobs=2, backend="loky")(delayed(_render_in_worker)(n) for _ in range(1))
    here = render_samples(domain="synthetic", num_samples=n, seed=0, cache=False, num_workers=1, images=False)
    assert inside.shape == (n, 55, 2)
    np.testing.assert_allclose(inside, here.landmarks55)
