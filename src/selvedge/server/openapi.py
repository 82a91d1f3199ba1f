"""Shared OpenAPI pieces: the error responses each route lists."""

from __future__ import annotations

from typing import Any

from selvedge.server.schemas import ErrorBody

DESCRIPTIONS = {
    304: "Not modified (the If-None-Match ETag matches).",
    400: "Bad input: an unknown filter (`unknown_filter`), a value that does not fit (`invalid_value`), "
         "a bad upload (`bad_upload`) or capture (`bad_capture`).",
    401: "No write token (`unauthorized`); send `Authorization: Bearer <token>`.",
    403: "The token is not valid (`forbidden`).",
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
