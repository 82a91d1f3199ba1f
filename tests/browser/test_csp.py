"""The pages work under the server's Content-Security-Policy: `/`, a sample page (its 3D viewer, WebGL2,
textures fetched and decoded from blobs), the compare page and the glTF preview (blob: images) load with
no console error (the page fixture fails on any) and no `securitypolicyviolation` event; the API docs'
inline script runs under the docs' own policy.

A violation in a worker would be reported in the worker, not the page: the front end starts none today
(and its policy lets blob: workers start); Chromium's console message for a refused worker would fail the
page fixture anyway.
"""

from __future__ import annotations

import re

import pytest

from .conftest import STILL, TIMEOUT_MS, query

# Every violation the page sees, from before its first script on.
_VIOLATIONS = """
window.__cspViolations = [];
document.addEventListener('securitypolicyviolation', (e) => {
    window.__cspViolations.push({directive: e.effectiveDirective, blocked: e.blockedURI, source: e.sourceFile,
                                 line: e.lineNumber, sample: e.sample, disposition: e.disposition});
});
"""


@pytest.fixture
def csp_page(page):
    """The page fixture, recording CSP violations (and failing on console errors, as it always does)."""
    page.add_init_script(_VIOLATIONS)
    return page


def violations(page) -> list[dict]:
    return page.evaluate("() => window.__cspViolations")


def open_checked(page, url: str, *, kind: str = "page"):
    """Go to ``url``; its answer carries the server's policy (script-src 'self' for the pages)."""
    response = page.goto(url)
    assert response is not None and response.ok, url
    policy = response.headers.get("content-security-policy", "")
    assert "frame-ancestors 'none'" in policy, policy
    if kind == "page":
        assert re.search(r"(^|; )script-src 'self'(;|$)", policy), policy
    return response


def test_catalogue_page_under_the_policy(csp_page, site):
    open_checked(csp_page, f"{site.url}/")
    csp_page.wait_for_function("() => document.body.dataset.catalogue === 'ready'", timeout=TIMEOUT_MS)
    assert csp_page.locator(".sample-card").count() == len(site.ids)
    # Thumbnails are images from /files, colour swatches are styled through the CSSOM.
    csp_page.wait_for_function("() => [...document.images].some((img) => img.complete && img.naturalWidth > 0)",
                               timeout=TIMEOUT_MS)
    assert violations(csp_page) == []


def test_sample_page_and_its_viewer_under_the_policy(csp_page, site, viewer):
    viewer.open("twill", **STILL)  # waits until the viewer has drawn its maps
    assert csp_page.evaluate("() => !!document.querySelector('.viewer canvas').getContext('webgl2')")
    assert violations(csp_page) == []
    assert "script-src 'self'" in csp_page.evaluate("() => fetch(location.href).then(r => r.headers.get('content-security-policy'))")


def test_compare_page_under_the_policy(csp_page, site):
    ids = [site.ids["rib"], site.ids["twill"]]
    csp_page.set_viewport_size({"width": 800, "height": 420})
    open_checked(csp_page, f"{site.url}/compare?{query(a=ids[0], b=ids[1], **STILL)}")
    csp_page.wait_for_function("() => document.body.dataset.compare === 'ready'", timeout=TIMEOUT_MS)
    csp_page.evaluate("async () => { await window.selvedgeCompare.whenRendered(); }")
    assert csp_page.evaluate("() => window.selvedgeCompare.viewers") == 2
    assert violations(csp_page) == []


def test_gltf_preview_with_blob_textures_under_the_policy(csp_page, site):
    glb = f"/api/samples/{site.ids['rib']}/export/glb"  # its maps are embedded: GLTFLoader makes blob: URLs
    open_checked(csp_page, f"{site.url}/gltf-preview.html?{query(url=glb)}", kind="preview")
    csp_page.wait_for_function("() => ['ready', 'error'].includes(document.body.dataset.preview)", timeout=TIMEOUT_MS)
    assert csp_page.evaluate("() => document.body.dataset.preview") == "ready"
    assert violations(csp_page) == []


def test_docs_inline_script_runs_under_the_docs_policy(csp_page, site, console):
    """Swagger UI (the package's own copy) starts from the page's inline script, which the docs' policy
    allows by hash, and nothing inline else."""
    open_checked(csp_page, f"{site.url}/docs", kind="docs")
    csp_page.locator(".swagger-ui .opblock").first.wait_for(timeout=TIMEOUT_MS)
    assert violations(csp_page) == []
    # An injected inline script is refused (and reported), which is the point of the policy.
    console.allow(r"inline script violates the following Content Security Policy")
    csp_page.evaluate("() => { const s = document.createElement('script'); s.textContent = 'window.__ran = 1';"
                      " document.body.append(s); }")
    csp_page.wait_for_function("() => window.__cspViolations.length > 0")
    assert csp_page.evaluate("() => window.__ran") is None
    assert violations(csp_page)[0]["directive"] == "script-src-elem"
