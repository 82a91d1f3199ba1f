"""Ingest: a capture folder in, a sample with its maps, derivatives and descriptors out.

The capture runs into a staging folder under the catalogue's ``tmp/``; every
file is then placed in the blob store under a journal and the rows are
written in one transaction.  Any error part-way removes what was placed and
leaves the catalogue as it was; a crash is cleaned by the next sweep
(:meth:`selvedge.catalogue.store.Catalogue.sweep`).
"""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from sqlalchemy import select
from sqlalchemy.exc import IntegrityError

from selvedge.capture.formats import read_capture_folder
from selvedge.catalogue import colournames, descriptors, faults
from selvedge.catalogue.metadata import normalise_metadata
from selvedge.catalogue.downloads import download_files
from selvedge.catalogue.fields import FIELDS, FieldRegistry
from selvedge.catalogue.models import Sample, SampleFile, bump_generation, new_id
from selvedge.catalogue.rows import apply_fields
from selvedge.catalogue.store import Catalogue, hash_file
from selvedge.errors import InputError
from selvedge.maps import encoding, repeat, web
from selvedge.maps.io import encode_png, read_image, read_tiff

Progress = Callable[[str, int, int], None]

MEDIA_TYPES = {
    "png": "image/png", "jpg": "image/jpeg", "jpeg": "image/jpeg", "tif": "image/tiff", "tiff": "image/tiff",
    "json": "application/json", "html": "text/html",
}
#: The tile is at least this many pixels on its shorter side when the capture allows.
TILE_MIN_PX = 256
#: What a maps folder must hold (the capture writes more: confidence, report).
REQUIRED_MAP_ROLES = frozenset({"map/albedo", "map/normal", "map/height", "map/height-float", "map/gloss",
                                "capture/record"})


@dataclass
class IngestResult:
    sample_id: str
    name: str
    created: bool
    warnings: list[str] = field(default_factory=list)


@dataclass
class StoredFile:
    """A file about to be stored: its role, content and description."""

    role: str
    data: bytes | None = None
    path: Path | None = None
    extension: str = "png"
    width: int | None = None
    height: int | None = None

    @property
    def media_type(self) -> str:
        return MEDIA_TYPES.get(self.extension, "application/octet-stream")


def source_digest(folder: Path, *, also: tuple[Path, ...] = ()) -> str:
    """SHA-256 over the capture folder's own files (names and contents), so re-ingesting is detected.

    ``also``: files outside the folder that the capture depends on (a rig's calibration), so the
    same photographs under a new calibration are a new sample.
    """
    hasher = hashlib.sha256()
    for path in [*sorted(p for p in Path(folder).iterdir() if p.is_file()), *also]:
        hasher.update(path.name.encode() + b"\0")
        hash_file(path, hasher)
        hasher.update(b"\0")
    return hasher.hexdigest()


def capture_digest(spec, folder: Path) -> str:
    """The fingerprint of a capture as its sample stores it (``source_digest``): the folder's files and
    the calibration files ``spec`` (:func:`~selvedge.capture.formats.read_capture_folder`) names."""
    return source_digest(folder, also=_calibration_files(spec))


def _calibration_files(spec) -> tuple[Path, ...]:
    calibration = spec.calibration
    if calibration is None:
        return ()
    return (calibration.path, *(calibration.flat_field_files or ()))


def _png(role: str, image: np.ndarray) -> StoredFile:
    return StoredFile(role, encode_png(image), extension="png", width=image.shape[1], height=image.shape[0])


def _jpeg(role: str, image: np.ndarray, quality: int = 88) -> StoredFile:
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise OSError("JPEG encoding failed")
    return StoredFile(role, data.tobytes(), extension="jpg", width=image.shape[1], height=image.shape[0])


def build_derivatives(maps_dir: Path) -> tuple[list[StoredFile], dict[str, Any]]:
    """Every stored file made from a capture's maps, and the derived facts (repeat, colours, descriptor)."""
    record = json.loads((maps_dir / "capture.json").read_text())
    albedo8 = read_image(maps_dir / "albedo.png", keep_alpha=True)
    normal16 = read_image(maps_dir / "normal.png")
    gloss8 = read_image(maps_dir / "gloss.png")
    height = read_tiff(maps_dir / "height.tif")
    height16 = read_image(maps_dir / "height.png")
    mask = albedo8[..., 3] > 0 if albedo8.shape[2] == 4 else None
    pixel_size = record.get("pixel_size_mm")

    files = [
        StoredFile("map/albedo", path=maps_dir / "albedo.png"),
        StoredFile("map/normal", path=maps_dir / "normal.png"),
        StoredFile("map/height", path=maps_dir / "height.png"),
        StoredFile("map/height-float", path=maps_dir / "height.tif", extension="tif"),
        StoredFile("map/gloss", path=maps_dir / "gloss.png"),
        StoredFile("map/confidence", path=maps_dir / "confidence.png"),
        StoredFile("capture/record", path=maps_dir / "capture.json", extension="json"),
        StoredFile("capture/report", path=maps_dir / "report.html", extension="html"),
    ]
    # Imported maps come without the capture's quality maps and report.
    files = [item for item in files if (item.path is not None and item.path.is_file()) or item.role in REQUIRED_MAP_ROLES]
    h, w = normal16.shape[:2]
    for item in files:
        if item.extension in ("png", "tif"):
            item.width, item.height = w, h

    # albedo.png is scaled so its brightest percentile is white; what a viewer shows is the
    # reflectance itself (navy stays navy), so the web derivatives undo that scale.
    scale = record["maps"]["albedo.png"]["scale"]
    linear = encoding.srgb_to_linear(albedo8[..., :3] / 255.0) / scale
    reflectance8 = _reflectance8(albedo8, scale)
    normal_web = web.web_normal(normal16, gloss8)
    albedo_web = web.web_albedo(reflectance8)
    files += [_png("web/normal", normal_web), _png("web/albedo", albedo_web)]
    for size, image in web.levels(normal_web, normals=True).items():
        files.append(_png(f"web/normal@{size}", image))
    for size, image in web.levels(albedo_web).items():
        files.append(_png(f"web/albedo@{size}", image))
    files.append(_jpeg("thumbnail", web.relit_thumbnail(albedo_web, normal16)))

    # The seamless repeat tile, from the relief (colour can repeat differently from structure).
    normals = encoding.decode_normals(normal16)
    found = repeat.find_repeat(np.nan_to_num(height), pixel_size_mm=pixel_size)
    facts: dict[str, Any] = {"repeat": None}
    if mask is None and found.confidence >= repeat.RELIABLE_CONFIDENCE:
        tiles = repeat.repeat_tile(
            {"albedo": albedo_web, "normal": normals, "gloss": gloss8, "height": height16},
            found,
            min_size_px=TILE_MIN_PX,
        )
        tile_normal = web.web_normal(encoding.encode_normals(tiles["normal"]), tiles["gloss"])
        files += [
            _png("tile/albedo", tiles["albedo"]),
            _png("tile/normal", tile_normal),
            _png("tile/height", tiles["height"]),
        ]
        # Smaller tiles first for the viewer's progressive loading, as for the whole maps.
        for size, image in web.levels(tile_normal, normals=True).items():
            files.append(_png(f"tile/normal@{size}", image))
        for size, image in web.levels(tiles["albedo"]).items():
            files.append(_png(f"tile/albedo@{size}", image))
        tile_h, tile_w = tiles["albedo"].shape[:2]
        facts["repeat"] = {
            "period_px": list(found.period_px),
            "period_mm": list(found.period_mm) if found.period_mm is not None else None,
            "confidence": found.confidence,
            "tile_px": [tile_w, tile_h],
            "tile_mm": [tile_w * pixel_size, tile_h * pixel_size] if pixel_size else None,
        }

    # Colour from the reflectance, relief from geometry only.
    dominant = descriptors.dominant_colours(linear, mask=mask)
    names = colournames.colour_names(np.array([lab for lab, _ in dominant], float).reshape(-1, 3)) if dominant else []
    facts["dominant_colours"] = [
        {"lab": [round(float(v), 3) for v in lab], "weight": round(float(weight), 4),
         "hex": descriptors.lab_to_hex(lab), "family": descriptors.colour_family(lab), "name": name}
        for (lab, weight), name in zip(dominant, names, strict=True)
    ]
    facts["surface_descriptor"] = descriptors.surface_descriptor(
        height, normals, pixel_size_mm=pixel_size, mask=mask
    ).astype(np.float32)
    facts["record"] = record
    facts["size_px"] = (w, h)
    files += download_files(maps_dir, facts)  # the per-map files at each resolution, so sizes are known
    return files, facts


def _reflectance8(albedo8: np.ndarray, scale: float) -> np.ndarray:
    """The web albedo's sRGB reflectance: albedo.png with its display scale undone (alpha kept)."""
    linear = encoding.srgb_to_linear(albedo8[..., :3] / 255.0) / scale
    reflectance8 = encoding.linear_to_srgb8(linear)
    if albedo8.shape[2] == 4:
        reflectance8 = np.dstack([reflectance8, albedo8[..., 3]])
    return reflectance8


def photo_check_inputs(spec, maps_dir: Path, *, srgb: bool) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """What the sample page's photo check reads, made as ingest makes it: the photographs' web copies
    (sRGB JPEGs, decoded), the web albedo (RGBA) and the web normal map (RGBA, gloss in alpha), for
    :func:`selvedge.capture.material.photo_check`."""
    maps_dir = Path(maps_dir)
    record = json.loads((maps_dir / "capture.json").read_text())
    albedo_web = web.web_albedo(_reflectance8(read_image(maps_dir / "albedo.png", keep_alpha=True),
                                              record["maps"]["albedo.png"]["scale"]))
    normal_web = web.web_normal(read_image(maps_dir / "normal.png"), read_image(maps_dir / "gloss.png"))
    photos = []
    for path in spec.images:
        data = _jpeg("photo", web.photo_for_web(read_image(path), srgb=srgb)).data
        assert data is not None
        decoded = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        assert decoded is not None
        photos.append(np.ascontiguousarray(decoded[..., ::-1]))
    return photos, albedo_web, normal_web


def _photo_files(spec, srgb: bool) -> list[StoredFile]:
    files = []
    for k, path in enumerate(spec.images):
        extension = path.suffix.lower().lstrip(".") or "bin"
        files.append(StoredFile(f"photo/original/{k:02d}", path=path, extension=extension))
        files.append(_jpeg(f"photo/web/{k:02d}", web.photo_for_web(read_image(path), srgb=srgb)))
    return files


def find_ingested(catalogue: Catalogue, *, digest: str) -> IngestResult | None:
    """The sample made from the source with this digest, if it is in (``created`` False), else None."""
    with catalogue.session() as session:
        existing = session.scalars(select(Sample).where(Sample.source_digest == digest)).first()
        return None if existing is None else IngestResult(existing.id, existing.name, created=False)


def ingest_capture(
    catalogue: Catalogue,
    folder: Path,
    *,
    name: str | None = None,
    metadata: Mapping[str, Any] | None = None,
    pixel_size_mm: float | None = None,
    method: str | None = None,
    progress: Progress | None = None,
    outside_files: bool = False,
) -> IngestResult:
    """Capture ``folder`` and store it as a sample (or find it, if it is already in).

    Parameters
    ----------
    catalogue : Catalogue
    folder : Path
        A capture folder (any layout :func:`~selvedge.capture.formats.read_capture_folder` reads).
    name : str, optional
        The sample's name; default the capture's ``metadata.name``, else the folder's name.
    metadata : mapping, optional
        Fields that override the capture's own metadata (validated).
    pixel_size_mm : float, optional
        For captures that do not state their pixel size.
    method : str, optional
        Photometric-stereo solver (default as :func:`~selvedge.capture.pipeline.run_capture`).
    outside_files : bool
        Let the capture's calibration file lie outside the folder (never for uploads).
    """
    folder = Path(folder)
    spec = read_capture_folder(folder, outside_files=outside_files)
    digest = capture_digest(spec, folder)
    existing = find_ingested(catalogue, digest=digest)
    if existing is not None:
        return existing
    pixel_size = spec.pixel_size_mm or pixel_size_mm
    if pixel_size is None:
        raise InputError(f"{folder}: the capture does not give its pixel size; pass --pixel-size MM")
    # Normalise each source first, so an override wins under any spelling of its key (fibre/fibres…).
    own = normalise_metadata(spec.metadata, registry=catalogue.fields)
    given = normalise_metadata(metadata or {}, registry=catalogue.fields)
    fields = {**own, **given, "extra": {**own.get("extra", {}), **given.get("extra", {})}}
    fields["name"] = normalise_metadata({"name": name})["name"] if name else fields.get("name") or folder.name

    from selvedge.capture.pipeline import run_capture  # the capture engine, only when a capture runs

    staging = catalogue.staging_folder()
    try:
        result = run_capture(
            folder, staging / "maps", method=method, progress=progress, outside_files=outside_files
        )
        if spec.pixel_size_mm is None:
            _set_pixel_size(staging / "maps" / "capture.json", pixel_size)
        shading_warning = _record_shading(spec, staging / "maps", result.record["input"]["color_space"] == "srgb")
        files, facts = build_derivatives(staging / "maps")
        files += _photo_files(spec, result.record["input"]["color_space"] == "srgb")
        stored = _store(catalogue, files, facts, fields, digest=digest, source="capture", pixel_size=pixel_size)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    if stored.created:
        stored.warnings = result.warnings + ([shading_warning] if shading_warning else [])
    return stored


def store_refined_normals(spec, maps_dir: Path, fit, srgb: bool, solved: dict | None = None) -> dict[str, Any]:
    """Replace ``normal.png`` by the normals re-solved under the fitted lobes; what changed, for capture.json.

    Photometric stereo tilts a normal toward the light whose highlight (or sheen) it sees; with the lobes
    in the model the normals are closer to the surface's (tests/capture/test_material.py measures it on
    synthetic captures against their ground truth). The height map stays the photometric-stereo one.
    ``solved``: the fit's own pixels (``fit_capture(..., full_output=True)``), which the re-solve starts from.
    """
    from selvedge.capture.material import refine_capture_normals
    from selvedge.maps.io import write_png

    before = encoding.decode_normals(read_image(maps_dir / "normal.png", max_pixels=None))
    refined = refine_capture_normals(spec, maps_dir, fit, srgb=srgb, solved=solved)
    keep = np.isfinite(refined).all(axis=2)
    normals = np.where(keep[..., None], refined, before)
    valid = np.isfinite(normals).all(axis=2)
    write_png(maps_dir / "normal.png", encoding.encode_normals(np.nan_to_num(normals), mask=valid))
    both = keep & np.isfinite(before).all(axis=2)
    change = np.degrees(np.arccos(np.clip(np.sum(normals[both] * before[both], axis=1), -1.0, 1.0)))
    return {"by": "the shading fit's lobes (selvedge.capture.material.refine_normals)",
            "pixels": int(both.sum()), "mean_change_deg": float(change.mean()) if change.size else 0.0}


def _record_shading(spec, maps_dir: Path, srgb: bool) -> str | None:
    """Fit the sample's shading parameters (:func:`selvedge.capture.material.fit_capture`) into capture.json.

    The record's ``material`` is what the sample stores (its ``material`` column) and every export reads;
    None when the fit cannot be made (too few lights or usable pixels), with a warning saying why.
    """
    from selvedge.capture.material import fit_capture

    record_path = maps_dir / "capture.json"
    record = json.loads(record_path.read_text())
    warning = None
    try:
        with np.errstate(all="ignore"):
            fit, solved = fit_capture(spec, maps_dir, srgb=srgb, full_output=True)
            record["material"] = fit.to_dict()
            if fit.specular > 0 or fit.sheen_roughness is not None:
                record["normals_refined"] = store_refined_normals(spec, maps_dir, fit, srgb, solved)
    except ValueError as exc:
        record["material"] = None
        warning = f"no shading parameters (specular, sheen, anisotropy) were fitted: {exc}"
    record_path.write_text(json.dumps(record, indent=2))
    return warning


def ingest_maps(
    catalogue: Catalogue,
    maps_dir: Path,
    *,
    digest: str,
    metadata: Mapping[str, Any] | None = None,
    name: str | None = None,
    source: str = "import",
) -> IngestResult:
    """Store a folder of ready maps (the capture's output layout, without photographs) as a sample.

    Parameters
    ----------
    catalogue : Catalogue
    maps_dir : Path
        albedo.png, normal.png, height.png, height.tif, gloss.png and capture.json (with
        ``pixel_size_mm``, ``image_size`` and ``maps.albedo.png.scale``) as
        :func:`~selvedge.capture.pipeline.run_capture` writes them; confidence.png and report.html
        are optional.
    digest : str
        What identifies the source (e.g. the SHA-256 of the imported file): importing it again
        finds the sample instead of adding a second one.
    metadata : mapping, optional
        The sample's fields (validated as for an ingest).
    name : str, optional
        Overrides ``metadata['name']``.
    source : str
        The sample's ``source`` facet.
    """
    existing = find_ingested(catalogue, digest=digest)
    if existing is not None:
        return existing
    record = json.loads((Path(maps_dir) / "capture.json").read_text())
    pixel_size = record.get("pixel_size_mm")
    if not isinstance(pixel_size, (int, float)) or not pixel_size > 0:
        raise InputError("the maps do not state their pixel size (pixel_size_mm); it is needed for their scale")
    fields = normalise_metadata(metadata or {}, registry=catalogue.fields)
    if name:
        fields["name"] = normalise_metadata({"name": name})["name"]
    fields["name"] = fields.get("name") or "Imported sample"
    files, facts = build_derivatives(Path(maps_dir))
    return _store(catalogue, files, facts, fields, digest=digest, source=source, pixel_size=float(pixel_size))


def _set_pixel_size(record_path: Path, pixel_size: float) -> None:
    record = json.loads(record_path.read_text())
    record["pixel_size_mm"] = pixel_size
    size = record["image_size"]
    record["physical_size_mm"] = {"width": size["width"] * pixel_size, "height": size["height"] * pixel_size}
    record_path.write_text(json.dumps(record, indent=2))


def _store(
    catalogue: Catalogue,
    files: list[StoredFile],
    facts: dict[str, Any],
    fields: dict[str, Any],
    *,
    digest: str,
    source: str,
    pixel_size: float,
) -> IngestResult:
    """Record the blobs' intents, place the blobs, then commit the rows — in that order.

    The order is what makes a crash anywhere safe (see :mod:`selvedge.catalogue.store`): every
    blob's intent is durable before the blob is placed, so the sweep after a crash finds each
    blob this write may have left; the rows are committed only once every blob is in place and
    checked again under the write lock, so no committed sample lacks a blob.  A second sample of
    the same source (two ingests of one capture at once: the unique source digest) is answered
    with the sample that was committed first, ``created`` False.
    """
    faults.reached("store-begin")
    sources = [(item, _digest(item)) for item in files]
    sample = _sample_row(sources, facts, fields, digest=digest, source=source, pixel_size=pixel_size,
                         registry=catalogue.fields)
    with catalogue.journal() as journal:
        faults.reached("journal-created")
        journal.record(blob for _, blob in sources)
        faults.reached("journal-written")
        _place(catalogue, sources, announce=True)
        faults.reached("blobs-placed")
        try:
            _commit(catalogue, sample, sources, fields)
        except IntegrityError:
            existing = find_ingested(catalogue, digest=digest)
            if existing is None:
                raise
            catalogue.release(journal)  # the blobs the other sample does not share go
            return existing
        faults.reached("committed")
    return IngestResult(sample.id, fields["name"], created=True)


def _digest(item: StoredFile) -> str:
    if item.data is not None:
        return hashlib.sha256(item.data).hexdigest()
    assert item.path is not None  # a StoredFile has data or a path
    return hash_file(item.path).hexdigest()


def _size(item: StoredFile) -> int:
    if item.data is not None:
        return len(item.data)
    assert item.path is not None
    return item.path.stat().st_size


def _place(catalogue: Catalogue, sources: list[tuple[StoredFile, str]], *, announce: bool = False) -> None:
    """Put every blob in place (those already there are kept, and shared)."""
    shared = False
    for item, blob in sources:
        new = catalogue.blobs.place(blob, data=item.data, source=item.path, media_type=item.media_type)
        if announce and not new and not shared:
            shared = True
            faults.reached("blob-shared")


def _commit(catalogue: Catalogue, sample: Sample, sources: list[tuple[StoredFile, str]],
            fields: dict[str, Any]) -> None:
    """Write the sample's rows in one transaction, its blobs checked under the write lock."""
    with catalogue.session() as session, session.begin():
        # First, so the transaction holds the write lock from here: a collection cannot run
        # between the check of the blobs below and the commit.
        sample.id = sample.id or new_id()
        bump_generation(session, [sample.id])
        session.add(sample)
        session.flush()
        # A collection may have removed a blob found in place before the lock (its last sample
        # deleted meanwhile); put it back now that none can run.
        _place(catalogue, sources)
        faults.reached("rows-written")


def _material(value: Any) -> dict[str, Any] | None:
    """The capture record's fitted shading parameters, if it has a usable set (imports have none)."""
    return dict(value) if isinstance(value, dict) and value.get("model") else None


def _sample_row(
    sources: list[tuple[StoredFile, str]],
    facts: dict[str, Any],
    fields: dict[str, Any],
    *,
    digest: str,
    source: str,
    pixel_size: float,
    registry: FieldRegistry = FIELDS,
) -> Sample:
    """The sample's row, with its fibre, tag and file rows (not yet added to a session)."""
    width_px, height_px = facts["size_px"]
    colours = facts["dominant_colours"]
    primary = colours[0] if colours else None
    repeat_mm = (facts.get("repeat") or {}).get("tile_mm")
    record = facts["record"]
    rows = [
        SampleFile(role=item.role, digest=blob, media_type=item.media_type, extension=item.extension,
                   size_bytes=_size(item),
                   width=item.width, height=item.height)
        for item, blob in sources
    ]
    sample = Sample(
        name=fields["name"],
        pixel_size_mm=pixel_size,
        width_px=width_px,
        height_px=height_px,
        width_mm=width_px * pixel_size,
        height_mm=height_px * pixel_size,
        repeat_x_mm=repeat_mm[0] if repeat_mm else None,
        repeat_y_mm=repeat_mm[1] if repeat_mm else None,
        colour_l=primary["lab"][0] if primary else None,
        colour_a=primary["lab"][1] if primary else None,
        colour_b=primary["lab"][2] if primary else None,
        colour_family=primary["family"] if primary else None,
        dominant_colours=colours,
        surface_descriptor=facts["surface_descriptor"].tobytes(),
        descriptor_version=descriptors.SURFACE_DESCRIPTOR_VERSION,
        source=source,
        source_digest=digest,
        material=_material(record.get("material")),
        capture={
            "method": record.get("method"),
            "integration": record.get("integration"),
            "statistics": record.get("statistics"),
            "lights": record.get("lights"),
            "repeat": facts.get("repeat"),
            "warnings": record.get("warnings"),
        },
        files=rows,
    )
    apply_fields(sample, {k: v for k, v in fields.items() if k != "name"}, registry=registry)
    return sample
