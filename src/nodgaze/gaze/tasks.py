"""Gaze tasks: fit (after synthetic pretraining and, for CrtCLGM, the correction) then test.

``fit_test_gaze`` is :func:`nodgaze.core.training.fit_and_test` with two additions: ``cfg.requires``
(the real dataset an experiment needs: a missing ``data.root`` stops the run at once, naming where the
data comes from, its layout and the embedded experiment to run instead) and ``cfg.pretrain`` (a
``_partial_`` config of :func:`nodgaze.gaze.pretrain.pretrain_on_synthetic`, or null). Per-subject test
errors go to ``<run>/per_subject.json``.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
import json
import logging

import numpy as np
from pathlib import Path
from typing import ClassVar

from omegaconf import MISSING, DictConfig, OmegaConf, open_dict

from nodgaze.core.errors import ConfigError
from nodgaze.core.results import ResultsWriter
from nodgaze.core.constraints import Interval, Options
from nodgaze.core.training import fit_and_test, instantiate
from nodgaze.data.gi4e import read_gi4e_eyes
from nodgaze.gaze.loading import load

__all__ = ["fit_test_gaze", "check_requires", "evaluate_iris", "max_normalised_error", "IrisConfig"]


log = logging.getLogger(__name__)


def check_requires(cfg: DictConfig) -> None:
    """Stop at once when the experiment's real dataset is absent (``cfg.requires``: name, layout, instead)."""
    req = cfg.get("requires")
    if not req:
        return
    root = cfg.data.get("root")
    if root and Path(str(root)).is_dir():
        return
    raise ConfigError("data.root", f"experiment needs the {req.name} dataset, not found at {root!r}.\n"
                                   f"  Where it comes from and where to put it: data/README.md ({req.name}).\n"
                                   f"  Layout expected under data.root: {req.layout}\n"
                                   f"  Run with: {req.command}\n"
                                   f"  Without the data, the embedded equivalent runs as: {req.instead}")


def fit_test_gaze(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """``fit_and_test`` with the data check and the synthetic pretraining stage (module docstring)."""
    check_requires(cfg)
    stage = None
    if cfg.get("pretrain"):
        pre = instantiate(cfg.pretrain, "pretrain")

        def stage(model, datamodule, trainer):
            return pre(model=model, datamodule=datamodule, trainer=trainer, writer=writer)

    captured = {}

    def before_fit(model, datamodule, trainer):
        captured.update(model=model, trainer=trainer)
        return stage(model, datamodule, trainer) if stage is not None else {}

    metrics = fit_and_test(cfg, writer, before_fit=before_fit)
    per = getattr(captured.get("model"), "test_per_subject", None)
    if per:
        (writer.run_dir / "per_subject.json").write_text(json.dumps(per, indent=1, sort_keys=True) + "\n")
    if cfg.data.get("test_breakdown") and cfg.get("test", True):
        metrics.update(test_breakdown(cfg, writer, captured.get("model"), captured.get("trainer")))
    return metrics


def test_breakdown(cfg: DictConfig, writer: ResultsWriter, model, trainer) -> dict:
    """The tested model on each part of the test split named by ``data.test_breakdown``.

    ``data.test_breakdown``: ``{name: reader overrides}`` applied to ``data.test_source.overrides`` (Eyediap:
    ``SP: {sessions: [SP-CS]}``, ``MP: {sessions: [MP-CS]}``, Fig. 5.6b's columns); each part is read and
    tested like the whole, giving ``test_<name>_angular_error_deg`` and ``test_<name>_num_samples``.
    """
    if model is None or trainer is None:
        log.warning("data.test_breakdown: no model from this run's fit (resumed run?): not computed")
        return {}
    if cfg.data.get("test_source") is None:
        raise ConfigError("data.test_breakdown", "needs data.test_source (the reader of the test split)")
    out = {}
    for name, ovr in cfg.data.test_breakdown.items():
        c = copy.deepcopy(cfg)
        with open_dict(c):
            c.data.test_source.overrides = {**(c.data.test_source.get("overrides") or {}), **ovr}
        dm = instantiate(c.data, "data")
        trainer.test(model=model, datamodule=dm, verbose=False)
        out[f"test_{name}_angular_error_deg"] = float(trainer.callback_metrics["test/angular_error_deg"])
        out[f"test_{name}_num_samples"] = int(float(trainer.callback_metrics.get("test/num_samples", float("nan"))))
        log.info("test part %s: %.2f deg on %d samples", name, out[f"test_{name}_angular_error_deg"],
                 out[f"test_{name}_num_samples"])
    writer.write_metrics(out, tensorboard=False)
    return out


THRESHOLDS = (0.05, 0.1, 0.25)


def max_normalised_error(pred: np.ndarray, true: np.ndarray, pair: np.ndarray, norm: np.ndarray) -> np.ndarray:
    """Maximum normalised error (Jesorsky et al. 2001; thesis §5.7.4, Tab. 5.1) per image.

    ``pred``, ``true``: ``(N, 2)`` iris centres in image pixels; ``pair``: ``(N,)`` image index (the two eyes
    of one face share it); ``norm``: ``(N,)`` the normaliser of the sample's image (inter-ocular distance).
    Returns ``max(e_left, e_right) / norm`` for every image (one eye alone: its own error).
    """
    err = np.linalg.norm(np.asarray(pred) - np.asarray(true), axis=1) / np.asarray(norm)
    out = {}
    for k, e in zip(np.asarray(pair).tolist(), err):
        out[k] = max(out.get(k, 0.0), float(e))
    return np.array([out[k] for k in sorted(out)])


def _iris_rates(d: np.ndarray, prefix: str) -> dict:
    m = {f"{prefix}/d_eye_le_{t:g}_pct": float(100.0 * (d <= t).mean()) for t in THRESHOLDS}
    m[f"{prefix}/d_eye_mean"] = float(d.mean())
    m[f"{prefix}/num_images"] = int(len(d))
    return m


@dataclass
class IrisConfig:
    """The ``iris`` section of ``experiment=iris_*`` (:func:`evaluate_iris`, Tab. 5.1's metric); registered
    as ``iris/iris_schema``, each experiment names its mode (the one key without a default)."""

    mode: str = MISSING  # gi4e (GI4E faces) | synthetic (the embedded test subjects' single eyes)
    synthetic_norm_eye_widths: float = 2.0  # synthetic: the error normalised by this many eye widths

    _parameter_constraints: ClassVar[dict] = {"mode": Options(("gi4e", "synthetic")),
                                              "synthetic_norm_eye_widths": Interval(0, 100, lo_open=True)}


def evaluate_iris(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Iris-centre localisation of a trained CLGM / MTL model (thesis §5.7.4, Tab. 5.1).

    ``cfg.iris.mode``: ``gi4e`` — GI4E faces (:func:`nodgaze.data.gi4e.read_gi4e_eyes`: eye crops placed by
    dlib's eye corners, ``data.source.reader.crop_from=dlib``, the thesis's protocol, or by the labelled
    ones, ``=labels``; eye centred between its corners, eye width half the crop, aspect 0.6, histogram
    equalised, frontal head assumed). The predicted iris centres are mapped back to image pixels through
    each crop's transform and compared with the labelled ones there; the normaliser is the labelled
    inter-ocular distance (between the two labelled iris centres, image pixels), never a size of the
    crop; the maximum normalised error over the two eyes of a face (Jesorsky et al. 2001). An image where
    dlib finds no face counts as a failure at every threshold and in ``dlib_miss_count``.
    ``synthetic`` — the test subjects of ``cfg.data`` (single eyes), the error normalised by
    ``iris.synthetic_norm_eye_widths`` eye widths (corner distance), an inter-ocular stand-in.
    Writes ``iris/d_eye_le_{0.05,0.1,0.25}_pct``, ``iris/d_eye_mean`` (over the faces found),
    ``iris/error_px`` (crop pixels) and, for GI4E, ``iris/error_px_image``, ``dlib_miss_count``.
    """
    ckpt = cfg.get("ckpt_path")
    if not ckpt:
        raise ConfigError("ckpt_path", "give a CLGM / MTL checkpoint: first python train.py experiment=clgm_synthetic "
                                       "(or clgm_utmultiview), then ckpt_path=<run>/checkpoints/best.ckpt")
    check_requires(cfg)
    model = load(ckpt)
    if model.kind not in ("clgm", "mtl"):
        raise ConfigError("ckpt_path", f"a {model.kind!r} net predicts no landmarks; the iris evaluation needs clgm or mtl")
    mode = cfg.iris.mode
    if mode == "gi4e":
        m = _iris_gi4e(cfg, model)
    elif mode == "synthetic":
        dm = instantiate(cfg.data, "data")
        dm.setup("test")
        s = dm.splits["test"]
        pred = model.predict(s.images, s.head)["landmarks"]
        ok = np.isfinite(s.landmarks[:, 16]).all(1)
        if not ok.any():
            raise ConfigError("data", "no test sample has an iris-centre label (landmark 17)")
        corner_crop = np.linalg.norm(s.landmarks[:, 0] - s.landmarks[:, 8], axis=1)
        err_crop = np.linalg.norm(pred[:, 16] - s.landmarks[:, 16], axis=1)
        d = err_crop[ok] / (float(cfg.iris.synthetic_norm_eye_widths) * corner_crop[ok])
        m = _iris_rates(d, "iris")
        m["iris/error_px"] = float(err_crop[ok].mean())
    else:
        raise ConfigError("iris.mode", f"must be gi4e or synthetic, got {mode!r}")
    m["iris/model_kind"] = model.kind
    m["iris/ckpt"] = str(ckpt)
    m["iris/clgm_corrected"] = bool((model.clgm or {}).get("meta", {}).get("corrected", False))
    return m


def _iris_gi4e(cfg: DictConfig, model) -> dict:
    """The GI4E branch of :func:`evaluate_iris` (its docstring)."""
    reader = OmegaConf.to_container(cfg.data.source.reader, resolve=True) if cfg.data.get("source") else {}
    e = read_gi4e_eyes(cfg.data.root, on_error=str(cfg.data.get("on_error", "raise")), **(reader or {}))
    names = sorted(e.labels)
    if not names:
        raise ConfigError("data.root", f"no labelled GI4E image under {cfg.data.root}")
    d_face = {}
    err_img = np.zeros(0)
    err_crop = np.zeros(0)
    if len(e.crops):
        pred = model.predict(e.crops, np.zeros((len(e.crops), 2), np.float32))["landmarks"]
        pred_img = e.to_image(pred[:, 16])
        err_img = np.linalg.norm(pred_img - e.iris, axis=1)
        err_crop = np.linalg.norm(pred[:, 16] - e.landmarks[:, 16], axis=1)
        iod = {n: float(np.linalg.norm(e.labels[n][1] - e.labels[n][4])) for n in names}
        for n, err in zip(e.names, err_img):
            d_face[n] = max(d_face.get(n, 0.0), float(err) / iod[n])
    missed = set(e.missed)
    skipped = int(getattr(e.collector, "num_skipped", 0))
    d_found = np.array([d_face[n] for n in names if n in d_face])
    d_all = np.array([d_face.get(n, np.inf) for n in names if n in d_face or n in missed])
    m = {f"iris/d_eye_le_{t:g}_pct": float(100.0 * (d_all <= t).mean()) if len(d_all) else 0.0 for t in THRESHOLDS}
    m["iris/d_eye_mean"] = float(d_found.mean()) if len(d_found) else float("nan")
    m["iris/num_images"] = int(len(d_all))
    m["iris/num_faces_found"] = int(len(d_found))
    m["dlib_miss_count"] = int(len(missed))
    m["iris/dlib_missed"] = ",".join(sorted(missed)[:50])  # the first 50 images dlib found no face in
    m["iris/num_skipped_images"] = skipped
    m["iris/error_px_image"] = float(err_img.mean()) if len(err_img) else float("nan")
    m["iris/error_px"] = float(err_crop.mean()) if len(err_crop) else float("nan")
    m["iris/crop_from"] = e.crop_from
    m["iris/detector"] = f"dlib 68-point ({Path(e.predictor).name})" if e.predictor else "labelled eye corners"
    return m
