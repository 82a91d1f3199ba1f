"""Search relevance: the curator queries of ``tests/catalogue/relevance`` over a seeded ~230-sample catalogue.

The issue's bar: mean recall@10 ≥ 0.9 over the whole set; the issue's own queries (``denim blue``,
``100% cotton``, ``stretch``, ``jersy``, ``blue`` with its navy and indigo samples) find every sample a
person expects; a typed name ranks its sample first; numbers with units filter; a query that finds
nothing suggests one that does; hostile input never errors.  The figures for the README come from
``.venv/bin/python -m tests.catalogue.relevance.score`` (``bench/relevance/results.md``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from selvedge.catalogue import descriptors
from selvedge.catalogue.fields import FIELDS
from selvedge.catalogue.models import Sample
from selvedge.catalogue.rows import sample_fields
from tests.catalogue.relevance.corpus import PALETTE, CorpusSample, build_catalogue, generate
from tests.catalogue.relevance.queries import HOSTILE, ISSUE_QUERIES, QUERIES, RANKED
from tests.catalogue.relevance.score import Report, all_ids, run, score

ISSUE_TEXTS = ("denim blue", "100% cotton", "stretch", "jersy", "blue")

#: The catalogue colour families each colour word's hex codes may fall in.
FAMILIES = {
    "navy": {"navy"}, "indigo": {"navy", "blue"}, "denim blue": {"blue"}, "sky blue": {"blue"},
    "royal blue": {"blue"}, "teal": {"teal"}, "black": {"black"}, "charcoal": {"grey", "black"}, "grey": {"grey"},
    "ecru": {"beige", "white"}, "white": {"white"}, "beige": {"beige"}, "camel": {"beige", "brown"},
    "brown": {"brown"}, "olive": {"green", "brown"}, "forest green": {"green"}, "red": {"red"},
    "burgundy": {"red", "purple"}, "pink": {"pink"}, "mustard": {"yellow", "orange"}, "yellow": {"yellow"},
    "orange": {"orange"}, "purple": {"purple"},
}


@pytest.fixture(scope="module")
def built(backend, tmp_path_factory):
    folder = tmp_path_factory.mktemp("relevance") / "catalogue"
    catalogue, samples = build_catalogue(folder, url=backend.url(folder))
    try:
        yield catalogue, samples
    finally:
        catalogue.close()


@pytest.fixture(scope="module")
def samples(built) -> list[CorpusSample]:
    return built[1]


@pytest.fixture(scope="module")
def session(built):
    with built[0].session() as session:
        yield session


@pytest.fixture(scope="module")
def report(session, samples) -> Report:
    return score(session, samples)


def _names(samples: list[CorpusSample], ids) -> list[str]:
    by_id = {s.id: s.name for s in samples}
    return [by_id.get(i, i) for i in ids]


# --------------------------------------------------------------------------- the test set itself


def test_corpus_is_deterministic_varied_and_written_as_known(session, samples):
    again = generate()
    assert [(s.name, s.metadata, s.colours) for s in again] == [(s.name, s.metadata, s.colours) for s in samples]
    assert len(samples) >= 220
    assert len({s.archetype for s in samples}) >= 20
    assert len({s.structure for s in samples}) >= 20
    assert len({s.colour_word for s in samples}) >= 20
    assert len({s.supplier for s in samples}) >= 10
    assert sum(1 for s in samples if s.description) >= 60
    assert sum(1 for s in samples if len(s.colours) > 1) >= 30
    # The ground truth is what the catalogue holds: read every sample back.
    for s in samples:
        stored = sample_fields(session.get(Sample, s.id))
        assert stored["structure"] == s.structure and stored["construction"] == s.construction, s.name
        assert tuple((f["fibre"], float(f["percent"])) for f in stored["fibres"]) == s.fibres, s.name
        assert stored["weight_gsm"] == pytest.approx(s.weight_gsm) and stored["width_cm"] == s.width_cm, s.name
        assert stored["supplier"] == s.supplier and stored["article_number"] == s.article_number, s.name
        assert round(sum(c.weight for c in s.colours), 6) == 1.0, s.name


@pytest.mark.parametrize("word", sorted(PALETTE))
def test_palette_colours_fall_in_their_family(word):
    families = {str(descriptors.colour_family(descriptors.hex_to_lab(code))) for code in PALETTE[word]}
    assert families <= FAMILIES[word], (word, families)


def test_queries_are_well_formed(samples):
    texts = [q.text for q in QUERIES]
    assert len(texts) == len(set(texts))
    assert len(RANKED) >= 45
    assert {q.text for q in ISSUE_QUERIES} == set(ISSUE_TEXTS)
    for query in QUERIES:
        assert query.why.strip(), query.text
        relevant = query.relevant(samples)
        assert bool(relevant) == (query.kind == "ranked"), query.text
        if query.first is not None:
            assert sum(1 for s in samples if s.name == query.first) == 1, query.first
            assert relevant[next(s.id for s in samples if s.name == query.first)] == 2


# --------------------------------------------------------------------------- the figures


def test_mean_recall_at_10_is_at_least_0_9(report):
    worst = "; ".join(f"{r.text!r} {r.recall:.2f}" for r in report.worst(8))
    assert report.mean_recall >= 0.9, f"mean recall@10 {report.mean_recall:.3f} (nDCG {report.mean_ndcg:.3f}); " \
                                      f"worst: {worst}"


def test_no_query_errors(report):
    assert [(r.text, r.error) for r in report.queries if r.error] == []


# --------------------------------------------------------------------------- the issue's queries

Predicate = Callable[[CorpusSample], bool]

#: text → (every sample it must find, what every sample it finds must be — None: anything).
EXPECTED: dict[str, tuple[Predicate, Predicate | None]] = {
    "denim blue": (lambda s: s.is_denim and s.is_blueish, None),
    "100% cotton": (lambda s: s.fibres == (("Cotton", 100.0),), lambda s: s.cotton_share >= 99.5),
    "stretch": (lambda s: s.has_elastane, None),
    "jersy": (lambda s: s.is_jersey, None),
    "blue": (lambda s: s.is_blueish, None),
}


@pytest.mark.parametrize("text", ISSUE_TEXTS)
def test_issue_query_finds_what_a_person_expects(session, samples, text):
    must, only = EXPECTED[text]
    query = next(q for q in ISSUE_QUERIES if q.text == text)
    found = all_ids(session, text)
    missing = [s.name for s in samples if must(s) and s.id not in set(found)]
    assert not missing, f"{text!r} misses {len(missing)}: {missing[:8]}"
    if only is not None:
        stray = [s.name for s in samples if s.id in set(found) and not only(s)]
        assert not stray, f"{text!r} also finds {stray[:8]}"
    relevant = query.relevant(samples)
    first_page = [card.id for card in run(session, text).items]
    assert len(first_page) == 10
    assert [i for i in first_page if i not in relevant] == [], \
        f"{text!r} first page holds irrelevant {_names(samples, [i for i in first_page if i not in relevant])}"


def test_blue_finds_the_navy_and_indigo_samples(session, samples):
    found = set(all_ids(session, "blue"))
    for word in ("navy", "indigo"):
        chosen = [s for s in samples if s.colour_word == word]
        assert chosen
        assert [s.name for s in chosen if s.id not in found] == [], word


# --------------------------------------------------------------------------- ranking, filters, suggestions


@pytest.mark.parametrize("query", [q for q in QUERIES if q.first], ids=lambda q: q.text)
def test_name_match_ranks_first(session, query):
    items = run(session, query.text).items
    assert items and items[0].name == query.first, [card.name for card in items[:5]]


@pytest.mark.parametrize(("text", "field", "value"), [("200 gsm", "weight_gsm", 200.0), ("150 cm", "width_cm", 150.0),
                                                      ("jersey 180gsm", "weight_gsm", 180.0)])
def test_number_with_unit_is_a_filter(session, samples, text, field, value):
    tolerance = FIELDS[field].query_tolerance
    low, high = value * (1 - tolerance), value * (1 + tolerance)
    found = set(all_ids(session, text))
    inside = {s.id for s in samples if low <= getattr(s, field) <= high
              and (not text.startswith("jersey") or s.is_jersey)}
    assert found == inside, (f"{text!r}: {len(found - inside)} outside {low:g}..{high:g}, "
                             f"{len(inside - found)} inside not found")


@pytest.mark.parametrize("query", [q for q in QUERIES if q.kind == "suggest"], ids=lambda q: q.text)
def test_query_finding_nothing_suggests_one_that_does(session, query):
    result = run(session, query.text)
    assert result.total == 0
    assert result.suggestion is not None and query.suggestion_contains in result.suggestion, result.suggestion
    assert run(session, result.suggestion).total > 0


@pytest.mark.parametrize("text", HOSTILE, ids=lambda t: repr(t[:24]))
def test_hostile_input_returns_without_error(session, text):
    result = run(session, text)
    assert result.total >= 0
    assert np.isfinite(result.total)
