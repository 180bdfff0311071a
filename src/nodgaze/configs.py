"""The config registry: the typed schemas of the groups, registered in Hydra's ConfigStore, and the one
way to compose a config outside a run (:func:`compose`). It stands above every domain (it imports their
schemas) and below the entry points only: ``train.py``, ``evaluate.py``, ``analyze.py`` and the tests call
:func:`register_configs` before Hydra composes. Nothing of the package imports it.

A YAML file of a typed group extends its schema (``defaults: [<schema>, _self_]``), so the defaults live in
the dataclass only and a wrong key or a value of the wrong type fails when the job starts, with the full
config path and, for a choice, the allowed values.

| group | schema | dataclass |
| --- | --- | --- |
| ``headpose`` | ``tracker_schema`` | :class:`nodgaze.headpose.tracker.TrackerConfig` |
| ``data`` | ``rgbd_synthetic_schema`` | :class:`nodgaze.headpose.io.sequences.SyntheticSequences` |
| ``data`` | ``biwi_schema`` | :class:`nodgaze.headpose.io.sequences.BiwiSequences` |
| ``data`` | ``rgbd_folder_schema`` | :class:`nodgaze.headpose.io.sequences.RGBDFolderSequences` |
| ``eyes`` | ``eye_set_schema`` | :class:`nodgaze.synth.eyeimages.tasks.EyeSetConfig` |
| ``analysis`` | ``analysis_schema`` | :class:`nodgaze.analysis.config.AnalysisConfig` |
| ``adaptation`` | ``adaptation_schema`` | :class:`nodgaze.adaptation.config.AdaptationConfig` |
| ``redirection`` | ``redirection_schema`` | :class:`nodgaze.redirection.config.RedirectionConfig` (``net``, ``data``, ``optimizer``: ``_target_`` nodes) |
| ``task`` | ``task_schema`` | :class:`nodgaze.core.schemas.TaskConfig` (a task without settings) |
| ``task`` | ``headfusion_schema``, ``igt_schema`` | :class:`nodgaze.headpose.tasks.HeadFusionTaskConfig`, ``IgtTaskConfig`` |
| ``task`` | ``inspect_data_schema`` | :class:`nodgaze.data.tasks.InspectDataTaskConfig` |
| ``task`` | ``landmark_gaze_correlation_schema`` | :class:`nodgaze.synth.eyeimages.tasks.LandmarkGazeTaskConfig` |
| ``data`` | ``pose_sequences_schema`` | :class:`nodgaze.nod.config.PoseSequencesData` |
| ``paths`` | ``paths_schema`` | :class:`nodgaze.core.schemas.PathsConfig` |
| ``iris`` (``experiment=iris_*``) | ``iris_schema`` | :class:`nodgaze.gaze.tasks.IrisConfig` |
| ``realism`` (``experiment=realism_test``) | ``realism_schema`` | :class:`nodgaze.redirection.realism.RealismConfig` |
| ``nod`` | ``estimator_defaults`` | the nod estimators' signatures, :func:`nodgaze.nod.config.estimator_defaults` (an untyped node: ``NodSettings`` is the ``_target_`` that checks it) |

A schema's name never equals a YAML file of its group (``<name>_schema``), so Hydra matches nothing by name
and prints no "automatic schema matching" warning. The ranges of a typed group sit beside its fields
(``_parameter_constraints``) and are checked by :func:`nodgaze.core.config.validate_config` when a run
starts, like every other value: with the constraints that each component declares beside itself
(:mod:`nodgaze.core.constraints`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from hydra import compose as _compose
from hydra import initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import HydraException
from omegaconf import OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from nodgaze.adaptation.config import AdaptationConfig
from nodgaze.analysis.config import AnalysisConfig
from nodgaze.core.config import config_error, conf_dir, validate_config
from nodgaze.core.errors import ConfigError
from nodgaze.core.schemas import PathsConfig, TaskConfig
from nodgaze.data.tasks import InspectDataTaskConfig
from nodgaze.gaze.tasks import IrisConfig
from nodgaze.headpose.io.sequences import BiwiSequences, RGBDFolderSequences, SyntheticSequences
from nodgaze.headpose.tasks import HeadFusionTaskConfig, IgtTaskConfig
from nodgaze.headpose.tracker import TrackerConfig
from nodgaze.nod.config import PoseSequencesData, estimator_defaults
from nodgaze.redirection.config import RedirectionConfig
from nodgaze.redirection.realism import RealismConfig
from nodgaze.synth.eyeimages.tasks import EyeSetConfig, LandmarkGazeTaskConfig

__all__ = ["register_configs", "compose"]

_DONE = False


def register_configs() -> None:
    """Store every schema once per process (idempotent)."""
    global _DONE
    if _DONE:
        return
    cs = ConfigStore.instance()
    cs.store(group="headpose", name="tracker_schema", node=TrackerConfig)
    cs.store(group="data", name="rgbd_synthetic_schema", node=SyntheticSequences)
    cs.store(group="data", name="biwi_schema", node=BiwiSequences)
    cs.store(group="data", name="rgbd_folder_schema", node=RGBDFolderSequences)
    cs.store(group="eyes", name="eye_set_schema", node=EyeSetConfig)
    cs.store(group="analysis", name="analysis_schema", node=AnalysisConfig)
    cs.store(group="nod", name="estimator_defaults", node=estimator_defaults())
    cs.store(group="adaptation", name="adaptation_schema", node=AdaptationConfig)
    cs.store(group="redirection", name="redirection_schema", node=RedirectionConfig)
    cs.store(group="task", name="task_schema", node=TaskConfig)
    cs.store(group="task", name="headfusion_schema", node=HeadFusionTaskConfig)
    cs.store(group="task", name="igt_schema", node=IgtTaskConfig)
    cs.store(group="task", name="inspect_data_schema", node=InspectDataTaskConfig)
    cs.store(group="task", name="landmark_gaze_correlation_schema", node=LandmarkGazeTaskConfig)
    cs.store(group="data", name="pose_sequences_schema", node=PoseSequencesData)
    cs.store(group="paths", name="paths_schema", node=PathsConfig)
    cs.store(group="iris", name="iris_schema", node=IrisConfig)
    cs.store(group="realism", name="realism_schema", node=RealismConfig)
    _DONE = True


def compose(config_name: str = "train", overrides: Sequence[str] = (), validate: bool = True, output_dir=None,
            choices: dict | None = None):
    """A config composed as ``train.py`` / ``evaluate.py`` compose it (conf/, typed schemas registered),
    and :func:`validate_config` passed; ``paths.output_dir`` is ``output_dir`` (default: the folder the
    run would write to, ``hydra.run.dir``), so interpolations resolve outside a run; ``choices`` (a dict)
    receives Hydra's group options, for a later :func:`validate_config` of a changed copy.

    Hydra's override errors (an unknown key, a value a typed group refuses, a bad override string)
    become :class:`ConfigError` naming the key; an unknown key lists the keys its parent has.
    """
    d = conf_dir()
    if d is None:
        raise ConfigError("conf", "the repository's conf/ folder was not found (set PROJECT_ROOT)")
    os.environ.setdefault("PROJECT_ROOT", str(d.parent))
    register_configs()
    overrides = list(overrides)

    def run(ovr):
        GlobalHydra.instance().clear()
        try:
            with initialize_config_dir(config_dir=str(d), version_base="1.3"):
                return _compose(config_name=config_name, overrides=ovr, return_hydra_config=True)
        finally:
            GlobalHydra.instance().clear()

    try:
        cfg = run(overrides)
    except (HydraException, OmegaConfBaseException, ValueError) as e:
        raise _composition_error(e, overrides, run) from None
    picked = dict(cfg.hydra.runtime.choices) if "hydra" in cfg else {}
    if choices is not None:  # the caller's dict receives the group options (group -> option)
        choices.update(picked)
    with open_dict(cfg):
        if "hydra" in cfg and "paths" in cfg:  # outside a run: the folder the run would write to
            cfg.paths.output_dir = str(output_dir) if output_dir is not None else cfg.hydra.run.dir
        cfg.pop("hydra", None)
    if validate:
        validate_config(cfg, picked)
    return cfg


def _composition_error(e: Exception, overrides: list[str], run) -> ConfigError:
    """A ConfigError from a Hydra composition failure (see :func:`compose`)."""
    chain, c = [], e
    while c is not None:
        chain.append(c)
        c = c.__cause__ or c.__context__
    for c in chain:
        if isinstance(c, OmegaConfBaseException) and getattr(c, "full_key", None):
            err = config_error(c, "")
            msg = str(getattr(c, "msg", None) or c).splitlines()[0]
            if "not in struct" in msg or "not in" in msg:
                return ConfigError(err.key, _with_siblings(err.key, msg, overrides, run))
            return err
    lines = [ln.strip() for ln in str(e).split("Config search path")[0].splitlines() if ln.strip()]
    text = "; ".join(lines[:1] + [" ".join(lines[1:])] if len(lines) > 1 else lines) or type(e).__name__
    for o in overrides:  # a parse error or a missing group option names the override
        key = o.lstrip("+~").split("=", 1)[0]
        if key and key in str(e):
            return ConfigError(key, text)
    return ConfigError("overrides", text)


def _with_siblings(key: str, msg: str, overrides: list[str], run) -> str:
    """``msg`` + the keys the parent of ``key`` has (composed without the offending override)."""
    parent = key.rsplit(".", 1)[0] if "." in key else ""
    rest = [o for o in overrides if o.lstrip("+~").split("=", 1)[0] != key]
    try:
        base = run(rest)
        node = OmegaConf.select(base, parent) if parent else base
        keys = [str(k) for k in node.keys() if not str(k).startswith("_")] if hasattr(node, "keys") else []
    except Exception:  # noqa: BLE001 — only an addition to the message
        keys = []
    return f"{msg}; {parent or 'the config'} has: {', '.join(keys)}" if keys else msg
