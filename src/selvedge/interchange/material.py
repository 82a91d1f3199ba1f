"""A sample's material as arrays and metadata: what every export writes and every import reads."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, cast

import cv2
import numpy as np

from selvedge.errors import InputError
from selvedge.maps import encoding


@dataclass
class Material:
    """One textile's maps at one resolution, with their physical scale and the sample's metadata.

    Attributes
    ----------
    albedo : ndarray, (H, W, 3) or (H, W, 4) uint8
        Base colour (reflectance), sRGB-encoded; the optional 4th channel is transparency (255 opaque).
    normal : ndarray, (H, W, 3) uint16
        Tangent-space normals, v = (n + 1) / 2 · 65535, OpenGL convention (x right, y up, z out).
    height : ndarray, (H, W) float32
        Height in millimetres (NaN outside a mask), any offset.
    gloss : ndarray, (H, W) uint8 or None
        Specular strength, 0 (matte) … 255.
    pixel_size_mm : float
        Size of one pixel, mm (square pixels).
    repeat_mm : (float, float) or None
        The maps are one seamless repeat of this size (x, y) in mm; None when they are the whole capture.
    metadata : dict
        The sample's public fields (name, article_number, description, construction, structure, fibres
        [{fibre, percent}], weight_gsm, width_cm, colour_names, supplier, tags, extra), U3M vocabulary.
    sample_id : str or None
        The catalogue id, when it comes from one (for an import: the id its file says it was exported from).
    fabric_repeat_mm : (float, float) or None
        The fabric's repeat as the catalogue records it, also when the maps are the whole capture (then
        ``repeat_mm`` is None); None: the same as ``repeat_mm``.
    licence : dict or None
        The sample's licence (``{"id", "name", "url", "inherited"}``), written into every export.
    shading : mapping or None
        The sample's shading beyond Lambert (specular, anisotropy, sheen) as
        :meth:`selvedge.capture.material.ShadingFit.to_dict` gives it; None: not fitted.
    file_digests : dict
        For a Material read from a file: the SHA-256 of each image file it was read from (name → digest), by
        which an import recognises a file exported from the catalogue.
    """

    albedo: np.ndarray
    normal: np.ndarray
    height: np.ndarray
    gloss: np.ndarray | None
    pixel_size_mm: float
    repeat_mm: tuple[float, float] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    sample_id: str | None = None
    fabric_repeat_mm: tuple[float, float] | None = None
    licence: Mapping[str, Any] | None = None
    file_digests: dict[str, str] = field(default_factory=dict)
    shading: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        check_material(self)

    @property
    def size_px(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.normal.shape[1], self.normal.shape[0]

    @property
    def size_mm(self) -> tuple[float, float]:
        """(width, height) of the maps in mm."""
        width, height = self.size_px
        return width * self.pixel_size_mm, height * self.pixel_size_mm

    @property
    def name(self) -> str:
        return str(self.metadata.get("name") or "Selvedge sample")

    @property
    def fabric_repeat(self) -> tuple[float, float] | None:
        """The fabric's repeat (x, y) mm, whether or not the maps are one seamless repeat."""
        return self.fabric_repeat_mm or self.repeat_mm

    @property
    def masked(self) -> bool:
        """Whether the albedo has transparency (an alpha channel that is not opaque everywhere)."""
        return self.albedo.shape[2] == 4 and bool((self.albedo[..., 3] < 255).any())


def check_material(material: Material) -> None:
    """Raise InputError naming the map and the fix when shapes, types or sizes disagree."""
    normal = material.normal
    if normal.ndim != 3 or normal.shape[2] != 3 or normal.dtype != np.uint16:
        raise InputError(f"normal map must be (H, W, 3) uint16, got {normal.shape} {normal.dtype}")
    h, w = normal.shape[:2]
    albedo = material.albedo
    if albedo.ndim != 3 or albedo.shape[2] not in (3, 4) or albedo.dtype != np.uint8:
        raise InputError(f"albedo map must be (H, W, 3|4) uint8, got {albedo.shape} {albedo.dtype}")
    maps = {"albedo": albedo.shape[:2], "height": material.height.shape[:2]}
    if material.gloss is not None:
        maps["gloss"] = material.gloss.shape[:2]
    for name, shape in maps.items():
        if shape != (h, w):
            raise InputError(f"the {name} map is {shape[1]} x {shape[0]} px but the normal map is {w} x {h} px; "
                             "all maps must have one size")
    if material.height.ndim != 2:
        raise InputError(f"height map must be (H, W), got {material.height.shape}")
    if material.gloss is not None and (material.gloss.ndim != 2 or material.gloss.dtype != np.uint8):
        raise InputError(f"gloss map must be (H, W) uint8, got {material.gloss.shape} {material.gloss.dtype}")
    if not (np.isfinite(material.pixel_size_mm) and material.pixel_size_mm > 0):
        raise InputError(f"pixel size must be a positive number of mm, got {material.pixel_size_mm!r}")
    for repeat_mm in (material.repeat_mm, material.fabric_repeat_mm):
        if repeat_mm is not None and not all(np.isfinite(v) and v > 0 for v in repeat_mm):
            raise InputError(f"repeat size must be two positive numbers of mm, got {repeat_mm!r}")


def roughness_from_gloss(gloss: np.ndarray | None, shape: tuple[int, int], *, matte: float = 0.85,
                         gloss_effect: float = 0.55) -> np.ndarray:
    """(H, W) uint8 roughness for PBR tools: ``matte · (1 − gloss_effect · gloss)``, gloss in [0, 1].

    The same mapping as the viewer's cloth shading, so a sample looks alike there and in other tools.
    """
    if gloss is None:
        return np.full(shape, round(matte * 255), np.uint8)
    g = gloss.astype(np.float32) / 255.0
    return np.rint(255.0 * matte * (1.0 - gloss_effect * g)).astype(np.uint8)


def normal_directx(normal: np.ndarray) -> np.ndarray:
    """The DirectX (−Y, 'Y down') variant of an OpenGL normal map: green inverted."""
    flipped = normal.copy()
    flipped[..., 1] = np.iinfo(normal.dtype).max - flipped[..., 1]
    return flipped


def _area(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Area-averaged resize to ``size`` = (width, height); float32 in, float32 out (any channel count)."""
    if image.ndim == 3 and image.shape[2] > 4:  # pragma: no cover - maps have at most 4 channels
        raise ValueError(f"cannot resize {image.shape[2]} channels")
    out = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    return out.reshape(size[1], size[0], *image.shape[2:])


def level_size(size_px: tuple[int, int], longest: int) -> tuple[int, int]:
    """(width, height) of maps of ``size_px`` scaled so their longer side is ``longest`` (never larger)."""
    width, height = size_px
    factor = longest / max(width, height)
    if factor >= 1:
        return width, height
    return max(1, round(width * factor)), max(1, round(height * factor))


def resize_material(material: Material, longest: int) -> Material:
    """``material`` scaled down so its longer side is ``longest`` px (itself when it is not larger).

    Every map is averaged over each new pixel's area as the quantity it stores, not as its codes: the
    albedo in linear light (weighted by coverage where it has transparency, the alpha averaged as
    coverage), normals as vectors then renormalised to unit length (averaging encoded colours would give
    short, wrong normals), height in mm (NaN outside a mask left out), gloss as its value.  The physical
    size stays: the pixels get larger.
    """
    width, height = material.size_px
    size = level_size((width, height), longest)
    if size == (width, height):
        return material
    albedo = material.albedo
    table = encoding.decode_lut(np.uint8, srgb=True)
    assert table is not None, "uint8 has a decoding table"
    linear = table[albedo[..., :3]]
    if albedo.shape[2] == 4:
        coverage = albedo[..., 3].astype(np.float32) / np.float32(255.0)
        weight = (albedo[..., 3] > 0).astype(np.float32)
        summed = _area(linear * weight[..., None], size)
        total = _area(weight, size)
        with np.errstate(invalid="ignore", divide="ignore"):
            colour = np.where(total[..., None] > 0, summed / np.maximum(total, 1e-12)[..., None], 0.0)
        alpha = encoding.quantize(_area(coverage, size), np.uint8)
        small_albedo = np.dstack([encoding.linear_to_srgb8(colour), alpha])
    else:
        small_albedo = encoding.linear_to_srgb8(_area(linear, size))

    vectors = encoding.decode_normals(material.normal)  # NaN outside a mask
    valid = np.isfinite(vectors[..., 0])
    summed_normals = _area(np.where(valid[..., None], vectors, 0.0).astype(np.float32), size)
    length = np.linalg.norm(summed_normals, axis=2, keepdims=True)
    inside = (_area(valid.astype(np.float32), size) >= 0.5) & (length[..., 0] > 1e-6)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(inside[..., None], summed_normals / np.maximum(length, 1e-12), 0.0).astype(np.float32)
    small_normal = encoding.encode_normals(unit, mask=inside)

    heights = material.height.astype(np.float32)
    finite = np.isfinite(heights)
    if finite.all():
        small_height = _area(heights, size)
    else:
        weight = finite.astype(np.float32)
        total = _area(weight, size)
        summed_height = _area(np.where(finite, heights, 0.0).astype(np.float32), size)
        with np.errstate(invalid="ignore", divide="ignore"):
            small_height = np.where(total >= 0.5, summed_height / np.maximum(total, 1e-12), np.nan)
    gloss = material.gloss
    small_gloss = None
    if gloss is not None:
        small_gloss = np.clip(np.rint(_area(gloss.astype(np.float32), size)), 0, 255).astype(np.uint8)

    width_mm = material.size_mm[0]
    return replace(material, albedo=np.ascontiguousarray(small_albedo), normal=small_normal,
                   height=small_height.astype(np.float32), gloss=small_gloss,
                   pixel_size_mm=width_mm / size[0], file_digests={})


def repeat_of(facts: Mapping[str, Any] | None):
    """The repeat an ingest found, from what it recorded (``sample.capture["repeat"]``), or None."""
    from selvedge.maps import repeat

    if facts is None:
        return None
    try:
        # The ingest records pairs.
        period = cast("tuple[float, float]", tuple(float(v) for v in facts["period_px"]))
        confidence = float(facts["confidence"])
    except (KeyError, TypeError, ValueError):
        return None
    period_mm = facts.get("period_mm")
    return repeat.Repeat(period_px=period, confidence=confidence,
                         period_mm=cast("tuple[float, float]", tuple(float(v) for v in period_mm)) if period_mm else None)


def repeat_tile_material(material: Material, facts: Mapping[str, Any] | None, *, min_size_px: int) -> Material | None:
    """The seamless repeat tile of ``material`` (the whole capture) as the ingest cut it, or None.

    ``facts`` is the repeat the ingest recorded; the tile is cut from the full-resolution 16-bit maps by
    :func:`selvedge.maps.repeat.repeat_tile` exactly as at ingest (whole repeats, the seam cross-faded).
    None when there is no reliable repeat (or the maps have a mask, which the ingest does not tile).
    """
    from selvedge.maps import repeat

    if material.masked:
        return None
    found = repeat_of(facts)
    if found is None:
        found = repeat.find_repeat(np.nan_to_num(material.height / np.float32(material.pixel_size_mm)),
                                   pixel_size_mm=material.pixel_size_mm)
    if found.confidence < repeat.RELIABLE_CONFIDENCE:
        return None
    maps = {"albedo": material.albedo, "normal": encoding.decode_normals(material.normal), "height": material.height}
    if material.gloss is not None:
        maps["gloss"] = material.gloss
    tiles = repeat.repeat_tile(maps, found, min_size_px=min_size_px)
    tile_h, tile_w = tiles["albedo"].shape[:2]
    size = (tile_w * material.pixel_size_mm, tile_h * material.pixel_size_mm)
    return replace(material, albedo=np.ascontiguousarray(tiles["albedo"]),
                   normal=encoding.encode_normals(tiles["normal"]), height=tiles["height"].astype(np.float32),
                   gloss=tiles.get("gloss"), repeat_mm=size, fabric_repeat_mm=material.fabric_repeat or size,
                   file_digests={})
