"""The real UnityEyes assets, read at run time from ``<shared>/unityeyes`` (thesis §2.3.4, §5.3).

Nothing is copied into the repository: :func:`load_assets` reads the meshes, shape PCA, subdivision
tables, topology and textures once per process and keeps them in memory. Units are converted from the
assets' metres to millimetres; axes stay those of the .3ds files (z up, the eye looks along -y, the
eyeball centre at the origin), called the *asset frame* below.

Derived tables built here, once:

- ``subdiv``: the one-step subdivision as a sparse ``(872, 229)`` matrix, so that a deformed coarse
  shape is subdivided by one sparse product (positions and UVs alike).
- ``eyeball profile``: the eyeball mesh as two spheres fitted to its vertices (the sclera sphere and the
  corneal cap through the corneal apex and the limbus ring), and the mapping polar angle -> radius in
  the eyeball texture (the texture is a disc: azimuth in UV = azimuth about the optical axis), read
  from the mesh's own vertices and UVs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np
import scipy.sparse as sp

from nodgaze.core.errors import DataError
from nodgaze.core.paths import resolve_shared_dir

__all__ = ["EyeAssets", "load_assets", "resolve_shared_dir", "SKIN_NAMES", "IRIS_NAMES"]

SKIN_NAMES = tuple([f"f{i:02d}" for i in range(1, 6)] + [f"m{i:02d}" for i in range(1, 16)])
IRIS_NAMES = ("amber", "brown", "green", "grey", "grey_1")
# Textures are minified about 3x at the 72x120 supersampled resolution: pre-filtering to 256 px avoids
# aliasing and halves the lookup cost.
TEXTURE_SIZE = 256


def _required_files() -> list[str]:
    files = [
        "meshes/eye_region.obj", "meshes/eyeball.obj", "topology.json",
        "shape_pca/mesh_mean.txt", "shape_pca/pca_components.txt",
        "shape_pca/transformed_mean.txt", "shape_pca/transformed_std.txt",
        "subdiv/new_v_idxs_eye_region.txt", "subdiv/new_v_weights_eye_region.txt",
        "subdiv/new_tris_eye_region.txt",
    ]
    files += [f"textures/skin/{n}_color.png" for n in SKIN_NAMES]
    files += [f"textures/skin/{n}_color_look_down.png" for n in SKIN_NAMES]
    files += [f"textures/iris/eyeball_{n}.png" for n in IRIS_NAMES]
    return files


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v, vt, f = [], [], []
    try:
        for line in path.read_text().splitlines():
            s = line.split()
            if not s:
                continue
            if s[0] == "v":
                v.append([float(x) for x in s[1:4]])
            elif s[0] == "vt":
                vt.append([float(x) for x in s[1:3]])
            elif s[0] == "f":
                f.append([int(x.split("/")[0]) - 1 for x in s[1:4]])
    except (OSError, ValueError) as e:
        raise DataError(path, f"not a readable OBJ mesh ({e})") from e
    if not v or len(vt) != len(v) or not f:
        raise DataError(path, "OBJ mesh needs vertices, one UV per vertex and faces")
    return np.asarray(v), np.asarray(vt), np.asarray(f, dtype=np.int64)


def _read_texture(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise DataError(path, "not a readable image")
    img = cv2.resize(img, (TEXTURE_SIZE, TEXTURE_SIZE), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(img[..., ::-1]).astype(np.float32) / 255.0  # RGB in [0, 1]


def _whiten_sclera(tex: np.ndarray, rho_limbus: float, amount: float = 0.35) -> np.ndarray:
    """Blend the sclera part of an eyeball texture towards white.

    The textures' veins are drawn for close-ups; seen at 36x60 they turn the whole sclera pink, where
    real eye images show it nearly white (UnityEyes hides them under its wet-eye shading).
    """
    t = tex.shape[0]
    yy, xx = np.mgrid[:t, :t]
    rho = np.hypot((xx + 0.5) / t - 0.5, (yy + 0.5) / t - 0.5)
    w = amount * np.clip((rho - rho_limbus) / 0.02, 0.0, 1.0)[..., None]
    white = np.array([0.93, 0.91, 0.90], np.float32)
    return (tex * (1 - w) + white * w).astype(np.float32)


def _loadtxt(path: Path, **kw) -> np.ndarray:
    try:
        return np.loadtxt(path, **kw)
    except (OSError, ValueError) as e:
        raise DataError(path, f"not a readable table ({e})") from e


@dataclass(frozen=True)
class EyeAssets:
    """Everything the renderer needs, in millimetres and the asset frame (module docstring)."""

    root: Path
    mesh_mean: np.ndarray          # (229, 3)
    components: np.ndarray         # (687, 20)
    coeff_mean: np.ndarray         # (20,)
    coeff_std: np.ndarray          # (20,)
    region_uv: np.ndarray          # (229, 2)
    region_tris: np.ndarray        # (414, 3) int, coarse eye-region triangles
    subdiv: object                 # scipy.sparse (872, 229)
    tris: np.ndarray               # (1656, 3) int, subdivided eye-region triangles
    vertex_point: np.ndarray       # (229,) index of each coarse vertex's subdivided vertex point
    margin: np.ndarray             # (16,) coarse indices of the interior margin
    caruncle: np.ndarray           # (7,)
    loops: list                    # 6 lists of coarse indices, margin outwards
    margin_fine: np.ndarray        # subdivided vertices that lie on the margin loop (shrink-wrapped)
    limbus_dir: np.ndarray         # (32, 3) unit directions of the limbus vertices (eyeball frame)
    eyeball_radius: float          # sclera sphere radius, mm
    cornea_center: float           # corneal sphere centre on the optical axis, mm (towards -y)
    cornea_radius: float           # mm
    limbus_theta: float            # polar angle of the limbus ring about the optical axis, rad
    uv_theta: np.ndarray           # (K,) polar angles, rad, ascending
    uv_rho: np.ndarray             # (K,) texture-disc radius at those angles
    skin: dict                     # name -> (color, look_down) RGB float32 (T, T, 3)
    iris: dict                     # name -> RGB float32 (T, T, 3)


def load_assets(shared_dir: str | Path | None = None) -> EyeAssets:
    """Load (once per process and folder) the UnityEyes assets; DataError naming what is missing."""
    root = resolve_shared_dir(shared_dir) / "unityeyes"
    return _load(str(root.resolve()) if root.exists() else str(root))


@lru_cache(maxsize=4)
def _load(root_str: str) -> EyeAssets:
    root = Path(root_str)
    if not root.is_dir():
        raise DataError(root, "UnityEyes asset folder not found (set paths.shared_dir or NODGAZE_SHARED)")
    missing = [f for f in _required_files() if not (root / f).is_file()]
    if missing:
        raise DataError(root / missing[0], f"UnityEyes asset file missing ({len(missing)} missing in all)")

    _, region_uv, region_tris = _read_obj(root / "meshes/eye_region.obj")
    ball_v, ball_uv, _ = _read_obj(root / "meshes/eyeball.obj")
    ball_v = ball_v * 1000.0
    mesh_mean = _loadtxt(root / "shape_pca/mesh_mean.txt") * 1000.0
    components = _loadtxt(root / "shape_pca/pca_components.txt") * 1000.0
    coeff_mean = _loadtxt(root / "shape_pca/transformed_mean.txt").reshape(-1)
    coeff_std = _loadtxt(root / "shape_pca/transformed_std.txt").reshape(-1)
    n_coarse = len(mesh_mean)
    if mesh_mean.shape != (len(region_uv), 3) or components.shape != (3 * n_coarse, len(coeff_std)):
        raise DataError(root / "shape_pca", f"shape PCA does not match eye_region.obj ({mesh_mean.shape}, "
                        f"{components.shape})")
    idx = _loadtxt(root / "subdiv/new_v_idxs_eye_region.txt", delimiter=",").astype(np.int64)
    w = _loadtxt(root / "subdiv/new_v_weights_eye_region.txt", delimiter=",")
    tris = _loadtxt(root / "subdiv/new_tris_eye_region.txt").astype(np.int64).reshape(-1, 3)
    n_fine = len(idx)
    if w.shape != idx.shape or idx.max() >= n_coarse or tris.max() >= n_fine:
        raise DataError(root / "subdiv", "subdivision tables do not match the eye-region mesh")
    rows = np.repeat(np.arange(n_fine), idx.shape[1])
    subdiv = sp.csr_matrix((w.ravel(), (rows, idx.ravel())), shape=(n_fine, n_coarse))
    subdiv.sum_duplicates()
    # The vertex point of a coarse vertex is the fine vertex that weights it most (Loop: 5/8, boundary 3/4).
    dense = subdiv.toarray()
    vertex_point = np.argmax(dense, axis=0)

    try:
        topo = json.loads((root / "topology.json").read_text())
        er = topo["eye_region"]
        margin = np.asarray(er["interior_margin"], dtype=np.int64)
        caruncle = np.asarray(er["caruncle"], dtype=np.int64)
        loops = [np.asarray(lp, dtype=np.int64) for lp in er["loops"]]
        limbus = np.asarray(topo["eyeball"]["iris_limbus"], dtype=np.int64)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise DataError(root / "topology.json", f"not a readable topology file ({e})") from e
    margin_set = set(margin.tolist())
    # Fine vertices built only from margin vertices lie on the margin loop (vertex and edge points).
    support = [set(np.nonzero(dense[i])[0].tolist()) for i in range(n_fine)]
    margin_fine = np.asarray([i for i, s in enumerate(support) if s and s <= margin_set], dtype=np.int64)

    # Eyeball: optical axis along -y. Polar angle theta from the axis, texture-disc radius rho.
    r = np.linalg.norm(ball_v, axis=1)
    theta = np.arccos(np.clip(-ball_v[:, 1] / r, -1.0, 1.0))
    rho = np.hypot(ball_uv[:, 0] - 0.5, ball_uv[:, 1] - 0.5)
    lim = ball_v[limbus]
    limbus_theta = float(np.mean(np.arccos(np.clip(-lim[:, 1] / np.linalg.norm(lim, axis=1), -1, 1))))
    sclera_r = float(np.median(r[theta > np.radians(60)]))
    apex = float(r[np.argmin(theta)])
    lim_r = float(np.mean(np.linalg.norm(lim, axis=1)))
    a_l, l_l = lim_r * np.cos(limbus_theta), lim_r * np.sin(limbus_theta)
    # Corneal sphere with centre c on the axis through the apex and the limbus ring.
    c = (apex**2 - a_l**2 - l_l**2) / (2.0 * (apex - a_l))
    cornea_radius = apex - c
    # The disc mapping holds on the front; behind ~100 deg the UVs unfold elsewhere (never visible).
    front = theta < np.radians(100)
    order = np.argsort(theta[front])
    th_s, rho_s = theta[front][order], rho[front][order]
    grid = np.linspace(0.0, th_s.max(), 64)
    rho_grid = np.interp(grid, th_s, np.maximum.accumulate(rho_s))

    skin = {n: (_read_texture(root / f"textures/skin/{n}_color.png"),
                _read_texture(root / f"textures/skin/{n}_color_look_down.png")) for n in SKIN_NAMES}
    iris = {n: _whiten_sclera(_read_texture(root / f"textures/iris/eyeball_{n}.png"),
                              float(np.interp(limbus_theta, grid, rho_grid))) for n in IRIS_NAMES}
    return EyeAssets(root=root, mesh_mean=mesh_mean, components=components, coeff_mean=coeff_mean,
                     coeff_std=coeff_std, region_uv=region_uv, region_tris=region_tris, subdiv=subdiv, tris=tris,
                     vertex_point=vertex_point, margin=margin, caruncle=caruncle, loops=loops,
                     margin_fine=margin_fine, limbus_dir=lim / np.linalg.norm(lim, axis=1, keepdims=True),
                     eyeball_radius=sclera_r, cornea_center=float(c), cornea_radius=float(cornea_radius),
                     limbus_theta=limbus_theta, uv_theta=grid, uv_rho=rho_grid, skin=skin, iris=iris)
