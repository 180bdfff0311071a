"""The analysis gaze model's training crops (nodgaze.analysis.gazeset): the eye composited into a rendered
face of the person (``context=face``, the default) or onto a flat skin patch (``context=flat``)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import ConfigError


def test_unknown_context_is_a_config_error_naming_the_key(shared_dir):
    from nodgaze.analysis.gazeset import AnalysisEyeSetConfig, render_analysis_eyes

    with pytest.raises(ConfigError, match="data.source.context.*'patch'"):
        render_analysis_eyes(AnalysisEyeSetConfig(samples_per_subject=2, context="patch"), str(shared_dir), 0)


def test_face_canvas_shows_the_persons_face_around_the_eye(shared_dir):
    """The rendered head is where the eye goes: the eye corners fall on the face, its brow above the eye is
    darker than the cheek below it (the brow shading that a flat patch lacks), in every draw of light."""
    from nodgaze.analysis.gazeset import CANVAS_HW, _face_canvas, _sfm
    from nodgaze.geometry import FRONTAL_R
    from nodgaze.synth.rgbd.generator import RGBDSynthConfig, make_identity

    head = make_identity(RGBDSynthConfig(), _sfm(str(shared_dir)), np.random.default_rng([100, 29]), str(shared_dir))
    lm = head.face_V[head.landmarks68]
    t = np.array([0.0, 0.0, 550.0])
    E = FRONTAL_R @ lm[[36, 39]].mean(0) + t
    f = 560.0
    K = np.array([[f, 0, CANVAS_HW[1] / 2 - f * E[0] / E[2]], [0, f, CANVAS_HW[0] / 2 - f * E[1] / E[2]], [0, 0, 1.0]])

    def px(X):
        x = (FRONTAL_R @ X + t) @ K.T
        return np.rint(x[:2] / x[2]).astype(int)

    rng = np.random.default_rng(0)
    brow, cheek = [], []
    for _ in range(6):
        g = _face_canvas(head, K, FRONTAL_R, t, rng).astype(float).mean(-1)
        assert g.shape == CANVAS_HW
        b = px(lm[19])
        c = px(lm[[36, 39, 40, 41]].mean(0) + np.array([0.0, -12.0, 0.0]) @ FRONTAL_R)  # ~12 mm below the eye
        brow.append(g[b[1] - 1:b[1] + 2, b[0] - 1:b[0] + 2].mean())
        cheek.append(g[c[1] - 1:c[1] + 2, c[0] - 1:c[0] + 2].mean())
    assert (np.array(brow) < 0.8 * np.array(cheek)).all(), (brow, cheek)


@pytest.mark.parametrize("context", ["face", "flat"])
def test_both_contexts_give_labelled_kinect_size_crops(shared_dir, context):
    """Both contexts make the same geometry: 36x60 crops of 12-30-px eyes whose labels span the gaze range."""
    from nodgaze.analysis.gazeset import AnalysisEyeSetConfig, render_analysis_eyes

    d = render_analysis_eyes(AnalysisEyeSetConfig(samples_per_subject=16, seed=900, context=context), str(shared_dir), 0)
    assert d["images"].shape == (16, 36, 60) and set(d["eye"].tolist()) == {0, 1}
    assert 8 < np.median(d["eye_width_px"]) < 32
    assert np.degrees(np.ptp(d["gaze"][:, 1])) > 20  # the yaw labels spread over the range
