"""Hydra tasks of HeadFusion (thesis §3.6-§3.7): track sequences, write poses, meshes, videos, metrics.

``python evaluate.py experiment=headfusion_synthetic`` | ``headfusion_biwi`` | ``headfusion_rgbd``
(task :func:`headfusion`) and ``experiment=igt_synthetic`` style runs of :func:`igt_task`. Data sources
(``cfg.data.source``): ``synthetic`` (the embedded generator, :mod:`nodgaze.synth.rgbd`, cached under
``data.root``), ``biwi`` (:mod:`nodgaze.headpose.io.biwi`), ``rgbd_folder``
(:mod:`nodgaze.headpose.io.rgbd_folder`).

Per sequence the run folder gets ``<seq>.pose.csv`` (SPEC §8; written every ``task.flush_every`` frames
so a failure keeps what was done), ``<seq>.errors.csv`` (per-frame errors, for the paired z-tests of
:func:`compare_runs`), ``<seq>_reconstruction.ply`` (the reconstruction **r**, §3.5.2) and
``<seq>_3dmm.ply`` (the fitted 3DMM **m**), and ``<seq>_overlay.mp4`` (the fitted 3DMM projected with the
estimated pose). ``metrics.json`` holds the §3.6.3 metrics over all frames (and per sequence, prefixed
``<seq>/``), the per-frame median timings of §3.7.4 and the variant; plots: error CDF (Fig. 3.10a) and
error / lost ratio per 10° pose bin (Fig. 3.10b,d).

BIWI is evaluated on rotation only (the head-frame alignment protocol of :mod:`nodgaze.headpose.io.biwi`).
"""

from __future__ import annotations

import csv
import json
import logging
import time
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.results import ResultsWriter
from nodgaze.headpose import metrics as M
from nodgaze.headpose.types import FrameResult, RGBDSequence, Segment

log = logging.getLogger(__name__)

__all__ = ["load_sequences", "headfusion", "igt_task", "compare_runs", "compare_plots", "track_sequence"]


# ------------------------------------------------------------------------------------------ data
def _get(cfg, key, default=None):
    v = OmegaConf.select(cfg, key, default=default) if isinstance(cfg, DictConfig) else cfg.get(key, default)
    return default if v is None else v


def _sequence_dirs(root: Path, marker: str, names) -> list[Path]:
    if not root.is_dir():
        raise DataError(root, "data root not found")
    if (root / marker).is_file():
        dirs = [root]
    else:
        dirs = sorted(p for p in root.iterdir() if p.is_dir() and (p / marker).is_file())
    if names:
        want = [str(n) for n in names]
        dirs = [d for d in dirs if d.name in want]
        missing = sorted(set(want) - {d.name for d in dirs})
        if missing:
            raise DataError(root, f"sequence(s) not found: {', '.join(missing)}")
    if not dirs:
        raise DataError(root, f"no sequence folders (a folder with {marker}) here")
    return dirs


def load_sequences(cfg: DictConfig) -> list[RGBDSequence]:
    """The sequences of ``cfg.data`` (module docstring); ``data.max_frames`` trims each."""
    source = str(_get(cfg, "data.source", ""))
    root = Path(str(_get(cfg, "data.root", "")))
    max_frames = _get(cfg, "data.max_frames")
    names = _get(cfg, "data.sequences")
    if source == "synthetic":
        from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder
        from nodgaze.synth.rgbd import RGBDSynthConfig, ensure_synthetic_sequences

        fields = RGBDSynthConfig.__dataclass_fields__
        kw = {k: (tuple(v) if isinstance(v, (list, tuple)) or OmegaConf.is_list(v) else v)
              for k, v in cfg.data.items() if k in fields}
        scfg = RGBDSynthConfig(**kw)
        dirs = ensure_synthetic_sequences(root, str(cfg.paths.shared_dir), scfg)
        if names:
            dirs = [d for d in dirs if d.name in [str(n) for n in names]]
        return [read_rgbd_folder(d, max_frames=max_frames) for d in dirs]
    if source == "biwi":
        from nodgaze.headpose.io.biwi import read_biwi_sequence

        return [read_biwi_sequence(d, max_frames=max_frames) for d in _sequence_dirs(root, "depth.cal", names)]
    if source == "rgbd_folder":
        from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder

        return [read_rgbd_folder(d, max_frames=max_frames) for d in _sequence_dirs(root, "intrinsics.yaml", names)]
    raise ConfigError("data.source", f"must be synthetic, biwi or rgbd_folder, got {source!r}")


# ------------------------------------------------------------------------------------------ outputs
def _write_errors_csv(path: Path, frames, tracked, err, status, pose_deg) -> None:
    """Per-frame errors; ``pose_deg`` = the GT pose indicator max(|yaw|, |pitch|, |roll|) of Fig. 3.10b."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "tracked", "yaw_err_deg", "pitch_err_deg", "roll_err_deg", "mean_err_deg", "pose_deg",
                    "status"])
        for f, tr, e, p, s in zip(frames, tracked, err, pose_deg, status):
            w.writerow([int(f), int(tr)] + [f"{x:.4f}" if np.isfinite(x) else "nan" for x in (*e, np.mean(e), p)]
                       + [s])


def _write_ply(path: Path, vertices: np.ndarray, triangles: np.ndarray) -> bool:
    if len(vertices) == 0 or len(triangles) == 0:
        return False
    import open3d as o3d

    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(vertices, np.float64)),
                                     o3d.utility.Vector3iVector(np.asarray(triangles, np.int32)))
    mesh.compute_vertex_normals()
    return bool(o3d.io.write_triangle_mesh(str(path), mesh))


class _Overlay:
    """``<seq>_overlay.mp4``: the fitted 3DMM's vertices (green) and landmarks (red) projected with the
    estimated pose, ground-truth landmarks (blue) when known, tracking status in the corner."""

    def __init__(self, path: Path, fps: float, every: int = 1):
        self.path, self.fps, self.every, self.writer = path, fps, max(int(every), 1), None

    def add(self, frame, result: FrameResult, vertices: np.ndarray | None) -> None:
        import cv2

        if frame.index % self.every:
            return
        img = np.ascontiguousarray(frame.rgb[:, :, ::-1]).copy()
        H, W = img.shape[:2]
        if self.writer is None:
            self.writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (W, H))
        K = np.asarray(frame.K, np.float64)
        if result.tracked and vertices is not None:
            P = vertices[::7] @ result.R_cam_head.T + result.t_cam_head
            P = P[P[:, 2] > 1]
            uv = np.rint(P[:, :2] / P[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]).astype(int)
            ok = (uv[:, 0] >= 0) & (uv[:, 0] < W) & (uv[:, 1] >= 0) & (uv[:, 1] < H)
            img[uv[ok, 1], uv[ok, 0]] = (0, 255, 0)
        for pts, col in ((frame.landmarks_2d, (255, 128, 0)), (result.landmarks_2d if result.tracked else None, (0, 0, 255))):
            if pts is None:
                continue
            for u, v in np.asarray(pts):
                if np.isfinite(u) and np.isfinite(v):
                    cv2.circle(img, (int(round(u)), int(round(v))), 2, col, -1)
        cv2.putText(img, f"{frame.index} {result.status[:40]}", (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (255, 255, 255) if result.tracked else (0, 0, 255), 1)
        self.writer.write(img)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()


def _frame_or_bad(seq: RGBDSequence, i: int):
    try:
        return seq.frames[i], ""
    except Exception as e:  # a lazily read frame may fail in ways the reader did not foresee
        return None, f"bad_frame: {type(e).__name__}: {e}"


# ------------------------------------------------------------------------------------------ tracking
def track_sequence(seq: RGBDSequence, tracker, out_dir: Path, writer: ResultsWriter | None = None,
                   flush_every: int = 25, video: bool = True, video_every: int = 1) -> dict:
    """Run ``tracker`` over ``seq`` frame by frame (``tracker.process``), writing ``<seq>.pose.csv`` every
    ``flush_every`` frames and at the end, the errors CSV, meshes and the overlay video. Returns arrays:
    ``R, t, tracked, status, timings (list of dicts), landmarks_2d (N, 68, 2), gt_landmarks, wall_s``."""
    from nodgaze.core.pose_csv import write_pose_csv

    n = len(seq)
    R = np.full((n, 3, 3), np.nan)
    t = np.full((n, 3), np.nan)
    tracked = np.zeros(n, bool)
    status = [""] * n
    timings: list[dict] = [{} for _ in range(n)]
    lm_est = np.full((n, 68, 2), np.nan)
    lm_gt = np.full((n, 68, 2), np.nan)
    gt_R = seq.gt_R if seq.gt_R is not None else np.full((n, 3, 3), np.nan)
    overlay = _Overlay(out_dir / f"{seq.name}_overlay.mp4", seq.fps, video_every) if video else None
    pose_path = out_dir / f"{seq.name}.pose.csv"
    frames_idx = np.arange(n)
    times = frames_idx / seq.fps

    def flush(upto: int) -> None:
        write_pose_csv(pose_path, frame=frames_idx[:upto], time_s=times[:upto], tracked=tracked[:upto],
                       R=R[:upto], t=t[:upto])

    wall = 0.0
    done = 0
    try:
        for i in range(n):
            frame, problem = _frame_or_bad(seq, i)
            t0 = time.perf_counter()
            if frame is None:
                res = FrameResult(index=i, time_s=times[i], tracked=False, R_cam_head=np.full((3, 3), np.nan),
                                  t_cam_head=np.full(3, np.nan), status=problem)
                tracker.tracking = False
            else:
                res = tracker.process(frame)
            wall += time.perf_counter() - t0
            if frame is not None and str(frame.source).startswith("bad_frame"):
                res.status = frame.source
            tracked[i] = bool(res.tracked) and np.isfinite(res.R_cam_head).all() and np.isfinite(res.t_cam_head).all()
            if tracked[i]:
                R[i], t[i] = res.R_cam_head, res.t_cam_head
                if res.landmarks_2d is not None:
                    lm_est[i] = res.landmarks_2d
            status[i] = res.status
            timings[i] = dict(res.timings_ms or {})
            if frame is not None and frame.landmarks_2d is not None:
                lm_gt[i] = frame.landmarks_2d
            if writer is not None and tracked[i] and np.isfinite(gt_R[i]).all():
                e = M.euler_errors_deg(R[i], gt_R[i])[0]
                writer.add_scalar(f"{seq.name}/error_deg", float(e.mean()), i)
            if overlay is not None and frame is not None:
                overlay.add(frame, res, getattr(tracker, "vertices", None) if tracked[i] else None)
            done = i + 1
            if flush_every and done % flush_every == 0:
                flush(done)
    except BaseException:
        flush(done)  # keep the poses of the frames done so far, then let the error through
        raise
    finally:
        if overlay is not None:
            overlay.close()
    flush(n)
    err = M.euler_errors_deg(np.where(tracked[:, None, None], R, np.nan), gt_R)
    _write_errors_csv(out_dir / f"{seq.name}.errors.csv", frames_idx, tracked, err, status, M.pose_indicator_deg(gt_R))
    if hasattr(tracker, "wait_for_fitting"):
        tracker.wait_for_fitting()
    rv, rf = tracker.mesh()
    _write_ply(out_dir / f"{seq.name}_reconstruction.ply", rv, rf)
    fm = getattr(tracker, "fm", None)
    if fm is not None and getattr(tracker, "vertices", None) is not None:
        _write_ply(out_dir / f"{seq.name}_3dmm.ply", tracker.vertices, fm.triangles)
    return dict(R=R, t=t, tracked=tracked, status=status, timings=timings, landmarks_2d=lm_est,
                gt_landmarks=lm_gt, wall_s=wall, errors=err)


def _median_ms(timings: list[dict], key: str, tracked: np.ndarray) -> float:
    v = [d[key] for d, tr in zip(timings, tracked) if key in d and tr]
    return float(np.median(v)) if v else float("nan")


def _build_detector(cfg, seq: RGBDSequence):
    """The configured detector; ``task.detector: auto`` = oracle landmarks (with noise) where the frames
    carry ground-truth landmarks (synthetic), else None (the tracker's configured dlib detector)."""
    from nodgaze.headpose.init import OracleLandmarkDetector

    choice = str(_get(cfg, "task.detector", "auto"))
    if choice == "auto":
        has_lm = getattr(seq.frames, "landmarks", None) is not None
        choice = "oracle" if has_lm else "config"
    if choice == "oracle":
        return OracleLandmarkDetector(float(_get(cfg, "task.oracle_noise_px", 2.0)),
                                      np.random.default_rng(int(_get(cfg, "seed", 0))))
    if choice in ("config", "dlib"):
        if choice == "dlib":
            from nodgaze.headpose.init import DlibLandmarkDetector

            return DlibLandmarkDetector(upsample=int(_get(cfg, "headpose.dlib_upsample", 1)))
        return None
    raise ConfigError("task.detector", f"must be auto, oracle, dlib or config, got {choice!r}")


def headfusion(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Track every sequence of ``cfg.data`` with HeadFusion (``cfg.headpose``) and evaluate (§3.6.3)."""
    from nodgaze.headpose.igt import IGT_IBUG
    from nodgaze.headpose.tracker import build_tracker

    out_dir = writer.run_dir
    seqs = load_sequences(cfg)
    hp = OmegaConf.to_container(cfg.headpose, resolve=True) if "headpose" in cfg else {}
    base = {"variant": str(hp.get("variant", "headfusion")), "eta": float(hp.get("eta", 1.5)),
            "sequences": ",".join(s.name for s in seqs), "data_source": str(_get(cfg, "data.source", ""))}
    writer.write_metrics(base, tensorboard=False)
    all_R, all_gt, all_tr, all_segs, all_lm, all_lmgt, all_timings = [], [], [], [], [], [], []
    offset, wall, per_seq = 0, 0.0, {}
    for seq in seqs:
        tracker = build_tracker(hp, str(cfg.paths.shared_dir), detector=_build_detector(cfg, seq),
                                cache_dir=str(cfg.paths.cache_dir))
        try:
            r = track_sequence(seq, tracker, out_dir, writer, flush_every=int(_get(cfg, "task.flush_every", 25)),
                               video=bool(_get(cfg, "task.video", True)),
                               video_every=int(_get(cfg, "task.video_every", 1)))
        finally:
            tracker.close()
        n = len(seq)
        gt = seq.gt_R if seq.gt_R is not None else np.full((n, 3, 3), np.nan)
        m = M.headpose_metrics(r["R"], r["tracked"], gt, seq.segments)
        if m["frames_with_gt"] == 0:
            m["lost_ratio"] = M.lost_ratio(r["tracked"])
        m["fps"] = n / r["wall_s"] if r["wall_s"] > 0 else float("nan")
        per_seq[seq.name] = m
        writer.write_metrics({f"{seq.name}/{k}": v for k, v in m.items()}, tensorboard=False)
        all_R.append(r["R"]); all_gt.append(gt); all_tr.append(r["tracked"])  # noqa: E702
        all_lm.append(r["landmarks_2d"]); all_lmgt.append(r["gt_landmarks"]); all_timings += r["timings"]  # noqa: E702
        all_segs += [Segment(s.start + offset, s.end + offset, s.label) for s in seq.segments]
        offset += n
        wall += r["wall_s"]
        log.info("%s: %s", seq.name, {k: round(v, 3) if isinstance(v, float) else v for k, v in m.items()})
    R, gt, tr = np.concatenate(all_R), np.concatenate(all_gt), np.concatenate(all_tr)
    out = M.headpose_metrics(R, tr, gt, all_segs)
    if out["frames_with_gt"] == 0:
        out["lost_ratio"] = M.lost_ratio(tr)
    out.update(base)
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
        writer.save_figure(M.plot_error_cdf({name: mean_err}), "error_cdf.png", tag="headpose/error_cdf")
        bins = M.error_per_pose_bin(mean_err, M.pose_indicator_deg(gt), tr)
        writer.save_figure(M.plot_error_per_bin({name: bins}), "error_per_pose_bin.png", tag="headpose/error_per_bin")
        (out_dir / "pose_bins.json").write_text(json.dumps(bins, indent=1))
        for b in bins:
            out[f"bin_{int(b['lo_deg']):03d}_{int(b['hi_deg']):03d}_mean_error_deg"] = b["mean_error_deg"]
            out[f"bin_{int(b['lo_deg']):03d}_{int(b['hi_deg']):03d}_lost_ratio"] = b["lost_ratio"]
    return out


# ------------------------------------------------------------------------------------------ IGT
def igt_task(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """§3.6.4: how good is a pose inferred from <= 6 annotated landmarks (IGT) against the ground truth?

    Annotations: projected ground-truth landmarks + N(0, ``task.annotation_noise_px``²) where the frames
    carry them (synthetic), else dlib's landmarks (BIWI / RGB-D folders). Model points: the person's own
    neutral landmarks where known (synthetic ``landmarks_3d_head.npy`` = "3DMM fitted beforehand"), else
    the SFM mean shape. Every ``task.every``-th frame with ground truth is used.
    """
    from nodgaze.headpose.facemodel import load_face_model
    from nodgaze.headpose.igt import IGT_IBUG, igt_pose

    seqs = load_sequences(cfg)
    rng = np.random.default_rng(int(_get(cfg, "seed", 0)))
    noise = float(_get(cfg, "task.annotation_noise_px", 1.5))
    every = max(int(_get(cfg, "task.every", 5)), 1)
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
            frame, problem = _frame_or_bad(seq, i)
            if frame is None or str(frame.source).startswith("bad_frame"):
                continue
            if frame.landmarks_2d is not None:
                ann = np.asarray(frame.landmarks_2d)[IGT_IBUG] + rng.normal(0, noise, (len(IGT_IBUG), 2))
            else:
                if dlib_det is None:
                    from nodgaze.headpose.init import DlibLandmarkDetector

                    dlib_det = DlibLandmarkDetector()
                lm = dlib_det.detect(frame)
                if lm is None:
                    continue
                ann = lm[IGT_IBUG]
            tried += int(np.isfinite(ann).all(1).sum() >= 3)
            res = igt_pose(ann, frame.depth, frame.K, model_pts, min_points=int(_get(cfg, "task.min_points", 3)),
                           max_rmse_mm=_get(cfg, "task.max_rmse_mm", 10.0))
            if res is None:
                continue
            used += 1
            errs.append(M.euler_errors_deg(res.R, seq.gt_R[i])[0])
            poses.append(M.pose_indicator_deg(seq.gt_R[i])[0])
    if not errs:
        raise DataError(str(_get(cfg, "data.root", "")), "no frame gave an IGT pose (no annotations with depth)")
    e = np.array(errs)
    me = e.mean(1)
    out = {"igt_yaw_error_deg": float(e[:, 0].mean()), "igt_pitch_error_deg": float(e[:, 1].mean()),
           "igt_roll_error_deg": float(e[:, 2].mean()), "igt_mean_error_deg": float(me.mean()),
           "igt_std_error_deg": float(me.std()), "igt_below5_ratio": float(np.mean(me < 5)),
           "igt_below10_ratio": float(np.mean(me < 10)), "igt_frames": used, "igt_rejected": tried - used,
           "mean_error_deg": float(me.mean())}
    bins = M.error_per_pose_bin(me, np.array(poses))
    if bins:
        writer.save_figure(M.plot_error_per_bin({"IGT": bins}), "igt_error_per_pose_bin.png", tag="igt/error_per_bin")
    return out


# ------------------------------------------------------------------------------------------ comparisons
def _read_errors(run_dir: Path, column: str = "mean_err_deg") -> dict:
    """``{(sequence, frame): value}`` of one column of a run's ``*.errors.csv`` files."""
    out = {}
    for p in sorted(run_dir.glob("*.errors.csv")):
        seq = p.name[: -len(".errors.csv")]
        with open(p) as fh:
            for row in csv.DictReader(fh):
                if column in row:
                    out[(seq, int(row["frame"]))] = float(row[column])
    return out


def compare_plots(run_dirs: list[Path], out_dir: Path, label_key: str = "variant") -> list[Path]:
    """Fig. 3.10a,b,d across runs: error CDF and mean error / lost ratio per 10° pose bin, one curve per
    run, written as ``out_dir/compare_error_cdf.png`` and ``compare_error_per_pose_bin.png``."""
    curves, bins = {}, {}
    for d in run_dirs:
        mp = Path(d) / "metrics.json"
        if not mp.is_file():
            continue
        m = json.loads(mp.read_text())
        label = f"eta={m.get('eta')}" if label_key == "eta" else str(m.get(label_key, Path(d).name))
        err, pose, tr = _read_errors(Path(d)), _read_errors(Path(d), "pose_deg"), _read_errors(Path(d), "tracked")
        if not err:
            continue
        keys = sorted(err)
        e = np.array([err[k] for k in keys])
        curves[label] = e
        if pose:
            bins[label] = M.error_per_pose_bin(e, np.array([pose.get(k, np.nan) for k in keys]),
                                               np.array([tr.get(k, 0.0) > 0 for k in keys]))
    out = []
    if curves:
        import matplotlib.pyplot as plt

        for name, fig in (("compare_error_cdf.png", M.plot_error_cdf(curves)),
                          ("compare_error_per_pose_bin.png", M.plot_error_per_bin(bins) if bins else None)):
            if fig is None:
                continue
            fig.savefig(out_dir / name, dpi=120, bbox_inches="tight")
            plt.close(fig)
            out.append(out_dir / name)
    return out


def compare_runs(run_dirs: list[Path], reference: str = "headfusion", label_key: str = "variant") -> str:
    """A Tab. 3.2/3.3-style markdown table of HeadFusion runs (one per variant or eta) with the paired
    z-test (§3.6.3) of each run's per-frame mean errors against the ``reference`` run on the frames both
    track: † = significantly different from the reference with p < 0.01."""
    rows = []
    for d in run_dirs:
        mp = Path(d) / "metrics.json"
        if not mp.is_file():
            continue
        m = json.loads(mp.read_text())
        if "mean_error_deg" not in m:
            continue
        label = m.get(label_key, Path(d).name)
        if label_key == "eta":
            label = f"eta={label}"
        rows.append((str(label), m, _read_errors(Path(d))))
    if not rows:
        raise DataError(str(run_dirs[0]) if run_dirs else ".", "no HeadFusion run with metrics.json found")
    ref = next((r for r in rows if r[0] == reference or r[0] == f"eta={reference}"), rows[-1])
    lines = ["| approach | yaw | pitch | roll | mean (std) | S-mean | ACC10 | LR | O-LR | landmarks px (6) | z vs "
             + ref[0] + " | fps |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]

    def f(x, fmt="{:.2f}"):
        return "n/a" if x is None or (isinstance(x, float) and not np.isfinite(x)) else fmt.format(x)

    for label, m, errs in rows:
        mark, zs = "", "—"
        if label != ref[0]:
            keys = sorted(set(errs) & set(ref[2]))
            zt = M.paired_z_test([errs[k] for k in keys], [ref[2][k] for k in keys])
            if np.isfinite(zt.p_value):
                mark = "†" if zt.p_value < 0.01 else ""
                zs = f"{zt.z:+.1f} (p={zt.p_value:.2g}, n={zt.n})"
        lines.append(f"| {label} | {f(m.get('yaw_error_deg'))} | {f(m.get('pitch_error_deg'))} | "
                     f"{f(m.get('roll_error_deg'))} | {f(m.get('mean_error_deg'))} ({f(m.get('std_error_deg'), '{:.1f}')}){mark} | "
                     f"{f(m.get('speaking_mean_error_deg'))} | {f(m.get('acc10'), '{:.1%}')} | "
                     f"{f(m.get('lost_ratio'), '{:.1%}')} | {f(m.get('occlusion_lost_ratio'), '{:.1%}')} | "
                     f"{f(m.get('landmark6_error_px'))} | {zs} | "
                     f"{f(m.get('fps'), '{:.1f}')} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m nodgaze.headpose.tasks compare <sweep_dir> [--reference headfusion] [--by variant|eta]``:
    print (and write ``<sweep_dir>/headfusion_table.md``) the comparison table of a multirun, and the
    CDF / per-pose-bin comparison figures."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m nodgaze.headpose.tasks")
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("compare", help="Tab. 3.2/3.5-style table with paired z-tests of a multirun folder")
    c.add_argument("sweep_dir")
    c.add_argument("--reference", default="headfusion")
    c.add_argument("--by", default="variant", choices=["variant", "eta"])
    a = ap.parse_args(argv)
    sweep = Path(a.sweep_dir)
    dirs = sorted((p for p in sweep.iterdir() if p.is_dir() and (p / "metrics.json").is_file()),
                  key=lambda p: (len(p.name), p.name))
    table = compare_runs(dirs, a.reference, a.by)
    (sweep / "headfusion_table.md").write_text(table + "\n")
    print(table)
    for p in compare_plots(dirs, sweep, a.by):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
