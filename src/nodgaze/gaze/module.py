"""Lightning systems for the gaze networks of thesis chapter 5 (CLGM, MTL, Baseline, MPIIGaze net).

One system, :class:`GazeModule`, trains any net ``net(image, head)`` that returns the gaze ``(B, 2)``
or a dict with ``gaze`` and optionally ``landmarks (B, 17, 2)`` with the multitask loss of eq. 5.6
(:mod:`nodgaze.gaze.losses`): landmark term on the samples tagged ``has_landmarks``, gaze term on those
tagged ``has_gaze`` (the datamodule tags mixed batches, thesis §5.6.4).

Logged: ``train/loss`` (+ ``train/gaze_loss``, ``train/landmark_loss``), ``val/angular_error_deg``,
``test/angular_error_deg`` (+ ``_std``), per-subject spread ``test/subject_{min,max,std}_deg``,
``test/landmark_error_px`` (mean over the 17 landmarks) and ``test/iris_error_px`` (landmark 17) on test
samples that have landmarks; TensorBoard: eye crops with true (green) / predicted (red) gaze and the
predicted landmarks, a per-subject error bar chart, and the CLGM modes as pictures (CLGM nets).
Checkpoints carry ``checkpoint["nodgaze"]`` (net kind and config, CLGM header) for
:func:`nodgaze.gaze.load` (read with ``weights_only=True``).
"""

from __future__ import annotations

from lightning.pytorch.loggers import TensorBoardLogger
import torch
from lightning import LightningModule
from torch import nn

from nodgaze.core.checkpoints import CHECKPOINT_FORMAT, SECTION, class_path
from nodgaze.core.tensors import as_outputs
from nodgaze.gaze.losses import landmark_distances, multitask_loss
from nodgaze.gaze.viz import clgm_modes_image, gaze_landmark_grid, subject_bar_figure
from nodgaze.geometry.torch import pitchyaw_angular_error_deg
from nodgaze.core.constraints import Interval

IRIS = 16  # index of the iris centre among the 17 CLGM landmarks (nodgaze.eyes.layout)


class GazeModule(LightningModule):
    """Trains a gaze net with eq. 5.6 (module docstring). ``w_l`` / ``w_g``: the loss weights."""

    _parameter_constraints = {"w_l": Interval(0, 1e6), "w_g": Interval(0, 1e6), "num_logged_images": Interval(0, 10_000)}

    def __init__(self, net: nn.Module, optimizer, scheduler=None, w_l: float = 1.0, w_g: float = 1.0,
                 num_logged_images: int = 32):
        super().__init__()
        self.net = net
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        self.w_l, self.w_g = float(w_l), float(w_g)
        self.num_logged_images = num_logged_images
        self._test: dict[str, list] = {}
        self.test_per_subject: dict[str, float] = {}

    def forward(self, image: torch.Tensor, head: torch.Tensor) -> dict:
        return as_outputs(self.net(image, head))

    def _step(self, batch: dict):
        out = self(batch["image"], batch["head"])
        loss, parts = multitask_loss(out, batch, self.w_l, self.w_g)
        err = pitchyaw_angular_error_deg(out["gaze"].detach(), batch["gaze"])
        return loss, parts, out, err[batch["has_gaze"]]

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        loss, parts, _, err = self._step(batch)
        bs = len(batch["image"])
        self.log("train/loss", loss, on_step=True, on_epoch=True, prog_bar=True, batch_size=bs)
        for k, v in parts.items():
            if torch.isfinite(v):
                self.log(f"train/{k}_loss", v, on_epoch=True, on_step=False, batch_size=bs)
        if len(err):
            self.log("train/angular_error_deg", err.mean(), on_epoch=True, batch_size=len(err))
        return loss

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        loss, _, out, err = self._step(batch)
        # sync_dist: under DDP the epoch value is reduced over the ranks (checkpointing and early stopping
        # see one value); a no-op in one process
        self.log("val/loss", loss, on_epoch=True, batch_size=len(batch["image"]), sync_dist=True)
        if len(err):
            self.log("val/angular_error_deg", err.mean(), on_epoch=True, prog_bar=True, batch_size=len(err),
                     sync_dist=True)
        if batch_idx == 0:
            self._log_grid("val/gaze_samples", batch, out)

    def on_test_epoch_start(self) -> None:
        self._test = {"err": [], "subject": [], "lm": []}

    def test_step(self, batch: dict, batch_idx: int) -> None:
        loss, _, out, err = self._step(batch)
        self.log("test/loss", loss, on_epoch=True, batch_size=len(batch["image"]), sync_dist=True)
        if len(err):
            self._test["err"].append(err.cpu())
            self._test["subject"].append(batch["subject"][batch["has_gaze"]].cpu())
        lm = out.get("landmarks")
        ok = torch.isfinite(batch["landmarks"]).all(-1).all(-1)
        if lm is not None and ok.any():
            self._test["lm"].append(landmark_distances(lm[ok].detach(), batch["landmarks"][ok]).cpu())
        if batch_idx == 0:
            self._log_grid("test/gaze_samples", batch, out)

    def _gathered(self, key: str) -> list:
        """``self._test[key]`` of every process (DDP: ``all_gather_object``), so that the test metrics are
        computed over all test samples, not one rank's shard."""
        mine = self._test.get(key, [])
        if not (torch.distributed.is_available() and torch.distributed.is_initialized()) \
                or torch.distributed.get_world_size() <= 1:
            return mine
        out = [None] * torch.distributed.get_world_size()
        torch.distributed.all_gather_object(out, mine)
        return [t for part in out for t in part]

    def on_test_epoch_end(self) -> None:
        for key in ("err", "subject", "lm"):
            self._test[key] = self._gathered(key)
        if self._test.get("err"):
            errs = torch.cat(self._test["err"])
            subj = torch.cat(self._test["subject"])
            # the mean over all test samples with a gaze label (= Lightning's batch-size-weighted epoch mean)
            self.log("test/angular_error_deg", errs.mean())
            self.log("test/angular_error_std_deg", errs.std() if len(errs) > 1 else errs.new_zeros(()))
            self.log("test/num_samples", float(len(errs)))
            names = self._subject_names()
            per = {names.get(int(s), str(int(s))): float(errs[subj == s].mean()) for s in torch.unique(subj)}
            self.test_per_subject = per
            vals = torch.tensor(list(per.values()))
            self.log("test/subject_min_deg", vals.min())
            self.log("test/subject_max_deg", vals.max())
            self.log("test/subject_std_deg", vals.std() if len(vals) > 1 else vals.new_zeros(()))
            self._log_subject_bars(per)
        if self._test.get("lm"):
            d = torch.cat(self._test["lm"])
            self.log("test/landmark_error_px", d.mean())
            self.log("test/iris_error_px", d[:, IRIS].mean())

    def _subject_names(self) -> dict[int, str]:
        try:
            names = self.trainer.datamodule.splits["test"].subject_names
        except (AttributeError, KeyError, RuntimeError):
            return {}
        return dict(enumerate(names))

    # --- TensorBoard ---------------------------------------------------------------------------
    def _log_grid(self, tag: str, batch: dict, out: dict) -> None:
        tb = _tensorboard(self)
        if tb is None:
            return

        n = min(self.num_logged_images, len(out["gaze"]))
        lm = out.get("landmarks")
        grid = gaze_landmark_grid(batch["image"][:n].detach().cpu().numpy(), batch["gaze"][:n].cpu().numpy(),
                                  out["gaze"][:n].detach().cpu().numpy(),
                                  None if lm is None else lm[:n].detach().cpu().numpy())
        tb.add_image(tag, grid, self.current_epoch, dataformats="HWC")

    def _log_subject_bars(self, per: dict) -> None:
        tb = _tensorboard(self)
        if tb is None or not per:
            return

        tb.add_figure("test/per_subject_error", subject_bar_figure(per), self.current_epoch)

    def on_fit_start(self) -> None:
        dec = getattr(self.net, "decoder", None)
        tb = _tensorboard(self)
        if dec is None or tb is None:
            return

        tb.add_image("clgm/modes", clgm_modes_image(dec), self.current_epoch, dataformats="HWC")

    # --- checkpoints ---------------------------------------------------------------------------
    def on_save_checkpoint(self, checkpoint: dict) -> None:
        # one "nodgaze" section per checkpoint (nodgaze.core.checkpoints): the callback writes the
        # provenance, the module adds what nodgaze.gaze.load needs to rebuild the net
        section = checkpoint.setdefault(SECTION, {})
        section.setdefault("format", CHECKPOINT_FORMAT)
        section.setdefault("module", class_path(self))
        section.update({"kind": getattr(self.net, "kind", None), "net": dict(getattr(self.net, "config", {})),
                        "clgm": getattr(getattr(self.net, "decoder", None), "header", None)})

    def configure_optimizers(self):
        optimizer = self.optimizer_factory(params=self.parameters())
        if self.scheduler_factory is None:
            return {"optimizer": optimizer}
        scheduler = self.scheduler_factory(optimizer=optimizer)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": "epoch"}}


class GazeRegressionModule(GazeModule):
    """Direct gaze regression (Baseline of thesis §5.7.3, Fig. 5.5b; MPIIGaze net): eq. 5.6's gaze term."""

    def __init__(self, net: nn.Module, optimizer, scheduler=None, num_logged_images: int = 32, w_g: float = 1.0):
        super().__init__(net, optimizer, scheduler, w_l=0.0, w_g=w_g, num_logged_images=num_logged_images)


def _tensorboard(module: LightningModule):
    """The SummaryWriter of the first TensorBoard logger attached to the trainer, if any."""
    try:
        loggers = module.trainer.loggers
    except RuntimeError:
        return None

    for lg in loggers:
        if isinstance(lg, TensorBoardLogger):
            return lg.experiment
    return None
