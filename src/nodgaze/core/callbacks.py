"""Lightning callbacks of the project (the checkpoint provenance one is in :mod:`nodgaze.core.checkpoints`)."""

from __future__ import annotations

import random

import numpy as np
import torch
from lightning.pytorch.callbacks import Callback

from nodgaze.core.constraints import SEED

__all__ = ["EpochSeed"]


class EpochSeed(Callback):
    """Reseeds Python, NumPy and torch at the start of every training epoch from ``(seed, epoch)``.

    Everything random inside an epoch (shuffling, dropout, augmentation) then depends only on the seed and
    the epoch number, not on how many random numbers earlier epochs, validation or a restart consumed:
    a run resumed from its last checkpoint (``ckpt_path=last``) ends with the same weights and metrics as
    one that was never interrupted (tests/core/test_training_resume.py).
    """

    _parameter_constraints = {"seed": SEED}

    def __init__(self, seed: int = 0):
        super().__init__()
        self.seed = int(seed)

    def on_train_epoch_start(self, trainer, pl_module) -> None:
        seq = np.random.SeedSequence([self.seed, int(trainer.current_epoch)])
        s32, s64 = (int(v) for v in seq.generate_state(2, dtype=np.uint32))
        random.seed(s32)
        np.random.seed(s32)
        torch.manual_seed((s64 << 32) | s32)
