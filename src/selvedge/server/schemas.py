"""The API's request and response bodies (pydantic), as the OpenAPI schema documents them.

Every success is an envelope ``{"data": ..., "meta": {...}}`` (lists add
``"links"``); every failure is :class:`ErrorBody`.  URLs in bodies are
root-relative paths (``/api/samples/…``, ``/files/<sha256>.png``); file URLs
are content-addressed, so they never change and can be cached forever.
"""

from __future__ import annotations

from datetime import datetime, timezone
from typing import Annotated, Any, Generic, TypeVar

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_serializer

DataT = TypeVar("DataT")
MetaT = TypeVar("MetaT")


def _utc(moment: datetime) -> datetime:
    """In UTC with its offset: the database keeps UTC, SQLite hands it back without an offset."""
    return moment.replace(tzinfo=timezone.utc) if moment.tzinfo is None else moment.astimezone(timezone.utc)


#: A moment as the API writes it: RFC 3339 in UTC with the offset spelled ``Z`` (``2026-12-17T10:58:45.724563Z``).
Timestamp = Annotated[
    datetime,
    AfterValidator(_utc),
    Field(description="RFC 3339 date-time in UTC (`Z`).", examples=["2026-12-17T10:58:45.724563Z"]),
]


# --------------------------------------------------------------------------- envelope and errors


class Envelope(BaseModel, Generic[DataT, MetaT]):
    """Every successful response: the payload under ``data``, facts about it under ``meta``."""

    data: DataT
    meta: MetaT


class EmptyMeta(BaseModel):
    """No facts about this payload."""

    model_config = ConfigDict(extra="forbid")


class ErrorDetail(BaseModel):
    status: int = Field(description="The HTTP status, repeated.", examples=[400])
    code: str = Field(
        description=(
            "Machine-readable reason: not_found, unknown_filter, invalid_value, validation_error, unauthorized "
            "(no token), invalid_token, token_expired, payload_too_large, unsupported_media_type, bad_upload, "
            "bad_capture, bad_import, cannot_export, method_not_allowed, internal_error."
        ),
        examples=["unknown_filter"],
    )
    message: str = Field(description="One sentence that says what went wrong and what to fix.")
    detail: Any | None = Field(None, description="Optional structured detail (e.g. each validation error).")


class ErrorBody(BaseModel):
    """Every error response."""

    error: ErrorDetail

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {"error": {"status": 400, "code": "unknown_filter",
                           "message": "Unknown filter 'colour'; known filters: q, construction, …",
                           "detail": {"parameter": "colour", "known": ["q", "construction"]}}}
            ]
        }
    )


# --------------------------------------------------------------------------- sample parts


class FibrePart(BaseModel):
    fibre: str = Field(description="U3M fibre name (see /api/vocabulary).", examples=["Cotton"])
    percent: float = Field(description="Share of the fibre, percent; the parts add up to 100.", examples=[95])


class Physical(BaseModel):
    width_mm: float | None = Field(description="Width of the captured area, mm.")
    height_mm: float | None = Field(description="Height of the captured area, mm.")
    pixel_size_mm: float | None = Field(description="Size of one map pixel on the swatch, mm.")
    width_px: int = Field(description="Map width, pixels.")
    height_px: int = Field(description="Map height, pixels.")


class Repeat(BaseModel):
    x_mm: float | None = Field(description="Seamless tile width, mm.")
    y_mm: float | None = Field(description="Seamless tile height, mm.")


class DominantColour(BaseModel):
    hex: str = Field(description="sRGB hex of the colour.", examples=["#1f2a44"])
    lab: list[float] = Field(description="CIELAB (D65) of the colour, [L, a, b].")
    weight: float = Field(description="Fraction of the sample's area in this colour.")
    family: str | None = Field(None, description="Colour family (a coarse name such as blue, red, neutral).")
    name: str | None = Field(None, description="The colour's name: the nearest in CIELAB in the cited colour-name "
                                               "list (see GET /api/vocabulary).")


class Colour(BaseModel):
    family: str | None = Field(description="Colour family of the dominant colour.")
    dominant: list[DominantColour] = Field(description="Dominant colours, largest first.")


class CaptureInfo(BaseModel):
    """How the maps were made (from the capture's record)."""

    model_config = ConfigDict(extra="allow")

    method: str | None = Field(None, description="Photometric-stereo solver: ls or robust.")
    integration: str | None = Field(None, description="Height integration: fc, dct or masked.")
    statistics: dict[str, Any] | None = Field(None, description="Residual, shadowed / highlight / saturated fractions…")
    lights: list[Any] | None = Field(None, description="The lights the capture used.")
    warnings: list[str] | None = Field(None, description="Warnings the capture raised.")


class ShadingMaterial(BaseModel):
    """Shading beyond Lambert, fitted once per sample at ingest from the capture's photographs.

    The model (``selvedge-shading-1``, :mod:`selvedge.capture.material`): a white specular lobe
    ``specular · max(0, n·h)^shininess``, stretched along ``anisotropy_angle`` by ``anisotropy`` (the
    Ashikhmin–Shirley exponent, strength as in glTF's KHR_materials_anisotropy), and the Charlie sheen of
    three.js / KHR_materials_sheen with ``sheen_colour`` and ``sheen_roughness``, all on the scale of the
    albedo.  A lobe the photographs do not show significantly has weight 0 and null shape parameters.
    """

    model: str = Field(description="Name and version of the shading model the parameters belong to.",
                       examples=["selvedge-shading-1"])
    specular: float = Field(description="Weight of the white specular highlight, in the albedo's linear units "
                                        "(0: none found).", examples=[0.25])
    shininess: float | None = Field(None, description="Blinn-Phong power of the highlight (across the anisotropy "
                                                      "direction); null without a highlight.", examples=[50.0])
    roughness: float | None = Field(None, description="The same as a perceptual (glTF) roughness, "
                                                      "sqrt(sqrt(2 / (shininess + 2))); null without a highlight.")
    anisotropy: float = Field(description="Strength of the highlight's stretch along anisotropy_angle, 0 (isotropic) "
                                          "to 1, as KHR_materials_anisotropy's anisotropyStrength.")
    anisotropy_angle: float | None = Field(None, description="Direction of the stretch in the image plane, degrees "
                                                             "in [0, 180) counter-clockwise from the image's +x "
                                                             "(right); null when isotropic.")
    sheen_colour: list[float] = Field(description="Linear RGB sheen colour (KHR_materials_sheen's sheenColorFactor); "
                                                  "zeros: no sheen found.", examples=[[0.5, 0.45, 0.4]])
    sheen_roughness: float | None = Field(None, description="Sheen roughness in (0, 1] (sheenRoughnessFactor); null "
                                                            "without sheen.")
    pixels: int = Field(description="Pixels the fit pooled.")
    observations: int = Field(description="Pixel-and-light observations the fit used (lit, unsaturated, unshadowed).")
    rms_lambert: float = Field(description="RMS of photograph − albedo · max(0, n·l) over those observations, "
                                           "linear units.")
    rms: float = Field(description="RMS that remains after the fit (about the image noise when the model fits).")


class FileLink(BaseModel):
    url: str = Field(description="Content-addressed URL of the file (immutable, cacheable).",
                     examples=["/files/9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08.png"])
    media_type: str = Field(examples=["image/png"])
    width: int | None = Field(None, description="Image width, pixels.")
    height: int | None = Field(None, description="Image height, pixels.")
    bytes: int = Field(description="File size, bytes.")


class SampleLinks(BaseModel):
    self: str = Field(description="This sample.")
    similar_surface: str = Field(description="Samples with a similar relief.")
    similar_colour: str = Field(description="Samples with a similar colour.")
    thumbnail: str | None = Field(None, description="A small relit preview (JPEG).")
    downloads: str = Field(description="The sample's download files and exports, with their sizes.")


class SummaryColour(BaseModel):
    family: str | None = None
    hex: str | None = Field(None, description="sRGB hex of the dominant colour.")
    name: str | None = Field(None, description="Name of the dominant colour (the nearest in CIELAB in the cited "
                                               "colour-name list; see GET /api/vocabulary).")


class SummaryLinks(BaseModel):
    self: str


# --------------------------------------------------------------------------- samples


class LicenceInfo(BaseModel):
    id: str = Field(description="SPDX licence identifier (LicenseRef-Proprietary: all rights reserved).",
                    examples=["CC-BY-4.0"])
    name: str = Field(description="The licence's name.")
    url: str | None = Field(None, description="Where the licence's text is.")


class Rights(BaseModel):
    """Under what licence the sample's maps and photographs are shared."""

    licence: LicenceInfo
    inherited: bool = Field(description="True when the licence is the catalogue's default (the sample has none of "
                                        "its own).")


class ColourwayLink(BaseModel):
    """Another colourway of the same article."""

    id: str
    name: str
    article_number: str | None = None
    colour: SummaryColour
    thumbnail: str | None = Field(None, description="URL of the thumbnail (JPEG).")
    linked: bool = Field(description="True when linked by hand (else: the same article number).")
    links: SummaryLinks


class SamplePublicBase(BaseModel):
    """What every sample body has besides its metadata fields (those come from the field registry)."""

    id: str = Field(description="Sample id (UUID).")
    extra: dict[str, Any] = Field(description="Other metadata, key: value.")
    created_at: Timestamp
    updated_at: Timestamp
    physical: Physical
    repeat: Repeat | None = Field(description="The seamless repeat tile, when one was found.")
    seamless: bool = Field(description="Whether the maps tile seamlessly (a repeat was found and the maps cut to it).")
    colour: Colour
    rights: Rights
    colourways: list[ColourwayLink] = Field(description="The same article in other colours, linked both ways.")
    capture: CaptureInfo
    material: ShadingMaterial | None = Field(
        None, description="Specular, anisotropy and sheen fitted from the capture's photographs; null for samples "
                          "stored before it was fitted and for imported maps.")
    files: dict[str, FileLink] = Field(
        description=(
            "Files by role: map/albedo, map/normal, map/height, map/height-float, map/gloss, map/confidence, "
            "web/albedo, web/normal (and @size levels), tile/*, thumbnail, photo/original/NN, photo/web/NN, "
            "capture/record, capture/report."
        )
    )
    links: SampleLinks


class SampleSummaryBase(BaseModel):
    """What every result card has besides its card fields (those come from the field registry)."""

    id: str
    colour: SummaryColour
    thumbnail: str | None = Field(description="URL of the thumbnail (JPEG).")
    colour_distance: float | None = Field(
        None, description="CIEDE2000 distance to the searched colour (only with a color search)."
    )
    links: SummaryLinks


class SampleMeta(BaseModel):
    """For a write: whether a sample was created (false: that capture was already in) and capture warnings."""

    model_config = ConfigDict(extra="forbid")

    created: bool | None = Field(None, description="Uploads: false when the same capture was already in.")
    warnings: list[str] | None = Field(None, description="Uploads: warnings the capture raised.")

    @model_serializer(mode="wrap")
    def _drop_unset(self, handler):
        return {k: v for k, v in handler(self).items() if v is not None}


# --------------------------------------------------------------------------- lists


class FacetValue(BaseModel):
    value: str = Field(description="The value to filter on (for weight, the bucket's label).")
    label: str = Field(description="The value as people read it (a care code's sentence, a country's name).")
    count: int = Field(description="Samples the search would give with this value chosen.")
    selected: bool = Field(description="Whether the current search filters on this value.")
    min: float | None = Field(None, description="Range facets: lower bound (inclusive).")
    max: float | None = Field(None, description="Range facets: upper bound (exclusive).")


class Facet(BaseModel):
    parameter: str = Field(description="The query parameter that filters on this facet (weight: weight_min/weight_max).")
    label: str = Field(description="The facet's name as people read it.")
    values: list[FacetValue]


class PageMeta(BaseModel):
    total: int = Field(description="Samples matching the search.")
    page: int = Field(description="This page, from 1.")
    per_page: int
    pages: int = Field(description="Number of pages (0 when nothing matched).")
    sort: str = Field(description="The order used.")
    query: dict[str, list[str]] = Field(description="The search's parameters as received.")
    suggestion: str | None = Field(None, description="When nothing matched: the nearest query that finds samples "
                                                     "(a typo corrected), to offer as 'Did you mean …?'.")
    facets: dict[str, Facet] | None = Field(
        None, description="Facet counts (disjunctive: each facet counted with every other filter applied)."
    )


class PageLinks(BaseModel):
    self: str
    first: str
    last: str | None
    next: str | None
    prev: str | None


class SimilarMeta(BaseModel):
    sample_id: str
    by: str = Field(description="surface or color.")
    limit: int
    count: int


# --------------------------------------------------------------------------- service


class Health(BaseModel):
    status: str = Field(examples=["ok"])
    version: str
    samples: int = Field(description="Samples in the catalogue.")


class HealthResponse(Envelope[Health, EmptyMeta]):
    """The server is up and its catalogue readable."""


class WeightBucket(BaseModel):
    label: str
    min: float
    max: float


class VocabularyTerm(BaseModel):
    value: str = Field(description="What the API stores and filters on.")
    label: str = Field(description="What people read.")
    group: str | None = Field(None, description="A heading for long lists (care: washing, bleaching...).")


class FieldInfo(BaseModel):
    """One metadata field as the field registry declares it."""

    name: str
    label: str
    help: str
    kind: str = Field(description="text, number, choice, list or fibres.")
    unit: str | None = None
    bounds: list[float] | None = Field(None, description="Numbers: [lowest, highest].")
    facet: str | None = Field(None, description="The filter parameter of GET /api/samples, when it is a facet.")
    range: list[str] | None = Field(None, description="The range parameters ([min, max]), when it is a range filter.")
    buckets: list[WeightBucket] = Field(default_factory=list, description="Range facets: the counted buckets.")
    text: bool = Field(description="Whether full-text search looks in it.")
    card: bool = Field(description="Whether result cards show it.")
    editable: bool
    values: list[VocabularyTerm] | None = Field(None, description="Its vocabulary, when it has one.")


class ColourNameSource(BaseModel):
    title: str
    url: str | None = None
    licence: str | None = None
    entries: int


class Vocabulary(BaseModel):
    fields: list[FieldInfo] = Field(description="Every metadata field: what the forms, facets and URL state are "
                                                "built from.")
    constructions: list[str] = Field(description="U3M material types (construction).")
    structures: list[str] = Field(description="U3M constructions (structure).")
    fibres: list[str] = Field(description="Fibre names.")
    colour_families: list[str]
    colour_names: ColourNameSource | None = Field(None, description="The colour-name list colours are named from.")
    default_licence: LicenceInfo = Field(description="The catalogue's default licence.")
    filters: list[str] = Field(description="Query parameters GET /api/samples takes.")
    facets: list[str]
    sorts: list[str]
    weight_buckets: list[WeightBucket]
    max_per_page: int


class VocabularyResponse(Envelope[Vocabulary, EmptyMeta]):
    """Controlled vocabularies and search parameters, for forms and filters."""
