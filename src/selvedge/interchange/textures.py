"""A material's maps at one resolution as the image files every export is made of, and the facts about them.

Every export format (:mod:`~selvedge.interchange.bundle`, :mod:`~selvedge.interchange.gltf`,
:mod:`~selvedge.interchange.u3m`) is a container around some of the same files — the *kinds* of
:data:`KINDS` — and a document written from a few numbers about the maps (:class:`MapFacts`: their size in
pixels and mm, the height's range, mean colour and roughness…).  A :class:`MapSet` is one resolution's
files and facts.  It comes either from a :class:`~selvedge.interchange.material.Material`
(:func:`mapset_from_material`: the files encoded now) or from a catalogue, whose samples keep these files
as blobs and the facts in a manifest (:mod:`selvedge.catalogue.downloads`), so that an export is assembled
from stored files without decoding or encoding an image, and its size is known before it is sent.

:class:`ExportInfo` is the rest an export states: the sample's name, metadata, id, licence and repeat.
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

import numpy as np
import tifffile

from selvedge import __version__
from selvedge.interchange.material import Material, level_size, normal_directx, roughness_from_gloss
from selvedge.interchange.package import Part
from selvedge.maps import encoding
from selvedge.maps.io import encode_png
from selvedge.maps.web import relit_thumbnail

GENERATOR = f"Selvedge {__version__}"
#: Longest side of the preview image (U3M), px.
PREVIEW_SIZE = 512
#: The roughness mapping (:func:`roughness_from_gloss`'s defaults, also the viewer's cloth shading).
MATTE_ROUGHNESS = 0.85
GLOSS_EFFECT = 0.55


@dataclass(frozen=True)
class Kind:
    """One kind of file the exports hold: its extension, media type and what it holds."""

    extension: str
    description: str

    @property
    def media_type(self) -> str:
        return {"png": "image/png", "tif": "image/tiff"}[self.extension]


#: Every kind of file an export is made of (name → what it is).
KINDS: dict[str, Kind] = {
    "albedo": Kind("png", "base colour (reflectance), 8-bit sRGB RGB"),
    "albedo-rgba": Kind("png", "base colour (reflectance) with transparency in alpha, 8-bit sRGB RGBA"),
    "alpha": Kind("png", "transparency, 8-bit grey (255 opaque)"),
    "alpha-rgb": Kind("png", "transparency, 8-bit, the same value in R, G and B"),
    "normal": Kind("png", "tangent-space normals, 16-bit RGB (n + 1) / 2, OpenGL convention (+Y up)"),
    "normal-directx": Kind("png", "tangent-space normals, 16-bit RGB, DirectX convention (-Y)"),
    "normal8": Kind("png", "tangent-space normals, 8-bit RGB (n + 1) / 2, OpenGL convention (+Y up)"),
    "height": Kind("png", "height, 16-bit grey: codes 1..65535 span height_range_mm, 0 outside the mask"),
    "height-float": Kind("tif", "height in millimetres, float32 (NaN outside the mask)"),
    "displacement": Kind("png", "height, 16-bit, the same value in R, G and B: U3M's offset + factor * code / 65535"),
    "gloss": Kind("png", "specular strength, 8-bit grey (0 matte)"),
    "roughness": Kind("png", "PBR roughness from the gloss, 8-bit, the same value in R, G and B"),
    "metal-rough": Kind("png", "glTF metallic-roughness: roughness in green, metalness 0 in blue, 8-bit RGB"),
    "preview": Kind("png", "the maps relit from the top left, 8-bit sRGB RGB, at most 512 px"),
}


@dataclass(frozen=True)
class MapFacts:
    """What the exports' documents state about one resolution's maps, known without decoding them.

    Attributes
    ----------
    size_px : (int, int)
        (width, height) in pixels.
    size_mm : (float, float)
        The physical size the maps cover, mm (for a seamless tile, its repeat).
    pixel_size_mm : float
        One pixel, mm (the width's).
    seamless : bool
        The maps are one seamless repeat tile (tile them at ``size_mm``).
    masked : bool
        The albedo has transparency.
    has_gloss : bool
        There is a gloss map (and a roughness derived from it).
    height_range_mm : (float, float)
        The height's range, which the 16-bit height PNG spans.
    displacement : (float, float, float) or None
        U3M's displacement encoding (offset, factor, mean), mm; None for a flat height.
    mean_colour : (float, float, float)
        The base colour's mean, averaged in linear light, sRGB-encoded, 0..1.
    alpha_mean, roughness_mean : float
        Means of the transparency (1 without) and of the roughness (the matte constant without gloss).
    preview_px : (int, int)
        Size of the preview image.
    """

    size_px: tuple[int, int]
    size_mm: tuple[float, float]
    pixel_size_mm: float
    seamless: bool
    masked: bool
    has_gloss: bool
    height_range_mm: tuple[float, float]
    displacement: tuple[float, float, float] | None
    mean_colour: tuple[float, float, float]
    alpha_mean: float
    roughness_mean: float
    preview_px: tuple[int, int]

    def as_json(self) -> dict[str, Any]:
        return {
            "size_px": list(self.size_px), "size_mm": list(self.size_mm), "pixel_size_mm": self.pixel_size_mm,
            "seamless": self.seamless, "masked": self.masked, "has_gloss": self.has_gloss,
            "height_range_mm": list(self.height_range_mm),
            "displacement": list(self.displacement) if self.displacement is not None else None,
            "mean_colour": list(self.mean_colour), "alpha_mean": self.alpha_mean,
            "roughness_mean": self.roughness_mean, "preview_px": list(self.preview_px),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> MapFacts:
        def pair(key: str, kind: Callable[[Any], Any] = float) -> Any:
            first, second = data[key]
            return kind(first), kind(second)

        displacement = data.get("displacement")
        return cls(
            size_px=pair("size_px", int), size_mm=pair("size_mm"), pixel_size_mm=float(data["pixel_size_mm"]),
            seamless=bool(data["seamless"]), masked=bool(data["masked"]), has_gloss=bool(data["has_gloss"]),
            height_range_mm=pair("height_range_mm"),
            displacement=None if displacement is None else (float(displacement[0]), float(displacement[1]),
                                                            float(displacement[2])),
            mean_colour=(float(data["mean_colour"][0]), float(data["mean_colour"][1]), float(data["mean_colour"][2])),
            alpha_mean=float(data["alpha_mean"]), roughness_mean=float(data["roughness_mean"]),
            preview_px=pair("preview_px", int),
        )


@dataclass(frozen=True)
class MapSet:
    """One resolution of a material: its files by kind (:data:`KINDS`) and its :class:`MapFacts`."""

    facts: MapFacts
    files: Mapping[str, Part]

    def part(self, kind: str) -> Part:
        try:
            return self.files[kind]
        except KeyError:
            raise KeyError(f"the maps have no {kind!r} file (they have {', '.join(sorted(self.files))})") from None


@dataclass(frozen=True)
class ExportInfo:
    """What an export states besides its maps: the sample's name, metadata, identity, licence and repeat.

    ``repeat_mm`` is the fabric's repeat as the catalogue records it (also when the maps are the whole
    capture); ``created`` and ``modified`` date the export's document (and a zip's entries); ``resolution``
    names the level (``1k``, ``2k``, ``full``); ``shading`` is the sample's fitted specular, anisotropy and
    sheen (:meth:`selvedge.capture.material.ShadingFit.to_dict`), None when it has none (exports as before).
    """

    name: str
    metadata: Mapping[str, Any] = field(default_factory=dict)
    sample_id: str | None = None
    licence: Mapping[str, Any] | None = None
    repeat_mm: tuple[float, float] | None = None
    created: datetime | None = None
    modified: datetime | None = None
    resolution: str | None = None
    shading: Mapping[str, Any] | None = None

    @classmethod
    def of(cls, material: Material, *, created: datetime | None = None) -> ExportInfo:
        return cls(name=material.name, metadata=material.metadata, sample_id=material.sample_id,
                   licence=material.licence, repeat_mm=material.fabric_repeat, created=created, modified=created,
                   shading=material.shading)


def provenance(info: ExportInfo, facts: MapFacts, digests: Mapping[str, str]) -> dict[str, Any]:
    """The ``selvedge`` object every export carries: where it comes from, under what licence, what it holds.

    ``digests`` maps each image file of the export (its name there) to its SHA-256: an import finds the
    catalogue's sample by them (:func:`selvedge.interchange.imports.find_original`).
    """
    return {
        "generator": GENERATOR,
        "sample_id": info.sample_id,
        "resolution": info.resolution,
        "licence": dict(info.licence) if info.licence is not None else None,
        "repeat_mm": list(info.repeat_mm) if info.repeat_mm is not None else None,
        "seamless": facts.seamless,
        "maps_sha256": dict(digests),
    }


def licence_text(licence: Mapping[str, Any] | None) -> str | None:
    """One line naming a licence ("Creative Commons Attribution 4.0 (CC-BY-4.0), https://…"), or None."""
    if not licence:
        return None
    text = f"{licence.get('name') or licence.get('id')} ({licence.get('id')})"
    return f"{text}, {licence['url']}" if licence.get("url") else text


# ------------------------------------------------------------------------------------------- facts


def _mean_code(channel: np.ndarray, table: np.ndarray | None = None) -> float:
    """Mean of an 8-bit channel, through ``table`` (code → value) when given, from its histogram."""
    counts = np.bincount(channel.ravel(), minlength=256)[:256].astype(np.float64)
    values = np.arange(256, dtype=np.float64) / 255.0 if table is None else table.astype(np.float64)
    total = counts.sum()
    return float(counts @ values / total) if total else 0.0


def unit(value: float) -> float:
    return round(min(1.0, max(0.0, float(value))), 6)


def mean_colour(albedo: np.ndarray) -> tuple[float, float, float]:
    """The base colour's mean over the opaque pixels, averaged in linear light and given in sRGB."""
    mask = albedo[..., 3] > 0 if albedo.shape[2] == 4 and not bool(np.all(albedo[..., 3] > 0)) else None
    table = encoding.decode_lut(np.uint8, srgb=True)
    means = []
    for c in range(3):
        channel = albedo[..., c] if mask is None else albedo[..., c][mask]
        means.append(unit(float(encoding.linear_to_srgb(np.asarray(np.float32(_mean_code(channel, table)))))))
    return means[0], means[1], means[2]


def height_range(height: np.ndarray) -> tuple[float, float]:
    """(min, max) of the finite heights, (0, 0) when there are none (as :func:`encode_height` spans)."""
    finite = np.isfinite(height)
    values = height if finite.all() else height[finite]
    if values.size == 0:
        return 0.0, 0.0
    return float(values.min()), float(values.max())


def height_encoding(height: np.ndarray) -> tuple[float, float, float] | None:
    """How the height becomes U3M's 16-bit displacement map: (offset, factor, mean) in mm.

    The map's normalised value v = code / 65535 gives ``offset + v · factor`` = the height minus its
    ``mean``: factor is the height's range and the lowest point is at ``offset`` (negative).  None when the
    height is flat or all NaN: no displacement texture then.
    """
    finite = np.isfinite(height)
    values = height if finite.all() else height[finite]
    if values.size == 0:
        return None
    low, high = float(values.min()), float(values.max())
    if not high > low:
        return None
    mean = float(values.mean(dtype=np.float64))
    return low - mean, high - low, mean


def displacement_codes(height: np.ndarray, offset: float, factor: float, mean: float) -> np.ndarray:
    """The 16-bit codes of :func:`height_encoding` (NaN becomes the mean: no displacement there)."""
    scale = np.float32(65535.0 / factor)
    codes = (height - np.float32(mean + offset)) * scale
    np.nan_to_num(codes, copy=False, nan=-offset * float(scale))
    return np.clip(np.rint(codes), 0, 65535).astype(np.uint16)


def roughness(gloss: np.ndarray) -> np.ndarray:
    return roughness_from_gloss(gloss, gloss.shape, matte=MATTE_ROUGHNESS, gloss_effect=GLOSS_EFFECT)


def material_facts(material: Material, *, size_mm: tuple[float, float] | None = None,
                   seamless: bool | None = None) -> MapFacts:
    """The :class:`MapFacts` of a Material (``size_mm`` default: its repeat when set, else its maps' size)."""
    albedo = material.albedo
    masked = material.masked
    covered = size_mm or material.repeat_mm or material.size_mm
    preview = level_size(material.size_px, PREVIEW_SIZE)
    return MapFacts(
        size_px=material.size_px,
        size_mm=(float(covered[0]), float(covered[1])),
        pixel_size_mm=float(material.pixel_size_mm),
        seamless=material.repeat_mm is not None if seamless is None else seamless,
        masked=masked,
        has_gloss=material.gloss is not None,
        height_range_mm=height_range(material.height),
        displacement=height_encoding(material.height),
        mean_colour=mean_colour(albedo),
        alpha_mean=unit(_mean_code(albedo[..., 3])) if masked else 1.0,
        roughness_mean=unit(_mean_code(roughness(material.gloss))) if material.gloss is not None else MATTE_ROUGHNESS,
        preview_px=preview,
    )


# ------------------------------------------------------------------------------------------ encoders


def _rgb(channel: np.ndarray) -> np.ndarray:
    return np.repeat(channel[..., None], 3, axis=2)


def tiff_bytes(image: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    tifffile.imwrite(buffer, image, photometric="minisblack")
    return buffer.getvalue()


def _metal_rough(gloss: np.ndarray) -> np.ndarray:
    h, w = gloss.shape
    image = np.zeros((h, w, 3), np.uint8)  # R unused (no occlusion), B metalness 0
    image[..., 1] = roughness_from_gloss(gloss, (h, w))
    return image


def _height_png(material: Material) -> np.ndarray:
    return encoding.encode_height(material.height)[0]


def _displacement(material: Material) -> np.ndarray:
    encoded = height_encoding(material.height)
    assert encoded is not None, "no displacement file for a flat height"
    return _rgb(displacement_codes(material.height, *encoded))


def _gloss(material: Material) -> np.ndarray:
    assert material.gloss is not None, "no gloss file without a gloss map"
    return material.gloss


#: kind → how it is encoded from a Material.
ENCODERS: dict[str, Callable[[Material], bytes]] = {
    "albedo": lambda m: encode_png(np.ascontiguousarray(m.albedo[..., :3]), color_space="srgb"),
    "albedo-rgba": lambda m: encode_png(np.ascontiguousarray(m.albedo), color_space="srgb"),
    "alpha": lambda m: encode_png(np.ascontiguousarray(m.albedo[..., 3])),
    "alpha-rgb": lambda m: encode_png(_rgb(m.albedo[..., 3])),
    "normal": lambda m: encode_png(m.normal),
    "normal-directx": lambda m: encode_png(normal_directx(m.normal)),
    # 8-bit normals rounded: v8 = round(v16 · 255 / 65535)
    "normal8": lambda m: encode_png(((m.normal.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)),
    "height": lambda m: encode_png(_height_png(m)),
    "height-float": lambda m: tiff_bytes(m.height.astype(np.float32)),
    "displacement": lambda m: encode_png(_displacement(m)),
    "gloss": lambda m: encode_png(_gloss(m)),
    "roughness": lambda m: encode_png(_rgb(roughness(_gloss(m)))),
    "metal-rough": lambda m: encode_png(_metal_rough(_gloss(m))),
    "preview": lambda m: encode_png(relit_thumbnail(m.albedo, m.normal, size=PREVIEW_SIZE), color_space="srgb"),
}


def encode_kinds(material: Material, kinds: Iterable[str]) -> dict[str, bytes]:
    """The files of these kinds, encoded side by side (the encoders release the GIL)."""
    wanted = list(dict.fromkeys(kinds))
    unknown = [kind for kind in wanted if kind not in ENCODERS]
    if unknown:
        raise ValueError(f"unknown kind(s) {', '.join(unknown)}; use {', '.join(ENCODERS)}")
    if not wanted:
        return {}
    with ThreadPoolExecutor(max_workers=min(len(wanted), os.cpu_count() or 1)) as pool:
        futures = {kind: pool.submit(ENCODERS[kind], material) for kind in wanted}
        return {kind: future.result() for kind, future in futures.items()}


def mapset_from_material(material: Material, kinds: Iterable[str] | Callable[[MapFacts], Iterable[str]], *,
                         size_mm: tuple[float, float] | None = None) -> MapSet:
    """The MapSet of a Material with the files of ``kinds`` (or of ``kinds(facts)``) encoded now."""
    facts = material_facts(material, size_mm=size_mm)
    wanted = kinds(facts) if callable(kinds) else kinds
    return MapSet(facts, {kind: Part.of(data) for kind, data in encode_kinds(material, wanted).items()})
