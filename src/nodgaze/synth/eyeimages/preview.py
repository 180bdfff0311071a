"""A grid of example renders: ``python -m nodgaze.synth.eyeimages.preview docs/images/eyes_grid.png`` (thesis §5.3).

Rows: random ``synthetic`` people in colour at 72x120; the 36x60 grayscale ``real_like`` samples that
``make_gaze_set`` returns (sensor effects on, shown 2x); one §6.4.1 group (same person, lighting and head
pose, different gazes); landmarks (green lid, blue caruncle, red limbus, yellow iris centre) and the
segmentation map (sclera / iris) of the group. Deterministic (seed 7); nothing is cached.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

from nodgaze.eyes.segmentation import IRIS, SCLERA

from nodgaze.synth.eyeimages.dataset import render_samples

__all__ = ["make_grid", "main"]

COLS = 8


def _row(images, gap: int = 2) -> np.ndarray:
    h = images[0].shape[0]
    pad = np.full((h, gap, 3), 255, np.uint8)
    parts = []
    for im in images:
        parts += [im, pad]
    return np.concatenate(parts[:-1], axis=1)


def _rgb(img) -> np.ndarray:
    a = np.asarray(img)
    if a.dtype != np.uint8:
        a = np.clip(np.rint(a * 255), 0, 255).astype(np.uint8)
    return np.repeat(a[..., None], 3, axis=2) if a.ndim == 2 else a


def make_grid(seed: int = 7, shared_dir=None) -> np.ndarray:
    """The preview grid as an RGB uint8 image."""
    big = dict(height=72, width=120, cache=False, num_workers=1, shared_dir=shared_dir)
    syn = render_samples(domain="synthetic", num_samples=2 * COLS, seed=seed, color=True, **big)
    real = render_samples(domain="real_like", num_subjects=COLS, samples_per_subject=1, seed=seed,
                          cache=False, num_workers=1, shared_dir=shared_dir)
    grp = render_samples(domain="synthetic", num_samples=COLS, groups=COLS, seed=seed + 1, color=True,
                         gaze_range_deg=(30.0, 40.0), head_range_deg=(15.0, 20.0), **big)
    rows = [_row([_rgb(x) for x in syn.samples.images[:COLS]]), _row([_rgb(x) for x in syn.samples.images[COLS:]]),
            _row([cv2.resize(_rgb(x), (120, 72), interpolation=cv2.INTER_NEAREST) for x in real.samples.images])]
    order = np.argsort(grp.samples.gaze[:, 1])  # group sorted by yaw, like Fig. 6.3's rows
    rows.append(_row([_rgb(grp.samples.images[i]) for i in order]))
    seg = grp.segmentation()
    marked = []
    for i in order:
        im = _rgb(grp.samples.images[i]).copy()
        lm = grp.arrays["landmarks55"][i]
        for j, q in enumerate(lm):
            color = (0, 220, 0) if j < 16 else ((60, 120, 255) if j < 23 else (255, 40, 40))
            cv2.circle(im, (int(round(q[0] * 4)), int(round(q[1] * 4))), 4, color, -1, lineType=cv2.LINE_AA, shift=2)
        c = grp.arrays["iris_center"][i]
        cv2.circle(im, (int(round(c[0] * 4)), int(round(c[1] * 4))), 6, (255, 230, 0), -1, cv2.LINE_AA, 2)
        marked.append(im)
    rows.append(_row(marked))
    seg_rgb = []
    for i in order:
        m = np.zeros(seg[i].shape + (3,), np.uint8)
        m[seg[i] == SCLERA] = (235, 235, 235)
        m[seg[i] == IRIS] = (150, 80, 30)
        seg_rgb.append(m)
    rows.append(_row(seg_rgb))
    width = max(r.shape[1] for r in rows)
    gap = np.full((3, width, 3), 255, np.uint8)
    out = []
    for r in rows:
        out += [r, gap]
    return np.concatenate(out[:-1], axis=0)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m nodgaze.synth.eyeimages.preview OUT.png", file=sys.stderr)
        return 2

    path = Path(argv[0])
    path.parent.mkdir(parents=True, exist_ok=True)
    grid = make_grid()
    # A 256-colour palette keeps the committed PNG small (< 300 KB).
    Image.fromarray(grid).quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    print(f"wrote {path} ({path.stat().st_size // 1024} KB, {grid.shape[1]}x{grid.shape[0]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
