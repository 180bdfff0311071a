"""Hydra evaluation targets of nod detection (thesis §4.5-4.6), each ``fn(cfg, writer) -> dict``.

- :func:`loso` (task ``nod_loso``): leave-one-person-out on the embedded synthetic conversations
  (``nod.source: synthetic``, generated from ``nod.generator`` and cached under ``paths.cache_dir``) or on
  a folder of pose/gesture CSV pairs (``nod.source: folder``, ``data.root``);
- :func:`cross_dataset` (task ``nod_cross``): train on ``nod.train_root``, test on ``nod.test_root``;
- :func:`apply` (task ``nod_apply``): train on a folder or load a saved model, detect on ``nod.input``
  and write ``<name>.gestures.csv`` and ``<name>.detections.png`` in the run folder.
"""

from __future__ import annotations

import logging
from dataclasses import asdict
from pathlib import Path

import numpy as np

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.pose_csv import read_gestures_csv, read_pose_csv, write_gestures_csv
from nodgaze.nod.data import load_folder
from nodgaze.nod.protocols import NodSettings, loso_folds, run_folds, settings_from_cfg

__all__ = ["loso", "cross_dataset", "apply", "synthetic_records", "train_final", "save_model", "load_model"]

log = logging.getLogger("nodgaze.nod")


def _get(cfg, dotted: str, default=None):
    from omegaconf import OmegaConf

    v = OmegaConf.select(cfg, dotted, default=default)
    return default if v is None else v


def synthetic_records(cfg):
    """The embedded synthetic dataset: generated once from ``nod.generator`` (seeded), cached as CSV pairs."""
    from omegaconf import OmegaConf

    from nodgaze.synth.motion import cached_dataset, motion_config_from_dict

    g = _get(cfg, "nod.generator", {})
    g = OmegaConf.to_container(g, resolve=True) if not isinstance(g, dict) else dict(g)
    n = g.get("n_persons", 8)
    if not isinstance(n, int) or n < 2:
        raise ConfigError("nod.generator.n_persons", f"must be an integer >= 2, got {n!r}")
    if float(g.get("duration_s", 120)) < 20:
        raise ConfigError("nod.generator.duration_s", "must be >= 20 s")
    params = dict(g.get("params") or {})
    params["duration_s"] = float(g.get("duration_s", 120.0))
    preset = g.get("noise")  # tracker-noise preset: headfusion (measured, default) | assumed
    if preset is not None:
        if not isinstance(preset, str):
            raise ConfigError("nod.generator.noise", f"must be a preset name, got {preset!r}")
        extra = params.get("noise")
        params["noise"] = {**dict(extra), "preset": preset} if isinstance(extra, dict) else (extra or preset)
    try:
        mcfg = motion_config_from_dict(params)
    except (TypeError, ValueError) as e:
        raise ConfigError("nod.generator.noise" if "preset" in str(e) else "nod.generator.params", str(e)) from None
    cache = Path(_get(cfg, "paths.cache_dir", "data/cache"))
    folder = cached_dataset(cache, n, mcfg, int(g.get("seed", 0)))
    log.info("synthetic conversations in %s", folder)
    return load_folder(folder), folder


def _records(cfg):
    source = _get(cfg, "nod.source", "folder")
    if source == "synthetic":
        return synthetic_records(cfg)
    if source != "folder":
        raise ConfigError("nod.source", f"must be 'synthetic' or 'folder', got {source!r}")
    root = _get(cfg, "data.root")
    if not root:
        raise ConfigError("data.root", "set data.root=<folder of <name>.pose.csv + <name>.gestures.csv pairs>")
    return load_folder(root), Path(root)


def _dataset_metrics(records) -> dict:
    ges = [g for r in records for g in r.gestures]
    return {
        "n_sequences": len(records),
        "n_persons": len({r.person for r in records}),
        "n_frames": int(sum(len(r.pose) for r in records)),
        "tracked_fraction": float(np.mean(np.concatenate([r.pose.tracked for r in records]))),
        "n_nods": sum(g.label == "nod" for g in ges),
        "n_obvious_nods": sum(g.label == "nod" and g.strength == "obvious" for g in ges),
        "n_shakes": sum(g.label == "shake" for g in ges),
    }


def _figures(writer, s: NodSettings, metrics: dict, outs) -> None:
    from nodgaze.nod import plots

    if "relrot_axisdist" in outs.linear_coefs:
        fig = plots.weights_figure(np.stack(outs.linear_coefs["relrot_axisdist"]), s.half_window,
                                   title=f"linear SVM weights, RelRot-AxisDist, m = {s.m} (Fig. 4.13)")
        writer.save_figure(fig, "svm_weights.png", tag="nod/svm_weights")
    if outs.scores:
        fig, ap = plots.pr_figure(outs.scores)
        writer.save_figure(fig, "pr_curves.png", tag="nod/pr_curves")
        metrics.update({f"{f}_{k}_frame_ap": v for (f, k), v in ap.items()})
    if s.viewpoint_angles and s.viewpoint_axes:
        fig = plots.viewpoint_figure(metrics, s.viewpoint_angles, s.viewpoint_axes, s.feature_sets, s.primary_kernel)
        writer.save_figure(fig, "viewpoint_change.png", tag="nod/viewpoint")
    if outs.example:
        from nodgaze.core.pose_csv import Gesture
        from nodgaze.nod.metrics import mask_to_intervals

        rec, pred = outs.example["record"], outs.example["pred"]
        f0 = int(rec.pose.frame[0])
        det = [Gesture(f0 + int(a), f0 + int(b), "nod") for a, b in mask_to_intervals(pred == 1)]
        fig = plots.detection_figure(rec.pose, det, rec.gestures, title=f"{rec.name}: detected (top) / annotated (bottom)")
        writer.save_figure(fig, "detections_example.png", tag="nod/detections")


def train_final(records, s: NodSettings):
    """The deployable detector: primary features and kernel, nod + shake classes, trained on all records."""
    return s.detector(classes=("nod", "shake")).fit([r.pose for r in records], [r.gestures for r in records])


def save_model(path: Path, det, s: NodSettings) -> Path:
    import joblib

    path.parent.mkdir(parents=True, exist_ok=True)
    joblib.dump({"detector": det, "settings": asdict(s), "format": "nodgaze.nod/1"}, path)
    return path


def load_model(path: str | Path):
    import joblib

    path = Path(path)
    try:
        obj = joblib.load(path)
        return obj["detector"]
    except (OSError, KeyError, TypeError, EOFError, ValueError) as e:
        raise DataError(path, f"not a saved nod model ({e})") from None


def _evaluate(cfg, writer, folds, records, s: NodSettings, extra: dict) -> dict:
    metrics = dict(extra)
    metrics.update(_dataset_metrics(records))
    metrics.update({"m": s.m, "window_frames": 2 * s.half_window + 1, "primary_features": s.primary_features,
                    "primary_kernel": s.primary_kernel, "n_folds": len(folds)})
    writer.write_metrics(metrics, tensorboard=False)
    results, outs = run_folds(folds, s, log=log.info)
    metrics.update(results)
    if s.plots:
        _figures(writer, s, metrics, outs)
    if s.save_model:
        path = save_model(writer.run_dir / "nod_model.joblib", train_final(records, s), s)
        metrics["model_path"] = str(path)
    return metrics


def loso(cfg, writer) -> dict:
    """Leave-one-person-out evaluation (thesis §4.6.1) -> metrics (see :func:`run_folds`)."""
    s = settings_from_cfg(_get(cfg, "nod", {}))
    records, root = _records(cfg)
    return _evaluate(cfg, writer, loso_folds(records), records, s,
                     {"protocol": "leave_one_person_out", "data_root": str(root)})


def cross_dataset(cfg, writer) -> dict:
    """Cross-dataset evaluation (thesis §4.6.2): train on ``nod.train_root``, test on ``nod.test_root``."""
    s = settings_from_cfg(_get(cfg, "nod", {}))
    tr, te = _get(cfg, "nod.train_root"), _get(cfg, "nod.test_root")
    if not tr or not te:
        raise ConfigError("nod.train_root", "set nod.train_root=<folder> and nod.test_root=<folder>")
    train, test = load_folder(tr), load_folder(te)
    metrics = _evaluate(cfg, writer, [(train, test)], train + test, s,
                        {"protocol": "cross_dataset", "train_root": str(tr), "test_root": str(te)})
    return metrics


def apply(cfg, writer) -> dict:
    """Detect nods and shakes on ``nod.input`` with a saved model (``nod.model``) or one trained on
    ``nod.train_root``; writes ``<name>.gestures.csv`` and ``<name>.detections.png`` in the run folder.
    When ``<name>.gestures.csv`` sits next to the input, event F-scores against it are reported too."""
    from nodgaze.nod import plots
    from nodgaze.nod.metrics import event_prf

    inp = _get(cfg, "nod.input")
    if not inp:
        raise ConfigError("nod.input", "set nod.input=<file.pose.csv>")
    model, train_root = _get(cfg, "nod.model"), _get(cfg, "nod.train_root")
    if model:
        det = load_model(model)
    elif train_root:
        s = settings_from_cfg(_get(cfg, "nod", {}))
        det = train_final(load_folder(train_root), s)
        save_model(writer.run_dir / "nod_model.joblib", det, s)
    else:
        raise ConfigError("nod.model", "set nod.model=<nod_model.joblib> or nod.train_root=<folder>")
    seq = read_pose_csv(inp)
    events = det.detect(seq)
    out_csv = write_gestures_csv(writer.run_dir / f"{seq.name}.gestures.csv", events)
    truth_path = Path(inp).with_name(f"{seq.name}.gestures.csv")
    truth = read_gestures_csv(truth_path) if truth_path.exists() else None
    fig = plots.detection_figure(seq, events, truth, title=f"{seq.name}: detected events")
    writer.save_figure(fig, f"{seq.name}.detections.png", tag="nod/apply")
    metrics = {"input": str(inp), "gestures_csv": str(out_csv), "n_frames": len(seq),
               "n_detected_nods": sum(e.label == "nod" for e in events),
               "n_detected_shakes": sum(e.label == "shake" for e in events)}
    if truth is not None:
        for label in ("nod", "shake"):
            gt = [(g.start_frame, g.end_frame) for g in truth if g.label == label]
            dd = [(g.start_frame, g.end_frame) for g in events if g.label == label]
            e = event_prf(gt, dd, 0.1)
            metrics.update({f"{label}_event_precision": e.precision, f"{label}_event_recall": e.recall,
                            f"{label}_event_f1": e.f1})
    return metrics
