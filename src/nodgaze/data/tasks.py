"""Hydra tasks of ``nodgaze.data``: ``python evaluate.py task=inspect_data data=<name> data.root=<path>``.

:func:`inspect_data` reads ``cfg.data.source`` (any reader or generator, through the verified cache) and
writes ``metrics.json`` (:func:`nodgaze.data.inspect.summarize`: counts, image size, mean gaze and head
pitch/yaw in degrees, skipped records, cache state) and ``samples.png`` (a grid with the gaze drawn, also in
TensorBoard as ``inspect/samples``).
"""

from __future__ import annotations

import logging

import cv2
from omegaconf import DictConfig

from nodgaze.core.results import ResultsWriter
from nodgaze.data.inspect import load_source, sample_grid, summarize
from nodgaze.core.constraints import SEED, Interval, reads

log = logging.getLogger(__name__)

__all__ = ["inspect_data"]


@reads(task={"num_images": Interval(0, 100_000), "seed": SEED})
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
