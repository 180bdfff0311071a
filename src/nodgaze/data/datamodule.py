"""Lightning DataModule over any :class:`~nodgaze.core.GazeSamples` source, split by subject.

Batches are dicts: ``image (B, C, H, W)`` float in [0, 1], ``gaze (B, 2)``, ``head (B, 2)`` (pitch/yaw
radians, SPEC §1), ``landmarks (B, 17, 2)`` pixels (NaN where absent), ``has_gaze (B,)``,
``has_landmarks (B,)`` (which losses a sample feeds, thesis §5.6.4), ``subject (B,)``.
"""

from __future__ import annotations

import logging
from typing import Callable, Sequence

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples

log = logging.getLogger(__name__)


class GazeTorchDataset(Dataset):
    """A torch view of :class:`GazeSamples` (images converted once, to float32 in [0, 1])."""

    def __init__(self, samples: GazeSamples):
        self.samples = samples
        imgs = samples.images.astype(np.float32) / 255.0
        self.images = torch.from_numpy(imgs[:, None] if imgs.ndim == 3 else imgs.transpose(0, 3, 1, 2).copy())
        self.gaze = torch.from_numpy(samples.gaze)
        self.head = torch.from_numpy(samples.head)
        self.landmarks = torch.from_numpy(samples.landmarks)
        self.has_gaze = torch.from_numpy(samples.has_gaze)
        self.has_landmarks = torch.from_numpy(samples.has_landmarks)
        self.subject = torch.from_numpy(samples.subject)

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, i: int) -> dict:
        return {"image": self.images[i], "gaze": self.gaze[i], "head": self.head[i],
                "landmarks": self.landmarks[i], "has_gaze": self.has_gaze[i],
                "has_landmarks": self.has_landmarks[i], "subject": self.subject[i]}


def split_subjects(subjects: Sequence[int], val_subjects: int | Sequence, test_subjects: int | Sequence,
                   names: Sequence[str], seed: int) -> tuple[list[int], list[int], list[int]]:
    """Disjoint train/val/test subject index lists.

    ``val_subjects`` / ``test_subjects``: a count (drawn from a seeded permutation) or explicit subject
    names. No subject is ever in two splits.
    """
    uniq = sorted(int(s) for s in set(subjects) if s >= 0)

    def resolve(spec, pool, key):
        if isinstance(spec, int):
            if spec < 0 or spec >= len(pool):
                raise ConfigError(key, f"needs 0 <= n < {len(pool)} (available subjects), got {spec}")
            return pool[len(pool) - spec:] if spec else []
        wanted = [str(s) for s in spec]
        idx = [i for i in pool if names[i] in wanted]
        missing = sorted(set(wanted) - {names[i] for i in idx})
        if missing:
            raise ConfigError(key, f"unknown subjects {missing}; available: {[names[i] for i in pool]}")
        return idx

    rng = np.random.default_rng(seed)
    pool = [uniq[i] for i in rng.permutation(len(uniq))]
    test = resolve(test_subjects, pool, "data.test_subjects")
    pool = [s for s in pool if s not in test]
    val = resolve(val_subjects, pool, "data.val_subjects")
    train = [s for s in pool if s not in val]
    if not train:
        raise ConfigError("data.val_subjects", "no subject left for training")
    return sorted(train), sorted(val), sorted(test)


class GazeDataModule(L.LightningDataModule):
    """Subject-disjoint train/val/test splits over a GazeSamples source.

    ``source``: a callable returning GazeSamples (Hydra ``_partial_: true`` config of a reader or
    generator), called once in :meth:`setup`.
    """

    def __init__(self, source: Callable[[], GazeSamples], val_subjects: int | Sequence = 2,
                 test_subjects: int | Sequence = 3, split_seed: int = 0, batch_size: int = 64,
                 num_workers: int = 0, pin_memory: bool = False, **_ignored):
        super().__init__()
        if batch_size <= 0:
            raise ConfigError("data.batch_size", f"must be positive, got {batch_size}")
        self.source = source
        self.val_subjects = val_subjects
        self.test_subjects = test_subjects
        self.split_seed = split_seed
        self.batch_size = batch_size
        self.num_workers = num_workers
        self.pin_memory = pin_memory
        self.samples: GazeSamples | None = None
        self.splits: dict[str, GazeSamples] = {}

    def setup(self, stage: str | None = None) -> None:
        if self.samples is not None:
            return
        self.samples = self.source() if callable(self.source) else self.source
        s = self.samples
        train, val, test = split_subjects(s.subject, self.val_subjects, self.test_subjects,
                                          s.subject_names, self.split_seed)
        for name, ids in (("train", train), ("val", val), ("test", test)):
            self.splits[name] = s.select(np.isin(s.subject, ids))
            log.info("%s: %d samples from subjects %s", name, len(self.splits[name]),
                     [s.subject_names[i] for i in ids])
        self._datasets = {k: GazeTorchDataset(v) for k, v in self.splits.items()}

    def _loader(self, split: str, shuffle: bool) -> DataLoader:
        ds = self._datasets[split]
        return DataLoader(ds, batch_size=self.batch_size, shuffle=shuffle, num_workers=self.num_workers,
                          pin_memory=self.pin_memory, persistent_workers=self.num_workers > 0,
                          drop_last=shuffle and len(ds) > self.batch_size)

    def train_dataloader(self) -> DataLoader:
        return self._loader("train", True)

    def val_dataloader(self) -> DataLoader:
        return self._loader("val" if len(self._datasets["val"]) else "test", False)

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", False)
