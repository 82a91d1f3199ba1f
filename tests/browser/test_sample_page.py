"""The sample page: what it shows, the view kept in the URL, and what it says when something fails."""

from __future__ import annotations

import json
import math
import re
from urllib.parse import parse_qs, urlparse

import cv2
import numpy as np

from .conftest import STILL, TIMEOUT_MS, luminance


def test_sample_page_shows_the_sample_and_draws_it(viewer, site):
    sample = site.samples["twill"]
    viewer.open("twill", stats=1, **STILL)  # the frame-time readout is shown only with ?stats=1
    page = viewer.page

    # Loading, a first frame from small map levels, then the full-resolution maps; never an error.
    states = viewer.states()
    assert states[-1] == "ready" and "error" not in states, states
    assert "preview" in states and states.index("preview") < states.index("ready"), states
    assert states[0] in ("loading", "preview"), states
    marks = page.evaluate("""() => ['selvedge:first-frame', 'selvedge:full-resolution'].map(
        (name) => performance.getEntriesByName(name, 'mark').map((mark) => mark.startTime))""")
    assert len(marks[0]) == 1 and len(marks[1]) == 1, marks
    assert 0 < marks[0][0] <= marks[1][0], marks

    # Name and key facts.
    assert sample["name"] in page.locator("h1").inner_text()
    facts = page.locator("dl.sample-facts")
    assert facts.is_visible()
    assert facts.locator("dt").count() >= 3 and facts.locator("dd").count() >= 3
    text = facts.inner_text().lower()
    assert sample["structure"].lower() in text, text  # "twill"
    assert sample["fibres"][0]["fibre"].lower() in text or str(sample["weight_gsm"]) in text, text

    # A real picture: not one flat colour.
    canvas = page.locator(".viewer canvas")
    assert canvas.is_visible()
    image = viewer.screenshot()
    assert image.shape[0] >= 100 and image.shape[1] >= 100, image.shape
    luma = luminance(image)
    assert luma.std() > 8.0, f"canvas nearly uniform: luminance std {luma.std():.2f}"
    colours, counts = np.unique(image.reshape(-1, 3), axis=0, return_counts=True)
    assert len(colours) > 100 and counts.max() < 0.9 * counts.sum(), (len(colours), counts.max() / counts.sum())

    # Frame time, on screen and through the API, while something moves (an idle view draws nothing).
    page.evaluate("() => window.selvedgeViewer.setState({ spin: 'model' })")
    page.wait_for_function("() => /\\d+(\\.\\d+)? ms\\/frame/.test(document.querySelector('.frame-time').value)",
                           timeout=15000)
    stats = page.evaluate("() => window.selvedgeViewer.stats()")
    assert stats["frames"] >= 3 and math.isfinite(stats["meanFrameMs"]) and 0 < stats["meanFrameMs"] < 5000, stats
    page.evaluate("() => window.selvedgeViewer.setState({ spin: 'none' })")
    page.wait_for_function("() => document.querySelector('.frame-time').value.startsWith('idle')", timeout=15000)


def _same(a, b, path="state"):
    """a and b are equal, numbers within a small tolerance (the URL may round them)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{path}: {a} != {b}"
        for key in a:
            _same(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: {a} != {b}"
        if path.endswith("rotation") and np.dot(a, b) < 0:  # q and −q are the same rotation
            b = [-v for v in b]
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{path}[{k}]")
    elif isinstance(a, (int, float)) and not isinstance(a, bool):
        assert abs(a - b) <= 0.02 + 1e-3 * abs(a), f"{path}: {a} != {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def _rotation_close(rotation, expected, tolerance=5e-3):
    q = np.asarray(rotation, float)
    q /= np.linalg.norm(q)
    return abs(abs(float(np.dot(q, np.asarray(expected, float)))) - 1.0) < tolerance


def test_view_state_lives_in_the_url(viewer):
    rotation = (0.0, math.sin(math.radians(15)), 0.0, math.cos(math.radians(15)))  # 30° about +y
    viewer.open("rib", model="drape", shading="cloth", light="point", tilt=30, slant=50, intensity=1.5,
                ambient=0.2, color="ffeedd", power=40, cam=(20, 15, 450), rot=[round(v, 6) for v in rotation],
                **STILL)
    page = viewer.page
    state = viewer.state()
    assert state["model"] == "drape" and state["shading"] == "cloth" and state["light"] == "point", state
    assert state["tilt"] == 30 and state["slant"] == 50, state
    assert state["intensity"] == 1.5 and state["ambient"] == 0.2 and state["power"] == 40, state
    assert state["color"].lower().lstrip("#") == "ffeedd", state
    camera = state["camera"]
    assert (camera["azimuth"], camera["elevation"], camera["distance"]) == (20, 15, 450), state
    assert _rotation_close(state["rotation"], rotation), state
    assert state["spin"] == "none" and state["flex"] == "none" and state["inertia"] in (False, "off"), state

    # setState writes the URL (replaceState: no new history entry)…
    history = page.evaluate("() => history.length")
    page.evaluate("() => window.selvedgeViewer.setState({tilt: 45})")
    page.wait_for_function("() => Number(new URLSearchParams(location.search).get('tilt')) === 45",
                           timeout=TIMEOUT_MS)
    assert page.evaluate("() => history.length") == history
    search = parse_qs(urlparse(page.url).query)
    assert search["model"] == ["drape"] and search["shading"] == ["cloth"], search
    viewer.rendered()
    changed = viewer.state()
    assert changed["tilt"] == 45
    _same({**state, "tilt": 45}, changed)

    # …and the URL brings the same view back.
    page.reload()
    viewer.wait_ready()
    _same(changed, viewer.state())


def _assert_error_shown(viewer, *words: str) -> str:
    """The viewer is in its error state, with a visible alert saying so, and no blank canvas shown."""
    page = viewer.page
    assert viewer.wait_for_state("error", "ready") == "error", "the viewer did not report the error"
    alert = page.locator('[role="alert"].viewer-message')
    assert alert.count() == 1 and alert.is_visible(), "no visible [role=alert].viewer-message"
    message = alert.inner_text().strip()
    assert len(message) >= 10, message
    assert re.search("|".join(words), message, re.IGNORECASE), f"{message!r} does not say what went wrong"
    # No canvas left blank: a canvas still shown is covered by the message (or shows a picture).
    box = alert.bounding_box()
    canvases = page.locator("canvas")
    for k in range(canvases.count()):
        canvas = canvases.nth(k)
        if not canvas.is_visible():
            continue
        area = canvas.bounding_box()
        overlaps = (box["x"] < area["x"] + area["width"] and area["x"] < box["x"] + box["width"]
                    and box["y"] < area["y"] + area["height"] and area["y"] < box["y"] + box["height"])
        if not overlaps:
            luma = luminance(viewer.screenshot() if k == 0 else _decode(canvas.screenshot()))
            assert luma.std() > 2.0, "a blank canvas is shown beside the error message"
    return message


def _decode(png: bytes) -> np.ndarray:
    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]


# In the three tests below the failure is the point: Chromium logs the 404s ("Failed to load resource")
# and the viewer may report the error on the console too, so console errors are allowed; uncaught page
# errors are still not.

def test_unknown_sample_says_so(viewer, console):
    console.allow(".")
    viewer.page.goto(viewer.url("00000000-0000-4000-8000-000000000000", **STILL))
    _assert_error_shown(viewer, "not found", "no sample", "unknown", "does not exist", "404")


def test_missing_webgl_says_so(viewer, console):
    console.allow(".")
    viewer.page.add_init_script("""
        for (const type of [HTMLCanvasElement, typeof OffscreenCanvas === 'undefined' ? null : OffscreenCanvas]) {
            if (!type) continue;
            const getContext = type.prototype.getContext;
            type.prototype.getContext = function (kind, ...rest) {
                return /webgl/i.test(String(kind)) ? null : getContext.call(this, kind, ...rest);
            };
        }
    """)
    viewer.page.goto(viewer.url("twill", **STILL))
    _assert_error_shown(viewer, "webgl", "3d", "graphics")


def test_failing_normal_map_says_so(viewer, site, console):
    console.allow(".")
    sample = site.samples["twill"]
    normal_paths = {urlparse(link["url"]).path for role, link in sample["files"].items()
                    if role.startswith(("web/normal", "tile/normal"))}
    assert normal_paths
    refused = []

    def route(route):
        if urlparse(route.request.url).path in normal_paths:
            refused.append(route.request.url)
            route.fulfill(status=404, content_type="application/json", body=json.dumps({"error": {
                "status": 404, "code": "not_found", "message": "No such file.", "detail": None}}))
        else:
            route.continue_()

    viewer.page.route("**/files/**", route)
    viewer.page.goto(viewer.url("twill", **STILL))
    _assert_error_shown(viewer, "normal", "map", "load", "texture", "image", "file")
    assert refused, "the viewer never asked for a normal map"


def test_download_links_fetch_the_exports(viewer, site):
    viewer.open("rib", **STILL)
    page = viewer.page
    panel = page.locator(".sample-downloads")
    page.wait_for_selector('.sample-downloads[data-downloads="panel"], .sample-downloads[data-downloads="fallback"]')
    listing = site.client.get(f"/api/samples/{site.ids['rib']}/downloads")
    if listing.status_code == 404:  # a server without GET /downloads: the three whole-sample exports
        assert panel.get_attribute("data-downloads") == "fallback"
        links = page.locator(".sample-downloads a")
        assert links.count() == 3
        expected = [(fmt, f"/api/samples/{site.ids['rib']}/export/{fmt}") for fmt in ("zip", "glb", "u3ma")]
    else:  # every export GET /downloads lists, each link the API's URL
        assert listing.status_code == 200, listing.text
        assert panel.get_attribute("data-downloads") == "panel"
        links = page.locator(".sample-downloads [data-format] a")
        expected = [(export["format"], file["url"]) for export in listing.json()["data"]["exports"]
                    for file in export["files"]]
        assert links.count() == len(expected) >= 3
    formats = []
    for k, (fmt, url) in enumerate(expected):
        link = links.nth(k)
        assert link.get_attribute("href") == url
        assert link.get_attribute("download") is not None and link.is_visible()
        formats.append(fmt)
        # What a click downloads: the export itself.
        with page.expect_download() as download:
            link.click()
        path = download.value.path()
        head = open(path, "rb").read(4)
        assert head == (b"glTF" if fmt == "glb" else b"PK\x03\x04"), (fmt, head)
    assert {"zip", "glb"} <= set(formats) and {"u3m", "u3ma"} & set(formats), formats
