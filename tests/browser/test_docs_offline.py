"""The API docs (/docs) work with no internet (issue 12): Swagger UI's script, stylesheet and favicon are
the package's own (npm swagger-ui-dist, copied in by the front end's build), so the page renders the
operations from /openapi.json, with no console error (the page fixture fails on any), no Content-Security-
Policy violation, and no request to any host but the server's (any other is recorded and refused)."""

from __future__ import annotations

import pytest

from .conftest import TIMEOUT_MS

_VIOLATIONS = """
window.__cspViolations = [];
document.addEventListener('securitypolicyviolation', (e) => {
    window.__cspViolations.push({directive: e.effectiveDirective, blocked: e.blockedURI, sample: e.sample});
});
"""


@pytest.fixture
def docs(page, site):
    """The page fixture at /docs, every request not to the server refused and listed in ``page.elsewhere``."""
    page.elsewhere = []

    def only_the_server(route) -> None:
        url = route.request.url
        if url == site.url or url.startswith(site.url + "/"):
            route.continue_()
        else:
            page.elsewhere.append(url)
            route.abort()

    page.context.route("**/*", only_the_server)
    page.add_init_script(_VIOLATIONS)
    page.requested = []
    page.on("request", lambda request: page.requested.append(request.url))
    response = page.goto(f"{site.url}/docs")
    assert response is not None and response.ok
    page.policy = response.headers["content-security-policy"]
    page.locator(".swagger-ui .opblock").first.wait_for(timeout=TIMEOUT_MS)
    return page


def operation(page, path: str, method: str = "get"):
    """The operation block of ``method`` ``path`` in Swagger UI's list."""
    return page.locator(f".opblock-{method}").filter(
        has=page.locator(f'.opblock-summary-path[data-path="{path}"]')).first


def test_docs_render_swagger_ui_from_the_server_alone(docs, site):
    summary = operation(docs, "/api/samples").locator(".opblock-summary")
    summary.wait_for(timeout=TIMEOUT_MS)
    assert summary.locator(".opblock-summary-method").inner_text() == "GET"
    assert docs.locator(".opblock").count() > 10  # the whole API, not just one route
    # Swagger UI's own stylesheet applied (the method badge is styled), from the server.
    assert docs.evaluate("() => getComputedStyle(document.querySelector('.opblock-summary-method')).color") \
        == "rgb(255, 255, 255)"
    # The docs text names a token command that works as written.
    assert "selvedge token create --name me" in docs.locator(".swagger-ui .info").inner_text()
    assert "not built" not in docs.content()

    assert docs.evaluate("() => window.__cspViolations") == []
    assert docs.elsewhere == []
    assert all(url.startswith(site.url + "/") for url in docs.requested), docs.requested
    assert f"{site.url}/docs/swagger-ui/swagger-ui-bundle.js" in docs.requested
    assert f"{site.url}/docs/swagger-ui/swagger-ui.css" in docs.requested
    assert f"{site.url}/openapi.json" in docs.requested
    for directive in ("script-src", "style-src"):
        sources = next(d for d in docs.policy.split("; ") if d.startswith(directive + " ")).split()[1:]
        assert sources[0] == "'self'" and not any(s.startswith("http") or s == "'unsafe-inline'" for s in sources)


def test_docs_try_it_out_calls_the_server(docs, site):
    """"Try it out" on GET /api/samples: the call goes to the server (connect-src 'self') and its 200 shows."""
    block = operation(docs, "/api/samples")
    block.locator(".opblock-summary").click()
    block.locator(".try-out__btn").click()
    block.locator(".execute").click()
    status = block.locator(".live-responses-table tbody .response-col_status").first
    status.wait_for(timeout=TIMEOUT_MS)
    assert status.inner_text().strip() == "200"
    assert any(url.startswith(f"{site.url}/api/samples") for url in docs.requested)
    assert docs.evaluate("() => window.__cspViolations") == []
    assert docs.elsewhere == []
