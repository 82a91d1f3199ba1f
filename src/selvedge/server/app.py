"""The FastAPI application: routers, error handlers, the catalogue opened once for the app's life."""

from __future__ import annotations

import contextlib
import functools
from collections.abc import AsyncIterator

from fastapi import FastAPI, Request
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import HTMLResponse
from starlette.types import ASGIApp

import selvedge
from selvedge.catalogue.fields import FIELDS, FieldRegistry
from selvedge.catalogue import search
from selvedge.catalogue.index import current_index, engine_index_cache
from selvedge.catalogue.blobs import check_blob_url
from selvedge.catalogue.store import open_catalogue
from selvedge.errors import InputError
from selvedge.server import errors, present
from selvedge.server.errors import ApiError
from selvedge.server.headers import SecurityHeaders, policy_table
from selvedge.server.openapi import install_docs
from selvedge.server.routes import files, interchange, meta, samples
from selvedge.server.settings import Settings

DESCRIPTION = """\
The Selvedge catalogue: textile samples captured with photometric stereo — their albedo, normal and height
maps, metadata in the U3M vocabulary, colours and relief descriptors — searchable by text, facets, colour and
similarity.

**Contract.** Every success is `{"data": ..., "meta": {...}}`; lists add `links` (self, first, last, next,
prev) and `meta` holds `total`, `page`, `per_page`, `pages`, `sort`, `query` and (with `facets=true`, the
default) facet counts. Every failure is `{"error": {"status", "code", "message", "detail"?}}` — also for
validation errors (422), unknown routes (404) and methods (405). File URLs (`/files/<sha256>.<ext>`) are
content-addressed: immutable, with the digest as ETag.

**Filters** on `GET /api/samples`: repeat a parameter for OR within a facet
(`construction=Knit&construction=Woven`), different parameters AND together, `weight_min`/`weight_max`
are ranges; unknown parameters are a 400 `unknown_filter`.

**Writes** (upload, edit, delete) need `Authorization: Bearer <token>`: create one with
`selvedge token create --name me` (with the server's `--catalogue PATH` if it is not the default; add
`--expires-days 30` for one that expires). Without one 401 `unauthorized`, with a wrong or revoked one 401
`invalid_token`, with an expired one 401 `token_expired`.

**Timestamps** (`created_at`, `updated_at`) are RFC 3339 date-times in UTC, e.g. `2026-12-17T10:58:45.724563Z`.
"""

FALLBACK_METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS")

OPENAPI_TAGS = [
    {"name": "samples", "description": "Search, read, upload, edit and delete samples."},
    {"name": "files", "description": "Stored files (maps, web derivatives, photos) by content digest."},
    {"name": "interchange", "description": "Exports for other tools (map bundle, glTF, U3MA) and imports of ready maps."},
    {"name": "meta", "description": "Health and vocabularies."},
]

INDEX_HTML = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Selvedge</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>body{font:15px system-ui,sans-serif;margin:2rem;max-width:60rem}ul{list-style:none;padding:0;
display:grid;grid-template-columns:repeat(auto-fill,minmax(10rem,1fr));gap:1rem}img{width:100%;
aspect-ratio:1;object-fit:cover;background:#eee}small{color:#666}</style></head>
<body><h1>Selvedge</h1><p><input id="q" placeholder="Search" autofocus> <a href="docs">API</a></p>
<p id="total"></p><ul id="list"></ul>
<script>
const list = document.getElementById("list"), total = document.getElementById("total");
async function load() {
  const q = document.getElementById("q").value.trim();
  const response = await fetch("api/samples?facets=false&per_page=100" + (q ? "&q=" + encodeURIComponent(q) : ""));
  const body = await response.json();
  if (!response.ok) { total.textContent = body.error.message; return; }
  total.textContent = body.meta.total + " samples";
  list.replaceChildren(...body.data.map(s => {
    const li = document.createElement("li"), img = document.createElement("img"), p = document.createElement("div");
    if (s.thumbnail) img.src = s.thumbnail.replace(/^\\//, "");
    img.alt = s.name;
    p.textContent = s.name;
    const small = document.createElement("small");
    small.textContent = [s.construction, s.structure, s.weight_gsm && s.weight_gsm + " g/m²"].filter(Boolean).join(" · ");
    li.append(img, p, small);
    return li;
  }));
}
document.getElementById("q").addEventListener("input", load);
load();
</script></body></html>
"""


class SelvedgeApp(FastAPI):
    """FastAPI with :class:`~selvedge.server.headers.SecurityHeaders` outside everything else, so that even
    the 500s of Starlette's ServerErrorMiddleware (the outermost of FastAPI's own) carry the headers."""

    def build_middleware_stack(self) -> ASGIApp:
        return SecurityHeaders(super().build_middleware_stack(), self.state.security_policies)


def _front_end_pages(web_dist) -> list[str]:
    """The HTML files of a built front end (their inline scripts are allowed by hash)."""
    return [path.read_text(encoding="utf-8") for path in sorted(web_dist.glob("*.html"))]


def create_app(settings: Settings | None = None, *, fields: FieldRegistry = FIELDS) -> FastAPI:
    """The Selvedge API over the catalogue ``settings.catalogue`` (opened at start-up, closed at shutdown).

    ``fields`` is the field registry the catalogue, the search parameters and the bodies derive from.
    """
    settings = settings or Settings()
    if settings.web_dist is not None and not settings.web_dist.is_dir():
        raise InputError(f"{settings.web_dist}: no built front end here (web_dist must be a folder with index.html)")
    check_blob_url(settings.blob_url)  # a bad URL, missing bucket or refused credentials stop the start here

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        catalogue = open_catalogue(settings.catalogue, url=settings.database_url, blob_url=settings.blob_url,
                                   fields=fields)
        app.state.catalogue = catalogue
        # Result cards for the app's own root (a proxy prefix adds its own cards on first use).
        engine_index_cache(catalogue.engine, fields).prepare = functools.partial(
            present.prepare_cards, base=present.ROOT_BASE, registry=fields)
        with catalogue.session() as session:
            search.warm_up(current_index(session, fields))  # build the search index now, not on the first visitor's request
        try:
            yield
        finally:
            catalogue.close()

    app = SelvedgeApp(
        title="Selvedge",
        version=selvedge.__version__,
        summary="A virtual textile catalogue: photometric-stereo captures, searchable.",
        description=DESCRIPTION,
        openapi_url="/openapi.json",
        docs_url=None,  # install_docs: Swagger UI under its own Content-Security-Policy
        redoc_url=None,
        openapi_tags=OPENAPI_TAGS,
        lifespan=lifespan,
        generate_unique_id_function=lambda route: route.name,
    )
    app.state.settings = settings
    app.state.security_policies = policy_table(
        _front_end_pages(settings.web_dist) if settings.web_dist is not None else [INDEX_HTML]
    )
    errors.install(app)
    install_docs(app)
    app.include_router(meta.router)
    app.include_router(interchange.router)  # /api/samples/import: sample routes match only sample ids
    app.include_router(interchange.downloads_router)  # GET /api/samples/{id}/downloads
    app.include_router(samples.build_router(fields))
    app.include_router(files.router)

    if settings.web_dist is not None:
        # The front end answers every other path (its client-side routes included), so unknown API and
        # file paths are answered here first: always JSON errors, never the front end's page.
        def api_fallback(request: Request) -> None:
            allowed = errors.allowed_methods(request, skip=fallback_routes)
            if allowed:
                raise ApiError(405, "method_not_allowed",
                               f"{request.method} is not allowed on {request.url.path}; use {', '.join(allowed)}.",
                               headers={"Allow": ", ".join(allowed)})
            raise ApiError(404, "not_found", f"Nothing at {request.url.path}; the API is under /api (see /docs).")

        for prefix in ("/api", "/files"):
            app.add_api_route(f"{prefix}/{{rest:path}}", api_fallback, methods=list(FALLBACK_METHODS),
                              include_in_schema=False, name=f"fallback_{prefix.strip('/')}")
        fallback_routes = [r for r in app.router.routes if getattr(r, "name", "").startswith("fallback_")]
        app.frontend("/", directory=settings.web_dist)
    else:
        @app.get("/", include_in_schema=False, response_class=HTMLResponse)
        def index() -> str:
            return INDEX_HTML

    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["GET", "HEAD", "POST", "PATCH", "DELETE", "OPTIONS"],
            allow_headers=["Authorization", "Content-Type", "If-None-Match"],
            expose_headers=["Location", "ETag"],
        )
    return app
