"""Nod test helpers: settings as the config route makes them (conf/nod/default.yaml on the estimators' defaults)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parents[2]


def nod_defaults(**overrides):
    """:class:`NodSettings` of conf/nod/default.yaml with ``overrides`` (the config route, instantiate)."""
    from nodgaze.nod.config import estimator_defaults, nod_settings

    # the YAML starts from the estimators' defaults (the registry's nod/estimator_defaults node)
    node = OmegaConf.merge(estimator_defaults(), OmegaConf.load(ROOT / "conf" / "nod" / "default.yaml"))
    node.pop("defaults", None)
    for k, v in overrides.items():
        OmegaConf.update(node, k, list(v) if isinstance(v, tuple) else v, merge=False)
    return nod_settings(OmegaConf.create({"nod": node}))


