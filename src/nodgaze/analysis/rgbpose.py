"""Head pose from RGB alone (a video file), two backends (``analysis.video_pose``, docs/analysis.md):

- ``identity_fit`` (default, :class:`IdentityFitTracker`): the person's 3DMM identity fitted over many
  frames with eos (:func:`eos.fitting.fit_shape_and_pose`, SFM + expression blendshapes + contour
  landmarks, on keyframes of distinct poses, coefficients averaged), per-frame perspective PnP of that
  identity's landmarks and of face-texture features back-projected onto the fitted mesh and tracked by LK
  (``solvePnPRansac``; :mod:`nodgaze.analysis.rgbfeatures`), temporal smoothing, failure detection and
  re-initialisation;
- ``mean_face_pnp`` (the named contrast, :class:`RGBPoseTracker`): PnP of the SFM *mean* face.

The mean-face contrast:

**Less accurate than HeadFusion** (thesis §3.2 makes the case: without depth the distance, and with it
the scale, is ambiguous, and 2D landmark noise becomes rotation noise, most of all in pitch): the 49
landmarks the SFM defines (:attr:`FaceModel.landmark_ibug`) are fitted with OpenCV's ``solvePnP``
(SQPnP, then Levenberg-Marquardt refinement from the previous frame's pose when it was tracked), a mean
face shape (no identity fit), and the camera intrinsics of ``analysis.camera`` (default: focal length =
image width). A frame is lost when dlib finds no face, the fit fails, the face is behind the camera or
the landmark reprojection RMS exceeds ``max_rms_px``.

:class:`RGBPoseTracker` has the parts of :class:`~nodgaze.headpose.tracker.HeadFusionTracker`'s interface
the analysis uses (``run(sequence, observers)``, ``fm``, ``vertices``, ``mesh()``, ``close()``), so the
analysis runs one frame loop for both.
"""

from __future__ import annotations

import itertools
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import eos
import numpy as np

from nodgaze.core.constraints import BIG, NONNEG, POSITIVE, SIZE, Interval, Options, validate_parameters
from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.runner import check_interrupt
from nodgaze.geometry import (
    relative_rotation_angle_deg,
    rodrigues_to_rotation_matrix,
    rotation_matrix_to_euler,
    rotation_matrix_to_rodrigues,
)
from nodgaze.analysis.rgbfeatures import ModelFeatureTracker, NeckPrior, neck_centre, refine_pose
from nodgaze.headpose import metrics as HM
from nodgaze.headpose.tracker import TrackResult
from nodgaze.headpose.types import FrameResult, RGBDSequence

__all__ = ["RGBPoseTracker", "RGBFitConfig", "IdentityFitTracker", "CachedDetector", "make_rgb_tracker", "VIDEO_POSE",
           "pose_detail_metrics", "frame_offset", "run_contrast"]

VIDEO_POSE = ("identity_fit", "mean_face_pnp")


class _RGBLoop:
    """The frame loop both RGB backends share (that of :meth:`HeadFusionTracker.run`)."""

    def _restart(self) -> None:
        self._prev = None

    def run(self, sequence: RGBDSequence, observers=(), keep_frames: bool = True) -> TrackResult:
        """The frame loop of :meth:`HeadFusionTracker.run`: an unreadable or failing frame is lost, never fatal
        (``keep_frames=False``: results to the observers only)."""
        out, wall = [], 0.0
        for i in range(len(sequence.frames)):
            try:
                frame = sequence.frames[i]
            except Exception as e:  # noqa: BLE001 — a frame that cannot be decoded is a lost frame
                frame = None
                res = FrameResult(i, i / sequence.fps, False, np.full((3, 3), np.nan), np.full(3, np.nan),
                                  status=f"bad_frame: {type(e).__name__}: {e}")
                self._restart()
            if frame is not None:
                t0 = time.perf_counter()
                try:
                    res = self.process(frame)
                except Exception as e:  # noqa: BLE001
                    res = FrameResult(i, frame.time_s, False, np.full((3, 3), np.nan), np.full(3, np.nan),
                                      status=f"bad_frame: {type(e).__name__}: {e}")
                    frame = None
                    self._restart()
                wall += time.perf_counter() - t0
            if keep_frames:
                out.append(res)
            for observe in observers:
                observe(i, frame, res)
            check_interrupt()
        return TrackResult(out, wall)

    def mesh(self):
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class RGBPoseTracker(_RGBLoop):
    """dlib landmarks + SFM-mean PnP per frame (the ``mean_face_pnp`` contrast; module docstring)."""

    def __init__(self, face_model, detector, max_rms_px: float = 8.0):
        self.fm = face_model
        self.vertices = face_model.mean.reshape(-1, 3) if face_model.mean.ndim == 1 else face_model.mean
        self.detector = detector
        self.max_rms_px = float(max_rms_px)
        lm = face_model.landmarks_68(self.vertices)
        self.ibug = np.flatnonzero(np.isfinite(lm).all(1))
        self.model_points = lm[self.ibug]
        self._prev = None

    def describe(self) -> str:
        return f"rgb_pnp[{getattr(self.detector, 'describe', lambda: type(self.detector).__name__)()}]"

    def process(self, frame) -> FrameResult:
        t0 = time.perf_counter()
        nan = FrameResult(frame.index, frame.time_s, False, np.full((3, 3), np.nan), np.full(3, np.nan))
        if str(frame.source).startswith("bad_frame"):
            self._prev = None
            nan.status = frame.source
            return nan
        lm2 = self.detector.detect(frame)
        timings = {"detection": 1e3 * (time.perf_counter() - t0)}
        nan.timings_ms = timings
        if lm2 is None:
            self._prev, nan.status = None, "no_face"
            return nan
        img = np.asarray(lm2, np.float64)[self.ibug]
        ok_pts = np.isfinite(img).all(1)
        K = np.asarray(frame.K, np.float64)
        obj, im = self.model_points[ok_pts], img[ok_pts]
        ok, rvec, tvec = cv2.solvePnP(obj, im, K, None, flags=cv2.SOLVEPNP_SQPNP)
        if ok and self._prev is not None:  # refine from the previous pose (temporal continuity)
            ok2, r2, t2 = cv2.solvePnP(obj, im, K, None, rvec=self._prev[0].copy(), tvec=self._prev[1].copy(),
                                       useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE)
            if ok2:
                rvec, tvec = r2, t2
        if not ok:
            self._prev, nan.status = None, "lost"
            return nan
        rvec, tvec = cv2.solvePnPRefineLM(obj, im, K, None, rvec, tvec)
        proj, _ = cv2.projectPoints(obj, rvec, tvec, K, None)
        rms = float(np.sqrt(np.mean(np.sum((proj[:, 0] - im) ** 2, 1))))
        R = cv2.Rodrigues(rvec)[0]
        t = tvec.ravel()
        timings["pnp"] = 1e3 * (time.perf_counter() - t0) - timings["detection"]
        if t[2] <= 0 or rms > self.max_rms_px:
            self._prev, nan.status = None, "lost"
            return nan
        self._prev = (rvec, tvec)
        lm_all = self.fm.landmarks_68(self.vertices) @ R.T + t
        lm_proj = lm_all[:, :2] / lm_all[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]
        return FrameResult(frame.index, frame.time_s, True, R, t, landmarks_2d=lm_proj, timings_ms=timings,
                           status="tracked")


@dataclass
class RGBFitConfig:
    """``analysis.rgb_fit``: the identity-fitting RGB backend (every value ours; docs/analysis.md)."""

    n_shape: int = 30  # SFM identity coefficients eos fits (of the model's 50 we load; eos fits up to 63)
    lambda_identity: float = 30.0  # eos's identity regulariser (eos's own default)
    eos_iterations: int = 5  # eos's alternations of pose, contour correspondences and shape
    keyframes: int = 24  # at most this many keyframes' eos fits are averaged into the identity
    keyframe_bin_deg: float = 15.0  # keyframes are spread over (yaw, pitch) bins of this size ...
    keyframes_per_bin: int = 3  # ... at most this many per bin
    keyframe_gap: int = 5  # frames between two keyframes (consecutive frames add no new view)
    keyframe_max_rms_px: float = 4.0  # only frames the current model fits this well become keyframes
    # re-estimate the 6 SFM expression coefficients per frame (talking, smiling). Off: on three ~80-px-face
    # videos the step traded rigid rotation for mouth motion (mean error 3.71 / 4.06 / 4.14° with it,
    # 3.44 / 3.95 / 3.19° without); on a 550-mm talking face it helped (1.38 vs 2.08°; docs/analysis.md)
    expressions: bool = False
    lambda_expression: float = 200.0  # px^2: pull of the expression coefficients towards 0
    # one-euro smoothing (Casiez et al. 2012) of the pose: cutoff at rest (the top of the 1.5-4 Hz nod band,
    # docs/nod.md, so a nod passes: 1 Hz before, chosen on other seeds than the ones reported; docs/analysis.md) ...
    min_cutoff_hz: float = 4.0
    beta: float = 2.0  # ... raised by beta x the rotation speed (Hz per rad/s), so fast turns are not lagged
    d_cutoff_hz: float = 1.0  # cutoff of the speed estimate
    max_jump_deg: float = 35.0  # a raw rotation this far from the last pose in one frame is a failure
    # no detection: run the landmark predictor on the last face box moved along (off: under a hand it gives
    # plausible landmarks of the occluder, tracked at 9-17° error on the test video)
    follow_box: bool = False
    # model-based feature tracking (nodgaze.analysis.rgbfeatures; the RGB counterpart of eq. 3.2): Shi-Tomasi
    # corners of the face texture back-projected onto the fitted identity mesh, followed by pyramidal LK, pose by
    # solvePnPRansac on the 3D-2D pairs, the landmarks only a weak drift anchor in the joint refinement
    features: int = 200  # features kept on the face (0 = landmarks only)
    feature_quality: float = 0.005  # Shi-Tomasi quality level (relative to the strongest corner)
    feature_min_distance_px: float = 4.0  # between two features
    feature_fill: bool = True  # after the corners, fill up with the face mesh's own vertices (textureless skin)
    feature_min_facing: float = 0.3  # |cos| between the ray and the mesh normal (no grazing silhouette points)
    respawn_ratio: float = 0.8  # new corners are sought when fewer than this share of `features` are left
    klt_window_px: int = 15  # LK window (px) ...
    klt_levels: int = 3  # ... and pyramid levels above the image
    klt_fb_max_px: float = 1.0  # forward-backward error beyond which a tracked feature is dropped
    ransac_px: float = 2.0  # solvePnPRansac inlier threshold
    min_inliers: int = 12  # fewer feature inliers: the features do not carry the pose this frame
    landmark_weight: float = 1.0  # weight of one landmark against one feature in the joint refinement
    huber_px: float = 1.5  # Huber scale of the reprojection residuals (a landmark 5 px off counts linearly)
    max_coast_frames: int = 60  # frames in a row the features alone may carry the pose (dlib finds no face)
    # the landmarks in the pose: the mouth's (iBUG 49-68) move when talking and would turn speech into rotation,
    # so only brows, eyes and nose (measured on the two talking videos: frame-to-frame 1.11 -> 1.07° and
    # 1.10 -> 1.00°, ACC10 over all frames 0.70 -> 0.76 and 0.69 -> 0.81; every landmark still feeds eos)
    rigid_landmarks: bool = True
    # the jaw contour (iBUG 1-17) in the per-frame pose. Of dlib's contour points, which slide over the surface
    # when the head turns or tilts, the SFM maps only the chin (iBUG 9) to a vertex, and the chin also moves with
    # the jaw when talking. "fixed": the chin as a fixed vertex; "off": left out — on exact landmarks of a talking
    # nod it removes the jaw's motion from the pose, on the videos it made the profiles much worse (the only
    # lower-face point: 4.7 -> 7.5° mean on profile_back@biwi01) and the talking ones not distinguishably better
    # (docs/analysis.md). eos's nearest model-contour correspondences for iBUG 1-8 / 10-17, re-searched at each
    # pose, made the pose worse (ibid.); eos still fits its identity with them
    contour_landmarks: str = "fixed"
    # the chin moved with the jaw: dlib's chin drops when the mouth opens, the fixed chin vertex (the identity's,
    # mouth closed) does not, so speech turned into pitch (speech@biwi01 seed 1: its residual follows the mouth at
    # r = 0.80, its frame-to-frame jitter 4.0 px against 0.5-1.6 px of the other landmarks, and the f2f pitch
    # error follows the mouth's opening at r = -0.54; docs/analysis.md). The chin seen is moved back up by
    # chin_jaw_gain x how much wider the inner lips' gap (iBUG 63 -> 67, the jaw's opening seen in the image,
    # foreshortened alike) is than the person's model's at the last pose, before it enters the pose: where it
    # would be with the model's mouth (0 = the chin as seen, as before).
    # 1 is best on seeds 1-3 of speech@biwi01 (0 / 0.5 / 0.75 / 1 / 1.25 / 1.5 / 2: lowest mean and p90 on all
    # three; over nine selection seeds the mean -0.18°, the frame to frame not distinguishable). Off by default:
    # on a silent head (selection seeds 1, 2) it adds dlib's jitter of the lips' gap to the chin (f2f +0.07-0.09°),
    # and the listeners whose nods the analysis is for are mostly silent; 1 for a talking speaker's recording
    chin_jaw_gain: float = 0.0
    # the landmark box: < 1 carries the last box along the features' motion and pulls it towards the HOG
    # detector's by this share (its box jumps on the detector's window grid); off: measured mixed at 0.2 (f2f
    # 1.11 -> 1.04° on the scanned head, all landmarks; tracked share 97 -> 94% on the SFM head, rigid ones)
    box_blend: float = 1.0
    # the head-on-neck motion model in the per-frame refinement (nodgaze.analysis.rgbfeatures.NeckPrior): the head
    # turns about a pivot neck_pivot_down_mm below and neck_pivot_back_mm behind the head frame's origin (the SFM's:
    # the nose tip), and that pivot moving at neck_speed_mm_s (times the time since the last pose: 1 mm from one
    # frame to the next at 30 fps) costs as much as one feature 1 px off (0 = off, the translation free as before).
    # On an ~80-px face pitch and yaw otherwise trade against the vertical / horizontal translation that mimics
    # them (jitter, and nods at half their size); 30 mm/s chosen on seeds 1-3 of speech@biwi01 and 1-2 of
    # nods@biwi01, never on the reported seed 0 (docs/analysis.md). The pivot is a published value independent of
    # the synthetic heads (which turn about (0, -95, -95) mm, nodgaze.synth.rgbd.generator.NECK_PIVOT_HEAD): the
    # Oculus SDK's default neck model (OVR_DEFAULT_NECK_TO_EYE_VERTICAL 0.075 m, _HORIZONTAL 0.0805 m, ANSUR-88
    # averages: ectoorbitale to gonion, infraorbitale to tragion) from the SFM mean face's outer eye corners
    # (iBUG 37 / 46, mean (0.0, 34.6, -36.0) mm): 75 - 34.6 = 40.4 mm down, 80.5 + 36.0 = 116.5 mm back, 58.7 mm
    # from the generator's pivot
    neck_speed_mm_s: float = 30.0
    neck_pivot_down_mm: float = 40.4
    neck_pivot_back_mm: float = 116.5
    # frames in a row the features may outvote dlib's landmarks (their joint fit leaves the landmarks more than
    # rgb_max_rms_px off: dlib misfits a tilted face) and carry the pose alone; 0: the track restarts from those
    # landmarks at once (before: a wrong SQPnP pose of the misfit, 23° off in one frame on speech@biwi01 seed 2)
    max_landmark_rejects: int = 8

    _parameter_constraints = {
        "n_shape": Interval(1, 50, integer=True), "lambda_identity": POSITIVE, "eos_iterations": SIZE,
        "keyframes": SIZE, "keyframe_bin_deg": POSITIVE, "keyframes_per_bin": SIZE,
        "keyframe_gap": Interval(0, BIG, integer=True), "keyframe_max_rms_px": POSITIVE, "lambda_expression": POSITIVE,
        "min_cutoff_hz": POSITIVE, "beta": NONNEG, "d_cutoff_hz": POSITIVE, "max_jump_deg": POSITIVE,
        "features": Interval(0, BIG, integer=True), "feature_quality": Interval(0.0, 1.0, lo_open=True),
        "feature_min_distance_px": POSITIVE, "feature_min_facing": Interval(0.0, 1.0, hi_open=True),
        "respawn_ratio": Interval(0.0, 1.0), "klt_fb_max_px": POSITIVE, "ransac_px": POSITIVE,
        "min_inliers": Interval(4, BIG, integer=True), "landmark_weight": POSITIVE, "huber_px": POSITIVE,
        "max_coast_frames": Interval(0, BIG, integer=True), "box_blend": Interval(0.0, 1.0, lo_open=True),
        "klt_window_px": Interval(3, 63, integer=True), "klt_levels": Interval(0, 6, integer=True),
        "contour_landmarks": Options(("off", "fixed")), "chin_jaw_gain": Interval(0.0, 5.0),
        "neck_speed_mm_s": NONNEG,
        "max_landmark_rejects": Interval(0, BIG, integer=True),
        "neck_pivot_down_mm": Interval(-300.0, 300.0), "neck_pivot_back_mm": Interval(-300.0, 300.0),
    }

    def __post_init__(self):
        validate_parameters(self, "analysis.rgb_fit")


def _alpha(dt: float, cutoff_hz: float) -> float:
    tau = 1.0 / (2.0 * np.pi * cutoff_hz)
    return 1.0 / (1.0 + tau / max(dt, 1e-6))


class IdentityFitTracker(_RGBLoop):
    """RGB-only head pose that fits the person (``analysis.video_pose=identity_fit``; module docstring).

    Per frame: dlib's 68 landmarks; face-texture features on the fitted mesh tracked by LK from the previous
    frame and cleaned by ``solvePnPRansac`` (:mod:`nodgaze.analysis.rgbfeatures`); the pose refined on the
    features and the landmarks together (Huber-robust, landmarks x ``landmark_weight``, and the head-on-neck
    prior of ``neck_speed_mm_s``: the neck pivot's camera position moves little from frame to frame), from the
    features alone when dlib finds no face (at most ``max_coast_frames`` in a row) or when its landmarks do not
    fit the features' pose (at most ``max_landmark_rejects`` in a row), from the landmarks alone (SQPnP)
    on (re)initialisation or when the features disagree with them longer; optionally alternated with a
    regularised linear step on the expression coefficients. A frame is a failure (lost, re-initialised on
    the next) when the landmark reprojection RMS exceeds ``max_rms_px`` (``analysis.rgb_max_rms_px``; with
    no landmarks: the feature RMS exceeds ``ransac_px`` or too few inliers), the head is behind the camera,
    or the rotation jumps more than ``max_jump_deg`` from the last pose. Tracked frames of poses not yet
    seen become keyframes: eos fits shape and pose on them (contour landmarks included), and the identity
    is the mean of the keyframes' coefficients. The
    reported pose is one-euro smoothed (on SO(3): the increment from the last smoothed rotation)."""

    def __init__(self, face_model, detector, shared_dir, cfg: RGBFitConfig | None = None, max_rms_px: float = 8.0):
        self.cfg = cfg or RGBFitConfig()
        self.max_rms_px = float(max_rms_px)
        self.fm = face_model
        self.detector = detector
        if face_model.expression_basis is None:
            raise ValueError("IdentityFitTracker needs the face model with its expression blendshapes")
        sfm = Path(str(shared_dir)) / "facemodel" / "sfm"
        try:
            model = eos.morphablemodel.load_model(str(sfm / "sfm_shape_3448.bin"))
            blend = eos.morphablemodel.load_blendshapes(str(sfm / "expression_blendshapes_3448.bin"))
            self._eos_model = eos.morphablemodel.MorphableModel(
                model.get_shape_model(), blend, color_model=eos.morphablemodel.PcaModel(), vertex_definitions=None,
                texture_coordinates=[])
            self._mapper = eos.core.LandmarkMapper(str(sfm / "ibug_to_sfm.txt"))
            self._topology = eos.morphablemodel.load_edge_topology(str(sfm / "sfm_3448_edge_topology.json"))
            self._contours = eos.fitting.ContourLandmarks.load(str(sfm / "ibug_to_sfm.txt"))
            self._model_contour = eos.fitting.ModelContour.load(str(sfm / "sfm_model_contours.json"))
        except RuntimeError as e:
            raise DataError(sfm, f"eos cannot read the SFM files for the identity fit: {e}") from None
        self.ibug = np.asarray(face_model.landmark_ibug)
        self._chin = np.flatnonzero(self.ibug == 8)  # iBUG 9, the SFM's one jaw-contour vertex
        self._lips = np.concatenate([np.flatnonzero(self.ibug == 62), np.flatnonzero(self.ibug == 66)])  # inner lips
        self._lm_vertices = np.asarray(face_model.landmark_vertices)
        self._E = face_model.expression_basis[self._lm_vertices]  # (49, 3, 6) blendshape displacements
        self._features = ModelFeatureTracker(self.cfg, face_model.triangles)
        self._coast = 0
        self.keyframes: list[np.ndarray] = []
        self.identity = np.zeros(self.cfg.n_shape)
        self._set_identity(self.identity)
        self._bins: dict = {}
        self._last_kf = -10**9
        self._n_init = 0
        self._restart()

    def describe(self) -> str:
        return f"rgb_identity_fit[{getattr(self.detector, 'describe', lambda: type(self.detector).__name__)()}]"

    # ---------------------------------------------------------------- state
    def _restart(self) -> None:
        self._prev = None  # raw (rvec, tvec) of the last tracked frame
        self._prev_time = None  # ... and its time
        self._smooth_R = self._smooth_t = None
        self._speed = 0.0
        self._last_time = None
        self._delta = np.zeros(self._E.shape[2])
        self._box = None
        self._sbox = None
        self._last_lm = None
        self._features.reset()
        self._coast = 0
        self._rejects = 0  # frames in a row whose landmarks the features outvoted

    def _set_identity(self, alpha: np.ndarray) -> None:
        self.vertices = self.fm.shape(alpha=alpha)
        self._X = self.vertices[self._lm_vertices]  # (49, 3) the person's neutral landmarks
        lm68 = self.fm.landmarks_68(self.vertices)
        eyes = []
        for a, b in ((36, 42), (42, 48)):
            e = lm68[a:b][np.isfinite(lm68[a:b]).all(1)]
            if len(e) >= 2:
                eyes.append((e[:, :2].mean(0), 0.6 * float(np.linalg.norm(lm68[a, :2] - lm68[a + 3, :2]))))
        self._features.set_mesh(self.vertices, float(lm68[33, 1]), eyes)

    # ---------------------------------------------------------------- per frame
    def _landmarks(self, frame, shift=None):
        lm = self.detector.detect(frame)
        box = getattr(self.detector, "last_box", None)
        follow = getattr(self.detector, "landmarks_in_box", None)
        if lm is not None and box is not None and follow is not None and self.cfg.box_blend < 1.0:
            # the HOG detector's box jumps by a few pixels from frame to frame (its sliding-window grid) and
            # the shape predictor's landmarks jump with it: carry the last box along the features' motion
            # and pull it towards the detector's by box_blend, then predict the landmarks in that box
            b = np.asarray(box, float)
            if self._sbox is not None and shift is not None:
                b = self._sbox + np.r_[shift, shift] + self.cfg.box_blend * (b - self._sbox - np.r_[shift, shift])
            self._sbox = b
            lm = follow(frame, tuple(b))
        elif lm is None or box is None:
            self._sbox = None
        if lm is not None:
            if box is not None:
                self._box = (np.asarray(box, float), lm.mean(0))
            return lm
        if self.cfg.follow_box and follow is not None and self._prev is not None and self._box is not None \
                and self._last_lm is not None:
            box0, c0 = self._box
            shift = self._last_lm.mean(0) - c0
            return follow(frame, tuple(box0 + np.r_[shift, shift]))
        return None

    def _fit_expression(self, R, t, K, uv, ok):
        """One regularised Gauss-Newton step on the expression coefficients with the pose fixed
        (perspective projection of the person's landmarks; prior pulling towards 0)."""
        X = self._X + self._E @ self._delta
        p = X @ R.T + t
        z = p[:, 2:3]
        RE = np.einsum("ij,ljk->lik", R, self._E)  # (49, 3, 6)
        fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
        Ju = fx * (RE[:, 0, :] / z - p[:, 0:1] * RE[:, 2, :] / z**2)
        Jv = fy * (RE[:, 1, :] / z - p[:, 1:2] * RE[:, 2, :] / z**2)
        r = np.concatenate([uv[ok, 0] - (fx * p[ok, 0] / p[ok, 2] + cx), uv[ok, 1] - (fy * p[ok, 1] / p[ok, 2] + cy)])
        J = np.concatenate([Ju[ok], Jv[ok]])
        lam = self.cfg.lambda_expression
        H = J.T @ J + lam * np.eye(J.shape[1])
        self._delta = self._delta + np.linalg.solve(H, J.T @ r - lam * self._delta)

    def _eos_identity(self, lm: np.ndarray, width: int, height: int) -> np.ndarray | None:
        pts = [eos.core.Landmark(str(i + 1), [float(x), float(y)]) for i, (x, y) in enumerate(lm)
               if np.isfinite(x) and np.isfinite(y)]
        try:
            _, _, shape, _ = eos.fitting.fit_shape_and_pose(
                self._eos_model, pts, self._mapper, int(width), int(height), self._topology, self._contours,
                self._model_contour, self.cfg.eos_iterations, self.cfg.n_shape, self.cfg.lambda_identity, None, 30.0)
        except RuntimeError:
            return None
        a = np.asarray(shape, dtype=np.float64)[: self.cfg.n_shape]
        return a if np.all(np.isfinite(a)) else None

    def _maybe_keyframe(self, frame, lm, R, rms) -> None:
        c = self.cfg
        if len(self.keyframes) >= c.keyframes or rms > c.keyframe_max_rms_px \
                or frame.index - self._last_kf < c.keyframe_gap:
            return
        yaw, pitch, _ = np.degrees(rotation_matrix_to_euler(R))
        b = (int(np.floor(yaw / c.keyframe_bin_deg)), int(np.floor(pitch / c.keyframe_bin_deg)))
        if self._bins.get(b, 0) >= c.keyframes_per_bin:
            return
        h, w = np.asarray(frame.rgb).shape[:2]
        a = self._eos_identity(lm, w, h)
        if a is None:
            return
        self._bins[b] = self._bins.get(b, 0) + 1
        self._last_kf = frame.index
        self.keyframes.append(a)
        self.identity = np.mean(self.keyframes, axis=0)
        self._set_identity(self.identity)

    def _smooth(self, R, t, time_s):
        c = self.cfg
        if self._smooth_R is None or self._last_time is None:
            self._smooth_R, self._smooth_t, self._speed = R, t, 0.0
        else:
            dt = max(float(time_s) - self._last_time, 1e-3)
            inc = rotation_matrix_to_rodrigues(self._smooth_R.T @ R)
            speed = float(np.linalg.norm(inc)) / dt
            self._speed += _alpha(dt, c.d_cutoff_hz) * (speed - self._speed)
            a = _alpha(dt, c.min_cutoff_hz + c.beta * self._speed)
            self._smooth_R = self._smooth_R @ rodrigues_to_rotation_matrix(a * inc)
            self._smooth_t = self._smooth_t + a * (t - self._smooth_t)
        self._last_time = float(time_s)
        return self._smooth_R.copy(), self._smooth_t.copy()

    def _neck(self, time_s: float):
        """The :class:`NeckPrior` of the frame at ``time_s`` (the pivot where the last pose put it, its motion
        ``neck_speed_mm_s`` x the time since), None when off or fresh."""
        c = self.cfg
        if c.neck_speed_mm_s <= 0 or self._prev is None:
            return None
        pivot = np.array([0.0, -c.neck_pivot_down_mm, -c.neck_pivot_back_mm])
        dt = float(time_s) - self._prev_time if self._prev_time is not None else 0.0
        dt = dt if dt > 0 else 1.0 / 30.0  # no usable time stamps: a 30-fps frame
        return NeckPrior(pivot, neck_centre(*self._prev, pivot), c.neck_speed_mm_s * dt)

    def _landmark_pose(self, X, uv, K, fresh):
        """PnP of the person's landmarks alone: SQPnP on (re)initialisation, LM from the previous pose."""
        if fresh:
            good, rvec, tvec = cv2.solvePnP(X, uv, K, None, flags=cv2.SOLVEPNP_SQPNP)
        else:
            good, rvec, tvec = cv2.solvePnP(X, uv, K, None, rvec=self._prev[0].copy(), tvec=self._prev[1].copy(),
                                            useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE)
        if not good:
            return None
        return cv2.solvePnPRefineLM(X, uv, K, None, rvec, tvec)

    def _jaw_gap(self, lm2, K, uv, ok, fresh) -> np.ndarray:
        """How much wider the mouth is open in the image than the model's: the inner lips' gap (iBUG 63 -> 67)
        seen minus the person's model's (its neutral mouth; ~0.07 mm for the SFM mean) at the last pose, or on a
        (re)initialisation frame at the landmarks' own pose (chin as seen), (2,) px (0 when dlib marks a lip
        point NaN or there is no pose)."""
        lm = np.asarray(lm2, np.float64)
        gap = lm[66] - lm[62]
        X = self._X + self._E @ self._delta
        pose = self._landmark_pose(X[ok], uv[ok], K, True) if fresh and ok.sum() >= 6 else self._prev
        if not np.isfinite(gap).all() or pose is None:
            return np.zeros(2)
        proj, _ = cv2.projectPoints(X[self._lips], *pose, K, None)
        return gap - (proj[1, 0] - proj[0, 0])

    @staticmethod
    def _rms(X, uv, K, rvec, tvec) -> float:
        proj, _ = cv2.projectPoints(X, rvec, tvec, K, None)
        return float(np.sqrt(np.mean(np.sum((proj[:, 0] - uv) ** 2, 1))))

    def process(self, frame) -> FrameResult:
        """One frame (class docstring): features tracked from the previous frame and RANSAC; joint refinement
        with the landmarks as a weak anchor when dlib finds the face, the features alone (up to
        ``max_coast_frames``) when it does not; the landmarks alone on (re)initialisation or when the
        features disagree with them."""
        c = self.cfg
        t0 = time.perf_counter()
        nan = FrameResult(frame.index, frame.time_s, False, np.full((3, 3), np.nan), np.full(3, np.nan))
        if str(frame.source).startswith("bad_frame"):
            self._restart()
            nan.status = frame.source
            return nan
        K = np.asarray(frame.K, np.float64)
        gray = cv2.cvtColor(np.ascontiguousarray(frame.rgb, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
        fresh = self._prev is None
        uv_before = self._features.pairs.uv.copy()
        feat = None if fresh or c.features == 0 else self._features.track(gray)
        shift = None
        if feat is not None:  # the features' median image motion (for the landmark box)
            shift = np.median(self._features.pairs.uv - uv_before[self._features.last_kept], axis=0)
        lm2 = self._landmarks(frame, shift)
        timings = {"detection": 1e3 * (time.perf_counter() - t0)}
        nan.timings_ms = timings
        uv = ok = None
        if lm2 is not None:
            uv = np.asarray(lm2, np.float64)[self.ibug]
            ok = np.isfinite(uv).all(1)
            if c.rigid_landmarks:  # the mouth moves when talking: its landmarks would turn speech into rotation
                ok &= self.ibug < 48
            if c.contour_landmarks != "fixed":  # the chin slides over the surface and moves with the jaw
                ok &= self.ibug >= 17
            elif c.chin_jaw_gain > 0 and self._chin.size and self._lips.size == 2:
                uv[self._chin] -= c.chin_jaw_gain * self._jaw_gap(lm2, K, uv, ok, fresh)  # at the model's mouth
            if ok.sum() < 6:  # too few landmarks for a pose (a detector that marks hidden points NaN)
                uv = ok = None
        have_lm = uv is not None
        if fresh and not have_lm:
            self._restart()
            nan.status = "no_face" if lm2 is None else "lost"
            return nan
        X = self._X + self._E @ self._delta
        pose = None  # (rvec, tvec) of this frame
        if feat is not None:
            feat = self._features.ransac(K, *self._prev)
        if feat is not None and (have_lm or self._coast < c.max_coast_frames):
            groups = [(self._features.pairs.X, self._features.pairs.uv, 1.0)]
            if have_lm:
                groups.append((X[ok], uv[ok], c.landmark_weight))
            pose = refine_pose(feat[0], feat[1], K, groups, c.huber_px, prior=self._neck(frame.time_s))
            if have_lm and self._rms(X[ok], uv[ok], K, *pose) > self.max_rms_px:
                if self._rejects < c.max_landmark_rejects:
                    # dlib's landmarks are the outlier (a tilted face it misfits): the features alone carry the pose
                    pose = refine_pose(feat[0], feat[1], K, groups[:1], c.huber_px, prior=self._neck(frame.time_s))
                    have_lm, uv, ok = False, None, None
                    self._rejects += 1
                else:
                    pose = None  # the features disagree with the face dlib sees: start again from the landmarks
                    self._features.reset()
                    fresh = True
        if pose is None and have_lm:
            pose = self._landmark_pose(X[ok], uv[ok], K, fresh)
            if pose is not None and c.expressions:
                for _ in range(2):
                    self._fit_expression(cv2.Rodrigues(pose[0])[0], pose[1].ravel(), K, uv, ok)
                    X = self._X + self._E @ self._delta
                    pose = cv2.solvePnPRefineLM(X[ok], uv[ok], K, None, *pose)
        if pose is None:
            self._restart()
            nan.status = "no_face" if lm2 is None else "lost"
            return nan
        rvec, tvec = pose
        R, t = cv2.Rodrigues(rvec)[0], tvec.ravel().copy()
        rms = self._rms(X[ok], uv[ok], K, rvec, tvec) if have_lm else self._features.residual_px(K, rvec, tvec)
        timings["pnp"] = 1e3 * (time.perf_counter() - t0) - timings["detection"]
        jump = self._smooth_R is not None and relative_rotation_angle_deg(R, self._smooth_R) > c.max_jump_deg
        if t[2] <= 0 or rms > (self.max_rms_px if have_lm else c.ransac_px) or jump:
            self._restart()
            nan.status = "lost"
            return nan
        status = "tracked" if not fresh else ("init" if self._n_init == 0 else "redetected")
        self._n_init += int(fresh)
        self._prev, self._prev_time = (rvec, tvec), float(frame.time_s)
        self._coast = 0 if have_lm else self._coast + 1
        if have_lm:
            self._rejects = 0
        if fresh:
            self._features.reset()
        self._features.keep(gray)
        if have_lm:
            self._last_lm = np.asarray(lm2, np.float64)
            if len(self._features) < c.respawn_ratio * c.features:
                self._features.spawn(gray, K, R, t)
            self._maybe_keyframe(frame, lm2, R, rms)
        Rs, ts = self._smooth(R, t, frame.time_s)
        lm_all = self.fm.landmarks_68(self.vertices) @ Rs.T + ts
        lm_proj = lm_all[:, :2] / lm_all[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]
        return FrameResult(frame.index, frame.time_s, True, Rs, ts, landmarks_2d=lm_proj, timings_ms=timings,
                           status=status)


class CachedDetector:
    """A landmark detector whose detections are kept per frame index, so that a second backend run on
    the same frames (the contrast of ``analysis.video_pose_contrast``) sees the same landmarks."""

    def __init__(self, detector):
        self.detector = detector
        self._memo: dict = {}
        self.last_box = None

    def describe(self) -> str:
        return getattr(self.detector, "describe", lambda: type(self.detector).__name__)()

    def detect(self, frame):
        if frame.index not in self._memo:
            lm = self.detector.detect(frame)
            self._memo[frame.index] = (lm, getattr(self.detector, "last_box", None))
        lm, self.last_box = self._memo[frame.index]
        return None if lm is None else lm.copy()

    def landmarks_in_box(self, frame, box):
        return self.detector.landmarks_in_box(frame, box)


def make_rgb_tracker(kind: str, face_model, detector, shared_dir, cfg: RGBFitConfig | None = None,
                     max_rms_px: float = 8.0):
    """``(tracker, pose_method)`` of ``analysis.video_pose``: ``identity_fit`` -> :class:`IdentityFitTracker`
    (``rgb_identity_fit``), ``mean_face_pnp`` -> :class:`RGBPoseTracker` (``rgb_pnp``)."""
    if kind == "identity_fit":
        return IdentityFitTracker(face_model, detector, shared_dir, cfg, max_rms_px), "rgb_identity_fit"
    if kind == "mean_face_pnp":
        return RGBPoseTracker(face_model, detector, max_rms_px), "rgb_pnp"

    raise ConfigError("analysis.video_pose", f"must be one of {', '.join(VIDEO_POSE)}, got {kind!r}")


YAW_BINS_DEG = (-90, -60, -30, 0, 30, 60, 90)


def frame_offset(R, tracked, gt_R) -> np.ndarray:
    """The one fixed head-frame rotation ``O`` with ``R_est ~ R_gt O`` over a sequence: the chordal L2 mean
    of ``R_gt^T R_est`` over the frames tracked with truth (SVD projection onto SO(3)); the identity when
    there are none. It is the difference between the tracker's head frame (the fitted model's) and the
    truth's, which a per-sequence alignment removes (``pose_aligned_*`` of :func:`pose_detail_metrics`)."""
    R = np.asarray(R, np.float64).reshape(-1, 3, 3)
    gt_R = np.asarray(gt_R, np.float64).reshape(-1, 3, 3)
    ok = np.asarray(tracked, bool) & np.isfinite(R).all(axis=(1, 2)) & np.isfinite(gt_R).all(axis=(1, 2))
    if not ok.any():
        return np.eye(3)
    U, _, Vt = np.linalg.svd(np.einsum("nji,njk->ik", gt_R[ok], R[ok]))
    return U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt


def pose_detail_metrics(prefix: str, R, tracked, gt_R) -> dict:
    """Beyond §3.6.3's means: the p90 of the per-frame error, ACC10 over all frames (lost = miss), the
    frame-to-frame rotation error (geodesic angle between the estimated and the true rotation from one
    frame to the next, over consecutive tracked pairs: what the nod detector sees), the error and
    lost ratio per 30° bin of the true yaw in [-90, 90) (``pose_yaw_bin_<lo>_<hi>_*``, e.g. ``m30_000``),
    and the mean / p90 error after one fixed per-sequence rotation of the estimate (:func:`frame_offset`:
    the fitted head frame against the truth's; ``pose_frame_offset_deg`` its angle,
    ``pose_aligned_{mean,p90}_error_deg``), computed the same way for every backend (HeadFusion included)."""
    hm = HM.headpose_metrics(R, tracked, gt_R, [])
    err = HM.frame_mean_error_deg(HM.euler_errors_deg(np.where(tracked[:, None, None], R, np.nan), gt_R))
    has = np.isfinite(gt_R).all(axis=(1, 2))
    d = HM.frame_to_frame_error_deg(R, tracked, gt_R)
    d = d[np.isfinite(d)]
    f2f, f2f90 = (float(d.mean()), float(np.percentile(d, 90))) if len(d) else (float("nan"), float("nan"))
    out = {f"{prefix}pose_p90_error_deg": float(np.nanpercentile(err, 90)) if np.isfinite(err).any() else float("nan"),
           f"{prefix}pose_acc10_all_frames": hm["acc10_all_frames"], f"{prefix}pose_frame_to_frame_error_deg": f2f,
           f"{prefix}pose_frame_to_frame_p90_deg": f2f90,
           f"{prefix}pose_tracked_ratio": float(np.mean(tracked[has])) if has.any() else float("nan")}
    O = frame_offset(R, tracked, gt_R)
    Ra = np.asarray(R, np.float64) @ O.T
    err_a = HM.frame_mean_error_deg(HM.euler_errors_deg(np.where(tracked[:, None, None], Ra, np.nan), gt_R))
    fin = np.isfinite(err_a)
    out.update({f"{prefix}pose_frame_offset_deg": float(np.degrees(np.arccos(np.clip((np.trace(O) - 1) / 2, -1, 1)))),
                f"{prefix}pose_aligned_mean_error_deg": float(err_a[fin].mean()) if fin.any() else float("nan"),
                f"{prefix}pose_aligned_p90_error_deg": float(np.percentile(err_a[fin], 90)) if fin.any() else float("nan")})
    if prefix:
        out.update({f"{prefix}pose_mean_error_deg": hm["mean_error_deg"], f"{prefix}pose_yaw_error_deg": hm["yaw_error_deg"],
                    f"{prefix}pose_pitch_error_deg": hm["pitch_error_deg"],
                    f"{prefix}pose_roll_error_deg": hm["roll_error_deg"], f"{prefix}pose_acc10": hm["acc10"]})
    yaw = np.full(len(R), np.nan)
    yaw[has] = np.degrees(rotation_matrix_to_euler(gt_R[has]))[:, 0]
    for lo, hi in itertools.pairwise(YAW_BINS_DEG):
        sel = (yaw >= lo) & (yaw < hi)
        if not sel.any():
            continue
        name = f"{prefix}pose_yaw_bin_{'m' if lo < 0 else ''}{abs(lo):03d}_{'m' if hi < 0 else ''}{abs(hi):03d}"
        e = err[sel & tracked]
        e = e[np.isfinite(e)]
        out[f"{name}_error_deg"] = float(e.mean()) if len(e) else float("nan")
        out[f"{name}_lost_ratio"] = float(np.mean(~tracked[sel]))
        out[f"{name}_frames"] = int(sel.sum())
    return out


def run_contrast(a, tracker, seq, m: int, gt_R, shared: str) -> dict:
    """The other RGB backend (``a``: the analysis config) on the first ``m`` frames of ``seq`` with the
    same (cached) detections as ``tracker``: the side-by-side errors of ``analysis.video_pose_contrast``
    (``contrast_<backend>/pose_*``); never raises (a failure is ``contrast_error``)."""
    other = next(k for k in VIDEO_POSE if k != a.video_pose)
    try:
        part = RGBDSequence(name=seq.name, frames=_FirstFrames(seq.frames, m), fps=seq.fps)
        contrast, method = make_rgb_tracker(other, tracker.fm, tracker.detector, shared, a.rgb_fit, a.rgb_max_rms_px)
        r = contrast.run(part)
    except Exception as e:  # noqa: BLE001 — the contrast must not lose the run's own results
        logging.getLogger(__name__).error("RGB pose contrast %s not run: %s", other, e)
        return {"contrast_error": str(e)}
    out = pose_detail_metrics(f"contrast_{other}/", r.R, r.tracked, gt_R[:m])
    out[f"contrast_{other}/pose_method"] = method
    return out


class _FirstFrames:
    def __init__(self, frames, n):
        self.frames, self.n = frames, n

    def __len__(self):
        return self.n

    def __getitem__(self, i):
        if not 0 <= i < self.n:
            raise IndexError(i)
        return self.frames[i]
