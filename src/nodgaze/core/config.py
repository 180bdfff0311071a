"""Typed configs: a config section checked against its schema, errors naming the config key.

One route for every value: the component that uses a parameter declares its range or choices beside itself
(:mod:`nodgaze.core.constraints`), and :func:`validate_config` reads them from the target when a run starts.
Every error is one :class:`~nodgaze.core.errors.ConfigError` with the full key path and what is allowed:

- **Typed groups** (``headpose``, ``eyes``, ``analysis``, ``adaptation``, ``redirection``, ``task``, ``paths``
  and the ``data`` choices that are no ``_target_``): Hydra composes the group against its dataclass
  (registered by :mod:`nodgaze.configs`), so a wrong key or a value of the wrong type fails while composing;
  the values are checked against the ranges and choices the dataclasses declare beside their fields
  (``_parameter_constraints``, :func:`check_dataclass`) and by their ``__post_init__``
  (:func:`structured_config`); a ``_target_`` node inside (``redirection.net``) is checked as below.
- **Every ``_target_`` node** (``data``, ``model`` with its ``optimizer`` and ``scheduler``, ``trainer``,
  ``callbacks``, ``logger``, ``clgm``, ``pretrain``, ``redirection.net`` ...): each key against the signature
  of the target (an unexpected keyword names the target's parameters), each value against the parameter's
  annotation (``int``, ``float``, ``bool``, ``str``, ``Literal`` choices, ``Optional``, sequences), NaN and
  inf (refused unless the parameter's default is infinite), and the target's ``_parameter_constraints``
  (other libraries' targets: :data:`~nodgaze.core.constraints.THIRD_PARTY`). Keyword arguments a target
  forwards (``_forwards_to``: ``make_gaze_set`` to ``render_samples``) are checked against the function they
  reach, with its constraints; a mapping parameter whose keys are another function's keywords
  (``_nested_targets``: ``load_dataset``'s ``reader``) against that function.
- **Experiment sections**: those with settings (``iris``, ``realism``) are typed groups whose schema an
  experiment's defaults list adds (``- /iris: iris_schema``); ``requires`` (:data:`SECTIONS`, a note of what
  an experiment needs) has its keys and types listed there. A plain mapping parameter of a ``_target_`` (``data.source.reader``) is checked
  against its YAML file's keys and value types (:func:`check_plain_node`).

:func:`validate_config` runs in :func:`nodgaze.core.runner.run_task` before any task, so a bad value stops a
run at once, before data is read or generated; :func:`nodgaze.configs.compose` composes a config like the
entry points and validates it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import inspect
import math
import os
import re
import typing
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any, TypeVar

from hydra._internal.utils import _locate
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from nodgaze.core.constraints import SEED, THIRD_PARTY_FORWARDS, check_value, constraints_of
from nodgaze.core.errors import ConfigError

__all__ = ["structured_config", "check_dataclass", "config_error", "validate_config", "check_target_node",
           "check_plain_node", "conf_dir"]

T = TypeVar("T")


_OMEGACONF_TYPES = {"Integer": "a whole number", "Float": "a number", "Boolean": "true or false", "String": "a string"}


def config_error(e: Exception, prefix: str) -> ConfigError:
    """A :class:`ConfigError` from an OmegaConf error: ``<prefix>.<full_key>`` and OmegaConf's first line."""
    key = getattr(e, "full_key", None) or ""
    msg = str(getattr(e, "msg", None) or e).splitlines()[0]
    # OmegaConf's type errors in the words of the other checks
    m = re.match(r"Value '(.*)' of type '[^']*' could not be converted to (\w+)", msg)
    b = re.match(r"Value '(.*)' is not a valid bool", msg)
    seq = re.match(r"Invalid (?:value assigned|type assigned): (\w+) is not a (ListConfig|DictConfig|subclass)", msg)
    seq = seq or re.match(r"Cannot assign (\w+) to (Dict)", msg)
    if m:
        msg = f"expected {_OMEGACONF_TYPES.get(m.group(2), m.group(2))}, got {m.group(1)!r}"
    elif b:
        msg = f"expected true or false, got {b.group(1)!r}"
    elif seq:
        msg = f"expected {'a list' if seq.group(2) == 'ListConfig' else 'a mapping'}, got a {seq.group(1)}"
    elif msg.startswith(("Non optional field cannot be assigned None", "Incompatible value 'None'")) or (
            msg.startswith("field '") and "is not Optional" in msg):
        msg = "must not be null"
    item = re.match(r"^(.*)\[(\d+)\]$", key)
    if item:  # a list's item: the key is the list's, the message names the item
        key, msg = item.group(1), f"item {item.group(2)}: {msg}"
    if "not in" in msg and getattr(e, "object_type", None) is not None and dataclasses.is_dataclass(e.object_type):
        msg += f"; known: {', '.join(f.name for f in dataclasses.fields(e.object_type))}"
    if prefix and key:
        return ConfigError(f"{prefix}.{key}", msg)
    return ConfigError(key or prefix or "?", msg)


def structured_config(schema: type[T], cfg: Any = None, prefix: str = "") -> T:
    """``schema`` (a dataclass) filled from ``cfg`` (a dict, a DictConfig or None), type-checked by
    OmegaConf; the dataclass's ``__post_init__`` and :func:`check_dataclass` check the values."""
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), cfg if cfg is not None else {})
        obj = OmegaConf.to_object(merged)
    except OmegaConfBaseException as e:
        raise config_error(e, prefix) from None
    check_dataclass(obj, prefix)
    return obj


def check_dataclass(obj, prefix: str) -> None:
    """The values of a typed config (a dataclass instance, nested ones included) against the
    ``_parameter_constraints`` its classes declare beside their fields (:mod:`nodgaze.core.constraints`);
    a NaN or infinite number is refused unless the field's default is infinite. The first broken value is a
    :class:`ConfigError` naming ``<prefix>.<field>`` (``config value 'adaptation.ftadap.lr': must be a number
    in (0, 10], got 0``)."""
    rules = constraints_of(type(obj), "")
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name, None)
        key = f"{prefix}.{f.name}" if prefix else f.name
        if dataclasses.is_dataclass(value):
            check_dataclass(value, key)
            continue
        if _non_finite(value) and not (isinstance(f.default, float) and math.isinf(f.default)):
            raise ConfigError(key, f"must be a finite number, got {value!r}")
        rule = rules.get(f.name)
        if rule is not None and not isinstance(rule, Mapping):
            _check_bound(key, value, rule)


# --------------------------------------------------------------------------------------------------
# values against annotations

def _plain(value):
    """A DictConfig / ListConfig as dict / list (unresolved interpolations were resolved by the caller)."""
    if isinstance(value, (DictConfig, ListConfig)):
        return OmegaConf.to_container(value, resolve=True)
    return value


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _describe(hint) -> str:
    origin = typing.get_origin(hint)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(hint))
    if origin is typing.Union:
        return " or ".join(_describe(a) for a in typing.get_args(hint))
    if hint is type(None):
        return "null"
    if origin in (list, tuple, Sequence, typing.List, typing.Tuple):
        args = [a for a in typing.get_args(hint) if a is not Ellipsis]
        inner = f" of {_describe(args[0])}" if args and len(set(args)) == 1 else ""
        return f"a list{inner}"
    return getattr(hint, "__name__", str(hint))


def _mismatch(value, hint) -> str | None:
    """Why ``value`` does not fit ``hint`` (an annotation), or None (fits, or the hint is not checkable)."""
    if hint is inspect.Parameter.empty or hint is Any or isinstance(hint, (str, typing.ForwardRef, TypeVar)):
        return None
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin is typing.Union or (origin is not None and type(hint).__name__ == "UnionType"):
        reasons = [_mismatch(value, a) for a in args]
        return None if any(r is None for r in reasons) else f"expected {_describe(hint)}"
    if hint is type(None):
        return None if value is None else "expected null"
    if origin is typing.Literal:
        return None if value in args else f"expected {_describe(hint)}"
    if dataclasses.is_dataclass(value) or (isinstance(value, dict) and "_target_" in value):
        return None  # an object built by Hydra: not checkable here
    if hint is bool:
        return None if isinstance(value, bool) else "expected true or false"
    if hint is int:
        return None if isinstance(value, int) and not isinstance(value, bool) else "expected a whole number"
    if hint is float:
        return None if _is_number(value) else "expected a number"
    if hint is str:
        return None if isinstance(value, str) else "expected a string"
    if hint in (Path, os.PathLike):
        return None if isinstance(value, str) else "expected a path (string)"
    if origin in (list, tuple, Sequence) or hint in (list, tuple):
        if isinstance(value, str) or not isinstance(value, (list, tuple)):
            return f"expected {_describe(hint)}"
        if origin is tuple and args and Ellipsis not in args and len(args) != len(value):
            return f"expected a list of {len(args)} values, got {len(value)}"
        elem = [a for a in args if a is not Ellipsis]
        for i, v in enumerate(value):
            h = elem[i] if (origin is tuple and len(elem) == len(value) and Ellipsis not in args) else (
                elem[0] if elem else Any)
            r = _mismatch(v, h)
            if r is not None:
                return f"item {i}: {r}"
        return None
    if origin in (dict, Mapping) or hint in (dict, Mapping):
        return None if isinstance(value, dict) else "expected a mapping"
    return None  # a class (nn.Module, Callable, Accelerator ...): not checkable from the config alone


def _non_finite(value) -> bool:
    if isinstance(value, float):
        return not math.isfinite(value)
    if isinstance(value, (list, tuple)):
        return any(_non_finite(v) for v in value)
    return False


def _check_bound(key: str, value, rule) -> None:
    """``rule``: an :class:`~nodgaze.core.constraints.Interval`, an :class:`~nodgaze.core.constraints.Options`
    or a callable(value) -> message | None (:func:`nodgaze.core.constraints.check_value`)."""
    msg = check_value(value, rule)
    if msg:
        raise ConfigError(key, msg)


# --------------------------------------------------------------------------------------------------
# _target_ nodes against the target's signature


@lru_cache(maxsize=256)
def _signature(target: str):
    """``(callable, {name: (hint, default)}, accepts_var_kwargs)`` of a dotted ``_target_``."""
    obj = _locate(target)
    fn = obj.__init__ if inspect.isclass(obj) else obj
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return obj, {}, True
    try:
        hints = typing.get_type_hints(fn)
    except Exception:  # noqa: BLE001 — an annotation naming a TYPE_CHECKING-only import: check the others
        hints = {}
        glb = getattr(inspect.unwrap(fn), "__globals__", {})
        for n, p in sig.parameters.items():
            try:
                hints[n] = eval(p.annotation, glb) if isinstance(p.annotation, str) else p.annotation  # noqa: S307
            except Exception:  # noqa: BLE001
                hints[n] = inspect.Parameter.empty
    params, var_kw = {}, False
    for n, p in sig.parameters.items():
        if p.kind is p.VAR_KEYWORD:
            var_kw = True
        elif p.kind is not p.VAR_POSITIONAL:
            params[n] = (hints.get(n, inspect.Parameter.empty), p.default)
    return obj, params, var_kw


def _last_line(e: Exception) -> str:
    """The most specific line of an import error (hydra puts the cause last)."""
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    cause = [ln for ln in lines if "Error(" in ln or "No module" in ln]
    return (cause or lines or [type(e).__name__])[0]


def _allowed(params: Mapping) -> str:
    return ", ".join(params) if params else "(none)"


def _node_value(node, k: str, key: str):
    try:
        return _plain(node[k])
    except OmegaConfBaseException as e:
        raise ConfigError(key, str(getattr(e, "msg", None) or e).splitlines()[0]) from None


def check_target_node(node, key: str, schema: Mapping | None = None) -> None:
    """Check one ``_target_`` node (module docstring): keys against the target's signature, values
    against the annotations, NaN/inf, and the target's own constraints (:mod:`nodgaze.core.constraints`).
    Nested ``_target_`` nodes are checked too; a mapping parameter (a plain dict the signature cannot
    type) against ``schema``, the YAML file the node came from, as a plain mapping (:func:`check_plain_node`)."""
    target = node.get("_target_")
    if not isinstance(target, str) or not target:
        raise ConfigError(f"{key}._target_", f"must be a dotted name of a class or function, got {target!r}")
    obj, params, var_kw = _target_params(target, key)
    rules = constraints_of(obj, target)
    forwards = THIRD_PARTY_FORWARDS.get(target, getattr(obj, "_forwards_to", ()))
    if forwards and var_kw:  # the keyword arguments reach these functions: only theirs
        for fwd in forwards:
            fobj, fparams, _ = _target_params(fwd, key)
            for n, spec in fparams.items():
                params.setdefault(n, spec)
            for n, rule in constraints_of(fobj, fwd).items():
                rules.setdefault(n, rule)
        for n in getattr(obj, "_forwarded_names", ()):
            params.setdefault(n, (inspect.Parameter.empty, None))
        var_kw = False
    _check_params(node, key, target, obj, params, var_kw, rules, schema)
    own_check = getattr(obj, "_check_config_node", None)
    if own_check is not None:
        try:
            own_check(node)
        except ConfigError:
            raise
        except Exception as e:  # noqa: BLE001 — the target's own check failed on a value ours let through
            raise ConfigError(key, f"{target} refused its settings: {type(e).__name__}: {e}") from None


@contextlib.contextmanager
def _naming_the_origin(node, k: str, sub: str):
    """A ConfigError for ``sub`` whose value is an interpolation also names what it interpolates (a bad
    ``trainer.max_epochs`` read by ``model.scheduler.T_max: ${trainer.max_epochs}`` names both)."""
    try:
        yield
    except ConfigError as e:
        try:
            raw = node._get_node(k)
            expr = raw._value() if raw is not None and raw._is_interpolation() else None
        except Exception:  # noqa: BLE001 — only an addition to the message
            expr = None
        if e.key != sub or not isinstance(expr, str):
            raise
        msg = str(e).split("': ", 1)[-1]
        raise ConfigError(sub, f"{msg} (its value is {expr})") from None


def _variables(node, key: str) -> list[str]:
    """The node's ``_vars_``: keys that only the config's interpolations read (e.g. Eyediap's
    ``data.target``, interpolated into its sessions); :func:`nodgaze.core.training.instantiate` does not
    pass them to the target."""
    if "_vars_" not in node:
        return []
    v = _plain(node.get("_vars_"))
    if not isinstance(v, list) or not all(isinstance(x, str) and x in node for x in v):
        raise ConfigError(f"{key}._vars_", f"must list keys of {key}, got {v!r}")
    return list(v)


def without_variables(node):
    """A copy of a ``_target_`` node, resolved, without ``_vars_`` and the keys it lists (what the
    target receives)."""
    if "_vars_" not in node:
        return node
    names = set(_variables(node, "?")) | {"_vars_"}
    data = OmegaConf.to_container(node, resolve=True)
    return OmegaConf.create({k: v for k, v in data.items() if k not in names})


def _target_params(target: str, key: str) -> tuple[Any, dict, bool]:
    try:
        obj, params, var_kw = _signature(target)
    except Exception as e:  # noqa: BLE001 — hydra's _locate raises ImportError or its own errors
        raise ConfigError(f"{key}._target_", f"cannot import {target!r} ({_last_line(e)})") from None
    return obj, dict(params), var_kw


def _check_params(node, key: str, target: str, obj, params: dict, var_kw: bool, rules: Mapping,
                  schema: Mapping | None = None) -> None:
    variables = _variables(node, key)
    for flag, ok in (("_partial_", (True, False)), ("_recursive_", (True, False)),
                     ("_convert_", ("none", "partial", "object", "all"))):
        if flag in node and _node_value(node, flag, f"{key}.{flag}") not in ok:
            raise ConfigError(f"{key}.{flag}", f"must be one of {', '.join(map(str, ok))}, got {node[flag]!r}")
    for k in node.keys():
        k = str(k)
        if (k.startswith("_") and k.endswith("_")) or k in variables:
            continue
        sub = f"{key}.{k}"
        if k not in params:
            if var_kw:
                continue
            raise ConfigError(sub, f"unexpected key for {target}; its parameters: {_allowed(params)}")
        raw = node._get_node(k)
        if isinstance(raw, DictConfig) and "_target_" in raw:
            check_target_node(raw, sub)
            continue
        with _naming_the_origin(node, k, sub):
            value = _node_value(node, k, sub)
            hint, default = params[k]
            if _non_finite(value) and not (isinstance(default, float) and math.isinf(default)):
                raise ConfigError(sub, f"must be a finite number, got {value!r}")
            why = _mismatch(value, hint)
            if why is not None:
                raise ConfigError(sub, f"{why}, got {value!r} (parameter {k} of {target})")
            if k in rules and not isinstance(rules[k], Mapping):
                _check_bound(sub, value, rules[k])
        inner = (getattr(obj, "_nested_targets", None) or {}).get(k)
        if inner is not None and isinstance(raw, DictConfig):
            fn = inner(node)
            if fn is not None:
                o2, p2, v2 = _target_params(fn, sub)
                _check_params(raw, sub, fn, o2, p2, v2, constraints_of(o2, fn))
        elif isinstance(raw, DictConfig) and isinstance(schema, Mapping) and isinstance(schema.get(k), dict):
            inner_rules = rules.get(k) if isinstance(rules.get(k), Mapping) else None
            check_plain_node(raw, schema[k], sub, strict_null=True, rules=inner_rules)
        elif isinstance(raw, DictConfig):
            _walk(raw, sub)


def _walk(node, key: str) -> None:
    """Every ``_target_`` node below ``node``."""
    if isinstance(node, DictConfig):
        if "_target_" in node:
            check_target_node(node, key)
            return
        for k in node.keys():
            child = node._get_node(k)
            if isinstance(child, (DictConfig, ListConfig)):
                _walk(child, f"{key}.{k}" if key else str(k))
    elif isinstance(node, ListConfig):
        for i in range(len(node)):
            child = node._get_node(i)
            if isinstance(child, (DictConfig, ListConfig)):
                _walk(child, f"{key}[{i}]")


# --------------------------------------------------------------------------------------------------
# plain mappings (a target's mapping parameter, an experiment section) against their YAML file


def conf_dir() -> Path | None:
    """The repository's ``conf/`` folder (``$PROJECT_ROOT/conf``, else beside ``src/``), or None."""
    for base in (os.environ.get("PROJECT_ROOT"), Path(__file__).resolve().parents[3]):
        if base and (Path(base) / "conf" / "train.yaml").is_file():
            return Path(base) / "conf"
    return None


@lru_cache(maxsize=64)
def _yaml(path: str):
    node = OmegaConf.load(path)
    return OmegaConf.to_container(node, resolve=False)


def _group_file(group: str, node, choices: Mapping | None) -> Path | None:
    d = conf_dir()
    if d is None or not (d / group).is_dir():
        return None
    files = sorted((d / group).glob("*.yaml"))
    if choices and choices.get(group) and (d / group / f"{choices[group]}.yaml").is_file():
        return d / group / f"{choices[group]}.yaml"
    return files[0] if len(files) == 1 else None


def _schema_of(path: Path, seen=()) -> dict:
    """The keys and values of a group file, with the files of its ``defaults`` list merged in."""
    data = dict(_yaml(str(path)) or {})
    out: dict = {}
    for d in data.pop("defaults", []) or []:
        name = d if isinstance(d, str) else None
        if name and name != "_self_" and (path.parent / f"{name}.yaml").is_file() and name not in seen:
            out = _merge(out, _schema_of(path.parent / f"{name}.yaml", (*seen, name)))
        elif name and name != "_self_":  # an untyped node of the registry (e.g. nod/estimator_defaults)
            out = _merge(out, _stored_node(path.parent.name, name))
    return _merge(out, data)


def _stored_node(group: str, name: str) -> dict:
    """A plain (untyped) node stored in Hydra's ConfigStore as ``group/name``, as a dict; {} for a typed
    schema (its dataclass checks its values) or a name not stored."""
    try:
        stored = ConfigStore.instance().load(f"{group}/{name}.yaml")
    except Exception:  # noqa: BLE001 — not stored: nothing to merge
        return {}
    node = getattr(stored, "node", None)
    if node is None or OmegaConf.get_type(node) is not dict:
        return {}
    return OmegaConf.to_container(node, resolve=False)


def _merge(a: dict, b: dict) -> dict:
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _type_of(v) -> str | None:
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, int):
        return "int"
    if isinstance(v, float):
        return "float"
    if isinstance(v, str) and not v.startswith("${"):
        return "str"
    if isinstance(v, list):
        return "list"
    if isinstance(v, dict):
        return "dict"
    return None  # null or an interpolation: any value


_NAMES = {"bool": "true or false", "int": "a whole number", "float": "a number", "str": "a string",
          "list": "a list", "dict": "a mapping"}


def _fits(value, kind: str) -> bool:
    if kind == "float":
        return _is_number(value)
    if kind == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    return {"bool": bool, "str": str, "list": list, "dict": dict}[kind] is type(value) or (
        kind == "list" and isinstance(value, tuple))


def check_plain_node(node, schema: Mapping | None, key: str, strict_null: bool = False,
                     rules: Mapping | None = None) -> None:
    """``node`` (a plain mapping) against ``schema`` (its YAML file's content): keys, types, finiteness,
    the ``rules`` its owner declares (by key, nested like the section).
    ``schema=None`` (a mapping without a schema): finiteness and the rules of its full keys.
    ``strict_null``: null only where the file has null (a target's mapping parameter, read as it is).
    ``rules``: the constraints of its keys (``{key: rule or {nested key: rule}}``), declared by the
    component that reads the mapping."""
    rules = rules or {}
    for k in node.keys():
        k = str(k)
        sub = f"{key}.{k}"
        if schema is not None and k not in schema:
            raise ConfigError(sub, f"unknown key; {key} has: {', '.join(map(str, schema))}")
        raw = node._get_node(k)
        if isinstance(raw, DictConfig) and "_target_" in raw:
            check_target_node(raw, sub)
            continue
        ref = schema.get(k) if schema is not None else None
        if isinstance(raw, DictConfig) and (schema is None or (isinstance(ref, dict) and "_target_" not in ref)):
            inner = rules.get(k)
            check_plain_node(raw, ref, sub, strict_null, inner if isinstance(inner, Mapping) else None)
            continue
        with _naming_the_origin(node, k, sub):
            value = _node_value(node, k, sub)
            if _non_finite(value):
                raise ConfigError(sub, f"must be a finite number, got {value!r}")
            kind = _type_of(ref)
            if strict_null and value is None and kind is not None:
                raise ConfigError(sub, f"expected {_NAMES[kind]} (as in conf/{key.split('.')[0]}), got null")
            if kind is not None and value is not None and not _fits(value, kind):
                raise ConfigError(sub, f"expected {_NAMES[kind]} (as in conf/{key.split('.')[0]}), got {value!r}")
            if kind == "list" and ref and value:
                kinds = {_type_of(x) for x in ref}
                if len(kinds) == 1 and None not in kinds:
                    k0 = kinds.pop()
                    bad = [x for x in value if not _fits(x, k0)]
                    if bad:
                        raise ConfigError(sub, f"items must be {_NAMES[k0]}, got {bad[0]!r}")
            rule = rules.get(k)
            if rule is not None and not isinstance(rule, Mapping):
                _check_bound(sub, value, rule)


# --------------------------------------------------------------------------------------------------
# the whole config

#: groups that are a mapping of named ``_target_`` nodes (or null to drop one)
NAMED_GROUPS = ("callbacks", "logger")

#: untyped sections an experiment adds beside the groups: their keys and the type of each (a value of that
#: type); the sections with settings are typed groups (``iris/iris_schema``, ``realism/realism_schema``)
SECTIONS = {
    "requires": {"name": "", "layout": "", "command": "", "instead": ""},
}

#: the run's own top-level keys (:func:`nodgaze.core.runner.run_task`): (type, extra rule)
TOP_LEVEL = {"seed": ("int", SEED), "train": ("bool", None), "test": ("bool", None),
             "skip_finished": ("bool", None), "task_name": ("str", None), "optimized_metric": ("str", None),
             "ckpt_path": ("str", None), "tags": ("list", None)}


@lru_cache(maxsize=1)
def _top_level_keys() -> frozenset:
    """Every top-level key a config may have: the entry configs' keys, the groups, the sections of
    :data:`SECTIONS` and the top-level keys experiments set (empty without conf/)."""
    d = conf_dir()
    if d is None:
        return frozenset()
    keys = set(SECTIONS) | {p.name for p in d.iterdir() if p.is_dir()}
    # the groups that exist only as schemas (iris, realism: an experiment's defaults list adds them)
    keys |= {g for g in ConfigStore.instance().list("") if not g.endswith(".yaml") and g != "hydra"}
    for f in [d / "train.yaml", d / "evaluate.yaml", d / "analyze.yaml", *sorted((d / "experiment").glob("*.yaml")),
              *sorted((d / "debug").glob("*.yaml")), *sorted((d / "hparams_search").glob("*.yaml"))]:
        keys |= {str(k) for k in (_yaml(str(f)) or {}) if k != "defaults"}
    return frozenset(keys)


def _check_task_function(cfg) -> None:
    """``task.fn`` (when the config names one) must import and be callable."""
    fn = cfg.get("task", {}).get("fn") if isinstance(cfg.get("task"), DictConfig) else None
    if not fn:
        return
    try:
        obj = _locate(fn)
    except Exception as e:  # noqa: BLE001 — hydra's _locate raises ImportError or its own errors
        raise ConfigError("task.fn", f"cannot import {fn!r} ({_last_line(e)})") from None
    if not callable(obj):
        raise ConfigError("task.fn", f"{fn!r} is not a function")


def validate_config(cfg, choices: Mapping | None = None) -> None:
    """Check a composed config (module docstring); raise :class:`ConfigError` naming the first bad key.

    ``choices``: Hydra's ``runtime.choices`` (group -> option), to find a ``_target_`` group's file when the
    group has several; read from the running Hydra job when not given.
    """
    if choices is None:
        try:
            choices = dict(HydraConfig.get().runtime.choices)
        except ValueError:
            choices = {}
    _check_task_function(cfg)
    for k, rule in TOP_LEVEL.items():
        if k in cfg:
            value = _node_value(cfg, k, k)
            kind, extra = rule
            if value is not None and not _fits(value, kind):
                raise ConfigError(k, f"expected {_NAMES[kind]}, got {value!r}")
            if extra is not None:
                _check_bound(k, value, extra)
    top = _top_level_keys()
    for k in cfg.keys():
        k = str(k)
        if top and k not in top:
            raise ConfigError(k, f"unknown top-level key; the config has: {', '.join(sorted(top))}")
        raw = cfg._get_node(k)
        if not isinstance(raw, DictConfig):
            continue
        if k in NAMED_GROUPS:
            for name in raw.keys():
                entry = raw._get_node(name)
                if not (entry is None or entry._is_none() or (isinstance(entry, DictConfig) and "_target_" in entry)):
                    raise ConfigError(f"{k}.{name}", f"must be a config with _target_ (or null to drop it), got "
                                                     f"{_node_value(raw, name, f'{k}.{name}')!r}")
        schema = OmegaConf.get_type(raw)
        if dataclasses.is_dataclass(schema) and "_target_" not in raw:
            # a typed group: Hydra composed it against its dataclass (a +key may have added a field it lacks);
            # the values against the ranges declared beside the fields, then its _target_ nodes (redirection.net)
            structured_config(schema, OmegaConf.to_container(raw, resolve=True), k)
            _walk(raw, k)
            continue
        if "_target_" in raw:
            f = _group_file(k, raw, choices) if k in choices else None
            check_target_node(raw, k, _schema_of(f) if f is not None else None)
        elif k in SECTIONS:
            check_plain_node(raw, SECTIONS[k], k)
        else:  # any other mapping without a schema (an entry config's inline one)
            check_plain_node(raw, None, k)
