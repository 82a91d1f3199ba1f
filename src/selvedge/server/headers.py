"""Security headers on every response, chosen per kind of route from one policy table.

:data:`POLICIES` is the table: for each kind of response (the web pages, the API's JSON, stored files,
capture reports, the API documentation) its Content-Security-Policy and the headers that go with it.
:class:`SecurityHeaders`, the outermost middleware, puts them on every response — errors, 404s, 304s,
CORS preflights and the server's own 500 included — from the request's path (and, under /files, the
response's media type). A route that knows better (the documentation page, whose inline script's hash
depends on the request) sets its own ``Content-Security-Policy``; the middleware never overwrites a
header a route set, and adds the rest.

What the pages need, from web/src and the built front end: module scripts and style sheets from the
server itself (no inline script; inline styles — the ``<style>`` elements of bench.html and
gltf-preview.html — are allowed), ``fetch`` of the API and of ``blob:`` URLs (three.js's GLTFLoader turns a glb's
embedded images into blob URLs and fetches them for ``createImageBitmap``), images from the server,
``data:`` (the favicon, ``data:,``) and ``blob:``, workers from the server or ``blob:`` (none today; a
worker's own policy is its script's response's, which is the pages' one), WebGL (which CSP does not
govern). Styles set through the CSSOM (``element.style.x = …``) are not inline styles for CSP.

To let another origin embed images later (a cross-origin viewer), change the ``file`` row alone: its
``frame-ancestors``, ``X-Frame-Options`` and a ``Cross-Origin-Resource-Policy`` live there.
"""

from __future__ import annotations

import base64
import hashlib
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace

from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

#: Headers every response carries, whatever its kind (a row may override one).
COMMON_HEADERS: dict[str, str] = {
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "strict-origin-when-cross-origin",
}


@dataclass(frozen=True)
class Policy:
    """One row of the table: a Content-Security-Policy (directive → sources) and the other headers."""

    csp: Mapping[str, tuple[str, ...]]
    headers: Mapping[str, str] = field(default_factory=dict)

    def with_sources(self, directive: str, *sources: str) -> Policy:
        """This policy with ``sources`` added to ``directive`` (hashes of inline elements, say)."""
        csp = dict(self.csp)
        csp[directive] = tuple(dict.fromkeys((*csp.get(directive, ()), *sources)))
        return replace(self, csp=csp)

    def with_inline(self, *documents: str) -> Policy:
        """This policy allowing, by hash, the inline ``<script>`` and ``<style>`` elements of ``documents``
        (not where it allows every inline one: a hash would turn ``'unsafe-inline'`` off)."""
        scripts, styles = inline_hashes(*documents)
        policy = self
        for directive, hashes in (("script-src", scripts), ("style-src", styles)):
            if hashes and _UNSAFE_INLINE not in policy.csp.get(directive, ()):
                policy = policy.with_sources(directive, *hashes)
        return policy

    def content_security_policy(self) -> str:
        return "; ".join(f"{name} {' '.join(sources)}".strip() for name, sources in self.csp.items())

    def all_headers(self) -> dict[str, str]:
        return {**COMMON_HEADERS, "Content-Security-Policy": self.content_security_policy(), **self.headers}


_SELF, _NONE, _UNSAFE_INLINE = "'self'", "'none'", "'unsafe-inline'"

# The front end (/, /samples/{id}, /compare, …, its assets, bench.html), or the small page served without a
# built front end. Inline elements are added by hash in create_app.
_PAGE = Policy(
    csp={
        "default-src": (_SELF,),
        "script-src": (_SELF,),
        # Inline styles are allowed: the pages' own are two <style> elements, but an inline style is no way
        # to run code, and tools that inject one (Playwright's screenshots of the canvas alone) must work.
        # Scripts are where a policy stops an injection: only the server's own files, no inline, no eval.
        "style-src": (_SELF, _UNSAFE_INLINE),
        "img-src": (_SELF, "data:", "blob:"),
        "connect-src": (_SELF, "blob:"),
        "worker-src": (_SELF, "blob:"),
        "font-src": (_SELF,),
        "object-src": (_NONE,),
        "base-uri": (_SELF,),
        "form-action": (_SELF,),
        "frame-ancestors": (_NONE,),
    },
    headers={"Cross-Origin-Opener-Policy": "same-origin"},
)

#: The table: every response is one of these kinds (see :func:`kind_of`).
POLICIES: dict[str, Policy] = {
    "page": _PAGE,
    # /gltf-preview.html?url=…: previews a .glb or .gltf from anywhere (a file hosted elsewhere, with CORS),
    # and a .gltf's buffers and textures may be data: URIs or files beside it.
    "preview": _PAGE.with_sources("connect-src", "*", "data:").with_sources("img-src", "*"),
    # JSON under /api and /openapi.json: nothing to run or load, never framed.
    "api": Policy(csp={"default-src": (_NONE,), "frame-ancestors": (_NONE,), "sandbox": ()}),
    # /files: maps, previews, photographs and records by digest. An image opened on its own needs nothing.
    "file": Policy(csp={"default-src": (_NONE,), "frame-ancestors": (_NONE,), "sandbox": ()}),
    # /files that are HTML (capture reports): shown, never scripted; their CSS is inline, their pictures data:.
    "report": Policy(csp={
        "default-src": (_NONE,),
        "img-src": ("data:",),
        "style-src": (_UNSAFE_INLINE,),
        "frame-ancestors": (_NONE,),
        "sandbox": (),
    }),
    # /docs (Swagger UI, its script, stylesheet and favicon served from here under /docs/swagger-ui): the
    # page's inline script is added by hash per request (see selvedge.server.openapi.install_docs); it
    # fetches /openapi.json and tries calls. Nothing is loaded from elsewhere.
    "docs": Policy(csp={
        "default-src": (_NONE,),
        "script-src": (_SELF,),
        "style-src": (_SELF,),
        "img-src": (_SELF, "data:"),
        "connect-src": (_SELF,),
        "base-uri": (_NONE,),
        "form-action": (_SELF,),
        "frame-ancestors": (_NONE,),
    }),
}

API_PREFIXES = ("/api/", "/openapi.json")
FILES_PREFIX = "/files/"
DOCS_PREFIX = "/docs"
PREVIEW_PAGE = "/gltf-preview.html"


def kind_of(path: str, content_type: str | None = None) -> str:
    """The row of :data:`POLICIES` for a response to ``path`` (without the root path) of ``content_type``."""
    if path == "/api" or path.startswith(API_PREFIXES):
        return "api"
    if path.startswith(FILES_PREFIX) or path == FILES_PREFIX.rstrip("/"):
        media = (content_type or "").split(";", 1)[0].strip().lower()
        return "report" if media in ("text/html", "application/xhtml+xml", "image/svg+xml") else "file"
    if path == DOCS_PREFIX or path.startswith(DOCS_PREFIX + "/"):
        return "docs"
    return "preview" if path == PREVIEW_PAGE else "page"


_INLINE_SCRIPT = re.compile(r"<script\b(?![^>]*\bsrc\s*=)[^>]*>(.*?)</script\s*>", re.IGNORECASE | re.DOTALL)
_INLINE_STYLE = re.compile(r"<style\b[^>]*>(.*?)</style\s*>", re.IGNORECASE | re.DOTALL)


def csp_hash(text: str) -> str:
    """The CSP source that allows an inline element whose content is exactly ``text``."""
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode("utf-8")).digest()).decode("ascii") + "'"


def inline_hashes(*documents: str) -> tuple[list[str], list[str]]:
    """CSP hash sources of the inline scripts and of the inline styles in these HTML documents."""
    scripts = [csp_hash(m.group(1)) for doc in documents for m in _INLINE_SCRIPT.finditer(doc) if m.group(1).strip()]
    styles = [csp_hash(m.group(1)) for doc in documents for m in _INLINE_STYLE.finditer(doc)]
    return list(dict.fromkeys(scripts)), list(dict.fromkeys(styles))


class SecurityHeaders:
    """ASGI middleware: each response gets its kind's headers (see :data:`POLICIES`) unless it set them."""

    def __init__(self, app: ASGIApp, policies: Mapping[str, Policy] | None = None) -> None:
        self.app = app
        table = policies or POLICIES
        self._headers = {kind: list(policy.all_headers().items()) for kind, policy in table.items()}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        path = scope.get("path", "")
        root = scope.get("root_path", "")
        if root and path.startswith(root):
            path = path[len(root):] or "/"

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                for name, value in self._headers[kind_of(path, headers.get("content-type"))]:
                    if name not in headers:
                        headers[name] = value
            await send(message)

        await self.app(scope, receive, send_with_headers)


def policy_table(pages: Iterable[str] = ()) -> dict[str, Policy]:
    """:data:`POLICIES` with the inline elements of the HTML ``pages`` the app serves allowed by hash."""
    table = dict(POLICIES)
    pages = list(pages)
    if pages:
        for kind in ("page", "preview"):
            table[kind] = table[kind].with_inline(*pages)
    return table
