"""The ``adaptation`` group's schema: the few-shot adaptation protocol (thesis §6.5-6.6; docs/adaptation.md).

Every key's default lives here; ``conf/adaptation/default.yaml`` is a diff of :class:`AdaptationConfig`
(``defaults: [adaptation_schema, _self_]``) that documents the keys for users. The ranges and choices
sit beside the fields (``_parameter_constraints``), checked once when a run starts
(:func:`nodgaze.core.config.check_dataclass`). To add a key: a field here (the default), its rule in the
class's ``_parameter_constraints``, a comment line in the YAML (docs/ARCHITECTURE.md "Example: adding a
parameter").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, List, Optional

from nodgaze.core.constraints import COUNT0, LR, NONNEG, POSITIVE, SEED, SIZE, UNIT, Interval, Options

__all__ = ["METHODS", "AdaptationConfig", "AnglesConfig", "FTAdapConfig", "RedFTAdapConfig", "LinAdapConfig",
           "SVRAdapConfig", "DiffNetConfig"]

#: the adaptation methods of the protocol (thesis §6.5)
METHODS = ("linadap", "svradap", "ftadap", "diffnet", "redftadap", "redftadap_noda")

_COUNT = Interval(1, 100_000)


@dataclass
class AnglesConfig:
    """``adaptation.dg``: the redirection angles (thesis §6.6.4), degrees."""

    mode: str = "continuous"  # continuous (MPIIGaze-like labels) | discrete (ColumbiaGaze-like)
    pitch_deg: List[float] = field(default_factory=lambda: [-10.0, 10.0])
    yaw_deg: List[float] = field(default_factory=lambda: [-15.0, 15.0])
    steps_deg: List[float] = field(default_factory=lambda: [-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0])  # discrete only

    _parameter_constraints: ClassVar[dict] = {"mode": Options(("continuous", "discrete"))}


@dataclass
class FTAdapConfig:
    """``adaptation.ftadap``: full-batch gradient descent of FTAdap (also RedFTAdap's)."""

    epochs: int = 10
    lr: float = 0.01  # used as it is when lr_select is null
    momentum: float = 0.0  # plain gradient descent, as in the thesis (0.9 was the earlier default)
    # chosen by FTAdap at n = max(ns) on the validation subjects; null: lr
    lr_select: Optional[List[float]] = field(default_factory=lambda: [0.3, 0.1, 0.03, 0.01, 0.003, 0.001])
    lr_extend: int = 3  # while the best rate is at an end of the grid, extend past it (at most this often)
    select_rounds: int = 3

    _parameter_constraints: ClassVar[dict] = {
        "epochs": COUNT0, "lr": LR, "momentum": UNIT, "lr_select": LR, "lr_extend": Interval(0, 100),
        "select_rounds": _COUNT}


@dataclass
class RedFTAdapConfig:
    """``adaptation.redftadap``: RedFTAdap's two stages (thesis §6.5)."""

    epochs_mixed: int = 5  # originals + t*n redirected
    epochs_original: int = 5  # then originals only
    # RedFTAdap's own rate on the validation subjects; null: FTAdap's
    lr_select: Optional[List[float]] = "${adaptation.ftadap.lr_select}"  # type: ignore[assignment]

    _parameter_constraints: ClassVar[dict] = {"epochs_mixed": COUNT0, "epochs_original": COUNT0, "lr_select": LR}


@dataclass
class LinAdapConfig:
    """``adaptation.linadap``: the linear correction's ridge."""

    ridge: float = 1.0e-4

    _parameter_constraints: ClassVar[dict] = {"ridge": NONNEG}


@dataclass
class SVRAdapConfig:
    """``adaptation.svradap``: the RBF support-vector correction."""

    C: float = 1.0  # used where C_select is null
    gamma_factor: float = 1.0  # x scikit-learn's gamma="scale"
    epsilon: float = 0.01  # radians
    # chosen per n on the validation subjects (with gamma_factor_select)
    C_select: Optional[List[float]] = field(default_factory=lambda: [0.1, 1.0, 10.0, 100.0, 1000.0])
    gamma_factor_select: Optional[List[float]] = field(default_factory=lambda: [0.01, 0.1, 1.0, 10.0])
    gamma_extend: int = 2  # a best gamma factor at an end of the grid: extend by a decade past it (at most this often)

    _parameter_constraints: ClassVar[dict] = {
        "C": POSITIVE, "gamma_factor": POSITIVE, "epsilon": NONNEG, "C_select": POSITIVE,
        "gamma_factor_select": POSITIVE, "gamma_extend": Interval(0, 100)}


@dataclass
class DiffNetConfig:
    """``adaptation.diffnet``: the differential network (thesis §6.5)."""

    num_pairs: int = 6000  # same-subject training pairs
    val_pairs: int = 1000
    epochs: int = 3
    lr: float = 1.0e-3
    batch_size: int = 64
    hidden: int = 256

    _parameter_constraints: ClassVar[dict] = {
        "num_pairs": SIZE, "val_pairs": SIZE, "epochs": COUNT0, "lr": LR, "batch_size": Interval(1, 1_000_000),
        "hidden": Interval(1, 65_536)}


@dataclass
class AdaptationConfig:
    """The ``adaptation`` group (thesis §6.5-6.6): protocol, redirection angles, the methods' settings."""

    ns: List[int] = field(default_factory=lambda: [1, 5, 9])  # reference samples per person
    rounds: int = 10  # random draws of references per person (errors averaged)
    t: int = 10  # redirected samples per reference (RedFTAdap)
    seed: int = 0
    methods: List[str] = field(default_factory=lambda: list(METHODS))
    protocol_split: str = "test"  # test | val (the validation subjects: what hparams_search=adaptation_lr minimises)
    # reuse a trained estimator / redirection net / DA / DiffNet / selection of the same config, seed, data and
    # code (docs/adaptation.md "Reusing trained components"); false: train all
    reuse_components: bool = True
    components_dir: str = "${paths.cache_dir}/components"  # the store of reusable components
    t_curve: Optional[List[int]] = None  # e.g. [0, 5, 10, 25, 50, 100]: RedFTAdap at n = max(ns) for each t (Fig. 6.6)
    dg: AnglesConfig = field(default_factory=AnglesConfig)
    ftadap: FTAdapConfig = field(default_factory=FTAdapConfig)
    redftadap: RedFTAdapConfig = field(default_factory=RedFTAdapConfig)
    linadap: LinAdapConfig = field(default_factory=LinAdapConfig)
    svradap: SVRAdapConfig = field(default_factory=SVRAdapConfig)
    diffnet: DiffNetConfig = field(default_factory=DiffNetConfig)

    _parameter_constraints: ClassVar[dict] = {
        "ns": _COUNT, "rounds": _COUNT, "t": Interval(0, 100_000), "seed": SEED, "methods": Options(METHODS),
        "protocol_split": Options(("test", "val")), "t_curve": Interval(0, 100_000)}
