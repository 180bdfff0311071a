"""The scanned head's photo texture (nodgaze.synth.rgbd.identity.scan_photo_texture): the BIWI photo of that
person is the scan's texture, so a render of the scan at the photo's own pose and camera reproduces the
photo's face structure; the earlier synthetic albedo (``biwi01flat``, the named contrast) does not."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.synth.rgbd.head import load_sfm, make_scan_head
from nodgaze.synth.rgbd.identity import SCAN_HEADS, SCAN_PHOTOS, _number_rows, load_obj, scan_photo_texture
from nodgaze.synth.rgbd.render import Camera, Mesh, render


def _highpass(gray):
    g = gray.astype(np.float64)
    return g - cv2.GaussianBlur(g, (0, 0), 4)  # structure (eyes, brows, hair line), not shading


def test_the_textured_scan_rendered_at_the_photos_pose_reproduces_the_photo(shared_dir):
    seq, stem = SCAN_PHOTOS["biwi01"]
    d = shared_dir / seq
    tex = scan_photo_texture("biwi01", shared_dir)
    V, F = load_obj(shared_dir / SCAN_HEADS["biwi01"])
    assert tex.uv.shape == (len(V), 2) and tex.weight.shape == (len(V),) and tex.colour.shape == (len(V), 3)
    assert 0.3 < np.mean(tex.weight > 0.8) < 0.9  # the photo sees the front of the head, not the back
    pose = _number_rows(d / f"{stem}_pose.txt", [3, 3, 3, 3])
    cal = _number_rows(d / "rgb.cal", [3, 3, 3, 4, 3, 3, 3, 3, 2])
    K, Rc, tc = np.array(cal[:3]), np.array(cal[4:7]), np.array(cal[7])
    X = (V @ np.array(pose[:3]).T + np.array(pose[3])) @ Rc.T + tc
    cam = Camera(K[0, 0], K[1, 1], K[0, 2], K[1, 2], 640, 480)
    photo = _highpass(cv2.imread(str(d / f"{stem}_rgb.png"), cv2.IMREAD_GRAYSCALE))
    flat = make_scan_head("biwi01flat", shared_dir, load_sfm(str(shared_dir / "facemodel" / "sfm")),
                          np.random.default_rng(0))
    assert flat.texture is None
    corr = {}
    for name, mesh in (("texture", Mesh(X, F, tex.colour, 0, tex.image, tex.uv, tex.weight)),
                       ("vertex colour", Mesh(X, F, tex.colour)), ("flat", Mesh(X, F, flat.face_albedo))):
        rgb, depth, *_ = render([mesh], cam, light_dir=(0.0, 0.0, 1.0), ambient=0.6)
        inner = cv2.erode((depth > 0).astype(np.uint8), np.ones((9, 9), np.uint8)) > 0
        assert inner.sum() > 5000  # the face, ~90 px wide
        corr[name] = np.corrcoef(_highpass(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY))[inner], photo[inner])[0, 1]
    # measured: 0.91 (texture), 0.83 (the same colours per vertex only), 0.15 (the synthetic albedo)
    assert corr["texture"] > 0.85 and corr["texture"] > corr["vertex colour"] + 0.03, corr
    assert corr["flat"] < corr["texture"] - 0.4, corr


def test_the_textured_head_carries_the_photo_into_the_generator(shared_dir):
    sfm = load_sfm(str(shared_dir / "facemodel" / "sfm"))
    h = make_scan_head("biwi01", shared_dir, sfm, np.random.default_rng(0))
    assert h.texture is not None and h.tex_uv.shape == (len(h.face_V), 2)
    with pytest.raises(ValueError, match="no photo"):
        scan_photo_texture("biwi01flat", shared_dir)


def test_a_bad_biwi_pose_file_names_itself(shared_dir, tmp_path):
    bad = tmp_path / "frame_pose.txt"
    bad.write_text("1 0 0\n0 1 0\n")
    with pytest.raises(DataError, match="frame_pose.txt"):
        _number_rows(bad, [3, 3, 3, 3])
    bad.write_text("1 0 x\n")
    with pytest.raises(DataError, match="row 1"):
        _number_rows(bad, [3])
