"""Interrupted training resumes from its last checkpoint to the same result; checkpoints load safely."""

from __future__ import annotations

import json
import pickle

import pytest
import torch
from lightning.pytorch.callbacks import Callback
from omegaconf import open_dict

from nodgaze.core.checkpoints import read_checkpoint
from nodgaze.core.errors import DataError
from nodgaze.core.runner import run_task
from nodgaze.core.training import fit_and_test

TINY = ["experiment=baseline_synthetic", "logger=none", "callbacks.rich_progress_bar=null",
        "callbacks.model_summary=null", "callbacks.lr_monitor=null", "data.source.num_subjects=4",
        "data.source.samples_per_subject=24", "data.val_subjects=1", "data.test_subjects=1",
        "data.batch_size=16", "model.net.hidden=32", "model.net.channels=[8,8,8,8]", "trainer.max_epochs=2",
        "trainer.log_every_n_steps=1"]


class CrashAt(Callback):
    """Fails at the start of epoch ``epoch``, after the previous epoch's checkpoints were written."""

    def __init__(self, epoch: int):
        self.epoch = epoch

    def on_train_epoch_start(self, trainer, pl_module):
        if trainer.current_epoch == self.epoch:
            raise RuntimeError("simulated crash")


def _run(compose_cfg, out, extra=()):
    cfg = compose_cfg("train", TINY + list(extra))
    with open_dict(cfg):
        cfg.paths.output_dir = str(out)
    return run_task(cfg, fit_and_test, run_dir=out)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return tmp_path_factory.mktemp("resume")


def test_resumed_run_ends_where_an_uninterrupted_one_does(compose_cfg, runs):
    straight = _run(compose_cfg, runs / "straight", ["trainer.max_epochs=3"])
    with pytest.raises(RuntimeError, match="simulated crash"):
        _run(compose_cfg, runs / "resumed", ["trainer.max_epochs=3", "+callbacks.crash._target_=test_training_resume.CrashAt",
                                             "+callbacks.crash.epoch=2"])
    crashed = json.loads((runs / "resumed" / "metrics.json").read_text())
    assert crashed["complete"] is False and "test/angular_error_deg" not in crashed
    resumed = _run(compose_cfg, runs / "resumed", ["trainer.max_epochs=3", "ckpt_path=last"])
    assert resumed["resumed_from"].endswith("checkpoints/last.ckpt")
    for key in ("test/angular_error_deg", "val/angular_error_deg", "test/loss"):
        assert resumed[key] == pytest.approx(straight[key], rel=1e-5, abs=1e-6), key
    # and the weights are the same
    a = torch.load(runs / "straight" / "checkpoints" / "last.ckpt", weights_only=True)["state_dict"]
    b = torch.load(runs / "resumed" / "checkpoints" / "last.ckpt", weights_only=True)["state_dict"]
    assert max(float((a[k] - b[k]).abs().max()) for k in a) < 1e-5
    # provenance of what ran is in metrics.json and in the checkpoint
    m = json.loads((runs / "straight" / "metrics.json").read_text())
    assert m["complete"] is True and m["provenance/commit"] and m["provenance/version"]
    info = read_checkpoint(runs / "straight" / "checkpoints" / "best.ckpt")["nodgaze"]
    assert info["module"] == "nodgaze.gaze.module.GazeRegressionModule"
    assert info["model_config"]["net"]["hidden"] == 32


def test_checkpoints_of_other_models_or_with_code_are_refused(runs, tmp_path):
    ckpt = runs / "straight" / "checkpoints" / "best.ckpt"
    with pytest.raises(DataError, match=r"best\.ckpt: checkpoint of nodgaze\.gaze\.module\.GazeRegressionModule "
                                         r"\(network nodgaze\.gaze\.nets\.BaselineGazeNet\), but the configured "
                                         r"model is some\.OtherModule"):
        read_checkpoint(ckpt, "some.OtherModule")
    evil = tmp_path / "evil.ckpt"
    torch.save({"state_dict": {}, "nodgaze": {"format": 1}, "payload": pickle.loads}, evil)  # a global: code
    with pytest.raises(DataError, match=r"evil\.ckpt: refusing to load: the file holds Python objects"):
        read_checkpoint(evil)
    foreign = tmp_path / "foreign.ckpt"
    torch.save({"state_dict": {"w": torch.zeros(2)}}, foreign)
    with pytest.raises(DataError, match=r"foreign\.ckpt: not a nodgaze checkpoint"):
        read_checkpoint(foreign)
    (tmp_path / "junk.ckpt").write_bytes(b"not a zip, not a pickle")
    with pytest.raises(DataError, match=r"junk\.ckpt: not a readable PyTorch checkpoint"):
        read_checkpoint(tmp_path / "junk.ckpt")
    old = torch.load(ckpt, weights_only=True)
    old["nodgaze"]["format"] = 99
    torch.save(old, tmp_path / "future.ckpt")
    with pytest.raises(DataError, match=r"checkpoint format 99 .* this nodgaze reads format 1"):
        read_checkpoint(tmp_path / "future.ckpt")


def test_testing_a_foreign_checkpoint_is_a_config_error(compose_cfg, tmp_path):
    from nodgaze.core.errors import ConfigError
    from nodgaze.core.training import test_checkpoint

    foreign = tmp_path / "foreign.ckpt"
    torch.save({"state_dict": {}}, foreign)
    cfg = compose_cfg("train", TINY + [f"ckpt_path={foreign}"])
    with pytest.raises(ConfigError, match=r"ckpt_path.*foreign\.ckpt: not a nodgaze checkpoint"):
        test_checkpoint(cfg, None)
