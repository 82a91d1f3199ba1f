"""The index's columns, assembled from sample entries or patched where a write changed a few.

:func:`assemble` makes every column from the entries (a full build);
:func:`patch` makes the next columns from the current ones: the rows of deleted
samples dropped, those of changed samples overwritten, new samples appended —
NumPy copies and a handful of Python steps per changed sample, so an update
costs milliseconds where a build costs seconds.  Both give the same columns
(a test holds them to it), so readers cannot tell an updated index from a
built one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from selvedge.catalogue.entries import SampleEntry
from selvedge.catalogue.fields import FieldRegistry


@dataclass
class Codes:
    """A facet's values as integer codes into ``values`` (sorted; -1: none)."""

    values: list[str]
    codes: np.ndarray  # (N,) for single-valued facets

    def __post_init__(self) -> None:
        self.lookup = {v: k for k, v in enumerate(self.values)}


@dataclass
class Pairs:
    """A multi-valued facet as (sample position, value code) pairs (fibres: with their percentages)."""

    values: list[str]
    positions: np.ndarray
    codes: np.ndarray
    amounts: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.lookup = {v: k for k, v in enumerate(self.values)}


def single_facets(registry: FieldRegistry) -> list[str]:
    return [spec.facet for spec in registry.facets if spec.facet and not spec.multi]


def multi_facets(registry: FieldRegistry) -> list[str]:
    return [spec.facet for spec in registry.facets if spec.facet and spec.multi]


def ranges(registry: FieldRegistry, entries: Sequence[SampleEntry]) -> list[str]:
    """The range columns the entries carry (the registry's ranges stored as columns)."""
    known = entries[0].numbers if entries else {}
    return [spec.range for spec in registry.ranges if spec.range and spec.range in known]


def _encode(values: list[str | None]) -> Codes:
    vocabulary = sorted({v for v in values if v is not None})
    lookup = {v: k for k, v in enumerate(vocabulary)}
    return Codes(vocabulary, np.array([lookup.get(v, -1) if v is not None else -1 for v in values], np.int32))


def _pairs(entries: Sequence[SampleEntry], facet: str) -> Pairs:
    pairs = [(k, value, amount) for k, e in enumerate(entries) for value, amount in e.multi.get(facet, ())]
    vocabulary = sorted({v for _, v, _ in pairs})
    lookup = {v: k for k, v in enumerate(vocabulary)}
    return Pairs(vocabulary, np.array([p[0] for p in pairs], np.int64),
                 np.array([lookup[p[1]] for p in pairs], np.int32), np.array([p[2] for p in pairs], float))


def _descriptor_rows(blobs: Sequence[bytes | None], width: int) -> tuple[np.ndarray, np.ndarray]:
    """Surface descriptors as unit rows (N, ``width``) float32, and which samples have one of that width."""
    matrix = np.zeros((len(blobs), width), np.float32)
    has = np.zeros(len(blobs), bool)
    for k, blob in enumerate(blobs):
        if blob is not None and len(blob) == width * 4:
            matrix[k] = np.frombuffer(blob, np.float32)
            has[k] = True
    lengths = np.linalg.norm(matrix, axis=1, keepdims=True)
    matrix /= np.where(lengths > 0, lengths, 1.0)
    return matrix, has


def _descriptor_width(blobs: Sequence[bytes | None]) -> int:
    sizes = {len(b) for b in blobs if b is not None}
    return (max(sizes) // 4) if sizes else 0


def _orders(ids: np.ndarray, created: np.ndarray, name_keys: np.ndarray) -> dict[str, np.ndarray]:
    return {"created_order": np.lexsort((ids, created)), "name_order": np.lexsort((ids, name_keys)).astype(np.int64)}


def assemble(entries: list[SampleEntry], registry: FieldRegistry) -> dict[str, Any]:
    """Every column of ``entries`` (positions in their order), as :class:`CatalogueIndex` fields."""
    ids = [e.id for e in entries]
    blobs = [e.descriptor for e in entries]
    descriptors, has = _descriptor_rows(blobs, _descriptor_width(blobs))
    id_array = np.array(ids, dtype=str)
    created = np.array([e.created for e in entries], float)
    name_keys = np.array([e.name.lower() for e in entries], dtype=str)
    nan3 = (np.nan, np.nan, np.nan)
    return {
        "ids": ids,
        "position": {sample_id: k for k, sample_id in enumerate(ids)},
        "single": {facet: _encode([e.single.get(facet) for e in entries]) for facet in single_facets(registry)},
        "multi": {facet: _pairs(entries, facet) for facet in multi_facets(registry)},
        "numbers": {name: np.array([e.numbers[name] for e in entries], float) for name in ranges(registry, entries)},
        "lab": np.array([e.lab or nan3 for e in entries], float).reshape(-1, 3),
        "descriptors": descriptors,
        "has_descriptor": has,
        "cards": [e.card for e in entries],
        "entries": entries,
        "id_array": id_array,
        "created": created,
        "name_keys": name_keys,
        **_orders(id_array, created, name_keys),
    }


@dataclass(frozen=True)
class _Layout:
    """Where rows go: the old rows ``kept`` (in order) first, then the new samples; ``rows`` are the new
    positions of the ``changed`` entries (replacing an old row or appended)."""

    kept: np.ndarray  # (N_old,) bool
    size: int
    rows: np.ndarray  # (C,) int64
    changed: list[SampleEntry]
    old_to_new: np.ndarray  # (N_old,) int64, -1 for dropped rows
    n_kept: int

    @property
    def same_rows(self) -> bool:
        """Samples only edited: every position stays what it was."""
        return self.n_kept == self.size == len(self.kept)


def _layout(index: Any, read: dict[str, SampleEntry], changed: set[str]) -> _Layout:
    position = index.position
    gone = [position[i] for i in changed if i in position and i not in read]
    kept = np.ones(index.size, bool)
    kept[gone] = False
    old_to_new = np.where(kept, np.cumsum(kept) - 1, -1)
    n_kept = int(kept.sum())
    replaced = sorted((i for i in read if i in position), key=position.__getitem__)
    added = sorted(i for i in read if i not in position)
    rows = np.array([old_to_new[position[i]] for i in replaced] + list(range(n_kept, n_kept + len(added))), np.int64)
    return _Layout(kept, n_kept + len(added), rows, [read[i] for i in (*replaced, *added)], old_to_new, n_kept)


def _rows(old: np.ndarray, layout: _Layout, values: Any) -> np.ndarray:
    """``old``'s kept rows, grown to the new size, with ``values`` at the changed rows."""
    if layout.same_rows:
        new = old.copy()
    else:
        new = np.empty((layout.size, *old.shape[1:]), old.dtype)
        new[: layout.n_kept] = old[layout.kept]
    if len(layout.rows):
        new[layout.rows] = values
    return new


def _text_rows(old: np.ndarray, layout: _Layout, new_ids: Sequence[str]) -> np.ndarray:
    """A string column with room for ``new_ids``' longest (NumPy strings have a fixed width)."""
    width = max([1, *(len(i) for i in new_ids)])
    return old if old.dtype.itemsize // 4 >= width else old.astype(f"<U{width}")


def _merged_vocabulary(old: list[str], more: set[str]) -> tuple[list[str], np.ndarray]:
    """The sorted union, and each old value's code in it (so old codes are remapped with one take)."""
    if more <= set(old):
        return old, np.arange(len(old), dtype=np.int32)
    values = sorted(set(old) | more)
    lookup = {v: k for k, v in enumerate(values)}
    return values, np.array([lookup[v] for v in old], np.int32)


def _used(values: list[str], codes: np.ndarray) -> tuple[list[str], np.ndarray]:
    """``values`` without those no code uses any more (as a build would have them), and the codes remapped."""
    used = np.bincount(codes[codes >= 0], minlength=len(values)) > 0
    if used.all():
        return values, codes
    remap = np.append(np.cumsum(used).astype(np.int32) - 1, np.int32(-1))
    return [v for v, keep in zip(values, used.tolist(), strict=True) if keep], remap[codes]


def _patch_codes(codes: Codes, layout: _Layout, facet: str) -> Codes:
    given = [e.single.get(facet) for e in layout.changed]
    values, remap = _merged_vocabulary(codes.values, {v for v in given if v is not None})
    old = np.append(remap, np.int32(-1))[codes.codes]  # code -1 (none) takes the appended -1
    lookup = {v: k for k, v in enumerate(values)}
    return Codes(*_used(values, _rows(old, layout, np.array([lookup[v] if v is not None else -1 for v in given],
                                                                np.int32))))


def _patch_pairs(pairs: Pairs, layout: _Layout, facet: str) -> Pairs:
    own = [(row, value, amount) for row, e in zip(layout.rows.tolist(), layout.changed, strict=True)
           for value, amount in e.multi.get(facet, ())]
    values, remap = _merged_vocabulary(pairs.values, {v for _, v, _ in own})
    lookup = {v: k for k, v in enumerate(values)}
    moved = layout.old_to_new[pairs.positions] if len(pairs.positions) else pairs.positions
    stale = np.zeros(layout.size, bool)
    stale[layout.rows] = True
    keep = moved >= 0
    keep[keep] = ~stale[moved[keep]]  # (indexing only kept rows: every row may be gone, ``stale`` then empty)
    amounts = pairs.amounts if pairs.amounts is not None else np.zeros(len(pairs.positions))
    codes = np.concatenate([remap[pairs.codes[keep]] if keep.any() else np.zeros(0, np.int32),
                            np.array([lookup[p[1]] for p in own], np.int32)]).astype(np.int32)
    values, codes = _used(values, codes)
    return Pairs(values, np.concatenate([moved[keep], np.array([p[0] for p in own], np.int64)]).astype(np.int64),
                 codes, np.concatenate([amounts[keep], np.array([p[2] for p in own], float)]))


def patch(index: Any, read: dict[str, SampleEntry], changed: set[str]) -> dict[str, Any]:
    """The columns after the samples ``changed`` were written: ``read`` holds the entries of those that
    exist (edited or new); the others were deleted.  Same result as :func:`assemble` of the new entries."""
    layout = _layout(index, read, changed)
    registry = index.fields
    if layout.same_rows:
        entries, ids, position = list(index.entries), index.ids, index.position
    else:
        entries = [e for e, keep in zip(index.entries, layout.kept.tolist(), strict=True) if keep]
        entries += [e for e in layout.changed if e.id not in index.position]
    for row, e in zip(layout.rows.tolist(), layout.changed, strict=True):
        entries[row] = e
    if not layout.same_rows:
        ids = [e.id for e in entries]
        position = {sample_id: k for k, sample_id in enumerate(ids)}
    blobs = [e.descriptor for e in layout.changed]
    width = index.descriptors.shape[1] if index.size else _descriptor_width(blobs)
    # A descriptor of another length, or the first rows of an empty index (its array has no columns): all again.
    if index.descriptors.shape[1] != width or any(b is not None and len(b) != width * 4 for b in blobs):
        all_blobs = [e.descriptor for e in entries]
        descriptors, has = _descriptor_rows(all_blobs, _descriptor_width(all_blobs))
    else:
        fresh, fresh_has = _descriptor_rows(blobs, width)
        descriptors, has = _rows(index.descriptors, layout, fresh), _rows(index.has_descriptor, layout, fresh_has)
    nan3 = (np.nan, np.nan, np.nan)
    new_ids = [e.id for e in layout.changed]
    new_names = [e.name.lower() for e in layout.changed]
    id_array = _rows(_text_rows(index.id_array, layout, new_ids), layout, np.array(new_ids, dtype=str))
    created = _rows(index.created, layout, np.array([e.created for e in layout.changed], float))
    name_keys = _rows(_text_rows(index.name_keys, layout, new_names), layout, np.array(new_names, dtype=str))
    return {
        "ids": ids,
        "position": position,
        "single": {facet: _patch_codes(index.single[facet], layout, facet) for facet in single_facets(registry)},
        "multi": {facet: _patch_pairs(index.multi[facet], layout, facet) for facet in multi_facets(registry)},
        "numbers": _patched_numbers(index, layout, entries),
        "lab": _rows(index.lab, layout, np.array([e.lab or nan3 for e in layout.changed], float).reshape(-1, 3)),
        "descriptors": descriptors,
        "has_descriptor": has,
        "cards": [e.card for e in entries],
        "entries": entries,
        "id_array": id_array,
        "created": created,
        "name_keys": name_keys,
        **_patched_orders(index, layout, id_array, created, name_keys),
    }


def _patched_numbers(index: Any, layout: _Layout, entries: Sequence[SampleEntry]) -> dict[str, np.ndarray]:
    """The range columns: patched, or whole from ``entries`` where the index had none (an empty index has no
    range columns, :func:`ranges` reads them off its first entry)."""
    return {name: _rows(index.numbers[name], layout,
                        np.array([e.numbers.get(name, np.nan) for e in layout.changed], float))
            if name in index.numbers else np.array([e.numbers.get(name, np.nan) for e in entries], float)
            for name in (ranges(index.fields, entries) if entries else index.numbers)}


def _patched_orders(index: Any, layout: _Layout, ids: np.ndarray, created: np.ndarray,
                    name_keys: np.ndarray) -> dict[str, np.ndarray]:
    """The sort orders, re-sorted only when what they sort by changed (an edit seldom renames)."""
    if not layout.same_rows:
        return _orders(ids, created, name_keys)
    rows = layout.rows
    return {
        "created_order": index.created_order if np.array_equal(created[rows], index.created[rows])
        else np.lexsort((ids, created)),
        "name_order": index.name_order if np.array_equal(name_keys[rows], index.name_keys[rows])
        else np.lexsort((ids, name_keys)).astype(np.int64),
    }
