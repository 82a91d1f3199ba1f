"""A sample's download files: each map at 1k, 2k and full, and the files every export is assembled from.

A material library offers each map on its own and each export at a few resolutions, with their sizes
before anything is downloaded.  So a sample keeps, as blobs of its own (``sample_files`` rows like its
other files), every image file its exports hold, at every level, made once:

::

    download/manifest              JSON: per source and level, the maps' facts and the role of each file
    download/<kind>                the whole capture at full resolution (the stored ``map/normal`` and
                                   ``map/gloss`` are used as they are, not copied)
    download/<kind>@1024, @2048    the whole capture at 1k and 2k (only levels smaller than the capture)
    download/tile/<kind>[@<size>]  the seamless repeat tile (what glTF and U3M carry), when the sample has one

``<kind>`` is one of :data:`selvedge.interchange.textures.KINDS` (``albedo``, ``normal``, ``normal8``,
``height``, ``displacement``, …; which ones follow from :data:`selvedge.interchange.formats.FORMATS` and
:data:`MAPS`).  A level is made from the full-resolution maps as the quantity each one stores
(:func:`selvedge.interchange.material.resize_material`: albedo in linear light, normals as vectors
renormalised to unit length, height in mm).

They are made at ingest (:func:`download_files`, which the ingest's ``build_derivatives`` calls) and, for
a sample stored before, on its first download (:func:`sample_downloads`: made and stored under the
catalogue's journal protocol, once, whichever process gets there first).  Then a listing reads the rows and
the manifest only — no image is decoded or encoded — and every export is assembled from the stored files
(:mod:`selvedge.interchange.package`): its size is the sum of known parts, exactly the bytes sent.
"""

from __future__ import annotations

import json
import re
import threading
import unicodedata
from collections.abc import Mapping
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from sqlalchemy import delete, select
from sqlalchemy.exc import IntegrityError, SQLAlchemyError

from selvedge.catalogue import licences
from selvedge.catalogue.models import Sample, SampleFile
from selvedge.catalogue.blobs import BlobStore, read_json
from selvedge.catalogue.store import Catalogue, lock_writes
from selvedge.errors import InputError
from selvedge.interchange.formats import FORMATS, RESOLUTIONS, levels_for
from selvedge.interchange.material import Material, repeat_tile_material, resize_material
from selvedge.interchange.package import Part
from selvedge.interchange.textures import KINDS, ExportInfo, MapFacts, MapSet, encode_kinds, material_facts

if TYPE_CHECKING:
    from selvedge.catalogue.ingest import StoredFile

ROLE_PREFIX = "download/"
MANIFEST_ROLE = "download/manifest"
MANIFEST_FORMAT = "selvedge-downloads"
#: Bumped when what is made changes: a sample whose manifest is older gets its files made again.
MANIFEST_VERSION = 1
SOURCES = ("whole", "tile")
#: The stored files used as they are for the whole capture at full resolution, by kind.
REUSED = {"normal": "map/normal", "gloss": "map/gloss"}


@dataclass(frozen=True)
class MapDownload:
    """One map offered on its own: its name in the listing, what a link says, and its kind of file."""

    map: str
    label: str
    kind: str

    def present(self, facts: MapFacts) -> bool:
        return self.kind != "gloss" or facts.has_gloss


#: The maps offered on their own (the whole capture), in the order a page lists them.
MAPS: tuple[MapDownload, ...] = (
    MapDownload("albedo", "Albedo (8-bit sRGB PNG, reflectance)", "albedo"),
    MapDownload("normal", "Normal map (16-bit PNG, OpenGL +Y)", "normal"),
    MapDownload("height", "Height map (16-bit PNG over the height range in mm)", "height"),
    MapDownload("gloss", "Gloss map (8-bit PNG, linear)", "gloss"),
)


def role(source: str, kind: str, resolution: str) -> str:
    """The role of the file of ``kind`` for ``source`` (whole, tile) at ``resolution`` (1k, 2k, full)."""
    size = RESOLUTIONS[resolution]
    return f"{ROLE_PREFIX}{'tile/' if source == 'tile' else ''}{kind}{'' if size is None else f'@{size}'}"


def source_for(fmt: str, has_tile: bool) -> str:
    """Which maps an export format is made of: the tile (tiled formats, when there is one) or the whole."""
    return "tile" if FORMATS[fmt].tiled and has_tile else "whole"


def needed_kinds(source: str, facts: MapFacts, *, has_tile: bool) -> list[str]:
    """The kinds of file the listing and the formats made of ``source`` need, for maps with ``facts``."""
    kinds: list[str] = []
    if source == "whole":
        kinds += [item.kind for item in MAPS if item.present(facts)]
    for fmt, spec in FORMATS.items():
        if source_for(fmt, has_tile) == source:
            kinds += spec.kinds(facts)
    return list(dict.fromkeys(kinds))


# --------------------------------------------------------------------------------------------- making


@dataclass(frozen=True)
class NewFile:
    """A download file made now: its role, bytes, extension and pixel size."""

    role: str
    data: bytes
    extension: str
    width: int | None = None
    height: int | None = None


def build(whole: Material, tile: Material | None, *, reused: Mapping[str, str] = REUSED) -> tuple[list[NewFile], dict]:
    """Every download file of a sample with these maps (the whole capture and its repeat tile), and the manifest.

    Parameters
    ----------
    whole : Material
        The whole capture at full resolution (albedo = the reflectance, with its mask as alpha if any).
    tile : Material or None
        The seamless repeat tile, cut from the full-resolution maps as at ingest.
    reused : mapping
        Kind → role of a stored file used as it is for the whole capture at full resolution.

    Returns
    -------
    (list of NewFile, dict)
        The files to store (the manifest last) and the manifest.
    """
    files: list[NewFile] = []
    sources: dict[str, dict[str, Any]] = {}
    has_tile = tile is not None
    for source, material in (("whole", whole), ("tile", tile)):
        if material is None:
            continue
        full = material_facts(material, seamless=source == "tile")
        levels: dict[str, Any] = {}
        for resolution in reversed(levels_for(material.size_px)):  # full first: the levels share its preview
            size = RESOLUTIONS[resolution]
            level = material if size is None else resize_material(material, size)
            facts = full if size is None else replace(
                material_facts(level, size_mm=full.size_mm, seamless=full.seamless), preview_px=full.preview_px)
            roles: dict[str, str] = {}
            encode: list[str] = []
            for kind in needed_kinds(source, facts, has_tile=has_tile):
                if kind == "preview" and size is not None:
                    roles[kind] = role(source, kind, "full")
                elif source == "whole" and size is None and kind in reused:
                    roles[kind] = reused[kind]
                else:
                    roles[kind] = role(source, kind, resolution)
                    encode.append(kind)
            for kind, data in encode_kinds(level, encode).items():
                width, height = full.preview_px if kind == "preview" else level.size_px
                files.append(NewFile(roles[kind], data, KINDS[kind].extension, width, height))
            levels[resolution] = {"facts": facts.as_json(), "files": roles}
        sources[source] = levels
    manifest = {"format": MANIFEST_FORMAT, "version": MANIFEST_VERSION, "sources": sources}
    files.append(NewFile(MANIFEST_ROLE, json.dumps(manifest, indent=1, sort_keys=True).encode("utf-8"), "json"))
    return files, manifest


def _whole_from_maps(maps_dir: Path) -> Material:
    """The whole capture as :func:`selvedge.interchange.catalogue_io.material_from_sample` reads it back from the
    stored files (the same arrays, so the files made at ingest and later are the same bytes)."""
    from selvedge.maps import encoding, web
    from selvedge.maps.io import read_image, read_tiff

    record = json.loads((maps_dir / "capture.json").read_text())
    pixel_size = float(record["pixel_size_mm"])
    albedo8 = read_image(maps_dir / "albedo.png", keep_alpha=True, max_pixels=None)
    # The stored web/albedo: the reflectance (the capture's display scale undone), the mask as alpha.
    linear = encoding.srgb_to_linear(albedo8[..., :3] / 255.0) / record["maps"]["albedo.png"]["scale"]
    reflectance8 = encoding.linear_to_srgb8(linear)
    if albedo8.shape[2] == 4:
        reflectance8 = np.dstack([reflectance8, albedo8[..., 3]])
    albedo = web.web_albedo(reflectance8)
    if bool(np.all(albedo[..., 3] == 255)):
        albedo = np.ascontiguousarray(albedo[..., :3])
    normal = read_image(maps_dir / "normal.png", max_pixels=None)
    gloss = read_image(maps_dir / "gloss.png", max_pixels=None) if (maps_dir / "gloss.png").is_file() else None
    height = read_tiff(maps_dir / "height.tif").astype(np.float32) * np.float32(pixel_size)
    return Material(albedo=albedo, normal=normal, height=height, gloss=gloss, pixel_size_mm=pixel_size)


def _tile(whole: Material, repeat_facts: Mapping[str, Any] | None) -> Material | None:
    from selvedge.catalogue.ingest import TILE_MIN_PX

    return repeat_tile_material(whole, repeat_facts, min_size_px=TILE_MIN_PX)


def download_files(maps_dir: Path, facts: Mapping[str, Any]) -> list[StoredFile]:
    """The ingest's part: every download file of the sample being stored from ``maps_dir``, as StoredFiles.

    ``facts`` is what ``build_derivatives`` derived (its ``repeat`` says whether there is a repeat tile).
    Call it at the end of :func:`selvedge.catalogue.ingest.build_derivatives`::

        files += download_files(maps_dir, facts)
    """
    from selvedge.catalogue.ingest import StoredFile

    maps_dir = Path(maps_dir)
    whole = _whole_from_maps(maps_dir)
    tile = _tile(whole, facts["repeat"]) if facts.get("repeat") else None
    made, _ = build(whole, tile)
    return [StoredFile(item.role, data=item.data, extension=item.extension, width=item.width, height=item.height)
            for item in made]


# --------------------------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class StoredRow:
    """A stored file of the sample, as its row says."""

    digest: str
    size: int
    extension: str
    media_type: str
    width: int | None
    height: int | None


class ResolutionError(InputError):
    """A resolution that is not one, or that this sample's maps do not come in."""

    def __init__(self, message: str, *, available: list[str]) -> None:
        super().__init__(message)
        self.available = available


def slug(name: str) -> str:
    """A portable file-name stem from a sample's name: ASCII letters, digits, '.', '_' and '-' (``Navy-jersey``)."""
    ascii_name = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode("ascii")
    stem = re.sub(r"[^A-Za-z0-9._-]+", "-", ascii_name).strip("-.")
    return stem[:80].strip("-.") or "sample"


def file_name(stem: str, resolution: str, suffix: str) -> str:
    """``<stem>-<resolution><suffix>`` (``Navy-jersey-normal-1k.png``); full resolution is named without it."""
    return f"{stem}{suffix}" if resolution == "full" else f"{stem}-{resolution}{suffix}"


def _utc(moment: datetime | None) -> datetime | None:
    if moment is None:
        return None
    return moment.replace(tzinfo=timezone.utc) if moment.tzinfo is None else moment.astimezone(timezone.utc)


@dataclass
class SampleDownloads:
    """What a sample can be downloaded as, read from its rows and manifest (nothing decoded)."""

    sample_id: str
    name: str
    metadata: dict[str, Any]
    licence: licences.Licence
    licence_inherited: bool
    repeat_mm: tuple[float, float] | None
    created_at: datetime | None
    updated_at: datetime | None
    files: dict[str, StoredRow]
    manifest: dict[str, Any] | None
    blobs: BlobStore

    @property
    def current(self) -> bool:
        """The manifest is this version's and every file it names is the sample's."""
        if self.manifest is None:
            return False
        for levels in self.manifest["sources"].values():
            for level in levels.values():
                if any(file_role not in self.files for file_role in level["files"].values()):
                    return False
        return True

    @property
    def has_tile(self) -> bool:
        return bool(self.manifest and "tile" in self.manifest["sources"])

    @property
    def slug(self) -> str:
        return slug(self.name)

    @property
    def licence_dict(self) -> dict[str, Any]:
        return self.licence.as_dict(inherited=self.licence_inherited)

    def levels(self, source: str) -> list[str]:
        """The resolutions of ``source``'s maps, smallest first."""
        assert self.manifest is not None, "read downloads through sample_downloads()"
        present = self.manifest["sources"].get(source, {})
        return [name for name in RESOLUTIONS if name in present]

    def resolutions(self, fmt: str) -> list[str]:
        """The resolutions export format ``fmt`` comes in for this sample."""
        return self.levels(source_for(fmt, self.has_tile))

    def _level(self, source: str, resolution: str) -> dict[str, Any]:
        assert self.manifest is not None, "read downloads through sample_downloads()"
        if resolution not in RESOLUTIONS:
            raise ResolutionError(f"unknown resolution {resolution!r}; use {', '.join(self.levels(source))}",
                                  available=self.levels(source))
        level = self.manifest["sources"].get(source, {}).get(resolution)
        if level is None:
            available = self.levels(source)
            raise ResolutionError(f"this sample's maps are smaller than {resolution}; they come in "
                                  f"{', '.join(available)}", available=available)
        return level

    def facts(self, source: str, resolution: str) -> MapFacts:
        return MapFacts.from_json(self._level(source, resolution)["facts"])

    def part(self, file_role: str) -> Part:
        row = self.files[file_role]
        return Part.stored(self.blobs.local_path(row.digest), size=row.size, digest=row.digest)

    def mapset(self, source: str, resolution: str) -> MapSet:
        level = self._level(source, resolution)
        return MapSet(MapFacts.from_json(level["facts"]),
                      {kind: self.part(file_role) for kind, file_role in level["files"].items()})

    def map_file(self, kind: str, resolution: str) -> tuple[str, StoredRow] | None:
        """(role, row) of the whole capture's file of ``kind`` at ``resolution``, or None."""
        file_role = self._level("whole", resolution)["files"].get(kind)
        return None if file_role is None else (file_role, self.files[file_role])

    def info(self, resolution: str) -> ExportInfo:
        return ExportInfo(name=self.name, metadata=self.metadata, sample_id=self.sample_id,
                          licence=self.licence_dict, repeat_mm=self.repeat_mm, created=self.created_at,
                          modified=self.updated_at, resolution=resolution)


def _default_licence(session) -> str:
    """The catalogue's default licence, or the built-in one while the database has no such column yet."""
    try:
        return licences.default_licence(session)
    except (AttributeError, SQLAlchemyError):
        session.rollback()
        return licences.DEFAULT


def _parse_manifest(blobs: BlobStore, digest: str) -> dict[str, Any] | None:
    """The manifest, None when it is not this version's."""
    document = read_json(blobs, digest)
    if not isinstance(document, dict) or document.get("format") != MANIFEST_FORMAT \
            or document.get("version") != MANIFEST_VERSION or not isinstance(document.get("sources"), dict):
        return None
    return document


def _load(catalogue: Catalogue, sample_id: str) -> SampleDownloads | None:
    from selvedge.catalogue import samples as sample_access

    with catalogue.session() as session:
        sample = sample_access.get_sample(session, sample_id=sample_id)
        if sample is None:
            return None
        fields = sample_access.sample_fields(sample)
        licence, inherited = licences.effective_licence(getattr(sample, "licence", None), _default_licence(session))
        files = {f.role: StoredRow(f.digest, int(f.size_bytes), f.extension, f.media_type, f.width, f.height)
                 for f in sample.files}
        repeat_mm = None
        if sample.repeat_x_mm is not None and sample.repeat_y_mm is not None:
            repeat_mm = (float(sample.repeat_x_mm), float(sample.repeat_y_mm))
        loaded = SampleDownloads(
            sample_id=sample.id, name=sample.name, metadata={**fields, "id": sample.id}, licence=licence,
            licence_inherited=inherited, repeat_mm=repeat_mm, created_at=_utc(sample.created_at),
            updated_at=_utc(sample.updated_at), files=files, manifest=None, blobs=catalogue.blobs)
    manifest = files.get(MANIFEST_ROLE)
    if manifest is not None:
        loaded.manifest = _parse_manifest(catalogue.blobs, manifest.digest)
    return loaded


_locks: dict[str, threading.Lock] = {}
_locks_guard = threading.Lock()


def sample_downloads(catalogue: Catalogue, sample_id: str) -> SampleDownloads | None:
    """The sample's downloads (its files made and stored now if it has none yet), or None: no such sample.

    For a sample stored before its download files were made at ingest, or under an older
    :data:`MANIFEST_VERSION`, the first call makes them (seconds for a large capture), one thread per
    sample at a time; two processes that race store one set (the second finds the first's).
    """
    found = _load(catalogue, sample_id)
    if found is None or found.current:
        return found
    with _locks_guard:
        lock = _locks.setdefault(sample_id, threading.Lock())
    with lock:
        found = _load(catalogue, sample_id)
        if found is None or found.current:
            return found
        make_downloads(catalogue, sample_id)
        found = _load(catalogue, sample_id)
    if found is not None and not found.current:  # pragma: no cover - just stored, under the lock
        raise RuntimeError(f"the download files of sample {sample_id} were stored but cannot be read back")
    return found


def make_downloads(catalogue: Catalogue, sample_id: str) -> bool:
    """Make and store the download files of a sample from its stored maps (replacing older ones).

    Returns whether this call stored them (False: no such sample, or another writer stored them first).
    """
    from selvedge.catalogue import samples as sample_access
    from selvedge.interchange.catalogue_io import material_from_sample

    with catalogue.session() as session:
        sample = sample_access.get_sample(session, sample_id=sample_id)
        if sample is None:
            return False
        repeat_facts = (sample.capture or {}).get("repeat") if sample.repeat_x_mm is not None else None
        has_repeat = sample.repeat_x_mm is not None
    try:
        whole = material_from_sample(catalogue, sample_id)
    except InputError:
        if _load(catalogue, sample_id) is None:
            return False  # deleted meanwhile
        raise
    tile = _tile(whole, repeat_facts) if has_repeat else None
    made, _ = build(whole, tile)
    return _store(catalogue, sample_id, made)


def _store(catalogue: Catalogue, sample_id: str, made: list[NewFile]) -> bool:
    """Store the files and their rows (replacing the sample's older download rows) under the journal protocol
    of :mod:`selvedge.catalogue.store`: intents first, then the blobs, then the rows in one transaction
    under the write lock, the blobs checked again there; the replaced blobs are collected after."""
    import hashlib

    from selvedge.catalogue.ingest import MEDIA_TYPES

    items = [(item, hashlib.sha256(item.data).hexdigest()) for item in made]
    with catalogue.session() as session:
        old = {row.role: row.digest for row in session.scalars(
            select(SampleFile).where(SampleFile.sample_id == sample_id, SampleFile.role.startswith(ROLE_PREFIX)))}
    with catalogue.journal() as journal:
        journal.record(digest for _, digest in items)
        # The replaced blobs are candidates for collection: a crash after the commit leaves them to the sweep.
        journal.record(old.values())
        for item, digest in items:
            catalogue.blobs.place(digest, data=item.data,
                                     media_type=MEDIA_TYPES.get(item.extension, "application/octet-stream"))
        try:
            with catalogue.session() as session, session.begin():
                lock_writes(session)
                if session.get(Sample, sample_id) is None:
                    raise _Gone
                now = {row.role: row.digest for row in session.scalars(select(SampleFile).where(
                    SampleFile.sample_id == sample_id, SampleFile.role.startswith(ROLE_PREFIX)))}
                if now != old:
                    raise _Gone  # another writer stored its set meanwhile: keep it
                session.execute(delete(SampleFile).where(SampleFile.sample_id == sample_id,
                                                         SampleFile.role.startswith(ROLE_PREFIX)))
                session.add_all(
                    SampleFile(sample_id=sample_id, role=item.role, digest=digest,
                               media_type=MEDIA_TYPES.get(item.extension, "application/octet-stream"),
                               extension=item.extension, size_bytes=len(item.data), width=item.width,
                               height=item.height)
                    for item, digest in items)
                session.flush()
                # A collection may have removed a blob found in place before the lock; put it back.
                for item, digest in items:
                    catalogue.blobs.place(digest, data=item.data,
                                     media_type=MEDIA_TYPES.get(item.extension, "application/octet-stream"))
        except (_Gone, IntegrityError):
            catalogue.release(journal)  # the blobs nobody references go
            return False
        journal.finish()
        catalogue.collect(set(old.values()) - {digest for _, digest in items})
    return True


class _Gone(Exception):
    """The sample went, or its download files were stored by another writer, while these were being made."""
