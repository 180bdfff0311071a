"""The ``nod:`` config group as typed dataclasses built by ``hydra.utils.instantiate`` (docs/nod.md, "Config").

One place per default: the estimators' parameters (``m``, ``half_window``, ``eps``, ``neg_ratio``, the grid,
the CNN's ``nod.cnn`` ...) default to their signatures (:class:`~nodgaze.nod.features.PoseFeatures`,
:class:`~nodgaze.nod.detector.NodDetector`, :class:`~nodgaze.nod.temporal.TemporalNodDetector`), which
:func:`estimator_defaults` reads and the config registry stores as the ``nod/estimator_defaults`` node;
``conf/nod/default.yaml`` (``_target_: nodgaze.nod.config.NodSettings``) starts from that node
(``defaults: [estimator_defaults, _self_]``) and holds every other default of the nod experiments (the
protocols, the generator); ``conf/nod/<name>.yaml`` are diffs of it and the experiments pick one
(``- /nod: synthetic``). :func:`nod_settings` instantiates ``cfg.nod``: an unknown key or a bad value raises
:class:`~nodgaze.core.errors.ConfigError` naming the config path (``nod.kernels``, ``nod.generator.setting``)
and the allowed values, before any work starts. The dataclasses carry no defaults of their own.
"""

from __future__ import annotations

import copy
import inspect
import zlib
from dataclasses import dataclass, fields
from typing import Optional

from hydra.errors import InstantiationException
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from nodgaze.core.errors import ConfigError
from nodgaze.core.constraints import BIG, POSITIVE, Interval, Options, validate_parameters
from nodgaze.nod.augment import Augment
from nodgaze.nod.detector import DEFAULT_GRID, NodDetector
from nodgaze.nod.features import FEATURE_SETS
from nodgaze.nod.temporal import TemporalNodDetector
from nodgaze.synth.motion.noise_presets import NOISE_PRESETS
from nodgaze.synth.motion.settings import GENERATOR_SETTINGS, setting_config

__all__ = ["NodSettings", "GeneratorSettings", "PoseSequencesData", "nod_settings", "check_keys", "estimator_defaults"]


@dataclass
class PoseSequencesData:
    """The ``data=pose_sequences`` choice (``conf/data/pose_sequences.yaml`` is a diff of it): a folder of
    ``<name>.pose.csv`` + ``<name>.gestures.csv`` pairs (docs/conventions.md), optional ``manifest.csv``
    (file,person), that the nod tasks read."""

    root: Optional[str] = None  # the folder; null: the task's synthetic conversations (nod.source) or an error


KERNELS = ("linear", "rbf")
SOURCES = ("folder", "synthetic")


def _WHOLE(lo: int) -> Interval:  # noqa: N802 — reads as a constant in the table below
    return Interval(lo, BIG, integer=True)


def _req(ok: bool, key: str, msg: str) -> None:
    if not ok:
        raise ConfigError(key, msg)


def check_keys(node, cls, path: str) -> None:
    """Unknown keys of a mapping destined for dataclass ``cls`` -> ConfigError listing the allowed keys."""
    allowed = {f.name for f in fields(cls)}
    for k in node:
        if k not in allowed and not str(k).startswith("_"):
            raise ConfigError(f"{path}.{k}", f"unknown key; allowed: {sorted(allowed)}")


@dataclass
class GeneratorSettings:
    """``nod.generator``: the embedded synthetic conversations (:mod:`nodgaze.synth.motion`)."""

    n_persons: int
    duration_s: float
    seed: int
    setting: str            # a named generator setting, nodgaze.synth.motion.settings.GENERATOR_SETTINGS
    noise: str | None       # tracker-noise preset, None = the setting's
    params: dict            # MotionConfig field overrides on top of the setting

    def __post_init__(self):
        p = "nod.generator"
        _req(isinstance(self.n_persons, int) and self.n_persons >= 2, f"{p}.n_persons",
             f"must be an integer >= 2, got {self.n_persons!r}")
        _req(float(self.duration_s) >= 20, f"{p}.duration_s", f"must be >= 20 s, got {self.duration_s!r}")
        _req(self.setting in GENERATOR_SETTINGS, f"{p}.setting",
             f"must be one of {sorted(GENERATOR_SETTINGS)}, got {self.setting!r}")
        _req(self.noise is None or self.noise in NOISE_PRESETS, f"{p}.noise",
             f"must be null or one of {sorted(NOISE_PRESETS)}, got {self.noise!r}")
        self.params = dict(self.params or {})
        self.motion_config()  # unknown or bad generator parameters fail here, at start

    def motion_config(self, setting: str | None = None):
        """The :class:`~nodgaze.synth.motion.MotionConfig` of ``setting`` (default: ``self.setting``)."""
        try:
            return setting_config(setting or self.setting, duration_s=float(self.duration_s), noise=self.noise,
                                  params=self.params)
        except (TypeError, ValueError) as e:
            key = "noise" if "noise" in str(e) else "params"
            raise ConfigError(f"nod.generator.{key}", str(e)) from None

    def seed_for(self, setting: str) -> int:
        """Seed of one setting's persons: ``seed`` for ``self.setting``, a stable derivation otherwise, so
        that persons of different settings are different people."""
        return int(self.seed) if setting == self.setting else int(self.seed) + zlib.crc32(setting.encode()) % 100_000


@dataclass
class NodSettings:
    """``nod:`` — detector, decoding, protocols and task inputs (values and their thesis sections:
    conf/nod/default.yaml)."""

    _parameter_constraints = {
        "source": Options(SOURCES), "m": _WHOLE(1), "half_window": _WHOLE(2), "sigma": POSITIVE, "fps": POSITIVE,
        "feature_sets": Options(tuple(FEATURE_SETS)), "kernels": Options(tuple(KERNELS)),
        "primary_features": Options(tuple(FEATURE_SETS)), "primary_kernel": Options(tuple(KERNELS)),
        "cv": _WHOLE(2), "neg_ratio": POSITIVE, "transition": _WHOLE(0), "min_len": _WHOLE(1), "max_pos": _WHOLE(10),
        "positives": Options(("obvious", "all")),  # obvious gestures only (thesis §4.5.6) or subtle ones too
        "smooth": _WHOLE(1), "decoder_overlaps": Interval(0, 1, hi_open=True), "thresholds": Interval(0, 1, hi_open=True),
        "viewpoint_axes": Options(("pitch", "roll")), "eps": POSITIVE, "d_max": POSITIVE, "max_gap": _WHOLE(0),
        "holdout_settings": Options(lambda: tuple(sorted(GENERATOR_SETTINGS))), "person_folds": _WHOLE(2),
        "fold": _WHOLE(0), "learned": Options(("cnn",)),
        "generator": {"duration_s": POSITIVE, "n_persons": Interval(1, 100_000)},
        "grid": {"linear": {"C": POSITIVE}, "rbf": {"C": POSITIVE, "gamma": POSITIVE}},
        "decoder_grid": {"smooth": Interval(1, 10_000), "threshold_on": Interval(-1e6, 1e6),
                         "threshold_off": Interval(-1e6, 1e6)},
    }

    @classmethod
    def _check_config_node(cls, node) -> None:
        """The config check's hook (nodgaze.core.constraints): the whole ``nod`` node built as a run builds it."""
        nod_settings(OmegaConf.create({"nod": OmegaConf.to_container(node, resolve=True)}))

    source: str
    generator: GeneratorSettings
    input: str | None
    model: str | None
    train_root: str | None
    test_root: str | None
    export: str | None
    m: int
    half_window: int
    sigma: float | None
    eps: float
    d_max: float
    max_gap: int
    fps: float
    feature_sets: tuple
    kernels: tuple
    primary_features: str
    primary_kernel: str
    grid: dict
    cv: int
    neg_ratio: float
    transition: int
    min_len: int
    max_pos: int
    positives: str
    augment: dict
    smooth: int
    threshold_on: float
    threshold_off: float
    decoder_grid: dict
    decoder_overlaps: tuple
    thresholds: tuple
    viewpoint_angles: tuple
    viewpoint_axes: tuple
    holdout_settings: tuple
    person_folds: int
    learned: tuple
    cnn: dict
    shake: bool
    online: bool
    save_model: bool
    plots: bool
    random_state: int
    gaze_features: bool = False  # the gaze-stability columns join the features (docs/nod.md "Gaze as a nod feature")
    fold: int | None = None  # nod_loso: run only this leave-one-person-out fold (persons sorted), one per sweep job

    def __post_init__(self):
        for k in ("feature_sets", "kernels", "thresholds", "viewpoint_angles", "viewpoint_axes", "holdout_settings",
                  "learned", "decoder_overlaps"):
            setattr(self, k, tuple(getattr(self, k) or ()))
        self.grid = {k: {kk: list(vv) for kk, vv in dict(v).items()} for k, v in dict(self.grid).items()}
        self.decoder_grid = {k: list(v) for k, v in dict(self.decoder_grid or {}).items()}
        self.cnn = dict(self.cnn or {})
        self.augment = dict(self.augment or {})
        if isinstance(self.generator, dict):
            check_keys(self.generator, GeneratorSettings, "nod.generator")
            self.generator = GeneratorSettings(**self.generator)
        self.validate()

    def validate(self) -> None:
        def req(ok, key, msg):
            _req(ok, f"nod.{key}", msg)

        validate_parameters(self, "nod")  # the ranges and choices declared above; below what they cannot say
        req(len(self.feature_sets) > 0, "feature_sets", "must not be empty")
        req(len(self.kernels) > 0, "kernels", "must not be empty")
        req(self.m <= 2 * self.half_window, "m", f"must be <= the window length 2*half_window, got {self.m}")
        req(all(k in self.grid and len(self.grid[k].get("C", [])) > 0 for k in set(self.kernels) | {self.primary_kernel}),
            "grid", "needs a non-empty C list for every kernel")
        req(all(len(self.grid[k].get("gamma", [])) > 0 for k in self.grid if k == "rbf"), "grid", "rbf needs gamma values")

        try:
            Augment(**self.augment)
        except (TypeError, ValueError) as e:
            raise ConfigError("nod.augment", f"{e} (keys: copies, time_warp, amp_scale, axis_jitter_deg)") from None
        req(float(self.threshold_off) <= float(self.threshold_on), "threshold_off",
            f"must be <= nod.threshold_on ({self.threshold_on}), got {self.threshold_off}")
        req(set(self.decoder_grid) <= {"smooth", "threshold_on", "threshold_off"}, "decoder_grid",
            f"keys must be among [smooth, threshold_on, threshold_off], got {sorted(self.decoder_grid)}")
        req(len(self.decoder_overlaps) > 0, "decoder_overlaps", "must be a non-empty list of overlaps in [0, 1)")
        req(0.1 in [float(t) for t in self.thresholds], "thresholds", "must include the thesis's 0.1")

        cnn_keys = set(inspect.signature(TemporalNodDetector).parameters) - {"m", "max_gap", "fps", "transition",
                                                                            "min_len", "random_state", "classes",
                                                                            "positives"}
        req(set(self.cnn) <= cnn_keys, "cnn", f"keys must be among {sorted(cnn_keys)}, got {sorted(self.cnn)}")

    def _shared(self, cls, skip=()) -> dict:
        """These settings' values of every parameter of ``cls`` that is also a setting (by name)."""
        names = {f.name for f in fields(self)}
        return {k: getattr(self, k) for k in inspect.signature(cls).parameters if k in names and k not in skip}

    def temporal_detector(self, **kw):
        """A :class:`~nodgaze.nod.temporal.TemporalNodDetector` with these settings (``nod.cnn`` + ``kw``)."""
        # nod.augment is the SVMs' sequence augmentation (the CNN's own is nod.cnn.augment); the CNN keeps its own
        # decoder defaults (the nod_crossgen protocol chooses them), as before
        args = {**self._shared(TemporalNodDetector, skip=_CNN_OWN + ("smooth", "threshold_on", "threshold_off")),
                **self.cnn, **kw}
        return TemporalNodDetector(**args)

    def detector(self, features: str | None = None, kernel: str | None = None, **kw):
        """A :class:`~nodgaze.nod.detector.NodDetector` with these settings (``kw`` overrides)."""
        args = {**self._shared(NodDetector, skip=("augment",)), "features": features or self.primary_features,
                "kernel": kernel or self.primary_kernel,
                "augment": dict(self.augment) if int(self.augment.get("copies", 0)) > 0 else None,
                "gaze": bool(self.gaze_features)}
        args.update(kw)
        return NodDetector(**args)


# the estimator parameters that are nod settings of the same name (their defaults: the signatures)
_ESTIMATOR_KEYS = ("m", "half_window", "sigma", "eps", "d_max", "max_gap", "fps", "cv", "neg_ratio", "transition",
                   "min_len", "max_pos", "positives", "smooth", "threshold_on", "threshold_off", "random_state")
# the CNN's own parameters (nod.cnn): those of TemporalNodDetector that are not a nod setting
_CNN_OWN = ("channels", "epochs", "crop", "batch_size", "lr", "augment")


def estimator_defaults() -> dict:
    """The defaults of the nod settings that are estimator parameters, read from the estimators' signatures:
    the config registry stores them as ``nod/estimator_defaults``, the node ``conf/nod/default.yaml`` starts
    from (module docstring), so that each value is written once."""
    det = {k: p.default for k, p in inspect.signature(NodDetector).parameters.items()}
    cnn = {k: p.default for k, p in inspect.signature(TemporalNodDetector).parameters.items()}
    return {**{k: det[k] for k in _ESTIMATOR_KEYS}, "grid": copy.deepcopy(DEFAULT_GRID),
            "cnn": {k: cnn[k] for k in _CNN_OWN}}


def nod_settings(cfg) -> NodSettings:
    """``cfg.nod`` -> :class:`NodSettings` via ``hydra.utils.instantiate``; errors name the config path."""
    node = cfg.get("nod") if isinstance(cfg, DictConfig) else cfg
    if node is None:
        raise ConfigError("nod", "missing: the experiment must select a nod config (- /nod: default)")
    check_keys(node, NodSettings, "nod")
    if "generator" in node and node["generator"] is not None:
        check_keys(node["generator"], GeneratorSettings, "nod.generator")
    if isinstance(node, dict):
        node = OmegaConf.create(node)
    try:
        return instantiate(node, _convert_="all")
    except InstantiationException as e:
        cause = e
        while cause is not None and not isinstance(cause, ConfigError):
            cause = cause.__cause__ or cause.__context__
        if cause is not None:
            raise cause from None
        raise ConfigError("nod", str(e)) from None
