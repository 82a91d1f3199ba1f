"""Index updates: after writes, the index updated from the change log equals one built afresh.

A write records the samples it changed (``sample_changes``); :func:`refresh_index` then re-reads those
samples and patches the columns and the text engine instead of rebuilding.  Checked over the relevance
corpus (~230 varied samples) with every kind of write: edits of each kind of field, colourway links,
deletions, new samples with values no sample had, a real ingest — and the cases that must rebuild.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from sqlalchemy import delete, select

from selvedge.catalogue import samples as sample_access
from selvedge.catalogue import search as catalogue_search
from selvedge.catalogue.index import (
    CatalogueIndex,
    IndexCache,
    build_index,
    change_key,
    changes_since,
    refresh_index,
)
from selvedge.catalogue.ingest import ingest_capture
from selvedge.catalogue.licences import set_default_licence
from selvedge.catalogue.models import ALL_SAMPLES, SampleChange
from selvedge.catalogue.seeding import add_metadata_sample
from selvedge.synth import default_lights, synthesize
from tests.catalogue.relevance.corpus import build_catalogue
from tests.catalogue.relevance.queries import QUERIES

FACET_QUERIES = [
    {"construction": ["Knit"]}, {"fibre": ["Cotton", "Wool"]}, {"tag": ["zz-new-tag"]}, {"supplier": ["Zephyr Mills"]},
    {"weight_min": ["100"], "weight_max": ["250"], "sort": ["-weight"]}, {"sort": ["name"]}, {"sort": ["-created"]},
    {"licence": ["CC-BY-4.0"]}, {"q": ["zebra"]}, {"q": ["marocain"]}, {"q": ["marrocain"]}, {"q": ["qwertyuiop"]},
    {"color": ["1f2a44"], "sort": ["colour"]}, {"q": ["navy"], "construction": ["Woven"], "sort": ["name"]},
]


@pytest.fixture
def corpus(backend, tmp_path) -> Iterator:
    catalogue, samples = build_catalogue(tmp_path / "catalogue", url=backend.url(tmp_path / "catalogue"))
    try:
        yield catalogue, [s.id for s in samples]
    finally:
        catalogue.close()


def _index(catalogue) -> CatalogueIndex:
    with catalogue.session() as session:
        return build_index(session, change_key(session))


def _refreshed(catalogue, index: CatalogueIndex) -> tuple[CatalogueIndex, CatalogueIndex]:
    """(index refreshed from ``index``, index built afresh), at the same generation."""
    with catalogue.session() as session:
        key = change_key(session)
        return refresh_index(session, index, key), build_index(session, key)


def _by_id(index: CatalogueIndex) -> dict:
    """Everything the index holds, keyed by sample id (positions may differ between an update and a build)."""
    ids = index.ids
    single = {facet: {ids[k]: codes.values[c] if c >= 0 else None for k, c in enumerate(codes.codes.tolist())}
              for facet, codes in index.single.items()}
    multi = {facet: sorted((ids[p], pairs.values[c], a) for p, c, a in
                           zip(pairs.positions.tolist(), pairs.codes.tolist(), pairs.amounts.tolist(), strict=True))
             for facet, pairs in index.multi.items()}
    numbers = {name: {ids[k]: v for k, v in enumerate(column.tolist()) if np.isfinite(v)}
               for name, column in index.numbers.items()}
    return {
        "single": single, "multi": multi, "numbers": numbers,
        "values": {facet: codes.values for facet, codes in index.single.items()},
        "multi_values": {facet: pairs.values for facet, pairs in index.multi.items()},
        "created_order": [ids[k] for k in index.created_order], "name_order": [ids[k] for k in index.name_order],
        "lab": {ids[k]: tuple(row) for k, row in enumerate(index.lab.tolist()) if np.isfinite(row[0])},
        "descriptors": {ids[k]: index.descriptors[k].tobytes() for k in np.flatnonzero(index.has_descriptor)},
        "cards": {card.id: card for card in index.cards},
        "text": sorted(i for i in index.text.ids if i is not None) if index.text else [],
        "text_positions": sorted(ids[p] for p in index.text_positions.tolist() if p >= 0),
    }


def _answers(index: CatalogueIndex, params: dict) -> dict:
    query = catalogue_search.parse_query({**params, "per_page": ["100"]})
    result = catalogue_search.search(None, query, index=index)
    ids = [card.id for card in result.items]
    if result.sort == "relevance":
        # Near-equal scores may fall differently: the text engine's statistics count replaced documents
        # until it merges them, as every incremental engine does.  What matches must not: all of it, by name.
        pages = -(-result.total // 100)
        ids = [card.id for page in range(1, pages + 1) for card in catalogue_search.search(
            None, catalogue_search.parse_query({**params, "sort": ["name"], "per_page": ["100"], "page": [str(page)]}),
            index=index).items]
    return {"total": result.total, "facets": result.facets, "suggestion": result.suggestion, "ids": ids}


def _assert_same(updated: CatalogueIndex, built: CatalogueIndex) -> None:
    a, b = _by_id(updated), _by_id(built)
    for part in b:
        assert a[part] == b[part], part
    for params in [{"q": [q.text]} for q in QUERIES] + FACET_QUERIES:
        assert _answers(updated, params) == _answers(built, params), params


def test_every_kind_of_write_is_an_update_equal_to_a_fresh_build(corpus):
    catalogue, ids = corpus
    index = _index(catalogue)
    before = {str(p): _answers(index, p) for p in FACET_QUERIES}
    with catalogue.session() as session:
        sample_access.update_sample(session, sample_id=ids[0], changes={
            "name": "Zebra marocain crepe", "tags": ["zz-new-tag", "basics"], "fibres": "silk 80%, cupro 20%"})
        sample_access.update_sample(session, sample_id=ids[1], changes={"weight_gsm": 999, "supplier": "Zephyr Mills",
                                                                       "colourway_of": ids[2]})
        sample_access.update_sample(session, sample_id=ids[3], changes={"licence": "CC-BY-4.0", "tags": None})
        sample_access.update_sample(session, sample_id=ids[4], changes={"construction": "Knit", "width_cm": 151})
        added = add_metadata_sample(session, {"name": "Zebra new arrival", "fibre": "yak 100%", "tags": "zz-new-tag",
                                              "weight_gsm": 210, "supplier": "Zephyr Mills"}, colours=["1f2a44"])
        session.commit()
    for gone in (ids[5], ids[6]):
        assert sample_access.delete_sample(catalogue, sample_id=gone)
    updated, built = _refreshed(catalogue, index)
    assert updated.updates == 1 and built.updates == 0
    assert added in updated.position and ids[5] not in updated.position and updated.size == len(ids) - 1
    _assert_same(updated, built)
    # The old index is what its readers were given, unchanged.
    assert {str(p): _answers(index, p) for p in FACET_QUERIES} == before
    # And updates chain: a second round on the updated index still equals a build.
    with catalogue.session() as session:
        sample_access.update_sample(session, sample_id=added, changes={"name": "Quagga marocain"})
        sample_access.update_sample(session, sample_id=ids[0], changes={"tags": None, "fibres": "wool 100%"})
    assert sample_access.delete_sample(catalogue, sample_id=ids[2])
    again, built = _refreshed(catalogue, updated)
    assert again.updates == 2
    _assert_same(again, built)


def test_a_real_ingest_is_recorded_and_updated(corpus, tmp_path):
    catalogue, _ = corpus
    index = _index(catalogue)
    folder = synthesize(tmp_path / "capture", kind="twill", size=(48, 48), colours=["1f2a44"], seed=3,
                        lights=default_lights(6, slant=40.0))
    sample_id = ingest_capture(catalogue, folder, metadata={"name": "Ingested zebra twill"}).sample_id
    with catalogue.session() as session:
        key = change_key(session)
        assert changes_since(session, index.generation, key[1]) == {sample_id}
    updated, built = _refreshed(catalogue, index)
    assert updated.updates == 1 and sample_id in updated.position
    assert updated.cards[updated.position[sample_id]].thumbnail_digest is not None
    _assert_same(updated, built)


def test_a_new_default_licence_rebuilds(corpus):
    catalogue, ids = corpus
    index = _index(catalogue)
    with catalogue.session() as session:
        set_default_licence(session, "CC0-1.0")
        session.commit()
        assert changes_since(session, index.generation, change_key(session)[1]) is None
        assert session.scalar(select(SampleChange.sample_id).where(SampleChange.generation == change_key(session)[1])) \
            == ALL_SAMPLES
    updated, built = _refreshed(catalogue, index)
    assert updated.updates == 0
    assert _by_id(updated)["single"]["licence"] == _by_id(built)["single"]["licence"]
    assert "CC0-1.0" in updated.single["licence"].values


def test_a_gap_in_the_change_log_rebuilds(corpus):
    catalogue, ids = corpus
    index = _index(catalogue)
    with catalogue.session() as session:
        sample_access.update_sample(session, sample_id=ids[0], changes={"name": "Zebra one"})
        sample_access.update_sample(session, sample_id=ids[1], changes={"name": "Zebra two"})
        generation = change_key(session)[1]
        session.execute(delete(SampleChange).where(SampleChange.generation == generation - 1))  # as pruning does
        session.commit()
        assert changes_since(session, index.generation, generation) is None
        assert changes_since(session, generation - 1, generation) == {ids[1]}
    updated, built = _refreshed(catalogue, index)
    assert updated.updates == 0
    _assert_same(updated, built)


def test_many_changes_rebuild_and_nothing_changed_is_the_same_index(corpus):
    catalogue, ids = corpus
    index = _index(catalogue)
    same, _ = _refreshed(catalogue, index)
    assert same is index
    with catalogue.session() as session:
        for k in range(120):  # more than UPDATE_SHARE of 230 and more than 100
            sample_access.update_sample(session, sample_id=ids[k], changes={"name": f"Renamed {k}"})
    updated, built = _refreshed(catalogue, index)
    assert updated.updates == 0
    _assert_same(updated, built)


def test_the_cache_updates_and_prepares_each_index_before_swapping_it_in(corpus):
    catalogue, ids = corpus
    cache = IndexCache()
    prepared: list[tuple[int, int, bool]] = []
    cache.prepare = lambda index: prepared.append((index.generation, index.updates, cache.index is index))
    with catalogue.session() as session:
        first = cache.get(session)
    with catalogue.session() as session:
        sample_access.update_sample(session, sample_id=ids[0], changes={"name": "Zebra prepared"})
    second = cache.rebuild(catalogue.session)
    assert cache.index is second and second.updates == 1 and second.generation == first.generation + 1
    assert prepared == [(first.generation, 0, False), (second.generation, 1, False)]  # before each swap


def test_the_first_sample_of_an_empty_catalogue_is_an_update(backend, tmp_path):
    """An index of no samples (its descriptor array has no columns) takes a first sample with a surface
    descriptor by update, as a server started on a new catalogue does at its first ingest."""
    catalogue = backend.open(tmp_path / "catalogue")
    try:
        empty = _index(catalogue)
        assert empty.size == 0
        capture = synthesize(tmp_path / "first", kind="jersey", size=(64, 64), colours=["1f2a44"], seed=1,
                             lights=default_lights(6, slant=45.0))
        sample_id = ingest_capture(catalogue, capture).sample_id
        updated, built = _refreshed(catalogue, empty)
        assert updated.updates == 1 and updated.has_descriptor.tolist() == [True]
        assert updated.position == {sample_id: 0}
        _assert_same(updated, built)
    finally:
        catalogue.close()


def test_deleting_every_sample_is_an_update(backend, tmp_path):
    """The last samples deleted: the multi-valued facets' pairs all go (the new layout has no rows at all)."""
    catalogue = backend.open(tmp_path / "catalogue")
    try:
        with catalogue.session() as session:
            ids = [add_metadata_sample(session, {"name": f"Tagged {k}", "tags": "a,b", "fibre": "cotton 100%"},
                                       colours=["1f2a44"]) for k in range(2)]
            session.commit()
        full = _index(catalogue)
        for sample_id in ids:
            assert sample_access.delete_sample(catalogue, sample_id=sample_id)
        updated, built = _refreshed(catalogue, full)
        assert updated.updates == 1 and updated.size == 0
        assert all(len(pairs.positions) == 0 for pairs in updated.multi.values())
        assert catalogue_search.search(None, catalogue_search.parse_query({"tag": ["a"]}), index=updated).total == 0
    finally:
        catalogue.close()
