"""The eye geometry shared by the compositor of the embedded conversation and the analysis's crops
(nodgaze.analysis.eyemodel): a rendered eye composited into a frame lands in the analysis's normalised
36x60 crop exactly where the renderer puts it in its own crop of the same eye (landmarks to 0.3 px)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from nodgaze.eyes.eyeball import optical_axis_pitchyaw
from nodgaze.geometry import euler_to_rotation_matrix, pitchyaw_to_vector


def test_eye_in_head_direction_matches_the_renderer_convention():
    from nodgaze.eyes.head import eye_in_head_to_head_vector, head_vector_to_eye_in_head

    rng = np.random.default_rng(0)
    for _ in range(20):
        R = euler_to_rotation_matrix(*rng.uniform(-0.6, 0.6, 3))
        py = rng.uniform(-0.5, 0.5, 2)
        g = R @ eye_in_head_to_head_vector(py)
        assert np.allclose(g, pitchyaw_to_vector(optical_axis_pitchyaw(R, py)), atol=1e-9)
        assert np.allclose(head_vector_to_eye_in_head(R.T @ g), py, atol=1e-9)


@pytest.fixture(scope="module")
def compositor(shared_dir):
    from nodgaze.synth.rgbd.conversation import _EyeCompositor
    from nodgaze.headpose.facemodel import load_face_model

    fm = load_face_model(shared_dir, n_laplacian=0, with_expressions=False)
    lm = fm.landmarks_68(fm.mean)
    return _EyeCompositor(str(shared_dir), 0, lm), lm


@pytest.mark.parametrize("k", [0, 1])  # the right (mirrored) and the left eye
def test_a_composited_eye_lands_in_the_analysis_crop_where_the_renderer_puts_it(shared_dir, compositor, k):
    from nodgaze.analysis.eyemodel import normalized_crop
    from nodgaze.eyes.head import EYES, eye_corners_head
    from nodgaze.synth.eyeimages.placement import eyeball_centres_head
    from nodgaze.data.normalize import normalize_eye
    from nodgaze.eyes.crop import eye_crop_box
    from nodgaze.synth.eyeimages.render import EyeRenderer

    comp, lm = compositor
    K = np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])
    R = euler_to_rotation_matrix(np.radians(15), np.radians(-8), np.radians(4))
    t = np.array([20.0, -10.0, 560.0])
    gaze = np.radians([-10.0, 20.0])
    rgb = np.full((480, 640, 3), 128, np.uint8)
    assert comp.composite(rgb, K, R, t, k, gaze)
    last = comp.last
    mirrored = EYES[k][3]
    out = last["render"]
    pts = np.vstack([out.landmarks_2d[:16], out.iris_center_2d[None]])
    if mirrored:
        pts = np.c_[out.image.shape[1] - pts[:, 0], pts[:, 1]]
    h = np.c_[pts, np.ones(len(pts))] @ last["H"].T
    real = h[:, :2] / h[:, 2:3]
    centre = eyeball_centres_head(lm, str(shared_dir))[k] @ R.T + t
    corners = eye_corners_head(lm)[k] @ R.T + t
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    nc = normalized_crop(gray, K, R, centre, corners, mirrored)
    ne = normalize_eye(gray, K, centre, R, out_hw=(120, 200), focal_norm=500.0, distance_norm=200.0)

    def to_norm(p):
        q = np.c_[p, np.ones(len(p))] @ ne.warp.T
        q = q[:, :2] / q[:, 2:3] + 0.5  # OpenCV's pixel centres -> the crop's pixel-corner coordinates
        return np.c_[200 - q[:, 0], q[:, 1]] if mirrored else q

    uv = corners[:, :2] / corners[:, 2:3] * 525.0 + [319.5, 239.5]
    box = eye_crop_box(to_norm(uv), (36, 60), 0.5, corners=(0, 1))
    in_crop = (to_norm(real) - box[:2]) * [60 / box[2], 36 / box[3]]
    g = gaze.copy()
    if mirrored:
        g[1] = -g[1]
    direct = EyeRenderer(assets=comp.renderer.assets).render(comp.params(g, nc.head))
    ref = np.vstack([direct.landmarks_2d[:16], direct.iris_center_2d[None]])
    assert np.abs(in_crop - ref).max() < 0.3, np.abs(in_crop - ref).max()
    # the crop shows that eye: its pixels follow the direct render's (grey background aside)
    ref_img = cv2.cvtColor(np.clip(np.rint(direct.image * 255), 0, 255).astype(np.uint8), cv2.COLOR_RGB2GRAY)
    iris = np.rint(ref[16]).astype(int)
    assert nc.crop.shape == (36, 60)
    assert np.corrcoef(nc.crop[8:28, 15:45].ravel(), ref_img[8:28, 15:45].ravel())[0, 1] > 0.6
    assert nc.crop[iris[1] - 1:iris[1] + 2, iris[0] - 1:iris[0] + 2].mean() < nc.crop[8:28, 15:45].mean()


def test_both_eyes_land_in_their_crops_at_the_same_subpixel_offset(shared_dir, compositor):
    """The pixels, not only the landmark arithmetic: the analysis crop of a composited eye against the
    renderer's own crop of the same eye (phase correlation, in crop pixels), for both eyes over a few poses.
    Three pixel conventions meet here (the renderer's and the crop function's pixel ``i`` spans
    ``[i, i + 1)``, OpenCV's warps put its centre at ``i``); mixed up, the right (mirrored) eye sat
    +0.40 px and the left one -0.13 px off (x, mean of these poses) -- a 0.5 px difference that the gaze
    model, unable to tell the eyes apart, split into an opposite per-eye yaw bias (docs/analysis.md). What
    may remain is an offset common to both eyes (measured +0.15-0.18 px in x, +0.07-0.11 in y), which a model trained on
    composites learns."""
    from nodgaze.analysis.eyemodel import normalized_crop
    from nodgaze.eyes.head import EYES, eye_corners_head
    from nodgaze.synth.eyeimages.placement import eyeball_centres_head
    from nodgaze.synth.eyeimages.render import EyeRenderer

    comp, lm = compositor
    K = np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])
    direct_renderer = EyeRenderer(assets=comp.renderer.assets)
    window = cv2.createHanningWindow((60, 36), cv2.CV_32F)
    shifts = {0: [], 1: []}
    for pose, gaze in [((15, -8, 4), (-10, 20)), ((0, 0, 0), (0, 0)), ((-10, 5, -3), (5, -15)), ((5, 10, 0), (-5, 10)),
                       ((-20, -5, 6), (8, 25)), ((10, 0, -6), (-12, -20))]:
        R = euler_to_rotation_matrix(*np.radians(pose))
        t = np.array([20.0, -10.0, 560.0])
        for k, (_, _, _, mirrored) in enumerate(EYES):
            rgb = np.full((480, 640, 3), 128, np.uint8)
            assert comp.composite(rgb, K, R, t, k, np.radians(gaze))
            centre = eyeball_centres_head(lm, str(shared_dir))[k] @ R.T + t
            nc = normalized_crop(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), K, R, centre,
                                 eye_corners_head(lm)[k] @ R.T + t, mirrored)
            g = np.radians(gaze)
            if mirrored:
                g[1] = -g[1]
            ref = direct_renderer.render(comp.params(g, nc.head)).image
            ref = cv2.cvtColor(np.clip(np.rint(ref * 255), 0, 255).astype(np.uint8), cv2.COLOR_RGB2GRAY)
            ref = cv2.GaussianBlur(ref.astype(np.float32), (0, 0), 0.8)  # the composite's resampling blur
            (sx, sy), response = cv2.phaseCorrelate(ref, nc.crop.astype(np.float32), window)
            assert response > 0.5
            shifts[k].append((sx, sy))
    right, left = np.mean(shifts[0], axis=0), np.mean(shifts[1], axis=0)
    assert abs(right[0] - left[0]) < 0.2, (right, left)
    assert abs(right[1] - left[1]) < 0.2, (right, left)
    assert np.abs(np.r_[right, left]).max() < 0.4, (right, left)


def test_eye_corners_calibrated_from_detections_are_the_persons_not_the_models(shared_dir):
    """A head outside the 3DMM's span: its eye corners sit mm away from the fitted model's (measured on the
    embedded conversation's out-of-model head: 1-5 mm, docs/analysis.md). Noisy 2D detections of the
    person's corners over tracked frames, lifted at the model's corner depth into the head frame, give the
    person's corners back; a detector failure is ignored."""
    from nodgaze.analysis.eyemodel import EyeCornerCalibration
    from nodgaze.eyes.head import CORNER_IBUG
    from nodgaze.headpose.facemodel import load_face_model

    fm = load_face_model(shared_dir, n_laplacian=0, with_expressions=False)
    model = fm.landmarks_68(fm.mean)
    person = model.copy()
    idx = list(CORNER_IBUG)
    offset = np.array([[-1.0, -3.4, 0.0], [-1.9, 2.5, 0.0], [-3.0, -1.7, 0.0], [-3.4, -4.5, 0.0]])
    person[idx] += offset
    K = np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])
    rng = np.random.default_rng(0)
    cal = EyeCornerCalibration()
    for _ in range(40):
        R = euler_to_rotation_matrix(*np.radians(rng.uniform([-20, -15, -5], [20, 15, 5])))
        t = np.array([0.0, 20.0, 550.0]) + rng.normal(0, 10, 3)
        x = (person @ R.T + t) @ K.T
        det = x[:, :2] / x[:, 2:3] + rng.normal(0.0, 2.0, (68, 2))
        assert cal.add(det, K, R, t, model)
    far = det.copy()
    far[idx] += 40.0  # ~40 mm at 550 mm: a detector failure
    assert not cal.add(far, K, R, t, model) and cal.rejected == 1
    got = cal.landmarks(model)
    err = np.linalg.norm(got[idx] - person[idx], axis=1)
    assert err.max() < 1.2, err  # measured 0.5-0.9 mm (2 px noise = 2 mm at 550 mm); the model is 3.2-5.6 mm off
    assert np.linalg.norm(model[idx] - person[idx], axis=1).min() > 3.0
    # every other landmark is the model's
    others = np.setdiff1d(np.arange(68), idx)
    assert np.array_equal(got[others], model[others], equal_nan=True)
    assert np.array_equal(EyeCornerCalibration().landmarks(model), model, equal_nan=True)
    # how settled the median is (analysis.eye_corner_stop_se_px): with 2 px of detection noise the standard
    # error of the median over n detections is ~1.2533 * 2 * sqrt(2) / sqrt(n) px (two image axes; the lift
    # keeps the depth), so it falls as 1/sqrt(n); fewer than 3 samples: inf
    se10, se40 = cal.median_se_px(K, R, t, 10), cal.median_se_px(K, R, t)
    assert EyeCornerCalibration().median_se_px(K, R, t) == float("inf") and cal.median_se_px(K, R, t, 2) == float("inf")
    # expected 1.2533 * 2.83 / sqrt(n): 0.56 px at 40, 1.12 at 10 (a ratio of 2); measured 0.65 and 1.67
    assert 0.45 < se40 < 0.9 and 1.4 < se10 / se40 < 3.0, (se10, se40)
