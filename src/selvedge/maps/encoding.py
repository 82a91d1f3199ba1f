"""Pure codecs between physical maps and stored sample values.

Conventions (shared by every part of Selvedge):

* normals: unit vectors in the capture frame (x right, y up, z toward the
  camera), stored as v = (n + 1) / 2 (OpenGL "+Y" normal maps);
* albedo: linear reflectance, stored sRGB-encoded;
* height: float pixel units, stored 16-bit with its range recorded.
"""

from __future__ import annotations

import numpy as np


def srgb_to_linear(values: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 sRGB decoding of values in [0, 1] to linear light (float32)."""
    v = np.asarray(values, dtype=np.float32)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4).astype(np.float32)


def linear_to_srgb(values: np.ndarray) -> np.ndarray:
    """sRGB encoding of linear values; the input is clipped to [0, 1] first."""
    v = np.clip(np.asarray(values, dtype=np.float32), 0.0, 1.0)
    return np.where(v <= 0.0031308, v * 12.92, 1.055 * np.power(v, 1 / 2.4) - 0.055).astype(np.float32)


def decode_lut(dtype: type[np.generic] | np.dtype, *, srgb: bool = False) -> np.ndarray | None:
    """Table mapping every integer code of ``dtype`` to linear float32.

    Indexing the table is far faster than evaluating the sRGB curve per
    sample.  Returns None for float types (values are used as they are).
    """
    dtype = np.dtype(dtype)
    if dtype.kind == "f":
        return None
    top = float(np.iinfo(dtype).max)
    codes = np.arange(top + 1, dtype=np.float32) / top
    return srgb_to_linear(codes) if srgb else codes


def quantize(values: np.ndarray, dtype: type[np.unsignedinteger] | np.dtype) -> np.ndarray:
    """Round values in [0, 1] to the integer type ``dtype`` (clipping first; NaN becomes 0)."""
    top = np.float32(np.iinfo(dtype).max)
    scaled = np.multiply(values, top, dtype=np.float32)
    np.fmax(scaled, 0.0, out=scaled)  # fmax also maps NaN to 0
    np.fmin(scaled, top, out=scaled)
    scaled += np.float32(0.5)  # round half up: the values are non-negative
    return scaled.astype(dtype)


#: Linear value -> 8-bit sRGB code, indexed by the linear value in 1/65535 steps.
#: 16-bit linear steps resolve every 8-bit sRGB code (the darkest step is 20 of them).
_SRGB8_FROM_LINEAR16 = None


def linear_to_srgb8(values: np.ndarray) -> np.ndarray:
    """Linear values (clipped to [0, 1]) to 8-bit sRGB codes, through a table."""
    global _SRGB8_FROM_LINEAR16
    if _SRGB8_FROM_LINEAR16 is None:
        codes = np.arange(65536, dtype=np.float32) / 65535.0
        _SRGB8_FROM_LINEAR16 = quantize(linear_to_srgb(codes), np.dtype(np.uint8))
    return _SRGB8_FROM_LINEAR16[quantize(values, np.dtype(np.uint16))]


def encode_normals(normals: np.ndarray, *, mask: np.ndarray | None = None, dtype=np.uint16) -> np.ndarray:
    """Normals (H, W, 3) to an OpenGL normal-map image v = (n + 1) / 2.

    Pixels outside ``mask`` are 0, as the output contract says.
    """
    if normals.ndim != 3 or normals.shape[2] != 3:
        raise ValueError(f"normals must have shape (H, W, 3), got {normals.shape}")
    image = quantize((normals + 1.0) * 0.5, dtype)
    if mask is not None:
        image[~mask] = 0
    return image


def decode_normals(image: np.ndarray) -> np.ndarray:
    """An OpenGL normal-map image (H, W, 3), 8/16 bit or float, to unit normals.

    Zero pixels (outside a mask) decode to NaN.
    """
    if image.ndim != 3 or image.shape[2] < 3:
        raise ValueError(f"a normal map must be RGB with shape (H, W, 3), got {image.shape}")
    image = image[..., :3]
    values: np.ndarray
    if image.dtype.kind == "f":
        values = image.astype(np.float32)
    else:
        values = image.astype(np.float32) / np.iinfo(image.dtype).max
    normals = values * 2.0 - 1.0
    length = np.linalg.norm(normals, axis=2, keepdims=True)
    empty = (~np.any(image, axis=2))[..., None] | (length < 1e-6)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(empty, np.nan, normals / length)
    return unit.astype(np.float32)


def encode_height(height: np.ndarray, *, mask: np.ndarray | None = None) -> tuple[np.ndarray, tuple[float, float]]:
    """Height (H, W) in pixel units to 16-bit codes 1..65535 over [min, max].

    Returns the image and the (min, max) it spans; code 0 is kept for
    "outside the mask".  A flat height maps to mid-grey.
    """
    valid = np.isfinite(height) if mask is None else (mask & np.isfinite(height))
    if not np.any(valid):
        return np.zeros(height.shape, np.uint16), (0.0, 0.0)
    low = float(np.min(height[valid]))
    high = float(np.max(height[valid]))
    span = high - low
    if span <= 0:
        image = np.full(height.shape, 32768, np.uint16)
    else:
        scaled = 1.0 + (np.nan_to_num(height, nan=low) - low) * (65534.0 / span)
        image = np.rint(np.clip(scaled, 1.0, 65535.0)).astype(np.uint16)
    image[~valid] = 0
    return image, (low, high)


def decode_height(image: np.ndarray, value_range: tuple[float, float]) -> np.ndarray:
    """Inverse of :func:`encode_height`: codes to pixel units, 0 to NaN."""
    low, high = value_range
    height = low + (image.astype(np.float32) - 1.0) * ((high - low) / 65534.0)
    height[image == 0] = np.nan
    return height


def within_mask(valid: np.ndarray, mask: np.ndarray | None, *, what: str = "height") -> np.ndarray:
    """``valid`` (H, W) bool restricted to ``mask`` (H, W), when one is given.

    Raises ValueError when the mask's shape is not ``valid``'s (``what`` names the map in the message).
    """
    if mask is None:
        return valid
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != valid.shape:
        raise ValueError(f"mask has shape {mask.shape} but {what} has {valid.shape}; give a mask of the same size")
    return valid & mask
