"""The nod config route (conf/nod/, hydra instantiate): every wrong key or value fails at start, naming
the config path and the allowed values; the experiments are diffs of the group."""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from nodgaze.core.errors import ConfigError
from nodgaze.nod.config import nod_settings

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("override, path, allowed", [
    ("nod.kernels=[poly]", "nod.kernels", "linear"),
    ("nod.primary_features=relrot_axis", "nod.primary_features", "relrot_axisdist"),
    ("+nod.kernal=rbf", "nod.kernal", "allowed"),
    ("nod.generator.setting=kinect", "nod.generator.setting", "side_view"),
    ("nod.generator.noise=kinect", "nod.generator.noise", "headfusion"),
    ("+nod.generator.colour=1", "nod.generator.colour", "allowed"),
    ("+nod.generator.params.nod_rte=[1.0,1.0]", "nod.generator.params", "nod_rte"),
    ("nod.threshold_off=1.0", "nod.threshold_off", "threshold_on"),
    ("nod.holdout_settings=[conversation,moon]", "nod.holdout_settings", "fast_small"),
    ("+nod.cnn.layers=3", "nod.cnn", "channels"),
    ("nod.source=web", "nod.source", "synthetic"),
])
def test_bad_key_or_value_names_path_and_allowed(compose_cfg, override, path, allowed):
    cfg = compose_cfg("evaluate", ["experiment=nod_synthetic", override])
    with pytest.raises(ConfigError) as e:
        nod_settings(cfg)
    msg = str(e.value)
    assert f"'{path}" in msg and allowed in msg, msg


def test_typo_without_plus_fails_at_compose(compose_cfg):
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException, match="kernal"):
        compose_cfg("evaluate", ["experiment=nod_synthetic", "nod.kernal=rbf"])


def test_experiments_are_short_diffs_without_model_or_trainer(compose_cfg):
    for name in ("nod_synthetic", "nod_detect", "nod_cross", "nod_apply", "nod_test", "nod_crossgen"):
        text = (ROOT / "conf" / "experiment" / f"{name}.yaml").read_text()
        body = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
        assert len(body) <= 14, (name, len(body))
        cfg = compose_cfg("evaluate", [f"experiment={name}"])
        assert "model" not in cfg and "trainer" not in cfg
        assert nod_settings(cfg).m == 3


def test_the_estimators_defaults_are_written_once():
    """One place per default (docs/ARCHITECTURE.md): the nod YAML states none of the estimators' parameters;
    they come from the signatures (PoseFeatures -> NodDetector -> TemporalNodDetector) through the registry's
    nod/estimator_defaults node."""
    from nodgaze.nod.config import _CNN_OWN, _ESTIMATOR_KEYS, estimator_defaults
    from nodgaze.nod.detector import DEFAULT_GRID, NodDetector
    from nodgaze.nod.features import PoseFeatures
    from nodgaze.nod.temporal import TemporalNodDetector

    y = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "nod" / "default.yaml"))
    assert not set(y) & {*_ESTIMATOR_KEYS, "grid", "cnn"}, sorted(set(y) & {*_ESTIMATOR_KEYS, "grid", "cnn"})
    assert NodDetector().featurizer().get_params() == PoseFeatures().get_params()
    svm = NodDetector().get_params()
    cnn = {k: p.default for k, p in inspect.signature(TemporalNodDetector).parameters.items()}
    shared = [k for k in cnn if k in svm and k not in ("classes", "augment")]
    assert len(shared) >= 10 and all(cnn[k] == svm[k] for k in shared), shared
    d = estimator_defaults()
    assert d["grid"] == DEFAULT_GRID and d["m"] == 3 and d["neg_ratio"] == 3.2 and set(d["cnn"]) == set(_CNN_OWN)


def test_the_settings_reach_the_estimators(compose_cfg):
    """The composed nod node holds the signatures' values, and every setting reaches the detectors by name
    (no keyword list to keep in step): a default run builds NodDetector's defaults, an override changes both."""
    from nodgaze.nod.detector import DEFAULT_GRID, NodDetector

    s = nod_settings(compose_cfg("evaluate", ["experiment=nod_synthetic"]))
    got, ref = s.detector().get_params(), {**NodDetector().get_params(), "grid": DEFAULT_GRID}  # None = DEFAULT_GRID
    assert {k: got[k] for k in ref if k not in ("classes", "n_jobs", "causal")} == \
        {k: ref[k] for k in ref if k not in ("classes", "n_jobs", "causal")}
    s5 = nod_settings(compose_cfg("evaluate", ["experiment=nod_synthetic", "nod.m=5", "nod.cnn.epochs=2",
                                               "nod.neg_ratio=2.0"]))
    assert (s5.detector().m, s5.detector().neg_ratio, s5.temporal_detector().m) == (5, 2.0, 5)
    assert s5.temporal_detector().epochs == 2
