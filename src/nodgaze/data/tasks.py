"""Hydra tasks of ``nodgaze.data``: ``python evaluate.py task=inspect_data data=<name> data.root=<path>``.

:func:`inspect_data` reads ``cfg.data.source`` (any reader or generator, through the verified cache) and
writes ``metrics.json`` (:func:`nodgaze.data.inspect.summarize`: counts, image size, mean gaze and head
pitch/yaw in degrees, skipped records, cache state) and ``samples.png`` (a grid with the gaze drawn, also in
TensorBoard as ``inspect/samples``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import ClassVar

import cv2
from omegaconf import DictConfig

from nodgaze.core.results import ResultsWriter
from nodgaze.data.inspect import load_source, sample_grid, summarize
from nodgaze.core.constraints import SEED, Interval
from nodgaze.core.schemas import TaskConfig

log = logging.getLogger(__name__)

__all__ = ["InspectDataTaskConfig", "inspect_data"]


@dataclass
class InspectDataTaskConfig(TaskConfig):
    """``task=inspect_data`` (:func:`inspect_data`)."""

    num_images: int = 32  # samples drawn in samples.png
    seed: int = 0  # which samples

    _parameter_constraints: ClassVar[dict] = {"num_images": Interval(0, 100_000), "seed": SEED}


def inspect_data(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Task: read ``cfg.data.source``, write the summary and the sample grid (module docstring)."""
    samples = load_source(cfg)
    metrics = summarize(samples)
    grid = sample_grid(samples, int(cfg.task.num_images), int(cfg.task.seed))
    path = writer.run_dir / "samples.png"
    cv2.imwrite(str(path), grid)
    writer.add_image("inspect/samples", cv2.cvtColor(grid, cv2.COLOR_BGR2RGB))
    metrics["samples_png"] = str(path)
    for msg in samples.meta.get("skipped", [])[:10]:
        log.warning("skipped: %s", msg)
    log.info("%s", {k: v for k, v in metrics.items() if k != "samples_png"})
    return metrics
