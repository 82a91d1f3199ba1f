"""Reading, changing and deleting samples (typed, keyword-only data access)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session, selectinload

from selvedge.catalogue import faults, fts
from selvedge.catalogue.ingest import searchable_text
from selvedge.catalogue.metadata import KNOWN_FIELDS, normalise_metadata
from selvedge.catalogue.models import Sample, SampleFibre, SampleFile, SampleTag, bump_generation, utc_now
from selvedge.catalogue.store import Catalogue, lock_writes
from selvedge.errors import InputError

#: Fields a PATCH may change (the derived ones come from the maps).
EDITABLE_FIELDS = (*KNOWN_FIELDS, "extra")


def _with_relations():
    return (selectinload(Sample.fibres), selectinload(Sample.tags), selectinload(Sample.files))


def get_sample(session: Session, *, sample_id: str) -> Sample | None:
    """The sample with its fibres, tags and files, or None."""
    return session.scalars(select(Sample).where(Sample.id == sample_id).options(*_with_relations())).first()


def count_samples(session: Session) -> int:
    return int(session.scalar(select(func.count()).select_from(Sample)) or 0)


def files_by_role(sample: Sample) -> dict[str, SampleFile]:
    return {f.role: f for f in sample.files}


def sample_fields(sample: Sample) -> dict[str, Any]:
    """The sample's editable metadata as a plain dict (the shape normalise_metadata returns)."""
    return {
        "name": sample.name,
        "article_number": sample.article_number,
        "description": sample.description,
        "construction": sample.construction,
        "structure": sample.structure,
        "weight_gsm": sample.weight_gsm,
        "width_cm": sample.width_cm,
        "supplier": sample.supplier,
        "colour_names": list(sample.colour_names or []),
        "fibres": [{"fibre": f.fibre, "percent": f.percent} for f in sample.fibres],
        "tags": [t.tag for t in sample.tags],
        "extra": dict(sample.extra or {}),
    }


def update_sample(session: Session, *, sample_id: str, changes: Mapping[str, Any]) -> Sample | None:
    """Change metadata fields (validated); a None value clears a field. Commits.

    Returns the updated sample, or None when there is no such sample.
    """
    sample = get_sample(session, sample_id=sample_id)
    if sample is None:
        return None
    clearing = {key for key, value in changes.items() if value is None}
    if "name" in clearing:
        raise InputError("name cannot be cleared; give a new name instead")
    valid = normalise_metadata({k: v for k, v in changes.items() if v is not None and k != "extra"}, allow_extra=False)
    if "extra" in changes and changes["extra"] is not None:
        if not isinstance(changes["extra"], Mapping):
            raise InputError("extra must be an object of key: value pairs")
        valid["extra"] = normalise_metadata({"extra": changes["extra"]})["extra"] if changes["extra"] else {}
    for key in clearing:
        if key not in EDITABLE_FIELDS:
            raise InputError(f"unknown field {key!r}; known fields: {', '.join(EDITABLE_FIELDS)}")
        valid[key] = [] if key in ("fibres", "tags", "colour_names") else {} if key == "extra" else None
    for key, value in valid.items():
        if key == "fibres":
            sample.fibres = [SampleFibre(position=k, fibre=f["fibre"], percent=f["percent"]) for k, f in enumerate(value)]
        elif key == "tags":
            sample.tags = [SampleTag(tag=t) for t in value]
        else:
            setattr(sample, key, value)
    sample.updated_at = utc_now()  # also when only fibres or tags changed
    bump_generation(session)
    session.flush()
    fields = sample_fields(sample)
    fts.index_sample(session, sample_id=sample.id, body=searchable_text({**fields, "colour_family": sample.colour_family}))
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
        fts.unindex_sample(session, sample_id=sample_id)
        session.delete(sample)
        bump_generation(session)
    return True
