"""What the search index keeps of each sample, read from its rows.

:func:`read_entries` reads every sample, or the few a write changed, into one
:class:`SampleEntry` each (its facet values, numbers, colour, descriptor and
result card) and its full-text document.  :mod:`selvedge.catalogue.index`
assembles the columns from the entries; an update re-reads only the changed
samples and reuses the other entries as they are.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from selvedge.catalogue.fields import FieldRegistry
from selvedge.catalogue.licences import default_licence
from selvedge.catalogue.models import Sample, SampleFibre, SampleFile, SampleValue
from selvedge.catalogue.rows import text_document
from selvedge.catalogue.searchwords import COLOUR_TEXT

#: Ids per ``IN (...)`` list when reading changed samples (well under every database's parameter limit).
ID_BATCH = 500


@dataclass(frozen=True)
class FibreShare:
    fibre: str
    percent: float


@dataclass(frozen=True)
class SampleCard:
    """What a result list shows of a sample, held in the index so a page needs no query.

    ``values`` holds the registry's card fields (``Field.card``) by name; fibres as :class:`FibreShare` s.
    """

    id: str
    name: str
    values: dict[str, Any]
    colour_family: str | None
    dominant_colours: list
    thumbnail_digest: str | None
    thumbnail_extension: str | None

    @property
    def colour_hex(self) -> str | None:
        colours = self.dominant_colours or []
        return colours[0].get("hex") if colours and isinstance(colours[0], dict) else None

    @property
    def fibres(self) -> tuple[FibreShare, ...]:
        return tuple(self.values.get("fibres") or ())


@dataclass(frozen=True)
class SampleEntry:
    """One sample as the index holds it.

    ``single`` maps each single-valued facet to its value (None: none); ``multi`` each multi-valued
    facet to its (value, amount) pairs (amount: a fibre's percentage, else 0); ``numbers`` each range
    to its value (NaN: unknown); ``descriptor`` is the stored surface descriptor (float32 bytes).
    """

    id: str
    name: str
    created: float  # POSIX seconds
    lab: tuple[float, float, float] | None
    descriptor: bytes | None
    single: dict[str, str | None]
    multi: dict[str, tuple[tuple[str, float], ...]]
    numbers: dict[str, float]
    card: SampleCard


def _in_batches(column: Any, ids: Sequence[str] | None) -> Iterator[Any]:
    """``WHERE column IN (...)`` clauses over ``ids`` in batches; one clause-less pass when ``ids`` is None."""
    if ids is None:
        yield None
        return
    for start in range(0, len(ids), ID_BATCH):
        yield column.in_(ids[start : start + ID_BATCH])


def _select_all(session: Session, statement: Any, column: Any, ids: Sequence[str] | None) -> list[Any]:
    rows: list[Any] = []
    for clause in _in_batches(column, ids):
        rows += session.execute(statement if clause is None else statement.where(clause)).all()
    return rows


def read_entries(session: Session, registry: FieldRegistry, ids: Sequence[str] | None = None
                 ) -> list[tuple[SampleEntry, dict[str, list[str]]]]:
    """Every sample (``ids`` None), or those of ``ids`` that exist, as (entry, full-text document).

    Rows are read by name, never by position, so a column more shifts nothing.
    """
    columns = {spec.name: getattr(Sample, spec.name) for spec in registry.columns if hasattr(Sample, spec.name)}
    base = (Sample.id, Sample.created_at, Sample.colour_l, Sample.colour_a, Sample.colour_b,
            Sample.surface_descriptor, Sample.dominant_colours, Sample.extra)
    wanted = None if ids is None else sorted(set(ids))
    rows = _select_all(session, select(*base, *columns.values()), Sample.id, wanted)
    fibres: dict[str, list[FibreShare]] = {}
    shares = _select_all(session, select(SampleFibre.sample_id, SampleFibre.fibre, SampleFibre.percent,
                                         SampleFibre.position), SampleFibre.sample_id, wanted)
    for sample_id, fibre, percent, _ in sorted(shares, key=lambda r: (r[0], r[3])):
        fibres.setdefault(sample_id, []).append(FibreShare(fibre, percent))
    lists = _value_lists(session, wanted)
    thumbnails = {sample_id: (digest, extension) for sample_id, digest, extension in _select_all(
        session, select(SampleFile.sample_id, SampleFile.digest, SampleFile.extension)
        .where(SampleFile.role == "thumbnail"), SampleFile.sample_id, wanted)}
    licence_fallback = default_licence(session)
    reader = _EntryReader(registry, set(columns), fibres, lists, thumbnails, licence_fallback)
    return [(reader.entry(r), reader.document(r)) for r in rows]


def _value_lists(session: Session, ids: Sequence[str] | None) -> dict[str, dict[str, list[str]]]:
    """``sample_values`` lists: sample id → field → values in order."""
    lists: dict[str, dict[str, list[str]]] = {}
    statement = select(SampleValue.sample_id, SampleValue.field, SampleValue.value, SampleValue.position)
    rows = _select_all(session, statement, SampleValue.sample_id, ids)
    for sample_id, name, value, _ in sorted(rows, key=lambda r: (r[0], r[1], r[3])):
        lists.setdefault(sample_id, {}).setdefault(name, []).append(value)
    return lists


class _EntryReader:
    """Turns rows (and the lists read beside them) into entries and documents, as the registry says."""

    def __init__(self, registry: FieldRegistry, columns: set[str], fibres: dict[str, list[FibreShare]],
                 lists: dict[str, dict[str, list[str]]], thumbnails: dict[str, tuple[str, str]],
                 licence_fallback: str) -> None:
        self.registry = registry
        self.fibres, self.lists, self.thumbnails = fibres, lists, thumbnails
        self.licence_fallback = licence_fallback
        self.single = [(spec.facet, spec.name) for spec in registry.facets if spec.facet and not spec.multi]
        self.multi = [(spec.facet, spec.name, spec.storage) for spec in registry.facets if spec.facet and spec.multi]
        self.ranges = [(spec.range, spec.name) for spec in registry.ranges if spec.range and spec.name in columns]
        self.card_columns = [spec.name for spec in registry.cards if spec.name in columns]
        self.card_lists = [spec.name for spec in registry.cards if spec.storage == "values"]
        self.text_columns = [spec.name for spec in registry.text if spec.name in columns]

    def entry(self, r: Any) -> SampleEntry:
        own = self.lists.get(r.id, {})
        shares = self.fibres.get(r.id, [])
        single: dict[str, str | None] = {}
        for facet, name in self.single:
            value = getattr(r, name)
            # A sample without a licence of its own counts under the catalogue's default.
            single[facet] = (value or self.licence_fallback) if name == "licence" else value
        multi = {facet: tuple((f.fibre, f.percent) for f in shares) if storage == "fibres"
                 else tuple((v, 0.0) for v in own.get(name, ())) for facet, name, storage in self.multi}
        numbers = {prefix: float(getattr(r, name)) if getattr(r, name) is not None else np.nan
                   for prefix, name in self.ranges}
        values: dict[str, Any] = {name: getattr(r, name) for name in self.card_columns}
        values.update({name: tuple(own.get(name, ())) for name in self.card_lists})
        values["fibres"] = tuple(shares)
        digest, extension = self.thumbnails.get(r.id, (None, None))
        card = SampleCard(id=r.id, name=r.name, values=values, colour_family=r.colour_family,
                          dominant_colours=r.dominant_colours or [], thumbnail_digest=digest,
                          thumbnail_extension=extension)
        lab = (r.colour_l, r.colour_a, r.colour_b) if r.colour_l is not None else None
        return SampleEntry(id=r.id, name=r.name, created=r.created_at.timestamp() if r.created_at else 0.0,
                           lab=lab, descriptor=r.surface_descriptor, single=single, multi=multi, numbers=numbers,
                           card=card)

    def document(self, r: Any) -> dict[str, list[str]]:
        """The sample's full-text document (:func:`selvedge.catalogue.rows.text_document`)."""
        fields: dict[str, Any] = {name: getattr(r, name) for name in self.text_columns}
        fields.update(self.lists.get(r.id, {}))
        fields["fibres"] = [{"fibre": f.fibre} for f in self.fibres.get(r.id, ())]
        fields["extra"] = r.extra or {}
        own = list(fields.get(COLOUR_TEXT) or [])
        fields[COLOUR_TEXT] = own + [c["name"] for c in r.dominant_colours or [] if isinstance(c, dict) and c.get("name")]
        return text_document(fields, registry=self.registry)
