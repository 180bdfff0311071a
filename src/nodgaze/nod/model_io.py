"""Saving and loading nod models with ``skops.io`` — no pickle (the hardening issue: a model file must not
be able to run code when it is loaded).

A model file is a skops archive of a plain dictionary::

    {"format": "nodgaze.nod/3", "version": <model version>, "detector": the offline detector (nod + shake),
     "online": its causal twin or None, "settings": the nod settings it was trained with,
     "info": what it was trained on and how it was selected}

A detector is either a :class:`~nodgaze.nod.detector.NodDetector` (SVM; skops stores the scikit-learn
objects) or a :class:`~nodgaze.nod.temporal.TemporalNodDetector` (the temporal CNN), stored as the plain
dictionary of :meth:`~nodgaze.nod.temporal.TemporalNodDetector.to_state` — its parameters and its
weights as NumPy arrays, no torch object and no pickle — and rebuilt with ``from_state`` (strict: a
missing, extra or misshapen tensor is refused). Files of format ``nodgaze.nod/2`` (SVM only) still load.

Loading checks every type the archive would construct against :data:`TRUSTED_TYPES` (our detector, its
feature selector, the scikit-learn pipeline parts, NumPy); anything else — or a file that is not a skops
archive, or an old ``.joblib`` pickle — raises :class:`~nodgaze.core.errors.DataError` naming the file and
the refused types, before anything is constructed.

The shipped default model is ``nodgaze/nod/models/nod_default.skops`` (package data): the temporal CNN
and its causal twin, trained and selected by ``python evaluate.py experiment=nod_crossgen nod.learned=[cnn]
nod.export=src/nodgaze/nod/models/nod_default.skops`` (docs/nod.md, "The shipped model").
"""

from __future__ import annotations

import hashlib
import zipfile
from dataclasses import asdict, is_dataclass
from pathlib import Path

from nodgaze.core.errors import DataError
from nodgaze.nod.temporal import TemporalNodDetector

__all__ = ["FORMAT", "MODEL_VERSION", "SHIPPED_SHA256", "TRUSTED_TYPES", "save_model", "load_model",
           "shipped_model_path", "sha256_of"]

FORMAT = "nodgaze.nod/3"
READABLE_FORMATS = ("nodgaze.nod/2", FORMAT)
MODEL_VERSION = "2026.12.3"   # version of the shipped model; bump when nod_default.skops is retrained
SHIPPED_SHA256 = "f408dc231ab3843b06cc42e28d2156fac9581e750f9d98594c484b7c3e1e2e1e"  # sha256 of the shipped nod_default.skops of MODEL_VERSION (docs/nod.md; a test checks it)

TRUSTED_TYPES = frozenset({
    "nodgaze.nod.detector.NodDetector",
    "nodgaze.nod.features.FeatureSelector",
    "sklearn.pipeline.Pipeline",
    "sklearn.preprocessing._data.StandardScaler",
    "sklearn.svm._classes.SVC",
    "numpy.ndarray",
    "numpy.dtype",
    "numpy.float64",
    "numpy.int64",
    "numpy.int32",
    "numpy.str_",
    "numpy.bool_",
    "builtins.tuple",
    "builtins.NoneType",
})


def shipped_model_path() -> Path:
    """The shipped default detector (package data)."""
    p = Path(__file__).resolve().parent / "models" / "nod_default.skops"
    if not p.exists():
        raise DataError(p, "the shipped nod model is missing from the package; set nod.model=<file.skops>")
    return p


def sha256_of(path: str | Path) -> str:
    """Hex sha256 of a file (the shipped model's identity, docs/nod.md)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _plain(x):
    if is_dataclass(x):
        return _plain(asdict(x))
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _storable(det):
    """A detector as skops stores it: the temporal CNN as its plain state dictionary, the SVM as is."""
    return det.to_state() if hasattr(det, "to_state") else det


def _rebuilt(path: Path, det):
    if isinstance(det, dict):
        try:
            return TemporalNodDetector.from_state(det)
        except Exception as e:  # noqa: BLE001 — a wrong or damaged state, whatever torch raises
            raise DataError(path, f"not a readable temporal-CNN detector ({type(e).__name__}: {e})") from None
    return det


def save_model(path: str | Path, detector, settings=None, online=None, info: dict | None = None,
               version: str = MODEL_VERSION) -> Path:
    """Write a model file (the module docstring's layout) with ``skops.io.dump``."""
    # in function: skops adds ~4 s to start-up (python -X importtime)
    import skops.io as sio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    obj = {"format": FORMAT, "version": version, "detector": _storable(detector), "online": _storable(online),
           "settings": _plain(settings) if settings is not None else {}, "info": _plain(info or {})}
    sio.dump(obj, path)
    return path


def load_model(path: str | Path, bundle: bool = False):
    """The offline detector of a model file (``bundle=True``: the whole dictionary); only
    :data:`TRUSTED_TYPES` are constructed, anything else raises :class:`DataError`."""
    # in function: skops adds ~4 s to start-up (python -X importtime)
    import skops.io as sio

    path = Path(path)
    if not path.is_file():
        raise DataError(path, "no such model file")
    if not zipfile.is_zipfile(path):
        raise DataError(path, "not a skops model archive (old .joblib pickles are refused: retrain, or "
                              "use the shipped model)")
    try:
        untrusted = set(sio.get_untrusted_types(file=path))
        refused = sorted(untrusted - TRUSTED_TYPES)
        if refused:
            raise DataError(path, f"refusing to load types outside the trusted list: {refused}")
        obj = sio.load(path, trusted=sorted(untrusted))
    except DataError:
        raise
    except Exception as e:  # noqa: BLE001 — a corrupt or foreign archive, whatever skops raises
        raise DataError(path, f"not a readable nod model ({type(e).__name__}: {e})") from None
    if not isinstance(obj, dict) or obj.get("format") not in READABLE_FORMATS or "detector" not in obj:
        raise DataError(path, f"not a nod model file (expected format {FORMAT!r})")
    obj["detector"], obj["online"] = _rebuilt(path, obj["detector"]), _rebuilt(path, obj.get("online"))
    return obj if bundle else obj["detector"]
