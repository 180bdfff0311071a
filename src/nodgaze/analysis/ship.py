"""``python -m nodgaze.analysis.ship <run>/checkpoints/best.ckpt [out.pt]`` — turn a trained gaze
checkpoint into the small file the analysis ships (docs/analysis.md, "Shipped models").

Keeps what :func:`nodgaze.gaze.load` reads — the ``nodgaze`` section (net kind and config, the CLGM
artefact, provenance) and the net's weights — and drops the optimizer and trainer state; checks that the
shipped file predicts exactly what the checkpoint predicts, and prints its size and SHA-256.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

import nodgaze.gaze

from nodgaze.analysis.tasks import SHIPPED_GAZE_MODEL

from nodgaze.core.cache import sha256_file

from nodgaze.core.checkpoints import read_checkpoint

__all__ = ["ship_gaze_model", "GAZE_MODEL_VERSION"]

# bump when the shipped gaze model is retrained (2026.12.1: clgm_synthetic.pt; 2026.12.2: the crops before the
# pixel-convention fix; 2026.12.3: the training eyes on a flat skin patch; 2026.12.4: in rendered faces)
GAZE_MODEL_VERSION = "2026.12.4"


def ship_gaze_model(ckpt: str | Path, out: str | Path, version: str = GAZE_MODEL_VERSION) -> dict:
    ck = read_checkpoint(ckpt)
    slim = {"nodgaze": {**ck["nodgaze"], "shipped_version": str(version)}, "state_dict": {k: v for k, v in ck["state_dict"].items() if k.startswith("net.")}}
    for key in ("epoch", "global_step", "pytorch-lightning_version"):
        if key in ck:
            slim[key] = ck[key]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.save(slim, out)
    a, b = nodgaze.gaze.load(ckpt), nodgaze.gaze.load(out)
    rng = np.random.default_rng(0)
    x = rng.integers(0, 256, (16, *a.image_hw), dtype=np.uint8)
    h = rng.uniform(-0.4, 0.4, (16, 2))
    diff = float(np.abs(a.predict(x, h)["gaze"] - b.predict(x, h)["gaze"]).max())
    if diff > 1e-6:
        raise RuntimeError(f"the shipped file predicts differently from {ckpt} (max |diff| {diff:g} rad)")
    return {"path": str(out), "version": str(version), "bytes": out.stat().st_size, "sha256": sha256_file(out), "kind": b.kind,
            "epoch": slim.get("epoch"), "max_abs_diff_rad": diff}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ckpt")
    p.add_argument("out", nargs="?", default=str(Path(__file__).resolve().parents[1] / "gaze" / "models" / SHIPPED_GAZE_MODEL))
    p.add_argument("--version", default=GAZE_MODEL_VERSION)
    info = ship_gaze_model(**vars(p.parse_args(argv)))
    for k, v in info.items():
        print(f"{k}: {v}")


if __name__ == "__main__":
    main()
