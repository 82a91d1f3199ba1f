"""The catalogue with a real SQLite database and blob store: ingest, metadata, search, tokens."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from selvedge.catalogue import samples as sample_access
from selvedge.catalogue import search as catalogue_search
from selvedge.catalogue.ingest import ingest_capture
from selvedge.catalogue.fields import FIELDS
from selvedge.catalogue.rows import field_value
from selvedge.catalogue.metadata import normalise_metadata, parse_fibres
from selvedge.catalogue.tokens import create_token, verify_token
from selvedge.errors import InputError
from selvedge.synth import default_lights, synthesize

SIZE = (96, 96)


def blob_files(root: Path) -> set[str]:
    return {p.name for p in (root / "blobs").glob("??/*")}


@pytest.fixture(scope="module")
def built(backend, tmp_path_factory):
    """A catalogue of five synthetic samples with metadata."""
    base = tmp_path_factory.mktemp("catalogue")
    specs = [
        ("jersey", ["1f2a44"], {"name": "Navy jersey", "fibre": "cotton 95%, elastane 5%", "weight_gsm": 180,
                                "supplier": "Aurora", "tags": "basics,t-shirt", "construction": "knit", "structure": "jersey"}),
        ("jersey", ["b3262e"], {"name": "Red jersey", "fibre": "cotton 100%", "weight_gsm": 170,
                                "supplier": "Aurora", "tags": "basics", "construction": "knit", "structure": "jersey"}),
        ("twill", ["1f2a44", "1f2a44"], {"name": "Navy twill", "fibre": "wool 100%", "weight_gsm": 320,
                                         "supplier": "Denim Works", "tags": "suiting", "construction": "woven",
                                         "structure": "twill"}),
        ("rib", ["3d5a40"], {"name": "Forest rib", "fibre": "wool 70%, polyamide 30%", "weight_gsm": 260,
                             "supplier": "Sole", "tags": "knitwear", "construction": "knit", "structure": "rib"}),
        ("satin", ["d8c08f"], {"name": "Champagne satin", "fibre": "silk 100%", "weight_gsm": 90,
                               "supplier": "Como", "tags": "eveningwear", "construction": "woven", "structure": "satin"}),
    ]
    catalogue = backend.open(base / "cat")
    ids = {}
    for k, (kind, colours, meta) in enumerate(specs):
        folder = synthesize(base / f"cap{k}", kind=kind, size=SIZE, colours=colours, seed=k,
                            lights=default_lights(8 if k % 2 == 0 else 6, slant=45.0 - 5 * (k % 2), tilt_offset=15.0 * k))
        ids[meta["name"]] = ingest_capture(catalogue, folder, metadata=meta).sample_id
    yield catalogue, ids, base
    catalogue.close()


def query(catalogue, **params):
    pairs = [(k, v) for k, values in params.items() for v in (values if isinstance(values, list) else [values])]
    with catalogue.session() as session:
        return catalogue_search.search(session, catalogue_search.parse_query(pairs))


def test_ingest_stores_maps_derivatives_photos_and_metadata(built):
    catalogue, ids, _ = built
    with catalogue.session() as session:
        sample = sample_access.get_sample(session, sample_id=ids["Navy jersey"])
        files = sample_access.files_by_role(sample)
    assert sample.construction == "Knit" and sample.structure == "Single jersey"  # U3M vocabulary
    assert [(f.fibre, f.percent) for f in sample.fibres] == [("Cotton", 95.0), ("Elastane", 5.0)]
    assert sorted(field_value(sample, FIELDS["tags"])) == ["basics", "t-shirt"]
    assert sample.pixel_size_mm == pytest.approx(0.05) and sample.width_mm == pytest.approx(96 * 0.05)
    for role in ("map/albedo", "map/normal", "map/height", "map/gloss", "web/normal", "web/albedo", "thumbnail",
                 "photo/original/00", "photo/web/00", "capture/record"):
        assert role in files, role
        assert catalogue.blobs.path(files[role].digest).is_file()
    assert files["web/normal"].media_type == "image/png" and files["thumbnail"].media_type == "image/jpeg"
    assert len([r for r in files if r.startswith("photo/original/")]) == 8
    assert sample.colour_family in ("navy", "blue")
    assert sample.surface_descriptor is not None


def test_reingest_is_not_duplicated(built):
    catalogue, ids, base = built
    before = blob_files(catalogue.root)
    result = ingest_capture(catalogue, base / "cap0")
    assert not result.created and result.sample_id == ids["Navy jersey"]
    with catalogue.session() as session:
        assert sample_access.count_samples(session) == 5
    assert blob_files(catalogue.root) == before


def test_failed_ingest_leaves_the_catalogue_as_it_was(built, tmp_path):
    catalogue, _, _ = built
    folder = synthesize(tmp_path / "broken", kind="plain", size=SIZE, seed=9)
    data = (folder / "img_03.png").read_bytes()
    (folder / "img_03.png").write_bytes(data[: len(data) // 2])
    before = blob_files(catalogue.root)
    with pytest.raises(InputError, match="truncated"):
        ingest_capture(catalogue, folder)
    assert blob_files(catalogue.root) == before
    assert not list(catalogue.tmp.iterdir())
    with catalogue.session() as session:
        assert sample_access.count_samples(session) == 5


def test_failure_after_blobs_are_placed_removes_them(built, tmp_path, monkeypatch):
    """An error at the database write (after the blobs are in place) leaves no orphan files."""
    catalogue, _, _ = built
    folder = synthesize(tmp_path / "fresh", kind="basket", size=SIZE, seed=11)
    before = blob_files(catalogue.root)
    from selvedge.catalogue import faults

    def broken(point: str) -> None:
        if point == "rows-written":  # inside the transaction, after the rows and with every blob in place
            raise RuntimeError("disk full")

    monkeypatch.setattr(faults, "reached", broken)
    with pytest.raises(RuntimeError):
        ingest_capture(catalogue, folder)
    assert blob_files(catalogue.root) == before
    with catalogue.session() as session:
        assert sample_access.count_samples(session) == 5


def test_sweep_cleans_up_after_a_crashed_writer(built):
    catalogue, _, _ = built
    digest, new = catalogue.blobs.put_bytes(b"orphan from a crashed ingest")
    assert new
    (catalogue.tmp / "journal-999999-dead.json").write_text(json.dumps({"pid": 999999, "blobs": [digest]}))
    assert catalogue.sweep() == 1
    assert not catalogue.blobs.exists(digest)


def test_search_filters_and_facets(built):
    catalogue, ids, _ = built
    everything = query(catalogue)
    assert everything.total == 5
    construction = dict(everything.facets["construction"])
    assert construction == {"Knit": 3, "Woven": 2}
    knits = query(catalogue, construction="Knit")
    assert {s.name for s in knits.items} == {"Navy jersey", "Red jersey", "Forest rib"}
    # Disjunctive counts: the construction facet still shows Woven while Knit is chosen.
    assert dict(knits.facets["construction"]) == {"Knit": 3, "Woven": 2}
    wool = query(catalogue, fibre=["Wool", "Silk"])
    assert {s.name for s in wool.items} == {"Navy twill", "Forest rib", "Champagne satin"}
    both = query(catalogue, construction="Knit", fibre="Wool")
    assert [s.name for s in both.items] == ["Forest rib"]
    heavy = query(catalogue, weight_min="200", weight_max="300")
    assert [s.name for s in heavy.items] == ["Forest rib"]
    tagged = query(catalogue, tag="basics")
    assert {s.name for s in tagged.items} == {"Navy jersey", "Red jersey"}
    assert dict(query(catalogue).facets["fibre"])["Cotton"] == 2


def test_full_text(built):
    catalogue, _, _ = built
    assert {s.name for s in query(catalogue, q="jersey").items} == {"Navy jersey", "Red jersey"}
    assert [s.name for s in query(catalogue, q="elast").items] == ["Navy jersey"]  # prefix, fibre field
    assert [s.name for s in query(catalogue, q="eveningwear silk").items] == ["Champagne satin"]
    assert query(catalogue, q="velvet").total == 0
    assert query(catalogue, q='"; DROP TABLE samples; --').total == 0


def test_colour_search_and_sort(built):
    catalogue, _, _ = built
    navy = query(catalogue, color="1f2a44")
    assert {s.name for s in navy.items[:2]} == {"Navy jersey", "Navy twill"}
    assert navy.distances[navy.items[0].id] < navy.distances[navy.items[-1].id]
    names = [s.name for s in query(catalogue, sort="name").items]
    assert names == sorted(names)
    weights = [s.values["weight_gsm"] for s in query(catalogue, sort="-weight").items]
    assert weights == sorted(weights, reverse=True)
    page = query(catalogue, sort="name", per_page="2", page="2")
    assert [s.name for s in page.items] == names[2:4] and page.total == 5


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ([("colour", "red")], "unknown filter 'colour'"),
        ([("weight_min", "heavy")], "must be a number"),
        ([("per_page", "1000")], "from 1 to 100"),
        ([("color", "navy")], "hex colour"),
        ([("sort", "price")], "sort 'price'"),
        ([("weight_min", "300"), ("weight_max", "100")], "swap"),
    ],
)
def test_bad_queries(params, message):
    with pytest.raises(InputError, match=message):
        catalogue_search.parse_query(params)


def test_similar_surface_and_colour(built):
    catalogue, ids, _ = built
    with catalogue.session() as session:
        by_surface = catalogue_search.similar(session, sample_id=ids["Navy jersey"], by="surface")
        by_colour = catalogue_search.similar(session, sample_id=ids["Navy jersey"], by="color")
    assert by_surface[0][0].name == "Red jersey"  # same relief, other colour and lights
    assert by_colour[0][0].name == "Navy twill"  # same colour, other relief


def test_update_and_delete(built, tmp_path):
    catalogue, _, _ = built
    folder = synthesize(tmp_path / "extra", kind="plain", size=SIZE, seed=21, colours=["4a6fa5", "f2efe6"])
    sample_id = ingest_capture(catalogue, folder, name="Chambray").sample_id
    with catalogue.session() as session:
        updated = sample_access.update_sample(
            session, sample_id=sample_id, changes={"tags": ["shirting", "Summer"], "weight_gsm": 130, "supplier": None}
        )
        assert sorted(field_value(updated, FIELDS["tags"])) == ["shirting", "summer"] and updated.weight_gsm == 130
        with pytest.raises(InputError, match="out of range"):
            sample_access.update_sample(session, sample_id=sample_id, changes={"weight_gsm": -3})
        with pytest.raises(InputError, match="is not known"):
            sample_access.update_sample(session, sample_id=sample_id, changes={"construction": "spaceship"})
    assert [s.name for s in query(catalogue, q="summer").items] == ["Chambray"]
    from sqlalchemy import select

    from selvedge.catalogue.models import SampleFile

    with catalogue.session() as session:
        own = {f.digest for f in sample_access.get_sample(session, sample_id=sample_id).files}
        shared = set(session.scalars(select(SampleFile.digest).where(SampleFile.sample_id != sample_id)).all())
    assert own - shared  # most of its files are its own…
    assert sample_access.delete_sample(catalogue, sample_id=sample_id)
    assert not sample_access.delete_sample(catalogue, sample_id=sample_id)
    assert not any(catalogue.blobs.exists(d) for d in own - shared)  # …and go with it
    assert all(catalogue.blobs.exists(d) for d in own & shared)  # shared ones (e.g. an all-zero gloss map) stay
    assert query(catalogue, q="summer").total == 0


def test_metadata_validation():
    meta = normalise_metadata({"Fiber": "95% cotton / 5% elastane", "Weight": "180 gsm", "color": "navy, ink",
                               "structure": "2x2 rib", "finish": "Mercerized", "season": "AW27"})
    assert meta["fibres"] == [{"fibre": "Cotton", "percent": 95.0}, {"fibre": "Elastane", "percent": 5.0}]
    assert meta["weight_gsm"] == 180 and meta["colour_names"] == ["navy", "ink"]
    assert meta["structure"] == "2 x 2 rib" and meta["extra"] == {"season": "AW27"}
    assert meta["finishes"] == ["mercerised"]  # a registry field with its vocabulary (American spelling accepted)
    with pytest.raises(InputError, match="add up to 90%"):
        parse_fibres("cotton 80%, elastane 10%")
    with pytest.raises(InputError, match="is not known"):
        parse_fibres("unobtainium 100%")


def test_tokens(built):
    catalogue, _, _ = built
    with catalogue.session() as session:
        token = create_token(session, name="tests")
        assert verify_token(session, token=token)
        assert not verify_token(session, token=token + "x")
        assert not verify_token(session, token="")


def test_reopen_keeps_everything(backend, built):
    catalogue, ids, _ = built
    again = backend.open(catalogue.root)
    try:
        with again.session() as session:
            assert sample_access.get_sample(session, sample_id=ids["Forest rib"]).name == "Forest rib"
    finally:
        again.close()


def test_filter_values_use_the_vocabulary(built):
    catalogue, _, _ = built
    assert query(catalogue, construction="knit").total == 3  # any case, aliases too
    assert query(catalogue, structure="jersey").total == 2
    assert query(catalogue, fibre=["cotton", "SILK"]).total == 3
    with pytest.raises(InputError, match="is not known"):
        query(catalogue, construction="spaceship")
    with pytest.raises(InputError, match="colour_family 'mauve'"):
        query(catalogue, colour_family="mauve")


def test_given_metadata_overrides_the_capture_under_any_spelling(backend, tmp_path):
    catalogue = backend.open(tmp_path / "cat")
    try:
        folder = synthesize(tmp_path / "rib", kind="rib", size=SIZE, seed=4)  # capture.toml says fibre = merino wool
        sample_id = ingest_capture(catalogue, folder, metadata={"fibres": "cashmere 100%"}).sample_id
        with catalogue.session() as session:
            sample = sample_access.get_sample(session, sample_id=sample_id)
            assert [(f.fibre, f.percent) for f in sample.fibres] == [("Cashmere", 100.0)]
            assert sample.structure == "1 x 1 rib"
    finally:
        catalogue.close()


def test_head_revision_is_alembics_head_and_new_databases_reach_it(backend, tmp_path):
    from alembic.config import Config
    from alembic.script import ScriptDirectory

    from selvedge.catalogue.store import HEAD_REVISION, MIGRATIONS, schema_revision

    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    assert ScriptDirectory.from_config(config).get_heads() == [HEAD_REVISION]
    backend.empty_url(tmp_path / "fresh")  # a database without tables (on SQLite: no file yet)
    catalogue = backend.open(tmp_path / "fresh")
    try:
        assert schema_revision(catalogue.engine) == HEAD_REVISION
    finally:
        catalogue.close()
