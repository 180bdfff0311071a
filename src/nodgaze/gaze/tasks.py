"""Gaze tasks: fit (after synthetic pretraining and, for CrtCLGM, the correction) then test.

``fit_test_gaze`` is :func:`nodgaze.core.training.fit_and_test` with two additions: ``cfg.requires``
(the real dataset an experiment needs: a missing ``data.root`` stops the run at once, naming where the
data comes from, its layout and the embedded experiment to run instead) and ``cfg.pretrain`` (a
``_partial_`` config of :func:`nodgaze.gaze.pretrain.pretrain_on_synthetic`, or null). Per-subject test
errors go to ``<run>/per_subject.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

from omegaconf import DictConfig

from nodgaze.core.errors import ConfigError
from nodgaze.core.results import ResultsWriter

__all__ = ["fit_test_gaze", "check_requires"]


def check_requires(cfg: DictConfig) -> None:
    """Stop at once when the experiment's real dataset is absent (``cfg.requires``: name, layout, instead)."""
    req = cfg.get("requires")
    if not req:
        return
    root = cfg.data.get("root")
    if root and Path(str(root)).is_dir():
        return
    raise ConfigError("data.root", f"experiment needs the {req.name} dataset, not found at {root!r}.\n"
                                   f"  Where it comes from and where to put it: data/README.md ({req.name}).\n"
                                   f"  Layout expected under data.root: {req.layout}\n"
                                   f"  Run with: {req.command}\n"
                                   f"  Without the data, the embedded equivalent runs as: {req.instead}")


def fit_test_gaze(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """``fit_and_test`` with the data check and the synthetic pretraining stage (module docstring)."""
    from nodgaze.core.training import fit_and_test, instantiate

    check_requires(cfg)
    stage = None
    if cfg.get("pretrain"):
        pre = instantiate(cfg.pretrain, "pretrain")

        def stage(model, datamodule, trainer):
            return pre(model=model, datamodule=datamodule, trainer=trainer, writer=writer)

    captured = {}

    def before_fit(model, datamodule, trainer):
        captured["model"] = model
        return stage(model, datamodule, trainer) if stage is not None else {}

    metrics = fit_and_test(cfg, writer, before_fit=before_fit)
    per = getattr(captured.get("model"), "test_per_subject", None)
    if per:
        (writer.run_dir / "per_subject.json").write_text(json.dumps(per, indent=1, sort_keys=True) + "\n")
    return metrics
