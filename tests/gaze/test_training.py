"""End-to-end: the Baseline system trains on GazeSamples and its test error is a real measurement."""

from __future__ import annotations


import numpy as np
import pytest
import torch

from nodgaze.core.samples import GazeSamples
from nodgaze.data.datamodule import GazeDataModule, split_subjects
from nodgaze.core.errors import ConfigError
from nodgaze.gaze.module import GazeRegressionModule
from nodgaze.gaze.nets import BaselineGazeNet


def _bar_samples(n_subjects=6, per=40, seed=0) -> GazeSamples:
    """Images whose bright bar position encodes the gaze: a learnable toy with known labels."""
    rng = np.random.default_rng(seed)
    n = n_subjects * per
    gaze = rng.uniform(-0.4, 0.4, (n, 2)).astype(np.float32)
    imgs = np.zeros((n, 36, 60), np.uint8)
    cols = np.clip(((gaze[:, 1] / 0.8 + 0.5) * 59).round().astype(int), 0, 59)
    rows = np.clip(((gaze[:, 0] / 0.8 + 0.5) * 35).round().astype(int), 0, 35)
    for i in range(n):
        imgs[i, :, max(cols[i] - 2, 0):cols[i] + 3] = 200
        imgs[i, max(rows[i] - 2, 0):rows[i] + 3, :] += 50
    return GazeSamples(images=imgs, gaze=gaze, head=np.zeros((n, 2)), subject=np.repeat(np.arange(n_subjects), per))


def test_split_subjects_disjoint_and_named():
    names = [f"s{i:02d}" for i in range(8)]
    tr, va, te = split_subjects(np.repeat(np.arange(8), 3), 2, ["s03", "s05"], names, seed=1)
    assert set(te) == {3, 5}
    assert len(va) == 2 and not (set(va) & set(te)) and not (set(tr) & (set(va) | set(te)))
    assert sorted(tr + va + te) == list(range(8))
    with pytest.raises(ConfigError, match="unknown subjects"):
        split_subjects(np.arange(8), 1, ["nobody"], names, seed=0)
    with pytest.raises(ConfigError, match="data.test_subjects"):
        split_subjects(np.arange(8), 1, 8, names, seed=0)


def test_batches_follow_the_contract():
    dm = GazeDataModule(source=_bar_samples, val_subjects=1, test_subjects=1, batch_size=16)
    dm.setup()
    batch = next(iter(dm.train_dataloader()))
    assert batch["image"].shape == (16, 1, 36, 60) and batch["image"].dtype == torch.float32
    assert float(batch["image"].max()) <= 1.0
    assert batch["gaze"].shape == (16, 2) and batch["landmarks"].shape == (16, 17, 2)
    assert batch["has_gaze"].all() and not batch["has_landmarks"].any()
    subj = {k: set(v.subject.tolist()) for k, v in dm.splits.items()}
    assert not (subj["train"] & subj["test"]) and not (subj["val"] & subj["test"])


def test_baseline_learns_and_reports_test_error(tmp_path):
    import lightning as L

    L.seed_everything(0)
    dm = GazeDataModule(source=_bar_samples, val_subjects=1, test_subjects=1, batch_size=32)
    net = BaselineGazeNet(hidden=64, channels=(8, 8, 16, 16), dropout=0.0)
    # lr 1e-3: at 3e-3 some batch orders stall near the mean predictor (12 deg), which made the bound flaky
    model = GazeRegressionModule(net, optimizer=lambda params: torch.optim.Adam(params, lr=1e-3))
    trainer = L.Trainer(max_epochs=25, accelerator="cpu", logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, default_root_dir=tmp_path)
    trainer.fit(model, dm)
    res = trainer.test(model, dm, verbose=False)[0]
    # labels span about +-23 deg: predicting the mean would err ~15 deg; a learnt map must beat it by far
    assert res["test/angular_error_deg"] < 6.0
