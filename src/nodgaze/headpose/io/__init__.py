"""RGB-D sequence sources for HeadFusion (thesis §3.6.1): the BIWI Kinect Head Pose Database and a
generic RGB-D folder. Each yields an :class:`~nodgaze.headpose.types.RGBDSequence` in the SPEC §1
conventions (RGB camera frame, depth registered to it, ground truth in the SFM head frame)."""

from nodgaze.headpose.io.biwi import read_biwi_depth, read_biwi_frame, read_biwi_sequence, read_calibration

__all__ = ["read_biwi_depth", "read_biwi_frame", "read_biwi_sequence", "read_calibration"]
