"""Conventions of the whole project, in one place (docs/conventions.md). Everything else imports these.

Camera frame
    OpenCV: x right, y down, z forward; 3D positions in millimetres.

Head pose
    ``R_cam_head, t_cam_head`` with ``X_cam = R_cam_head @ X_head + t_cam_head``. The head frame is the
    3DMM's own (x across the face, y up, z out of the face), so a face looking straight into the camera
    has ``R_cam_head = FRONTAL_R = diag(1, -1, -1)``.

    Head yaw, pitch, roll are the angles of ``R_cam_head`` relative to that frontal pose, decomposed as

        R_cam_head = FRONTAL_R @ Ry(-yaw) @ Rx(-pitch) @ Rz(roll)

    (intrinsic y-x'-z'': yaw about the head y axis first, then pitch about the head x axis — a nod —,
    then roll about the face direction). The signs are chosen so that the face direction
    ``R_cam_head[:, 2]`` has exactly the gaze pitch/yaw below: positive head pitch = face turned up,
    positive head yaw = face turned towards the camera's -x (image left), like a positive gaze yaw.
    Positive roll rotates the head about its own z (out-of-face) axis counter-clockwise as seen by the
    face's owner looking out.

Gaze
    Unit vector in the camera (or normalized-camera) frame; pitch/yaw in radians:
    ``pitch = asin(-g_y)``, ``yaw = atan2(-g_x, -g_z)`` (MPIIGaze / ETH-XGaze). A gaze towards the camera
    has ``g_z < 0``; ``pitchyaw_to_vector`` is the exact inverse. Angular error = angle between unit
    vectors, in degrees.

Head pose for eye-image models
    A 2-vector ``(pitch, yaw)`` of the face direction, ``head_pitchyaw = vector_to_pitchyaw(R[:, 2])``
    (:func:`rotation_to_head_pitchyaw`), in the same (normalized) camera frame as the gaze.

Angles are radians inside; degrees only at the edges (configs, reports, CSV summaries). Functions here
take numpy arrays with leading batch dimensions ``(..., 3)``, ``(..., 3, 3)``; torch twins with
gradients live in :mod:`nodgaze.geometry.torch`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = [
    "FRONTAL_R",
    "pitchyaw_to_vector",
    "vector_to_pitchyaw",
    "angular_error_deg",
    "pitchyaw_angular_error_deg",
    "rot_x",
    "rot_y",
    "rot_z",
    "euler_to_rotation_matrix",
    "rotation_matrix_to_euler",
    "rotation_to_head_pitchyaw",
    "rodrigues_to_rotation_matrix",
    "rotation_matrix_to_rodrigues",
    "orthonormalize",
    "is_rotation_matrix",
    "rotation_angle_deg",
    "relative_rotation_angle_deg",
    "rigid_fit",
]

FRONTAL_R = np.diag([1.0, -1.0, -1.0])


def _as_array(x, last: tuple[int, ...], name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim < len(last) or a.shape[a.ndim - len(last):] != last:
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, last))}), got {a.shape}")
    return a


def pitchyaw_to_vector(pitchyaw) -> np.ndarray:
    """Gaze (or face direction) pitch/yaw in radians ``(..., 2)`` -> unit vector ``(..., 3)`` (docs/conventions.md)."""
    py = _as_array(pitchyaw, (2,), "pitchyaw")
    p, y = py[..., 0], py[..., 1]
    return np.stack([-np.cos(p) * np.sin(y), -np.sin(p), -np.cos(p) * np.cos(y)], axis=-1)


def vector_to_pitchyaw(vector) -> np.ndarray:
    """Vector ``(..., 3)`` (any non-zero length) -> pitch/yaw ``(..., 2)`` radians (docs/conventions.md)."""
    v = _as_array(vector, (3,), "vector")
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n == 0) or not np.all(np.isfinite(n)):
        raise ValueError("vector must be finite and non-zero")
    v = v / n
    pitch = np.arcsin(np.clip(-v[..., 1], -1.0, 1.0))
    yaw = np.arctan2(-v[..., 0], -v[..., 2])
    return np.stack([pitch, yaw], axis=-1)


def angular_error_deg(a, b) -> np.ndarray:
    """Angle in degrees between vectors ``(..., 3)`` (normalised here; numerically safe near 0°)."""
    a = _as_array(a, (3,), "a")
    b = _as_array(b, (3,), "b")
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    # atan2 of |a x b| and a.b keeps precision for small angles, unlike acos.
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))


def pitchyaw_angular_error_deg(a, b) -> np.ndarray:
    """Angular error in degrees between two pitch/yaw arrays ``(..., 2)``."""
    return angular_error_deg(pitchyaw_to_vector(a), pitchyaw_to_vector(b))


def rot_x(angle) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` about x by ``angle`` radians (right-handed)."""
    a = np.asarray(angle, dtype=np.float64)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([o, z, z, z, c, -s, z, s, c], axis=-1).reshape(a.shape + (3, 3))


def rot_y(angle) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` about y by ``angle`` radians (right-handed)."""
    a = np.asarray(angle, dtype=np.float64)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([c, z, s, z, o, z, -s, z, c], axis=-1).reshape(a.shape + (3, 3))


def rot_z(angle) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` about z by ``angle`` radians (right-handed)."""
    a = np.asarray(angle, dtype=np.float64)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([c, -s, z, s, c, z, z, z, o], axis=-1).reshape(a.shape + (3, 3))


def euler_to_rotation_matrix(yaw, pitch, roll) -> np.ndarray:
    """Head yaw, pitch, roll (radians, broadcastable) -> ``R_cam_head`` ``(..., 3, 3)``.

    ``R_cam_head = FRONTAL_R @ Ry(-yaw) @ Rx(-pitch) @ Rz(roll)`` (module docstring).
    """
    yaw, pitch, roll = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (yaw, pitch, roll)))
    return FRONTAL_R @ rot_y(-yaw) @ rot_x(-pitch) @ rot_z(roll)


def rotation_matrix_to_euler(R_cam_head) -> np.ndarray:
    """``R_cam_head`` ``(..., 3, 3)`` -> ``(..., 3)`` array of (yaw, pitch, roll) radians.

    Inverse of :func:`euler_to_rotation_matrix`; yaw in (-pi, pi], pitch in [-pi/2, pi/2], roll in
    (-pi, pi]. At the gimbal lock (|pitch| = 90°) roll is set to 0.
    """
    R = _as_array(R_cam_head, (3, 3), "R_cam_head")
    M = FRONTAL_R @ R  # = Ry(-yaw) Rx(-pitch) Rz(roll); FRONTAL_R is its own inverse
    # For Ry(a) Rx(b) Rz(c): M[1,2] = -sin b, M[0,2] = sin a cos b, M[2,2] = cos a cos b,
    # M[1,0] = cos b sin c, M[1,1] = cos b cos c.
    b = np.arcsin(np.clip(-M[..., 1, 2], -1.0, 1.0))
    cb = np.cos(b)
    lock = cb < 1e-9
    a = np.where(lock, np.arctan2(-M[..., 2, 0], M[..., 0, 0]), np.arctan2(M[..., 0, 2], M[..., 2, 2]))
    c = np.where(lock, 0.0, np.arctan2(M[..., 1, 0], M[..., 1, 1]))
    return np.stack([-a, -b, c], axis=-1)


def rotation_to_head_pitchyaw(R_cam_head) -> np.ndarray:
    """Face direction of ``R_cam_head`` ``(..., 3, 3)`` as pitch/yaw ``(..., 2)`` (the eye models' head pose)."""
    R = _as_array(R_cam_head, (3, 3), "R_cam_head")
    return vector_to_pitchyaw(R[..., :, 2])


def rodrigues_to_rotation_matrix(rvec) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` (axis * angle, radians) -> matrices ``(..., 3, 3)``."""
    r = _as_array(rvec, (3,), "rvec")
    return Rotation.from_rotvec(r.reshape(-1, 3)).as_matrix().reshape(r.shape[:-1] + (3, 3))


def rotation_matrix_to_rodrigues(R) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` -> rotation vectors ``(..., 3)``."""
    R = _as_array(R, (3, 3), "R")
    return Rotation.from_matrix(R.reshape(-1, 3, 3)).as_rotvec().reshape(R.shape[:-2] + (3,))


def orthonormalize(R) -> np.ndarray:
    """Nearest rotation matrix ``(..., 3, 3)`` in the Frobenius norm (SVD, det = +1)."""
    R = _as_array(R, (3, 3), "R")
    U, _, Vt = np.linalg.svd(R)
    d = np.sign(np.linalg.det(U @ Vt))
    D = np.ones(R.shape[:-2] + (3,))
    D[..., 2] = d
    return (U * D[..., None, :]) @ Vt


def is_rotation_matrix(R, atol: float = 1e-4) -> np.ndarray:
    """Boolean ``(...)``: orthonormal with determinant +1 within ``atol``."""
    R = _as_array(R, (3, 3), "R")
    eye = np.eye(3)
    ortho = np.all(np.abs(np.swapaxes(R, -1, -2) @ R - eye) < atol, axis=(-1, -2))
    return ortho & (np.abs(np.linalg.det(R) - 1.0) < atol)


def rotation_angle_deg(R) -> np.ndarray:
    """Rotation angle in degrees of ``R`` ``(..., 3, 3)`` (geodesic distance to the identity).

    ``atan2(|axis part|, cos part)`` keeps full precision near 0° and 180°, where ``acos`` of the trace
    loses it.
    """
    R = _as_array(R, (3, 3), "R")
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    skew = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    return np.degrees(np.arctan2(np.linalg.norm(skew, axis=-1) / 2.0, c))


def relative_rotation_angle_deg(R_a, R_b) -> np.ndarray:
    """Geodesic angle in degrees between rotations ``R_a`` and ``R_b`` ``(..., 3, 3)``."""
    R_a = _as_array(R_a, (3, 3), "R_a")
    R_b = _as_array(R_b, (3, 3), "R_b")
    return rotation_angle_deg(np.swapaxes(R_a, -1, -2) @ R_b)


def rigid_fit(src, dst, weights=None) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rigid transform with ``dst ≈ R @ src + t`` (Kabsch/Umeyama without scale).

    ``src, dst``: ``(N, 3)`` with N >= 3 non-collinear points; ``weights``: optional ``(N,)`` >= 0.
    Returns ``(R (3, 3), t (3,))``.
    """
    src = _as_array(src, (3,), "src").reshape(-1, 3)
    dst = _as_array(dst, (3,), "dst").reshape(-1, 3)
    if src.shape != dst.shape or src.shape[0] < 3:
        raise ValueError(f"rigid_fit needs two (N, 3) arrays with N >= 3, got {src.shape} and {dst.shape}")
    w = np.ones(len(src)) if weights is None else np.asarray(weights, dtype=np.float64).reshape(-1)
    if w.shape[0] != src.shape[0] or np.any(w < 0) or w.sum() <= 0:
        raise ValueError("weights must be (N,), non-negative, with a positive sum")
    w = w / w.sum()
    mu_s = w @ src
    mu_d = w @ dst
    H = (src - mu_s).T @ ((dst - mu_d) * w[:, None])
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, mu_d - R @ mu_s
