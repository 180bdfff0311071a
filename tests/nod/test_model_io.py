"""Nod model files: skops, a trusted-types list, clear errors; the shipped default model."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.nod.model_io import FORMAT, load_model, save_model, shipped_model_path
from nodgaze.synth.motion import MotionConfig, generate_dataset


@pytest.fixture(scope="module")
def small_detector():
    from nodgaze.nod.detector import NodDetector

    ds = generate_dataset(3, MotionConfig(duration_s=40.0, shake_rate=(3.0, 3.0)), seed=1)
    det = NodDetector(kernel="linear", grid={"linear": {"C": [0.1]}}, cv=2, max_pos=300, classes=("nod", "shake"))
    return det.fit([d.pose for d in ds], [d.gestures for d in ds]), ds


def test_roundtrip_predicts_the_same(small_detector, tmp_path):
    det, ds = small_detector
    p = save_model(tmp_path / "m.skops", det, {"m": 3}, info={"trained_on": "test"})
    back = load_model(p, bundle=True)
    assert back["format"] == FORMAT and back["info"]["trained_on"] == "test" and back["online"] is None
    np.testing.assert_array_equal(back["detector"].predict(ds[0].pose), det.predict(ds[0].pose))


def test_pickles_and_foreign_types_are_refused(small_detector, tmp_path):
    import joblib
    import skops.io as sio

    from nodgaze.posedata.pose_csv import Gesture

    det, _ = small_detector
    joblib.dump({"detector": det}, tmp_path / "old.joblib")
    with pytest.raises(DataError, match="not a skops model archive"):
        load_model(tmp_path / "old.joblib")
    sio.dump({"format": FORMAT, "detector": det, "extra": Gesture(1, 2, "nod")}, tmp_path / "foreign.skops")
    with pytest.raises(DataError, match="nodgaze.posedata.pose_csv.Gesture"):
        load_model(tmp_path / "foreign.skops")
    (tmp_path / "broken.skops").write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(DataError, match="broken.skops"):
        load_model(tmp_path / "broken.skops")
    with pytest.raises(DataError, match="no such model file"):
        load_model(tmp_path / "missing.skops")


def test_shipped_model_is_the_selected_one():
    b = load_model(shipped_model_path(), bundle=True)
    det, online = b["detector"], b["online"]
    sel = b["info"]["selection"]
    assert det.features == sel["selected_features"] and det.kernel == sel["selected_kernel"]
    assert det.threshold_on == sel["selected_threshold_on"] and online.causal and not det.causal
    assert list(det.classes_) == ["none", "nod", "shake"] and b["info"]["trained_on"]["settings"]
    assert "test_mix" not in b["info"]["trained_on"]["settings"]
    assert shipped_model_path().stat().st_size < 2_000_000


def test_shipped_model_version_hash_and_training_command():
    """The shipped file is the one docs/nod.md names: its version, sha256 and the command that trained it."""
    from nodgaze.nod.model_io import MODEL_VERSION, SHIPPED_SHA256, sha256_of

    b = load_model(shipped_model_path(), bundle=True)
    assert b["version"] == MODEL_VERSION and sha256_of(shipped_model_path()) == SHIPPED_SHA256
    info = b["info"]
    assert info["command"].startswith("python evaluate.py experiment=nod_crossgen") and info["git_commit"]
    assert info["positives"] == b["detector"].positives
