"""Full-text search: the one database-specific part of the catalogue.

SQLite uses an FTS5 table ranked by bm25; PostgreSQL a ``tsvector`` column
with a GIN index ranked by ``ts_rank``; any other database falls back to a
case-insensitive substring match.  Callers only see :func:`install`,
:func:`index_sample`, :func:`unindex_sample` and :func:`match`.
"""

from __future__ import annotations

import re

from sqlalchemy import Connection, text
from sqlalchemy.orm import Session

TABLE = "sample_fts"
_WORD = re.compile(r"[^\W_]+", re.UNICODE)


def install(connection: Connection) -> None:
    """Create the full-text index for the connection's database (used by the migration)."""
    dialect = connection.dialect.name
    if dialect == "sqlite":
        connection.execute(
            text(
                f"CREATE VIRTUAL TABLE IF NOT EXISTS {TABLE} USING fts5("
                "sample_id UNINDEXED, body, tokenize = 'unicode61 remove_diacritics 2')"
            )
        )
    elif dialect == "postgresql":
        connection.execute(text(f"CREATE TABLE IF NOT EXISTS {TABLE} (sample_id VARCHAR(36) PRIMARY KEY, body TSVECTOR)"))
        connection.execute(text(f"CREATE INDEX IF NOT EXISTS ix_{TABLE}_body ON {TABLE} USING GIN (body)"))
    else:
        connection.execute(text(f"CREATE TABLE IF NOT EXISTS {TABLE} (sample_id VARCHAR(36) PRIMARY KEY, body TEXT)"))


def uninstall(connection: Connection) -> None:
    connection.execute(text(f"DROP TABLE IF EXISTS {TABLE}"))


def words(query: str) -> list[str]:
    """The searchable words of a query (letters and digits; punctuation is a separator)."""
    return [w.lower() for w in _WORD.findall(query)][:20]


def index_sample(session: Session, *, sample_id: str, body: str) -> None:
    """(Re)index one sample's searchable text."""
    unindex_sample(session, sample_id=sample_id)
    dialect = session.get_bind().dialect.name
    if dialect == "postgresql":
        statement = f"INSERT INTO {TABLE} (sample_id, body) VALUES (:id, to_tsvector('simple', :body))"
    else:
        statement = f"INSERT INTO {TABLE} (sample_id, body) VALUES (:id, :body)"
    session.execute(text(statement), {"id": sample_id, "body": body})


def unindex_sample(session: Session, *, sample_id: str) -> None:
    session.execute(text(f"DELETE FROM {TABLE} WHERE sample_id = :id"), {"id": sample_id})


def match(session: Session, query: str) -> tuple[str, dict[str, object]] | None:
    """SQL for the ids matching ``query`` (every word, as a prefix) with a rank (lower is better).

    Returns ``(sql, params)`` selecting columns ``sample_id, rank``, or None when
    the query has no searchable words.
    """
    terms = words(query)
    if not terms:
        return None
    dialect = session.get_bind().dialect.name
    if dialect == "sqlite":
        expression = " AND ".join(f'"{t}"*' for t in terms)
        return (f"SELECT sample_id, bm25({TABLE}) AS rank FROM {TABLE} WHERE {TABLE} MATCH :q", {"q": expression})
    if dialect == "postgresql":
        expression = " & ".join(f"{t}:*" for t in terms)
        return (
            f"SELECT sample_id, -ts_rank(body, to_tsquery('simple', :q)) AS rank FROM {TABLE} "
            "WHERE body @@ to_tsquery('simple', :q)",
            {"q": expression},
        )
    clauses = " AND ".join(f"lower(body) LIKE :t{i}" for i in range(len(terms)))
    params: dict[str, object] = {f"t{i}": f"%{t}%" for i, t in enumerate(terms)}
    return (f"SELECT sample_id, 0 AS rank FROM {TABLE} WHERE {clauses}", params)
