"""Photometric-stereo solvers against analytic truth."""

from __future__ import annotations

import numpy as np
import pytest

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.capture.solvers import solve_least_squares, solve_robust


def angular_error_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def random_normals(count: int, *, max_slope_deg: float = 40.0, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    tilt = rng.uniform(0, 360, count)
    slant = rng.uniform(0, max_slope_deg, count)
    return direction_from_tilt_slant(tilt, slant)


def lambert(normals: np.ndarray, albedo: np.ndarray, lights: np.ndarray) -> np.ndarray:
    return (np.maximum(lights @ normals.T, 0.0)[..., None] * albedo[None]).astype(np.float32)


RING8 = direction_from_tilt_slant(np.arange(8) * 45.0, 45.0)


def test_three_lights_are_inverted_exactly():
    lights = direction_from_tilt_slant([0.0, 120.0, 240.0], 30.0)
    normals = random_normals(500, max_slope_deg=25.0)
    albedo = np.random.default_rng(1).uniform(0.1, 0.9, (500, 3)).astype(np.float32)
    solution = solve_least_squares(lambert(normals, albedo, lights), lights)
    assert angular_error_deg(solution.normals, normals).max() < 1e-3
    np.testing.assert_allclose(solution.albedo, albedo, rtol=1e-4)
    assert solution.residual.max() < 2e-3  # float32 cancellation floor of the closed-form residual


def test_least_squares_noise_matches_the_layout_amplification():
    """With i.i.d. noise s, the RMS error of ρn is s·sqrt(trace((LᵀL)⁻¹)) (the planning figure)."""
    from selvedge.capture.lights import noise_amplification

    rng = np.random.default_rng(2)
    normals = random_normals(40000, max_slope_deg=20.0)
    albedo = np.ones((40000, 1), np.float32)
    clean = lambert(normals, albedo, RING8)
    sigma = 0.01
    noisy = clean + rng.normal(0, sigma, clean.shape).astype(np.float32)
    solution = solve_least_squares(noisy, RING8)
    scaled = solution.normals * solution.albedo
    rms = np.sqrt(np.mean(np.sum((scaled - normals) ** 2, axis=1)))
    assert rms == pytest.approx(sigma * noise_amplification(RING8), rel=0.05)


def test_colour_albedo_is_per_channel_with_one_normal():
    normals = random_normals(200)
    albedo = np.tile(np.array([[0.8, 0.3, 0.05]], np.float32), (200, 1))
    solution = solve_least_squares(lambert(normals, albedo, RING8), RING8)
    assert solution.normals.shape == (200, 3)
    np.testing.assert_allclose(solution.albedo, albedo, rtol=1e-4)


def test_light_from_the_right_brightens_right_facing_normals():
    """Frame check: x to the right, y up, z to the camera."""
    lights = direction_from_tilt_slant([0.0, 90.0, 180.0, 270.0], 45.0)
    facing_right = direction_from_tilt_slant(0.0, 30.0)[None]
    images = lambert(facing_right, np.ones((1, 1), np.float32), lights)
    assert images[0, 0, 0] > images[2, 0, 0]  # tilt 0 (right) brighter than tilt 180 (left)
    solution = solve_least_squares(images, lights)
    assert solution.normals[0, 0] > 0.4 and abs(solution.normals[0, 1]) < 1e-5


def test_robust_discounts_highlights_shadows_and_clipping():
    rng = np.random.default_rng(4)
    lights = direction_from_tilt_slant(np.arange(12) * 30.0, np.tile([35.0, 55.0], 6))
    normals = random_normals(5000, max_slope_deg=35.0)
    albedo = rng.uniform(0.2, 0.7, (5000, 3)).astype(np.float32)
    images = lambert(normals, albedo, lights)
    # One specular highlight (bright, white) and one cast shadow (dark) per pixel, at random images.
    hit = rng.integers(0, 12, 5000)
    dark = (hit + rng.integers(1, 11, 5000)) % 12
    images[hit, np.arange(5000)] += 0.6
    images[dark, np.arange(5000)] *= 0.15
    valid = (images < 1.0).all(axis=2)
    images = np.minimum(images, 1.0)
    plain = solve_least_squares(images, lights)
    robust = solve_robust(images, lights, valid=valid)
    assert angular_error_deg(plain.normals, normals).mean() > 5.0
    assert angular_error_deg(robust.normals, normals).mean() < 0.5
    np.testing.assert_allclose(robust.albedo, albedo, rtol=0.02)
    # The discounted highlight is reported, in the observations' units.
    # Highlights that stayed below full scale are discounted as such, the rest as clipped.
    unclipped = valid[hit, np.arange(5000)]
    assert np.median(robust.gloss[unclipped]) == pytest.approx(0.6, rel=0.1)
    assert np.mean(robust.highlight[unclipped] >= 1) > 0.95
    assert np.all(robust.saturated[~unclipped] >= 1)
    assert np.mean(robust.shadowed >= 1) > 0.9


def test_robust_equals_least_squares_on_clean_data():
    normals = random_normals(1000)
    albedo = np.full((1000, 3), 0.5, np.float32)
    images = lambert(normals, albedo, RING8)
    robust = solve_robust(images, RING8)
    assert angular_error_deg(robust.normals, normals).max() < 0.01
    assert robust.used.mean() > 7.8  # only near-grazing observations are left out


def test_robust_needs_four_images():
    lights = direction_from_tilt_slant([0.0, 120.0, 240.0], 30.0)
    with pytest.raises(ValueError, match="at least 4 images"):
        solve_robust(np.zeros((3, 10, 3), np.float32), lights)


def test_shape_errors_say_what_to_fix():
    with pytest.raises(ValueError, match="one light direction per image"):
        solve_least_squares(np.zeros((4, 10, 3), np.float32), RING8)
    with pytest.raises(ValueError, match=r"shape \(K, 3\)"):
        solve_least_squares(np.zeros((8, 10, 3), np.float32), RING8[:, :2])
