"""The 3D morphable face model **m** of HeadFusion (thesis §3.5.1, eq. 3.5-3.6, 3.9).

The Surrey Face Model (SFM, ``<shared>/facemodel/sfm/``) stands in for the Basel Face Model of the thesis
(docs/headpose.md). Everything is in the SFM head frame (x across the face, y up, z out of the face, mm; docs/conventions.md).

What is built here:

- the identity shape model (eq. 3.5): mean ``v_mu`` and ``N_b`` orthonormal PCA bases scaled by the
  standard deviations ``lambda_b = sqrt(eigenvalue)``, so that the coefficients ``alpha`` are ~N(0, 1);
- ``N_l`` Laplacian eigenvector bases of the mesh graph (eq. 3.6, after Bouaziz et al. 2013): the
  eigenvectors of the smallest non-zero eigenvalues of the combinatorial graph Laplacian ``L = D - A``,
  shared by x, y and z; the constant eigenvector (a translation) is left out because the pose absorbs
  it. Scale ``lambda_l = laplacian_scale_mm * sqrt(N)`` so that ``beta = 1`` moves vertices by
  ``laplacian_scale_mm`` RMS. The eigen-decomposition (scipy ``eigsh``, shift-invert) is cached in
  ``data/cache/sfm_laplacian/`` (:mod:`nodgaze.core.cache`);
- the symmetry map ``s(k)`` of eq. 3.9 from ``sfm_reference_symmetry.txt``; the file covers the 845
  vertices of the reference resolution only, so the others are completed with the nearest vertex to the
  mirror image ``(-x, y, z)`` of the mean shape;
- the iBUG 68 -> SFM vertex map (``ibug_to_sfm.txt``; 49 of the 68 points are defined, the contour is not);
- a vertex subset denser on rigid regions (forehead, eyes, nose) than on the mouth and jaw (§3.6.5);
- vertex normals (area-weighted face normals) and the 6 expression blendshapes (SFM-EXP variant).
"""

from __future__ import annotations

import hashlib
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import eos
import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh
from scipy.spatial import cKDTree

from nodgaze.core.errors import DataError
from nodgaze.core.cache import CacheEntry, code_fingerprint
from nodgaze.core.paths import default_cache_dir, resolve_shared_dir

__all__ = [
    "FaceModel",
    "load_face_model",
    "resolve_shared_dir",
    "mesh_vertex_normals",
    "graph_laplacian",
    "laplacian_eigenbasis",
]

def mesh_vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unit vertex normals ``(N, 3)`` of a triangle mesh: sum of the adjacent faces' area-weighted normals."""
    v = np.asarray(vertices, dtype=np.float64)
    tri = np.asarray(triangles)
    fn = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])  # length = 2 x area
    n = np.zeros_like(v)
    for c in range(3):
        np.add.at(n, tri[:, c], fn)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(norm > 0, norm, 1.0)


def graph_laplacian(triangles: np.ndarray, n_vertices: int):
    """Combinatorial Laplacian ``L = D - A`` (scipy CSR) of the mesh's edge graph."""
    tri = np.asarray(triangles, dtype=np.int64)
    i = np.concatenate([tri[:, 0], tri[:, 1], tri[:, 2]])
    j = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]])
    A = sp.coo_matrix((np.ones(len(i)), (i, j)), shape=(n_vertices, n_vertices)).tocsr()
    A = ((A + A.T) > 0).astype(np.float64)
    D = sp.diags(np.asarray(A.sum(axis=1)).ravel())
    return (D - A).tocsr()


def laplacian_eigenbasis(triangles: np.ndarray, n_vertices: int, k: int, cache_dir: Path | None = None):
    """The ``k`` eigenvectors ``(N, k)`` and eigenvalues ``(k,)`` of the graph Laplacian with the smallest
    non-zero eigenvalues (eq. 3.6), via ``scipy.sparse.linalg.eigsh`` in shift-invert mode; cached."""
    entry = None
    if cache_dir is not None:
        tri_hash = hashlib.sha256(np.ascontiguousarray(triangles, dtype=np.int64).tobytes()).hexdigest()[:16]
        entry = CacheEntry(cache_dir, "sfm_laplacian", {"n_vertices": int(n_vertices), "k": int(k)},
                           [tri_hash, code_fingerprint("headpose/facemodel.py")], key_length=12)
        if entry.verify() is None:
            with np.load(entry.path("basis.npz")) as z:
                return z["vectors"], z["values"]

    L = graph_laplacian(triangles, n_vertices)
    # sigma slightly below 0 keeps L - sigma*I positive definite for the factorisation
    vals, vecs = eigsh(L, k=k + 1, sigma=-1e-3, which="LM", v0=np.ones(n_vertices))
    order = np.argsort(vals)
    vals, vecs = vals[order][1:], vecs[:, order][:, 1:]  # drop the constant (translation) eigenvector
    # fix the arbitrary sign so that cached and fresh results agree
    vecs = vecs * np.sign(vecs[np.argmax(np.abs(vecs), axis=0), np.arange(k)])
    if entry is not None:
        with entry.build() as tmp:
            np.savez(tmp / "basis.npz", vectors=vecs, values=vals)
    return vecs, vals


@dataclass
class FaceModel:
    """SFM 3DMM in the head frame, mm (see the module docstring for the bases' scaling).

    mean: ``(N, 3)``; shape_basis: ``(N, 3, N_b)`` = orthonormal basis x lambda_b; shape_sigma ``(N_b,)``;
    laplacian_basis: ``(N, N_l)`` = eigenvectors x lambda_l (same for x, y, z); laplacian_values ``(N_l,)``;
    expression_basis: ``(N, 3, N_e)`` or None; expression_names; triangles ``(T, 3)``; symmetry ``(N,)``
    (0-based s(k)); landmark_ibug ``(L,)`` 0-based iBUG numbers with a vertex; landmark_vertices ``(L,)``;
    subset: vertex indices, denser on rigid regions; path: the model file.
    """

    mean: np.ndarray
    shape_basis: np.ndarray
    shape_sigma: np.ndarray
    laplacian_basis: np.ndarray
    laplacian_values: np.ndarray
    expression_basis: np.ndarray | None
    expression_names: list
    triangles: np.ndarray
    symmetry: np.ndarray
    landmark_ibug: np.ndarray
    landmark_vertices: np.ndarray
    subset: np.ndarray
    path: str = ""

    @property
    def n_vertices(self) -> int:
        return self.mean.shape[0]

    @property
    def n_shape(self) -> int:
        return self.shape_basis.shape[2]

    @property
    def n_laplacian(self) -> int:
        return self.laplacian_basis.shape[1]

    @property
    def n_expression(self) -> int:
        return 0 if self.expression_basis is None else self.expression_basis.shape[2]

    def shape(self, alpha=None, beta=None, delta=None) -> np.ndarray:
        """Vertices ``(N, 3)`` of eq. 3.6: ``v_mu + sum lambda_b alpha b + sum lambda_l beta^{x,y,z} l``
        (+ expression blendshapes ``delta`` for SFM-EXP). ``alpha (N_b,)``, ``beta (N_l, 3)``, ``delta (N_e,)``."""
        v = self.mean.copy()
        if alpha is not None:
            a = np.asarray(alpha, dtype=np.float64)
            v += self.shape_basis[:, :, : len(a)] @ a
        if beta is not None:
            b = np.asarray(beta, dtype=np.float64).reshape(-1, 3)
            v += self.laplacian_basis[:, : len(b)] @ b
        if delta is not None and self.expression_basis is not None:
            d = np.asarray(delta, dtype=np.float64)
            v += self.expression_basis[:, :, : len(d)] @ d
        return v

    def normals(self, vertices: np.ndarray | None = None) -> np.ndarray:
        """Outward unit vertex normals ``(N, 3)`` of ``vertices`` (default: the mean shape)."""
        return mesh_vertex_normals(self.mean if vertices is None else vertices, self.triangles)

    def landmarks_68(self, vertices: np.ndarray) -> np.ndarray:
        """``(68, 3)`` iBUG landmark positions of ``vertices``, NaN rows where SFM defines none."""
        out = np.full((68, 3), np.nan)
        out[self.landmark_ibug] = vertices[self.landmark_vertices]
        return out


def _read_symmetry(path: Path, mean: np.ndarray) -> np.ndarray:
    rows = []
    with open(path) as f:
        for line_no, line in enumerate(f, 1):
            tok = line.split("#", 1)[0].split()
            if not tok:
                continue
            try:
                rows.append(int(tok[0]) - 1)
            except ValueError:
                raise DataError(path, f"not a vertex index: {tok[0]!r}", row=line_no) from None
    sym = np.asarray(rows, dtype=np.int64)
    n = len(mean)
    if len(sym) > n or np.any(sym < 0) or np.any(sym >= n):
        raise DataError(path, f"symmetry indices out of range for a {n}-vertex model")

    mirrored = mean * np.array([-1.0, 1.0, 1.0])
    nearest = cKDTree(mean).query(mirrored)[1]
    out = nearest.astype(np.int64)
    out[: len(sym)] = sym
    return out


def _read_ibug_map(path: Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
        mapping = data["landmark_mappings"]
    except (tomllib.TOMLDecodeError, KeyError) as e:
        raise DataError(path, f"not an iBUG->SFM TOML map: {e}") from None
    pairs = sorted((int(k) - 1, int(v)) for k, v in mapping.items())
    ibug = np.array([p[0] for p in pairs], dtype=np.int64)
    vert = np.array([p[1] for p in pairs], dtype=np.int64)
    if np.any(ibug < 0) or np.any(ibug >= 68) or np.any(vert < 0) or np.any(vert >= n):
        raise DataError(path, "landmark numbers must be 1..68 and vertex indices inside the model")
    return ibug, vert


def _rigid_subset(mean: np.ndarray, ibug: np.ndarray, vert: np.ndarray, n_target: int, seed: int) -> np.ndarray:
    """Vertex subset for ICP, denser on rigid regions (§3.6.5): ``n_target`` vertices drawn without
    replacement, favouring those above the nose bottom (forehead, eyes, nose, cheekbones; weight 1) over
    the mouth and jaw (weight 0.35): the ``n_target`` smallest random keys ``u / w``, u ~ U(0, 1).
    Deterministic from ``seed``."""
    lm = dict(zip(ibug.tolist(), vert.tolist()))
    y_nose_bottom = mean[lm[33], 1]  # iBUG 34 (0-based 33): nose bottom centre
    keep_p = np.where(mean[:, 1] > y_nose_bottom, 1.0, 0.35)
    rng = np.random.default_rng(seed)
    scores = rng.random(len(mean)) / keep_p
    return np.sort(np.argsort(scores)[: min(n_target, len(mean))])


def load_face_model(
    shared_dir: str | Path | None = None,
    n_shape: int = 50,
    n_laplacian: int = 50,
    laplacian_scale_mm: float = 1.0,
    n_subset: int = 1000,
    with_expressions: bool = True,
    cache_dir: str | Path | None = None,
    seed: int = 0,
) -> FaceModel:
    """Load the SFM 3DMM from ``<shared>/facemodel/sfm/`` and build the bases of §3.5.1 (cached per process).

    Raises :class:`DataError` naming the missing or unreadable file.
    """
    shared = resolve_shared_dir(shared_dir)
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    return _load_face_model(str(shared), n_shape, n_laplacian, float(laplacian_scale_mm), n_subset,
                            with_expressions, str(cache), seed)


@lru_cache(maxsize=4)
def _load_face_model(shared, n_shape, n_laplacian, laplacian_scale_mm, n_subset, with_expressions, cache, seed):
    sfm = Path(shared) / "facemodel" / "sfm"
    paths = {name: sfm / name for name in
             ("sfm_shape_3448.bin", "sfm_reference_symmetry.txt", "ibug_to_sfm.txt", "expression_blendshapes_3448.bin")}
    for name, p in paths.items():
        if name.startswith("expression") and not with_expressions:
            continue
        if not p.is_file():
            raise DataError(p, "missing: the SFM face model files are expected here (docs/headpose.md, facemodel/README.md)")

    try:
        shape_model = eos.morphablemodel.load_model(str(paths["sfm_shape_3448.bin"])).get_shape_model()
    except RuntimeError as e:
        raise DataError(paths["sfm_shape_3448.bin"], f"eos cannot read the model: {e}") from None
    mean = np.asarray(shape_model.get_mean(), dtype=np.float64).reshape(-1, 3)
    n = len(mean)
    basis = np.asarray(shape_model.get_orthonormal_pca_basis(), dtype=np.float64)
    eig = np.asarray(shape_model.get_eigenvalues(), dtype=np.float64)
    if n_shape > basis.shape[1]:
        raise DataError(paths["sfm_shape_3448.bin"], f"has {basis.shape[1]} components, {n_shape} requested")
    sigma = np.sqrt(np.maximum(eig[:n_shape], 0.0))
    shape_basis = (basis[:, :n_shape] * sigma).reshape(n, 3, n_shape)
    triangles = np.asarray(shape_model.get_triangle_list(), dtype=np.int64)
    # orient the triangles so that normals point out of the face (+z at the nose tip)
    nose = int(np.argmax(mean[:, 2]))
    if mesh_vertex_normals(mean, triangles)[nose, 2] < 0:
        triangles = triangles[:, [0, 2, 1]]

    if n_laplacian > 0:
        vecs, vals = laplacian_eigenbasis(triangles, n, n_laplacian, Path(cache))
        lap = vecs * (laplacian_scale_mm * np.sqrt(n))
    else:
        lap, vals = np.zeros((n, 0)), np.zeros(0)

    expr, names = None, []
    if with_expressions:
        try:
            blend = eos.morphablemodel.load_blendshapes(str(paths["expression_blendshapes_3448.bin"]))
        except RuntimeError as e:
            raise DataError(paths["expression_blendshapes_3448.bin"], f"eos cannot read the blendshapes: {e}") from None
        expr = np.stack([np.asarray(b.deformation, dtype=np.float64).reshape(n, 3) for b in blend], axis=2)
        names = [b.name for b in blend]

    symmetry = _read_symmetry(paths["sfm_reference_symmetry.txt"], mean)
    ibug, vert = _read_ibug_map(paths["ibug_to_sfm.txt"], n)
    subset = _rigid_subset(mean, ibug, vert, n_subset, seed)
    return FaceModel(mean=mean, shape_basis=shape_basis, shape_sigma=sigma, laplacian_basis=lap,
                     laplacian_values=vals, expression_basis=expr, expression_names=names, triangles=triangles,
                     symmetry=symmetry, landmark_ibug=ibug, landmark_vertices=vert, subset=subset,
                     path=str(paths["sfm_shape_3448.bin"]))
