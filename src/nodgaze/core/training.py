"""Generic Lightning tasks: fit then test a LightningModule on a DataModule, or test a checkpoint.

Everything is built from the config by ``hydra.utils.instantiate`` (``cfg.data``, ``cfg.model``,
``cfg.callbacks``, ``cfg.logger``, ``cfg.trainer``), lightning-hydra-template style.

Checkpoints are read only through :func:`nodgaze.core.checkpoints.read_checkpoint` and Lightning's
``weights_only=True`` path (no pickled code from a user's file). ``ckpt_path=last`` resumes a run from
``<run dir>/checkpoints/last.ckpt`` (with the same ``hydra.run.dir``) to the same final metrics as an
uninterrupted run (:class:`nodgaze.core.callbacks.EpochSeed`); with no last checkpoint yet it starts fresh.
"""

from __future__ import annotations

import logging
from pathlib import Path

from hydra.errors import InstantiationException
from hydra.utils import instantiate as _instantiate
from lightning.pytorch.loggers import TensorBoardLogger
from omegaconf import DictConfig

from nodgaze.core.checkpoints import read_checkpoint
from nodgaze.core.config import check_target_node, without_variables
from nodgaze.core.errors import ConfigError, NodgazeError
from nodgaze.core.results import ResultsWriter

log = logging.getLogger(__name__)


def instantiate(node: DictConfig, key: str, **kwargs):
    """``hydra.utils.instantiate`` of a config node, checked first and with failures naming the config key.

    The node is checked by :func:`nodgaze.core.config.check_target_node` (every key a parameter of the
    ``_target_``, values of the annotated types, finite, within the target's own constraints), so a
    typo or a bad value is a :class:`ConfigError` naming ``<key>.<name>`` and what is allowed before
    anything is built; the node's ``_vars_`` (interpolation-only keys) are not passed to the target.
    Errors of the target itself keep their own type when they are ours (DataError, ConfigError).
    """
    if isinstance(node, DictConfig) and "_target_" in node:
        check_target_node(node, key)
        node = without_variables(node)
    try:
        return _instantiate(node, **kwargs)
    except InstantiationException as e:
        cause = e.__cause__
        while cause is not None and not isinstance(cause, NodgazeError):
            cause = cause.__cause__
        if cause is not None:
            raise cause from None
        raise ConfigError(key, str(e).splitlines()[0]) from None


def _instantiate_group(group: DictConfig | None, key: str) -> list:
    out = []
    for name, node in (group or {}).items():
        if node is not None and "_target_" in node:
            out.append(instantiate(node, f"{key}.{name}"))
    return out


def _float_metrics(metrics: dict) -> dict:
    out = {}
    for k, v in metrics.items():
        try:
            out[k] = float(v)
        except (TypeError, ValueError):
            continue
    return out


def make_trainer(cfg: DictConfig, writer: ResultsWriter, name: str, max_epochs: int):
    """A Lightning trainer like ``cfg.trainer`` for one stage of a task (a pre-training, a domain
    adaptation, DiffNet): its own TensorBoard folder ``<run>/tensorboard/<name>``, ``max_epochs`` epochs,
    no checkpoints, no progress bar."""
    logger = TensorBoardLogger(str(writer.run_dir), name="tensorboard", version=name, default_hp_metric=False)
    return instantiate(cfg.trainer, "trainer", max_epochs=int(max_epochs), min_epochs=1, logger=logger,
                       callbacks=[], enable_checkpointing=False, enable_progress_bar=False,
                       enable_model_summary=False)


def build(cfg: DictConfig):
    """(datamodule, model, trainer) from the config."""
    datamodule = instantiate(cfg.data, "data")
    model = instantiate(cfg.model, "model")
    callbacks = _instantiate_group(cfg.get("callbacks"), "callbacks")
    loggers = _instantiate_group(cfg.get("logger"), "logger")
    trainer = instantiate(cfg.trainer, "trainer", callbacks=callbacks, logger=loggers or False)
    return datamodule, model, trainer


def resolve_ckpt_path(cfg: DictConfig, model) -> str | None:
    """``cfg.ckpt_path`` checked (:func:`~nodgaze.core.checkpoints.read_checkpoint` against ``model``'s
    class); ``last`` = ``<output_dir>/checkpoints/last.ckpt``, or None (a fresh start) while there is none."""
    ckpt = cfg.get("ckpt_path")
    if not ckpt:
        return None
    if str(ckpt) == "last":
        last = Path(cfg.paths.output_dir) / "checkpoints" / "last.ckpt"
        if not last.is_file():
            log.info("ckpt_path=last: no %s yet, starting from scratch", last)
            return None
        ckpt = last
    if not Path(ckpt).is_file():
        raise ConfigError("ckpt_path", f"no such file: {ckpt}")
    try:
        read_checkpoint(ckpt, type(model))
    except NodgazeError as e:
        raise ConfigError("ckpt_path", str(e)) from None
    return str(ckpt)


def fit_and_test(cfg: DictConfig, writer: ResultsWriter, before_fit=None) -> dict:
    """Fit, then test the best checkpoint on the held-out split; metrics from ``trainer.callback_metrics``.

    ``before_fit(model, datamodule, trainer) -> dict``: an optional stage run before fitting (e.g. the
    gaze models' synthetic pretraining, ``nodgaze.gaze.tasks``); its metrics are kept. A run resumed
    from a checkpoint (``ckpt_path``) skips it: the checkpoint holds its result.
    """
    datamodule, model, trainer = build(cfg)
    metrics: dict = {}
    if cfg.get("train", True):
        ckpt_path = resolve_ckpt_path(cfg, model)
        if ckpt_path is not None:
            metrics["resumed_from"] = ckpt_path
        elif before_fit is not None:
            metrics.update(before_fit(model, datamodule, trainer))
        trainer.fit(model=model, datamodule=datamodule, ckpt_path=ckpt_path, weights_only=True)
        metrics.update(_float_metrics(trainer.callback_metrics))
        # partial results survive a crash in testing
        writer.write_metrics(metrics, tensorboard=False)
    if cfg.get("test", True):
        ckpt = None
        cb = getattr(trainer, "checkpoint_callback", None)
        if cb is not None and getattr(cb, "best_model_path", ""):
            ckpt = cb.best_model_path
            metrics["best_ckpt"] = str(Path(ckpt))
        else:
            log.warning("no best checkpoint (fast_dev_run or no validation): testing the current weights")
        if ckpt is not None:
            read_checkpoint(ckpt, type(model))
        trainer.test(model=model, datamodule=datamodule, ckpt_path=ckpt, weights_only=True)
        metrics.update(_float_metrics(trainer.callback_metrics))
    # what ran: one process or DDP over several (docs/scaling.md)
    metrics["trainer/world_size"] = int(trainer.world_size)
    metrics["trainer/strategy"] = type(trainer.strategy).__name__
    skipped = [getattr(datamodule, a, None) for a in ("samples", "test_samples")]
    metrics["num_skipped"] = int(sum(int(x.meta.get("num_skipped", 0)) for x in skipped if x is not None))
    if hasattr(datamodule, "splits"):
        for split, samples in datamodule.splits.items():
            metrics[f"num_{split}_samples"] = len(samples)
            metrics[f"num_{split}_subjects"] = int(len(set(samples.subject.tolist())))
    return metrics


def test_checkpoint(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Test ``cfg.ckpt_path`` on the test split of ``cfg.data``."""
    ckpt = cfg.get("ckpt_path")
    if not ckpt:
        raise ConfigError("ckpt_path", "give the checkpoint to test: ckpt_path=outputs/train/runs/<stamp>/checkpoints/best.ckpt")
    datamodule, model, trainer = build(cfg)
    ckpt = resolve_ckpt_path(cfg, model)
    if ckpt is None:
        raise ConfigError("ckpt_path", f"no checkpoint to test at {cfg.get('ckpt_path')}")
    trainer.test(model=model, datamodule=datamodule, ckpt_path=ckpt, weights_only=True)
    return _float_metrics(trainer.callback_metrics)
