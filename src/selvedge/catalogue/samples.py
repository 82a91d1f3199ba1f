"""Reading, changing and deleting samples (typed, keyword-only data access)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session, selectinload

from selvedge.catalogue import faults
from selvedge.catalogue.fields import FIELDS, FieldRegistry
from selvedge.catalogue.metadata import KNOWN_FIELDS, normalise_metadata
from selvedge.catalogue.models import Sample, SampleFile, bump_generation, sample_column, utc_now
from selvedge.catalogue.rows import apply_fields, sample_fields
from selvedge.catalogue.store import Catalogue, lock_writes
from selvedge.errors import InputError

__all__ = ["colourways", "count_samples", "delete_sample", "files_by_role", "get_sample", "link_colourway",
           "sample_fields", "update_sample"]

#: Fields a PATCH may change (the derived ones come from the maps).
EDITABLE_FIELDS = (*KNOWN_FIELDS, "extra")


def _with_relations():
    return (selectinload(Sample.fibres), selectinload(Sample.values), selectinload(Sample.files))


def get_sample(session: Session, *, sample_id: str) -> Sample | None:
    """The sample with its fibres, tags and files, or None."""
    return session.scalars(select(Sample).where(Sample.id == sample_id).options(*_with_relations())).first()


def count_samples(session: Session) -> int:
    return int(session.scalar(select(func.count()).select_from(Sample)) or 0)


def files_by_role(sample: Sample) -> dict[str, SampleFile]:
    return {f.role: f for f in sample.files}


def update_sample(session: Session, *, sample_id: str, changes: Mapping[str, Any],
                  registry: FieldRegistry = FIELDS) -> Sample | None:
    """Change metadata fields (validated); a None value clears a field. Commits.

    Returns the updated sample, or None when there is no such sample.
    """
    sample = get_sample(session, sample_id=sample_id)
    if sample is None:
        return None
    changes = dict(changes)
    if "colourway_of" in changes:
        link_colourway(session, sample, changes.pop("colourway_of"))
    changes = {registry.aliases.get(key, key): value for key, value in changes.items()}
    clearing = {key for key, value in changes.items() if value is None}
    if "name" in clearing:
        raise InputError("name cannot be cleared; give a new name instead")
    valid = normalise_metadata({k: v for k, v in changes.items() if v is not None and k != "extra"},
                               allow_extra=False, registry=registry)
    if "extra" in changes and changes["extra"] is not None:
        if not isinstance(changes["extra"], Mapping):
            raise InputError("extra must be an object of key: value pairs")
        valid["extra"] = normalise_metadata({"extra": changes["extra"]})["extra"] if changes["extra"] else {}
    for key in clearing:
        if key != "extra" and (key not in registry or not registry[key].editable):
            known = ", ".join((*(f.name for f in registry.editable), "extra"))
            raise InputError(f"unknown field {key!r}; known fields: {known}")
        valid[key] = {} if key == "extra" else registry.empty_value(registry[key])
    apply_fields(sample, valid, registry=registry)
    sample.updated_at = utc_now()  # also when only fibres or tags changed
    # The sample and any it was linked with as a colourway.
    bump_generation(session, {sample.id, *(o.id for o in session.dirty if isinstance(o, Sample))})
    session.flush()
    session.commit()
    return get_sample(session, sample_id=sample_id)


def delete_sample(catalogue: Catalogue, *, sample_id: str) -> bool:
    """Delete a sample's rows, then collect its blobs that nothing else needs. Returns whether it existed.

    The rows go in one transaction; the blobs only after it commits, through
    :meth:`~selvedge.catalogue.store.Catalogue.collect`, which checks the references under the
    write lock — a blob another sample shares, or that an ingest in progress has recorded, stays.
    Collecting here, right after the delete, is what keeps opening a catalogue fast: the sweep on
    open then only has crashed writes to finish.  The candidates are journalled before the commit,
    so a crash between the commit and the collection leaves them to that sweep.
    """
    digests = _file_digests(catalogue, sample_id=sample_id)
    if digests is None:
        return False
    with catalogue.journal() as journal:
        journal.finish()  # first: a delete's journal only lists candidates, it protects nothing
        journal.record(digests)
        faults.reached("delete-journalled")
        if not _delete_rows(catalogue, sample_id=sample_id):
            return False  # deleted meanwhile, by another request that collects its blobs itself
        faults.reached("delete-committed")
        catalogue.collect(journal.digests)
    return True


def _file_digests(catalogue: Catalogue, *, sample_id: str) -> set[str] | None:
    """The digests of a sample's files, or None when there is no such sample."""
    with catalogue.session() as session:
        if session.get(Sample, sample_id) is None:
            return None
        return set(session.scalars(select(SampleFile.digest).where(SampleFile.sample_id == sample_id)))


def _delete_rows(catalogue: Catalogue, *, sample_id: str) -> bool:
    """Delete the sample's rows in one transaction; returns whether it was still there."""
    with catalogue.session() as session, session.begin():
        lock_writes(session)  # before the read, so nothing commits between it and the delete
        sample = get_sample(session, sample_id=sample_id)
        if sample is None:
            return False
        session.delete(sample)
        bump_generation(session, [sample_id])
    return True


def colourways(session: Session, sample: Sample) -> list[tuple[Sample, bool]]:
    """The other colourways of ``sample``: samples linked to the same group by hand (True), or sharing its
    article number (False); by name. Linked both ways: each appears in the other's list."""
    from sqlalchemy import or_

    clauses = []
    group = sample.colourway
    if group:
        clauses.append(Sample.colourway == group)
    if sample.article_number:
        clauses.append(sample_column("article_number") == sample.article_number)
    if not clauses:
        return []
    rows = session.scalars(
        select(Sample).where(or_(*clauses), Sample.id != sample.id).options(selectinload(Sample.files))
        .order_by(sample_column("name"), Sample.id).limit(100)
    ).all()
    return [(row, bool(group) and row.colourway == group) for row in rows]


def link_colourway(session: Session, sample: Sample, other_id: str | None) -> None:
    """Make ``sample`` a colourway of ``other_id`` (both in one group), or unlink it (None). Not committed."""
    if other_id is None:
        sample.colourway = None
        return
    if other_id == sample.id:
        raise InputError("colourway_of names the sample itself; give another sample's id")
    other = session.get(Sample, other_id)
    if other is None:
        raise InputError(f"colourway_of: no sample {other_id!r}; give the id of the sample this is a colourway of")
    group = other.colourway or sample.colourway or other.id
    other.colourway = group
    sample.colourway = group
