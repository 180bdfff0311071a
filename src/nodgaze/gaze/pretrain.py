"""Synthetic pretraining (thesis §5.7.3: every model is pretrained on synthetic data) and the CLGM
correction (§5.6.3, eq. 5.7), run before the mixed-batch training by :func:`nodgaze.gaze.tasks.fit_test_gaze`.

Pretraining fits the model on the datamodule's synthetic samples alone, both losses of eq. 5.6 on
(synthetic samples carry landmarks and gaze). With ``correct=True`` (CrtCLGM + MTL) the synthetic-only
model then predicts the gaze of the real *training* subjects (``datamodule.splits["train"]``; the val
and test subjects never reach the fit), per-subject linear maps prediction -> ground truth are fitted
for pitch and yaw (:func:`~nodgaze.gaze.clgm.fit_linear_maps`), and the CLGM is rebuilt from the
UnityEyes-format build vectors with corrected gaze (:meth:`~nodgaze.gaze.clgm.CLGM.corrected`); the net's
decoder gets the corrected model, which the checkpoint then carries.
"""

from __future__ import annotations

import json
import logging

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.core.tensors import as_outputs
from nodgaze.data.datamodule import GazeTorchDataset
from nodgaze.gaze.clgm import fit_linear_maps
from nodgaze.geometry import pitchyaw_angular_error_deg
from nodgaze.core.constraints import COUNT0, Interval, constrain

log = logging.getLogger(__name__)

__all__ = ["pretrain_on_synthetic", "predict_samples", "correct_clgm"]


@torch.no_grad()
def predict_samples(model, samples: GazeSamples, batch_size: int = 256) -> dict:
    """Gaze (and landmarks, when the net predicts them) for every sample, in eval mode."""
    was = model.training
    model.eval()
    gaze, lms = [], []
    for b in DataLoader(GazeTorchDataset(samples), batch_size=batch_size):
        out = as_outputs(model.net(b["image"].to(model.device), b["head"].to(model.device)))
        gaze.append(out["gaze"].cpu().numpy())
        if out.get("landmarks") is not None:
            lms.append(out["landmarks"].cpu().numpy())
    model.train(was)
    return {"gaze": np.concatenate(gaze), "landmarks": np.concatenate(lms) if lms else None}


def correct_clgm(model, train: GazeSamples) -> dict:
    """§5.6.3 on the real training subjects ``train`` only: fit maps, rebuild the CLGM, load it in the net."""
    net = model.net
    if getattr(net, "clgm", None) is None:
        raise ConfigError("pretrain.correct", "the CLGM correction needs a CLGM net (model=clgm)")
    pred = predict_samples(model, train)["gaze"]
    ok = train.has_gaze
    maps = fit_linear_maps(pred[ok], train.gaze[ok], train.subject[ok], train.subject_names)
    corrected = net.clgm.corrected(maps)
    net.set_clgm(corrected)
    return maps


@constrain(epochs=COUNT0, batch_size=Interval(1, 1_000_000))
def pretrain_on_synthetic(model, datamodule, trainer, writer=None, epochs: int = 2, correct: bool = False,
                          batch_size: int | None = None) -> dict:
    """Fit ``model`` on ``datamodule.synthetic_samples`` for ``epochs`` (module docstring); then the
    correction when ``correct``. Returns ``pretrain/*`` metrics (the synthetic-only model on the real
    val and test subjects, the correction maps' spread)."""
    if int(epochs) < 0:
        raise ConfigError("pretrain.epochs", f"must be >= 0, got {epochs}")
    datamodule.setup("fit")
    syn = datamodule.synthetic_samples
    if syn is None:
        if correct:
            raise ConfigError("data.mix", "the CLGM correction needs synthetic pretraining, i.e. an auxiliary synthetic "
                                          "source (data.synthetic with data.mix=true)")
        log.warning("no auxiliary synthetic source (data.mix=false): synthetic pretraining skipped")
        return {"pretrain/skipped": 1}
    pre = syn.select(np.arange(len(syn)))
    pre.has_gaze = np.isfinite(pre.gaze).all(1)
    pre.has_landmarks = np.isfinite(pre.landmarks).all((1, 2))
    bs = int(batch_size or datamodule.batch_size)
    metrics: dict = {}
    if int(epochs) > 0:
        loader = DataLoader(GazeTorchDataset(pre), batch_size=bs, shuffle=True, drop_last=len(pre) > bs)
        fast = bool(getattr(trainer, "fast_dev_run", False))  # debug=fdr: one batch here too
        pt = L.Trainer(max_epochs=int(epochs), accelerator=trainer.accelerator, devices=1, logger=False,
                       enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False,
                       limit_val_batches=0, num_sanity_val_steps=0, fast_dev_run=fast)
        pt.fit(model, train_dataloaders=loader)
    for split in ("val", "test"):
        s = datamodule.splits.get(split)
        if s is not None and len(s) and s.has_gaze.any():
            p = predict_samples(model, s)["gaze"]
            metrics[f"pretrain/{split}_angular_error_deg"] = float(
                pitchyaw_angular_error_deg(p[s.has_gaze], s.gaze[s.has_gaze]).mean())
    if correct:
        maps = correct_clgm(model, datamodule.splits["train"])
        ab = np.array(list(maps.values()))
        metrics.update({"correction/num_subjects": len(maps),
                        "correction/slope_pitch_mean": float(ab[:, 0, 0].mean()),
                        "correction/slope_yaw_mean": float(ab[:, 1, 0].mean()),
                        "correction/offset_pitch_mean_deg": float(np.rad2deg(ab[:, 0, 1]).mean()),
                        "correction/offset_yaw_mean_deg": float(np.rad2deg(ab[:, 1, 1]).mean())})
        if writer is not None:
            (writer.run_dir / "clgm_correction.json").write_text(
                json.dumps({k: np.asarray(v).tolist() for k, v in maps.items()}, indent=1) + "\n")
    log.info("pretraining: %s", metrics)
    return metrics
