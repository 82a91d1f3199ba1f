"""glTF 2.0 binary (.glb): a flat swatch at physical size with the sample as its material.

The file holds one scene with one node and one mesh: a square of fabric (200 × 200 mm by default),
textured with the sample's maps at their physical scale, for any glTF viewer, game engine, DCC tool or
fashion-3D tool that imports glTF.

Conventions (glTF's own, and how Selvedge's meet them)
------------------------------------------------------
Units and axes
    glTF is in metres, +Y up, and a front-facing asset looks toward +Z (viewers put their default
    camera on +Z looking down −Z). The swatch lies in the x–y plane at z = 0 facing +z, centred on the
    origin, with world +x the image's right and world +y the image's top: exactly Selvedge's capture
    frame (x right, y up, z toward the camera), in metres. So the swatch hangs like a picture in front of
    the default camera, and the README's light directions (tilt from +x toward +y, slant from +z) mean
    the same in the file as in the capture.
Texture coordinates
    glTF's (u, v) = (0, 0) is the image's top-left corner, v growing down the image (down the rows, the
    order the image is stored in). TEXCOORD_0 runs 0…1 across the swatch: u = 0 at its left edge,
    v = 0 at its top edge (world +y). The physical scale is in ``KHR_texture_transform`` on every
    texture: ``scale = swatch size / repeat size`` (per axis), so one texture repeat spans
    ``material.repeat_mm`` on the swatch (or ``material.size_mm`` when the maps are the whole capture,
    tiled like the viewer tiles them). A consumer without the extension still shows the whole texture
    once over the swatch, rather than an arbitrary part of it.
Tangent frame
    glTF's normal texture is OpenGL-convention (+X right, +Y up in the image, +Z out), in the frame
    ``(T, B, N)`` with ``B = cross(N, T.xyz) · T.w``; MikkTSpace on glTF's top-left texture
    coordinates gives the opposite sign, which is why glTF tools negate it (three.js's
    ``computeMikkTSpaceTangents(…, negateSign = true)``, the Sample Viewer's ``b = cross(ng, t)``). For
    this plane ``T = +x`` (along +u), ``N = +z`` and ``w = +1``, so ``B = +y``: the image's up, which is
    what our maps' green (+Y = image up) means. The tests check it in three.js's GLTFLoader: light from
    the right brightens the right-facing side of a dome.
Material
    ``pbrMetallicRoughness``: the albedo as ``baseColorTexture`` (sRGB PNG; an albedo alpha channel
    that is not fully opaque gives ``alphaMode: MASK``, ``alphaCutoff: 0.5``), ``metallicFactor`` 0, the
    roughness (:func:`~selvedge.interchange.material.roughness_from_gloss`, the viewer's mapping) in the
    green channel of ``metallicRoughnessTexture`` (blue, metalness, is 0) — or, without a gloss map, the
    uniform matte roughness as ``roughnessFactor`` and no texture; the normal map as an 8-bit PNG by
    default (what WebGL samples anyway; ``normal_bits=16`` keeps the source's 16 bits) in
    ``normalTexture``; ``KHR_materials_sheen`` with the viewer's cloth sheen (see :data:`SHEEN_COLOR`), or,
    for a sample whose shading was fitted at ingest, the fitted sheen with ``KHR_materials_specular`` and
    ``KHR_materials_anisotropy`` where they apply (:func:`shading_extensions`; the fit itself in the
    material's ``extras.selvedge_shading``).
    ``doubleSided``: a swatch is a sheet, seen from both sides. The height map has no place in core
    glTF and is not written.

Repeat, seamless flag, provenance and licence
    ``KHR_texture_transform`` makes one texture span the physical size the maps cover (their repeat, for
    a seamless tile). ``asset.extras`` states the fabric's repeat (``repeat_mm``, the catalogue's), whether
    the textures are one seamless tile (``seamless``), the physical size they cover (``maps_mm``), the
    licence and the sample's metadata, and under ``selvedge`` the provenance: the catalogue's sample id
    and the SHA-256 of every embedded image, by which an import of the file finds the sample.
    ``asset.copyright`` names the licence.

The swatch is the asset; a drape is not written (the catalogue's viewer draws those itself).  A glb is
assembled as a :class:`~selvedge.interchange.package.GlbPackage` from the image files, so a catalogue
knows its size before sending it.
"""

from __future__ import annotations

import hashlib
import math
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

from selvedge.errors import InputError
from selvedge.interchange.material import Material, roughness_from_gloss
from selvedge.interchange.package import CHUNK_BIN, CHUNK_JSON, GLB_MAGIC, GLB_VERSION, GlbPackage, Layout, Part
from selvedge.interchange.textures import (
    GENERATOR,
    ExportInfo,
    MapFacts,
    MapSet,
    licence_text,
    mapset_from_material,
    provenance,
)

#: Side of the default swatch, mm (the viewer's flat swatch).
SWATCH_MM = 200.0
#: Grid segments per side of the default swatch: 33 × 33 vertices, 2 048 triangles. A flat square
#: needs only two triangles; the grid is there for tools that light per vertex, subdivide or simulate.
DEFAULT_SEGMENTS = 32
#: Most segments per side (then 1 050 625 vertices, which is already far more than a flat swatch needs).
MAX_SEGMENTS = 1024
#: ``KHR_materials_sheen``: linear sheen colour and roughness, the viewer's cloth shading
#: (web/src/viewer/shading/ClothMaterial.ts), so a sample looks alike there and in three.js-based tools.
#: The sheen is light scattered at grazing angles by the fibres' surfaces, which are dielectric: it is
#: left uncoloured (neutral grey), at 0.6 so that the grazing rim does not outshine the cloth; a
#: roughness of 0.45 spreads it over a broad band, as on cotton and wool rather than on velvet's
#: narrow, bright rim (lower values).
SHEEN_COLOR = (0.6, 0.6, 0.6)
SHEEN_ROUGHNESS = 0.45

#: ``KHR_materials_specular``'s dielectric reflectance at normal incidence (IOR 1.5) that its factor scales.
DIELECTRIC_F0 = 0.04


def shading_extensions(shading) -> dict[str, Any]:
    """The material's ``KHR_materials_*`` extensions for a sample's fitted shading (None: the viewer's sheen only).

    * ``KHR_materials_sheen``: the fitted ``sheen_colour`` (each channel clamped to [0, 1]) and
      ``sheen_roughness`` — the same Charlie sheen (:mod:`selvedge.capture.material`), so the factors are
      the fit's; a sample with no sheen found gets colour 0 (no sheen).
    * ``KHR_materials_specular`` (only with a highlight): ``specularFactor`` = F0 / 0.04 with F0 the
      reflectance whose GGX highlight at normal incidence peaks where the fitted Blinn-Phong one does,
      ``F0 = 4 α² s`` (α = √(2 / (m + 2)), Walter et al.), clamped to [0, 1].
    * ``KHR_materials_anisotropy`` (only when anisotropic): ``anisotropyStrength`` the fitted strength (the
      same definition) and ``anisotropyRotation`` its angle in radians, counter-clockwise from the tangent
      (+x, the image's right, toward the bitangent +y, the image's up: the capture's angle).
    """
    if shading is None:
        return {"KHR_materials_sheen": {"sheenColorFactor": list(SHEEN_COLOR), "sheenRoughnessFactor": SHEEN_ROUGHNESS}}
    colour = [min(1.0, max(0.0, float(v))) for v in shading.get("sheen_colour") or (0.0, 0.0, 0.0)]
    roughness = shading.get("sheen_roughness")
    extensions: dict[str, Any] = {"KHR_materials_sheen": {
        "sheenColorFactor": colour,
        "sheenRoughnessFactor": float(roughness) if roughness is not None else SHEEN_ROUGHNESS,
    }}
    specular = float(shading.get("specular") or 0.0)
    shininess = shading.get("shininess")
    if specular > 0 and shininess:
        alpha2 = 2.0 / (float(shininess) + 2.0)
        extensions["KHR_materials_specular"] = {"specularFactor": min(1.0, 4.0 * alpha2 * specular / DIELECTRIC_F0)}
        strength = float(shading.get("anisotropy") or 0.0)
        angle = shading.get("anisotropy_angle")
        if strength > 0 and angle is not None:
            extensions["KHR_materials_anisotropy"] = {"anisotropyStrength": min(1.0, strength),
                                                      "anisotropyRotation": math.radians(float(angle))}
    return extensions


# glTF enums.
_FLOAT, _UNSIGNED_SHORT, _UNSIGNED_INT = 5126, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_LINEAR, _LINEAR_MIPMAP_LINEAR, _REPEAT = 9729, 9987, 10497
_TRIANGLES = 4
#: Texture name in the file → the kind of file it is (:data:`selvedge.interchange.textures.KINDS`).
_IMAGE_KINDS = {"albedo": ("albedo", "albedo-rgba"), "metallicRoughness": ("metal-rough",),
                "normal": ("normal8", "normal")}


def kinds(facts: MapFacts, *, normal_bits: int = 8) -> tuple[str, ...]:
    """The kinds of file a glb of maps with these facts embeds."""
    return (("albedo-rgba" if facts.masked else "albedo"), *(("metal-rough",) if facts.has_gloss else ()),
            "normal8" if normal_bits == 8 else "normal")


def glb_bytes(material: Material, *, size_mm: float | Sequence[float] | None = None,
              segments: int = DEFAULT_SEGMENTS, normal_bits: int = 8) -> bytes:
    """The sample as a textured swatch in one glTF 2.0 binary file.

    Parameters
    ----------
    material : Material
        The maps and metadata to export.
    size_mm : float or (float, float) or None
        Size of the swatch, mm: one number for a square, or (width, height). None: 200 × 200 mm.
    segments : int
        Grid segments along each side of the swatch (1 … 1024).
    normal_bits : {8, 16}
        Bit depth of the normal map's PNG. 8 (default) is what WebGL samples and half the size; 16 keeps
        the source's precision for offline renderers (the validator accepts both).

    Returns
    -------
    bytes
        The .glb file: a JSON chunk (glTF 2.0, ``KHR_materials_sheen`` and ``KHR_texture_transform``
        used, not required) and a BIN chunk with the geometry and the PNG images.

    Raises
    ------
    InputError
        When ``size_mm``, ``segments`` or ``normal_bits`` cannot be used.
    """
    _check_options(size_mm, segments, normal_bits)
    maps = mapset_from_material(material, lambda facts: kinds(facts, normal_bits=normal_bits))
    return glb_package(maps, ExportInfo.of(material), size_mm=size_mm, segments=segments,
                       normal_bits=normal_bits).to_bytes()


def _check_options(size_mm, segments, normal_bits) -> tuple[tuple[float, float], int]:
    swatch = _swatch_size(size_mm)
    count = _segments(segments)
    if normal_bits not in (8, 16) or isinstance(normal_bits, bool):
        raise InputError(f"normal_bits must be 8 or 16, got {normal_bits!r}")
    return swatch, count


def glb_package(maps: MapSet, info: ExportInfo, *, size_mm: float | Sequence[float] | None = None,
                segments: int = DEFAULT_SEGMENTS, normal_bits: int = 8) -> GlbPackage:
    """The glb of ``maps`` (files of :func:`kinds`) as a :class:`~selvedge.interchange.package.GlbPackage`:
    its size known, its images streamed from where they are.  Options as in :func:`glb_bytes`."""
    (width_mm, height_mm), segments = _check_options(size_mm, segments, normal_bits)
    facts = maps.facts
    # One texture repeat spans the physical size the maps cover (their repeat for a seamless tile).
    cover_x, cover_y = facts.size_mm
    scale = [width_mm / cover_x, height_mm / cover_y]

    builder = _Builder()
    primitive = _swatch_primitive(builder, width_mm / 1000.0, height_mm / 1000.0, segments)
    digests: dict[str, str] = {}

    def texture_info(key: str) -> dict[str, Any]:
        kind = next(kind for kind in _IMAGE_KINDS[key] if kind in maps.files)
        part = maps.part(kind)
        digests[key] = part.sha256
        return {"index": builder.texture(part, key), "extensions": {"KHR_texture_transform": {"scale": scale}}}

    pbr: dict[str, Any] = {"baseColorTexture": texture_info("albedo"), "metallicFactor": 0.0}
    if facts.has_gloss:
        pbr["metallicRoughnessTexture"] = texture_info("metallicRoughness")
        pbr["roughnessFactor"] = 1.0
    else:
        pbr["roughnessFactor"] = float(roughness_from_gloss(None, (1, 1))[0, 0]) / 255.0
    normal_kind = "normal8" if normal_bits == 8 else "normal"
    normal_part = maps.part(normal_kind)
    digests["normal"] = normal_part.sha256
    gltf_material: dict[str, Any] = {
        "name": info.name,
        "pbrMetallicRoughness": pbr,
        "normalTexture": {"index": builder.texture(normal_part, "normal"),
                          "extensions": {"KHR_texture_transform": {"scale": scale}}},
        "doubleSided": True,
        "extensions": shading_extensions(info.shading),
    }
    if info.shading is not None:
        gltf_material["extras"] = {"selvedge_shading": _json_safe(dict(info.shading))}
    if facts.masked:
        gltf_material["alphaMode"] = "MASK"
        gltf_material["alphaCutoff"] = 0.5
    primitive["material"] = 0

    asset: dict[str, Any] = {"version": "2.0", "generator": GENERATOR}
    copyright_text = licence_text(info.licence)
    if copyright_text:
        asset["copyright"] = f"Licence: {copyright_text}"
    asset["extras"] = _asset_extras(info, facts, width_mm, height_mm, digests)
    document: dict[str, Any] = {
        "asset": asset,
        "extensionsUsed": sorted({*gltf_material["extensions"], "KHR_texture_transform"}),
        "scene": 0,
        "scenes": [{"name": info.name, "nodes": [0]}],
        "nodes": [{"name": info.name, "mesh": 0}],
        "meshes": [{"name": f"{info.name} swatch", "primitives": [primitive]}],
        "materials": [gltf_material],
        "samplers": [{"magFilter": _LINEAR, "minFilter": _LINEAR_MIPMAP_LINEAR, "wrapS": _REPEAT, "wrapT": _REPEAT}],
        **builder.json(),
    }
    return GlbPackage(document, builder.layout.parts)


def write_glb(material: Material, path: Path | str, *, size_mm: float | Sequence[float] | None = None,
              segments: int = DEFAULT_SEGMENTS, normal_bits: int = 8) -> Path:
    """Write :func:`glb_bytes` to ``path`` atomically (a failure leaves nothing there).

    Parameters
    ----------
    material : Material
        The maps and metadata to export.
    path : Path or str
        The .glb file to write; its folder is created if missing, an existing file is replaced.
    size_mm, segments, normal_bits
        As in :func:`glb_bytes`.

    Returns
    -------
    Path
        ``path``.
    """
    from selvedge.files import atomic_file

    path = Path(path)
    data = glb_bytes(material, size_mm=size_mm, segments=segments, normal_bits=normal_bits)
    with atomic_file(path) as staging:
        staging.write_bytes(data)
    return path


def read_glb_provenance(path: Path, *, max_json_bytes: int = 16 << 20) -> tuple[str | None, dict[str, str]]:
    """(the sample id a glb says it was exported from, SHA-256 of each embedded image) — nothing decoded.

    The container is checked as untrusted input: magic, version, declared and real length, chunk types
    and lengths, the JSON's size and strictness, every image's buffer view inside the BIN chunk.

    Raises
    ------
    InputError
        Not a glTF 2.0 binary, or a malformed one.
    """
    from selvedge.catalogue.metadata import parse_json_text

    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as handle:
        header = handle.read(20)
        if len(header) < 20:
            raise InputError(f"{path.name} is too short to be a glTF binary")
        magic, version, length = struct.unpack_from("<III", header, 0)
        if magic != GLB_MAGIC or version != GLB_VERSION:
            raise InputError(f"{path.name} is not a glTF 2.0 binary (.glb)")
        if length != size:
            raise InputError(f"{path.name} says it is {length} bytes but is {size}; the glTF binary is truncated or "
                             "padded, export it again")
        json_length, json_type = struct.unpack_from("<II", header, 12)
        if json_type != CHUNK_JSON or json_length > min(max_json_bytes, size - 20):
            raise InputError(f"{path.name}: the glTF binary's first chunk is not a JSON chunk of a sensible size")
        text = handle.read(json_length)
        try:
            document = parse_json_text(text.decode("utf-8").rstrip(" \0"), what="the glTF JSON",
                                       fix="export it again")
        except UnicodeDecodeError:
            raise InputError(f"{path.name}: the glTF JSON is not UTF-8") from None
        binary_start = 20 + json_length + 8
        binary_header = handle.read(8)
        if len(binary_header) < 8:
            return _claimed(document), {}
        binary_length, binary_type = struct.unpack_from("<II", binary_header)
        if binary_type != CHUNK_BIN or binary_start + binary_length > size:
            raise InputError(f"{path.name}: the glTF binary's BIN chunk is malformed; export it again")
        if not isinstance(document, dict):
            raise InputError(f"{path.name}: the glTF JSON is not an object")
        digests: dict[str, str] = {}
        views_value = document.get("bufferViews")
        images_value = document.get("images")
        views: list[Any] = views_value if isinstance(views_value, list) else []
        images: list[Any] = images_value if isinstance(images_value, list) else []
        for k, image in enumerate(images):
            index = image.get("bufferView") if isinstance(image, dict) else None
            if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(views):
                raise InputError(f"{path.name}: image {k} has no buffer view in the file; Selvedge recognises only "
                                 "glTF binaries with embedded images")
            view = views[index] if isinstance(views[index], dict) else {}
            offset, count = view.get("byteOffset", 0), view.get("byteLength")
            if not (isinstance(offset, int) and isinstance(count, int) and not isinstance(offset, bool)
                    and not isinstance(count, bool) and offset >= 0 and count >= 0
                    and offset + count <= binary_length):
                raise InputError(f"{path.name}: image {k}'s buffer view lies outside the BIN chunk; export it again")
            handle.seek(binary_start + offset)
            hasher = hashlib.sha256()
            remaining = count
            while remaining > 0:
                chunk = handle.read(min(1 << 20, remaining))
                if not chunk:  # pragma: no cover - the length was checked against the file's size
                    raise InputError(f"{path.name} ended early")
                hasher.update(chunk)
                remaining -= len(chunk)
            name = image.get("name")
            key = name if isinstance(name, str) and name and name not in digests else f"image{k}"
            digests[key] = hasher.hexdigest()
    return _claimed(document), digests


def _claimed(document: Any) -> str | None:
    asset = document.get("asset") if isinstance(document, dict) else None
    extras = asset.get("extras") if isinstance(asset, dict) else None
    ours = extras.get("selvedge") if isinstance(extras, dict) else None
    claimed = ours.get("sample_id") if isinstance(ours, dict) else None
    if claimed is None and isinstance(extras, dict):
        claimed = extras.get("sample_id")
    return claimed if isinstance(claimed, str) and 0 < len(claimed) <= 64 else None


def _swatch_size(size_mm: float | Sequence[float] | None) -> tuple[float, float]:
    if size_mm is None:
        return SWATCH_MM, SWATCH_MM
    # np.isscalar does not narrow out float, hence the cast; float() below checks every value.
    values: tuple[Any, ...] = (size_mm, size_mm) if np.isscalar(size_mm) else tuple(cast("Sequence[float]", size_mm))
    try:
        width, height = (float(v) for v in values)
    except (TypeError, ValueError):
        raise InputError(f"swatch size must be a number of mm or (width, height) in mm, got {size_mm!r}") from None
    if not all(math.isfinite(v) and v > 0 for v in (width, height)):
        raise InputError(f"swatch size must be positive mm, got {size_mm!r}")
    return width, height


def _segments(segments: int) -> int:
    if isinstance(segments, bool) or not isinstance(segments, (int, np.integer)) or not 1 <= segments <= MAX_SEGMENTS:
        raise InputError(f"segments must be a whole number from 1 to {MAX_SEGMENTS}, got {segments!r}")
    return int(segments)


def _swatch_primitive(builder: _Builder, width_m: float, height_m: float, segments: int) -> dict[str, Any]:
    """A (segments + 1)² grid in the x–y plane facing +z, rows from the top (+y) down, as in the image."""
    n = segments + 1
    t = np.linspace(0.0, 1.0, n)
    u, v = np.meshgrid(t, t)  # v = 0 on the first row: the top edge (world +y), glTF's image top
    count = n * n
    positions = np.zeros((count, 3), np.float32)
    positions[:, 0] = ((u - 0.5) * width_m).ravel()
    positions[:, 1] = ((0.5 - v) * height_m).ravel()
    normals = np.tile(np.array([0.0, 0.0, 1.0], np.float32), (count, 1))
    # T along +u (world +x); w = +1 makes B = N × T = +y, the image's up (glTF's sign convention).
    tangents = np.tile(np.array([1.0, 0.0, 0.0, 1.0], np.float32), (count, 1))
    uvs = np.stack([u.ravel(), v.ravel()], axis=1).astype(np.float32)

    # Two counter-clockwise triangles (seen from +z) per cell: (a, c, b) and (b, c, d), with a the cell's
    # top-left vertex, b its top-right, c its bottom-left and d its bottom-right.
    rows, cols = np.mgrid[0:segments, 0:segments]
    a = (rows * n + cols).ravel()
    b, c = a + 1, a + n
    d = c + 1
    indices = np.stack([a, c, b, b, c, d], axis=1).ravel()
    index_type = np.uint16 if count <= 65535 else np.uint32

    return {
        "attributes": {
            "POSITION": builder.accessor(positions, "VEC3", _ARRAY_BUFFER, bounds=True),
            "NORMAL": builder.accessor(normals, "VEC3", _ARRAY_BUFFER),
            "TANGENT": builder.accessor(tangents, "VEC4", _ARRAY_BUFFER),
            "TEXCOORD_0": builder.accessor(uvs, "VEC2", _ARRAY_BUFFER),
        },
        "indices": builder.accessor(indices.astype(index_type), "SCALAR", _ELEMENT_ARRAY_BUFFER),
        "mode": _TRIANGLES,
    }


class _Builder:
    """Collects the BIN chunk's buffer views (each 4-byte aligned) with their accessors, images and textures."""

    def __init__(self) -> None:
        self.layout = Layout()
        self.buffer_views: list[dict[str, Any]] = []
        self.accessors: list[dict[str, Any]] = []
        self.images: list[dict[str, Any]] = []
        self.textures: list[dict[str, Any]] = []

    def view(self, part: Part, target: int | None = None) -> int:
        view: dict[str, Any] = {"buffer": 0, "byteOffset": self.layout.add(part), "byteLength": part.size}
        if target is not None:
            view["target"] = target
        self.buffer_views.append(view)
        return len(self.buffer_views) - 1

    def accessor(self, array: np.ndarray, kind: str, target: int, *, bounds: bool = False) -> int:
        component = {np.dtype(np.float32): _FLOAT, np.dtype(np.uint16): _UNSIGNED_SHORT,
                     np.dtype(np.uint32): _UNSIGNED_INT}[array.dtype]
        data = np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<")).tobytes()
        accessor: dict[str, Any] = {
            "bufferView": self.view(Part.of(data), target),
            "componentType": component, "count": int(array.shape[0]), "type": kind,
        }
        if bounds:
            accessor["min"] = [float(x) for x in array.min(axis=0)]
            accessor["max"] = [float(x) for x in array.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def texture(self, png: Part, name: str) -> int:
        self.images.append({"name": name, "bufferView": self.view(png), "mimeType": "image/png"})
        self.textures.append({"name": name, "sampler": 0, "source": len(self.images) - 1})
        return len(self.textures) - 1

    def json(self) -> dict[str, Any]:
        return {"accessors": self.accessors, "bufferViews": self.buffer_views,
                "buffers": [{"byteLength": self.layout.length}], "images": self.images, "textures": self.textures}


def _asset_extras(info: ExportInfo, facts: MapFacts, width_mm: float, height_mm: float,
                  digests: dict[str, str]) -> dict[str, Any]:
    """The sample's identity, scale, licence and public metadata, for tools that read asset.extras."""
    return {
        "name": info.name,
        "sample_id": info.sample_id,
        "swatch_mm": [width_mm, height_mm],
        # The fabric's repeat; "seamless": the textures are one repeat tile (covering maps_mm).
        "repeat_mm": list(info.repeat_mm) if info.repeat_mm is not None else None,
        "seamless": facts.seamless,
        "maps_mm": list(facts.size_mm),
        "pixel_size_mm": facts.pixel_size_mm,
        "licence": _json_safe(dict(info.licence)) if info.licence is not None else None,
        "metadata": _json_safe(dict(info.metadata)),
        "selvedge": _json_safe(provenance(info, facts, digests)),
    }


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN or infinity
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    return str(value)
