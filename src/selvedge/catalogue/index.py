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

import gc
import os
import threading
import time
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from typing import Final, cast

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import InstrumentedAttribute, Session

from selvedge.catalogue.models import CatalogueState, Sample, SampleFibre, SampleFile, SampleTag

#: Single-valued facets and their columns.
SINGLE = {"construction": Sample.construction, "structure": Sample.structure, "colour_family": Sample.colour_family,
          "supplier": Sample.supplier, "source": Sample.source}
#: Full-text results remembered per catalogue generation (typing a query repeats its prefixes).
TEXT_CACHE_SIZE = 256
#: Tests only: a background rebuild (:meth:`IndexCache.rebuild`) that has built its index waits, before
#: swapping it in, until this file exists — so a test can hold a rebuild open for as long as it needs.
#: Read once, here; unset (always, outside tests) it costs nothing.
TEST_GATE_ENV = "SELVEDGE_TEST_INDEX_GATE"
_TEST_GATE: Final = os.environ.get(TEST_GATE_ENV) or None
#: Multi-valued facets: (table, value column).
MULTI: dict[str, tuple[type[SampleFibre] | type[SampleTag], InstrumentedAttribute[str]]] = {
    "fibre": (SampleFibre, SampleFibre.fibre), "tag": (SampleTag, SampleTag.tag)
}


@dataclass(frozen=True)
class FibreShare:
    fibre: str
    percent: float


@dataclass(frozen=True)
class SampleCard:
    """What a result list shows of a sample, held in the index so a page needs no query."""

    id: str
    name: str
    construction: str | None
    structure: str | None
    fibres: tuple[FibreShare, ...]
    colour_family: str | None
    dominant_colours: list
    weight_gsm: float | None
    thumbnail_digest: str | None
    thumbnail_extension: str | None

    @property
    def colour_hex(self) -> str | None:
        colours = self.dominant_colours or []
        return colours[0].get("hex") if colours and isinstance(colours[0], dict) else None


@dataclass
class Codes:
    """A facet's values as integer codes into ``values`` (-1: none)."""

    values: list[str]
    codes: np.ndarray  # (N,) for single-valued facets

    def __post_init__(self) -> None:
        self.lookup = {v: k for k, v in enumerate(self.values)}


@dataclass
class Pairs:
    """A multi-valued facet as (sample position, value code) pairs."""

    values: list[str]
    positions: np.ndarray
    codes: np.ndarray

    def __post_init__(self) -> None:
        self.lookup = {v: k for k, v in enumerate(self.values)}


@dataclass
class CatalogueIndex:
    key: tuple
    ids: list[str]
    position: dict[str, int]
    single: dict[str, Codes]
    multi: dict[str, Pairs]
    weight: np.ndarray
    width: np.ndarray
    created_order: np.ndarray  # positions, oldest first
    name_order: np.ndarray  # positions, by name
    lab: np.ndarray  # (N, 3), NaN where unknown
    descriptors: np.ndarray  # (N, D) float32, zero rows where unknown
    has_descriptor: np.ndarray
    cards: list[SampleCard]
    text_cache: dict[str, dict[str, float]] = field(default_factory=dict)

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

    def text_ranks(self, query: str, compute) -> dict[str, float]:
        """Full-text ranks for ``query``, remembered for this generation of the catalogue."""
        cached = self.text_cache.get(query)
        if cached is None:
            cached = compute()
            if len(self.text_cache) >= TEXT_CACHE_SIZE:
                self.text_cache.pop(next(iter(self.text_cache)))
            self.text_cache[query] = cached
        return cached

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
        order = sorted((k for k in range(len(entry.values)) if counts[k]), key=lambda k: (-counts[k], entry.values[k]))
        return [(entry.values[k], int(counts[k])) for k in order]


def _encode(values: list[str | None]) -> Codes:
    vocabulary = sorted({v for v in values if v is not None})
    lookup = {v: k for k, v in enumerate(vocabulary)}
    return Codes(vocabulary, np.array([lookup.get(v, -1) if v is not None else -1 for v in values], np.int32))


def change_key(session: Session) -> tuple:
    """What identifies the catalogue's state: its URL and write generation (one indexed read).

    Read it before the rows an index is built from: where each statement sees the latest commit
    (PostgreSQL's read committed) the rows are then at least as new as the key, never older — at worst
    a later request sees a newer generation and rebuilds once more; no write goes unseen.
    """
    generation = session.scalar(select(CatalogueState.generation).where(CatalogueState.id == 1))
    return (session.get_bind().engine.url.render_as_string(hide_password=True), generation)


def build_index(session: Session, key: tuple) -> CatalogueIndex:
    rows = session.execute(
        select(Sample.id, Sample.name, Sample.weight_gsm, Sample.width_cm, Sample.created_at, Sample.colour_l,
               Sample.colour_a, Sample.colour_b, Sample.surface_descriptor, *SINGLE.values(),
               Sample.dominant_colours)
    ).all()
    ids = [r[0] for r in rows]
    position = {sample_id: k for k, sample_id in enumerate(ids)}
    # Columns 9.. are the SINGLE ones, all str | None.
    single = {name: _encode(cast("list[str | None]", [r[9 + k] for r in rows])) for k, name in enumerate(SINGLE)}
    multi = {}
    for name, (table, column) in MULTI.items():
        pairs = session.execute(select(table.sample_id, column)).all()
        vocabulary = sorted({v for _, v in pairs})
        lookup = {v: k for k, v in enumerate(vocabulary)}
        kept = [(position[s], lookup[v]) for s, v in pairs if s in position]
        multi[name] = Pairs(
            vocabulary,
            np.array([p for p, _ in kept], np.int64),
            np.array([c for _, c in kept], np.int32),
        )
    sizes = {len(r[8]) for r in rows if r[8] is not None}
    width = (max(sizes) // 4) if sizes else 0
    descriptors = np.zeros((len(rows), width), np.float32)
    has = np.zeros(len(rows), bool)
    for k, r in enumerate(rows):
        if r[8] is not None and len(r[8]) == width * 4:
            descriptors[k] = np.frombuffer(r[8], np.float32)
            has[k] = True
    lengths = np.linalg.norm(descriptors, axis=1, keepdims=True)
    descriptors /= np.where(lengths > 0, lengths, 1.0)
    created = np.array([r[4].timestamp() if r[4] is not None else 0.0 for r in rows])
    fibres: dict[str, list[FibreShare]] = {}
    for sample_id, fibre, percent in session.execute(
        select(SampleFibre.sample_id, SampleFibre.fibre, SampleFibre.percent).order_by(
            SampleFibre.sample_id, SampleFibre.position)
    ).all():
        fibres.setdefault(sample_id, []).append(FibreShare(fibre, percent))
    thumbnails = {
        sample_id: (digest, extension)
        for sample_id, digest, extension in session.execute(
            select(SampleFile.sample_id, SampleFile.digest, SampleFile.extension).where(SampleFile.role == "thumbnail")
        ).all()
    }
    construction_at: Final = 9
    structure_at: Final = 10
    family_at: Final = 11
    cards = [
        SampleCard(
            id=r[0], name=r[1], construction=r[construction_at], structure=r[structure_at],
            fibres=tuple(fibres.get(r[0], ())), colour_family=r[family_at], dominant_colours=r[14] or [],
            weight_gsm=r[2], thumbnail_digest=thumbnails.get(r[0], (None, None))[0],
            thumbnail_extension=thumbnails.get(r[0], (None, None))[1],
        )
        for r in rows
    ]
    return CatalogueIndex(
        key=key,
        ids=ids,
        position=position,
        single=single,
        multi=multi,
        weight=np.array([r[2] if r[2] is not None else np.nan for r in rows], float),
        width=np.array([r[3] if r[3] is not None else np.nan for r in rows], float),
        created_order=np.lexsort((np.array(ids), created)),
        name_order=np.array(sorted(range(len(rows)), key=lambda k: (rows[k][1].lower(), ids[k])), np.int64),
        lab=np.array([[r[5], r[6], r[7]] if r[5] is not None else [np.nan] * 3 for r in rows], float).reshape(-1, 3),
        descriptors=descriptors,
        has_descriptor=has,
        cards=cards,
    )


class IndexCache:
    """The current index of one catalogue in this process, and how it is rebuilt.

    One build at a time (a lock): a caller that finds a build running waits for it and then uses its
    result if that is new enough.  A finished index replaces the old one in one assignment; readers
    holding the old one keep it (it is never changed, only dropped).
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._index: CatalogueIndex | None = None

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
                self._swap(build_index(session, key))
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
                built = build_index(session, key)
            if _TEST_GATE is not None:
                while not os.path.exists(_TEST_GATE):
                    time.sleep(0.02)
            self._swap(built)
            return built

    def _swap(self, index: CatalogueIndex) -> None:
        self._index = index
        # The index is long-lived and acyclic: keep the collector from rescanning it
        # (a full collection over it stalls every request in flight for ~0.1 s).
        gc.collect()
        gc.freeze()


#: One cache per process (keyed by database URL, so several catalogues don't mix).
_caches: dict[str, IndexCache] = {}
_caches_lock = threading.Lock()


def index_cache(url: str) -> IndexCache:
    """This process's cache for the catalogue at ``url`` (as :func:`change_key` renders it)."""
    with _caches_lock:
        return _caches.setdefault(url, IndexCache())


def current_index(session: Session) -> CatalogueIndex:
    """The index at ``session``'s generation, rebuilt in this thread if needed (the command line's way)."""
    return index_cache(session.get_bind().engine.url.render_as_string(hide_password=True)).get(session)
