"""Redirection angles dg (thesis §6.6.4): continuous ranges or discrete steps, in degrees, drawn seeded.

``continuous``: pitch uniform in ``pitch_deg``, yaw uniform in ``yaw_deg`` (MPIIGaze-like continuous
labels; thesis default [-10, 10] x [-15, 15]). ``discrete``: each component from ``steps_deg``
(thesis: 0, ±5, ±10, ±15) within the same ranges, never (0, 0) (ColumbiaGaze-like discrete labels).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nodgaze.core.errors import ConfigError

MODES = ("continuous", "discrete")


@dataclass(frozen=True)
class DeltaGazeRange:
    mode: str = "continuous"
    pitch_deg: tuple[float, float] = (-10.0, 10.0)
    yaw_deg: tuple[float, float] = (-15.0, 15.0)
    steps_deg: tuple[float, ...] = (-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0)

    def __post_init__(self):
        if self.mode not in MODES:
            raise ConfigError("adaptation.dg.mode", f"must be one of {list(MODES)}, got {self.mode!r}")
        for key in ("pitch_deg", "yaw_deg"):
            lo, hi = (float(v) for v in getattr(self, key))
            if not lo <= hi:
                raise ConfigError(f"adaptation.dg.{key}", f"must be [low, high] with low <= high, got {[lo, hi]}")
        if self.mode == "discrete" and len(self._steps(self.pitch_deg)) * len(self._steps(self.yaw_deg)) < 2:
            raise ConfigError("adaptation.dg.steps_deg", "no non-zero discrete redirection within the ranges")

    def _steps(self, rng) -> np.ndarray:
        s = np.asarray(self.steps_deg, dtype=float)
        return s[(s >= float(rng[0]) - 1e-9) & (s <= float(rng[1]) + 1e-9)]

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``(n, 2)`` redirection angles (pitch, yaw) in radians."""
        if self.mode == "continuous":
            p = rng.uniform(*self.pitch_deg, size=n)
            y = rng.uniform(*self.yaw_deg, size=n)
            return np.radians(np.stack([p, y], 1)).astype(np.float32)
        ps, ys = self._steps(self.pitch_deg), self._steps(self.yaw_deg)
        grid = np.array([(p, y) for p in ps for y in ys if (p, y) != (0.0, 0.0)])
        return np.radians(grid[rng.integers(len(grid), size=n)]).astype(np.float32)


def dg_range(mode: str = "continuous", pitch_deg=(-10.0, 10.0), yaw_deg=(-15.0, 15.0),
             steps_deg=(-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0)) -> DeltaGazeRange:
    """Build a :class:`DeltaGazeRange` from config values (lists become tuples)."""
    try:
        return DeltaGazeRange(str(mode), tuple(float(v) for v in pitch_deg), tuple(float(v) for v in yaw_deg),
                              tuple(float(v) for v in steps_deg))
    except (TypeError, ValueError) as e:
        raise ConfigError("adaptation.dg", f"ranges must be [low, high] in degrees ({e})") from None
