"""/files: stored files by content digest, immutable and cacheable forever."""

from __future__ import annotations

import re
from typing import Annotated

from fastapi import APIRouter, Header, Path as PathParam, Request, Response
from fastapi.responses import FileResponse
from sqlalchemy import select

from selvedge.catalogue.models import SampleFile
from selvedge.server.deps import CatalogueDep, SessionDep
from selvedge.server.errors import ApiError
from selvedge.server.openapi import error_responses

router = APIRouter(prefix="/files", tags=["files"])

_DIGEST = re.compile(r"^[0-9a-f]{64}$")
CACHE_CONTROL = "public, max-age=31536000, immutable"


def _matches(if_none_match: str | None, etag: str) -> bool:
    if not if_none_match:
        return False
    for candidate in if_none_match.split(","):
        candidate = candidate.strip()
        if candidate == "*" or candidate.removeprefix("W/") == etag:
            return True
    return False


@router.get(
    "/{digest}.{extension}",
    response_class=FileResponse,
    summary="Get a stored file",
    description=(
        "A sample's file by the SHA-256 of its content, as the `files` of a sample link it. The content never "
        "changes for a URL: `ETag` is the digest, `Cache-Control` is immutable for a year, and `If-None-Match` "
        "gives 304. Byte ranges are supported."
    ),
    responses={
        200: {"description": "The file.", "content": {"image/png": {}, "image/jpeg": {}, "image/tiff": {},
                                                      "application/json": {}, "text/html": {}}},
        304: {"description": "Not modified: the If-None-Match ETag matches (no body)."},
        **error_responses(404, 422),
    },
)
async def get_file(
    request: Request,
    session: SessionDep,
    catalogue: CatalogueDep,
    digest: Annotated[str, PathParam(description="SHA-256 of the content, 64 lower-case hex digits.")],
    extension: Annotated[str, PathParam(description="The file's extension: png, jpg, tif, json, html.")],
    if_none_match: Annotated[str | None, Header(description="ETag(s) the client holds.")] = None,
) -> Response:
    missing = ApiError(404, "not_found", "No stored file at this address; take file URLs from a sample's files.")
    if not _DIGEST.match(digest):
        raise missing
    row = session.scalars(select(SampleFile).where(SampleFile.digest == digest).limit(1)).first()
    if row is None or row.extension != extension.lower():
        raise missing
    path = catalogue.blobs.path(digest)
    if not path.is_file():
        raise missing
    etag = f'"{digest}"'
    # nosniff, and the CSP of a file (a capture report's: sandboxed) come from selvedge.server.headers.
    headers = {"ETag": etag, "Cache-Control": CACHE_CONTROL}
    if _matches(if_none_match, etag):
        return Response(status_code=304, headers=headers)
    return FileResponse(path, media_type=row.media_type, headers=headers)


router.add_api_route(
    "/{digest}.{extension}", get_file, methods=["HEAD"], name="head_file", include_in_schema=False,
    response_class=FileResponse,
)
