"""Every experiment and every data= choice composes and resolves; a wrong key or a bad value fails when
the job starts, naming the config path (and, for a choice, the allowed values)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from nodgaze.core.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = sorted(p.stem for p in (ROOT / "conf" / "experiment").glob("*.yaml"))
DATA = sorted(p.stem for p in (ROOT / "conf" / "data").glob("*.yaml"))
HEADPOSE_DATA = ("rgbd_synthetic", "biwi", "rgbd_folder")
NOD_DATA = ("pose_sequences",)


def _entry_point(name: str) -> str:
    text = (ROOT / "conf" / "experiment" / f"{name}.yaml").read_text()
    m = re.search(r"^# python (train|evaluate)\.py", text, re.M)
    assert m, f"conf/experiment/{name}.yaml: its first comment must be the command that runs it"
    return m.group(1)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_composes_and_resolves(name, compose_cfg):
    cfg = compose_cfg(_entry_point(name), [f"experiment={name}"])
    assert cfg.task.fn and cfg.task_name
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
    cfg = compose_cfg("train", [f"data={data}"])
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
