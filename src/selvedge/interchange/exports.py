"""A catalogue sample as an export file: any format of :data:`~selvedge.interchange.formats.FORMATS` at any
resolution it comes in, assembled from the sample's stored download files (:mod:`selvedge.catalogue.downloads`).

The bundle holds the whole capture; glTF and U3M, made to be tiled over garments, carry the seamless repeat
tile when the sample has one (else the whole capture), with its size in mm.  Every export states the
sample's repeat, whether its maps are seamless, its licence and its provenance (the sample's id and the
SHA-256 of every map it holds).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from selvedge.catalogue.blobs import BlobStore, read_json
from selvedge.catalogue.downloads import SampleDownloads, file_name, sample_downloads, source_for
from selvedge.catalogue.store import Catalogue
from selvedge.errors import InputError
from selvedge.interchange.formats import FORMATS, RESOLUTIONS
from selvedge.interchange.package import Package, ZipPackage

__all__ = ["FORMATS", "RESOLUTIONS", "NoSuchSample", "export_filename", "export_package", "export_sample",
           "sample_export", "sample_shading"]


class NoSuchSample(InputError):
    """The catalogue has no sample of that id."""


def _check_format(fmt: str) -> None:
    if fmt not in FORMATS:
        raise InputError(f"unknown export format {fmt!r}; use one of {', '.join(FORMATS)}")


def export_package(downloads: SampleDownloads, fmt: str, resolution: str = "full") -> Package:
    """The export of a sample's downloads as ``fmt`` at ``resolution`` (its size known, nothing read yet).

    Raises
    ------
    InputError
        An unknown format; :class:`~selvedge.catalogue.downloads.ResolutionError` for a resolution that is not
        one or that this sample's maps do not come in (it lists those they do).
    """
    _check_format(fmt)
    source = source_for(fmt, downloads.has_tile)
    maps = downloads.mapset(source, resolution)
    info = replace(downloads.info(resolution), shading=sample_shading(downloads))
    return FORMATS[fmt].assemble(maps, info)


def sample_shading(downloads: SampleDownloads) -> dict[str, Any] | None:
    """The sample's fitted shading parameters, as its capture record holds them (None: none were fitted).

    The ingest writes the fit into the capture record it stores (``capture/record``) and into the sample's
    ``material`` column, the same dict; the record is read here (a small JSON blob, cached by its digest),
    so an export needs no database session.
    """
    row = downloads.files.get("capture/record")
    if row is None:
        return None
    value = _record_material(downloads.blobs, row.digest)
    return dict(value) if value is not None else None


def _record_material(blobs: BlobStore, digest: str) -> dict[str, Any] | None:
    record = read_json(blobs, digest)
    value = record.get("material") if isinstance(record, dict) else None
    return value if isinstance(value, dict) and value.get("model") else None


def export_filename(downloads: SampleDownloads, fmt: str, resolution: str) -> str:
    """``<slug>-<resolution><suffix>`` (``Navy-jersey-1k.u3m.zip``; ``Navy-jersey.u3m.zip`` at full resolution)."""
    return file_name(downloads.slug, resolution, FORMATS[fmt].suffix)


def sample_export(catalogue: Catalogue, sample_id: str, *, fmt: str,
                  resolution: str = "full") -> tuple[SampleDownloads, Package]:
    """The sample's downloads and its export as ``fmt`` at ``resolution``.

    Raises
    ------
    InputError
        No such sample, an unknown format or resolution.
    """
    _check_format(fmt)
    if resolution not in RESOLUTIONS:
        raise InputError(f"unknown resolution {resolution!r}; use one of {', '.join(RESOLUTIONS)}")
    downloads = sample_downloads(catalogue, sample_id)
    if downloads is None:
        raise NoSuchSample(f"no sample {sample_id!r} in this catalogue; list them with GET /api/samples")
    return downloads, export_package(downloads, fmt, resolution)


def export_sample(catalogue: Catalogue, sample_id: str, *, fmt: str, output: Path, resolution: str = "full") -> Path:
    """Write sample ``sample_id`` as ``fmt`` (a key of :data:`FORMATS`) at ``resolution`` to ``output``, atomically.

    ``u3m`` is a zip of the U3M folder when ``output`` ends with ``.zip``, else the folder itself (the .u3m
    file, its preview and ``textures/``) at ``output``.  Returns ``output``.
    """
    _, package = sample_export(catalogue, sample_id, fmt=fmt, resolution=resolution)
    output = Path(output)
    if fmt == "u3m" and output.suffix.lower() != ".zip":
        assert isinstance(package, ZipPackage), "the U3M folder is a zip package"
        return package.write_folder(output, overwrite=True)
    return package.write(output)
