"""Nod test helpers: settings from the one place that holds the defaults (conf/nod/default.yaml)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parents[2]


def nod_defaults(**overrides):
    """:class:`NodSettings` of conf/nod/default.yaml with ``overrides`` (the config route, instantiate)."""
    from nodgaze.nod.config import nod_settings

    node = OmegaConf.load(ROOT / "conf" / "nod" / "default.yaml")
    for k, v in overrides.items():
        OmegaConf.update(node, k, list(v) if isinstance(v, tuple) else v, merge=False)
    return nod_settings(OmegaConf.create({"nod": node}))


