"""Head reconstruction **r** as a truncated signed distance volume in the head frame (thesis §3.5.2,
eq. 3.10-3.13; KinectFusion with a static camera and a moving head).

The volume is ``28 (depth, z) x 28 (height, y) x 19 (width, x) cm`` sampled with 128 steps per axis
(anisotropic voxels of 2.19 x 2.19 x 1.48 mm), fixed to the head. Per fused frame, with the volumetric
mapping ``(R, t)`` (head -> camera; after §3.5.4 the pose composed with the bias correction):

- eq. 3.10: ``tsdf[g] = (z_obs(pi(v_g)) - [R v_g + t]_z) / tau`` — the signed depth difference along
  the camera ray, positive in front of the observed surface (outside the head), negative behind it (the
  printed equation has the opposite order but the text fixes the sign: inside negative, outside
  positive). Values in front are truncated at +1 (Curless & Levoy);
- eq. 3.11: ``w_ts = 1`` where ``-1 <= tsdf`` (in front of, or less than tau behind, the surface) and
  the voxel projects onto a valid depth pixel, else 0;
- eq. 3.12-3.13: running average ``TSDF <- (W TSDF + w_ts tsdf) / (W + w_ts)``, ``W <- W + w_ts``.

The reconstruction mesh is marching cubes (``skimage.measure.marching_cubes``) at TSDF = 0 over the
voxels observed more than ``min_weight`` = 25 times.

Why numpy and not Open3D: Open3D's ``UniformTSDFVolume`` runs the same average in C++ and is faster
(see ``benchmarks/bench_headfusion.py`` for both timings), but it only supports a cubic volume with
cubic voxels and measures the SDF along the ray (z difference x ray length), so it cannot express the
thesis's 28 x 28 x 19 cm volume and eq. 3.10; the update here is vectorised over the separable voxel
grid instead (voxel camera coordinates are sums of three per-axis terms).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Tuple

import numpy as np

__all__ = ["TSDFConfig", "TSDFVolume", "ReconstructionMesh"]


@dataclass
class TSDFConfig:
    """Volume geometry and fusion parameters; (x, y, z) order = (width, height, depth) in the head frame."""

    size_mm: Tuple[float, float, float] = (190.0, 280.0, 280.0)  # 19 x 28 x 28 cm (thesis)
    resolution: Tuple[int, int, int] = (128, 128, 128)  # steps per axis (thesis)
    origin_mm: Tuple[float, float, float] = (-95.0, -130.0, -250.0)  # lower corner; SFM origin near the nose tip (ours)
    tau_mm: float = 10.0  # truncation thickness tau of eq. 3.10 (ours; the thesis gives no value)
    min_weight: float = 25.0  # marching cubes on voxels observed > 25 times (thesis)

    def __post_init__(self):
        self.size_mm = tuple(float(v) for v in self.size_mm)
        self.resolution = tuple(int(v) for v in self.resolution)
        self.origin_mm = tuple(float(v) for v in self.origin_mm)


class ReconstructionMesh(NamedTuple):
    """Marching-cubes mesh of the TSDF in the volume's head frame: vertices ``(V, 3)`` mm, triangles
    ``(T, 3)``, outward unit normals ``(V, 3)``."""

    vertices: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray


class TSDFVolume:
    """The head TSDF volume (module docstring). ``fuse`` adds one depth frame, ``mesh`` extracts **r**."""

    def __init__(self, cfg: TSDFConfig = TSDFConfig()):
        self.cfg = cfg
        self.res = tuple(int(r) for r in cfg.resolution)
        self.size = np.asarray(cfg.size_mm, dtype=np.float64)
        self.origin = np.asarray(cfg.origin_mm, dtype=np.float64)
        self.voxel = self.size / np.asarray(self.res)
        self.tsdf = np.ones(self.res, dtype=np.float32)
        self.weight = np.zeros(self.res, dtype=np.float32)
        self.num_fused = 0
        # voxel centre coordinates per axis, head frame
        self._axes = [(self.origin[a] + (np.arange(self.res[a]) + 0.5) * self.voxel[a]).astype(np.float32)
                      for a in range(3)]

    def reset(self) -> None:
        self.tsdf.fill(1.0)
        self.weight.fill(0.0)
        self.num_fused = 0

    def _camera_coord(self, R: np.ndarray, t: np.ndarray, row: int) -> np.ndarray:
        """Camera coordinate ``row`` of every voxel centre, ``(nx, ny, nz)`` float32, as a separable sum."""
        ax, ay, az = self._axes
        Rr = R[row].astype(np.float32)
        return ((ax * Rr[0] + np.float32(t[row]))[:, None, None] + (ay * Rr[1])[None, :, None]
                + (az * Rr[2])[None, None, :])

    def fuse(self, depth: np.ndarray, K: np.ndarray, R: np.ndarray, t: np.ndarray) -> int:
        """Fuse a depth image ``(H, W)`` mm seen with the volumetric mapping ``X_cam = R X_head + t``
        (eq. 3.10-3.13). Returns the number of voxels updated."""
        H, W = depth.shape
        R = np.asarray(R, dtype=np.float64)
        t = np.asarray(t, dtype=np.float64).reshape(3)
        # a zero border around the depth image: voxels projecting outside are clamped onto it and read
        # "no depth", which saves the inside-the-image tests (whole-volume passes are the cost here)
        Wp = W + 2
        padded = np.zeros((H + 2, Wp), np.float32)
        padded[1:-1, 1:-1] = depth
        z = self._camera_coord(R, t, 2)
        corners = self.origin + np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)]) * self.size
        all_in_front = bool(np.all(corners @ R[2] + t[2] > 1.0))
        inv_z = np.reciprocal(z if all_in_front else np.maximum(z, np.float32(1.0)))
        u = self._camera_coord(R, t, 0)
        u *= inv_z
        u *= np.float32(K[0, 0])
        u += np.float32(K[0, 2] + 1.5)  # +1: the border; +0.5: truncation below rounds to nearest
        v = self._camera_coord(R, t, 1)
        v *= inv_z
        v *= np.float32(K[1, 1])
        v += np.float32(K[1, 2] + 1.5)
        ui = np.clip(u, 0, W + 1, out=u).astype(np.int32)
        vi = np.clip(v, 0, H + 1, out=v).astype(np.int32)
        vi *= Wp
        vi += ui
        d_obs = np.take(padded.reshape(-1), vi)
        if not all_in_front:
            d_obs[z <= 1.0] = 0.0
        sdf = d_obs - z
        sdf *= np.float32(1.0 / self.cfg.tau_mm)  # eq. 3.10
        ok = (sdf >= -1.0) & (d_obs > 0)  # eq. 3.11
        np.minimum(sdf, np.float32(1.0), out=sdf)
        # eq. 3.12-3.13 as T += w_ts (tsdf - T) / (W + w_ts), W += w_ts
        self.weight += ok
        sdf -= self.tsdf
        np.divide(sdf, self.weight, out=sdf, where=ok)
        sdf *= ok
        self.tsdf += sdf
        n_updated = int(np.count_nonzero(ok))
        self.num_fused += 1
        return n_updated

    def voxel_to_head(self, ijk: np.ndarray) -> np.ndarray:
        """Continuous voxel indices ``(..., 3)`` (0 = first voxel centre) -> head-frame mm."""
        return self.origin + (np.asarray(ijk) + 0.5) * self.voxel

    def mesh(self, min_weight: float | None = None) -> ReconstructionMesh | None:
        """Marching cubes at TSDF = 0 on the voxels observed more than ``min_weight`` times; None when
        no surface has been observed that often yet."""
        from skimage.measure import marching_cubes

        mw = self.cfg.min_weight if min_weight is None else min_weight
        mask = self.weight > mw
        if np.count_nonzero(mask) < 8:
            return None
        # crop to the observed, surface-crossing block: marching cubes cost follows the block size
        near = mask & (np.abs(self.tsdf) < 1.0)
        if not np.any(near):
            return None
        lo = [max(int(np.flatnonzero(near.any(axis=tuple(b for b in range(3) if b != a)))[0]) - 1, 0) for a in range(3)]
        hi = [min(int(np.flatnonzero(near.any(axis=tuple(b for b in range(3) if b != a)))[-1]) + 2, self.res[a])
              for a in range(3)]
        sl = tuple(slice(lo[a], hi[a]) for a in range(3))
        vol, m = self.tsdf[sl], mask[sl]
        # a cube is meshed only if all 8 corners are observed (skimage tests the mask at the cube's upper
        # corner only; an unobserved corner keeps the initial +1 and would make a false surface)
        full = np.zeros_like(m)
        full[1:, 1:, 1:] = (m[:-1, :-1, :-1] & m[1:, :-1, :-1] & m[:-1, 1:, :-1] & m[:-1, :-1, 1:]
                               & m[1:, 1:, :-1] & m[1:, :-1, 1:] & m[:-1, 1:, 1:] & m[1:, 1:, 1:])
        m = full
        if min(vol.shape) < 2 or vol.min() >= 0 or vol.max() <= 0:
            return None
        try:
            verts, faces, normals, _ = marching_cubes(vol, level=0.0, spacing=tuple(self.voxel), mask=m,
                                                      gradient_direction="descent", allow_degenerate=False)
        except (ValueError, RuntimeError):
            return None
        if len(verts) == 0:
            return None
        verts = verts + self.origin + (np.asarray(lo) + 0.5) * self.voxel
        # skimage's normals point down the TSDF gradient, i.e. into the head (TSDF < 0 inside): flip
        nrm = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = -normals / np.where(nrm > 0, nrm, 1.0)
        return ReconstructionMesh(vertices=verts.astype(np.float64), triangles=faces.astype(np.int64),
                                  normals=normals.astype(np.float64))
