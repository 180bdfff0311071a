"""Lightning system for direct gaze regression (Baseline of thesis §5.7.3)."""

from __future__ import annotations

import numpy as np
import torch
from lightning import LightningModule
from torch import nn

from nodgaze.geometry.torch import pitchyaw_angular_error_deg


class GazeRegressionModule(LightningModule):
    """Trains any ``net(image, head) -> (B, 2)`` gaze pitch/yaw regressor with an L1 gaze loss (eq. 5.6's gaze term).

    Logs ``train/loss``, ``train/angular_error_deg``, ``val/angular_error_deg``, ``test/angular_error_deg``
    and, once per validation/test epoch, an image grid of eye crops with the true (green) and predicted
    (red) gaze drawn.
    """

    def __init__(self, net: nn.Module, optimizer, scheduler=None, num_logged_images: int = 32):
        super().__init__()
        self.save_hyperparameters(ignore=["net"], logger=False)
        self.net = net
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        self.num_logged_images = num_logged_images
        self._test_errors: list[torch.Tensor] = []

    def forward(self, image: torch.Tensor, head: torch.Tensor) -> torch.Tensor:
        return self.net(image, head)

    def _shared_step(self, batch: dict) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        pred = self(batch["image"], batch["head"])
        mask = batch["has_gaze"]
        if mask.any():
            loss = (pred[mask] - batch["gaze"][mask]).abs().sum(dim=1).mean()
        else:  # a batch of landmark-only samples feeds no gaze loss
            loss = pred.sum() * 0.0
        err = pitchyaw_angular_error_deg(pred.detach(), batch["gaze"])
        return loss, pred, err[mask]

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        loss, _, err = self._shared_step(batch)
        bs = len(batch["image"])
        self.log("train/loss", loss, on_step=True, on_epoch=True, prog_bar=True, batch_size=bs)
        if len(err):
            self.log("train/angular_error_deg", err.mean(), on_epoch=True, batch_size=len(err))
        return loss

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        loss, pred, err = self._shared_step(batch)
        self.log("val/loss", loss, on_epoch=True, batch_size=len(batch["image"]))
        if len(err):
            self.log("val/angular_error_deg", err.mean(), on_epoch=True, prog_bar=True, batch_size=len(err))
        if batch_idx == 0:
            self._log_grid("val/gaze_samples", batch, pred)

    def test_step(self, batch: dict, batch_idx: int) -> None:
        loss, pred, err = self._shared_step(batch)
        self.log("test/loss", loss, on_epoch=True, batch_size=len(batch["image"]))
        if len(err):
            self.log("test/angular_error_deg", err.mean(), on_epoch=True, batch_size=len(err))
            self._test_errors.append(err.cpu())
        if batch_idx == 0:
            self._log_grid("test/gaze_samples", batch, pred)

    def on_test_epoch_start(self) -> None:
        self._test_errors = []

    def on_test_epoch_end(self) -> None:
        if self._test_errors:
            errs = torch.cat(self._test_errors)
            self.log("test/angular_error_std_deg", errs.std() if len(errs) > 1 else errs.new_zeros(()))
            self.log("test/num_samples", float(len(errs)))

    def _log_grid(self, tag: str, batch: dict, pred: torch.Tensor) -> None:
        tb = _tensorboard(self)
        if tb is None:
            return
        from nodgaze.core.viz import draw_gaze, image_grid

        n = min(self.num_logged_images, len(pred))
        imgs = batch["image"][:n].detach().cpu().numpy()
        tiles = []
        for i in range(n):
            img = imgs[i, 0] if imgs.shape[1] == 1 else imgs[i].transpose(1, 2, 0)
            img = (np.clip(img, 0, 1) * 255).astype(np.uint8)
            big = np.kron(img, np.ones((3, 3), np.uint8)) if img.ndim == 2 else img.repeat(3, 0).repeat(3, 1)
            big = draw_gaze(big, batch["gaze"][i].cpu().numpy(), color=(0, 255, 0), thickness=2)
            big = draw_gaze(big, pred[i].detach().cpu().numpy(), color=(0, 0, 255), thickness=2)
            tiles.append(big)
        grid = image_grid(tiles, ncols=8)[..., ::-1].copy()  # BGR -> RGB for TensorBoard
        tb.add_image(tag, grid, self.current_epoch, dataformats="HWC")

    def configure_optimizers(self):
        optimizer = self.optimizer_factory(params=self.parameters())
        if self.scheduler_factory is None:
            return {"optimizer": optimizer}
        scheduler = self.scheduler_factory(optimizer=optimizer)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": "epoch"}}


def _tensorboard(module: LightningModule):
    """The SummaryWriter of the first TensorBoard logger attached to the trainer, if any."""
    try:
        loggers = module.trainer.loggers
    except RuntimeError:
        return None
    from lightning.pytorch.loggers import TensorBoardLogger

    for lg in loggers:
        if isinstance(lg, TensorBoardLogger):
            return lg.experiment
    return None
