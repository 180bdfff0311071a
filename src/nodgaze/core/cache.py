"""One cache for generated and preprocessed data under ``data/cache`` (``paths.cache_dir``).

An entry is a folder ``<cache_dir>/<kind>/<key>/`` holding the cached files and ``manifest.json``:

- the **key** is a hash of the configuration that produced the entry together with the fingerprints of
  what it was made from (:func:`code_fingerprint` of the modules that decide the content, a hash of the
  input data), so another setting or another version of the code never reuses an entry;
- the **manifest** records ``manifest_version``, ``kind``, ``key``, the ``config`` and ``fingerprints``,
  ``created_utc``, every cached file (``outputs``: path relative to the entry, size, mtime, SHA-256),
  optionally the ``sources`` it read (same fields, relative to a ``source_root``) and a ``tree`` hash
  of the names and sizes under that root, plus any caller fields (sample counts, skipped records, ...);
- :meth:`CacheEntry.verify` checks it all on reload: each file's size, and its SHA-256 when its mtime
  moved (or always with ``verify="full"``); the tree; returns the reason a check failed, or None;
- :meth:`CacheEntry.build` yields a private staging folder, writes the manifest and renames the
  folder into place when the block ends, so a concurrent job or an interrupted run never sees half an
  entry.

Used by the dataset readers' preprocessing (:mod:`nodgaze.data.sources`), the synthetic eye sets
(:mod:`nodgaze.synth.eyeimages.cache`), the synthetic RGB-D sequences (:mod:`nodgaze.synth.rgbd.generator`)
and the face-model Laplacian basis (:mod:`nodgaze.headpose.facemodel`).
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import logging
import os
import shutil
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

log = logging.getLogger(__name__)

__all__ = ["MANIFEST_VERSION", "sha256_file", "sha256_json", "plain", "code_fingerprint", "cache_key",
           "tree_hash", "file_entries", "verify_files", "CacheEntry"]

MANIFEST_VERSION = 2
MANIFEST = "manifest.json"
PACKAGE_DIR = Path(__file__).resolve().parents[1]  # src/nodgaze


def sha256_file(path: str | Path, chunk: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            b = f.read(chunk)
            if not b:
                break
            h.update(b)
    return h.hexdigest()


def plain(x: Any) -> Any:
    """OmegaConf containers, tuples, numpy scalars/arrays -> plain JSON-able Python values."""
    try:
        from omegaconf import DictConfig, ListConfig, OmegaConf

        if isinstance(x, (DictConfig, ListConfig)):
            return OmegaConf.to_container(x, resolve=True)
    except ImportError:  # omegaconf is optional for library use
        pass
    if isinstance(x, Mapping):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if hasattr(x, "tolist") and not isinstance(x, (str, bytes)):
        return x.tolist()
    return x


def sha256_json(obj: Any) -> str:
    """SHA-256 of the canonical JSON of ``obj`` (sorted keys; anything else by ``str``)."""
    return hashlib.sha256(json.dumps(plain(obj), sort_keys=True, default=str).encode()).hexdigest()


def code_fingerprint(*modules: str | Path) -> str:
    """SHA-256[:16] of the named source files (paths relative to ``src/nodgaze``, or absolute): the code
    that decides a cached content. The name is hashed with the content (a moved file regenerates what it
    made, once); a name that is no file is an error: a list left naming a moved module would otherwise
    hash the bare name and never see that module's changes again."""
    h = hashlib.sha256()
    for rel in modules:
        p = Path(rel) if Path(rel).is_absolute() else PACKAGE_DIR / rel
        if not p.is_file():
            raise FileNotFoundError(f"code_fingerprint: {rel} is no file under {PACKAGE_DIR} (moved? update the list)")
        h.update(str(rel).encode() + b"\0")
        h.update(p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def cache_key(config: Any, *fingerprints: str, length: int = 16) -> str:
    """The key of an entry: a hash of its configuration and the fingerprints of its inputs."""
    return sha256_json([config, list(fingerprints)])[:length]


def tree_hash(root: str | Path, exclude: str | Path | None = None) -> str:
    """SHA-256 over the relative names and sizes of all files under ``root`` (cheap: no contents).

    ``exclude``: a folder left out (the cache itself, when it lies under the dataset root).
    """
    root = Path(root)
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
        return Path(path).resolve().relative_to(Path(root).resolve()).as_posix()
    except ValueError:
        return str(Path(path).resolve())


def file_entries(paths: Iterable[str | Path], root: str | Path) -> list[dict]:
    """``{path (relative to root where possible), size, mtime_ns, sha256}`` of each existing file."""
    out, seen = [], set()
    for p in paths:
        p = Path(p)
        if p in seen or not p.is_file():
            continue
        seen.add(p)
        st = p.stat()
        out.append({"path": _rel(p, root), "size": st.st_size, "mtime_ns": st.st_mtime_ns, "sha256": sha256_file(p)})
    return out


def verify_files(entries: Iterable[Mapping], root: str | Path, verify: str = "fast", what: str = "source") -> str | None:
    """None if every file of ``entries`` (:func:`file_entries`) is unchanged, else the reason: size always,
    SHA-256 when the mtime moved or with ``verify="full"``."""
    root = Path(root)
    for e in entries:
        p = Path(e["path"]) if Path(e["path"]).is_absolute() else root / e["path"]
        if not p.is_file():
            return f"{what} {p} is gone"
        st = p.stat()
        if st.st_size != e["size"]:
            return f"{what} {p} changed size"
        if (verify == "full" or st.st_mtime_ns != e["mtime_ns"]) and sha256_file(p) != e["sha256"]:
            return f"{what} {p} changed (checksum)"
    return None


class CacheEntry:
    """One cache entry ``<cache_dir>/<kind>/<key>/`` (module docstring).

    ``config``: what produced it (JSON-able after :func:`plain`); ``fingerprints``: hashes of its inputs
    (code, models, data); ``name``: the folder name (default: the key; a readable prefix such as
    ``real_like_<key>`` is allowed).
    """

    def __init__(self, cache_dir: str | Path, kind: str, config: Any, fingerprints: Iterable[str] = (),
                 name: str | None = None, key_length: int = 16):
        self.kind = str(kind)
        self.config = plain(config)
        self.fingerprints = [str(f) for f in fingerprints]
        self.key = cache_key(self.config, *self.fingerprints, length=key_length)
        self.folder = Path(cache_dir) / self.kind / (name.format(key=self.key) if name else self.key)

    @property
    def manifest_path(self) -> Path:
        return self.folder / MANIFEST

    def path(self, name: str) -> Path:
        return self.folder / name

    def manifest(self) -> dict:
        """The manifest (a :class:`ValueError`/``OSError`` if unreadable)."""
        return json.loads(self.manifest_path.read_text())

    def verify(self, verify: str = "fast", source_root: str | Path | None = None,
               exclude: str | Path | None = None) -> str | None:
        """None if the entry is complete and unchanged (and its sources, where recorded), else the reason."""
        if not self.manifest_path.is_file():
            return "no cache"
        try:
            man = self.manifest()
        except (OSError, ValueError) as e:
            return f"manifest unreadable ({e})"
        if man.get("manifest_version") != MANIFEST_VERSION:
            return "manifest version changed"
        if man.get("key") != self.key:
            return "manifest key differs from the entry's"
        outputs = man.get("outputs", [])
        if not outputs:
            return "no cached file"
        for e in outputs:
            p = self.folder / e["path"]
            if not p.is_file():
                return f"{e['path']} is missing"
            st = p.stat()
            if st.st_size != e["size"] or (
                    (verify == "full" or st.st_mtime_ns != e["mtime_ns"]) and sha256_file(p) != e["sha256"]):
                return f"{e['path']} checksum differs from the manifest"
        if source_root is not None:
            if "tree" in man and tree_hash(source_root, exclude) != man["tree"]:
                return f"files under {source_root} were added, removed or resized"
            reason = verify_files(man.get("sources", []), source_root, verify)
            if reason:
                return reason
        return None

    @contextlib.contextmanager
    def build(self, sources: Iterable[str | Path] = (), source_root: str | Path | None = None,
              exclude: str | Path | None = None, **fields) -> Iterator[Path]:
        """``with entry.build() as tmp:`` write the entry's files into ``tmp``; on a clean exit the manifest
        (with ``fields``, ``sources`` and, given ``source_root``, the ``tree``) is written and the folder
        replaces any old entry. ``fields`` may be updated inside the block through ``entry.fields``."""
        self.folder.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.folder.with_name(f"{self.folder.name}.tmp{os.getpid()}")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        self.fields = dict(fields)
        try:
            yield tmp
            files = sorted(p for p in tmp.rglob("*") if p.is_file())
            outputs = file_entries(files, tmp)
            man = {"manifest_version": MANIFEST_VERSION, "kind": self.kind, "key": self.key,
                   "config": self.config, "fingerprints": self.fingerprints,
                   "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                   "outputs": outputs, **plain(self.fields)}
            if source_root is not None:
                man["sources"] = file_entries(sources, source_root)
                man["tree"] = tree_hash(source_root, exclude)
            (tmp / MANIFEST).write_text(json.dumps(man, indent=1, sort_keys=True, default=str) + "\n")
            if self.folder.exists():
                if self.verify(source_root=source_root, exclude=exclude) is None:
                    # another job (a parallel sweep job) finished the same entry first and may be reading
                    # it now: keep theirs, which is as good as ours, rather than delete it under the reader
                    return
                shutil.rmtree(self.folder, ignore_errors=True)
            try:
                tmp.replace(self.folder)
            except OSError:  # another job finished the same entry first: theirs is as good as ours
                if self.verify() is not None:
                    raise
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
