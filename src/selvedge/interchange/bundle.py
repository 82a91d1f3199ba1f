"""The map bundle: a zip of plain image files any graphics program opens, with a small JSON about them.

Layout (all at the top level of the zip)::

    material.json          format, version, sizes in mm and pixels, the files and what they hold, metadata
    README.txt             the same for people
    albedo.png             8-bit sRGB RGB base colour (reflectance)
    alpha.png              8-bit transparency (only when the sample has one)
    normal_opengl.png      16-bit RGB tangent-space normals, OpenGL convention (+Y up: Blender, three.js, Maya)
    normal_directx.png     16-bit RGB, DirectX convention (green inverted, −Y: Unreal, 3ds Max, Substance)
    height.png             16-bit height, codes 1…65535 over height_range_mm (0: outside the mask)
    height.tif             float32 height in mm (NaN outside the mask)
    gloss.png              8-bit specular strength (only when captured)
    roughness.png          8-bit PBR roughness derived from the gloss

The maps are stored as they are (PNG is compressed already); the two text files are deflated.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import tifffile

from selvedge import __version__
from selvedge.catalogue.metadata import finite_json, parse_json_text
from selvedge.errors import InputError
from selvedge.files import atomic_file
from selvedge.interchange.material import Material, normal_directx, roughness_from_gloss
from selvedge.maps.encoding import decode_height, encode_height
from selvedge.maps.io import encode_png, read_image

FORMAT = "selvedge-map-bundle"
VERSION = 1

#: name → what it holds, as material.json and README.txt describe it.
DESCRIPTIONS = {
    "albedo.png": "base colour (reflectance), 8-bit sRGB",
    "alpha.png": "transparency, 8-bit linear (255 opaque)",
    "normal_opengl.png": "tangent-space normals, 16-bit linear, OpenGL convention (+Y up; Blender, three.js, Maya)",
    "normal_directx.png": "tangent-space normals, 16-bit linear, DirectX convention (-Y; Unreal, 3ds Max, Substance)",
    "height.png": "height, 16-bit linear: codes 1..65535 span height_range_mm, 0 outside the mask",
    "height.tif": "height in millimetres, float32 (NaN outside the mask)",
    "gloss.png": "specular strength, 8-bit linear (0 matte)",
    "roughness.png": "PBR roughness from the gloss, 8-bit linear",
}


def bundle_files(material: Material) -> tuple[dict[str, bytes], dict[str, Any]]:
    """The bundle's files (name → bytes) and its material.json document."""
    albedo = material.albedo
    height_png, height_range = encode_height(material.height)
    jobs: dict[str, Callable[[], bytes]] = {
        "albedo.png": lambda: encode_png(np.ascontiguousarray(albedo[..., :3])),
        "normal_opengl.png": lambda: encode_png(material.normal),
        "normal_directx.png": lambda: encode_png(normal_directx(material.normal)),
        "height.png": lambda: encode_png(height_png),
        "height.tif": lambda: _tiff_bytes(material.height.astype(np.float32)),
    }
    if albedo.shape[2] == 4:
        jobs["alpha.png"] = lambda: encode_png(np.ascontiguousarray(albedo[..., 3]))
    gloss = material.gloss
    if gloss is not None:
        jobs["gloss.png"] = lambda: encode_png(gloss)
        jobs["roughness.png"] = lambda: encode_png(roughness_from_gloss(gloss, gloss.shape))
    # The encoders release the GIL: one thread per core (16-bit 2048² PNGs take ~0.4 s each).
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        futures = {name: pool.submit(job) for name, job in jobs.items()}
        files = {name: future.result() for name, future in futures.items()}
    width_px, height_px = material.size_px
    width_mm, height_mm = material.size_mm
    document = {
        "format": FORMAT,
        "version": VERSION,
        "generator": f"Selvedge {__version__}",
        "sample_id": material.sample_id,
        "name": material.name,
        "size_px": [width_px, height_px],
        "pixel_size_mm": material.pixel_size_mm,
        "size_mm": [width_mm, height_mm],
        "repeat_mm": list(material.repeat_mm) if material.repeat_mm else None,
        "seamless": material.repeat_mm is not None,
        "height_range_mm": list(height_range),
        "files": {name: DESCRIPTIONS[name] for name in files},
        "metadata": finite_json(material.metadata),  # strict JSON even for data stored before NaN was refused
    }
    return files, document


def _json_text(document: dict[str, Any]) -> str:
    """material.json as strict JSON: a NaN or infinity is an error here, never a bare ``NaN`` in the file."""
    try:
        return json.dumps(document, indent=2, ensure_ascii=False, allow_nan=False)
    except ValueError:
        raise InputError("the material has a NaN or infinite value where material.json needs a number; check "
                         "its pixel size and height range") from None


def _tiff_bytes(image: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    tifffile.imwrite(buffer, image, photometric="minisblack")
    return buffer.getvalue()


def _readme(document: dict[str, Any]) -> str:
    width_mm, height_mm = document["size_mm"]
    lines = [
        f"{document['name']} — a Selvedge map bundle",
        "",
        f"The maps are {document['size_px'][0]} x {document['size_px'][1]} px, {width_mm:g} x {height_mm:g} mm "
        f"({document['pixel_size_mm']:g} mm per pixel).",
        "They are one seamless repeat: tile them at that size."
        if document["seamless"] else "They are the whole captured area (not a seamless repeat).",
        f"Height spans {document['height_range_mm'][0]:.4g} to {document['height_range_mm'][1]:.4g} mm.",
        "",
        "Files:",
        *[f"  {name:20s} {description}" for name, description in document["files"].items()],
        "",
        "Normal maps and every map but albedo.png are linear data: load them without colour management.",
        "material.json holds the same facts and the sample's metadata.",
        "",
    ]
    return "\n".join(lines)


def write_bundle(material: Material, path: Path) -> Path:
    """Write the map bundle of ``material`` to ``path`` (a .zip), atomically.

    Parameters
    ----------
    material : Material
    path : Path
        Where the zip goes; an existing file is replaced only when the new one is complete.

    Returns
    -------
    Path
        ``path``.
    """
    files, document = bundle_files(material)
    with atomic_file(Path(path)) as staging:
        with zipfile.ZipFile(staging, "w") as archive:
            archive.writestr("material.json", _json_text(document), compress_type=zipfile.ZIP_DEFLATED)
            archive.writestr("README.txt", _readme(document), compress_type=zipfile.ZIP_DEFLATED)
            # PNGs are deflated already and float TIFF barely shrinks (a few %, for a second of CPU at
            # 2048²): the maps are stored as they are.
            for name, data in files.items():
                archive.writestr(name, data, compress_type=zipfile.ZIP_STORED)
    return Path(path)


def read_bundle_folder(folder: Path) -> Material:
    """Read an unpacked bundle (the files of the zip, checked by a safe unpacker) into a Material.

    Raises
    ------
    InputError
        material.json missing or not this format, a required map missing or unreadable, maps of
        different sizes or types.
    """
    folder = Path(folder)
    present = {p.name for p in folder.iterdir() if p.is_file()}
    if "material.json" not in present:
        raise InputError("the archive has no material.json; it is not a Selvedge map bundle")
    try:
        text = (folder / "material.json").read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError("material.json is not UTF-8 text; re-export the bundle") from None
    # Depth, number sizes and NaN/Infinity are refused before and while parsing: every number is finite.
    document = parse_json_text(text, what="material.json", fix="re-export the bundle")
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise InputError(f"material.json does not describe a {FORMAT}; export the bundle from Selvedge")
    if document.get("version") != VERSION:
        raise InputError(f"bundle version {document.get('version')!r} is not supported (this Selvedge reads {VERSION})")
    for name in ("albedo.png", "normal_opengl.png"):
        if name not in present:
            raise InputError(f"the bundle has no {name}; it needs at least albedo.png and normal_opengl.png")

    def image(name: str, *, dtype, channels: int | None) -> np.ndarray:
        try:
            array = read_image(folder / name)
        except InputError as exc:
            raise InputError(str(exc).replace(str(folder / name), name)) from None
        if array.dtype != dtype:
            raise InputError(f"{name} is {array.dtype} but must be {np.dtype(dtype).name}; re-export the bundle")
        if channels is None and array.ndim != 2:
            raise InputError(f"{name} must be a single-channel image; re-export the bundle")
        if channels is not None and (array.ndim != 3 or array.shape[2] != channels):
            raise InputError(f"{name} must have {channels} channels; re-export the bundle")
        return array

    albedo = image("albedo.png", dtype=np.uint8, channels=3)
    normal = image("normal_opengl.png", dtype=np.uint16, channels=3)
    if "alpha.png" in present:
        alpha = _same_size(image("alpha.png", dtype=np.uint8, channels=None), normal, "alpha.png")
        albedo = np.dstack([_same_size(albedo, normal, "albedo.png"), alpha])
    gloss = image("gloss.png", dtype=np.uint8, channels=None) if "gloss.png" in present else None
    pixel_size = document.get("pixel_size_mm")
    if isinstance(pixel_size, bool) or not isinstance(pixel_size, (int, float)) or not pixel_size > 0:
        raise InputError("material.json has no valid pixel_size_mm; the bundle must state its scale")
    if "height.tif" in present:
        height = image("height.tif", dtype=np.float32, channels=None)
    elif "height.png" in present:
        value_range = document.get("height_range_mm")
        if not (isinstance(value_range, list) and len(value_range) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value_range)):
            raise InputError("height.png needs height_range_mm (two numbers) in material.json")
        height = decode_height(image("height.png", dtype=np.uint16, channels=None), (value_range[0], value_range[1]))
    else:
        height = np.zeros(normal.shape[:2], np.float32)
    repeat = document.get("repeat_mm")
    if repeat is not None and not (isinstance(repeat, list) and len(repeat) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in repeat)):
        raise InputError("material.json's repeat_mm must be two numbers (mm) or null; re-export the bundle")
    metadata = document.get("metadata")
    return Material(
        albedo=albedo, normal=normal, height=height, gloss=gloss, pixel_size_mm=float(pixel_size),
        repeat_mm=(float(repeat[0]), float(repeat[1])) if repeat is not None else None,
        metadata=metadata if isinstance(metadata, dict) else {},
    )


def _same_size(image: np.ndarray, normal: np.ndarray, name: str) -> np.ndarray:
    if image.shape[:2] != normal.shape[:2]:
        raise InputError(f"{name} is {image.shape[1]} x {image.shape[0]} px but normal_opengl.png is "
                         f"{normal.shape[1]} x {normal.shape[0]} px; all maps must have one size")
    return image
