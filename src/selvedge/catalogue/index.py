"""An in-memory columnar index of the catalogue for filtering, facet counts and sorting.

Counting eight facets with SQL GROUP BYs costs tens of milliseconds on 10,000
samples; the same over NumPy columns costs well under one.  The index holds
only what filters, facets and sort orders need (codes per facet, numbers,
sort ranks, the primary colour, surface descriptors); pages of full rows are
still read from the database.  It is rebuilt when the catalogue changes,
which one cheap query detects (the write generation every write bumps).

Each process keeps its own index (one :class:`IndexCache` per database URL),
so the processes of ``selvedge serve --workers N`` each notice another's
writes through that generation.  :meth:`IndexCache.get` rebuilds in the
caller's thread (the command line, the server's start-up);
:meth:`IndexCache.rebuild` is what the server runs in a worker thread, from a
snapshot of its own, swapping the finished index in with one assignment so a
reader holds either the whole old index or the whole new one
(:mod:`selvedge.server.deps` says what a reader of the API sees).
"""

from __future__ import annotations

import functools
import gc
import os
import threading
import time
import weakref
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np
from sqlalchemy import Engine, select
from sqlalchemy.orm import Session

from selvedge.catalogue import columns
from selvedge.catalogue.columns import Codes, Pairs
from selvedge.catalogue.entries import FibreShare, SampleCard, SampleEntry, read_entries
from selvedge.catalogue.fields import FIELDS, FieldRegistry
from selvedge.catalogue.models import ALL_SAMPLES, CatalogueState, SampleChange
from selvedge.catalogue.searchwords import text_fields
from selvedge.catalogue.textsearch import TextIndex

__all__ = ["TEXT_CACHE_SIZE", "CatalogueIndex", "Codes", "FibreShare", "IndexCache", "Pairs", "SampleCard",
           "build_index", "change_key", "changes_since", "current_index", "engine_index_cache", "index_cache",
           "read_generation", "refresh_index", "release_generation_reader", "update_index"]

#: Full-text results remembered per catalogue generation (typing a query repeats its prefixes).
TEXT_CACHE_SIZE = 256
#: Tests only: a background rebuild (:meth:`IndexCache.rebuild`) that has built its index waits, before
#: swapping it in, until this file exists — so a test can hold a rebuild open for as long as it needs.
#: Read once, here; unset (always, outside tests) it costs nothing.
TEST_GATE_ENV = "SELVEDGE_TEST_INDEX_GATE"
_TEST_GATE: Final = os.environ.get(TEST_GATE_ENV) or None
#: An update instead of a rebuild when a write changed at most this share of the samples (or 100)...
UPDATE_SHARE = 0.1
#: ...and the index has been updated fewer times than this since it was built (each update leaves Tantivy
#: a segment and deleted documents, and the suggestions' word list a layer; a rebuild starts clean).
MAX_UPDATES = 1000

@dataclass
class CatalogueIndex:
    key: tuple
    ids: list[str]
    position: dict[str, int]
    single: dict[str, Codes]  # by facet parameter
    multi: dict[str, Pairs]  # by facet parameter
    numbers: dict[str, np.ndarray]  # range fields by range prefix, NaN where unknown
    created_order: np.ndarray  # positions, oldest first
    name_order: np.ndarray  # positions, by name
    lab: np.ndarray  # (N, 3), NaN where unknown
    descriptors: np.ndarray  # (N, D) float32, zero rows where unknown
    has_descriptor: np.ndarray
    cards: list[SampleCard]
    text: TextIndex | None = None  # the full-text engine over the same samples
    text_positions: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # engine ordinal -> position
    fields: FieldRegistry = FIELDS
    text_cache: dict[tuple, Any] = field(default_factory=dict)
    #: Anything a reader derives once per index (facet count tables).
    derived: dict[Any, Any] = field(default_factory=dict)
    #: The samples as read (by position), from which an update assembles the next index.
    entries: list[SampleEntry] = field(default_factory=list)
    #: What readers derive once per sample (the server's result cards), by sample id; carried over by an
    #: update for the samples it did not change.
    per_sample: dict[str, dict[Any, Any]] = field(default_factory=dict)
    #: Updates since the last full build.
    updates: int = 0
    #: What an update re-sorts by: ids, creation times and lower-case names as arrays, by position.
    id_array: np.ndarray = field(default_factory=lambda: np.zeros(0, str))
    created: np.ndarray = field(default_factory=lambda: np.zeros(0))
    name_keys: np.ndarray = field(default_factory=lambda: np.zeros(0, str))

    @property
    def weight(self) -> np.ndarray:
        return self.numbers["weight"]

    @property
    def size(self) -> int:
        return len(self.ids)

    @property
    def generation(self) -> int:
        """The catalogue's write generation this index was built at (or after: see :func:`change_key`)."""
        return int(self.key[1] or 0)

    def codes_for(self, facet: str, values: tuple[str, ...]) -> np.ndarray:
        entry = self.single[facet] if facet in self.single else self.multi[facet]
        return np.array([entry.lookup[v] for v in values if v in entry.lookup], dtype=np.int64)

    def mask_for(self, facet: str, values: tuple[str, ...]) -> np.ndarray:
        """Samples having any of ``values`` for ``facet``."""
        entry = self.single[facet] if facet in self.single else self.multi[facet]
        chosen = np.zeros(len(entry.values) + 1, bool)  # the extra last slot is code -1, "none"
        chosen[self.codes_for(facet, values)] = True
        if facet in self.single:
            return chosen[entry.codes]
        pairs = self.multi[facet]  # the entry above
        mask = np.zeros(self.size, bool)
        mask[pairs.positions[chosen[pairs.codes]]] = True
        return mask

    def text_ranks(self, query: tuple, compute: Callable[[], Any]) -> Any:
        """Full-text ranks for ``query``, remembered for this generation of the catalogue."""
        cached = self.text_cache.get(query)
        if cached is None:
            cached = compute()
            if len(self.text_cache) >= TEXT_CACHE_SIZE:
                self.text_cache.pop(next(iter(self.text_cache)))
            self.text_cache[query] = cached
        return cached

    def single_counts(self, facets: Sequence[str], mask: np.ndarray) -> dict[str, list[tuple[str, int]]]:
        """:meth:`counts` of several single-valued facets over one mask, in one pass (one ``bincount``
        over their codes stacked with offsets, rather than one per facet)."""
        key = ("stack", tuple(facets))
        stacked = self.derived.get(key)
        if stacked is None:
            offsets, rows, start = [], [], 0
            for name in facets:
                entry = self.single[name]
                size = len(entry.values) + 1  # the last slot takes "none" (code -1)
                rows.append(np.where(entry.codes >= 0, entry.codes, size - 1) + start)
                offsets.append((start, size))
                start += size
            stacked = self.derived[key] = (np.stack(rows) if rows else np.zeros((0, self.size), np.int64),
                                           offsets, start)
        matrix, offsets, total = stacked
        counts = np.bincount(matrix[:, mask].ravel(), minlength=total)
        result = {}
        for name, (start, size) in zip(facets, offsets, strict=True):
            own = counts[start : start + size - 1]
            present = np.flatnonzero(own)
            order = present[np.lexsort((present, -own[present]))]
            values = self.single[name].values
            result[name] = [(values[k], int(c)) for k, c in zip(order.tolist(), own[order].tolist(), strict=True)]
        return result

    def multi_counts(self, facets: Sequence[str], mask: np.ndarray) -> dict[str, list[tuple[str, int]]]:
        """:meth:`counts` of several multi-valued facets over one mask, in one pass (their pairs stacked
        with offsets, one gather and one ``bincount``)."""
        key = ("pairs", tuple(facets))
        stacked = self.derived.get(key)
        if stacked is None:
            offsets, owners, values, start = [], [], [], 0
            for name in facets:
                entry = self.multi[name]
                owners.append(entry.positions)
                values.append(entry.codes.astype(np.int64) + start)
                offsets.append((start, len(entry.values)))
                start += len(entry.values)
            stacked = self.derived[key] = (np.concatenate(owners) if owners else np.zeros(0, np.int64),
                                           np.concatenate(values) if values else np.zeros(0, np.int64), offsets, start)
        positions, codes, offsets, total = stacked
        counts = np.bincount(codes[mask[positions]], minlength=total)
        return {name: self._ranked_counts(self.multi[name].values, counts[start : start + size])
                for name, (start, size) in zip(facets, offsets, strict=True)}

    @staticmethod
    def _ranked_counts(values: list[str], counts: np.ndarray) -> list[tuple[str, int]]:
        present = np.flatnonzero(counts)
        order = present[np.lexsort((present, -counts[present]))]  # most first; values are sorted, so ties by value
        return [(values[k], int(c)) for k, c in zip(order.tolist(), counts[order].tolist(), strict=True)]

    def counts(self, facet: str, mask: np.ndarray) -> list[tuple[str, int]]:
        """(value, samples) for the samples in ``mask``, most first."""
        entry: Codes | Pairs
        if facet in self.single:
            entry = self.single[facet]
            codes = entry.codes[mask]
            counts = np.bincount(codes[codes >= 0], minlength=len(entry.values))
        else:
            entry = self.multi[facet]
            selected = mask[entry.positions]
            counts = np.bincount(entry.codes[selected], minlength=len(entry.values))
        present = np.flatnonzero(counts)
        order = present[np.lexsort((present, -counts[present]))]  # most first; values are sorted, so ties by value
        values = entry.values
        return [(values[k], int(c)) for k, c in zip(order.tolist(), counts[order].tolist(), strict=True)]


def change_key(session: Session) -> tuple:
    """What identifies the catalogue's state: its URL and write generation (one indexed read).

    Read it before the rows an index is built from: where each statement sees the latest commit
    (PostgreSQL's read committed) the rows are then at least as new as the key, never older — at worst
    a later request sees a newer generation and rebuilds once more; no write goes unseen.
    """
    generation = session.scalar(select(CatalogueState.generation).where(CatalogueState.id == 1))
    return (session.get_bind().engine.url.render_as_string(hide_password=True), generation)


_GENERATION_SQL = "SELECT generation FROM catalogue_state WHERE id = 1"


class _GenerationReaders(threading.local):
    """Per thread, a database connection of its own for :func:`read_generation`, by engine (weakly: a
    dropped engine takes its connection with it)."""

    def __init__(self) -> None:
        self.connections: weakref.WeakKeyDictionary[Engine, Any] = weakref.WeakKeyDictionary()


_readers = _GenerationReaders()


def read_generation(engine: Engine) -> tuple[str, int]:
    """:func:`change_key` from the engine: one plain statement on a connection this thread keeps for it.

    The server asks this before every search: on a kept connection it costs a statement (~15 µs on
    SQLite) instead of a pool checkout, its liveness ping and the ORM's compilation (~0.5 ms under load).
    The transaction the driver opens is ended at once, so the next read sees the latest commit and
    PostgreSQL never holds an idle transaction.  A connection that fails is dropped and the read tried
    once on a new one (a restarted database server).
    """
    for attempt in (0, 1):
        connection = _readers.connections.get(engine)
        if connection is None:
            connection = _readers.connections[engine] = engine.raw_connection()
        try:
            cursor = connection.cursor()
            try:
                cursor.execute(_GENERATION_SQL)
                row = cursor.fetchone()
            finally:
                cursor.close()
            connection.rollback()
            return (_url_key(engine), int(row[0] or 0) if row else 0)
        except engine.dialect.loaded_dbapi.Error:
            _readers.connections.pop(engine, None)
            try:
                connection.invalidate()
            except Exception:  # noqa: BLE001 - already broken; the new connection is what matters
                pass
            if attempt:
                raise
    raise AssertionError("unreachable")


def release_generation_reader(engine: Engine) -> None:
    """Return this thread's :func:`read_generation` connection for ``engine`` (before disposing of it)."""
    connection = _readers.connections.pop(engine, None)
    if connection is not None:
        connection.close()


@functools.lru_cache(maxsize=16)
def _url_key_of(url: Any) -> str:
    return url.render_as_string(hide_password=True)


def _url_key(engine: Engine) -> str:
    return _url_key_of(engine.url)


def changes_since(session: Session, since: int, until: int) -> set[str] | None:
    """The ids of the samples the writes after generation ``since`` (up to ``until``) changed; None when
    the change log cannot say (a write that changed every sample, or generations it no longer keeps)."""
    if until < since:
        return None
    rows = session.execute(select(SampleChange.generation, SampleChange.sample_id)
                           .where(SampleChange.generation > since, SampleChange.generation <= until)).all()
    if len({generation for generation, _ in rows}) != until - since:
        return None
    changed = {sample_id for _, sample_id in rows}
    return None if ALL_SAMPLES in changed else changed


def _with_text(built: dict[str, Any], key: tuple, registry: FieldRegistry, text: TextIndex,
               **rest: Any) -> CatalogueIndex:
    return CatalogueIndex(key=key, text=text, fields=registry, **built, **rest,
                          text_positions=text.positions(built["position"]))


def build_index(session: Session, key: tuple, *, registry: FieldRegistry = FIELDS) -> CatalogueIndex:
    """The index of every sample, read afresh."""
    read = read_entries(session, registry)
    text = TextIndex.build(((e.id, document) for e, document in read), fields=text_fields(registry))
    text.prepare_suggestions()  # here, in the building thread, not in the first empty search
    return _with_text(columns.assemble([e for e, _ in read], registry), key, registry, text)


def update_index(session: Session, index: CatalogueIndex, key: tuple, changed: set[str]) -> CatalogueIndex:
    """The index after writes that changed the samples ``changed`` (added, edited or deleted): those are
    read again, the other entries reused; ``index`` itself is left as it was for readers holding it."""
    registry = index.fields
    if index.text is None:
        return build_index(session, key, registry=registry)
    read = {e.id: (e, document) for e, document in read_entries(session, registry, sorted(changed))}
    text = index.text.updated(((i, document) for i, (_, document) in read.items()), removed=changed - set(read))
    per_sample = dict(index.per_sample)  # one C-level copy: safe beside readers adding to it
    for sample_id in changed:
        per_sample.pop(sample_id, None)
    patched = columns.patch(index, {i: e for i, (e, _) in read.items()}, changed)
    return _with_text(patched, key, registry, text, per_sample=per_sample, updates=index.updates + 1)


def refresh_index(session: Session, current: CatalogueIndex | None, key: tuple, *,
                  registry: FieldRegistry = FIELDS) -> CatalogueIndex:
    """The index at ``key``: ``current`` updated with the samples written since, when the change log says
    which and they are few (:data:`UPDATE_SHARE`, :data:`MAX_UPDATES`), else built afresh."""
    if current is not None and current.key[0] == key[0] and current.fields is registry:
        if current.key == key:
            return current
        changed = changes_since(session, current.generation, int(key[1] or 0))
        if (changed is not None and len(changed) <= max(100, UPDATE_SHARE * current.size)
                and current.updates < MAX_UPDATES):
            return update_index(session, current, key, changed)
    return build_index(session, key, registry=registry)


class IndexCache:
    """The current index of one catalogue in this process, and how it is rebuilt.

    One build at a time (a lock): a caller that finds a build running waits for it and then uses its
    result if that is new enough.  A finished index replaces the old one in one assignment; readers
    holding the old one keep it (it is never changed, only dropped).
    """

    def __init__(self, registry: FieldRegistry = FIELDS) -> None:
        self.registry = registry
        self._lock = threading.Lock()
        self._index: CatalogueIndex | None = None
        #: Run on each new index before it is swapped in, in the building thread: what readers would
        #: otherwise derive on first use (the server's result cards) is made there, off the event loop,
        #: and frozen with the index (so the garbage collector never rescans it).
        self.prepare: Callable[[CatalogueIndex], None] | None = None

    @property
    def index(self) -> CatalogueIndex | None:
        """The current index (None before the first build), without checking that it is up to date."""
        return self._index

    def get(self, session: Session) -> CatalogueIndex:
        """The index at ``session``'s generation, built in this thread if the current one is not."""
        key = change_key(session)
        index = self._index
        if index is not None and index.key == key:
            return index
        with self._lock:
            if self._index is None or self._index.key != key:
                self._swap(self._prepared(refresh_index(session, self._index, key, registry=self.registry)))
            assert self._index is not None
            return self._index

    def rebuild(self, open_session: Callable[[], AbstractContextManager[Session]]) -> CatalogueIndex:
        """Build the index from a fresh snapshot and swap it in (unless the current one is as new).

        Blocking (a tenth to a second of CPU on a big catalogue): the server calls it in a worker thread.
        On an error nothing is swapped and the error propagates.
        """
        with self._lock:
            with open_session() as session:
                key = change_key(session)
                current = self._index
                if current is not None and current.key[0] == key[0] and current.generation >= int(key[1] or 0):
                    return current
                built = self._prepared(refresh_index(session, current, key, registry=self.registry))
            if _TEST_GATE is not None:
                while not os.path.exists(_TEST_GATE):
                    time.sleep(0.02)
            self._swap(built)
            return built

    def _prepared(self, index: CatalogueIndex) -> CatalogueIndex:
        if self.prepare is not None:
            self.prepare(index)
        return index

    def _swap(self, index: CatalogueIndex) -> None:
        self._index = index
        # The index is long-lived and acyclic: keep the collector from rescanning it
        # (a full collection over it stalls every request in flight for ~0.1 s).
        gc.collect()
        gc.freeze()


#: One cache per process (keyed by database URL, so several catalogues don't mix).
_caches: dict[tuple[str, int], IndexCache] = {}
_caches_lock = threading.Lock()


def index_cache(url: str, registry: FieldRegistry = FIELDS) -> IndexCache:
    """This process's cache for the catalogue at ``url`` (as :func:`change_key` renders it)."""
    with _caches_lock:
        key = (url, id(registry))
        if key not in _caches:
            _caches[key] = IndexCache(registry)
        return _caches[key]


def engine_index_cache(engine: Engine, registry: FieldRegistry = FIELDS) -> IndexCache:
    """:func:`index_cache` of the catalogue ``engine`` opens."""
    return index_cache(_url_key(engine), registry)


def current_index(session: Session, registry: FieldRegistry = FIELDS) -> CatalogueIndex:
    """The index at ``session``'s generation, rebuilt in this thread if needed (the command line's way)."""
    return index_cache(session.get_bind().engine.url.render_as_string(hide_password=True), registry).get(session)
