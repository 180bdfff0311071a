"""The embedded synthetic RGB-D conversation that ``python analyze.py`` analyses with no ``input``
(docs/analysis.md): a speaking head that nods, shakes and shifts its gaze, with ground truth.

Built from the project's generators, nothing new is rendered by hand:

- **motion**: :func:`nodgaze.synth.motion.conversation.generate_conversation` (the nod benchmark's
  generator, thesis §4.5-4.6): listener / speaker turns, nods (1-4 cycles), shakes, look-down strokes,
  body rocking, slow look-around, about neck and pelvis joints; annotated nods and shakes; no tracker
  noise (the poses are the ground truth), a near-frontal camera viewpoint;
- **RGB-D frames**: :func:`nodgaze.synth.rgbd.generator.generate_sequence` with that trajectory (an SFM
  identity with skull, hair, torso and a back wall; Kinect-like depth; jaw and lip motion while speaking);
- **eyes**: the SFM head has no eyeballs, so each frame gets two eye regions of
  :class:`nodgaze.synth.eyeimages.render.EyeRenderer` (one person of its ``synthetic`` domain, no kappa, no
  label bias) composited at the head's eye positions with the geometry of :mod:`nodgaze.eyes.head` / :mod:`nodgaze.synth.eyeimages.placement`:
  the eye is rendered by a virtual camera looking at its eyeball centre with the head pose seen from there,
  warped into the frame by the homography of the plane through the eyeball centre, scaled and shifted so
  that its lid corners' midpoint and distance are those of the head's projected eye corners, and blended in with a feathered ellipse (skin colour
  matched to the face around it). **Gaze truth** = the rendered visual axis (eye-in-head direction
  rotated by the true head pose), per eye, from the eyeball centre; the eyes fixate a sequence of
  targets (the camera, a partner to the side, notes below the camera, ...) held for
  ``gaze_hold_s``, with 2-frame saccades, eye-in-head angles clipped to the gaze range the shipped gaze
  model was trained on.

Written as a generic RGB-D folder (:mod:`nodgaze.headpose.io.rgbd_folder`) plus ``<name>.gestures.csv``
(the annotated nods and shakes) and ``gaze.csv`` (``frame, eye, visible, ox, oy, oz, gx, gy, gz,
eye_pitch, eye_yaw``: eyeball centre mm and unit visual axis, camera frame; eye-in-head pitch/yaw rad),
cached under ``data/cache/analysis_conversation/<key>/`` (:mod:`nodgaze.core.cache`).
"""

from __future__ import annotations

import csv
import logging
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Tuple

import cv2
import numpy as np
import yaml

from nodgaze.core.cache import CacheEntry, code_fingerprint
from nodgaze.data.normalize import normalization_rotation
from nodgaze.eyes.eyeball import FOCAL_PX, FULL_HW
from nodgaze.eyes.head import (EYES, MIRROR, eye_corners_head, eye_in_head_to_head_vector, head_vector_to_eye_in_head,
                               margin_corners)
from nodgaze.eyes.layout import CARUNCLE, EYE_CORNERS, MARGIN
from nodgaze.geometry import FRONTAL_R, euler_to_rotation_matrix, rotation_matrix_to_euler, rotation_to_head_pitchyaw
from nodgaze.posedata.pose_csv import write_gestures_csv
from nodgaze.synth.eyeimages.assets import load_assets
from nodgaze.synth.eyeimages.cache import CODE as EYES_CODE
from nodgaze.synth.eyeimages.placement import eyeball_centres_head
from nodgaze.synth.eyeimages.render import EyeParams, EyeRenderer
from nodgaze.synth.eyeimages.sampling import draw_subjects
from nodgaze.synth.motion.conversation import MotionConfig, generate_conversation, noise_preset
from nodgaze.synth.rgbd.generator import CODE as RGBD_CODE
from nodgaze.synth.rgbd.generator import RGBDSynthConfig, Trajectory, generate_sequence

log = logging.getLogger(__name__)

__all__ = ["ConversationConfig", "ensure_conversation", "read_gaze_truth", "GAZE_COLUMNS"]

NAME = "conversation"
GAZE_COLUMNS = ("frame", "eye", "visible", "ox", "oy", "oz", "gx", "gy", "gz", "eye_pitch", "eye_yaw")
EYE_RENDER_HW = (72, 120)  # the rendered eye region: 4 eye widths wide (ours)


@dataclass
class ConversationConfig:
    """What the embedded conversation is made of (its cache key is a hash of this)."""

    seed: int = 1  # the 24-s draw with 4 nods and a shake (seed 0: 2 nods, 2 shakes)
    duration_s: float = 24.0
    fps: float = 15.0
    width: int = 640
    height: int = 480
    distance_mm: float = 550.0  # camera to head: eyes ~20 px wide at 640x480 (a webcam at arm's length)
    nod_rate: Tuple[float, float] = (14.0, 5.0)  # per minute, as listener / speaker
    shake_rate: Tuple[float, float] = (4.0, 3.0)
    obvious_p: float = 1.0  # every gesture clearly visible (subtle ones: nod benchmark, docs/nod.md)
    turn_s: Tuple[float, float] = (4.0, 8.0)  # speaker / listener turns
    gaze_hold_s: Tuple[float, float] = (0.8, 2.5)
    gaze_range_deg: Tuple[float, float] = (25.0, 35.0)  # |eye-in-head pitch|, |yaw| (inside the model's ±30/±40)
    eyes: bool = True  # composite rendered eyes (gaze truth); false = the bare SFM head
    # the RGB-D generator's identity (nodgaze.synth.rgbd): out_of_model = an SFM sample + a displacement
    # outside the SFM span, asymmetry, skull bumps (the tracked 3DMM cannot fit it exactly); in_model = an
    # exact SFM sample (the head of docs/analysis.md's first measurements)
    identity: str = "out_of_model"
    version: int = 1  # bump when what this module writes changes


# gaze targets, camera frame mm (the camera is at the origin): camera, partner left / right, notes below
TARGETS = np.array([[0.0, 0.0, 0.0], [-700.0, 0.0, 350.0], [650.0, -80.0, 300.0], [0.0, 420.0, 250.0],
                    [-250.0, 250.0, 100.0]])


def _trajectory(cfg: ConversationConfig):
    mc = MotionConfig(fps=cfg.fps, duration_s=cfg.duration_s, turn_s=tuple(cfg.turn_s), nod_rate=tuple(cfg.nod_rate),
                      shake_rate=tuple(cfg.shake_rate), obvious_p=cfg.obvious_p, view_yaw_deg=(-10.0, 10.0),
                      view_pitch_deg=(-8.0, 0.0), view_roll_deg=(-2.0, 2.0),
                      distance_mm=(cfg.distance_mm, cfg.distance_mm),
                      noise=noise_preset(rot_jitter_deg=0.0, trans_jitter_mm=0.0, rot_drift_deg=0.0,
                                         trans_drift_mm=0.0, lost_per_min=0.0))
    conv = generate_conversation(mc, seed=cfg.seed, person=NAME)
    n = len(conv.pose.frame)
    # a camera turned about its centre so that the median head pose faces it, the head in the middle
    # of the picture at distance_mm (a rigid change of viewpoint: the motion is unchanged)
    e = np.median(rotation_matrix_to_euler(conv.pose.R), axis=0)
    Rc = FRONTAL_R @ euler_to_rotation_matrix(e[0], e[1], 0.0).T
    R = Rc @ conv.pose.R
    t = conv.pose.t @ Rc.T
    t += np.array([0.0, 20.0, cfg.distance_mm]) - np.median(t, axis=0)
    # speaking: syllables of jaw opening and lip rounding (SFM blendshape 5) at 4 Hz (ours)
    rng = np.random.default_rng([cfg.seed, 7])
    tt = np.arange(n) / cfg.fps
    syl = np.clip(np.sin(2 * np.pi * 4.0 * tt + rng.uniform(0, 2 * np.pi)), 0, None) ** 1.5 * conv.speaking
    expr = np.zeros((n, 6))
    expr[:, 5] = 0.3 * syl
    segs = []
    sp = conv.speaking.astype(int)
    edges = np.flatnonzero(np.diff(np.r_[0, sp, 0]))
    for a, b in zip(edges[::2], edges[1::2]):
        segs.append((int(a), int(b - 1), "speaking"))
    yaw = rotation_matrix_to_euler(R)[:, 0]
    traj = Trajectory(R=R, t=t, jaw=0.2 * syl, expression=expr, hand=np.zeros(n),
                      body_yaw=0.25 * (yaw - np.median(yaw)), segments=segs)
    return traj, conv.gestures


def _gaze_schedule(cfg: ConversationConfig, n: int) -> np.ndarray:
    """``(n, 3)`` fixation target per frame (camera frame mm), 2-frame saccades between them."""
    rng = np.random.default_rng([cfg.seed, 11])
    idx = np.zeros(n, dtype=int)
    f, cur = 0, 0
    while f < n:
        hold = int(rng.uniform(*cfg.gaze_hold_s) * cfg.fps)
        idx[f:f + hold] = cur
        f += hold
        cur = int(rng.choice([i for i in range(len(TARGETS)) if i != cur], p=None))
    tgt = TARGETS[idx].astype(np.float64)
    sacc = tgt.copy()
    for i in range(1, n):  # a saccade takes 2 frames: halfway on the first
        if idx[i] != idx[i - 1]:
            sacc[i] = 0.5 * (tgt[i - 1] + tgt[i])
    return sacc


class _EyeCompositor:
    """Renders and composites the two eyes of one person (module docstring)."""

    def __init__(self, shared_dir: str, seed: int, landmarks68_head: np.ndarray):
        assets = load_assets(shared_dir)
        self.renderer = EyeRenderer(assets=assets, height=EYE_RENDER_HW[0], width=EYE_RENDER_HW[1],
                                    eye_width_frac=0.25)
        self.subject = draw_subjects(1, seed, "synthetic", assets)[0]
        self.centres_head = eyeball_centres_head(landmarks68_head, shared_dir)
        self.corners_head = eye_corners_head(landmarks68_head)
        # which render margin corner is the inner one: the one nearer the caruncle (margin 0 or 8)
        g = self.renderer.geometry(EyeParams(shape=self.subject.shape))
        margin, car = g.full_landmarks_2d[MARGIN], g.full_landmarks_2d[CARUNCLE].mean(0)
        c = margin[list(EYE_CORNERS)]
        self.inner_first = bool(np.linalg.norm(c[0] - car) < np.linalg.norm(c[1] - car))

    def params(self, eye_pitchyaw, head_pitchyaw):
        s = self.subject
        light = np.array([np.sin(s.light_azim) * np.cos(s.light_elev), -np.cos(s.light_azim) * np.cos(s.light_elev),
                          np.sin(s.light_elev)])
        return EyeParams(shape=s.shape, skin=s.skin, iris=s.iris, iris_size=s.iris_size, pupil_size=s.pupil_size,
                         eye_pitchyaw=np.asarray(eye_pitchyaw, float), head_pitchyaw=np.asarray(head_pitchyaw, float),
                         light_dir=light, light_intensity=s.light_intensity, ambient=s.ambient, lash=s.lash,
                         skin_gain=np.asarray(s.skin_gain))

    def composite(self, rgb: np.ndarray, K: np.ndarray, R: np.ndarray, t: np.ndarray, k: int,
                  eye_pitchyaw: np.ndarray) -> bool:
        """Composite eye ``k`` (0 right, 1 left) looking along ``eye_pitchyaw`` (in the head) into ``rgb``
        (in place); False when it would not be visible."""
        mirrored = EYES[k][3]
        E = R @ self.centres_head[k] + t
        corners = self.corners_head[k] @ R.T + t  # (outer, inner), camera mm
        face_dir = R[:, 2]
        if E[2] <= 1 or float(face_dir @ (-E / np.linalg.norm(E))) < np.cos(np.radians(60)):
            return False
        R_n = normalization_rotation(E, R)
        R_v = R_n @ R
        gaze = np.asarray(eye_pitchyaw, float).copy()
        if mirrored:
            R_v = MIRROR @ R_v @ MIRROR
            gaze[1] = -gaze[1]
        head_py = rotation_to_head_pitchyaw(R_v)
        p = self.params(gaze, head_py)
        out = self.renderer.render(p)
        img = np.clip(np.rint(out.image * 255), 0, 255).astype(np.uint8)
        box = out.box
        Wo, Ho = EYE_RENDER_HW[1], EYE_RENDER_HW[0]
        sc = np.array([box[2] / Wo, box[3] / Ho])

        def out_to_virtual(pts):
            pts = np.asarray(pts, float)
            if not mirrored:
                return box[:2] + pts * sc
            # the image is flipped below (out x -> Wo - x) and the render is of the mirrored scene
            v = box[:2] + np.c_[Wo - pts[:, 0], pts[:, 1]] * sc
            return np.c_[FULL_HW[1] - v[:, 0], v[:, 1]]

        def virtual_to_real(v):
            d = np.c_[(v[:, 0] - FULL_HW[1] / 2) / FOCAL_PX, (v[:, 1] - FULL_HW[0] / 2) / FOCAL_PX, np.ones(len(v))]
            X_v = d * 100.0  # on the plane through the eyeball centre, 100 mm from the virtual camera
            X = (X_v - [0.0, 0.0, 100.0]) @ R_n + E
            x = X @ np.asarray(K).T
            return x[:, :2] / x[:, 2:3]

        if mirrored:
            img = np.ascontiguousarray(img[:, ::-1])
        quad = np.array([[0, 0], [Wo, 0], [Wo, Ho], [0, Ho]], float)
        src = quad.copy()
        dst = virtual_to_real(out_to_virtual(quad))
        H = cv2.getPerspectiveTransform(src.astype(np.float32), dst.astype(np.float32))
        # align the rendered lid corners to the head's projected corners (similarity in the image)
        mc = margin_corners(out.full_landmarks_2d)  # virtual image, of the (possibly mirrored) render
        if mirrored:
            mc = np.c_[FULL_HW[1] - mc[:, 0], mc[:, 1]]
        mc_real = virtual_to_real(mc)
        if not self.inner_first:
            mc_real = mc_real[::-1]
        tgt = _project(K, corners[::-1])  # (inner, outer)
        # scale and shift only (no rotation): the corners' midpoint and distance -- what the analysis's crop
        # is made of -- become the head's; the eye keeps the tilt the renderer gave it for this head pose
        d_r = float(np.linalg.norm(mc_real[1] - mc_real[0]))
        if not np.isfinite(mc_real).all() or d_r < 1e-6:
            return False
        s = float(np.linalg.norm(tgt[1] - tgt[0])) / d_r
        shift = tgt.mean(0) - s * mc_real.mean(0)
        Hs = np.array([[s, 0.0, shift[0]], [0.0, s, shift[1]], [0.0, 0.0, 1.0]]) @ H
        self.last = {"H": Hs, "out_to_virtual": out_to_virtual, "render": out}  # for inspection and tests
        Hh, Ww = rgb.shape[:2]
        # Hs maps the render's coordinates (pixel i spans [i, i + 1), the renderer's convention) to the frame's
        # (K: pixel centres at whole numbers, as the warp reads them); OpenCV warps pixel indices, so the
        # render's pixel i is its point i + 0.5 -- without this the eye landed half a render pixel (~0.3 px of
        # a 20-px eye) up and left of its corners, which the analysis's mirroring turned into opposite
        # per-eye shifts (docs/analysis.md, "The per-eye yaw bias")
        Hs_px = Hs @ np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.5], [0.0, 0.0, 1.0]])
        warped = cv2.warpPerspective(img, Hs_px, (Ww, Hh), flags=cv2.INTER_AREA if np.abs(np.linalg.det(Hs[:2, :2])) < 1
                                     else cv2.INTER_LINEAR)
        # feathered ellipse around the corner midpoint, in the render's pixels
        mid_out = np.array([Wo / 2.0, Ho / 2.0])
        ew = Wo / 4.0  # eye width in the render (eye_width_frac = 0.25)
        mask = np.zeros((Ho, Wo), np.float32)
        cv2.ellipse(mask, (int(mid_out[0]), int(mid_out[1])), (int(0.95 * ew), int(0.55 * ew)), 0, 0, 360, 1.0, -1)
        mask = cv2.GaussianBlur(mask, (0, 0), 0.12 * ew)
        wm = cv2.warpPerspective(mask, Hs_px, (Ww, Hh), flags=cv2.INTER_LINEAR)[..., None]
        ring = (wm[..., 0] > 0.02) & (wm[..., 0] < 0.3)
        if ring.sum() > 10:  # match the skin colour of the render's border to the face around it
            gain = (rgb[ring].astype(np.float32).mean(0) + 1) / (warped[ring].astype(np.float32).mean(0) + 1)
            warped = np.clip(warped.astype(np.float32) * np.clip(gain, 0.5, 2.0), 0, 255)
        rgb[:] = np.clip(wm * warped + (1 - wm) * rgb, 0, 255).astype(np.uint8)
        return True


def _project(K, X):
    x = np.asarray(X, dtype=np.float64) @ np.asarray(K, dtype=np.float64).T
    return x[..., :2] / x[..., 2:3]


def _camera_matrix(folder: Path) -> np.ndarray:
    """``K`` of the ``intrinsics.yaml`` that :func:`~nodgaze.synth.rgbd.generator.generate_sequence` wrote
    into ``folder`` (its floats are written exactly; the RGB-D folder reader is the tracker's,
    :func:`nodgaze.headpose.io.read_intrinsics`, a floor above)."""
    d = yaml.safe_load((folder / "intrinsics.yaml").read_text())
    return np.array([[float(d["fx"]), 0, float(d["cx"])], [0, float(d["fy"]), float(d["cy"])], [0, 0, 1.0]])


def _add_eyes(folder: Path, cfg: ConversationConfig, shared_dir: str, R: np.ndarray, t: np.ndarray,
              targets: np.ndarray | None = None) -> None:
    """Composite both eyes into every frame of ``folder`` and write ``gaze.csv``; the eyes fixate
    ``targets`` ``(n, 3)`` (camera frame mm; default the conversation's schedule, :func:`_gaze_schedule`)."""
    n = len(R)
    K = _camera_matrix(folder)
    lm_head = np.load(folder / "landmarks_3d_head.npy")
    comp = _EyeCompositor(shared_dir, cfg.seed, lm_head)
    lm2d = np.load(folder / "landmarks_2d.npy")
    targets = _gaze_schedule(cfg, n) if targets is None else np.asarray(targets, dtype=np.float64)
    lim = np.radians(np.asarray(cfg.gaze_range_deg, float))
    rows = []
    for i in range(n):
        path = folder / "rgb" / f"{i:06d}.png"
        rgb = cv2.imread(str(path), cv2.IMREAD_COLOR)[:, :, ::-1].copy()
        for k, (name, outer, inner, _) in enumerate(EYES):
            E = R[i] @ comp.centres_head[k] + t[i]
            v_head = R[i].T @ (targets[i] - E)
            py = np.clip(head_vector_to_eye_in_head(v_head / np.linalg.norm(v_head)), -lim, lim)
            visible = bool(cfg.eyes and np.isfinite(lm2d[i, [outer, inner]]).all()
                           and comp.composite(rgb, K, R[i], t[i], k, py))
            g = R[i] @ eye_in_head_to_head_vector(py)
            rows.append((i, name, int(visible), *E, *g, *py))
        cv2.imwrite(str(path), np.ascontiguousarray(rgb[:, :, ::-1]), [cv2.IMWRITE_PNG_COMPRESSION, 1])
    with open(folder / "gaze.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(GAZE_COLUMNS)
        for r in rows:
            w.writerow([r[0], r[1], r[2]] + [f"{v:.6f}" for v in r[3:]])


def _code() -> tuple[str, ...]:
    """The files whose change regenerates the conversation: this module, the eye model, the motion
    generator, and the RGB-D and eye renderers' own cache lists (so a file they add is covered here too)."""
    return ("synth/rgbd/conversation.py", "eyes/head.py", "synth/eyeimages/placement.py", "synth/motion/conversation.py", *RGBD_CODE, *EYES_CODE)


def ensure_conversation(cache_dir: str | Path, shared_dir: str | Path, cfg: ConversationConfig | None = None) -> Path:
    """Generate (once, cached) and return the folder of the embedded conversation (module docstring)."""
    cfg = cfg or ConversationConfig()
    entry = CacheEntry(cache_dir, "analysis_conversation", asdict(cfg), [code_fingerprint(*_code())], key_length=12)
    reason = entry.verify()
    if reason is not None:
        if reason != "no cache":
            log.warning("conversation cache %s rebuilt: %s", entry.folder, reason)
        log.info("generating the embedded conversation (%.0f s at %g fps, %dx%d) into %s", cfg.duration_s, cfg.fps,
                 cfg.width, cfg.height, entry.folder)
        traj, gestures = _trajectory(cfg)
        n = len(traj.R)
        rc = RGBDSynthConfig(seed=cfg.seed, scripts=(NAME,), frames=n, width=cfg.width, height=cfg.height,
                             fps=cfg.fps, distance_mm=cfg.distance_mm, identity=cfg.identity)
        with entry.build(sequences=[NAME]) as tmp:
            out = generate_sequence(tmp / NAME, NAME, rc, str(shared_dir), seq_seed=cfg.seed * 1000 + 17,
                                    trajectory=traj)
            _add_eyes(out, cfg, str(shared_dir), traj.R, traj.t)
            write_gestures_csv(out / f"{NAME}.gestures.csv", gestures)
    return entry.folder / NAME


def read_gaze_truth(folder: str | Path, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``gaze.csv`` -> origins ``(n, 2, 3)``, unit directions ``(n, 2, 3)``, visible ``(n, 2)`` (eye 0 =
    right, 1 = left; NaN / False where absent)."""
    O = np.full((n, 2, 3), np.nan)
    G = np.full((n, 2, 3), np.nan)
    vis = np.zeros((n, 2), bool)
    names = [e[0] for e in EYES]
    with open(Path(folder) / "gaze.csv") as fh:
        for r in csv.DictReader(fh):
            i, k = int(r["frame"]), names.index(r["eye"])
            if i < n:
                O[i, k] = [float(r["ox"]), float(r["oy"]), float(r["oz"])]
                G[i, k] = [float(r["gx"]), float(r["gy"]), float(r["gz"])]
                vis[i, k] = r["visible"] == "1"
    return O, G, vis
