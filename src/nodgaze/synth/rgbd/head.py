"""A full synthetic head built around the SFM 3DMM (thesis §3.5.1 eq. 3.5; docs/headpose.md synthetic RGB-D).

The SFM covers only the face (facemodel/README.md: x -74..74, y -83..105, z -104..3 mm, nose tip near
z = 0), like the BFM of the thesis (Fig. 3.1a). The synthetic head completes it the way a real head
completes a face: a skull/hair ellipsoid fitted behind the face (the face mesh stays in front of it
everywhere, so a ray meets the face first where the face exists and the skull elsewhere — the union
is the head), a neck cylinder, and a per-vertex albedo (skin, darker brows, eyes and lips so that the
shaded face looks like a face to a HOG detector, hair on the skull). Identity = random PCA shape
coefficients (eq. 3.5); expression = SFM blendshapes plus a jaw opening of our own for speech.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import eos
import numpy as np

from nodgaze.core.errors import DataError

from nodgaze.synth.rgbd.identity import SCAN_PHOTOS, out_of_model_displacement, perturb_skull, scan_head, scan_photo_texture

__all__ = ["SFMData", "load_sfm", "ibug68_vertex_indices", "HeadModel", "make_head", "make_scan_head", "ellipsoid_mesh",
           "cylinder_mesh", "vertex_normals"]


@dataclass(frozen=True)
class SFMData:
    """The SFM arrays (docs/headpose.md): mean ``(V, 3)``, basis ``(3V, K)`` orthonormal, eigenvalues ``(K,)``,
    triangles ``(T, 3)``, blendshapes ``(B, V, 3)`` and their names."""

    mean: np.ndarray
    basis: np.ndarray
    eigenvalues: np.ndarray
    triangles: np.ndarray
    blendshapes: np.ndarray
    blendshape_names: tuple
    landmarks68: np.ndarray


@lru_cache(maxsize=4)
def load_sfm(sfm_dir: str) -> SFMData:
    """Load the SFM shape model and expression blendshapes through eos-py (facemodel/README.md)."""
    d = Path(sfm_dir)
    shape_file, bs_file = d / "sfm_shape_3448.bin", d / "expression_blendshapes_3448.bin"
    for f in (shape_file, bs_file, d / "ibug_to_sfm.txt", d / "sfm_model_contours.json"):
        if not f.is_file():
            raise DataError(f, "SFM face model file not found")
    sm = eos.morphablemodel.load_model(str(shape_file)).get_shape_model()
    bs = eos.morphablemodel.load_blendshapes(str(bs_file))
    mean = np.asarray(sm.get_mean(), dtype=np.float64).reshape(-1, 3)
    return SFMData(mean=mean,
                   basis=np.asarray(sm.get_orthonormal_pca_basis(), dtype=np.float64),
                   eigenvalues=np.asarray(sm.get_eigenvalues(), dtype=np.float64),
                   triangles=np.asarray(sm.get_triangle_list(), dtype=np.int64),
                   blendshapes=np.stack([np.asarray(b.deformation, dtype=np.float64).reshape(-1, 3) for b in bs]),
                   blendshape_names=tuple(b.name for b in bs),
                   landmarks68=ibug68_vertex_indices(d))


def ibug68_vertex_indices(sfm_dir: str | Path) -> np.ndarray:
    """SFM vertex index of each of the 68 iBUG landmarks ``(68,)`` (0-based landmark order).

    Points 9 and 18-68 come from ``ibug_to_sfm.txt``; the face contour (1-8, 10-17), which the file leaves
    to the view-dependent contour search of eos, is taken as fixed vertices of ``sfm_model_contours.json``
    (8 evenly spaced points per side from eye height to the chin) — an approximation: on a turned face
    the real contour landmarks slide along the silhouette. The inner mouth corners 61 and 65, absent from
    the file, reuse the vertices of the outer corners 49 and 55.
    """
    d = Path(sfm_dir)
    idx = np.full(68, -1, dtype=np.int64)
    for line in (d / "ibug_to_sfm.txt").read_text().splitlines():
        m = re.match(r"\s*(\d+)\s*=\s*(\d+)", line)
        if m:
            idx[int(m.group(1)) - 1] = int(m.group(2))
    cont = json.loads((d / "sfm_model_contours.json").read_text())["model_contour"]
    pick = [3, 5, 7, 9, 10, 12, 14, 16]  # of the 17 contour vertices, top (temple) to chin
    right, left = cont["right_contour"], cont["left_contour"]
    for k, p in enumerate(pick):
        idx[k] = right[p]          # iBUG 1..8: subject's right, top to chin
        idx[16 - k] = left[p]      # iBUG 17..10: subject's left, top to chin
    # the inner mouth corners (61, 65) have no SFM vertex; the outer corners (49, 55) stand in
    for inner, outer in ((60, 48), (64, 54)):
        if idx[inner] < 0:
            idx[inner] = idx[outer]
    if np.any(idx < 0):
        raise ValueError(f"landmarks without an SFM vertex: {np.flatnonzero(idx < 0) + 1}")
    return idx


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals ``(V, 3)`` of a triangle mesh (counter-clockwise = outwards)."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n = np.zeros_like(V)
    for k in range(3):
        np.add.at(n, F[:, k], fn)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def ellipsoid_mesh(centre, axes, n_lat: int = 24, n_lon: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """UV ellipsoid ``(vertices, triangles)`` with outward counter-clockwise triangles."""
    th = np.linspace(0, np.pi, n_lat + 1)
    ph = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    T, P = np.meshgrid(th[1:-1], ph, indexing="ij")
    unit = np.stack([np.sin(T) * np.cos(P), np.cos(T), np.sin(T) * np.sin(P)], -1).reshape(-1, 3)
    unit = np.vstack([[0, 1, 0], unit, [0, -1, 0]])
    V = unit * np.asarray(axes, float) + np.asarray(centre, float)
    F = []
    ring = lambda i, j: 1 + i * n_lon + (j % n_lon)  # noqa: E731
    for j in range(n_lon):
        F.append([0, ring(0, j + 1), ring(0, j)])
        F.append([len(V) - 1, ring(n_lat - 2, j), ring(n_lat - 2, j + 1)])
    for i in range(n_lat - 2):
        for j in range(n_lon):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            F += [[a, b, c], [b, d, c]]
    return V, np.asarray(F, dtype=np.int64)


def cylinder_mesh(centre_top, radius_xz, height: float, n: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Open vertical (y) elliptic cylinder going down from ``centre_top``."""
    ph = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([radius_xz[0] * np.cos(ph), np.zeros(n), radius_xz[1] * np.sin(ph)], -1)
    top = ring + centre_top
    bot = top - [0, height, 0]
    V = np.vstack([top, bot])
    F = []
    for j in range(n):
        a, b, c, d = j, (j + 1) % n, n + j, n + (j + 1) % n
        F += [[a, c, b], [b, c, d]]
    return V, np.asarray(F, dtype=np.int64)


SKIN = np.array([0.86, 0.64, 0.52])
HAIR = np.array([0.18, 0.12, 0.08])


@dataclass
class HeadModel:
    """A synthetic person in the SFM head frame.

    face_V ``(V, 3)`` neutral identity face; F face triangles; skull/neck meshes; per-vertex albedos;
    ``landmarks68`` vertex indices; ``jaw_weight (V,)`` how much each vertex follows the jaw;
    ``jaw_pivot (3,)``; ``blendshapes (B, V, 3)``.
    """

    face_V: np.ndarray
    F: np.ndarray
    face_albedo: np.ndarray
    skull_V: np.ndarray
    skull_F: np.ndarray
    skull_albedo: np.ndarray
    neck_V: np.ndarray
    neck_F: np.ndarray
    landmarks68: np.ndarray
    jaw_weight: np.ndarray
    jaw_pivot: np.ndarray
    blendshapes: np.ndarray
    alpha: np.ndarray
    # a photo texture of the face and skull vertices (identity.scan_photo_texture; render.Mesh.texture)
    texture: np.ndarray | None = None
    tex_uv: np.ndarray | None = None
    tex_weight: np.ndarray | None = None

    def face_vertices(self, expression: np.ndarray | None = None, jaw_rad: float = 0.0) -> np.ndarray:
        """Deformed face ``(V, 3)``: identity + sum_b expression[b] * blendshape_b, then the jaw rotated
        about the x axis through ``jaw_pivot`` by ``jaw_rad`` (mouth opening, weighted per vertex)."""
        V = self.face_V
        if expression is not None and np.any(expression):
            V = V + np.tensordot(np.asarray(expression, float), self.blendshapes, axes=1)
        if jaw_rad:
            a = jaw_rad * self.jaw_weight
            d = V - self.jaw_pivot
            c, s = np.cos(a), np.sin(a)
            # opening the mouth = chin moves down and back: rotation about +x by a positive angle
            y = c * d[:, 1] - s * d[:, 2]
            z = s * d[:, 1] + c * d[:, 2]
            V = np.stack([V[:, 0], y + self.jaw_pivot[1], z + self.jaw_pivot[2]], -1)
        return V


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def make_head(sfm: SFMData, rng: np.random.Generator, shape_std: float = 0.8, n_coeffs: int = 30,
              deform_mm: float = 0.0, asymmetry_mm: float = 0.0, skull_bump_mm: float = 0.0) -> HeadModel:
    """A random identity (eq. 3.5 with ``alpha ~ N(0, shape_std^2)`` on the first ``n_coeffs`` bases),
    its skull/hair ellipsoid, neck, albedo and jaw weights.

    Out-of-model identities (:mod:`nodgaze.synth.rgbd.identity`, the benchmark's default): ``deform_mm`` /
    ``asymmetry_mm`` add a smooth displacement outside the SFM span (symmetric-free / one-sided part, RMS
    in mm); ``skull_bump_mm`` gives the skull low-frequency bumps and a hair layer. All three 0 = the
    in-model head of eq. 3.5 (``data.identity=in_model``)."""
    k = min(n_coeffs, sfm.basis.shape[1])
    alpha = np.zeros(sfm.basis.shape[1])
    alpha[:k] = rng.normal(0.0, shape_std, k)
    V = sfm.mean + (sfm.basis @ (alpha * np.sqrt(sfm.eigenvalues))).reshape(-1, 3)
    if deform_mm > 0 or asymmetry_mm > 0:
        V = V + out_of_model_displacement(sfm.mean, sfm.basis, rng, deform_mm, asymmetry_mm)
    V = V * rng.uniform(0.94, 1.06)  # head size varies more than the PCA's first bases say
    return _complete_head(V, sfm.triangles, sfm.landmarks68, sfm.blendshapes, alpha, rng, skull_bump_mm)


def _skin_and_hair(rng: np.random.Generator):
    tone = rng.uniform(0.8, 1.1)
    skin = np.clip(SKIN * tone * rng.uniform(0.95, 1.05, 3), 0, 1)
    hair = np.clip(HAIR * rng.uniform(0.6, 2.0), 0, 1)
    return skin, hair


def _face_albedo(V: np.ndarray, lm: np.ndarray, skin: np.ndarray, hair: np.ndarray) -> np.ndarray:
    """Skin with darker brows, eyes and lips (distances to the landmark polylines ``lm (68, 3)``)."""
    alb = np.tile(skin, (len(V), 1))

    def darken(points, radius, colour, strength):
        d = np.min(np.linalg.norm(V[:, None, :2] - points[None, :, :2], axis=2), axis=1)
        front = V[:, 2] > points[:, 2].min() - 25
        w = strength * (1 - _smoothstep(d / radius)) * front
        alb[:] = alb * (1 - w[:, None]) + colour * w[:, None]

    def polyline(ids, n=6):
        p = lm[ids]
        return np.vstack([p[i] + (p[i + 1] - p[i]) * t for i in range(len(p) - 1) for t in np.linspace(0, 1, n)])

    darken(polyline(list(range(17, 22))), 5.0, hair * 1.2, 0.85)
    darken(polyline(list(range(22, 27))), 5.0, hair * 1.2, 0.85)
    for eye in (list(range(36, 42)) + [36], list(range(42, 48)) + [42]):
        darken(polyline(eye), 3.5, np.array([0.25, 0.18, 0.15]), 0.8)
    darken(polyline(list(range(48, 60)) + [48]), 4.5, np.array([0.62, 0.30, 0.30]), 0.7)
    return alb


def _jaw(V: np.ndarray, lm: np.ndarray):
    """Jaw weights (vertices below the mouth follow the jaw rotation) and the jaw pivot."""
    lo = V.min(0)
    y_mouth = lm[[62, 66], 1].mean()
    return _smoothstep((y_mouth + 3.0 - V[:, 1]) / 18.0), np.array([0.0, y_mouth + 15.0, lo[2] + 10.0])


def _complete_head(V, F, landmarks68, blendshapes, alpha, rng, skull_bump_mm: float = 0.0) -> HeadModel:
    lm = V[landmarks68]
    # skull: ellipsoid behind the face, shrunk until every face vertex is outside (in front of) it
    lo, hi = V.min(0), V.max(0)
    centre = np.array([0.0, 0.5 * (lo[1] + hi[1]) + 12.0, lo[2] + 5.0])
    axes = np.array([0.5 * (hi[0] - lo[0]) + 6.0, 0.5 * (hi[1] - lo[1]) + 22.0, 0.5 * (hi[1] - lo[1]) + 10.0])
    f = (((V - centre) / axes) ** 2).sum(1)
    # only the front of the face must stay in front of the skull; the face's side rim (z near its
    # minimum) may sink into it, as cheeks and temples meet the skull on a real head
    front = V[:, 2] > lo[2] + 45
    s = min(1.0, float(f[front].min()) * 0.985)
    axes = axes * np.array([1.0, 1.0, np.sqrt(s)])  # shrink only along z, keep the head's width
    sV, sF = ellipsoid_mesh(centre, axes)
    hair_amount = rng.uniform(0.0, 1.0)
    rel = (sV - centre) / axes
    # hair covers the top and the back; skin shows on the lower sides (ears / nape)
    is_hair = (rel[:, 1] > 0.25 - 0.35 * hair_amount) | ((rel[:, 2] < -0.2) & (rel[:, 1] > -0.45 - 0.3 * hair_amount))
    skin, hair = _skin_and_hair(rng)
    skull_albedo = np.where(is_hair[:, None], hair, skin * 0.97)
    nV, nF = cylinder_mesh(np.array([0.0, lo[1] + 20.0, centre[2] + 5.0]), (0.62 * axes[0], 0.62 * axes[2]), 170.0)
    if skull_bump_mm > 0:
        # not an exact ellipsoid: bumps on the back of the skull and a hair layer (identity.perturb_skull)
        score = np.clip(np.maximum(rel[:, 1] - (0.25 - 0.35 * hair_amount),
                                   np.minimum(-0.2 - rel[:, 2], rel[:, 1] + 0.45 + 0.3 * hair_amount)) / 0.15 + 0.5,
                        0.0, 1.0)
        sV = perturb_skull(sV, centre, axes, rng, skull_bump_mm, hair_score=score)
    alb = _face_albedo(V, lm, skin, hair)
    jaw_w, pivot = _jaw(V, lm)
    return HeadModel(face_V=V, F=F, face_albedo=alb, skull_V=sV, skull_F=sF,
                     skull_albedo=skull_albedo, neck_V=nV, neck_F=nF, landmarks68=landmarks68,
                     jaw_weight=jaw_w, jaw_pivot=pivot, blendshapes=blendshapes, alpha=alpha)


def make_scan_head(name: str, shared_dir, sfm: SFMData, rng: np.random.Generator) -> HeadModel:
    """A head that does not come from the SFM: the scanned mesh ``name`` of
    :data:`nodgaze.synth.rgbd.identity.SCAN_HEADS` (the BIWI person-01 template; docs/headpose.md), in the
    SFM head frame, with its own back of the head (the scan's), a neck and jaw weights restricted to the face
    region. Colour: a scan with a photo (:data:`~nodgaze.synth.rgbd.identity.SCAN_PHOTOS`, ``biwi01``) is
    textured with it (:func:`~nodgaze.synth.rgbd.identity.scan_photo_texture`); one without (``biwi01flat``)
    gets the synthetic skin/hair albedo with darker brows, eyes and lips."""
    sc = scan_head(name, shared_dir, sfm)
    V, F = sc.V, sc.F
    lm = V[sc.landmarks68]
    face_tri = sc.face[F].max(1) > 0.5
    skin, hair = _skin_and_hair(rng)
    lo, hi = V.min(0), V.max(0)
    # hair: the top and back of the scan, away from the face region
    brow_y = lm[17:27, 1].max()
    is_hair = (sc.face < 0.5) & ((V[:, 1] > brow_y + 10.0) | ((V[:, 2] < lo[2] + 0.45 * (hi[2] - lo[2]))
                                                             & (V[:, 1] > lm[30, 1] - 20.0)))
    alb = _face_albedo(V, lm, skin, hair)
    alb = np.where(is_hair[:, None], hair, np.where((sc.face < 0.5)[:, None], skin * 0.97, alb))
    tex = None
    if name in SCAN_PHOTOS:
        tex = scan_photo_texture(name, shared_dir)
        alb = tex.colour
    jaw_w, pivot = _jaw(V, lm)
    jaw_w = jaw_w * sc.face
    centre_z = 0.5 * (lo[2] + hi[2])
    nV, nF = cylinder_mesh(np.array([0.0, lm[8, 1] + 10.0, centre_z - 15.0]),
                           (0.31 * (hi[0] - lo[0]), 0.3 * (hi[2] - lo[2])), 170.0)
    return HeadModel(face_V=V, F=F[face_tri], face_albedo=alb, skull_V=V, skull_F=F[~face_tri],
                     skull_albedo=alb, neck_V=nV, neck_F=nF, landmarks68=sc.landmarks68,
                     jaw_weight=jaw_w, jaw_pivot=pivot, blendshapes=sc.blendshapes,
                     alpha=np.zeros(sfm.basis.shape[1]), texture=None if tex is None else tex.image,
                     tex_uv=None if tex is None else tex.uv, tex_weight=None if tex is None else tex.weight)
