"""/api/samples: search with facets, one sample, similar samples, and the writes (upload, edit, delete)."""

from __future__ import annotations

import math
import os
import shutil
import threading
from pathlib import Path
from typing import Annotated, Any, Literal

import orjson
from fastapi import APIRouter, Path as PathParam, Query, Request, Response, status
from fastapi.concurrency import run_in_threadpool
from pydantic import BaseModel
from starlette.convertors import Convertor, register_url_convertor

from selvedge.catalogue import samples as sample_access
from selvedge.catalogue import search as catalogue_search
from selvedge.catalogue.ingest import ingest_capture
from selvedge.catalogue.licences import default_licence
from selvedge.catalogue.metadata import normalise_metadata
from selvedge.catalogue.uploads import extract_capture_zip
from selvedge.errors import InputError
from selvedge.catalogue.fields import FIELDS, FieldRegistry
from selvedge.server import present, schemas
from selvedge.server.field_schemas import schemas_for
from selvedge.server.deps import CatalogueDep, IndexDep, SessionDep, SettingsDep, TokenDep
from selvedge.server.errors import ApiError
from selvedge.server.multipart import Upload, check_json_field, receive_upload
from selvedge.server.openapi import error_responses, upload_body


#: A sample id: a UUID as the catalogue writes it (lower-case hex).
SAMPLE_ID_REGEX = "[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}"


class SampleIdConvertor(Convertor[str]):
    """Routes match ``{sample_id:sample_id}`` only on a sample id, so ``/api/samples/import`` is not a sample's
    path: ``Allow`` there names POST alone, as the schema does, and other paths get a 404 before any check."""

    regex = SAMPLE_ID_REGEX

    def convert(self, value: str) -> str:
        return value

    def to_string(self, value: str) -> str:
        return value


register_url_convertor("sample_id", SampleIdConvertor())

SampleId = Annotated[str, PathParam(description="The sample's id (a UUID, lower-case).",
                                    pattern=f"^{SAMPLE_ID_REGEX}$")]

#: One ingest at a time: a capture is CPU-bound, and SQLite has one writer.
_ingest_lock = threading.Lock()

_LIST_HELP = " Repeat the parameter for several values (OR); different parameters AND together."
# OpenAPI has no way to say that one parameter must not exceed another: the description says it.
_ORDER_HELP = " (a range the wrong way round is a 400 `invalid_value` that says to swap them)."


def _not_found(sample_id: str) -> ApiError:
    return ApiError(404, "not_found", f"No sample {sample_id!r}; list samples with GET /api/samples.")


def _search_parameters(registry: FieldRegistry) -> list[dict[str, Any]]:
    """The search's query parameters as the OpenAPI document gives them: one per facet and range bound of
    the registry, and the rest.  They are documented here rather than declared in the route's signature
    because the search reads and checks the raw parameters itself (:func:`search.parse_query`: a bad value
    is a 400 ``invalid_value`` saying what to send) — declared, FastAPI would check every one of them again
    on every search, a sixth of its cost."""

    def query(name: str, schema: dict[str, Any], description: str) -> dict[str, Any]:
        array = schema.get("type") == "array"
        return {"name": name, "in": "query", "required": False, "description": description, "schema": schema,
                **({"style": "form", "explode": True} if array else {})}

    parameters = [query("q", {"type": "string", "maxLength": 200}, (
        "Words to find in names, article numbers, descriptions, fibres, colours, tags, finishes… Typos (one edit "
        "in words of 5+ letters), plurals and synonyms are found; numbers with units filter (`200 gsm`, "
        "`150 cm`, `100% cotton`)."))]
    for spec in registry.facets:
        assert spec.facet is not None
        parameters.append(query(spec.facet, {"type": "array", "items": {"type": "string"}, "maxItems": 50},
                                f"{spec.label}: {spec.help}{_LIST_HELP}"))
    for spec in registry.ranges:
        low, high = spec.range_parameters or ("", "")
        unit = f", {spec.unit}" if spec.unit else ""
        parameters.append(query(low, {"type": "number", "minimum": 0},
                                f"Lowest {spec.label.lower()}{unit} (inclusive); not above {high}{_ORDER_HELP}"))
        parameters.append(query(high, {"type": "number", "minimum": 0},
                                f"Highest {spec.label.lower()}{unit} (inclusive)."))
    parameters += [
        query("color", {"type": "string", "pattern": r"^#?[0-9a-fA-F]{6}$"},
              "Find samples near this sRGB colour (hex, `1f2a44` or `#1f2a44`); sorts by colour distance unless "
              "`sort` says otherwise."),
        query("sort", {"type": "string", "enum": list(catalogue_search.SORTS)},
              "Order: relevance (default with q), colour (default with color), name, created, weight; '-' for "
              "descending. Default -created. `colour` needs `color` (else a 400 `invalid_value`)."),
        query("page", {"type": "integer", "minimum": 1, "maximum": 100_000, "default": 1}, "Page number, from 1."),
        query("per_page", {"type": "integer", "minimum": 1, "maximum": catalogue_search.MAX_PER_PAGE, "default": 24},
              "Samples per page (1 to 100)."),
        query("facets", {"type": "boolean", "default": True}, "Include facet counts in meta.facets."),
    ]
    return parameters


def _search_route(router: APIRouter, registry: FieldRegistry) -> None:
    models = schemas_for(registry)
    known = catalogue_search.filter_names(registry)

    async def list_samples(request: Request, response: Response, index: IndexDep) -> Response:
        # The declared parameters document the API; the search reads the raw pairs (repeats included).
        pairs = request.query_params.multi_items()
        unknown = [name for name, _ in pairs if name not in known]
        if unknown:
            raise ApiError(
                400, "unknown_filter",
                f"Unknown filter {unknown[0]!r}; known filters: {', '.join(known)}.",
                detail={"parameter": unknown[0], "known": list(known)},
            )
        query = catalogue_search.parse_query(pairs, registry=registry)
        result = catalogue_search.search(None, query, index=index)
        pages = math.ceil(result.total / query.per_page) if result.total else 0
        grouped: dict[str, list[str]] = {}
        for name, value in pairs:
            grouped.setdefault(name, []).append(value)
        # The busiest answer is built as plain data from cards made once per index (the response model
        # above documents it; tests/server/test_read.py checks every answer validates against it).
        base = present.root(request)
        data = []
        for card in result.items:
            summary = present.summary_data(base, card, index.per_sample, registry)
            distance = result.distances.get(card.id)
            if distance is not None and math.isfinite(distance):
                summary = {**summary, "colour_distance": round(distance, 3)}
            data.append(summary)
        body = {
            "data": data,
            "meta": {"total": result.total, "page": query.page, "per_page": query.per_page, "pages": pages,
                     "sort": result.sort, "query": grouped, "suggestion": result.suggestion,
                     "facets": present.facets_data(result.facets, query.filters, query.ranges, registry=registry)
                     if query.facets else None},
            "links": present.page_links_data(request, page=query.page, pages=pages),
        }
        return Response(orjson.dumps(body), media_type="application/json", headers=dict(response.headers))

    router.add_api_route(
        "", list_samples, methods=["GET"], response_model=models.listing, summary="Search samples",
        description=(
            "Full-text search, facet filters, colour search and sorting, one page at a time. "
            "Repeat a filter for OR within it (`construction=Knit&construction=Woven`); different filters AND "
            "together; `*_min`/`*_max` are inclusive ranges. Facet counts in `meta.facets` are disjunctive: each "
            "facet is counted with every other filter applied. When nothing matches, `meta.suggestion` offers the "
            "nearest query that finds something. Unknown parameters are refused (400 `unknown_filter`) so typos do "
            "not silently widen a search. The facets and ranges are the field registry's (GET /api/vocabulary)."
        ),
        responses=error_responses(400), name="list_samples",
        openapi_extra={"parameters": _search_parameters(registry)},
    )


_UPLOAD_BODY = upload_body(
    file_description="A zip of one capture folder (capture.toml, DiLiGenT or .lp layout), its files at the zip's "
                     "root or inside one top folder.",
    metadata_description="Optional JSON object of metadata fields (name, construction, structure, fibres, "
                         "weight_gsm, width_cm, supplier, tags…); overrides the capture's own.",
)


def _parse_metadata(upload: Upload) -> dict[str, Any]:
    """The upload's ``metadata`` field as a dict ({} when absent or blank).

    The value :func:`receive_upload` already parsed and checked is used; were the field not checked there,
    it is parsed here the same way (400 ``invalid_value`` saying what to fix, never ``json.loads`` on
    hostile text).
    """
    raw = upload.fields.get("metadata")
    if raw is None or not raw.strip():
        return {}
    value = upload.json["metadata"] if "metadata" in upload.json else check_json_field("metadata", raw)
    if not isinstance(value, dict):
        raise ApiError(400, "invalid_value", "metadata must be a JSON object of field: value pairs.")
    return value


def _clean(message: str, folder: Path, staging: Path) -> str:
    """A capture error without the server's staging paths."""
    text = message.replace(str(folder) + os.sep, "").replace(str(folder), folder.name)
    return text.replace(str(staging) + os.sep, "").replace(str(staging), "upload")


def _ingest(catalogue, folder: Path, staging: Path, *, name: str | None, metadata: dict[str, Any]):
    with _ingest_lock:
        try:
            return ingest_capture(catalogue, folder, name=name, metadata=metadata)
        except ValueError as exc:  # InputError, and the numerics' ValueErrors (which say what to fix)
            raise ApiError(400, "bad_capture", _clean(str(exc), folder, staging)) from None


def sample_body(request: Request, session, sample) -> BaseModel:
    """A sample's API body: its fields, rights (with the catalogue's default licence) and colourways."""
    registry = request.app.state.catalogue.fields
    return present.sample_public(request, sample, registry=registry, default_licence=default_licence(session),
                                 colourways=sample_access.colourways(session, sample))


async def stored_sample_response(request: Request, response: Response, catalogue, result) -> BaseModel:
    """The answer to a write that stored (or found) a sample: 201 with its Location, or 200 when it was in."""

    def load():
        with catalogue.session() as session:
            sample = sample_access.get_sample(session, sample_id=result.sample_id)
            return None if sample is None else sample_body(request, session, sample)

    body = await run_in_threadpool(load)
    if body is None:  # deleted in between
        raise _not_found(result.sample_id)
    response.headers["Location"] = present.sample_url(present.root(request), result.sample_id)
    if not result.created:
        response.status_code = status.HTTP_200_OK
    return schemas_for(catalogue.fields).response(
        data=body, meta=schemas.SampleMeta(created=result.created, warnings=list(result.warnings)))


def build_router(registry: FieldRegistry = FIELDS) -> APIRouter:
    """The /api/samples routes, their parameters and bodies derived from ``registry``."""
    router = APIRouter(prefix="/api/samples", tags=["samples"])
    models = schemas_for(registry)
    _search_route(router, registry)

    @router.get(
        "/{sample_id:sample_id}",
        response_model=models.response,
        summary="Get a sample",
        description="Everything about one sample: metadata, physical size, repeat, colours, capture record and its "
                    "files (content-addressed URLs under /files, cacheable forever).",
        responses=error_responses(404, 422),
    )
    async def get_sample(request: Request, session: SessionDep, sample_id: SampleId) -> BaseModel:
        sample = sample_access.get_sample(session, sample_id=sample_id)
        if sample is None:
            raise _not_found(sample_id)
        return models.response(data=sample_body(request, session, sample), meta=schemas.SampleMeta())


    @router.get(
        "/{sample_id:sample_id}/similar",
        response_model=models.similar_list,
        summary="Similar samples",
        description="Samples most alike this one, best first: by relief (`surface`: cosine similarity of surface "
                    "descriptors, 1 = alike) or by colour (`color`: CIEDE2000 between dominant colours, 0 = same).",
        responses=error_responses(400, 404, 422),
    )
    async def similar_samples(
        request: Request,
        session: SessionDep,
        index: IndexDep,
        sample_id: SampleId,
        by: Annotated[Literal["surface", "color", "colour"], Query(description="surface (relief) or color (colour).")] = "surface",
        limit: Annotated[int, Query(ge=1, le=catalogue_search.MAX_PER_PAGE, description="How many (1 to 100).")] = 12,
    ) -> BaseModel:
        ranked = catalogue_search.similar(session, sample_id=sample_id, by=by, limit=limit, index=index)
        if ranked is None:
            if sample_access.get_sample(session, sample_id=sample_id) is None:
                raise _not_found(sample_id)
            ranked = []  # stored, and not in the index answering yet (it is being rebuilt): nothing alike yet
        return models.similar_list(
            data=[present.similar_sample(request, sample, score, registry=registry) for sample, score in ranked],
            meta=schemas.SimilarMeta(sample_id=sample_id, by=by, limit=limit, count=len(ranked)),
            links=schemas.SummaryLinks(self=str(request.url.path) + (f"?{request.url.query}" if request.url.query else "")),
        )


    @router.post(
        "",
        status_code=status.HTTP_201_CREATED,
        response_model=models.response,
        summary="Upload a capture",
        description=(
            "Upload a zip of a capture folder (multipart field `file`) with optional `metadata` (a JSON object) and "
            "`name`. The capture is checked (zip safety, sizes, image headers), run and stored as a sample: 201 with "
            "its `Location`. If the same capture is already in, 200 with `meta.created = false` and that sample. "
            "Any bad input is a 4xx and nothing is stored. Needs a write token."
        ),
        openapi_extra={"requestBody": _UPLOAD_BODY},
        responses={
            200: {"model": models.response, "description": "That capture was already in the catalogue."},
            **error_responses(400, 401, 413, 415),
        },
    )
    async def create_sample(
        request: Request, response: Response, token: TokenDep, catalogue: CatalogueDep, settings: SettingsDep
    ) -> BaseModel:
        limits = settings.upload_limits()
        staging = await run_in_threadpool(catalogue.staging_folder)
        try:
            upload = await receive_upload(
                request, staging / "upload.zip", file_fields=("file",), text_fields=("metadata", "name"),
                max_file_bytes=limits.max_bytes,
            )
            metadata = _parse_metadata(upload)
            name = upload.fields.get("name") or None
            try:  # check the metadata before the capture runs
                normalise_metadata({**metadata, **({"name": name} if name else {})})
            except InputError as exc:
                raise ApiError(400, "invalid_value", str(exc)) from None
            stem = None
            if upload.filename:
                base = upload.filename.replace("\\", "/").rsplit("/", 1)[-1]
                stem = base[:-4] if base.lower().endswith(".zip") else base
            assert upload.path is not None  # receive_upload refuses a form without the file
            try:
                folder = await run_in_threadpool(
                    extract_capture_zip, upload.path, staging / "capture", limits=limits, folder_name=stem
                )
            except InputError as exc:
                raise ApiError(400, "bad_upload", str(exc)) from None
            result = await run_in_threadpool(_ingest, catalogue, folder, staging, name=name, metadata=metadata)
        finally:
            await run_in_threadpool(shutil.rmtree, staging, True)

        return await stored_sample_response(request, response, catalogue, result)


    def update_sample(request: Request, session: SessionDep, token: TokenDep, sample_id: SampleId,
                      changes: BaseModel) -> BaseModel:
        values = changes.model_dump(exclude_unset=True)
        sample = sample_access.update_sample(session, sample_id=sample_id, changes=values, registry=registry)
        if sample is None:
            raise _not_found(sample_id)
        return models.response(data=sample_body(request, session, sample), meta=schemas.SampleMeta())

    # The body's model is the registry's, so it is set here rather than spelled in the signature.
    update_sample.__annotations__["changes"] = models.update
    router.add_api_route(
        "/{sample_id:sample_id}", update_sample, methods=["PATCH"], response_model=models.response,
        summary="Change a sample's metadata",
        description="Change metadata fields: absent fields stay as they are, `null` clears one (not `name`). Values "
                    "are checked like a capture's metadata (vocabularies, ranges, units; see GET /api/vocabulary); "
                    "`colourway_of` links the sample as a colourway of another. Needs a write token.",
        responses=error_responses(400, 401, 404, 422), name="update_sample",
    )

    @router.delete(
        "/{sample_id:sample_id}",
        status_code=status.HTTP_204_NO_CONTENT,
        response_class=Response,
        summary="Delete a sample",
        description="Delete a sample, its rows and the stored files no other sample shares. Needs a write token.",
        responses=error_responses(401, 404, 422),
    )
    def delete_sample(catalogue: CatalogueDep, token: TokenDep, sample_id: SampleId) -> Response:
        if not sample_access.delete_sample(catalogue, sample_id=sample_id):
            raise _not_found(sample_id)
        return Response(status_code=status.HTTP_204_NO_CONTENT)

    return router
