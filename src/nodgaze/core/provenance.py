"""What actually ran: package version, git commit, data root and fingerprint, model files and hashes.

:func:`run_provenance` is what :func:`nodgaze.core.runner.run_task` writes into every ``metrics.json``
(keys under ``provenance/``); tasks add their own facts (the detector that ran, the model file they
loaded) with :func:`file_provenance`.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode

from nodgaze.core.cache import sha256_file, tree_hash

__all__ = ["package_version", "git_commit", "git_dirty", "file_provenance", "run_provenance"]


def package_version() -> str:
    try:
        return version("nodgaze")
    except Exception:  # noqa: BLE001 — a source checkout that is not installed
        import nodgaze  # the package itself, only on this fallback

        return getattr(nodgaze, "__version__", "unknown")


def _project_root() -> Path:
    env = os.environ.get("PROJECT_ROOT")
    return Path(env) if env else Path(__file__).resolve().parents[3]


@functools.lru_cache(maxsize=4)
def _git(*args: str) -> str | None:
    root = _project_root()
    if not (root / ".git").exists():
        return None
    try:
        out = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def git_commit() -> str:
    """The project's ``HEAD`` commit, or "unknown" outside a git checkout."""
    return _git("rev-parse", "HEAD") or "unknown"


def git_dirty() -> bool | None:
    """True when tracked files differ from ``HEAD`` (None outside a git checkout)."""
    status = _git("status", "--porcelain", "--untracked-files=no")
    return None if status is None else bool(status)


def file_provenance(prefix: str, path: str | Path | None) -> dict[str, Any]:
    """``{prefix: path, prefix_sha256: hash}`` for a model or data file that a run read."""
    if path is None:
        return {}
    p = Path(path)
    return {prefix: str(p), f"{prefix}_sha256": sha256_file(p) if p.is_file() else "missing"}


def run_provenance(cfg) -> dict[str, Any]:
    """The facts every ``metrics.json`` records (module docstring)."""
    out: dict[str, Any] = {
        "provenance/version": package_version(),
        "provenance/commit": git_commit(),
        "provenance/command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
    }
    try:
        hc = HydraConfig.get()
        if hc.mode == RunMode.MULTIRUN:
            out["provenance/overrides"] = " ".join(sorted(hc.overrides.task))
    except (ValueError, ImportError):
        pass  # not under Hydra (tests, library use)
    dirty = git_dirty()
    if dirty is not None:
        out["provenance/dirty"] = dirty
    data = cfg.get("data") if hasattr(cfg, "get") else None
    root = data.get("root") if data is not None and hasattr(data, "get") else None
    if root:
        out["provenance/data_root"] = str(root)
        if Path(root).is_dir():
            out["provenance/data_fingerprint"] = tree_hash(root)[:16]  # names and sizes, not contents
    ckpt = cfg.get("ckpt_path") if hasattr(cfg, "get") else None
    if ckpt and Path(str(ckpt)).is_file():
        out.update(file_provenance("provenance/ckpt", ckpt))
    return out
