"""Synthetic RGB-D head sequences with ground truth for HeadFusion (docs/headpose.md, thesis §3.6)."""

from nodgaze.synth.rgbd.generator import (RGBDSynthConfig, SCRIPTS, ensure_synthetic_sequences, generate_sequence,
                                          make_trajectory)
from nodgaze.synth.rgbd.head import HeadModel, load_sfm, make_head

__all__ = ["RGBDSynthConfig", "SCRIPTS", "ensure_synthetic_sequences", "generate_sequence", "make_trajectory",
           "HeadModel", "load_sfm", "make_head"]
