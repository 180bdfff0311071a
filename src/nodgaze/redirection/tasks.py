"""Redirection tasks: pre-train on synthetic pairs (thesis §6.4.2), adapt to a real domain (§6.4.3).

``train_redirection(cfg, writer)`` (task ``redirection``) trains the net on the renderer's groups and,
with ``redirection.domain_adaptation.enabled``, trains the generic estimator on ``cfg.data`` and adapts
the net to that data. The helpers are shared with the adaptation task (:mod:`nodgaze.adaptation.tasks`).
"""

from __future__ import annotations

import copy
import logging
from pathlib import Path

import cv2
import numpy as np
import torch
from omegaconf import DictConfig
from torch.utils.data import DataLoader

from nodgaze.core.errors import ConfigError
from nodgaze.core.results import ResultsWriter
from nodgaze.core.tensors import as_tensors
from nodgaze.core.training import build, instantiate, make_trainer
from nodgaze.core.constraints import COUNT0, LR, UNIT, Interval, Options, reads
from nodgaze.data.datamodule import GazeTorchDataset
from nodgaze.redirection.achieved import achieved_redirection
from nodgaze.redirection.angles import dg_range
from nodgaze.redirection.module import RedirectionDAModule, RedirectionModule
from nodgaze.redirection.viz import LADDER_DEG, redirection_grid

log = logging.getLogger(__name__)


#: the ``redirection`` group's own keys (its ``net``, ``data`` and ``optimizer`` nodes are their targets')
REDIRECTION_CONSTRAINTS = {
    "seg_weight": Interval(0, 1e6), "epochs": COUNT0, "achieved_pairs": Interval(1, 1_000_000),
    "domain_adaptation": {"epochs": COUNT0, "lr": LR, "momentum": UNIT, "batch_size": Interval(1, 1_000_000),
                          "cycle_params": Options(("all", "deep")), "cycle_every": Interval(1, 1000), "gaze_lr": LR},
}


def pretrain_redirection(cfg: DictConfig, writer: ResultsWriter):
    """Eq. 6.4 on aligned synthetic pairs; returns ``(net, metrics)``."""
    rc = cfg.redirection
    net = instantiate(rc.net, "redirection.net")
    if rc.get("init"):  # continue from a run's redirection_net.pt
        p = Path(rc.init)
        if not p.is_file():
            raise ConfigError("redirection.init", f"no such file: {p} (a run's redirection_net.pt)")
        net.load_state_dict(torch.load(p, map_location="cpu", weights_only=True))
    dm = instantiate(rc.data, "redirection.data")
    module = RedirectionModule(net, instantiate(rc.optimizer, "redirection.optimizer"), seg_weight=rc.seg_weight)
    trainer = make_trainer(cfg, writer, "redirection", max(1, int(rc.epochs)))
    trainer.validate(module, datamodule=dm, verbose=False)
    before = {k: float(v) for k, v in trainer.callback_metrics.items()}
    if int(rc.epochs) > 0:
        trainer.fit(module, datamodule=dm)
    else:
        trainer.validate(module, datamodule=dm, verbose=False)
    after = {k: float(v) for k, v in trainer.callback_metrics.items()}
    m = {"redirection_num_pairs": len(dm.parts["train"]),
         "redirection_num_groups": int(len(np.unique(dm.samples.group))),
         "redirection_val_identity_l1": before.get("val/identity_l1", float("nan")),
         "redirection_val_image_l1_untrained": before.get("val/image_l1", float("nan")),
         "redirection_val_image_l1": after.get("val/image_l1", float("nan")),
         "redirection_val_seg_l1_untrained": before.get("val/seg_l1", float("nan")),
         "redirection_val_seg_l1": after.get("val/seg_l1", float("nan"))}
    torch.save(net.state_dict(), Path(writer.run_dir) / "redirection_net.pt")
    writer.write_metrics(m, tensorboard=False)
    return net, m, dm


def train_estimator(cfg: DictConfig, writer: ResultsWriter):
    """The generic estimator on ``cfg.data``'s training subjects (thesis §6.6.2); ``(module, dm, metrics)``."""
    datamodule, model, trainer = build(cfg)
    trainer.fit(model=model, datamodule=datamodule)
    cb = getattr(trainer, "checkpoint_callback", None)
    ckpt = cb.best_model_path if cb is not None and getattr(cb, "best_model_path", "") else None
    trainer.test(model=model, datamodule=datamodule, ckpt_path=ckpt, weights_only=False, verbose=False)
    if ckpt:  # trainer.test restored the best weights into the module
        log.info("generic estimator: best checkpoint %s", ckpt)
    metrics = {"cross_subject_deg": float(trainer.callback_metrics["test/angular_error_deg"]),
               "estimator_ckpt": str(ckpt or ""),
               "num_train_subjects": len(datamodule.split_subject_names["train"]),
               "num_test_subjects": len(datamodule.split_subject_names["test"]),
               "num_test_samples": len(datamodule.splits["test"])}
    writer.write_metrics(metrics, tensorboard=False)
    model.eval()
    return model, datamodule, metrics


def adapt_redirection(cfg: DictConfig, writer: ResultsWriter, net, estimator, datamodule):
    """Self-supervised domain adaptation on the training (and validation) split of ``cfg.data`` (§6.4.3)."""
    da = cfg.redirection.domain_adaptation
    net = copy.deepcopy(net)
    module = RedirectionDAModule(net, copy.deepcopy(estimator), dg_range(**cfg.adaptation.dg), lr=da.lr,
                                 momentum=da.momentum, seed=int(cfg.seed or 0),
                                 cycle_params=str(da.get("cycle_params", "all")),
                                 cycle_every=int(da.get("cycle_every", 1)),
                                 gaze_lr=None if da.get("gaze_lr") is None else float(da.gaze_lr))
    train = DataLoader(GazeTorchDataset(datamodule.splits["train"]), batch_size=int(da.batch_size), shuffle=True,
                       drop_last=True)
    val_split = datamodule.splits["val"] if len(datamodule.splits["val"]) else datamodule.splits["train"]
    val = DataLoader(GazeTorchDataset(val_split), batch_size=int(da.batch_size))
    trainer = make_trainer(cfg, writer, "redirection_da", da.epochs)
    trainer.validate(module, dataloaders=val, verbose=False)
    before = {k: float(v) for k, v in trainer.callback_metrics.items()}
    trainer.fit(module, train_dataloaders=train, val_dataloaders=val)
    after = {k: float(v) for k, v in trainer.callback_metrics.items()}
    m = {"da_val_gaze_loss_before": before["val/gaze_loss"], "da_val_gaze_loss": after["val/gaze_loss"],
         "da_val_cycle_loss_before": before["val/cycle_loss"], "da_val_cycle_loss": after["val/cycle_loss"],
         # eq. 6.6 on the validation subjects (radians) when the adaptation starts and when it ends
         "da_gaze_loss_start": before["val/gaze_loss"], "da_gaze_loss_end": after["val/gaze_loss"],
         "da_cycle_params": str(da.get("cycle_params", "all")), "da_cycle_every": int(da.get("cycle_every", 1)),
         "da_gaze_lr": float(module.gaze_lr), "da_lr": float(module.lr)}
    torch.save(net.state_dict(), Path(writer.run_dir) / "redirection_da_net.pt")
    writer.write_metrics(m, tensorboard=False)
    return net, m


def redirection_achieved(cfg: DictConfig, writer: ResultsWriter, nets: dict, estimator, samples) -> dict:
    """``redirection_achieved_{ratio,norm_ratio,error_deg}_<name>`` of each net in ``nets`` (:mod:`.achieved`)
    on ``samples`` (held-out subjects), the same images and requested angles for every net."""
    n = int(cfg.redirection.get("achieved_pairs", 600))
    m: dict = {}
    for name, net in nets.items():
        r = achieved_redirection(net, estimator, samples, dg_range(**cfg.adaptation.dg), num=n,
                                 seed=int(cfg.seed or 0) + 7)
        for k in ("ratio", "norm_ratio", "error_deg"):
            m[f"redirection_achieved_{k}_{name}"] = r[k]
        m["redirection_achieved_requested_deg"] = r["requested_deg"]
        m["redirection_achieved_num_pairs"] = r["num_pairs"]
    log.info("achieved redirection: %s", m)
    writer.write_metrics(m, tensorboard=False)
    return m


def save_redirection_grid(writer: ResultsWriter, net, samples, name: str, num: int = 6, seed: int = 0) -> Path:
    """A redirection grid (original, then the Δg ladder) of ``num`` samples: PNG in the run folder + TensorBoard."""
    rng = np.random.default_rng(seed)
    idx = rng.choice(len(samples), size=min(num, len(samples)), replace=False)
    img, head, _ = as_tensors(samples.select(np.sort(idx)))
    grid = redirection_grid(net, img, head, LADDER_DEG)
    path = Path(writer.run_dir) / f"{name}.png"
    cv2.imwrite(str(path), grid[..., ::-1])
    writer.add_image(name, grid)
    return path


@reads(redirection=REDIRECTION_CONSTRAINTS)
def train_redirection(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Task ``redirection``: pre-train (and with domain adaptation on, adapt) the redirection net."""
    net, metrics, dm = pretrain_redirection(cfg, writer)
    val = dm.samples.select(np.isin(dm.samples.group, np.unique(dm.samples.group)[-dm.val_groups:]))
    save_redirection_grid(writer, net, val, "redirection_grid_synthetic")
    if cfg.redirection.domain_adaptation.enabled:
        estimator, datamodule, m = train_estimator(cfg, writer)
        metrics.update(m)
        da_net, m = adapt_redirection(cfg, writer, net, estimator.net, datamodule)
        metrics.update(m)
        metrics.update(redirection_achieved(cfg, writer, {"before_da": net, "after_da": da_net}, estimator.net,
                                            datamodule.splits["test"]))
        save_redirection_grid(writer, net, datamodule.splits["test"], "redirection_grid_real_noda")
        save_redirection_grid(writer, da_net, datamodule.splits["test"], "redirection_grid_real")
    return metrics
