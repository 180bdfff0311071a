"""Hydra tasks of HeadFusion (thesis §3.6-§3.7): track sequences and evaluate them, IGT quality.

``python evaluate.py experiment=headfusion_synthetic`` | ``headfusion_biwi`` | ``headfusion_rgbd`` run
:func:`track_sequences`; ``experiment=headfusion_igt`` runs :func:`evaluate_igt`. The sequences come from
``cfg.data`` (:mod:`nodgaze.headpose.io.sequences`), the tracker from ``cfg.headpose``
(:class:`~nodgaze.headpose.tracker.TrackerConfig`), the run's own settings from ``cfg.task``
(:class:`HeadFusionTaskConfig`, :class:`IgtTaskConfig`; ``conf/task/{headfusion,igt}.yaml`` are diffs of them).

Per sequence the run folder gets the files of :mod:`nodgaze.headpose.outputs` (poses, per-frame errors,
meshes, overlay video). ``metrics.json`` holds the §3.6.3 metrics over all frames (and per sequence,
prefixed ``<seq>/``), the per-frame median timings of §3.7.4 and the variant; plots
(:mod:`nodgaze.headpose.plots`): error CDF (Fig. 3.10a) and error / lost ratio per 10° pose bin
(Fig. 3.10b,d). Sweeps are compared with ``python -m nodgaze.headpose.report <sweep_dir>``.

BIWI is evaluated on rotation only (the head-frame alignment protocol of :mod:`nodgaze.headpose.io.biwi`).
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Optional

import numpy as np
from omegaconf import DictConfig

from nodgaze.core.errors import DataError
from nodgaze.core.provenance import file_provenance
from nodgaze.core.results import ResultsWriter
from nodgaze.core.schemas import TaskConfig
from nodgaze.headpose import metrics as M
from nodgaze.headpose.facemodel import load_face_model
from nodgaze.headpose.igt import IGT_IBUG, igt_pose
from nodgaze.headpose.init import DlibLandmarkDetector
from nodgaze.headpose.io.sequences import load_sequences, sequence_source
from nodgaze.headpose.outputs import SequenceWriter
from nodgaze.headpose.plots import plot_error_cdf, plot_error_per_bin
from nodgaze.headpose.tracker import build_detector, build_tracker, tracker_config
from nodgaze.headpose.types import Segment
from nodgaze.core.constraints import POSITIVE, BIG, Interval

log = logging.getLogger(__name__)

__all__ = ["HeadFusionTaskConfig", "IgtTaskConfig", "track_sequences", "evaluate_igt"]


@dataclass
class HeadFusionTaskConfig(TaskConfig):
    """``task=headfusion`` (:func:`track_sequences`): what the run writes per sequence."""

    # <seq>.pose.csv is appended and flushed every N frames (never rewritten), so a failure keeps the frames done
    flush_every: int = 25
    video: bool = True  # <seq>_overlay.mp4 (mp4v)
    video_every: int = 1  # every N-th frame in the overlay video

    _parameter_constraints: ClassVar[dict] = {"flush_every": Interval(1, BIG), "video_every": Interval(1, BIG)}


@dataclass
class IgtTaskConfig(TaskConfig):
    """``task=igt`` (:func:`evaluate_igt`, thesis §3.6.4, Tab. 3.1)."""

    annotation_noise_px: float = 1.5  # noise added to projected GT landmarks (synthetic); real data use dlib's
    every: int = 5  # every N-th frame with ground truth
    min_points: int = 3  # fewest annotated landmarks with depth for an IGT pose
    max_rmse_mm: Optional[float] = 10.0  # reject fits with a larger RMS residual (stand-in for the visual validation)

    _parameter_constraints: ClassVar[dict] = {"annotation_noise_px": Interval(0, 1000), "every": Interval(1, BIG),
                                              "min_points": Interval(3, 68), "max_rmse_mm": POSITIVE}


def _median_ms(timings: list[dict], key: str, tracked: np.ndarray) -> float:
    v = [d[key] for d, tr in zip(timings, tracked) if key in d and tr]
    return float(np.median(v)) if v else float("nan")


def track_sequences(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Track every sequence of ``cfg.data`` with HeadFusion (``cfg.headpose``) and evaluate (§3.6.3)."""
    out_dir = writer.run_dir
    tc = tracker_config(cfg.headpose)  # checked before any sequence is generated or read
    task = cfg.task
    source = sequence_source(cfg.data)
    seqs = source.load(cfg.paths.shared_dir)
    base = {"variant": tc.variant, "eta": float(tc.eta), "sequences": ",".join(s.name for s in seqs),
            "data_source": source.name}

    model_file = Path(cfg.paths.shared_dir) / "facemodel" / "sfm" / "sfm_shape_3448.bin"
    base.update(file_provenance("face_model", model_file))
    writer.write_metrics(base, tensorboard=False)
    detectors: list[str] = []
    all_R, all_gt, all_tr, all_segs, all_lm, all_lmgt, all_timings = [], [], [], [], [], [], []
    offset, wall = 0, 0.0
    for seq in seqs:
        # the oracle detector draws its noise from the run's seed
        detector = build_detector(tc, getattr(seq.frames, "landmarks", None) is not None, seed=int(cfg.seed))
        tracker = build_tracker(tc, str(cfg.paths.shared_dir), detector=detector, cache_dir=str(cfg.paths.cache_dir))
        ran = getattr(detector, "describe", lambda: type(detector).__name__)()
        detectors.append(ran)
        writer.write_metrics({f"{seq.name}/detector": ran}, tensorboard=False)
        sw = SequenceWriter(seq, tracker, out_dir, writer, flush_every=int(task.flush_every), video=bool(task.video),
                            video_every=int(task.video_every))
        try:
            try:
                r = tracker.run(seq, observers=[sw])
            finally:
                sw.close()  # the poses of the frames done so far survive a failure
            sw.finish(r.status)
        finally:
            tracker.close()
        n = len(seq)
        tracked = r.tracked
        calls = int(getattr(detector, "calls", 0))  # detection attempts (frames not being tracked) and hits
        writer.write_metrics({f"{seq.name}/detector_calls": calls,
                              f"{seq.name}/detector_found": int(getattr(detector, "found", 0))}, tensorboard=False)
        gt = seq.gt_R if seq.gt_R is not None else np.full((n, 3, 3), np.nan)
        m = M.headpose_metrics(r.R, tracked, gt, seq.segments)
        if m["frames_with_gt"] == 0:
            m["lost_ratio"] = M.lost_ratio(tracked)
        m["fps"] = n / r.wall_s if r.wall_s > 0 else float("nan")
        writer.write_metrics({f"{seq.name}/{k}": v for k, v in m.items()}, tensorboard=False)
        all_R.append(r.R); all_gt.append(gt); all_tr.append(tracked)  # noqa: E702
        all_lm.append(r.landmarks_2d); all_lmgt.append(sw.gt_landmarks); all_timings += r.timings  # noqa: E702
        all_segs += [Segment(s.start + offset, s.end + offset, s.label) for s in seq.segments]
        offset += n
        wall += r.wall_s
        log.info("%s: %s", seq.name, {k: round(v, 3) if isinstance(v, float) else v for k, v in m.items()})
    R, gt, tr = np.concatenate(all_R), np.concatenate(all_gt), np.concatenate(all_tr)
    out = M.headpose_metrics(R, tr, gt, all_segs)
    if out["frames_with_gt"] == 0:
        out["lost_ratio"] = M.lost_ratio(tr)
    out.update(base)
    out["detector"] = ",".join(sorted(set(detectors)))  # what initialised the tracker: dlib or the oracle
    out["fps"] = len(tr) / wall if wall > 0 else float("nan")
    for key in ("klt", "icp", "reconstruction", "detection"):
        out[f"{key}_ms"] = _median_ms(all_timings, key, tr)
    lm, lmgt = np.concatenate(all_lm), np.concatenate(all_lmgt)
    if np.isfinite(lmgt).any():
        out["landmark_error_px"], _ = M.landmark_error_px(lm, lmgt)
        out["landmark6_error_px"], _ = M.landmark_error_px(lm[:, IGT_IBUG], lmgt[:, IGT_IBUG])
    # figures: error CDF and per-pose-bin error / lost ratio
    err = M.euler_errors_deg(np.where(tr[:, None, None], R, np.nan), gt)
    mean_err = M.frame_mean_error_deg(err)
    if np.isfinite(mean_err).any():
        name = out["variant"]
        writer.save_figure(plot_error_cdf({name: mean_err}), "error_cdf.png", tag="headpose/error_cdf")
        bins = M.error_per_pose_bin(mean_err, M.pose_indicator_deg(gt), tr)
        writer.save_figure(plot_error_per_bin({name: bins}), "error_per_pose_bin.png", tag="headpose/error_per_bin")
        (out_dir / "pose_bins.json").write_text(json.dumps(bins, indent=1))
        for b in bins:
            out[f"bin_{int(b['lo_deg']):03d}_{int(b['hi_deg']):03d}_mean_error_deg"] = b["mean_error_deg"]
            out[f"bin_{int(b['lo_deg']):03d}_{int(b['hi_deg']):03d}_lost_ratio"] = b["lost_ratio"]
    return out


def evaluate_igt(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """§3.6.4: how good is a pose inferred from <= 6 annotated landmarks (IGT) against the ground truth?

    Annotations: projected ground-truth landmarks + N(0, ``task.annotation_noise_px``²) where the frames
    carry them (synthetic), else dlib's landmarks (BIWI / RGB-D folders). Model points: the person's own
    neutral landmarks where known (synthetic ``landmarks_3d_head.npy`` = "3DMM fitted beforehand"), else
    the SFM mean shape. Every ``task.every``-th frame with ground truth is used.
    """
    seqs = load_sequences(cfg.data, cfg.paths.shared_dir)
    rng = np.random.default_rng(int(cfg.seed))
    task = cfg.task
    noise = float(task.annotation_noise_px)
    every = max(int(task.every), 1)
    fm = load_face_model(str(cfg.paths.shared_dir), cache_dir=str(cfg.paths.cache_dir))
    mean_pts = fm.landmarks_68(fm.mean)[IGT_IBUG]
    dlib_det = None
    errs, poses, used, tried = [], [], 0, 0
    for seq in seqs:
        model_pts = mean_pts
        own = Path(getattr(seq.frames, "seq_dir", "")) / "landmarks_3d_head.npy"
        if own.is_file():
            model_pts = np.load(own)[IGT_IBUG]
        for i in range(0, len(seq), every):
            if seq.gt_R is None or not np.isfinite(seq.gt_R[i]).all():
                continue
            try:
                frame = seq.frames[i]
            except Exception:  # noqa: BLE001 — an unreadable frame is left out, as the tracker's loop does
                continue
            if str(frame.source).startswith("bad_frame"):
                continue
            if frame.landmarks_2d is not None:
                ann = np.asarray(frame.landmarks_2d)[IGT_IBUG] + rng.normal(0, noise, (len(IGT_IBUG), 2))
            else:
                if dlib_det is None:
                    dlib_det = DlibLandmarkDetector()
                lm = dlib_det.detect(frame)
                if lm is None:
                    continue
                ann = lm[IGT_IBUG]
            tried += int(np.isfinite(ann).all(1).sum() >= 3)
            res = igt_pose(ann, frame.depth, frame.K, model_pts, min_points=int(task.min_points),
                           max_rmse_mm=task.max_rmse_mm)
            if res is None:
                continue
            used += 1
            errs.append(M.euler_errors_deg(res.R, seq.gt_R[i])[0])
            poses.append(M.pose_indicator_deg(seq.gt_R[i])[0])
    if not errs:
        raise DataError(str(cfg.data.root), "no frame gave an IGT pose (no annotations with depth)")
    e = np.array(errs)
    me = e.mean(1)
    out = {"igt_yaw_error_deg": float(e[:, 0].mean()), "igt_pitch_error_deg": float(e[:, 1].mean()),
           "igt_roll_error_deg": float(e[:, 2].mean()), "igt_mean_error_deg": float(me.mean()),
           "igt_std_error_deg": float(me.std()), "igt_below5_ratio": float(np.mean(me < 5)),
           "igt_below10_ratio": float(np.mean(me < 10)), "igt_frames": used, "igt_rejected": tried - used,
           "mean_error_deg": float(me.mean())}
    bins = M.error_per_pose_bin(me, np.array(poses))
    if bins:
        writer.save_figure(plot_error_per_bin({"IGT": bins}), "igt_error_per_pose_bin.png", tag="igt/error_per_bin")
    return out
