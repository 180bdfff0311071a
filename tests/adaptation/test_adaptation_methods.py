"""Adaptation methods on a generic estimator with known, injected person-specific errors."""

import numpy as np
import pytest
import torch

from nodgaze.adaptation.methods import (DiffNet, DiffNetAdap, FTAdap, LinAdap, RedFTAdap, SVRAdap, as_tensors,
                                        predict_net)
from nodgaze.core.samples import GazeSamples
from nodgaze.geometry import pitchyaw_angular_error_deg
from nodgaze.redirection.angles import dg_range
from nodgaze.redirection.net import RedirectionNet


@pytest.fixture(scope="module")
def estimator():
    from nodgaze.gaze.gazenet import GazeNet

    torch.manual_seed(0)
    return GazeNet(width=0.0625, hidden=32).eval()


def _person(estimator, n=60, offset_deg=(5.0, -5.0), seed=0, linear=None):
    """Samples whose labels are the estimator's output + a person-specific offset (or a linear map)."""
    rng = np.random.default_rng(seed)
    images = rng.integers(0, 255, size=(n, 36, 60), dtype=np.uint8)
    head = rng.uniform(-0.2, 0.2, size=(n, 2)).astype(np.float32)
    s = GazeSamples(images=images, gaze=np.zeros((n, 2)), head=head, subject=np.zeros(n))
    img, h, _ = as_tensors(s)
    pred = predict_net(estimator, img, h)
    s.gaze = (pred @ linear[0].T + linear[1] if linear is not None else pred + np.radians(offset_deg)).astype(np.float32)
    return s


def _err(pred, s):
    return float(np.mean(pitchyaw_angular_error_deg(pred, s.gaze)))


def test_linadap_recovers_a_linear_person_bias(estimator):
    A, b = np.array([[1.1, 0.0], [0.05, 0.9]]), np.radians([3.0, -4.0])
    s = _person(estimator, linear=(A, b))
    refs, rest = s.select(np.arange(5)), s.select(np.arange(5, 60))
    cross = _err(predict_net(estimator, *as_tensors(rest)[:2]), rest)
    assert cross > 3.0
    assert _err(LinAdap(estimator, ridge=1e-8).fit(refs).predict(rest), rest) < 0.05


def test_ftadap_fine_tunes_a_copy_towards_the_person(estimator):
    s = _person(estimator)
    refs, rest = s.select(np.arange(9)), s.select(np.arange(9, 60))
    before = {k: v.clone() for k, v in estimator.state_dict().items()}
    cross = _err(predict_net(estimator, *as_tensors(rest)[:2]), rest)
    ft = FTAdap(estimator, epochs=10, lr=0.002, momentum=0.9).fit(refs)
    adapted = _err(ft.predict(rest), rest)
    assert cross == pytest.approx(7.07, abs=0.05)  # the injected (5, -5) degree offset
    assert adapted < 0.6 * cross
    assert len(ft.losses) == 10 and ft.losses[-1] < ft.losses[0]
    assert all(torch.equal(before[k], v) for k, v in estimator.state_dict().items())  # generic one untouched


def test_redftadap_with_t0_is_ftadap_and_its_redirected_labels_are_g_plus_dg(estimator):
    s = _person(estimator)
    refs, rest = s.select(np.arange(5)), s.select(np.arange(5, 60))
    redirector = RedirectionNet(channels=4, cond_features=4)  # untrained: identity field
    rng = dg_range()
    red0 = RedFTAdap(estimator, redirector, rng, t=0, lr=0.002).fit(refs)
    ft = FTAdap(estimator, epochs=10, lr=0.002).fit(refs)
    np.testing.assert_allclose(red0.predict(rest), ft.predict(rest), atol=1e-6)
    red = RedFTAdap(estimator, redirector, rng, t=10, lr=0.002, seed=1).fit(refs)
    img_r, head_r, gaze_r = red.redirected
    assert len(img_r) == 50
    img, head, gaze = as_tensors(refs)
    torch.testing.assert_close(img_r, img.repeat_interleave(10, 0), atol=1e-5, rtol=0)  # identity redirector
    dg = np.degrees((gaze_r - gaze.repeat_interleave(10, 0)).numpy())
    assert (np.abs(dg[:, 0]) <= 10 + 1e-4).all() and (np.abs(dg[:, 1]) <= 15 + 1e-4).all()
    assert dg[:, 1].std() > 5  # spread over the yaw range
    assert len(red.losses) == 10


def test_discrete_redirection_angles():
    rng = dg_range(mode="discrete")
    dg = np.degrees(rng.sample(500, np.random.default_rng(0)))
    assert set(np.round(dg[:, 0]).tolist()) <= {-10, -5, 0, 5, 10}
    assert set(np.round(dg[:, 1]).tolist()) == {-15, -10, -5, 0, 5, 10, 15}
    assert not ((dg[:, 0] == 0) & (dg[:, 1] == 0)).any()


def _adaptation_cfg(section: dict):
    """A config with the ``adaptation`` group: the schema's defaults (AdaptationConfig) and ``section``."""
    from omegaconf import OmegaConf

    from nodgaze.adaptation.config import AdaptationConfig

    return OmegaConf.create({"adaptation": OmegaConf.merge(OmegaConf.structured(AdaptationConfig), section)})


def _smooth_person(estimator, n, seed):
    """Samples whose gaze is a smooth function of the estimator's features (the same function for every seed)."""
    s = _person(estimator, n=n, seed=seed)
    feat = SVRAdap(estimator)._features(s)
    w = np.random.default_rng(1).normal(size=(feat.shape[1], 2)) / np.sqrt(feat.shape[1])
    z = (feat - feat.mean(0)) / (feat.std(0) + 1e-6)
    s.gaze = (0.2 * np.tanh(z @ w)).astype(np.float32)
    return s


def test_svradap_selected_on_validation_at_the_protocol_sizes(estimator):
    from nodgaze.adaptation.protocol import run_protocol
    from nodgaze.adaptation.tasks import select_svr

    cfg = _adaptation_cfg({"ns": [1, 5, 9], "seed": 0, "ftadap": {"select_rounds": 2}, "svradap": {
        "epsilon": 0.01, "C_select": [0.1, 1.0, 100.0], "gamma_factor_select": [0.01, 1.0, 10.0]}})
    chosen, m = select_svr(cfg, estimator, _smooth_person(estimator, 60, seed=1))
    assert set(chosen) == {5, 9}
    tried = m["svradap_n9_gamma_factor_tried"]
    assert tried[0] < chosen[9][1] < tried[-1] or len(tried) == 5  # interior, or the grid was extended to its limit
    test = _smooth_person(estimator, 80, seed=2)
    res = run_protocol(test, {"selected": lambda s: SVRAdap(estimator, by_n=chosen),
                              "default": lambda s: SVRAdap(estimator, C=1.0)}, ns=[5, 9], rounds=4, seed=3)
    # the trivial baseline on the same draws: the references' mean gaze
    mean_err = []
    for r in range(4):
        idx = np.arange(len(test))
        refs = np.random.default_rng([3, 0, r]).choice(idx, 9, replace=False)  # the protocol's n = 9 draw
        rest = test.select(np.setdiff1d(idx, refs))
        mean_err.append(_err(np.repeat(test.gaze[refs].mean(0, keepdims=True), len(rest), 0), rest))
    assert res.mean("selected", 9) < 0.5 * np.mean(mean_err)
    assert res.mean("selected", 9) < res.mean("default", 9) - 0.3


def test_diffnet_prediction_is_the_mean_over_references(estimator):
    s = _person(estimator)
    net = DiffNet.from_estimator(estimator, hidden=8)
    torch.nn.init.zeros_(net.fc[-1].weight)
    torch.nn.init.constant_(net.fc[-1].bias, 0.01)  # D == 0.01 rad for every pair
    refs, rest = s.select(np.arange(5)), s.select(np.arange(5, 60))
    pred = DiffNetAdap(net).fit(refs).predict(rest)
    np.testing.assert_allclose(pred, np.repeat(refs.gaze.mean(0, keepdims=True) + 0.01, len(rest), 0), atol=1e-6)


def test_fine_tuning_rate_grid_is_extended_until_the_optimum_is_bracketed(estimator):
    from nodgaze.adaptation.tasks import select_ft_lr

    val = _person(estimator, n=30)
    cfg = _adaptation_cfg({"ns": [9], "seed": 0, "ftadap": {
        "epochs": 10, "momentum": 0.0, "lr_select": [1e-5, 1e-4, 1e-3], "lr_extend": 6, "select_rounds": 1}})
    lr, m = select_ft_lr(cfg, estimator, val)
    grid = m["ftadap_lr_grid"]
    assert len(grid) > 3 and m["ftadap_lr_interior"] and grid[0] < lr < grid[-1]  # extended upwards
    errs = {g: m[f"ftadap_select_lr{g:g}_val_deg"] for g in grid}
    assert errs[lr] == min(errs.values()) < 0.6 * errs[1e-5]  # 1e-5 barely moves off the 7.07° offset


def test_fine_tuning_rate_is_chosen_on_validation_subjects(estimator):
    from nodgaze.adaptation.tasks import select_ft_lr

    val = _person(estimator, n=30)
    cfg = _adaptation_cfg({"ns": [9], "seed": 0, "ftadap": {
        "epochs": 10, "momentum": 0.9, "lr_select": [1e-6, 0.002], "select_rounds": 2}})
    lr, m = select_ft_lr(cfg, estimator, val)
    assert lr == 0.002
    assert m["ftadap_select_lr1e-06_val_deg"] == pytest.approx(7.07, abs=0.1)  # no change: the injected offset
    assert m["ftadap_select_lr0.002_val_deg"] < 0.6 * m["ftadap_select_lr1e-06_val_deg"]
