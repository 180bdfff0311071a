"""The typed schemas of the groups every entry point has: ``task`` (its base) and ``paths``.

Every group's dataclass holds the defaults; its YAML file is a diff of it (``defaults: [<schema>, _self_]``),
the rule of every typed group (docs/ARCHITECTURE.md "Defaults live in one place"). A range or a choice is
declared beside the fields, in the class's ``_parameter_constraints`` (:mod:`nodgaze.core.constraints`),
and checked once when a run starts (:func:`nodgaze.core.config.check_dataclass`). The schemas are
registered in Hydra's ConfigStore by :func:`nodgaze.configs.register_configs`.

A task with settings of its own subclasses :class:`TaskConfig` beside its task function
(``nodgaze.headpose.tasks.HeadFusionTaskConfig``, ...); a task without settings uses :class:`TaskConfig`.
"""

from __future__ import annotations

from dataclasses import dataclass

from omegaconf import MISSING

__all__ = ["TaskConfig", "PathsConfig"]


@dataclass
class TaskConfig:
    """The ``task`` group (``conf/task/<name>.yaml``): which task function a run calls."""

    name: str = MISSING  # the task's name (set by its YAML file)
    fn: str = MISSING  # dotted path of ``fn(cfg, writer) -> dict`` (set by its YAML file)


@dataclass
class PathsConfig:
    """The ``paths`` group (``conf/paths/default.yaml``): where a run reads and writes."""

    # PROJECT_ROOT is set by the root shims to the repository folder, so runs work from any cwd
    root_dir: str = "${oc.env:PROJECT_ROOT,.}"
    data_dir: str = "${paths.root_dir}/data"
    cache_dir: str = "${paths.data_dir}/cache"
    log_dir: str = "${paths.root_dir}/outputs"
    output_dir: str = "${hydra:runtime.output_dir}"
    # the real models and sample files (UnityEyes assets, SFM face model, fixtures); read, never copied
    shared_dir: str = "${oc.env:NODGAZE_SHARED,${paths.root_dir}/../shared}"
