"""Out-of-model identities for the synthetic RGB-D benchmark (docs/headpose.md "Out-of-model heads").

The tracker fits the SFM 3DMM (thesis §3.5.1, eq. 3.5-3.9). A test face drawn from the same SFM span can
be represented exactly, so "online 3DMM beats the mean shape" and the Laplacian bases / symmetry term
(eq. 3.6, 3.9) would have nothing to correct. Real faces differ from any PCA model by a few mm; this
module builds faces that do too:

- :func:`out_of_model_displacement`: a smooth random displacement field over the face mesh (a sum of
  Gaussian radial basis bumps, sigma 18-40 mm, plus bumps on one side of the face only, so left and
  right differ), **projected onto the orthogonal complement** of span{mean shape, all SFM bases,
  the six infinitesimal rigid motions} and rescaled to a target RMS. The least-squares SFM fit of
  the result (with free scale and a small rigid motion) therefore leaves at least that RMS as
  residual: the face is provably out of the model (tests/synth/test_rgbd_identity.py).
- :func:`scan_head`: a head that does not come from the SFM at all, the BIWI Kinect Head Pose
  Database's head template mesh of person 01 (``<shared>/fixtures/biwi/hpdb/01.obj``, 6,918 vertices;
  Fanelli et al. 2013, non-commercial research use only; read from the shared folder at run time,
  never copied). It is brought into the SFM head frame by the BIWI->SFM axis flip diag(1, -1, -1)
  (``fixtures/README.md``) and a rigid point-to-plane ICP (Open3D) of the SFM mean face onto it; the
  68 landmarks are the scan vertices nearest to the SFM mean's landmark vertices, the SFM expression
  blendshapes are carried over from the nearest SFM vertex with a fall-off away from the face.
- :func:`scan_photo_texture`: the scanned head's colour from the real photograph of that person which the
  fixture holds (BIWI sequence 01, frame 3: ``frame_00003_rgb.png`` with its ground-truth pose and the RGB
  calibration): every scan vertex is projected into the photo (``X_rgb = R_cal (R_pose X + T) + t_cal``),
  so the photo is the scan's texture at full resolution where the vertex is seen (Open3D ray-cast
  visibility, facing the camera); vertices the photo does not see take the colour of the nearest seen one.
  The test data only (the renders' realism), not the method; ``<script>@biwi01flat`` keeps the earlier
  synthetic albedo (skin, darker brows, eyes and lips) as the named contrast.
- :func:`perturb_skull`: the skull/hair ellipsoid behind an SFM face gets low-frequency radial bumps
  and a hair layer of random thickness, so neither the back of the head nor the hair is an SFM- or
  ellipsoid-exact shape.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np
from scipy.spatial import cKDTree

from nodgaze.core.errors import DataError

__all__ = ["rigid_generators", "out_of_model_displacement", "sfm_fit_residual_mm", "perturb_skull",
           "load_obj", "ScanHead", "scan_head", "SCAN_HEADS", "SCAN_PHOTOS", "ScanTexture", "scan_photo_texture"]

# name -> path under the shared folder (docs/headpose.md names the source and licence)
SCAN_HEADS = {"biwi01": "fixtures/biwi/hpdb/01.obj", "biwi01flat": "fixtures/biwi/hpdb/01.obj"}
# name -> (BIWI sequence folder under the shared folder, frame stem): the real photo that textures the scan
# (scan_photo_texture); a scan without an entry is rendered with the synthetic albedo (head.make_scan_head)
SCAN_PHOTOS = {"biwi01": ("fixtures/biwi/hpdb/01", "frame_00003")}


def rigid_generators(V: np.ndarray) -> np.ndarray:
    """``(3V, 6)`` the infinitesimal rigid motions of the vertex set ``V (V, 3)`` (3 translations, 3
    rotations about the centroid) as flattened displacement fields."""
    c = V - V.mean(0)
    n = len(V)
    G = np.zeros((n, 3, 6))
    for k in range(3):
        G[:, k, k] = 1.0
    for k, axis in enumerate(np.eye(3)):
        G[:, :, 3 + k] = np.cross(axis, c)
    return G.reshape(3 * n, 6)


def _span(mean: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """Orthonormal ``(3V, k)`` basis of span{mean, SFM basis, rigid motions of the mean}."""
    A = np.hstack([mean.reshape(-1, 1), basis, rigid_generators(mean)])
    Q, r = np.linalg.qr(A)
    return Q[:, np.abs(np.diag(r)) > 1e-9 * np.abs(r).max()]


def _bumps(V: np.ndarray, centres: np.ndarray, sigmas: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    d2 = ((V[:, None, :] - centres[None]) ** 2).sum(-1)
    w = np.exp(-0.5 * d2 / sigmas[None] ** 2)
    return w @ vectors


def out_of_model_displacement(mean: np.ndarray, basis: np.ndarray, rng: np.random.Generator,
                              rms_mm: float = 3.0, asymmetry_mm: float = 2.0, n_bumps: int = 14,
                              n_side_bumps: int = 5) -> np.ndarray:
    """A smooth ``(V, 3)`` displacement of the face ``mean`` outside span{mean, ``basis``, rigid motions}
    with RMS ``rms_mm + asymmetry_mm`` combined in quadrature (module docstring). ``asymmetry_mm``: the RMS
    of the part made of bumps on one (random) side of the face only."""
    V = np.asarray(mean, np.float64)
    lo, hi = V.min(0), V.max(0)

    def field(n, side=0.0):
        c = rng.uniform(lo, hi, (n, 3))
        if side:
            c[:, 0] = side * rng.uniform(15.0, hi[0], n)
        c[:, 2] = np.maximum(c[:, 2], hi[2] - 60.0)  # on the face, not inside the head
        return _bumps(V, c, rng.uniform(18.0, 40.0, n), rng.normal(0.0, 1.0, (n, 3)))

    Q = _span(V, basis)

    def project(d, target):
        d = d.reshape(-1)
        d = d - Q @ (Q.T @ d)
        rms = np.sqrt(np.mean(d.reshape(-1, 3) ** 2) * 3)  # per-vertex RMS of the 3D displacement
        return (d * (target / max(rms, 1e-12))).reshape(-1, 3) if target > 0 else np.zeros_like(V)

    d = project(field(n_bumps), rms_mm)
    if asymmetry_mm > 0:
        d = d + project(field(n_side_bumps, side=float(rng.choice([-1.0, 1.0]))), asymmetry_mm)
        d = project(d, float(np.hypot(rms_mm, asymmetry_mm)))  # the sum, again outside the span
    return d


def sfm_fit_residual_mm(V: np.ndarray, mean: np.ndarray, basis: np.ndarray) -> float:
    """Per-vertex RMS (mm) of the linear least-squares fit of ``V (V, 3)`` by ``s mean + basis alpha`` plus a
    small rigid motion (the SFM's best reconstruction with free scale; eq. 3.5)."""
    A = np.hstack([mean.reshape(-1, 1), basis, rigid_generators(mean)])
    y = np.asarray(V, np.float64).reshape(-1)
    x, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = (y - A @ x).reshape(-1, 3)
    return float(np.sqrt(np.mean((r ** 2).sum(1))))


def perturb_skull(sV: np.ndarray, centre: np.ndarray, axes: np.ndarray, rng: np.random.Generator,
                  bump_mm: float = 5.0, hair_mm: tuple[float, float] = (3.0, 14.0),
                  hair_score: np.ndarray | None = None) -> np.ndarray:
    """The skull ellipsoid ``sV`` with low-frequency radial bumps of RMS about ``bump_mm`` and a hair layer of
    random thickness in ``hair_mm`` (outward, weighted by ``hair_score`` in [0, 1]); the front half
    (behind the face) is left as it is so the face stays in front of the skull."""
    rel = (sV - centre) / axes
    u = rel / np.maximum(np.linalg.norm(rel, axis=1, keepdims=True), 1e-9)
    n = 9
    c = rng.normal(size=(n, 3))
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    ang = np.arccos(np.clip(u @ c.T, -1, 1))
    w = np.exp(-0.5 * (ang / rng.uniform(0.35, 0.8, n)) ** 2)
    r = w @ rng.normal(0.0, 1.0, n)
    r = r / max(float(np.sqrt(np.mean(r ** 2))), 1e-9) * bump_mm
    if hair_score is not None:
        thick = rng.uniform(*hair_mm)
        wave = 1.0 + 0.35 * np.sin(rng.uniform(2, 5) * np.arctan2(u[:, 0], u[:, 2]) + rng.uniform(0, 6.3))
        r = r + thick * wave * hair_score
    back = 1.0 - np.clip((rel[:, 2] + 0.1) / 0.5, 0.0, 1.0) ** 2  # 1 at the back, 0 from z = +0.4 on
    return sV + u * (r * back)[:, None]


def load_obj(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(V, 3)`` and triangles ``(T, 3)`` (0-based) of a Wavefront OBJ (``v``/``f`` lines only;
    polygons are fanned into triangles)."""
    p = Path(path)
    if not p.is_file():
        raise DataError(p, "scanned head mesh not found (the BIWI fixture: ../shared/fixtures/biwi/hpdb/01.obj)")
    V, F = [], []
    for line in p.read_text().splitlines():
        if line.startswith("v "):
            V.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(x.split("/")[0]) for x in line.split()[1:]]
            F += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    if not V or not F:
        raise DataError(p, "no vertices or faces in this OBJ file")
    V, F = np.asarray(V, np.float64), np.asarray(F, np.int64)
    F = F - 1 if F.min() >= 1 else F
    if F.max() >= len(V) or F.min() < 0:
        raise DataError(p, "face indices out of range")
    return V, F


class ScanHead:
    """A scanned head in the SFM head frame: ``V (V, 3)``, ``F (T, 3)``, ``landmarks68 (68,)`` vertex indices,
    ``blendshapes (B, V, 3)``, ``face (V,)`` in [0, 1] (1 = the SFM face region, 0 = back of the head / hair),
    ``align_rmse_mm`` of the SFM mean on the scan after ICP."""

    def __init__(self, V, F, landmarks68, blendshapes, face, align_rmse_mm):
        self.V, self.F, self.landmarks68 = V, F, landmarks68
        self.blendshapes, self.face, self.align_rmse_mm = blendshapes, face, align_rmse_mm


@lru_cache(maxsize=4)
def _scan_head_cached(path: str, sfm_key: str, mean_bytes: bytes, lm_bytes: bytes, bs_bytes: bytes,
                      bs_shape: tuple) -> ScanHead:
    # in function: open3d adds ~1.0 s to start-up (python -X importtime)
    import open3d as o3d

    mean = np.frombuffer(mean_bytes, np.float64).reshape(-1, 3).copy()
    lm_idx = np.frombuffer(lm_bytes, np.int64)
    bs = np.frombuffer(bs_bytes, np.float64).reshape(bs_shape)
    V, F = load_obj(path)
    V = V * np.array([1.0, -1.0, -1.0])  # BIWI model frame -> SFM frame axes (fixtures/README.md); a rotation,
    # so the (outward, counter-clockwise) winding is kept
    # initial placement: nose tips (largest z near the face's centre line) on each other
    def nose(P):
        near = np.abs(P[:, 0]) < 15
        return P[near][np.argmax(P[near, 2])]
    V = V - nose(V) + nose(mean)
    tgt = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(V))
    tgt.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=12.0, max_nn=30))
    src = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(mean))
    T = np.eye(4)
    for dist in (30.0, 15.0, 8.0):
        T = o3d.pipelines.registration.registration_icp(
            src, tgt, dist, T, o3d.pipelines.registration.TransformationEstimationPointToPlane(),
            o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=60)).transformation
    # the scan into the SFM frame: X_sfm = T^-1 X_scan
    Ti = np.linalg.inv(T)
    V = V @ Ti[:3, :3].T + Ti[:3, 3]
    tree = cKDTree(V)
    dist, near = tree.query(mean)
    rmse = float(np.sqrt(np.mean(np.minimum(dist, 20.0) ** 2)))
    landmarks = near[lm_idx]
    # per scan vertex: distance to the SFM face -> face weight; blendshapes from the nearest SFM vertex
    d_face, nn = cKDTree(mean).query(V)
    face = np.clip(1.0 - (d_face - 4.0) / 16.0, 0.0, 1.0)
    blend = bs[:, nn, :] * face[None, :, None]
    return ScanHead(V, F, landmarks.astype(np.int64), blend, face, rmse)


def scan_head(name: str, shared_dir: str | Path, sfm) -> ScanHead:
    """The scanned head ``name`` (:data:`SCAN_HEADS`) aligned to the SFM frame of ``sfm`` (module docstring)."""
    if name not in SCAN_HEADS:
        raise ValueError(f"unknown scanned head {name!r}; known: {sorted(SCAN_HEADS)}")
    path = Path(shared_dir) / SCAN_HEADS[name]
    if not path.is_file():
        raise DataError(path, f"scanned head {name!r} not found (BIWI fixture; ../shared/fixtures/README.md)")
    return _scan_head_cached(str(path), name, np.ascontiguousarray(sfm.mean).tobytes(),
                             np.ascontiguousarray(sfm.landmarks68, np.int64).tobytes(),
                             np.ascontiguousarray(sfm.blendshapes).tobytes(), sfm.blendshapes.shape)


def _number_rows(path: Path, widths: list[int]) -> list[list[float]]:
    """The non-blank lines of a BIWI text file (``*_pose.txt``, ``*.cal``) as numbers, checked against the
    expected count per line (synth reads these itself: the BIWI reader is on the floor above)."""
    if not path.is_file():
        raise DataError(path, "BIWI file not found (../shared/fixtures/README.md)")
    rows = []
    for k, line in enumerate(path.read_text().splitlines(), start=1):
        if line.strip():
            try:
                rows.append((k, [float(x) for x in line.split()]))
            except ValueError:
                raise DataError(path, "not a row of numbers", row=k) from None
    if [len(r) for _, r in rows] != widths:
        raise DataError(path, f"expected {len(widths)} rows of {widths} numbers, got {[len(r) for _, r in rows]}")
    return [r for _, r in rows]


class ScanTexture(NamedTuple):
    """A scan's photo texture: ``image (h, w, 3)`` RGB float in [0, 1], per scan vertex (OBJ order) its pixel
    coordinates ``uv (V, 2)`` in the photo, ``weight (V,)`` in [0, 1] (how well the photo sees it: visible and
    facing the camera) and ``colour (V, 3)`` (the photo's colour where seen, else the nearest seen vertex's)."""

    image: np.ndarray
    uv: np.ndarray
    weight: np.ndarray
    colour: np.ndarray


def scan_photo_texture(name: str, shared_dir: str | Path, tol_mm: float = 3.0) -> ScanTexture:
    """The photo texture of the scanned head ``name`` (:data:`SCAN_PHOTOS`; module docstring)."""
    # in function: open3d adds ~1.0 s to start-up (python -X importtime)
    import open3d as o3d

    if name not in SCAN_PHOTOS:
        raise ValueError(f"scanned head {name!r} has no photo; with one: {sorted(SCAN_PHOTOS)}")
    seq, stem = SCAN_PHOTOS[name]
    folder = Path(shared_dir) / seq
    png = folder / f"{stem}_rgb.png"
    bgr = cv2.imread(str(png), cv2.IMREAD_COLOR)
    if bgr is None:
        raise DataError(png, f"the photo of scanned head {name!r} cannot be read (BIWI fixture; ../shared/fixtures/README.md)")
    V, F = load_obj(Path(shared_dir) / SCAN_HEADS[name])
    pose = _number_rows(folder / f"{stem}_pose.txt", [3, 3, 3, 3])
    R, T = np.array(pose[:3]), np.array(pose[3])
    cal = _number_rows(folder / "rgb.cal", [3, 3, 3, 4, 3, 3, 3, 3, 2])
    K, R_cal, t_cal = np.array(cal[:3]), np.array(cal[4:7]), np.array(cal[7])
    X = (V @ R.T + T) @ R_cal.T + t_cal  # model -> depth camera -> RGB camera (fixtures/README.md)
    if np.any(X[:, 2] <= 0):
        raise DataError(folder / f"{stem}_pose.txt", "the pose puts part of the scan behind the RGB camera")
    uv = X[:, :2] / X[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]
    h, w = bgr.shape[:2]
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(X.astype(np.float32)), o3d.core.Tensor(F.astype(np.uint32)))
    dist = np.linalg.norm(X, axis=1)
    d = X / dist[:, None]
    ans = scene.cast_rays(o3d.core.Tensor(np.concatenate([np.zeros_like(d), d], 1).astype(np.float32)))
    visible = ans["t_hit"].numpy() >= dist - tol_mm
    # facing: area-weighted vertex normals (the OBJ's winding may be either way: |cos|)
    fn = np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])
    n = np.zeros_like(X)
    for k in range(3):
        np.add.at(n, F[:, k], fn)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    facing = np.abs(np.einsum("ij,ij->i", n, d))
    inside = (uv[:, 0] >= 0) & (uv[:, 0] <= w - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= h - 1)
    weight = visible * inside * np.clip((facing - 0.2) / 0.3, 0.0, 1.0)
    img = bgr[:, :, ::-1].astype(np.float32) / 255.0
    q = np.clip(np.round(uv).astype(int), 0, [w - 1, h - 1])
    colour = img[q[:, 1], q[:, 0]].astype(np.float64)
    good = weight > 0.8
    if good.sum() < 100:
        raise DataError(png, f"the photo sees only {int(good.sum())} vertices of scanned head {name!r}")
    _, near = cKDTree(V[good]).query(V[~good])
    colour[~good] = colour[good][near]
    return ScanTexture(img, uv, weight, colour)
