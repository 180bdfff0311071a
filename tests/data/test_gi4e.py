"""GI4E images + 12-coordinate label lines: crops, iris centre in the crop, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from writers import write_gi4e

from nodgaze.core.errors import DataError
from nodgaze.data.gi4e import read_gi4e, read_gi4e_labels


def test_reads_crops_and_iris_centre(tmp_path):
    write_gi4e(tmp_path)
    pts = read_gi4e_labels(tmp_path / "labels" / "image_labels.txt")
    assert pts["001_01.png"].shape == (6, 2) and np.allclose(pts["001_01.png"][1], [305.5, 300.0])
    s = read_gi4e(tmp_path, crop_from="labels")
    assert len(s) == 4 and s.subject_names == ["001", "002"] and not s.has_gaze.any()
    # left eye (image right): corners 480.5 / 520.5 -> eye width 40 = half the 60 px crop (scale 0.75);
    # iris 495.5 is 5 px left of the eye centre 500.5 -> 30 - 3.75 = 26.25 in the crop
    assert np.allclose(s.landmarks[0, 16], [26.25, 18.0], atol=0.5)
    assert np.allclose(s.landmarks[0, [0, 8], 0], [45.0, 15.0], atol=0.5)
    # right eye (image left) mirrored: iris 5 px right of centre -> mirrored 5 px left as well
    assert np.allclose(s.landmarks[1, 16], [26.25, 18.0], atol=0.5)
    assert np.isnan(s.landmarks[:, 1:8]).all() and not s.has_landmarks.any()
    c = s.images[0].astype(float)
    assert c[16:21, 24:29].mean() < c[16:21, 40:45].mean()  # the iris is dark where landmark 16 says


def test_bad_label_line_and_missing_image(tmp_path):
    write_gi4e(tmp_path)
    lf = tmp_path / "labels" / "image_labels.txt"
    lf.write_text(lf.read_text() + "003_01.png 1 2 3\n")
    with pytest.raises(DataError, match=r"image_labels\.txt \(row 3\): expected 12 values, found 3"):
        read_gi4e(tmp_path, crop_from="labels")
    lf.write_text(lf.read_text().splitlines()[0] + "\n004_02.png " + " ".join(["300"] * 12) + "\n")
    with pytest.raises(DataError, match=r"image 004_02\.png not found"):
        read_gi4e(tmp_path, crop_from="labels")
    s = read_gi4e(tmp_path, on_error="skip", crop_from="labels")
    assert len(s) == 2 and s.meta["num_skipped"] == 2


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_gi4e.py)

@pytest.mark.parametrize("pts,match", [
    ("280 299.5 305 299.5 1e9 299.5 520 299.5 495 299.5 480 299.5", "outside the 800x600 image"),  # cv2.error
    ("280 299.5 305 299.5 280 299.5 520 299.5 495 299.5 480 299.5", "corners of an eye coincide"),  # ValueError
])
def test_fuzz_regression_points_outside_the_image_or_coinciding(tmp_path, pts, match):
    """A coordinate of 1e9 asked copyMakeBorder for a 1e9-pixel border (cv2.error); equal corners raised
    a raw ValueError in the crop."""
    write_gi4e(tmp_path, names=("001_01.png",))
    (tmp_path / "labels" / "image_labels.txt").write_text(f"001_01.png {pts}\n")
    with pytest.raises(DataError, match=r"image_labels.txt: 001_01.png: .*" + match):
        read_gi4e(tmp_path, crop_from="labels")
    with pytest.raises(DataError, match=r"no gi4e samples.*\(2 skipped: .*image_labels.txt: 001_01.png"):
        read_gi4e(tmp_path, on_error="skip", crop_from="labels")


# ---- dlib eye crops (thesis §5.7.4), on the real BIWI fixture face

def test_dlib_crops_are_placed_by_dlib_and_map_back_to_the_image(tmp_path, shared_dir):
    import cv2

    from writers import write_gi4e_faces

    from nodgaze.data.common import read_image
    from nodgaze.data.gi4e import read_gi4e_eyes
    from nodgaze.eyes.crop import crop_eye

    shift = np.array([3.0, 2.0])  # the labels sit 3 px right and 2 px below dlib's corners
    w = write_gi4e_faces(tmp_path, shared_dir, shift=shift)
    d = read_gi4e_eyes(tmp_path, crop_from="dlib")
    lab = read_gi4e_eyes(tmp_path, crop_from="labels")
    # the face-less image has no dlib crop and is counted; the labels path crops it
    assert d.missed == ["002_01.png"] and d.names == ["001_01.png"] * 2 and d.eyes == ["left", "right"]
    assert lab.missed == [] and len(lab.crops) == 4
    # the dlib crop is the one crop function on dlib's corners (42/45 for the left eye), then equalised
    gray = read_image(tmp_path / "images" / "001_01.png")
    ref, _ = crop_eye(gray, w["lm68"][[42, 45]], out_hw=(36, 60), corners=(0, 1))
    np.testing.assert_array_equal(d.crops[0], cv2.equalizeHist(ref))
    assert d.crops[0].min() == 0 and d.crops[0].max() == 255
    # placed by dlib, not by the labels: the labelled-corner crops sit `shift` further (snapped to pixels)
    np.testing.assert_allclose(lab.origin[:2] - d.origin, np.tile(shift, (2, 1)), atol=1.0)
    # every crop maps its labelled iris back to the labelled image point (mirrored right eye included)
    np.testing.assert_allclose(d.to_image(d.landmarks[:, 16]), d.iris, atol=0.01)  # float32 crop coordinates
    np.testing.assert_allclose(d.iris, w["labels"][[4, 1]], atol=1e-6)
    # the labelled iris lies `shift` from the dlib eye centre: in the crop, shift * scale off its centre
    centre = d.to_image(np.tile([[30.0, 18.0]], (2, 1)))
    np.testing.assert_allclose(d.iris - centre, np.tile(shift, (2, 1)), atol=1.0)
    s = read_gi4e(tmp_path, crop_from="dlib")
    assert len(s) == 2 and s.meta["dlib_miss_count"] == 1 and s.meta["crop_from"] == "dlib"
