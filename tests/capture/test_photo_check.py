"""The photo check with the fitted material against the fixed parameters, on the demo's swatches and a
glossy satin (synthetic, with ground truth), measured as the sample page measures it."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # seven 256² captures fitted and re-solved: a few minutes on 2 cores

from selvedge.capture.material import photo_check
from selvedge.catalogue.photocheck import demo_swatches, measure


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    base = tmp_path_factory.mktemp("swatches")
    return {swatch.name: measure(swatch, base / f"{swatch.folder.name}-maps") for swatch in demo_swatches(base)}


def test_the_fit_recovers_each_swatchs_lobes_from_its_photographs(measured):
    for name, m in measured.items():
        truth = m.swatch.options
        fit = m.fit
        assert abs(fit.specular - truth["specular"]) < 0.10 * truth["specular"], name
        assert abs(fit.shininess - truth.get("shininess", 40.0)) < 0.10 * truth.get("shininess", 40.0), name
        if truth.get("anisotropy"):
            assert abs(fit.anisotropy - truth["anisotropy"]) < 0.10 * truth["anisotropy"], name
            d = (fit.anisotropy_angle - truth["anisotropy_angle"]) % 180.0
            assert min(d, 180.0 - d) < 3.0, name
        else:
            assert fit.anisotropy == 0.0, name
        if truth.get("sheen_colour"):
            assert np.all(np.abs(np.array(fit.sheen_colour) - truth["sheen_colour"])
                          < 0.10 * np.array(truth["sheen_colour"])), name
            assert abs(fit.sheen_roughness - truth["sheen_roughness"]) < 0.10 * truth["sheen_roughness"], name
        else:
            assert max(fit.sheen_colour) < 0.02, name


def test_stored_normals_are_closer_to_the_truth_than_photometric_stereos(measured):
    for name, m in measured.items():
        assert m.normal_error_refined < 0.5 * m.normal_error_ps, (name, m.normal_error_ps, m.normal_error_refined)
        assert m.normal_error_refined < 1.0, name


def test_fitted_material_matches_the_photographs_better_than_the_fixed_parameters(measured):
    for name, m in measured.items():
        fitted = np.mean([c.fitted_mean for c in m.checks])
        fixed = np.mean([c.fixed_mean for c in m.checks])
        assert fitted < fixed, (name, fitted, fixed)
        rms_fitted = np.mean([c.fitted_rms for c in m.checks])
        assert rms_fitted < np.mean([c.fixed_rms for c in m.checks]), name


def test_photo_check_is_exact_for_a_render_of_its_own_model():
    # A flat, evenly coloured swatch under one light: the photo is the fitted model itself (8-bit), so the
    # fitted re-render leaves only the rounding, and the gain is 1.
    size = 32
    normal = np.zeros((size, size, 4), np.uint8)
    normal[..., :3] = (128, 128, 255)
    normal[..., 3] = 40
    albedo = np.full((size, size, 3), 150, np.uint8)
    light = np.array([math.sin(math.radians(30)), 0.0, math.cos(math.radians(30))])
    fit = dict(specular=0.2, shininess=30.0, anisotropy=0.0, anisotropy_angle=None, sheen_colour=[0.2, 0.2, 0.2],
               sheen_roughness=0.6)
    from selvedge.capture.material import _gpu_output8  # the page's render of the model, as the GPU writes it
    n = normal[..., :3] / 255.0 * 2 - 1
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    check = photo_check(_render_like_the_page(n, albedo, light, fit, _gpu_output8), albedo, normal, light, fit)
    assert check.fitted_gain == pytest.approx(1.0, abs=0.01)
    assert check.fitted_mean < 0.5 and check.fitted_mean < check.fixed_mean
    with pytest.raises(ValueError, match=r"normal must be \(H, W, 4\)"):
        photo_check(np.zeros((size, size, 3), np.uint8), albedo, normal[..., :3], light, fit)
    with pytest.raises(ValueError, match="resize the web maps"):
        photo_check(np.zeros((size, size, 3), np.uint8), albedo[:16], normal, light, fit)


def _render_like_the_page(n, albedo, light, fit, output8):
    from selvedge.capture.material import charlie_sheen, specular_lobe

    c = np.arange(256) / 255.0
    rho = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)[albedo]
    ndotl = n @ light
    half = (light + [0, 0, 1]) / np.linalg.norm(light + [0, 0, 1])
    image = rho * np.maximum(ndotl, 0)[..., None]
    image += (fit["specular"] * specular_lobe(n, half, shininess=fit["shininess"]))[..., None]
    image += (charlie_sheen(n @ half, ndotl, n[..., 2], roughness=fit["sheen_roughness"]))[..., None] * 0.2
    return output8(image)
