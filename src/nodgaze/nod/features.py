"""Nod features from head-pose sequences (thesis §4.3-§4.4), vectorised over frames.

Per frame ``t`` with frame gap ``m`` and a window of ``2ΔT + 1`` frames (31 by default, §4.5.3):

- relative head transform ``R_{t-m,t} = R_{t-m}^T R_t``, ``T_{t-m,t} = R_{t-m}^T (T_t - T_{t-m})``
  (eq. 4.4), expressed in the head frame at ``t - m``, hence independent of the camera viewpoint;
- its Euler angles (roll α, pitch β, yaw γ) with the project's decomposition
  (:func:`nodgaze.geometry.rotation_matrix_to_euler` applied to ``FRONTAL_R @ R_rel``, i.e.
  ``R_rel = Ry(-γ) Rx(-β) Rz(α)``, positive pitch = face turning up);
- Gaussian-windowed DFT magnitudes of the three angle series, positive half (bins ``0..ΔT``),
  concatenated α, β, γ (eq. 4.5-4.9);
- distance of the rotation axis of the relative transform to the face origin (eq. 4.10-4.11) and its
  max and mean over the window (the axis features);
- the Baseline of §4.5.5: the same DFT features of camera-frame Euler angle differences
  ``e_t - e_{t-m}`` (yaw, pitch, roll of ``R_t`` relative to the frontal pose).

The Gaussian's σ is not given in the thesis; we use ``σ = ΔT / 2`` by default (``sigma`` parameter).

Gaze (optional, ``gaze=True``; the thesis's future work §7.2, ours): a listener who nods keeps looking at
the speaker — the eyes counter-rotate and the gaze direction in the (static) camera frame stays put while
the head pitches — whereas a look-down at one's notes moves the gaze down further than the head. Four
columns per frame over the same window (:func:`gaze_stability`): the standard deviation of gaze pitch and
yaw, the range of gaze pitch, and the slope of gaze pitch on head pitch (``cov / (var + 1 deg^2)``: ~0 for a
nod, ~1 / head-gaze ratio > 1 for a look-down). Frames without a gaze estimate are linearly interpolated
between the estimates around them.

Untracked frames: runs of at most ``max_gap`` untracked frames between tracked ones are bridged for
the features by spherical-linear interpolation of R and linear interpolation of t; a window that touches
a longer untracked stretch (or the sequence ends) has no features (NaN row, ``valid = False``), so such
stretches never produce detections.

Causal (online) mode puts the window at ``[t - 2ΔT, t]`` (only past frames) and uses a half-Gaussian
whose peak is on the newest frame; it makes no decision on untracked (bridged) frames, whose
interpolation uses the next tracked frame.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.spatial.transform import Rotation, Slerp
from sklearn.base import BaseEstimator, TransformerMixin

from nodgaze.geometry import FRONTAL_R, rotation_matrix_to_euler, vector_to_pitchyaw

__all__ = [
    "FEATURE_SETS",
    "ANGLE_NAMES",
    "bridge_gaps",
    "relative_transform",
    "relative_euler",
    "camera_euler_differences",
    "gaussian_window",
    "windowed_dft_magnitudes",
    "axis_distance",
    "window_max_mean",
    "FeatureBank",
    "sequence_fps",
    "resample_grid",
    "resample_pose",
    "feature_bank",
    "feature_columns",
    "PoseFeatures",
    "FeatureSelector",
    "GAZE_FEATURE_NAMES",
    "gaze_stability",
]

FEATURE_SETS = ("baseline", "relrot", "relrot_axisdist")
ANGLE_NAMES = ("roll", "pitch", "yaw")  # order of eq. 4.9: A (α roll), B (β pitch), Γ (γ yaw)
GAZE_FEATURE_NAMES = ("gaze_pitch_std", "gaze_yaw_std", "gaze_pitch_range", "gaze_head_pitch_slope")


def bridge_gaps(R: np.ndarray, t: np.ndarray, tracked: np.ndarray, max_gap: int = 3):
    """Interpolate untracked runs of at most ``max_gap`` frames between tracked frames.

    ``R (N, 3, 3)``, ``t (N, 3)``, ``tracked (N,)`` -> ``(R, t, usable (N,) bool)``: rows that are
    neither tracked nor bridged are NaN and not usable. Rotations by SLERP (scipy), translations linearly.
    """
    tracked = np.asarray(tracked, dtype=bool)
    n = len(tracked)
    R = np.array(R, dtype=np.float64, copy=True)
    t = np.array(t, dtype=np.float64, copy=True)
    usable = tracked.copy()
    if tracked.all() or not tracked.any():
        R[~usable], t[~usable] = np.nan, np.nan
        return R, t, usable
    # Run-length of untracked stretches that have tracked frames on both sides.
    idx = np.arange(n)
    prev_tr = np.maximum.accumulate(np.where(tracked, idx, -1))
    next_tr = np.minimum.accumulate(np.where(tracked, idx, n)[::-1])[::-1]
    gap_len = next_tr - prev_tr - 1
    bridge = (~tracked) & (prev_tr >= 0) & (next_tr < n) & (gap_len <= max_gap)
    if bridge.any():
        ti = idx[tracked].astype(np.float64)
        slerp = Slerp(ti, Rotation.from_matrix(R[tracked]))
        bi = idx[bridge].astype(np.float64)
        R[bridge] = slerp(bi).as_matrix()
        for k in range(3):
            t[bridge, k] = np.interp(bi, ti, t[tracked, k])
        usable |= bridge
    R[~usable], t[~usable] = np.nan, np.nan
    return R, t, usable


def relative_transform(R: np.ndarray, t: np.ndarray, m: int):
    """Relative head transform with gap ``m`` (thesis §4.3.2, eq. 4.4).

    ``R (N, 3, 3)``, ``t (N, 3)`` -> ``R_rel (N, 3, 3)``, ``T_rel (N, 3)`` with
    ``R_rel[k] = R[k-m]^T R[k]``, ``T_rel[k] = R[k-m]^T (t[k] - t[k-m])`` for ``k >= m``; the first ``m``
    rows are NaN.
    """
    if m < 1:
        raise ValueError(f"m must be >= 1, got {m}")
    n = len(R)
    R_rel = np.full((n, 3, 3), np.nan)
    T_rel = np.full((n, 3), np.nan)
    if n > m:
        Rp = np.swapaxes(R[:-m], -1, -2)
        R_rel[m:] = Rp @ R[m:]
        T_rel[m:] = (Rp @ (t[m:] - t[:-m])[..., None])[..., 0]
    return R_rel, T_rel


def relative_euler(R_rel: np.ndarray) -> np.ndarray:
    """Euler angles (roll α, pitch β, yaw γ) radians ``(N, 3)`` of head-frame relative rotations (§4.4.1)."""
    ypr = rotation_matrix_to_euler(FRONTAL_R @ R_rel)  # FRONTAL_R @ FRONTAL_R = I: angles of R_rel itself
    return ypr[..., [2, 1, 0]]


def camera_euler_differences(R: np.ndarray, m: int) -> np.ndarray:
    """Baseline signal (§4.5.5): camera-frame (roll, pitch, yaw) differences ``e_t - e_{t-m}``, ``(N, 3)``.

    Angles wrapped to (-π, π]; the first ``m`` rows are NaN.
    """
    ypr = rotation_matrix_to_euler(R)[..., [2, 1, 0]]
    out = np.full_like(ypr, np.nan)
    if len(R) > m:
        d = ypr[m:] - ypr[:-m]
        out[m:] = (d + np.pi) % (2 * np.pi) - np.pi
    return out


def gaussian_window(half_window: int = 15, sigma: float | None = None, causal: bool = False) -> np.ndarray:
    """Gaussian window ``W_{2ΔT+1}`` (thesis eq. 4.6), ``G(n) = exp(-(n/σ)^2 / 2)``, ``n = -ΔT..ΔT``.

    ``causal``: the same length but ``n = -2ΔT..0`` (peak on the newest frame), for the online detector.
    """
    sigma = half_window / 2.0 if sigma is None else float(sigma)
    n = np.arange(-half_window, half_window + 1, dtype=np.float64)
    if causal:
        n = n - half_window
    return np.exp(-0.5 * (n / sigma) ** 2)


_DFT_CACHE: dict = {}


def _dft_matrix(half_window: int, sigma: float | None, causal: bool) -> np.ndarray:
    """``(L, 2 (ΔT+1))`` real matrix: ``x @ M = [Re, Im]`` of ``DFT(x · W)`` at bins ``0..ΔT`` (eq. 4.7)."""
    key = (half_window, sigma, causal)
    if key not in _DFT_CACHE:
        L = 2 * half_window + 1
        n = np.arange(L)[:, None]
        k = np.arange(half_window + 1)[None, :]
        w = gaussian_window(half_window, sigma, causal)[:, None]
        ang = 2 * np.pi * n * k / L
        _DFT_CACHE[key] = np.concatenate([w * np.cos(ang), -w * np.sin(ang)], axis=1)
    return _DFT_CACHE[key]


def windowed_dft_magnitudes(signal: np.ndarray, half_window: int = 15, sigma: float | None = None,
                            causal: bool = False) -> np.ndarray:
    """``|DFT(s_{t-ΔT:t+ΔT} · W)|``, positive half, per channel (thesis eq. 4.7-4.9).

    ``signal (N, C)`` -> ``(N, C, ΔT + 1)``; rows whose window leaves the sequence or holds a NaN are NaN.
    Causal: window ``[t - 2ΔT, t]``.
    """
    s = np.asarray(signal, dtype=np.float64)
    n, c = s.shape
    L = 2 * half_window + 1
    out = np.full((n, c, half_window + 1), np.nan)
    if n < L:
        return out
    win = sliding_window_view(s, L, axis=0)  # (n - L + 1, C, L), no copy
    # DFT of the windowed samples as one real matrix product with the window folded in: identical to
    # |rfft(win * W)| (to ~1e-12) and several times faster than an FFT of prime length 31 per window.
    M = _dft_matrix(half_window, sigma, causal)
    # one contiguous copy makes it a single GEMM instead of one small product per window
    re_im = (np.ascontiguousarray(win).reshape(-1, L) @ M).reshape(win.shape[0], c, -1)
    k = half_window + 1
    mag = np.hypot(re_im[..., :k], re_im[..., k:])
    start = L - 1 if causal else half_window
    out[start:start + len(mag)] = mag
    return out


def axis_distance(R_rel: np.ndarray, T_rel: np.ndarray, eps: float = 1e-4, d_max: float = 1000.0,
                  tol: float = 1e-12) -> np.ndarray:
    """Distance (mm) of the rotation axis of ``(R, T)`` to the face origin (thesis §4.4.2, eq. 4.10-4.11).

    A point ``P*`` of the axis solves ``((I - R) + εI) X = T`` (ε stabilises the singular system); the
    direction ``u`` is the unit eigenvector of eigenvalue 1 of ``R``; ``d = |OP*| sin δ = |P* × u|``.
    Cases: ``R = I, T = 0`` -> 0; ``R = I, T ≠ 0`` -> ``d_max`` (the "large value"); otherwise the
    distance, clipped to ``d_max``. ``R (N, 3, 3)``, ``T (N, 3)`` -> ``(N,)``; NaN rows stay NaN.
    """
    R = np.asarray(R_rel, dtype=np.float64)
    T = np.asarray(T_rel, dtype=np.float64)
    shape = R.shape[:-2]
    R = R.reshape(-1, 3, 3)
    T = T.reshape(-1, 3)
    finite = np.isfinite(R).all(axis=(1, 2)) & np.isfinite(T).all(axis=1)
    d = np.full(len(R), np.nan)
    eye = np.eye(3)
    Rf, Tf = R[finite], T[finite]
    is_identity = np.abs(Rf - eye).max(axis=(1, 2)) <= tol
    t_zero = np.linalg.norm(Tf, axis=1) <= tol
    df = np.empty(len(Rf))
    df[is_identity & t_zero] = 0.0
    df[is_identity & ~t_zero] = d_max
    gen = ~is_identity
    if gen.any():
        Rg, Tg = Rf[gen], Tf[gen]
        P = np.linalg.solve((eye - Rg) + eps * eye, Tg[..., None])[..., 0]
        # Eigenvector of eigenvalue 1 = axis of the skew part; near 180° (skew part ~ 0) fall back on
        # the symmetric part's eigenvector of eigenvalue 1.
        w = np.stack([Rg[:, 2, 1] - Rg[:, 1, 2], Rg[:, 0, 2] - Rg[:, 2, 0], Rg[:, 1, 0] - Rg[:, 0, 1]], axis=1)
        wn = np.linalg.norm(w, axis=1)
        u = np.empty_like(w)
        ok = wn > 1e-9
        u[ok] = w[ok] / wn[ok, None]
        if (~ok).any():
            vals, vecs = np.linalg.eigh(0.5 * (Rg[~ok] + np.swapaxes(Rg[~ok], -1, -2)))
            u[~ok] = vecs[np.arange((~ok).sum()), :, np.argmin(np.abs(vals - 1.0), axis=1)]
        df[gen] = np.minimum(np.linalg.norm(np.cross(P, u), axis=1), d_max)
    d[finite] = df
    return d.reshape(shape)


def window_max_mean(x: np.ndarray, half_window: int = 15, causal: bool = False) -> np.ndarray:
    """Max and mean of ``x (N,)`` over each frame's window (axis features, §4.4.2) -> ``(N, 2)``."""
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    L = 2 * half_window + 1
    out = np.full((n, 2), np.nan)
    if n < L:
        return out
    win = sliding_window_view(x, L)
    start = L - 1 if causal else half_window
    out[start:start + len(win), 0] = win.max(axis=1)
    out[start:start + len(win), 1] = win.mean(axis=1)
    return out


def _pitch_yaw_deg(v: np.ndarray) -> np.ndarray:
    """``(N, 3)`` directions -> ``(N, 2)`` pitch / yaw degrees (docs/conventions.md); NaN rows stay NaN."""
    out = np.full((len(v), 2), np.nan)
    ok = np.isfinite(v).all(axis=1) & (np.linalg.norm(np.nan_to_num(v), axis=1) > 1e-9)
    if ok.any():
        out[ok] = np.degrees(vector_to_pitchyaw(v[ok]))
    return out


def gaze_stability(gaze: np.ndarray, R: np.ndarray, half_window: int = 15, causal: bool = False) -> np.ndarray:
    """Gaze-stability features (module docstring) -> ``(N, 4)`` in the order of :data:`GAZE_FEATURE_NAMES`.

    ``gaze (N, 3)`` camera-frame gaze directions (NaN where unknown: interpolated between known frames,
    NaN before the first and after the last), ``R (N, 3, 3)`` the (bridged) head rotations, whose face
    direction (the head's z axis) gives the head pitch. Rows whose window leaves the sequence or holds a
    NaN are NaN.
    """
    gaze = np.asarray(gaze, dtype=np.float64)
    n = len(gaze)
    L = 2 * half_window + 1
    out = np.full((n, len(GAZE_FEATURE_NAMES)), np.nan)
    g = _pitch_yaw_deg(gaze)
    known = np.isfinite(g).all(axis=1)
    if known.sum() < 2 or n < L:
        return out
    idx = np.arange(n)
    inside = (idx >= idx[known][0]) & (idx <= idx[known][-1])
    for k in range(2):
        g[inside, k] = np.interp(idx[inside], idx[known], g[known, k])
    h = _pitch_yaw_deg(np.asarray(R, dtype=np.float64)[:, :, 2])[:, 0]  # head pitch, degrees
    gp, gy = sliding_window_view(g[:, 0], L), sliding_window_view(g[:, 1], L)
    hp = sliding_window_view(h, L)
    gpc, hpc = gp - gp.mean(axis=1, keepdims=True), hp - hp.mean(axis=1, keepdims=True)
    feats = np.stack([gp.std(axis=1), gy.std(axis=1), gp.max(axis=1) - gp.min(axis=1),
                      (gpc * hpc).mean(axis=1) / ((hpc ** 2).mean(axis=1) + 1.0)], axis=1)
    start = L - 1 if causal else half_window
    out[start:start + len(feats)] = feats
    return out


class FeatureBank(NamedTuple):
    """All per-frame features of one sequence.

    X:     ``(N, D)`` columns ``[relrot DFT (3 x (ΔT+1)), axis (max, mean), baseline DFT (3 x (ΔT+1))]``,
           then the 4 gaze columns (:data:`GAZE_FEATURE_NAMES`) when computed with gaze;
           NaN rows where ``valid`` is False.
    valid: ``(N,)`` bool, the frame's whole window is usable.
    """

    X: np.ndarray
    valid: np.ndarray
    rate_ratio: float = 1.0  # sequence fps / model fps (features were computed at the model rate)


def sequence_fps(time_s: np.ndarray, default: float) -> float:
    """Frame rate from timestamps (median step); ``default`` when they do not define one."""
    d = np.diff(np.asarray(time_s, dtype=np.float64))
    d = d[np.isfinite(d) & (d > 0)]
    return float(1.0 / np.median(d)) if len(d) else float(default)


def resample_gaze(gaze: np.ndarray, time_s: np.ndarray, new_t: np.ndarray) -> np.ndarray:
    """Gaze directions at ``new_t``: each component linearly interpolated between known frames (then
    renormalised); NaN outside the known span."""
    gaze = np.asarray(gaze, dtype=np.float64)
    out = np.full((len(new_t), 3), np.nan)
    known = np.isfinite(gaze).all(axis=1)
    if known.sum() < 2:
        return out
    tk = np.asarray(time_s, dtype=np.float64)[known]
    inside = (new_t >= tk[0]) & (new_t <= tk[-1])
    for k in range(3):
        out[inside, k] = np.interp(new_t[inside], tk, gaze[known, k])
    out[inside] /= np.linalg.norm(out[inside], axis=1, keepdims=True)
    return out


def resample_grid(time_s: np.ndarray, fps: float, origin: float | None = None) -> np.ndarray:
    """The instants at ``fps`` over the span of ``time_s``: ``np.arange`` from its first time, or, with
    ``origin``, the instants of the grid that starts at ``origin`` (bit for bit those of ``np.arange(origin,
    ...)``), so that a stretch of a recording is resampled at the whole recording's instants."""
    time_s = np.asarray(time_s, dtype=np.float64)
    if origin is None:
        return np.arange(time_s[0], time_s[-1] + 0.5 / fps, 1.0 / fps)
    origin = float(origin)
    delta = (origin + 1.0 / fps) - origin  # the step np.arange fills with: origin + i * delta
    i0 = max(int(np.ceil((time_s[0] - origin) / delta - 1e-6)), 0)
    i1 = int(np.ceil((time_s[-1] + 0.5 / fps - origin) / delta))
    return origin + np.arange(i0, max(i1, i0 + 1)) * delta


def resample_pose(R: np.ndarray, t: np.ndarray, tracked: np.ndarray, time_s: np.ndarray, fps: float,
                  origin: float | None = None):
    """Poses at ``fps`` over the span of ``time_s`` (:func:`resample_grid`): SLERP of R and linear t between
    tracked frames; a resampled instant is tracked iff its nearest original frame is (so lost stretches
    stay lost). Returns ``(R, t, tracked, new_times)``."""
    tracked = np.asarray(tracked, dtype=bool)
    time_s = np.asarray(time_s, dtype=np.float64)
    new_t = resample_grid(time_s, fps, origin)
    near = np.clip(np.searchsorted(time_s, new_t), 1, len(time_s) - 1)
    near = np.where(np.abs(time_s[near - 1] - new_t) <= np.abs(time_s[near] - new_t), near - 1, near)
    ok = tracked[near]
    R2 = np.full((len(new_t), 3, 3), np.nan)
    t2 = np.full((len(new_t), 3), np.nan)
    if tracked.sum() >= 2:
        ti = time_s[tracked]
        q = np.clip(new_t[ok], ti[0], ti[-1])
        R2[ok] = Slerp(ti, Rotation.from_matrix(R[tracked]))(q).as_matrix()
        for k in range(3):
            t2[ok, k] = np.interp(q, ti, t[tracked, k])
    else:
        ok[:] = False
    return R2, t2, ok, new_t


def feature_columns(feature_set: str, half_window: int = 15, gaze: bool = False) -> np.ndarray:
    """Column indices of ``feature_set`` (one of :data:`FEATURE_SETS`) in a :class:`FeatureBank`;
    ``gaze``: plus the 4 gaze columns (a bank computed with gaze)."""
    k = 3 * (half_window + 1)
    if feature_set == "relrot":
        cols = np.arange(k)
    elif feature_set == "relrot_axisdist":
        cols = np.arange(k + 2)
    elif feature_set == "baseline":
        cols = np.arange(k + 2, 2 * k + 2)
    else:
        raise ValueError(f"unknown feature set {feature_set!r}; expected one of {FEATURE_SETS}")
    if gaze:
        cols = np.concatenate([cols, np.arange(2 * k + 2, 2 * k + 2 + len(GAZE_FEATURE_NAMES))])
    return cols


def feature_bank(R: np.ndarray, t: np.ndarray, tracked: np.ndarray | None = None, m: int = 3,
                 half_window: int = 15, sigma: float | None = None, eps: float = 1e-4,
                 d_max: float = 1000.0, max_gap: int = 3, causal: bool = False,
                 gaze: np.ndarray | None = None) -> FeatureBank:
    """All nod features of a pose sequence (thesis §4.4, eq. 4.4-4.11), vectorised over frames.

    ``R (N, 3, 3)`` ``R_cam_head``, ``t (N, 3)`` mm, ``tracked (N,)`` (default: finite rows);
    ``gaze (N, 3)``: camera-frame gaze directions, adds the gaze columns (:func:`gaze_stability`).
    """
    R = np.asarray(R, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    if tracked is None:
        tracked = np.isfinite(R).all(axis=(1, 2)) & np.isfinite(t).all(axis=1)
    R, t, _ = bridge_gaps(R, t, tracked, max_gap)
    R_rel, T_rel = relative_transform(R, t, m)
    ang = relative_euler(np.where(np.isfinite(R_rel), R_rel, 0.0))
    ang[~np.isfinite(R_rel).all(axis=(1, 2))] = np.nan
    rot = windowed_dft_magnitudes(ang, half_window, sigma, causal).reshape(len(R), -1)
    axis = window_max_mean(axis_distance(R_rel, T_rel, eps, d_max), half_window, causal)
    Rc = np.where(np.isfinite(R), R, np.eye(3))
    cam = camera_euler_differences(Rc, m)
    cam[~np.isfinite(R_rel).all(axis=(1, 2))] = np.nan
    base = windowed_dft_magnitudes(cam, half_window, sigma, causal).reshape(len(R), -1)
    blocks = [rot, axis, base]
    if gaze is not None:
        blocks.append(gaze_stability(gaze, np.where(np.isfinite(R), R, np.eye(3)), half_window, causal))
    X = np.concatenate(blocks, axis=1)
    valid = np.isfinite(X).all(axis=1)
    if causal:
        # a bridged frame is interpolated towards the next tracked frame, i.e. from the future: the online
        # detector makes no decision on it (later frames may use it, the next tracked frame being past)
        valid &= np.asarray(tracked, dtype=bool)
    X[~valid] = np.nan
    return FeatureBank(X, valid)


def _pose_arrays(X):
    """A :class:`~nodgaze.posedata.pose_csv.PoseSequence` or an ``(N, 13)`` array ``[tracked, r00..r22, tx..tz]``."""
    if hasattr(X, "R") and hasattr(X, "t"):
        return X.R, X.t, X.tracked
    a = np.asarray(X, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 13:
        raise ValueError(f"expected a PoseSequence or an (N, 13) array [tracked, r00..r22, tx, ty, tz], got {a.shape}")
    return a[:, 1:10].reshape(-1, 3, 3), a[:, 10:13], a[:, 0] > 0.5


class PoseFeatures(BaseEstimator, TransformerMixin):
    """Pose sequence -> per-frame feature bank (thesis §4.4); a stateless scikit-learn transformer.

    ``transform(seq)`` takes one contiguous sequence (``PoseSequence`` or ``(N, 13)`` array
    ``[tracked, r00..r22, tx, ty, tz]``) and returns ``(N, D)`` with NaN rows where the window is not
    usable (see :func:`feature_bank`).
    """

    def __init__(self, m: int = 3, half_window: int = 15, sigma: float | None = None, eps: float = 1e-4,
                 d_max: float = 1000.0, max_gap: int = 3, causal: bool = False, fps: float = 30.0,
                 gaze: bool = False):
        self.fps = fps
        self.gaze = gaze
        self.m = m
        self.half_window = half_window
        self.sigma = sigma
        self.eps = eps
        self.d_max = d_max
        self.max_gap = max_gap
        self.causal = causal

    def fit(self, X=None, y=None):
        return self

    def bank(self, X, grid_origin: float | None = None) -> FeatureBank:
        """Features of a sequence. A ``PoseSequence`` whose frame rate (from ``time_s``) differs from the
        model rate ``fps`` by more than 5 % is resampled to ``fps`` (:func:`resample_pose`; ``grid_origin``:
        the first time of the recording that ``X`` is a stretch of), the features are computed there and
        each original frame takes those of the nearest resampled instant (in causal mode the latest instant
        not after it), so ``m``, the window and ``min_len`` keep their duration."""
        R, t, tracked = _pose_arrays(X)
        args = (self.m, self.half_window, self.sigma, self.eps, self.d_max, self.max_gap, self.causal)
        gaze = None
        if self.gaze:
            gaze = getattr(X, "gaze", None)
            if gaze is None:
                raise ValueError(f"the nod detector uses gaze features (gaze=True) but the pose sequence "
                                 f"{getattr(X, 'name', '')!r} carries no gaze (PoseSequence.gaze)")
        time_s = getattr(X, "time_s", None)
        rate = sequence_fps(time_s, self.fps) if time_s is not None and len(time_s) > 1 else float(self.fps)
        if abs(rate / self.fps - 1.0) <= 0.05:
            return feature_bank(R, t, tracked, *args, gaze=gaze)
        R2, t2, tr2, new_t = resample_pose(R, t, tracked, time_s, self.fps, grid_origin)
        b = feature_bank(R2, t2, tr2, *args, gaze=None if gaze is None else resample_gaze(gaze, time_s, new_t))
        pos = np.searchsorted(new_t, np.asarray(time_s) + 1e-9, side="right") - 1
        if not self.causal:
            nxt = np.clip(pos + 1, 0, len(new_t) - 1)
            pos = np.where(np.abs(new_t[nxt] - time_s) < np.abs(new_t[np.clip(pos, 0, None)] - time_s), nxt, pos)
        pos = np.clip(pos, 0, len(new_t) - 1)
        valid = b.valid[pos] & (np.asarray(tracked, dtype=bool) if self.causal else True)
        Xo = b.X[pos].copy()
        Xo[~valid] = np.nan
        return FeatureBank(Xo, valid, rate / self.fps)

    def transform(self, X):
        return self.bank(X).X


class FeatureSelector(BaseEstimator, TransformerMixin):
    """Select the columns of one feature set of §4.5.5 (Baseline, RelRot, RelRot-AxisDist) from a bank."""

    def __init__(self, feature_set: str = "relrot_axisdist", half_window: int = 15, gaze: bool = False):
        self.feature_set = feature_set
        self.half_window = half_window
        self.gaze = gaze

    def fit(self, X, y=None):
        self.columns_ = feature_columns(self.feature_set, self.half_window, self.gaze)
        self.n_features_in_ = np.asarray(X).shape[1]
        return self

    def transform(self, X):
        return np.asarray(X)[:, feature_columns(self.feature_set, self.half_window, self.gaze)]

    def get_feature_names_out(self, input_features=None):
        k = self.half_window + 1
        rot = [f"rel_{a}_f{j}" for a in ANGLE_NAMES for j in range(k)]
        names = rot + ["axis_max", "axis_mean"] + [f"cam_{a}_f{j}" for a in ANGLE_NAMES for j in range(k)]
        names += list(GAZE_FEATURE_NAMES)
        return np.asarray(names, dtype=object)[feature_columns(self.feature_set, self.half_window, self.gaze)]
