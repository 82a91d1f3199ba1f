"""Shared OpenAPI pieces: the error responses each route lists, the multipart upload bodies, the /docs page."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

from selvedge.server.headers import POLICIES
from selvedge.server.schemas import ErrorBody
from selvedge.server.settings import BUILT_FRONT_END

DOCS_URL = "/docs"
OAUTH2_REDIRECT_URL = "/docs/oauth2-redirect"
#: Swagger UI's own files (npm swagger-ui-dist, copied into the package's front end by its Vite build),
#: served from here so that /docs needs no CDN: it works offline, under a 'self'-only policy.
SWAGGER_UI_URL = "/docs/swagger-ui"
SWAGGER_UI_DIR = BUILT_FRONT_END / "swagger-ui"
#: Shown in the page until Swagger UI replaces it, when its files are missing (a front end never built).
_NOT_BUILT = ('<p>Swagger UI\'s files are not built into this installation (run <code>make install</code>); '
              'the API\'s description is at <a href="{openapi_url}">{openapi_url}</a>.</p>')
#: Swagger UI's options: no online validator (its badge would send the schema's URL to a third party).
SWAGGER_UI_PARAMETERS = {"validatorUrl": None}

DESCRIPTIONS = {
    304: "Not modified (the If-None-Match ETag matches).",
    400: "Bad input: an unknown filter (`unknown_filter`), a value that does not fit (`invalid_value`), "
         "a bad upload (`bad_upload`) or capture (`bad_capture`).",
    401: "No write token (`unauthorized`), a token that is not one (`invalid_token`: mistyped or revoked) or one "
         "past its expiry (`token_expired`); send `Authorization: Bearer <token>` with a live token.",
    404: "No such resource (`not_found`).",
    405: "Method not allowed (`method_not_allowed`).",
    413: "The upload is too large (`payload_too_large`).",
    415: "Not multipart/form-data (`unsupported_media_type`).",
    422: "The request does not match the API's types (`validation_error`); `detail` lists each problem.",
    500: "The server failed (`internal_error`).",
}


def error_responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries for these error statuses, each with the :class:`ErrorBody` model."""
    return {status: {"model": ErrorBody, "description": DESCRIPTIONS[status]} for status in statuses}


def upload_body(*, file_description: str, metadata_description: str) -> dict[str, Any]:
    """The ``requestBody`` of a multipart upload: a zip in ``file``, optional ``metadata`` JSON and ``name``."""
    return {
        "required": True,
        "content": {
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "required": ["file"],
                    "properties": {
                        "file": {"type": "string", "format": "binary", "contentMediaType": "application/zip",
                                 "description": file_description},
                        "metadata": {
                            "type": "string",
                            "contentMediaType": "application/json",
                            "description": metadata_description,
                            "examples": ['{"construction": "Knit", "structure": "Single jersey", "weight_gsm": 180}'],
                        },
                        "name": {"type": "string", "description": "Optional sample name (overrides the metadata)."},
                    },
                }
            }
        },
    }


def _with_policy(response: HTMLResponse) -> HTMLResponse:
    """The page with the docs row's Content-Security-Policy, its inline script allowed by hash."""
    policy = POLICIES["docs"].with_inline(bytes(response.body).decode("utf-8"))
    response.headers["Content-Security-Policy"] = policy.content_security_policy()
    return response


def install_docs(app: FastAPI) -> None:
    """Swagger UI at /docs (and its OAuth2 redirect page), each under the ``docs`` row of the header policy.

    FastAPI's own /docs is switched off (``docs_url=None``): the page's inline script names the schema's URL,
    which depends on the root path, so its hash is taken from the page as sent. Swagger UI's script,
    stylesheet and favicon are the package's own (:data:`SWAGGER_UI_URL`), never a CDN's.
    """

    async def swagger_ui(request: Request) -> HTMLResponse:
        root = str(request.scope.get("root_path", "")).rstrip("/")
        openapi_url = root + (app.openapi_url or "/openapi.json")
        response = get_swagger_ui_html(
            openapi_url=openapi_url,
            title=f"{app.title} - Swagger UI",
            oauth2_redirect_url=root + OAUTH2_REDIRECT_URL,
            swagger_js_url=f"{root}{SWAGGER_UI_URL}/swagger-ui-bundle.js",
            swagger_css_url=f"{root}{SWAGGER_UI_URL}/swagger-ui.css",
            swagger_favicon_url=f"{root}{SWAGGER_UI_URL}/favicon-32x32.png",
            swagger_ui_parameters=SWAGGER_UI_PARAMETERS,
        )
        if not (SWAGGER_UI_DIR / "swagger-ui-bundle.js").is_file():
            html = bytes(response.body).decode("utf-8").replace(
                '<div id="swagger-ui">', '<div id="swagger-ui">' + _NOT_BUILT.format(openapi_url=openapi_url), 1)
            response = HTMLResponse(html)
        return _with_policy(response)

    async def swagger_ui_redirect(request: Request) -> HTMLResponse:
        return _with_policy(get_swagger_ui_oauth2_redirect_html())

    app.add_route(DOCS_URL, swagger_ui, include_in_schema=False)
    app.add_route(OAUTH2_REDIRECT_URL, swagger_ui_redirect, include_in_schema=False)
    # Checked per request, not at start-up: the front end may be built after the app is created.
    app.mount(SWAGGER_UI_URL, StaticFiles(directory=SWAGGER_UI_DIR, check_dir=False), name="swagger_ui")
