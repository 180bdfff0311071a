"""Eyeball geometry and the eye camera of UnityEyes-style renders (thesis §2.3.4, §5.5).

*Asset frame*: that of the UnityEyes files (z up, the eye looks along -y, eyeball centre at the
origin), millimetres. *Head frame*: docs/conventions.md (x across the face, y up, z out of the face),
related by ``X_asset = R_ASSET_HEAD @ X_head``. The eye camera sits ``CAMERA_DISTANCE_MM`` from the
eyeball centre and looks at it; it images the eye into a ``FULL_HW`` virtual image with focal
``FOCAL_PX``, the eyeball centre projecting to the image centre.
"""

from __future__ import annotations

import numpy as np

from nodgaze.geometry import rot_x, rot_z, vector_to_pitchyaw

__all__ = ["CAMERA_DISTANCE_MM", "FULL_HW", "FOCAL_PX", "R_ASSET_HEAD", "eyeball_rotation",
           "optical_axis_pitchyaw"]

CAMERA_DISTANCE_MM = 100.0  # UnityEyes: 10 units (cm) from the eyeball centre
FULL_HW = (480, 640)        # UnityEyes default capture size
FOCAL_PX = 500.0            # eye width ~120 px in the full image, like UnityEyes renders
R_ASSET_HEAD = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def eyeball_rotation(pitch, yaw) -> np.ndarray:
    """Eyeball rotation ``(..., 3, 3)`` in the asset frame for an eye-in-head pitch/yaw (radians).

    ``R_eye @ (0, -1, 0)`` is the optical axis; seen by a frontal camera it has exactly this pitch/yaw
    in the project's gaze convention (tested).
    """
    return rot_z(-np.asarray(yaw, dtype=np.float64)) @ rot_x(-np.asarray(pitch, dtype=np.float64))


def optical_axis_pitchyaw(R_cam_head: np.ndarray, eye_pitchyaw: np.ndarray) -> np.ndarray:
    """Camera-frame pitch/yaw ``(..., 2)`` of an eye-in-head direction ``eye_pitchyaw (..., 2)``."""
    R_ca = np.asarray(R_cam_head) @ R_ASSET_HEAD.T
    eye_pitchyaw = np.asarray(eye_pitchyaw, dtype=np.float64)
    v = R_ca @ eyeball_rotation(eye_pitchyaw[..., 0], eye_pitchyaw[..., 1]) @ np.array([0.0, -1.0, 0.0])
    return vector_to_pitchyaw(v)
