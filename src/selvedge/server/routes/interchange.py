"""Exports of a sample (map bundle, glTF, U3MA) and imports of ready maps (bundle, U3MA)."""

from __future__ import annotations

import hashlib
import re
import shutil
import threading
from pathlib import Path
from typing import Annotated, Literal

from fastapi import APIRouter, Header, Path as PathParam, Request, Response, status
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse

import selvedge
from selvedge.catalogue import samples as sample_access
from selvedge.catalogue.store import Catalogue
from selvedge.errors import InputError
from selvedge.files import atomic_file
from selvedge.interchange.exports import FORMATS, export_sample
from selvedge.interchange.imports import import_file
from selvedge.server import schemas
from selvedge.server.deps import CatalogueDep, SettingsDep, TokenDep
from selvedge.server.errors import ApiError
from selvedge.server.multipart import receive_upload
from selvedge.server.openapi import error_responses, upload_body
from selvedge.server.routes.samples import SampleId, _parse_metadata, stored_sample_response
from selvedge.server.routes.files import _matches

router = APIRouter(prefix="/api/samples", tags=["interchange"])

#: Formats a download can be (u3m is a folder; its one-file form is u3ma).
DownloadFormat = Literal["zip", "glb", "u3ma"]
MEDIA_TYPES = {"zip": "application/zip", "glb": "model/gltf-binary", "u3ma": "application/zip"}

#: One export at a time per file: two requests for the same one wait for the first.
_export_locks: dict[str, threading.Lock] = {}
_export_locks_guard = threading.Lock()
#: One import at a time (imports are CPU-bound and SQLite has one writer).
_import_lock = threading.Lock()


def _export_key(catalogue: Catalogue, sample_id: str, fmt: str) -> tuple[Path, str, str] | None:
    """(cached file, ETag, download name) of an export, from the sample's state; None: no sample."""
    with catalogue.session() as session:
        sample = sample_access.get_sample(session, sample_id=sample_id)
        if sample is None:
            return None
        version = f"{selvedge.__version__}|{sample.id}|{sample.updated_at.isoformat()}|{fmt}"
        files = sorted(f"{f.role}={f.digest}" for f in sample.files)
        name = sample.name
    key = hashlib.sha256("\n".join([version, *files]).encode()).hexdigest()[:32]
    stem = re.sub(r"[^A-Za-z0-9._-]+", "-", name).strip("-.") or "sample"
    suffix = FORMATS[fmt][1]
    return catalogue.root / "exports" / f"{sample_id}-{key}{suffix}", f'"{key}"', f"{stem}{suffix}"


def _build_export(catalogue: Catalogue, sample_id: str, fmt: str, target: Path) -> None:
    with _export_locks_guard:
        lock = _export_locks.setdefault(str(target), threading.Lock())
    with lock:
        if target.is_file():
            return
        target.parent.mkdir(parents=True, exist_ok=True)
        for stale in target.parent.glob(f"{sample_id}-*{target.suffix}"):  # older versions of this export
            stale.unlink(missing_ok=True)
        with atomic_file(target) as staging:
            export_sample(catalogue, sample_id, fmt=fmt, output=staging)


@router.get(
    "/{sample_id:sample_id}/export/{fmt}",
    response_class=FileResponse,
    summary="Download a sample for another tool",
    description=(
        "The sample as a file: `zip` — the map bundle (albedo, normal maps in OpenGL and DirectX conventions, "
        "height as 16-bit PNG and float32 TIFF, gloss, roughness, alpha, material.json with sizes in mm); "
        "`glb` — glTF 2.0 binary, a swatch with the sample as its material (sheen, texture transform at "
        "physical scale); `u3ma` — U3M 1.1 material in a U3MA archive. glTF and U3M carry the seamless repeat "
        "tile when there is one. Made on first request and kept until the sample changes; `ETag` and "
        "`If-None-Match` work."
    ),
    responses={
        200: {"description": "The file.", "content": {"application/zip": {}, "model/gltf-binary": {}}},
        304: {"description": "Not modified."},
        **error_responses(404, 422),
    },
)
async def export(
    catalogue: CatalogueDep,
    sample_id: SampleId,
    fmt: Annotated[DownloadFormat, PathParam(description="zip, glb or u3ma.")],
    if_none_match: Annotated[str | None, Header(description="ETag the client holds.")] = None,
) -> Response:
    found = await run_in_threadpool(_export_key, catalogue, sample_id, fmt)
    if found is None:
        raise ApiError(404, "not_found", f"No sample {sample_id!r}; list samples with GET /api/samples.")
    path, etag, download = found
    headers = {"ETag": etag, "Cache-Control": "public, max-age=0, must-revalidate"}
    if _matches(if_none_match, etag):
        return Response(status_code=304, headers=headers)
    try:
        await run_in_threadpool(_build_export, catalogue, sample_id, fmt, path)
    except InputError as exc:
        raise ApiError(409, "cannot_export", str(exc)) from None
    return FileResponse(path, media_type=MEDIA_TYPES[fmt], filename=download, headers=headers)


_IMPORT_BODY = upload_body(
    file_description="A Selvedge map bundle (.zip with material.json) or a U3MA archive.",
    metadata_description="Optional JSON object of metadata fields; overrides the file's own.",
)


def _import(catalogue: Catalogue, path: Path, limits, *, name: str | None, metadata: dict):
    with _import_lock:
        try:
            return import_file(catalogue, path, name=name, metadata=metadata, limits=limits)
        except ValueError as exc:  # InputError and the numerics' ValueErrors, which say what to fix
            raise ApiError(400, "bad_import", str(exc).replace(str(path), "the upload")) from None


@router.post(
    "/import",
    status_code=status.HTTP_201_CREATED,
    response_model=schemas.SampleResponse,
    summary="Import ready maps",
    description=(
        "Upload a map bundle or a U3MA made elsewhere (multipart field `file`, optional `metadata` JSON and "
        "`name`): a sample with maps and no photographs, searchable and viewable like a capture. 201 with its "
        "`Location`; the same file again gives 200 and that sample. Corrupt or hostile archives, missing maps "
        "and inconsistent sizes are a 400 and nothing is stored. Needs a write token."
    ),
    openapi_extra={"requestBody": _IMPORT_BODY},
    responses={200: {"model": schemas.SampleResponse, "description": "That file was already imported."},
               **error_responses(400, 401, 413, 415)},
)
async def import_sample(
    request: Request, response: Response, token: TokenDep, catalogue: CatalogueDep, settings: SettingsDep
) -> schemas.SampleResponse:
    limits = settings.upload_limits()
    staging = await run_in_threadpool(catalogue.staging_folder)
    try:
        upload = await receive_upload(request, staging / "upload.bin", file_fields=("file",),
                                      text_fields=("metadata", "name"), max_file_bytes=limits.max_bytes)
        metadata = _parse_metadata(upload)
        assert upload.path is not None  # receive_upload refuses a form without the file
        result = await run_in_threadpool(_import, catalogue, upload.path, limits,
                                         name=upload.fields.get("name") or None, metadata=metadata)
    finally:
        await run_in_threadpool(shutil.rmtree, staging, True)

    return await stored_sample_response(request, response, catalogue, result)
