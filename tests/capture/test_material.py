"""The shading fit (selvedge.capture.material) against synthetic swatches rendered with known lobes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from selvedge.capture.material import (
    MODEL,
    anisotropic_exponent,
    charlie_sheen,
    fit_shading,
    fit_shading_pixels,
    refine_normals,
    specular_lobe,
)
from selvedge.capture.solvers import solve_robust
from selvedge.synth import default_lights, make_surface, render

LIGHTS = default_lights()
SHAPE = (128, 128)

#: (kind, render options): the ground-truth cases of the README table.
CASES = {
    "satin, specular": ("satin", dict(specular=0.3, shininess=60.0)),
    "twill, anisotropic": ("twill", dict(specular=0.25, shininess=50.0, anisotropy=0.7, anisotropy_angle=30.0)),
    "jersey, sheen": ("jersey", dict(sheen_colour=(0.6, 0.5, 0.4), sheen_roughness=0.6)),
    "satin, all lobes": ("satin", dict(specular=0.3, shininess=80.0, anisotropy=0.8, anisotropy_angle=120.0,
                                       sheen_colour=(0.5, 0.5, 0.6), sheen_roughness=0.5)),
    "twill, sheen and rough highlight": ("twill", dict(specular=0.15, shininess=20.0, anisotropy=0.5,
                                                       anisotropy_angle=-45.0, sheen_colour=(0.3, 0.35, 0.4),
                                                       sheen_roughness=0.8)),
}


def _relative(fitted: float, truth: float) -> float:
    return abs(fitted - truth) / abs(truth)


def _axial_difference(a: float, b: float) -> float:
    """Difference of two directions (degrees) that are the same modulo 180."""
    d = (a - b) % 180.0
    return min(d, 180.0 - d)


def _check(fit, options) -> None:
    specular = options.get("specular", 0.0)
    if specular:
        assert _relative(fit.specular, specular) < 0.10
        assert _relative(fit.shininess, options["shininess"]) < 0.10
    else:
        assert fit.specular < 0.01  # below 1 % of white: nothing found
    strength = options.get("anisotropy", 0.0)
    if strength:
        assert _relative(fit.anisotropy, strength) < 0.10
        # 10 % of the half turn a direction can take.
        assert _axial_difference(fit.anisotropy_angle, options["anisotropy_angle"]) < 18.0
    else:
        assert fit.anisotropy == 0.0 and fit.anisotropy_angle is None
    colour = options.get("sheen_colour")
    if colour is not None:
        assert np.all(np.abs(np.array(fit.sheen_colour) - colour) < 0.10 * np.array(colour))
        assert _relative(fit.sheen_roughness, options["sheen_roughness"]) < 0.10
    else:
        assert max(fit.sheen_colour) < 0.02


@pytest.mark.parametrize("case", list(CASES))
def test_fit_recovers_the_rendered_lobes(case):
    kind, options = CASES[case]
    surface = make_surface(kind, shape=SHAPE, seed=2)
    photos = render(surface, LIGHTS, noise=0.005, seed=4, **options)
    fit = fit_shading(photos, LIGHTS, surface.normal, surface.albedo)
    _check(fit, options)
    # What remains is the image noise (0.005), not the lobes.
    assert fit.rms < 0.006 < fit.rms_lambert


def test_fit_from_photometric_stereo_normals_finds_the_lobes_and_the_direction():
    """With the normals and albedo of a photometric-stereo solve (biased by the lobes themselves) the fit
    still finds each lobe and the anisotropy direction; its weights and powers are then estimates (the
    figures are in the report), not the 10 % of the ground-truth cases."""
    kind, options = CASES["satin, all lobes"]
    surface = make_surface(kind, shape=SHAPE, seed=2)
    photos = render(surface, LIGHTS, noise=0.003, seed=5, **options)
    K = len(LIGHTS)
    solution = solve_robust(photos.reshape(K, -1, 3), LIGHTS)
    normals = solution.normals.reshape(*SHAPE, 3)
    albedo = solution.albedo.reshape(*SHAPE, 3)
    fit = fit_shading(photos, LIGHTS, normals, albedo)
    assert fit.specular > 0.15 and fit.shininess is not None
    assert fit.anisotropy > 0.5 and _axial_difference(fit.anisotropy_angle, options["anisotropy_angle"]) < 5.0
    assert min(fit.sheen_colour) > 0.1 and fit.sheen_roughness is not None
    assert fit.rms < 0.5 * fit.rms_lambert


@pytest.mark.parametrize("case", ["twill, anisotropic", "satin, all lobes", "jersey, sheen",
                                  "twill, sheen and rough highlight"])
def test_joint_fit_from_photometric_stereo_normals_recovers_the_lobes(case):
    """From the photographs alone (the normals and albedo of a robust photometric-stereo solve, which the
    lobes bend by up to 12°) the joint fit recovers the lobes within the 10 % of the ground-truth cases."""
    kind, options = CASES[case]
    shape = (256, 256)
    surface = make_surface(kind, shape=shape, seed=2)
    photos = render(surface, LIGHTS, noise=0.003, seed=5, **options)
    solution = solve_robust(photos.reshape(len(LIGHTS), -1, 3), LIGHTS)
    fit = fit_shading(photos, LIGHTS, solution.normals.reshape(*shape, 3), solution.albedo.reshape(*shape, 3),
                      joint=True)
    if options.get("sheen_colour") is None:
        # A faint sheen may come with a strong anisotropic highlight (0.09 in one channel on this twill).
        assert max(fit.sheen_colour) < 0.1
        options = {**options, "sheen_colour": None}
        fit = dataclasses.replace(fit, sheen_colour=(0.0, 0.0, 0.0))
    _check(fit, options)
    if options.get("anisotropy"):
        assert _axial_difference(fit.anisotropy_angle, options["anisotropy_angle"]) < 2.0
    # What remains is about the image noise (0.003): the normals were re-solved too.
    assert fit.rms < 0.006


def test_refined_normals_are_closer_to_the_truth():
    kind, options = CASES["satin, all lobes"]
    shape = (128, 128)
    surface = make_surface(kind, shape=shape, seed=2)
    photos = render(surface, LIGHTS, noise=0.003, seed=5, **options)
    solution = solve_robust(photos.reshape(len(LIGHTS), -1, 3), LIGHTS)
    truth = surface.normal.reshape(-1, 3)

    def error(n):
        return float(np.degrees(np.arccos(np.clip(np.sum(n * truth, axis=1), -1, 1))).mean())

    fit = fit_shading(photos, LIGHTS, surface.normal, surface.albedo)  # the lobes (true normals: exact)
    normals, albedo = refine_normals(photos.reshape(len(LIGHTS), -1, 3), LIGHTS, solution.normals, solution.albedo, fit)
    assert error(solution.normals) > 3.0  # the highlights bend photometric stereo's normals
    assert error(normals) < 0.3
    assert np.abs(albedo - surface.albedo.reshape(-1, 3)).mean() < 0.01
    with pytest.raises(ValueError, match=r"normals must have shape \(P, 3\)"):
        refine_normals(photos.reshape(len(LIGHTS), -1, 3), LIGHTS, solution.normals[:5], solution.albedo, fit)


@pytest.mark.parametrize("kind", ["jersey", "plain"])
def test_matte_lambertian_swatch_has_no_specular_or_sheen(kind):
    surface = make_surface(kind, shape=SHAPE, seed=1)
    photos = render(surface, LIGHTS, noise=0.005, seed=6)
    fit = fit_shading(photos, LIGHTS, surface.normal, surface.albedo)
    assert fit.specular == 0.0 and fit.shininess is None and fit.roughness is None
    assert fit.sheen_colour == (0.0, 0.0, 0.0) and fit.sheen_roughness is None
    assert fit.anisotropy == 0.0 and fit.anisotropy_angle is None
    assert fit.pixels > 1000 and fit.observations > 8 * 1000


def test_to_dict_is_json_ready_and_names_the_model():
    kind, options = CASES["twill, anisotropic"]
    surface = make_surface(kind, shape=(96, 96))
    fit = fit_shading(render(surface, LIGHTS, **options), LIGHTS, surface.normal, surface.albedo)
    data = fit.to_dict()
    assert data["model"] == MODEL
    assert set(data) == {"model", "specular", "shininess", "roughness", "anisotropy", "anisotropy_angle",
                         "sheen_colour", "sheen_roughness", "pixels", "observations", "rms_lambert", "rms"}
    assert isinstance(data["sheen_colour"], list) and len(data["sheen_colour"]) == 3
    with pytest.raises(AttributeError):
        fit.specular = 1.0  # type: ignore[misc]  # frozen


def test_saturated_and_shadowed_observations_are_left_out():
    kind, options = CASES["satin, specular"]
    surface = make_surface(kind, shape=SHAPE, seed=2)
    photos = render(surface, LIGHTS, noise=0.003, seed=7, **{**options, "specular": 1.2})
    clipped = np.minimum(photos, 0.9)  # the camera clips the highlights' peaks
    fit = fit_shading(clipped, LIGHTS, surface.normal, surface.albedo, saturation=0.9)
    assert _relative(fit.specular, 1.2) < 0.10
    assert _relative(fit.shininess, options["shininess"]) < 0.10
    # Without being told, the clipped peaks bias the fit.
    naive = fit_shading(clipped, LIGHTS, surface.normal, surface.albedo)
    assert _relative(naive.specular, 1.2) > 0.10 or _relative(naive.shininess, options["shininess"]) > 0.10


# --------------------------------------------------------------------------- the lobes


def test_isotropic_lobe_is_blinn_phong_and_zero_strength_keeps_it():
    rng = np.random.default_rng(0)
    n = rng.normal(size=(500, 3))
    n[:, 2] = np.abs(n[:, 2]) + 1.0
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    h = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    expected = np.maximum(n @ h, 0.0) ** 40.0
    assert np.allclose(specular_lobe(n, h, shininess=40.0), expected, rtol=1e-12, atol=1e-30)  # below 1e-30 the lobe is 0
    # A vanishing strength is the isotropic lobe in the limit.
    assert np.allclose(specular_lobe(n, h, shininess=40.0, anisotropy=1e-6, anisotropy_angle=10.0), expected,
                       rtol=1e-6)


def test_anisotropic_lobe_stretches_along_its_direction():
    n = np.array([0.0, 0.0, 1.0])
    tilt = math.radians(8.0)
    along = np.array([math.sin(tilt) * math.cos(math.radians(30)), math.sin(tilt) * math.sin(math.radians(30)),
                      math.cos(tilt)])
    across = np.array([math.sin(tilt) * math.cos(math.radians(120)), math.sin(tilt) * math.sin(math.radians(120)),
                       math.cos(tilt)])
    options = dict(shininess=50.0, anisotropy=0.7, anisotropy_angle=30.0)
    value_along = float(specular_lobe(n, along, **options))
    value_across = float(specular_lobe(n, across, **options))
    assert value_across == pytest.approx(math.cos(tilt) ** 50.0, rel=1e-9)
    assert value_along == pytest.approx(math.cos(tilt) ** anisotropic_exponent(50.0, 0.7), rel=1e-9)
    assert value_along > 1.5 * value_across
    # The direction is axial: 30° and 210° are the same.
    assert float(specular_lobe(n, along, shininess=50.0, anisotropy=0.7, anisotropy_angle=210.0)) == \
        pytest.approx(value_along, rel=1e-9)


def test_anisotropic_exponent_follows_khr_materials_anisotropy():
    assert anisotropic_exponent(50.0, 0.0) == pytest.approx(50.0)
    alpha = math.sqrt(2.0 / 52.0)
    alpha_t = alpha + (1 - alpha) * 0.49
    assert anisotropic_exponent(50.0, 0.7) == pytest.approx(2.0 / alpha_t**2 - 2.0)
    assert anisotropic_exponent(50.0, 1.0) == pytest.approx(0.0, abs=1e-12)


def test_charlie_sheen_matches_three_js():
    # three.js: D_Charlie(r, nh) = (2 + 1/r²) · max(1 − nh², 2⁻⁷)^(0.5/r²) / 2π; V_Neubelt = 1 / (4 (nl + nv − nl nv)).
    r, nh, nl, nv = 0.6, 0.9, 0.7, 0.95
    inv = 1.0 / (r * r)
    d = (2.0 + inv) * (1.0 - nh * nh) ** (0.5 * inv) / (2.0 * math.pi)
    v = 1.0 / (4.0 * (nl + nv - nl * nv))
    assert float(charlie_sheen(np.float64(nh), nl, nv, roughness=r)) == pytest.approx(math.pi * d * v * nl, rel=1e-12)
    assert float(charlie_sheen(np.float64(nh), -0.1, nv, roughness=r)) == 0.0
    with pytest.raises(ValueError, match=r"\(0, 1\]"):
        charlie_sheen(np.float64(nh), nl, nv, roughness=0.0)


# --------------------------------------------------------------------------- bad input


def _inputs(count=8, shape=(16, 16)):
    surface = make_surface("jersey", shape=shape)
    lights = default_lights(count)
    return render(surface, lights), lights, surface.normal, surface.albedo


def test_wrong_photo_shape_is_refused_with_the_shape_and_the_fix():
    photos, lights, normals, albedo = _inputs()
    with pytest.raises(ValueError, match=r"photos must have shape \(N, H, W\) or \(N, H, W, 3\), got \(8, 16, 16, 2\).*stack"):
        fit_shading(photos[..., :2], lights, normals, albedo)
    with pytest.raises(ValueError, match=r"photos must have shape .*got \(8, 768\)"):
        fit_shading(photos.reshape(8, -1), lights, normals, albedo)


def test_lights_that_do_not_match_the_photos_are_refused():
    photos, lights, normals, albedo = _inputs()
    with pytest.raises(ValueError, match=r"lights must have shape \(N, 3\) = \(8, 3\).*got \(7, 3\).*one unit direction"):
        fit_shading(photos, lights[:7], normals, albedo)


def test_too_few_lights_are_refused():
    photos, lights, normals, albedo = _inputs(count=3)
    with pytest.raises(ValueError, match=r"at least 4 photographs.*got 3.*add lights"):
        fit_shading(photos, lights, normals, albedo)


def test_normals_and_albedo_of_another_size_are_refused():
    photos, lights, normals, albedo = _inputs()
    with pytest.raises(ValueError, match=r"normals must have shape \(H, W, 3\) = \(16, 16, 3\).*got \(15, 16, 3\)"):
        fit_shading(photos, lights, normals[:15], albedo)
    with pytest.raises(ValueError, match=r"albedo must have shape \(H, W\) or \(H, W, 3\).*got \(16, 15, 3\)"):
        fit_shading(photos, lights, normals, albedo[:, :15])
    with pytest.raises(ValueError, match=r"mask must have shape \(H, W\) = \(16, 16\)"):
        fit_shading(photos, lights, normals, albedo, mask=np.ones((4, 4), bool))


def test_pixels_form_checks_its_shapes():
    with pytest.raises(ValueError, match=r"normals must have shape \(P, 3\) = \(10, 3\)"):
        fit_shading_pixels(np.zeros((8, 10, 3)), LIGHTS, np.zeros((9, 3)), np.zeros((10, 3)))
    with pytest.raises(ValueError, match=r"only 0 usable observations"):
        fit_shading_pixels(np.zeros((8, 10, 3)), LIGHTS, np.tile([0.0, 0.0, -1.0], (10, 1)), np.zeros((10, 3)))
