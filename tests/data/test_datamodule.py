"""Protocols (LOSO, k-fold, cross-session test source) and mixed real + synthetic batches (thesis §5.6.4)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.data.datamodule import GazeDataModule, MixedBatchSampler, protocol_test_names, refine_images


def _samples(names, per=4, seed=0, landmarks=False, value=100) -> GazeSamples:
    rng = np.random.default_rng(seed)
    n = len(names) * per
    lm = rng.uniform(0, 30, (n, 17, 2)) if landmarks else None
    return GazeSamples(images=np.full((n, 36, 60), value, np.uint8), gaze=rng.uniform(-0.3, 0.3, (n, 2)),
                       head=np.zeros((n, 2)), subject=np.repeat(np.arange(len(names)), per), landmarks=lm,
                       subject_names=list(names))


NAMES = [f"p{i:02d}" for i in range(15)]


def test_loso_every_fold_tests_one_subject_once():
    seen = []
    for k in range(15):
        dm = GazeDataModule(source=lambda: _samples(NAMES), protocol="loso", fold=k, val_subjects=1)
        dm.setup()
        sp = dm.split_subject_names
        assert sp["test"] == [NAMES[k]] and len(sp["val"]) == 1 and len(sp["train"]) == 13
        assert not set(sp["train"]) & (set(sp["val"]) | set(sp["test"]))
        seen += sp["test"]
        assert len(dm.splits["test"]) == 4
    assert seen == NAMES
    with pytest.raises(ConfigError, match=r"data.fold.*0\.\.14"):
        GazeDataModule(source=lambda: _samples(NAMES), protocol="loso", fold=15).setup()


def test_kfold_groups_are_contiguous_and_cover_all():
    names = [f"s{i:02d}" for i in range(50)]
    folds = [protocol_test_names(names, "kfold", k, 3) for k in range(3)]
    assert [len(f) for f in folds] == [17, 17, 16] and sum(folds, []) == names
    with pytest.raises(ConfigError, match="data.num_folds"):
        protocol_test_names(names, "kfold", 0, 1)


def test_test_source_gives_the_test_split_cross_session():
    train_src = _samples(NAMES[:4], value=10)          # e.g. Eyediap SP-CS
    test_src = _samples(NAMES[:4], per=6, value=200)   # SP-CS + MP-CS
    dm = GazeDataModule(source=lambda: train_src, test_source=lambda: test_src, protocol="loso", fold=2,
                        val_subjects=1, batch_size=4)
    dm.setup()
    assert dm.split_subject_names["test"] == ["p02"] and len(dm.splits["test"]) == 6
    assert (dm.splits["test"].images == 200).all() and (dm.splits["train"].images == 10).all()
    assert "p02" not in {dm.splits["train"].subject_names[i] for i in set(dm.splits["train"].subject.tolist())}
    assert (dm.splits["val"].images == 10).all()
    dm2 = GazeDataModule(source=lambda: train_src, test_source=lambda: test_src, protocol="loso", fold=2,
                         val_subjects=1, val_from="test_source")
    dm2.setup()
    assert (dm2.splits["val"].images == 200).all() and len(dm2.splits["val"]) == 6


def test_mixed_batches_m_real_plus_m_synthetic_with_loss_tags():
    real = _samples(NAMES[:5], per=8, value=50)
    syn = _samples(["u0", "u1"], per=10, landmarks=True, value=200)
    dm = GazeDataModule(source=lambda: real, synthetic=lambda: syn, mix_m=4, protocol="loso", fold=0,
                        val_subjects=1, batch_size=8)
    dm.setup()
    batches = list(dm.train_dataloader())
    assert len(batches) == 3 * 8 // 4
    for b in batches:
        assert b["image"].shape == (8, 1, 36, 60)
        is_real = b["image"][:, 0, 0, 0] < 0.5
        assert is_real[:4].all() and not is_real[4:].any()
        # gaze loss on real samples only, landmark loss on synthetic only (thesis §5.6.4)
        assert b["has_gaze"][:4].all() and not b["has_gaze"][4:].any()
        assert b["has_landmarks"][4:].all() and not b["has_landmarks"][:4].any()
    val = next(iter(dm.val_dataloader()))
    assert (val["image"] < 0.5).all()  # validation and test are real only


def test_sampler_is_deterministic_and_cycles_synthetic():
    a, b = MixedBatchSampler(10, 3, 2, seed=1), MixedBatchSampler(10, 3, 2, seed=1)
    ea, eb = list(a), list(b)
    assert ea == eb and len(ea) == 5 and all(len(x) == 4 for x in ea)
    assert sorted(i for x in ea for i in x[:2]) == list(range(10))
    assert all(10 <= i < 13 for x in ea for i in x[2:]) and list(a) != ea  # next epoch reshuffles


def test_refinement():
    rng = np.random.default_rng(0)
    imgs = rng.integers(100, 130, (3, 36, 60)).astype(np.uint8)
    eq = refine_images(imgs, "histeq")
    assert eq.min() == 0 and eq.max() == 255
    bl = refine_images(imgs, "blur", 1.5)
    assert bl.std() < imgs.astype(float).std() / 2
    assert refine_images(imgs, "none") is imgs
    with pytest.raises(ConfigError, match="data.refine"):
        refine_images(imgs, "gan")


def test_test_only_protocol():
    dm = GazeDataModule(source=lambda: _samples(NAMES[:3]), protocol="test_only")
    dm.setup()
    assert len(dm.splits["test"]) == 12 and len(dm.splits["train"]) == 0
    assert next(iter(dm.test_dataloader()))["image"].dtype == torch.float32
