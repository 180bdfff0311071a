"""The binocular gaze ray (nodgaze.analysis.binocular) and the analysis-like eye crops
(nodgaze.analysis.gazeset) that the shipped analysis gaze model is trained on (docs/analysis.md)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.analysis.binocular import binocular_gaze


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_binocular_ray_is_the_mean_of_both_eyes_and_one_eye_alone_is_kept():
    O = np.array([[[-32.0, 0, 600], [32.0, 0, 600]]] * 3)
    target = np.array([0.0, 0.0, 0.0])  # both eyes fixate the camera: converging rays
    G = _unit(target - O)
    G[1, 0] = np.nan  # frame 1: the right eye has no gaze
    G[2] = np.nan  # frame 2: none
    o, d, eyes, verg = binocular_gaze(O, G)
    assert np.allclose(o[0], [0, 0, 600]) and np.allclose(d[0], [0, 0, -1], atol=1e-12)
    assert eyes.tolist() == [2, 1, 0]
    assert np.isclose(verg[0], np.degrees(2 * np.arctan(32 / 600)), atol=1e-9)  # 6.1 deg at 600 mm
    assert np.allclose(o[1], O[1, 1]) and np.allclose(d[1], G[1, 1]) and np.isnan(verg[1])
    assert np.isnan(d[2]).all() and np.isnan(o[2]).all()
    with pytest.raises(ValueError, match="n, 2, 3"):
        binocular_gaze(O[:, 0], G[:, 0])


def test_binocular_averaging_halves_opposite_per_eye_errors():
    """Opposite per-eye errors (the old 'converged eyes' bias) cancel in the binocular ray."""
    from nodgaze.geometry import angular_error_deg, pitchyaw_to_vector

    rng = np.random.default_rng(0)
    n = 200
    true_py = np.c_[rng.uniform(-0.3, 0.3, n), rng.uniform(-0.5, 0.5, n)]
    Gt = np.repeat(pitchyaw_to_vector(true_py)[:, None], 2, 1)
    off = np.radians([[0.0, 6.0], [0.0, -6.0]])  # +6 / -6 deg yaw per eye
    G = pitchyaw_to_vector(true_py[:, None] + off[None])
    O = np.zeros((n, 2, 3)) + [[-32.0, 0, 600], [32.0, 0, 600]]
    per_eye = angular_error_deg(G.reshape(-1, 3), Gt.reshape(-1, 3)).mean()
    _, d, _, _ = binocular_gaze(O, G)
    assert per_eye > 5.5 and angular_error_deg(d, Gt[:, 0]).mean() < 0.5


def test_analysis_eye_crops_carry_their_gaze(shared_dir):
    """Crops of held-out persons made as analyze.py makes them: the shipped analysis model beats the
    mean-gaze predictor on them clearly (so the labels belong to the pixels), and the eyes are Kinect-size."""
    import nodgaze.gaze
    from nodgaze.analysis.gazeset import AnalysisEyeSetConfig, render_analysis_eyes
    from nodgaze.analysis.tasks import shipped_gaze_model_path
    from nodgaze.geometry import pitchyaw_to_vector

    cfg = AnalysisEyeSetConfig(samples_per_subject=40, seed=900)  # persons outside the training seeds
    d = [render_analysis_eyes(cfg, str(shared_dir), i) for i in range(2)]
    img = np.concatenate([x["images"] for x in d])
    gaze = np.concatenate([x["gaze"] for x in d])
    head = np.concatenate([x["head"] for x in d])
    width = np.concatenate([x["eye_width_px"] for x in d])
    assert img.shape == (80, 36, 60) and img.dtype == np.uint8
    assert 5 < width.min() and width.max() < 35 and 15 < np.median(width) < 28  # 400-900 mm at f = 500-620 px, turned heads
    model = nodgaze.gaze.load(shipped_gaze_model_path())
    pred = model.predict(img, head)["gaze"]

    def err(a, b):
        return np.degrees(np.arccos(np.clip((pitchyaw_to_vector(a) * pitchyaw_to_vector(b)).sum(-1), -1, 1))).mean()

    e_model = err(pred, gaze)
    e_mean = err(np.broadcast_to(gaze.mean(0), gaze.shape), gaze)
    assert e_model < 0.5 * e_mean, (e_model, e_mean)
