"""The on-disk cache of synthetic eye sets: ``<cache_dir>/<domain>/<key>/`` (a :class:`nodgaze.core.cache.CacheEntry`).

The key is a hash of every generation parameter and of the code that decides the pixels and labels
(:data:`CODE`), so a code change never serves a stale set. An entry holds ``samples.npz`` (the
``GazeSamples``), ``extra.npz`` (the richer arrays of :class:`~nodgaze.synth.eyeimages.sampleset.EyeSampleSet`)
and ``manifest.json`` (the parameters, fingerprints and checksums); it is verified on reload.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from nodgaze.core.cache import CacheEntry, code_fingerprint
from nodgaze.core.errors import DataError
from nodgaze.core.paths import default_cache_dir as _default_cache_dir
from nodgaze.core.samples import GazeSamples
from nodgaze.synth.eyeimages.sampleset import EyeSampleSet

log = logging.getLogger(__name__)

__all__ = ["CACHE_VERSION", "CODE", "default_cache_dir", "cache_entry", "load_cached", "save_cached"]

CACHE_VERSION = "eyes-v4"  # v4: compiled renderer backend (images differ from v3 by ~0.01-0.08 grey levels)
# modules (relative to src/nodgaze) that decide the pixels and labels of a set
CODE = ("synth/eyeimages/assets.py", "synth/eyeimages/render.py", "synth/eyeimages/kernels.py", "synth/eyeimages/sampling.py",
        "synth/eyeimages/pool.py",
        "synth/eyeimages/effects.py", "synth/eyeimages/dataset.py", "eyes/crop.py", "eyes/eyeball.py", "eyes/layout.py")


def default_cache_dir() -> Path:
    """``<repo>/data/cache/synth_eyes`` (conf/paths: ``cache_dir`` = ``data/cache``)."""
    return _default_cache_dir("synth_eyes")


def cache_entry(cache_dir, domain: str, params: dict) -> CacheEntry:
    """The entry of the set generated with ``params`` (every generation parameter)."""
    cdir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    return CacheEntry(cdir, domain, {"version": CACHE_VERSION, **params}, [code_fingerprint(*CODE)], key_length=20)


def load_cached(entry: CacheEntry) -> EyeSampleSet | None:
    """The cached set, or None when the entry is missing or fails verification (the reason is logged)."""
    reason = entry.verify()
    if reason is not None:
        if reason != "no cache":
            log.warning("synthetic-eyes cache %s rebuilt: %s", entry.folder, reason)
        return None
    samples = GazeSamples.load_npz(entry.path("samples.npz"))
    path = entry.path("extra.npz")
    try:
        z = np.load(path, allow_pickle=False)
        arrays = {k: z[k] for k in z.files if k != "meta"}
        samples.meta = json.loads(str(z["meta"]))
    except (OSError, KeyError, ValueError) as e:
        raise DataError(path, f"not a readable synthetic-eyes cache ({e})") from e
    samples.meta["cache"] = str(entry.folder)
    return EyeSampleSet(samples=samples, arrays=arrays)


def save_cached(entry: CacheEntry, s: EyeSampleSet) -> None:
    with entry.build(num_samples=len(s.samples)) as tmp:
        s.samples.save_npz(tmp / "samples.npz")
        np.savez_compressed(tmp / "extra.npz", **s.arrays, meta=np.array(json.dumps(s.samples.meta)))
