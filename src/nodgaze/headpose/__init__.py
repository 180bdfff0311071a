"""HeadFusion head-pose tracking (thesis chapter 3): 3DMM, ICP, KLT, online fitting, TSDF, tracker.

The package is non-neural (no torch). Submodules: :mod:`.types` (shared data contract), :mod:`.facemodel`
(SFM 3DMM, §3.5.1), :mod:`.depth` (depth-image geometry), :mod:`.icp` (§3.4.1, eq. 3.1, 3.4), :mod:`.klt`
(eq. 3.2-3.3), :mod:`.init` (§3.4.2), :mod:`.fitting` (eq. 3.7-3.9), :mod:`.tsdf` (eq. 3.10-3.13),
:mod:`.variants` (§3.6.5), :mod:`.tracker` (the system, §3.3, its typed config and the one frame loop),
:mod:`.io` (readers and the typed ``data=`` sources), :mod:`.outputs` (what a run writes), :mod:`.metrics`
(§3.6.3), :mod:`.plots`, :mod:`.report` (sweep tables), :mod:`.tasks` (Hydra tasks).
Heavy submodules are imported on first use of their names here.
"""

import importlib

from nodgaze.headpose.types import FrameResult, RGBDFrame, RGBDSequence, Segment

__all__ = ["FrameResult", "RGBDFrame", "RGBDSequence", "Segment", "HeadFusionTracker", "TrackerConfig",
           "build_tracker", "build_detector", "tracker_config", "TrackResult", "FaceModel", "load_face_model", "VARIANTS",
           "DlibLandmarkDetector", "OracleLandmarkDetector", "LandmarkDetector"]

_LAZY = {
    "HeadFusionTracker": "tracker", "TrackerConfig": "tracker", "build_tracker": "tracker",
    "tracker_config": "tracker", "build_detector": "tracker", "TrackResult": "tracker", "FaceModel": "facemodel", "load_face_model": "facemodel",
    "VARIANTS": "variants", "DlibLandmarkDetector": "init", "OracleLandmarkDetector": "init",
    "LandmarkDetector": "init",
}


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f"nodgaze.headpose.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'nodgaze.headpose' has no attribute {name!r}")
