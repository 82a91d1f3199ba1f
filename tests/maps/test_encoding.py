"""Map codecs: sRGB, normals, heights."""

from __future__ import annotations

import numpy as np
import pytest

from selvedge.maps import encoding


def test_srgb_curve_round_trip_and_known_values():
    x = np.linspace(0, 1, 1001, dtype=np.float32)
    np.testing.assert_allclose(encoding.srgb_to_linear(encoding.linear_to_srgb(x)), x, atol=1e-5)
    assert encoding.linear_to_srgb(np.float32(0.18)) == pytest.approx(0.4613, abs=1e-3)  # mid-grey
    assert encoding.srgb_to_linear(np.float32(0.5)) == pytest.approx(0.2140, abs=1e-3)


def test_srgb8_table_matches_the_curve():
    x = np.random.default_rng(1).uniform(0, 1, 200_000).astype(np.float32)
    table = encoding.linear_to_srgb8(x).astype(int)
    direct = np.rint(encoding.linear_to_srgb(x) * 255).astype(int)
    assert np.abs(table - direct).max() <= 1
    assert np.mean(table != direct) < 0.005


def test_quantize_rounds_clips_and_zeroes_nan():
    values = np.array([np.nan, -0.5, 0.0, 0.5 / 255, 1.5 / 255, 1.0, 3.0])
    np.testing.assert_array_equal(encoding.quantize(values, np.uint8), [0, 0, 0, 1, 2, 255, 255])


def test_normals_round_trip_in_16_bits():
    rng = np.random.default_rng(2)
    n = rng.normal(size=(20, 30, 3))
    n[..., 2] = np.abs(n[..., 2])
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    mask = np.ones((20, 30), bool)
    mask[0, 0] = False
    image = encoding.encode_normals(n, mask=mask)
    assert image.dtype == np.uint16 and not image[0, 0].any()
    back = encoding.decode_normals(image)
    assert np.isnan(back[0, 0]).all()
    decoded = back[mask].astype(np.float64)
    decoded /= np.linalg.norm(decoded, axis=1, keepdims=True)
    angle = np.degrees(np.arccos(np.clip(np.sum(decoded * n[mask], axis=1), -1, 1)))
    assert angle.max() < 0.005
    # OpenGL convention: +x is red up, +y green up.
    flat_right = encoding.encode_normals(np.array([[[1.0, 0.0, 0.0]]]))
    assert tuple(flat_right[0, 0]) == (65535, 32768, 32768)


def test_height_codes_span_the_range():
    h = np.linspace(-2.0, 3.0, 50, dtype=np.float32).reshape(5, 10)
    mask = np.ones(h.shape, bool)
    mask[0, 0] = False
    image, (low, high) = encoding.encode_height(h, mask=mask)
    assert image[0, 0] == 0 and image[mask].min() == 1 and image.max() == 65535
    assert low == pytest.approx(float(h[mask].min())) and high == 3.0
    back = encoding.decode_height(image, (low, high))
    np.testing.assert_allclose(back[mask], h[mask], atol=(high - low) / 65534)
    assert np.isnan(back[0, 0])
