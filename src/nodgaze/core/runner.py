"""What every Hydra entry point does around its task: seed, run folder, clear errors, metrics.json."""

from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import Callable

from omegaconf import DictConfig, OmegaConf

from nodgaze.core.errors import ConfigError, NodgazeError
from nodgaze.core.results import ResultsWriter

log = logging.getLogger("nodgaze")

TaskFn = Callable[[DictConfig, ResultsWriter], dict]


def run_dir_from_hydra(default: str = "outputs/run") -> Path:
    """The current Hydra run (or multirun job) folder; ``default`` outside Hydra."""
    try:
        from hydra.core.hydra_config import HydraConfig

        return Path(HydraConfig.get().runtime.output_dir)
    except (ValueError, ImportError):
        return Path(default)


def seed_everything(seed: int | None) -> None:
    if seed is None:
        return
    import random

    import numpy as np

    random.seed(seed)
    np.random.seed(seed % (2**32))
    try:
        import lightning as L

        L.seed_everything(seed, workers=True, verbose=False)
    except ImportError:
        pass


def run_task(cfg: DictConfig, fn: TaskFn | str, run_dir: str | Path | None = None) -> dict:
    """Run ``fn(cfg, writer)`` (a callable or a dotted path) and write its metrics to ``metrics.json``.

    A :class:`NodgazeError` (bad file, bad config value) is printed as one line and the process exits
    with status 2; partial results the task wrote before failing stay in ``metrics.json``.
    """
    if isinstance(fn, str):
        from hydra.utils import get_method

        fn = get_method(fn)
    run_dir = Path(run_dir) if run_dir is not None else run_dir_from_hydra()
    writer = ResultsWriter(run_dir)
    seed_everything(cfg.get("seed"))
    try:
        OmegaConf.resolve(cfg)
        metrics = fn(cfg, writer) or {}
        out = writer.write_metrics(metrics)
        log.info("metrics written to %s", writer.metrics_path)
        return out
    except Exception as exc:  # noqa: BLE001 — config errors from Hydra/OmegaConf get the same one-line treatment
        e = _as_user_error(exc)
        if e is None:
            raise
        log.error("%s", e)
        print(f"error: {e}", file=sys.stderr)
        writer.write_metrics({"error": str(e)}, tensorboard=False)
        raise SystemExit(2) from None
    finally:
        writer.close()


def _as_user_error(e: Exception) -> NodgazeError | None:
    """Our own errors as they are; OmegaConf/Hydra config errors as :class:`ConfigError`; else None."""
    if isinstance(e, NodgazeError):
        return e
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(e, OmegaConfBaseException):
        key = getattr(e, "full_key", None) or "?"
        return ConfigError(str(key), str(e).splitlines()[0])
    return None

