"""Synthetic eye renderer and the gaze-set contract (thesis §5.3, §6.4.1; docs/conventions.md, §2)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.geometry import rotation_to_head_pitchyaw, vector_to_pitchyaw
from nodgaze.synth.eyeimages import EyeParams, EyeRenderer, make_gaze_set, render_samples
from nodgaze.synth.eyeimages.assets import load_assets
from nodgaze.eyes.eyeball import R_ASSET_HEAD, eyeball_rotation
from nodgaze.eyes.segmentation import IRIS, SCLERA


@pytest.fixture(scope="module")
def renderer(shared_dir):
    return EyeRenderer(shared_dir)


def test_frontal_camera_sees_eye_in_head_angles(renderer):
    R_cam_head, R_ca, _ = renderer.pose(np.zeros(2))
    np.testing.assert_allclose(R_cam_head, np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    for pitch, yaw in [(0.1, 0.2), (-0.4, 0.3), (0.3, -0.6)]:
        v = R_ca @ eyeball_rotation(pitch, yaw) @ np.array([0.0, -1.0, 0.0])
        np.testing.assert_allclose(vector_to_pitchyaw(v), [pitch, yaw], atol=1e-12)


def test_head_pose_round_trip(renderer):
    for hp in [(0.2, -0.3), (-0.35, 0.5)]:
        R_cam_head, R_ca, _ = renderer.pose(np.array(hp))
        np.testing.assert_allclose(rotation_to_head_pitchyaw(R_cam_head), hp, atol=1e-12)
        # the face direction (head z) seen in the camera = asset -y mapped by R_ca
        np.testing.assert_allclose(R_ca @ R_ASSET_HEAD @ np.array([0, 0, 1.0]), R_cam_head[:, 2], atol=1e-12)


def test_iris_moves_with_gaze_per_spec(renderer):
    """Positive yaw = gaze towards camera -x (image left); positive pitch = up (image up)."""
    shape = np.zeros(20)
    c = renderer.render(EyeParams(shape=shape)).iris_center_2d
    left = renderer.render(EyeParams(shape=shape, eye_pitchyaw=np.radians([0.0, 25.0]))).iris_center_2d
    up = renderer.render(EyeParams(shape=shape, eye_pitchyaw=np.radians([20.0, 0.0]))).iris_center_2d
    assert left[0] < c[0] - 5 and abs(left[1] - c[1]) < 1.5
    assert up[1] < c[1] - 4 and abs(up[0] - c[0]) < 1.5


def test_rendered_gaze_label_round_trips(renderer):
    p = EyeParams(shape=np.zeros(20), eye_pitchyaw=np.radians([12.0, -20.0]), head_pitchyaw=np.zeros(2))
    out = renderer.render(p)
    np.testing.assert_allclose(np.degrees(vector_to_pitchyaw(out.optical_axis)), [12.0, -20.0], atol=1e-9)
    assert out.image.shape == (36, 60, 3) and 0.05 < out.image.mean() < 0.95
    # eyeball centre projects to the centre of the 640x480 virtual image
    np.testing.assert_allclose(renderer.project(out.eyeball_center[None])[0], [320.0, 240.0])


def test_gaze_set_contract_and_determinism(tmp_path):
    kw = dict(num_subjects=2, samples_per_subject=6, seed=3, cache_dir=tmp_path)
    s = make_gaze_set(**kw, num_workers=2)
    assert s.images.shape == (12, 36, 60) and s.images.dtype == np.uint8
    assert s.landmarks.shape == (12, 17, 2) and s.has_gaze.all() and s.has_landmarks.all()
    assert s.subject_names == ["s00", "s01"] and set(s.subject.tolist()) == {0, 1}
    assert np.all(np.abs(np.degrees(s.head)) <= [20.0 + 1e-4, 30.0 + 1e-4])
    s2 = make_gaze_set(**kw, num_workers=1, cache=False)
    np.testing.assert_array_equal(s.images, s2.images)
    np.testing.assert_allclose(s.landmarks, s2.landmarks)
    cached = make_gaze_set(**kw)  # from the cache
    np.testing.assert_array_equal(cached.images, s.images)
    (entry,) = list((tmp_path / "real_like").iterdir())  # one nodgaze.core.cache entry
    assert {p.name for p in entry.iterdir()} == {"samples.npz", "extra.npz", "manifest.json"}
    assert cached.meta["cache"] == str(entry)


def test_groups_and_segmentation(tmp_path):
    e = render_samples(domain="synthetic", num_samples=6, groups=3, seed=1, cache=False, num_workers=1)
    assert list(e.group) == [0, 0, 0, 1, 1, 1]
    np.testing.assert_allclose(e.samples.head[0], e.samples.head[2])
    assert not np.allclose(e.samples.gaze[0], e.samples.gaze[1])
    seg = e.segmentation()
    assert seg.shape == (6, 36, 60)
    for m in seg:
        assert (m == SCLERA).sum() > 20 and (m == IRIS).sum() > 20


def test_bad_inputs(tmp_path):
    with pytest.raises(ConfigError):
        make_gaze_set(domain="cartoon", cache=False)
    with pytest.raises(ConfigError):
        make_gaze_set(num_subjects=1, samples_per_subject=2, cache=False, sparkle=3)
    with pytest.raises(DataError) as e:
        load_assets(tmp_path / "nowhere")
    assert "unityeyes" in str(e.value)
