"""Data normalisation of eye images (Sugano et al. 2014; Zhang et al. 2018), used to rectify Eyediap eyes
to a frontal, fixed-distance virtual camera (thesis §5.7.1, after Funes-Mora and Odobez 2016).

The virtual camera looks at the eye centre ``e`` (camera frame, mm) from ``distance_norm`` mm, its x axis
in the plane of the head's x axis: ``z = e / |e|``, ``y = z x x_head``, ``x = y x z``,
``R_norm = [x; y; z]``; the image warp is ``W = K_norm diag(1, 1, d_n / |e|) R_norm K^-1`` (a
homography, :func:`cv2.warpPerspective`), labels rotate with ``R_norm`` (gaze ``R_norm g``, head
``R_norm R_cam_head``).
"""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np


class NormalizedEye(NamedTuple):
    image: np.ndarray  # (H, W) or (H, W, 3) uint8
    R_norm_cam: np.ndarray  # (3, 3): camera frame -> normalized camera frame
    K_norm: np.ndarray  # (3, 3) intrinsics of the virtual camera
    warp: np.ndarray  # (3, 3) homography original image -> normalized image


def normalization_rotation(center_cam, R_cam_head) -> np.ndarray:
    """``R_norm_cam`` (3, 3) of the virtual camera looking at ``center_cam`` (3,), roll from the head x axis."""
    z = np.asarray(center_cam, dtype=np.float64)
    z = z / np.linalg.norm(z)
    x_head = np.asarray(R_cam_head, dtype=np.float64)[:, 0]
    y = np.cross(z, x_head)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    x /= np.linalg.norm(x)
    return np.stack([x, y, z])


def normalize_eye(image: np.ndarray, K_cam, center_cam, R_cam_head, out_hw=(36, 60),
                  focal_norm: float = 960.0, distance_norm: float = 600.0) -> NormalizedEye:
    """Warp ``image`` so the eye at ``center_cam`` (mm) is seen by the normalized camera (module docstring)."""
    h, w = int(out_hw[0]), int(out_hw[1])
    center = np.asarray(center_cam, dtype=np.float64)
    R_n = normalization_rotation(center, R_cam_head)
    S = np.diag([1.0, 1.0, distance_norm / np.linalg.norm(center)])
    K_n = np.array([[focal_norm, 0.0, w / 2.0], [0.0, focal_norm, h / 2.0], [0.0, 0.0, 1.0]])
    W = K_n @ S @ R_n @ np.linalg.inv(np.asarray(K_cam, dtype=np.float64))
    out = cv2.warpPerspective(image, W, (w, h), flags=cv2.INTER_LINEAR)
    return NormalizedEye(out, R_n, K_n, W)
