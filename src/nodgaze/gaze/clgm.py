"""The Constrained Landmark-Gaze Model (CLGM) as a versioned artefact (thesis §5.5, §5.6.3, §5.7.2).

The CLGM is a PCA of the joint landmark-gaze vector of frontal UnityEyes-format samples (eq. 5.2)::

    [y_1..y_17, x_1..x_17, pitch, yaw]      (36 values, 2 N_l + 2 with N_l = 17)

with the 17 landmarks (16 interior-margin points + the iris centre, :mod:`nodgaze.eyes.layout`)
*aligned on the eyeball centre*: the full 640x480 virtual-image coordinates of the UnityEyes camera
(which looks at the eyeball centre, :mod:`nodgaze.eyes.eyeball`) minus the image centre, converted to
millimetres at the eyeball's distance (``* CAMERA_DISTANCE_MM / FOCAL_PX``, weak perspective). Gaze is the
eye-in-head pitch/yaw, radians (docs/conventions.md). PCA (scikit-learn) gives the mean ``mu``, bases
``b_j`` and eigenvalues ``lambda_j``; a shape is ``v(alpha) = mu + sum_j alpha_j sqrt(lambda_j) b_j``
(eq. 5.3 with the coefficients in units of the component's standard deviation, so that alpha ~ N(0, 1)
on the build data).

Beyond the 36-vector the artefact keeps what the geometric decoder (eq. 5.4) needs to rotate the shape
with the head: one depth per landmark (mm, camera z relative to the eyeball centre at frontal pose;
the renderer's 3D landmarks, or a sphere of the sclera radius for a UnityEyes folder, whose JSON has no
metric depth), and the typical scale / translation of the eye in a ``height x width`` crop of the
project's crop function (the network predicts s and t relative to these).

Built per *setting* (§5.7.2): frontal head pose samples whose eye-in-head gaze lies in the setting's gaze
range, from our renderer (``source: renderer``) or a user's UnityEyes folder (``source: unityeyes``,
``root: ...``). :func:`load_or_build` caches the artefact under ``data/cache/clgm/`` keyed by its config
(rebuilt only when that config changes); :meth:`CLGM.check_config` raises a :class:`ConfigError` when an
artefact built with other settings is used. The corrected CLGM (§5.6.3, eq. 5.7) is
:meth:`CLGM.corrected`.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.paths import default_cache_dir
from nodgaze.eyes.eyeball import CAMERA_DISTANCE_MM, FOCAL_PX, FULL_HW
from nodgaze.eyes.layout import EYE_CORNERS, LIMBUS, MARGIN, NUM_CLGM_LANDMARKS
from nodgaze.core.constraints import SEED, SIZE, Interval, Options, constrain
from nodgaze.eyes.unityeyes_json import read_unityeyes_json
from nodgaze.synth.eyeimages import render_samples

log = logging.getLogger(__name__)

__all__ = ["CLGM", "CLGM_VERSION", "SOURCES", "build_clgm", "load_or_build", "fit_linear_maps", "clgm_vector", "check_built_config"]

CLGM_VERSION = 1
SOURCES = ("renderer", "unityeyes")
SCLERA_RADIUS_MM = 12.05  # the sclera sphere fitted to the UnityEyes eyeball mesh (docs/eyes.md)
NL = NUM_CLGM_LANDMARKS
DIM = 2 * NL + 2


def clgm_vector(landmarks_mm: np.ndarray, gaze: np.ndarray) -> np.ndarray:
    """Eq. 5.2: ``(N, 17, 2)`` aligned landmarks (x, y) and ``(N, 2)`` pitch/yaw -> ``(N, 36)``."""
    lm = np.asarray(landmarks_mm, np.float64)
    return np.concatenate([lm[..., 1], lm[..., 0], np.asarray(gaze, np.float64)], axis=-1)


def _config_key(config: dict) -> str:
    blob = json.dumps({"version": CLGM_VERSION, **config}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


@constrain(source=Options(("renderer", "unityeyes")), num_samples=SIZE, gaze_range_deg=Interval(0, 89, lo_open=True),
           frontal_tol_deg=Interval(0, 90), n_components=Interval(1, 36), height=Interval(4, 4096),
           width=Interval(4, 4096), eye_width_frac=Interval(0, 1, lo_open=True), seed=SEED)
def normalise_config(source: str = "renderer", root=None, num_samples: int = 5000,
                     gaze_range_deg=(30.0, 40.0), frontal_tol_deg: float = 5.0, n_components: int | None = None,
                     height: int = 36, width: int = 60, eye_width_frac: float = 0.5, seed: int = 0,
                     **unknown) -> dict:
    """The canonical (JSON) form of a CLGM config; every key that changes the artefact is in it."""
    if unknown:
        raise ConfigError(f"clgm.{sorted(unknown)[0]}", f"unknown CLGM setting; allowed: {sorted(_ALLOWED)}")
    if source not in SOURCES:
        raise ConfigError("clgm.source", f"must be one of {list(SOURCES)}, got {source!r}")
    if source == "unityeyes" and not root:
        raise ConfigError("clgm.root", "clgm.source=unityeyes needs clgm.root=<folder of UnityEyes N.jpg + N.json>")
    try:
        gr = [float(v) for v in gaze_range_deg]
    except (TypeError, ValueError):
        raise ConfigError("clgm.gaze_range_deg", f"must be (max |pitch|, max |yaw|) degrees, got {gaze_range_deg}") from None
    if len(gr) != 2 or not all(0 < v <= 89 for v in gr):
        raise ConfigError("clgm.gaze_range_deg", f"must be two values in (0, 89] degrees, got {gaze_range_deg}")
    if int(num_samples) < DIM + 1:
        raise ConfigError("clgm.num_samples", f"needs at least {DIM + 1} samples for the PCA, got {num_samples}")
    if n_components is not None and not 1 <= int(n_components) <= DIM:
        raise ConfigError("clgm.n_components", f"must be null or 1..{DIM}, got {n_components}")
    return dict(source=str(source), root=None if source == "renderer" else str(Path(root).resolve()),
                num_samples=int(num_samples), gaze_range_deg=gr, frontal_tol_deg=float(frontal_tol_deg),
                n_components=None if n_components is None else int(n_components), height=int(height),
                width=int(width), eye_width_frac=float(eye_width_frac), seed=int(seed))


_ALLOWED = set(normalise_config.__code__.co_varnames[:normalise_config.__code__.co_argcount])


@dataclass
class CLGM:
    """A built CLGM: PCA of eq. 5.2 vectors plus the decoder's geometry (module docstring).

    ``mean (36,)``, ``bases (K, 36)`` (rows orthonormal), ``eigenvalues (K,)``, ``depth (17,)`` mm,
    ``scale0`` px/mm and ``translation0 (2,)`` px of the eyeball centre in the crop, ``config`` (the
    normalised build config), ``data`` (the ``(N, 36)`` build matrix M, kept in the cache for the
    correction; not carried by checkpoints), ``meta`` (provenance: counts, correction maps).
    """

    mean: np.ndarray
    bases: np.ndarray
    eigenvalues: np.ndarray
    depth: np.ndarray
    scale0: float
    translation0: np.ndarray
    config: dict
    data: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    @property
    def key(self) -> str:
        return _config_key(self.config) if not self.meta.get("corrected") else self.meta["key"]

    @property
    def n_components(self) -> int:
        return len(self.eigenvalues)

    def shape(self, alpha: np.ndarray) -> np.ndarray:
        """Eq. 5.3: ``(..., K)`` coefficients -> ``(..., 36)`` landmark-gaze vectors."""
        return self.mean + (np.asarray(alpha) * np.sqrt(self.eigenvalues)) @ self.bases

    def project(self, vectors: np.ndarray) -> np.ndarray:
        """The coefficients alpha of ``(..., 36)`` vectors (least squares on the orthonormal bases)."""
        return ((np.asarray(vectors) - self.mean) @ self.bases.T) / np.sqrt(self.eigenvalues)

    def check_config(self, expected: dict, key: str = "clgm") -> None:
        """ConfigError naming the first setting that differs between this artefact and ``expected``."""
        check_built_config(self.config, expected, key)

    # --- persistence -------------------------------------------------------------------------
    def to_arrays(self, with_data: bool = False) -> dict:
        out = dict(mean=self.mean, bases=self.bases, eigenvalues=self.eigenvalues, depth=self.depth,
                   scale0=np.array(self.scale0), translation0=self.translation0)
        if with_data and self.data is not None:
            out["data"] = self.data
        return out

    def header(self) -> dict:
        """JSON-able description (config, version, key, meta) saved next to the arrays."""
        return {"version": CLGM_VERSION, "key": self.key, "config": self.config, "meta": self.meta}

    def save(self, path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez_compressed(tmp, **self.to_arrays(with_data=True), header=np.array(json.dumps(self.header())))
        tmp.replace(path)
        path.with_suffix(".json").write_text(json.dumps(self.header(), indent=1, sort_keys=True) + "\n")
        return path

    @staticmethod
    def from_parts(arrays: dict, header: dict, where: str = "CLGM") -> "CLGM":
        if int(header.get("version", -1)) != CLGM_VERSION:
            raise DataError(where, f"CLGM artefact version {header.get('version')} != {CLGM_VERSION}; rebuild it")
        try:
            return CLGM(mean=np.asarray(arrays["mean"], np.float64), bases=np.asarray(arrays["bases"], np.float64),
                        eigenvalues=np.asarray(arrays["eigenvalues"], np.float64),
                        depth=np.asarray(arrays["depth"], np.float64), scale0=float(np.asarray(arrays["scale0"])),
                        translation0=np.asarray(arrays["translation0"], np.float64), config=dict(header["config"]),
                        data=None if "data" not in arrays else np.asarray(arrays["data"], np.float64),
                        meta=dict(header.get("meta", {})))
        except KeyError as e:
            raise DataError(where, f"not a CLGM artefact (missing {e})") from None

    @staticmethod
    def load(path) -> "CLGM":
        path = Path(path)
        try:
            z = np.load(path, allow_pickle=False)
            header = json.loads(str(z["header"]))
            arrays = {k: z[k] for k in z.files if k != "header"}
        except (OSError, KeyError, ValueError) as e:
            raise DataError(path, f"not a readable CLGM artefact ({e})") from None
        return CLGM.from_parts(arrays, header, str(path))

    # --- the correction (thesis §5.6.3) -------------------------------------------------------
    def corrected(self, maps: dict[str, np.ndarray]) -> "CLGM":
        """Eq. 5.7: stack, for each subject j, the build vectors with gaze ``f_j(g)``; PCA again.

        ``maps``: ``{subject: (2, 2) array [[a_pitch, b_pitch], [a_yaw, b_yaw]]}`` with
        ``f(g) = a g + b`` (from :func:`fit_linear_maps`). Needs the build matrix (``data``).
        """
        if self.data is None:
            raise ConfigError("clgm", "this CLGM artefact carries no build matrix (loaded from a checkpoint?); "
                                      "the correction needs the cached artefact")
        if not maps:
            raise ConfigError("pretrain.correct", "no subject maps to correct the CLGM with")
        blocks = []
        for name in sorted(maps):
            ab = np.asarray(maps[name], np.float64)
            m = self.data.copy()
            m[:, -2:] = m[:, -2:] * ab[:, 0] + ab[:, 1]
            blocks.append(m)
        M = np.concatenate(blocks)
        mean, bases, eig = _pca(M, self.config["n_components"], self.config["seed"])
        meta = dict(self.meta, corrected=True, correction_subjects=sorted(maps),
                    correction_maps={k: np.asarray(v).tolist() for k, v in maps.items()},
                    key=_config_key({**self.config, "maps": {k: np.round(np.asarray(v), 8).tolist()
                                                             for k, v in sorted(maps.items())}}))
        return CLGM(mean=mean, bases=bases, eigenvalues=eig, depth=self.depth, scale0=self.scale0,
                    translation0=self.translation0, config=self.config, data=None, meta=meta)


def check_built_config(built: dict, expected: dict, key: str = "clgm") -> None:
    """ConfigError naming the first setting in which an artefact's ``built`` config differs from ``expected``."""
    want = normalise_config(**expected)
    for k in sorted(set(want) | set(built)):
        if want.get(k) != built.get(k):
            raise ConfigError(f"{key}.{k}", f"the CLGM artefact was built with {k}={built.get(k)!r}, this run asks "
                                            f"for {want.get(k)!r}; rebuild it (delete the cache file or drop the "
                                            f"explicit artefact path)")


def fit_linear_maps(pred: np.ndarray, true: np.ndarray, subjects: np.ndarray, names: list[str]) -> dict:
    """Per-subject linear maps prediction -> ground truth for pitch and yaw (thesis §5.6.3, Fig. 5.3).

    Returns ``{name: [[a_pitch, b_pitch], [a_yaw, b_yaw]]}`` fitted by least squares (``numpy.polyfit``)
    on the samples of each subject in ``subjects``; a subject with fewer than 3 samples is skipped.
    """
    out = {}
    for sid in sorted(set(int(s) for s in subjects)):
        sel = subjects == sid
        if sel.sum() < 3:
            continue
        out[names[sid]] = np.array([np.polyfit(pred[sel, k], true[sel, k], 1) for k in range(2)])
    return out


def _pca(M: np.ndarray, n_components, seed: int):
    # in function: scikit-learn adds 0.3-0.6 s to start-up (python -X importtime)
    from sklearn.decomposition import PCA

    k = DIM if n_components is None else int(n_components)
    pca = PCA(n_components=k, svd_solver="full", random_state=seed).fit(M)
    eig = np.maximum(pca.explained_variance_, 1e-12)
    return pca.mean_, pca.components_, eig


def _frontal_renderer(cfg: dict, cache_dir) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Aligned landmarks (N, 17, 2) mm, gaze (N, 2), depth (N, 17) mm from our renderer, frontal head."""
    s = render_samples(num_samples=cfg["num_samples"], domain="synthetic", gaze_range_deg=cfg["gaze_range_deg"],
                       head_range_deg=(0.0, 0.0), seed=cfg["seed"], images=False, height=cfg["height"],
                       width=cfg["width"], eye_width_frac=cfg["eye_width_frac"], num_workers=1,
                       cache_dir=None if cache_dir is None else Path(cache_dir) / "synth_eyes")
    # num_workers=1: landmarks only (no pixels) are cheap, and no process pool is forked from a process that
    # may already hold torch / OpenMP threads (the artefact is built inside training runs and tests)
    full = np.asarray(s.arrays["full_landmarks55"], np.float64)
    lm = np.concatenate([full[:, MARGIN], full[:, LIMBUS].mean(1, keepdims=True)], axis=1)
    centre = np.array([FULL_HW[1] / 2.0, FULL_HW[0] / 2.0])
    lm_mm = (lm - centre) * (CAMERA_DISTANCE_MM / FOCAL_PX)
    l3 = np.asarray(s.arrays["landmarks3d"], np.float64)
    z = np.concatenate([l3[:, MARGIN, 2], np.asarray(s.arrays["iris_center3d"], np.float64)[:, None, 2]], axis=1)
    return lm_mm, np.asarray(s.samples.gaze, np.float64), z - CAMERA_DISTANCE_MM


def _frontal_unityeyes(cfg: dict) -> tuple[np.ndarray, np.ndarray, None]:
    """The same from a UnityEyes folder (``N.jpg`` + ``N.json``): frontal samples in the gaze range."""
    root = Path(cfg["root"])
    if not root.is_dir():
        raise ConfigError("clgm.root", f"no such folder: {root} (a UnityEyes output folder of N.jpg + N.json)")
    files = sorted(root.glob("*.json"), key=lambda p: (len(p.stem), p.stem))
    if not files:
        raise DataError(root, "no UnityEyes N.json files (layout: N.jpg + N.json pairs, as UnityEyes writes them)")
    lms, gazes = [], []
    tol = np.deg2rad(cfg["frontal_tol_deg"])
    rng = np.deg2rad(cfg["gaze_range_deg"])
    for js in files:
        img = js.with_suffix(".jpg")
        im = cv2.imread(str(img), cv2.IMREAD_GRAYSCALE) if img.exists() else None
        h, w = im.shape[:2] if im is not None else FULL_HW
        rec = read_unityeyes_json(js, image_height=h)
        lm, g, head = rec.landmarks17, rec.gaze, rec.head
        if lm is None or g is None or head is None:
            raise DataError(js, "needs interior_margin_2d, iris_2d, look_vec and head_pose for the CLGM")
        if np.abs(head).max() > tol or np.abs(g[0]) > rng[0] or np.abs(g[1]) > rng[1]:
            continue
        lms.append((np.asarray(lm, np.float64) - [w / 2.0, h / 2.0]) * (CAMERA_DISTANCE_MM / FOCAL_PX))
        gazes.append(g)
        if len(lms) >= cfg["num_samples"]:
            break
    if len(lms) < DIM + 1:
        raise DataError(root, f"only {len(lms)} samples with a frontal head pose (within clgm.frontal_tol_deg="
                              f"{cfg['frontal_tol_deg']}) and gaze within clgm.gaze_range_deg={cfg['gaze_range_deg']};"
                              f" the PCA needs at least {DIM + 1}")
    return np.stack(lms), np.stack(gazes).astype(np.float64), None


def build_clgm(cache_dir=None, **config) -> CLGM:
    """Build the CLGM of one setting from frontal UnityEyes-format samples (module docstring)."""
    cfg = normalise_config(**config)
    if cfg["source"] == "renderer":
        lm_mm, gaze, z = _frontal_renderer(cfg, cache_dir)
    else:
        lm_mm, gaze, z = _frontal_unityeyes(cfg)
    if z is None:  # a sphere of the sclera radius: the eye surface the lids and iris lie on
        z = -np.sqrt(np.maximum(SCLERA_RADIUS_MM ** 2 - (lm_mm ** 2).sum(-1), 0.0))
    M = clgm_vector(lm_mm, gaze)
    mean, bases, eig = _pca(M, cfg["n_components"], cfg["seed"])
    corner_mm = np.linalg.norm(lm_mm[:, EYE_CORNERS[0]] - lm_mm[:, EYE_CORNERS[1]], axis=-1).mean()
    scale0 = cfg["width"] * cfg["eye_width_frac"] / corner_mm  # crop: eye width = eye_width_frac of the width
    mid = 0.5 * (lm_mm[:, EYE_CORNERS[0]] + lm_mm[:, EYE_CORNERS[1]]).mean(0)
    t0 = np.array([cfg["width"] / 2.0, cfg["height"] / 2.0]) - scale0 * mid
    meta = dict(num_samples=len(M), source=cfg["source"],
                explained_variance_ratio_10=float(eig[:10].sum() / eig.sum()))
    return CLGM(mean=mean, bases=bases, eigenvalues=eig, depth=z.mean(0), scale0=float(scale0),
                translation0=t0, config=cfg, data=M, meta=meta)


def load_or_build(cache_dir=None, path=None, **config) -> CLGM:
    """The CLGM of ``config``: ``path`` if given (checked against ``config``), else the cached artefact
    ``<cache_dir>/clgm/clgm_<key>.npz``, built and saved when absent (module docstring)."""
    cfg = normalise_config(**config)
    if path:
        clgm = CLGM.load(path)
        clgm.check_config(cfg)
        return clgm

    base = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    f = base / "clgm" / f"clgm_{_config_key(cfg)}.npz"
    if f.exists():
        clgm = CLGM.load(f)
        clgm.check_config(cfg)
        return clgm
    log.info("building the CLGM %s -> %s", cfg, f)
    clgm = build_clgm(cache_dir=base, **cfg)
    clgm.save(f)
    return clgm


# the config check follows load_or_build's **config to normalise_config
load_or_build._forwards_to = ("nodgaze.gaze.clgm.normalise_config",)
