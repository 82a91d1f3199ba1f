"""Database models of the catalogue (SQLAlchemy 2, typed declarative).

Only portable column types are used, so the same models serve SQLite (the
embedded default) and a PostgreSQL server.  Full-text search, the one
database-specific part, lives in :mod:`selvedge.catalogue.fts`.
"""

from __future__ import annotations

import uuid
from datetime import datetime, timezone
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from sqlalchemy import JSON, DateTime, Float, ForeignKey, Index, Integer, LargeBinary, String, Text, UniqueConstraint
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

from selvedge.catalogue.fields import FIELDS, FieldRegistry


def utc_now() -> datetime:
    return datetime.now(timezone.utc)


def new_id() -> str:
    return str(uuid.uuid4())


class Base(DeclarativeBase):
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON}


#: Column lengths fixed by the first migration (a new text column gets its field's ``max_length``).
_LEGACY_LENGTHS = {"construction": 40, "colour_family": 20, "source": 20}
#: Columns whose non-null default the first migration set.
_DEFAULTS: dict[str, Any] = {"source": "capture"}


def metadata_columns(registry: FieldRegistry) -> dict[str, Any]:
    """The ``samples`` columns of the registry's column fields: name → ``mapped_column``.

    Text of up to 200 characters is a VARCHAR, longer text TEXT, numbers FLOAT, vocabulary values
    VARCHAR(60), JSON lists JSON; facets, ranges and names are indexed.
    """
    columns: dict[str, Any] = {}
    for f in registry.columns:
        if f.storage == "json":
            columns[f.name] = mapped_column(JSON, default=list, nullable=False)
            continue
        kind: Any
        if f.kind == "number":
            kind = Float
        elif f.kind == "text" and (f.max_length or 0) > 200:
            kind = Text
        else:
            kind = String(_LEGACY_LENGTHS.get(f.name, f.max_length or 60))
        indexed = bool(f.facet or f.range or f.name in ("name", "article_number"))
        required = f.name == "name" or f.name in _DEFAULTS
        columns[f.name] = mapped_column(kind, index=indexed, nullable=not required, default=_DEFAULTS.get(f.name))
    return columns


class Sample(Base):
    """One textile sample: its metadata, derived descriptors and files.

    The metadata columns come from the field registry (:data:`selvedge.catalogue.fields.FIELDS`), so
    they are not spelled out here; read them as ``sample.weight_gsm`` or ``getattr(sample, field.name)``.
    """

    if TYPE_CHECKING:  # the registry's columns, for the type checker
        def __getattr__(self, name: str) -> Any: ...

    __tablename__ = "samples"

    id: Mapped[str] = mapped_column(String(36), primary_key=True, default=new_id)
    # One column per registry field stored in ``samples`` (see :func:`metadata_columns`).
    locals().update(metadata_columns(FIELDS))
    extra: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    #: Colourways: samples sharing this key (a sample id) are colourways of each other (linked by hand;
    #: samples sharing an article number are colourways without it).
    colourway: Mapped[str | None] = mapped_column(String(36), index=True)

    # Physical description (mm).
    pixel_size_mm: Mapped[float | None] = mapped_column(Float)
    width_mm: Mapped[float | None] = mapped_column(Float)
    height_mm: Mapped[float | None] = mapped_column(Float)
    width_px: Mapped[int] = mapped_column(Integer)
    height_px: Mapped[int] = mapped_column(Integer)
    repeat_x_mm: Mapped[float | None] = mapped_column(Float)
    repeat_y_mm: Mapped[float | None] = mapped_column(Float)

    # Derived: the dominant colour (CIELAB) as columns for fast colour search,
    # all dominant colours as JSON, and the surface descriptor as float32 bytes.
    colour_l: Mapped[float | None] = mapped_column(Float)
    colour_a: Mapped[float | None] = mapped_column(Float)
    colour_b: Mapped[float | None] = mapped_column(Float)
    dominant_colours: Mapped[list[Any]] = mapped_column(JSON, default=list)
    surface_descriptor: Mapped[bytes | None] = mapped_column(LargeBinary)
    descriptor_version: Mapped[int] = mapped_column(Integer, default=1)

    source_digest: Mapped[str] = mapped_column(String(64), unique=True)
    capture: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)  # method, statistics, lights…
    # Shading beyond Lambert fitted at ingest (selvedge.capture.material.ShadingFit.to_dict()); None before 0007
    # and for imported maps.
    material: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True, default=None)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now, index=True)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now, onupdate=utc_now)

    fibres: Mapped[list[SampleFibre]] = relationship(
        back_populates="sample", cascade="all, delete-orphan", order_by="SampleFibre.position"
    )
    values: Mapped[list[SampleValue]] = relationship(
        back_populates="sample", cascade="all, delete-orphan", order_by="(SampleValue.field, SampleValue.position)"
    )
    files: Mapped[list[SampleFile]] = relationship(back_populates="sample", cascade="all, delete-orphan")


class SampleFibre(Base):
    __tablename__ = "sample_fibres"
    __table_args__ = (Index("ix_sample_fibres_fibre", "fibre"),)

    sample_id: Mapped[str] = mapped_column(ForeignKey("samples.id", ondelete="CASCADE"), primary_key=True)
    position: Mapped[int] = mapped_column(Integer, primary_key=True)
    fibre: Mapped[str] = mapped_column(String(40))
    percent: Mapped[float] = mapped_column(Float)
    sample: Mapped[Sample] = relationship(back_populates="fibres")


class SampleValue(Base):
    """One value of a multi-valued field (tags, finishes, care, certifications...: ``storage="values"``)."""

    __tablename__ = "sample_values"
    __table_args__ = (Index("ix_sample_values_field_value", "field", "value"),)

    sample_id: Mapped[str] = mapped_column(ForeignKey("samples.id", ondelete="CASCADE"), primary_key=True)
    field: Mapped[str] = mapped_column(String(40), primary_key=True)
    value: Mapped[str] = mapped_column(String(100), primary_key=True)
    position: Mapped[int] = mapped_column(Integer, default=0)
    sample: Mapped[Sample] = relationship(back_populates="values")


class SampleFile(Base):
    """A file of a sample, stored once by content (``digest``) in the blob store.

    ``role`` names what it is: ``map/normal``, ``web/albedo``, ``web/normal@512``,
    ``tile/normal``, ``thumbnail``, ``photo/original/03``, ``photo/web/03``…
    """

    __tablename__ = "sample_files"
    __table_args__ = (UniqueConstraint("sample_id", "role"), Index("ix_sample_files_digest", "digest"))

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    sample_id: Mapped[str] = mapped_column(ForeignKey("samples.id", ondelete="CASCADE"))
    role: Mapped[str] = mapped_column(String(60))
    digest: Mapped[str] = mapped_column(String(64))
    media_type: Mapped[str] = mapped_column(String(60))
    extension: Mapped[str] = mapped_column(String(10))
    size_bytes: Mapped[int] = mapped_column(Integer)
    width: Mapped[int | None] = mapped_column(Integer)
    height: Mapped[int | None] = mapped_column(Integer)
    sample: Mapped[Sample] = relationship(back_populates="files")


class ApiToken(Base):
    """A bearer token for writes; only its SHA-256 is stored."""

    __tablename__ = "api_tokens"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    name: Mapped[str] = mapped_column(String(100))
    digest: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    last_used_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    expires_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))  # None: never


class CatalogueState(Base):
    """One row: the generation, bumped by every write (see :func:`bump_generation`)."""

    __tablename__ = "catalogue_state"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    generation: Mapped[int] = mapped_column(Integer, default=0)
    default_licence: Mapped[str | None] = mapped_column(String(60))  # None: licences.DEFAULT


class SampleChange(Base):
    """Which samples each write changed (:func:`bump_generation` records them), so an index at an older
    generation updates just those instead of rebuilding.  ``sample_id`` :data:`ALL_SAMPLES` marks a write
    that changes every sample's facts (the default licence); only the newest :data:`CHANGES_KEPT`
    generations are kept (an index older than that rebuilds)."""

    __tablename__ = "sample_changes"

    generation: Mapped[int] = mapped_column(Integer, primary_key=True)
    sample_id: Mapped[str] = mapped_column(String(36), primary_key=True)  # no foreign key: deletions are kept


#: :attr:`SampleChange.sample_id` of a change to every sample.
ALL_SAMPLES = "*"
#: Generations the change log keeps.
CHANGES_KEPT = 10_000


def sample_column(name: str) -> Any:
    """The mapped attribute of a registry column (``Sample.weight_gsm``), for queries: the registry's columns
    are added to :class:`Sample` when it is built, so the type checker cannot see them as class attributes."""
    return getattr(Sample, name)


def bump_generation(session, samples: Iterable[str] | None) -> int:
    """Mark the catalogue changed, inside the caller's transaction: a new generation, with the ids of the
    ``samples`` the write changed (None: every sample) in the change log.  Returns the new generation.

    The update comes first in a write's transaction, so the writer holds the catalogue's write lock from
    there (:func:`selvedge.catalogue.store.lock_writes`) and generations are committed in order.
    """
    from sqlalchemy import delete, insert, select, update

    session.execute(update(CatalogueState).where(CatalogueState.id == 1).values(generation=CatalogueState.generation + 1))
    generation = int(session.scalar(select(CatalogueState.generation).where(CatalogueState.id == 1)))
    changed = [ALL_SAMPLES] if samples is None else sorted(set(samples))
    if changed:
        session.execute(insert(SampleChange), [{"generation": generation, "sample_id": i} for i in changed])
    if generation % 100 == 0:  # now and then, not in every write
        session.execute(delete(SampleChange).where(SampleChange.generation <= generation - CHANGES_KEPT))
    return generation
