"""Samples out of a catalogue as Materials, and Materials (imports) into it."""

from __future__ import annotations

import json
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from selvedge.catalogue import samples as sample_access
from selvedge.catalogue.ingest import TILE_MIN_PX, IngestResult, ingest_maps
from selvedge.catalogue.store import Catalogue
from selvedge.errors import InputError
from selvedge.interchange.material import Material, repeat_tile_material
from selvedge.maps import encoding
from selvedge.maps.io import read_image, read_tiff, write_png, write_tiff


def _blob(catalogue: Catalogue, files: dict, role: str) -> Path:
    item = files.get(role)
    if item is None:
        raise InputError(f"the sample has no {role} file; re-ingest it")
    return catalogue.blobs.local_path(item.digest)  # the image decoders read files


def material_from_sample(catalogue: Catalogue, sample_id: str, *, tile: bool = False) -> Material:
    """The sample's maps at full resolution as a Material.

    Parameters
    ----------
    catalogue : Catalogue
    sample_id : str
    tile : bool
        Give the seamless repeat tile (cut from the full-resolution 16-bit maps exactly as at ingest)
        instead of the whole capture, when the sample has a repeat.

    Raises
    ------
    InputError
        No such sample, or one of its maps is missing.
    """
    with catalogue.session() as session:
        sample = sample_access.get_sample(session, sample_id=sample_id)
        if sample is None:
            raise InputError(f"no sample {sample_id!r} in this catalogue; list them with GET /api/samples")
        files = sample_access.files_by_role(sample)
        fields = sample_access.sample_fields(sample)
        pixel_size = sample.pixel_size_mm
        has_repeat = sample.repeat_x_mm is not None
        repeat_facts = (sample.capture or {}).get("repeat")
        shading = sample.material if isinstance(sample.material, dict) else None
        fabric_repeat = ((float(sample.repeat_x_mm), float(sample.repeat_y_mm))
                         if sample.repeat_x_mm is not None and sample.repeat_y_mm is not None else None)
    if not pixel_size:
        raise InputError(f"sample {sample_id!r} does not know its pixel size; set it and re-ingest")
    # The web albedo is the reflectance (the capture's albedo.png is scaled for display), with the mask.
    paths = {role: _blob(catalogue, files, role) for role in ("web/albedo", "map/normal", "map/height-float")}
    if "map/gloss" in files:
        paths["map/gloss"] = _blob(catalogue, files, "map/gloss")
    # Decoders release the GIL: the maps decode side by side.
    with ThreadPoolExecutor(max_workers=len(paths)) as pool:
        albedo_job = pool.submit(read_image, paths["web/albedo"], keep_alpha=True, max_pixels=None)
        normal_job = pool.submit(read_image, paths["map/normal"], max_pixels=None)
        height_job = pool.submit(read_tiff, paths["map/height-float"])
        gloss_job = pool.submit(read_image, paths["map/gloss"], max_pixels=None) if "map/gloss" in paths else None
        albedo, normal = albedo_job.result(), normal_job.result()
        height = height_job.result().astype(np.float32) * np.float32(pixel_size)
        gloss = gloss_job.result() if gloss_job is not None else None
    if albedo.ndim == 3 and albedo.shape[2] == 4 and bool(np.all(albedo[..., 3] == 255)):
        albedo = np.ascontiguousarray(albedo[..., :3])  # opaque everywhere: no alpha to export
    metadata = {**fields, "id": sample_id}
    whole = Material(albedo=albedo, normal=normal, height=height, gloss=gloss, pixel_size_mm=pixel_size,
                     metadata=metadata, sample_id=sample_id, fabric_repeat_mm=fabric_repeat, shading=shading)
    if not (tile and has_repeat):
        return whole
    # The ingest found it on the same data, so a reliable repeat is there (else the whole capture).
    return repeat_tile_material(whole, repeat_facts, min_size_px=TILE_MIN_PX) or whole


def import_material(
    catalogue: Catalogue,
    material: Material,
    *,
    digest: str,
    name: str | None = None,
    metadata: dict[str, Any] | None = None,
) -> IngestResult:
    """Store a Material made elsewhere as a sample with maps and no photographs (source 'import').

    The maps are written in the capture's own layout into the catalogue's staging area and stored by
    the same code as an ingest (derivatives, levels, repeat tile, colours, descriptors, search), so
    an imported sample is searchable and viewable like a captured one.  ``digest`` identifies the
    imported file: importing it again returns the existing sample.
    """
    staging = catalogue.staging_folder()
    try:
        maps_dir = staging / "maps"
        maps_dir.mkdir()
        write_material_maps(material, maps_dir)
        fields = {key: value for key, value in material.metadata.items() if key != "id"}
        fields.update(metadata or {})
        return ingest_maps(catalogue, maps_dir, digest=digest, metadata=fields, name=name, source="import")
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def write_material_maps(material: Material, folder: Path) -> None:
    """The capture's output files for ``material`` (albedo scale 1: its albedo is the reflectance)."""
    pixel_size = material.pixel_size_mm
    height_px = (material.height / np.float32(pixel_size)).astype(np.float32)
    mask = material.albedo[..., 3] > 0 if material.albedo.shape[2] == 4 else None
    height_png, range_px = encoding.encode_height(height_px, mask=mask)
    gloss = material.gloss if material.gloss is not None else np.zeros(material.normal.shape[:2], np.uint8)
    write_png(folder / "albedo.png", material.albedo)
    write_png(folder / "normal.png", material.normal)
    write_png(folder / "height.png", height_png)
    write_tiff(folder / "height.tif", height_px)
    write_png(folder / "gloss.png", gloss)
    width, height = material.size_px
    record: dict[str, Any] = {
        "method": "import",
        "integration": None,
        "pixel_size_mm": pixel_size,
        "image_size": {"width": width, "height": height},
        "physical_size_mm": {"width": width * pixel_size, "height": height * pixel_size},
        "maps": {"albedo.png": {"scale": 1.0}, "height.png": {"range_px": list(range_px)}},
        "lights": [],
        "statistics": None,
        "warnings": [],
    }
    (folder / "capture.json").write_text(json.dumps(record, indent=2))
