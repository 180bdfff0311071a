"""The typed config schemas, registered in Hydra's ConfigStore (called by ``train.py``, ``evaluate.py``
and the tests before Hydra composes).

A YAML file of a group extends its schema (``defaults: [<schema>, _self_]``), so the defaults live in
the dataclass only and a wrong key or a value of the wrong type fails when the job starts, with the
full config path and, for a choice, the allowed values.

| group | schema | dataclass |
| --- | --- | --- |
| ``headpose`` | ``tracker_schema`` | :class:`nodgaze.headpose.tracker.TrackerConfig` |
| ``data`` | ``rgbd_synthetic_schema`` | :class:`nodgaze.headpose.io.sequences.SyntheticSequences` |
| ``data`` | ``biwi_schema`` | :class:`nodgaze.headpose.io.sequences.BiwiSequences` |
| ``data`` | ``rgbd_folder_schema`` | :class:`nodgaze.headpose.io.sequences.RGBDFolderSequences` |
| ``eyes`` | ``eye_set_schema`` | :class:`nodgaze.synth.eyes.tasks.EyeSetConfig` |
| ``analysis`` | ``analysis_schema`` | :class:`nodgaze.analysis.config.AnalysisConfig` |

The other groups are checked by :func:`nodgaze.core.config.validate_config` when a run starts: a
``_target_`` node against the target's signature and annotations, a plain group (:data:`PLAIN_GROUPS`)
against its own YAML file; both with the ranges of :data:`BOUNDS` and the choices of :data:`CHOICES`
(looked up as ``<_target_>.<parameter>``, then ``<full key>``, then ``<parameter>``). A range is the
method's (a size is at least 1, a probability within [0, 1)) and an upper cap a run on any machine
stays under (a size of 1e12 is refused before anything allocates it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

__all__ = ["register_configs", "Bound", "BOUNDS", "CHOICES", "FORWARDS", "PLAIN_GROUPS", "TOP_LEVEL"]


@dataclass(frozen=True)
class Bound:
    """A closed (or, with ``lo_open`` / ``hi_open``, open) interval for a number or each item of a list."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, v) -> bool:
        v = float(v)
        return (v > self.lo if self.lo_open else v >= self.lo) and (v < self.hi if self.hi_open else v <= self.hi)

    def describe(self) -> str:
        def f(x):
            return "inf" if math.isinf(x) else f"{x:g}"

        return f"in {'(' if self.lo_open else '['}{f(self.lo)}, {f(self.hi)}{')' if self.hi_open else ']'}"


BIG = 1e9  # the cap of a count (samples, pairs, epochs): more than any run here, less than an overflow
SIZE = Bound(1, BIG)
COUNT0 = Bound(0, BIG)
POSITIVE = Bound(0, math.inf, lo_open=True)
NONNEG = Bound(0, math.inf)
UNIT = Bound(0, 1)
ANGLE = Bound(0, 89, lo_open=True)

BOUNDS: dict[str, Bound] = {
    # loader and split sizes
    "batch_size": Bound(1, 1_000_000), "num_workers": Bound(0, 256), "mix_m": Bound(1, 1_000_000),
    "val_subjects": Bound(0, 100_000), "test_subjects": Bound(0, 100_000), "split_seed": Bound(0, 2**32 - 1),
    "seed": Bound(0, 2**32 - 1), "fold": Bound(0, 100_000), "num_folds": Bound(2, 100_000),
    "blur_sigma": Bound(0, 100, lo_open=True),
    # rendered / built sets
    "num_subjects": Bound(1, 100_000), "samples_per_subject": SIZE, "num_samples": SIZE,
    "height": Bound(4, 4096), "width": Bound(4, 4096), "image_hw": Bound(4, 4096),
    "gaze_range_deg": ANGLE, "head_range_deg": Bound(0, 89), "frontal_tol_deg": Bound(0, 90),
    "eye_width_frac": Bound(0, 1, lo_open=True), "n_components": Bound(1, 36), "supersample": Bound(1, 16),
    "num_groups": Bound(2, BIG), "group_size": Bound(2, 100_000), "num_pairs": SIZE, "val_pairs": SIZE,
    "val_groups": Bound(1, BIG),
    # networks and losses
    "in_channels": Bound(1, 16), "channels": Bound(1, 4096), "hidden": Bound(1, 65_536),
    "geo_hidden": Bound(1, 65_536), "cond_features": Bound(1, 4096), "pool_after": Bound(0, 3),
    "dropout": Bound(0, 1, hi_open=True), "w_l": Bound(0, 1e6), "w_g": Bound(0, 1e6), "seg_weight": Bound(0, 1e6),
    "num_logged_images": Bound(0, 10_000), "nodgaze.gaze.gazenet.GazeNet.width": Bound(0, 16, lo_open=True),
    "blocks": Bound(1, 16),
    # optimisation and schedules
    "lr": Bound(0, 10, lo_open=True), "weight_decay": UNIT, "momentum": UNIT, "T_max": Bound(1, BIG),
    "epochs": COUNT0, "epochs_mixed": COUNT0, "epochs_original": COUNT0, "max_epochs": Bound(-1, BIG),
    "min_epochs": COUNT0, "patience": COUNT0, "log_every_n_steps": Bound(1, BIG),
    "check_val_every_n_epoch": Bound(1, BIG), "every_n_epochs": COUNT0, "save_top_k": Bound(-1, BIG),
    "max_depth": Bound(-1, 100), "num_nodes": Bound(1, 100_000),
    # adaptation (thesis §6.6)
    "ns": Bound(1, 100_000), "rounds": Bound(1, 100_000), "t": Bound(0, 100_000), "t_curve": Bound(0, 100_000),
    "select_rounds": Bound(1, 100_000), "ridge": NONNEG, "C": POSITIVE, "epsilon": NONNEG,
    "cycle_every": Bound(1, 1000), "achieved_pairs": Bound(1, 1_000_000), "lr_extend": Bound(0, 100), "gaze_lr": Bound(0, 10, lo_open=True), "gamma_extend": Bound(0, 100),
    "gamma_factor": POSITIVE, "C_select": POSITIVE, "gamma_factor_select": POSITIVE,
    # task settings
    "flush_every": Bound(1, BIG), "video_every": Bound(1, BIG), "num_images": Bound(0, 100_000),
    "every": Bound(1, BIG), "min_points": Bound(3, 68), "max_rmse_mm": POSITIVE,
    "annotation_noise_px": Bound(0, 1000), "synthetic_norm_eye_widths": Bound(0, 100, lo_open=True),
    # nod settings (thesis ch. 4): the nested mappings' items by name, the rest checked by NodSettings
    "nodgaze.nod.config.NodSettings.eps": POSITIVE, "nodgaze.nod.config.NodSettings.d_max": POSITIVE,
    "nod.generator.duration_s": POSITIVE, "nod.generator.n_persons": Bound(1, 100_000),
    "nod.grid.linear.C": POSITIVE, "nod.grid.rbf.C": POSITIVE, "nod.grid.rbf.gamma": POSITIVE,
    "nod.decoder_grid.smooth": Bound(1, 10_000), "nod.decoder_grid.threshold_on": Bound(-1e6, 1e6),
    "nod.decoder_grid.threshold_off": Bound(-1e6, 1e6),
}


def _readers():
    from nodgaze.data.sources import READERS

    return tuple(sorted(READERS))


def _accelerators():
    from lightning.pytorch.accelerators import AcceleratorRegistry

    return ("auto", "gpu", *sorted(AcceleratorRegistry.available_accelerators()))


def _strategies():
    from lightning.pytorch.strategies import StrategyRegistry

    return ("auto", *sorted(StrategyRegistry.available_strategies()))


def _adaptation_methods():
    from nodgaze.adaptation.tasks import METHODS

    return METHODS


_REFINE = ("none", "histeq", "blur")
_DOMAINS = ("synthetic", "real_like")

#: allowed values (a tuple, or a function giving them): by ``<_target_>.<parameter>``, full key, or name
CHOICES: dict[str, tuple | Callable[[], tuple]] = {
    "nodgaze.data.GazeDataModule.protocol": ("random", "loso", "kfold", "test_only"),
    "nodgaze.data.GazeDataModule.refine": _REFINE,
    "nodgaze.data.GazeDataModule.val_from": ("source", "test_source"),
    "nodgaze.data.GazeDataModule.on_error": ("raise", "skip"),
    "nodgaze.data.GazeDataModule.real_feeds": ("gaze", "landmarks"),
    "nodgaze.data.GazeDataModule.synthetic_feeds": ("gaze", "landmarks"),
    "nodgaze.data.sources.load_dataset.name": _readers,
    "nodgaze.data.sources.load_dataset.on_error": ("raise", "skip"),
    "nodgaze.data.sources.load_dataset.verify": ("fast", "full"),
    "nodgaze.synth.eyes.make_gaze_set.domain": _DOMAINS,
    "nodgaze.synth.eyes.make_gaze_set.antialias": ("adaptive", "uniform"),
    "nodgaze.synth.eyes.make_gaze_set.person_effects": ("physical", "linear"),
    "nodgaze.redirection.data.render_groups.domain": _DOMAINS,
    "nodgaze.redirection.data.render_groups.refine": _REFINE,
    "nodgaze.redirection.net.RedirectionNet.padding": ("border", "zeros"),
    "redirection.domain_adaptation.cycle_params": ("all", "deep"),
    "nodgaze.gaze.clgm.load_or_build.source": ("renderer", "unityeyes"),
    "lightning.pytorch.trainer.Trainer.accelerator": _accelerators,
    "lightning.pytorch.trainer.Trainer.strategy": _strategies,
    "lightning.pytorch.callbacks.ModelCheckpoint.mode": ("min", "max"),
    "lightning.pytorch.callbacks.EarlyStopping.mode": ("min", "max"),
    "adaptation.methods": _adaptation_methods,
    "adaptation.dg.mode": ("continuous", "discrete"),
    "iris.mode": ("gi4e", "synthetic"),
    "task.align": ("eyeball", "lid_center"),
}


def _params_of(*targets: str) -> dict:
    from nodgaze.core.config import _signature

    out: dict = {}
    for t in targets:
        out.update(_signature(t)[1])
    return out


def _render_params(node) -> dict:  # noqa: ARG001 — FORWARDS signature
    import inspect

    from nodgaze.synth.eyes.effects import EFFECT_KEYS

    return {**_params_of("nodgaze.synth.eyes.dataset.render_samples"),
            **{k: (inspect.Parameter.empty, None) for k in EFFECT_KEYS}}


#: a target's ``**kwargs`` and where they go: node -> {parameter: (annotation, default)} they may be
FORWARDS: dict[str, Callable] = {
    "nodgaze.gaze.clgm.load_or_build": lambda node: _params_of("nodgaze.gaze.clgm.normalise_config"),
    "nodgaze.synth.eyes.make_gaze_set": _render_params,
    "nodgaze.synth.eyes.dataset.make_gaze_set": _render_params,
    "nodgaze.redirection.data.render_groups": _render_params,
    # Lightning hands the logger's extra keywords to tensorboard's SummaryWriter
    "lightning.pytorch.loggers.TensorBoardLogger": lambda node: _params_of("torch.utils.tensorboard.writer.SummaryWriter"),
}


def _reader_of(node):
    from nodgaze.data.sources import READERS

    name = node.get("name")
    return READERS.get(name) if isinstance(name, str) else None


#: a target's mapping parameter whose keys are another function's keywords: parameter -> node -> dotted target
NESTED: dict[str, dict[str, Callable]] = {
    "nodgaze.data.sources.load_dataset": {"reader": _reader_of, "overrides": _reader_of},
}

#: groups without ``_target_`` whose YAML file is their schema (nodgaze.core.config.check_plain_node)
PLAIN_GROUPS = ("task", "paths", "adaptation", "redirection", "data")

#: groups that are a mapping of named ``_target_`` nodes (or null to drop one)
NAMED_GROUPS = ("callbacks", "logger")

#: sections an experiment adds beside the groups: their keys and the type of each (a value of that type)
SECTIONS = {
    "iris": {"mode": "gi4e", "synthetic_norm_eye_widths": 2.0},
    "requires": {"name": "", "layout": "", "command": "", "instead": ""},
}


def _nod_settings(node) -> None:
    from omegaconf import OmegaConf

    from nodgaze.nod.config import nod_settings

    nod_settings(OmegaConf.create({"nod": OmegaConf.to_container(node, resolve=True)}))


#: targets that check their own settings (nested mappings the signature cannot see): node -> None or raise
SELF_CHECKS: dict[str, Callable] = {"nodgaze.nod.config.NodSettings": _nod_settings}

#: top-level keys: (type, extra rule)
TOP_LEVEL = {"seed": ("int", BOUNDS["seed"]), "train": ("bool", None), "test": ("bool", None),
             "skip_finished": ("bool", None), "task_name": ("str", None), "optimized_metric": ("str", None),
             "ckpt_path": ("str", None), "tags": ("list", None)}

_DONE = False


def register_configs() -> None:
    """Store every schema once per process (idempotent)."""
    global _DONE
    if _DONE:
        return
    import warnings

    from hydra.core.config_store import ConfigStore

    # conf/hydra/launcher/{joblib,submitit_slurm,submitit_local}.yaml give the launcher plugins' options this
    # project's defaults and are validated against the plugins' schemas of the same names (typos fail at
    # start); Hydra 1.3 warns on every such match
    warnings.filterwarnings("ignore", message=r"\s*'hydra/launcher/\w+' is validated against ConfigStore schema",
                            category=UserWarning)

    from nodgaze.analysis.config import AnalysisConfig
    from nodgaze.headpose.io.sequences import BiwiSequences, RGBDFolderSequences, SyntheticSequences
    from nodgaze.headpose.tracker import TrackerConfig
    from nodgaze.synth.eyes.tasks import EyeSetConfig

    cs = ConfigStore.instance()
    cs.store(group="headpose", name="tracker_schema", node=TrackerConfig)
    cs.store(group="data", name="rgbd_synthetic_schema", node=SyntheticSequences)
    cs.store(group="data", name="biwi_schema", node=BiwiSequences)
    cs.store(group="data", name="rgbd_folder_schema", node=RGBDFolderSequences)
    cs.store(group="eyes", name="eye_set_schema", node=EyeSetConfig)
    cs.store(group="analysis", name="analysis_schema", node=AnalysisConfig)
    _DONE = True
