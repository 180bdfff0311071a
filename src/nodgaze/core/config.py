"""Typed configs: a config section checked against its dataclass schema, errors naming the config key.

Hydra composes a group against the schema registered in its ConfigStore (:mod:`nodgaze.configs`), so a
wrong key or a value of the wrong type fails when the job starts; :func:`structured_config` does the same
check for a plain dict (library use, tests) and turns OmegaConf's errors into
:class:`~nodgaze.core.errors.ConfigError` with the full key path and what is allowed.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from nodgaze.core.errors import ConfigError

__all__ = ["structured_config", "config_error"]

T = TypeVar("T")


def config_error(e: Exception, prefix: str) -> ConfigError:
    """A :class:`ConfigError` from an OmegaConf error: ``<prefix>.<full_key>`` and OmegaConf's first line."""
    key = getattr(e, "full_key", None) or ""
    msg = str(getattr(e, "msg", None) or e).splitlines()[0]
    if "not in" in msg and getattr(e, "object_type", None) is not None and dataclasses.is_dataclass(e.object_type):
        msg += f"; known: {', '.join(f.name for f in dataclasses.fields(e.object_type))}"
    return ConfigError(f"{prefix}.{key}" if key else prefix, msg)


def structured_config(schema: type[T], cfg: Any = None, prefix: str = "") -> T:
    """``schema`` (a dataclass) filled from ``cfg`` (a dict, a DictConfig or None), type-checked by
    OmegaConf; the dataclass's ``__post_init__`` checks the values."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), cfg if cfg is not None else {})
        return OmegaConf.to_object(merged)
    except OmegaConfBaseException as e:
        raise config_error(e, prefix) from None
