"""UTMultiview sXX/{test,synth}/NNN_{left,right}.{csv,zip}: decoded values, conventions, bad input."""

from __future__ import annotations

import zipfile

import cv2
import numpy as np
import pytest
from writers import eye_image, write_utmultiview

from nodgaze.core.errors import DataError
from nodgaze.data.utmultiview import read_utmultiview


def test_reads_rows_in_order_with_known_conversion(tmp_path):
    write_utmultiview(tmp_path)
    s = read_utmultiview(tmp_path, eyes=["left"])
    assert len(s) == 3 * 2 * 3 and s.subject_names == ["s00", "s01", "s02"]
    # s00/test/000_left.csv row 2: gaze pitch/yaw (0.1, -0.2), head rvec (0, 0.1, 0) -> head yaw 0.1
    assert np.allclose(s.gaze[1], [0.1, -0.2], atol=1e-5) and np.allclose(s.head[1], [0.0, 0.1], atol=1e-5)
    assert np.array_equal(s.images[1], eye_image(1))  # 00000001.bmp, row 2
    r = read_utmultiview(tmp_path, subjects=["s01"], eyes=["right"])
    assert np.allclose(r.gaze[1], [0.1, 0.2], atol=1e-5) and np.array_equal(r.images[1], eye_image(101)[:, ::-1])


def test_missing_root_and_folder(tmp_path):
    with pytest.raises(DataError, match=r"(?s)UTMultiview folder not found. Expected layout:.*000_left\.csv"):
        read_utmultiview(tmp_path / "none")
    write_utmultiview(tmp_path, people=("s00",))
    with pytest.raises(DataError, match=r"s00/synth: folder missing"):
        read_utmultiview(tmp_path, folders=["synth"])


def test_truncated_csv_and_zip_name_file_and_row(tmp_path):
    write_utmultiview(tmp_path, people=("s00",), groups=1)
    csv = tmp_path / "s00" / "test" / "000_left.csv"
    lines = csv.read_text().splitlines()
    csv.write_text("\n".join(lines[:2] + [lines[2][:25]]) + "\n")
    with pytest.raises(DataError, match=r"000_left\.csv \(row 3\): expected at least 9 values"):
        read_utmultiview(tmp_path, eyes=["left"])
    write_utmultiview(tmp_path, people=("s00",), groups=1)
    z = tmp_path / "s00" / "test" / "000_left.zip"
    z.write_bytes(z.read_bytes()[:200])
    with pytest.raises(DataError, match=r"000_left\.zip: not a readable zip"):
        read_utmultiview(tmp_path, eyes=["left"])
    s = read_utmultiview(tmp_path, on_error="skip")
    assert len(s) == 3 and s.meta["num_skipped"] == 3  # the 3 rows of the broken left archive


def test_wrong_image_size_and_escaping_entry(tmp_path):
    write_utmultiview(tmp_path, people=("s00",), groups=1)
    z = tmp_path / "s00" / "test" / "000_left.zip"
    with zipfile.ZipFile(z, "w") as zf:
        for r in range(3):
            zf.writestr(f"{r:08d}.bmp", cv2.imencode(".bmp", eye_image(r, (40, 60) if r == 1 else (36, 60)))[1].tobytes())
    with pytest.raises(DataError, match=r"000_left\.zip:00000001\.bmp \(row 2\): eye image is 40x60, expected 36x60"):
        read_utmultiview(tmp_path, eyes=["left"])
    s = read_utmultiview(tmp_path, eyes=["left"], on_error="skip")
    assert len(s) == 2 and s.meta["num_skipped"] == 1
    with zipfile.ZipFile(z, "w") as zf:
        zf.writestr("../../evil.bmp", b"x")
        zf.writestr("00000000.bmp", cv2.imencode(".bmp", eye_image(0))[1].tobytes())
    with pytest.raises(DataError, match=r"zip entry '\.\./\.\./evil\.bmp' escapes its folder"):
        read_utmultiview(tmp_path, eyes=["left"])


def _deflated_archive(z, images):
    with zipfile.ZipFile(z, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for r, img in enumerate(images):
            zf.writestr(f"{r:08d}.bmp", img)


def test_corrupt_deflate_stream_is_a_data_error_and_skippable(tmp_path):
    write_utmultiview(tmp_path, people=("s00",), groups=1)
    z = tmp_path / "s00" / "test" / "000_left.zip"
    _deflated_archive(z, [cv2.imencode(".bmp", eye_image(r))[1].tobytes() for r in range(3)])
    with zipfile.ZipFile(z) as zf:
        info = zf.getinfo("00000001.bmp")
    raw = bytearray(z.read_bytes())
    start = info.header_offset + 30 + len(info.filename.encode()) + int.from_bytes(raw[info.header_offset + 28:
                                                                                       info.header_offset + 30], "little")
    raw[start] = 0x07  # BFINAL=1, BTYPE=11: a reserved deflate block type -> zlib.error
    z.write_bytes(bytes(raw))
    with pytest.raises(DataError, match=r"000_left\.zip \(row 2\): 00000001\.bmp: damaged entry \(error"):
        read_utmultiview(tmp_path, eyes=["left"])
    s = read_utmultiview(tmp_path, eyes=["left"], on_error="skip")
    assert len(s) == 2 and s.meta["num_skipped"] == 1


def test_zip_bomb_entry_is_refused_before_it_is_inflated(tmp_path, monkeypatch):
    import nodgaze.data.common as common

    write_utmultiview(tmp_path, people=("s00",), groups=1)
    z = tmp_path / "s00" / "test" / "000_left.zip"
    good = cv2.imencode(".bmp", eye_image(0))[1].tobytes()
    _deflated_archive(z, [good, b"\0" * (common.MAX_ZIP_ENTRY_BYTES + 1), good])
    assert z.stat().st_size < 100_000  # 16 MB of zeros deflate to a few kB
    with pytest.raises(DataError, match=r"00000001\.bmp: declared size 16777217 bytes exceeds the limit"):
        read_utmultiview(tmp_path, eyes=["left"])
    # a header that lies about its size: zipfile stops at the declared size and the CRC check fails
    with zipfile.ZipFile(z) as zf:
        monkeypatch.setattr(zf.getinfo("00000001.bmp"), "file_size", 10)
        with pytest.raises(DataError, match=r"00000001\.bmp: damaged entry \(BadZipFile: Bad CRC-32"):
            common.read_zip_entry(zf, "00000001.bmp", z, max_bytes=1000)


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_utmultiview.py)

@pytest.mark.parametrize("col,value,match", [
    (0, "1e300", "zero or out-of-range gaze vector"),  # its norm overflowed: raw ValueError in the conversion
    (4, "1e300", "head rotation vector longer than 2 pi"),  # gave a NaN head pose
])
def test_fuzz_regression_out_of_range_labels(tmp_path, col, value, match):
    write_utmultiview(tmp_path, people=("s00",), groups=1, rows=2)
    p = tmp_path / "s00" / "test" / "000_left.csv"
    lines = p.read_text().splitlines()
    cells = lines[1].split(",")
    cells[col] = value
    lines[1] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataError, match=r"000_left.csv \(row 2\): " + match):
        read_utmultiview(tmp_path, eyes=("left",))
    s = read_utmultiview(tmp_path, eyes=("left",), on_error="skip")
    assert len(s) == 1 and s.meta["num_skipped"] == 1 and np.isfinite(s.head).all()


def test_fuzz_regression_entry_with_a_huge_image_header(tmp_path):
    """A BMP entry announcing 2^31-1 x 2^31-1 pixels made cv2.imdecode raise cv2.error (raw)."""
    import struct
    import zipfile

    import cv2

    write_utmultiview(tmp_path, people=("s00",), groups=1, rows=1)
    ok, bmp = cv2.imencode(".bmp", eye_image(0))
    bmp = bmp.tobytes()
    with zipfile.ZipFile(tmp_path / "s00" / "test" / "000_left.zip", "w") as zf:
        zf.writestr("00000000.bmp", bmp[:18] + struct.pack("<ii", 2**31 - 1, 2**31 - 1) + bmp[26:])
    with pytest.raises(DataError, match=r"000_left.zip:00000000.bmp \(row 1\): eye image is undecodable"):
        read_utmultiview(tmp_path, eyes=("left",))
