"""Checkpoints that are safe to load: plain data and tensors only, a provenance section, clear errors.

A Lightning checkpoint is a pickle. Loading one with ``torch.load(weights_only=False)`` runs whatever
code the file names, so nodgaze never does that with a path a user gives. Instead:

- :class:`CheckpointProvenance` (a Lightning callback, in ``conf/callbacks/default.yaml``) rewrites the
  ``hyper_parameters`` of every checkpoint it saves into plain data (OmegaConf containers to dicts; a
  Hydra ``_partial_`` optimiser or any other object to its ``repr``) and adds a ``"nodgaze"`` section:
  the format version, the LightningModule and network classes, the package version and git commit, and
  the model config that built it;
- :func:`read_checkpoint` loads with ``weights_only=True`` (tensors, numbers, strings, containers — no
  globals at all) and checks that section: a foreign file, a checkpoint of another model class or of
  another format gives a :class:`~nodgaze.core.errors.DataError` that names the file and both sides.

Lightning's own loading (``trainer.fit/test(ckpt_path=..., weights_only=True)``) then reads the same
file without unpickling code.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import torch
from lightning.pytorch.callbacks import Callback
from omegaconf import DictConfig, ListConfig, OmegaConf

from nodgaze.core.errors import DataError
from nodgaze.core.provenance import git_commit, package_version

__all__ = ["CHECKPOINT_FORMAT", "SECTION", "CheckpointProvenance", "class_path", "plain_data", "read_checkpoint"]

CHECKPOINT_FORMAT = 1
SECTION = "nodgaze"
_SCALARS = (str, int, float, bool, type(None))


def class_path(obj: Any) -> str | None:
    """``module.QualName`` of an object's class (None for None)."""
    if obj is None:
        return None
    cls = obj if isinstance(obj, type) else type(obj)
    return f"{cls.__module__}.{cls.__qualname__}"


def plain_data(x: Any) -> Any:
    """``x`` as data that ``torch.load(weights_only=True)`` accepts: scalars, tensors, lists and dicts of
    them; OmegaConf containers resolved to plain ones; any other object replaced by its ``repr``."""
    if isinstance(x, (DictConfig, ListConfig)):
        return plain_data(OmegaConf.to_container(x, resolve=True))
    if isinstance(x, _SCALARS) or isinstance(x, torch.Tensor):
        return x
    if isinstance(x, dict):
        return {str(k): plain_data(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain_data(v) for v in x]
    if hasattr(x, "item") and getattr(x, "ndim", 1) == 0:  # numpy scalars
        return x.item()
    return repr(x)


class CheckpointProvenance(Callback):
    """Writes the ``"nodgaze"`` section into every checkpoint and keeps its hyper-parameters plain."""

    def __init__(self, model_config: Any = None):
        super().__init__()
        self.model_config = plain_data(model_config)

    def on_save_checkpoint(self, trainer, pl_module, checkpoint: dict) -> None:
        if "hyper_parameters" in checkpoint:
            checkpoint["hyper_parameters"] = plain_data(dict(checkpoint["hyper_parameters"]))
        checkpoint[SECTION] = {
            "format": CHECKPOINT_FORMAT,
            "module": class_path(pl_module),
            "net_class": class_path(getattr(pl_module, "net", None)),
            "version": package_version(),
            "commit": git_commit(),
            "model_config": self.model_config,
        }


def _first_line(e: Exception) -> str:
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    return lines[-1] if lines and "Weights only load failed" in lines[0] else (lines[0] if lines else type(e).__name__)


def read_checkpoint(path: str | Path, module: str | type | None = None) -> dict:
    """Load a nodgaze checkpoint safely (module docstring); ``module``: the LightningModule class (or its
    ``module.QualName``) the checkpoint must have been written by."""
    path = Path(path)
    if not path.is_file():
        raise DataError(path, "checkpoint not found")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:
        detail = next((ln.strip() for ln in str(e).splitlines() if "Unsupported global" in ln), None)
        if detail is None:
            raise DataError(path, f"not a readable PyTorch checkpoint ({_first_line(e)})") from None
        raise DataError(path, "refusing to load: the file holds Python objects beyond plain data and tensors, "
                              f"so it is not a nodgaze checkpoint or was written by an older version ({detail})") from None
    except (RuntimeError, EOFError, OSError, ValueError, AttributeError, ImportError) as e:
        raise DataError(path, f"not a readable PyTorch checkpoint ({type(e).__name__}: {_first_line(e)})") from None
    if not isinstance(ckpt, dict) or not isinstance(ckpt.get(SECTION), dict) or "state_dict" not in ckpt:
        raise DataError(path, f"not a nodgaze checkpoint: no '{SECTION}' section or no state_dict (written by "
                              "another program, or by nodgaze before checkpoints carried their provenance)")
    info = ckpt[SECTION]
    if info.get("format") != CHECKPOINT_FORMAT:
        raise DataError(path, f"checkpoint format {info.get('format')!r} (nodgaze {info.get('version')}), but this "
                              f"nodgaze reads format {CHECKPOINT_FORMAT}")
    want = module if isinstance(module, str) or module is None else class_path(module)
    if want is not None and info.get("module") != want:
        raise DataError(path, f"checkpoint of {info.get('module')} (network {info.get('net_class')}), but the "
                              f"configured model is {want}")
    return ckpt
