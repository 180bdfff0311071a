"""Trained components reused across jobs: a content-keyed store under ``<cache_dir>/components``.

A multirun that sweeps one late knob (Fig. 6.6: ``-m adaptation.t=0,5,10,25,50,100``) would otherwise
retrain every early component (estimator, redirection net, domain adaptation, DiffNet) in every job,
although none of them depends on the swept value. A component is stored as a
:class:`nodgaze.core.cache.CacheEntry` ``<cache_dir>/components/<name>/<key>/`` whose key hashes

- the resolved config subtree(s) the component depends on (paths removed: the run folder's ``dirpath``,
  ``save_dir``, ``default_root_dir``, ``output_dir``, and the data's ``root`` / ``cache_dir``, whose content
  the data fingerprint holds), together with the seed;
- the fingerprint of the code that trains it (:func:`nodgaze.core.cache.code_fingerprint` of the named
  source files);
- the fingerprint of its data (:func:`array_fingerprint` of the arrays it is trained on) and the keys of
  the components it is built on (a DiffNet's key holds its estimator's key).

Another seed, another learning rate, other data or edited code is another key, so nothing is reused
that would not have been trained the same way. The training of a component starts from a seed drawn
from its name and config (:func:`component_seed`), so a component does not depend on what the job ran before it
(a job that reuses the estimator and trains the redirection net trains the same net as a job that
trained both).

Concurrent jobs: the build of one key holds an exclusive ``fcntl`` lock (``<name>/<key>.lock``), so a
parallel job that needs the same component waits for it and then reuses it instead of training it a
second time; entries are written in a staging folder and renamed into place (:meth:`CacheEntry.build`),
so no job ever reads half an entry. A lock dies with its process; a run interrupted by SIGTERM while it
trains a component stores nothing (Lightning stops a fit gracefully: :func:`check_interrupt` before storing).

The run's ``metrics.json`` records, for every component, ``component_<name>`` (``trained`` or
``reused``), ``component_<name>_key`` and ``component_<name>_from`` (the run folder that trained it).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import random
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from nodgaze.core.cache import CacheEntry, code_fingerprint, plain
from nodgaze.core.signals import check_interrupt

log = logging.getLogger(__name__)

__all__ = ["ComponentStore", "array_fingerprint", "component_config", "component_seed", "RUN_PATH_KEYS"]

#: keys whose values name the job's own folders, or where the data and caches lie (their content is in the
#: data fingerprint): never part of a component's key, so a clone or another worktree reuses as well
RUN_PATH_KEYS = frozenset({"dirpath", "save_dir", "default_root_dir", "output_dir", "log_dir", "root", "cache_dir",
                           "shared_dir"})


def component_config(node: Any) -> Any:
    """A resolved config subtree as plain values with the run-folder keys (:data:`RUN_PATH_KEYS`) removed."""
    x = plain(node)
    if isinstance(x, dict):
        return {k: component_config(v) for k, v in x.items() if k not in RUN_PATH_KEYS}
    if isinstance(x, list):
        return [component_config(v) for v in x]
    return x


def array_fingerprint(*arrays: Any) -> str:
    """SHA-256[:16] over the dtypes, shapes and bytes of ``arrays`` (None counts as its own token)."""
    h = hashlib.sha256()
    for a in arrays:
        if a is None:
            h.update(b"none\0")
            continue
        a = np.ascontiguousarray(np.asarray(a))
        h.update(f"{a.dtype.str}{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def component_seed(name: str, config: Any) -> int:
    """The training seed of component ``name`` with ``config`` (its config subtrees and the run's seed): the
    same for every job and every code version, so an edit elsewhere in the code (a moved module, which
    changes the key) does not change the random stream the component trains with."""
    h = hashlib.sha256(json.dumps([name, component_config(config)], sort_keys=True, default=str).encode())
    return int(h.hexdigest()[:8], 16) % (2**31 - 1)


def _seed_all(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    try:
        import torch

        torch.manual_seed(seed)
    except ImportError:  # pragma: no cover - torch is a dependency
        pass


@contextlib.contextmanager
def _locked(path: Path):
    """An exclusive advisory lock on ``path`` for the block (POSIX ``fcntl``; no lock where it is missing)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


class ComponentStore:
    """Reuse or train components stored under ``root`` (``<cache_dir>/components`` by default); ``enabled=False``
    trains every component (and stores nothing).

    ``run_dir``: the job's folder (recorded as ``trained_by`` in the entry's manifest). :attr:`record`
    collects the ``component_*`` keys for the job's ``metrics.json``.
    """

    def __init__(self, root: str | Path, enabled: bool = True, run_dir: str | Path | None = None):
        self.root = Path(root)
        self.enabled = bool(enabled)
        self.run_dir = str(run_dir or "")
        self.record: dict[str, Any] = {}

    def entry(self, name: str, config: Any, code: Iterable[str | Path] = (), data: Iterable[str] = ()) -> CacheEntry:
        """The entry of component ``name`` (config subtree(s) + seed in ``config``; code files; data/upstream keys)."""
        return CacheEntry(self.root, name, {"component": name, "config": component_config(config)},
                          [code_fingerprint(*code), *[str(d) for d in data]])

    def get(self, name: str, config: Any, train: Callable[[], tuple[Any, dict]],
            save: Callable[[Any, Path], None], load: Callable[[Path], Any],
            code: Iterable[str | Path] = (), data: Iterable[str] = ()) -> tuple[Any, dict, str]:
        """``(component, metrics, key)``: reused from the store when an entry of the same key is complete,
        else ``train()`` (seeded from the key) -> ``(component, metrics)``, then ``save(component, folder)``.

        ``metrics`` are the training metrics (stored with the entry and returned again on reuse).
        """
        entry = self.entry(name, config, code, data)
        key = entry.key
        if not self.enabled:
            _seed_all(component_seed(name, config))
            obj, metrics = train()
            self._note(name, "trained", key, self.run_dir)
            return obj, metrics, key
        with _locked(entry.folder.parent / f"{key}.lock"):
            if entry.verify() is None:
                try:
                    man = entry.manifest()
                    obj = load(entry.folder)
                except Exception as e:  # an entry that does not load is retrained, never fatal
                    log.warning("component %s %s does not load (%s): training it again", name, key, e)
                else:
                    log.info("component %s: reused %s (trained by %s)", name, entry.folder, man.get("trained_by"))
                    self._note(name, "reused", key, man.get("trained_by", ""))
                    return obj, dict(man.get("metrics", {})), key
            _seed_all(component_seed(name, config))
            obj, metrics = train()
            # a SIGTERM that Lightning turned into a graceful early stop must not store a half-trained net
            check_interrupt()
            with entry.build(metrics=plain(metrics), trained_by=self.run_dir, pid=os.getpid()) as tmp:
                save(obj, tmp)
            log.info("component %s: trained and stored as %s", name, entry.folder)
            self._note(name, "trained", key, self.run_dir)
            return obj, metrics, key

    def _note(self, name: str, how: str, key: str, source: str) -> None:
        self.record.update({f"component_{name}": how, f"component_{name}_key": key,
                            f"component_{name}_from": str(source)})
