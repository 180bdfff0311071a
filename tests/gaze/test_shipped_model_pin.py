"""The shipped gaze model is the file its pin names (as the nod model's SHIPPED_SHA256): a re-ship changes
the model and the one line of src/nodgaze/gaze/models/SHA256SUMS together (`sha256sum FILE > SHA256SUMS`
format, checkable with `sha256sum -c`)."""

from __future__ import annotations

import hashlib
from pathlib import Path

MODELS = Path(__file__).resolve().parents[2] / "src" / "nodgaze" / "gaze" / "models"


def _pins() -> dict[str, str]:
    out = {}
    for line in (MODELS / "SHA256SUMS").read_text().splitlines():
        if line.strip():
            digest, name = line.split(maxsplit=1)
            out[name.lstrip("*")] = digest
    return out


def test_every_shipped_gaze_model_is_pinned_and_matches_its_pin():
    from nodgaze.analysis.tasks import SHIPPED_GAZE_MODEL

    pins = _pins()
    shipped = sorted(p.name for p in MODELS.glob("*.pt"))
    assert SHIPPED_GAZE_MODEL in shipped and sorted(pins) == shipped, (pins, shipped)
    for name, digest in pins.items():
        got = hashlib.sha256((MODELS / name).read_bytes()).hexdigest()
        assert got == digest, f"{MODELS / name}: sha256 {got} differs from its pin in SHA256SUMS ({digest})"
