"""The compare page, /compare?a={id}&b={id}: the samples side by side in viewers that share one pose and
one view state — one light for all, a drag on any view moves all of them. The page fixture fails a test
on any console error it does not allow."""

from __future__ import annotations

import math
from urllib.parse import parse_qs, urlparse

import cv2
import numpy as np
import pytest

from .conftest import STILL, TIMEOUT_MS, halves, luminance, query

#: Wide enough for two panels side by side (narrower screens stack them).
WIDE = {"width": 800, "height": 420}
_ONLY_THE_CANVASES = (".compare-view *:not(canvas) { visibility: hidden !important; }"
                      " .compare-view canvas { visibility: visible !important; }")


class Compare:
    def __init__(self, page, site) -> None:
        self.page = page
        self.site = site

    def open(self, *samples: str, **params) -> Compare:
        ids = [self.site.ids.get(s, s) for s in samples]
        search = query(**dict(zip("abcd"[: len(ids)], ids, strict=True)), **params)
        self.page.set_viewport_size(WIDE)
        self.page.goto(f"{self.site.url}/compare?{search}")
        self.page.wait_for_function("() => document.body.dataset.compare === 'ready'", timeout=TIMEOUT_MS)
        if self.page.evaluate("() => window.selvedgeCompare.viewers") > 0:
            self.rendered()
        return self

    def panel(self, k: int):
        return self.page.locator(".compare-panel").nth(k)

    def rendered(self) -> None:
        self.page.evaluate("async () => { await window.selvedgeCompare.whenRendered();"
                           " await window.selvedgeCompare.whenRendered(); }")

    def state(self) -> dict:
        return self.page.evaluate("() => JSON.parse(JSON.stringify(window.selvedgeCompare.getState()))")

    def set_state(self, **partial) -> None:
        self.page.evaluate("(partial) => window.selvedgeCompare.setState(partial)", partial)
        self.rendered()

    def screenshot(self, k: int) -> np.ndarray:
        png = self.panel(k).locator("canvas").screenshot(scale="css", style=_ONLY_THE_CANVASES)
        image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
        assert image is not None
        return np.ascontiguousarray(image[..., ::-1])

    def model_masks(self) -> list[np.ndarray]:
        """Per panel, the pixels the model covers (they change between a bright and an unlit picture)."""
        saved = self.state()
        self.set_state(intensity=2.0, ambient=1.0)
        bright = [luminance(self.screenshot(k)) for k in range(2)]
        self.set_state(intensity=0.0, ambient=0.0)
        dark = [luminance(self.screenshot(k)) for k in range(2)]
        self.set_state(intensity=saved["intensity"], ambient=saved["ambient"])
        kernel = np.ones((5, 5), np.uint8)
        return [cv2.erode(((b - d) > 20.0).astype(np.uint8), kernel).astype(bool) for b, d in zip(bright, dark, strict=True)]


@pytest.fixture
def compare(page, site) -> Compare:
    return Compare(page, site)


def _drag(page, box, dx: float, dy: float, modifier: str | None = None) -> None:
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    if modifier:
        page.keyboard.down(modifier)
    try:
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + dx, y + dy, steps=12)
        page.mouse.up()
    finally:
        if modifier:
            page.keyboard.up(modifier)


def _angle_deg(q1, q2) -> float:
    a = np.asarray(q1, float) / np.linalg.norm(q1)
    b = np.asarray(q2, float) / np.linalg.norm(q2)
    return math.degrees(2 * math.acos(min(1.0, abs(float(np.dot(a, b))))))


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(luminance(a) - luminance(b)).mean())


def test_compare_page_shows_both_samples_and_a_drag_moves_both(compare, site):
    compare.open("rib", "twill", **STILL)
    page = compare.page
    assert page.evaluate("() => window.selvedgeCompare.viewers") == 2
    for k, key in enumerate(("rib", "twill")):
        panel = compare.panel(k)
        link = panel.locator(".compare-name a")
        assert link.inner_text() == site.samples[key]["name"]
        assert link.get_attribute("href") == f"/samples/{site.ids[key]}"
        assert panel.get_attribute("data-state") == "ready"
        assert site.samples[key]["construction"] in panel.locator(".compare-facts").inner_text()
        shot = luminance(compare.screenshot(k))
        assert shot.std() > 5, f"panel {k} looks blank (std {shot.std():.1f})"
    assert page.locator(".compare-header a[href='/']").count() >= 1

    # A drag on the first canvas turns the model in both views.
    before = compare.state()
    second_before = compare.screenshot(1)
    _drag(page, compare.panel(0).locator("canvas").bounding_box(), 90, 30)
    compare.rendered()
    after = compare.state()
    assert _angle_deg(before["rotation"], after["rotation"]) > 5, (before["rotation"], after["rotation"])
    assert _changed(second_before, compare.screenshot(1)) > 1.0, "the second view did not follow the drag"
    # The URL keeps the ids and follows the view.
    page.wait_for_function("() => new URLSearchParams(location.search).has('rot')", timeout=TIMEOUT_MS)
    params = parse_qs(urlparse(page.url).query)
    assert params["a"] == [site.ids["rib"]] and params["b"] == [site.ids["twill"]]


def test_the_compare_page_moves_one_light_for_both(compare):
    compare.open("dome", "dome", **STILL)
    masks = compare.model_masks()
    parts = [halves(mask) for mask in masks]

    compare.set_state(tilt=0)
    lit_right = [luminance(compare.screenshot(k)) for k in range(2)]
    compare.set_state(tilt=180)
    lit_left = [luminance(compare.screenshot(k)) for k in range(2)]
    for k in range(2):
        right, left = parts[k]["right"], parts[k]["left"]
        assert lit_right[k][right].mean() > lit_right[k][left].mean() + 5, f"panel {k} at tilt 0"
        assert lit_left[k][left].mean() > lit_left[k][right].mean() + 5, f"panel {k} at tilt 180"

    # An Alt-drag on the second view moves the light of both.
    before = compare.state()
    first_before = compare.screenshot(0)
    _drag(compare.page, compare.panel(1).locator("canvas").bounding_box(), 0, -80, modifier="Alt")
    compare.rendered()
    after = compare.state()
    assert abs(after["tilt"] - before["tilt"]) + abs(after["slant"] - before["slant"]) > 5, (before, after)
    assert _changed(first_before, compare.screenshot(0)) > 0.5, "the first view's light did not move"


def test_view_parameters_in_the_address_apply_to_every_panel(compare):
    compare.open("rib", "twill", tilt=120, model="drape", **STILL)
    state = compare.state()
    assert state["tilt"] == pytest.approx(120) and state["model"] == "drape"
    page = compare.page
    assert page.locator(".compare-settings select[name=model]").input_value() == "drape"
    # The settings bar sets every viewer.
    page.locator(".compare-settings select[name=shading]").select_option("normals")
    compare.rendered()
    assert compare.state()["shading"] == "normals"
    page.wait_for_function("() => new URLSearchParams(location.search).get('shading') === 'normals'", timeout=TIMEOUT_MS)
    assert parse_qs(urlparse(page.url).query)["tilt"] == ["120"]


def test_an_unknown_id_shows_a_message_in_its_panel_only(compare, console):
    console.allow(r"404")
    compare.open("rib", "no-such-sample", **STILL)
    assert compare.page.evaluate("() => window.selvedgeCompare.viewers") == 1
    assert compare.panel(0).get_attribute("data-state") == "ready"
    assert luminance(compare.screenshot(0)).std() > 5
    missing = compare.panel(1)
    assert missing.get_attribute("data-state") == "error"
    message = missing.locator('[role="alert"]')
    assert message.is_visible() and "no-such-sample" in message.inner_text()


def test_panels_stack_on_a_phone(page, site, console):
    console.allow(r"404")
    page.set_viewport_size({"width": 390, "height": 700})
    page.goto(f"{site.url}/compare?a=nope-1&b=nope-2")
    page.wait_for_function("() => document.body.dataset.compare === 'ready'", timeout=TIMEOUT_MS)
    first = page.locator(".compare-panel").nth(0).bounding_box()
    second = page.locator(".compare-panel").nth(1).bounding_box()
    assert second["y"] >= first["y"] + first["height"] - 1, (first, second)


def test_a_drag_on_another_view_holds_the_lead_views_spin(compare):
    compare.open("rib", "twill", spin="model", inertia="off")
    assert compare.state()["spin"] == "model"
    page = compare.page
    box = compare.panel(1).locator("canvas").bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] / 2 + 40, box["y"] + box["height"] / 2, steps=6)
    # While the second view is dragged, the shared pose follows the drag alone.
    assert compare.state()["spin"] == "none"
    held = compare.state()["rotation"]
    page.wait_for_timeout(600)
    assert compare.state()["rotation"] == pytest.approx(held, abs=1e-9)
    page.mouse.up()
    page.wait_for_function("() => window.selvedgeCompare.getState().spin === 'model'", timeout=5000)
    before = compare.state()["rotation"]
    page.wait_for_timeout(600)
    assert compare.state()["rotation"] != pytest.approx(before, abs=1e-6)  # spinning again
