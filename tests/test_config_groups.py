"""A wrong key or a bad value in any config group fails at start with one ConfigError that names the full
key and what is allowed (nodgaze.core.config; compose + validate only, nothing is built or trained)."""

from __future__ import annotations

import math

import pytest

from nodgaze.configs import compose
from nodgaze.core.config import validate_config
from nodgaze.core.errors import ConfigError

RED = "experiment=redftadap_synthetic"

# (group, entry point, overrides, the key named, what the message must list as allowed)
CASES = [
    ("model", "train", ["+model.net.hiden=3"], "model.net.hiden", ["hidden", "geo_hidden", "channels"]),
    ("model", "train", ["model.net.dropout=1.5"], "model.net.dropout", ["[0, 1)"]),
    ("model", "train", ["model.net.channels=[16,16,abc,32]"], "model.net.channels", ["whole number"]),
    ("model", "train", ["model.optimizer.lr=nan"], "model.optimizer.lr", ["finite"]),
    ("model", "train", ["model=nosuch"], "model", ["baseline", "clgm", "mtl"]),
    ("model", "train", ["model.optimizer.lr=abc"], "model.optimizer.lr", ["a number in (0, 10]", "'abc'"]),
    ("model", "train", ["model.optimizer.weight_decay=2"], "model.optimizer.weight_decay", ["[0, 1]"]),
    ("model", "train", ["model.scheduler.T_max=abc"], "model.scheduler.T_max", ["whole number"]),
    ("model", "train", ["+model.optimizer.lrr=1"], "model.optimizer.lrr", ["lr", "weight_decay"]),
    ("trainer", "train", ["trainer.accelerator=tpux"], "trainer.accelerator", ["cpu", "gpu", "auto"]),
    ("trainer", "train", ["+trainer.max_epoch=3"], "trainer.max_epoch", ["max_epochs", "min_epochs"]),
    ("trainer", "train", ["trainer.log_every_n_steps=0"], "trainer.log_every_n_steps", ["[1, 1e+09]"]),
    ("trainer", "train", ["trainer.max_epochs=abc"], "model.scheduler.T_max", ["whole number", "${trainer.max_epochs}"]),
    ("trainer", "train", ["+trainer.precision=17"], "trainer.precision", ["16-mixed", "32"]),
    ("callbacks", "train", ["callbacks.early_stopping.mode=up"], "callbacks.early_stopping.mode", ["min, max"]),
    ("callbacks", "train", ["+callbacks.model_checkpoint.every=2"], "callbacks.model_checkpoint.every",
     ["every_n_epochs", "save_top_k"]),
    ("logger", "train", ["+logger.tensorboard.logdir=x"], "logger.tensorboard.logdir", ["save_dir", "log_dir"]),
    ("clgm", "train", ["clgm.source=blender"], "clgm.source", ["renderer, unityeyes"]),
    ("clgm", "train", ["+clgm.num_sample=100"], "clgm.num_sample", ["num_samples", "gaze_range_deg"]),
    ("pretrain", "train", ["pretrain.epochs=-1"], "pretrain.epochs", ["[0, 1e+09]"]),
    ("pretrain", "train", ["+pretrain.epoch=1"], "pretrain.epoch", ["epochs", "correct", "batch_size"]),
    ("data", "train", ["+data.batchsize=3"], "data.batchsize", ["batch_size", "protocol"]),
    ("data", "train", ["data.source.domain=cartoon"], "data.source.domain", ["synthetic, real_like"]),
    ("data", "train", ["data.source.samples_per_subject=100000000000"], "data.source.samples_per_subject",
     ["[1, 1e+09]"]),
    ("data", "train", ["data=mpiigaze", "data.refine=sharpen"], "data.refine", ["none, histeq, blur"]),
    ("data", "train", ["data=mpiigaze", "data.source.reader.eye=left"], "data.source.reader.eye", ["eyes"]),
    ("data", "evaluate", ["experiment=iris_gi4e", "data.source.reader.crop_from=eyes"],
     "data.source.reader.crop_from", ["'dlib', 'labels'"]),
    ("adaptation", "evaluate", ["experiment=redftadap_synthetic", "adaptation.methods=[linadap,magic]"],
     "adaptation.methods", ["linadap", "redftadap"]),
    ("adaptation", "evaluate", ["experiment=redftadap_synthetic", "+adaptation.round=3"], "adaptation.round",
     ["rounds", "methods"]),
    ("adaptation", "evaluate", ["experiment=redftadap_synthetic", "adaptation.dg.mode=wild"], "adaptation.dg.mode",
     ["continuous, discrete"]),
    ("adaptation", "evaluate", ["experiment=redftadap_synthetic", "adaptation.ftadap.lr=0"], "adaptation.ftadap.lr",
     ["(0, 10]"]),
    ("adaptation", "evaluate", ["experiment=redftadap_synthetic", "adaptation.svradap.C=-1"], "adaptation.svradap.C",
     ["(0, inf]"]),
    ("redirection", "evaluate", ["experiment=redftadap_synthetic", "redirection.optimizer.lr=abc"],
     "redirection.optimizer.lr", ["(0, 10]"]),
    ("redirection", "evaluate", ["experiment=redftadap_synthetic", "redirection.domain_adaptation.momentum=2"],
     "redirection.domain_adaptation.momentum", ["[0, 1]"]),
    ("redirection", "evaluate", ["experiment=redftadap_synthetic", "redirection.net.padding=mirror"],
     "redirection.net.padding", ["border, zeros"]),
    ("redirection", "evaluate", ["experiment=redftadap_synthetic", "redirection.epochs=abc"], "redirection.epochs",
     ["whole number"]),
    ("redirection", "evaluate", ["experiment=redftadap_synthetic", "+redirection.domain_adaptation.step=1"],
     "redirection.domain_adaptation.step", ["enabled", "epochs", "lr"]),
    ("task", "evaluate", ["experiment=headfusion_synthetic", "+task.flush_evry=5"], "task.flush_evry",
     ["flush_every", "video"]),
    ("task", "evaluate", ["experiment=headfusion_synthetic", "task.flush_every=0"], "task.flush_every", ["[1, "]),
    ("task", "train", ["task.fn=nodgaze.nope.fn"], "task.fn", ["No module named 'nodgaze.nope'"]),
    ("paths", "train", ["+paths.outdir=x"], "paths.outdir", ["output_dir", "cache_dir"]),
    ("debug", "train", ["debug=nosuch"], "debug", ["fdr", "limit", "overfit"]),
    ("hydra", "train", ["hydra/launcher=nosuch"], "hydra/launcher", ["basic"]),
    ("iris", "evaluate", ["experiment=iris_synthetic", "iris.mode=x"], "iris.mode", ["gi4e, synthetic"]),
    ("iris", "evaluate", ["experiment=iris_synthetic", "iris.synthetic_norm_eye_widths=0"],
     "iris.synthetic_norm_eye_widths", ["(0, 100]"]),
    ("iris", "evaluate", ["experiment=iris_synthetic", "iris.synthetic_norm_eye_widths=abc"],
     "iris.synthetic_norm_eye_widths", ["expected a number"]),
    ("realism", "evaluate", ["experiment=realism_test", "realism.num_trials=0"], "realism.num_trials", ["[1, 100000]"]),
    ("realism", "evaluate", ["experiment=realism_test", "realism.max_head_diff_deg=abc"], "realism.max_head_diff_deg",
     ["expected a number"]),
    ("realism", "evaluate", ["experiment=realism_test", "+realism.trials=5"], "realism.trials", ["num_trials", "port"]),
    ("task", "evaluate", ["experiment=headfusion_igt", "task.min_points=2"], "task.min_points", ["[3, 68]"]),
    ("nod", "evaluate", ["experiment=nod_synthetic", "nod.grid.rbf.C=[1.0,-1.0]"], "nod.grid.rbf.C", ["(0, inf]"]),
    ("top-level", "train", ["seed=-1"], "seed", ["[0, "]),
    ("top-level", "train", ["train=maybe"], "train", ["true or false"]),
    ("nod", "evaluate", ["experiment=nod_synthetic", "nod.m=abc"], "nod.m", ["whole number"]),
    ("headpose", "evaluate", ["experiment=headfusion_synthetic", "headpose.detector=haar"], "headpose.detector",
     ["dlib", "oracle", "given"]),
    ("eyes", "evaluate", ["experiment=landmark_gaze_correlation", "+eyes.num_sample=10"], "eyes.num_sample",
     ["num_samples"]),
    ("analysis", "analyze", ["+analysis.vide=false"], "analysis.vide", ["video", "video_every", "gaze_model"]),
    ("analysis", "analyze", ["analysis.video_every=0"], "analysis.video_every", [">= 1"]),
    ("analysis", "analyze", ["analysis.eye_corners=dlib"], "analysis.eye_corners", ["detected", "model"]),
    ("analysis", "analyze", ["analysis.conversation.identity=scan"], "analysis.conversation.identity",
     ["out_of_model", "in_model"]),
    # the groups typed by issue 21 (adaptation, redirection's own keys, task, data=pose_sequences, paths)
    ("adaptation", "evaluate", [RED, "adaptation.ftadap.lr_select=[abc]"], "adaptation.ftadap.lr_select",
     ["item 0: expected a number", "'abc'"]),
    ("adaptation", "evaluate", [RED, "+adaptation.ftadpa.x=1"], "adaptation.ftadpa", ["ftadap", "svradap", "dg"]),
    ("adaptation", "evaluate", [RED, "adaptation.ns=[1,0]"], "adaptation.ns", ["[1, 100000]", "got 0"]),
    ("adaptation", "evaluate", [RED, "adaptation.t_curve=[0,-5]"], "adaptation.t_curve", ["[0, 100000]"]),
    ("adaptation", "evaluate", [RED, "adaptation.svradap.C=nan"], "adaptation.svradap.C", ["finite"]),
    ("adaptation", "evaluate", [RED, "adaptation.reuse_components=maybe"], "adaptation.reuse_components",
     ["true or false", "'maybe'"]),
    ("adaptation", "evaluate", [RED, "adaptation.rounds=null"], "adaptation.rounds", ["not be null"]),
    ("adaptation", "evaluate", [RED, "adaptation.dg.pitch_deg=abc"], "adaptation.dg.pitch_deg", ["a list"]),
    ("adaptation", "evaluate", [RED, "adaptation.protocol_split=train"], "adaptation.protocol_split", ["test, val"]),
    ("redirection", "evaluate", [RED, "redirection.domain_adaptation.cycle_params=some"],
     "redirection.domain_adaptation.cycle_params", ["all, deep"]),
    ("redirection", "evaluate", [RED, "redirection.achieved_pairs=0"], "redirection.achieved_pairs", ["[1, "]),
    ("redirection", "evaluate", [RED, "+redirection.epoch=1"], "redirection.epoch", ["epochs", "domain_adaptation"]),
    ("redirection", "evaluate", [RED, "redirection.net=3"], "redirection.net", ["a mapping"]),
    ("redirection", "evaluate", [RED, "redirection.data.source.num_groups=0"], "redirection.data.source.num_groups",
     ["[2, "]),
    ("task", "evaluate", ["task=inspect_data", "task.num_images=-1"], "task.num_images", ["[0, 100000]", "-1"]),
    ("task", "evaluate", ["experiment=headfusion_synthetic", "task.video=maybe"], "task.video", ["true or false"]),
    ("task", "evaluate", ["experiment=headfusion_igt", "task.annotation_noise_px=abc"], "task.annotation_noise_px",
     ["expected a number"]),
    ("task", "evaluate", ["experiment=landmark_gaze_correlation", "task.align=nose"], "task.align",
     ["eyeball, lid_center"]),
    ("task", "train", ["+task.typo=1"], "task.typo", ["name, fn"]),
    ("task", "analyze", ["+task.typo=1"], "task.typo", ["name, fn"]),
    ("paths", "train", ["paths.cache_dir=null"], "paths.cache_dir", ["not be null"]),
    ("data", "evaluate", ["experiment=nod_synthetic", "+data.rot=x"], "data.rot", ["root"]),
]


@pytest.mark.parametrize("group,entry,overrides,key,allowed", CASES,
                         ids=[f"{c[0]}:{c[2][-1]}" for c in CASES])
def test_a_bad_key_or_value_names_the_key_and_what_is_allowed(group, entry, overrides, key, allowed):
    with pytest.raises(ConfigError) as e:
        compose(entry, overrides)
    assert e.value.key == key, (group, str(e.value))
    for a in allowed:
        assert a in str(e.value), (group, a, str(e.value))


def test_every_group_has_a_case():
    """The table covers every group folder of conf/ (hparams_search is a sweeper grid, nothing to validate)."""
    from nodgaze.core.config import conf_dir

    groups = {p.name for p in conf_dir().iterdir() if p.is_dir()} - {"experiment", "hparams_search"}
    covered = {c[0] for c in CASES}
    assert groups <= covered, sorted(groups - covered)


def test_the_check_runs_before_the_task(tmp_path):
    """run_task stops at the bad key, before the task runs, exit status 2, the error in metrics.json."""
    import json

    from omegaconf import open_dict

    from nodgaze.core.runner import run_task

    cfg = compose("train", ["+model.net.hiden=3"], validate=False, output_dir=tmp_path)
    ran = []
    with pytest.raises(SystemExit) as e:
        run_task(cfg, lambda c, w: ran.append(1) or {}, run_dir=tmp_path)
    assert e.value.code == 2 and not ran
    assert "model.net.hiden" in json.loads((tmp_path / "metrics.json").read_text())["error"]
    with open_dict(cfg):
        del cfg.model.net["hiden"]
    validate_config(cfg)


def test_instantiate_and_the_datamodule_refuse_unknown_keywords():
    """GazeDataModule no longer swallows unknown keywords; instantiate names the key before building."""
    from omegaconf import OmegaConf

    from nodgaze.core.training import instantiate
    from nodgaze.data import GazeDataModule

    with pytest.raises(TypeError, match="batchsize"):
        GazeDataModule(source=None, batchsize=3)
    node = OmegaConf.create({"_target_": "nodgaze.data.GazeDataModule", "source": None, "batchsize": 3})
    with pytest.raises(ConfigError, match=r"'data.batchsize'.*its parameters: source, .*batch_size"):
        instantiate(node, "data")
    # an interpolation-only key declared in _vars_ is not passed on (Eyediap's data.target)
    node = OmegaConf.create({"_target_": "nodgaze.data.GazeDataModule", "source": None, "target": "CS",
                             "_vars_": ["target"], "batch_size": 8})
    assert instantiate(node, "data").batch_size == 8


# ---- regressions found by the config fuzz property (tests/fuzz/test_fuzz_configs.py)

@pytest.mark.parametrize("value,key", [("nan", "headpose.fitting.c"), ("-inf", "headpose.fitting.c"),
                                       ("nan", "headpose.c")])
def test_fuzz_regression_headpose_stiffness(value, key):
    """NaN stiffness was accepted (NaN <= 0 is False); a bad fitting.c was reported as headpose.c."""
    with pytest.raises(ConfigError, match="finite number > 0") as e:
        compose("evaluate", ["experiment=headfusion_synthetic", f"{key}={value}"])
    assert e.value.key == key


@pytest.mark.parametrize("override,key", [
    ("nod.grid.rbf.gamma=[nan]", "nod.grid.rbf.gamma"), ("nod.decoder_grid.smooth=null", "nod.decoder_grid.smooth"),
    ("nod.grid.linear.C=abc", "nod.grid.linear.C"), ("nod.generator.duration_s=-5", "nod.generator.duration_s"),
])
def test_fuzz_regression_nod_nested_mappings(override, key):
    """Values inside the nod settings' mappings raised raw TypeError / ValueError from NodSettings."""
    with pytest.raises(ConfigError) as e:
        compose("evaluate", ["experiment=nod_synthetic", override])
    assert e.value.key == key, str(e.value)


# ---- every key of every typed group: a value of the wrong type and (where a range is declared) one outside it

def _typed_groups():
    """(group key, dataclass, a valid base mapping) of the groups issue 21 typed, with a few others."""
    from nodgaze.adaptation.config import AdaptationConfig
    from nodgaze.core.schemas import PathsConfig, TaskConfig
    from nodgaze.data.tasks import InspectDataTaskConfig
    from nodgaze.headpose.tasks import HeadFusionTaskConfig, IgtTaskConfig
    from nodgaze.nod.config import PoseSequencesData
    from nodgaze.redirection.config import RedirectionConfig
    from nodgaze.synth.eyeimages.tasks import LandmarkGazeTaskConfig

    task = {"name": "t", "fn": "m.f"}
    return [("adaptation", AdaptationConfig, {"components_dir": "c", "redftadap": {"lr_select": [0.1]}}),
            ("redirection", RedirectionConfig, {"net": {}, "data": {}, "optimizer": {}}),
            ("task", TaskConfig, task), ("task", HeadFusionTaskConfig, task), ("task", IgtTaskConfig, task),
            ("task", InspectDataTaskConfig, task), ("task", LandmarkGazeTaskConfig, task),
            ("data", PoseSequencesData, {}),
            ("paths", PathsConfig, {k: "p" for k in ("root_dir", "data_dir", "cache_dir", "log_dir", "output_dir",
                                                     "shared_dir")})]


def _leaves(schema, prefix=""):
    """(dotted field, type hint, rule or None) of every field of ``schema``, nested dataclasses walked."""
    import dataclasses
    import typing

    from nodgaze.core.constraints import constraints_of

    hints = typing.get_type_hints(schema)
    rules = constraints_of(schema, "")
    for f in dataclasses.fields(schema):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            yield from _leaves(hint, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", hint, rules.get(f.name)


def _wrong_type(hint):
    """A value of the wrong type for ``hint`` (None where every YAML scalar would do, e.g. an optional str)."""
    import typing

    args = [a for a in typing.get_args(hint) if a is not type(None)]
    optional = type(None) in typing.get_args(hint)
    base = args[0] if optional and len(args) == 1 else hint
    origin = typing.get_origin(base)
    if base in (int, float):
        return "abc"
    if base is bool:
        return "maybe"
    if origin in (list, typing.List):
        return "abc"
    if origin in (dict, typing.Dict):
        return 3
    return None if not optional else "skip"  # str: null is wrong where the field is not Optional


def _outside(rule):
    from nodgaze.core.constraints import Interval, Options

    if isinstance(rule, Interval):
        return rule.lo - 1 if math.isfinite(rule.lo) else rule.hi * 10
    if isinstance(rule, Options):
        return "nosuch"
    return "skip"  # no range declared


def _nest(dotted: str, value) -> dict:
    out: dict = {}
    node = out
    *parents, last = dotted.split(".")
    for p in parents:
        node = node.setdefault(p, {})
    node[last] = value
    return out


def test_every_key_of_every_typed_group_refuses_a_wrong_value():
    """For each field of each typed group (nested ones included): a value of the wrong type, and one outside
    the field's declared range or choices, is one ConfigError naming the full key (what validate_config runs
    for a typed group at the start of every run: nodgaze.core.config.structured_config)."""
    import typing

    from omegaconf import OmegaConf

    from nodgaze.core.config import structured_config

    checked = 0
    for group, schema, base in _typed_groups():
        structured_config(schema, base, group)  # the base itself is valid
        for dotted, hint, rule in _leaves(schema):
            key = f"{group}.{dotted}"
            bad = [v for v in (_wrong_type(hint), _outside(rule)) if v != "skip"]
            for value in bad:
                is_list = typing.get_origin(hint) in (list, typing.List) or any(
                    typing.get_origin(a) in (list, typing.List) for a in typing.get_args(hint))
                if value is not None and value != "abc" and is_list:
                    value = [value]
                cfg = OmegaConf.merge(OmegaConf.create(base), _nest(dotted, value))
                with pytest.raises(ConfigError) as e:
                    structured_config(schema, cfg, group)
                assert e.value.key == key, (key, value, str(e.value))
                assert any(w in str(e.value) for w in ("must ", "expected ")), str(e.value)
                checked += 1
    assert checked > 60, checked
