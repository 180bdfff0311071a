"""Parameter constraints declared by the component that uses the parameter (scikit-learn's manner).

A class declares ``_parameter_constraints = {"dropout": Interval(0, 1, hi_open=True), ...}`` beside its
``__init__`` (or, for a typed config group's dataclass, beside its fields: ``AdaptationConfig``,
``HeadFusionTaskConfig``, ``IrisConfig``); a function gets the same attribute from :func:`constrain`.
:func:`nodgaze.core.config.validate_config` reads these from the ``_target_`` or the group's dataclass it checks, once, when a run starts: a rule is found by its owner and its parameter, never by a
bare name, so a ``t`` or a ``C`` of one component binds nothing elsewhere.

Three more things a target may declare for the config check (all optional):

- ``_forwards_to``: the dotted functions that receive its ``**kwargs`` (their parameters and constraints
  become the target's), plus ``_forwarded_names`` (extra keyword names without a signature);
- ``_nested_targets``: ``{parameter: node -> dotted function}`` for a mapping parameter whose keys are
  another function's keywords (``load_dataset``'s ``reader``);
- ``_check_config_node(node)``: a classmethod that checks settings nested deeper than a signature shows.

Components of other libraries (Lightning's trainer and callbacks, torch optimisers and schedulers) cannot
carry the attribute: their rules are :data:`THIRD_PARTY`, keyed by the full dotted target.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Callable

from nodgaze.core.errors import ConfigError

__all__ = ["Interval", "Options", "constrain", "constraints_of", "check_value", "validate_parameters",
           "THIRD_PARTY",
           "SIZE", "COUNT0", "POSITIVE", "NONNEG", "UNIT", "PROBABILITY", "SEED", "BIG"]


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass(frozen=True)
class Interval:
    """A number (``integer``: a whole number) in a closed (or, with ``lo_open`` / ``hi_open``, open)
    interval; a list value must hold such numbers only."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def contains(self, v) -> bool:
        if not _is_number(v) or (self.integer and not isinstance(v, int)):
            return False
        v = float(v)
        return (v > self.lo if self.lo_open else v >= self.lo) and (v < self.hi if self.hi_open else v <= self.hi)

    def describe(self) -> str:
        def f(x):
            return "inf" if math.isinf(x) else f"{x:g}"

        kind = "a whole number" if self.integer else "a number"
        return f"{kind} in {'(' if self.lo_open else '['}{f(self.lo)}, {f(self.hi)}{')' if self.hi_open else ']'}"


@dataclass(frozen=True)
class Options:
    """One of a set of values (a tuple, or a function giving them when the check runs)."""

    values: tuple | Callable[[], tuple]

    def allowed(self) -> tuple:
        return tuple(self.values()) if callable(self.values) else tuple(self.values)


BIG = 1e9  # the cap of a count (samples, pairs, epochs): more than any run here, less than an overflow
SIZE = Interval(1, BIG, integer=True)
COUNT0 = Interval(0, BIG, integer=True)
POSITIVE = Interval(0, math.inf, lo_open=True)
NONNEG = Interval(0, math.inf)
UNIT = Interval(0, 1)
PROBABILITY = Interval(0, 1, hi_open=True)
SEED = Interval(0, 2**32 - 1, integer=True)
LR = Interval(0, 10, lo_open=True)


def constrain(**rules) -> Callable:
    """Decorator: ``fn._parameter_constraints = rules`` (a function's own parameters)."""

    def mark(fn):
        fn._parameter_constraints = {**getattr(fn, "_parameter_constraints", {}), **rules}
        return fn

    return mark


def validate_parameters(obj, prefix: str) -> None:
    """Check the attributes of ``obj`` (a dataclass or estimator) against its class's constraints, as
    scikit-learn's ``_validate_params``; the first broken one is a :class:`ConfigError` naming
    ``<prefix>.<name>``. Nested mappings (a rule that is a dict) are the config check's."""
    for name, rule in constraints_of(type(obj), "").items():
        if isinstance(rule, Mapping):
            continue
        msg = check_value(getattr(obj, name, None), rule)
        if msg:
            raise ConfigError(f"{prefix}.{name}", msg)


def constraints_of(obj, target: str) -> dict:
    """The rules a target declares (its class's, merged along the class hierarchy), or :data:`THIRD_PARTY`'s."""
    if target in THIRD_PARTY:
        return dict(THIRD_PARTY[target])
    out: dict = {}
    for klass in reversed(getattr(obj, "__mro__", (obj,))):
        out.update(getattr(klass, "_parameter_constraints", None) or {})
    return out


def check_value(value, rule) -> str | None:
    """Why ``value`` breaks ``rule`` (an :class:`Interval`, :class:`Options` or a callable(value) ->
    message | None), or None. None values pass (whether null is allowed is the annotation's business)."""
    if value is None:
        return None
    if isinstance(rule, Interval):
        for v in (value if isinstance(value, (list, tuple)) else [value]):
            if not rule.contains(v):
                return f"must be {rule.describe()}, got {v!r}"
        return None
    if isinstance(rule, Options):
        allowed = rule.allowed()
        vals = value if isinstance(value, (list, tuple)) else [value]
        bad = [v for v in vals if v not in allowed]
        if bad:
            return (f"must be {'among' if isinstance(value, (list, tuple)) else 'one of'} "
                    f"{', '.join(map(str, allowed))}; got {bad[0]!r}")
        return None
    if callable(rule):
        return rule(value)
    raise TypeError(f"not a parameter constraint: {rule!r}")


def _accelerators() -> tuple:
    from lightning.pytorch.accelerators import AcceleratorRegistry  # 19 s cumulative (python -X importtime): only for a trainer node

    return ("auto", "gpu", *sorted(AcceleratorRegistry.available_accelerators()))


def _strategies() -> tuple:
    from lightning.pytorch.strategies import StrategyRegistry  # 19 s cumulative (python -X importtime): only for a trainer node

    return ("auto", *sorted(StrategyRegistry.available_strategies()))


_EPOCHS = Interval(-1, BIG, integer=True)
_MODE = Options(("min", "max"))
_OPTIMIZER = {"lr": LR, "weight_decay": UNIT, "momentum": UNIT, "dampening": UNIT}

#: the rules of other libraries' components, by full dotted target
THIRD_PARTY: dict[str, dict[str, Any]] = {
    "lightning.pytorch.trainer.Trainer": {
        "accelerator": Options(_accelerators), "strategy": Options(_strategies), "num_nodes": Interval(1, 100_000),
        "max_epochs": _EPOCHS, "min_epochs": COUNT0, "check_val_every_n_epoch": SIZE, "log_every_n_steps": SIZE,
        "max_steps": _EPOCHS, "accumulate_grad_batches": SIZE, "gradient_clip_val": NONNEG},
    "lightning.pytorch.callbacks.EarlyStopping": {"mode": _MODE, "patience": COUNT0, "min_delta": NONNEG},
    "lightning.pytorch.callbacks.ModelCheckpoint": {"mode": _MODE, "save_top_k": Interval(-1, BIG, integer=True),
                                                   "every_n_epochs": COUNT0},
    "lightning.pytorch.callbacks.RichModelSummary": {"max_depth": Interval(-1, 100, integer=True)},
    "torch.optim.Adam": dict(_OPTIMIZER),
    "torch.optim.AdamW": dict(_OPTIMIZER),
    "torch.optim.SGD": dict(_OPTIMIZER),
    "torch.optim.lr_scheduler.CosineAnnealingLR": {"T_max": SIZE, "eta_min": NONNEG},
    "torch.optim.lr_scheduler.StepLR": {"step_size": SIZE, "gamma": POSITIVE},
}

#: the dotted functions that receive another library's target's ``**kwargs``
THIRD_PARTY_FORWARDS: dict[str, tuple[str, ...]] = {
    # Lightning hands the logger's extra keywords to tensorboard's SummaryWriter
    "lightning.pytorch.loggers.TensorBoardLogger": ("torch.utils.tensorboard.writer.SummaryWriter",),
}
