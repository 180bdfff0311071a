"""Dataset sources for DataModules: reader by name, deterministic preprocessing cached under ``data/cache``.

``load_dataset(name, root, reader={...})`` runs the dataset's reader once and stores the result as
``<cache_dir>/<name>/<key>/samples.npz`` with ``manifest.json`` (a :class:`nodgaze.core.cache.CacheEntry`):

- ``params``: reader name, resolved root and reader keyword arguments (the key is their hash together
  with the code version, so another setting or another version of the reader never reuses a cache);
- ``code_version``: package version + SHA-256 of the source files that decide the samples (the reader,
  :mod:`nodgaze.data.common`, the conventions, the crop and JSON modules it uses);
- ``sources``: every file the reader read, with size, mtime and SHA-256; ``tree``: a hash of the names
  and sizes of all files under the root (a new or removed file shows up);
- ``num_samples``, ``num_subjects``, ``num_skipped`` and the skipped records; ``outputs``: the SHA-256 of
  ``samples.npz``.

On reload everything is verified: the samples file's checksum, the tree, each source's size (and its
SHA-256 when the mtime moved, or always with ``verify="full"``). A cache that fails any check is rebuilt
and the reason logged and kept in ``meta["cache"]``; preprocessing never changes results silently.
"""

from __future__ import annotations

import importlib
import logging
from importlib.metadata import version as _dist_version
from pathlib import Path
from typing import Mapping

import nodgaze
from nodgaze.core.cache import CacheEntry, code_fingerprint, plain
from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.data.common import check_on_error
from nodgaze.core.constraints import Options, constrain

log = logging.getLogger(__name__)

READERS = {
    "unityeyes": "nodgaze.data.unityeyes.read_unityeyes",
    "mpiigaze": "nodgaze.data.mpiigaze.read_mpiigaze",
    "utmultiview": "nodgaze.data.utmultiview.read_utmultiview",
    "columbiagaze": "nodgaze.data.columbiagaze.read_columbiagaze",
    "eyediap": "nodgaze.data.eyediap.read_eyediap",
    "gi4e": "nodgaze.data.gi4e.read_gi4e",
}
# modules (relative to src/nodgaze) whose code decides the samples, besides the reader's own
COMMON_CODE = ["data/common.py", "data/normalize.py", "data/sources.py", "geometry/__init__.py",
               "core/samples.py", "eyes/crop.py", "eyes/unityeyes_json.py"]


def get_reader(name: str):
    if name not in READERS:
        raise ConfigError("data.source.name", f"unknown dataset {name!r}; one of {sorted(READERS)}")

    mod, fn = READERS[name].rsplit(".", 1)
    return getattr(importlib.import_module(mod), fn)


def code_version(name: str) -> str:
    """``<package version>+<sha256[:16]>`` of the code that decides a dataset's samples."""
    reader_file = READERS[name].rsplit(".", 1)[0].split(".", 1)[1].replace(".", "/") + ".py"
    try:
        pkg_version = _dist_version("nodgaze")
    except Exception:  # noqa: BLE001 — not installed as a distribution (source checkout)
        pkg_version = getattr(nodgaze, "__version__", "0")
    return f"{pkg_version}+{code_fingerprint(reader_file, *COMMON_CODE)}"


def _json_meta(meta: dict) -> dict:
    return {k: v for k, v in meta.items() if isinstance(v, (str, int, float, bool, list)) and k != "sources"}


@constrain(name=Options(lambda: tuple(sorted(READERS))), on_error=Options(("raise", "skip")),
           verify=Options(("fast", "full")))
def load_dataset(name: str, root, reader: Mapping | None = None, on_error: str = "raise", cache: bool = True,
                 cache_dir=None, verify: str = "fast", overrides: Mapping | None = None) -> GazeSamples:
    """Read dataset ``name`` under ``root`` with ``reader`` keyword arguments, through the verified cache.

    ``overrides``: keyword arguments that replace some of ``reader`` (e.g. the test split's sessions).
    """
    if verify not in ("fast", "full"):
        raise ConfigError("data.verify", f"must be 'fast' or 'full', got {verify!r}")
    fn = get_reader(name)
    check_on_error(on_error)
    kwargs = dict(plain(reader) or {})
    kwargs.update(plain(overrides) or {})
    root = Path(str(root)).expanduser()
    if not root.exists():  # the reader's own error lists the expected layout
        return fn(root, on_error=on_error, **kwargs)
    root = root.resolve()
    if not cache or cache_dir is None:
        return fn(root, on_error=on_error, **kwargs)
    params = {"dataset": name, "root": str(root), "reader": kwargs, "on_error": on_error}
    cache_root = Path(str(cache_dir))
    entry = CacheEntry(cache_root, name, params, [code_version(name)])
    reason = entry.verify(verify, source_root=root, exclude=cache_root)
    if reason is None:
        man = entry.manifest()
        samples = GazeSamples.load_npz(entry.path("samples.npz"))
        if len(samples) != man["num_samples"]:
            reason = "sample count differs from the manifest"
        else:
            samples.meta.update(man.get("meta", {}))
            samples.meta.update(cache="verified", cache_dir=str(entry.folder))
            log.info("%s: %d samples from verified cache %s", name, len(samples), entry.folder)
            return samples
    if reason != "no cache":
        log.warning("%s cache %s rebuilt: %s", name, entry.folder, reason)
    samples = fn(root, on_error=on_error, **kwargs)
    with entry.build(sources=samples.meta.get("sources", []), source_root=root, exclude=cache_root,
                     dataset=name, code_version=entry.fingerprints[0], num_samples=len(samples),
                     num_subjects=int(len(set(samples.subject.tolist()))),
                     num_skipped=int(samples.meta.get("num_skipped", 0)),
                     skipped=list(samples.meta.get("skipped", [])), meta=_json_meta(samples.meta)) as tmp:
        samples.save_npz(tmp / "samples.npz")
    samples.meta.update(cache="built" if reason == "no cache" else f"rebuilt: {reason}", cache_dir=str(entry.folder))
    return samples


def _reader_of(node) -> str | None:
    """The dotted reader function of a ``load_dataset`` node (by its ``name``), or None."""
    name = node.get("name")
    return READERS.get(name) if isinstance(name, str) else None


# the config check reads load_dataset's ``reader`` and ``overrides`` mappings as the reader's keywords
load_dataset._nested_targets = {"reader": _reader_of, "overrides": _reader_of}
