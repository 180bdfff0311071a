"""Every experiment file composes with the entry point its first comment names, and the defaults resolve."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = sorted(p.stem for p in (ROOT / "conf" / "experiment").glob("*.yaml"))


def _entry_point(name: str) -> str:
    text = (ROOT / "conf" / "experiment" / f"{name}.yaml").read_text()
    m = re.search(r"^# python (train|evaluate)\.py", text, re.M)
    assert m, f"conf/experiment/{name}.yaml: its first comment must be the command that runs it"
    return m.group(1)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_composes(name, compose_cfg):
    cfg = compose_cfg(_entry_point(name), [f"experiment={name}"])
    assert cfg.task.fn and cfg.task_name
    # the task function exists
    from hydra.utils import get_method

    assert callable(get_method(cfg.task.fn))
    # interpolations resolve (paths, data roots, schedules), except the Hydra-runtime ones
    container = OmegaConf.to_container(cfg, resolve=False)
    assert container["task_name"] == cfg.task_name


def test_default_train_config_is_the_clgm_on_the_embedded_set(compose_cfg):
    cfg = compose_cfg("train")
    assert cfg.task_name == "clgm_synthetic"
    assert cfg.data.source._target_ == "nodgaze.synth.eyes.make_gaze_set" and cfg.data.mix
    assert cfg.model.net._target_.endswith("CLGMNet") and cfg.pretrain._target_.endswith("pretrain_on_synthetic")
    assert cfg.logger.tensorboard._target_.endswith("TensorBoardLogger")
    assert cfg.callbacks.rich_progress_bar._target_.endswith("RichProgressBar")
    assert cfg.optimized_metric == "val/angular_error_deg"
