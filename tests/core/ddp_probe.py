"""A callback the DDP test adds to a real ``train.py trainer=ddp_cpu`` run (``+callbacks.probe``):
each rank writes what it trained on and the epoch losses to ``<dirpath>/probe_<rank>.json``."""

from __future__ import annotations

import json
from pathlib import Path

from lightning.pytorch.callbacks import Callback


class ShardProbe(Callback):
    def __init__(self, dirpath: str):
        self.dirpath = Path(dirpath)
        self.seen: dict[int, list] = {}
        self.losses: list[float] = []

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
        real = batch["has_gaze"]  # the real-like samples of a mixed batch (gaze loss)
        g = batch["gaze"][real].tolist()
        self.seen.setdefault(trainer.current_epoch, []).append(
            {"real": [[round(a, 6), round(b, 6)] for a, b in g], "n_real": int(real.sum()),
             "n_synthetic": int((~real).sum())})

    def on_train_epoch_end(self, trainer, pl_module):
        v = trainer.callback_metrics.get("train/loss_epoch")
        if v is not None:
            self.losses.append(float(v))

    def on_fit_end(self, trainer, pl_module):
        self.dirpath.mkdir(parents=True, exist_ok=True)
        sampler = trainer.train_dataloader.sampler
        out = {"rank": trainer.global_rank, "world_size": trainer.world_size, "strategy": type(trainer.strategy).__name__,
               "backend": str(getattr(trainer.strategy, "_process_group_backend", "")), "sampler": type(sampler).__name__,
               "epochs": {str(k): v for k, v in self.seen.items()}, "losses": self.losses}
        (self.dirpath / f"probe_{trainer.global_rank}.json").write_text(json.dumps(out))
