"""One error body for every failure: ``{"error": {"status", "code", "message", "detail"?}}``.

Routes raise :class:`ApiError` (an ``HTTPException`` carrying a machine code);
the handlers here turn it, Starlette's own 404/405, FastAPI's validation
errors, the library's :class:`~selvedge.errors.InputError` and anything
unexpected into that body.

A request the HTTP server cannot parse (a ``Content-Length`` that is not a
number, bytes not allowed in a header) never reaches the app: uvicorn answers
it with a plain-text 400 itself.  :data:`HTTP_PROTOCOL` names uvicorn's HTTP
protocol with that answer in the envelope too; pass it as ``uvicorn.run(...,
http=HTTP_PROTOCOL)``.
"""

from __future__ import annotations

import asyncio
import json
import logging
from collections.abc import Awaitable, Callable, Collection, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, cast

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from selvedge.errors import InputError

if TYPE_CHECKING:
    from starlette.responses import Response
    from uvicorn.server import ServerState

logger = logging.getLogger("selvedge.server")

#: The code used for a status when the raiser gave none.
DEFAULT_CODES = {
    400: "bad_request",
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    405: "method_not_allowed",
    406: "not_acceptable",
    409: "conflict",
    411: "length_required",
    413: "payload_too_large",
    415: "unsupported_media_type",
    422: "validation_error",
    429: "too_many_requests",
    500: "internal_error",
    503: "unavailable",
}


class ApiError(StarletteHTTPException):
    """An HTTP error with a machine-readable ``code`` and a message that says what to fix."""

    def __init__(
        self,
        status_code: int,
        code: str,
        message: str,
        *,
        detail: Any = None,
        headers: Mapping[str, str] | None = None,
    ) -> None:
        super().__init__(status_code=status_code, detail=message, headers=dict(headers) if headers else None)
        self.code = code
        self.message = message
        self.extra = detail


def error_body(status: int, code: str, message: str, detail: Any = None) -> dict[str, Any]:
    error: dict[str, Any] = {"status": status, "code": code, "message": message}
    if detail is not None:
        error["detail"] = detail
    return {"error": error}


def error_response(
    status: int, code: str, message: str, detail: Any = None, headers: Mapping[str, str] | None = None
) -> JSONResponse:
    return JSONResponse(error_body(status, code, message, detail), status_code=status, headers=dict(headers or {}))


def _sentence(text: str) -> str:
    """Ending in a full stop, as every error message does (not capitalised: it may start with a name)."""
    text = " ".join(str(text).split())
    if not text:
        return text
    return text if text.endswith((".", "?", "!")) else text + "."


def allowed_methods(request: Request, *, skip: Collection[object] = ()) -> list[str]:
    """Every method some route takes at this path (Starlette's 405 names only the first route's)."""
    from starlette.routing import Match

    scope = {key: request.scope[key] for key in ("type", "path", "root_path", "headers", "query_string")
             if key in request.scope}
    routes = [route for route in request.app.router.routes if not any(route is other for other in skip)]
    return [
        method
        for method in ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE")
        if any(route.matches({**scope, "method": method})[0] == Match.FULL for route in routes)
    ]


def _default_message(request: Request, status: int, detail: Any) -> str:
    if status == 404:
        return f"Nothing at {request.url.path}; the API is under /api (see /docs)."
    if status == 405:
        allowed = ", ".join(allowed_methods(request)) or "none"
        return f"{request.method} is not allowed on {request.url.path}; use {allowed}."
    if status == 413:
        return "The request body is too large; send a smaller one."
    return _sentence(detail) if isinstance(detail, str) and detail else f"HTTP {status}."


async def http_exception_handler(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    headers = dict(exc.headers or {})
    if isinstance(exc, ApiError):
        return error_response(exc.status_code, exc.code, _sentence(exc.message), exc.extra, headers)
    status = exc.status_code
    code = DEFAULT_CODES.get(status, "error" if status >= 500 else "bad_request")
    if status == 405:
        allowed = allowed_methods(request)
        if allowed:
            headers["Allow"] = ", ".join(allowed)
    if status == 304 or status < 400:  # not an error: no body
        return JSONResponse(None, status_code=status, headers=headers)
    return error_response(status, code, _default_message(request, status, exc.detail), headers=headers)


def _location(loc: Sequence[object]) -> str:
    parts = [str(p) for p in loc]
    if parts and parts[0] in ("query", "path", "header", "cookie"):
        return f"{parts[0]} parameter {'.'.join(parts[1:])}"
    if parts and parts[0] == "body":
        return "body" + ("." + ".".join(parts[1:]) if len(parts) > 1 else "")
    return ".".join(parts)


async def validation_exception_handler(request: Request, exc: RequestValidationError) -> JSONResponse:
    errors: list[dict[str, Any]] = []
    for error in exc.errors():
        item: dict[str, Any] = {"loc": [str(p) if not isinstance(p, int) else p for p in error.get("loc", ())],
                                "message": str(error.get("msg", "")), "type": str(error.get("type", ""))}
        if "input" in error and isinstance(error["input"], (str, int, float, bool)) and error["input"] is not None:
            item["input"] = error["input"] if not isinstance(error["input"], str) else error["input"][:200]
        errors.append(item)
    if errors:
        first = errors[0]
        where = _location(first["loc"])
        message = f"{where}: {first['message'].rstrip('.')}"
        if "input" in first:
            message += f" (got {first['input']!r})"
        message += "; fix it and try again." if len(errors) == 1 else f"; and {len(errors) - 1} more problem(s) in detail."
    else:
        message = "The request is not valid; see the API description at /docs."
    return error_response(422, "validation_error", message, errors)


async def input_error_handler(request: Request, exc: InputError) -> JSONResponse:
    # An input limit (e.g. metadata's JSONLimitError) says which one in ``detail``.
    detail = getattr(exc, "detail", None)
    return error_response(400, "invalid_value", _sentence(str(exc)), detail if isinstance(detail, dict) else None)


async def unexpected_error_handler(request: Request, exc: Exception) -> JSONResponse:
    logger.exception("unexpected error on %s %s", request.method, request.url.path, exc_info=exc)
    return error_response(500, "internal_error", "The server failed on this request; it has been logged, try again later.")


#: What Starlette's stubs accept as a handler: one taking any ``Exception``.  Starlette calls a handler only
#: for the class it is registered under, so each narrower handler below is cast to this on registration.
_Handler = Callable[[Request, Exception], "Response | Awaitable[Response]"]


def install(app: FastAPI) -> None:
    app.add_exception_handler(StarletteHTTPException, cast(_Handler, http_exception_handler))
    app.add_exception_handler(RequestValidationError, cast(_Handler, validation_exception_handler))
    app.add_exception_handler(InputError, cast(_Handler, input_error_handler))
    app.add_exception_handler(Exception, unexpected_error_handler)


# --- Requests the HTTP server itself refuses -------------------------------------------------------------

#: What uvicorn's own 400 says, in the envelope.
MALFORMED_REQUEST_MESSAGE = (
    "The HTTP request is malformed (for example a Content-Length that is not a number, or a header with bytes "
    "HTTP does not allow); send a well-formed HTTP/1.1 request."
)


def malformed_request_response(default_headers: Iterable[tuple[bytes, bytes]] = ()) -> bytes:
    """The raw HTTP/1.1 400 (error envelope, connection closed) for a request that could not be parsed."""
    body = json.dumps(error_body(400, "bad_request", MALFORMED_REQUEST_MESSAGE)).encode()
    lines = [b"HTTP/1.1 400 Bad Request\r\n"]
    lines += [name + b": " + value + b"\r\n" for name, value in default_headers]
    lines += [b"content-type: application/json\r\n", b"content-length: %d\r\n" % len(body),
              b"connection: close\r\n", b"\r\n", body]
    return b"".join(lines)


class _EnvelopeBadRequest:
    """Mixin for uvicorn's HTTP protocols: their own 400 (sent before any app runs) in the error envelope."""

    # Set by the uvicorn protocol this is mixed into (declared here, with the types uvicorn gives them).
    transport: asyncio.Transport
    server_state: ServerState

    def send_400_response(self, msg: str) -> None:
        self.transport.write(malformed_request_response(self.server_state.default_headers))
        self.transport.close()


try:
    from uvicorn.protocols.http.h11_impl import H11Protocol as _H11Protocol
except ImportError:  # pragma: no cover - uvicorn is a dependency
    pass
else:
    class EnvelopeH11Protocol(_EnvelopeBadRequest, _H11Protocol):
        """uvicorn's h11 protocol, its 400 for unparsable requests in the error envelope."""

try:
    from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol as _HttpToolsProtocol
except ImportError:  # pragma: no cover - httptools is optional
    _HAVE_HTTPTOOLS = False
else:
    _HAVE_HTTPTOOLS = True

    class EnvelopeHttpToolsProtocol(_EnvelopeBadRequest, _HttpToolsProtocol):
        """uvicorn's httptools protocol, its 400 for unparsable requests in the error envelope."""

#: For ``uvicorn.run(http=...)``: as uvicorn's "auto" (httptools when installed, else h11), with the envelope.
#: An import string, so it also reaches worker processes.
HTTP_PROTOCOL = (f"{__name__}:EnvelopeHttpToolsProtocol" if _HAVE_HTTPTOOLS
                 else f"{__name__}:EnvelopeH11Protocol")
