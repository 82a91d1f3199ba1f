"""The glTF export in three.js's own GLTFLoader (/gltf-preview.html): it loads, renders, and its relief is
lit from the right side — which only holds when the tangents, the texture coordinates' top-left origin and
the normal map's green agree.

The page is served by a real ``selvedge serve`` (over an empty catalogue); the .glb files by a second,
tiny HTTP server on loopback with CORS, as a file hosted elsewhere would be.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer

import cv2
import numpy as np
import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError

from selvedge.interchange.gltf import write_glb
from selvedge.interchange.material import Material
from selvedge.server.settings import BUILT_FRONT_END

from ..conftest import dome_normals
from ..server.conftest import start_server, stop_server
from .conftest import START_MS, TIMEOUT_MS, luminance, query

DOME_PX = 128
#: A warm light grey (luminance follows the light, not only the red channel), darker than the page's
#: background (#e8e6e1) however it is lit.
DOME_ALBEDO = (170, 150, 130)
BACKGROUND = np.array([0xE8, 0xE6, 0xE1])
_CANVAS_ONLY = "#app .preview-caption { visibility: hidden !important; }"


class _CorsHandler(SimpleHTTPRequestHandler):
    """Files of one folder, readable from any origin; quiet."""

    def end_headers(self) -> None:
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()

    def log_message(self, format, *args) -> None:  # noqa: A002 - the base class's name
        pass


@dataclass
class Preview:
    page_url: str  # the front end, from `selvedge serve`
    files_url: str  # the .glb files' server (another origin)


def cap_normals(size: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """tests/conftest.py's dome with a chosen sphere radius (px): (H, W, 3) normals, x right, y up, z out."""
    y, x = np.mgrid[0:size, 0:size].astype(np.float64)
    X, Y = x - (size - 1) / 2, (size - 1) / 2 - y  # y up: row 0 is the top
    z = np.sqrt(radius**2 - X**2 - Y**2)
    return np.dstack([X, Y, z]) / radius, (z - np.median(z)).astype(np.float32)


def dome_material() -> Material:
    """A spherical cap as a uint16 OpenGL normal map, 200 mm square, no repeat tile: on the exported 200 mm
    swatch it appears exactly once. Steeper than tests/conftest.py's dome (whose sides slope by 18° at
    most, too little to read through three.js's sheen and ambient on a few screen pixels): sides up to 30°,
    corners 45°, so no normal turns away from a 45° light."""
    normals, height = cap_normals(DOME_PX, radius=float(DOME_PX))
    assert np.allclose(cap_normals(48, 1.6 * 48)[0], dome_normals(48)[0], atol=1e-6)  # the same cap
    normal = np.rint((normals.astype(np.float64) + 1.0) / 2.0 * 65535.0).astype(np.uint16)
    albedo = np.empty((DOME_PX, DOME_PX, 3), np.uint8)
    albedo[...] = DOME_ALBEDO
    return Material(albedo=albedo, normal=normal, height=height, gloss=None, pixel_size_mm=200.0 / DOME_PX,
                    metadata={"name": "Test dome"}, sample_id="dome")


@pytest.fixture(scope="module")
def preview(tmp_path_factory) -> Iterator[Preview]:
    if not (BUILT_FRONT_END / "gltf-preview.html").is_file():
        pytest.fail(f"{BUILT_FRONT_END}/gltf-preview.html is missing: the front end is out of date; "
                    "run `make install` (or `cd web && npm run build`)", pytrace=False)
    base = tmp_path_factory.mktemp("gltf-preview")
    files = base / "files"
    write_glb(dome_material(), files / "dome.glb")
    server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(_CorsHandler, directory=str(files)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    log = base / "server.log"
    process, url = start_server(base / "catalogue", log)
    try:
        yield Preview(page_url=url, files_url=f"http://127.0.0.1:{server.server_address[1]}")
    finally:
        stop_server(process, log)
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


def open_preview(page, preview: Preview, **params) -> str:
    """Load /gltf-preview.html with ``params`` and wait until it says 'ready' or 'error'; returns which."""
    page.goto(f"{preview.page_url}/gltf-preview.html?{query(**params)}")
    try:
        page.wait_for_function("() => document.body && document.body.dataset.preview", timeout=START_MS)
    except PlaywrightTimeoutError:
        raise AssertionError("the preview page never started: body[data-preview] unset") from None
    page.wait_for_function("() => ['ready', 'error'].includes(document.body.dataset.preview)", timeout=TIMEOUT_MS)
    return page.evaluate("() => document.body.dataset.preview")


def screenshot(page) -> np.ndarray:
    png = page.locator("#app canvas").screenshot(scale="css", style=_CANVAS_ONLY)
    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert image is not None
    return np.ascontiguousarray(image[..., ::-1])


def swatch_mask(rgb: np.ndarray) -> np.ndarray:
    """Pixels that are not the page's background, without their anti-aliased edge."""
    mask = (np.abs(rgb.astype(int) - BACKGROUND).max(axis=2) > 24).astype(np.uint8)
    return cv2.erode(mask, np.ones((5, 5), np.uint8)).astype(bool)


def side_means(rgb: np.ndarray, mask: np.ndarray) -> dict[str, float]:
    """Mean luminance of the swatch's left, right, top and bottom parts (a central band left out)."""
    rows, cols = np.nonzero(mask)
    top, bottom, left, right = rows.min(), rows.max(), cols.min(), cols.max()
    r, c = np.mgrid[0:mask.shape[0], 0:mask.shape[1]]
    cx, cy = (left + right) / 2, (top + bottom) / 2
    mx, my = 0.1 * (right - left), 0.1 * (bottom - top)
    parts = {"left": c < cx - mx, "right": c > cx + mx, "top": r < cy - my, "bottom": r > cy + my}
    y = luminance(rgb)
    return {key: float(y[mask & part].mean()) for key, part in parts.items()}


def test_dome_glb_renders_lit_from_the_light_side(page, preview):
    glb = f"{preview.files_url}/dome.glb"
    assert open_preview(page, preview, url=glb) == "ready"  # default light: tilt 0, slant 45
    info = page.evaluate("() => window.gltfPreview.info")
    assert info["name"] == "Test dome" and info["generator"].startswith("Selvedge")
    assert info["sizeMm"] == pytest.approx([200.0, 200.0, 0.0], abs=1e-3)  # metres in the file
    caption = page.locator(".preview-caption").inner_text()
    assert "Test dome" in caption and "200 × 200 mm" in caption and "tilt 0°, slant 45°" in caption

    right_lit = screenshot(page)
    mask = swatch_mask(right_lit)
    h, w = mask.shape
    # Not blank: the swatch fills the middle of the view, square, and is shaded (not one flat colour).
    assert mask.mean() > 0.25, f"the swatch covers only {mask.mean():.0%} of the view"
    rows, cols = np.nonzero(mask)
    assert abs((rows.min() + rows.max()) / 2 - h / 2) < 0.05 * h and abs((cols.min() + cols.max()) / 2 - w / 2) < 0.05 * w
    assert (cols.max() - cols.min()) == pytest.approx(rows.max() - rows.min(), rel=0.05)
    assert luminance(right_lit)[mask].std() > 3.0
    # The dome's hue is the albedo's: red above green above blue.
    mean_rgb = right_lit[mask].mean(axis=0)
    assert mean_rgb[0] > mean_rgb[1] > mean_rgb[2]

    # Light from the right (tilt 0): the right half, facing it, is brighter; from the left (180) the reverse.
    sides = side_means(right_lit, mask)
    assert sides["right"] > sides["left"] + 8.0, sides

    # Light from the top (tilt 90) and the bottom (270), set on the open page: this is the axis along which
    # glTF's texture coordinates run the other way from the image's up, so it tests the v flip and the
    # bitangent's sign. The light stays fixed in the scene; the camera has not moved.
    page.evaluate("() => window.gltfPreview.setLight(90, 45)")
    top_lit = screenshot(page)
    sides = side_means(top_lit, swatch_mask(top_lit))
    assert sides["top"] > sides["bottom"] + 8.0, sides
    assert "tilt 90°" in page.locator(".preview-caption").inner_text()
    page.evaluate("() => window.gltfPreview.setLight(270, 45)")
    bottom_lit = screenshot(page)
    sides = side_means(bottom_lit, swatch_mask(bottom_lit))
    assert sides["bottom"] > sides["top"] + 8.0, sides

    assert open_preview(page, preview, url=glb, tilt=180) == "ready"  # the query's light
    left_lit = screenshot(page)
    sides = side_means(left_lit, swatch_mask(left_lit))
    assert sides["left"] > sides["right"] + 8.0, sides
    assert "tilt 180°" in page.locator(".preview-caption").inner_text()


def test_preview_reports_what_went_wrong(page, preview, console):
    assert open_preview(page, preview) == "error"
    alert = page.locator('[role="alert"]')
    assert alert.is_visible() and "?url=" in alert.inner_text()

    assert open_preview(page, preview, url=f"{preview.files_url}/dome.glb", slant=120) == "error"
    assert "slant=120" in alert.inner_text()

    console.allow(r"Failed to load resource.*404")
    assert open_preview(page, preview, url=f"{preview.files_url}/missing.glb") == "error"
    assert alert.is_visible() and "404" in alert.inner_text(), alert.inner_text()
