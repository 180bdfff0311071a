"""Head nod (and shake) detection from head-pose sequences (thesis chapter 4; docs/nod.md).

No torch, no tracker: it reads pose CSVs (:mod:`nodgaze.posedata.pose_csv`) from any tracker.

- :mod:`nodgaze.nod.features`: relative head transform (eq. 4.4), windowed DFT (eq. 4.5-4.9), rotation
  axis distance (eq. 4.10-4.11), camera-frame Baseline; scikit-learn transformers.
- :mod:`nodgaze.nod.detector`: :class:`NodDetector` (Pipeline of feature selection, z-normalisation, SVC,
  grid search; §4.4.3, §4.5.6), shake class and causal (online) mode.
- :mod:`nodgaze.nod.metrics`: frame and event P/R/F (§4.5.4, eq. 4.12).
- :mod:`nodgaze.nod.protocols`, :mod:`nodgaze.nod.tasks`: leave-one-person-out, cross-dataset, viewpoint
  change; the Hydra targets ``nod_loso``, ``nod_cross``, ``nod_apply``.
"""

from nodgaze.nod.detector import NodDetector
from nodgaze.nod.features import FEATURE_SETS, FeatureSelector, PoseFeatures, feature_bank
from nodgaze.nod.metrics import event_prf, frame_prf

__all__ = ["NodDetector", "FEATURE_SETS", "FeatureSelector", "PoseFeatures", "feature_bank", "event_prf", "frame_prf"]
