"""ColumbiaGaze filenames -> labels (sign conventions), dlib eye crops on a real face, bad input."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.data.columbiagaze import (columbia_labels, default_predictor_path, dlib_landmarks, parse_name,
                                       read_columbiagaze)
from nodgaze.geometry import pitchyaw_to_vector


def test_filename_and_label_conventions():
    assert parse_name("0003_2m_-15P_10V_-5H.jpg") == ("0003", 2, -15, 10, -5)
    assert parse_name("0003_2m_-15P_10V.jpg") is None
    gaze, head = columbia_labels(-15, 10, -5)
    assert np.allclose(np.degrees(head), [0, -15]) and np.allclose(np.degrees(gaze), [10, -5])
    # 0V 0H is eye contact at every head pose: the gaze vector points at the camera, g = (0, 0, -1)
    for P in (-30, -15, 0, 15, 30):
        g0, _ = columbia_labels(P, 0, 0)
        assert np.allclose(pitchyaw_to_vector(g0), [0, 0, -1], atol=1e-12)
    g2, h2 = columbia_labels(30, -10, 15, yaw_sign=-1)
    assert np.allclose(np.degrees(g2), [-10, -15]) and np.allclose(np.degrees(h2), [0, -30])


@pytest.fixture(scope="module")
def columbia_root(tmp_path_factory, shared_dir):
    root = tmp_path_factory.mktemp("columbia")
    (root / "0001").mkdir()
    face = shared_dir / "fixtures" / "biwi" / "hpdb" / "01" / "frame_00003_rgb.png"  # a real face
    cv2.imwrite(str(root / "0001" / "0001_2m_15P_10V_-5H.jpg"), cv2.imread(str(face)))
    return root


def test_dlib_landmarks_on_real_face(shared_dir):
    gray = cv2.imread(str(shared_dir / "fixtures/biwi/hpdb/01/frame_00003_rgb.png"), cv2.IMREAD_GRAYSCALE)
    lm = dlib_landmarks(gray, default_predictor_path())
    assert np.hypot(*(lm[30] - [341.5, 272.5])) < 6  # nose tip, fixtures/README.md
    assert lm[42:48, 0].mean() > lm[36:42, 0].mean()  # the person's left eye is on the image right


def test_reads_eye_crops_with_labels(columbia_root):
    s = read_columbiagaze(columbia_root)
    assert len(s) == 2 and s.image_shape == (36, 60) and s.subject_names == ["0001"]
    assert np.allclose(np.degrees(s.gaze[0]), [10, -5], atol=1e-5) and np.allclose(np.degrees(s.head[0]), [0, 15], atol=1e-5)
    assert np.allclose(np.degrees(s.gaze[1]), [10, 5], atol=1e-5)  # right eye, mirrored
    for img in s.images:  # the eye (dark) sits in the middle of the crop
        assert img[12:24, 20:40].mean() < img[:, :8].mean()


def test_no_face_and_skip(columbia_root, tmp_path):
    root = tmp_path / "c"
    shutil.copytree(columbia_root, root)
    cv2.imwrite(str(root / "0001" / "0001_2m_0P_0V_0H.jpg"), np.full((120, 160, 3), 128, np.uint8))
    (root / "0001" / "0001_2m_0P_0V_5H.jpg").write_bytes(b"\xff\xd8\xff")  # truncated JPEG
    with pytest.raises(DataError, match=r"0001_2m_0P_0V_0H\.jpg: dlib found no face"):
        read_columbiagaze(root)
    s = read_columbiagaze(root, on_error="skip")
    assert len(s) == 2 and s.meta["num_skipped"] == 4
    assert any("0P_0V_5H.jpg: not a decodable image" in m for m in s.meta["skipped"])
    with pytest.raises(DataError, match="(?s)ColumbiaGaze folder not found. Expected layout:.*_2m_"):
        read_columbiagaze(tmp_path / "missing")


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_columbiagaze.py)

def test_fuzz_regression_angles_out_of_range_and_undecodable_image(tmp_path, shared_dir):
    """A file name with 999P was read as a 999-degree head pose; a header past OpenCV's pixel limit
    made cv2.imdecode raise cv2.error."""
    from writers import write_columbia

    write_columbia(tmp_path, shared_dir, name="0001_2m_999P_0V_0H.jpg")
    with pytest.raises(DataError, match=r"0001_2m_999P_0V_0H.jpg: angles in the file name out of range"):
        read_columbiagaze(tmp_path)
    (tmp_path / "0001" / "0001_2m_999P_0V_0H.jpg").unlink()
    ok, bmp = cv2.imencode(".bmp", np.zeros((4, 4), np.uint8))
    bmp = bmp.tobytes()
    import struct

    (tmp_path / "0001" / "0001_2m_0P_0V_0H.jpg").write_bytes(bmp[:18] + struct.pack("<ii", 2**31 - 1, 2**31 - 1)
                                                            + bmp[26:])
    with pytest.raises(DataError, match=r"0001_2m_0P_0V_0H.jpg: not a decodable image"):
        read_columbiagaze(tmp_path)


def test_fuzz_regression_file_name_with_a_5000_digit_number():
    """parse_name raised a raw ValueError (int() refuses more than 4300 digits); Unicode digits matched."""
    assert parse_name("0001_2m_" + "9" * 5000 + "P_0V_0H.jpg") is None
    assert parse_name("0001_2m_\u0661\u0665P_0V_0H.jpg") is None
    assert parse_name("0001_2m_999P_0V_0H.jpg") == ("0001", 2, 999, 0, 0)  # refused by the reader (range)
