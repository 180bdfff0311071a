"""What every Hydra entry point does around its task: seed, run folder, clear errors, metrics.json."""

from __future__ import annotations

import json
import logging
import os
import random
import sys
from pathlib import Path
from typing import Callable

import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.errors import ConfigCompositionException
from hydra.utils import get_method
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from nodgaze.core.config import config_error, validate_config
from nodgaze.core.errors import ConfigError, NodgazeError
from nodgaze.core.provenance import run_provenance
from nodgaze.core.results import ResultsWriter
from nodgaze.core.signals import Interrupted, check_interrupt, install_sigterm, restore_sigterm  # noqa: F401 — re-exported

log = logging.getLogger("nodgaze")

TaskFn = Callable[[DictConfig, ResultsWriter], dict]


def run_dir_from_hydra(default: str = "outputs/run") -> Path:
    """The current Hydra run (or multirun job) folder; ``default`` outside Hydra."""
    try:
        return Path(HydraConfig.get().runtime.output_dir)
    except ValueError:
        return Path(default)


def process_rank() -> str:
    """Which process of a multi-process (DDP) run this is: ``""`` for the main one (global rank 0, or a
    single process), else a name such as ``rank1`` / ``node1-local0`` — from the launcher's environment:
    ``RANK`` (torchrun), ``NODE_RANK`` + ``LOCAL_RANK`` (Lightning's script launcher sets
    ``LOCAL_RANK`` in the processes it starts), ``SLURM_PROCID`` of a multi-task SLURM job."""
    env = os.environ
    if env.get("RANK"):
        return "" if int(env["RANK"]) == 0 else f"rank{int(env['RANK'])}"
    node, local = int(env.get("NODE_RANK") or 0), int(env.get("LOCAL_RANK") or 0)
    if node or local:
        return f"node{node}-local{local}" if node else f"rank{local}"
    if env.get("SLURM_PROCID") and int(env.get("SLURM_NTASKS") or 1) > 1 and int(env["SLURM_PROCID"]) != 0:
        return f"rank{int(env['SLURM_PROCID'])}"
    return ""


def seed_everything(seed: int | None) -> None:
    if seed is None:
        return
    random.seed(seed)
    np.random.seed(seed % (2**32))
    try:
        import lightning as L  # 19 s cumulative (python -X importtime): HeadFusion and nod runs never need it

        L.seed_everything(seed, workers=True, verbose=False)
    except ImportError:
        pass


#: set by :func:`cli` while Hydra composes: Hydra then re-raises a composition error instead of printing it
_FULL_ERROR = "HYDRA_FULL_ERROR"
_USER_FULL_ERROR = "_NODGAZE_USER_HYDRA_FULL_ERROR"


def cli(main: Callable[[], object]) -> None:
    """Call an entry point's ``@hydra.main`` function (the root shims' ``__main__``).

    A value Hydra itself refuses while it composes the config, before the config check runs (a typed
    group's field given the wrong type: ``adaptation.ftadap.lr=abc``, ``headpose.eta=x``), ends like every
    other config error: one line ``error: config value '<key>': expected ..., got ...`` and exit status 2.
    Hydra would print its own five-line report and exit 1. Every other composition error is printed as
    Hydra prints it (exit 1); errors of the task itself are Hydra's as before (:func:`run_task` hands
    ``HYDRA_FULL_ERROR`` back to the user's value before the task starts).
    """
    user = os.environ.get(_FULL_ERROR)
    os.environ[_USER_FULL_ERROR] = user if user is not None else ""
    os.environ[_FULL_ERROR] = "1"  # Hydra re-raises what it cannot compose, so it reaches the except below
    try:
        main()
    except ConfigCompositionException as exc:
        cause = exc.__cause__
        if user:
            raise
        if isinstance(cause, OmegaConfBaseException) and getattr(cause, "full_key", None):
            print(f"error: {config_error(cause, '')}", file=sys.stderr)
            raise SystemExit(2) from None
        print(str(exc) if cause is None else f"{exc}\n{cause}", file=sys.stderr)
        raise SystemExit(1) from None
    finally:
        _restore_full_error()


def _restore_full_error() -> None:
    """``HYDRA_FULL_ERROR`` as the user had it (see :func:`cli`)."""
    if _USER_FULL_ERROR in os.environ:
        user = os.environ.pop(_USER_FULL_ERROR)
        if user:
            os.environ[_FULL_ERROR] = user
        else:
            os.environ.pop(_FULL_ERROR, None)


def run_task(cfg: DictConfig, fn: TaskFn | str, run_dir: str | Path | None = None) -> dict:
    """Run ``fn(cfg, writer)`` (a callable or a dotted path) and write its metrics to ``metrics.json``.

    ``metrics.json`` is written first with what will run (:func:`nodgaze.core.provenance.run_provenance`)
    and ``"complete": false``; ``"complete": true`` only once the task returned. A :class:`NodgazeError`
    (bad file, bad config value) is printed as one line and the process exits with status 2; an
    interrupt (Ctrl-C, SIGTERM) exits with status 130; in both cases what the task wrote before stays
    in ``metrics.json``, still marked incomplete.
    """
    _restore_full_error()  # the task's own errors are reported as the user asked (cli() set it for composing)
    if isinstance(fn, str):
        fn = get_method(fn)
    run_dir = Path(run_dir) if run_dir is not None else run_dir_from_hydra()
    rank = process_rank()
    if rank:
        # the other processes of a DDP run share the run folder: only rank 0 writes metrics.json and
        # TensorBoard; theirs go to a hidden <run>/.<rank>/ (nodgaze.report skips hidden folders)
        run_dir = run_dir / f".{rank}"
    writer = ResultsWriter(run_dir, tensorboard=not rank)
    seed_everything(cfg.get("seed"))
    previous = install_sigterm()
    try:
        validate_config(cfg)  # a bad key or value stops the run here, named (nodgaze.core.config)
        OmegaConf.resolve(cfg)
        facts = run_provenance(cfg)
        # the entry configs set skip_finished (conf/train.yaml, conf/evaluate.yaml: true); a config without the key
        # (analyze.py, a hand-made one) reruns
        done = _finished(writer.metrics_path, facts) if cfg.get("skip_finished") is True else None
        if done is not None:
            log.info("%s: this sweep job already finished (complete, same overrides); skipping it "
                     "(skip_finished=false reruns it)", writer.metrics_path)
            return done
        writer.write_metrics({**facts, "complete": False}, tensorboard=False)
        metrics = fn(cfg, writer) or {}
        # data a task generated (a synthetic set) exists only now: fingerprint it at the end as well
        data_facts = {k: v for k, v in run_provenance(cfg).items() if k.startswith("provenance/data_")}
        out = writer.write_metrics({**data_facts, **metrics, "complete": True})
        log.info("metrics written to %s", writer.metrics_path)
        return out
    except KeyboardInterrupt as exc:
        log.error("interrupted (%s): partial results kept in %s, marked incomplete", exc or "Ctrl-C",
                  writer.metrics_path)
        writer.write_metrics({"complete": False, "interrupted": True}, tensorboard=False)
        raise SystemExit(130) from None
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
        restore_sigterm(previous)


def _finished(metrics_path: Path, facts: dict) -> dict | None:
    """The metrics of a multirun job that already completed with the same overrides, else None."""
    if "provenance/overrides" not in facts or not metrics_path.is_file():
        return None  # only sweep jobs are skipped: a single run with the same folder runs again
    try:
        old = json.loads(metrics_path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    same = old.get("provenance/overrides") == facts["provenance/overrides"]
    return old if old.get("complete") is True and same else None


def _as_user_error(e: Exception) -> NodgazeError | None:
    """Our own errors as they are; OmegaConf/Hydra config errors as :class:`ConfigError`; else None."""
    if isinstance(e, NodgazeError):
        return e
    if isinstance(e, OmegaConfBaseException):
        key = getattr(e, "full_key", None) or "?"
        return ConfigError(str(key), str(e).splitlines()[0])
    return None

