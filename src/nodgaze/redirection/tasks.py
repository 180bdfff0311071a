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
from omegaconf import DictConfig, OmegaConf
from torch.utils.data import DataLoader

from nodgaze.core.cache import sha256_file
from nodgaze.core.components import ComponentStore, array_fingerprint
from nodgaze.core.errors import ConfigError
from nodgaze.core.results import ResultsWriter
from nodgaze.core.tensors import as_tensors
from nodgaze.core.training import build, instantiate, make_trainer
from nodgaze.data.datamodule import GazeTorchDataset
from nodgaze.geometry import pitchyaw_angular_error_deg
from nodgaze.redirection.achieved import achieved_redirection
from nodgaze.redirection.angles import dg_range
from nodgaze.redirection.module import FixedPairs, RedirectionDAModule, RedirectionModule
from nodgaze.redirection.viz import LADDER_DEG, redirection_grid

log = logging.getLogger(__name__)


#: the code that decides each component (its key's code fingerprint, :mod:`nodgaze.core.components`)
ESTIMATOR_CODE = ("gaze/gazenet.py", "gaze/module.py", "gaze/losses.py", "gaze/nets.py", "core/training.py",
                  "core/callbacks.py", "data/datamodule.py", "redirection/tasks.py")
REDIRECTION_CODE = ("redirection/net.py", "redirection/module.py", "redirection/sampler.py", "redirection/data.py",
                    "core/training.py", "redirection/tasks.py")
DA_CODE = REDIRECTION_CODE + ("redirection/angles.py", "data/datamodule.py", "core/tensors.py")


def _redirection_key_config(cfg: DictConfig) -> dict:
    """What the pre-trained redirection net depends on: ``redirection`` without its DA and measurement keys."""
    rc = {k: v for k, v in (OmegaConf.to_container(cfg.redirection, resolve=True) or {}).items()
          if k not in ("domain_adaptation", "achieved_pairs")}
    return {"redirection": rc, "seed": cfg.get("seed")}


def _state_saver(file: str):
    return lambda net, folder: torch.save(net.state_dict(), Path(folder) / file)


def _state_loader(make, file: str):
    def load(folder):
        net = make()
        net.load_state_dict(torch.load(Path(folder) / file, map_location="cpu", weights_only=True))
        return net.eval()
    return load


def pretrain_redirection(cfg: DictConfig, writer: ResultsWriter, store: ComponentStore | None = None):
    """Eq. 6.4 on aligned synthetic pairs; returns ``(net, metrics, datamodule)``.

    With a ``store`` (:class:`nodgaze.core.components.ComponentStore`) a net trained before on the same
    ``redirection`` config (DA keys aside), seed, synthetic groups and code is reused.
    """
    rc = cfg.redirection
    init = None
    if rc.init:  # continue from a run's redirection_net.pt
        init = Path(rc.init)
        if not init.is_file():
            raise ConfigError("redirection.init", f"no such file: {init} (a run's redirection_net.pt)")
    dm = instantiate(rc.data, "redirection.data")
    dm.setup("fit")

    def train():
        net = instantiate(rc.net, "redirection.net")
        if init is not None:
            net.load_state_dict(torch.load(init, map_location="cpu", weights_only=True))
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
        return net, m

    if store is None:
        net, m = train()
    else:
        s = dm.samples
        data = [array_fingerprint(s.images, s.gaze, s.head, s.group, dm.segmentation),
                sha256_file(init) if init is not None else "no-init"]
        net, m, key = store.get("redirection", _redirection_key_config(cfg), train, _state_saver("redirection_net.pt"),
                                _state_loader(lambda: instantiate(rc.net, "redirection.net"), "redirection_net.pt"),
                                code=REDIRECTION_CODE, data=data)
        net.redirection_key = key
    torch.save(net.state_dict(), Path(writer.run_dir) / "redirection_net.pt")
    writer.write_metrics(m, tensorboard=False)
    return net, m, dm


def mean_predictor_error_deg(train, test) -> float:
    """Mean angular error (degrees) on ``test`` of the constant training-mean gaze (the trivial baseline)."""
    g = np.asarray(train.gaze, dtype=np.float64)[np.asarray(train.has_gaze, bool)]
    t = np.asarray(test.gaze, dtype=np.float64)[np.asarray(test.has_gaze, bool)]
    return float(np.mean(pitchyaw_angular_error_deg(np.broadcast_to(g.mean(axis=0), t.shape), t)))


def _estimator_key_config(cfg: DictConfig) -> dict:
    return {k: cfg.get(k) for k in ("data", "model", "trainer", "callbacks", "seed")}


def train_estimator(cfg: DictConfig, writer: ResultsWriter, store: ComponentStore | None = None):
    """The generic estimator on ``cfg.data``'s training subjects (thesis §6.6.2); ``(module, dm, metrics)``.

    ``cross_subject_deg`` on the test subjects beside ``mean_predictor_deg`` (the training-mean gaze on the
    same test subjects). With a ``store`` an estimator trained before on the same ``data`` / ``model`` /
    ``trainer`` / ``callbacks`` config, seed, samples and code is reused (:mod:`nodgaze.core.components`).
    """
    datamodule, model, trainer = build(cfg)
    datamodule.setup("fit")

    def train():
        trainer.fit(model=model, datamodule=datamodule)
        cb = getattr(trainer, "checkpoint_callback", None)
        ckpt = cb.best_model_path if cb is not None and getattr(cb, "best_model_path", "") else None
        trainer.test(model=model, datamodule=datamodule, ckpt_path=ckpt, weights_only=False, verbose=False)
        if ckpt:  # trainer.test restored the best weights into the module
            log.info("generic estimator: best checkpoint %s", ckpt)
        m = {"cross_subject_deg": float(trainer.callback_metrics["test/angular_error_deg"]),
             "estimator_ckpt": str(ckpt or "")}
        return model, m

    if store is None:
        model, m = train()
    else:
        s = datamodule.samples
        syn = getattr(datamodule, "synthetic_samples", None)
        data = [array_fingerprint(s.images, s.gaze, s.head, s.subject, s.has_gaze),
                array_fingerprint(*(() if syn is None else (syn.images, syn.gaze, syn.head)))]

        def load(folder):
            model.load_state_dict(torch.load(Path(folder) / "estimator.pt", map_location="cpu", weights_only=True))
            return model

        model, m, key = store.get("estimator", _estimator_key_config(cfg), train,
                                  lambda mod, folder: torch.save(mod.state_dict(), Path(folder) / "estimator.pt"),
                                  load, code=ESTIMATOR_CODE, data=data)
        model.estimator_key = key
    metrics = dict(m)
    metrics.update({"mean_predictor_deg": mean_predictor_error_deg(datamodule.splits["train"], datamodule.splits["test"]),
                    "num_train_subjects": len(datamodule.split_subject_names["train"]),
                    "num_test_subjects": len(datamodule.split_subject_names["test"]),
                    "num_test_samples": len(datamodule.splits["test"])})
    writer.write_metrics(metrics, tensorboard=False)
    model.eval()
    return model, datamodule, metrics


def adapt_redirection(cfg: DictConfig, writer: ResultsWriter, net, estimator, datamodule,
                      store: ComponentStore | None = None):
    """Self-supervised domain adaptation on the training split of ``cfg.data`` (§6.4.3).

    Validated after every epoch on fixed pairs of the validation subjects (each image with one angle drawn
    once, :class:`~nodgaze.redirection.module.FixedPairs`; eval mode), so every epoch's ``val/gaze_loss``
    and ``val/cycle_loss`` (TensorBoard ``tensorboard/redirection_da``) is measured on the same draws.
    With ``redirection.domain_adaptation.select_epoch`` the epoch (>= 1) of the lowest validation gaze
    loss is kept (model selection; the test subjects are never looked at), else the last.
    Metrics: ``da_val_{gaze,cycle}_loss_epoch<e>`` (epoch 0 = the pre-trained net), ``da_selected_epoch``,
    ``da_val_gaze_loss_before`` / ``da_val_gaze_loss`` (the kept net). The reported start/end gaze loss
    (``da_gaze_loss_start`` / ``_end``) is measured on held-out test-subject pairs by
    :func:`redirection_achieved`.

    With a ``store``, reused when the same pre-trained net (its key), estimator (its key), ``redirection``
    config, ``adaptation.dg``, seed and code were adapted before.
    """
    da = cfg.redirection.domain_adaptation
    select = bool(da.select_epoch)

    def train():
        ada = copy.deepcopy(net)
        dgr = dg_range(**cfg.adaptation.dg)
        module = RedirectionDAModule(ada, copy.deepcopy(estimator), dgr, lr=da.lr,
                                     momentum=da.momentum, seed=int(cfg.seed or 0),
                                     cycle_params=str(da.cycle_params),
                                     cycle_every=int(da.cycle_every),
                                     gaze_lr=None if da.gaze_lr is None else float(da.gaze_lr), select_best=select)
        train_dl = DataLoader(GazeTorchDataset(datamodule.splits["train"]), batch_size=int(da.batch_size),
                              shuffle=True, drop_last=True)
        if not len(datamodule.splits["val"]):
            if select:
                raise ConfigError("redirection.domain_adaptation.select_epoch",
                                  "needs validation subjects (data.val_subjects > 0)")
            log.warning("domain adaptation: no validation subjects, validating on the training subjects")
        val_split = datamodule.splits["val"] if len(datamodule.splits["val"]) else datamodule.splits["train"]
        val = DataLoader(FixedPairs(GazeTorchDataset(val_split), dgr, seed=int(cfg.seed or 0) + 11),
                         batch_size=int(da.batch_size))
        trainer = make_trainer(cfg, writer, "redirection_da", da.epochs)
        trainer.validate(module, dataloaders=val, verbose=False)
        trainer.fit(module, train_dataloaders=train_dl, val_dataloaders=val)
        hist = {h["epoch"]: h for h in module.val_history}  # epoch 0: before; 1..E: after each epoch
        last = max(hist)
        chosen = module.best_epoch if select and module.best_state is not None else last
        if chosen != last:
            ada.load_state_dict(module.best_state)
        m = {f"da_val_{k}_loss_epoch{e}": hist[e][f"val_{k}_loss"] for e in sorted(hist) for k in ("gaze", "cycle")}
        m.update({"da_val_gaze_loss_before": hist[0]["val_gaze_loss"], "da_val_gaze_loss": hist[chosen]["val_gaze_loss"],
                  "da_val_cycle_loss_before": hist[0]["val_cycle_loss"],
                  "da_val_cycle_loss": hist[chosen]["val_cycle_loss"],
                  "da_selected_epoch": int(chosen), "da_epochs": int(da.epochs), "da_select_epoch": select,
                  "da_steps": int(len(train_dl) * int(da.epochs)),
                  "da_cycle_params": str(da.cycle_params), "da_cycle_every": int(da.cycle_every),
                  "da_gaze_lr": float(module.gaze_lr), "da_lr": float(module.lr)})
        return ada, m

    upstream = [getattr(net, "redirection_key", None), getattr(estimator, "estimator_key", None)]
    if store is None or None in upstream:
        ada, m = train()
    else:
        conf = {"redirection": cfg.redirection, "dg": cfg.adaptation.dg, "seed": cfg.get("seed")}
        ada, m, _ = store.get("redirection_da", conf, train, _state_saver("redirection_da_net.pt"),
                              _state_loader(lambda: copy.deepcopy(net), "redirection_da_net.pt"),
                              code=DA_CODE, data=upstream)
    torch.save(ada.state_dict(), Path(writer.run_dir) / "redirection_da_net.pt")
    writer.write_metrics(m, tensorboard=False)
    return ada, m


def redirection_achieved(cfg: DictConfig, writer: ResultsWriter, nets: dict, estimator, samples) -> dict:
    """``redirection_achieved_{ratio,norm_ratio,error_deg}_<name>`` of each net in ``nets`` (:mod:`.achieved`)
    on ``samples`` (held-out subjects), the same images and requested angles for every net."""
    n = int(cfg.redirection.achieved_pairs)
    m: dict = {}
    for name, net in nets.items():
        r = achieved_redirection(net, estimator, samples, dg_range(**cfg.adaptation.dg), num=n,
                                 seed=int(cfg.seed or 0) + 7)
        for k in ("ratio", "norm_ratio", "error_deg"):
            m[f"redirection_achieved_{k}_{name}"] = r[k]
        m["redirection_achieved_requested_deg"] = r["requested_deg"]
        m["redirection_achieved_num_pairs"] = r["num_pairs"]
        if "gaze_loss" in r:  # eq. 6.6 on these held-out pairs (the same images and angles for every net)
            m[f"redirection_gaze_loss_{name}"] = r["gaze_loss"]
            m["redirection_gaze_loss_identity"] = r["gaze_loss_identity"]
            m["redirection_gaze_loss_estimator_floor"] = r["estimator_error"]
    if "redirection_gaze_loss_before_da" in m and "redirection_gaze_loss_after_da" in m:
        # the DA gaze loss at start and end: held-out (test-subject) pairs, fixed draws, eval mode
        m["da_gaze_loss_start"] = m["redirection_gaze_loss_before_da"]
        m["da_gaze_loss_end"] = m["redirection_gaze_loss_after_da"]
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
