"""TensorBoard pictures of the gaze systems: crops with gaze and landmarks, per-subject bars, CLGM modes."""

from __future__ import annotations

import functools
import logging

import cv2
import numpy as np
import torch

from nodgaze.core.viz import draw_gaze, image_grid
from nodgaze.synth.eyeimages import EyeParams, EyeRenderer

log = logging.getLogger(__name__)

UP = 3  # crops are drawn 3x enlarged


def _tile(img: np.ndarray) -> np.ndarray:
    img = img[0] if img.shape[0] == 1 else img.transpose(1, 2, 0)
    img = (np.clip(img, 0, 1) * 255).astype(np.uint8)
    big = np.kron(img, np.ones((UP, UP), np.uint8)) if img.ndim == 2 else img.repeat(UP, 0).repeat(UP, 1)
    return np.repeat(big[..., None], 3, axis=2) if big.ndim == 2 else big


def _draw_landmarks(big: np.ndarray, lm: np.ndarray, color=(0, 255, 255)) -> np.ndarray:
    for i, (x, y) in enumerate(lm):
        if np.isfinite(x) and np.isfinite(y):
            cv2.circle(big, (int(round(x * UP)), int(round(y * UP))), 2 if i == 16 else 1,
                       (0, 0, 255) if i == 16 else color, -1)
    return big


def gaze_landmark_grid(images: np.ndarray, gaze_true: np.ndarray, gaze_pred: np.ndarray,
                       landmarks: np.ndarray | None = None) -> np.ndarray:
    """RGB grid: each crop with the true (green) and predicted (red) gaze and the predicted landmarks
    (yellow; the iris centre red)."""
    tiles = []
    for i in range(len(images)):
        big = np.ascontiguousarray(_tile(images[i]))
        if landmarks is not None:
            big = _draw_landmarks(big, landmarks[i])
        big = draw_gaze(big, gaze_true[i], color=(0, 255, 0), thickness=2)
        big = draw_gaze(big, gaze_pred[i], color=(0, 0, 255), thickness=2)
        tiles.append(big)
    return image_grid(tiles, ncols=8)[..., ::-1].copy()  # BGR -> RGB


def subject_bar_figure(per_subject: dict):
    """A matplotlib bar chart of the mean angular error per test subject."""
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(max(3.0, 0.6 * len(per_subject)), 3.0))
    names = list(per_subject)
    ax.bar(names, [per_subject[n] for n in names], color="tab:blue")
    ax.set_ylabel("angular error (deg)")
    ax.set_title("per test subject")
    fig.tight_layout()
    return fig


@functools.lru_cache(maxsize=2)
def _eye_renderer(height: int, width: int):
    """The project's eye renderer (:class:`nodgaze.synth.eyeimages.EyeRenderer`, the UnityEyes assets), once."""
    return EyeRenderer(height=height, width=width)


def _rendered_eye(pitchyaw, hw) -> np.ndarray | None:
    """A frontal mean-shape eye (head pitch/yaw 0) looking at ``pitchyaw`` (radians), grey uint8 ``hw``;
    None when the renderer's assets are not available."""
    try:
        r = _eye_renderer(int(hw[0]), int(hw[1]))
    except Exception as e:  # noqa: BLE001 — a picture only: fall back to a plain background, say why
        log.warning("CLGM modes drawn on a plain background: the eye renderer is not available (%s)", e)
        return None
    img = r.render(EyeParams(shape=r.assets.coeff_mean, eye_pitchyaw=np.asarray(pitchyaw, np.float64))).image
    return cv2.cvtColor((np.clip(img, 0, 1) * 255).astype(np.uint8), cv2.COLOR_RGB2GRAY)


def clgm_mode_tiles(decoder, k: float = 2.0, num_modes: int = 6, hw=(36, 60)) -> list[dict]:
    """The CLGM modes (thesis §5.5, eq. 5.3-5.5): for components ``j < num_modes`` and
    ``c`` in (-k, 0, +k), alpha = c·e_j (alpha is in units of sqrt(eigenvalue), so c = ±k is the mean ± k
    standard deviations of the mode), decoded at frontal head with the artefact's s0 and t0 to landmarks
    ``(17, 2)`` and a gaze; ``background``: the project's renderer's frontal mean-shape eye at that gaze
    (:mod:`nodgaze.synth.eyeimages`), grey ``hw`` uint8 (None without the renderer's assets)."""
    out = []
    n = min(num_modes, decoder.n_components)
    with torch.no_grad():
        for j in range(n):
            for c in (-k, 0.0, k):
                alpha = torch.zeros(1, decoder.n_components)
                alpha[0, j] = c
                lm, g = decoder(alpha, decoder.scale0.reshape(1), decoder.translation0[None], torch.zeros(1, 2))
                g = g[0].numpy().astype(np.float64)
                out.append({"component": j, "coef": c, "landmarks": lm[0].numpy(), "gaze": g,
                            "background": _rendered_eye(g, hw)})
    return out


def clgm_modes_image(decoder, k: float = 2.0, num_modes: int = 6, hw=(36, 60)) -> np.ndarray:
    """RGB picture of the first CLGM modes (:func:`clgm_mode_tiles`): rows = components, columns = mean - k sd,
    mean, mean + k sd; each a rendered eye at the mode's gaze with the decoded landmarks (yellow, iris
    centre red) and the decoded gaze (green) drawn on it."""
    tiles = []
    for t in clgm_mode_tiles(decoder, k, num_modes, hw):
        bg = t["background"]
        big = (np.repeat(np.kron(bg, np.ones((UP, UP), np.uint8))[..., None], 3, axis=2) if bg is not None
               else np.full((hw[0] * UP, hw[1] * UP, 3), 90, np.uint8))
        big = _draw_landmarks(np.ascontiguousarray(big), t["landmarks"])
        big = draw_gaze(big, t["gaze"], origin=tuple(t["landmarks"][16] * UP), color=(0, 255, 0), thickness=2)
        tiles.append(big)
    return image_grid(tiles, ncols=3)[..., ::-1].copy()
