"""Low-order surfaces: fitting a bowl, measuring it, and flattening height and normals together."""

from __future__ import annotations

import numpy as np
import pytest

from selvedge.capture.flatness import fit_low_order_surface, flatten_surface
from selvedge.capture.integration import gradients_from_normals


def bowl(shape, depth):
    rows, cols = shape
    y, x = np.mgrid[0:rows, 0:cols].astype(np.float64)
    u = (x - (cols - 1) / 2) / (max(shape) / 2)
    v = ((rows - 1) / 2 - y) / (max(shape) / 2)
    return depth * (u**2 + v**2) / 2


def normals_of(height):
    gy, gx = np.gradient(height)
    n = np.dstack([-gx, gy, np.ones_like(height)])  # rows grow downward: dz/dy = -dz/drow
    return (n / np.linalg.norm(n, axis=2, keepdims=True)).astype(np.float32)


def test_fit_recovers_a_bowl_exactly():
    shape = (60, 80)
    height = bowl(shape, 10.0) + 0.3  # a bowl and an offset
    surface = fit_low_order_surface(height, degree=2)
    np.testing.assert_allclose(surface.evaluate(shape), height, atol=1e-4)
    # Its depth: the corner of the longer side is at u = 1, v = 0.75 from the centre.
    expected = 10.0 * (1 + 0.75**2) / 2 * (79 / 80) ** 2
    assert surface.peak_to_valley(shape) == pytest.approx(expected, rel=0.03)


def test_a_tilt_is_not_a_bowl():
    shape = (40, 40)
    y, x = np.mgrid[0:40, 0:40].astype(np.float64)
    surface = fit_low_order_surface(0.2 * x - 0.1 * y, degree=2)
    assert surface.peak_to_valley(shape) < 1e-6


def test_fit_ignores_masked_and_nan_pixels():
    shape = (50, 50)
    height = bowl(shape, 4.0)
    noisy = height.copy()
    noisy[:10] = 1e6
    mask = np.ones(shape, bool)
    mask[:10] = False
    noisy[20, 20] = np.nan
    surface = fit_low_order_surface(noisy, mask=mask, degree=2)
    np.testing.assert_allclose(surface.evaluate(shape), height, atol=1e-4)


def test_flatten_keeps_the_relief_and_bends_the_normals_with_the_height():
    shape = (64, 64)
    y, x = np.mgrid[0:64, 0:64].astype(np.float64)
    relief = 0.8 * np.sin(2 * np.pi * x / 8) * np.sin(2 * np.pi * y / 8)
    bent = relief + bowl(shape, 12.0)
    flat, normals, removed = flatten_surface(bent.astype(np.float32), normals_of(bent), degree=2)
    assert removed.peak_to_valley(shape) > 10.0
    residual = flat - np.median(flat) - (relief - np.median(relief))
    assert np.abs(residual).max() < 0.05
    # The flattened normals are those of the relief alone.
    p, q = gradients_from_normals(normals)
    p0, q0 = gradients_from_normals(normals_of(relief))
    inner = (slice(2, -2), slice(2, -2))
    assert np.abs(p - p0)[inner].max() < 0.02 and np.abs(q - q0)[inner].max() < 0.02


@pytest.mark.parametrize("degree", [0, 5])
def test_degree_out_of_range_is_refused(degree):
    with pytest.raises(ValueError, match="degree"):
        fit_low_order_surface(np.zeros((8, 8)), degree=degree)
