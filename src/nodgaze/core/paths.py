"""Where the project reads shared models from and caches generated data, outside Hydra runs.

Inside Hydra runs the same places come from the ``paths`` group (:class:`nodgaze.core.schemas.PathsConfig`:
``paths.shared_dir``, ``paths.cache_dir``); these defaults agree with it.
"""

from __future__ import annotations

import os
from pathlib import Path


def repo_root() -> Path:
    """``$PROJECT_ROOT`` (set by the root shims), else the checkout this package is installed from."""
    root = os.environ.get("PROJECT_ROOT")
    return Path(root) if root else Path(__file__).resolve().parents[3]


def resolve_shared_dir(shared_dir: str | Path | None = None) -> Path:
    """``shared_dir`` if given, else ``$NODGAZE_SHARED``, else ``<repo>/../shared``."""
    if shared_dir is not None:
        return Path(shared_dir)
    env = os.environ.get("NODGAZE_SHARED")
    return Path(env) if env else repo_root().parent / "shared"


def default_cache_dir(*parts: str) -> Path:
    """``<repo>/data/cache[/parts...]``."""
    return repo_root().joinpath("data", "cache", *parts)
