"""Fuzz property of the config checks (nodgaze.core.config): a mutated override value in a sample of
experiments either leaves a config that validates, or raises one ConfigError naming the mutated key,
within 1 s of CPU time; never another exception type.

Mutations (docs/RELIABILITY.md, "configs"): a value of another type (string, bool, list, mapping, null,
empty string), NaN / inf / -inf, negative sizes, huge numbers (1e12, 2^63, 10^30, 1e308), an unknown
key beside an existing one, a wrong enum string. Two properties: ``test_fuzz_config_values`` applies
the mutation to the composed config as Hydra applies an override (``key=value`` on an existing key,
``+key=value`` for a new one; a typed group refuses a wrong type on assignment, as when Hydra composes)
then runs :func:`~nodgaze.core.config.validate_config`; ``test_fuzz_config_overrides`` sends the same
mutations as override strings through :func:`~nodgaze.core.config.compose` (Hydra's parser included).
"""

from __future__ import annotations

import copy
import functools
import math
import time

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from nodgaze.configs import compose
from nodgaze.core.config import config_error, validate_config
from nodgaze.core.errors import ConfigError

EXPERIMENTS = {  # experiment -> entry point: every gaze-side group, the head-pose, nod, eye and iris ones
    "clgm_synthetic": "train", "baseline_utmultiview": "train", "mtl_eyediap_cs": "train",
    "redftadap_synthetic": "evaluate", "redirection_synthetic": "evaluate", "headfusion_synthetic": "evaluate",
    "iris_gi4e": "evaluate", "nod_synthetic": "evaluate", "landmark_gaze_correlation": "evaluate",
}
TIME_LIMIT_S = 1.0

BAD_VALUES = [  # (label, value, override text)
    ("string", "abc", "abc"), ("empty", "", "''"), ("bool", True, "true"), ("list", [1, 2], "[1,2]"),
    ("mapping", {"a": 1}, "{a:1}"), ("null", None, "null"), ("int", 3, "3"), ("float", 2.5, "2.5"),
    ("nan", math.nan, "nan"), ("inf", math.inf, "inf"), ("-inf", -math.inf, "-inf"),
    ("negative", -1, "-1"), ("negative_big", -1e9, "-1e9"), ("zero", 0, "0"),
    ("huge", 1e12, "1e12"), ("huge_int", 2**63, str(2**63)), ("huger_int", 10**30, str(10**30)),
    ("huge_float", 1e308, "1e308"),
]


CLASS_OF = {"string": "wrong type", "empty": "wrong type", "bool": "wrong type", "list": "wrong type",
            "mapping": "wrong type", "null": "wrong type", "int": "wrong type", "float": "wrong type",
            "nan": "NaN/inf", "inf": "NaN/inf", "-inf": "NaN/inf", "negative": "negative size",
            "negative_big": "negative size", "zero": "negative size", "huge": "huge number",
            "huge_int": "huge number", "huger_int": "huge number", "huge_float": "huge number"}


@pytest.fixture(scope="module", autouse=True)
def _composed():
    """Compose the experiments once, outside the strategies."""
    for name in EXPERIMENTS:
        _leaves(name)


CHOICES: dict[str, dict] = {}


@functools.lru_cache(maxsize=None)
def _base(name: str):
    CHOICES[name] = {}
    return compose(EXPERIMENTS[name], [f"experiment={name}"], output_dir="outputs/fuzz/config_run",
                   choices=CHOICES[name])


@functools.lru_cache(maxsize=None)
def _leaves(name: str) -> tuple:
    """``(key, value)`` of every leaf (scalars and lists) of the composed experiment."""
    from omegaconf import DictConfig

    out = []

    def walk(node, prefix):
        for k in node.keys():
            key = f"{prefix}.{k}" if prefix else str(k)
            child = node._get_node(k)
            if isinstance(child, DictConfig):
                walk(child, key)
            else:
                try:
                    v = node[k]
                except Exception:  # noqa: BLE001 — an interpolation that needs a run: still a key to mutate
                    v = None
                out.append((key, v))

    walk(_base(name), "")
    return tuple(out)


@st.composite
def mutations(draw):
    name = draw(st.sampled_from(sorted(EXPERIMENTS)))
    key, old = draw(st.sampled_from(_leaves(name)))
    kind = draw(st.sampled_from(["value", "value", "value", "unknown_key", "enum"]))
    if kind == "unknown_key":
        parent = key.rsplit(".", 1)[0] if "." in key else ""
        new = draw(st.sampled_from(["zz_typo", "hiden", "batchsize", "num_sample", "epoch"]))
        return name, (f"{parent}.{new}" if parent else new), 1, "1", True, "unknown key"
    if kind == "enum" and isinstance(old, str):
        bogus = "bogus_" + "".join(c for c in old[:8] if c.isalnum())
        return name, key, bogus, bogus, False, "wrong enum string"
    label, value, text = draw(st.sampled_from(BAD_VALUES))
    return name, key, value, text, False, CLASS_OF[label]


def _names_the_key(err: ConfigError, key: str) -> bool:
    """The error is about the mutated key: it names it, a key inside it, or a value interpolating it."""
    return key in str(err) or err.key.startswith(key + ".") or err.key.startswith(key + "[")


def _event(text: str) -> None:
    from hypothesis.errors import InvalidArgument

    try:
        event(text)
    except InvalidArgument:  # outside a hypothesis test (the harness check below)
        pass


def mutate_and_validate(name: str, key: str, value, add: bool) -> None:
    """``key=value`` (``+key=value`` when ``add``) on a copy of the composed experiment ``name``, as Hydra
    applies an override (a typed group refuses a wrong type on assignment: a ConfigError here), then
    :func:`~nodgaze.core.config.validate_config`."""
    from omegaconf import OmegaConf, open_dict
    from omegaconf.errors import OmegaConfBaseException

    cfg = copy.deepcopy(_base(name))
    try:
        if add:  # +key=value: Hydra adds the key with the struct flag off
            with open_dict(cfg):
                OmegaConf.update(cfg, key, value, merge=False, force_add=True)
        else:
            OmegaConf.update(cfg, key, value, merge=False)
    except OmegaConfBaseException as e:
        raise config_error(e, "") from None
    validate_config(cfg, CHOICES[name])


def _check(key: str, run, mutation: str = "") -> None:
    """The property (module docstring); ``mutation`` labels the outcome in hypothesis' statistics."""
    t0 = time.process_time()
    try:
        run()
        _event(f"{mutation}: valid")
    except ConfigError as e:
        assert _names_the_key(e, key), f"mutated {key!r}, but the error names {e.key!r}: {e}"
        _event(f"{mutation}: ConfigError(key)")
    elapsed = time.process_time() - t0
    assert elapsed < TIME_LIMIT_S, f"mutating {key!r} took {elapsed:.2f} s of CPU time"


@settings(max_examples=300, suppress_health_check=list(HealthCheck), deadline=None)
@given(mutations())
def test_fuzz_config_values(m):
    name, key, value, _, add, mutation = m
    _check(key, lambda: mutate_and_validate(name, key, value, add), mutation)


@settings(max_examples=10, suppress_health_check=list(HealthCheck), deadline=None)
@given(mutations())
def test_fuzz_config_overrides(m):
    name, key, _, text, add, mutation = m
    override = f"{'+' if add else ''}{key}={text}"
    _check(key, lambda: compose(EXPERIMENTS[name], [f"experiment={name}", override],
                                output_dir="outputs/fuzz/config_run"), mutation)


def test_the_property_fails_on_what_it_must_refuse():
    """Not vacuous: a raw exception, an error naming another key and a slow check all fail it."""
    with pytest.raises(ZeroDivisionError):
        _check("model.hidden", lambda: 1 / 0)

    def other_key():
        raise ConfigError("trainer.max_epochs", "must be positive")

    with pytest.raises(AssertionError, match="names 'trainer.max_epochs'"):
        _check("model.hidden", other_key)

    def slow():
        t = time.process_time()
        while time.process_time() - t < 1.05:
            pass

    with pytest.raises(AssertionError, match="CPU time"):
        _check("model.hidden", slow)


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_the_fuzzed_experiments_validate_unmutated(name):
    validate_config(copy.deepcopy(_base(name)), CHOICES[name])


def outcomes(cases: int = 10, seed: int = 0) -> dict:
    """``{(experiment, mutation class): {outcome: count}}``: ``cases`` seeded mutations of each class per
    experiment through the property (the docs/RELIABILITY.md table:
    ``.venv/bin/python tests/fuzz/test_fuzz_configs.py --cases 10``)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    classes = sorted(set(CLASS_OF.values()) | {"unknown key", "wrong enum string"})
    out: dict = {}
    for name in sorted(EXPERIMENTS):
        leaves = _leaves(name)
        strings = [kv for kv in leaves if isinstance(kv[1], str)]
        for cls in classes:
            tally = out.setdefault((name, cls), {})
            for _ in range(cases):
                key, old = (strings or leaves)[rng.integers(len(strings or leaves))] if cls == "wrong enum string" \
                    else leaves[rng.integers(len(leaves))]
                add = cls == "unknown key"
                if add:
                    parent = key.rsplit(".", 1)[0] if "." in key else ""
                    key, value = (f"{parent}.zz_typo" if parent else "zz_typo"), 1
                elif cls == "wrong enum string":
                    value = "bogus_" + "".join(c for c in str(old)[:8] if c.isalnum())
                else:
                    labels = [lab for lab, c in CLASS_OF.items() if c == cls]
                    pick = labels[rng.integers(len(labels))]
                    value = next(v for lab, v, _ in BAD_VALUES if lab == pick)
                t0 = time.process_time()
                try:
                    mutate_and_validate(name, key, value, add)
                    label = "valid"
                except ConfigError as e:
                    label = "ConfigError(key)" if _names_the_key(e, key) else "FAILURE: another key"
                except Exception as e:  # noqa: BLE001 — a failure of the property, tallied
                    label = f"FAILURE: {type(e).__name__}"
                if time.process_time() - t0 >= TIME_LIMIT_S:
                    label = "FAILURE: slow"
                tally[label] = tally.get(label, 0) + 1
    return out


if __name__ == "__main__":
    import argparse
    import os
    import sys
    from pathlib import Path

    ap = argparse.ArgumentParser(description=outcomes.__doc__)
    ap.add_argument("--cases", type=int, default=10)
    args = ap.parse_args()
    os.environ.setdefault("PROJECT_ROOT", str(Path(__file__).resolve().parents[2]))
    rows = outcomes(args.cases)
    for (name, cls), tally in sorted(rows.items()):
        res = ", ".join(f"{k} {v}" for k, v in sorted(tally.items(), key=lambda kv: -kv[1]))
        print(f"| configs | `{name}` | {cls} | {res} |")
    sys.exit(any(k.startswith("FAILURE") for t in rows.values() for k in t))
