"""Gaze datasets: exact-format readers, subject-aware protocols, Lightning DataModules (SPEC §3)."""

from nodgaze.data.datamodule import GazeDataModule, GazeTorchDataset

__all__ = ["GazeDataModule", "GazeTorchDataset"]
