"""Every experiment and every data= choice composes and resolves; a wrong key or a bad value fails when
the job starts, naming the config path (and, for a choice, the allowed values)."""

from __future__ import annotations

import re
import warnings
from contextlib import contextmanager
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from nodgaze.core.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = sorted(p.stem for p in (ROOT / "conf" / "experiment").glob("*.yaml"))
DATA = sorted(p.stem for p in (ROOT / "conf" / "data").glob("*.yaml"))
HEADPOSE_DATA = ("rgbd_synthetic", "biwi", "rgbd_folder")
NOD_DATA = ("pose_sequences",)
TASKS = sorted(p.stem for p in (ROOT / "conf" / "task").glob("*.yaml"))
#: groups whose nodes are ``_target_`` nodes (their defaults and checks are the targets'), not dataclasses
TARGET_GROUPS = ("model", "trainer", "clgm", "pretrain", "nod", "callbacks", "logger")


@contextmanager
def no_schema_matching():
    """Fail on Hydra's "automatic schema matching" deprecation warning (a schema in ConfigStore with the name
    of a YAML file of its group: conf/<group>/<name>.yaml validated against <group>/<name>)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    matched = [str(w.message) for w in caught
               if "automatic_schema_matching" in str(w.message) or "schema with the same name" in str(w.message)]
    assert not matched, matched[0]


def _assert_typed(cfg, where: str) -> None:
    """Every group of ``cfg`` that is no ``_target_`` node is a typed dataclass (its defaults live there)."""
    import dataclasses

    from omegaconf import DictConfig

    from nodgaze.core.config import SECTIONS

    for k in cfg.keys():
        raw = cfg._get_node(k)
        if not isinstance(raw, DictConfig) or k in TARGET_GROUPS or k in SECTIONS or "_target_" in raw:
            continue
        if k in ("realism",):  # an experiment's own section (realism_test), not a group
            continue
        assert dataclasses.is_dataclass(OmegaConf.get_type(raw)), (where, k, OmegaConf.get_type(raw))


def _entry_point(name: str) -> str:
    text = (ROOT / "conf" / "experiment" / f"{name}.yaml").read_text()
    m = re.search(r"^# python (train|evaluate)\.py", text, re.M)
    assert m, f"conf/experiment/{name}.yaml: its first comment must be the command that runs it"
    return m.group(1)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_composes_and_resolves(name, compose_cfg):
    with no_schema_matching():
        cfg = compose_cfg(_entry_point(name), [f"experiment={name}"])
    assert cfg.task.fn and cfg.task_name
    _assert_typed(cfg, name)
    # the checks every run starts with pass (so they refuse only what is wrong: tests/test_config_groups.py)
    from nodgaze.core.config import validate_config

    validate_config(cfg)
    from hydra.utils import get_method

    assert callable(get_method(cfg.task.fn))
    # every interpolation resolves (paths, data roots, schedules)
    container = OmegaConf.to_container(cfg, resolve=True)
    assert container["task_name"] == cfg.task_name
    # an experiment that trains no Lightning model carries no model / trainer config
    if cfg.task.fn.startswith(("nodgaze.headpose.", "nodgaze.synth.")):
        assert cfg.get("model") is None and cfg.get("trainer") is None, name


@pytest.mark.parametrize("data", DATA)
def test_every_data_choice_resolves(data, compose_cfg):
    with no_schema_matching():
        cfg = compose_cfg("train", [f"data={data}"])
    _assert_typed(cfg, f"data={data}")
    d = OmegaConf.to_container(cfg.data, resolve=True)
    if data in HEADPOSE_DATA:
        from nodgaze.headpose.io.sequences import sequence_source

        src = sequence_source(cfg.data)
        assert src.name in ("synthetic", "biwi", "rgbd_folder") and str(src.root) == d["root"]
    elif data not in NOD_DATA:
        assert d["_target_"] == "nodgaze.data.GazeDataModule" and d["source"]["_target_"]
        for key in ("source", "test_source"):
            if key in d and d[key]["_target_"].endswith("load_dataset"):
                assert d[key]["name"] == data and d[key]["root"] == d["root"]


@pytest.mark.parametrize("entry", ["train", "evaluate", "analyze"])
def test_every_entry_point_composes_without_schema_matching(entry, compose_cfg):
    with no_schema_matching():
        cfg = compose_cfg(entry)
    _assert_typed(cfg, entry)


def test_every_task_choice_is_typed():
    """Each conf/task/<name>.yaml composes to its TaskConfig (sub)class, with no schema-matching warning."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from nodgaze.configs import register_configs
    from nodgaze.core.schemas import TaskConfig

    register_configs()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"), no_schema_matching():
            for task in TASKS:
                cfg = compose(config_name="evaluate", overrides=[f"task={task}"])
                assert issubclass(OmegaConf.get_type(cfg.task), TaskConfig), task
                assert cfg.task.fn and cfg.task.name, task
    finally:
        GlobalHydra.instance().clear()


def test_the_schema_matching_check_catches_a_shadowing_schema(compose_cfg):
    """The check above can fail: a schema stored under a YAML file's own name (paths/default) warns."""
    from hydra.core.config_store import ConfigStore

    from nodgaze.core.schemas import PathsConfig

    cs = ConfigStore.instance()
    cs.store(group="paths", name="default", node=PathsConfig)
    try:
        with pytest.raises(AssertionError, match="schema"):
            with no_schema_matching():
                compose_cfg("train")
    finally:
        cs.repo["paths"].pop("default.yaml", None)
    with no_schema_matching():
        compose_cfg("train")


def test_default_train_config_is_the_clgm_on_the_embedded_set(compose_cfg):
    cfg = compose_cfg("train")
    assert cfg.task_name == "clgm_synthetic"
    assert cfg.data.source._target_ == "nodgaze.synth.eyeimages.make_gaze_set" and cfg.data.mix
    assert cfg.model.net._target_.endswith("CLGMNet") and cfg.pretrain._target_.endswith("pretrain_on_synthetic")
    assert cfg.logger.tensorboard._target_.endswith("TensorBoardLogger")
    assert cfg.callbacks.rich_progress_bar._target_.endswith("RichProgressBar")
    assert cfg.optimized_metric == "val/angular_error_deg"


START_ERRORS = [  # (group, experiment, override, what the error names)
    ("headpose", "headfusion_synthetic", "headpose.icp.max_iter=3", ["headpose.icp.max_iter"]),
    ("headpose", "headfusion_synthetic", "headpose.detector=haar",
     ["headpose.detector", "expected one of [dlib, oracle, given]"]),
    ("headpose", "headfusion_synthetic", "headpose.eta=lots", ["headpose.eta"]),
    ("data", "headfusion_synthetic", "data.frame=10", ["data.frame"]),
    ("data", "headfusion_synthetic", "data.frames=many", ["data.frames"]),
    ("eyes", "landmark_gaze_correlation", "eyes.num_sample=10", ["eyes.num_sample"]),
    ("eyes", "landmark_gaze_correlation", "eyes.render_images=maybe", ["eyes.render_images"]),
]


@pytest.mark.parametrize("group,experiment,override,names", START_ERRORS)
def test_a_wrong_key_or_type_fails_when_composing(group, experiment, override, names, compose_cfg):
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException) as e:
        compose_cfg("evaluate", [f"experiment={experiment}", override])
    text, cause = str(e.value), e.value.__cause__
    while cause is not None:
        text += "\n" + str(cause)
        cause = cause.__cause__
    for name in names:
        assert name in text, (group, text)


def test_a_bad_value_fails_at_the_tasks_first_step(compose_cfg):
    """Values the type allows but the method does not: named with the allowed values, before any data
    is generated or read (one per group)."""
    from nodgaze.core.config import structured_config
    from nodgaze.core.training import instantiate
    from nodgaze.headpose.tracker import tracker_config
    from nodgaze.synth.eyeimages.tasks import EyeSetConfig

    cfg = compose_cfg("evaluate", ["experiment=headfusion_synthetic", "headpose.variant=fast"])
    with pytest.raises(ConfigError, match=r"headpose.variant.*one of mean_shape, 3dmm"):
        tracker_config(cfg.headpose)
    cfg = compose_cfg("evaluate", ["experiment=landmark_gaze_correlation", "eyes.domain=cartoon"])
    with pytest.raises(ConfigError, match=r"eyes.domain.*synthetic, real_like"):
        structured_config(EyeSetConfig, cfg.eyes, "eyes")
    cfg = compose_cfg("train", ["data=mpiigaze", "data.protocol=bogus"])
    with pytest.raises(ConfigError, match=r"data.protocol.*random"):
        instantiate(cfg.data, "data")
