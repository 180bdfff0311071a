"""The compiled readers' kernels equal their numpy references (nodgaze.headpose.io.registration, .biwi):
the depth->RGB registration and the BIWI depth.bin decoding, array-equal on the real fixture frame and on
generated depth, the same DataError on damaged files, and the GIL released while they run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from nodgaze.core.errors import DataError
from scipy.spatial.transform import Rotation
from nodgaze.headpose.io.biwi import read_biwi_depth, read_biwi_depth_reference, read_calibration
from nodgaze.headpose.io.registration import register_depth, register_depth_reference


@pytest.fixture(scope="module")
def seq_dir(shared_dir) -> Path:
    return shared_dir / "fixtures" / "biwi" / "hpdb" / "01"


def test_the_fixture_frame_decodes_and_registers_as_the_reference(seq_dir):
    path = seq_dir / "frame_00003_depth.bin"
    depth, runs = read_biwi_depth(path, return_runs=True)
    ref, ref_runs = read_biwi_depth_reference(path, return_runs=True)
    assert depth.dtype == ref.dtype == np.float32 and runs == ref_runs == 450
    assert np.array_equal(depth, ref) and np.count_nonzero(depth) == 56_336
    dc, rc = read_calibration(seq_dir / "depth.cal"), read_calibration(seq_dir / "rgb.cal")
    reg = register_depth(depth, dc.K, rc.K, rc.R, rc.t, (480, 640))
    ref_reg = register_depth_reference(depth, dc.K, rc.K, rc.R, rc.t, (480, 640))
    assert reg.dtype == ref_reg.dtype == np.float32 and reg.shape == (480, 640)
    assert np.array_equal(reg, ref_reg)
    # the z-buffer chose: fewer RGB pixels than depth pixels (several land on one), all in the depth's range
    n = np.count_nonzero(reg)
    assert 40_000 < n < 56_336 and 740 < reg[reg > 0].min() and reg.max() < 1010  # t_z = -13 mm


def _scene(rng, h, w, dtype):
    """A depth image with a near object in front of a wall, holes, and (float) NaN / inf / negative values."""
    depth = rng.uniform(600, 4000, (h, w))
    yy, xx = np.mgrid[0:h, 0:w]
    depth[(yy - h / 2) ** 2 + (xx - w / 2) ** 2 < (h / 4) ** 2] = rng.uniform(400, 700)
    depth[rng.random((h, w)) < 0.2] = 0
    if np.issubdtype(dtype, np.floating):
        bad = rng.random((h, w))
        depth[bad < 0.01] = np.nan
        depth[(bad >= 0.01) & (bad < 0.02)] = -5.0
        depth[(bad >= 0.02) & (bad < 0.025)] = np.inf
        if dtype == np.float64:  # finite, but past float32's range once registered: inf in the output
            depth[(bad >= 0.025) & (bad < 0.03)] = 1e39
    else:
        depth = np.round(depth)
    return depth.astype(dtype)


@pytest.mark.parametrize("seed,dtype", [(0, np.float32), (1, np.float32), (2, np.float64), (3, np.uint16)])
def test_generated_depth_registers_as_the_reference(seed, dtype):
    rng = np.random.default_rng(seed)
    h, w, H, W = 120, 160, 150, 200
    depth = _scene(rng, h, w, dtype)
    K_d = np.array([[rng.uniform(120, 200), 0, rng.uniform(70, 90)], [0, rng.uniform(120, 200), rng.uniform(50, 70)],
                    [0, 0, 1.0]])
    K_r = np.array([[rng.uniform(150, 250), 0, 99.5], [0, rng.uniform(150, 250), 74.5], [0, 0, 1.0]])
    # up to 40 degrees and 300 mm: pixels fall outside the RGB image, behind the camera and onto each other
    R = Rotation.from_euler("xyz", rng.uniform(-40, 40, 3), degrees=True).as_matrix()
    t = rng.uniform(-300, 300, 3)
    with np.errstate(invalid="ignore", over="ignore"):  # the reference casts NaN/out-of-range values
        ref = register_depth_reference(depth, K_d, K_r, R, t, (H, W))
    out = register_depth(depth, K_d, K_r, R, t, (H, W))
    assert out.dtype == np.float32 and out.shape == (H, W)
    assert np.array_equal(out, ref)
    assert 0.05 < np.mean(out > 0) < 0.95  # a real registration, neither empty nor full
    assert out.min() >= 0 and np.isfinite(out).all() == (dtype != np.float64)


def _runs_file(path, rng, h, w):
    """A depth.bin of random empty/full runs (negative depths among them) and the image it encodes."""
    img = np.zeros(h * w, np.float32)
    parts, p = [np.array([w, h], "<i4").tobytes()], 0
    while p < h * w:
        n_empty = int(min(rng.integers(0, 300), h * w - p))
        n_full = int(min(rng.integers(0 if n_empty else 1, 300), h * w - p - n_empty))
        vals = rng.integers(-50, 8000, n_full).astype("<i2")
        parts += [np.array([n_empty, n_full], "<i4").tobytes(), vals.tobytes()]
        img[p + n_empty:p + n_empty + n_full] = np.maximum(vals, 0)
        p += n_empty + n_full
    data = b"".join(parts)
    path.write_bytes(data)
    return data, img.reshape(h, w)


def test_generated_depth_files_decode_as_the_reference(tmp_path):
    rng = np.random.default_rng(7)
    for k, (h, w) in enumerate([(480, 640), (1, 1), (37, 53)]):
        path = tmp_path / f"frame_{k:05d}_depth.bin"
        _, img = _runs_file(path, rng, h, w)
        out, runs = read_biwi_depth(path, return_runs=True)
        ref, ref_runs = read_biwi_depth_reference(path, return_runs=True)
        assert np.array_equal(out, img) and np.array_equal(ref, img) and runs == ref_runs > 0
        assert out.dtype == np.float32 and out.shape == (h, w)


def test_damaged_files_give_the_references_error(tmp_path, seq_dir):
    rng = np.random.default_rng(3)
    good = (seq_dir / "frame_00003_depth.bin").read_bytes()
    cases = [good[:n] for n in (0, 7, 12, 20, 1000, 50_000, len(good) - 1)]
    cases += [np.array(v, "<i4").tobytes() for v in ([640, 480, 10, 5], [640, 480, 307199, 5], [640, 480, 0, 0],
                                                      [640, 480, -3, 4], [640, 480, 2 ** 31 - 1, 2 ** 31 - 1])]
    for _ in range(20):  # flipped bytes in the run table
        b = bytearray(good)
        for i in rng.integers(8, 2000, 3):
            b[i] = int(rng.integers(0, 256))
        cases.append(bytes(b))
    n_errors = 0
    for k, data in enumerate(cases):
        path = tmp_path / f"frame_{k:05d}_depth.bin"
        path.write_bytes(data)
        try:
            ref = read_biwi_depth_reference(path)
        except DataError as e:
            n_errors += 1
            with pytest.raises(DataError) as got:
                read_biwi_depth(path)
            assert str(got.value) == str(e)
        else:
            assert np.array_equal(read_biwi_depth(path), ref)
    assert n_errors >= 12  # every truncation and every bad header above, and some flipped tables


def test_the_kernels_are_compiled_without_the_gil(seq_dir):
    """The kernels run in the frame-reader threads beside the frame loop: compiled with ``nogil`` (how much
    the loop's thread gains is the bench's to measure, docs/analysis.md "Speed"), and cached."""
    from nodgaze.headpose.io import biwi, registration

    read_biwi_depth(seq_dir / "frame_00003_depth.bin")  # compiled (or loaded from the cache) by now
    for kernel in (registration._register_kernel, biwi._scan_runs, biwi._fill_runs):
        assert kernel.targetoptions.get("nogil") is True and kernel.targetoptions.get("cache") is not False
        assert kernel.signatures, kernel  # it ran


@pytest.mark.parametrize("kind", ["rgb", "grey", "rgba", "rgb16", "palette"])
def test_the_rgb_read_equals_the_swapped_bgr_read(tmp_path, seq_dir, kind):
    """The readers decode the RGB image as RGB (cv2.IMREAD_COLOR_RGB) instead of BGR and a channel swap:
    the same pixels for every kind of PNG an RGB folder may hold, and for the real BIWI frame."""
    import cv2
    from PIL import Image

    from nodgaze.headpose.io.biwi import _read_rgb
    from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder, write_rgbd_frame

    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (24, 32, 3), dtype=np.uint8)
    d = tmp_path / "seq"
    write_rgbd_frame(d, "0000", img, np.full((24, 32), 900.0))
    (d / "intrinsics.yaml").write_text("fx: 40.0\nfy: 40.0\ncx: 15.5\ncy: 11.5\nwidth: 32\nheight: 24\n")
    p = d / "rgb" / "0000.png"
    if kind == "grey":
        cv2.imwrite(str(p), img[..., 0])
    elif kind == "rgba":
        cv2.imwrite(str(p), np.dstack([img, img[..., :1]]))
    elif kind == "rgb16":
        cv2.imwrite(str(p), img.astype(np.uint16) * 257 + rng.integers(0, 257, img.shape).astype(np.uint16))
    elif kind == "palette":
        Image.fromarray(img).quantize(16).save(p)
    swapped = cv2.cvtColor(cv2.imread(str(p), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    seq = read_rgbd_folder(d, on_error="raise")
    assert np.array_equal(seq.frames[0].rgb, swapped) and np.array_equal(seq.frames.rgb_frame(0)[0], swapped)
    assert np.array_equal(_read_rgb(p), swapped)
    png = seq_dir / "frame_00003_rgb.png"
    assert np.array_equal(_read_rgb(png), cv2.cvtColor(cv2.imread(str(png), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB))
