"""SQLite and PostgreSQL give the same answers over the same catalogue.

One seeded catalogue (the relevance corpus's metadata samples and a few ingested captures, for the surface
search) is written to each backend; every query then runs on both.  Search runs over the in-memory index built
from the rows, so the rows are what is compared: the same result sets in the same order, the same totals and
facet counts, the same colour distances and similar-surface scores.  Where two samples tie (the same text score,
the same weight) each backend may put them either way round, as their rows come in another order: the sort keys
must then agree position by position, and the samples behind each key must be the same.
"""

from __future__ import annotations

from collections import Counter

import pytest

from selvedge.catalogue import search as catalogue_search
from selvedge.catalogue.index import current_index
from selvedge.catalogue.ingest import ingest_capture
from selvedge.synth import default_lights, synthesize

from tests.catalogue.relevance.corpus import build_catalogue
from tests.catalogue.relevance.queries import QUERIES
from tests.pgserver import Backend

#: Captures ingested beside the corpus: (kind, colours) — two jerseys, so the surface search has a twin.
CAPTURES = (("jersey", ["1f2a44"]), ("jersey", ["b3262e"]), ("twill", ["1f2a44", "1f2a44"]), ("rib", ["3d5a40"]))

#: Filters, ranges, sorts, colour and pages, beside the relevance queries' text.
QUERY_PARAMETERS: tuple[dict[str, list[str]], ...] = (
    {}, {"sort": ["name"]}, {"sort": ["-name"]}, {"sort": ["created"]}, {"sort": ["-weight"]}, {"sort": ["weight"]},
    {"construction": ["Knit"]}, {"construction": ["woven"], "sort": ["name"]}, {"fibre": ["Cotton", "Wool"]},
    {"fibre": ["silk"], "construction": ["Woven"]}, {"weight_min": ["100"], "weight_max": ["250"]},
    {"weight_min": ["300"], "sort": ["-weight"]}, {"licence": ["CC-BY-4.0"]}, {"color": ["1f2a44"]},
    {"color": ["b3262e"], "sort": ["colour"]}, {"color": ["e8e2d0"], "construction": ["Knit"]},
    {"q": ["navy"], "construction": ["Woven"], "sort": ["name"]}, {"q": ["jersey"], "color": ["1f2a44"]},
    {"q": ["wool"], "sort": ["-weight"]}, {"page": ["2"], "per_page": ["10"]}, {"q": ["qwertyuiop"]},
)


@pytest.fixture(scope="module")
def catalogues(tmp_path_factory):
    """The same catalogue on SQLite and on PostgreSQL: {"sqlite": Catalogue, "postgresql": Catalogue}."""
    base = tmp_path_factory.mktemp("agree")
    captures = [synthesize(base / f"capture-{k}", kind=kind, size=(64, 64), colours=colours, seed=k,
                           lights=default_lights(6, slant=45.0, tilt_offset=10.0 * k))
                for k, (kind, colours) in enumerate(CAPTURES)]
    opened = {}
    try:
        for name in ("sqlite", "postgresql"):
            folder = base / name
            catalogue, _ = build_catalogue(folder, url=Backend(name).url(folder))
            opened[name] = catalogue
            for k, capture in enumerate(captures):
                ingest_capture(catalogue, capture, metadata={"name": f"Captured {k}", "weight_gsm": 150 + 10 * k})
        yield opened
    finally:
        for catalogue in opened.values():
            catalogue.close()


def _answer(catalogue, pairs: list[tuple[str, str]]) -> dict:
    """What a search shows, by sample name (ids differ between the two catalogues), with its sort keys."""
    query = catalogue_search.parse_query([*pairs, ("per_page", "100")] if not any(k == "per_page" for k, _ in pairs)
                                         else pairs)
    with catalogue.session() as session:
        index = current_index(session)
        result = catalogue_search.search(session, query, index=index)
        analysed = catalogue_search._analyse(index, query)
        ranks = catalogue_search._text_ranks(index, analysed)
    scores = {}
    if ranks is not None:
        scores = {index.cards[p].name: round(float(s), 4) for p, s in zip(ranks.positions, ranks.scores, strict=True)}
    names = [card.name for card in result.items]
    sort = result.sort
    if sort == "relevance" and scores:
        keys = [scores.get(name, 0.0) for name in names]
    elif sort in ("weight", "-weight"):
        keys = [card.values.get("weight_gsm") for card in result.items]
    elif sort == "colour":
        keys = [round(result.distances[card.id], 4) for card in result.items]
    else:  # name and creation order have no ties in this corpus: the order itself must agree
        keys = names
    return {
        "total": result.total,
        "facets": result.facets,
        "keys": keys,
        "by_key": Counter(zip(keys, names, strict=True)),
        "suggestion": result.suggestion,
        "distances": sorted((round(d, 4) for d in result.distances.values())),
        "scores": scores,
    }


def _queries() -> list[list[tuple[str, str]]]:
    text = [[("q", query.text)] for query in QUERIES]
    return text + [[(k, v) for k, values in params.items() for v in values] for params in QUERY_PARAMETERS]


def test_searches_agree_on_both_backends(catalogues):
    queries = _queries()
    assert len(queries) > 60
    found_any = 0
    for pairs in queries:
        lite, pg = (_answer(catalogues[name], pairs) for name in ("sqlite", "postgresql"))
        assert lite == pg, pairs
        found_any += lite["total"] > 0
    assert found_any > len(queries) * 3 // 4  # the comparison is over real results, not empty pages


def test_similar_surfaces_and_colours_agree_on_both_backends(catalogues):
    answers = {}
    for name, catalogue in catalogues.items():
        with catalogue.session() as session:
            index = current_index(session)
            ids = {card.name: card.id for card in index.cards}
            answers[name] = {
                (sample, by): [(card.name, round(score, 4)) for card, score in
                               catalogue_search.similar(session, sample_id=ids[sample], by=by, limit=20) or []]
                for sample in ("Captured 0", "Captured 2") for by in ("surface", "colour")}
    assert answers["sqlite"] == answers["postgresql"]
    surface = answers["sqlite"][("Captured 0", "surface")]
    assert surface[0][0] == "Captured 1"  # the other jersey, from relief alone: a real answer, not an empty one


def test_the_rows_themselves_agree(catalogues):
    """Every sample read back (the index's entries: facts, numbers, lists, colours, created time) is the same."""
    from selvedge.catalogue.entries import read_entries
    from selvedge.catalogue.fields import FIELDS

    rows = {}
    for name, catalogue in catalogues.items():
        with catalogue.session() as session:
            entries = read_entries(session, FIELDS)
        rows[name] = sorted(
            (entry.name, repr(sorted(entry.single.items())), repr(sorted(entry.multi.items())),
             repr(sorted((k, round(v, 6)) for k, v in entry.numbers.items())),
             # + 0.0: SQLite stores -0.0 as 0, PostgreSQL keeps its sign (equal numbers either way)
             repr(tuple(round(c, 6) + 0.0 for c in entry.lab) if entry.lab else None), entry.descriptor,
             repr(sorted(document.items())),
             None if entry.name.startswith("Captured") else entry.created)
            for entry, document in entries)
    assert len(rows["sqlite"]) == len(rows["postgresql"]) > 20
    assert rows["sqlite"] == rows["postgresql"]

