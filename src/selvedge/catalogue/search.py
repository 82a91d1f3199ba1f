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
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np
from sqlalchemy.orm import Session

from selvedge.catalogue import descriptors
from selvedge.catalogue.index import CatalogueIndex, SampleCard, current_index
from selvedge.catalogue.querytext import AnalysedQuery, analyse_query
from selvedge.catalogue.searchwords import query_vocabulary
from selvedge.catalogue.fields import FIELDS, Field, FieldRegistry
from selvedge.errors import InputError

OTHER_PARAMETERS = ("q", "color", "sort", "page", "per_page", "facets")
SORTS = ("relevance", "name", "-name", "created", "-created", "weight", "-weight", "colour")


def list_filters(registry: FieldRegistry = FIELDS) -> tuple[str, ...]:
    """The facet filter parameters (``construction``, ``fibre``, ``tag``, ``finish``...)."""
    return tuple(f.facet for f in registry.facets if f.facet)


def range_filters(registry: FieldRegistry = FIELDS) -> tuple[str, ...]:
    """The range parameters (``weight_min``, ``weight_max``, ``price_min``...)."""
    return tuple(registry.range_parameters)


def filter_names(registry: FieldRegistry = FIELDS) -> tuple[str, ...]:
    """Every parameter a search takes, in the order the API documents them."""
    return (*list_filters(registry), *range_filters(registry), *OTHER_PARAMETERS)


def facet_names(registry: FieldRegistry = FIELDS) -> tuple[str, ...]:
    """The facets a search counts: the list facets, then the range facets with buckets."""
    return (*list_filters(registry), *(f.range for f in registry.ranges if f.buckets and f.range))


#: Weight facet buckets, g/m² (declared with the weight field).
WEIGHT_BUCKETS = tuple((b.low, b.high, b.label) for b in FIELDS["weight_gsm"].buckets)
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


@dataclass(frozen=True)
class TextMatches:
    """What the text engine found: index positions and their scores (higher is better)."""

    positions: np.ndarray  # (M,) int64
    scores: np.ndarray  # (M,) float


@dataclass
class SearchResult:
    items: list[SampleCard]  # what a result list shows; get_sample() reads a whole sample
    total: int
    facets: dict[str, list[tuple[str, int]]]
    distances: dict[str, float]
    query: SearchQuery
    sort: str = "-created"  # the order applied (see applied_sort)
    suggestion: str | None = None  # when nothing matched: the nearest query that finds something


def applied_sort(query: SearchQuery) -> str:
    """The order a search applies: ``query.sort``, else colour with a colour, relevance with words, else
    newest first; relevance without words is colour with a colour, else newest first."""
    sort = query.sort or ("colour" if query.colour_lab is not None else "relevance" if query.q else "-created")
    if sort == "relevance" and not query.q:
        sort = "colour" if query.colour_lab is not None else "-created"
    return sort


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


def _filter_value(spec: Field, value: str) -> str:
    """A filter value as stored: the vocabulary's spelling, lower-case tags; values not in a vocabulary refused."""
    if spec.vocabulary is not None:
        return spec.vocabulary.canonical(value)
    return value.lower() if spec.lower_case else value


def parse_query(params: Mapping[str, Iterable[str]] | Iterable[tuple[str, str]], *,
                registry: FieldRegistry = FIELDS) -> SearchQuery:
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
    known = filter_names(registry)
    unknown = [k for k in grouped if k not in known]
    if unknown:
        raise InputError(f"unknown filter {unknown[0]!r}; known: {', '.join(known)}")
    filters: dict[str, tuple[str, ...]] = {}
    for name, spec in registry.by_facet.items():
        values = [v.strip() for v in grouped.get(name, []) if v.strip()]
        if len(values) > MAX_VALUES:
            raise InputError(f"{name} has {len(values)} values; the limit is {MAX_VALUES}")
        if values:
            filters[name] = tuple(dict.fromkeys(_filter_value(spec, v) for v in values))
    ranges = {name: _number(name, grouped[name]) for name in registry.range_parameters if name in grouped}
    for spec in registry.ranges:
        low, high = spec.range_parameters or ("", "")
        if low in ranges and high in ranges and ranges[low] > ranges[high]:
            raise InputError(f"{low} ({ranges[low]:g}) is above {high} ({ranges[high]:g}); swap them")
    colour_lab: tuple[float, float, float] | None = None
    colour_hex: str | None = None
    if "color" in grouped:
        raw = _one("color", grouped["color"])
        match = _HEX.match(raw)
        if not match:
            raise InputError(f"color must be a hex colour like 1f3a5f or #1f3a5f, got {raw!r}")
        colour_hex = "#" + match.group(1).lower()
        lightness, green_red, blue_yellow = (float(v) for v in descriptors.hex_to_lab(colour_hex))  # shape (3,)
        colour_lab = (lightness, green_red, blue_yellow)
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


def _analyse(index: CatalogueIndex, query: SearchQuery) -> AnalysedQuery | None:
    return analyse_query(query.q, query_vocabulary(index.fields)) if query.q else None


def _text_ranks(index: CatalogueIndex, analysed: AnalysedQuery | None) -> TextMatches | None:
    """Full-text matches (index positions and scores, higher is better), or None without words to look for."""
    if analysed is None or not analysed.groups or index.text is None:
        return None
    engine, to_position = index.text, index.text_positions

    def compute() -> TextMatches:
        ordinals, scores = engine.search_ordinals(analysed)
        return TextMatches(to_position[ordinals], scores)

    return index.text_ranks(analysed.cache_key, compute)


def _typed_constraints(index: CatalogueIndex, analysed: AnalysedQuery | None) -> dict[str, np.ndarray]:
    """Masks for what the words said as numbers: ranges ("200 gsm") and fibre shares ("100% cotton")."""
    masks: dict[str, np.ndarray] = {}
    if analysed is None:
        return masks
    for name, (low, high) in analysed.ranges.items():
        spec = index.fields[name] if name in index.fields else None
        column = index.numbers.get(spec.range or "") if spec is not None else None
        if column is None:
            continue
        with np.errstate(invalid="ignore"):
            masks[f"q:{name}"] = (column >= low) & (column <= high)
    fibre_facet = next((f.facet for f in index.fields.facets if f.kind == "fibres" and f.facet), None)
    if analysed.fibre_shares and fibre_facet in index.multi:
        pairs = index.multi[fibre_facet]
        for fibre, minimum in analysed.fibre_shares.items():
            mask = np.zeros(index.size, bool)
            code = pairs.lookup.get(fibre)
            if code is not None and pairs.amounts is not None:
                mask[pairs.positions[(pairs.codes == code) & (pairs.amounts >= minimum)]] = True
            masks[f"q:{fibre}"] = mask
    return masks


def _masks(index: CatalogueIndex, query: SearchQuery, ranks: TextMatches | None) -> dict[str, np.ndarray]:
    """One boolean mask per active constraint (facet filters by facet name, plus text and ranges)."""
    masks: dict[str, np.ndarray] = {}
    for name, values in query.filters.items():
        masks[name] = index.mask_for(name, values)
    if ranks is not None:
        text_mask = np.zeros(index.size, bool)
        text_mask[ranks.positions] = True
        masks["q"] = text_mask
    for name, column in index.numbers.items():
        low, high = query.ranges.get(f"{name}_min"), query.ranges.get(f"{name}_max")
        if low is None and high is None:
            continue
        with np.errstate(invalid="ignore"):  # unknown (NaN) values fall outside every range
            inside = (column >= (low if low is not None else -np.inf)) & (column <= (high if high is not None else np.inf))
        masks[name] = inside
    return masks


def _combine(index: CatalogueIndex, masks: dict[str, np.ndarray], *, skip: str | None = None) -> np.ndarray:
    combined = np.ones(index.size, bool)
    for name, mask in masks.items():
        if name != skip:
            combined &= mask
    return combined


def _bucket_counts(index: CatalogueIndex, spec: Field, mask: np.ndarray) -> list[tuple[str, int]]:
    """(bucket label, samples) of a range facet's buckets, skipping empty ones."""
    values = index.numbers[spec.range or ""][mask]
    values = values[np.isfinite(values)]
    counts = []
    for bucket in spec.buckets:
        count = int(np.count_nonzero((values >= bucket.low) & (values < bucket.high)))
        if count:
            counts.append((bucket.label, count))
    return counts


def _name_ranks(index: CatalogueIndex) -> np.ndarray:
    """Each position's place in (name, id) order: the tie-break of the colour and weight orders.

    Not the position itself: positions follow the order the database returned the rows in, which no query
    fixes (PostgreSQL moves a row it updates), so a fresh index and an updated one could break ties apart.
    """
    ranks = np.empty(index.size, dtype=np.int64)
    ranks[index.name_order] = np.arange(index.size)
    return ranks


def _order(index: CatalogueIndex, query: SearchQuery, mask: np.ndarray, ranks: TextMatches | None) -> np.ndarray:
    """Positions of the matching samples in the query's sort order (:func:`applied_sort`)."""
    sort = applied_sort(query)
    if sort == "colour":
        chosen = np.flatnonzero(mask & np.isfinite(index.lab[:, 0]))
        distance = np.sum((index.lab[chosen] - np.asarray(query.colour_lab)) ** 2, axis=1)
        return chosen[np.lexsort((_name_ranks(index)[chosen], distance))]
    if sort == "relevance" and ranks is not None and len(ranks.positions):
        score = np.zeros(index.size)
        score[ranks.positions] = ranks.scores
        chosen = np.flatnonzero(mask)
        return chosen[np.lexsort((chosen, -score[chosen]))]  # best first, ties in index order
    if sort in ("name", "-name"):
        order = index.name_order[mask[index.name_order]]
        return order[::-1] if sort == "-name" else order
    if sort in ("weight", "-weight"):
        chosen = np.flatnonzero(mask)
        weights = index.weight[chosen]
        known = np.isfinite(weights)
        key = np.where(known, -weights if sort == "-weight" else weights, 0.0)
        return chosen[np.lexsort((_name_ranks(index)[chosen], key, ~known))]
    order = index.created_order[mask[index.created_order]]
    return order if sort == "created" else order[::-1]


def search(session: Session | None, query: SearchQuery, *, index: CatalogueIndex | None = None) -> SearchResult:
    """Run a search: one page of samples, the total, facet counts and colour distances.

    Over ``index`` when given (the server passes the one it keeps current off its event loop), else over
    :func:`current_index`, rebuilt here if the catalogue has changed.
    """
    if index is None:
        if session is None:
            raise ValueError("search needs a session or an index")
        index = current_index(session)
    analysed = _analyse(index, query)
    ranks = _text_ranks(index, analysed)
    masks = {**_masks(index, query, ranks), **_typed_constraints(index, analysed)}
    matching = _combine(index, masks)
    order = _order(index, query, matching, ranks)
    start = (query.page - 1) * query.per_page
    items = [index.cards[k] for k in order[start : start + query.per_page]]
    distances = {}
    if query.colour_lab is not None and items:
        # One CIEDE2000 evaluation for the whole page: every item's main colours against the target.
        owners, colours = [], []
        for k, card in enumerate(items):
            palette = [d["lab"] for d in card.dominant_colours if d.get("weight", 0) >= 0.1] or [
                d["lab"] for d in card.dominant_colours]
            owners += [k] * len(palette)
            colours += palette
        best = np.full(len(items), np.inf)
        if colours:
            d = descriptors.delta_e(np.asarray(colours, float), np.asarray(query.colour_lab, float)[None])
            np.minimum.at(best, np.asarray(owners), d)
        distances = {card.id: float(best[k]) for k, card in enumerate(items)}
    facets: dict[str, list[tuple[str, int]]] = {}
    if query.facets:
        # A facet without a filter of its own is counted over the search's matches (those in one pass).
        counted = {**index.single_counts([name for name in index.single if name not in masks], matching),
                   **index.multi_counts([name for name in index.multi if name not in masks], matching)}
        for name in (*index.single, *index.multi):
            facets[name] = counted[name] if name in counted else index.counts(
                name, _combine(index, masks, skip=name) if name in masks else matching)
        for spec in index.fields.ranges:
            if spec.buckets and spec.range in index.numbers:
                within = _combine(index, masks, skip=spec.range) if spec.range in masks else matching
                facets[spec.range] = _bucket_counts(index, spec, within)
    total = int(np.count_nonzero(matching))
    suggestion = None
    if total == 0 and query.q and index.text is not None:
        engine, vocabulary = index.text, query_vocabulary(index.fields)
        suggestion = index.text_ranks(("suggest", query.q), lambda: engine.suggest(query.q or "", vocabulary))
    return SearchResult(items=items, total=total, facets=facets, distances=distances, query=query,
                        sort=applied_sort(query), suggestion=suggestion)


def warm_up(index: CatalogueIndex, session: Session | None = None) -> None:
    """Build, before the first visitor, what searches build once: the query vocabulary (synonyms, colour
    words), the analyser's tables and the text engine's word list for suggestions."""
    for q in ("navy cotton jersey 200 gsm", "xqzvw jersy"):
        search(session, parse_query({"q": [q], "facets": ["false"]}, registry=index.fields), index=index)


#: Colour similarity scores the nearest this many samples (by main colour) with the full palette distance.
COLOUR_CANDIDATES = 200


def similar(
    session: Session, *, sample_id: str, by: str = "surface", limit: int = 12, index: CatalogueIndex | None = None
) -> list[tuple[SampleCard, float]] | None:
    """Samples most alike ``sample_id`` by relief (``surface``) or colour (``color``), best first.

    Scores: cosine similarity of surface descriptors (1 = identical relief);
    for colour, the palette distance of :func:`descriptors.colour_distance`
    (CIEDE2000, 0 = same), computed for the :data:`COLOUR_CANDIDATES` samples
    whose main colour is nearest.  None when there is no such sample.  ``index`` as for :func:`search`.
    """
    if by not in ("surface", "color", "colour"):
        raise InputError(f"by must be surface or color, got {by!r}")
    if not 1 <= limit <= MAX_PER_PAGE:
        raise InputError(f"limit must be from 1 to {MAX_PER_PAGE}, got {limit}")
    index = index if index is not None else current_index(session)
    position = index.position.get(sample_id)
    if position is None:
        return None
    if by == "surface":
        if not index.has_descriptor[position]:
            return []
        # Rows are unit vectors (normalised when the index is built): cosine = dot product.
        scores = index.descriptors @ index.descriptors[position]
        scores[~index.has_descriptor] = -np.inf
        scores[position] = -np.inf
        count = min(limit, max(len(scores) - 1, 0))
        if count == 0:
            return []
        top = np.argpartition(-scores, count - 1)[:count]
        best = top[np.lexsort((top, -scores[top]))]
        return [(index.cards[k], float(scores[k])) for k in best if np.isfinite(scores[k])]
    palette = index.cards[position].dominant_colours
    if not palette:
        return []
    main = np.nan_to_num(np.sum((index.lab - index.lab[position]) ** 2, axis=1), nan=np.inf)
    main[position] = np.inf
    candidates = [k for k in np.argsort(main, kind="stable")[:COLOUR_CANDIDATES] if np.isfinite(main[k])]
    scored = sorted(
        ((descriptors.colour_distance(palette, index.cards[k].dominant_colours), k) for k in candidates
         if index.cards[k].dominant_colours),
    )
    return [(index.cards[k], float(score)) for score, k in scored[:limit]]
