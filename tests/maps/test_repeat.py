"""Seamless repeat tiles: period detection, whole-repeat crops, the wrap seam."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import ndimage

from selvedge.capture.pipeline import run_capture
from selvedge.maps.io import read_tiff
from selvedge.maps.repeat import Repeat, find_repeat, plan_tile, repeat_tile, seam_score
from selvedge.synth import default_lights, make_surface, synthesize

PERIODIC = [
    ("jersey", (32.0, 32.0)),
    ("rib", (32.0, 16.0)),
    ("twill", (64.0, 64.0)),
    ("jersey", (37.5, 37.5)),  # fractional: two repeats span 75 px
    ("twill", (37.5, 50.0)),
    ("plain", (21.5, 27.3)),  # 27.3 px: no short whole-pixel tile at all
]


def surface_maps(surface) -> dict[str, np.ndarray]:
    return {"height": surface.height, "normal": surface.normal, "albedo": surface.albedo}


@pytest.mark.parametrize("kind, period", PERIODIC)
def test_detected_period_is_the_true_one(kind, period):
    surface = make_surface(kind, shape=(256, 240), period_px=period, seed=1)
    found = find_repeat(surface.height, pixel_size_mm=0.05)
    np.testing.assert_allclose(found.period_px, period, atol=0.5)
    assert found.confidence > 0.9 and found.reliable
    np.testing.assert_allclose(found.period_mm, np.multiply(found.period_px, 0.05))


@pytest.mark.parametrize("kind, period", PERIODIC)
def test_tile_holds_whole_repeats_and_wraps_without_seam(kind, period):
    surface = make_surface(kind, shape=(256, 240), period_px=period, seed=1)
    maps = surface_maps(surface)
    found = find_repeat(surface.height)
    plan = plan_tile(surface.shape, found, min_size_px=128, guide=maps)
    tile = repeat_tile(maps, found, min_size_px=128)

    assert set(tile) == set(maps)
    width, height = plan.size_px
    assert tile["height"].shape == (height, width) and tile["albedo"].shape == (height, width, 3)
    for size, repeats, true in zip(plan.size_px, plan.repeats, period, strict=True):
        assert abs(size - repeats * true) <= 1.0  # a whole number of the TRUE period
        assert size >= 128 or size + 2 * true > 240  # the wanted size, where the image allows
    np.testing.assert_allclose(plan.residual_px, np.subtract(np.multiply(plan.repeats, found.period_px), plan.size_px))
    np.testing.assert_allclose(np.linalg.norm(tile["normal"], axis=2), 1.0, atol=1e-5)
    for name, values in tile.items():
        assert values.dtype == maps[name].dtype
        assert seam_score(values) < 1.5, name

    # A naive crop 0.3 period off a whole number of repeats shows its seam (not 0.5: half a
    # plain weave's repeat is one yarn, nearly a repeat itself).
    naive = tuple(int(round((n + 0.3) * p)) for n, p in zip(plan.repeats, period, strict=True))
    crop = surface.height[: naive[1], : naive[0]]
    assert seam_score(crop) > 2.0


def test_fractional_period_takes_the_count_that_spans_whole_pixels():
    surface = make_surface("jersey", shape=(256, 256), period_px=(37.5, 37.5))
    plan = plan_tile(surface.shape, find_repeat(surface.height), min_size_px=100)
    assert plan.repeats == (4, 4) and plan.size_px == (150, 150)  # 3 repeats would be 112.5 px
    assert np.all(np.abs(plan.residual_px) < 0.05)
    # 27.3 px in 200 px with a 7 px blend margin: 4 to 7 repeats fit (109.2, 136.5, 163.8, 191.1 px);
    # none is within 0.1 px of whole, so the least residual is taken and reported.
    plan = plan_tile((200, 200), (27.3, 27.3), min_size_px=100)
    assert plan.blend_px == (7, 7)
    assert plan.repeats == (7, 7) and plan.size_px == (191, 191)
    assert plan.residual_px[0] == pytest.approx(7 * 27.3 - 191)


def test_exactly_periodic_tile_equals_a_rolled_repeat():
    # An integral period: the blend margin equals the tile's first columns, so the tile is
    # the pattern itself, bit for bit, and tiling it reproduces the surface.
    surface = make_surface("rib", shape=(200, 200), period_px=(32, 16))
    tile = repeat_tile({"height": surface.height}, (32.0, 16.0), min_size_px=64)["height"]
    h, w = tile.shape
    assert (w, h) == (64, 64)
    plan = plan_tile(surface.shape, (32.0, 16.0), min_size_px=64, guide={"height": surface.height})
    r0, c0 = plan.origin
    np.testing.assert_allclose(tile, surface.height[r0 : r0 + h, c0 : c0 + w], atol=1e-5)
    tiled = np.tile(tile, (2, 2))
    np.testing.assert_allclose(tiled, surface.height[r0 : r0 + 2 * h, c0 : c0 + 2 * w], atol=1e-5)


def test_integer_and_boolean_maps_keep_their_type():
    surface = make_surface("twill", shape=(256, 256))
    albedo8 = np.rint(surface.albedo * 255).astype(np.uint8)
    normal16 = np.rint((surface.normal + 1) * 0.5 * 65535).astype(np.uint16)
    mask = np.ones(surface.shape, bool)
    tile = repeat_tile({"albedo": albedo8, "normal16": normal16, "mask": mask}, (64.0, 64.0), min_size_px=128)
    assert tile["albedo"].dtype == np.uint8 and tile["normal16"].dtype == np.uint16 and tile["mask"].dtype == bool
    assert tile["albedo"].shape == (128, 128, 3) and tile["mask"].all()
    assert seam_score(tile["albedo"]) < 1.5


def test_a_fractional_period_blend_hides_the_residual():
    # 33.3 px in a 150 px image: no whole-pixel tile, so the blend has to do the work.
    surface = make_surface("jersey", shape=(150, 150), period_px=(33.3, 33.3))
    found = find_repeat(surface.height)
    assert found.period_px == pytest.approx((33.3, 33.3), abs=0.5)
    plan = plan_tile(surface.shape, found, min_size_px=100)
    assert max(abs(r) for r in plan.residual_px) > 0.1
    blended = repeat_tile({"height": surface.height}, found, min_size_px=100)["height"]
    unblended = repeat_tile({"height": surface.height}, found, min_size_px=100, blend_px=0)["height"]
    assert seam_score(blended) < 1.5
    assert seam_score(blended) < seam_score(unblended)


def test_non_periodic_surface_has_low_confidence_and_falls_back_to_the_whole_image():
    rng = np.random.default_rng(4)
    noise = ndimage.gaussian_filter(rng.standard_normal((200, 220)), 4.0)
    found = find_repeat(noise)
    assert found.confidence < 0.3 and not found.reliable
    plan = plan_tile(noise.shape, found)
    assert plan.fallback and plan.size_px == (220 - 220 // 8, 200 - 200 // 8)
    tile = repeat_tile({"height": noise}, found)["height"]
    assert tile.shape == (175, 193)
    assert seam_score(tile) < 1.5  # the cross-fade alone makes it wrap
    assert seam_score(noise) > 2.0


def test_harmonic_is_not_taken_for_the_period():
    # A strong component at half the period repeats nearly every 20 px; the pattern repeats every 40.
    x = np.arange(256)[None, :]
    y = np.arange(200)[:, None]
    rng = np.random.default_rng(0)
    height = np.sin(2 * np.pi * x / 20) + 0.25 * np.sin(2 * np.pi * x / 40 + 0.3) + np.cos(2 * np.pi * y / 25)
    height = height + 0.05 * rng.standard_normal(height.shape)
    found = find_repeat(height)
    assert found.period_px == pytest.approx((40.0, 25.0), abs=0.2)


def test_stripes_are_invariant_along_their_length():
    stripes = np.tile(np.sin(2 * np.pi * np.arange(128) / 20.0)[None, :], (100, 1))
    found = find_repeat(stripes)
    assert found.period_px == pytest.approx((20.0, 1.0), abs=0.05) and found.reliable


def test_masked_height_uses_only_the_sample():
    surface = make_surface("jersey", shape=(256, 256))
    height = surface.height.copy()
    height[:, :40] = np.nan  # outside the mask
    height[200:, :] = 1e3 * np.random.default_rng(0).standard_normal((56, 256))
    mask = np.zeros(height.shape, bool)
    mask[:200] = True
    found = find_repeat(height, mask=mask)
    assert found.period_px == pytest.approx((32.0, 32.0), abs=0.5) and found.reliable


def test_capture_height_recovers_the_synthetic_period(tmp_path):
    folder = synthesize(
        tmp_path / "rib", kind="rib", size=(192, 192), period_px=(24.0, 18.5), lights=default_lights(8, slant=45.0),
        noise=0.002, pixel_size_mm=0.04, seed=3,
    )
    out = tmp_path / "maps"
    run_capture(folder, out)
    record = json.loads((out / "capture.json").read_text())
    found = find_repeat(read_tiff(out / "height.tif"), pixel_size_mm=record["pixel_size_mm"])
    assert found.period_px == pytest.approx((24.0, 18.5), abs=0.5) and found.reliable
    assert found.period_mm == pytest.approx((found.period_px[0] * 0.04, found.period_px[1] * 0.04))


def test_bad_input_is_explained():
    with pytest.raises(ValueError, match=r"\(H, W\)"):
        find_repeat(np.zeros((10, 10, 3)))
    with pytest.raises(ValueError, match="too small"):
        find_repeat(np.zeros((8, 100)))
    with pytest.raises(ValueError, match="same"):
        repeat_tile({"a": np.zeros((64, 64)), "b": np.zeros((60, 64))}, (16.0, 16.0))
    with pytest.raises(ValueError, match="does not fit"):
        plan_tile((64, 64), (70.0, 16.0))
    assert math.isnan(seam_score(np.ones((8, 8))))
    assert not Repeat(period_px=(math.nan, 3.0), confidence=0.9).reliable
