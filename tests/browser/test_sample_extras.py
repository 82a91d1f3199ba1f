"""The sample page's further sections: all metadata, map previews, similar strips, the photo check (with the
fixed parameters and, on a glossy satin uploaded for the test, with its fitted material)."""

from __future__ import annotations

import base64

import cv2
import numpy as np
import pytest

from selvedge.capture.material import photo_check
from selvedge.catalogue.photocheck import GLOSSY_SATIN
from selvedge.synth import default_lights, synthesize

from ..server.zips import zip_capture
from .conftest import luminance


def _canvas(page, selector: str) -> np.ndarray:
    """A 2D canvas's pixels, (H, W, 3) uint8 RGB."""
    url = page.evaluate("(s) => document.querySelector(s).toDataURL('image/png')", selector)
    data = base64.b64decode(url.split(",", 1)[1])
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    assert image is not None
    return np.ascontiguousarray(image[..., ::-1])


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.corrcoef(a.ravel(), b.ravel())[0, 1])


def test_metadata_maps_and_similar_strips(viewer, site):
    sample = site.samples["rib"]
    page = viewer.open("rib").page
    info = page.locator(".sample-metadata")
    assert info.locator('[data-field="name"]').inner_text() == sample["name"]
    assert info.locator('[data-field="supplier"]').inner_text() == sample["supplier"]
    assert "240" in info.locator('[data-field="weight_gsm"]').inner_text()
    assert info.locator('[data-field="structure"]').inner_text() == sample["structure"]
    assert "Wool" in info.locator('[data-field="fibres"]').inner_text()
    assert info.locator('[data-field="extra.kind"]').inner_text() == sample["extra"]["kind"]
    assert info.locator('[data-field="capture.method"]').inner_text() == sample["capture"]["method"]
    hexes = page.eval_on_selector_all(".sample-colours li", "items => items.map(i => i.dataset.hex)")
    assert hexes == [c["hex"] for c in sample["colour"]["dominant"]]
    assert "64" in page.locator('[data-field="repeat"]').inner_text()

    # Four map previews, each decoded.
    page.wait_for_function("() => [...document.querySelectorAll('.map-preview img')]"
                           ".every(img => img.complete && img.naturalWidth > 0)")
    kinds = page.eval_on_selector_all(".map-preview", "figures => figures.map(f => f.dataset.map)")
    assert kinds == ["albedo", "normal", "height", "gloss"]

    # The strips list what the API says.
    page.wait_for_selector('.sample-similar[data-similar-state="ready"]')
    for by in ("surface", "color"):
        expected = [s["id"] for s in site.client.get(f"/api/samples/{sample['id']}/similar",
                                                     params={"by": by, "limit": 12}).json()["data"]]
        shown = page.eval_on_selector_all(f'[data-similar="{by}"] li[data-id]', "items => items.map(i => i.dataset.id)")
        assert shown == expected and expected, by
        links = page.eval_on_selector_all(f'[data-similar="{by}"] a', "links => links.map(a => a.getAttribute('href'))")
        assert links == [f"/samples/{i}" for i in expected]


def test_photo_check_matches_the_photographs(viewer, site):
    page = viewer.open("rib").page
    section = page.locator(".photo-check")
    section.scroll_into_view_if_needed()
    page.wait_for_selector('.photo-check[data-photo-check="ready"]')
    numbers = page.locator(".photo-check-numbers")
    mean = float(numbers.get_attribute("data-mean"))
    rms = float(numbers.get_attribute("data-rms"))
    assert 0 <= mean < 15, numbers.inner_text()
    assert rms >= mean * 0.9
    photo0 = luminance(_canvas(page, ".photo-check-photo"))
    render0 = luminance(_canvas(page, ".photo-check-render"))
    diff = _canvas(page, ".photo-check-diff")
    lights = site.samples["rib"]["capture"]["lights"]
    width = site.samples["rib"]["files"]["photo/web/00"]["width"]
    assert photo0.shape[1] == render0.shape[1] == diff.shape[1] == width
    assert photo0.std() > 3 and render0.std() > 3, "a blank image"
    assert _correlation(photo0, render0) > 0.8

    # The opposite light: the render changes, and follows its own photograph.
    opposite = max(range(len(lights)), key=lambda k: -np.dot(lights[k]["direction"][:2], lights[0]["direction"][:2]))
    section.locator('select[name="photo"]').select_option(str(opposite))
    page.wait_for_function("(k) => document.querySelector('.photo-check').dataset.photoCheck === 'ready'"
                           " && document.querySelector('.photo-check-numbers').dataset.photo === String(k)", arg=opposite)
    photo1 = luminance(_canvas(page, ".photo-check-photo"))
    render1 = luminance(_canvas(page, ".photo-check-render"))
    assert np.abs(render1 - render0).mean() > 3
    assert _correlation(render1, photo1) > _correlation(render0, photo1) + 0.2
    assert float(numbers.get_attribute("data-mean")) < 15

    # Choosing the photograph moved the viewer's light to its light (the capture frame is the default
    # view's world frame).
    x, y, z = lights[opposite]["direction"]
    state = viewer.state()
    assert state["light"] == "dir"
    assert state["slant"] == pytest.approx(np.degrees(np.arctan2(np.hypot(x, y), z)), abs=0.01)
    assert state["tilt"] == pytest.approx(np.degrees(np.arctan2(y, x)) % 360, abs=0.01)

    # Enlarged: one image at a time, at least 400 px on its shorter side, zoomable, the section's own pixels.
    section.locator(".photo-check-enlarge").click()
    dialog = page.locator("dialog.photo-check-zoom")
    assert dialog.evaluate("(d) => d.open")
    enlarged = dialog.locator("canvas")
    box = enlarged.bounding_box()
    assert enlarged.get_attribute("data-showing") == "photo"
    assert min(box["width"], box["height"]) >= 400, box
    dialog.get_by_label("Difference").check()
    assert enlarged.get_attribute("data-showing") == "diff"
    assert np.array_equal(_canvas(page, "dialog.photo-check-zoom canvas"), _canvas(page, ".photo-check-diff"))
    dialog.get_by_label("Zoom").select_option("2")
    assert enlarged.bounding_box()["width"] == pytest.approx(2 * box["width"], abs=1)
    dialog.get_by_role("button", name="Close").click()
    assert not dialog.evaluate("(d) => d.open")


# --------------------------------------------------------------- the fitted material


def _image(site, url: str, flags: int) -> np.ndarray:
    data = site.client.get(url).content
    image = cv2.imdecode(np.frombuffer(data, np.uint8), flags)
    assert image is not None
    return np.ascontiguousarray(image[..., 2::-1] if image.shape[2] == 3 else image[..., [2, 1, 0, 3]])


@pytest.fixture(scope="module")
def glossy(site, tmp_path_factory):
    """A glossy, anisotropic satin with a sheen, ingested through the API (and deleted afterwards)."""
    base = tmp_path_factory.mktemp("glossy")
    folder = synthesize(base / "capture", kind="satin", size=(256, 256), colours=["d8c08f"], seed=3,
                        lights=default_lights(8, slant=45.0), cast_shadows=True, noise=0.001, **GLOSSY_SATIN)
    archive = zip_capture(folder, base / "capture.zip")
    headers = {"Authorization": f"Bearer {site.token}"}
    response = site.client.post("/api/samples", files={"file": ("capture.zip", archive.read_bytes(), "application/zip")},
                                data={"name": "Glossy satin"}, headers=headers, timeout=300.0)
    assert response.status_code in (200, 201), response.text
    sample = response.json()["data"]
    try:
        yield site.client.get(f"/api/samples/{sample['id']}").json()["data"]
    finally:
        site.client.delete(f"/api/samples/{sample['id']}", headers=headers)


def test_glossy_sample_carries_its_fitted_material(glossy):
    material = glossy["material"]
    assert material["specular"] == pytest.approx(GLOSSY_SATIN["specular"], rel=0.1)
    assert material["shininess"] == pytest.approx(GLOSSY_SATIN["shininess"], rel=0.1)
    assert material["anisotropy"] == pytest.approx(GLOSSY_SATIN["anisotropy"], rel=0.1)
    assert material["sheen_roughness"] == pytest.approx(GLOSSY_SATIN["sheen_roughness"], rel=0.1)


def test_viewer_draws_with_the_fitted_material_unless_told_otherwise(viewer, glossy):
    material = glossy["material"]
    shading = viewer.open(glossy["id"]).page.evaluate("() => window.selvedgeViewer.shading()")
    assert shading["fitted"] and shading["power"] == pytest.approx(material["shininess"])
    assert shading["specularWeight"] == pytest.approx(material["specular"])
    assert shading["anisotropy"] == pytest.approx(material["anisotropy"])
    assert shading["sheenColor"] == pytest.approx(material["sheen_colour"])
    # An explicit power wins; material=fixed is the viewer's own defaults.
    shading = viewer.open(glossy["id"], power=120).page.evaluate("() => window.selvedgeViewer.shading()")
    assert shading["power"] == 120 and shading["specularWeight"] == pytest.approx(material["specular"])
    shading = viewer.open(glossy["id"], material="fixed").page.evaluate("() => window.selvedgeViewer.shading()")
    assert not shading["fitted"] and shading["power"] == 40 and shading["specularWeight"] == 0.6


def test_photo_check_shows_both_figures_and_the_fitted_one_is_lower(viewer, site, glossy):
    page = viewer.open(glossy["id"]).page
    section = page.locator(".photo-check")
    section.scroll_into_view_if_needed()
    albedo = _image(site, glossy["files"]["web/albedo"]["url"], cv2.IMREAD_UNCHANGED)
    normal = _image(site, glossy["files"]["web/normal"]["url"], cv2.IMREAD_UNCHANGED)
    lights = glossy["capture"]["lights"]
    fitted, fixed = [], []
    for k, light in enumerate(lights):
        if k:
            section.locator('select[name="photo"]').select_option(str(k))
        page.wait_for_function("(k) => document.querySelector('.photo-check').dataset.photoCheck === 'ready'"
                               " && document.querySelector('.photo-check-numbers').dataset.photo === String(k)", arg=k)
        numbers = page.locator(".photo-check-numbers")
        text = numbers.inner_text()
        assert "Fitted material" in text and "Fixed parameters" in text, text
        assert numbers.get_attribute("data-shown") == "fitted"
        assert numbers.get_attribute("data-mean") == numbers.get_attribute("data-mean-fitted")
        fitted.append(float(numbers.get_attribute("data-mean-fitted")))
        fixed.append(float(numbers.get_attribute("data-mean-fixed")))
        # The page's figures are the Python photo check's (the same shader numerics).
        photo = _image(site, glossy["files"][f"photo/web/{k:02d}"]["url"], cv2.IMREAD_COLOR)
        expected = photo_check(photo, albedo, normal, light["direction"], glossy["material"])
        assert fitted[-1] == pytest.approx(expected.fitted_mean, abs=0.3)
        assert fixed[-1] == pytest.approx(expected.fixed_mean, abs=0.3)
    assert np.mean(fitted) < np.mean(fixed), (fitted, fixed)
    assert min(f - x for f, x in zip(fitted, fixed, strict=True)) < -3.0  # some lights show the anisotropic highlight clearly

    # Picking the fixed parameters shows their figure and images.
    section.get_by_label("the fixed parameters").check()
    numbers = page.locator(".photo-check-numbers")
    assert numbers.get_attribute("data-shown") == "fixed"
    assert numbers.get_attribute("data-mean") == numbers.get_attribute("data-mean-fixed")
