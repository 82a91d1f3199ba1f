"""Image files: probe dimensions before decoding, decode keeping 16 bits, encode.

PNG and JPEG go through OpenCV (it keeps 16-bit PNGs, unlike Pillow); TIFF
through tifffile (it keeps float and 16-bit samples).  Arrays are always RGB
order here; OpenCV's BGR never leaks out of this module.

Writers can tag what they write ("srgb" or "linear", see
:mod:`selvedge.maps.colorspace`), and :func:`read_color_space` reads such tags
back from any PNG, JPEG or TIFF.
"""

from __future__ import annotations

import contextlib
import logging
import os
import struct
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import tifffile

from selvedge.errors import InputError
from selvedge.maps.colorspace import ColorSpaceTag, read_color_space, tag_jpeg, tag_png

__all__ = [
    "DEFAULT_MAX_PIXELS",
    "IMAGE_SUFFIXES",
    "PNG_SIGNATURE",
    "ColorSpaceTag",
    "ImageInfo",
    "encode_png",
    "full_scale",
    "probe_image",
    "read_color_space",
    "read_image",
    "read_tiff",
    "write_jpeg",
    "write_png",
    "write_tiff",
]

# OpenCV logs its own decoder failures to stderr; we report them ourselves, in one line.
cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
# So does tifffile, through the logging module (with no handler configured, Python
# prints such records on stderr): keep them from reaching stderr on their own.
logging.getLogger("tifffile").addHandler(logging.NullHandler())

#: Refuse images larger than this many pixels unless the caller says otherwise.
DEFAULT_MAX_PIXELS = 100_000_000

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
IMAGE_SUFFIXES = {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg", ".tif": "tiff", ".tiff": "tiff"}


@dataclass(frozen=True)
class ImageInfo:
    """What a file's header says, read without decoding the pixels."""

    width: int
    height: int
    channels: int
    bit_depth: int
    format: str

    @property
    def pixels(self) -> int:
        return self.width * self.height


_stderr_lock = threading.Lock()
_stderr_users = 0
_stderr_saved: int | None = None


@contextlib.contextmanager
def _native_stderr_silenced() -> Iterator[None]:
    """Keep C libraries (libpng, libjpeg) from printing to the process's stderr.

    libpng reports a damaged stream with its own fprintf before OpenCV returns
    None; we report the failure ourselves in one line.  The file descriptor is
    redirected once for all threads decoding at the same time.
    """
    global _stderr_users, _stderr_saved
    with _stderr_lock:
        if _stderr_users == 0:
            try:
                _stderr_saved = os.dup(2)
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, 2)
                os.close(devnull)
            except OSError:
                _stderr_saved = None
        _stderr_users += 1
    try:
        yield
    finally:
        with _stderr_lock:
            _stderr_users -= 1
            if _stderr_users == 0 and _stderr_saved is not None:
                os.dup2(_stderr_saved, 2)
                os.close(_stderr_saved)
                _stderr_saved = None


def _sniff_format(head: bytes) -> str | None:
    if head.startswith(PNG_SIGNATURE):
        return "png"
    if head.startswith(b"\xff\xd8"):
        return "jpeg"
    if head[:4] in (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+"):
        return "tiff"
    return None


def _probe_png(head: bytes, tail: bytes, path: Path) -> ImageInfo:
    if len(head) < 33 or head[12:16] != b"IHDR":
        raise InputError(f"{path}: not a valid PNG (no IHDR header); re-export the image")
    width, height, depth, colour = struct.unpack(">IIBB", head[16:26])
    channels = {0: 1, 2: 3, 3: 3, 4: 2, 6: 4}.get(colour)
    if channels is None:
        raise InputError(f"{path}: PNG colour type {colour} is not valid")
    if not tail.rstrip(b"\x00").endswith(b"IEND\xaeB`\x82"):
        raise InputError(f"{path}: PNG is truncated (no IEND chunk); copy the file again")
    return ImageInfo(width, height, channels, depth if colour != 3 else 8, "png")


def _probe_jpeg(data: bytes, tail: bytes, path: Path) -> ImageInfo:
    pos = 2
    sof = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}
    while pos + 4 <= len(data):
        if data[pos] != 0xFF:
            raise InputError(f"{path}: JPEG structure is damaged; re-export the image")
        marker = data[pos + 1]
        if marker == 0xFF:  # fill byte
            pos += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            pos += 2
            continue
        (length,) = struct.unpack(">H", data[pos + 2 : pos + 4])
        if marker in sof:
            if pos + 10 > len(data):
                break
            depth, height, width, channels = struct.unpack(">BHHB", data[pos + 4 : pos + 10])
            if not tail.rstrip(b"\x00").endswith(b"\xff\xd9"):
                raise InputError(f"{path}: JPEG is truncated (no end marker); copy the file again")
            return ImageInfo(width, height, channels, depth, "jpeg")
        pos += 2 + length
    raise InputError(f"{path}: JPEG has no frame header; re-export the image")


def _tiff_problem(exc: BaseException) -> str:
    """What a tifffile exception says about the file, in words (some carry only an index)."""
    text = " ".join(str(exc).split())
    if isinstance(exc, (IndexError, KeyError)) or not text or text.strip("()'\"0123456789 -") == "":
        return "its structure is damaged"
    if isinstance(exc, MemoryError):
        return "it declares more data than fits in memory"
    return text


def _unreadable_tiff(path: Path, exc: BaseException) -> InputError:
    return InputError(f"{path}: unreadable TIFF ({_tiff_problem(exc)}); re-export the image")


def _probe_tiff(path: Path) -> ImageInfo:
    try:
        with tifffile.TiffFile(path) as tif:
            page = tif.pages.first
            shape = page.shape
            dtype = np.dtype(page.dtype)
    except Exception as exc:  # tifffile raises several types for damaged files
        raise _unreadable_tiff(path, exc) from None
    if not shape or 0 in shape:
        raise InputError(f"{path}: unreadable TIFF (its first image has no pixels); re-export the image")
    if len(shape) == 2:
        height, width, channels = shape[0], shape[1], 1
    elif len(shape) == 3 and shape[-1] in (1, 2, 3, 4):
        height, width, channels = shape
    else:
        raise InputError(f"{path}: TIFF of shape {shape} is not a single grey or RGB image")
    return ImageInfo(width, height, channels, dtype.itemsize * 8, "tiff")


def probe_image(path: Path) -> ImageInfo:
    """Read an image's size and depth from its header, without decoding it.

    Also checks that PNG and JPEG files end where they should, so a truncated
    copy is caught before the decoder runs.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    try:
        with open(path, "rb") as handle:
            head = handle.read(64)
            kind = _sniff_format(head)
            if kind == "jpeg":
                # Frame headers may follow long metadata segments: scan from the start.
                head = head + handle.read(1 << 20)
            size = handle.seek(0, os.SEEK_END)
            # Trailing zero padding is tolerated; 4 KiB of it is plenty.
            handle.seek(max(0, size - 4096))
            tail = handle.read()
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    if kind is None:
        raise InputError(f"{path}: not a PNG, JPEG or TIFF image")
    if kind == "tiff":
        return _probe_tiff(path)
    return _probe_png(head, tail, path) if kind == "png" else _probe_jpeg(head, tail, path)


def read_image(
    path: Path, *, max_pixels: int | None = DEFAULT_MAX_PIXELS, keep_alpha: bool = False
) -> np.ndarray:
    """Decode an image file to an array in RGB order, keeping its sample type.

    Parameters
    ----------
    path : Path
        PNG, JPEG or TIFF; grey or RGB; 8 or 16 bit, or float TIFF.
    max_pixels : int, optional
        Refuse images with more pixels, checked from the header before decoding.
    keep_alpha : bool
        Keep an alpha channel (RGBA out) instead of dropping it.

    Returns
    -------
    image : ndarray, shape (H, W), (H, W, 3) or, with ``keep_alpha``, (H, W, 4)
        ``uint8``, ``uint16`` or ``float32``.
    """
    path = Path(path)
    info = probe_image(path)
    if max_pixels is not None and info.pixels > max_pixels:
        raise InputError(
            f"{path}: {info.width}x{info.height} has {info.pixels:,} pixels, over the limit of "
            f"{max_pixels:,}; downscale it or raise --max-pixels"
        )
    if info.format == "tiff":
        try:
            image = tifffile.imread(path)
        except Exception as exc:
            raise _unreadable_tiff(path, exc) from None
        if image.ndim == 3 and image.shape[-1] == 1:
            image = image[..., 0]
        if image.ndim == 3 and image.shape[-1] in (2, 4) and not keep_alpha:
            image = image[..., : image.shape[-1] - 1]
            if image.shape[-1] == 1:
                image = image[..., 0]
        if image.dtype.kind == "f":
            image = image.astype(np.float32, copy=False)
        elif image.dtype not in (np.uint8, np.uint16):
            raise InputError(f"{path}: TIFF samples of type {image.dtype} are not supported; use 8/16-bit or float")
        return np.ascontiguousarray(image)
    with _native_stderr_silenced():
        decoded = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if decoded is None:
        raise InputError(f"{path}: the image data is damaged and cannot be decoded")
    image = np.asarray(decoded)
    if image.ndim == 3:
        if image.shape[2] == 4:
            image = cv2.cvtColor(image, cv2.COLOR_BGRA2RGBA if keep_alpha else cv2.COLOR_BGRA2RGB)
        elif image.shape[2] == 3:
            image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
        elif image.shape[2] == 2:
            image = np.ascontiguousarray(image[..., 0])
    return image


def full_scale(dtype: np.dtype) -> float:
    """The code value that means 1.0 for an image sample type (1.0 for floats)."""
    dtype = np.dtype(dtype)
    if dtype == np.uint8:
        return 255.0
    if dtype == np.uint16:
        return 65535.0
    return 1.0


def write_png(
    path: Path, image: np.ndarray, *, compression: int | None = None, color_space: str | None = None
) -> None:
    """Encode an 8- or 16-bit grey, RGB or RGBA array (RGB order) as PNG.

    ``compression`` None keeps OpenCV's default setting.  ``color_space``
    "srgb" adds sRGB and gAMA 0.45455 chunks, "linear" a gAMA 1.0 chunk (see
    :func:`selvedge.maps.colorspace.tag_png`); None writes no colour chunk.
    """
    if image.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"PNG needs uint8 or uint16 samples, got {image.dtype}; convert first")
    if image.ndim == 3:
        code = {3: cv2.COLOR_RGB2BGR, 4: cv2.COLOR_RGBA2BGRA}.get(image.shape[2])
        if code is None:
            raise ValueError(f"PNG needs 1, 3 or 4 channels, got shape {image.shape}")
        image = cv2.cvtColor(image, code)
    params = [] if compression is None else [cv2.IMWRITE_PNG_COMPRESSION, int(compression)]
    ok, encoded = cv2.imencode(".png", image, params)
    if not ok:
        raise OSError(f"{path}: PNG encoding failed")
    Path(path).write_bytes(tag_png(encoded.tobytes(), color_space))


def encode_png(image: np.ndarray, *, color_space: str | None = None) -> bytes:
    """PNG bytes of an 8/16-bit grey or RGB(A) array in RGB order (for embedding).

    ``color_space`` tags the bytes as in :func:`write_png`.
    """
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR if image.shape[2] == 3 else cv2.COLOR_RGBA2BGRA)
    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise OSError("PNG encoding failed")
    return tag_png(encoded.tobytes(), color_space)


def write_jpeg(path: Path, image: np.ndarray, *, quality: int = 90, color_space: str | None = "srgb") -> None:
    """Encode an 8-bit grey or RGB array (RGB order) as a baseline JPEG.

    Parameters
    ----------
    path : Path
        Output file.
    image : ndarray, shape (H, W) or (H, W, 3), uint8
        Samples in RGB order.
    quality : int
        libjpeg quality, 0-100.
    color_space : {"srgb", "linear"} or None
        Declared in an APP1 EXIF segment: ColorSpace = sRGB, or ColorSpace =
        uncalibrated with Gamma = 1.0 for linear (see
        :func:`selvedge.maps.colorspace.exif_app1`); None writes no EXIF.
    """
    if image.dtype != np.uint8:
        raise ValueError(f"JPEG needs uint8 samples, got {image.dtype}; convert first")
    if image.ndim == 3 and image.shape[2] == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    elif image.ndim != 2:
        raise ValueError(f"JPEG needs 1 or 3 channels, got shape {image.shape}")
    ok, encoded = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise OSError(f"{path}: JPEG encoding failed")
    Path(path).write_bytes(tag_jpeg(encoded.tobytes(), color_space))


def write_tiff(path: Path, image: np.ndarray) -> None:
    """Write a float32 (or integer) array as an uncompressed TIFF."""
    tifffile.imwrite(path, np.ascontiguousarray(image), photometric="minisblack" if image.ndim == 2 else "rgb")


def read_tiff(path: Path) -> np.ndarray:
    """Read a TIFF written by :func:`write_tiff` (any TIFF tifffile understands)."""
    try:
        return tifffile.imread(Path(path))
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except Exception as exc:
        raise InputError(f"{path}: unreadable TIFF ({_tiff_problem(exc)})") from None
