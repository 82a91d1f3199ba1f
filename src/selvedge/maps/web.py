"""Web derivatives of the maps: 8-bit RGBA textures, resized levels, thumbnails, photo copies.

Pure functions over arrays (RGB order); encoding to bytes is in :mod:`selvedge.maps.io`.
"""

from __future__ import annotations

import cv2
import numpy as np

from selvedge.maps import encoding

#: Longest sides of the progressive levels, smallest first.
LEVEL_SIZES = (256, 512, 1024, 2048)
THUMBNAIL_SIZE = 320
PHOTO_WEB_SIZE = 1600
#: The thumbnail's light: from the top left (tilt 135°, slant 50°), like a reading lamp.
THUMBNAIL_LIGHT = np.array(
    [np.cos(np.radians(135)) * np.sin(np.radians(50)), np.sin(np.radians(135)) * np.sin(np.radians(50)),
     np.cos(np.radians(50))], dtype=np.float32
)


def web_normal(normal16: np.ndarray, gloss8: np.ndarray | None) -> np.ndarray:
    """8-bit RGBA normal map for the viewer: RGB = (n + 1) / 2, A = gloss (255 if none).

    Parameters
    ----------
    normal16 : ndarray, shape (H, W, 3), uint16
    gloss8 : ndarray, shape (H, W), uint8, optional
    """
    if normal16.ndim != 3 or normal16.shape[2] != 3:
        raise ValueError(f"normal map must have shape (H, W, 3), got {normal16.shape}")
    rgb = ((normal16.astype(np.uint32) + 128) // 257).astype(np.uint8)
    alpha = np.full(normal16.shape[:2], 255, np.uint8) if gloss8 is None else gloss8
    return np.dstack([rgb, alpha])


def web_albedo(albedo8: np.ndarray) -> np.ndarray:
    """8-bit RGBA albedo: the mask (if any) as alpha, else opaque."""
    if albedo8.ndim == 3 and albedo8.shape[2] == 4:
        return albedo8
    return np.dstack([albedo8, np.full(albedo8.shape[:2], 255, np.uint8)])


def resize_longest(image: np.ndarray, longest: int) -> np.ndarray:
    """Area-averaged downscale so the longest side is ``longest`` (never upscales)."""
    h, w = image.shape[:2]
    factor = longest / max(h, w)
    if factor >= 1:
        return image
    size = (max(1, round(w * factor)), max(1, round(h * factor)))
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA)


def resize_normals(normal_rgba: np.ndarray, longest: int) -> np.ndarray:
    """Downscale an 8-bit RGBA normal map, renormalising the averaged normals."""
    small = resize_longest(normal_rgba, longest)
    if small is normal_rgba:
        return small
    n = small[..., :3].astype(np.float32) / 127.5 - 1.0
    n /= np.maximum(np.linalg.norm(n, axis=2, keepdims=True), 1e-6)
    rgb = encoding.quantize((n + 1.0) * 0.5, np.dtype(np.uint8))
    return np.dstack([rgb, small[..., 3]]) if small.shape[2] == 4 else rgb


def levels(image: np.ndarray, *, normals: bool = False, sizes=LEVEL_SIZES) -> dict[int, np.ndarray]:
    """Progressive levels: the image at each size in ``sizes`` smaller than itself."""
    longest = max(image.shape[:2])
    resize = resize_normals if normals else resize_longest
    return {size: resize(image, size) for size in sizes if size < longest}


def relit_thumbnail(albedo8: np.ndarray, normal16: np.ndarray, *, size: int = THUMBNAIL_SIZE) -> np.ndarray:
    """A small RGB preview lit from the top left, so relief shows in a grid of thumbnails.

    Shading ``0.3 + 0.7 max(0, n·l)``, divided by its value on a flat
    surface so flat areas keep their colour, multiplies the linear albedo;
    pixels outside the mask (alpha 0) are white.
    """
    small_albedo = resize_longest(albedo8, size)
    h, w = small_albedo.shape[:2]
    normals = encoding.decode_normals(cv2.resize(normal16, (w, h), interpolation=cv2.INTER_AREA))
    shade = 0.3 + 0.7 * np.clip(np.nan_to_num(normals) @ THUMBNAIL_LIGHT, 0.0, 1.0)
    shade /= 0.3 + 0.7 * THUMBNAIL_LIGHT[2]
    linear = encoding.srgb_to_linear(small_albedo[..., :3] / 255.0) * shade[..., None]
    rgb = encoding.linear_to_srgb8(linear)
    if small_albedo.shape[2] == 4:
        rgb[small_albedo[..., 3] == 0] = 255
    return rgb


def photo_for_web(image: np.ndarray, *, srgb: bool, size: int = PHOTO_WEB_SIZE) -> np.ndarray:
    """An 8-bit sRGB display copy of a capture photograph.

    Linear photographs are scaled so their 99.5th percentile is white, then
    sRGB-encoded; sRGB ones are only reduced to 8 bits.  Grey becomes RGB.
    """
    small = resize_longest(image, size)
    if small.ndim == 2:
        small = np.dstack([small] * 3)
    top = 255.0 if small.dtype == np.uint8 else 65535.0 if small.dtype == np.uint16 else 1.0
    values = small.astype(np.float32) / top
    if srgb:
        return encoding.quantize(values, np.dtype(np.uint8))
    white = float(np.percentile(values, 99.5)) or 1.0
    return encoding.linear_to_srgb8(values / white)
