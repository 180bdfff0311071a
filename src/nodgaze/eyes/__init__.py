"""The eye model at the bottom of the house: what the renderer, the readers and the gaze models share.

- :mod:`~nodgaze.eyes.layout` — the 55/17-landmark layout and its index constants;
- :mod:`~nodgaze.eyes.eyeball` — eyeball rotation, the eye camera, asset/head frames;
- :mod:`~nodgaze.eyes.crop` — the project's one eye-crop function;
- :mod:`~nodgaze.eyes.unityeyes_json` — the UnityEyes JSON format, read and written exactly;
- :mod:`~nodgaze.eyes.segmentation` — segmentation labels and maps from landmark polygons.

Depends only on :mod:`nodgaze.geometry` and :mod:`nodgaze.core` (errors).
"""

from nodgaze.eyes.crop import crop_eye, eye_crop_box, sample_crop_jitter
from nodgaze.eyes.eyeball import (CAMERA_DISTANCE_MM, FOCAL_PX, FULL_HW, R_ASSET_HEAD, eyeball_rotation,
                                  optical_axis_pitchyaw)
from nodgaze.eyes.layout import (CARUNCLE, EYE_CORNERS, LIMBUS, MARGIN, NUM_CARUNCLE, NUM_CLGM_LANDMARKS,
                                 NUM_LANDMARKS, NUM_LIMBUS, NUM_MARGIN)
from nodgaze.eyes.segmentation import IRIS, SCLERA, SKIN, segmentation_from_landmarks

__all__ = ["CAMERA_DISTANCE_MM", "CARUNCLE", "EYE_CORNERS", "FOCAL_PX", "FULL_HW", "IRIS", "LIMBUS", "MARGIN",
           "NUM_CARUNCLE", "NUM_CLGM_LANDMARKS", "NUM_LANDMARKS", "NUM_LIMBUS", "NUM_MARGIN", "R_ASSET_HEAD",
           "SCLERA", "SKIN", "crop_eye", "eye_crop_box", "eyeball_rotation", "optical_axis_pitchyaw",
           "sample_crop_jitter", "segmentation_from_landmarks"]
