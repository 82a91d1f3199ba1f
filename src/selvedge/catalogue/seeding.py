"""Samples made of metadata alone, for test and benchmark catalogues (no capture, no maps).

:func:`add_metadata_sample` writes one sample's rows as an ingest would — the registry's fields
normalised and stored, the dominant colour's CIE L*a*b*, family and name, — but
with no files: enough for search, facets, colour and relevance tests over hundreds of samples in
a second.  Real catalogues are filled by :mod:`selvedge.catalogue.ingest`.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from datetime import datetime
from typing import Any

import numpy as np
from sqlalchemy.orm import Session

from selvedge.catalogue import descriptors
from selvedge.catalogue.fields import FIELDS, FieldRegistry
from selvedge.catalogue.metadata import normalise_metadata
from selvedge.catalogue.models import Sample, bump_generation
from selvedge.catalogue.rows import apply_fields


def colour_entries(hexes: Sequence[str], weights: Sequence[float] | None = None) -> list[dict[str, Any]]:
    """Dominant-colour entries (hex, lab, weight, family, name) for sRGB hex codes, as an ingest stores them."""
    from selvedge.catalogue import colournames

    weights = list(weights) if weights is not None else [1.0 / len(hexes)] * len(hexes)
    labs = np.array([descriptors.hex_to_lab(h) for h in hexes], float).reshape(-1, 3)
    names = colournames.colour_names(labs) if len(labs) else []
    return [{"hex": "#" + h.lstrip("#").lower(), "lab": [round(float(v), 3) for v in lab], "weight": float(w),
             "family": str(descriptors.colour_family(lab)), "name": name}
            for h, lab, w, name in zip(hexes, labs, weights, names, strict=True)]


def add_metadata_sample(session: Session, metadata: Mapping[str, Any], *, colours: Sequence[str] = (),
                        source: str = "capture", created_at: datetime | None = None,
                        surface_descriptor: np.ndarray | None = None,
                        registry: FieldRegistry = FIELDS) -> str:
    """Add one map-less sample (not committed); returns its id.

    Parameters
    ----------
    metadata : mapping
        Metadata as a capture or the API gives it (validated by :func:`normalise_metadata`); needs a name.
    colours : sequence of str
        Dominant colours as sRGB hex, largest first.
    surface_descriptor : ndarray, shape (D,), optional
        A relief descriptor for similar-surface search.
    """
    fields = normalise_metadata(metadata, registry=registry)
    if not fields.get("name"):
        raise ValueError("metadata needs a name")
    dominant = colour_entries(colours) if colours else []
    primary = dominant[0] if dominant else None
    digest = hashlib.sha256(repr(sorted(fields.items(), key=lambda kv: kv[0])).encode()
                            + repr(created_at).encode() + repr(colours).encode()).hexdigest()
    sample = Sample(
        name=fields["name"], extra=fields.get("extra") or {}, width_px=1, height_px=1,
        colour_l=primary["lab"][0] if primary else None, colour_a=primary["lab"][1] if primary else None,
        colour_b=primary["lab"][2] if primary else None, colour_family=primary["family"] if primary else None,
        dominant_colours=dominant, descriptor_version=descriptors.SURFACE_DESCRIPTOR_VERSION,
        surface_descriptor=None if surface_descriptor is None else np.asarray(surface_descriptor, np.float32).tobytes(),
        source=source, source_digest=digest, capture={}, colour_names=[],
        **({"created_at": created_at, "updated_at": created_at} if created_at is not None else {}),
    )
    apply_fields(sample, {k: v for k, v in fields.items() if k != "name"}, registry=registry)
    session.add(sample)
    session.flush()
    bump_generation(session, [sample.id])
    return sample.id
