"""MPIIGaze Data/Normalized .mat + evaluation lists: decoded values, conventions, bad input (docs/datasets.md)."""

from __future__ import annotations

import numpy as np
import pytest
from writers import write_mpiigaze

from nodgaze.core.errors import DataError
from nodgaze.data.mpiigaze import mpiigaze_head_pitchyaw, read_mpiigaze
from nodgaze.geometry import rodrigues_to_rotation_matrix


def test_head_pose_convention_frontal_is_zero_and_matches_mpiigaze_formula():
    assert np.allclose(mpiigaze_head_pitchyaw([0.0, 0.0, 0.0]), [0.0, 0.0], atol=1e-12)
    rng = np.random.default_rng(0)
    rv = rng.normal(0, 0.3, (20, 3))
    M = rodrigues_to_rotation_matrix(rv)
    # MPIIGaze's own code: pitch = asin(M[1,2]), yaw = atan2(M[0,2], M[2,2])
    ref = np.stack([np.arcsin(M[:, 1, 2]), np.arctan2(M[:, 0, 2], M[:, 2, 2])], -1)
    assert np.allclose(mpiigaze_head_pitchyaw(rv), ref, atol=1e-12)
    # a rotation of +0.3 rad about the camera y axis turns the face to the camera's -x: yaw +0.3
    assert np.allclose(mpiigaze_head_pitchyaw([0.0, 0.3, 0.0]), [0.0, 0.3], atol=1e-12)


def test_reads_eval_subset_with_known_values(tmp_path):
    labels = write_mpiigaze(tmp_path)
    s = read_mpiigaze(tmp_path)
    assert len(s) == 2 * 2 * 2 * 4 and s.image_shape == (36, 60) and s.images.dtype == np.uint8
    assert s.subject_names == ["p00", "p01"] and s.meta["num_skipped"] == 0
    # first list line: day01/0001.jpg left -> gaze pitch/yaw as written, head from pose [0, 0, 0]
    py, img = labels[("p00", "day01", "left", 0)]
    assert np.allclose(s.gaze[0], py, atol=1e-6) and np.allclose(s.head[0], [0, 0], atol=1e-7)
    assert np.array_equal(s.images[0], img)
    # sample 3 of day01, left: pose [0, 0.1, 0] -> head yaw 0.1
    assert np.allclose(s.head[2], [0.0, 0.1], atol=1e-6)
    # right eyes come mirrored: image flipped, gaze and head yaw negated
    k = 4  # day01/0001.jpg right
    py_r, img_r = labels[("p00", "day01", "right", 0)]
    assert np.array_equal(s.images[k], img_r[:, ::-1]) and np.allclose(s.gaze[k], [py_r[0], -py_r[1]], atol=1e-6)
    assert not s.has_landmarks.any() and s.has_gaze.all()


def test_without_mirroring_and_all_samples(tmp_path):
    labels = write_mpiigaze(tmp_path, people=("p03",), days=("day01",), with_filenames=False)
    s = read_mpiigaze(tmp_path, use_eval_subset=False, mirror_right=False, eyes=["right"])
    assert len(s) == 4
    py, img = labels[("p03", "day01", "right", 1)]
    assert np.allclose(s.gaze[1], py, atol=1e-6) and np.array_equal(s.images[1], img)


def test_missing_folder_lists_layout(tmp_path):
    with pytest.raises(DataError, match=r"(?s)Data/Normalized.*Expected layout:.*day01\.mat"):
        read_mpiigaze(tmp_path / "nope")


def test_truncated_mat_names_file_and_skip_counts(tmp_path):
    write_mpiigaze(tmp_path, people=("p00",))
    mat = tmp_path / "Data" / "Normalized" / "p00" / "day02.mat"
    mat.write_bytes(mat.read_bytes()[:300])
    with pytest.raises(DataError, match=r"day02\.mat: not a readable MATLAB"):
        read_mpiigaze(tmp_path)
    s = read_mpiigaze(tmp_path, on_error="skip")
    # day02's 8 list lines each name a missing day: 8 skipped rows + 1 unreadable file
    assert len(s) == 8 and s.meta["num_skipped"] == 9
    assert any("day02.mat" in m for m in s.meta["skipped"])


def test_wrong_image_size_and_bad_list_row(tmp_path):
    import scipy.io

    write_mpiigaze(tmp_path, people=("p00",), days=("day01",))
    mat = tmp_path / "Data" / "Normalized" / "p00" / "day01.mat"
    scipy.io.savemat(str(mat), {"data": {e: {"gaze": np.ones((4, 3)), "image": np.zeros((4, 36, 50), np.uint8),
                                             "pose": np.zeros((4, 3))} for e in ("left", "right")}})
    with pytest.raises(DataError, match=r"day01\.mat: data\.left\.image has shape \(4, 36, 50\)"):
        read_mpiigaze(tmp_path)
    write_mpiigaze(tmp_path, people=("p00",), days=("day01",), eval_lines=["day01/0001.jpg left", "day01/0009.jpg left"])
    with pytest.raises(DataError, match=r"p00\.txt \(row 2\): 0009\.jpg not among"):
        read_mpiigaze(tmp_path)


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_mpiigaze.py)

def test_fuzz_regression_lying_element_size_is_refused_before_allocation(tmp_path):
    """A tag announcing 2 GB made scipy allocate 2 GB before failing to read (peak traced 2096 MB)."""
    import struct
    import tracemalloc

    from nodgaze.data.mpiigaze import load_day

    write_mpiigaze(tmp_path, people=("p00",), days=("day01",), n=2)
    mat = tmp_path / "Data" / "Normalized" / "p00" / "day01.mat"
    data = bytearray(mat.read_bytes())
    data[132:136] = struct.pack("<I", 2**31)  # the first variable's size
    mat.write_bytes(bytes(data))
    tracemalloc.start()
    try:
        with pytest.raises(DataError, match=r"day01.mat: not a readable MATLAB .mat file \(element at byte 128 "
                                            r"declares 2147483648 bytes"):
            load_day(mat)
        assert tracemalloc.get_traced_memory()[1] < 20 * 2**20
    finally:
        tracemalloc.stop()


def test_fuzz_regression_compressed_and_nested_sizes_are_bounded(tmp_path):
    """Inside a compressed variable too: the inflated elements are checked, dims that promise more
    elements than the bytes can hold are refused (a cell array of 10^6 x 10^6)."""
    import io
    import struct

    import scipy.io

    from nodgaze.data.mpiigaze import load_day

    p = tmp_path / "day01.mat"
    cell = np.empty((1, 1), dtype=object)
    cell[0, 0] = np.zeros(1)
    scipy.io.savemat(str(p), {"data": cell}, do_compression=False)
    data = bytearray(p.read_bytes())
    at = data.index(struct.pack("<iiii", 5, 8, 1, 1))  # the dims sub-element (int32, 8 bytes): 1 x 1
    data[at + 8:at + 16] = struct.pack("<ii", 10**6, 10**6)
    p.write_bytes(bytes(data))
    with pytest.raises(DataError, match=r"declares dimensions \[1000000, 1000000\]"):
        load_day(p)
    buf = io.BytesIO()
    scipy.io.savemat(buf, {"data": np.zeros((3, 3))}, do_compression=True)
    comp = bytearray(buf.getvalue())
    comp[140:] = b"\x00" * (len(comp) - 140)  # a corrupt zlib stream
    p.write_bytes(bytes(comp))
    with pytest.raises(DataError, match=r"corrupt compressed variable at byte 128"):
        load_day(p)


@pytest.mark.parametrize("value", ["not an array", {"a": 1.0}, np.ones((2, 3)) + 1j])
def test_fuzz_regression_wrong_typed_fields(tmp_path, value):
    """A string / struct / complex gaze was a raw ValueError / TypeError (or silently dropped imaginary)."""
    import scipy.io

    from nodgaze.data.mpiigaze import load_day

    eye = {"gaze": np.ones((2, 3)), "image": np.zeros((2, 36, 60), np.uint8), "pose": np.zeros((2, 3))}
    p = tmp_path / "day01.mat"
    scipy.io.savemat(str(p), {"data": {"left": {**eye, "gaze": value}, "right": eye}})
    with pytest.raises(DataError, match=r"day01.mat: data.left.gaze is not a real numeric array"):
        load_day(p)


def test_fuzz_regression_duplicate_and_latin1_list_rows(tmp_path):
    lines = ["day01/0001.jpg left", "day01/0002.jpg left", "day01/0001.jpg left"]
    write_mpiigaze(tmp_path, people=("p00",), days=("day01",), n=2, eval_lines=lines)
    with pytest.raises(DataError, match=r"p00.txt \(row 3\): day01/0001.jpg left is listed twice \(first at row 1\)"):
        read_mpiigaze(tmp_path)
    s = read_mpiigaze(tmp_path, on_error="skip")
    assert len(s) == 2 and s.meta["num_skipped"] == 1
    lst = tmp_path / "Evaluation Subset" / "sample list for eye image" / "p00.txt"
    lst.write_bytes(b"day01/0001.jpg left\nday01/0002.jpg l\xe9ft\n")  # was a raw UnicodeDecodeError
    with pytest.raises(DataError, match=r"p00.txt \(row 2\): not UTF-8 text: byte 36 is 0xe9"):
        read_mpiigaze(tmp_path)
