"""The rendered synthetic eye set: the ``GazeSamples`` contract plus the richer per-sample arrays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nodgaze.core.samples import GazeSamples
from nodgaze.eyes.layout import NUM_CARUNCLE, NUM_LIMBUS, NUM_MARGIN
from nodgaze.eyes.segmentation import segmentation_from_landmarks

__all__ = ["EyeSampleSet"]

NUM_LM = NUM_MARGIN + NUM_CARUNCLE + NUM_LIMBUS


@dataclass
class EyeSampleSet:
    """A rendered set: the :class:`GazeSamples` contract plus the richer per-sample arrays.

    landmarks55 ``(N, 55, 2)`` output pixels (16 margin, 7 caruncle, 32 limbus); iris_center ``(N, 2)``;
    landmarks3d ``(N, 55, 3)`` and iris_center3d ``(N, 3)`` camera mm; full_landmarks55 ``(N, 55, 2)`` in
    the 640x480 virtual image; gaze_true (unbiased visual axis) and gaze_optical ``(N, 2)`` camera-frame
    pitch/yaw; eye_pitchyaw ``(N, 2)`` visual axis relative to the head; R_cam_head ``(N, 3, 3)``;
    group ``(N,)`` (-1 outside groups mode); kappa / bias_slope / bias_offset ``(S, 2)`` per subject.
    """

    samples: GazeSamples
    arrays: dict

    def __getattr__(self, name):
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def segmentation(self, index=None) -> np.ndarray:
        """Segmentation maps ``(N, H, W)`` uint8 (0 skin, 1 sclera, 2 iris+pupil) from the landmarks."""
        lm = self.arrays["landmarks55"] if index is None else self.arrays["landmarks55"][index]
        lm = lm.reshape(-1, NUM_LM, 2)
        h, w = self.samples.image_shape
        return np.stack([segmentation_from_landmarks(x, (h, w)) for x in lm])
