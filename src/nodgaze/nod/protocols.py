"""Evaluation protocols of thesis §4.5-4.6: leave-one-person-out, cross-dataset, viewpoint change.

All protocols are lists of (train records, test records) folds run by :func:`run_folds`; events and frames
are pooled over every test sequence of every fold (micro-averaged P/R/F), with event matching at each
overlap threshold (eq. 4.12; 0.1 is the thesis's, 0.25 and 0.5 are reported too).

Viewpoint change (Fig. 4.12): the test sequences are seen by a camera rotated about its own centre,
``R' = R_vp R`` and ``t' = R_vp t`` (the thesis states ``R' = R_vp R``; rotating ``t`` too is what a
rotated camera does and keeps the relative translation, hence the axis distance, unchanged), with
``R_vp`` a rotation about the camera x axis (pitch: seen from above/below) or z axis (roll: in-plane).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import itertools

import numpy as np

from nodgaze.core.errors import ConfigError
from nodgaze.nod.decoding import Decoder
from nodgaze.posedata.pose_csv import PoseSequence
from nodgaze.geometry import rot_x, rot_z
from nodgaze.nod.data import Record
from nodgaze.nod.detector import frame_labels
from nodgaze.nod.metrics import event_counts, frame_prf, mask_to_intervals, onset_latency, prf_from_counts

__all__ = ["run_learned_folds", "loso_folds", "setting_folds", "person_folds", "rotate_viewpoint", "run_folds", "FoldOutputs",
           "tune_decoder"]


def loso_folds(records: list[Record]) -> list[tuple[list[Record], list[Record]]]:
    """Leave-one-person-out (§4.6.1): one fold per person, all of that person's files held out."""
    persons = sorted({r.person for r in records})
    if len(persons) < 2:
        raise ConfigError("data.root", f"leave-one-person-out needs >= 2 persons, found {len(persons)}")
    return [([r for r in records if r.person != p], [r for r in records if r.person == p]) for p in persons]


def setting_folds(records: list[Record], settings) -> list[tuple[list[Record], list[Record]]]:
    """Leave-one-generator-setting-out: one fold per setting (records named ``<setting>/<name>``), all of
    its persons held out and the model trained on the other settings only (docs/nod.md, "Cross-generator")."""
    folds = []
    for h in settings:
        test = [r for r in records if r.name.split("/")[0] == h]
        train = [r for r in records if r.name.split("/")[0] != h]
        if test and train:
            folds.append((train, test))
    if not folds:
        raise ConfigError("nod.holdout_settings", "needs >= 2 settings with records")
    return folds


def person_folds(records: list[Record], k: int) -> list[tuple[list[Record], list[Record]]]:
    """``k`` person-held-out folds (GroupKFold over persons; settings mixed on both sides)."""
    # in function: scikit-learn adds 0.3-0.6 s to start-up (python -X importtime)
    from sklearn.model_selection import GroupKFold

    persons = np.array([r.person for r in records])
    k = min(k, len(set(persons)))
    idx = np.arange(len(records))
    return [([records[i] for i in tr], [records[i] for i in te])
            for tr, te in GroupKFold(n_splits=k).split(idx, groups=persons)]


def rotate_viewpoint(seq: PoseSequence, axis: str, angle_deg: float) -> PoseSequence:
    """The sequence seen by a camera rotated by ``angle_deg`` about its x (pitch) or z (roll) axis (Fig. 4.12)."""
    a = np.radians(angle_deg)
    R_vp = rot_x(a) if axis == "pitch" else rot_z(a)
    gaze = None if seq.gaze is None else (R_vp @ seq.gaze[..., None])[..., 0]
    return PoseSequence(seq.frame, seq.time_s, seq.tracked, R_vp @ seq.R, (R_vp @ seq.t[..., None])[..., 0], seq.name,
                        gaze)


class _Pool:
    """Pooled frame and event counts of one detector configuration over all test sequences."""

    def __init__(self, thresholds):
        self.thresholds = tuple(thresholds)
        self.events = {t: np.zeros(4, dtype=np.int64) for t in self.thresholds}
        self.y_true: list[np.ndarray] = []
        self.y_pred: list[np.ndarray] = []
        self.latency: list[np.ndarray] = []

    def add(self, gt_intervals, gt_mask, pred_mask, latency=False):
        det = mask_to_intervals(pred_mask)
        for t in self.thresholds:
            self.events[t] += np.asarray(event_counts(gt_intervals, det, t))
        self.y_true.append(gt_mask)
        self.y_pred.append(pred_mask)
        if latency:
            self.latency.append(onset_latency(gt_intervals, pred_mask, self.thresholds[0]))

    def metrics(self, prefix: str) -> dict:
        out = {}
        for t in self.thresholds:
            e = prf_from_counts(*self.events[t])
            sfx = "" if t == 0.1 else f"_ov{int(round(t * 100)):03d}"
            out[f"{prefix}_event_precision{sfx}"] = e.precision
            out[f"{prefix}_event_recall{sfx}"] = e.recall
            out[f"{prefix}_event_f1{sfx}"] = e.f1
        e = prf_from_counts(*self.events[0.1])
        out[f"{prefix}_n_detected_events"] = e.n_pred
        out[f"{prefix}_n_true_events"] = e.n_true
        fr = frame_prf(np.concatenate(self.y_true), np.concatenate(self.y_pred))
        out[f"{prefix}_frame_precision"] = fr.precision
        out[f"{prefix}_frame_recall"] = fr.recall
        out[f"{prefix}_frame_f1"] = fr.f1
        return out


def _truth(rec: Record, label: str):
    n = len(rec.pose)
    f0 = int(rec.pose.frame[0])
    gt = np.array([(g.start_frame - f0, g.end_frame - f0) for g in rec.gestures if g.label == label],
                  dtype=np.int64).reshape(-1, 2)
    y, _, _ = frame_labels(f0, n, rec.gestures, (label,))
    return gt, y > 0


@dataclass
class FoldOutputs:
    """What :func:`run_folds` returns besides the metrics (for figures and the saved model)."""

    scores: dict = field(default_factory=dict)   # (features, kernel) -> (y_true frames, decision values)
    linear_coefs: dict = field(default_factory=dict)  # features -> list of (D,) z-space weights per fold
    best_params: dict = field(default_factory=dict)   # (features, kernel) -> list of dicts per fold
    example: dict = field(default_factory=dict)   # a test record and its detections for the detection plot
    margins: dict = field(default_factory=dict)   # (features, kernel) -> [(fold, record, margins, rate_ratio)]
    fold_events: dict = field(default_factory=dict)  # (features, kernel) -> {fold: event counts at 0.1}


def run_folds(folds, s, log=print) -> tuple[dict, FoldOutputs]:
    """Train on each fold's training records, test on its test records; returns pooled metrics
    (keys ``<features>_<kernel>_event_f1`` ..., ``viewpoint<angle>_<features>_event_f1`` (pitch, primary
    kernel), ``viewpoint_<axis><angle>_<features>_<kernel>_event_f1``, ``shake_*``, ``online_*``)."""
    th = s.thresholds
    pools = {(f, k): _Pool(th) for f in s.feature_sets for k in s.kernels}
    vp_pools = {(ax, a, f, k): _Pool(th) for ax in s.viewpoint_axes for a in s.viewpoint_angles
                for f in s.feature_sets for k in s.kernels}
    shake_pool, shake_nod_pool, online_pool = _Pool(th), _Pool(th), _Pool(th)
    out = FoldOutputs()
    feat = s.detector().featurizer()
    cfeat = s.detector(causal=True).featurizer()
    bank_cache: dict = {}

    def bank(rec, causal=False):
        key = (id(rec), causal)
        if key not in bank_cache:
            bank_cache[key] = (cfeat if causal else feat).bank(rec.pose)
        return bank_cache[key]

    for fi, (train, test) in enumerate(folds):
        tr_seq = [r.pose for r in train]
        tr_ges = [r.gestures for r in train]
        tr_banks = [bank(r) for r in train]
        vp_banks = {(ax, a): [feat.bank(rotate_viewpoint(r.pose, ax, a)) for r in test]
                    for ax in s.viewpoint_axes for a in s.viewpoint_angles}
        for f in s.feature_sets:
            for k in s.kernels:
                det = s.detector(f, k).fit(tr_seq, tr_ges, banks=tr_banks)
                out.best_params.setdefault((f, k), []).append(det.best_params_)
                if k == "linear":
                    out.linear_coefs.setdefault(f, []).append(det.classifier_[-1].coef_.ravel().copy())
                for ti, rec in enumerate(test):
                    gt, gmask = _truth(rec, "nod")
                    b = bank(rec)
                    mg = det.margins(rec.pose, b)
                    pred = det.decoder().decode(mg, b.rate_ratio) == 1
                    pools[(f, k)].add(gt, gmask, pred)
                    out.margins.setdefault((f, k), []).append((fi, rec, mg, b.rate_ratio))
                    fe = out.fold_events.setdefault((f, k), {}).setdefault(fi, np.zeros(4, dtype=np.int64))
                    fe += np.asarray(event_counts(gt, mask_to_intervals(pred), 0.1))
                    dec = det.decision_function(rec.pose, b)
                    yt, sc = out.scores.get((f, k), (np.zeros(0, bool), np.zeros(0)))
                    ok = np.isfinite(dec)
                    out.scores[(f, k)] = (np.concatenate([yt, gmask[ok]]), np.concatenate([sc, dec[ok]]))
                    if fi == 0 and ti == 0 and f == s.primary_features and k == s.primary_kernel:
                        out.example = {"record": rec, "pred": det.predict(rec.pose, b)}
                    for (ax, a), vb in vp_banks.items():
                        vp_pools[(ax, a, f, k)].add(gt, gmask, det.predict(None, vb[ti]) == 1)
        if s.shake:
            det3 = s.detector(classes=("nod", "shake")).fit(tr_seq, tr_ges, banks=tr_banks)
            for rec in test:
                lab = det3.predict(rec.pose, bank(rec))
                names = list(det3.classes_)
                svc_cls = list(det3.classifier_[-1].classes_)
                code = {names[i]: svc_cls[i] for i in range(len(names))}
                gt, gmask = _truth(rec, "shake")
                shake_pool.add(gt, gmask, lab == code.get("shake", -1))
                gt, gmask = _truth(rec, "nod")
                shake_nod_pool.add(gt, gmask, lab == code.get("nod", -1))
        if s.online:
            deto = s.detector(causal=True).fit(tr_seq, tr_ges, banks=[bank(r, True) for r in train])
            for rec in test:
                gt, gmask = _truth(rec, "nod")
                online_pool.add(gt, gmask, deto.predict(rec.pose, bank(rec, True)) == 1, latency=True)
        log(f"fold {fi + 1}/{len(folds)} done (test: {', '.join(r.name for r in test)})")

    metrics: dict = {}
    for (f, k), p in pools.items():
        metrics.update(p.metrics(f"{f}_{k}"))
    for (ax, a, f, k), p in vp_pools.items():
        m = p.metrics(f"viewpoint_{ax}{a:g}_{f}_{k}")
        metrics.update({key: v for key, v in m.items() if key.endswith(("_event_f1", "_frame_f1"))})
        if ax == "pitch" and k == s.primary_kernel:
            metrics[f"viewpoint{a:g}_{f}_event_f1"] = m[f"viewpoint_{ax}{a:g}_{f}_{k}_event_f1"]
    if s.shake:
        metrics.update(shake_pool.metrics("shake"))
        metrics.update({k.replace("nod3_", "threeclass_nod_"): v for k, v in shake_nod_pool.metrics("nod3").items()})
    if s.online:
        metrics.update(online_pool.metrics("online"))
        lat = np.concatenate(online_pool.latency) if online_pool.latency else np.zeros(0)
        metrics["online_latency_frames"] = float(np.median(lat)) if len(lat) else float("nan")
        metrics["online_latency_mean_frames"] = float(np.mean(lat)) if len(lat) else float("nan")
        metrics["online_latency_n_events"] = int(len(lat))
    for (f, k), ps in out.best_params.items():
        for name in ps[0]:
            vals = [p[name] for p in ps]
            metrics[f"{f}_{k}_best_{name}"] = float(np.median(vals))
    return metrics, out


def tune_decoder(entries, decoder_grid: dict, base, label: str = "nod", overlaps=(0.1,)) -> tuple[dict, float]:
    """Grid search of the event decoder (``smooth``, ``threshold_on``, ``threshold_off``; :mod:`nodgaze.nod.decoding`) on
    held-out margins ``entries = [(fold, record, margins, rate_ratio)]`` (from :func:`run_folds`). The
    criterion is the mean pooled event F over the matching ``overlaps`` (eq. 4.12; ``(0.1,)`` is the
    thesis's F; adding 0.25 and 0.5 also rewards detections that cover their nod rather than a long
    stretch around it). ``base`` is a :class:`~nodgaze.nod.decoding.Decoder` giving the other values.
    Returns ``(best {smooth, threshold_on, threshold_off}, its event F at overlap 0.1)``; only off <= on pairs
    are tried."""
    keys = ("smooth", "threshold_on", "threshold_off")
    grid = {k: list(decoder_grid.get(k, [getattr(base, k)])) for k in keys}
    truths = [_truth(rec, label) for _, rec, _, _ in entries]
    ovs = sorted(set(float(o) for o in overlaps) | {0.1})
    best, best_score, best_f = {k: getattr(base, k) for k in keys}, -1.0, -1.0
    for sm, on, off in itertools.product(*(grid[k] for k in keys)):
        if off > on:
            continue
        dec = Decoder(int(sm), float(on), float(off), base.min_len, base.causal)
        c = {o: np.zeros(4, dtype=np.int64) for o in ovs}
        for (_, _, mg, rr), (gt, _) in zip(entries, truths):
            det = mask_to_intervals(dec.decode(mg, rr) == 1)
            for o in ovs:
                c[o] += np.asarray(event_counts(gt, det, o))
        score = float(np.mean([prf_from_counts(*c[o]).f1 for o in overlaps]))
        if score > best_score + 1e-12:
            best = {"smooth": int(sm), "threshold_on": float(on), "threshold_off": float(off)}
            best_score, best_f = score, prf_from_counts(*c[0.1]).f1
    return best, best_f


def run_learned_folds(folds, make_detector, thresholds=(0.1, 0.25, 0.5), log=print) -> tuple[dict, FoldOutputs]:
    """:func:`run_folds` for one detector built by ``make_detector()`` (e.g. the temporal CNN): nod metrics
    pooled over the folds (prefix ``learned``), per-fold event counts and held-out margins (for
    :func:`tune_decoder`) in the returned :class:`FoldOutputs` under the key ``("learned", "")``."""
    pool = _Pool(thresholds)
    out = FoldOutputs()
    key = ("learned", "")
    for fi, (train, test) in enumerate(folds):
        det = make_detector().fit([r.pose for r in train], [r.gestures for r in train])
        for rec in test:
            gt, gmask = _truth(rec, "nod")
            b = det.bank(rec.pose)
            mg = det.margins(rec.pose, b)
            pred = det.decoder().decode(mg, b.rate_ratio) == 1
            pool.add(gt, gmask, pred)
            out.margins.setdefault(key, []).append((fi, rec, mg, b.rate_ratio))
            fe = out.fold_events.setdefault(key, {}).setdefault(fi, np.zeros(4, dtype=np.int64))
            fe += np.asarray(event_counts(gt, mask_to_intervals(pred), 0.1))
        log(f"learned fold {fi + 1}/{len(folds)} done")
    return pool.metrics("learned"), out
