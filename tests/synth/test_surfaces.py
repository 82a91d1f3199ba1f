"""Procedural textile surfaces: periodicity, normals, structure of each kind."""

from __future__ import annotations

import numpy as np
import pytest

from selvedge.maps.encoding import srgb_to_linear
from selvedge.synth import KINDS, Surface, make_surface, normals_from_height, parse_colour, twill
from selvedge.synth.surfaces import CONSTRUCTION


def whole(kind: str, repeats=(2, 3)) -> Surface:
    px, py = make_surface(kind, shape=(8, 8)).period_px
    return make_surface(kind, shape=(int(py) * repeats[0], int(px) * repeats[1]), seed=3)


@pytest.mark.parametrize("kind", KINDS)
def test_exactly_periodic_at_whole_repeats(kind):
    s = whole(kind)
    px, py = (int(v) for v in s.period_px)
    assert s.whole_repeats
    for array in (s.height, s.albedo, s.normal, s.yarn_id):
        assert np.array_equal(np.roll(array, py, axis=0), array)
        assert np.array_equal(np.roll(array, px, axis=1), array)
    # ...and the repeat is not smaller than stated in both directions at once.
    assert not np.array_equal(np.roll(s.height, px // 2, axis=1), s.height)


@pytest.mark.parametrize("kind", KINDS)
def test_maps_are_well_formed(kind):
    s = make_surface(kind, shape=(40, 56))
    assert s.height.dtype == np.float32 and s.height.shape == (40, 56)
    assert s.albedo.dtype == np.float32 and s.albedo.shape == (40, 56, 3)
    assert s.normal.dtype == np.float32 and s.normal.shape == (40, 56, 3)
    assert s.yarn_id.shape == (40, 56)
    assert np.all(np.isfinite(s.height))
    assert 0.0 <= s.albedo.min() and s.albedo.max() <= 1.0
    np.testing.assert_allclose(np.linalg.norm(s.normal, axis=2), 1.0, atol=1e-6)
    assert np.all(s.normal[..., 2] > 0.5)  # a fabric, not a cliff face
    assert s.construction == CONSTRUCTION[kind]
    assert np.ptp(s.height) > 0.5 * s.relief


@pytest.mark.parametrize("kind", KINDS)
def test_normals_are_the_central_differences_of_the_height(kind):
    s = make_surface(kind, shape=(48, 60))
    h = s.height.astype(np.float64)
    p, q = s.gradients()
    # Inside the image these are np.gradient's central differences, with y up.
    np.testing.assert_allclose(p[1:-1, 1:-1], np.gradient(h, axis=1)[1:-1, 1:-1], atol=2e-5)
    np.testing.assert_allclose(q[1:-1, 1:-1], -np.gradient(h, axis=0)[1:-1, 1:-1], atol=2e-5)


@pytest.mark.parametrize("kind", ["jersey", "twill"])
def test_any_size_is_a_crop_of_the_same_endless_fabric(kind):
    # The pattern is anchored at the top-left pixel; border normals use the
    # pattern's continuation, so a smaller image is an exact crop.
    big = make_surface(kind, shape=(100, 130), seed=5)
    small = make_surface(kind, shape=(37, 51), seed=5)
    assert not small.whole_repeats
    for a, b in ((small.height, big.height), (small.normal, big.normal), (small.albedo, big.albedo)):
        assert np.array_equal(a, b[:37, :51])


@pytest.mark.parametrize("kind", ["rib", "satin"])
def test_non_integral_period(kind):
    s = make_surface(kind, shape=(86, 86), period_px=(21.5, 21.5))
    assert s.whole_repeats and s.tile_px() == (43, 43)
    # Two repeats are 43 whole pixels: exactly periodic there.
    for array in (s.height, s.normal, s.albedo):
        assert np.array_equal(np.roll(array, 43, axis=0), array)
        assert np.array_equal(np.roll(array, 43, axis=1), array)
    # An image too small for that tile is sampled directly: the same fabric.
    small = make_surface(kind, shape=(40, 30), period_px=(21.5, 21.5))
    np.testing.assert_allclose(small.height, s.height[:40, :30], atol=1e-6)
    np.testing.assert_allclose(small.normal, s.normal[:40, :30], atol=1e-6)
    p, q = small.gradients()
    np.testing.assert_allclose(p[1:-1, 1:-1], np.gradient(small.height.astype(np.float64), axis=1)[1:-1, 1:-1], atol=2e-5)
    np.testing.assert_allclose(q[1:-1, 1:-1], -np.gradient(small.height.astype(np.float64), axis=0)[1:-1, 1:-1], atol=2e-5)


def test_large_grids_are_evaluated_in_bands_with_the_same_result(monkeypatch):
    import selvedge.synth.surfaces as surfaces

    period = (30.123, 30.321)  # no whole-pixel tile: sampled over the image
    whole = make_surface("jersey", shape=(70, 50), period_px=period)
    monkeypatch.setattr(surfaces, "BAND_SAMPLES", 500)
    banded = make_surface("jersey", shape=(70, 50), period_px=period)
    for a, b in ((whole.height, banded.height), (whole.normal, banded.normal), (whole.yarn_id, banded.yarn_id)):
        assert np.array_equal(a, b)


def _corr(a, b):
    return float(np.corrcoef(a.ravel(), b.ravel())[0, 1])


@pytest.mark.parametrize("floats", [(3, 1), (2, 2)])
def test_twill_has_a_rising_diagonal(floats):
    s = twill(shape=(128, 128), over=floats[0], under=floats[1], period_px=64)
    pitch = int(s.info["pitch_px"][0])
    h = s.height.astype(np.float64)
    # One yarn right and one up ("/") maps the weave onto itself; "\" does not.
    rising = _corr(h, np.roll(h, (pitch, -pitch), axis=(0, 1)))
    falling = _corr(h, np.roll(h, (pitch, pitch), axis=(0, 1)))
    assert rising > 0.9
    assert rising > falling + 0.25


def test_plain_weave_has_no_preferred_diagonal():
    s = make_surface("plain", shape=(128, 128))
    h = s.height.astype(np.float64)
    pitch = int(s.info["pitch_px"][0])
    rising = _corr(h, np.roll(h, (pitch, -pitch), axis=(0, 1)))
    falling = _corr(h, np.roll(h, (pitch, pitch), axis=(0, 1)))
    assert abs(rising - falling) < 0.05


def _yarn_axis_tilt(s: Surface, element: int) -> float:
    """Tilt from vertical (degrees, + leaning right at the top) of the yarn pieces of one element.

    Across a tube the height changes fastest, so the dominant eigenvector of
    the gradient structure tensor over the element's pixels is
    perpendicular to the yarn's axis.
    """
    p, q = s.gradients()
    m = s.yarn_id == element
    J = np.array([[np.mean(p[m] ** 2), np.mean(p[m] * q[m])], [np.mean(p[m] * q[m]), np.mean(q[m] ** 2)]])
    _, vecs = np.linalg.eigh(J)
    gx, gy = vecs[:, 1]
    ax, ay = (-gy, gx) if gx >= 0 else (gy, -gx)  # the axis, pointing up
    return float(np.degrees(np.arctan2(ax, ay)))


def test_jersey_legs_form_vs_and_woven_yarns_run_straight():
    knit = make_surface("jersey", shape=(128, 128))
    # Left legs lean left at the top, right legs lean right: a V.
    assert _yarn_axis_tilt(knit, 0) < -8
    assert _yarn_axis_tilt(knit, 1) > 8
    for kind in ("plain", "twill", "satin"):
        woven = make_surface(kind, shape=(128, 128))
        n_warp = len(woven.info["weave"])
        assert abs(_yarn_axis_tilt(woven, 0)) < 5  # warp: vertical
        assert abs(abs(_yarn_axis_tilt(woven, n_warp)) - 90) < 5  # weft: horizontal
    assert knit.construction == "knit" and woven.construction == "woven"


def test_plain_weave_interlaces_like_a_checkerboard():
    s = make_surface("plain", shape=(64, 64))
    sx, sy = s.info["pitch_px"]
    centres = [(int(round((j + 0.5) * sy)), int(round((i + 0.5) * sx))) for j in range(4) for i in range(4)]
    warp_on_top = np.array([s.yarn_id[r, c] < 2 for r, c in centres]).reshape(4, 4)
    # Over, under, over...: neighbouring crossings always alternate.
    assert np.all(warp_on_top[:, 1:] != warp_on_top[:, :-1])
    assert np.all(warp_on_top[1:] != warp_on_top[:-1])
    # The yarn on top at a crossing is the highest there.
    assert s.height[centres[0]] > np.median(s.height)


def test_rib_has_raised_vertical_ribs():
    s = make_surface("rib", shape=(64, 128))
    profile = s.height.mean(axis=0)  # average over rows: the rib's cross-section
    px = int(s.period_px[0])
    knit = profile[: int(0.6 * px)].mean()
    purl = profile[int(0.7 * px) : px].mean()
    assert knit - purl > 0.3 * s.relief
    # The ribs run down the fabric: far more relief across them than along them.
    assert np.std(s.height.mean(axis=0)) > 4 * np.std(s.height.mean(axis=1))


def test_satin_floats_are_long():
    s = make_surface("satin", shape=(64, 64))
    warp_on_top = s.yarn_id < 5
    assert warp_on_top.mean() > 0.7  # warp-faced
    # Along each warp, runs of "warp on top" span most of the repeat (4 of 5 picks).
    column = warp_on_top[:, int(s.info["pitch_px"][0] // 2)]
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, column.astype(int), 0]) != 0))[::2]
    assert runs.max() >= 3 * s.info["pitch_px"][1]


def test_colours_and_seed():
    s = make_surface("jersey", shape=(32, 32), yarn_colours="#ff0000")
    mean = s.albedo.reshape(-1, 3).mean(axis=0)
    assert mean[0] > 0.3 and mean[1] < 0.01 and mean[2] < 0.01
    p = make_surface("plain", shape=(32, 32), yarn_colours=[(0, 0, 255), (1.0, 1.0, 1.0)])
    assert p.yarn_colours == ((0.0, 0.0, 1.0), (1.0, 1.0, 1.0))
    warp = p.albedo[p.yarn_id == 0].mean(axis=0)
    weft = p.albedo[p.yarn_id == 3].mean(axis=0)
    assert warp[2] > 5 * warp[0] and weft.min() > 0.5
    np.testing.assert_allclose(srgb_to_linear(np.array(parse_colour("#808080"))), 0.2158605, atol=1e-6)
    a = make_surface("twill", shape=(64, 64), seed=1)
    b = make_surface("twill", shape=(64, 64), seed=1)
    c = make_surface("twill", shape=(64, 64), seed=2)
    assert np.array_equal(a.height, b.height) and not np.array_equal(a.height, c.height)


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="unknown surface kind"):
        make_surface("velvet")
    with pytest.raises(ValueError, match="hex"):
        make_surface("plain", yarn_colours=["#12345"])
    with pytest.raises(ValueError, match="at most 1"):
        make_surface("jersey", yarn_colours=["#000000", "#ffffff"])
    with pytest.raises(ValueError, match="period_px"):
        make_surface("plain", period_px=(2, 2))
    with pytest.raises(ValueError, match="relief"):
        make_surface("satin", relief=0)


def test_surface_from_arrays_computes_its_normals():
    h = np.tile(np.sin(np.arange(32) * 2 * np.pi / 16).astype(np.float32), (8, 1))
    s = Surface(height=h, albedo=np.full((8, 32, 3), 0.5, np.float32), period_px=(16.0, 8.0), kind="custom")
    assert s.whole_repeats
    np.testing.assert_array_equal(s.normal, normals_from_height(h, wrap=True))
    p, q = s.gradients()
    np.testing.assert_allclose(p, (np.roll(h, -1, 1) - np.roll(h, 1, 1)) / 2, atol=1e-6)
    np.testing.assert_allclose(q, 0.0, atol=1e-7)
