"""Training DiffNet on pairs of one subject (Liu et al. 2018; thesis §6.6.3) with Lightning."""

from __future__ import annotations

import torch
from lightning import LightningModule

from nodgaze.adaptation.methods import DiffNet
from nodgaze.geometry.torch import pitchyaw_angular_error_deg


class DiffNetModule(LightningModule):
    """L1 loss on the predicted gaze difference ``D(I_j, I_i) = g_j - g_i`` of same-subject pairs.

    Batches are :class:`~nodgaze.data.datamodule.GazePairDataset` items. Logs ``train/loss`` and
    ``val/diff_error_deg`` (angle between ``g_i + D`` and ``g_j``).
    """

    def __init__(self, net: DiffNet, lr: float = 1e-3, weight_decay: float = 1e-5):
        super().__init__()
        self.net, self.lr, self.weight_decay = net, float(lr), float(weight_decay)

    def _step(self, batch: dict) -> tuple[torch.Tensor, torch.Tensor]:
        d = self.net(batch["target"], batch["target_head"], batch["image"], batch["head"])
        loss = (d - batch["dg"]).abs().sum(1).mean()
        err = pitchyaw_angular_error_deg((batch["gaze"] + d).detach(), batch["gaze"] + batch["dg"])
        return loss, err

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        loss, _ = self._step(batch)
        self.log("diffnet/train_loss", loss, on_epoch=True, batch_size=len(batch["image"]))
        return loss

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        loss, err = self._step(batch)
        self.log("diffnet/val_diff_error_deg", err.mean(), on_epoch=True, batch_size=len(err))

    def configure_optimizers(self):
        return torch.optim.Adam(self.net.parameters(), lr=self.lr, weight_decay=self.weight_decay)
