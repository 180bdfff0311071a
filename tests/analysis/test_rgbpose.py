"""The identity-fitting RGB-only pose (nodgaze.analysis.rgbpose.IdentityFitTracker): expression step,
smoothing, failure detection and re-initialisation, on landmarks projected from a known SFM face (no
rendering: the numbers below are the method's own, not the landmark detector's)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.geometry import FRONTAL_R, euler_to_rotation_matrix, relative_rotation_angle_deg
from nodgaze.headpose.types import RGBDFrame, RGBDSequence

K = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def fm(shared_dir):
    from nodgaze.headpose.facemodel import load_face_model

    return load_face_model(shared_dir, n_laplacian=0, with_expressions=True)


def _project(X):
    return X[:, :2] / X[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]


class _Given:
    """A detector returning prepared landmarks per frame index (None = no face)."""

    def __init__(self, lms):
        self.lms, self.last_box = lms, None

    def detect(self, frame):
        return self.lms[frame.index]


def _frames(n):
    return [RGBDFrame(index=i, time_s=i / 30.0, rgb=np.zeros((480, 640, 3), np.uint8),
                      depth=np.zeros((480, 640), np.float32), K=K) for i in range(n)]


def _pose(yaw_deg, pitch_deg=0.0):
    return euler_to_rotation_matrix(np.radians(yaw_deg), np.radians(pitch_deg), 0.0), np.array([0.0, 0.0, 600.0])


def test_expression_step_recovers_a_known_expression(fm, shared_dir):
    from nodgaze.analysis.rgbpose import IdentityFitTracker, RGBFitConfig

    tr = IdentityFitTracker(fm, _Given({}), shared_dir, RGBFitConfig(expressions=True, lambda_expression=1.0))
    delta = np.array([0.0, 0.0, 0.0, 0.6, 0.0, 0.5])  # happiness + surprise (talking, smiling)
    R, t = _pose(10.0, 5.0)
    lm68 = fm.landmarks_68(fm.shape(delta=delta)) @ R.T + t
    uv = _project(lm68)[tr.ibug]
    ok = np.isfinite(uv).all(1)
    for _ in range(3):
        tr._fit_expression(R, t, K, uv, ok)
    assert np.abs(tr._delta - delta).max() < 0.05, tr._delta  # the trivial 0 is off by 0.6


def _smoothed_nod_ratio(fm, shared_dir, cfg) -> float:
    """Peak-to-peak of a clean 10° two-cycle nod at 3.2 Hz (30 fps) after the one-euro smoothing, over the true one."""
    from nodgaze.analysis.rgbpose import IdentityFitTracker
    from nodgaze.geometry import rotation_matrix_to_euler

    tr = IdentityFitTracker(fm, _Given({}), shared_dir, cfg)
    f = np.arange(60)
    pitch = np.where((f >= 20) & (f <= 39), -5.0 * (1 - np.cos(2 * np.pi * 2 * (f - 20) / 19)), 0.0)
    out = [np.degrees(rotation_matrix_to_euler(tr._smooth(_pose(0.0, p)[0], np.zeros(3), i / 30.0)[0]))[1]
           for i, p in enumerate(pitch)]
    return float(np.ptp(out) / np.ptp(pitch))


def test_smoothing_cuts_jitter_passes_a_nod_and_follows_a_turn(fm, shared_dir):
    """The one-euro cutoff at rest is the top of the nod band (4 Hz): white 1° jitter is cut by a third,
    a 3-Hz nod passes (better than with the 1-Hz cutoff of before), a fast turn is followed."""
    from nodgaze.analysis.rgbpose import IdentityFitTracker, RGBFitConfig

    tr = IdentityFitTracker(fm, _Given({}), shared_dir)
    rng = np.random.default_rng(0)
    raw, out = [], []
    for i in range(90):
        R, t = _pose(rng.normal(0, 1.0), rng.normal(0, 1.0))  # 1° landmark-like jitter about frontal
        Rs, _ = tr._smooth(R, t, i / 30.0)
        raw.append(relative_rotation_angle_deg(R, FRONTAL_R))
        out.append(relative_rotation_angle_deg(Rs, FRONTAL_R))
    # measured: 0.65 of the raw jitter (0.49 with the 1-Hz cutoff, which took a nod down with the jitter)
    assert np.mean(out[30:]) < 0.75 * np.mean(raw[30:]), (np.mean(out[30:]), np.mean(raw[30:]))
    # measured: the nod at 0.90 of its size, 0.86 with the 1-Hz cutoff
    now, before = _smoothed_nod_ratio(fm, shared_dir, RGBFitConfig()), \
        _smoothed_nod_ratio(fm, shared_dir, RGBFitConfig(min_cutoff_hz=1.0))
    assert now > 0.88 and now > before + 0.02, (now, before)
    # a 30° turn within 5 frames: the smoothed pose catches up within 5 more frames (no long lag)
    for i in range(90, 105):
        R, t = _pose(30.0 * min(1.0, (i - 89) / 5.0))
        Rs, _ = tr._smooth(R, t, i / 30.0)
    assert relative_rotation_angle_deg(Rs, R) < 2.0


def test_failure_is_detected_and_the_track_reinitialised(fm, shared_dir):
    from nodgaze.analysis.rgbpose import IdentityFitTracker, RGBFitConfig

    n = 12
    X = fm.landmarks_68(fm.mean)
    lms, truth = {}, []
    for i in range(n):
        R, t = _pose(2.0 * i)
        truth.append(R)
        lms[i] = _project(X @ R.T + t)
    lms[5] = lms[5] + np.random.default_rng(1).normal(0, 40.0, lms[5].shape)  # a gross detection failure
    lms[6] = None  # no face
    tr = IdentityFitTracker(fm, _Given(lms), shared_dir, RGBFitConfig(features=0))
    res = tr.run(RGBDSequence("s", _frames(n)))
    st = res.status
    assert st[0] == "init" and st[5] == "lost" and st[6] == "no_face" and st[7] == "redetected", st
    assert all(s == "tracked" for s in st[8:]), st
    err = [relative_rotation_angle_deg(res.R[i], truth[i]) for i in range(n) if res.tracked[i]]
    # exact landmarks: what remains is the one-euro lag in a steady 60°/s turn (~1.5 frames: 3.0° measured)
    assert max(err) < 3.5, err
    assert np.median(err) < 3.5 and err[0] < 1e-6


def test_bad_rgb_settings_name_the_key():
    from nodgaze.analysis.config import analysis_config
    from nodgaze.core.errors import ConfigError

    for bad, key in (({"video_pose": "pnp"}, "analysis.video_pose"), ({"rgb_fit": {"n_shape": 60}}, "analysis.rgb_fit.n_shape"),
                     ({"rgb_fit": {"beta": float("nan")}}, "analysis.rgb_fit.beta"),
                     ({"rgb_fit": {"min_cutoff_hz": 0}}, "analysis.rgb_fit.min_cutoff_hz"),
                     ({"rgb_fit": {"min_inliers": 3}}, "analysis.rgb_fit.min_inliers"),
                     ({"rgb_fit": {"box_blend": 0.0}}, "analysis.rgb_fit.box_blend"),
                     ({"rgb_fit": {"feature_quality": 0.0}}, "analysis.rgb_fit.feature_quality"),
                     ({"rgb_fit": {"contour_landmarks": "jaw"}}, "analysis.rgb_fit.contour_landmarks"),
                     ({"rgb_fit": {"klt_window_px": 2}}, "analysis.rgb_fit.klt_window_px"),
                     ({"rgb_fit": {"neck_speed_mm_s": -1.0}}, "analysis.rgb_fit.neck_speed_mm_s"),
                     ({"rgb_fit": {"chin_jaw_gain": -1.0}}, "analysis.rgb_fit.chin_jaw_gain"),
                     ({"rgb_fit": {"max_landmark_rejects": 0.5}}, "analysis.rgb_fit.max_landmark_rejects")):
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            analysis_config(bad)
    assert analysis_config({}).video_pose == "identity_fit"


def _textured_frames(fm, poses, seed=0):
    """The SFM mean face with a random per-vertex albedo (skin-like texture) rendered at ``poses``."""
    from nodgaze.headpose.depth import render_mesh

    rng = np.random.default_rng(seed)
    col = np.clip(0.55 + 0.25 * rng.standard_normal((fm.n_vertices, 1)) * [1.0, 0.8, 0.7], 0, 1)
    frames = []
    for i, (R, t) in enumerate(poses):
        _, rgb = render_mesh(fm.mean @ R.T + t, fm.triangles, K, 640, 480, vertex_colors=col)
        frames.append(RGBDFrame(index=i, time_s=i / 30.0, rgb=rgb, depth=np.zeros((480, 640), np.float32), K=K))
    return frames


def test_model_features_carry_the_pose_where_the_detector_finds_no_face(fm, shared_dir):
    """Features on the face texture, back-projected onto the mesh and tracked by LK, keep the pose through
    frames without landmarks (a hand over the face, a turn dlib misses); the landmarks-only backend loses
    them. Landmarks: exact + 2 px noise (dlib-like jitter)."""
    from nodgaze.analysis.rgbpose import IdentityFitTracker, RGBFitConfig

    n = 16
    poses = [_pose(1.5 * i, 0.5 * i) for i in range(n)]
    X = fm.landmarks_68(fm.mean)
    rng = np.random.default_rng(2)
    lms = {i: _project(X @ R.T + t) + rng.normal(0, 2.0, (68, 2)) for i, (R, t) in enumerate(poses)}
    for i in range(8, 13):
        lms[i] = None
    frames = _textured_frames(fm, poses)
    errs = {}
    for name, cfg in (("features", RGBFitConfig(min_cutoff_hz=1000.0, beta=0.0)),
                      ("landmarks", RGBFitConfig(features=0, min_cutoff_hz=1000.0, beta=0.0))):
        tr = IdentityFitTracker(fm, _Given(lms), shared_dir, cfg)
        res = tr.run(RGBDSequence("s", frames))
        errs[name] = (res.tracked.copy(), [relative_rotation_angle_deg(res.R[i], poses[i][0]) if res.tracked[i]
                                           else np.nan for i in range(n)])
    tracked, err = errs["features"]
    lm_tracked, lm_err = errs["landmarks"]
    assert tracked.all(), tracked
    assert not lm_tracked[8:13].any()  # the landmarks-only backend loses them
    # measured: 1.07-1.24° in the gap (the init's 0.7° from noisy landmarks, drifting ~0.05° a frame);
    # the landmarks-only mean over its tracked frames 2.1°
    assert np.nanmax(err[8:13]) < 2.0, err
    assert np.nanmean(err) < 0.75 * np.nanmean(lm_err), (np.nanmean(err), np.nanmean(lm_err))
    # frame to frame (what the nod detector reads): the features follow the motion, the landmarks jitter
    f2f = [abs(err[i + 1] - err[i]) for i in range(n - 1) if tracked[i] and tracked[i + 1]]
    lm_f2f = [abs(lm_err[i + 1] - lm_err[i]) for i in range(n - 1) if lm_tracked[i] and lm_tracked[i + 1]]
    assert np.mean(f2f) < 0.3 * np.mean(lm_f2f), (np.mean(f2f), np.mean(lm_f2f))


def test_talking_does_not_turn_the_head_with_rigid_landmarks(fm, shared_dir):
    """A still head that talks (the mouth's landmarks move by the surprise blendshape's mouth opening, the
    upper face stays, as with a jaw): the pose from the rigid landmarks (brows, eyes, nose) stays still;
    with the mouth's landmarks in the PnP it moves."""
    from nodgaze.analysis.rgbpose import IdentityFitTracker, RGBFitConfig

    n = 20
    R, t = _pose(15.0, 5.0)
    X0 = fm.landmarks_68(fm.mean)
    open_mouth = fm.landmarks_68(fm.shape(delta=np.eye(6)[5])) - X0
    open_mouth[:48] = 0.0
    lms = {i: _project((X0 + (0.5 + 0.5 * np.sin(2 * np.pi * i / 8.0)) * open_mouth) @ R.T + t)  # ~4 Hz at 30 fps
           for i in range(n)}
    err = {}
    for rigid in (True, False):
        # the lips open here with the chin still (no jaw): the chin's jaw correction, which reads the jaw from
        # the lips' gap, is off (test_the_chin_moved_back_by_the_lips_gap_keeps_the_jaw_out_of_the_pose)
        cfg = RGBFitConfig(features=0, rigid_landmarks=rigid, keyframes=1, min_cutoff_hz=1000.0, beta=0.0,
                           chin_jaw_gain=0.0)
        res = IdentityFitTracker(fm, _Given(lms), shared_dir, cfg).run(RGBDSequence("s", _frames(n)))
        assert res.tracked.all()
        err[rigid] = np.array([relative_rotation_angle_deg(res.R[i], R) for i in range(n)])
    # measured: at most 0.24° with the rigid landmarks (the eos identity of frame 0), 6.3° with the mouth's
    assert err[True].max() < 0.5 and err[True].max() < 0.2 * err[False].max(), (err[True].max(), err[False].max())


def test_identity_fit_beats_the_mean_face_on_video_of_the_photo_textured_scanned_head(fm, shared_dir, tmp_path):
    """The scanned BIWI head, textured with that person's photo (nodgaze.synth.rgbd.identity), turning right
    and left past 35° at 855 mm (frames 18-62 of the 150-frame ``speech`` script), written to an mp4 as
    ``analyze.py`` reads it; both RGB backends on the same dlib detections. The full-length comparison with
    HeadFusion on the same frames is benchmarks/bench_rgbpose.py."""
    from dataclasses import replace

    from nodgaze.analysis.inputs import open_input, video_from_rgbd_folder
    from nodgaze.analysis.rgbpose import CachedDetector, make_rgb_tracker, pose_detail_metrics
    from nodgaze.headpose.init import DlibLandmarkDetector
    from nodgaze.synth.rgbd.generator import RGBDSynthConfig, generate_sequence, make_trajectory

    lo, n = 18, 45
    cfg = RGBDSynthConfig(frames=n)
    full = make_trajectory("speech", 150, cfg.fps, np.random.default_rng(7), 6, cfg.distance_mm)
    part = replace(full, **{k: getattr(full, k)[lo:lo + n] for k in ("R", "t", "jaw", "expression", "hand",
                                                                        "body_yaw")}, segments=[])
    folder = generate_sequence(tmp_path / "seq", "speech@biwi01", cfg, shared_dir, seq_seed=3, trajectory=part)
    rec = open_input(video_from_rgbd_folder(folder, tmp_path / "scan.mp4"))
    det = CachedDetector(DlibLandmarkDetector(upsample=1))
    m = {}
    for kind in ("identity_fit", "mean_face_pnp"):
        tracker, _ = make_rgb_tracker(kind, fm, det, shared_dir)
        r = tracker.run(rec.sequence)
        m.update(pose_detail_metrics(f"{kind}/", r.R, r.tracked, rec.sequence.gt_R))
    f2f, f2f_pnp = m["identity_fit/pose_frame_to_frame_error_deg"], m["mean_face_pnp/pose_frame_to_frame_error_deg"]
    assert m["identity_fit/pose_tracked_ratio"] >= max(0.9, m["mean_face_pnp/pose_tracked_ratio"]), m
    assert f2f < 0.6 * f2f_pnp, (f2f, f2f_pnp)
    assert m["identity_fit/pose_p90_error_deg"] < m["mean_face_pnp/pose_p90_error_deg"], m
    # measured: mean 2.30 vs 3.50°, frame to frame 0.89 vs 3.48°, p90 2.89 vs 8.86°, both 100% tracked
    assert m["identity_fit/pose_mean_error_deg"] < 0.85 * m["mean_face_pnp/pose_mean_error_deg"], m


def _talking_nod(fm, n=40, fps=30.0):
    """Exact projected landmarks of a head that nods (10° peak to peak, two cycles over frames 8-27, ~3 Hz)
    while it talks (the jaw opens at 4.2 Hz: the SFM surprise blendshape's displacement of the chin and mouth,
    ~8 mm at the chin; brows, eyes and nose rigid). Returns ``(landmarks per frame, true R per frame, pitch,
    (a, b))``."""
    f = np.arange(n)
    pitch = np.zeros(n)
    a, b = 8, 27
    pitch[a:b + 1] = -10.0 * 0.5 * (1 - np.cos(2 * np.pi * 2 * (f[a:b + 1] - a) / (b - a)))
    X0 = fm.landmarks_68(fm.mean)
    jaw = fm.landmarks_68(fm.shape(delta=np.eye(6)[5])) - X0
    jaw[17:48] = 0.0  # the jaw and the mouth move, the brows, eyes and nose do not
    syl = np.clip(np.sin(2 * np.pi * 4.2 * f / fps), 0, None) ** 1.5
    lms, truth = {}, []
    for i in range(n):
        R, t = _pose(5.0, pitch[i])
        truth.append(R)
        lms[i] = _project((X0 + 0.35 * syl[i] * jaw) @ R.T + t)
    return lms, truth, pitch, (a, b)


def _nod_ratio_and_f2f(fm, shared_dir, lms, truth, pitch, ab, fps=30.0, **kw):
    """Landmarks only, no smoothing, one keyframe: (estimated / true nod peak to peak, mean frame-to-frame
    error in degrees)."""
    from nodgaze.analysis.rgbpose import IdentityFitTracker, RGBFitConfig
    from nodgaze.geometry import rotation_matrix_to_euler

    n, (a, b) = len(truth), ab
    cfg = RGBFitConfig(features=0, keyframes=1, min_cutoff_hz=1000.0, beta=0.0, **kw)
    res = IdentityFitTracker(fm, _Given(lms), shared_dir, cfg).run(RGBDSequence("s", _frames(n), fps=fps))
    assert res.tracked.all(), res.status
    est = np.degrees(rotation_matrix_to_euler(res.R))[:, 1]
    f2f = [relative_rotation_angle_deg(res.R[i].T @ res.R[i + 1], truth[i].T @ truth[i + 1]) for i in range(n - 1)]
    return np.ptp(est[a:b + 1]) / np.ptp(pitch), float(np.mean(f2f))


def test_the_chin_left_out_of_the_pose_keeps_a_talking_nod_at_its_size(fm, shared_dir):
    """A talking nod (:func:`_talking_nod`): with the chin (iBUG 9) as a fixed vertex of the per-frame pose
    (``contour_landmarks="fixed"``, the default: at the profiles it is the only lower-face point,
    docs/analysis.md) and taken as seen (``chin_jaw_gain=0``) the jaw's motion becomes rotation; with ``"off"``
    the nod comes out at its size. Exact projected landmarks, no features, no smoothing: the numbers are the
    pose's own."""
    nod = _talking_nod(fm)
    got = {mode: _nod_ratio_and_f2f(fm, shared_dir, *nod, contour_landmarks=mode, chin_jaw_gain=0.0)
           for mode in ("off", "fixed")}
    # measured: amplitude ratio 1.03 / frame to frame 0.04° without the chin, 1.15 / 0.66° with it
    assert abs(got["off"][0] - 1.0) < 0.06 and abs(got["off"][0] - 1.0) < 0.5 * abs(got["fixed"][0] - 1.0), got
    assert got["off"][1] < 0.2 * got["fixed"][1] and got["fixed"][1] > 0.2, got


def test_the_chin_moved_back_by_the_lips_gap_keeps_the_jaw_out_of_the_pose(fm, shared_dir):
    """The same talking nod with the chin kept in the pose but moved back up by the inner lips' gap
    (``chin_jaw_gain``, default 1): where a closed mouth's chin would be. The SFM's surprise blendshape moves
    the chin 0.81 x the gap (the rendered jaw of the benchmark's talking head moves it more), so gain 1
    over-corrects here; the jaw's pull on the pitch must still fall clearly below that of the chin as seen
    (gain 0, the tracker before: the trivial contrast)."""
    nod = _talking_nod(fm)
    got = {g: _nod_ratio_and_f2f(fm, shared_dir, *nod, chin_jaw_gain=g) for g in (0.0, 1.0)}
    # measured: frame to frame 0.66° as seen (gain 0), 0.36° at gain 1 (0.10 / 0.15° at 0.6 / 0.81: this
    # blendshape's chin moves less per gap than the rendered jaw, where 1 was best; docs/analysis.md); the nod's
    # amplitude ratio 1.15 / 1.13 (not what the correction is for)
    assert got[1.0][1] < 0.65 * got[0.0][1] and got[0.0][1] > 0.3, got


def test_the_neck_prior_cuts_the_rotation_jitter_of_a_small_face(fm, shared_dir):
    """A textured face at 900 mm (~95 px) nodding twice (10°, ~3 Hz) about a pivot behind and below it while
    turned 20°, landmarks exact + 1.5 px noise, no smoothing: without depth, pitch and yaw trade against the
    translation that mimics them, so the features' and landmarks' noise becomes rotation jitter. With the
    head-on-neck prior (``rgb_fit.neck_speed_mm_s``, the default) the rotation brings its translation with it and
    the frame-to-frame error falls; ``neck_speed_mm_s=0`` is the tracker before the prior. The face turns about
    (0, -95, -95) mm, not the prior's default pivot: the prior must not need the true one."""
    from nodgaze.analysis.rgbpose import IdentityFitTracker, RGBFitConfig
    from nodgaze.geometry import rotation_matrix_to_euler

    n, a, b = 30, 5, 24
    f = np.arange(n)
    pitch = np.zeros(n)
    pitch[a:b + 1] = -10.0 * 0.5 * (1 - np.cos(2 * np.pi * 2 * (f[a:b + 1] - a) / (b - a)))
    pivot = np.array([0.0, -95.0, -95.0])
    poses = []
    for i in range(n):
        R = euler_to_rotation_matrix(np.radians(20.0), np.radians(pitch[i]), 0.0)
        poses.append((R, np.array([0.0, 40.0, 900.0]) - R @ pivot))
    frames = _textured_frames(fm, poses)
    X = fm.landmarks_68(fm.mean)
    rng = np.random.default_rng(0)
    lms = {i: _project(X @ R.T + t) + rng.normal(0, 1.5, (68, 2)) for i, (R, t) in enumerate(poses)}
    got = {}
    for name, speed in (("before", 0.0), ("neck", RGBFitConfig().neck_speed_mm_s)):
        cfg = RGBFitConfig(neck_speed_mm_s=speed, min_cutoff_hz=1000.0, beta=0.0)
        res = IdentityFitTracker(fm, _Given(lms), shared_dir, cfg).run(RGBDSequence("s", frames))
        assert res.tracked.all(), res.status
        f2f = np.mean([relative_rotation_angle_deg(res.R[i].T @ res.R[i + 1], poses[i][0].T @ poses[i + 1][0])
                       for i in range(n - 1)])
        est = np.degrees(rotation_matrix_to_euler(res.R))[:, 1]
        x, y = pitch[a:b + 1] - pitch[a], est[a:b + 1] - est[a]
        got[name] = (float(f2f), float(np.sum(x * y) / np.sum(x * x)))
    assert speed > 0
    # measured: frame to frame 0.37° before, 0.29° with the prior at 30 mm/s and the default pivot (the Oculus
    # neck model's, 58.7 mm from this test's (0, -95, -95); 0.29° too with the pivot at the test's own, 0.24° at
    # 15 mm/s); nod gain 0.88 / 0.88
    assert got["neck"][0] < 0.85 * got["before"][0], got
    assert got["neck"][1] > got["before"][1] - 0.03, got


def test_the_features_outvote_landmarks_that_misfit_the_face(fm, shared_dir):
    """dlib sometimes fits a plausible face shape at the wrong pose (a tilted face: 23° off in one frame on
    speech@biwi01 seed 2). Three frames of such landmarks (those of the head turned 25° further) in a textured
    turn: the tracker before (``max_landmark_rejects=0``) restarts from them and reports their pose; with the
    default the features, which disagree with them, carry the pose through."""
    from nodgaze.analysis.rgbpose import IdentityFitTracker, RGBFitConfig

    n = 16
    poses = [_pose(1.5 * i, 0.5 * i) for i in range(n)]
    X = fm.landmarks_68(fm.mean)
    rng = np.random.default_rng(3)
    lms = {i: _project(X @ R.T + t) + rng.normal(0, 1.0, (68, 2)) for i, (R, t) in enumerate(poses)}
    for i in range(7, 10):
        R, t = _pose(1.5 * i + 25.0, 0.5 * i)
        lms[i] = _project(X @ R.T + t)
    frames = _textured_frames(fm, poses)
    worst = {}
    for name, rejects in (("before", 0), ("default", RGBFitConfig().max_landmark_rejects)):
        cfg = RGBFitConfig(max_landmark_rejects=rejects, min_cutoff_hz=1000.0, beta=0.0)
        res = IdentityFitTracker(fm, _Given(lms), shared_dir, cfg).run(RGBDSequence("s", frames))
        err = [relative_rotation_angle_deg(res.R[i], poses[i][0]) if res.tracked[i] else np.nan for i in range(n)]
        worst[name] = float(np.nanmax(err[7:10]))
        if name == "default":
            assert res.tracked.all(), res.status
    # measured: 24.5° before (the misfit's pose reported), 1.39° with the default
    assert worst["before"] > 15.0 and worst["default"] < 3.0, worst
