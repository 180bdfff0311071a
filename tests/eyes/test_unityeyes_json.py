"""UnityEyes JSON: exact write/read, the real fixtures, conversions to the project conventions (thesis §5.3)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.geometry import vector_to_pitchyaw
from nodgaze.synth.eyeimages import EyeParams, EyeRenderer
from nodgaze.eyes.unityeyes_json import (dumps_unityeyes, pitchyaw_to_unity_head_pose, read_unityeyes_json,
                                                record_from_render, unity_head_pose_to_pitchyaw,
                                                write_unityeyes_json)


@pytest.fixture(scope="module")
def fixture_1(shared_dir):
    return shared_dir / "fixtures" / "unityeyes" / "1.json"


def test_fixture_1_values(fixture_1):
    r = read_unityeyes_json(fixture_1)
    assert r.image_height == 480 and r.fmt == "unityeyes"
    assert r.interior_margin.shape == (16, 2) and r.caruncle.shape == (7, 2) and r.iris.shape == (32, 2)
    # "(371.4855, 296.4230, 8.8595)" -> y_image = 480 - 296.4230
    np.testing.assert_allclose(r.interior_margin[0], [371.4855, 183.5770], atol=1e-9)
    assert r.interior_margin_depth[0] == pytest.approx(8.8595)
    # look_vec (0.3404, 0.3879, -0.8566) in Unity camera coords (y up) -> up and towards image right
    np.testing.assert_allclose(np.degrees(r.gaze), [22.8227, -21.6721], atol=1e-3)
    np.testing.assert_allclose(r.head_pose_deg, [355.077, 203.8451, 0.0])
    np.testing.assert_allclose(np.degrees(r.head), [4.923, -23.8451], atol=1e-9)
    assert r.pupil_size == pytest.approx(0.1020631) and r.iris_texture == "eyeball_brown"
    assert r.skin_texture == "f02_color" and len(r.shape_coeffs) == 20
    assert r.lighting["light_rotation"] == "(30.0, 248.5, 0.0)"
    # iris centre = mean of the 32 contour points; with gaze up it sits above the lid centre
    assert r.iris_center[1] < r.interior_margin[:, 1].mean()
    assert r.landmarks17.shape == (17, 2)
    assert read_unityeyes_json(fixture_1, image_height=600).interior_margin[0, 1] == pytest.approx(303.577)


def test_fixture_1_rewrites_byte_exact(fixture_1, tmp_path):
    r = read_unityeyes_json(fixture_1)
    assert dumps_unityeyes(r) == fixture_1.read_text()
    out = write_unityeyes_json(tmp_path / "1.json", r)
    assert out.read_bytes() == fixture_1.read_bytes()


def test_unityeyes2_fixtures(shared_dir):
    files = sorted((shared_dir / "fixtures" / "unityeyes2").glob("*.json"))
    assert len(files) == 10
    r = read_unityeyes_json(files[0])  # 30.json, with 30.jpg beside it (640x480)
    assert r.fmt == "unityeyes2" and r.image_height == 480 and r.interior_margin is None
    np.testing.assert_allclose(r.look_vec, [-0.0727, 0.3894, -0.9182])
    np.testing.assert_allclose(r.iris_center_raw, [0.0, 0.6135, 9.9723])
    assert np.degrees(r.gaze[0]) == pytest.approx(-22.92, abs=0.01)  # looking down
    for f in files:
        assert dumps_unityeyes(read_unityeyes_json(f)) == f.read_text()


def test_renderer_json_loads_through_the_same_reader(tmp_path, shared_dir):
    renderer = EyeRenderer(shared_dir)
    p = EyeParams(shape=renderer.assets.coeff_std * 0.5, eye_pitchyaw=np.radians([10.0, -15.0]),
                  head_pitchyaw=np.radians([5.0, 12.0]), iris="green", skin="m03")
    out = renderer.render(p)
    path = write_unityeyes_json(tmp_path / "7.json", record_from_render(out, p))
    r = read_unityeyes_json(path)
    np.testing.assert_allclose(r.interior_margin, out.full_landmarks_2d[:16], atol=6e-5)
    np.testing.assert_allclose(r.iris_center, out.full_iris_center_2d, atol=6e-5)
    np.testing.assert_allclose(r.gaze, vector_to_pitchyaw(out.optical_axis), atol=2e-4)
    np.testing.assert_allclose(r.head, np.radians([5.0, 12.0]), atol=1e-5)
    assert np.all((r.head_pose_deg >= 0) & (r.head_pose_deg < 360))
    assert r.iris_texture == "eyeball_green" and r.skin_texture == "m03_color"
    # written -> read -> written is a fixed point
    assert dumps_unityeyes(r) == path.read_text()


def test_head_pose_conversion_round_trip():
    for py in [(0.0, 0.0), (0.3, -0.5), (-0.2, 0.7)]:
        hp = pitchyaw_to_unity_head_pose(py)
        assert np.all((hp >= 0) & (hp < 360))
        np.testing.assert_allclose(unity_head_pose_to_pitchyaw(hp), py, atol=1e-12)
    np.testing.assert_allclose(pitchyaw_to_unity_head_pose((0.0, 0.0)), [0.0, 180.0, 0.0])


def test_bad_json_names_the_file(tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text('{ "interior_margin_2d": [ "(1, 2')
    with pytest.raises(DataError, match="broken.json"):
        read_unityeyes_json(bad)
    wrong = tmp_path / "wrong.json"
    wrong.write_text('{"interior_margin_2d": ["(1.0, 2.0)"]}')
    with pytest.raises(DataError, match="interior_margin_2d"):
        read_unityeyes_json(wrong)
    with pytest.raises(DataError, match="head_pose"):
        (tmp_path / "hp.json").write_text('{"head_pose": "(400.0, 0.0, 0.0)"}')
        read_unityeyes_json(tmp_path / "hp.json")
    with pytest.raises(DataError, match="missing.json"):
        read_unityeyes_json(tmp_path / "missing.json")


def test_malformed_numbers_fail_fast_without_backtracking(tmp_path):
    """Regression: the tuple regex backtracked exponentially (6 bad items took ~2 s)."""
    import time

    bad = "(" + ", ".join(["123456789012"] * 200) + ", 1.2.3)"
    path = tmp_path / "1.json"
    path.write_text('{"interior_margin_2d": ["%s"]}' % bad)
    t0 = time.perf_counter()
    with pytest.raises(DataError, match=r"1\.json: interior_margin_2d.*expected a string '\(x, y, \.\.\.\)'"):
        read_unityeyes_json(path)
    assert time.perf_counter() - t0 < 0.5


# ---- regressions found by the fuzz suite (tests/fuzz/test_fuzz_unityeyes.py)

@pytest.mark.parametrize("text,match", [
    ("[" * 100_000 + "]" * 100_000, "nested too deeply"),  # was a raw RecursionError
    ('{"head_pose": ' + "9" * 5000 + "}", "Exceeds the limit"),  # was a raw ValueError (int digits)
    ('{"eye_details": {"look_vec": "(1e999, 0, 0, 0)"}}', r"look_vec: a number out of range"),  # was inf
    ('{"eye_details": {"look_vec": "(0, 0, 0, 0)"}}', r"look_vec: a zero vector"),  # was gaze NaN
    ('{"ground_truth": {"gaze_vec": "(0.0000, 0.0000, 0.0000, 0.0000)"}}', r"gaze_vec: a zero vector"),
    ('{"eye_details": {"pupil_size": "NaN"}}', r"pupil_size: expected a finite number"),
    ('{"iris_2d": ["(1, 2, 3)"]}', r"iris_2d: expected 32 points, got 1"),  # made landmarks17 (2, 2)
])
def test_fuzz_regression_bad_values(tmp_path, text, match):
    p = tmp_path / "1.json"
    p.write_text(text)
    with pytest.raises(DataError, match=r"1\.json: .*" + match):
        read_unityeyes_json(p)


def test_fuzz_regression_latin1_json(tmp_path):
    p = tmp_path / "1.json"
    p.write_bytes(b'{"eye_details": {"iris_texture": "\xe9"}}')
    with pytest.raises(DataError, match=r"1\.json \(row 1\): not UTF-8 text: byte 34 is 0xe9"):
        read_unityeyes_json(p)
