"""TensorBoard pictures of the gaze models: the CLGM modes drawn on a rendered eye (nodgaze.gaze.viz)."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.gaze.clgm import load_or_build
from nodgaze.gaze.decoder import GeometricDecoder
from nodgaze.gaze.viz import UP, clgm_mode_tiles, clgm_modes_image


@pytest.fixture(scope="module")
def decoder(tmp_path_factory):
    return GeometricDecoder(load_or_build(cache_dir=tmp_path_factory.mktemp("cache"), num_samples=200, seed=2))


def test_modes_are_drawn_on_a_rendered_eye(decoder):
    tiles = clgm_mode_tiles(decoder, k=2.0, num_modes=2)
    assert [(t["component"], t["coef"]) for t in tiles] == [(0, -2.0), (0, 0.0), (0, 2.0), (1, -2.0), (1, 0.0), (1, 2.0)]
    for t in tiles:
        bg = t["background"]
        # a rendered eye, not a blank crop: skin, sclera and a dark iris (the old blank tile had std 0)
        assert bg.shape == (36, 60) and bg.astype(float).std() > 15.0
        # the iris is darker than the crop: the renderer looked where the mode's gaze says
        ix, iy = np.clip(np.round(t["landmarks"][16]).astype(int), (2, 2), (57, 33))
        assert bg[iy - 2:iy + 3, ix - 2:ix + 3].mean() < bg.mean()
    # -k and +k of a mode: different landmarks, a different gaze, so a different eye underneath
    for lo, hi in ((tiles[0], tiles[2]), (tiles[3], tiles[5])):
        assert np.abs(lo["landmarks"] - hi["landmarks"]).max() > 0.5
        assert np.abs(lo["background"].astype(int) - hi["background"].astype(int)).mean() > 1.0


def test_the_overlays_differ_between_minus_and_plus_k(decoder):
    img = clgm_modes_image(decoder, k=2.0, num_modes=1)
    tiles = clgm_mode_tiles(decoder, k=2.0, num_modes=1)
    h, w, pad = 36 * UP, 60 * UP, 2  # core.viz.image_grid: 3 columns, 2 px padding
    assert img.shape == (h + 2 * pad, 3 * (w + pad) + pad, 3) and img.dtype == np.uint8
    overlays = []
    for i, t in enumerate(tiles):  # the overlay pixels: where the tile differs from its rendered background
        tile = img[pad:pad + h, pad + i * (w + pad):pad + i * (w + pad) + w].astype(int)
        bg = np.kron(t["background"], np.ones((UP, UP), np.uint8)).astype(int)
        np.testing.assert_array_equal(np.median(np.abs(tile - bg[..., None])), 0)  # the eye is the background
        overlays.append(np.abs(tile - bg[..., None]).max(axis=2) > 30)
    assert all(o.sum() > 50 for o in overlays)  # landmarks and the gaze arrow are drawn
    assert (overlays[0] ^ overlays[2]).sum() > 50  # and elsewhere at -k than at +k
