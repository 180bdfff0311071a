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


def test_detector_keyword_defaults_equal_the_config_defaults():
    """The Python API's NodDetector keyword defaults are pinned to conf/nod/default.yaml (the one place)."""
    from nodgaze.nod.detector import NodDetector

    node = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "nod" / "default.yaml"))
    for name, p in inspect.signature(NodDetector).parameters.items():
        if name == "augment":  # None and copies 0 both mean "off"
            assert p.default is None and node[name]["copies"] == 0
        elif name in node and name != "grid":
            assert p.default == node[name], name


def test_the_nod_yaml_and_the_estimators_defaults_are_one_value():
    """conf/nod/default.yaml and the estimators' signatures (what a Python caller gets) hold the same default
    for every parameter they share, so the two cannot drift (docs/ARCHITECTURE.md, "Defaults live in one place")."""
    import inspect
    from pathlib import Path

    from omegaconf import OmegaConf

    from nodgaze.nod.detector import DEFAULT_GRID, NodDetector
    from nodgaze.nod.features import PoseFeatures
    from nodgaze.nod.temporal import TemporalNodDetector

    y = OmegaConf.to_container(OmegaConf.load(Path(__file__).resolve().parents[2] / "conf" / "nod" / "default.yaml"))
    shared = 0
    for cls in (NodDetector, PoseFeatures, TemporalNodDetector):
        for k, p in inspect.signature(cls).parameters.items():
            if k in y and p.default is not inspect.Parameter.empty and p.default is not None and k != "augment":
                v = tuple(y[k]) if isinstance(y[k], list) else y[k]
                assert v == p.default, (cls.__name__, k, p.default, y[k])
                shared += 1
    assert shared >= 10
    assert y["grid"] == DEFAULT_GRID
    cnn = {k: p.default for k, p in inspect.signature(TemporalNodDetector).parameters.items()}
    assert all(cnn[k] == v for k, v in y["cnn"].items()), (y["cnn"], cnn)
