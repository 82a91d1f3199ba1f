"""Catalogue rows to API bodies: samples, summaries, file URLs, facets and page links."""

from __future__ import annotations

import math
from typing import Any
from collections.abc import Mapping, Sequence
from urllib.parse import urlencode

from fastapi import Request

from pydantic import BaseModel

from selvedge.catalogue import colournames, licences
from selvedge.catalogue.fields import FIELDS, Bucket, Field, FieldRegistry
from selvedge.catalogue.index import CatalogueIndex, SampleCard
from selvedge.catalogue.models import Sample, SampleFile
from selvedge.catalogue.rows import sample_fields
from selvedge.server import schemas
from selvedge.server.field_schemas import schemas_for

FILES_PREFIX = "/files"
#: Roles of the files made for downloads (per-map levels, texture parts): GET …/downloads lists them.
DOWNLOAD_PREFIX = "download/"
SAMPLES_PREFIX = "/api/samples"


#: :func:`root` of an app served at the root of its host (no proxy prefix).
ROOT_BASE = ""


def root(request: Request) -> str:
    """The path the app is mounted at ('' at the root), so links work behind a proxy prefix."""
    return str(request.scope.get("root_path", "")).rstrip("/")


def file_url(base: str, item: SampleFile) -> str:
    return f"{base}{FILES_PREFIX}/{item.digest}.{item.extension}"


def sample_url(base: str, sample_id: str) -> str:
    return f"{base}{SAMPLES_PREFIX}/{sample_id}"


def _thumbnail(base: str, sample: Sample) -> str | None:
    found = next((f for f in sample.files if f.role == "thumbnail"), None)
    return file_url(base, found) if found is not None else None


def _named(colours: Sequence[Mapping]) -> list[dict]:
    """Dominant colours with their names (named now when stored before colours had names)."""
    named: list[dict] = [dict(c) for c in colours or []]
    missing = [c for c in named if not c.get("name") and c.get("lab")]
    if missing:
        for colour, name in zip(missing, colournames.colour_names([c["lab"] for c in missing]), strict=True):
            colour["name"] = name
    return named


def _summary_colour(family: str | None, colours: Sequence[Mapping]) -> schemas.SummaryColour:
    first = colours[0] if colours else None
    return schemas.SummaryColour(family=family, hex=first.get("hex") if first else None,
                                 name=first.get("name") if first else None)


def _colourway(base: str, other: Sample, linked: bool) -> schemas.ColourwayLink:
    return schemas.ColourwayLink(
        id=other.id, name=other.name, article_number=other.article_number,
        colour=_summary_colour(other.colour_family, _named(other.dominant_colours or [])[:1]),
        thumbnail=_thumbnail(base, other), linked=linked, links=schemas.SummaryLinks(self=sample_url(base, other.id)))


def _material(sample: Sample) -> schemas.ShadingMaterial | None:
    """The sample's fitted shading parameters (None: fitted before 0007, imported, or unreadable)."""
    value = getattr(sample, "material", None)
    if not isinstance(value, dict):
        return None
    try:
        return schemas.ShadingMaterial.model_validate(value)
    except ValueError:
        return None


def sample_public(request: Request, sample: Sample, *, registry: FieldRegistry = FIELDS, default_licence: str = "",
                  colourways: Sequence[tuple[Sample, bool]] = ()) -> BaseModel:
    """The API body of one sample (the registry's fields, its files, rights and colourways)."""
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
        if not item.role.startswith(DOWNLOAD_PREFIX)  # listed with their sizes by /downloads
    }
    repeat = None
    if sample.repeat_x_mm is not None or sample.repeat_y_mm is not None:
        repeat = schemas.Repeat(x_mm=sample.repeat_x_mm, y_mm=sample.repeat_y_mm)
    own = sample_fields(sample, registry=registry, editable_only=False)
    licence, inherited = licences.effective_licence(sample.licence, default_licence or licences.DEFAULT)
    return schemas_for(registry).public(
        **{spec.name: own[spec.name] for spec in registry.fields},
        id=sample.id,
        extra=own["extra"],
        created_at=sample.created_at,
        updated_at=sample.updated_at,
        physical=schemas.Physical(
            width_mm=sample.width_mm, height_mm=sample.height_mm, pixel_size_mm=sample.pixel_size_mm,
            width_px=sample.width_px, height_px=sample.height_px,
        ),
        repeat=repeat,
        seamless=repeat is not None,
        colour=schemas.Colour(
            family=sample.colour_family,
            dominant=[schemas.DominantColour.model_validate(c) for c in _named(sample.dominant_colours or [])],
        ),
        rights=schemas.Rights(licence=schemas.LicenceInfo(**licence.as_dict()), inherited=inherited),
        colourways=[_colourway(base, other, linked) for other, linked in colourways],
        capture=schemas.CaptureInfo.model_validate(capture),
        material=_material(sample),
        files=files,
        links=schemas.SampleLinks(
            self=self_url,
            similar_surface=f"{self_url}/similar?by=surface",
            similar_colour=f"{self_url}/similar?by=color",
            thumbnail=files["thumbnail"].url if "thumbnail" in files else None,
            downloads=f"{self_url}/downloads",
        ),
    )


def sample_summary(request: Request, card: SampleCard, *, distance: float | None = None,
                   registry: FieldRegistry = FIELDS, score: float | None = None) -> BaseModel:
    """A result card as its model (``score``: a similar-samples card); the data is :func:`sample_summary_base`'s."""
    body = sample_summary_base(root(request), card, registry)
    if distance is not None and math.isfinite(distance):
        body["colour_distance"] = round(distance, 3)
    models = schemas_for(registry)
    return models.similar(**body, score=round(float(score), 6)) if score is not None else models.summary(**body)


def summary_data(base: str, card: SampleCard, per_sample: dict, registry: FieldRegistry) -> dict:
    """A result card as plain data, the shape of :func:`sample_summary` without ``colour_distance``;
    made once per card (``per_sample``: the index's, kept by its updates for unchanged samples) and
    shared by every answer."""
    own = per_sample.get(card.id)
    if own is None:
        own = per_sample.setdefault(card.id, {})
    found = own.get(("card", base))
    if found is None or found[0] is not card:
        found = own[("card", base)] = (card, sample_summary_base(base, card, registry))
    return found[1]


def prepare_cards(index: CatalogueIndex, *, base: str, registry: FieldRegistry) -> None:
    """Make :func:`summary_data` of every card of ``index`` not yet made (an update's changed samples; all,
    after a build): run by the index cache in its building thread."""
    made = index.per_sample
    for card in index.cards:
        if card.id not in made:  # after an update, only the samples it changed
            summary_data(base, card, made, registry)


def sample_summary_base(base: str, card: SampleCard, registry: FieldRegistry) -> dict:
    """A result card as plain data (the registry's card fields, colour, thumbnail, link; no distance)."""
    values: dict = {}
    for spec in registry.cards:
        value: Any = card.values.get(spec.name) if spec.name != "name" else card.name
        if spec.kind == "fibres":
            value = [{"fibre": f.fibre, "percent": f.percent} for f in value or ()]
        elif spec.multi:
            value = list(value or ())
        values[spec.name] = value
    return {
        "id": card.id, **values,
        "colour": _summary_colour(card.colour_family, card.dominant_colours[:1]).model_dump(),
        "thumbnail": f"{base}{FILES_PREFIX}/{card.thumbnail_digest}.{card.thumbnail_extension}"
        if card.thumbnail_digest else None,
        "colour_distance": None,
        "links": {"self": sample_url(base, card.id)},
    }


def facets_data(raw: Mapping[str, Sequence[tuple[str, int]]], selected: Mapping[str, Sequence[str]],
                ranges: Mapping[str, float], *, registry: FieldRegistry = FIELDS) -> dict[str, dict]:
    """The search's facet counts as :class:`schemas.Facet` data: what is selected marked, values labelled,
    range buckets with their bounds."""
    result: dict[str, dict] = {}
    by_range = {spec.range: spec for spec in registry.ranges if spec.buckets}
    for name, values in raw.items():
        if name in by_range:
            spec = by_range[name]
            buckets = {b.label: b for b in spec.buckets}
            items = [{"value": v, "label": v, "count": c, "selected": bool(_bucket_selected(buckets[v], spec, ranges)),
                      "min": buckets[v].low, "max": buckets[v].high} for v, c in values]
            low, high = spec.range_parameters or ("", "")
            result[name] = {"parameter": f"{low}/{high}", "label": spec.label, "values": items}
            continue
        spec = registry.by_facet[name]
        chosen = {v.lower() for v in selected.get(name, ())}
        labels = _labels(spec)
        result[name] = {"parameter": name, "label": spec.label, "values": [
            {"value": v, "label": labels.get(v) or labels.setdefault(v, spec.shown(v)), "count": c,
             "selected": v.lower() in chosen if chosen else False, "min": None, "max": None}
            for v, c in values]}
    return result


#: Facet value → label, per field: a search answer labels a few hundred values, the same ones each time.
_facet_labels: dict[int, tuple[Field, dict[str, str]]] = {}


def _labels(spec: Field) -> dict[str, str]:
    found = _facet_labels.get(id(spec))
    if found is None or found[0] is not spec:
        found = _facet_labels[id(spec)] = (spec, {})
    return found[1]


def similar_sample(request: Request, card: SampleCard, score: float, *, registry: FieldRegistry = FIELDS) -> BaseModel:
    return sample_summary(request, card, registry=registry, score=score)


def _bucket_selected(bucket: Bucket, spec: Field, ranges: Mapping[str, float]) -> bool:
    low, high = spec.range_parameters or ("", "")
    return ((low in ranges or high in ranges) and ranges.get(low, -math.inf) <= bucket.low
            and bucket.high <= ranges.get(high, math.inf))


def page_links_data(request: Request, *, page: int, pages: int) -> dict[str, str | None]:
    """Links to this page and its neighbours (:class:`schemas.PageLinks` data): the same query with ``page``
    changed."""
    path = request.url.path  # already holds the root path
    params = [(k, v) for k, v in request.query_params.multi_items() if k != "page"]

    def at(number: int) -> str:
        query = urlencode([*params, ("page", str(number))] if number != 1 else params)
        return f"{path}?{query}" if query else path

    current = urlencode(request.query_params.multi_items())
    return {
        "self": f"{path}?{current}" if current else path,
        "first": at(1),
        "last": at(pages) if pages else None,
        "next": at(page + 1) if page < pages else None,
        "prev": at(min(page - 1, pages)) if page > 1 and pages else None,
    }
