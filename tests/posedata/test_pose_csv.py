"""Pose-sequence and gesture CSVs in the exact docs/conventions.md format; bad input names file and row."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.posedata.pose_csv import (POSE_COLUMNS, Gesture, PoseSequence, read_gestures_csv, read_pose_csv,
                                   write_gestures_csv, write_pose_csv)
from nodgaze.geometry import euler_to_rotation_matrix

HEADER = "frame,time_s,tracked,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz"


def _seq(n=6):
    R = euler_to_rotation_matrix(np.linspace(0, 0.4, n), np.linspace(-0.2, 0.1, n), np.linspace(0, 0.05, n))
    t = np.column_stack([np.linspace(0, 10, n), np.full(n, -20.0), np.full(n, 1000.0)])
    return R, t


def _row(frame, tracked=1, R=np.diag([1.0, -1.0, -1.0]), t=(0.0, 0.0, 900.0), time=None):
    vals = [frame, f"{frame / 30 if time is None else time:.6f}", tracked] + list(np.ravel(R)) + list(t)
    return ",".join(str(v) for v in vals)


def test_header_is_exactly_spec_8():
    assert ",".join(POSE_COLUMNS) == HEADER


def test_round_trip(tmp_path):
    R, t = _seq()
    tracked = np.array([1, 1, 0, 1, 1, 1], bool)
    p = write_pose_csv(tmp_path / "a.pose.csv", R=R, t=t, tracked=tracked)
    assert p.read_text().splitlines()[0] == HEADER
    s = read_pose_csv(p)
    assert s.name == "a" and list(s.frame) == list(range(6)) and list(s.tracked) == list(tracked)
    np.testing.assert_allclose(s.R[tracked], R[tracked], atol=1e-8)
    np.testing.assert_allclose(s.t[tracked], t[tracked], atol=1e-4)
    assert np.isnan(s.R[2]).all() and np.isnan(s.t[2]).all()
    np.testing.assert_allclose(s.time_s, np.arange(6) / 30.0, atol=1e-6)
    # PoseSequence form and re-read are identical
    write_pose_csv(tmp_path / "b.pose.csv", s)
    s2 = read_pose_csv(tmp_path / "b.pose.csv")
    np.testing.assert_allclose(s2.R[tracked], s.R[tracked], atol=1e-9)


def _write(tmp_path, lines, name="bad.pose.csv"):
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("lines,row,words", [
    (["frame,time_s,tracked,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty"], 1, "missing column(s) tz"),
    ([HEADER, _row(0), _row(1, R=np.diag([1.0, -1.0, -1.2]))], 3, "not orthonormal"),
    ([HEADER, _row(0), _row(1), _row(2, t=(float("nan"), 0, 900))], 4, "NaN"),
    ([HEADER, _row(0), "1,0.03,1,1,0,0,0,-1,0,0,0,-1,abc,0,900"], 3, "not a number"),
    ([HEADER, _row(0), _row(1, tracked=2)], 3, "tracked must be 0 or 1"),
    ([HEADER, _row(0), _row(2), _row(1)], 4, "strictly ascending"),
    ([HEADER, _row(0), "1,0.03,1,1,0,0"], 3, "expected 15 values"),
])
def test_bad_pose_csv_names_file_and_row(tmp_path, lines, row, words):
    p = _write(tmp_path, lines)
    with pytest.raises(DataError) as e:
        read_pose_csv(p)
    assert e.value.row == row and str(p) in str(e.value) and words in str(e.value)


def test_untracked_rows_may_hold_nan_and_gaps_are_filled(tmp_path):
    nan_row = "2,0.066667,0," + ",".join(["nan"] * 12)
    p = _write(tmp_path, [HEADER, _row(0), _row(1), nan_row, _row(5), _row(6)], "g.pose.csv")
    s = read_pose_csv(p)
    assert list(s.frame) == [0, 1, 2, 3, 4, 5, 6]
    assert list(s.tracked) == [True, True, False, False, False, True, True]
    np.testing.assert_allclose(s.time_s[3], 0.1, atol=1e-6)  # interpolated
    with pytest.raises(DataError) as e:
        read_pose_csv(p, gaps="error")
    assert e.value.row == 5 and "gap" in str(e.value)


def test_rounded_rotation_is_reorthonormalised(tmp_path):
    R = euler_to_rotation_matrix(0.3, 0.2, 0.1)
    p = _write(tmp_path, [HEADER, _row(0, R=np.round(R, 4))], "r.pose.csv")
    s = read_pose_csv(p)
    np.testing.assert_allclose(s.R[0].T @ s.R[0], np.eye(3), atol=1e-12)


def test_gestures_round_trip_and_errors(tmp_path):
    p = write_gestures_csv(tmp_path / "a.gestures.csv", [Gesture(30, 55, "nod", "obvious"), (3, 9, "shake", "subtle")])
    assert p.read_text().splitlines()[0] == "start_frame,end_frame,label,strength"
    g = read_gestures_csv(p)
    assert g == [Gesture(3, 9, "shake", "subtle"), Gesture(30, 55, "nod", "obvious")]
    for body, words in (("5,3,nod,obvious", "end_frame 3 < start_frame 5"), ("1,3,wave,obvious", "label 'wave'"),
                        ("1,3,nod,big", "strength 'big'"), ("a,3,nod,obvious", "integers")):
        q = tmp_path / "b.gestures.csv"
        q.write_text("start_frame,end_frame,label,strength\n0,1,nod,subtle\n" + body + "\n")
        with pytest.raises(DataError) as e:
            read_gestures_csv(q)
        assert e.value.row == 3 and words in str(e.value)
    q.write_text("start,end,label,strength\n")
    with pytest.raises(DataError, match="missing column"):
        read_gestures_csv(q)


def test_pose_sequence_fps_and_select():
    R, t = _seq()
    s = PoseSequence(np.arange(6), np.arange(6) / 25.0, np.ones(6, bool), R, t)
    assert abs(s.fps - 25.0) < 1e-9 and len(s.select(slice(1, 3))) == 2


def test_a_mistyped_frame_number_is_refused_not_filled(tmp_path):
    """Regression: one frame number of 1e9 used to ask for a row per missing frame (gigabytes)."""
    path = tmp_path / "x.pose.csv"
    path.write_text("\n".join([HEADER, _row(0), _row(1), _row(1_000_000_000, time=2.0)]) + "\n")
    with pytest.raises(DataError, match=r"x\.pose\.csv \(row 4\): frame number jumps by more than 16384"):
        read_pose_csv(path)
    path.write_text("\n".join([HEADER, _row(0), _row(101, time=2.0)]) + "\n")
    with pytest.raises(DataError, match="more than 100 frames"):
        read_pose_csv(path, max_gap=100)
    assert len(read_pose_csv(path, max_gap=101).frame) == 102


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_pose_csv.py)

def test_fuzz_regression_frame_beyond_int64_and_bad_encodings(tmp_path):
    p = tmp_path / "a.pose.csv"
    p.write_text("\n".join([HEADER, _row(0), _row("1e300", time=1.0)]) + "\n")  # as int64 it wrapped to -2^63
    with pytest.raises(DataError, match=r"a.pose.csv \(row 3\): frame number out of range"):
        read_pose_csv(p)
    p.write_bytes(("\n".join([HEADER, _row(0)]) + "\n").encode("utf-16"))
    with pytest.raises(DataError, match=r"a.pose.csv \(row 1\): UTF-16"):
        read_pose_csv(p)
    g = tmp_path / "a.gestures.csv"
    g.write_bytes(b"start_frame,end_frame,label,strength\n1,2,nod,obvious\n3,4,n\x00d,subtle\n")
    with pytest.raises(DataError, match=r"a.gestures.csv \(row 3\): NUL byte at byte 58"):
        read_gestures_csv(g)
    g.write_bytes(b"\xef\xbb\xbfstart_frame,end_frame,label,strength\n1,2,nod,obvious\n")  # a BOM is fine
    assert read_gestures_csv(g) == [Gesture(1, 2, "nod", "obvious")]


def test_appended_pose_csv_is_the_written_one(tmp_path):
    from nodgaze.posedata.pose_csv import PoseCsvAppender, write_pose_csv

    R, t = _seq(7)
    tracked = np.array([1, 1, 0, 1, 1, 1, 0], bool)
    R[~tracked], t[~tracked] = np.nan, np.nan
    f = np.arange(7)
    whole = write_pose_csv(tmp_path / "whole.pose.csv", frame=f, time_s=f / 30, tracked=tracked, R=R, t=t)
    app = PoseCsvAppender(tmp_path / "parts.pose.csv")
    assert (tmp_path / "parts.pose.csv").read_text() == HEADER + "\n"  # the header is there at once
    for a, b in ((0, 3), (3, 3), (3, 7)):
        app.append(f[a:b], f[a:b] / 30, tracked[a:b], R[a:b], t[a:b])
    with pytest.raises(ValueError, match="ascending"):
        app.append([6], [0.2], [True], R[:1], t[:1])
    app.close()
    assert (tmp_path / "parts.pose.csv").read_text() == whole.read_text()
