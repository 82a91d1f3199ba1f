"""Database models of the catalogue (SQLAlchemy 2, typed declarative).

Only portable column types are used, so the same models serve SQLite (the
embedded default) and a PostgreSQL server.  Full-text search, the one
database-specific part, lives in :mod:`selvedge.catalogue.fts`.
"""

from __future__ import annotations

import uuid
from datetime import datetime, timezone
from typing import Any

from sqlalchemy import JSON, DateTime, Float, ForeignKey, Index, Integer, LargeBinary, String, Text, UniqueConstraint
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship


def utc_now() -> datetime:
    return datetime.now(timezone.utc)


def new_id() -> str:
    return str(uuid.uuid4())


class Base(DeclarativeBase):
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON}


class Sample(Base):
    """One textile sample: its metadata, derived descriptors and files."""

    __tablename__ = "samples"

    id: Mapped[str] = mapped_column(String(36), primary_key=True, default=new_id)
    name: Mapped[str] = mapped_column(String(200), index=True)
    article_number: Mapped[str | None] = mapped_column(String(100), index=True)
    description: Mapped[str | None] = mapped_column(Text)
    construction: Mapped[str | None] = mapped_column(String(40), index=True)
    structure: Mapped[str | None] = mapped_column(String(60), index=True)
    weight_gsm: Mapped[float | None] = mapped_column(Float, index=True)
    width_cm: Mapped[float | None] = mapped_column(Float)
    supplier: Mapped[str | None] = mapped_column(String(200), index=True)
    colour_names: Mapped[list[Any]] = mapped_column(JSON, default=list)
    extra: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)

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
    colour_family: Mapped[str | None] = mapped_column(String(20), index=True)
    dominant_colours: Mapped[list[Any]] = mapped_column(JSON, default=list)
    surface_descriptor: Mapped[bytes | None] = mapped_column(LargeBinary)
    descriptor_version: Mapped[int] = mapped_column(Integer, default=1)

    source: Mapped[str] = mapped_column(String(20), default="capture")  # capture | import
    source_digest: Mapped[str] = mapped_column(String(64), unique=True)
    capture: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)  # method, statistics, lights…
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now, index=True)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now, onupdate=utc_now)

    fibres: Mapped[list[SampleFibre]] = relationship(
        back_populates="sample", cascade="all, delete-orphan", order_by="SampleFibre.position"
    )
    tags: Mapped[list[SampleTag]] = relationship(back_populates="sample", cascade="all, delete-orphan")
    files: Mapped[list[SampleFile]] = relationship(back_populates="sample", cascade="all, delete-orphan")


class SampleFibre(Base):
    __tablename__ = "sample_fibres"
    __table_args__ = (Index("ix_sample_fibres_fibre", "fibre"),)

    sample_id: Mapped[str] = mapped_column(ForeignKey("samples.id", ondelete="CASCADE"), primary_key=True)
    position: Mapped[int] = mapped_column(Integer, primary_key=True)
    fibre: Mapped[str] = mapped_column(String(40))
    percent: Mapped[float] = mapped_column(Float)
    sample: Mapped[Sample] = relationship(back_populates="fibres")


class SampleTag(Base):
    __tablename__ = "sample_tags"
    __table_args__ = (Index("ix_sample_tags_tag", "tag"),)

    sample_id: Mapped[str] = mapped_column(ForeignKey("samples.id", ondelete="CASCADE"), primary_key=True)
    tag: Mapped[str] = mapped_column(String(60), primary_key=True)
    sample: Mapped[Sample] = relationship(back_populates="tags")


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


def bump_generation(session) -> None:
    """Mark the catalogue changed, inside the caller's transaction."""
    from sqlalchemy import update

    session.execute(update(CatalogueState).where(CatalogueState.id == 1).values(generation=CatalogueState.generation + 1))
