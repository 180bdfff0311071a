"""Depth-image geometry shared by ICP, KLT, fitting and reconstruction (thesis §3.4-3.5).

Camera frame and units follow docs/conventions.md (OpenCV, mm). A depth image ``(H, W)`` holds z in mm, 0 = none.

- :class:`DepthMap`: a depth image with its intrinsics and sparse, vectorised look-ups of back-projected
  points and normals at given pixels (the normals are the cross product of the back-projections of the
  left/right and up/down neighbours, so only the pixels ICP asks for are computed).
- :func:`backproject`, :func:`depth_normals`: the dense versions over the whole image.
- :func:`render_mesh`: ray-cast a triangle mesh (Open3D ``RaycastingScene``) to depth + colour: the
  synthetic depth image **s** of the pose bias correction (§3.5.4), the tests and the benchmark.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DepthMap", "backproject", "depth_normals", "project", "render_mesh", "valid_intrinsics"]


def valid_intrinsics(K) -> bool:
    """True for a finite ``(3, 3)`` pinhole matrix with positive focal lengths and last row (0, 0, 1)."""
    K = np.asarray(K, dtype=np.float64)
    return (K.shape == (3, 3) and bool(np.all(np.isfinite(K))) and K[0, 0] > 0 and K[1, 1] > 0
            and np.allclose(K[2], [0.0, 0.0, 1.0]))


def project(points: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Camera points ``(..., 3)`` -> pixels ``(..., 2)`` (z must be > 0 where the result is used)."""
    z = points[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = K[0, 0] * points[..., 0] / z + K[0, 2]
        v = K[1, 1] * points[..., 1] / z + K[1, 2]
    return np.stack([u, v], axis=-1)


def backproject(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Depth ``(H, W)`` -> camera points ``(H, W, 3)`` (zeros where there is no depth)."""
    H, W = depth.shape
    u = np.arange(W, dtype=np.float32)
    v = np.arange(H, dtype=np.float32)
    z = depth.astype(np.float32)
    x = (u[None, :] - K[0, 2]) / K[0, 0] * z
    y = (v[:, None] - K[1, 2]) / K[1, 1] * z
    return np.stack([x, y, z], axis=-1)


def _cross_normals(c, l, r, u, d, max_jump_mm):
    """Normals from the centre/left/right/up/down back-projections ``(..., 3)``; zero where invalid."""
    a, b = r - l, d - u
    n = np.cross(a, b)
    zmin = np.minimum(np.minimum(np.minimum(l[..., 2], r[..., 2]), np.minimum(u[..., 2], d[..., 2])), c[..., 2])
    valid = (zmin > 0) & (np.abs(a[..., 2]) < max_jump_mm) & (np.abs(b[..., 2]) < max_jump_mm)
    norm = np.sqrt(np.einsum("...i,...i->...", n, n))
    valid &= norm > 0
    # unit length, oriented towards the camera (a visible surface faces the viewer)
    sign = np.where(np.einsum("...i,...i->...", n, c) > 0, -1.0, 1.0)
    n *= (np.where(valid, sign, 0.0) / np.where(norm > 0, norm, 1.0))[..., None]
    return n, valid


def depth_normals(depth: np.ndarray, K: np.ndarray, step: int = 2, max_jump_mm: float = 30.0) -> np.ndarray:
    """Dense normals ``(H, W, 3)`` of a depth image (cross product of neighbour back-projections ``step``
    pixels away); zero where a neighbour is missing or across a depth jump."""
    P = backproject(depth, K)
    H, W = depth.shape
    pad = np.pad(P, ((step, step), (step, step), (0, 0)))
    c = pad[step:step + H, step:step + W]
    l, r = pad[step:step + H, :W], pad[step:step + H, 2 * step:]
    u, d = pad[:H, step:step + W], pad[2 * step:, step:step + W]
    return _cross_normals(c, l, r, u, d, max_jump_mm)[0]


class DepthMap:
    """A depth image ``(H, W)`` mm with intrinsics ``K``, answering sparse point/normal queries.

    ``normal_step`` is the neighbour distance (pixels) of the normal estimate; ``max_jump_mm`` rejects
    normals across depth discontinuities.
    """

    def __init__(self, depth: np.ndarray, K: np.ndarray, normal_step: int = 2, max_jump_mm: float = 30.0):
        self.depth = np.ascontiguousarray(depth, dtype=np.float32)
        self.K = np.asarray(K, dtype=np.float64)
        self.H, self.W = self.depth.shape
        self.normal_step = int(normal_step)
        self.max_jump_mm = float(max_jump_mm)
        self._fx, self._fy, self._cx, self._cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        self._flat = self.depth.reshape(-1)
        self._xf = (np.arange(self.W) - self._cx) / self._fx  # x = xf[u] z, y = yf[v] z
        self._yf = (np.arange(self.H) - self._cy) / self._fy

    def _point(self, ui: np.ndarray, vi: np.ndarray) -> np.ndarray:
        out = np.empty((len(ui), 3))
        z = out[:, 2]
        z[:] = np.take(self._flat, vi * self.W + ui)
        np.multiply(np.take(self._xf, ui), z, out=out[:, 0])
        np.multiply(np.take(self._yf, vi), z, out=out[:, 1])
        return out

    def pixels(self, uv: np.ndarray, margin: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nearest integer pixels of ``uv (M, 2)`` and a mask of those inside the image by ``margin``."""
        with np.errstate(invalid="ignore"):
            u = np.rint(uv[:, 0])
            v = np.rint(uv[:, 1])
            inside = (u >= margin) & (u < self.W - margin) & (v >= margin) & (v < self.H - margin)
        ui = np.where(inside, u, margin).astype(np.intp)
        vi = np.where(inside, v, margin).astype(np.intp)
        return ui, vi, inside

    def points_at(self, uv: np.ndarray, margin: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Back-projected points ``(M, 3)`` at pixels ``uv (M, 2)`` and a validity mask (inside, depth > 0)."""
        ui, vi, ok = self.pixels(uv, margin)
        p = self._point(ui, vi)
        return p, ok & (p[:, 2] > 0)

    def normals_at_pixels(self, ui: np.ndarray, vi: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normals ``(M, 3)`` and validity at integer pixels at least ``normal_step`` inside the image;
        ``centre``: the back-projections there."""
        s = self.normal_step
        return _cross_normals(centre, self._point(ui - s, vi), self._point(ui + s, vi), self._point(ui, vi - s),
                              self._point(ui, vi + s), self.max_jump_mm)

    def points_normals_at(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points, normals ``(M, 3)`` and validity at pixels ``uv``; normals from neighbour cross products."""
        ui, vi, ok = self.pixels(uv, margin=self.normal_step)
        c = self._point(ui, vi)
        n, valid = self.normals_at_pixels(ui, vi, c)
        return c, n, ok & valid

    def valid_fraction(self) -> float:
        return float(np.count_nonzero(self.depth > 0)) / self.depth.size


def render_mesh(vertices_cam: np.ndarray, triangles: np.ndarray, K: np.ndarray, width: int, height: int,
                vertex_colors: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Ray-cast a mesh given in camera coordinates (mm) -> ``(depth (H, W) float32 mm, rgb (H, W, 3) uint8)``.

    Colour: ``vertex_colors (N, 3)`` in [0, 1] interpolated with the hit's barycentric coordinates and
    shaded by the surface normal; background 0. Uses Open3D's ``RaycastingScene``.
    """
    # in function: open3d adds ~1.0 s to start-up (python -X importtime)
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(vertices_cam, dtype=np.float32)),
                        o3d.core.Tensor(np.asarray(triangles, dtype=np.uint32)))
    u, v = np.meshgrid(np.arange(width, dtype=np.float32), np.arange(height, dtype=np.float32))
    d = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], axis=-1)
    rays = np.concatenate([np.zeros_like(d), d], axis=-1).reshape(-1, 6)
    ans = scene.cast_rays(o3d.core.Tensor(rays.astype(np.float32)))
    t = ans["t_hit"].numpy().reshape(height, width)
    hit = np.isfinite(t)
    depth = np.where(hit, t, 0.0).astype(np.float32)  # ray direction has z = 1, so t is the depth
    rgb = np.zeros((height, width, 3), dtype=np.uint8)
    if vertex_colors is not None:
        prim = ans["primitive_ids"].numpy().reshape(height, width)[hit].astype(np.int64)
        bary = ans["primitive_uvs"].numpy().reshape(height, width, 2)[hit]
        normals = ans["primitive_normals"].numpy().reshape(height, width, 3)[hit]
        tri = np.asarray(triangles)[prim]
        col = np.asarray(vertex_colors, dtype=np.float64)
        c = (col[tri[:, 0]] * (1 - bary[:, :1] - bary[:, 1:]) + col[tri[:, 1]] * bary[:, :1]
             + col[tri[:, 2]] * bary[:, 1:])
        shade = 0.35 + 0.65 * np.abs(normals[:, 2:3])
        rgb[hit] = np.clip(c * shade * 255.0, 0, 255).astype(np.uint8)
    return depth, rgb
