"""Lightning systems of gaze redirection: synthetic pre-training (thesis §6.4.2, eq. 6.4) and the
self-supervised domain adaptation on real data (§6.4.3, eq. 6.5-6.6)."""

from __future__ import annotations

from lightning.pytorch.loggers import TensorBoardLogger
import numpy as np
import torch
from lightning import LightningModule
from torch import nn

from nodgaze.redirection.angles import DeltaGazeRange
from nodgaze.redirection.net import RedirectionNet
from nodgaze.redirection.sampler import warp
from nodgaze.redirection.viz import LADDER_DEG, field_picture, redirection_grid


def _tensorboard(module: LightningModule):
    try:
        loggers = module.trainer.loggers
    except RuntimeError:
        return None

    return next((lg.experiment for lg in loggers if isinstance(lg, TensorBoardLogger)), None)


def redirection_loss(net: RedirectionNet, batch: dict, seg_weight: float = 1.0) -> dict:
    """Eq. 6.4: ``|I o R(I, dg, h) - G_I|_1 + |S_I o R(I, dg, h) - S_G|_1`` (means over pixels).

    The segmentation ``S`` is warped by the field predicted from the image; the net never sees it.
    Also returns ``identity_l1`` = ``|I - G_I|_1``, the loss of redirecting nothing, for reference.
    """
    out, field = net.redirect(batch["image"], batch["dg"], batch["head"])
    image_l1 = (out - batch["target"]).abs().mean()
    res = {"image_l1": image_l1, "identity_l1": (batch["image"] - batch["target"]).abs().mean(), "field": field,
           "output": out}
    if "seg" in batch and seg_weight:
        seg_l1 = (warp(batch["seg"], field, net.padding) - batch["target_seg"]).abs().mean()
        res["seg_l1"] = seg_l1
        res["loss"] = image_l1 + seg_weight * seg_l1
    else:
        res["loss"] = image_l1
    return res


class RedirectionModule(LightningModule):
    """Pre-trains :class:`RedirectionNet` on aligned synthetic pairs with eq. 6.4 (thesis §6.4.2).

    Logs ``train/loss``, ``train/image_l1``, ``train/seg_l1``, ``val/image_l1``, ``val/seg_l1``,
    ``val/identity_l1`` and, per validation epoch, a redirection grid (an original, then its Δg ladder)
    and warp-field pictures to TensorBoard.
    """

    def __init__(self, net: RedirectionNet, optimizer, seg_weight: float = 1.0, num_logged: int = 6):
        super().__init__()
        self.save_hyperparameters(ignore=["net"], logger=False)
        self.net = net
        self.optimizer_factory = optimizer
        self.seg_weight = float(seg_weight)
        self.num_logged = num_logged

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        r = redirection_loss(self.net, batch, self.seg_weight)
        bs = len(batch["image"])
        self.log("train/loss", r["loss"], on_step=True, on_epoch=True, prog_bar=True, batch_size=bs)
        self.log("train/image_l1", r["image_l1"], on_epoch=True, batch_size=bs)
        if "seg_l1" in r:
            self.log("train/seg_l1", r["seg_l1"], on_epoch=True, batch_size=bs)
        return r["loss"]

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        r = redirection_loss(self.net, batch, self.seg_weight)
        bs = len(batch["image"])
        for k in ("loss", "image_l1", "seg_l1", "identity_l1"):
            if k in r:
                self.log(f"val/{k}", r[k], on_epoch=True, prog_bar=k == "image_l1", batch_size=bs)
        if batch_idx == 0:
            log_redirection_pictures(self, batch, r["field"], "val")

    def configure_optimizers(self):
        return self.optimizer_factory(params=self.net.parameters())


def log_redirection_pictures(module: LightningModule, batch: dict, field: torch.Tensor, prefix: str) -> None:
    tb = _tensorboard(module)
    if tb is None:
        return
    n = min(module.num_logged, len(batch["image"]))
    grid = redirection_grid(module.net, batch["image"][:n], batch["head"][:n], LADDER_DEG)
    tb.add_image(f"{prefix}/redirection_grid", grid, module.current_epoch, dataformats="HWC")
    pics = [field_picture(field[i]) for i in range(n)]
    tb.add_image(f"{prefix}/warp_fields", np.concatenate(pics, 1), module.current_epoch, dataformats="HWC")


class RedirectionDAModule(LightningModule):
    """Self-supervised domain adaptation of a pre-trained redirection net on real data (thesis §6.4.3).

    Manual optimisation, two SGD optimisers, alternating minibatches (even batches: cycle, odd: gaze):

    - cycle loss (eq. 6.5) ``|I_dg o R(I_dg, -dg, h) - I|_1`` steps the image encoder only;
    - gaze loss (eq. 6.6) ``|E(I o R(I, dg, h), h) - (g + dg)|_2`` through the frozen, real-trained
      estimator ``E`` steps the head-pose and dg branches only.

    The decoder and bottleneck never change; the estimator is frozen (no gradients, eval mode always).
    ``dg`` per sample from ``dg_range`` (:class:`~nodgaze.redirection.angles.DeltaGazeRange`).
    ``cycle_params``: which image-encoder parameters the cycle loss steps, ``all`` (the whole branch) or
    ``deep`` (its last stage only: the full/half-resolution stages, whose maps skip into the decoder, stay
    frozen with it; docs/adaptation.md for why and what was measured). ``cycle_every``: one cycle step per
    this many gaze steps (1 = strict alternation, thesis §6.4.3). ``gaze_lr``: the gaze step's rate
    (None: ``lr``).

    A batch that carries ``dg`` (:class:`FixedPairs`: held-out images with angles drawn once) uses it, so
    the validation losses of every epoch are measured on the same pairs; training batches draw ``dg``
    afresh. Logged to TensorBoard: ``da/cycle_loss`` and ``da/gaze_loss`` per step (and epoch means),
    ``val/cycle_loss`` and ``val/gaze_loss`` per validation epoch. With ``select_best`` the net's weights
    at the validation epoch (epoch >= 1) of the lowest ``val/gaze_loss`` are kept in :attr:`best_state`
    (:attr:`best_epoch`, :attr:`val_history`): model selection of the DA epoch on the validation pairs.
    """

    def __init__(self, net: RedirectionNet, estimator: nn.Module, dg_range: DeltaGazeRange, lr: float = 0.01,
                 momentum: float = 0.9, seed: int = 0, num_logged: int = 6, cycle_params: str = "all",
                 cycle_every: int = 1, gaze_lr: float | None = None, select_best: bool = False):
        super().__init__()
        self.automatic_optimization = False
        self.net = net
        self.estimator = estimator
        for p in self.estimator.parameters():
            p.requires_grad_(False)
        self.estimator.eval()
        self.dg_range = dg_range
        self.lr, self.momentum = float(lr), float(momentum)
        self.gaze_lr = float(lr if gaze_lr is None else gaze_lr)
        self.num_logged = num_logged
        if cycle_params not in ("all", "deep"):
            raise ValueError(f"cycle_params must be 'all' or 'deep', got {cycle_params!r}")
        if int(cycle_every) < 1:
            raise ValueError(f"cycle_every must be >= 1, got {cycle_every}")
        self.cycle_params, self.cycle_every = cycle_params, int(cycle_every)
        self._rng = np.random.default_rng(seed)
        self.select_best = bool(select_best)
        self.best_state, self.best_epoch, self.val_history = None, None, []
        self._val_sums = None

    def train(self, mode: bool = True):
        super().train(mode)
        self.estimator.eval()  # frozen: BN statistics and dropout stay as trained
        return self

    def configure_optimizers(self):
        return [torch.optim.SGD(self.net.image_encoder_parameters(self.cycle_params), lr=self.lr,
                                momentum=self.momentum),
                torch.optim.SGD(self.net.condition_parameters(), lr=self.gaze_lr, momentum=self.momentum)]

    def _dg(self, n: int, like: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(self.dg_range.sample(n, self._rng)).to(like)

    def _batch_dg(self, batch: dict) -> torch.Tensor:
        return batch["dg"] if "dg" in batch else self._dg(len(batch["image"]), batch["head"])

    def cycle_loss(self, batch: dict) -> torch.Tensor:
        image, head = batch["image"], batch["head"]
        dg = self._batch_dg(batch)
        red, _ = self.net.redirect(image, dg, head)
        back, _ = self.net.redirect(red, -dg, head)
        return (back - image).abs().mean()

    def gaze_loss(self, batch: dict) -> torch.Tensor:
        image, head, gaze = batch["image"], batch["head"], batch["gaze"]
        dg = self._batch_dg(batch)
        red, _ = self.net.redirect(image, dg, head)
        return (self.estimator(red, head) - (gaze + dg)).norm(dim=1).mean()

    def training_step(self, batch: dict, batch_idx: int) -> None:
        opt_cycle, opt_gaze = self.optimizers()
        bs = len(batch["image"])
        self.net.zero_grad(set_to_none=True)
        if batch_idx % (self.cycle_every + 1) == 0:
            loss = self.cycle_loss(batch)
            opt_cycle.zero_grad()
            self.manual_backward(loss)
            opt_cycle.step()
            self.log("da/cycle_loss", loss, on_step=True, on_epoch=True, batch_size=bs)
        else:
            loss = self.gaze_loss(batch)
            opt_gaze.zero_grad()
            self.manual_backward(loss)
            opt_gaze.step()
            self.log("da/gaze_loss", loss, on_step=True, on_epoch=True, prog_bar=True, batch_size=bs)

    def on_validation_epoch_start(self) -> None:
        self._val_sums = np.zeros(3)

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        bs = len(batch["image"])
        cycle, gaze = self.cycle_loss(batch), self.gaze_loss(batch)
        self.log("val/cycle_loss", cycle, on_epoch=True, batch_size=bs)
        self.log("val/gaze_loss", gaze, on_epoch=True, batch_size=bs)
        if self._val_sums is not None:
            self._val_sums += (float(cycle) * bs, float(gaze) * bs, bs)
        if batch_idx == 0:
            field = self.net(batch["image"], self._batch_dg(batch), batch["head"])
            log_redirection_pictures(self, batch, field, "da")

    def on_validation_epoch_end(self) -> None:
        if self._val_sums is None or not self._val_sums[2] or self.trainer.sanity_checking:
            return
        cycle, gaze = self._val_sums[:2] / self._val_sums[2]
        # a validation before fit() (trainer.validate) is epoch 0: the pre-trained net
        epoch = int(self.current_epoch) + (1 if self.trainer.state.fn == "fit" else 0)
        self.val_history.append({"epoch": epoch, "val_cycle_loss": float(cycle), "val_gaze_loss": float(gaze)})
        if self.select_best and epoch >= 1 and (self.best_epoch is None or gaze < self._best_gaze):
            self._best_gaze, self.best_epoch = float(gaze), epoch
            self.best_state = {k: v.detach().clone() for k, v in self.net.state_dict().items()}


class FixedPairs(torch.utils.data.Dataset):
    """Held-out images with one redirection angle each, drawn once (``seed``): the same pairs at every
    evaluation, so a loss measured before and after a training is measured on the same draws."""

    def __init__(self, dataset, dg_range: DeltaGazeRange, seed: int):
        self.dataset = dataset
        self.dg = torch.from_numpy(dg_range.sample(len(dataset), np.random.default_rng(seed)))

    def __len__(self) -> int:
        return len(self.dataset)

    def __getitem__(self, i):
        return dict(self.dataset[i], dg=self.dg[i])
