"""Dataset sources for DataModules: reader by name, deterministic preprocessing cached under ``data/cache``.

``load_dataset(name, root, reader={...})`` runs the dataset's reader once and stores the result as
``<cache_dir>/<name>/<key>/samples.npz`` with ``manifest.json``:

- ``params``: reader name, resolved root and reader keyword arguments (the key is their hash together
  with the code version, so another setting or another version of the reader never reuses a cache);
- ``code_version``: package version + SHA-256 of the source files that decide the samples (the reader,
  :mod:`nodgaze.data.common`, the conventions, the crop and JSON modules it uses);
- ``sources``: every file the reader read, with size, mtime and SHA-256; ``tree``: a hash of the names
  and sizes of all files under the root (a new or removed file shows up);
- ``num_samples``, ``num_subjects``, ``num_skipped`` and the skipped records, ``samples_sha256``.

On reload everything is verified: the samples file's checksum, the tree, each source's size (and its
SHA-256 when the mtime moved, or always with ``verify="full"``). A cache that fails any check is rebuilt
and the reason logged and kept in ``meta["cache"]``; preprocessing never changes results silently.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import logging
import os
from pathlib import Path
from typing import Any, Mapping

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.data.common import check_on_error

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
MANIFEST_VERSION = 1


def get_reader(name: str):
    if name not in READERS:
        raise ConfigError("data.source.name", f"unknown dataset {name!r}; one of {sorted(READERS)}")
    import importlib

    mod, fn = READERS[name].rsplit(".", 1)
    return getattr(importlib.import_module(mod), fn)


def _plain(x: Any) -> Any:
    """OmegaConf containers -> plain Python (JSON-able) values."""
    try:
        from omegaconf import DictConfig, ListConfig, OmegaConf

        if isinstance(x, (DictConfig, ListConfig)):
            return OmegaConf.to_container(x, resolve=True)
    except ImportError:
        pass
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def sha256_file(path: Path, chunk: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            b = f.read(chunk)
            if not b:
                break
            h.update(b)
    return h.hexdigest()


def code_version(name: str) -> str:
    """``<package version>+<sha256[:16]>`` of the code that decides a dataset's samples."""
    import nodgaze

    pkg = Path(nodgaze.__file__).resolve().parent
    h = hashlib.sha256()
    reader_file = READERS[name].rsplit(".", 1)[0].split(".", 1)[1].replace(".", "/") + ".py"
    for rel in [reader_file, *COMMON_CODE]:
        p = pkg / rel
        if p.is_file():
            h.update(rel.encode() + b"\0" + p.read_bytes() + b"\0")
    try:
        from importlib.metadata import version as _dist_version

        pkg_version = _dist_version("nodgaze")
    except Exception:  # noqa: BLE001 — not installed as a distribution (source checkout)
        pkg_version = getattr(nodgaze, "__version__", "0")
    return f"{pkg_version}+{h.hexdigest()[:16]}"


def tree_hash(root: Path, exclude: Path | None = None) -> str:
    """SHA-256 over the relative names and sizes of all files under ``root`` (cheap: no contents).

    ``exclude``: a folder left out (the cache itself, when it lies under the dataset root).
    """
    h = hashlib.sha256()
    exclude = Path(exclude).resolve() if exclude is not None else None
    for dirpath, dirnames, filenames in os.walk(root):
        if exclude is not None:
            dirnames[:] = [d for d in dirnames if (Path(dirpath) / d).resolve() != exclude]
        dirnames.sort()
        for fn in sorted(filenames):
            p = Path(dirpath) / fn
            try:
                size = p.stat().st_size
            except OSError:
                continue
            h.update(f"{p.relative_to(root).as_posix()}\0{size}\n".encode())
    return h.hexdigest()


def _rel(path: Path, root: Path) -> str:
    try:
        return Path(path).resolve().relative_to(root).as_posix()
    except ValueError:
        return str(Path(path).resolve())


def _source_entries(paths, root: Path) -> list[dict]:
    out, seen = [], set()
    for p in paths:
        p = Path(p)
        if p in seen or not p.is_file():
            continue
        seen.add(p)
        st = p.stat()
        out.append({"path": _rel(p, root), "size": st.st_size, "mtime_ns": st.st_mtime_ns, "sha256": sha256_file(p)})
    return out


def _json_meta(meta: dict) -> dict:
    return {k: v for k, v in meta.items() if isinstance(v, (str, int, float, bool, list)) and k != "sources"}


def verify_cache(cache: Path, root: Path, verify: str = "fast", exclude: Path | None = None) -> str | None:
    """None if the cache in folder ``cache`` is intact and its sources unchanged, else the reason."""
    mpath, spath = cache / "manifest.json", cache / "samples.npz"
    if not mpath.is_file() or not spath.is_file():
        return "no cache"
    try:
        man = json.loads(mpath.read_text())
    except (OSError, json.JSONDecodeError) as e:
        return f"manifest unreadable ({e})"
    if man.get("manifest_version") != MANIFEST_VERSION:
        return "manifest version changed"
    if sha256_file(spath) != man.get("samples_sha256"):
        return "samples.npz checksum differs from the manifest"
    if tree_hash(root, exclude) != man.get("tree"):
        return f"files under {root} were added, removed or resized"
    for src in man.get("sources", []):
        p = Path(src["path"]) if Path(src["path"]).is_absolute() else root / src["path"]
        if not p.is_file():
            return f"source {p} is gone"
        st = p.stat()
        if st.st_size != src["size"]:
            return f"source {p} changed size"
        if (verify == "full" or st.st_mtime_ns != src["mtime_ns"]) and sha256_file(p) != src["sha256"]:
            return f"source {p} changed (checksum)"
    return None


def load_dataset(name: str, root, reader: Mapping | None = None, on_error: str = "raise", cache: bool = True,
                 cache_dir=None, verify: str = "fast", overrides: Mapping | None = None) -> GazeSamples:
    """Read dataset ``name`` under ``root`` with ``reader`` keyword arguments, through the verified cache.

    ``overrides``: keyword arguments that replace some of ``reader`` (e.g. the test split's sessions).
    """
    if verify not in ("fast", "full"):
        raise ConfigError("data.verify", f"must be 'fast' or 'full', got {verify!r}")
    fn = get_reader(name)
    check_on_error(on_error)
    kwargs = dict(_plain(reader) or {})
    kwargs.update(_plain(overrides) or {})
    root = Path(str(root)).expanduser()
    if not root.exists():  # the reader's own error lists the expected layout
        return fn(root, on_error=on_error, **kwargs)
    root = root.resolve()
    if not cache or cache_dir is None:
        return fn(root, on_error=on_error, **kwargs)
    params = {"dataset": name, "root": str(root), "reader": kwargs, "on_error": on_error}
    version = code_version(name)
    key = hashlib.sha256(json.dumps([params, version], sort_keys=True, default=str).encode()).hexdigest()[:16]
    folder = Path(str(cache_dir)) / name / key
    cache_root = Path(str(cache_dir))
    reason = verify_cache(folder, root, verify, cache_root)
    if reason is None:
        man = json.loads((folder / "manifest.json").read_text())
        samples = GazeSamples.load_npz(folder / "samples.npz")
        if len(samples) != man["num_samples"]:
            reason = "sample count differs from the manifest"
        else:
            samples.meta.update(man.get("meta", {}))
            samples.meta.update(cache="verified", cache_dir=str(folder))
            log.info("%s: %d samples from verified cache %s", name, len(samples), folder)
            return samples
    if reason != "no cache":
        log.warning("%s cache %s rebuilt: %s", name, folder, reason)
    samples = fn(root, on_error=on_error, **kwargs)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / "samples.tmp.npz"
    samples.save_npz(tmp)
    tmp.replace(folder / "samples.npz")
    manifest = {
        "manifest_version": MANIFEST_VERSION,
        "dataset": name,
        "params": params,
        "code_version": version,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "num_samples": len(samples),
        "num_subjects": int(len(set(samples.subject.tolist()))),
        "num_skipped": int(samples.meta.get("num_skipped", 0)),
        "skipped": list(samples.meta.get("skipped", [])),
        "samples_sha256": sha256_file(folder / "samples.npz"),
        "tree": tree_hash(root, cache_root),
        "sources": _source_entries(samples.meta.get("sources", []), root),
        "meta": _json_meta(samples.meta),
    }
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    samples.meta.update(cache="built" if reason == "no cache" else f"rebuilt: {reason}", cache_dir=str(folder))
    return samples
