"""/api/health and /api/vocabulary: for monitors and for the front end's forms and filters."""

from __future__ import annotations

from fastapi import APIRouter

import selvedge
from selvedge.catalogue import descriptors, vocabulary
from selvedge.catalogue import samples as sample_access
from selvedge.catalogue import search as catalogue_search
from selvedge.server import schemas
from selvedge.server.deps import SessionDep
from selvedge.server.openapi import error_responses

router = APIRouter(prefix="/api", tags=["meta"])


@router.get(
    "/health",
    response_model=schemas.HealthResponse,
    summary="Health check",
    description="The server is up and its catalogue database answers; with the version and the sample count.",
    responses=error_responses(500),
)
async def health(session: SessionDep) -> schemas.HealthResponse:
    return schemas.HealthResponse(
        data=schemas.Health(status="ok", version=selvedge.__version__, samples=sample_access.count_samples(session)),
        meta=schemas.EmptyMeta(),
    )


@router.get(
    "/vocabulary",
    response_model=schemas.VocabularyResponse,
    summary="Vocabularies and search parameters",
    description="The U3M vocabularies (constructions, structures, fibres), colour families, and the parameters, "
                "facets and sorts GET /api/samples takes: what a front end needs to build its forms and filters.",
)
async def get_vocabulary() -> schemas.VocabularyResponse:
    return schemas.VocabularyResponse(
        data=schemas.Vocabulary(
            constructions=list(vocabulary.CONSTRUCTIONS),
            structures=list(vocabulary.STRUCTURES),
            fibres=list(vocabulary.FIBRES),
            colour_families=list(getattr(descriptors, "COLOUR_FAMILIES", ())),
            filters=list(catalogue_search.FILTER_NAMES),
            facets=list(catalogue_search.FACETS),
            sorts=list(catalogue_search.SORTS),
            weight_buckets=[schemas.WeightBucket(label=label, min=low, max=high)
                            for low, high, label in catalogue_search.WEIGHT_BUCKETS],
            max_per_page=catalogue_search.MAX_PER_PAGE,
        ),
        meta=schemas.EmptyMeta(),
    )
