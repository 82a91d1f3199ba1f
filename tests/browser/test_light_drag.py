"""Dragging the light: the marker stays under the pointer on the light's hemisphere (on its rim outside
the hemisphere's outline), the slant stays below 90° unless back-lighting is on, the slant and tilt fields
clamp and say so, and the view's hints are shown once. The page fixture fails a test on console errors.

Where the light is comes from the page's test hook ``window.selvedgeViewer.lightOnScreen()``: the light
marker mesh's own position projected by the camera as last drawn, with the camera's field of view and
distance and the hemisphere's radius; the outline the test checks against is computed here from those
(a sphere about the point the camera looks at is seen as a disc of radius tan(asin(R / D)) / tan(fov / 2)
half-heights).
"""

from __future__ import annotations

import math
from urllib.parse import parse_qs, urlparse

from .conftest import STILL, TIMEOUT_MS

#: The marker may lag the pointer by this much while inside the outline (the brief's bound).
UNDER_POINTER_PX = 10.0
#: How close to the outline a pointer counts as neither inside nor outside.
RIM_BAND_PX = 3.0


def _light(page) -> dict:
    return page.evaluate("() => window.selvedgeViewer.lightOnScreen()")


def _outline(info: dict) -> tuple[float, float, float]:
    """(centre x, centre y, radius) of the hemisphere's outline in client pixels."""
    cx = info["left"] + info["width"] / 2
    cy = info["top"] + info["height"] / 2
    ratio = info["sphereRadiusMm"] / info["cameraDistanceMm"]
    assert 0 < ratio < 1, info
    half_fov = math.radians(info["verticalFovDeg"]) / 2
    radius = math.tan(math.asin(ratio)) / math.tan(half_fov) * info["height"] / 2
    return cx, cy, radius


def _frames(page) -> None:
    page.evaluate("async () => { await window.selvedgeViewer.whenRendered();"
                  " await window.selvedgeViewer.whenRendered(); }")


def _path(points: list[tuple[float, float]], step_px: float = 25.0) -> list[tuple[float, float]]:
    """The polyline through ``points``, sampled about every ``step_px``."""
    out = [points[0]]
    for (x0, y0), (x1, y1) in zip(points, points[1:], strict=False):
        n = max(1, int(math.hypot(x1 - x0, y1 - y0) / step_px))
        out += [(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n) for k in range(1, n + 1)]
    return out


def test_dragging_the_light_sphere_keeps_it_under_the_pointer(viewer):
    viewer.open("dome", **STILL)
    page = viewer.page
    info = _light(page)
    cx, cy, rim = _outline(info)
    left, top, width, height = info["left"], info["top"], info["width"], info["height"]
    start = (info["markerX"], info["markerY"])
    assert left < start[0] < left + width and top < start[1] < top + height, ("marker off the canvas", info)
    assert rim < math.hypot(width / 2 - 4, height / 2 - 4), "the outline fills the canvas: no rim to test"

    # From the light's sphere on the right, to the upper left inside the outline, out past the rim into
    # the upper-left corner, along the left edge (still outside), and back in to the lower right.
    corners = [start, (cx - 0.55 * rim, cy - 0.5 * rim), (left + 4, top + 4), (left + 4, cy + 0.3 * height),
               (cx + 0.3 * rim, cy + 0.35 * rim)]
    page.mouse.move(*start)
    page.mouse.down()
    inside = outside = 0
    try:
        for x, y in _path(corners):
            page.mouse.move(x, y)
            _frames(page)
            light = _light(page)
            mx, my = light["markerX"], light["markerY"]
            assert light["slant"] < 90, (x, y, light)
            from_centre = math.hypot(x - cx, y - cy)
            if from_centre < rim - RIM_BAND_PX:
                inside += 1
                off = math.hypot(mx - x, my - y)
                assert off <= UNDER_POINTER_PX, f"marker {off:.1f} px from the pointer at ({x:.0f}, {y:.0f}): {light}"
            elif from_centre > rim + RIM_BAND_PX:
                outside += 1
                # On the rim, where the line from the centre to the pointer crosses it.
                rim_x, rim_y = cx + (x - cx) * rim / from_centre, cy + (y - cy) * rim / from_centre
                off = math.hypot(mx - rim_x, my - rim_y)
                assert off <= RIM_BAND_PX + 1, f"marker {off:.1f} px off the rim at ({x:.0f}, {y:.0f}): {light}"
    finally:
        page.mouse.up()
    assert inside >= 5 and outside >= 5, (inside, outside)

    # Let go inside the outline: the light stays there (no glide), lit from the lower right, in front.
    _frames(page)
    final = viewer.state()
    assert 270 < final["tilt"] < 360 and 0 < final["slant"] < 90, final
    page.wait_for_function("(t) => Math.abs(Number(new URLSearchParams(location.search).get('tilt')) - t) < 0.2",
                           arg=final["tilt"], timeout=TIMEOUT_MS)


def _sweep_light(page, camera_info: dict) -> list[float]:
    """Alt-drags the light across the whole canvas and back; returns the slants seen."""
    left, top = camera_info["left"], camera_info["top"]
    width, height = camera_info["width"], camera_info["height"]
    points = _path([(left + width / 2, top + height / 2), (left + width - 4, top + height / 2),
                    (left + 4, top + height / 2), (left + width / 2, top + 4)], step_px=40)
    slants = []
    page.keyboard.down("Alt")
    page.mouse.move(*points[0])
    page.mouse.down()
    try:
        for x, y in points:
            page.mouse.move(x, y)
            _frames(page)
            slants.append(_light(page)["slant"])
    finally:
        page.mouse.up()
        page.keyboard.up("Alt")
    return slants


def test_the_light_stays_in_front_unless_back_lighting_is_on(viewer):
    viewer.open("dome", **STILL)
    page = viewer.page
    distance = _light(page)["cameraDistanceMm"]
    # Seen from the side, half of the light's visible hemisphere is behind the fabric.
    viewer.set_state(camera={"azimuth": 80, "elevation": 0, "distance": distance})
    badge = page.locator(".backlight-badge")
    assert not badge.is_visible()

    slants = _sweep_light(page, _light(page))
    assert max(slants) < 90, slants
    assert max(slants) >= 88.9, f"the sweep never reached the clamp: {slants}"

    # Back-lighting, turned on in the form: the page says so, the URL keeps it, the light goes behind.
    page.locator('input[name="backLight"]').check()
    assert badge.is_visible() and "back-lighting" in badge.inner_text().lower()
    page.wait_for_function("() => new URLSearchParams(location.search).get('back') === 'on'", timeout=TIMEOUT_MS)
    page.evaluate("() => window.scrollTo(0, 0)")
    slants = _sweep_light(page, _light(page))
    assert max(slants) > 100, slants

    # Off again: a light behind comes back to 89°.
    page.locator('input[name="backLight"]').uncheck()
    _frames(page)
    assert viewer.state()["slant"] <= 89 and not badge.is_visible()


def test_slant_and_tilt_fields_clamp_and_say_so(viewer):
    viewer.open("rib", **STILL)
    page = viewer.page
    slant = page.locator('input[name="slant-value"]')
    slant.fill("125")
    note = page.locator('.field-note[data-note="slant"]')
    assert note.is_visible() and "89" in note.inner_text(), note.inner_text()
    assert slant.input_value() == "89"
    page.wait_for_function("() => window.selvedgeViewer.getState().slant === 89", timeout=TIMEOUT_MS)

    tilt = page.locator('input[name="tilt-value"]')
    tilt.fill("400")
    tilt_note = page.locator('.field-note[data-note="tilt"]')
    assert tilt_note.is_visible() and "40" in tilt_note.inner_text(), tilt_note.inner_text()
    assert tilt.input_value() == "40"
    page.wait_for_function("() => window.selvedgeViewer.getState().tilt === 40", timeout=TIMEOUT_MS)

    # A value in range clears the note.
    slant.fill("30")
    assert not note.is_visible()

    # An old link with a slant behind the fabric keeps its light, with back-lighting on and shown.
    viewer.open("rib", slant=120, **STILL)
    assert viewer.state()["slant"] == 120
    assert page.locator(".backlight-badge").is_visible()
    assert page.locator('input[name="backLight"]').is_checked()
    # …unless it says back=off: then the slant is kept in front, with a note.
    viewer.open("rib", slant=120, back="off", **STILL)
    assert viewer.state()["slant"] == 89
    assert "back" in page.locator(".view-notice").inner_text()


def test_hints_are_shown_once_and_dismissed_for_good_and_stats_only_on_request(viewer):
    viewer.open("rib", **STILL)
    page = viewer.page
    hints = page.locator(".view-hints")
    assert hints.count() == 1 and hints.is_visible()
    assert page.locator(".view-help").count() == 0, "a second, different list of gestures"
    # The canvas's label and the hints come from the same list.
    label = page.locator(".viewer canvas").get_attribute("aria-label")
    for gesture in page.eval_on_selector_all(".view-hints li strong", "items => items.map(i => i.textContent)"):
        assert gesture in label, (gesture, label)
    assert "middle-drag" in hints.inner_text().lower() and "sphere" in hints.inner_text().lower()
    # No frame-time badge without ?stats=1.
    assert page.locator(".frame-time").count() == 0

    hints.locator("button").click()
    assert not hints.is_visible() and page.locator(".view-hints-open").is_visible()
    assert page.evaluate("() => localStorage.getItem('selvedge.viewHints.dismissed')") == "1"

    # Remembered: the next page starts with the hints hidden, and "?" shows them again.
    viewer.open("rib", stats=1, **STILL)
    assert not page.locator(".view-hints").is_visible()
    page.locator(".view-hints-open").click()
    assert page.locator(".view-hints").is_visible()
    # ?stats=1: the frame-time readout, and the parameter survives the view writing the URL.
    assert page.locator(".frame-time").count() == 1
    page.evaluate("() => window.selvedgeViewer.setState({ tilt: 30 })")
    page.wait_for_function("() => new URLSearchParams(location.search).get('tilt') === '30'", timeout=TIMEOUT_MS)
    assert parse_qs(urlparse(page.url).query).get("stats") == ["1"]
