"""The ``redirection`` group's schema: the gaze redirection net's training (thesis §6.4; docs/adaptation.md).

:class:`RedirectionConfig` types the group's own keys and holds their defaults; ``conf/redirection/default.yaml``
is a diff of it (``defaults: [redirection_schema, _self_]``). Its ``net``, ``data`` and ``optimizer`` are
``_target_`` nodes (mapping fields here): their values stay in the YAML, are checked against their targets'
signatures and ``_parameter_constraints`` like every ``_target_`` node, and ``instantiate`` builds them as
before. The ranges of the own keys sit beside the fields (``_parameter_constraints``,
:func:`nodgaze.core.config.check_dataclass`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Dict, Optional

from omegaconf import MISSING

from nodgaze.core.constraints import COUNT0, LR, UNIT, Interval, Options

__all__ = ["RedirectionConfig", "DomainAdaptationConfig"]


@dataclass
class DomainAdaptationConfig:
    """``redirection.domain_adaptation``: adapting the net to the real data of ``cfg.data`` (thesis §6.4.3)."""

    enabled: bool = True
    epochs: int = 4  # 2 (the quick size's 1: 17 gaze steps) moved the gaze loss less than its noise (docs/adaptation.md)
    lr: float = 0.001  # 0.01 pushed the net towards the identity (cycle loss down, gaze loss up): docs/RESULTS.md
    momentum: float = 0.9
    batch_size: int = 32
    # all | deep: which image-encoder parameters the cycle loss steps; all collapsed to the identity (docs/adaptation.md)
    cycle_params: str = "deep"
    cycle_every: int = 1  # one cycle step per this many gaze steps (1: strict alternation, §6.4.3)
    # the gaze step's SGD rate (null: lr); 0.001 and 0.01 left the gaze loss flat (docs/adaptation.md)
    gaze_lr: Optional[float] = 0.03
    # keep the DA epoch (>= 1) of the lowest gaze loss on fixed validation-subject pairs; false: the last
    select_epoch: bool = True

    _parameter_constraints: ClassVar[dict] = {
        "epochs": COUNT0, "lr": LR, "momentum": UNIT, "batch_size": Interval(1, 1_000_000),
        "cycle_params": Options(("all", "deep")), "cycle_every": Interval(1, 1000), "gaze_lr": LR}


@dataclass
class RedirectionConfig:
    """The ``redirection`` group: the net (eq. 6.4 on aligned synthetic pairs), its data and optimiser
    (``_target_`` nodes, in the YAML), the pre-training's own keys and the domain adaptation."""

    net: Dict[str, Any] = MISSING  # _target_: nodgaze.redirection.net.RedirectionNet (App. A2)
    data: Dict[str, Any] = MISSING  # _target_: nodgaze.redirection.data.RedirectionDataModule (the synthetic groups, §6.4.1)
    optimizer: Dict[str, Any] = MISSING  # _target_: a torch optimiser, _partial_
    seg_weight: float = 1.0
    epochs: int = 12
    init: Optional[str] = None  # a run's redirection_net.pt to start from (epochs: 0 uses it as it is)
    achieved_pairs: int = 600  # held-out (test-subject) images on which the achieved redirection is measured
    domain_adaptation: DomainAdaptationConfig = field(default_factory=DomainAdaptationConfig)

    _parameter_constraints: ClassVar[dict] = {
        "seg_weight": Interval(0, 1e6), "epochs": COUNT0, "achieved_pairs": Interval(1, 1_000_000)}
