"""RGB-D sequence sources for HeadFusion (thesis §3.6.1): the BIWI Kinect Head Pose Database, a generic
RGB-D folder (which the synthetic generator also writes). Each yields an
:class:`~nodgaze.headpose.types.RGBDSequence` in the conventions of docs/conventions.md (RGB camera frame, depth
registered to it, ground truth in the SFM head frame)."""

from nodgaze.headpose.io.biwi import read_biwi_depth, read_biwi_frame, read_biwi_sequence, read_calibration
from nodgaze.headpose.io.rgbd_folder import read_intrinsics, read_rgbd_folder, read_segments, write_segments

__all__ = ["read_biwi_depth", "read_biwi_frame", "read_biwi_sequence", "read_calibration", "read_intrinsics",
           "read_rgbd_folder", "read_segments", "write_segments"]
