"""Hydra evaluation targets of nod detection (thesis §4.5-4.6), each ``fn(cfg, writer) -> dict``.

The ``nod:`` config is built once by :func:`nodgaze.nod.config.nod_settings` (``hydra.utils.instantiate``
of conf/nod/default.yaml and its diffs); the tasks read no other key with an in-code default.

- :func:`evaluate_persons` (task ``nod_loso``): leave-one-person-out on the embedded synthetic
  conversations (``nod.source: synthetic``) or on a folder of pose/gesture CSV pairs (``data.root``);
- :func:`evaluate_cross_dataset` (task ``nod_cross``): train on ``nod.train_root``, test on ``nod.test_root``;
- :func:`evaluate_settings` (task ``nod_crossgen``): cross-generator validation — each generator setting of
  ``nod.holdout_settings`` held out in turn, plus person-held-out folds; selects the features, kernel and
  event decoder on the held-out settings, trains the selected detector (nod + shake, offline + online) on
  all of them and saves it (``nod.export``: the shipped default model);
- :func:`test_model` (task ``nod_test``): a saved model (default: the shipped one) on a folder, no training;
- :func:`evaluate_gaze_feature` (task ``nod_gaze``): the gaze-stability features (``nod.gaze_features``) on and
  off in one run — both detectors trained by :func:`train_final` on the same ``nod.generator`` persons, tested
  on ``nod.test_root`` (pose + gaze + gesture CSVs, optional ``<name>.distractors.csv`` look-downs; the
  session analysis writes such a folder, ``nod_eval/``), with the shipped model as a third row;
- :func:`detect_gestures` (task ``nod_apply``): detect on ``nod.input`` with a saved model (default: the
  shipped one) or one trained on ``nod.train_root``; writes ``<name>.gestures.csv`` and a plot.
"""

from __future__ import annotations

import csv
import dataclasses
import logging
import sys
from pathlib import Path

import numpy as np

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.nod import plots
from nodgaze.nod.metrics import event_counts, event_prf, frame_prf, intervals_to_mask, prf_from_counts
from nodgaze.nod.metrics import mask_to_intervals
from nodgaze.posedata.pose_csv import Gesture, read_gestures_csv, read_pose_csv, write_gestures_csv
from nodgaze.nod.config import NodSettings, nod_settings
from nodgaze.nod.data import Record, load_folder
from nodgaze.core.provenance import file_provenance, git_commit, git_dirty
from nodgaze.nod.model_io import load_model, save_model, shipped_model_path
from nodgaze.nod.protocols import (loso_folds, person_folds, run_folds, run_learned_folds, setting_folds,
                                   tune_decoder)
from nodgaze.synth.motion import cached_dataset

__all__ = ["evaluate_persons", "evaluate_cross_dataset", "evaluate_settings", "test_model", "detect_gestures",
           "evaluate_gaze_feature", "read_distractors",
           "synthetic_records", "setting_records", "train_final"]

log = logging.getLogger("nodgaze.nod")

CNN_KEY = ("relrot_signals", "temporal_cnn")  # (features, kernel) of the temporal CNN in the selection


def _cache_dir(cfg) -> Path:
    return Path(cfg.paths.cache_dir)


def setting_records(cfg, s: NodSettings, setting: str) -> tuple[list[Record], Path]:
    """The persons of one generator setting (``nod.generator``, seed derived per setting), cached as CSV pairs;
    records are named ``<setting>/<name>`` and their persons ``<setting>/<person>``."""
    g = s.generator
    folder = cached_dataset(_cache_dir(cfg), g.n_persons, g.motion_config(setting), g.seed_for(setting))
    recs = [Record(f"{setting}/{r.name}", f"{setting}/{r.person}", r.pose, r.gestures) for r in load_folder(folder)]
    return recs, folder


def synthetic_records(cfg, s: NodSettings | None = None):
    """The embedded synthetic dataset of ``nod.generator`` (setting ``nod.generator.setting``)."""
    s = s or nod_settings(cfg)

    g = s.generator
    folder = cached_dataset(_cache_dir(cfg), g.n_persons, g.motion_config(), int(g.seed))
    log.info("synthetic conversations in %s", folder)
    return load_folder(folder), folder


def _records(cfg, s: NodSettings):
    if s.source == "synthetic":
        return synthetic_records(cfg, s)
    root = cfg.data.root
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
        rec, pred = outs.example["record"], outs.example["pred"]
        f0 = int(rec.pose.frame[0])
        det = [Gesture(f0 + int(a), f0 + int(b), "nod") for a, b in mask_to_intervals(pred == 1)]
        fig = plots.detection_figure(rec.pose, det, rec.gestures, title=f"{rec.name}: detected (top) / annotated (bottom)")
        writer.save_figure(fig, "detections_example.png", tag="nod/detections")


def train_final(records, s: NodSettings, **kw):
    """The deployable detector: primary features and kernel, nod + shake classes, trained on all records."""
    return s.detector(classes=("nod", "shake"), **kw).fit([r.pose for r in records], [r.gestures for r in records])


def _evaluate(writer, folds, records, s: NodSettings, extra: dict) -> dict:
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
        path = save_model(writer.run_dir / "nod_model.skops", train_final(records, s), s)
        metrics["model_path"] = str(path)
    return metrics


def evaluate_persons(cfg, writer) -> dict:
    """Leave-one-person-out evaluation (thesis §4.6.1) -> metrics (see :func:`run_folds`)."""
    s = nod_settings(cfg)
    records, root = _records(cfg, s)
    folds = loso_folds(records)
    extra = {"protocol": "leave_one_person_out", "data_root": str(root)}
    if s.fold is not None:  # one fold per sweep job (nod.fold=0,1,... hydra/launcher=joblib; docs/scaling.md)
        if s.fold >= len(folds):
            raise ConfigError("nod.fold", f"must be in 0..{len(folds) - 1} ({len(folds)} persons), got {s.fold}")
        folds = [folds[s.fold]]
        extra.update({"fold": s.fold, "held_out_person": folds[0][1][0].person})
        if s.save_model:
            log.info("nod.fold=%d: one fold only, the deployable model (nod.save_model) is not trained", s.fold)
            s.save_model = False
    return _evaluate(writer, folds, records, s, extra)


def evaluate_cross_dataset(cfg, writer) -> dict:
    """Cross-dataset evaluation (thesis §4.6.2): train on ``nod.train_root``, test on ``nod.test_root``."""
    s = nod_settings(cfg)
    if not s.train_root or not s.test_root:
        raise ConfigError("nod.train_root", "set nod.train_root=<folder> and nod.test_root=<folder>")
    train, test = load_folder(s.train_root), load_folder(s.test_root)
    return _evaluate(writer, [(train, test)], train + test, s,
                     {"protocol": "cross_dataset", "train_root": str(s.train_root), "test_root": str(s.test_root)})


def _prefixed(results: dict, prefix: str, keep=("_event_f1", "_event_precision", "_event_recall", "_frame_f1",
                                                "_n_true_events", "_n_detected_events", "_latency_frames")) -> dict:
    return {(f"{prefix}_{k}" if prefix else k): v for k, v in results.items() if k.endswith(keep)}


def _counts(prefix: str, c) -> dict:
    """Event counts of one held-out setting (to pool any subset of settings afterwards, eq. 4.12)."""
    return {f"{prefix}_correct_detections": int(c[0]), f"{prefix}_n_detected_events": int(c[1]),
            f"{prefix}_detected_true_events": int(c[2]), f"{prefix}_n_true_events": int(c[3])}


def evaluate_settings(cfg, writer) -> dict:
    """Cross-generator validation (docs/nod.md, "Cross-generator validation") and the shipped model.

    1. one fold per setting of ``nod.holdout_settings`` (trained on the others, tested on it), pooled
       (``setting_*``) and per held-out setting (``holdout_<setting>_<features>_<kernel>_event_f1/_precision/
       _recall``); 2. ``nod.person_folds`` person-held-out folds (``person_*``); 3. for every features and
       kernel pair the event decoder (``nod.decoder_grid``) with the best pooled setting-held-out event F
       (``setting_<f>_<k>_tuned_event_f1``), and the pair with the best of those; 4. that
       detector (nod + shake) and its online twin trained on all settings, saved as ``nod_model.skops`` in
       the run folder and at ``nod.export`` when given."""
    s = nod_settings(cfg)
    records, folders = [], {}
    for name in s.holdout_settings:
        recs, folder = setting_records(cfg, s, name)
        records += recs
        folders[name] = str(folder)
    metrics = {"protocol": "cross_generator", "holdout_settings": list(s.holdout_settings),
               "setting_folders": folders, **_dataset_metrics(records)}
    writer.write_metrics(metrics, tensorboard=False)
    sfolds = setting_folds(records, s.holdout_settings)
    res, outs = run_folds(sfolds, s, log=log.info)
    metrics.update(_prefixed(res, "setting"))
    for (f, k), per in outs.fold_events.items():
        for fi, c in per.items():
            e = prf_from_counts(*c)
            h = sfolds[fi][1][0].name.split("/")[0]
            metrics.update({f"holdout_{h}_{f}_{k}_event_f1": e.f1, f"holdout_{h}_{f}_{k}_event_precision": e.precision,
                            f"holdout_{h}_{f}_{k}_event_recall": e.recall,
                            **_counts(f"holdout_{h}_{f}_{k}", c)})
    pfolds = person_folds(records, s.person_folds)
    pres, _ = run_folds(pfolds, s, log=log.info)
    metrics.update(_prefixed(pres, "person"))
    cnn_dec = None
    if "cnn" in s.learned:
        lm, cnn_dec = _learned_metrics(s, sfolds, pfolds)
        metrics.update(lm)

    # model selection on the held-out settings
    # each (features, kernel) with its decoder tuned on the held-out margins, and the temporal CNN with its
    # own; the best of them (pooled setting-held-out event F with the tuned decoder) is shipped
    cands = {}
    for f in s.feature_sets:
        for k in s.kernels:
            d, fd = tune_decoder(outs.margins[(f, k)], s.decoder_grid, s.detector(f, k).decoder(), overlaps=s.decoder_overlaps)
            cands[(f, k)] = (fd, d)
            metrics[f"setting_{f}_{k}_tuned_event_f1"] = fd
    if cnn_dec is not None:
        cands[CNN_KEY] = (metrics["cnn_tuned_setting_event_f1"], cnn_dec)
    (bf, bk), (f_dec, dec) = max(cands.items(), key=lambda kv: kv[1][0])
    before = metrics["setting_cnn_event_f1"] if (bf, bk) == CNN_KEY else metrics[f"setting_{bf}_{bk}_event_f1"]
    metrics.update({"selected_features": bf, "selected_kernel": bk, "selected_smooth": dec["smooth"],
                    "selected_threshold_on": dec["threshold_on"], "selected_threshold_off": dec["threshold_off"],
                    "selected_setting_event_f1_before_decoder": before, "selected_setting_event_f1": f_dec})
    log.info("selected %s / %s, decoder %s: setting-held-out event F %.3f -> %.3f", bf, bk, dec, before, f_dec)

    # the online twin: the causal version of the best SVM pair and (with nod.learned=[cnn]) the causal CNN,
    # each with its own decoder tuned on its causal held-out margins; the better one is shipped as online
    svm_f, svm_k = max(((f, k) for f in s.feature_sets for k in s.kernels), key=lambda fk: cands[fk][0])
    online_makers = {"svm": lambda **kw: s.detector(svm_f, svm_k, causal=True, **kw)}
    if cnn_dec is not None:
        online_makers["cnn"] = lambda **kw: s.temporal_detector(causal=True, **kw)
    online_cands = {}
    for name, make in online_makers.items():
        ores, oouts = run_learned_folds(sfolds, make, s.thresholds, log=log.info)
        odec, of = tune_decoder(oouts.margins[("learned", "")], s.decoder_grid, make().decoder(),
                                overlaps=s.decoder_overlaps)
        online_cands[name] = (of, odec)
        metrics.update({f"setting_online_{name}_event_f1": ores["learned_event_f1"],
                        f"setting_online_{name}_event_precision": ores["learned_event_precision"],
                        f"setting_online_{name}_event_recall": ores["learned_event_recall"],
                        f"setting_online_{name}_tuned_event_f1": of})
        log.info("online %s: setting-held-out event F %.3f -> %.3f with decoder %s", name,
                 ores["learned_event_f1"], of, odec)
    oname, (of, odec) = max(online_cands.items(), key=lambda kv: kv[1][0])
    metrics.update({"online_selected": oname,
                    "setting_online_selected_event_f1": metrics[f"setting_online_{oname}_event_f1"],
                    "setting_online_selected_event_precision": metrics[f"setting_online_{oname}_event_precision"],
                    "setting_online_selected_event_recall": metrics[f"setting_online_{oname}_event_recall"],
                    "setting_online_tuned_event_f1": of, "online_smooth": odec["smooth"],
                    "online_threshold_on": odec["threshold_on"], "online_threshold_off": odec["threshold_off"]})
    if s.save_model:
        poses, gestures = [r.pose for r in records], [r.gestures for r in records]
        if (bf, bk) == CNN_KEY:
            det = s.temporal_detector(classes=("nod", "shake"), **dec).fit(poses, gestures)
        else:
            det = train_final(records, s, features=bf, kernel=bk, **dec)
        online = online_makers[oname](**odec).fit(poses, gestures)
        info = {"trained_on": {"settings": list(s.holdout_settings), "n_persons_per_setting": s.generator.n_persons,
                               "duration_s": s.generator.duration_s, "seed": s.generator.seed},
                "selection": {k: metrics[k] for k in metrics if k.startswith(("selected_", "online_"))},
                "positives": s.positives, "augment": s.augment,
                "command": "python evaluate.py " + " ".join(sys.argv[1:]), "git_commit": git_commit(),
                "git_dirty": git_dirty()}
        path = save_model(writer.run_dir / "nod_model.skops", det, s, online=online, info=info)
        metrics["model_path"] = str(path)
        if s.export:
            metrics["exported_model"] = str(save_model(Path(s.export), det, s, online=online, info=info))
    return metrics


def _learned_metrics(s: NodSettings, sfolds, pfolds) -> tuple[dict, dict]:
    """The temporal CNN (``nod.learned: [cnn]``) under the same setting- and person-held-out folds, with its
    decoder tuned on the held-out settings like the SVMs' -> ``(metrics, tuned decoder)``."""
    out = {}
    res, outs = run_learned_folds(sfolds, s.temporal_detector, s.thresholds, log=log.info)
    out.update({k.replace("learned_", "setting_cnn_", 1): v for k, v in _prefixed(res, "").items()})
    for fi, c in outs.fold_events[("learned", "")].items():
        e = prf_from_counts(*c)
        h = sfolds[fi][1][0].name.split("/")[0]
        out.update({f"holdout_{h}_cnn_event_f1": e.f1, f"holdout_{h}_cnn_event_precision": e.precision,
                    f"holdout_{h}_cnn_event_recall": e.recall, **_counts(f"holdout_{h}_cnn", c)})
    dec, f = tune_decoder(outs.margins[("learned", "")], s.decoder_grid, s.temporal_detector().decoder(),
                          overlaps=s.decoder_overlaps)
    out.update({"cnn_tuned_smooth": dec["smooth"], "cnn_tuned_threshold_on": dec["threshold_on"],
                "cnn_tuned_threshold_off": dec["threshold_off"], "cnn_tuned_setting_event_f1": f})
    pres, _ = run_learned_folds(pfolds, s.temporal_detector, s.thresholds, log=log.info)
    out.update({k.replace("learned_", "person_cnn_", 1): v for k, v in _prefixed(pres, "").items()})
    return out, dec


def _file_metrics(rec: Record, events, label: str) -> dict:
    f0 = int(rec.pose.frame[0])
    gt = [(g.start_frame - f0, g.end_frame - f0) for g in rec.gestures if g.label == label]
    dd = [(g.start_frame - f0, g.end_frame - f0) for g in events if g.label == label]
    return {"gt": gt, "det": dd, "event": event_prf(gt, dd, 0.1)}


def test_model(cfg, writer) -> dict:
    """Test a saved model (``nod.model``, default: the shipped one) on ``data.root`` (or the synthetic
    ``nod.generator`` setting with ``nod.source=synthetic``) **without training on it**: pooled
    ``event_f1/_precision/_recall`` (nods, overlap 0.1), ``frame_f1``, ``shake_event_f1``, the online
    detector's ``online_event_f1``, and the per-file table ``per_file.csv`` (path in ``per_file_csv``)."""
    s = nod_settings(cfg)
    model_path = Path(s.model) if s.model else shipped_model_path()
    bundle = load_model(model_path, bundle=True)
    det, online = bundle["detector"], bundle.get("online")
    records, root = _records(cfg, s)
    counts = {k: np.zeros(4, dtype=np.int64) for k in ("nod", "shake", "online")}
    frames_t, frames_p, rows = [], [], []
    for rec in records:
        events = det.detect(rec.pose)
        row = {"file": rec.name, "n_frames": len(rec.pose)}
        for label in ("nod", "shake"):
            fm = _file_metrics(rec, events, label)
            counts[label] += np.asarray(event_counts(fm["gt"], fm["det"], 0.1))
            row.update({f"{label}_true": len(fm["gt"]), f"{label}_detected": len(fm["det"]),
                        f"{label}_event_f1": fm["event"].f1})
            if label == "nod":
                n = len(rec.pose)
                frames_t.append(intervals_to_mask(fm["gt"], n))
                frames_p.append(intervals_to_mask(fm["det"], n))
        if online is not None:
            fm = _file_metrics(rec, online.detect(rec.pose), "nod")
            counts["online"] += np.asarray(event_counts(fm["gt"], fm["det"], 0.1))
            row["online_nod_event_f1"] = fm["event"].f1
        rows.append(row)
    e, sh, on = (prf_from_counts(*counts[k]) for k in ("nod", "shake", "online"))
    fr = frame_prf(np.concatenate(frames_t), np.concatenate(frames_p))
    with open(writer.run_dir / "per_file.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return {"protocol": "test_only", **file_provenance("model_path", model_path), "model_version": bundle.get("version"),
            "data_root": str(root), **_dataset_metrics(records),
            "event_f1": e.f1, "event_precision": e.precision, "event_recall": e.recall,
            "n_true_events": e.n_true, "n_detected_events": e.n_pred,
            "frame_f1": fr.f1, "frame_precision": fr.precision, "frame_recall": fr.recall,
            "shake_event_f1": sh.f1, "shake_event_precision": sh.precision, "shake_event_recall": sh.recall,
            "online_event_f1": on.f1 if online is not None else None,
            "online_event_precision": on.precision if online is not None else None,
            "online_event_recall": on.recall if online is not None else None,
            "per_file_csv": str(writer.run_dir / "per_file.csv")}


def detect_gestures(cfg, writer) -> dict:
    """Detect nods and shakes on ``nod.input`` with a saved model (``nod.model``; default: the shipped
    one) or one trained on ``nod.train_root``; writes ``<name>.gestures.csv`` and ``<name>.detections.png``
    in the run folder. When ``<name>.gestures.csv`` sits next to the input, event F-scores against it are
    reported too."""
    s = nod_settings(cfg)
    if not s.input:
        raise ConfigError("nod.input", "set nod.input=<file.pose.csv>")
    if s.train_root and not s.model:
        det = train_final(load_folder(s.train_root), s)
        model_path = save_model(writer.run_dir / "nod_model.skops", det, s)
    else:
        model_path = Path(s.model) if s.model else shipped_model_path()
        det = load_model(model_path)
    seq = read_pose_csv(s.input)
    events = det.detect(seq)
    out_csv = write_gestures_csv(writer.run_dir / f"{seq.name}.gestures.csv", events)
    truth_path = Path(s.input).with_name(f"{seq.name}.gestures.csv")
    truth = read_gestures_csv(truth_path) if truth_path.exists() else None
    fig = plots.detection_figure(seq, events, truth, title=f"{seq.name}: detected events")
    writer.save_figure(fig, f"{seq.name}.detections.png", tag="nod/apply")
    metrics = {"input": str(s.input), **file_provenance("model_path", model_path), "gestures_csv": str(out_csv),
               "n_frames": len(seq), "n_detected_nods": sum(e.label == "nod" for e in events),
               "n_detected_shakes": sum(e.label == "shake" for e in events)}
    if truth is not None:
        for label in ("nod", "shake"):
            gt = [(g.start_frame, g.end_frame) for g in truth if g.label == label]
            dd = [(g.start_frame, g.end_frame) for g in events if g.label == label]
            e = event_prf(gt, dd, 0.1)
            metrics.update({f"{label}_event_precision": e.precision, f"{label}_event_recall": e.recall,
                            f"{label}_event_f1": e.f1})
    return metrics


def read_distractors(path: Path) -> list[tuple[int, int]]:
    """``<name>.distractors.csv`` (``start_frame,end_frame``, inclusive): intervals that look like a nod in
    the head motion but are not one (look-downs); a bad row raises :class:`DataError` naming file and line."""
    out = []
    with open(path, newline="") as fh:
        for k, r in enumerate(csv.DictReader(fh), start=2):
            try:
                a, b = int(r["start_frame"]), int(r["end_frame"])
            except (KeyError, TypeError, ValueError):
                raise DataError(path, "expected start_frame,end_frame integers", row=k) from None
            if b < a:
                raise DataError(path, f"end_frame {b} before start_frame {a}", row=k)
            out.append((a, b))
    return out


def _distractor_hits(events, distractors) -> int:
    """Distractor intervals that some detected nod overlaps (any frame in common)."""
    nods = [(g.start_frame, g.end_frame) for g in events if g.label == "nod"]
    return sum(any(s <= b and e >= a for s, e in nods) for a, b in distractors)


def evaluate_gaze_feature(cfg, writer) -> dict:
    """Gaze as a nod feature (thesis §7.2; docs/nod.md "Gaze as a nod feature"), on and off in one run.

    Both detectors are :func:`train_final` (primary features and kernel, nod + shake) on the same
    ``nod.generator`` persons (their ``<name>.gaze.csv`` from the generator), one with
    ``gaze_features=False``, one with ``True``; the shipped model is tested beside them. Test:
    ``nod.test_root`` — every ``<name>.pose.csv`` with its ``.gaze.csv`` (required) and true
    ``.gestures.csv``; ``.distractors.csv`` (look-downs) where present. Per variant: pooled nod event
    F1 / precision / recall (overlap 0.1, eq. 4.12), ``distractor_fp_rate`` = the share of distractors
    that a detected nod overlaps, and ``false_nods``; per file ``nod_event_f1/<name>``."""
    s = nod_settings(cfg)
    if not s.test_root:
        raise ConfigError("nod.test_root", "set nod.test_root=<folder of pose + gaze + gesture CSVs> "
                                           "(a session run's nod_eval/ folder)")
    test = load_folder(s.test_root)
    for r in test:
        if r.pose.gaze is None:
            raise DataError(Path(s.test_root) / f"{r.name}.gaze.csv", "missing: the gaze features need it")
    distractors = {r.name: read_distractors(Path(s.test_root) / f"{r.name}.distractors.csv")
                   if (Path(s.test_root) / f"{r.name}.distractors.csv").exists() else [] for r in test}
    train, folder = synthetic_records(cfg, s)
    metrics = {"protocol": "gaze_feature", "train_folder": str(folder), "test_root": str(s.test_root),
               "train_setting": s.generator.setting, **_dataset_metrics(train),
               "test_files": len(test), "test_true_nods": sum(g.label == "nod" for r in test for g in r.gestures),
               "test_distractors": sum(len(v) for v in distractors.values())}
    shipped = load_model(shipped_model_path(), bundle=True)
    variants = {"gaze_off": train_final(train, dataclasses.replace(s, gaze_features=False)),
                "gaze_on": train_final(train, dataclasses.replace(s, gaze_features=True)),
                "shipped": shipped["detector"]}
    for tag, det in variants.items():
        counts = np.zeros(4, dtype=np.int64)
        hits = false = 0
        for r in test:
            events = det.detect(r.pose)
            fm = _file_metrics(r, events, "nod")
            c = np.asarray(event_counts(fm["gt"], fm["det"], 0.1))
            counts += c
            false += int(c[1] - c[0])
            hits += _distractor_hits(events, distractors[r.name])
            metrics[f"{tag}/nod_event_f1/{r.name}"] = fm["event"].f1
        e = prf_from_counts(*counts)
        n_d = metrics["test_distractors"]
        metrics.update({f"{tag}/nod_event_f1": e.f1, f"{tag}/nod_event_precision": e.precision,
                        f"{tag}/nod_event_recall": e.recall, f"{tag}/detected_nods": int(counts[1]),
                        f"{tag}/false_nods": false, f"{tag}/distractors_hit": hits,
                        f"{tag}/distractor_fp_rate": hits / n_d if n_d else float("nan")})
        if hasattr(det, "cv_score_") and tag != "shipped":
            metrics[f"{tag}/cv_score"] = det.cv_score_
        log.info("%s: nod event F1 %.3f (P %.3f R %.3f), distractors hit %d / %d", tag, e.f1, e.precision,
                 e.recall, hits, n_d)
    metrics["shipped_model_version"] = shipped.get("version")
    return metrics
