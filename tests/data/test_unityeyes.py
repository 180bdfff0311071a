"""UnityEyes folders on the real fixtures: JSON via the shared parser, crops, known gaze/head conversion."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.data.unityeyes import read_unityeyes


@pytest.fixture
def ue_root(tmp_path, shared_dir):
    """imgs/1.json (the complete original-format fixture) with a 640x480 image written for it."""
    imgs = tmp_path / "ue" / "imgs"
    imgs.mkdir(parents=True)
    shutil.copy(shared_dir / "fixtures" / "unityeyes" / "1.json", imgs / "1.json")
    img = np.full((480, 640, 3), 170, np.uint8)
    cv2.circle(img, (427, 480 - 331), 35, (40, 40, 40), -1)  # the iris where iris_2d says
    cv2.imwrite(str(imgs / "1.jpg"), img)
    return tmp_path / "ue"


def test_original_format_known_values(ue_root):
    s = read_unityeyes(ue_root)
    assert len(s) == 1 and s.image_shape == (36, 60) and s.has_landmarks.all() and s.subject_names == ["f02"]
    # look_vec (0.3404, 0.3879, -0.8566), Unity y up -> gaze up and to the camera's +x
    assert np.allclose(np.degrees(s.gaze[0]), [np.degrees(np.arcsin(0.3879 / np.linalg.norm([0.3404, 0.3879, 0.8566]))),
                                               np.degrees(np.arctan2(-0.3404, 0.8566))], atol=1e-3)
    # head_pose (355.0770, 203.8451, 0) -> pitch 4.923 deg, yaw -23.845 deg
    assert np.allclose(np.degrees(s.head[0]), [4.923, -23.8451], atol=1e-3)
    lm = s.landmarks[0]
    # corners 0 and 8 lie half an eye width either side of the crop centre (eye width = half the crop)
    assert np.allclose([lm[0, 0], lm[8, 0]], [15.0, 45.0], atol=0.8)
    iris = lm[16]
    assert s.images[0][int(iris[1]), int(iris[0])] < 80  # the drawn iris is under landmark 16


def test_training_crops_are_random_but_deterministic(ue_root):
    a = read_unityeyes(ue_root, jitter=[0.1, 0.1], crops_per_image=3, seed=1)
    b = read_unityeyes(ue_root, jitter=[0.1, 0.1], crops_per_image=3, seed=1)
    assert len(a) == 3 and np.array_equal(a.landmarks, b.landmarks) and np.array_equal(a.images, b.images)
    assert np.ptp(a.landmarks[:, 0, 0]) > 0.1  # centres/sizes differ between crops
    assert np.allclose(a.gaze, a.gaze[0])
    with pytest.raises(ConfigError, match="data.jitter"):
        read_unityeyes(ue_root, crops_per_image=2)


def test_fork_format_real_images(shared_dir):
    s = read_unityeyes(shared_dir / "fixtures" / "unityeyes2")
    assert len(s) == 10 and not s.has_landmarks.any() and np.isnan(s.head).all()
    # 30.json gaze_vec (-0.0727, -0.3894, -0.9182): pitch = asin(-0.3894 / |g|) (down), yaw = atan2(0.0727, 0.9182)
    g = np.array([-0.0727, 0.3894, -0.9182]) / np.linalg.norm([0.0727, 0.3894, 0.9182])
    assert np.allclose(s.gaze[0], [np.arcsin(-g[1]), np.arctan2(-g[0], -g[2])], atol=1e-6)


def test_bad_input(tmp_path, ue_root):
    with pytest.raises(DataError, match="(?s)UnityEyes folder not found. Expected layout:.*imgs/1.jpg"):
        read_unityeyes(tmp_path / "none")
    (ue_root / "imgs" / "2.json").write_text('{"interior_margin_2d": ["(1, 2)"]}')
    cv2.imwrite(str(ue_root / "imgs" / "2.jpg"), np.zeros((48, 80), np.uint8))
    with pytest.raises(DataError, match=r"2\.json: interior_margin_2d\[0\]: expected 3 numbers"):
        read_unityeyes(ue_root)
    (ue_root / "imgs" / "3.json").write_text("{}")
    s = read_unityeyes(ue_root, on_error="skip")
    assert len(s) == 1 and s.meta["num_skipped"] == 2


def test_unreadable_image_names_the_file(tmp_path, ue_root):
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(ue_root, bad)
    first = sorted((bad / "imgs").glob("*.jpg"))[0]
    first.write_bytes(first.read_bytes()[:40])  # a truncated JPEG
    with pytest.raises(DataError, match=rf"{first.name}: not a decodable image"):
        read_unityeyes(bad)


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_unityeyes.py)

@pytest.mark.parametrize("old,new,match", [
    ("(371.4855, 296.4230, 8.8595)", "(1000000000.0, 296.4230, 8.8595)", "a landmark lies outside the 640x480"),
    ("(489.8072, 291.6013, 10.0333)", "(371.4855, 296.4230, 8.8595)", "the eye corners .* coincide"),
])
def test_fuzz_regression_landmarks_outside_the_image(ue_root, old, new, match):
    """A landmark at x = 1e9 asked the crop for a 1e9-pixel border; equal corners raised ValueError."""
    js = ue_root / "imgs" / "1.json"
    js.chmod(0o644)
    js.write_text(js.read_text().replace(old, new, 1))
    with pytest.raises(DataError, match=r"1\.json: " + match):
        read_unityeyes(ue_root)
    with pytest.raises(DataError, match=r"no unityeyes samples.*1 skipped"):
        read_unityeyes(ue_root, on_error="skip")
