"""core/cache.py: keys follow config and fingerprints; entries are verified on reload; sources are tracked."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nodgaze.core.cache import CacheEntry, cache_key, code_fingerprint


def test_key_follows_config_and_fingerprints(tmp_path):
    a = CacheEntry(tmp_path, "k", {"n": 1, "xs": (1, 2)}, ["f1"])
    assert a.key == CacheEntry(tmp_path, "k", {"xs": [1, 2], "n": 1}, ["f1"]).key  # canonical JSON
    assert a.key != CacheEntry(tmp_path, "k", {"n": 2, "xs": (1, 2)}, ["f1"]).key
    assert a.key != CacheEntry(tmp_path, "k", {"n": 1, "xs": (1, 2)}, ["f2"]).key
    assert a.folder == tmp_path / "k" / a.key and len(a.key) == 16
    assert cache_key({"n": np.int64(1)}) == cache_key({"n": 1})
    assert code_fingerprint("core/cache.py") != code_fingerprint("core/errors.py")


def test_build_verify_and_damage(tmp_path):
    e = CacheEntry(tmp_path, "k", {"n": 1})
    assert e.verify() == "no cache"
    with e.build(count=3) as tmp:
        np.save(tmp / "x.npy", np.arange(3))
        (tmp / "sub").mkdir()
        (tmp / "sub" / "y.txt").write_text("abc")
    assert e.verify() is None and not list(tmp_path.glob("k/*.tmp*"))
    man = json.loads(e.manifest_path.read_text())
    assert man["count"] == 3 and {o["path"] for o in man["outputs"]} == {"x.npy", "sub/y.txt"}
    (e.folder / "sub" / "y.txt").write_text("abd")  # same size, new content
    assert e.verify() == "sub/y.txt checksum differs from the manifest"
    (e.folder / "sub" / "y.txt").unlink()
    assert e.verify() == "sub/y.txt is missing"


def test_failed_build_leaves_nothing(tmp_path):
    e = CacheEntry(tmp_path, "k", {"n": 1})
    try:
        with e.build() as tmp:
            (tmp / "half").write_text("x")
            raise RuntimeError("interrupted")
    except RuntimeError:
        pass
    assert e.verify() == "no cache" and not list((tmp_path / "k").iterdir())


def test_sources_and_tree_are_verified(tmp_path):
    root = tmp_path / "data"
    root.mkdir()
    (root / "a.csv").write_text("1,2\n")
    cache = tmp_path / "cache"
    e = CacheEntry(cache, "d", {"root": str(root)})
    with e.build(sources=[root / "a.csv"], source_root=root) as tmp:
        (tmp / "out.txt").write_text("ok")
    assert e.verify(source_root=root) is None
    (root / "a.csv").write_text("1,3\n")
    assert "a.csv changed (checksum)" in e.verify(source_root=root)
    (root / "a.csv").write_text("1,2\n")
    (root / "b.csv").write_text("new")
    assert "were added, removed or resized" in e.verify(source_root=root)


def test_every_code_list_names_files_that_exist():
    """A cache's code list left naming a moved module is an error, not a silent hash of the bare name
    (the files moved by issue 21 changed these lists)."""
    from nodgaze.analysis import gazeset
    from nodgaze.data.sources import COMMON_CODE
    from nodgaze.synth import session
    from nodgaze.synth.eyeimages.cache import CODE as EYES_CODE
    from nodgaze.synth.motion.conversation import CODE as MOTION_CODE
    from nodgaze.synth.rgbd import conversation
    from nodgaze.synth.rgbd.generator import CODE as RGBD_CODE

    lists = [COMMON_CODE, EYES_CODE, MOTION_CODE, RGBD_CODE, conversation._code(), session._code(), gazeset._code()]
    for names in lists:
        assert len(code_fingerprint(*names)) == 16
    with pytest.raises(FileNotFoundError, match="analysis/conversation.py is no file"):
        code_fingerprint("core/cache.py", "analysis/conversation.py")
