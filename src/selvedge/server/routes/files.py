"""/files: stored files by content digest, immutable and cacheable forever."""

from __future__ import annotations

import re
from typing import Annotated

from fastapi import APIRouter, Header, Path as PathParam, Request, Response
from fastapi.responses import FileResponse, RedirectResponse, StreamingResponse
from sqlalchemy import select
from starlette.concurrency import run_in_threadpool

from selvedge.catalogue.blobs import BlobMissing
from selvedge.catalogue.models import SampleFile
from selvedge.server.deps import CatalogueDep, SessionDep, SettingsDep
from selvedge.server.errors import ApiError
from selvedge.server.openapi import error_responses

router = APIRouter(prefix="/files", tags=["files"])

_DIGEST = re.compile(r"^[0-9a-f]{64}$")
CACHE_CONTROL = "public, max-age=31536000, immutable"
#: How long a redirect's presigned URL is valid (s); the redirect itself is cached for less.
PRESIGNED_S = 3600
REDIRECT_CACHE_CONTROL = f"private, max-age={PRESIGNED_S // 2}"
_RANGE = re.compile(r"^bytes=(\d*)-(\d*)$")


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
        "gives 304. Byte ranges are supported. With the blobs in an object store and `blob_redirect` set, the "
        "answer is a 307 to a presigned URL of the object (valid for an hour)."
    ),
    responses={
        200: {"description": "The file.", "content": {"image/png": {}, "image/jpeg": {}, "image/tiff": {},
                                                      "application/json": {}, "text/html": {}}},
        206: {"description": "The requested byte range."},
        304: {"description": "Not modified: the If-None-Match ETag matches (no body)."},
        307: {"description": "Redirect to a presigned URL of the object (`blob_redirect` set)."},
        **error_responses(404, 422),
    },
)
async def get_file(
    request: Request,
    session: SessionDep,
    catalogue: CatalogueDep,
    settings: SettingsDep,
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
    blobs = catalogue.blobs
    path = blobs.file_path(digest)
    if path is not None and not path.is_file():
        raise missing
    etag = f'"{digest}"'
    # nosniff, and the CSP of a file (a capture report's: sandboxed) come from selvedge.server.headers.
    headers = {"ETag": etag, "Cache-Control": CACHE_CONTROL}
    if _matches(if_none_match, etag):
        return Response(status_code=304, headers=headers)
    if path is not None:
        return FileResponse(path, media_type=row.media_type, headers=headers)
    if settings.blob_redirect:
        url = await run_in_threadpool(blobs.presigned_url, digest, expires_s=PRESIGNED_S)
        if url is not None:
            return RedirectResponse(url, status_code=307, headers={"Cache-Control": REDIRECT_CACHE_CONTROL})
    return await _stream(request, blobs, digest, int(row.size_bytes), row.media_type, headers, missing)


async def _stream(request: Request, blobs, digest: str, size: int, media_type: str, headers: dict[str, str],
                  missing: ApiError) -> Response:
    """The blob from a remote store, whole or one byte range, as FileResponse answers for a local file."""
    headers = {**headers, "Accept-Ranges": "bytes"}
    start, end, status = 0, size, 200
    wanted = _byte_range(request.headers.get("range"), size)
    if isinstance(wanted, str):  # unsatisfiable
        return Response(status_code=416, headers={**headers, "Content-Range": f"bytes */{size}"})
    if wanted is not None:
        start, end = wanted
        status = 206
        headers["Content-Range"] = f"bytes {start}-{end - 1}/{size}"
    headers["Content-Length"] = str(end - start)
    if request.method == "HEAD":
        return Response(status_code=status, headers=headers, media_type=media_type)
    chunks = iter(blobs.chunks(digest, start=start, end=end))
    try:
        first = await run_in_threadpool(next, chunks, b"")  # a missing object is a 404, before any header
    except BlobMissing:
        raise missing from None

    def body():
        if first:
            yield first
        yield from chunks

    return StreamingResponse(body(), status_code=status, headers=headers, media_type=media_type)


def _byte_range(value: str | None, size: int) -> tuple[int, int] | str | None:
    """(start, end) of a single-range ``Range`` header, "unsatisfiable", or None (serve it all: no header,
    several ranges, or one this does not parse — a server may ignore Range)."""
    match = _RANGE.match(value.strip()) if value else None
    if match is None or match.group(1) == match.group(2) == "":
        return None
    first, last = match.group(1), match.group(2)
    if first == "":
        start, end = max(size - int(last), 0), size  # the last N bytes
    else:
        start = int(first)
        end = min(int(last) + 1, size) if last else size
        if last and int(last) < start:
            return None
    if start >= size or start >= end:
        return "unsatisfiable"
    return start, end


router.add_api_route(
    "/{digest}.{extension}", get_file, methods=["HEAD"], name="head_file", include_in_schema=False,
    response_class=FileResponse,
)
