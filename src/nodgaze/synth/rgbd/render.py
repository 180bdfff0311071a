"""Ray-cast RGB-D rendering and a Kinect-like depth sensor model (docs/headpose.md synthetic RGB-D).

Rendering casts one ray per pixel through Open3D's RaycastingScene (a BVH over the frame's triangles;
640x480 in tens of milliseconds on a CPU). Rays have unit z component, so the hit distance *is* the
depth z of the OpenCV camera frame. Colour = albedo x (ambient + Lambert) of smooth vertex normals, plus a
little sensor noise; the albedo is per-vertex (barycentric), or, for a mesh with a texture (``Mesh.texture``:
an image, ``tex_uv`` per-vertex pixel coordinates in it, ``tex_weight`` per vertex), the texture sampled
bilinearly at the interpolated coordinates and blended with the per-vertex albedo by the interpolated
weight (the photo-textured scanned head, :func:`nodgaze.synth.rgbd.identity.scan_photo_texture`).

Depth sensor (Kinect v1, the BIWI sensor): axial noise sigma_z = 1.425e-6 z^2 mm (Khoshelham & Elberink
2012), disparity quantisation to 1/8 pixel with focal 580 px and baseline 75 mm (the 2 mm depth steps
of the real BIWI frame at 0.8 m), holes at depth discontinuities (projector shadow), at grazing angles,
on dark hair (low IR return), random dropouts, and outside the 0.4-4 m range; stored as whole mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["Mesh", "Camera", "render", "kinect_depth", "point_visibility"]


@dataclass
class Mesh:
    """Triangles in camera coordinates with per-vertex albedo ``(V, 3)`` in [0, 1] and a label id;
    optionally a texture (``texture (h, w, 3)`` float in [0, 1], ``tex_uv (V, 2)`` pixel coordinates in it,
    ``tex_weight (V,)`` in [0, 1]: 1 = the texture, 0 = the per-vertex albedo). One texture per render."""

    V: np.ndarray
    F: np.ndarray
    albedo: np.ndarray
    label: int = 0
    texture: np.ndarray | None = None
    tex_uv: np.ndarray | None = None
    tex_weight: np.ndarray | None = None


@dataclass
class Camera:
    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def ray_dirs(self) -> np.ndarray:
        """``(H, W, 3)`` float32 ray directions with z = 1 (so hit distance = depth)."""
        u, v = np.meshgrid(np.arange(self.width), np.arange(self.height))
        return np.stack([(u - self.cx) / self.fx, (v - self.cy) / self.fy, np.ones_like(u, float)], -1).astype(np.float32)


def _normals(V, F):
    """Area-weighted unit vertex normals (bincount accumulation: much faster than ufunc.at)."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    idx = F.ravel()
    rep = np.repeat(fn, 3, axis=0)
    n = np.stack([np.bincount(idx, rep[:, k], minlength=len(V)) for k in range(3)], -1)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def _bilinear(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``img (h, w, C)`` sampled bilinearly at pixel coordinates ``(x, y)`` (pixel centres at integers; the
    border replicated)."""
    h, w = img.shape[:2]
    x = np.clip(x, 0.0, w - 1.0)
    y = np.clip(y, 0.0, h - 1.0)
    x0 = np.minimum(np.floor(x).astype(np.int64), w - 2)
    y0 = np.minimum(np.floor(y).astype(np.int64), h - 2)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    top = img[y0, x0] * (1 - fx) + img[y0, x0 + 1] * fx
    bot = img[y0 + 1, x0] * (1 - fx) + img[y0 + 1, x0 + 1] * fx
    return (top * (1 - fy) + bot * fy).astype(np.float32)


_NOISE = None


def render(meshes: list[Mesh], cam: Camera, rays: np.ndarray | None = None, light_dir=(-0.3, -0.5, -0.8),
           ambient: float = 0.35, rng: np.random.Generator | None = None, background=None):
    """Render ``meshes`` -> ``(rgb (H, W, 3) uint8, depth (H, W) float32 mm (0 = nothing), label (H, W) int16
    (-1 = nothing), normal (H, W, 3) float32 camera frame, scene)``. ``light_dir`` points from the light
    towards the scene (camera frame). All meshes go into one triangle soup so that shading is one
    vectorised pass over the hit pixels. ``background``: the first four outputs of an earlier
    ``render`` of the static background (without noise), composited behind the meshes — shading the
    static wall once instead of every frame is most of the speed."""
    # in function: open3d adds ~1.0 s to start-up (python -X importtime)
    import open3d as o3d

    H, W = cam.height, cam.width
    rays = cam.ray_dirs() if rays is None else rays
    off = np.cumsum([0] + [len(m.V) for m in meshes])
    V = np.vstack([m.V for m in meshes]).astype(np.float32)
    F = np.vstack([m.F + o for m, o in zip(meshes, off[:-1])]).astype(np.int64)
    # albedo and normal side by side: one gather per triangle corner
    AN = np.hstack([np.vstack([m.albedo for m in meshes]), np.vstack([_normals(m.V, m.F) for m in meshes])])
    textures = {id(m.texture): m.texture for m in meshes if m.texture is not None}
    if len(textures) > 1:
        raise ValueError("render: at most one texture image per render (the meshes carry different ones)")
    texture = next(iter(textures.values()), None)
    if texture is not None:  # texture coordinates and weight ride along with albedo and normal
        AN = np.hstack([AN, np.vstack([np.column_stack([m.tex_uv, m.tex_weight]) if m.texture is not None
                                       else np.zeros((len(m.V), 3)) for m in meshes])])
    AN = AN.astype(np.float32)
    tri_label = np.concatenate([np.full(len(m.F), m.label, np.int16) for m in meshes])
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(V), o3d.core.Tensor(F.astype(np.uint32)))
    r = np.concatenate([np.zeros((H, W, 3), np.float32), rays], -1).reshape(-1, 6)
    ans = scene.cast_rays(o3d.core.Tensor(r))
    t = ans["t_hit"].numpy()
    hit = np.isfinite(t)
    sel = np.flatnonzero(hit)
    pid = ans["primitive_ids"].numpy()[sel].astype(np.int64)
    uv = ans["primitive_uvs"].numpy()[sel]
    tri = F[pid]
    w1, w2 = uv[:, 0:1], uv[:, 1:2]
    an = AN[tri[:, 0]]
    an += w1 * (AN[tri[:, 1]] - an) + w2 * (AN[tri[:, 2]] - an)
    alb, n = an[:, :3], an[:, 3:6]
    if texture is not None:
        w = np.clip(an[:, 8:9], 0.0, 1.0)
        tw = w[:, 0] > 0
        if tw.any():
            alb[tw] += w[tw] * (_bilinear(texture, an[tw, 6], an[tw, 7]) - alb[tw])
    n /= np.maximum(np.sqrt((n * n).sum(1, keepdims=True)), 1e-9)
    L = -np.asarray(light_dir, np.float32)
    L /= np.linalg.norm(L)
    d = rays.reshape(-1, 3)[sel]
    d = d / np.sqrt((d * d).sum(1, keepdims=True))
    lam = np.clip(n @ L, 0.0, 1.0)[:, None]
    # a weak fill light from the camera keeps the turned-away side readable
    fill = np.clip(-(n * d).sum(1), 0.0, 1.0)[:, None]
    if background is not None:
        img = background[0].reshape(-1, 3).astype(np.float32) / 255.0
    else:
        img = np.zeros((H * W, 3), np.float32)
    img[sel] = alb * (ambient + 0.55 * lam + 0.2 * fill)
    if rng is not None:
        # sensor noise: a cached noise field, shifted randomly each frame (drawing 1M normals per frame
        # costs more than the ray casting)
        global _NOISE
        if _NOISE is None or _NOISE.shape[0] < img.size:
            _NOISE = np.random.default_rng(12345).standard_normal(2 * img.size, dtype=np.float32) * 0.008
        k = int(rng.integers(0, _NOISE.shape[0] - img.size))
        img += _NOISE[k:k + img.size].reshape(img.shape)
    rgb = (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8).reshape(H, W, 3)
    if background is not None:
        depth = background[1].reshape(-1).copy()
        label = background[2].reshape(-1).copy()
        normal = background[3].reshape(-1, 3).copy()
    else:
        depth = np.zeros(H * W, np.float32)
        label = np.full(H * W, -1, np.int16)
        normal = np.zeros((H * W, 3), np.float32)
    depth[sel] = t[sel]
    depth = depth.reshape(H, W)
    label[sel] = tri_label[pid]
    normal[sel] = n
    return rgb, depth, label.reshape(H, W), normal.reshape(H, W, 3), scene


def point_visibility(scene, points: np.ndarray, tol_mm: float = 4.0) -> np.ndarray:
    """``(N,)`` bool: camera-frame ``points`` are the first surface hit along their camera ray."""
    # in function: open3d adds ~1.0 s to start-up (python -X importtime)
    import open3d as o3d

    p = np.asarray(points, np.float64)
    ok = np.isfinite(p).all(1) & (p[:, 2] > 1.0)
    d = np.where(ok[:, None], p / np.where(ok, p[:, 2], 1.0)[:, None], [0, 0, 1.0])
    r = np.concatenate([np.zeros_like(d), d], 1).astype(np.float32)
    t = scene.cast_rays(o3d.core.Tensor(r))["t_hit"].numpy()
    return ok & (t >= p[:, 2] - tol_mm)


def kinect_depth(depth: np.ndarray, normal: np.ndarray, rays: np.ndarray, rng: np.random.Generator,
                 hair_mask: np.ndarray | None = None, noise_scale: float = 1.0, hole_scale: float = 1.0,
                 focal: float = 580.0, baseline_mm: float = 75.0, z_range=(400.0, 4000.0)) -> np.ndarray:
    """Kinect-v1-like depth ``(H, W)`` float32 whole mm from an ideal depth image (module docstring)."""
    z = depth.astype(np.float64).copy()
    valid = (z > z_range[0]) & (z < z_range[1])
    # axial noise growing with z^2
    z = z + rng.normal(0.0, 1.0, z.shape) * noise_scale * 1.425e-6 * z**2
    # disparity quantisation to 1/8 px
    with np.errstate(divide="ignore", invalid="ignore"):
        disp = np.where(valid, focal * baseline_mm / z, 0.0)
        disp = np.round(disp * 8.0) / 8.0
        z = np.where(valid & (disp > 0), focal * baseline_mm / disp, 0.0)
    holes = ~valid
    # projector shadow / mixed pixels at depth discontinuities
    zf = depth.astype(np.float32)
    gx = np.abs(np.diff(zf, axis=1, prepend=zf[:, :1]))
    gy = np.abs(np.diff(zf, axis=0, prepend=zf[:1, :]))
    edge = ((gx > 25.0) | (gy > 25.0)).astype(np.uint8)
    if hole_scale > 0:
        k = max(1, int(round(2 * hole_scale)))
        edge = cv2.dilate(edge, np.ones((1, 2 * k + 1), np.uint8))
        holes |= edge.astype(bool) & (rng.random(z.shape) < 0.85)
        # grazing angles return little light
        vdir = rays / np.linalg.norm(rays, axis=-1, keepdims=True)
        cosang = np.abs((normal * vdir).sum(-1))
        holes |= (cosang < 0.18) & (rng.random(z.shape) < 0.7 * hole_scale)
        if hair_mask is not None:
            holes |= hair_mask & (rng.random(z.shape) < 0.25 * hole_scale)
        # a few random dropout blobs
        blobs = (rng.random((max(1, z.shape[0] // 8), max(1, z.shape[1] // 8))) < 0.004 * hole_scale).astype(np.uint8)
        blobs = cv2.resize(blobs, (z.shape[1], z.shape[0]), interpolation=cv2.INTER_NEAREST)
        holes |= blobs.astype(bool)
    z[holes] = 0.0
    return np.round(z).astype(np.float32)
