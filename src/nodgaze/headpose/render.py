"""Render a textured 3DMM face with a known pose to an :class:`RGBDFrame` — the tracker's own fixture for
tests and ``benchmarks/bench_headfusion.py`` (noise-free, face mesh only, static textured background
plane). The full synthetic RGB-D generator (head, hair, torso, sensor noise, trajectories) is
``nodgaze.synth.rgbd``.
"""

from __future__ import annotations

import cv2
import numpy as np

from nodgaze.headpose.depth import project, render_mesh
from nodgaze.headpose.facemodel import FaceModel
from nodgaze.headpose.types import RGBDFrame, RGBDSequence

__all__ = ["vertex_texture", "render_face_frame", "render_face_sequence", "default_intrinsics"]


def default_intrinsics(width: int = 640, height: int = 480) -> np.ndarray:
    """Kinect-like intrinsics (f = 575 px at 640x480), scaled to ``width``."""
    f = 575.0 * width / 640.0
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def vertex_texture(fm: FaceModel, seed: int = 0, smooth: int = 3) -> np.ndarray:
    """Per-vertex colours ``(N, 3)`` in [0.3, 1]: random, averaged ``smooth`` times with the mesh
    neighbours so that LK finds structure a few pixels wide."""
    rng = np.random.default_rng(seed)
    col = rng.random((fm.n_vertices, 3))
    tri = fm.triangles
    for _ in range(smooth):
        acc = np.zeros_like(col)
        cnt = np.zeros(len(col))
        for c in range(3):
            np.add.at(acc, tri[:, c], col[tri[:, (c + 1) % 3]])
            np.add.at(cnt, tri[:, c], 1.0)
        col = 0.5 * col + 0.5 * acc / np.maximum(cnt, 1.0)[:, None]
    col = (col - col.min(0)) / np.maximum(col.max(0) - col.min(0), 1e-9)
    return 0.3 + 0.7 * col


def _background(width, height, seed):
    rng = np.random.default_rng(seed + 1)
    return cv2.GaussianBlur((rng.random((height, width, 3)) * 255).astype(np.uint8), (5, 5), 1.5)


def render_face_frame(fm: FaceModel, vertices: np.ndarray, R: np.ndarray, t: np.ndarray, K: np.ndarray,
                      width: int, height: int, index: int = 0, colors: np.ndarray | None = None,
                      background: np.ndarray | None = None, background_depth_mm: float = 1300.0) -> RGBDFrame:
    """One frame of the face ``vertices (N, 3)`` (head frame) at pose ``X_cam = R X + t``; depth of the
    background plane ``background_depth_mm`` (0 = no background); ``landmarks_2d`` = projected iBUG points."""
    colors = vertex_texture(fm) if colors is None else colors
    bg = _background(width, height, 0) if background is None else background
    depth, rgb = render_mesh(vertices @ np.asarray(R).T + t, fm.triangles, K, width, height, colors)
    hit = depth > 0
    rgb[~hit] = bg[~hit]
    depth = np.where(hit, depth, np.float32(background_depth_mm)).astype(np.float32)
    lm2 = project(fm.landmarks_68(vertices) @ np.asarray(R).T + t, K)
    return RGBDFrame(index=index, time_s=index / 30.0, rgb=rgb, depth=depth, K=np.asarray(K, float),
                     landmarks_2d=lm2, source="nodgaze.headpose.render")


def render_face_sequence(fm: FaceModel, vertices: np.ndarray, poses: list, K: np.ndarray, width: int, height: int,
                         seed: int = 0, background_depth_mm: float = 1300.0, name: str = "rendered") -> RGBDSequence:
    """Frames for ``poses`` (list of ``(R, t)``) with ground truth ``gt_R, gt_t``."""
    colors = vertex_texture(fm, seed)
    bg = _background(width, height, seed)
    frames = [render_face_frame(fm, vertices, R, t, K, width, height, i, colors, bg, background_depth_mm)
              for i, (R, t) in enumerate(poses)]
    return RGBDSequence(name=name, frames=frames, gt_R=np.stack([np.asarray(p[0], float) for p in poses]),
                        gt_t=np.stack([np.asarray(p[1], float) for p in poses]))
