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


# --- Robust never worse than least squares on Lambertian data ----------------------------


def spiral_lights(count: int, max_slant_deg: float) -> np.ndarray:
    """``count`` lights spread evenly (golden-angle spiral) over the cap up to ``max_slant_deg``."""
    i = np.arange(count) + 0.5
    z = 1 - (1 - np.cos(np.radians(max_slant_deg))) * i / count
    tilt = np.degrees(i * np.pi * (3 - np.sqrt(5))) % 360
    return direction_from_tilt_slant(tilt, np.degrees(np.arccos(z)))


def lambertian_set(count: int, sigma: float, *, shadowed: bool, pixels: int = 4000, seed: int = 0):
    """Colour Lambertian images ρ max(0, l·n) + Gaussian noise; with ``shadowed`` many pixels have l·n < 0 for some lights."""
    rng = np.random.default_rng(seed)
    lights = spiral_lights(count, 60.0 if shadowed else 50.0)
    max_slope = 65.0 if shadowed else 30.0
    z = rng.uniform(np.cos(np.radians(max_slope)), 1.0, pixels)
    normals = direction_from_tilt_slant(rng.uniform(0, 360, pixels), np.degrees(np.arccos(z)))
    albedo = rng.uniform(0.2, 0.9, (pixels, 1)) * np.array([[1.0, 0.67, 0.34]]) * rng.uniform(0.7, 1.3, (pixels, 3))
    shading = lights @ normals.T
    assert shadowed == bool((shading < 0).any())
    images = np.maximum(shading, 0.0)[..., None] * albedo[None] + rng.normal(0, sigma, (count, pixels, 3))
    return images.astype(np.float32), lights, normals


@pytest.mark.parametrize("shadowed", [False, True], ids=["lit", "attached-shadows"])
@pytest.mark.parametrize("sigma", [0.003, 0.02])
@pytest.mark.parametrize("count", [6, 12, 50])
def test_robust_is_never_worse_than_least_squares_on_lambertian_data(count, sigma, shadowed):
    images, lights, normals = lambertian_set(count, sigma, shadowed=shadowed, seed=count)
    plain = angular_error_deg(solve_least_squares(images, lights).normals, normals).mean()
    solution = solve_robust(images, lights)
    robust = angular_error_deg(solution.normals, normals).mean()
    assert robust <= plain + 0.05
    if shadowed:
        # Attached shadows are observations of 0 that bias least squares; the max(0, ·) model gains here.
        assert robust < 0.95 * plain
    else:
        # Nothing to discount: the least-squares fit is kept almost everywhere.
        assert solution.fallback.mean() > 0.95


def test_fallback_reports_which_fit_was_kept():
    normals = random_normals(1000)
    images = lambert(normals, np.full((1000, 3), 0.5, np.float32), RING8)
    plain = solve_least_squares(images, RING8)
    assert plain.fallback.dtype == bool and plain.fallback.shape == (1000,) and plain.fallback.all()
    images[3, :500] += 0.5  # a highlight in one image of half the pixels
    solution = solve_robust(images, RING8)
    assert not solution.fallback[:500].any() and solution.fallback[500:].all()
    kept = solution.fallback
    assert np.all(solution.used[kept] == 8) and not solution.highlight[kept].any() and not solution.gloss[kept].any()
    assert np.all(solution.highlight[~kept] >= 1)
    assert angular_error_deg(solution.normals, normals).max() < 0.05


# --- Per-pixel lights (K, N, 3) ------------------------------------------------------------


@pytest.mark.parametrize("solve", [solve_least_squares, solve_robust])
def test_broadcast_lights_give_the_shared_result(solve):
    rng = np.random.default_rng(5)
    normals = random_normals(3000, max_slope_deg=35.0, seed=5)
    images = lambert(normals, rng.uniform(0.2, 0.8, (3000, 3)).astype(np.float32), RING8)
    images += rng.normal(0, 0.005, images.shape).astype(np.float32)
    images[2, :300] += 0.4
    valid = rng.random((8, 3000)) > 0.05
    shared = solve(images, RING8, valid=valid)
    broadcast = solve(images, np.broadcast_to(RING8[:, None], (8, 3000, 3)), valid=valid)
    for name in ("normals", "albedo", "used", "fallback", "highlight"):
        np.testing.assert_array_equal(getattr(broadcast, name), getattr(shared, name))
    # A real per-pixel copy takes the einsum path: the same sums, up to float32 rounding.
    copied = solve(images, np.repeat(RING8[:, None], 3000, axis=1), valid=valid)
    assert angular_error_deg(copied.normals, shared.normals).max() < 1e-3
    np.testing.assert_allclose(copied.albedo, shared.albedo, rtol=1e-4, atol=1e-6)
    assert np.mean(copied.fallback == shared.fallback) > 0.999


@pytest.mark.parametrize("solve", [solve_least_squares, solve_robust])
def test_per_pixel_lights_solve_each_pixel_with_its_own_directions(solve):
    """Two groups of pixels under different light sets, solved at once, as each group alone."""
    rng = np.random.default_rng(6)
    other = direction_from_tilt_slant(np.arange(8) * 45.0 + 20.0, np.tile([30.0, 55.0], 4))
    normals = random_normals(2000, max_slope_deg=30.0, seed=6)
    albedo = rng.uniform(0.2, 0.8, (2000, 3)).astype(np.float32)
    per_pixel = np.concatenate([np.repeat(RING8[:, None], 1000, 1), np.repeat(other[:, None], 1000, 1)], axis=1)
    images = (np.maximum(np.einsum("knj,nj->kn", per_pixel, normals), 0)[..., None] * albedo[None]).astype(np.float32)
    images[rng.integers(0, 8, 2000), np.arange(2000)] += 0.5  # one highlight per pixel
    together = solve(images, per_pixel)
    first = solve(images[:, :1000], RING8)
    second = solve(images[:, 1000:], other)
    separate = np.concatenate([first.normals, second.normals])
    assert angular_error_deg(together.normals, separate).max() < 1e-3
    if solve is solve_robust:
        assert angular_error_deg(together.normals, normals).mean() < 0.05
        np.testing.assert_array_equal(together.fallback, np.concatenate([first.fallback, second.fallback]))


def test_per_pixel_lights_shape_errors_say_what_to_fix():
    with pytest.raises(ValueError, match=r"\(K, N, 3\) = \(8, 10, 3\)"):
        solve_least_squares(np.zeros((8, 10, 3), np.float32), np.zeros((8, 9, 3)))
    with pytest.raises(ValueError, match="one light direction per image"):
        solve_robust(np.zeros((8, 10, 3), np.float32), np.zeros((7, 10, 3)))
