"""The per-tile light model: flat-field bands, divisors and near-light directions per pixel."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from selvedge.capture.illumination import FlatField, Illumination, resize_weights
from selvedge.capture.lights import NearLights, pixel_points
from selvedge.synth import default_lights


@pytest.mark.parametrize("source, target", [(16, 100), (7, 33), (32, 32), (40, 9)])
def test_resize_weights_sample_like_opencv(source, target):
    rng = np.random.default_rng(0)
    row = rng.random(source).astype(np.float32)
    lower, upper, weight = resize_weights(source, target)
    ours = row[lower] * (1 - weight) + row[upper] * weight
    theirs = cv2.resize(row[None, :], (target, 1), interpolation=cv2.INTER_LINEAR)[0]
    np.testing.assert_allclose(ours, theirs, atol=1e-5)


def test_flat_field_bands_equal_the_whole_upsampled_map():
    rng = np.random.default_rng(1)
    gains = (0.5 + rng.random((2, 12, 20, 3))).astype(np.float32)
    field = FlatField(gains, (90, 150))
    whole = np.stack([cv2.resize(g, (150, 90), interpolation=cv2.INTER_LINEAR) for g in gains])
    bands = np.concatenate([field.band(r0, min(90, r0 + 17)) for r0 in range(0, 90, 17)], axis=1)
    np.testing.assert_allclose(bands, whole, atol=1e-5)


def test_flat_field_refuses_non_positive_gains():
    with pytest.raises(ValueError, match="positive"):
        FlatField(np.zeros((1, 4, 4, 3)), (8, 8))


def test_tile_divisor_is_intensity_times_gain_times_falloff():
    H, W = 20, 30
    lights = default_lights(4, 45.0)
    near = NearLights(lights * 200.0)
    gains = np.full((4, 5, 5, 3), 2.0, np.float32)
    intensities = np.array([[1.0, 0.5, 0.25]] * 4)
    model = Illumination(lights, (H, W), intensities=intensities, flat_field=FlatField(gains, (H, W)),
                         near=near, pixel_size_mm=1.0)
    select = np.array([0, 5, 61])
    directions, divisor = model.tile(4, 8, select)
    rows, cols = np.divmod(select + 4 * W, W)
    expected_dirs, falloff = near.field(pixel_points(rows, cols, (H, W), 1.0))
    np.testing.assert_allclose(directions, expected_dirs, atol=1e-6)
    assert divisor.shape == (3, 4, 3)
    np.testing.assert_allclose(divisor, 2.0 * intensities.T[:, :, None] * falloff[None], rtol=1e-5)


def test_distant_lights_without_flat_field_keep_the_shared_fast_path():
    lights = default_lights(5, 40.0)
    model = Illumination(lights, (8, 8))
    assert model.uniform
    directions, divisor = model.tile(0, 2, None)
    assert directions is lights and divisor is None
