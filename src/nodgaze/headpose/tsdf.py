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
voxels observed more than ``min_weight`` = 25 times. The tracker samples its head model from
:meth:`TSDFVolume.surface_points` instead: the same vertex set (one linearly interpolated zero crossing
per meshed voxel edge) with TSDF-gradient normals, without building triangles; the mesh is extracted
only where it is used (bias correction, outputs).

Why a compiled kernel and not Open3D: Open3D's ``UniformTSDFVolume`` runs a running average in C++, but
it only supports a cubic volume with cubic voxels and measures the SDF along the ray (z difference x
ray length), so it cannot express the thesis's 28 x 28 x 19 cm volume and eq. 3.10. Fusion and the
surface extraction are numba kernels (one pass over the voxels, float32 as before; the numpy version
made ~20 whole-volume passes and was memory-bound): 3-4x faster than that numpy update and faster than
Open3D's on the same 128^3 voxels (docs/headpose.md, "Speed"; ``benchmarks/bench_headfusion.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Tuple

import numba
import numpy as np
from skimage.measure import marching_cubes

from nodgaze.core.errors import ConfigError

__all__ = ["TSDFConfig", "TSDFVolume", "ReconstructionMesh"]


@dataclass
class TSDFConfig:
    """Volume geometry and fusion parameters; (x, y, z) order = (width, height, depth) in the head frame."""

    size_mm: Tuple[float, float, float] = (190.0, 280.0, 280.0)  # 19 x 28 x 28 cm (thesis)
    resolution: Tuple[int, int, int] = (128, 128, 128)  # steps per axis (thesis)
    origin_mm: Tuple[float, float, float] = (-95.0, -130.0, -250.0)  # lower corner; SFM origin near the nose tip (ours)
    tau_mm: float = 10.0  # truncation thickness tau of eq. 3.10 (ours; the thesis gives no value)
    min_weight: float = 25.0  # marching cubes on voxels observed > 25 times (thesis)
    # the tracker's head-model samples (§3.5.3) take surfaces observed more than this many times (never
    # more than min_weight): a region seen for < 25 frames (the back of the head during a turn past 90°,
    # under 1 s at 30 fps) would otherwise never be in the model while it is in view (ours; docs/headpose.md)
    sample_min_weight: float = 10.0

    def __post_init__(self):
        self.size_mm = tuple(float(v) for v in self.size_mm)
        self.resolution = tuple(int(v) for v in self.resolution)
        self.origin_mm = tuple(float(v) for v in self.origin_mm)
        if not (self.sample_min_weight >= 0):
            raise ConfigError("headpose.tsdf.sample_min_weight", f"must be >= 0, got {self.sample_min_weight}")

    @property
    def head_model_min_weight(self) -> float:
        """Observation count above which a surface enters the tracker's head model."""
        return min(float(self.sample_min_weight), float(self.min_weight))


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
        self._neg_box = np.array([self.res, [-1, -1, -1]], dtype=np.int64)  # index box of negative voxels
        # per voxel column (i, j): the k range [lo, hi] of every voxel given a negative value (lo > hi: none);
        # the surface search visits only these ranges (docs/analysis.md "Speed")
        self._neg_cols = np.empty((2, self.res[0], self.res[1]), dtype=np.int32)
        self._reset_neg_cols()
        # voxel centre coordinates per axis, head frame
        self._axes = [(self.origin[a] + (np.arange(self.res[a]) + 0.5) * self.voxel[a]).astype(np.float32)
                      for a in range(3)]

    def reset(self) -> None:
        self.tsdf.fill(1.0)
        self.weight.fill(0.0)
        self.num_fused = 0
        self._neg_box[:] = [self.res, [-1, -1, -1]]
        self._reset_neg_cols()

    def _reset_neg_cols(self) -> None:
        self._neg_cols[0].fill(self.res[2])
        self._neg_cols[1].fill(-1)

    def fuse(self, depth: np.ndarray, K: np.ndarray, R: np.ndarray, t: np.ndarray) -> int:
        """Fuse a depth image ``(H, W)`` mm seen with the volumetric mapping ``X_cam = R X_head + t``
        (eq. 3.10-3.13). Returns the number of voxels updated."""
        R = np.asarray(R, dtype=np.float64)
        t = np.asarray(t, dtype=np.float64).reshape(3)
        K = np.asarray(K, dtype=np.float64)
        d = np.ascontiguousarray(depth, dtype=np.float32)
        ax, ay, az = self._axes
        n_updated = _fuse_kernel(self.tsdf, self.weight, d, ax, ay, az, R, t, K[0, 0], K[1, 1], K[0, 2], K[1, 2],
                                 1.0 / float(self.cfg.tau_mm), self._neg_box, self._neg_cols)
        self.num_fused += 1
        return int(n_updated)

    def surface_points(self, min_weight: float | None = None) -> tuple[np.ndarray, np.ndarray] | None:
        """The zero crossings of the TSDF, ``(points (V, 3) mm, outward unit normals (V, 3))`` in the head
        frame: the vertex set of :meth:`mesh` without its triangles (one point per voxel edge with a sign
        change inside a cube whose 8 corners were observed more than ``min_weight`` times, linearly
        interpolated), normals from the TSDF gradient in mm. None when no surface has been observed that
        often yet. What the tracker samples the head model from (docs/headpose.md, "Speed")."""
        mw = self.cfg.min_weight if min_weight is None else min_weight
        pts, nrm = _surface_kernel(self.tsdf, self.weight, float(mw), self.voxel, self.origin, self._neg_box,
                                   self._neg_cols)
        if len(pts) == 0:
            return None
        return pts, nrm

    def voxel_to_head(self, ijk: np.ndarray) -> np.ndarray:
        """Continuous voxel indices ``(..., 3)`` (0 = first voxel centre) -> head-frame mm."""
        return self.origin + (np.asarray(ijk) + 0.5) * self.voxel

    def mesh(self, min_weight: float | None = None) -> ReconstructionMesh | None:
        """Marching cubes at TSDF = 0 on the voxels observed more than ``min_weight`` times; None when
        no surface has been observed that often yet."""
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


# ---------------------------------------------------------------- compiled kernels (numba)
# One pass over the voxels instead of ~20 whole-volume numpy passes (docs/headpose.md, "Speed"); cached
# on disk (cache=True), so only the first call on a machine compiles; nogil, so the fitting thread runs
# meanwhile.

@numba.njit(cache=True, nogil=True, fastmath={"arcp", "contract", "afn", "nsz"})
def _fuse_kernel(tsdf, weight, depth, ax, ay, az, R, t, fx, fy, cx, cy, inv_tau, neg_box, neg_cols):  # pragma: no cover
    """Eq. 3.10-3.13 for every voxel, in float32: camera coordinates as sums of the per-axis terms, the
    nearest pixel's depth, ``tsdf = min((z_obs - z) / tau, 1)``, ``w_ts = 1`` where ``tsdf >= -1`` and
    the pixel has depth, running average. ``neg_box (2, 3)`` grows to the index box of every voxel given
    a negative value (where the zero crossings can be), ``neg_cols (2, nx, ny)`` to each column's k range
    of them. Returns the number of voxels updated.

    Per voxel column (i, j) in three passes over k, so that the arithmetic is SIMD-vectorised: the
    projection (branch-free; an invalid voxel gets the pixel index -1), the depth gather (scalar), and the
    update with selects instead of branches. The same float32 operations in the same order per voxel as
    the one-pass loop it replaced: bit-identical volumes, 1.6x faster (docs/analysis.md, "Speed")."""
    nx, ny, nz = tsdf.shape
    H, W = depth.shape
    one, zero = np.float32(1.0), np.float32(0.0)
    r = R.astype(np.float32)
    tt = t.astype(np.float32)
    fx, fy = np.float32(fx), np.float32(fy)
    cu, cv = np.float32(cx + 0.5), np.float32(cy + 0.5)  # nearest pixel = floor(u + 0.5)
    inv_tau = np.float32(inv_tau)
    Wf, Hf = np.float32(W), np.float32(H)
    dflat = depth.ravel()
    zb = np.empty(nz, np.float32)  # per column: camera z, pixel index (-1: none), observed depth
    ib = np.empty(nz, np.int32)
    db = np.empty(nz, np.float32)
    negb = np.empty(nz, np.bool_)  # updated to a negative value
    n = 0
    for i in range(nx):
        for j in range(ny):
            x1 = ax[i] * r[0, 0] + tt[0] + ay[j] * r[0, 1]
            y1 = ax[i] * r[1, 0] + tt[1] + ay[j] * r[1, 1]
            z1 = ax[i] * r[2, 0] + tt[2] + ay[j] * r[2, 1]
            ts = tsdf[i, j]
            ws = weight[i, j]
            for k in range(nz):  # projection (vectorised)
                z = z1 + az[k] * r[2, 2]
                ok = z > one
                inv_z = one / (z if ok else one)
                u = (x1 + az[k] * r[0, 2]) * inv_z * fx + cu
                v = (y1 + az[k] * r[1, 2]) * inv_z * fy + cv
                ok = ok & (u >= zero) & (u < Wf) & (v >= zero) & (v < Hf)
                iu = np.int32(u) if ok else np.int32(0)
                iv = np.int32(v) if ok else np.int32(0)
                zb[k] = z
                ib[k] = iv * W + iu if ok else np.int32(-1)
            for k in range(nz):  # the nearest pixel's depth
                q = ib[k]
                db[k] = dflat[q] if q >= 0 else zero
            cnt = 0
            for k in range(nz):  # eq. 3.10-3.13 (vectorised)
                d = db[k]
                sdf = (d - zb[k]) * inv_tau  # eq. 3.10
                ok = (ib[k] >= 0) & (d > zero) & (sdf >= -one)  # eq. 3.11: w_ts = 0 more than tau behind
                sdf = min(sdf, one)
                w0 = ws[k]
                w = w0 + one  # eq. 3.12-3.13
                t0 = ts[k]
                tn = t0 + (sdf - t0) / w
                ts[k] = tn if ok else t0
                ws[k] = w if ok else w0
                cnt += 1 if ok else 0
                negb[k] = ok & (tn < zero)
            n += cnt
            for k in range(nz):
                if negb[k]:
                    neg_box[0, 0], neg_box[1, 0] = min(neg_box[0, 0], i), max(neg_box[1, 0], i)
                    neg_box[0, 1], neg_box[1, 1] = min(neg_box[0, 1], j), max(neg_box[1, 1], j)
                    neg_box[0, 2], neg_box[1, 2] = min(neg_box[0, 2], k), max(neg_box[1, 2], k)
                    neg_cols[0, i, j], neg_cols[1, i, j] = min(neg_cols[0, i, j], k), max(neg_cols[1, i, j], k)
    return n


@numba.njit(cache=True, nogil=True)
def _observed_cube(weight, mw, i, j, k):  # pragma: no cover (compiled)
    nx, ny, nz = weight.shape
    if i < 0 or j < 0 or k < 0 or i + 1 >= nx or j + 1 >= ny or k + 1 >= nz:
        return False
    for a in range(2):
        for b in range(2):
            for c in range(2):
                if not (weight[i + a, j + b, k + c] > mw):
                    return False
    return True


@numba.njit(cache=True, nogil=True)
def _gradient(tsdf, i, j, k, voxel, g):  # pragma: no cover (compiled)
    """TSDF gradient per mm at a voxel (central differences, one-sided at the border), into ``g``."""
    for a in range(3):
        c = i if a == 0 else (j if a == 1 else k)
        lo = c - 1 if c > 0 else c
        hi = c + 1 if c < tsdf.shape[a] - 1 else c
        if hi == lo:
            g[a] = 0.0
        elif a == 0:
            g[a] = (tsdf[hi, j, k] - tsdf[lo, j, k]) / ((hi - lo) * voxel[a])
        elif a == 1:
            g[a] = (tsdf[i, hi, k] - tsdf[i, lo, k]) / ((hi - lo) * voxel[a])
        else:
            g[a] = (tsdf[i, j, hi] - tsdf[i, j, lo]) / ((hi - lo) * voxel[a])


@numba.njit(cache=True, nogil=True)
def _grow(x):  # pragma: no cover (compiled)
    """``x (n, 3)`` copied into an array twice as long (a separate function: inlined, it tripled the
    surface kernel's compile time)."""
    y = np.empty((2 * x.shape[0], 3))
    y[: x.shape[0]] = x
    return y


@numba.njit(cache=True, nogil=True)
def _surface_kernel(tsdf, weight, mw, voxel, origin, neg_box, neg_cols):  # pragma: no cover (compiled)
    """Zero crossings of the TSDF on the voxel edges of fully observed cubes (marching cubes' vertices),
    searched in the box of the negative voxels (every crossing has a negative end) grown by one, and in
    each voxel column only where a crossing can start: every edge from (i, j, k) to an upper neighbour with
    a negative end has k in [lo(i, j) - 1, hi(i, j)] or in the k range of column (i, j + 1) or (i + 1, j)
    (``neg_cols``). The voxels skipped are those the full box scan rejects (no sign change towards an
    upper neighbour), so the points, and their order, are the same; the scan is 3-4x shorter."""
    nx, ny, nz = tsdf.shape
    pts = np.empty((16384, 3))
    nrm = np.empty((16384, 3))
    n = 0
    g0 = np.empty(3)
    g1 = np.empty(3)
    for i in range(max(neg_box[0, 0] - 1, 0), min(neg_box[1, 0] + 1, nx)):
        for j in range(max(neg_box[0, 1] - 1, 0), min(neg_box[1, 1] + 1, ny)):
            klo, khi = neg_cols[0, i, j] - 1, neg_cols[1, i, j]
            if j + 1 < ny:
                klo, khi = min(klo, neg_cols[0, i, j + 1]), max(khi, neg_cols[1, i, j + 1])
            if i + 1 < nx:
                klo, khi = min(klo, neg_cols[0, i + 1, j]), max(khi, neg_cols[1, i + 1, j])
            for k in range(max(neg_box[0, 2] - 1, 0, klo), min(neg_box[1, 2] + 1, nz, khi + 1)):
                T0 = tsdf[i, j, k]
                neg = T0 < 0.0
                # the common case first: no sign change towards any of the 3 upper neighbours
                if (k + 1 >= nz or (tsdf[i, j, k + 1] < 0.0) == neg) \
                        and (j + 1 >= ny or (tsdf[i, j + 1, k] < 0.0) == neg) \
                        and (i + 1 >= nx or (tsdf[i + 1, j, k] < 0.0) == neg):
                    continue
                if not (weight[i, j, k] > mw):
                    continue
                for a in range(3):
                    i1, j1, k1 = i + (a == 0), j + (a == 1), k + (a == 2)
                    if i1 >= nx or j1 >= ny or k1 >= nz:
                        continue
                    T1 = tsdf[i1, j1, k1]
                    if (T1 < 0.0) == neg or not (weight[i1, j1, k1] > mw):
                        continue
                    # the edge is meshed if one of the 4 cubes sharing it has all 8 corners observed
                    full = False
                    b, c = (a + 1) % 3, (a + 2) % 3
                    for p in range(4):
                        db, dc = p & 1, p >> 1
                        if _observed_cube(weight, mw, i - db * (b == 0) - dc * (c == 0),
                                          j - db * (b == 1) - dc * (c == 1), k - db * (b == 2) - dc * (c == 2)):
                            full = True
                            break
                    if not full:
                        continue
                    s = T0 / (T0 - T1)
                    if n == pts.shape[0]:
                        pts, nrm = _grow(pts), _grow(nrm)
                    _gradient(tsdf, i, j, k, voxel, g0)
                    _gradient(tsdf, i1, j1, k1, voxel, g1)
                    norm = 0.0
                    for b in range(3):
                        g0[b] = (1.0 - s) * g0[b] + s * g1[b]  # outward: the TSDF grows outside the head
                        norm += g0[b] * g0[b]
                    norm = np.sqrt(norm)
                    pts[n, 0] = origin[0] + (i + 0.5 + (s if a == 0 else 0.0)) * voxel[0]
                    pts[n, 1] = origin[1] + (j + 0.5 + (s if a == 1 else 0.0)) * voxel[1]
                    pts[n, 2] = origin[2] + (k + 0.5 + (s if a == 2 else 0.0)) * voxel[2]
                    inv = 1.0 / norm if norm > 0 else 0.0
                    nrm[n, 0], nrm[n, 1], nrm[n, 2] = g0[0] * inv, g0[1] * inv, g0[2] * inv
                    n += 1
    return pts[:n].copy(), nrm[:n].copy()
