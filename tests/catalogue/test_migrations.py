"""The migrations build exactly the schema the models (and so the field registry) declare, and 0004 carries
existing catalogues over: tags into ``sample_values``, U3M spellings into English ones.  Both run from an
empty database on SQLite and on PostgreSQL."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import create_engine, inspect, text

from selvedge.catalogue.fields import FIELDS
from selvedge.catalogue.models import Base
from selvedge.catalogue.store import HEAD_REVISION, alembic_config


def _differences(url: str) -> list:
    engine = create_engine(url)
    try:
        with engine.connect() as connection:
            context = MigrationContext.configure(connection, opts={"compare_type": True})
            diff = compare_metadata(context, Base.metadata)
    finally:
        engine.dispose()
    return list(diff)


def test_migrations_match_the_models(backend, tmp_path: Path):
    url = backend.empty_url(tmp_path / "cat")
    catalogue = backend.open(tmp_path / "cat")  # every migration, from an empty database
    catalogue.close()
    assert _differences(url) == []


def test_every_registry_column_is_a_samples_column():
    columns = set(Base.metadata.tables["samples"].columns.keys())
    assert {f.name for f in FIELDS.columns} <= columns
    assert not any(f.name in columns for f in FIELDS.value_lists)  # lists live in sample_values


def test_0004_moves_tags_and_respells_the_vocabulary(backend, tmp_path: Path):
    folder = tmp_path / "old"
    folder.mkdir()
    url = backend.empty_url(folder)
    engine = create_engine(url)
    with engine.begin() as connection:
        config = alembic_config(connection)
        command.upgrade(config, "0003")
        connection.execute(text(
            "INSERT INTO samples (id, name, structure, colour_names, extra, width_px, height_px, dominant_colours, "
            "descriptor_version, source, source_digest, capture, created_at, updated_at) VALUES "
            "('s1', 'Old taffeta', 'TafFeta', '[]', '{}', 8, 8, '[]', 1, 'capture', 'd1', '{}', "
            "'2026-01-01 00:00:00+00', '2026-01-01 00:00:00+00')"))
        connection.execute(text("INSERT INTO sample_fibres (sample_id, position, fibre, percent) VALUES "
                                "('s1', 0, 'Polyamid', 100)"))
        connection.execute(text("INSERT INTO sample_tags (sample_id, tag) VALUES ('s1', 'archive'), ('s1', 'sheer')"))
    catalogue = backend.open(folder)  # migrates to the head
    catalogue.close()
    try:
        with engine.connect() as db:
            assert db.execute(text("SELECT version_num FROM alembic_version")).scalar() == HEAD_REVISION
            assert db.execute(text("SELECT structure FROM samples")).scalar() == "Taffeta"
            assert db.execute(text("SELECT fibre FROM sample_fibres")).scalar() == "Polyamide"
            values = db.execute(text("SELECT field, value FROM sample_values ORDER BY value")).all()
            assert [tuple(row) for row in values] == [("tags", "archive"), ("tags", "sheer")]
            assert "sample_tags" not in inspect(db).get_table_names()
            assert "sample_fts" not in inspect(db).get_table_names()  # 0001's full-text table went in 0005
    finally:
        engine.dispose()
