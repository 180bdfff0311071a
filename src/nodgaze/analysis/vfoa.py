"""Visual focus of attention (VFOA) in a multi-party session: whom or what each person looks at, per frame
(docs/analysis.md, "Sessions").

Per person and frame, a direction of attention in the room frame and its origin (the eye midpoint):

- **gaze** where the eyes are usable: the mean of the two eyes' unit visual axes (one eye where only one
  has an estimate); not usable when the two eyes disagree by more than ``max_eye_disagreement_deg`` (20°:
  the true vergence on targets 0.5 m or farther is below 8°, so at least one eye is then ~10° or more off)
  or the mean is more than ``max_gaze_head_deg`` from the face direction (a wild estimate);
- **head pose** otherwise: the face direction turned into a gaze direction with the head/gaze ratio of the
  "cognitive" model of Ba & Odobez (2009, IEEE TSMC-B 39(1); after Freedman & Sparks 1997): a gaze shift of
  ``(pan, tilt)`` away from the person's reference direction turns the head by ``(k_pan pan, k_tilt tilt)``;
  so the implied gaze is ``ref + (head - ref) / k``. Defaults ``k_pan = 0.7`` (Stiefelhagen et al. 2002:
  the head accounts for ~69 % of horizontal gaze shifts in meetings) and ``k_tilt = 0.5``; the reference is
  the person's median head direction over the session (Ba & Odobez's midline, estimated from the data).

Candidates: the other participants (their eye midpoints, moving with their tracked heads) and the named
targets; "elsewhere" when none is near. Emission log-likelihood of candidate ``c``: ``-0.5 (theta_c /
sigma)^2`` with ``theta_c`` the angle between the direction of attention and the direction to ``c``;
"elsewhere" has the constant ``theta = elsewhere_deg``; every emission is floored by ``outlier_p``
(``log(exp(...) + outlier_p)``: one wild estimate costs a bounded amount, so the HMM rides over it);
``sigma`` is ``sigma_gaze_deg`` or
``sigma_head_deg`` by the source; a frame with neither is uninformative (all equal). Temporal smoothing: an
HMM whose states are the candidates, staying with probability ``1 - 1 / (dwell_s fps)``, switching
uniformly otherwise, decoded by Viterbi (:func:`viterbi`, hand-written: the emissions are per-frame
geometric likelihoods over the session's candidates, which hmmlearn's emission models do not express).
The **angular margin** of a frame's decision is the angle to the runner-up minus the angle to the chosen
candidate (both from that frame's estimate; negative where the HMM overrode the frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nodgaze.core.errors import ConfigError

__all__ = ["VFOAConfig", "viterbi", "yawpitch_room", "direction_from_yawpitch", "implied_gaze_from_head",
           "angles_to_candidates", "decode_vfoa", "runs"]


@dataclass
class VFOAConfig:
    """The VFOA model (module docstring); ``k_pan`` / ``k_tilt`` = Ba & Odobez's head/gaze ratio."""

    k_pan: float = 0.7
    k_tilt: float = 0.5
    sigma_gaze_deg: float = 10.0
    sigma_head_deg: float = 12.0
    elsewhere_deg: float = 22.0
    dwell_s: float = 1.0
    outlier_p: float = 0.1  # floor of a candidate's emission: an estimate may be an outlier (robust HMM)
    max_gaze_head_deg: float = 60.0
    # the eyes are usable when their two visual axes agree within this (for targets >= 0.5 m away the true
    # vergence is < 8 deg, so a larger disagreement means at least one eye's estimate is ~10 deg or more off)
    max_eye_disagreement_deg: float = 20.0
    mutual_min_s: float = 0.2  # a mutual-gaze event lasts at least this long
    mutual_gap_s: float = 0.15  # gaps up to this long inside one event are bridged

    def __post_init__(self):
        for k in ("k_pan", "k_tilt"):
            v = getattr(self, k)
            if not 0.1 <= v <= 1.0:
                raise ConfigError(f"analysis.session.vfoa.{k}", f"a head/gaze ratio in [0.1, 1], got {v}")
        for k in ("sigma_gaze_deg", "sigma_head_deg", "elsewhere_deg", "dwell_s", "max_gaze_head_deg"):
            if not getattr(self, k) > 0:
                raise ConfigError(f"analysis.session.vfoa.{k}", f"must be > 0, got {getattr(self, k)}")


def yawpitch_room(v: np.ndarray) -> np.ndarray:
    """Room-frame directions ``(..., 3)`` (y up) -> ``(..., 2)`` yaw (about y, ``atan2(x, z)``) and pitch
    (elevation), radians."""
    v = np.asarray(v, dtype=np.float64)
    return np.stack([np.arctan2(v[..., 0], v[..., 2]), np.arctan2(v[..., 1], np.hypot(v[..., 0], v[..., 2]))], -1)


def direction_from_yawpitch(yp: np.ndarray) -> np.ndarray:
    """Inverse of :func:`yawpitch_room` (unit vectors)."""
    yp = np.asarray(yp, dtype=np.float64)
    c = np.cos(yp[..., 1])
    return np.stack([c * np.sin(yp[..., 0]), np.sin(yp[..., 1]), c * np.cos(yp[..., 0])], -1)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def implied_gaze_from_head(head_dir: np.ndarray, ref_dir: np.ndarray, k_pan: float, k_tilt: float) -> np.ndarray:
    """The gaze direction a head direction implies under the head/gaze ratio (module docstring):
    ``ref + (head - ref) / k`` in yaw / pitch; ``(..., 3)`` unit vectors, pitch clipped to +-89 degrees."""
    h, r = yawpitch_room(head_dir), yawpitch_room(ref_dir)
    d = _wrap(h - r)
    g = r + d / np.array([k_pan, k_tilt])
    g[..., 1] = np.clip(g[..., 1], -np.radians(89), np.radians(89))
    return direction_from_yawpitch(g)


def angles_to_candidates(origin: np.ndarray, direction: np.ndarray, cand: np.ndarray) -> np.ndarray:
    """Degrees between ``direction (n, 3)`` from ``origin (n, 3)`` and the directions to ``cand (n, C, 3)``;
    NaN where any input is missing."""
    v = cand - origin[:, None, :]
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    d = direction / np.linalg.norm(direction, axis=-1, keepdims=True)
    c = np.clip(np.einsum("nci,ni->nc", v, d), -1.0, 1.0)
    return np.degrees(np.arccos(c))


def viterbi(log_emission: np.ndarray, log_stay: float, log_switch: float) -> np.ndarray:
    """Most likely state path ``(n,)`` of an HMM with ``(n, S)`` log emissions, a uniform start and the
    transition ``log_stay`` on the diagonal, ``log_switch`` elsewhere."""
    n, S = log_emission.shape
    A = np.full((S, S), log_switch)
    np.fill_diagonal(A, log_stay)
    delta = log_emission[0] - np.log(S)
    back = np.zeros((n, S), dtype=np.int64)
    for i in range(1, n):
        scores = delta[:, None] + A  # (from, to)
        back[i] = np.argmax(scores, axis=0)
        delta = scores[back[i], np.arange(S)] + log_emission[i]
    path = np.zeros(n, dtype=np.int64)
    path[-1] = int(np.argmax(delta))
    for i in range(n - 1, 0, -1):
        path[i - 1] = back[i, path[i]]
    return path


def decode_vfoa(theta: np.ndarray, sigma: np.ndarray, cfg: VFOAConfig, fps: float, smooth: bool = True):
    """``theta (n, C)`` degrees to the candidates (NaN = frame without an estimate), ``sigma (n,)`` the
    source's spread -> ``(state (n,), margin_deg (n,))``; state ``C`` = elsewhere."""
    n, C = theta.shape
    th = np.concatenate([theta, np.full((n, 1), cfg.elsewhere_deg)], axis=1)
    have = np.isfinite(th).all(axis=1) & np.isfinite(sigma)
    ll = np.zeros((n, C + 1))
    ll[have] = np.log(np.exp(-0.5 * (th[have] / sigma[have, None]) ** 2) + cfg.outlier_p)
    if smooth:
        stay = 1.0 - 1.0 / max(cfg.dwell_s * fps, 1.0 + 1e-6)
        state = viterbi(ll, np.log(stay), np.log((1.0 - stay) / C))
    else:
        state = np.where(have, np.argmin(np.where(np.isfinite(th), th, np.inf), axis=1), C)
    margin = np.full(n, np.nan)
    if have.any():
        t = th[have]
        s = state[have]
        chosen = t[np.arange(len(s)), s]
        other = np.where(np.arange(C + 1)[None, :] == s[:, None], np.inf, t).min(axis=1)
        margin[have] = other - chosen
    return state, margin


def runs(mask: np.ndarray, min_len: int = 1, max_gap: int = 0) -> list[tuple[int, int]]:
    """Inclusive ``(start, end)`` runs of ``mask``, gaps of at most ``max_gap`` frames bridged, runs shorter
    than ``min_len`` dropped."""
    m = np.asarray(mask, bool)
    edges = np.flatnonzero(np.diff(np.r_[0, m.astype(np.int8), 0]))
    rr = [[int(a), int(b - 1)] for a, b in zip(edges[::2], edges[1::2])]
    out: list[list[int]] = []
    for a, b in rr:
        if out and a - out[-1][1] - 1 <= max_gap:
            out[-1][1] = b
        else:
            out.append([a, b])
    return [(a, b) for a, b in out if b - a + 1 >= min_len]
