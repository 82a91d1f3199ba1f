"""Search: full text, facet filters with counts, colour, and similar samples.

:func:`parse_query` turns name → values parameters (from a URL query or the
command line; nothing here knows HTTP) into a :class:`SearchQuery`;
:func:`search` runs it.  Filters on different facets AND together, values
of one facet OR together.  Facet counts are disjunctive: each facet is
counted with every filter applied except its own, so the other values of a
facet stay visible with how many samples choosing them would give.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np
from sqlalchemy import Select, and_, case, func, select, text
from sqlalchemy.orm import Session, selectinload

from selvedge.catalogue import descriptors, fts
from selvedge.catalogue.models import Sample, SampleFibre, SampleTag
from selvedge.errors import InputError

#: Facets: the filter name and what it filters on.
FACETS = ("construction", "structure", "fibre", "colour_family", "supplier", "tag", "source", "weight")
LIST_FILTERS = ("construction", "structure", "fibre", "colour_family", "supplier", "tag", "source")
RANGE_FILTERS = ("weight_min", "weight_max", "width_min", "width_max")
OTHER_PARAMETERS = ("q", "color", "sort", "page", "per_page", "facets")
FILTER_NAMES = (*LIST_FILTERS, *RANGE_FILTERS, *OTHER_PARAMETERS)
SORTS = ("relevance", "name", "-name", "created", "-created", "weight", "-weight", "colour")
#: Weight facet buckets, g/m².
WEIGHT_BUCKETS = ((0, 100, "under 100"), (100, 200, "100–200"), (200, 300, "200–300"), (300, 400, "300–400"),
                  (400, 100_000, "400 and over"))
MAX_PER_PAGE = 100
MAX_VALUES = 50
_HEX = re.compile(r"^#?([0-9a-fA-F]{6})$")


@dataclass(frozen=True)
class SearchQuery:
    q: str | None = None
    filters: dict[str, tuple[str, ...]] = field(default_factory=dict)
    ranges: dict[str, float] = field(default_factory=dict)
    colour_lab: tuple[float, float, float] | None = None
    colour_hex: str | None = None
    sort: str | None = None
    page: int = 1
    per_page: int = 24
    facets: bool = True


@dataclass
class SearchResult:
    items: list[Sample]
    total: int
    facets: dict[str, list[tuple[str, int]]]
    distances: dict[str, float]
    query: SearchQuery


def _one(name: str, values: list[str]) -> str:
    if len(values) != 1:
        raise InputError(f"{name} takes one value, got {len(values)}")
    return values[0].strip()


def _number(name: str, values: list[str]) -> float:
    raw = _one(name, values)
    try:
        value = float(raw)
    except ValueError:
        raise InputError(f"{name} must be a number, got {raw!r}") from None
    if not np.isfinite(value) or value < 0:
        raise InputError(f"{name} must be a non-negative number, got {raw!r}")
    return value


def _integer(name: str, values: list[str], low: int, high: int) -> int:
    raw = _one(name, values)
    if not raw.isdigit() or not low <= int(raw) <= high:
        raise InputError(f"{name} must be a whole number from {low} to {high}, got {raw!r}")
    return int(raw)


def parse_query(params: Mapping[str, Iterable[str]] | Iterable[tuple[str, str]]) -> SearchQuery:
    """A :class:`SearchQuery` from parameters (a mapping of lists, or (name, value) pairs).

    Raises
    ------
    InputError
        An unknown parameter, or a value that does not fit its parameter.
    """
    grouped: dict[str, list[str]] = {}
    pairs = ((k, v) for k, values in params.items() for v in values) if isinstance(params, Mapping) else params
    for key, value in pairs:
        grouped.setdefault(key, []).append(value)
    unknown = [k for k in grouped if k not in FILTER_NAMES]
    if unknown:
        raise InputError(f"unknown filter {unknown[0]!r}; known: {', '.join(FILTER_NAMES)}")
    filters: dict[str, tuple[str, ...]] = {}
    for name in LIST_FILTERS:
        values = [v.strip() for v in grouped.get(name, []) if v.strip()]
        if len(values) > MAX_VALUES:
            raise InputError(f"{name} has {len(values)} values; the limit is {MAX_VALUES}")
        if values:
            filters[name] = tuple(v.lower() if name == "tag" else v for v in values)
    ranges = {name: _number(name, grouped[name]) for name in RANGE_FILTERS if name in grouped}
    for low, high in (("weight_min", "weight_max"), ("width_min", "width_max")):
        if low in ranges and high in ranges and ranges[low] > ranges[high]:
            raise InputError(f"{low} ({ranges[low]:g}) is above {high} ({ranges[high]:g}); swap them")
    colour_lab = colour_hex = None
    if "color" in grouped:
        raw = _one("color", grouped["color"])
        match = _HEX.match(raw)
        if not match:
            raise InputError(f"color must be a hex colour like 1f3a5f or #1f3a5f, got {raw!r}")
        colour_hex = "#" + match.group(1).lower()
        colour_lab = tuple(float(v) for v in descriptors.hex_to_lab(colour_hex))
    sort = None
    if "sort" in grouped:
        sort = _one("sort", grouped["sort"])
        if sort not in SORTS:
            raise InputError(f"sort {sort!r} is not known; use one of {', '.join(SORTS)}")
        if sort == "colour" and colour_lab is None:
            raise InputError("sort=colour needs a color to sort by")
    q = " ".join(grouped["q"]).strip() if "q" in grouped else None
    if q and len(q) > 200:
        raise InputError("q is longer than 200 characters")
    facets_flag = True
    if "facets" in grouped:
        raw = _one("facets", grouped["facets"]).lower()
        if raw not in ("true", "false", "1", "0"):
            raise InputError(f"facets must be true or false, got {raw!r}")
        facets_flag = raw in ("true", "1")
    return SearchQuery(
        q=q or None,
        filters=filters,
        ranges=ranges,
        colour_lab=colour_lab,
        colour_hex=colour_hex,
        sort=sort,
        page=_integer("page", grouped["page"], 1, 100_000) if "page" in grouped else 1,
        per_page=_integer("per_page", grouped["per_page"], 1, MAX_PER_PAGE) if "per_page" in grouped else 24,
        facets=facets_flag,
    )


def _conditions(query: SearchQuery, *, skip: str | None = None) -> list:
    """WHERE clauses for the query's filters, leaving out facet ``skip``."""
    clauses = []
    columns = {"construction": Sample.construction, "structure": Sample.structure,
               "colour_family": Sample.colour_family, "supplier": Sample.supplier, "source": Sample.source}
    for name, values in query.filters.items():
        if name == skip:
            continue
        if name in columns:
            clauses.append(columns[name].in_(values))
        elif name == "fibre":
            clauses.append(Sample.id.in_(select(SampleFibre.sample_id).where(SampleFibre.fibre.in_(values))))
        elif name == "tag":
            clauses.append(Sample.id.in_(select(SampleTag.sample_id).where(SampleTag.tag.in_(values))))
    if skip != "weight":
        if "weight_min" in query.ranges:
            clauses.append(Sample.weight_gsm >= query.ranges["weight_min"])
        if "weight_max" in query.ranges:
            clauses.append(Sample.weight_gsm <= query.ranges["weight_max"])
    if "width_min" in query.ranges:
        clauses.append(Sample.width_cm >= query.ranges["width_min"])
    if "width_max" in query.ranges:
        clauses.append(Sample.width_cm <= query.ranges["width_max"])
    return clauses


def _text_match(session: Session, query: SearchQuery):
    """A subquery (sample_id, rank) of full-text matches, or None without q."""
    if not query.q:
        return None
    matched = fts.match(session, query.q)
    if matched is None:
        return None
    sql, params = matched
    return text(sql).bindparams(**params).columns(sample_id=Sample.id.type, rank=Sample.weight_gsm.type).subquery("fts")


def _base(session: Session, query: SearchQuery, *, skip: str | None = None, columns=None) -> Select:
    statement = select(*(columns if columns is not None else (Sample.id,)))
    matches = _text_match(session, query)
    if query.q and matches is None:  # a query of punctuation only matches nothing
        return statement.where(False)
    if matches is not None:
        statement = statement.join(matches, matches.c.sample_id == Sample.id)
    clauses = _conditions(query, skip=skip)
    return statement.where(and_(*clauses)) if clauses else statement


def _colour_distance_sql(lab: tuple[float, float, float]):
    l0, a0, b0 = lab
    return (Sample.colour_l - l0) * (Sample.colour_l - l0) + (Sample.colour_a - a0) * (Sample.colour_a - a0) + (
        Sample.colour_b - b0
    ) * (Sample.colour_b - b0)


def _facet_counts(session: Session, query: SearchQuery) -> dict[str, list[tuple[str, int]]]:
    facets: dict[str, list[tuple[str, int]]] = {}
    simple = {"construction": Sample.construction, "structure": Sample.structure,
              "colour_family": Sample.colour_family, "supplier": Sample.supplier, "source": Sample.source}
    for name, column in simple.items():
        statement = _base(session, query, skip=name, columns=(column, func.count())).where(column.is_not(None))
        rows = session.execute(statement.group_by(column).order_by(func.count().desc(), column)).all()
        facets[name] = [(str(value), int(count)) for value, count in rows]
    for name, table, column in (("fibre", SampleFibre, SampleFibre.fibre), ("tag", SampleTag, SampleTag.tag)):
        ids = _base(session, query, skip=name).subquery()
        statement = (
            select(column, func.count(func.distinct(table.sample_id)))
            .join(ids, ids.c.id == table.sample_id)
            .group_by(column)
            .order_by(func.count(func.distinct(table.sample_id)).desc(), column)
        )
        facets[name] = [(str(value), int(count)) for value, count in session.execute(statement).all()]
    bucket = case(*[(and_(Sample.weight_gsm >= lo, Sample.weight_gsm < hi), label) for lo, hi, label in WEIGHT_BUCKETS])
    statement = _base(session, query, skip="weight", columns=(bucket, func.count())).where(Sample.weight_gsm.is_not(None))
    counts = dict(session.execute(statement.group_by(bucket)).all())
    facets["weight"] = [(label, int(counts[label])) for _, _, label in WEIGHT_BUCKETS if counts.get(label)]
    return facets


def search(session: Session, query: SearchQuery) -> SearchResult:
    """Run a search: one page of samples, the total, facet counts and colour distances."""
    statement = _base(session, query)
    total = int(session.scalar(select(func.count()).select_from(statement.subquery())) or 0)
    ordered = _base(session, query, columns=(Sample.id,))
    sort = query.sort or ("colour" if query.colour_lab else "relevance" if query.q else "-created")
    if sort == "colour" or (sort == "relevance" and query.colour_lab and not query.q):
        ordered = ordered.where(Sample.colour_l.is_not(None)).order_by(_colour_distance_sql(query.colour_lab), Sample.id)
    elif sort == "relevance" and query.q:
        ordered = ordered.order_by(text("fts.rank"), Sample.name)  # the join _base added carries the rank
    elif sort in ("name", "-name"):
        ordered = ordered.order_by(Sample.name.desc() if sort == "-name" else Sample.name, Sample.id)
    elif sort in ("weight", "-weight"):
        column = Sample.weight_gsm.desc() if sort == "-weight" else Sample.weight_gsm
        ordered = ordered.order_by(Sample.weight_gsm.is_(None), column, Sample.id)
    else:
        ordered = ordered.order_by(Sample.created_at.desc() if sort != "created" else Sample.created_at, Sample.id)
    ordered = ordered.offset((query.page - 1) * query.per_page).limit(query.per_page)
    ids = list(session.scalars(ordered).all())
    rows = session.scalars(
        select(Sample).where(Sample.id.in_(ids)).options(selectinload(Sample.fibres), selectinload(Sample.tags),
                                                          selectinload(Sample.files))
    ).all()
    by_id = {s.id: s for s in rows}
    items = [by_id[i] for i in ids if i in by_id]
    distances = {}
    if query.colour_lab is not None:
        target = np.array(query.colour_lab)
        for sample in items:
            distances[sample.id] = nearest_colour_distance(target, sample.dominant_colours)
    facets = _facet_counts(session, query) if query.facets else {}
    return SearchResult(items=items, total=total, facets=facets, distances=distances, query=query)


def nearest_colour_distance(lab: np.ndarray, dominant: list[dict]) -> float:
    """CIEDE2000 from ``lab`` to the nearest of a sample's dominant colours (weight ≥ 10 %)."""
    colours = [d["lab"] for d in dominant if d.get("weight", 0) >= 0.1] or [d["lab"] for d in dominant]
    if not colours:
        return float("inf")
    return float(np.min(descriptors.delta_e(np.asarray(colours, float), np.asarray(lab, float)[None])))


class _DescriptorIndex:
    """All samples' surface descriptors as one matrix, reloaded when the catalogue changes."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._key: tuple | None = None
        self.ids: list[str] = []
        self.matrix = np.zeros((0, 0), np.float32)

    def load(self, session: Session) -> None:
        key = (session.get_bind().url.render_as_string(), *session.execute(
            select(func.count(Sample.id), func.max(Sample.created_at))
        ).one())
        with self._lock:
            if key == self._key:
                return
            rows = session.execute(
                select(Sample.id, Sample.surface_descriptor).where(Sample.surface_descriptor.is_not(None))
            ).all()
            self.ids = [r[0] for r in rows]
            self.matrix = (
                np.stack([np.frombuffer(r[1], np.float32) for r in rows]) if rows else np.zeros((0, 0), np.float32)
            )
            self._key = key


_surface_index = _DescriptorIndex()


def similar(session: Session, *, sample_id: str, by: str = "surface", limit: int = 12) -> list[tuple[Sample, float]]:
    """Samples most alike ``sample_id`` by relief (``surface``) or colour (``color``), best first.

    Scores: cosine similarity of surface descriptors (1 = identical relief);
    for colour, the CIEDE2000 distance between dominant colours (0 = same).
    """
    if by not in ("surface", "color", "colour"):
        raise InputError(f"by must be surface or color, got {by!r}")
    if not 1 <= limit <= MAX_PER_PAGE:
        raise InputError(f"limit must be from 1 to {MAX_PER_PAGE}, got {limit}")
    sample = session.get(Sample, sample_id)
    if sample is None:
        return []
    if by == "surface":
        _surface_index.load(session)
        if sample.surface_descriptor is None or sample_id not in _surface_index.ids:
            return []
        vector = np.frombuffer(sample.surface_descriptor, np.float32)
        scores = descriptors.surface_similarity(_surface_index.matrix, vector)
        order = np.argsort(-scores)
        ranked = [(_surface_index.ids[i], float(scores[i])) for i in order if _surface_index.ids[i] != sample_id]
    else:
        rows = session.execute(select(Sample.id, Sample.dominant_colours).where(Sample.id != sample_id)).all()
        ranked = sorted(
            ((rid, descriptors.colour_distance(sample.dominant_colours, colours)) for rid, colours in rows),
            key=lambda item: item[1],
        )
    top = ranked[:limit]
    loaded = {s.id: s for s in session.scalars(
        select(Sample).where(Sample.id.in_([i for i, _ in top])).options(
            selectinload(Sample.fibres), selectinload(Sample.tags), selectinload(Sample.files))
    ).all()}
    return [(loaded[i], score) for i, score in top if i in loaded]
