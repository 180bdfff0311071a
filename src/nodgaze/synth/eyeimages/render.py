"""A UnityEyes-style eye renderer of our own over the real assets (thesis §2.3.4, §5.3, §6.4.1).

Frames
    *Asset frame*: that of the UnityEyes files (z up, the eye looks along -y, eyeball centre at the
    origin), millimetres. *Head frame*: docs/conventions.md (x across the face, y up, z out of the face), related by
    ``X_asset = R_ASSET_HEAD @ X_head``. *Camera frame*: docs/conventions.md (x right, y down, z forward), the
    camera of the eye image, i.e. the normalized camera of the eye: it sits on a sphere of radius
    ``CAMERA_DISTANCE_MM`` around the eyeball centre and looks at it, so the eyeball centre projects to
    the centre of the full (UnityEyes-sized, 640x480) virtual image.

    ``R_cam_head = euler_to_rotation_matrix(head_yaw, head_pitch, 0)`` (nodgaze.geometry), so that
    ``rotation_to_head_pitchyaw(R_cam_head)`` gives back the head pitch/yaw; ``t_cam_head = (0, 0, d)``
    with the head-frame origin at the eyeball centre.

Eye model, per sample
    - Eye-region shape = PCA mean + components @ coefficients, then lid animation on the coarse mesh:
      the six edge loops around the eye opening rotate about the axis through the inner corner and
      each loop's outer corner by an angle proportional to the eyeball (optical-axis) pitch, strengths
      (1, 1, 1, 0.8, 0.4, 0.2) from the margin outwards (each vertex keeping its distance to the eyeball
      centre, so the lids slide over the globe), the lower lid at a third of the upper lid, half
      the motion for upward gaze; the ring of vertices just outside the loops follows with half the
      offset of its loop neighbours (skin stretching). One subdivision step (sparse matrix), then the
      margin is shrink-wrapped onto the eyeball surface plus a skin thickness.
    - Eyeball = the eyeball mesh as two spheres (sclera + corneal cap, fitted to eyeball.obj at load),
      rotated by the optical axis ``R_eye = Rz(-yaw) @ Rx(-pitch)`` (asset frame), textured through
      the disc UV mapping of eyeball.obj with the pupil and iris radii rescaled in texture space.
    - Shading: ambient + directional Lambert, Blinn-Phong specular (strong and sharp on the cornea,
      weak on skin), lid shadows on the eyeball by shadow rays against the skin mesh, lashes as a
      darkening of the lid rims (strongest on the upper lid). The skin is lit
      per vertex (Gouraud: 872 vertices, finer than the output pixels) and textured per ray.

Rasterisation
    Rays are cast only through the output crop window (the crop of a 640x480 image,
    ``crop.eye_crop_box``); adaptive anti-aliasing re-samples pixels on surface edges with
    ``supersample`` x ``supersample`` rays, box-filtered (the ``INTER_AREA`` box). Two backends compute the
    same model (``backend``):

    - ``"compiled"`` (default): the numba kernels of :mod:`nodgaze.synth.eyeimages.kernels` — the skin
      rasterised onto each ray grid of the window (exactly the camera rays' nearest hits, with their
      barycentrics), the eyeball by exact ray-sphere intersection, the z-buffer per ray, all shading and
      the lid-shadow test per ray in compiled loops.
    - ``"open3d"``: the previous path, kept as the reference — skin by Open3D's ``RaycastingScene`` (one
      BVH per batch of samples, their meshes side by side), shading vectorised in numpy.

    They agree to ~0.005 grey levels per pixel on average (tests/synth/test_eyes_kernels.py); landmarks
    do not depend on the backend. docs/eyes.md has the measurements behind this choice.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import cv2
import numpy as np
import scipy.sparse as sp

from nodgaze.eyes.crop import eye_crop_box
from nodgaze.eyes.eyeball import CAMERA_DISTANCE_MM, FOCAL_PX, FULL_HW, R_ASSET_HEAD, eyeball_rotation
from nodgaze.eyes.layout import NUM_CARUNCLE, NUM_MARGIN
from nodgaze.geometry import euler_to_rotation_matrix
from nodgaze.synth.eyeimages import kernels
from nodgaze.synth.eyeimages.assets import EyeAssets, load_assets

__all__ = ["EyeParams", "EyeGeometry", "EyeRender", "EyeRenderer"]

LOOP_STRENGTHS = (1.0, 1.0, 1.0, 0.8, 0.4, 0.2)
LOWER_LID_FACTOR = 1.0 / 3.0
UPWARD_DAMPING = 0.5
SKIN_THICKNESS_MM = 0.3
SHADOW_RANGE_MM = 4.0
SHADOW_STRENGTH = 0.6
LASH_WEIGHTS = ((1.0, 0.25), (1.0, 0.25), (0.35, 0.0))  # (upper, lower) for loops 0, 1, 2
CORNEA_ETA = 1.0 / 1.376   # air -> cornea
BATCH_SPACING_MM = 1000.0  # meshes of one batch side by side in one scene
MAX_HIT_MM = 400.0
PUPIL_IN_TEXTURE = 0.47      # pupil radius / limbus radius in the iris textures (measured)
LOOK_DOWN_FULL_DEG = 35.0    # gaze pitch at which the look-down skin texture is fully blended in
# "compiled": skin rasterised and every ray shaded by the numba kernels of nodgaze.synth.eyeimages.kernels (default);
# "open3d": the previous path, skin by Open3D ray casting and numpy shading (kept as the reference of the
# speed and fidelity comparisons, docs/eyes.md "Speed")
BACKENDS = ("compiled", "open3d")


@dataclass
class EyeParams:
    """Everything that defines one render (all angles radians).

    ``eye_pitchyaw`` is the *optical* axis relative to the head (what is rendered); labels are made from
    it by the dataset layer (kappa, label bias). ``lid_aperture``: a person's extra opening of the upper
    lid (radians, added to the upper loops' gaze-driven rotation with their strengths). ``lash``: how
    much the lashes darken the lid rims (0..1). ``light_dir`` is a unit vector towards the light, in the
    asset (head-fixed) frame. ``crop_jitter`` = (dx, dy, log_scale): crop-centre shift in eye widths and
    log of the crop-size factor (zeros = the fixed evaluation crop, thesis §5.6.4).
    """

    shape: np.ndarray
    skin: str = "f01"
    iris: str = "brown"
    iris_size: float = 1.0
    pupil_size: float = 0.35
    eye_pitchyaw: np.ndarray = field(default_factory=lambda: np.zeros(2))
    head_pitchyaw: np.ndarray = field(default_factory=lambda: np.zeros(2))
    light_dir: np.ndarray = field(default_factory=lambda: np.array([0.3, -0.9, 0.3]))
    light_intensity: float = 0.7
    lash: float = 0.5
    ambient: float = 0.55
    skin_gain: np.ndarray = field(default_factory=lambda: np.ones(3))
    crop_jitter: np.ndarray = field(default_factory=lambda: np.zeros(3))
    lid_aperture: float = 0.0  # a person's extra upper-lid opening (rad; the lid loops' rotation, > 0 = wider)


@dataclass
class EyeRender:
    """One render. 2D coordinates: output-image pixels (x right, y down); 3D: camera frame, mm.

    landmarks_2d / landmarks_3d: ``(55, ·)`` = 16 interior margin, 7 caruncle, 32 limbus.
    iris_center_2d: mean of the 32 limbus points in the image (thesis §5.3); iris_center_3d: centre of
    the limbus ring. full_landmarks_2d: the same landmarks in the 640x480 virtual image (UnityEyes JSON).
    box: crop window ``(x0, y0, w, h)`` in the full image.
    """

    image: np.ndarray
    landmarks_2d: np.ndarray
    landmarks_3d: np.ndarray
    iris_center_2d: np.ndarray
    iris_center_3d: np.ndarray
    full_landmarks_2d: np.ndarray
    full_iris_center_2d: np.ndarray
    optical_axis: np.ndarray
    R_cam_head: np.ndarray
    eyeball_center: np.ndarray
    box: np.ndarray


@dataclass
class EyeGeometry:
    """Per-sample geometry: asset-frame fine mesh, rotations, landmarks (camera mm, full-image px)."""

    fine: np.ndarray
    R_eye: np.ndarray
    R_cam_head: np.ndarray
    R_ca: np.ndarray
    t: np.ndarray
    landmarks_3d: np.ndarray
    full_landmarks_2d: np.ndarray
    full_iris_center_2d: np.ndarray
    optical_axis: np.ndarray


def _rodrigues_points(points, pivot, axis, angles):
    """Rotate ``points (..., N, 3)`` about the lines (pivot, unit axis ``(..., N, 3)``) by per-point angles."""
    v = points - pivot
    c, s = np.cos(angles)[..., None], np.sin(angles)[..., None]
    return pivot + v * c + np.cross(axis, v) * s + axis * np.sum(axis * v, axis=-1, keepdims=True) * (1 - c)


_REMAP_COLS = 8192


def _remap(tex: np.ndarray, mx: np.ndarray, my: np.ndarray) -> np.ndarray:
    """Bilinear texture lookup ``(N, 3)`` at remap coordinates, clamped at the borders."""
    n = mx.size
    if n > _REMAP_COLS:  # cv2.remap needs fewer than 2**15 columns: fold into rows
        rows = -(-n // _REMAP_COLS)
        pad = rows * _REMAP_COLS - n
        mx = np.pad(mx.ravel(), (0, pad)).reshape(rows, _REMAP_COLS)
        my = np.pad(my.ravel(), (0, pad)).reshape(rows, _REMAP_COLS)
    out = cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return out.reshape(-1, tex.shape[2])[:n]


def _rot_rows(R: np.ndarray, k: np.ndarray, v: np.ndarray, transpose: bool = False) -> np.ndarray:
    """``R[k[n]] @ v[n]`` (or ``R[k[n]].T @ v[n]``) for rows ``v (N, 3)``, per-sample matrices ``R (K, 3, 3)``.

    Rays come grouped by sample (``k`` non-decreasing), so one small matrix product per run of equal
    ``k``; any other order falls back to a gather.
    """
    if len(k) and np.all(k[1:] >= k[:-1]):
        out = np.empty_like(v)
        cuts = np.concatenate([[0], np.flatnonzero(np.diff(k)) + 1, [len(k)]])
        for a, b in zip(cuts[:-1], cuts[1:]):
            M = R[k[a]]
            out[a:b] = v[a:b] @ (M if transpose else M.T)
        return out
    Rk = R[k].transpose(0, 2, 1) if transpose else R[k]
    return np.einsum("nij,nj->ni", Rk, v)


def _first_sphere_hit(o, d, center, radius):
    """Distance along unit rays (origins ``o (N, 3)``, directions ``d (N, 3)``) to the first hit of a
    sphere; inf where missed."""
    oc = o - center
    b = np.einsum("ij,ij->i", oc, d)
    disc = b * b - (np.einsum("ij,ij->i", oc, oc) - np.float32(radius * radius))
    t = -b - np.sqrt(np.maximum(disc, 0.0))
    return np.where((disc > 0) & (t > 0), t, np.float32(np.inf))


class EyeRenderer:
    """Renders :class:`EyeParams` into :class:`EyeRender` crops (thesis §5.3, §5.6.4, §6.4.1).

    ``height, width``: output size (36x60 default); ``supersample``: rays per output pixel per axis;
    ``eye_width_frac``: eye width (corner to corner) / crop width of the fixed crop (thesis §5.7.4: 0.5).
    """

    def __init__(self, shared_dir=None, height: int = 36, width: int = 60, supersample: int = 2,
                 eye_width_frac: float = 0.5, assets: EyeAssets | None = None, antialias: str = "adaptive",
                 backend: str = "compiled"):
        if antialias not in ("adaptive", "uniform"):
            raise ValueError(f"antialias must be 'adaptive' or 'uniform', got {antialias!r}")
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        self.antialias = antialias
        self.backend = backend
        self.assets = assets if assets is not None else load_assets(shared_dir)
        self.height, self.width = int(height), int(width)
        self.supersample = int(supersample)
        self.eye_width_frac = float(eye_width_frac)
        self.K = np.array([[FOCAL_PX, 0.0, FULL_HW[1] / 2.0], [0.0, FOCAL_PX, FULL_HW[0] / 2.0], [0, 0, 1.0]])
        # 4-neighbourhood: every class change between two pixels is seen by both of them.
        self._kernel = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], np.uint8)
        self._precompute()

    # -- precomputation --------------------------------------------------------------------------
    def _precompute(self) -> None:
        a = self.assets
        n = len(a.mesh_mean)
        self.fine_uv = np.asarray(a.subdiv @ a.region_uv)
        self.fine_uv32 = self.fine_uv.astype(np.float32)
        mean = a.mesh_mean
        self.pivot = int(a.margin[0])  # inner corner of the lid margin (the caruncle side, x < 0)
        seen: set[int] = set()
        loop_idx, loop_outer, loop_gain_up, loop_gain_low = [], [], [], []
        lash_coarse = np.zeros(n)
        for loop_no, (strength, loop) in enumerate(zip(LOOP_STRENGTHS, a.loops)):
            outer = int(loop[np.argmax(mean[loop, 0])])
            p0, p1 = mean[self.pivot], mean[outer]
            keep = [int(i) for i in loop if int(i) not in seen and int(i) != self.pivot]
            seen.update(keep)
            pts = mean[keep]
            frac = np.clip((pts[:, 0] - p0[0]) / (p1[0] - p0[0]), 0.0, 1.0)
            upper = pts[:, 2] > p0[2] + frac * (p1[2] - p0[2])
            loop_idx.append(np.asarray(keep))
            loop_outer.append(np.full(len(keep), outer))
            loop_gain_up.append(np.where(upper, strength, 0.0))
            loop_gain_low.append(np.where(upper, 0.0, strength * LOWER_LID_FACTOR))
            if loop_no < len(LASH_WEIGHTS):
                lash_coarse[keep] = np.where(upper, LASH_WEIGHTS[loop_no][0], LASH_WEIGHTS[loop_no][1])
        margin_set = set(a.margin.tolist())
        self.anterior_idx = np.asarray([int(i) for i in a.loops[1] if int(i) not in margin_set])
        dist = np.linalg.norm(mean[self.anterior_idx][:, None] - mean[a.margin][None], axis=2)
        self.anterior_near = np.argmin(dist, axis=1)
        self.loop_idx = np.concatenate(loop_idx)
        self.loop_outer = np.concatenate(loop_outer)
        self.loop_gain_up = np.concatenate(loop_gain_up)
        self.loop_gain_low = np.concatenate(loop_gain_low)
        # One ring outside the loops follows with half the mean offset of its loop neighbours.
        in_loop = np.zeros(n, bool)
        in_loop[self.loop_idx] = True
        edges = np.concatenate([a.region_tris[:, [0, 1]], a.region_tris[:, [1, 2]], a.region_tris[:, [2, 0]]])
        edges = np.concatenate([edges, edges[:, ::-1]])
        sel = (~in_loop[edges[:, 0]]) & in_loop[edges[:, 1]]
        e = np.unique(edges[sel], axis=0)
        adj = sp.csr_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
        deg = np.asarray(adj.sum(axis=1)).ravel()
        self.ring = sp.diags(np.where(deg > 0, 0.5 / np.maximum(deg, 1), 0.0)) @ adj
        # Vertex normals = incidence @ face normals.
        tris = a.tris
        m = len(tris)
        self.vf_incidence = sp.csr_matrix((np.ones(3 * m), (tris.ravel(), np.repeat(np.arange(m), 3))),
                                          shape=(a.subdiv.shape[0], m))
        fine_mean = np.asarray(a.subdiv @ mean)
        fn = np.cross(fine_mean[tris[:, 1]] - fine_mean[tris[:, 0]], fine_mean[tris[:, 2]] - fine_mean[tris[:, 0]])
        # Normals must face out of the face (-y) for shading.
        self.normal_sign = -1.0 if np.sum(fn[:, 1]) > 0 else 1.0
        self.tris_u32 = np.ascontiguousarray(tris.astype(np.uint32))
        # Per-face corner rows (diffuse, specular, texture map x, y); the texture part is fixed by the UVs.
        tsize = next(iter(a.skin.values()))[0].shape[0]
        mx, my = self._tex_maps(self.fine_uv[:, 0], self.fine_uv[:, 1], tsize)
        self.face_attr = np.zeros((len(tris), 3, 5), np.float32)
        self.face_attr[:, :, 2] = mx.ravel()[tris]
        self.face_attr[:, :, 3] = my.ravel()[tris]
        # Lashes are sub-pixel strands at 36x60: rendered as the darkening they cause along the lid rims.
        self.face_attr[:, :, 4] = np.asarray(a.subdiv @ lash_coarse)[tris]
        self.rho_limbus = float(np.interp(a.limbus_theta, a.uv_theta, a.uv_rho))
        self.iris_plane = float(np.mean(-self.limbus_points(1.0)[:, 1]))  # axial depth of the limbus ring
        self.skin_mean = {k: v[0].reshape(-1, 3).mean(axis=0).astype(np.float32) for k, v in a.skin.items()}
        # compiled backend: stacked textures, per-corner (texture x, y, lash) rows, constants
        self.tris_i64 = np.ascontiguousarray(tris, dtype=np.int64)
        self.face_tex = np.ascontiguousarray(self.face_attr[:, :, 2:5], dtype=np.float64)
        self.skin_names = list(a.skin)
        self.skin_tex = np.ascontiguousarray(np.stack([np.stack(a.skin[k]) for k in self.skin_names]), np.float32)
        self.iris_names = list(a.iris)
        self.iris_tex = np.ascontiguousarray(np.stack([a.iris[k] for k in self.iris_names])[:, None], np.float32)
        self.kernel_consts = np.array([FOCAL_PX, self.K[0, 2], self.K[1, 2], self.height, self.width,
                                       a.eyeball_radius, a.cornea_center, a.cornea_radius, self.iris_plane,
                                       self.rho_limbus, PUPIL_IN_TEXTURE, CORNEA_ETA, SHADOW_RANGE_MM,
                                       SHADOW_STRENGTH], np.float64)

    # -- geometry --------------------------------------------------------------------------------
    def eyeball_surface_radius(self, directions_local: np.ndarray) -> np.ndarray:
        """Radius of the eyeball surface (sclera or cornea) along unit directions ``(..., 3)``, eyeball frame."""
        a = self.assets
        q = np.array([0.0, -a.cornea_center, 0.0])
        dq = directions_local @ q
        t_c = dq + np.sqrt(np.maximum(dq * dq - (q @ q - a.cornea_radius**2), 0.0))
        return np.maximum(a.eyeball_radius, t_c)

    def limbus_points(self, iris_size) -> np.ndarray:
        """The 32 limbus points ``(32, 3)`` in the eyeball frame for an iris-size factor (texture scaling);
        ``(K, 32, 3)`` for K factors."""
        a = self.assets
        theta = np.interp(self.rho_limbus * np.asarray(iris_size, dtype=np.float64), a.uv_rho, a.uv_theta)[..., None]
        d = a.limbus_dir
        az = np.arctan2(d[:, 2], d[:, 0])
        d = np.stack(np.broadcast_arrays(np.sin(theta) * np.cos(az), -np.cos(theta), np.sin(theta) * np.sin(az)), -1)
        return d * self.eyeball_surface_radius(d)[..., None]

    def eye_region(self, shape: np.ndarray, eye_pitch, R_eye: np.ndarray, lid_aperture=None) -> np.ndarray:
        """Deformed, subdivided, shrink-wrapped eye-region vertices ``(872, 3)`` in the asset frame; with
        ``shape (K, 20)``, ``eye_pitch (K,)``, ``R_eye (K, 3, 3)``: ``(K, 872, 3)``, all samples at once.
        ``lid_aperture`` (radians, scalar or ``(K,)``): extra upper-lid opening of the person."""
        a = self.assets
        shape = np.asarray(shape, dtype=np.float64)
        single = shape.ndim == 1
        shape, pitch, R_eye = np.atleast_2d(shape), np.atleast_1d(np.asarray(eye_pitch, dtype=np.float64)), \
            np.asarray(R_eye, dtype=np.float64).reshape(-1, 3, 3)
        k_n, n_c = len(shape), len(a.mesh_mean)
        coarse = a.mesh_mean + (shape @ a.components.T).reshape(k_n, n_c, 3)
        gain = self.loop_gain_up * np.where(pitch > 0, UPWARD_DAMPING, 1.0)[:, None] + self.loop_gain_low
        angles = -pitch[:, None] * gain                                    # (K, L)
        if lid_aperture is not None:  # the upper lid opens wider (rotates up, like an upward gaze) by it
            angles = angles - np.broadcast_to(np.asarray(lid_aperture, np.float64), pitch.shape)[:, None] \
                * self.loop_gain_up
        pts = coarse[:, self.loop_idx]
        p0 = coarse[:, self.pivot][:, None]
        axis = coarse[:, self.loop_outer] - p0
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        moved = _rodrigues_points(pts, p0, axis, angles)
        # The corner axis lies behind the lid, so a pure rotation swings the lid off the globe; keeping
        # each vertex's distance to the eyeball centre makes it slide over the eyeball instead.
        moved *= (np.linalg.norm(pts, axis=-1) / np.linalg.norm(moved, axis=-1))[..., None]
        offset = np.zeros_like(coarse)
        offset[:, self.loop_idx] = moved - pts
        ring = (self.ring @ offset.transpose(1, 0, 2).reshape(n_c, -1)).reshape(n_c, k_n, 3).transpose(1, 0, 2)
        coarse = coarse + offset + ring
        # Shrink-wrap the margin onto the eyeball (plus the skin thickness) on the coarse mesh; the
        # anterior-margin loop follows with half the radial change so the lid rim does not fold.
        mv = coarse[:, a.margin]
        r = np.linalg.norm(mv, axis=-1, keepdims=True)
        target = self.eyeball_surface_radius((mv / r) @ R_eye)[..., None] + SKIN_THICKNESS_MM
        coarse[:, a.margin] = mv / r * target
        av = coarse[:, self.anterior_idx]
        ra = np.linalg.norm(av, axis=-1, keepdims=True)
        coarse[:, self.anterior_idx] = av / ra * (ra + 0.5 * (target - r)[:, self.anterior_near])
        n_f = a.subdiv.shape[0]
        fine = np.asarray(a.subdiv @ coarse.transpose(1, 0, 2).reshape(n_c, -1)).reshape(n_f, k_n, 3)
        fine = np.ascontiguousarray(fine.transpose(1, 0, 2))
        # Subdivision smooths the rim inwards a little: push margin vertices back out of the eyeball.
        mv = fine[:, a.margin_fine]
        r = np.linalg.norm(mv, axis=-1, keepdims=True)
        floor = self.eyeball_surface_radius((mv / r) @ R_eye)[..., None] + 0.5 * SKIN_THICKNESS_MM
        fine[:, a.margin_fine] = mv / r * np.maximum(r, floor)
        return fine[0] if single else fine

    def pose(self, head_pitchyaw) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``R_cam_head``, ``R_cam_asset`` and ``t`` (camera frame, mm) for a head pitch/yaw (or ``(K, 2)``
        of them: ``(K, 3, 3)`` rotations)."""
        hp = np.asarray(head_pitchyaw, dtype=np.float64)
        R_cam_head = euler_to_rotation_matrix(hp[..., 1], hp[..., 0], 0.0)
        return R_cam_head, R_cam_head @ R_ASSET_HEAD.T, np.array([0.0, 0.0, CAMERA_DISTANCE_MM])

    def project(self, X_cam: np.ndarray) -> np.ndarray:
        """Camera-frame points ``(..., 3)`` -> full-image pixels ``(..., 2)``."""
        x = X_cam @ self.K.T
        return x[..., :2] / x[..., 2:3]

    # -- rendering -------------------------------------------------------------------------------
    def geometry(self, p: EyeParams) -> "EyeGeometry":
        """Deformed mesh and the 55 landmarks of one sample, no pixels (thesis §5.3 uses only these)."""
        return self.geometries([p])[0]

    def geometries(self, params: list) -> list:
        """:meth:`geometry` of many samples, computed together (the same numbers, vectorised over them)."""
        a = self.assets
        eye = np.array([np.asarray(p.eye_pitchyaw, dtype=np.float64) for p in params]).reshape(-1, 2)
        R_eye = eyeball_rotation(eye[:, 0], eye[:, 1])
        R_cam_head, R_ca, t = self.pose(np.array([np.asarray(p.head_pitchyaw, dtype=np.float64)
                                                  for p in params]).reshape(-1, 2))
        fine = self.eye_region(np.stack([np.asarray(p.shape, dtype=np.float64) for p in params]), eye[:, 0], R_eye,
                               np.array([float(getattr(p, "lid_aperture", 0.0)) for p in params]))
        limbus = self.limbus_points(np.array([float(p.iris_size) for p in params])) @ R_eye.transpose(0, 2, 1)
        lm_asset = np.concatenate([fine[:, a.vertex_point[a.margin]], fine[:, a.vertex_point[a.caruncle]], limbus],
                                  axis=1)
        lm_cam = lm_asset @ R_ca.transpose(0, 2, 1) + t
        full2d = self.project(lm_cam)
        axis = R_ca @ R_eye @ np.array([0.0, -1.0, 0.0])
        return [EyeGeometry(fine=fine[k], R_eye=R_eye[k], R_cam_head=R_cam_head[k], R_ca=R_ca[k], t=t.copy(),
                            landmarks_3d=lm_cam[k], full_landmarks_2d=full2d[k],
                            full_iris_center_2d=full2d[k, NUM_MARGIN + NUM_CARUNCLE:].mean(0),
                            optical_axis=axis[k]) for k in range(len(params))]

    def crop_box(self, full_landmarks_2d: np.ndarray, jitter=None) -> np.ndarray:
        """The crop window of :func:`eye_crop_box` for full-image landmarks (margin corners 0 and 8)."""
        return eye_crop_box(full_landmarks_2d[:NUM_MARGIN], (self.height, self.width), self.eye_width_frac,
                            jitter=jitter)

    def render(self, p: EyeParams, box: np.ndarray | None = None, geometry: "EyeGeometry | None" = None) -> EyeRender:
        """Render one crop (``box`` = full-image window; default: the landmark crop of :func:`eye_crop_box`).

        ``antialias="uniform"``: ``supersample`` x ``supersample`` rays per pixel, box-filtered with
        ``cv2.INTER_AREA``. ``"adaptive"``: one ray per pixel, then the same ``supersample`` x ``supersample``
        rays (box-filtered the same way) only for pixels whose 4-neighbourhood changes surface (skin,
        sclera, cornea, none), iris/pupil/sclera zone of the eyeball texture, or holds a specular glint.
        """
        g = geometry if geometry is not None else self.geometry(p)
        if box is None:
            box = self.crop_box(g.full_landmarks_2d, p.crop_jitter)
        box = np.asarray(box, dtype=np.float64)
        img = self.render_batch([p], [g], [box])[0]
        h, w = self.height, self.width
        scale = np.array([w / box[2], h / box[3]])
        to_crop = lambda q: (q - box[:2]) * scale  # noqa: E731
        lm_cam = g.landmarks_3d
        return EyeRender(image=img, landmarks_2d=to_crop(g.full_landmarks_2d), landmarks_3d=lm_cam,
                         iris_center_2d=to_crop(g.full_iris_center_2d),
                         iris_center_3d=lm_cam[NUM_MARGIN + NUM_CARUNCLE:].mean(0),
                         full_landmarks_2d=g.full_landmarks_2d, full_iris_center_2d=g.full_iris_center_2d,
                         optical_axis=g.optical_axis, R_cam_head=g.R_cam_head,
                         eyeball_center=g.t.copy(), box=box)

    def render_batch(self, params: list, geometries: list, boxes: list) -> np.ndarray:
        """Images ``(K, H, W, 3)`` float32 in [0, 1] of K samples (``backend``: see :data:`BACKENDS`)."""
        boxes = [np.asarray(x, dtype=np.float64) for x in boxes]
        if self.backend == "open3d":
            return self._render_batch_open3d(params, geometries, boxes)
        return self._render_batch_compiled(params, geometries, boxes)

    def _render_batch_compiled(self, params: list, geometries: list, boxes: list) -> np.ndarray:
        """The compiled path: per sample, the skin rasterised onto the ray grid(s) of the window
        (:func:`~nodgaze.synth.eyeimages.kernels.raster_skin`, the same hits as casting those rays), then every
        ray shaded by :func:`~nodgaze.synth.eyeimages.kernels.shade_rays`; anti-aliasing and hole filling as in
        :meth:`render`."""
        k_n = len(params)
        h, w, ss = self.height, self.width, self.supersample
        c = self._compiled_context(params, geometries, boxes)

        def raster(s, need):
            tri = np.empty((k_n, h * s, w * s), np.int32)
            bary = np.empty((k_n, h * s, w * s, 2), np.float64)
            z = np.empty((k_n, h * s, w * s), np.float64)
            kernels.raster_skin(c["fine"], c["R_ca"], c["t"], c["box"], c["keep"], need, self.tris_i64, FOCAL_PX,
                                self.K[0, 2], self.K[1, 2], h, w, s, tri, bary, z)
            return tri.reshape(-1), bary.reshape(-1, 2), z.reshape(-1)

        def shade(flat, s, grid):
            """Rays through grid points ``flat`` (= k * (h s) * (w s) + row * (w s) + col) of the ``s`` grid."""
            tri, bary, z = grid
            rgb = np.empty((len(flat), 3), np.float32)
            cls = np.empty(len(flat), np.uint8)
            kernels.shade_rays(flat, s, tri, bary, z, c["box"], c["R_ca"], c["cam"],
                               c["R_eye"], c["fine"], c["keep"], self.tris_i64, c["vdiff"], c["vspec"],
                               self.face_tex, self.skin_tex, c["skin_idx"], self.iris_tex, c["iris_idx"],
                               c["l_dir"], c["ambient"], c["light"], c["iris_size"], c["pupil"], c["lash"],
                               c["w_down"], c["gain"], c["background"], self.assets.uv_theta,
                               self.assets.uv_rho, self.kernel_consts, rgb, cls)
            return rgb, cls

        if self.antialias == "uniform" or ss == 1:
            rgb, cls = shade(np.arange(k_n * h * ss * w * ss), ss, raster(ss, np.ones((k_n, h, w), bool)))
            img = rgb.reshape(k_n, h * ss, w * ss, 3)
            miss = (cls == 0).reshape(k_n, h, ss, w, ss).any(axis=(2, 4))
            if ss > 1:
                img = np.stack([cv2.resize(x, (w, h), interpolation=cv2.INTER_AREA) for x in img])
        else:
            img, cls = shade(np.arange(k_n * h * w), 1, raster(1, np.ones((k_n, h, w), bool)))
            miss = cls == 0
            # Edges on the stacked (K*H, W) class map: rows leaking across two samples only add edges.
            cmap = cls.reshape(k_n * h, w)
            edge = np.nonzero((cv2.dilate(cmap, self._kernel) != cv2.erode(cmap, self._kernel)).ravel())[0]
            if len(edge):
                k, pix = edge // (h * w), edge % (h * w)
                a, b = np.meshgrid(np.arange(ss), np.arange(ss), indexing="ij")  # sub-row, sub-column
                row = (pix // w)[:, None] * ss + a.ravel()[None]
                col = (pix % w)[:, None] * ss + b.ravel()[None]
                flat = ((k[:, None] * (h * ss) + row) * (w * ss) + col).ravel()
                need = np.zeros(k_n * h * w, bool)
                need[edge] = True
                srgb, scls = shade(flat, ss, raster(ss, need.reshape(k_n, h, w)))
                img[edge] = srgb.reshape(-1, ss * ss, 3).mean(axis=1)
                miss[edge] |= (scls == 0).reshape(-1, ss * ss).any(axis=1)
            img = img.reshape(k_n, h, w, 3)
            miss = miss.reshape(k_n, h, w)
        return self._fill_misses(img, miss)

    def _fill_misses(self, img: np.ndarray, miss: np.ndarray) -> np.ndarray:
        for k in np.nonzero(miss.any(axis=(1, 2)))[0]:
            # Strong head poses show past the eye-region mesh: continue the skin there smoothly.
            m = miss[k]
            filled = cv2.inpaint(np.rint(img[k] * 255).astype(np.uint8), m.astype(np.uint8), 3, cv2.INPAINT_TELEA)
            img[k][m] = filled[m].astype(np.float32) / 255.0
        return img

    def _compiled_context(self, params, geometries, boxes) -> dict:
        """Per-batch arrays of the compiled path: meshes, poses, windows, the triangles reaching into each
        window and the per-vertex (Gouraud) terms (:func:`~nodgaze.synth.eyeimages.kernels.vertex_shading`, the
        same quantities as :meth:`_shading_context`), per-sample shading constants."""
        f64 = lambda x: np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
        f = lambda name: f64([getattr(p, name) for p in params])  # noqa: E731
        k_n = len(params)
        fine = f64(np.stack([g.fine for g in geometries]))
        R_ca = f64(np.stack([g.R_ca for g in geometries]))
        t = f64(np.stack([g.t for g in geometries]))
        box = f64(np.stack(boxes))
        ld = np.stack([np.asarray(p.light_dir, dtype=np.float64) for p in params])
        l_dir = f64(ld / np.linalg.norm(ld, axis=1, keepdims=True))
        cam = f64(-np.einsum("kji,kj->ki", R_ca, t))
        ambient, light = f("ambient"), f("light_intensity")
        n_v, n_f = fine.shape[1], len(self.tris_i64)
        keep = np.empty((k_n, n_f), np.bool_)
        vdiff, vspec = np.empty((k_n, n_v)), np.empty((k_n, n_v))
        kernels.vertex_shading(fine, self.tris_i64, float(self.normal_sign), R_ca, t, box, cam, l_dir, ambient,
                               light, FOCAL_PX, self.K[0, 2], self.K[1, 2], 0.05, keep, vdiff, vspec)
        pitch = np.array([float(p.eye_pitchyaw[0]) for p in params])
        gain = f64(np.stack([np.asarray(p.skin_gain, np.float64) for p in params]))
        skin_mean = np.stack([self.skin_mean[p.skin] for p in params]).astype(np.float64)
        return dict(fine=fine, R_ca=R_ca, t=t, box=box, l_dir=l_dir, cam=cam, keep=keep, vdiff=vdiff, vspec=vspec,
                    ambient=ambient, light=light, iris_size=f("iris_size"), pupil=f("pupil_size"), lash=f("lash"),
                    w_down=f64(np.clip(-pitch / np.radians(LOOK_DOWN_FULL_DEG), 0.0, 1.0)), gain=gain,
                    background=f64(skin_mean * gain * (ambient + 0.5 * light)[:, None]),
                    R_eye=f64(np.stack([g.R_eye for g in geometries])),
                    skin_idx=np.array([self.skin_names.index(p.skin) for p in params], np.int64),
                    iris_idx=np.array([self.iris_names.index(p.iris) for p in params], np.int64))

    def _render_batch_open3d(self, params: list, geometries: list, boxes: list) -> np.ndarray:
        """Images ``(K, H, W, 3)`` float32 in [0, 1] of K samples, traced together (the "open3d" backend).

        The K deformed meshes go into one ray-casting scene, ``BATCH_SPACING_MM`` apart, and every shading
        step runs once over all K samples' rays (per-ray sample index): the same pixels as K single
        renders at a fraction of the Python overhead.
        """
        # in function: open3d adds ~1.0 s to start-up (python -X importtime)
        import open3d as o3d

        k_n = len(params)
        h, w, ss = self.height, self.width, self.supersample
        b = self._batch_context(params, geometries, [np.asarray(x, dtype=np.float64) for x in boxes])
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(o3d.core.Tensor.from_numpy(b["verts"]), o3d.core.Tensor.from_numpy(b["tris"]))
        if self.antialias == "uniform" or ss == 1:
            n_pix = h * ss * w * ss
            rays, sid = self._window_rays(b, h * ss, w * ss, np.arange(k_n * n_pix))
            rgb, cls = self._trace(scene, b, rays, sid)
            img = np.clip(rgb, 0.0, 1.0).reshape(k_n, h * ss, w * ss, 3)
            miss = (cls == 0).reshape(k_n, h, ss, w, ss).any(axis=(2, 4))
            if ss > 1:
                img = np.stack([cv2.resize(x, (w, h), interpolation=cv2.INTER_AREA) for x in img])
        else:
            rays, sid = self._window_rays(b, h, w, np.arange(k_n * h * w))
            rgb, cls = self._trace(scene, b, rays, sid)
            img = np.clip(rgb, 0.0, 1.0)
            miss = cls == 0
            # Edges on the stacked (K*H, W) class map: rows leaking across two samples only add edges.
            cmap = cls.reshape(k_n * h, w)
            edge = np.nonzero((cv2.dilate(cmap, self._kernel) != cv2.erode(cmap, self._kernel)).ravel())[0]
            if len(edge):
                srays, ssid = self._subpixel_rays(b, h, w, edge)
                srgb, scls = self._trace(scene, b, srays, ssid)
                img[edge] = np.clip(srgb, 0.0, 1.0).reshape(-1, ss * ss, 3).mean(axis=1)
                miss[edge] |= (scls == 0).reshape(-1, ss * ss).any(axis=1)
            img = img.reshape(k_n, h, w, 3)
            miss = miss.reshape(k_n, h, w)
        return self._fill_misses(img, miss)

    def _shading_context(self, params, geometries, boxes) -> dict:
        """Per-batch data both backends use: meshes (asset frame), poses, windows, the triangles that reach
        into each window (plus a margin), per-vertex shading (the skin is Gouraud-lit per vertex: 872
        vertices, finer than the output pixels, and textured per ray) and per-sample constants."""
        k_n = len(params)
        tri = self.assets.tris
        fine = np.stack([g.fine for g in geometries])                       # (K, V, 3) asset frame
        R_ca = np.stack([g.R_ca for g in geometries])
        t = np.stack([g.t for g in geometries])
        box = np.stack(boxes)
        # Only triangles that reach into the window (plus a margin) are traced.
        X = np.einsum("kvj,kij->kvi", fine, R_ca) + t[:, None]
        uv = X[..., :2] / X[..., 2:3] * FOCAL_PX + self.K[:2, 2]
        q = uv[:, tri]                                                     # (K, F, 3, 2)
        pad = 0.05 * box[:, 2:3]
        lo, hi = q.min(axis=2), q.max(axis=2)
        keep = ((hi[..., 0] > box[:, 0:1] - pad) & (lo[..., 0] < box[:, 0:1] + box[:, 2:3] + pad)
                & (hi[..., 1] > box[:, 1:2] - pad) & (lo[..., 1] < box[:, 1:2] + box[:, 3:4] + pad))
        fine32 = fine.astype(np.float32)
        e1 = fine32[:, tri[:, 1]] - fine32[:, tri[:, 0]]
        e2 = fine32[:, tri[:, 2]] - fine32[:, tri[:, 0]]
        fn = np.cross(e1, e2)                                              # (K, F, 3)
        n_f, n_fine = len(tri), fine.shape[1]
        vn = (self.vf_incidence @ fn.transpose(1, 0, 2).reshape(n_f, -1)).reshape(n_fine, k_n, 3)
        vn = vn.transpose(1, 0, 2).astype(np.float32) * self.normal_sign
        vn /= np.sqrt((vn * vn).sum(-1, keepdims=True)) + 1e-12
        ld = np.stack([np.asarray(p.light_dir, dtype=np.float64) for p in params])
        l_dir = (ld / np.linalg.norm(ld, axis=1, keepdims=True)).astype(np.float32)
        cam = (-np.einsum("kji,kj->ki", R_ca, t)).astype(np.float32)
        view = cam[:, None] - fine32
        view /= np.sqrt((view * view).sum(-1, keepdims=True))
        hv = view + l_dir[:, None]
        hv /= np.sqrt((hv * hv).sum(-1, keepdims=True))
        amb = np.array([p.ambient for p in params], np.float32)[:, None]
        li = np.array([p.light_intensity for p in params], np.float32)[:, None]
        diffuse = amb + li * np.maximum((vn * l_dir[:, None]).sum(-1), 0.0)   # (K, V)
        spec = 0.06 * li * np.maximum((vn * hv).sum(-1), 0.0) ** 16
        f = lambda name: np.array([getattr(p, name) for p in params], np.float32)  # noqa: E731
        pitch = np.array([float(p.eye_pitchyaw[0]) for p in params])
        gain = np.stack([np.asarray(p.skin_gain, np.float32) for p in params])
        return dict(fine=fine, keep=keep, vdiff=diffuse, vspec=spec, cam=cam, l_dir=l_dir, gain=gain,
                    R_ca=R_ca, box=box, ambient=f("ambient"), light=f("light_intensity"),
                    iris_size=f("iris_size"), pupil=f("pupil_size"), lash=f("lash"),
                    w_down=np.clip(-pitch / np.radians(LOOK_DOWN_FULL_DEG), 0.0, 1.0).astype(np.float32),
                    skin=[p.skin for p in params], iris=[p.iris for p in params],
                    background=np.stack([self.skin_mean[p.skin] for p in params]) * gain
                    * (f("ambient") + 0.5 * f("light_intensity"))[:, None])

    def _batch_context(self, params, geometries, boxes) -> dict:
        """The open3d backend's scene data: the K meshes side by side, ``BATCH_SPACING_MM`` apart, only the
        kept triangles, with per-corner (diffuse, specular, texture x, y, lash) rows."""
        c = self._shading_context(params, geometries, boxes)
        k_n, n_fine = len(params), c["fine"].shape[1]
        tri = self.assets.tris
        offset = np.zeros((k_n, 3), np.float32)
        offset[:, 0] = np.arange(k_n) * BATCH_SPACING_MM
        kk, ff = np.nonzero(c["keep"])
        face = self.face_attr[ff].copy()
        face[:, :, 0] = c["vdiff"][kk[:, None], tri[ff]]
        face[:, :, 1] = c["vspec"][kk[:, None], tri[ff]]
        verts = (c["fine"].astype(np.float32) + offset[:, None]).reshape(-1, 3)
        tris = self.tris_u32[ff] + (kk * n_fine).astype(np.uint32)[:, None]
        c.update(verts=np.ascontiguousarray(verts), tris=np.ascontiguousarray(tris), face=face, offset=offset,
                 R_eye=np.stack([g.R_eye for g in geometries]).astype(np.float32),
                 R_ca=c["R_ca"].astype(np.float32))
        return c

    def _rays_from(self, b: dict, k: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Rays ``(N, 6)`` of samples ``k`` through window points ``(x, y)`` in output-pixel units."""
        box = b["box"][k]
        h, w = self.height, self.width
        d_cam = np.empty((len(k), 3), np.float32)
        d_cam[:, 0] = (box[:, 0] + x * (box[:, 2] / w) - self.K[0, 2]) / FOCAL_PX
        d_cam[:, 1] = (box[:, 1] + y * (box[:, 3] / h) - self.K[1, 2]) / FOCAL_PX
        d_cam[:, 2] = 1.0
        d_cam /= np.sqrt(np.einsum("ij,ij->i", d_cam, d_cam))[:, None]
        rays = np.empty((len(k), 6), np.float32)
        rays[:, :3] = b["cam"][k] + b["offset"][k]
        rays[:, 3:] = _rot_rows(b["R_ca"], k, d_cam, transpose=True)  # R_ca^T @ d_cam, asset frame
        return rays

    def _window_rays(self, b: dict, hs: int, ws: int, flat: np.ndarray):
        """Rays through the centres of a ``hs x ws`` grid of every sample's window; ``flat`` = k*hs*ws + pixel."""
        k = flat // (hs * ws)
        pix = flat % (hs * ws)
        fx, fy = self.width / ws, self.height / hs
        return self._rays_from(b, k, (pix % ws + 0.5) * fx, (pix // ws + 0.5) * fy), k

    def _subpixel_rays(self, b: dict, h: int, w: int, flat: np.ndarray):
        """The ``supersample**2`` grid rays of each flat output pixel (the uniform mode's rays there)."""
        ss = self.supersample
        off = (np.arange(ss) + 0.5) / ss
        k = np.repeat(flat // (h * w), ss * ss)
        pix = flat % (h * w)
        x = ((pix % w)[:, None, None] + off[None, None, :] + 0 * off[None, :, None]).ravel()
        y = ((pix // w)[:, None, None] + off[None, :, None] + 0 * off[None, None, :]).ravel()
        return self._rays_from(b, k, x, y), k

    def _trace(self, scene, b: dict, rays: np.ndarray, sid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Colours ``(N, 3)`` and surface classes ``(N,)`` uint8 of rays of samples ``sid`` (z-buffer: the
        nearer of skin and eyeball)."""
        # in function: open3d adds ~1.0 s to start-up (python -X importtime)
        import open3d as o3d

        a = self.assets
        n_rays = len(rays)
        o, d = rays[:, :3], rays[:, 3:]
        hit = scene.cast_rays(o3d.core.Tensor.from_numpy(np.ascontiguousarray(rays)), nthreads=1)
        t_skin = hit["t_hit"].numpy().copy()
        t_skin[t_skin > MAX_HIT_MM] = np.inf  # past its own mesh a ray could reach a neighbour's
        # Eyeball, exactly: union of the sclera sphere and the corneal cap, in each eyeball's frame.
        o_l = _rot_rows(b["R_eye"], sid, o - b["offset"][sid], transpose=True)
        d_l = _rot_rows(b["R_eye"], sid, d, transpose=True)
        t_eye = _first_sphere_hit(o_l, d_l, np.zeros(3, np.float32), a.eyeball_radius)
        c_cor = np.array([0.0, -a.cornea_center, 0.0], np.float32)
        t_cor = _first_sphere_hit(o_l, d_l, c_cor, a.cornea_radius)
        t_ball = np.minimum(t_eye, t_cor)
        on_ball = t_ball < t_skin
        on_skin = np.isfinite(t_skin) & ~on_ball
        cls = np.zeros(n_rays, np.uint8)
        cls[on_skin] = 1
        # Rays that leave the mesh (strong head poses) see a shaded average skin (inpainted later).
        rgb = b["background"][sid].astype(np.float32)

        if on_skin.any():
            idx = np.nonzero(on_skin)[0]
            s = sid[idx]
            buv = hit["primitive_uvs"].numpy()[idx]
            bary = np.empty((len(idx), 3), np.float32)
            bary[:, 1:] = buv
            bary[:, 0] = 1.0 - buv[:, 0] - buv[:, 1]
            # One gather of per-corner (diffuse, specular, texture x, y) rows, one barycentric contraction.
            vals = np.einsum("ni,nik->nk", bary, b["face"][hit["primitive_ids"].numpy()[idx]])
            albedo = np.empty((len(idx), 3), np.float32)
            for name in set(b["skin"]):
                m = np.nonzero(np.array([b["skin"][k] == name for k in range(len(b["skin"]))])[s])[0]
                if not len(m):
                    continue
                mx = np.ascontiguousarray(vals[m, 2]).reshape(1, -1)
                my = np.ascontiguousarray(vals[m, 3]).reshape(1, -1)
                tex_up, tex_down = a.skin[name]
                alb = _remap(tex_up, mx, my)
                wd = b["w_down"][s[m]]
                if wd.max() > 0:
                    alb = alb * (1 - wd[:, None]) + _remap(tex_down, mx, my) * wd[:, None]
                albedo[m] = alb
            albedo *= (1.0 - b["lash"][s] * vals[:, 4])[:, None]
            rgb[idx] = albedo * b["gain"][s] * vals[:, 0:1] + vals[:, 1:2]

        if on_ball.any():
            idx = np.nonzero(on_ball)[0]
            s = sid[idx]
            tb = t_ball[idx]
            pl = o_l[idx] + d_l[idx] * tb[:, None]
            cornea = t_cor[idx] <= t_eye[idx]
            nl = np.where(cornea[:, None], (pl - c_cor) / a.cornea_radius, pl / a.eyeball_radius)
            r = np.sqrt(np.einsum("ij,ij->i", pl, pl))
            theta = np.arccos(np.clip(-pl[:, 1] / r, -1.0, 1.0))
            az = np.arctan2(pl[:, 2], pl[:, 0])
            if cornea.any():
                # Through the cornea the iris is seen on its own plane (the limbus plane), refracted
                # (Snell, n = 1.376): it stays an ellipse in oblique views instead of hugging the bulge.
                ci = np.nonzero(cornea)[0]
                dn = d_l[idx[ci]]
                nn = nl[ci]
                c1 = -np.einsum("ij,ij->i", nn, dn)
                k2 = np.maximum(1.0 - CORNEA_ETA**2 * (1.0 - c1 * c1), 0.0)
                tdir = CORNEA_ETA * dn + (CORNEA_ETA * c1 - np.sqrt(k2))[:, None] * nn
                s_plane = (-self.iris_plane - pl[ci, 1]) / np.maximum(tdir[:, 1], 1e-6)
                q = pl[ci] + s_plane[:, None] * tdir
                theta[ci] = np.arctan2(np.hypot(q[:, 0], q[:, 2]), self.iris_plane)
                az[ci] = np.arctan2(q[:, 2], q[:, 0])
            rho = np.interp(theta, a.uv_theta, a.uv_rho)
            rho_tex, zone = self._iris_remap(rho, b["iris_size"][s], b["pupil"][s], zones=True)
            albedo = np.empty((len(idx), 3), np.float32)
            for name in set(b["iris"]):
                m = np.nonzero(np.array([b["iris"][k] == name for k in range(len(b["iris"]))])[s])[0]
                if not len(m):
                    continue
                tex = a.iris[name]
                mx, my = self._tex_maps(0.5 + rho_tex[m] * np.cos(az[m]), 0.5 + rho_tex[m] * np.sin(az[m]),
                                        tex.shape[0])
                albedo[m] = _remap(tex, mx, my)
            n_a = _rot_rows(b["R_eye"], s, nl)
            l_dir = b["l_dir"][s]
            ndl = np.maximum(np.einsum("ij,ij->i", n_a, l_dir), 0.0)
            # Lid shadows: the eyeball is lit only where the lids (skin within a few mm) block no light;
            # farther occluders (brow) would also shade the skin, which is not shadowed here. The shadow
            # is partial: the lid margin is thin and the light source is not a point.
            lit = ndl > 0
            vis = np.zeros(len(idx), np.float32)
            if lit.any():
                srays = np.empty((int(lit.sum()), 6), np.float32)
                srays[:, :3] = (o[idx[lit]] + d[idx[lit]] * tb[lit, None]) + n_a[lit] * 0.05
                srays[:, 3:] = l_dir[lit]
                occ = scene.test_occlusions(o3d.core.Tensor.from_numpy(srays), tfar=SHADOW_RANGE_MM, nthreads=1)
                vis[lit] = 1.0 - SHADOW_STRENGTH * occ.numpy()
            hv = l_dir - d[idx]
            hv /= np.sqrt(np.einsum("ij,ij->i", hv, hv))[:, None]
            nh = np.maximum(np.einsum("ij,ij->i", n_a, hv), 0.0)
            li = b["light"][s]
            spec = np.where(cornea, 1.2 * nh**150, 0.12 * nh**40) * li * vis
            # The eyeball sits in the lids' ambient shadow: less ambient light than open skin.
            rgb[idx] = albedo * (0.8 * b["ambient"][s] + li * ndl * vis)[:, None] + spec[:, None]
            cls[idx] = np.where(spec > 0.05, 9, 2 + zone + cornea.astype(np.uint8) * 3)
        return rgb, cls

    @staticmethod
    def _tex_maps(u: np.ndarray, v: np.ndarray, size: int):
        """cv2.remap maps ``(1, N)`` for UVs (v up: ``row = (1 - v) * T``, texel centres at +0.5)."""
        mx = (u.astype(np.float32) * size - 0.5).reshape(1, -1)
        my = ((1.0 - v.astype(np.float32)) * size - 0.5).reshape(1, -1)
        return mx, my

    def _iris_remap(self, rho: np.ndarray, iris_size, pupil_size, zones: bool = False):
        """Texture-disc radius to read for a rendered radius: iris scaled by ``iris_size``, pupil resized.

        ``iris_size`` / ``pupil_size``: numbers or per-sample arrays. With ``zones``, also the zone per
        sample (0 sclera, 1 iris, 2 pupil) for adaptive anti-aliasing.
        """
        rl = self.rho_limbus
        r_iris = rl * iris_size
        q = rho / r_iris
        p0, p = PUPIL_IN_TEXTURE, np.clip(pupil_size, 0.05, 0.9)
        q_tex = np.where(q < p, q * (p0 / p), p0 + (q - p) * (1 - p0) / (1 - p))
        rho_out = 0.36  # end of the visible sclera in the texture disc
        outside = rl + (rho - r_iris) * (rho_out - rl) / (rho_out - r_iris)
        out = np.where(q < 1.0, q_tex * rl, outside)
        if not zones:
            return out
        return out, (q < 1.0).astype(np.uint8) + (q < p).astype(np.uint8)
