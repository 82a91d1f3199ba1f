"""The built front end in real headless Chromium, against a real server over a small real catalogue.

Playwright's sync API drives Debian's Chromium (``/usr/bin/chromium``, which ``make install`` installs;
Playwright's own browser downloads are never used). WebGL2 is rendered in software (SwiftShader), so the
tests use a small viewport and few page loads. Every fixture here is session-scoped per pytest-xdist
worker: each worker builds its own catalogue, starts its own server and its own browser.

Frame, as everywhere in Selvedge: x right, y up, z toward the viewer; the default camera looks down −z at
the flat swatch, so on the swatch's screenshot world x is the image's right and world y its top.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlencode

import cv2
import httpx
import numpy as np
import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError
from playwright.sync_api import sync_playwright

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.catalogue import tokens
from selvedge.catalogue.fields import FIELDS, FieldRegistry
from selvedge.catalogue.ingest import ingest_capture
from selvedge.catalogue.store import open_catalogue
from selvedge.server.settings import BUILT_FRONT_END
from selvedge.synth import default_lights, synthesize

from ..conftest import dome_normals, render_lambert, write_toml_capture
from ..server.conftest import start_server, stop_server

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--no-first-run",
]
#: The viewport of most tests: small, because every pixel is shaded on the CPU.
VIEWPORT = {"width": 480, "height": 360}
#: Software GL on a busy 2-core machine: loading and drawing can take seconds.
TIMEOUT_MS = 60_000
#: Until body[data-viewer] has any value at all (the page script has started the viewer).
START_MS = 15_000

#: The dome covers the 200 × 200 mm flat swatch exactly once (a sample without a repeat tile is tiled
#: at its physical size).
DOME_PX = 128
SWATCH_MM = 200.0

#: (key, kind, size, pixel size in mm, colours, metadata) of the synthetic samples; the dome is written
#: separately. The pixels are coarse on purpose: a rib 32 px wide is 12.8 mm, several screen pixels in a
#: 480 × 360 view of a 200 mm swatch, so its relief is resolved on screen rather than filtered away.
SYNTH_SAMPLES = (
    ("rib", "rib", (192, 192), 0.4, ["c9c2b4"], {
        "name": "Oat rib", "construction": "knit", "structure": "rib", "fibre": "wool 100%",
        "weight_gsm": 240, "supplier": "Sole", "tags": "knitwear,winter"}),
    ("twill", "twill", (192, 192), 0.25, ["3b5b8c", "d9d2c3"], {
        "name": "Indigo twill", "construction": "woven", "structure": "twill", "fibre": "cotton 100%",
        "weight_gsm": 300, "supplier": "Denim Works", "tags": "denim,winter"}),
)
DOME_METADATA = {"name": "Test dome", "description": "One smooth spherical cap filling the swatch."}

#: The view every test starts from unless it says otherwise: nothing moves on its own.
STILL = {"spin": "none", "inertia": "off", "flex": "none"}

# Records every value body[data-viewer] takes, from the first script on. Changes made in one task reach
# the observer together, so the values in between come from each record's oldValue.
_STATE_RECORDER = """
window.__viewerStates = [];
new MutationObserver((records) => {
    const states = window.__viewerStates;
    const add = (state) => { if (state && states[states.length - 1] !== state) states.push(state); };
    for (const record of records) if (record.target === document.body) add(record.oldValue);
    add(document.body && document.body.dataset.viewer);
}).observe(document, {attributes: true, attributeOldValue: true, attributeFilter: ['data-viewer'], subtree: true});
"""


# Applied while a screenshot of the canvas is taken.
_ONLY_THE_CANVAS = (".viewer *:not(canvas) { visibility: hidden !important; }"
                    " .viewer canvas { visibility: visible !important; }")


@dataclass
class Site:
    url: str
    client: httpx.Client
    ids: dict[str, str]  # sample key -> id
    samples: dict[str, dict[str, Any]]  # sample key -> GET /api/samples/{id} data
    token: str = ""  # a write token (Authorization: Bearer)


def _write_dome(folder: Path) -> Path:
    """A 128² Lambertian dome under 8 lights, 1.5625 mm pixels: 200 × 200 mm, as a capture.toml folder."""
    normals, _ = dome_normals(DOME_PX)
    rng = np.random.default_rng(7)
    albedo = np.clip(np.array([0.6, 0.56, 0.5]) + 0.01 * rng.standard_normal((DOME_PX, DOME_PX, 3)), 0, 1)
    tilts = np.arange(8) * 45.0 + 10.0
    slants = np.full(8, 45.0)
    images = render_lambert(normals, albedo.astype(np.float32), direction_from_tilt_slant(tilts, slants))
    write_toml_capture(folder, images, tilts, slants)
    toml = folder / "capture.toml"
    text = toml.read_text(encoding="utf-8")
    assert "pixel_size_mm = 0.1\n" in text
    toml.write_text(text.replace("pixel_size_mm = 0.1\n", f"pixel_size_mm = {SWATCH_MM / DOME_PX!r}\n"),
                    encoding="utf-8")
    return folder


def _build_catalogue(base: Path) -> tuple[Path, dict[str, str]]:
    root = base / "catalogue"
    catalogue = open_catalogue(root)
    ids = {}
    try:
        dome = _write_dome(base / "captures" / "dome")
        ids["dome"] = ingest_capture(catalogue, dome, metadata=DOME_METADATA).sample_id
        for k, (key, kind, size, pixel_size_mm, colours, metadata) in enumerate(SYNTH_SAMPLES):
            folder = synthesize(base / "captures" / key, kind=kind, size=size, pixel_size_mm=pixel_size_mm,
                                colours=colours, seed=k, lights=default_lights(8, slant=45.0, tilt_offset=5.0 * k))
            ids[key] = ingest_capture(catalogue, folder, metadata=metadata).sample_id
    finally:
        catalogue.close()
    return root, ids


def write_token(root: Path, name: str, *, fields: FieldRegistry = FIELDS) -> str:
    """A new write token for the catalogue at ``root`` (opened with ``fields``, its registry)."""
    catalogue = open_catalogue(root, fields=fields)
    try:
        with catalogue.session() as session:
            return tokens.create_token(session, name=name)
    finally:
        catalogue.close()


def _require_browser_setup() -> None:
    if not (BUILT_FRONT_END / "index.html").is_file():
        pytest.skip(f"the front end is not built ({BUILT_FRONT_END}/index.html missing): run `make install`")
    if not CHROMIUM.is_file():
        pytest.skip(f"{CHROMIUM} is missing: run `make install` (installs Debian's chromium)")


@pytest.fixture(scope="session")
def site(tmp_path_factory) -> Iterator[Site]:
    """A server on loopback over a catalogue of the dome, a rib and a twill, serving the built front end."""
    _require_browser_setup()
    base = tmp_path_factory.mktemp("browser")
    root, ids = _build_catalogue(base)
    token = write_token(root, "browser tests")
    log = base / "server.log"
    process, url = start_server(root, log)
    client = httpx.Client(base_url=url, timeout=30.0)
    try:
        samples = {}
        for key, sample_id in ids.items():
            response = client.get(f"/api/samples/{sample_id}")
            assert response.status_code == 200, response.text
            samples[key] = response.json()["data"]
        # The dome must tile once over the swatch: 200 mm square, and no repeat tile.
        dome = samples["dome"]
        assert dome["physical"]["width_mm"] == pytest.approx(SWATCH_MM)
        assert dome["physical"]["height_mm"] == pytest.approx(SWATCH_MM)
        assert dome["repeat"] is None and not any(role.startswith("tile/") for role in dome["files"]), dome
        yield Site(url=url, client=client, ids=ids, samples=samples, token=token)
    finally:
        client.close()
        stop_server(process, log)


@pytest.fixture(scope="session")
def browser():
    """Headless Debian Chromium with WebGL2 in software, one per worker."""
    _require_browser_setup()
    with sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield instance
        finally:
            instance.close()


@dataclass
class Console:
    """Console messages of type "error" and uncaught page errors of one page.

    A test that expects an error (a map that fails to load) calls :meth:`allow` with a pattern of the
    console messages it expects; uncaught page errors are never allowed.
    """

    errors: list[str] = field(default_factory=list)
    page_errors: list[str] = field(default_factory=list)
    allowed: list[re.Pattern] = field(default_factory=list)

    def allow(self, pattern: str) -> None:
        self.allowed.append(re.compile(pattern, re.IGNORECASE))

    def unexpected(self) -> list[str]:
        console = [text for text in self.errors if not any(p.search(text) for p in self.allowed)]
        return [f"console.error: {text}" for text in console] + [f"page error: {text}" for text in self.page_errors]


@pytest.fixture
def console() -> Console:
    return Console()


@pytest.fixture
def page(browser, console):
    """A fresh page (own context) at 480 × 360; fails the test at teardown on console or page errors."""
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
    context.set_default_timeout(TIMEOUT_MS)
    page = context.new_page()
    page.add_init_script(_STATE_RECORDER)

    def on_console(message) -> None:
        if message.type == "error":
            location = message.location or {}
            where = f" ({location.get('url', '')}:{location.get('lineNumber', '')})" if location.get("url") else ""
            console.errors.append(f"{message.text}{where}")

    page.on("console", on_console)
    page.on("pageerror", lambda error: console.page_errors.append(str(error)))
    page.on("crash", lambda _page: console.page_errors.append("the page crashed"))
    try:
        yield page
    finally:
        context.close()
    unexpected = console.unexpected()
    if unexpected:
        pytest.fail("errors in the page:\n" + "\n".join(unexpected), pytrace=False)


def query(**params: Any) -> str:
    """A viewer query string: tuples and lists become comma-separated values."""
    def text(value: Any) -> str:
        if isinstance(value, (tuple, list)):
            return ",".join(text(v) for v in value)
        return f"{value:g}" if isinstance(value, float) else str(value)

    return urlencode({key: text(value) for key, value in params.items()}, safe=",")


class Viewer:
    """One page showing the viewer: open a sample, change the view, take pictures of the canvas."""

    def __init__(self, page, site: Site) -> None:
        self.page = page
        self.site = site

    def url(self, sample: str, **params: Any) -> str:
        sample_id = self.site.ids.get(sample, sample)
        search = query(**params)
        return f"{self.site.url}/samples/{sample_id}" + (f"?{search}" if search else "")

    def open(self, sample: str, **params: Any) -> Viewer:
        """Load the sample page (``sample`` a key of the test catalogue or an id) and wait until it is ready."""
        self.page.goto(self.url(sample, **params))
        self.wait_ready()
        return self

    def wait_for_state(self, *states: str) -> str:
        """Wait until body[data-viewer] is one of ``states``; returns it."""
        try:  # fail fast on a page that never starts the viewer at all
            self.page.wait_for_function("() => document.body && document.body.dataset.viewer", timeout=START_MS)
        except PlaywrightTimeoutError:
            raise AssertionError(f"the page never started the viewer: body[data-viewer] still unset after "
                                 f"{START_MS / 1000:g} s at {self.page.url}") from None
        self.page.wait_for_function(
            "(states) => document.body && states.includes(document.body.dataset.viewer)", arg=list(states),
            timeout=TIMEOUT_MS)
        return self.page.evaluate("() => document.body.dataset.viewer")

    def wait_ready(self) -> None:
        state = self.wait_for_state("ready", "error")
        if state != "ready":
            alert = self.page.locator('[role="alert"]')
            message = alert.first.inner_text() if alert.count() else "(no alert)"
            raise AssertionError(f"the viewer reported an error: {message}")
        self.rendered()

    def rendered(self) -> None:
        """Two frames drawn since now: the view as last set is on the canvas."""
        self.page.evaluate("async () => { await window.selvedgeViewer.whenRendered();"
                           " await window.selvedgeViewer.whenRendered(); }")

    def states(self) -> list[str]:
        """Every value body[data-viewer] took since the page loaded, in order."""
        return self.page.evaluate("() => window.__viewerStates")

    def state(self) -> dict[str, Any]:
        return self.page.evaluate("() => JSON.parse(JSON.stringify(window.selvedgeViewer.getState()))")

    def set_state(self, **partial: Any) -> None:
        self.page.evaluate("(partial) => window.selvedgeViewer.setState(partial)", partial)
        self.wait_ready()

    def screenshot(self) -> np.ndarray:
        """The canvas as drawn, (H, W, 3) uint8 RGB: what lies over it (the frame-time readout, a spinner,
        a message) is hidden for the picture, so that only the 3D view is compared."""
        png = self.page.locator(".viewer canvas").screenshot(scale="css", style=_ONLY_THE_CANVAS)
        image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
        assert image is not None, "the canvas screenshot did not decode"
        return np.ascontiguousarray(image[..., ::-1])

    def model_mask(self, erode_px: int = 2) -> np.ndarray:
        """Pixels the model covers: they change between a brightly lit and an unlit picture, the background
        does not. Shading, intensity and ambient are put back afterwards."""
        saved = self.state()
        self.set_state(shading="classic", intensity=2.0, ambient=1.0)
        bright = luminance(self.screenshot())
        self.set_state(intensity=0.0, ambient=0.0)
        dark = luminance(self.screenshot())
        self.set_state(shading=saved["shading"], intensity=saved["intensity"], ambient=saved["ambient"])
        mask = (bright - dark) > 20.0
        if erode_px:  # leave out the anti-aliased silhouette
            kernel = np.ones((2 * erode_px + 1, 2 * erode_px + 1), np.uint8)
            mask = cv2.erode(mask.astype(np.uint8), kernel).astype(bool)
        return mask


@pytest.fixture
def viewer(page, site) -> Viewer:
    return Viewer(page, site)


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Rec. 709 luma of 8-bit (sRGB-encoded) pixels, float."""
    return rgb[..., :3].astype(np.float64) @ np.array([0.2126, 0.7152, 0.0722])


def bounding_box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """(top, bottom, left, right) of the True pixels, inclusive."""
    rows, cols = np.nonzero(mask)
    assert rows.size, "the model covers no pixel"
    return int(rows.min()), int(rows.max()), int(cols.min()), int(cols.max())


def halves(mask: np.ndarray, margin: float = 0.1) -> dict[str, np.ndarray]:
    """The ``mask``'s left, right, top and bottom parts, leaving out a central band of ``margin`` of its
    bounding box's size on either side of the centre."""
    top, bottom, left, right = bounding_box(mask)
    rows, cols = np.mgrid[0:mask.shape[0], 0:mask.shape[1]]
    cx, cy = (left + right) / 2, (top + bottom) / 2
    mx, my = margin * (right - left + 1), margin * (bottom - top + 1)
    return {
        "left": mask & (cols < cx - mx),
        "right": mask & (cols > cx + mx),
        "top": mask & (rows < cy - my),  # image rows grow downwards: the top is world +y
        "bottom": mask & (rows > cy + my),
    }
