"""The preprocessing cache: deterministic, manifest with checksums, verified on reload, rebuilt on change."""

from __future__ import annotations

import json

import numpy as np
import pytest
from writers import write_mpiigaze, write_utmultiview

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.data.sources import load_dataset


def test_build_then_verified_reload_same_samples(tmp_path):
    write_utmultiview(tmp_path / "ut", people=("s00", "s01"), groups=1)
    cache = tmp_path / "cache"
    a = load_dataset("utmultiview", tmp_path / "ut", {"eyes": ["left"]}, cache_dir=cache)
    assert a.meta["cache"] == "built"
    folder = next((cache / "utmultiview").iterdir())
    man = json.loads((folder / "manifest.json").read_text())
    assert man["num_samples"] == len(a) == 6 and man["num_subjects"] == 2 and man["num_skipped"] == 0
    assert {s["path"] for s in man["sources"]} >= {"s00/test/000_left.csv", "s00/test/000_left.zip"}
    assert all(len(s["sha256"]) == 64 for s in man["sources"]) and man["code_version"]
    b = load_dataset("utmultiview", tmp_path / "ut", {"eyes": ["left"]}, cache_dir=cache)
    assert b.meta["cache"] == "verified" and b.meta["dataset"] == "utmultiview"
    assert np.array_equal(a.images, b.images) and np.array_equal(a.gaze, b.gaze)
    assert b.subject_names == a.subject_names
    # another setting is another cache entry
    c = load_dataset("utmultiview", tmp_path / "ut", {"eyes": ["right"]}, cache_dir=cache)
    assert c.meta["cache"] == "built" and len(list((cache / "utmultiview").iterdir())) == 2


def test_changed_source_or_damaged_cache_is_rebuilt(tmp_path):
    write_utmultiview(tmp_path / "ut", people=("s00",), groups=1)
    cache = tmp_path / "cache"
    load_dataset("utmultiview", tmp_path / "ut", {}, cache_dir=cache)
    csv = tmp_path / "ut" / "s00" / "test" / "000_left.csv"
    text = csv.read_text()
    csv.write_text(text.replace("0.000000,0.100000,0.000000", "0.000000,0.200000,0.000000", 1))  # same size
    s = load_dataset("utmultiview", tmp_path / "ut", {}, cache_dir=cache)
    assert s.meta["cache"].startswith("rebuilt: source") and "000_left.csv changed" in s.meta["cache"]
    assert np.isclose(s.head[1, 1], 0.2, atol=1e-5)
    folder = next((cache / "utmultiview").iterdir())
    npz = folder / "samples.npz"
    npz.write_bytes(npz.read_bytes()[:-10] + b"0123456789")
    s2 = load_dataset("utmultiview", tmp_path / "ut", {}, cache_dir=cache)
    assert s2.meta["cache"] == "rebuilt: samples.npz checksum differs from the manifest"
    write_utmultiview(tmp_path / "ut", people=("s01",), groups=1)  # a new subject appears
    s3 = load_dataset("utmultiview", tmp_path / "ut", {}, cache_dir=cache)
    assert "were added, removed or resized" in s3.meta["cache"] and s3.subject_names == ["s00", "s01"]


def test_skips_are_kept_in_the_manifest(tmp_path):
    write_mpiigaze(tmp_path / "m", people=("p00",))
    mat = tmp_path / "m" / "Data" / "Normalized" / "p00" / "day02.mat"
    mat.write_bytes(mat.read_bytes()[:300])
    cache = tmp_path / "cache"
    a = load_dataset("mpiigaze", tmp_path / "m", {}, on_error="skip", cache_dir=cache)
    b = load_dataset("mpiigaze", tmp_path / "m", {}, on_error="skip", cache_dir=cache)
    assert b.meta["cache"] == "verified" and b.meta["num_skipped"] == a.meta["num_skipped"] == 9
    with pytest.raises(DataError, match="not a readable MATLAB"):
        load_dataset("mpiigaze", tmp_path / "m", {}, on_error="raise", cache_dir=cache)


def test_bad_names():
    with pytest.raises(ConfigError, match="unknown dataset 'nope'"):
        load_dataset("nope", ".")
    with pytest.raises(ConfigError, match="data.on_error"):
        load_dataset("utmultiview", ".", on_error="ignore")


def test_cache_inside_the_dataset_root_is_not_a_source(tmp_path):
    write_utmultiview(tmp_path / "ut", people=("s00",), groups=1)
    cache = tmp_path / "ut" / "cache"
    assert load_dataset("utmultiview", tmp_path / "ut", {}, cache_dir=cache).meta["cache"] == "built"
    assert load_dataset("utmultiview", tmp_path / "ut", {}, cache_dir=cache).meta["cache"] == "verified"
