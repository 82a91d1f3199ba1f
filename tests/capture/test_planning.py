"""Light planning: closed forms for rings, 120° against 90° spacing, warnings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.capture.planning import (
    OPTIMAL_RING_SLANT,
    LayoutAssessment,
    assess_layout,
    compare_three_light_spacings,
    plan_lights,
)


def ring_amplification(count: int, slant: float) -> float:
    """Closed form: LᵀL = diag(K/2 sin²σ, K/2 sin²σ, K cos²σ) for an even ring."""
    s2 = math.sin(math.radians(slant)) ** 2
    c2 = math.cos(math.radians(slant)) ** 2
    return math.sqrt(4.0 / (count * s2) + 1.0 / (count * c2))


def square_amplification(slant: float) -> float:
    """Closed form for tilts (0, 90, 180): LᵀL = [[2s², 0, 0], [0, s², sc], [0, sc, 3c²]]."""
    s2 = math.sin(math.radians(slant)) ** 2
    c2 = math.cos(math.radians(slant)) ** 2
    return math.sqrt(2.0 / s2 + 1.0 / (2.0 * c2))


def lights(tilts, slants) -> np.ndarray:
    return direction_from_tilt_slant(np.asarray(tilts, float), np.asarray(slants, float))


# --- plan_lights --------------------------------------------------------------------------


def test_plan_lights_even_ring():
    L = plan_lights(6, slant=40.0, tilt_offset=15.0)
    assert L.shape == (6, 3)
    np.testing.assert_allclose(np.linalg.norm(L, axis=1), 1.0)
    a = assess_layout(L)
    np.testing.assert_allclose(a.tilts, 15.0 + 60.0 * np.arange(6), atol=1e-9)
    np.testing.assert_allclose(a.slants, 40.0, atol=1e-9)


@pytest.mark.parametrize("count", [3, 4, 5, 8, 12, 24])
@pytest.mark.parametrize("slant", [10.0, 30.0, 45.0, 60.0, 80.0])
def test_ring_matches_closed_form(count, slant):
    L = plan_lights(count, slant=slant, tilt_offset=7.0)
    s = math.sin(math.radians(slant))
    c = math.cos(math.radians(slant))
    np.testing.assert_allclose(L.T @ L, np.diag([count / 2 * s * s, count / 2 * s * s, count * c * c]), atol=1e-12)
    a = assess_layout(L)
    assert a.noise_amplification == pytest.approx(ring_amplification(count, slant), abs=1e-9)
    np.testing.assert_allclose(
        a.axis_noise, [math.sqrt(2 / count) / s, math.sqrt(2 / count) / s, 1 / (math.sqrt(count) * c)], atol=1e-9
    )
    sv = [math.sqrt(count / 2) * s, math.sqrt(count) * c]
    assert a.condition_number == pytest.approx(max(sv) / min(sv), abs=1e-9)
    assert a.ideal_amplification == pytest.approx(3 / math.sqrt(count))
    assert a.efficiency == pytest.approx(a.ideal_amplification / a.noise_amplification)
    assert 0 < a.efficiency <= 1 + 1e-12


def test_optimal_ring_slant_is_the_minimiser_of_the_closed_form():
    # d/ds (4/s + 1/(1-s)) = 0 at s = sin²σ = 2/3, i.e. tan²σ = 2.
    assert OPTIMAL_RING_SLANT == pytest.approx(math.degrees(math.atan(math.sqrt(2))), abs=1e-12)
    assert OPTIMAL_RING_SLANT == pytest.approx(54.7356, abs=1e-4)
    for count in (3, 5, 8):
        found = minimize_scalar(lambda s, count=count: ring_amplification(count, s), bounds=(1, 89), method="bounded",
                                options={"xatol": 1e-8})
        assert found.x == pytest.approx(OPTIMAL_RING_SLANT, abs=1e-4)
        best = assess_layout(plan_lights(count, slant=OPTIMAL_RING_SLANT))
        # The bound 3/sqrt(K) is reached: LᵀL = (K/3) I.
        assert best.noise_amplification == pytest.approx(3 / math.sqrt(count), abs=1e-9)
        assert best.efficiency == pytest.approx(1.0, abs=1e-9)
        assert best.condition_number == pytest.approx(1.0, abs=1e-9)
        for slant in (OPTIMAL_RING_SLANT - 1.0, OPTIMAL_RING_SLANT + 1.0, 45.0, 65.0):
            assert assess_layout(plan_lights(count, slant=slant)).noise_amplification > best.noise_amplification


@pytest.mark.parametrize("bad", [2, 0, -3, 3.0, "4", True])
def test_plan_lights_refuses_bad_count(bad):
    with pytest.raises(ValueError, match="count"):
        plan_lights(bad, slant=45.0)


@pytest.mark.parametrize("slant", [0.0, 90.0, -10.0, 120.0, float("nan")])
def test_plan_lights_refuses_bad_slant(slant):
    with pytest.raises(ValueError, match="slant"):
        plan_lights(4, slant=slant)


def test_plan_lights_accepts_numpy_int():
    assert plan_lights(np.int64(5), slant=45.0).shape == (5, 3)


# --- 120° against 90° ----------------------------------------------------------------------


@pytest.mark.parametrize("slant", [15.0, 30.0, 45.0, OPTIMAL_RING_SLANT, 60.0, 75.0])
def test_three_lights_120_beats_90(slant):
    result = compare_three_light_spacings(slant=slant)
    even, square = result["120"], result["90"]
    assert isinstance(even, LayoutAssessment) and isinstance(square, LayoutAssessment)
    np.testing.assert_allclose(even.tilts, [0, 120, 240], atol=1e-9)
    np.testing.assert_allclose(square.tilts, [0, 90, 180], atol=1e-9)
    assert even.noise_amplification == pytest.approx(ring_amplification(3, slant), abs=1e-9)
    assert square.noise_amplification == pytest.approx(square_amplification(slant), abs=1e-9)
    assert even.noise_amplification < square.noise_amplification
    assert even.condition_number < square.condition_number
    assert even.efficiency > square.efficiency


def test_three_lights_known_numbers_at_45():
    result = compare_three_light_spacings(slant=45.0)
    # 120°: sqrt(8/3 + 2/3) = sqrt(10/3); 90°: sqrt(4 + 1) = sqrt(5).
    assert result["120"].noise_amplification == pytest.approx(math.sqrt(10 / 3), abs=1e-12)
    assert result["90"].noise_amplification == pytest.approx(math.sqrt(5), abs=1e-12)
    # 120°: singular values sqrt(3/2)·s, sqrt(3/2)·s, sqrt(3)·c -> sqrt(2); 90°: 1 + sqrt(2).
    assert result["120"].condition_number == pytest.approx(math.sqrt(2), abs=1e-12)
    assert result["90"].condition_number == pytest.approx(1 + math.sqrt(2), abs=1e-12)


# --- assessment figures --------------------------------------------------------------------


def test_axis_noise_shows_weak_axis():
    high = assess_layout(plan_lights(8, slant=80.0))
    low = assess_layout(plan_lights(8, slant=12.0))
    assert high.axis_noise[2] > 2 * high.axis_noise[0]  # grazing: z weak
    assert low.axis_noise[0] > 2 * low.axis_noise[2]  # overhead: x/y weak
    total = math.sqrt(sum(v * v for v in high.axis_noise))
    assert total == pytest.approx(high.noise_amplification)


def test_min_separation_and_unnormalised_input():
    L = lights([0, 120, 240, 10], [45, 45, 45, 45]) * np.array([[2.0], [0.5], [3.0], [1.0]])
    a = assess_layout(L)
    # Two lights at slant 45°, tilts 10° apart: cos θ = sin²45 cos 10° + cos²45.
    expected = math.degrees(math.acos(0.5 * math.cos(math.radians(10)) + 0.5))
    assert a.min_separation == pytest.approx(expected, abs=1e-9)
    np.testing.assert_allclose(a.slants, 45.0, atol=1e-9)


def test_to_dict_is_plain():
    d = assess_layout(plan_lights(4, slant=45.0)).to_dict()
    assert d["count"] == 4 and isinstance(d["tilts"], list) and isinstance(d["warnings"], list)
    assert set(d) >= {"condition_number", "noise_amplification", "efficiency", "axis_noise", "min_separation"}


# --- warnings ------------------------------------------------------------------------------


def has(a: LayoutAssessment, word: str) -> bool:
    return any(word in w for w in a.warnings)


def test_good_ring_has_no_warnings():
    assert assess_layout(plan_lights(8, slant=45.0)).warnings == ()
    assert assess_layout(plan_lights(12, slant=OPTIMAL_RING_SLANT, tilt_offset=11.0)).warnings == ()


def test_two_even_rings_have_no_warnings():
    L = np.vstack([plan_lights(8, slant=30.0), plan_lights(6, slant=60.0, tilt_offset=30.0)])
    assert assess_layout(L).warnings == ()


def test_overhead_light_plus_ring_is_fine():
    L = np.vstack([[0.0, 0.0, 1.0], plan_lights(6, slant=50.0)])
    a = assess_layout(L)
    assert a.warnings == ()
    assert a.largest_tilt_gap == pytest.approx(60.0)


def test_narrow_sector_warns():
    a = assess_layout(lights([0, 30, 60, 90, 120], [45] * 5), names=["a.png", "b.png", "c.png", "d.png", "e.png"])
    assert a.largest_tilt_gap == pytest.approx(240.0)
    assert has(a, "sector")
    assert has(a, "e.png") and has(a, "a.png")  # names the edges of the gap
    assert not has(a, "unevenly")  # the stronger warning is enough


def test_half_ring_is_not_a_narrow_sector():
    # 0..180 leaves a gap of exactly 180°: one-sided but not "within a sector" of under 180.
    a = assess_layout(lights([0, 90, 180], [45] * 3))
    assert not has(a, "sector")


def test_near_coplanar_warns():
    # All lights close to the x-z plane: y is barely seen.
    a = assess_layout(lights([0, 180, 2, 178], [45, 45, 20, 70]))
    assert 30 < a.condition_number < 1e3
    assert has(a, "near-degenerate")


def test_close_lights_warn():
    a = assess_layout(lights([0, 90, 180, 270, 2], [45] * 5), names=list("abcde"))
    assert a.min_separation < 5
    assert has(a, "a and e") and has(a, "apart")


def test_three_lights_warn_about_redundancy():
    a = assess_layout(plan_lights(3, slant=OPTIMAL_RING_SLANT))
    assert has(a, "only 3 lights")
    assert len(a.warnings) == 1
    assert not has(assess_layout(plan_lights(4, slant=45.0)), "only 3 lights")


def test_low_and_high_slant_warn():
    low = assess_layout(plan_lights(8, slant=10.0))
    assert has(low, "camera axis")
    high = assess_layout(plan_lights(8, slant=80.0))
    assert has(high, "grazing") and has(high, "z of the normal")
    mixed = assess_layout(np.vstack([plan_lights(6, slant=45.0), plan_lights(4, slant=80.0)]))
    assert has(mixed, "grazing") and not has(mixed, "z of the normal")
    # One overhead light among a ring does not make the layout "low".
    assert not has(assess_layout(np.vstack([[0, 0, 1.0], plan_lights(6, slant=45.0)])), "camera axis")


def test_uneven_spacing_warns():
    seven_of_eight = plan_lights(8, slant=45.0)[:7]
    a = assess_layout(seven_of_eight)
    assert has(a, "unevenly")
    jittered = lights(np.arange(8) * 45.0 + np.array([1, -2, 0, 2, -1, 1, 0, -2]), [45] * 8)
    assert assess_layout(jittered).warnings == ()


def test_invalid_layouts_raise():
    with pytest.raises(ValueError, match="at least 3"):
        assess_layout(plan_lights(3, slant=45.0)[:2])
    with pytest.raises(ValueError, match="below the surface"):
        assess_layout(lights([0, 120, 240], [45, 45, 100]))
    with pytest.raises(ValueError, match="coplanar"):
        assess_layout(lights([0, 180, 0], [45, 45, 10]))
    with pytest.raises(ValueError, match="same direction"):
        assess_layout(lights([0, 120, 240, 0], [45, 45, 45, 45]), names=["a", "b", "c", "d"])
    with pytest.raises(ValueError, match="names"):
        assess_layout(plan_lights(4, slant=45.0), names=["a", "b"])
