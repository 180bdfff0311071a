"""Head-pose tracking metrics of thesis §3.6.3 (accuracy, robustness, significance).

Per frame the error of each of yaw, pitch and roll is the absolute wrapped difference of the angles of
:func:`nodgaze.geometry.rotation_matrix_to_euler` (estimate vs ground truth); the frame's *mean error*
is the mean of the three (the "mean" column of Tab. 3.2/3.3 is the mean of the yaw/pitch/roll columns).

- accuracy: yaw/pitch/roll/mean error and the std of the per-frame mean error, over frames that are
  tracked and have ground truth (as in the thesis, errors are reported on frames without failures);
  2D landmark error (pixels) of the model landmarks projected with the estimated pose (Tab. 3.4).
- ACC10: share of those frames whose L2 norm of the three angle errors is below 10° ([Meyer 2015]);
  ``acc10_all_frames``: the same share over *all* frames with ground truth, a lost frame counting as a
  miss, so that a tracker cannot raise its accuracy by dropping its hardest frames (``acc10`` and
  ``mean_error_deg`` leave lost frames out, as the thesis does).
- LR: share of frames with ground truth in which the tracker is in a failure state (``tracked`` False).
- O-LR: share of occlusion segments in which a tracking failure occurred — event based, as the thesis
  defines it (13 segments there: 15.4% = 2/13); the frame-based lost ratio inside occlusion segments is
  reported alongside as ``occlusion_lost_frame_ratio``.
- S-mean: mean error over tracked frames inside speaking segments.
- error per pose bin: pose indicator = max(|yaw|, |pitch|, |roll|) of the ground truth, bins of 10°,
  mean error and lost ratio per bin (Fig. 3.10b,d); error CDF (Fig. 3.10a,e).
- paired z-test between two methods on the frames both track (§3.6.3 "Significance Test").
- frame-to-frame error (ours): the angle between the estimated and the true rotation from one frame to
  the next, ``R_t^T R_{t+1}``, over consecutive tracked pairs — the relative motion the nod detector
  reads (eq. 4.4 with m = 1), insensitive to a constant offset of the head frame.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np
from scipy import stats

from nodgaze.geometry import relative_rotation_angle_deg, rotation_matrix_to_euler

__all__ = [
    "ZTestResult",
    "euler_errors_deg",
    "frame_mean_error_deg",
    "acc10",
    "lost_ratio",
    "occlusion_lost_ratio",
    "segment_mask",
    "pose_indicator_deg",
    "error_per_pose_bin",
    "error_cdf",
    "landmark_error_px",
    "translation_error_mm",
    "paired_z_test",
    "frame_to_frame_error_deg",
    "headpose_metrics",
]


class ZTestResult(NamedTuple):
    """Paired z-test of per-frame errors ``a - b``: mean difference, z statistic, two-sided p, frames."""

    mean_diff: float
    z: float
    p_value: float
    n: int


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return (a + 180.0) % 360.0 - 180.0


def euler_errors_deg(R_est, R_gt) -> np.ndarray:
    """Absolute yaw, pitch, roll errors ``(N, 3)`` in degrees (NaN where either rotation is NaN).

    Angles from :func:`nodgaze.geometry.rotation_matrix_to_euler`; differences wrapped to [-180, 180).
    """
    R_est = np.asarray(R_est, dtype=np.float64).reshape(-1, 3, 3)
    R_gt = np.asarray(R_gt, dtype=np.float64).reshape(-1, 3, 3)
    if R_est.shape != R_gt.shape:
        raise ValueError(f"R_est {R_est.shape} and R_gt {R_gt.shape} differ")
    ok = np.isfinite(R_est).all(axis=(1, 2)) & np.isfinite(R_gt).all(axis=(1, 2))
    out = np.full((len(R_est), 3), np.nan)
    if ok.any():
        e = np.degrees(rotation_matrix_to_euler(R_est[ok]))
        g = np.degrees(rotation_matrix_to_euler(R_gt[ok]))
        out[ok] = np.abs(_wrap_deg(e - g))
    return out


def frame_mean_error_deg(errors: np.ndarray) -> np.ndarray:
    """Per-frame mean of the yaw/pitch/roll errors ``(N, 3)`` -> ``(N,)``."""
    return np.asarray(errors, dtype=np.float64).mean(axis=1)


def acc10(errors: np.ndarray, threshold_deg: float = 10.0) -> float:
    """Share of frames whose L2 norm of the three angle errors is below ``threshold_deg`` (ACC10)."""
    e = np.asarray(errors, dtype=np.float64)
    e = e[np.isfinite(e).all(axis=1)]
    if len(e) == 0:
        return float("nan")
    return float(np.mean(np.linalg.norm(e, axis=1) < threshold_deg))


def lost_ratio(tracked: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Share of frames (within ``mask``) not tracked (LR)."""
    tracked = np.asarray(tracked, dtype=bool)
    if mask is not None:
        tracked = tracked[np.asarray(mask, dtype=bool)]
    return float(np.mean(~tracked)) if len(tracked) else float("nan")


def segment_mask(n_frames: int, segments: Sequence, label: str) -> np.ndarray:
    """Boolean ``(n_frames,)`` mask of frames inside segments with ``label`` (``start``/``end`` inclusive)."""
    m = np.zeros(n_frames, dtype=bool)
    for s in segments:
        if s.label == label:
            m[max(int(s.start), 0): min(int(s.end), n_frames - 1) + 1] = True
    return m


def occlusion_lost_ratio(tracked: np.ndarray, segments: Sequence, label: str = "occlusion") -> float:
    """O-LR: share of ``label`` segments containing at least one lost frame (event based, §3.6.3)."""
    tracked = np.asarray(tracked, dtype=bool)
    segs = [s for s in segments if s.label == label]
    if not segs:
        return float("nan")
    failed = [bool(np.any(~tracked[max(s.start, 0): s.end + 1])) for s in segs]
    return float(np.mean(failed))


def pose_indicator_deg(R_gt) -> np.ndarray:
    """Max of |yaw|, |pitch|, |roll| of the ground truth ``(N,)`` degrees (the pose axis of Fig. 3.10b)."""
    R_gt = np.asarray(R_gt, dtype=np.float64).reshape(-1, 3, 3)
    out = np.full(len(R_gt), np.nan)
    ok = np.isfinite(R_gt).all(axis=(1, 2))
    if ok.any():
        out[ok] = np.abs(np.degrees(rotation_matrix_to_euler(R_gt[ok]))).max(axis=1)
    return out


def error_per_pose_bin(mean_err: np.ndarray, pose_deg: np.ndarray, tracked: np.ndarray | None = None,
                       bin_deg: float = 10.0) -> list[dict]:
    """Mean error, frame count and lost ratio per ``bin_deg`` bin of the pose indicator (Fig. 3.10b,d).

    ``mean_err`` is NaN on lost frames; bins run from 0 to the largest pose seen.
    """
    mean_err = np.asarray(mean_err, dtype=np.float64)
    pose_deg = np.asarray(pose_deg, dtype=np.float64)
    tracked = np.isfinite(mean_err) if tracked is None else np.asarray(tracked, dtype=bool)
    ok = np.isfinite(pose_deg)
    if not ok.any():
        return []
    edges = np.arange(0.0, np.nanmax(pose_deg) + bin_deg, bin_deg)
    idx = np.clip(np.floor(pose_deg / bin_deg), 0, len(edges) - 1)
    rows = []
    for b in range(len(edges) - 1 if len(edges) > 1 else 1):
        sel = ok & (idx == b)
        if not sel.any():
            continue
        e = mean_err[sel & tracked & np.isfinite(mean_err)]
        rows.append({"lo_deg": float(edges[b]), "hi_deg": float(edges[b] + bin_deg), "frames": int(sel.sum()),
                     "mean_error_deg": float(e.mean()) if len(e) else float("nan"),
                     "lost_ratio": float(np.mean(~tracked[sel]))})
    return rows


def error_cdf(mean_err: np.ndarray, max_deg: float = 30.0, step: float = 0.25) -> tuple[np.ndarray, np.ndarray]:
    """Error CDF: thresholds ``(M,)`` and share of frames with error below each (NaN frames excluded)."""
    e = np.asarray(mean_err, dtype=np.float64)
    e = np.sort(e[np.isfinite(e)])
    x = np.arange(0.0, max_deg + step, step)
    y = np.searchsorted(e, x, side="right") / max(len(e), 1)
    return x, y


def landmark_error_px(pred, gt) -> tuple[float, np.ndarray]:
    """2D landmark error (§3.6.3, Tab. 3.4): mean distance in pixels over all finite pairs, and the
    per-landmark mean ``(L,)`` (NaN for a landmark never observed). ``pred, gt``: ``(N, L, 2)``."""
    pred = np.asarray(pred, dtype=np.float64)
    gt = np.asarray(gt, dtype=np.float64)
    d = np.linalg.norm(pred - gt, axis=-1)
    ok = np.isfinite(d)
    if not ok.any():
        return float("nan"), np.full(d.shape[-1], np.nan)
    with np.errstate(invalid="ignore"):
        per = np.where(ok.any(axis=0), np.nansum(np.where(ok, d, 0), axis=0) / np.maximum(ok.sum(axis=0), 1), np.nan)
    return float(d[ok].mean()), per


def translation_error_mm(R_est, t_est, t_gt, align_first: bool = False) -> np.ndarray:
    """Per-frame translation error ``(N,)`` mm.

    With ``align_first`` a fixed offset in the head frame, ``o = R_est^T (t_gt - t_est)`` at the first
    frame where both are finite, is added to the estimate first (``t_est + R_est @ o``): the protocol for
    ground truth whose head origin differs from the SFM origin (BIWI head centre, see
    :mod:`nodgaze.headpose.io.biwi`).
    """
    R_est = np.asarray(R_est, dtype=np.float64).reshape(-1, 3, 3)
    t_est = np.asarray(t_est, dtype=np.float64).reshape(-1, 3)
    t_gt = np.asarray(t_gt, dtype=np.float64).reshape(-1, 3)
    if align_first:
        ok = np.flatnonzero(np.isfinite(t_est).all(1) & np.isfinite(t_gt).all(1) & np.isfinite(R_est).all((1, 2)))
        if len(ok):
            i = ok[0]
            o = R_est[i].T @ (t_gt[i] - t_est[i])
            t_est = t_est + R_est @ o
    return np.linalg.norm(t_est - t_gt, axis=1)


def paired_z_test(err_a, err_b) -> ZTestResult:
    """Paired z-test of two methods' per-frame errors on the frames where both are finite (§3.6.3).

    ``z = mean(a - b) / (std(a - b) / sqrt(n))``, two-sided p from the normal distribution (the thesis
    uses it for its large sample counts). Negative z: ``a`` has the lower error.
    """
    a = np.asarray(err_a, dtype=np.float64).ravel()
    b = np.asarray(err_b, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired test needs equal lengths, got {a.shape} and {b.shape}")
    ok = np.isfinite(a) & np.isfinite(b)
    d = a[ok] - b[ok]
    n = int(len(d))
    if n < 2:
        return ZTestResult(float("nan"), float("nan"), float("nan"), n)
    sd = float(d.std(ddof=1))
    md = float(d.mean())
    if sd == 0.0:
        return ZTestResult(md, 0.0 if md == 0 else float(np.sign(md) * np.inf), 1.0 if md == 0 else 0.0, n)
    z = md / (sd / np.sqrt(n))
    return ZTestResult(md, float(z), float(2.0 * stats.norm.sf(abs(z))), n)


def frame_to_frame_error_deg(R_est, tracked, R_gt) -> np.ndarray:
    """``(N - 1,)`` angle (degrees) between the estimated and the true rotation from frame i to i + 1
    (``R_i^T R_{i+1}``), NaN where either frame is lost or has no ground truth."""
    R_est = np.asarray(R_est, dtype=np.float64).reshape(-1, 3, 3)
    R_gt = np.asarray(R_gt, dtype=np.float64).reshape(-1, 3, 3)
    ok = np.asarray(tracked, dtype=bool).reshape(-1) & np.isfinite(R_est).all(axis=(1, 2)) \
        & np.isfinite(R_gt).all(axis=(1, 2))
    out = np.full(max(len(ok) - 1, 0), np.nan)
    i = np.flatnonzero(ok[1:] & ok[:-1])
    if len(i):
        rel_e = np.einsum("nji,njk->nik", R_est[i], R_est[i + 1])
        rel_g = np.einsum("nji,njk->nik", R_gt[i], R_gt[i + 1])
        out[i] = relative_rotation_angle_deg(rel_e, rel_g)
    return out


def headpose_metrics(R_est, tracked, R_gt, segments: Sequence = (), n_frames: int | None = None) -> dict:
    """All scalar metrics of §3.6.3 for one or more concatenated sequences.

    ``R_est (N, 3, 3)`` (NaN when lost), ``tracked (N,)``, ``R_gt (N, 3, 3)`` (NaN rows = no GT), ``segments``
    with frame indices into the same N frames. Returns a flat dict (``*_deg`` in degrees, ratios in
    [0, 1]); frames without ground truth are left out of every figure.
    """
    R_est = np.asarray(R_est, dtype=np.float64).reshape(-1, 3, 3)
    R_gt = np.asarray(R_gt, dtype=np.float64).reshape(-1, 3, 3)
    tracked = np.asarray(tracked, dtype=bool).reshape(-1)
    n = len(tracked)
    has_gt = np.isfinite(R_gt).all(axis=(1, 2))
    err = euler_errors_deg(np.where(tracked[:, None, None], R_est, np.nan), R_gt)
    ok = np.isfinite(err).all(axis=1)
    mean_err = frame_mean_error_deg(err)
    geo = np.full(n, np.nan)
    if ok.any():
        geo[ok] = relative_rotation_angle_deg(R_est[ok], R_gt[ok])
    f2f = frame_to_frame_error_deg(R_est, tracked, R_gt)
    occ = segment_mask(n, segments, "occlusion")
    spk = segment_mask(n, segments, "speaking")
    nan = float("nan")

    def m(x):
        x = x[np.isfinite(x)]
        return float(x.mean()) if len(x) else nan

    return {
        "mean_error_deg": m(mean_err),
        "std_error_deg": float(np.nanstd(mean_err)) if ok.any() else nan,
        "yaw_error_deg": m(err[:, 0]),
        "pitch_error_deg": m(err[:, 1]),
        "roll_error_deg": m(err[:, 2]),
        "median_error_deg": float(np.nanmedian(mean_err)) if ok.any() else nan,
        "geodesic_error_deg": m(geo),
        "acc10": acc10(err[ok]) if ok.any() else nan,
        "acc10_all_frames": float(np.sum(np.linalg.norm(err[ok], axis=1) < 10.0) / has_gt.sum()) if has_gt.any() else nan,
        "frame_to_frame_error_deg": m(f2f),
        "lost_ratio": lost_ratio(tracked, has_gt),
        "occlusion_lost_ratio": occlusion_lost_ratio(tracked, segments),
        "occlusion_lost_frame_ratio": lost_ratio(tracked, occ & has_gt) if (occ & has_gt).any() else nan,
        "speaking_mean_error_deg": m(mean_err[spk]),
        "frames": int(n),
        "frames_with_gt": int(has_gt.sum()),
        "frames_evaluated": int(ok.sum()),
    }
