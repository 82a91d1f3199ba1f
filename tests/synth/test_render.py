"""Rendering from the ground-truth normals: Lambert, Blinn-Phong, cast shadows, noise."""

from __future__ import annotations

import numpy as np
import pytest

from selvedge.capture.lights import direction_from_tilt_slant, tilt_slant_from_direction
from selvedge.synth import cast_shadow_mask, default_lights, make_surface, render


@pytest.fixture(scope="module")
def jersey():
    return make_surface("jersey", shape=(64, 96))


def lambert(normals, albedo, lights):
    shade = np.maximum(np.einsum("hwc,kc->khw", normals.astype(np.float64), lights), 0.0)
    return albedo[None].astype(np.float64) * shade[..., None]


def test_lambertian_render_is_albedo_times_clamped_cosine(jersey):
    lights = direction_from_tilt_slant([0.0, 100.0, 220.0, 300.0], [45.0, 60.0, 75.0, 85.0])
    images = render(jersey, lights)
    assert images.dtype == np.float32 and images.shape == (4, 64, 96, 3)
    expected = lambert(jersey.normal, jersey.albedo, lights)
    np.testing.assert_allclose(images, expected, rtol=0, atol=1e-6)
    # Attached shadows are exactly black, and there are some at grazing slant.
    facing_away = np.einsum("hwc,kc->khw", jersey.normal.astype(np.float64), lights) <= 0
    assert facing_away[3].any()
    assert np.all(images[facing_away] == 0.0)


def test_arrays_intensities_and_ambient(jersey):
    lights = default_lights(4, 50.0)
    base = render((jersey.normal, jersey.albedo), lights)
    np.testing.assert_array_equal(base, render(jersey, lights))
    scaled = render(jersey, lights, intensities=[1.0, 2.0, 0.5, 1.0])
    np.testing.assert_allclose(scaled[1], 2 * base[1], rtol=1e-6)
    np.testing.assert_allclose(scaled[2], 0.5 * base[2], rtol=1e-6)
    rgb = render(jersey, lights, intensities=np.tile([1.0, 0.5, 0.25], (4, 1)))
    np.testing.assert_allclose(rgb[..., 2], 0.25 * base[..., 2], rtol=1e-6)
    ambient = render(jersey, lights, ambient=0.1)
    np.testing.assert_allclose(ambient - base, 0.1 * np.broadcast_to(jersey.albedo, base.shape), atol=1e-6)
    grey = render((jersey.normal, jersey.albedo[..., 0]), lights)
    np.testing.assert_array_equal(grey[..., 1], grey[..., 0])


def test_specular_brightens_near_the_mirror_direction(jersey):
    light = direction_from_tilt_slant([30.0], [40.0])
    diffuse = render(jersey, light)[0]
    shiny, masks = render(jersey, light, specular=0.5, shininess=30.0, return_masks=True)
    gain = (shiny[0] - diffuse).mean(axis=-1)
    assert np.all(gain >= -1e-7)
    half = light[0] + [0.0, 0.0, 1.0]
    half /= np.linalg.norm(half)
    cos_half = jersey.normal.astype(np.float64) @ half
    near, far = cos_half > np.cos(np.radians(3)), cos_half < np.cos(np.radians(40))
    assert near.any() and far.any()
    assert gain[near].min() > 0.4  # ~ specular * cos^30(<3°)
    assert gain[far].max() < 1e-3
    np.testing.assert_allclose(gain, masks.specular[0], atol=1e-6)
    # White highlight: the same gain in every channel.
    np.testing.assert_allclose(shiny[0] - diffuse, np.repeat(gain[..., None], 3, axis=-1), atol=1e-6)


def test_cast_shadows_only_darken_occluded_pixels_facing_the_light():
    s = make_surface("rib", shape=(64, 64))
    fractions = []
    for slant in (45.0, 65.0, 80.0):
        light = direction_from_tilt_slant([10.0], [slant])
        lit = render(s, light)[0]
        shadowed, masks = render(s, light, cast_shadows=True, return_masks=True)
        cast = masks.cast[0]
        facing = (s.normal.astype(np.float64) @ light[0]) > 0
        assert np.all(facing[cast])  # attached shadows are not "cast"
        np.testing.assert_array_equal(shadowed[0][~cast], lit[~cast])
        assert np.all(shadowed[0][cast] == 0.0)
        fractions.append(cast.mean())
    assert fractions[0] < fractions[1] < fractions[2]
    assert fractions[2] > 0.05


def test_cast_shadow_of_a_block_has_the_right_length():
    # A 6 px tall wall on a flat floor; light from +x at 45°: its shadow
    # covers the floor less than 6 px to the left (toward -x) of the wall.
    h = np.zeros((20, 60), np.float32)
    h[:, 30:33] = 6.0
    light = direction_from_tilt_slant(0.0, 45.0)
    mask = cast_shadow_mask(h, light)
    assert not mask[:, 30:].any()
    shadow_cols = np.flatnonzero(mask[10])
    assert shadow_cols.min() == 25 and shadow_cols.max() == 29
    # From the top (y up, so rows above): the shadow falls toward +row.
    h2 = np.zeros((60, 20), np.float32)
    h2[30:33, :] = 6.0
    mask2 = cast_shadow_mask(h2, direction_from_tilt_slant(90.0, 45.0))
    rows = np.flatnonzero(mask2[:, 10])
    assert rows.min() == 33 and rows.max() == 37
    # Steeper light, shorter shadow; overhead, none.
    assert cast_shadow_mask(h, direction_from_tilt_slant(0.0, 20.0))[10].sum() == 2
    assert not cast_shadow_mask(h, [0.0, 0.0, 1.0]).any()


def test_tiled_shadows_match_the_whole_image():
    s = make_surface("twill", shape=(128, 128))
    lights = direction_from_tilt_slant([200.0, 330.0], [70.0, 78.0])
    _, tiled = render(s, lights, cast_shadows=True, return_masks=True)
    _, whole = render((s.normal, s.albedo, s.height), lights, cast_shadows=True, wrap=True, return_masks=True)
    assert tiled.cast.any()
    assert np.mean(tiled.cast != whole.cast) < 1e-3


def test_noise_is_seeded_gaussian(jersey):
    lights = default_lights(3)
    clean = render(jersey, lights)
    a = render(jersey, lights, noise=0.01, seed=7)
    b = render(jersey, lights, noise=0.01, seed=7)
    c = render(jersey, lights, noise=0.01, seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    residual = a - clean
    assert abs(residual.std() - 0.01) < 5e-4 and abs(residual.mean()) < 5e-4


def test_default_lights_ring():
    lights = default_lights()
    assert lights.shape == (8, 3)
    np.testing.assert_allclose(np.linalg.norm(lights, axis=1), 1.0)
    tilt, slant = tilt_slant_from_direction(lights)
    np.testing.assert_allclose(slant, 45.0)
    np.testing.assert_allclose(np.sort(tilt), np.arange(8) * 45.0, atol=1e-9)
    with pytest.raises(ValueError):
        default_lights(2)


def test_render_refuses_bad_input(jersey):
    with pytest.raises(ValueError, match="height"):
        render((jersey.normal, jersey.albedo), default_lights(), cast_shadows=True)
    with pytest.raises(ValueError, match="lights"):
        render(jersey, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="intensities"):
        render(jersey, default_lights(), intensities=[1.0, 2.0])
