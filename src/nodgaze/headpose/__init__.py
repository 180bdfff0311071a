"""HeadFusion head-pose tracking (thesis chapter 3): 3DMM, ICP, KLT, online fitting, TSDF, tracker.

The package is non-neural (no torch). Submodules: :mod:`.types` (shared data contract), :mod:`.facemodel`,
:mod:`.icp`, :mod:`.klt`, :mod:`.fitting`, :mod:`.tsdf`, :mod:`.init`, :mod:`.tracker`, :mod:`.io`.
"""

from nodgaze.headpose.types import FrameResult, RGBDFrame, RGBDSequence, Segment

__all__ = ["FrameResult", "RGBDFrame", "RGBDSequence", "Segment"]
