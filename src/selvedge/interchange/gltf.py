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
    ``normalTexture``; ``KHR_materials_sheen`` with the viewer's cloth sheen (see :data:`SHEEN_COLOR`).
    ``doubleSided``: a swatch is a sheet, seen from both sides. The height map has no place in core
    glTF and is not written.

The swatch is the asset; a drape is not written (the catalogue's viewer draws those itself).
"""

from __future__ import annotations

import json
import math
import struct
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, cast

import numpy as np

from selvedge import __version__
from selvedge.errors import InputError
from selvedge.files import atomic_file
from selvedge.interchange.material import Material, roughness_from_gloss
from selvedge.maps.io import encode_png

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
GENERATOR = f"Selvedge {__version__}"

# glTF enums.
_FLOAT, _UNSIGNED_SHORT, _UNSIGNED_INT = 5126, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_LINEAR, _LINEAR_MIPMAP_LINEAR, _REPEAT = 9729, 9987, 10497
_TRIANGLES = 4
# GLB container.
_GLB_MAGIC, _GLB_VERSION = 0x46546C67, 2
_CHUNK_JSON, _CHUNK_BIN = 0x4E4F534A, 0x004E4942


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
    width_mm, height_mm = _swatch_size(size_mm)
    segments = _segments(segments)
    if normal_bits not in (8, 16) or isinstance(normal_bits, bool):
        raise InputError(f"normal_bits must be 8 or 16, got {normal_bits!r}")
    repeat_x, repeat_y = material.repeat_mm if material.repeat_mm is not None else material.size_mm
    scale = [width_mm / repeat_x, height_mm / repeat_y]

    images, masked = _encode_images(material, normal_bits)
    builder = _Builder()
    primitive = _swatch_primitive(builder, width_mm / 1000.0, height_mm / 1000.0, segments)

    def texture_info(key: str) -> dict[str, Any]:
        return {"index": builder.texture(images[key], key),
                "extensions": {"KHR_texture_transform": {"scale": scale}}}

    pbr: dict[str, Any] = {"baseColorTexture": texture_info("albedo"), "metallicFactor": 0.0}
    if "metallicRoughness" in images:
        pbr["metallicRoughnessTexture"] = texture_info("metallicRoughness")
        pbr["roughnessFactor"] = 1.0
    else:
        pbr["roughnessFactor"] = float(roughness_from_gloss(None, (1, 1))[0, 0]) / 255.0
    gltf_material: dict[str, Any] = {
        "name": material.name,
        "pbrMetallicRoughness": pbr,
        "normalTexture": texture_info("normal"),
        "doubleSided": True,
        "extensions": {"KHR_materials_sheen": {"sheenColorFactor": list(SHEEN_COLOR),
                                               "sheenRoughnessFactor": SHEEN_ROUGHNESS}},
    }
    if masked:
        gltf_material["alphaMode"] = "MASK"
        gltf_material["alphaCutoff"] = 0.5
    primitive["material"] = 0

    document: dict[str, Any] = {
        "asset": {"version": "2.0", "generator": GENERATOR, "extras": _asset_extras(material, width_mm, height_mm)},
        "extensionsUsed": ["KHR_materials_sheen", "KHR_texture_transform"],
        "scene": 0,
        "scenes": [{"name": material.name, "nodes": [0]}],
        "nodes": [{"name": material.name, "mesh": 0}],
        "meshes": [{"name": f"{material.name} swatch", "primitives": [primitive]}],
        "materials": [gltf_material],
        "samplers": [{"magFilter": _LINEAR, "minFilter": _LINEAR_MIPMAP_LINEAR, "wrapS": _REPEAT, "wrapT": _REPEAT}],
        **builder.json(),
    }
    return _glb(document, builder.binary())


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
    path = Path(path)
    data = glb_bytes(material, size_mm=size_mm, segments=segments, normal_bits=normal_bits)
    with atomic_file(path) as staging:
        staging.write_bytes(data)
    return path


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


def _encode_images(material: Material, normal_bits: int) -> tuple[dict[str, bytes], bool]:
    """PNG bytes by texture key (encoded in threads: OpenCV releases the GIL), and whether alpha masks."""
    albedo = material.albedo
    masked = albedo.shape[2] == 4 and bool((albedo[..., 3] < 255).any())
    if albedo.shape[2] == 4 and not masked:
        albedo = albedo[..., :3]  # fully opaque: no alpha channel, OPAQUE mode
    normal = material.normal
    if normal_bits == 8:  # rounded: v8 = round(v16 · 255 / 65535)
        normal = ((normal.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    sources = {"albedo": albedo, "normal": normal}
    if material.gloss is not None:
        h, w = material.gloss.shape
        roughness = np.zeros((h, w, 3), np.uint8)  # R unused (no occlusion), B metalness 0
        roughness[..., 1] = roughness_from_gloss(material.gloss, (h, w))
        sources["metallicRoughness"] = roughness
    with ThreadPoolExecutor(max_workers=len(sources)) as pool:
        futures = {key: pool.submit(encode_png, np.ascontiguousarray(image)) for key, image in sources.items()}
        return {key: future.result() for key, future in futures.items()}, masked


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
        self.parts: list[bytes] = []
        self.length = 0
        self.buffer_views: list[dict[str, Any]] = []
        self.accessors: list[dict[str, Any]] = []
        self.images: list[dict[str, Any]] = []
        self.textures: list[dict[str, Any]] = []

    def view(self, data: bytes, target: int | None = None) -> int:
        view: dict[str, Any] = {"buffer": 0, "byteOffset": self.length, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.buffer_views.append(view)
        padding = -len(data) % 4
        self.parts.append(data + b"\0" * padding)
        self.length += len(data) + padding
        return len(self.buffer_views) - 1

    def accessor(self, array: np.ndarray, kind: str, target: int, *, bounds: bool = False) -> int:
        component = {np.dtype(np.float32): _FLOAT, np.dtype(np.uint16): _UNSIGNED_SHORT,
                     np.dtype(np.uint32): _UNSIGNED_INT}[array.dtype]
        accessor: dict[str, Any] = {
            "bufferView": self.view(np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<")).tobytes(),
                                    target),
            "componentType": component, "count": int(array.shape[0]), "type": kind,
        }
        if bounds:
            accessor["min"] = [float(x) for x in array.min(axis=0)]
            accessor["max"] = [float(x) for x in array.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def texture(self, png: bytes, name: str) -> int:
        self.images.append({"name": name, "bufferView": self.view(png), "mimeType": "image/png"})
        self.textures.append({"name": name, "sampler": 0, "source": len(self.images) - 1})
        return len(self.textures) - 1

    def binary(self) -> bytes:
        return b"".join(self.parts)

    def json(self) -> dict[str, Any]:
        return {"accessors": self.accessors, "bufferViews": self.buffer_views,
                "buffers": [{"byteLength": self.length}], "images": self.images, "textures": self.textures}


def _asset_extras(material: Material, width_mm: float, height_mm: float) -> dict[str, Any]:
    """The sample's identity and scale, and its public metadata, for tools that read asset.extras."""
    return {
        "name": material.name,
        "sample_id": material.sample_id,
        "swatch_mm": [width_mm, height_mm],
        "repeat_mm": list(material.repeat_mm) if material.repeat_mm is not None else None,
        "maps_mm": list(material.size_mm),
        "pixel_size_mm": material.pixel_size_mm,
        "metadata": _json_safe(material.metadata),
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


def _glb(document: dict[str, Any], binary: bytes) -> bytes:
    """The GLB container: 12-byte header, JSON chunk padded with spaces, BIN chunk padded with zeros."""
    text = json.dumps(document, ensure_ascii=False, separators=(",", ":"), allow_nan=False).encode("utf-8")
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return b"".join([
        struct.pack("<III", _GLB_MAGIC, _GLB_VERSION, total),
        struct.pack("<II", len(text), _CHUNK_JSON), text,
        struct.pack("<II", len(binary), _CHUNK_BIN), binary,
    ])
