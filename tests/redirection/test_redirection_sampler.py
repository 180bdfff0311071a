"""The bilinear sampler of eq. 6.2 against exact expectations."""

import numpy as np
import pytest
import torch

from nodgaze.redirection.sampler import identity_field, warp


def _pattern():
    img = torch.zeros(1, 1, 12, 16)
    img[0, 0, 4:7, 5:9] = torch.arange(12, dtype=torch.float32).reshape(3, 4) / 12 + 0.1
    return img


@pytest.mark.parametrize("padding", ["zeros", "border"])
def test_identity_field_reproduces_the_image(padding):
    img = torch.rand(3, 2, 36, 60, generator=torch.Generator().manual_seed(0))
    out = warp(img, identity_field(3, 36, 60), padding)
    assert torch.allclose(out, img, atol=1e-5)


def test_integer_shift_moves_the_pattern_by_that_many_pixels():
    img = _pattern()
    field = identity_field(1, 12, 16).clone()
    field[:, 0] -= 3  # output (x, y) reads input (x - 3, y + 2): the pattern moves 3 right, 2 up
    field[:, 1] += 2
    out = warp(img, field, "zeros")
    expected = torch.zeros_like(img)
    expected[0, 0, 2:5, 8:12] = img[0, 0, 4:7, 5:9]
    assert torch.allclose(out, expected, atol=1e-5)
    ys, xs = np.nonzero(out[0, 0].numpy() > 0.05)
    assert (ys.min(), xs.min()) == (2, 8)


def test_half_pixel_shift_is_the_bilinear_average_of_eq_6_2():
    img = _pattern()
    field = identity_field(1, 12, 16).clone()
    field[:, 0] += 0.5
    out = warp(img, field, "zeros")[0, 0]
    src = img[0, 0]
    expected = 0.5 * (src[:, :-1] + src[:, 1:])
    assert torch.allclose(out[:, :-1], expected, atol=1e-5)


def test_the_sampler_is_differentiable_in_the_field():
    img = _pattern()
    field = identity_field(1, 12, 16).clone().requires_grad_(True)
    warp(img, field, "zeros").sum().backward()
    assert field.grad is not None and field.grad.abs().sum() > 0


def test_bad_field_shape_is_rejected():
    with pytest.raises(ValueError, match="field must be"):
        warp(torch.zeros(2, 1, 4, 4), torch.zeros(2, 3, 4, 4))
