"""Measure the conversation generator's tracker-noise model from a tracker run against ground truth.

docs/nod.md asks for "tracker noise" in the synthetic conversations; thesis §4.6.1 attributes the lower
results at m = 1 to "potential tracker instability", so the noise that matters is the tracker's
frame-to-frame behaviour at the time scales the nod features see. This module fits the parameters of
:class:`~nodgaze.synth.motion.conversation.TrackerNoise` from pose CSVs (formats: docs/ARCHITECTURE.md) of a tracker (here
HeadFusion, docs/headfusion_tracker.md) and of the ground truth of the same frames. It reads files only through
:mod:`nodgaze.posedata.pose_csv`; it does not import the tracker.

Error signals (per frame where both are tracked):

- rotation: ``e_R = log(R_gt^T R_tr)`` (rotation vector, head axes, degrees) — the same right-multiplied
  error the generator applies (``R_tr = R_gt Exp(rv)``);
- translation: ``e_t = t_tr - t_gt`` (camera axes, mm) — the generator adds its translation noise in
  camera coordinates.

Model (the generator's): ``e_k = w_k + s_k`` per axis, ``w`` white Gaussian (std ``sigma_w``, the
jitter), ``s`` a Gaussian random walk (step std ``sigma_d``, the drift), plus any constant bias.

Estimator: the **structure function (variogram)** ``gamma(L) = E[(e_{k+L} - e_k)^2] = 2 sigma_w^2 +
L sigma_d^2``, computed from all frame pairs at lag ``L`` inside one uninterrupted valid stretch,
pooled over sequences, for ``L = 1..max_lag`` (default 30 frames: the detector looks at ``R_{t-m}^T R_t``
with m <= 7 inside 31-frame windows, eq. 4.4-4.9, so these are the lags whose noise it sees), then a
non-negative least-squares line: intercept / 2 = ``sigma_w^2``, slope = ``sigma_d^2``. Why this one:

- it is the standard way to separate white noise from a random walk (the Allan-variance / variogram
  family used for gyro and tracker noise), and at ``L = 1`` it reduces to the familiar "std of first
  differences / sqrt 2" jitter estimate (which alone would fold the drift step into the jitter);
- differences are blind to a constant bias (a head-model origin offset, a fixed angular bias), which
  the nod features never see either (they are relative transforms, §4.3.2);
- with a pose-dependent or slowly varying tracker bias (real trackers, §3.6), the line over lags 1-30
  assigns that error to the drift term at the strength the features would feel it.

Both are fitted per axis and pooled isotropically (``sigma^2`` = mean of the three axes), as
``TrackerNoise`` is isotropic; the per-axis values are reported too.

Correlated jitter (AR(1)): HeadFusion's error is not white — its structure function nearly doubles from
lag 1 to lag 3 (docs/nod.md). A second model, ``w`` a stationary AR(1) process ``w_k = a w_{k-1} + u_k``
(std ``sigma_w``, lag-one correlation ``a``) plus the random walk, has ``gamma(L) = 2 sigma_w^2 (1 - a^L)
+ L sigma_d^2`` (:func:`fit_ar_variogram`: a grid over ``a`` in [0, 0.98], NNLS for the two variances at
each ``a``, least squares over lags 1..max_lag); ``a = 0`` is the white model. The generator draws this
jitter when ``TrackerNoise.rot_jitter_ar`` / ``trans_jitter_ar`` are set (preset ``headfusion_ar``).
Spectrum: the power of the rotation error's first differences in the bands 0-1, 1-2, 2-4, 4-8 Hz and
above (Welch, :func:`band_spectrum`), the share in 1-4 Hz being the part that looks like a nod to the
features (thesis Fig. 4.13: pitch weights at 1-4 Hz).

Gross failures: frames whose geodesic rotation error exceeds ``gross_deg`` (10°, the ACC10 bound of
§3.6.3) are a different phenomenon (a wrong pose, e.g. HeadFusion at back views, docs/headpose.md), not
jitter: they are excluded from the jitter/drift fit (they split the valid stretches) and reported
separately (count, share, stretches).

Pose range (optional ``max_pose_deg``): the tracker's noise grows with the head pose (HeadFusion on
the synthetic benchmark: about 0.2° below 60°, more at profile and back views, §3.6.3 per-bin errors), so
the fit can be restricted to frames whose ground-truth pose, max(|yaw|, |pitch|, |roll|) as in the
per-bin metrics, lies in the range the target data cover (the generator's conversations: 99 % of frames
below 53°, all below 71°, hence 60° for the ``headfusion`` preset). Frames outside the range split the
valid stretches like gross failures; gross failures and losses are still counted on all frames.

Tracking loss: stretches of ``tracked = 0`` in the tracker's output; rate = stretches per minute of
input, lengths = their frame counts. The generator draws a Poisson number of stretches with uniform
lengths in ``lost_frames``, so the fitted ``lost_frames`` is the observed (min, max); with no observed
stretch the rate is 0, a 95 % Poisson upper bound is reported, and ``lost_frames`` is left at the given
default (it is unused at rate 0).

CLI::

    python -m nodgaze.synth.motion.noise_fit --tracked outputs/headfusion_synthetic/runs/check \
        --truth data/cache/rgbd_synthetic/<hash> [--out outputs/noise_fit/headfusion_synthetic.json]

``--tracked`` / ``--truth`` take folders or ``*.pose.csv`` files (several allowed); tracked sequences are
paired with the truth file of the same name (``<seq>.pose.csv``; truth folders are searched recursively,
as the RGB-D cache holds ``<seq>/<seq>.pose.csv``).
"""

from __future__ import annotations

import argparse
import json
import sys
from datetime import datetime, timezone
from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np
from scipy.optimize import nnls
from scipy.signal import welch
from scipy.stats import chi2

from nodgaze.core.errors import DataError
from nodgaze.posedata.pose_csv import PoseSequence, read_pose_csv
from nodgaze.core.provenance import git_commit
from nodgaze.geometry import rotation_matrix_to_euler, rotation_matrix_to_rodrigues
from nodgaze.synth.motion.conversation import TrackerNoise
from nodgaze.synth.motion.noise_presets import NOISE_PRESETS

__all__ = ["NoiseFit", "fit_tracker_noise", "error_signals", "variogram", "fit_variogram", "fit_ar_variogram",
           "band_spectrum", "pair_files", "main"]

ASSUMED_LOST_FRAMES = tuple(NOISE_PRESETS["assumed"]["lost_frames"])


class NoiseFit(NamedTuple):
    """Result of :func:`fit_tracker_noise`: the fitted ``noise`` and the numbers behind it."""

    noise: TrackerNoise
    rot_jitter_deg_axis: tuple       # head x, y, z
    rot_drift_deg_axis: tuple
    trans_jitter_mm_axis: tuple      # camera x, y, z
    trans_drift_mm_axis: tuple
    rot_first_diff_jitter_deg: float  # std of first differences / sqrt 2, pooled (no drift separation)
    trans_first_diff_jitter_mm: float
    rot_variogram_deg2: list         # pooled over axes, lag 1..max_lag
    trans_variogram_mm2: list
    max_lag: int
    n_sequences: int
    n_frames: int
    n_valid_frames: int              # tracked, with truth, not gross
    duration_min: float
    fps: float
    n_lost_stretches: int
    lost_lengths: list
    lost_per_min_upper95: float
    gross_deg: float
    n_gross_frames: int
    gross_stretches: list            # [name, first frame, last frame, max error deg]
    max_pose_deg: float | None       # frames with a larger ground-truth pose left out of the jitter fit
    n_out_of_range_frames: int
    per_sequence: dict               # name -> jitter/drift/gross/lost of that sequence alone
    ar_noise: dict = {}              # AR(1) jitter + random walk fit (fit_ar_variogram), rotation and translation
    rot_diff_band_power: dict = {}   # share of the rotation error's first-difference power per band (band_spectrum)

    def to_dict(self) -> dict:
        d = self._asdict()
        nz = self.noise
        d["noise"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in nz.__dict__.items()}
        for k, v in d.items():
            if isinstance(v, tuple):
                d[k] = list(v)
        return d


def _check(seq: PoseSequence, what: str) -> None:
    tr = seq.tracked
    bad = ~(np.isfinite(seq.R[tr]).all(axis=(1, 2)) & np.isfinite(seq.t[tr]).all(axis=1))
    if bad.any():
        raise DataError(seq.name or what, f"{what}: NaN/inf pose in a tracked frame",
                        row=int(seq.frame[tr][np.argmax(bad)]))
    if not np.isfinite(seq.time_s).all():
        raise DataError(seq.name or what, f"{what}: non-finite time_s")


def error_signals(tracked: PoseSequence, truth: PoseSequence) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-frame rotation error ``log(R_gt^T R_tr)`` in degrees ``(N, 3)``, translation error
    ``t_tr - t_gt`` in mm ``(N, 3)`` and ``both (N,)`` (both tracked); NaN where not ``both``.

    Raises :class:`DataError` when the frame numbers differ or a tracked row holds NaN/inf."""
    name = tracked.name or truth.name or "<sequence>"
    if len(tracked) != len(truth) or not np.array_equal(tracked.frame, truth.frame):
        raise DataError(name, f"tracked has {len(tracked)} frames ({tracked.frame[:1].tolist()}..), "
                              f"truth {len(truth)} ({truth.frame[:1].tolist()}..): frames must match")
    _check(tracked, "tracked")
    _check(truth, "truth")
    both = tracked.tracked & truth.tracked
    e_r = np.full((len(tracked), 3), np.nan)
    e_t = np.full((len(tracked), 3), np.nan)
    if both.any():
        E = np.swapaxes(truth.R[both], -1, -2) @ tracked.R[both]
        e_r[both] = np.degrees(rotation_matrix_to_rodrigues(E))
        e_t[both] = tracked.t[both] - truth.t[both]
    return e_r, e_t, both


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open ``[start, end)`` runs of True."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(d[::2].tolist(), d[1::2].tolist()))


def variogram(signals: Sequence[np.ndarray], valid: Sequence[np.ndarray],
              max_lag: int) -> tuple[np.ndarray, np.ndarray]:
    """Pooled structure function per axis: ``(max_lag, 3)`` mean squared lag-L differences over pairs
    inside uninterrupted valid runs, and ``(max_lag,)`` pair counts."""
    ss = np.zeros((max_lag, 3))
    cnt = np.zeros(max_lag)
    for x, ok in zip(signals, valid):
        for a, b in _runs(ok):
            seg = x[a:b]
            for L in range(1, min(max_lag, b - a - 1) + 1):
                d = seg[L:] - seg[:-L]
                ss[L - 1] += (d ** 2).sum(axis=0)
                cnt[L - 1] += len(d)
    with np.errstate(invalid="ignore", divide="ignore"):
        return ss / cnt[:, None], cnt


def fit_variogram(gamma: np.ndarray, counts: np.ndarray) -> tuple[float, float]:
    """Non-negative least-squares fit ``gamma(L) = 2 sigma_w^2 + L sigma_d^2`` over the lags with pairs;
    returns ``(sigma_w, sigma_d)``."""
    lags = np.arange(1, len(gamma) + 1, dtype=np.float64)
    ok = (counts > 0) & np.isfinite(gamma)
    if not ok.any():
        return float("nan"), float("nan")
    if ok.sum() == 1:  # one lag: no slope to fit
        return float(np.sqrt(gamma[ok][0] / 2.0)), 0.0
    A = np.stack([np.full(ok.sum(), 2.0), lags[ok]], axis=1)
    (w2, d2), _ = nnls(A, gamma[ok])
    return float(np.sqrt(w2)), float(np.sqrt(d2))


def fit_ar_variogram(gamma: np.ndarray, counts: np.ndarray) -> tuple[float, float, float, float]:
    """Least-squares fit of ``gamma(L) = 2 sigma_w^2 (1 - a^L) + L sigma_d^2`` (AR(1) jitter + random walk;
    module docstring): grid over ``a`` in [0, 0.98], NNLS for ``(sigma_w^2, sigma_d^2)``. Returns
    ``(sigma_w, a, sigma_d, rms relative residual)``."""
    lags = np.arange(1, len(gamma) + 1, dtype=np.float64)
    ok = (counts > 0) & np.isfinite(gamma)
    if ok.sum() < 3:
        w, d = fit_variogram(gamma, counts)
        return w, 0.0, d, float("nan")
    g = gamma[ok]
    best = None
    for a in np.arange(0.0, 0.985, 0.01):
        A = np.stack([2.0 * (1.0 - a ** lags[ok]), lags[ok]], axis=1)
        (w2, d2), res = nnls(A, g)
        if best is None or res < best[0]:
            best = (res, w2, a, d2)
    _, w2, a, d2 = best
    model = 2 * w2 * (1 - a ** lags[ok]) + lags[ok] * d2
    rel = float(np.sqrt(np.mean(((model - g) / g) ** 2)))
    return float(np.sqrt(w2)), float(round(a, 2)), float(np.sqrt(d2)), rel


BANDS_HZ = ((0.0, 1.0), (1.0, 2.0), (2.0, 4.0), (4.0, 8.0), (8.0, np.inf))


def band_spectrum(signals: Sequence[np.ndarray], valid: Sequence[np.ndarray], fps: float,
                  nperseg: int = 64) -> dict:
    """Share of the power of the first differences of ``signals`` (pooled over axes and uninterrupted
    valid runs of at least ``nperseg`` frames; Welch) in each band of :data:`BANDS_HZ`."""
    total = None
    for x, ok in zip(signals, valid):
        for a, b in _runs(ok):
            if b - a < nperseg + 1:
                continue
            d = np.diff(x[a:b], axis=0)
            f, p = welch(d, fs=fps, nperseg=nperseg, axis=0)
            p = p.sum(axis=1) * (b - a)
            total = p if total is None else total + p
    if total is None:
        return {}
    out = {}
    for lo, hi in BANDS_HZ:
        m = (f >= lo) & (f < hi)
        out[f"{lo:g}-{hi:g}Hz"] = round(float(total[m].sum() / total.sum()), 4)
    return out


def _poisson_upper95(k: int, exposure: float) -> float:
    return float(chi2.ppf(0.975, 2 * (k + 1)) / 2.0 / exposure) if exposure > 0 else float("inf")


def _fit_core(pairs, gross_deg: float, max_lag: int, max_pose_deg: float | None = None):
    rots, trans, valids, both_all = [], [], [], []
    gross_stretches, n_gross, n_out = [], 0, 0
    lost_lengths = []
    for tr, gt in pairs:
        e_r, e_t, both = error_signals(tr, gt)
        ang = np.linalg.norm(e_r, axis=1)
        gross = both & (ang > gross_deg)
        n_gross += int(gross.sum())
        for a, b in _runs(gross):
            gross_stretches.append([tr.name, int(tr.frame[a]), int(tr.frame[b - 1]), round(float(ang[a:b].max()), 3)])
        lost_lengths += [b - a for a, b in _runs(~tr.tracked)]
        rots.append(e_r)
        trans.append(e_t)
        valid = both & ~gross
        if max_pose_deg is not None:
            pose = np.full(len(gt), np.inf)
            pose[both] = np.abs(np.degrees(rotation_matrix_to_euler(gt.R[both]))).max(axis=1)
            n_out += int((valid & (pose > max_pose_deg)).sum())
            valid &= pose <= max_pose_deg
        valids.append(valid)
        both_all.append(both)
    g_r, cnt = variogram(rots, valids, max_lag)
    g_t, _ = variogram(trans, valids, max_lag)
    rw = [fit_variogram(g_r[:, a], cnt) for a in range(3)]
    tw = [fit_variogram(g_t[:, a], cnt) for a in range(3)]
    pooled_r = fit_variogram(g_r.mean(axis=1), cnt)
    pooled_t = fit_variogram(g_t.mean(axis=1), cnt)
    ar_r = fit_ar_variogram(g_r.mean(axis=1), cnt)
    ar_t = fit_ar_variogram(g_t.mean(axis=1), cnt)
    fps = float(np.median([tr.fps for tr, _ in pairs]))
    spec = band_spectrum(rots, valids, fps)
    return dict(rw=rw, tw=tw, pooled_r=pooled_r, pooled_t=pooled_t, g_r=g_r, g_t=g_t, cnt=cnt,
                ar_r=ar_r, ar_t=ar_t, spec=spec,
                n_gross=n_gross, n_out=n_out, gross_stretches=gross_stretches, lost_lengths=lost_lengths,
                n_valid=int(sum(v.sum() for v in valids)), n_both=int(sum(b.sum() for b in both_all)))


def _white_residual(gamma, counts) -> float:
    w, d = fit_variogram(gamma, counts)
    ok = (counts > 0) & np.isfinite(gamma)
    lags = np.arange(1, len(gamma) + 1)[ok]
    model = 2 * w ** 2 + lags * d ** 2
    return float(np.sqrt(np.mean(((model - gamma[ok]) / gamma[ok]) ** 2)))


def _r(x, nd=4):
    return [round(float(v), nd) for v in x] if np.ndim(x) else round(float(x), nd)


def fit_tracker_noise(tracked: list[PoseSequence], truth: list[PoseSequence], *, gross_deg: float = 10.0,
                      max_lag: int = 30, max_pose_deg: float | None = None,
                      lost_frames_default: tuple = ASSUMED_LOST_FRAMES) -> NoiseFit:
    """Fit :class:`TrackerNoise` from tracker poses and the ground truth of the same frames (estimators
    and their rationale in the module docstring; thesis §4.6.1, docs/nod.md).

    ``tracked[i]`` and ``truth[i]`` must hold the same frame numbers. Raises :class:`DataError` on
    mismatched lists or frames, NaN/inf in a tracked row, or when no two consecutive frames are valid."""
    if len(tracked) != len(truth) or not tracked:
        raise DataError("<inputs>", f"need as many truth as tracked sequences (>= 1), got {len(tracked)} "
                                    f"tracked and {len(truth)} truth")
    if max_lag < 1:
        raise DataError("<inputs>", f"max_lag must be >= 1, got {max_lag}")
    pairs = list(zip(tracked, truth))
    core = _fit_core(pairs, gross_deg, max_lag, max_pose_deg)
    if not core["cnt"][0] > 0:
        raise DataError(tracked[0].name or "<inputs>", "no two consecutive valid frames (tracked, with "
                                                       "truth, error below gross_deg, pose within "
                                                       "max_pose_deg): nothing to fit")
    fps = float(np.median([s.fps for s in tracked]))
    n_frames = int(sum(len(s) for s in tracked))
    minutes = n_frames / fps / 60.0
    lost = core["lost_lengths"]
    lost_frames = (int(min(lost)), int(max(lost))) if lost else tuple(int(v) for v in lost_frames_default)
    noise = TrackerNoise(rot_jitter_deg=round(core["pooled_r"][0], 4), trans_jitter_mm=round(core["pooled_t"][0], 4),
                         rot_drift_deg=round(core["pooled_r"][1], 5), trans_drift_mm=round(core["pooled_t"][1], 5),
                         lost_per_min=round(len(lost) / minutes, 4), lost_frames=lost_frames)

    per_seq = {}
    for tr, gt in pairs:
        c = _fit_core([(tr, gt)], gross_deg, max_lag, max_pose_deg)
        ok = c["cnt"][0] > 0
        nan2 = (float("nan"), float("nan"))
        pr, pt = (c["pooled_r"], c["pooled_t"]) if ok else (nan2, nan2)
        per_seq[tr.name or f"seq{len(per_seq)}"] = {
            "rot_jitter_deg": _r(pr[0]), "rot_drift_deg": _r(pr[1], 5),
            "trans_jitter_mm": _r(pt[0]), "trans_drift_mm": _r(pt[1], 5),
            "rot_first_diff_jitter_deg": _r(np.sqrt(c["g_r"][0].mean() / 2)) if ok else float("nan"),
            "frames": len(tr), "valid_frames": c["n_valid"], "gross_frames": c["n_gross"],
            "out_of_range_frames": c["n_out"],
            "lost_stretches": len(c["lost_lengths"]),
        }
    return NoiseFit(
        noise=noise,
        rot_jitter_deg_axis=tuple(_r(w) for w, _ in core["rw"]),
        rot_drift_deg_axis=tuple(_r(d, 5) for _, d in core["rw"]),
        trans_jitter_mm_axis=tuple(_r(w) for w, _ in core["tw"]),
        trans_drift_mm_axis=tuple(_r(d, 5) for _, d in core["tw"]),
        rot_first_diff_jitter_deg=_r(np.sqrt(core["g_r"][0].mean() / 2)),
        trans_first_diff_jitter_mm=_r(np.sqrt(core["g_t"][0].mean() / 2)),
        rot_variogram_deg2=_r(core["g_r"].mean(axis=1), 6), trans_variogram_mm2=_r(core["g_t"].mean(axis=1), 6),
        max_lag=max_lag, n_sequences=len(pairs), n_frames=n_frames, n_valid_frames=core["n_valid"],
        duration_min=_r(minutes), fps=_r(fps, 3), n_lost_stretches=len(lost), lost_lengths=[int(v) for v in lost],
        lost_per_min_upper95=_r(_poisson_upper95(len(lost), minutes), 3), gross_deg=float(gross_deg),
        n_gross_frames=core["n_gross"], gross_stretches=core["gross_stretches"],
        max_pose_deg=None if max_pose_deg is None else float(max_pose_deg), n_out_of_range_frames=core["n_out"],
        per_sequence=per_seq,
        ar_noise={"rot_jitter_deg": _r(core["ar_r"][0]), "rot_jitter_ar": core["ar_r"][1],
                  "rot_drift_deg": _r(core["ar_r"][2], 5), "rot_rel_residual": _r(core["ar_r"][3], 3),
                  "trans_jitter_mm": _r(core["ar_t"][0]), "trans_jitter_ar": core["ar_t"][1],
                  "trans_drift_mm": _r(core["ar_t"][2], 5), "trans_rel_residual": _r(core["ar_t"][3], 3),
                  "white_rot_rel_residual": _r(_white_residual(core["g_r"].mean(axis=1), core["cnt"]), 3),
                  "white_trans_rel_residual": _r(_white_residual(core["g_t"].mean(axis=1), core["cnt"]), 3)},
        rot_diff_band_power=core["spec"])


def _pose_files(paths: Sequence[str], recursive: bool) -> dict[str, Path]:
    out: dict[str, Path] = {}
    for p in map(Path, paths):
        if p.is_dir():
            files = sorted(p.rglob("*.pose.csv") if recursive else p.glob("*.pose.csv"))
        elif p.is_file():
            files = [p]
        else:
            raise DataError(p, "no such file or folder")
        for f in files:
            name = f.name[:-len(".pose.csv")] if f.name.endswith(".pose.csv") else f.stem
            if name in out and out[name] != f:
                raise DataError(f, f"two pose files named {name!r} ({out[name]}); pass the files explicitly")
            out[name] = f
    if not out:
        raise DataError(", ".join(map(str, paths)), "no *.pose.csv found")
    return out


def pair_files(tracked_paths: Sequence[str], truth_paths: Sequence[str]) -> list[tuple[str, Path, Path]]:
    """``(name, tracked file, truth file)`` pairs: tracked folders are read flat, truth folders
    recursively; each tracked sequence needs a truth file of the same name (else :class:`DataError`)."""
    tr = _pose_files(tracked_paths, recursive=False)
    gt = _pose_files(truth_paths, recursive=True)
    if len(tr) == 1 and len(gt) == 1 and set(tr) != set(gt):  # two explicit files: pair them
        (n, a), (_, b) = next(iter(tr.items())), next(iter(gt.items()))
        return [(n, a, b)]
    missing = sorted(set(tr) - set(gt))
    if missing:
        raise DataError(", ".join(map(str, truth_paths)), f"no truth pose CSV for {missing}")
    return [(n, tr[n], gt[n]) for n in sorted(tr)]


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: fit, print a summary and write the JSON (module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m nodgaze.synth.motion.noise_fit",
                                 description="Fit the conversation generator's tracker-noise model "
                                             "from tracker pose CSVs against ground-truth pose CSVs.")
    ap.add_argument("--tracked", nargs="+", required=True, help="tracker run folder(s) or *.pose.csv file(s)")
    ap.add_argument("--truth", nargs="+", required=True, help="ground-truth folder(s) (searched recursively) or files")
    ap.add_argument("--out", default="outputs/noise_fit/noise_fit.json", help="JSON to write")
    ap.add_argument("--gross-deg", type=float, default=10.0, help="gross-failure threshold (geodesic error, deg)")
    ap.add_argument("--max-lag", type=int, default=30, help="largest lag of the variogram fit (frames)")
    ap.add_argument("--max-pose-deg", type=float, default=None,
                    help="fit only frames whose ground-truth max(|yaw|,|pitch|,|roll|) is at most this")
    a = ap.parse_args(argv)
    try:
        pairs = pair_files(a.tracked, a.truth)
        tracked = [read_pose_csv(t) for _, t, _ in pairs]
        truth = [read_pose_csv(g) for _, _, g in pairs]
        for (n, _, _), s, g in zip(pairs, tracked, truth):
            s.name = g.name = n
        fit = fit_tracker_noise(tracked, truth, gross_deg=a.gross_deg, max_lag=a.max_lag,
                                max_pose_deg=a.max_pose_deg)
    except DataError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    d = fit.to_dict()
    d["provenance"] = {
        "command": "python -m nodgaze.synth.motion.noise_fit " + " ".join(sys.argv[1:] if argv is None else argv),
        "date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "git_commit": git_commit()[:7],  # the short form the presets file records
        "tracked_files": [str(t) for _, t, _ in pairs],
        "truth_files": [str(g) for _, _, g in pairs],
    }
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(d, indent=1, default=str) + "\n")
    nz = fit.noise
    print(f"{fit.n_sequences} sequences, {fit.n_frames} frames ({fit.duration_min:.2f} min), "
          f"{fit.n_valid_frames} valid, {fit.n_gross_frames} gross (> {fit.gross_deg:g}°) in "
          f"{len(fit.gross_stretches)} stretch(es) {fit.gross_stretches}, {fit.n_out_of_range_frames} beyond "
          f"max_pose_deg = {fit.max_pose_deg}, {fit.n_lost_stretches} lost stretch(es)")
    print(f"rotation:    jitter {nz.rot_jitter_deg:.4f}° (axes {fit.rot_jitter_deg_axis}), drift "
          f"{nz.rot_drift_deg:.5f}°/frame (axes {fit.rot_drift_deg_axis}); first-diff jitter "
          f"{fit.rot_first_diff_jitter_deg:.4f}°")
    print(f"translation: jitter {nz.trans_jitter_mm:.4f} mm (axes {fit.trans_jitter_mm_axis}), drift "
          f"{nz.trans_drift_mm:.5f} mm/frame (axes {fit.trans_drift_mm_axis}); first-diff jitter "
          f"{fit.trans_first_diff_jitter_mm:.4f} mm")
    print(f"AR(1) jitter + drift: {fit.ar_noise}")
    print(f"rotation error first-difference power by band: {fit.rot_diff_band_power}")
    print(f"lost: {nz.lost_per_min:.4f} per min (95% upper bound {fit.lost_per_min_upper95:.3f}), lengths "
          f"{fit.lost_lengths or '-'}; lost_frames = {nz.lost_frames}")
    for n, v in fit.per_sequence.items():
        print(f"  {n}: {v}")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
