"""The binocular gaze of a frame: both eyes' rays combined into one, the per-eye estimates kept
(docs/analysis.md, "Gaze").

Each eye's estimate is a ray from its eyeball centre; the two are combined as a cyclopean ray: origin the
midpoint of the two eyeball centres, direction the normalised mean of the two unit directions (the
binocular line of sight of a fixation far compared to the eyes' distance — the literature's "average of
both eyes", e.g. Zhang et al. 2018's face-based gaze target). With one eye only (the other not visible or not
croppable) the binocular ray is that eye's. ``vergence_deg`` is the angle between the two rays: on a
~20-px eye it is dominated by the per-eye error, not by the true vergence (~6° for a fixation at 600 mm),
so it is a reliability cue, not a depth estimate.
"""

from __future__ import annotations

import numpy as np

__all__ = ["binocular_gaze"]


def binocular_gaze(origins, directions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(n, 2, 3)`` per-eye origins (mm) and unit directions (NaN where an eye has none) ->
    ``origin (n, 3)``, ``direction (n, 3)`` (NaN where neither eye has one), ``eyes (n,)`` (0, 1 or 2 eyes
    used) and ``vergence_deg (n,)`` (NaN unless both)."""
    O = np.asarray(origins, dtype=np.float64)
    G = np.asarray(directions, dtype=np.float64)
    if O.shape != G.shape or O.ndim != 3 or O.shape[1:] != (2, 3):
        raise ValueError(f"origins and directions must both be (n, 2, 3), got {O.shape} and {G.shape}")
    ok = np.isfinite(G).all(-1) & np.isfinite(O).all(-1)
    eyes = ok.sum(1)
    w = ok[..., None].astype(np.float64)
    Gz, Oz = np.where(ok[..., None], G, 0.0), np.where(ok[..., None], O, 0.0)
    norm = np.linalg.norm(Gz, axis=-1, keepdims=True)
    Gu = np.divide(Gz, norm, out=np.zeros_like(Gz), where=norm > 0)
    s = (Gu * w).sum(1)
    sn = np.linalg.norm(s, axis=-1, keepdims=True)
    have = (eyes > 0) & (sn[:, 0] > 1e-9)
    direction = np.full((len(G), 3), np.nan)
    origin = np.full((len(G), 3), np.nan)
    direction[have] = s[have] / sn[have]
    origin[have] = ((Oz * w).sum(1) / np.maximum(w.sum(1), 1))[have]
    verg = np.full(len(G), np.nan)
    both = eyes == 2
    verg[both] = np.degrees(np.arccos(np.clip((Gu[both, 0] * Gu[both, 1]).sum(-1), -1.0, 1.0)))
    return origin, direction, np.where(have, eyes, 0), verg
