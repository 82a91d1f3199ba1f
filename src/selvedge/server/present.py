"""Catalogue rows to API bodies: samples, summaries, file URLs, facets and page links."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from urllib.parse import urlencode

from fastapi import Request

from selvedge.catalogue.index import SampleCard
from selvedge.catalogue.models import Sample, SampleFile
from selvedge.server import schemas

FILES_PREFIX = "/files"
SAMPLES_PREFIX = "/api/samples"


def root(request: Request) -> str:
    """The path the app is mounted at ('' at the root), so links work behind a proxy prefix."""
    return str(request.scope.get("root_path", "")).rstrip("/")


def file_url(base: str, item: SampleFile) -> str:
    return f"{base}{FILES_PREFIX}/{item.digest}.{item.extension}"


def sample_url(base: str, sample_id: str) -> str:
    return f"{base}{SAMPLES_PREFIX}/{sample_id}"


def _fibres(sample: Sample) -> list[schemas.FibrePart]:
    return [schemas.FibrePart(fibre=f.fibre, percent=f.percent) for f in sample.fibres]


def sample_public(request: Request, sample: Sample) -> schemas.SamplePublic:
    base = root(request)
    self_url = sample_url(base, sample.id)
    capture = dict(sample.capture or {})
    capture.pop("repeat", None)  # shown under "repeat"
    files = {
        item.role: schemas.FileLink(
            url=file_url(base, item), media_type=item.media_type, width=item.width, height=item.height,
            bytes=item.size_bytes,
        )
        for item in sorted(sample.files, key=lambda f: f.role)
    }
    repeat = None
    if sample.repeat_x_mm is not None or sample.repeat_y_mm is not None:
        repeat = schemas.Repeat(x_mm=sample.repeat_x_mm, y_mm=sample.repeat_y_mm)
    return schemas.SamplePublic(
        id=sample.id,
        name=sample.name,
        article_number=sample.article_number,
        description=sample.description,
        construction=sample.construction,
        structure=sample.structure,
        fibres=_fibres(sample),
        weight_gsm=sample.weight_gsm,
        width_cm=sample.width_cm,
        colour_names=list(sample.colour_names or []),
        supplier=sample.supplier,
        tags=sorted(t.tag for t in sample.tags),
        extra=dict(sample.extra or {}),
        source=sample.source,
        created_at=sample.created_at,
        updated_at=sample.updated_at,
        physical=schemas.Physical(
            width_mm=sample.width_mm, height_mm=sample.height_mm, pixel_size_mm=sample.pixel_size_mm,
            width_px=sample.width_px, height_px=sample.height_px,
        ),
        repeat=repeat,
        colour=schemas.Colour(
            family=sample.colour_family,
            dominant=[schemas.DominantColour.model_validate(c) for c in sample.dominant_colours or []],
        ),
        capture=schemas.CaptureInfo.model_validate(capture),
        files=files,
        links=schemas.SampleLinks(
            self=self_url,
            similar_surface=f"{self_url}/similar?by=surface",
            similar_colour=f"{self_url}/similar?by=color",
            thumbnail=files["thumbnail"].url if "thumbnail" in files else None,
        ),
    )


def sample_summary(request: Request, card: SampleCard, *, distance: float | None = None) -> schemas.SampleSummary:
    base = root(request)
    thumbnail = (
        f"{base}{FILES_PREFIX}/{card.thumbnail_digest}.{card.thumbnail_extension}" if card.thumbnail_digest else None
    )
    return schemas.SampleSummary(
        id=card.id,
        name=card.name,
        construction=card.construction,
        structure=card.structure,
        fibres=[schemas.FibrePart(fibre=f.fibre, percent=f.percent) for f in card.fibres],
        colour=schemas.SummaryColour(family=card.colour_family, hex=card.colour_hex),
        weight_gsm=card.weight_gsm,
        thumbnail=thumbnail,
        colour_distance=None if distance is None or not math.isfinite(distance) else round(distance, 3),
        links=schemas.SummaryLinks(self=sample_url(base, card.id)),
    )


def similar_sample(request: Request, card: SampleCard, score: float) -> schemas.SimilarSample:
    summary = sample_summary(request, card)
    return schemas.SimilarSample(**summary.model_dump(), score=round(float(score), 6))


def facets(
    raw: Mapping[str, Sequence[tuple[str, int]]],
    selected: Mapping[str, Sequence[str]],
    ranges: Mapping[str, float],
    buckets: Sequence[tuple[float, float, str]],
) -> dict[str, schemas.Facet]:
    """The search's facet counts with what is selected marked (weight buckets with their bounds)."""
    result: dict[str, schemas.Facet] = {}
    bounds = {label: (low, high) for low, high, label in buckets}
    for name, values in raw.items():
        chosen = {v.lower() for v in selected.get(name, ())}
        items = []
        for value, count in values:
            if name == "weight":
                low, high = bounds.get(value, (None, None))
                picked = (
                    low is not None
                    and high is not None  # both are None or neither (an unknown bucket)
                    and ("weight_min" in ranges or "weight_max" in ranges)
                    and ranges.get("weight_min", -math.inf) <= low
                    and high <= ranges.get("weight_max", math.inf)
                )
                items.append(schemas.FacetValue(value=value, count=count, selected=bool(picked), min=low, max=high))
            else:
                items.append(schemas.FacetValue(value=value, count=count, selected=value.lower() in chosen))
        result[name] = schemas.Facet(parameter="weight_min/weight_max" if name == "weight" else name, values=items)
    return result


def page_links(request: Request, *, page: int, pages: int) -> schemas.PageLinks:
    """Links to this page and its neighbours: the same query with ``page`` changed."""
    path = request.url.path  # already holds the root path
    params = [(k, v) for k, v in request.query_params.multi_items() if k != "page"]

    def at(number: int) -> str:
        query = urlencode([*params, ("page", str(number))] if number != 1 else params)
        return f"{path}?{query}" if query else path

    current = urlencode(request.query_params.multi_items())
    return schemas.PageLinks(
        self=f"{path}?{current}" if current else path,
        first=at(1),
        last=at(pages) if pages else None,
        next=at(page + 1) if page < pages else None,
        prev=at(min(page - 1, pages)) if page > 1 and pages else None,
    )
