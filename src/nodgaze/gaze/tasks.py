"""Gaze tasks: fit (after synthetic pretraining and, for CrtCLGM, the correction) then test.

``fit_test_gaze`` is :func:`nodgaze.core.training.fit_and_test` with two additions: ``cfg.requires``
(the real dataset an experiment needs: a missing ``data.root`` stops the run at once, naming where the
data comes from, its layout and the embedded experiment to run instead) and ``cfg.pretrain`` (a
``_partial_`` config of :func:`nodgaze.gaze.pretrain.pretrain_on_synthetic`, or null). Per-subject test
errors go to ``<run>/per_subject.json``.
"""

from __future__ import annotations

import json

import numpy as np
from pathlib import Path

from omegaconf import DictConfig

from nodgaze.core.errors import ConfigError
from nodgaze.core.results import ResultsWriter

__all__ = ["fit_test_gaze", "check_requires", "evaluate_iris", "max_normalised_error"]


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
    from nodgaze.core.training import fit_and_test, instantiate

    check_requires(cfg)
    stage = None
    if cfg.get("pretrain"):
        pre = instantiate(cfg.pretrain, "pretrain")

        def stage(model, datamodule, trainer):
            return pre(model=model, datamodule=datamodule, trainer=trainer, writer=writer)

    captured = {}

    def before_fit(model, datamodule, trainer):
        captured["model"] = model
        return stage(model, datamodule, trainer) if stage is not None else {}

    metrics = fit_and_test(cfg, writer, before_fit=before_fit)
    per = getattr(captured.get("model"), "test_per_subject", None)
    if per:
        (writer.run_dir / "per_subject.json").write_text(json.dumps(per, indent=1, sort_keys=True) + "\n")
    return metrics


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


def evaluate_iris(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Iris-centre localisation of a trained CLGM / MTL model (thesis §5.7.4, Tab. 5.1).

    ``cfg.iris.mode``: ``gi4e`` — GI4E faces (the reader's crops: eye centred between its corners, eye width
    half the crop, aspect 0.6, histogram equalised, frontal head assumed), maximum normalised error over
    the two eyes with the inter-ocular distance (between the labelled iris centres) as normaliser;
    ``synthetic`` — the test subjects of ``cfg.data`` (single eyes), the error normalised by
    ``iris.synthetic_norm_eye_widths`` eye widths (corner distance), an inter-ocular stand-in.
    Writes ``iris/d_eye_le_{0.05,0.1,0.25}_pct``, ``iris/d_eye_mean``, ``iris/error_px`` (crop pixels).
    """
    from nodgaze.core.training import instantiate
    from nodgaze.gaze.loading import load

    ckpt = cfg.get("ckpt_path")
    if not ckpt:
        raise ConfigError("ckpt_path", "give a CLGM / MTL checkpoint: first python train.py experiment=clgm_synthetic "
                                       "(or clgm_utmultiview), then ckpt_path=<run>/checkpoints/best.ckpt")
    check_requires(cfg)
    model = load(ckpt)
    if model.kind not in ("clgm", "mtl"):
        raise ConfigError("ckpt_path", f"a {model.kind!r} net predicts no landmarks; the iris evaluation needs clgm or mtl")
    dm = instantiate(cfg.data, "data")
    dm.setup("test")
    s = dm.splits["test"]
    pred = model.predict(s.images, s.head)["landmarks"]
    ok = np.isfinite(s.landmarks[:, 16]).all(1)
    if not ok.any():
        raise ConfigError("data", "no test sample has an iris-centre label (landmark 17)")
    corner_crop = np.linalg.norm(s.landmarks[:, 0] - s.landmarks[:, 8], axis=1)
    err_crop = np.linalg.norm(pred[:, 16] - s.landmarks[:, 16], axis=1)
    mode = cfg.iris.mode
    if mode == "gi4e":
        from nodgaze.data.gi4e import _label_files, read_gi4e_labels

        root = Path(str(cfg.data.root))
        labels = {}
        for lf in _label_files(root, cfg.data.source.reader.get("labels_file")):
            labels.update(read_gi4e_labels(lf))
        names = sorted(labels)
        eyes = list(cfg.data.source.reader.eyes)
        if len(s) != len(names) * len(eyes):
            raise ConfigError("data.on_error", f"{len(s)} crops for {len(names)} labelled images x {len(eyes)} eyes: "
                                               "the iris evaluation needs every labelled image read (on_error=raise)")
        pts = np.array([labels[n] for n in names]).reshape(-1, 6, 2)
        iod = np.repeat(np.linalg.norm(pts[:, 1] - pts[:, 4], axis=1), len(eyes))
        img_corner = []
        for p in pts:  # the reader's eye assignment: the triple on the image right is the person's left eye
            tri = sorted([p[0:3], p[3:6]], key=lambda t: t[1, 0])
            img_corner += [np.linalg.norm((tri[1] if e == "left" else tri[0])[0] - (tri[1] if e == "left" else tri[0])[2])
                           for e in eyes]
        img_corner = np.array(img_corner)
        scale = img_corner / corner_crop  # image px per crop px
        d = max_normalised_error(pred[:, 16] * scale[:, None], s.landmarks[:, 16] * scale[:, None],
                                 np.repeat(np.arange(len(names)), len(eyes)), iod)
    elif mode == "synthetic":
        d = err_crop[ok] / (float(cfg.iris.synthetic_norm_eye_widths) * corner_crop[ok])
    else:
        raise ConfigError("iris.mode", f"must be gi4e or synthetic, got {mode!r}")
    m = _iris_rates(d, "iris")
    m["iris/error_px"] = float(err_crop[ok].mean())
    m["iris/model_kind"] = model.kind
    m["iris/ckpt"] = str(ckpt)
    m["iris/clgm_corrected"] = bool((model.clgm or {}).get("meta", {}).get("corrected", False))
    return m
