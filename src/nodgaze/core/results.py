"""One results writer for every entry point: ``metrics.json`` + TensorBoard + figures in the run folder."""

from __future__ import annotations

import json
import math
import numbers
from pathlib import Path
from typing import Any, Mapping

import numpy as np


def _clean(value: Any) -> Any:
    """A JSON-safe scalar: numbers stay numbers, non-finite floats become null, the rest strings."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        v = float(value)
        return v if math.isfinite(v) else None
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:  # numpy / torch scalars
        return _clean(value.item())
    if value is None:
        return None
    return str(value)


def write_metrics_json(path: str | Path, metrics: Mapping[str, Any], merge: bool = True) -> dict:
    """Write a flat JSON object of numbers and strings; merges with an existing file by default.

    Written to a temporary file then renamed, so a crash never leaves half a file.
    """
    path = Path(path)
    out: dict[str, Any] = {}
    if merge and path.exists():
        try:
            out = json.loads(path.read_text())
        except json.JSONDecodeError:
            out = {}
    for k, v in metrics.items():
        out[str(k)] = _clean(v)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(out, indent=2, sort_keys=True) + "\n")
    tmp.replace(path)
    return out


class ResultsWriter:
    """Writes a run's results into ``run_dir``: ``metrics.json``, TensorBoard events, PNG figures.

    The TensorBoard writer is created lazily under ``run_dir/tensorboard`` so that parts which only
    write numbers (nod, head pose) pay nothing for it.
    """

    def __init__(self, run_dir: str | Path, tensorboard: bool = True):
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self._tensorboard = tensorboard
        self._tb = None

    @property
    def metrics_path(self) -> Path:
        return self.run_dir / "metrics.json"

    @property
    def tb(self):
        if self._tb is None and self._tensorboard:
            from torch.utils.tensorboard import SummaryWriter  # 6.3 s cumulative (python -X importtime); not for tensorboard=False

            self._tb = SummaryWriter(log_dir=str(self.run_dir / "tensorboard"))
        return self._tb

    def write_metrics(self, metrics: Mapping[str, Any], step: int = 0, tensorboard: bool = True) -> dict:
        """Merge ``metrics`` into ``metrics.json``; numeric ones are also TensorBoard scalars."""
        out = write_metrics_json(self.metrics_path, metrics)
        if tensorboard and self.tb is not None:
            for k, v in metrics.items():
                c = _clean(v)
                if isinstance(c, (int, float)) and not isinstance(c, bool):
                    self.tb.add_scalar(k, c, step)
            self.tb.flush()
        return out

    def add_scalar(self, tag: str, value: float, step: int) -> None:
        if self.tb is not None:
            self.tb.add_scalar(tag, float(value), step)

    def add_image(self, tag: str, image: np.ndarray, step: int = 0) -> None:
        """``image``: ``(H, W)`` or ``(H, W, 3)`` uint8."""
        if self.tb is None:
            return
        img = np.asarray(image)
        self.tb.add_image(tag, img if img.ndim == 3 else img[..., None], step, dataformats="HWC")
        self.tb.flush()

    def save_figure(self, fig, name: str, tag: str | None = None, step: int = 0) -> Path:
        """Save a matplotlib figure as ``run_dir/name`` (PNG) and, with ``tag``, into TensorBoard."""
        path = self.run_dir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120, bbox_inches="tight")
        if tag is not None and self.tb is not None:
            self.tb.add_figure(tag, fig, step, close=False)
            self.tb.flush()
        import matplotlib.pyplot as plt  # 1.8 s cumulative (python -X importtime); only when a figure is written

        plt.close(fig)
        return path

    def close(self) -> None:
        if self._tb is not None:
            self._tb.flush()
            self._tb.close()
            self._tb = None
