"""Which colour encoding an image file declares, read from its headers only.

Photometric stereo needs sample values proportional to light, so the capture
pipeline must know whether a file is sRGB-encoded or linear.  Files say so in
different places depending on the container:

* PNG: the ``cICP``, ``iCCP``, ``sRGB`` and ``gAMA`` chunks before the first
  ``IDAT``, taken in that order of precedence (PNG Specification, Third
  Edition, 11.3.2 "Colour space information" and 4.3 on precedence);
* JPEG: an ICC profile carried in ``APP2 ICC_PROFILE`` segments (ICC.1:2010
  annex B.4), else the EXIF ``ColorSpace`` tag 0xA001, ``Gamma`` tag 0xA500
  and the Interoperability index "R98"/"R03" in ``APP1`` (EXIF 2.32, 4.6.5
  and DCF 2.0);
* TIFF: the ``InterColorProfile`` tag 34675 (ICC.1:2010 annex B.3), else the
  same EXIF tags.

An ICC profile (ICC.1:2001-04 for version 2, ICC.1:2010 for version 4) is
judged by its tone curves (``rTRC``/``gTRC``/``bTRC``, or ``kTRC`` for grey)
and colorants, and only by its description when it has no curves.

Reads are bounded: chunk payloads are read only for the few chunk types
that matter, compressed profiles are inflated up to :data:`MAX_ICC_BYTES`,
and EXIF pointers are followed along a fixed path (IFD0 -> Exif IFD ->
Interoperability IFD), never along next-IFD chains, so a file whose offsets
point at themselves cannot make the reader loop.  Damaged metadata is
reported as untagged; only a file that cannot be opened, or is not a PNG,
JPEG or TIFF at all, raises :class:`~selvedge.errors.InputError`.

The writers' half (:func:`tag_png`, :func:`tag_jpeg`) inserts the same tags
into encoded bytes, so files Selvedge writes describe themselves.
"""

from __future__ import annotations

import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
import tifffile

from selvedge.errors import InputError
from selvedge.maps.encoding import srgb_to_linear

SRGB = "srgb"
LINEAR = "linear"

#: Largest ICC profile read (inflated from iCCP, reassembled from JPEG APP2
#: segments, or a TIFF tag).  Display profiles are a few KiB, LUT-based print
#: profiles a few MiB; 16 MiB also covers the JPEG maximum of 255 segments.
MAX_ICC_BYTES = 16 << 20

#: PNG chunks or JPEG segments visited before giving up; real files have tens.
MAX_SEGMENTS = 10_000

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_UNTAGGED_SOURCE = "no colour-space tag"


@dataclass(frozen=True)
class ColorSpaceTag:
    """How an image file says its samples encode light.

    Attributes
    ----------
    space : {"srgb", "linear"} or None
        None when the file says nothing readable, or declares an encoding
        that is neither (Adobe RGB, Display P3, ProPhoto, "uncalibrated").
    source : str
        What the answer rests on, for messages: ``"PNG sRGB chunk"``,
        ``"ICC profile 'sRGB IEC61966-2.1'"``, ``"EXIF ColorSpace = sRGB"``,
        ``"no colour-space tag"``, ...
    profile_name : str or None
        The ICC profile's description, when a profile was read.
    declared : bool
        False when the file carries no usable colour information (untagged,
        or its metadata is damaged): the caller should treat it as untagged.
        True with ``space`` None means the file declares something else,
        which is worth a "convert to sRGB or linear" message.
    """

    space: str | None
    source: str
    profile_name: str | None = None
    declared: bool = True


def _untagged(detail: str | None = None) -> ColorSpaceTag:
    source = _UNTAGGED_SOURCE if detail is None else f"{_UNTAGGED_SOURCE} ({detail})"
    return ColorSpaceTag(None, source, declared=False)


# --------------------------------------------------------------------------- ICC profiles

# Curves are compared on this grid of encoded values; the tolerance is below
# half the largest gap between the sRGB curve and a pure 2.2 power (0.0086),
# so the two are told apart, and above 16-bit table quantisation.
_GRID = np.linspace(0.0, 1.0, 257)
_SRGB_DECODE = srgb_to_linear(_GRID).astype(np.float64)
_CURVE_TOLERANCE = 0.004

# sRGB colorants as stored in ICC profiles: chromatically adapted to the D50
# PCS (Bradford, as in the "sRGB IEC61966-2.1" profile), and the unadapted D65
# values a few old profiles store instead.
_SRGB_COLORANTS = (
    np.array([[0.4361, 0.2225, 0.0139], [0.3851, 0.7169, 0.0971], [0.1431, 0.0606, 0.7141]]),
    np.array([[0.4124, 0.2126, 0.0193], [0.3576, 0.7152, 0.1192], [0.1805, 0.0722, 0.9505]]),
)
_COLORANT_TOLERANCE = 0.01

# Parameters of each 'para' function type (ICC.1:2010 table 65).
_PARA_PARAMETERS = {0: 1, 1: 3, 2: 4, 3: 5, 4: 7}


def _clean_text(raw: str) -> str | None:
    text = "".join(ch for ch in raw if ch.isprintable()).strip()
    return text[:100] or None


def _icc_description(data: bytes) -> str | None:
    """Text of a 'desc' tag: v2 textDescriptionType, v4 mluc, or plain 'text'."""
    kind = data[:4]
    if kind == b"desc" and len(data) >= 12:
        (count,) = struct.unpack_from(">I", data, 8)
        return _clean_text(data[12 : 12 + count].split(b"\0", 1)[0].decode("latin-1"))
    if kind == b"text":
        return _clean_text(data[8:].split(b"\0", 1)[0].decode("latin-1"))
    if kind == b"mluc" and len(data) >= 16:
        records, size = struct.unpack_from(">II", data, 8)
        if records == 0 or size < 12:
            return None
        chosen = 16
        # Prefer English; otherwise the first record.  Bounded by the tag's size.
        for i in range(min(records, (len(data) - 16) // size)):
            if data[16 + i * size : 18 + i * size] == b"en":
                chosen = 16 + i * size
                break
        if chosen + 12 > len(data):
            return None
        length, offset = struct.unpack_from(">II", data, chosen + 4)
        return _clean_text(data[offset : offset + length].decode("utf-16-be", errors="replace"))
    return None


def _icc_curve(data: bytes) -> np.ndarray | None:
    """A TRC tag sampled on :data:`_GRID`: encoded value -> linear (PCS) value."""
    kind = data[:4]
    if kind == b"curv" and len(data) >= 12:
        (count,) = struct.unpack_from(">I", data, 8)
        if count == 0:  # identity
            return _GRID.copy()
        if 12 + 2 * count > len(data):
            return None
        if count == 1:  # a pure power, u8Fixed8Number
            return _GRID ** (struct.unpack_from(">H", data, 12)[0] / 256.0)
        table = np.frombuffer(data, ">u2", count, 12).astype(np.float64) / 65535.0
        return np.interp(_GRID, np.linspace(0.0, 1.0, count), table)
    if kind == b"para" and len(data) >= 12:
        (function,) = struct.unpack_from(">H", data, 8)
        n = _PARA_PARAMETERS.get(function)
        if n is None or 12 + 4 * n > len(data):
            return None
        params = list(np.frombuffer(data, ">i4", n, 12) / 65536.0) + [0.0] * (7 - n)
        g, a, b, c, d, e, f = params
        x = _GRID
        with np.errstate(all="ignore"):
            if function == 0:
                y = x**g
            elif function in (1, 2):
                base = a * x + b
                y = np.where(base >= 0, np.maximum(base, 0.0) ** g, 0.0) + (c if function == 2 else 0.0)
            else:
                y = np.where(x >= d, np.maximum(a * x + b, 0.0) ** g + e, c * x + f)
        return y if np.all(np.isfinite(y)) else None
    return None


def _curve_kind(y: np.ndarray) -> str:
    """'linear', 'sRGB', 'gamma G' (G rounded) or 'unrecognised'."""
    x = _GRID
    if np.max(np.abs(y - x)) < _CURVE_TOLERANCE:
        return "gamma 1.0"
    if np.max(np.abs(y - _SRGB_DECODE)) < _CURVE_TOLERANCE:
        return "sRGB"
    mid = (x > 0.05) & (x < 0.95) & (y > 1e-9) & (y < 1.0)
    if np.count_nonzero(mid) > 10:
        gamma = float(np.median(np.log(y[mid]) / np.log(x[mid])))
        if 0.2 < gamma < 5.0 and np.max(np.abs(y - x**gamma)) < _CURVE_TOLERANCE:
            return "gamma 1.0" if abs(gamma - 1.0) < 0.02 else f"gamma {gamma:.1f}"
    return "unrecognised"


def _srgb_like(kind: str) -> bool:
    # sRGB, or a pure power near 2.2: the sRGB curve is the closest decode
    # Selvedge offers (it differs from x**2.2 by under 0.009 of full scale).
    if kind == "sRGB":
        return True
    return kind.startswith("gamma ") and 2.1 <= float(kind[6:]) <= 2.3


def classify_icc_profile(profile: bytes) -> ColorSpaceTag | None:
    """Judge an ICC profile as sRGB, linear or neither.

    Parameters
    ----------
    profile : bytes
        The whole profile (ICC.1:2001-04 or ICC.1:2010 layout: 128-byte
        header, tag count, 12-byte tag entries, tag data).

    Returns
    -------
    tag : ColorSpaceTag or None
        None when the bytes are not a readable profile.

    Notes
    -----
    The tone curves decide: all identity -> "linear" (whatever the
    primaries: linear light is what photometric stereo needs; the primaries
    only tint the albedo); all sRGB or a ~2.2 power with sRGB colorants (or
    colorants missing, or "sRGB" in the name) -> "srgb"; anything else ->
    None, e.g. Adobe RGB (2.2 power, wider primaries), Display P3 (sRGB curve,
    P3 primaries), ProPhoto (1.8 power).  Profiles without curves (LUT-based)
    are judged by name only.
    """
    try:
        return _classify_icc(profile)
    except (struct.error, ValueError, IndexError, OverflowError):
        return None


def _classify_icc(profile: bytes) -> ColorSpaceTag | None:
    if len(profile) < 132 or profile[36:40] != b"acsp":
        return None
    (size,) = struct.unpack_from(">I", profile, 0)
    if size < 132 or size > len(profile):
        return None
    profile = profile[:size]
    data_space = profile[16:20]
    (count,) = struct.unpack_from(">I", profile, 128)
    if count > (size - 132) // 12:
        return None
    tags: dict[bytes, bytes] = {}
    for i in range(count):
        signature, offset, length = struct.unpack_from(">4sII", profile, 132 + 12 * i)
        if length >= 8 and offset + length <= size and signature not in tags:
            tags[signature] = profile[offset : offset + length]
    name = _icc_description(tags[b"desc"]) if b"desc" in tags else None
    label = "ICC profile" + (f" '{name}'" if name else "")

    trc_names: tuple[bytes, ...]
    if data_space == b"GRAY":
        trc_names = (b"kTRC",)
    elif data_space == b"RGB ":
        trc_names = (b"rTRC", b"gTRC", b"bTRC")
    else:
        space_text = data_space.decode("latin-1").strip() or "unknown"
        return ColorSpaceTag(None, f"{label} for {space_text} data", name)

    curves = [_icc_curve(tags[t]) if t in tags else None for t in trc_names]
    if any(curve is None for curve in curves):
        # LUT-based (or damaged curves): the name is all there is.
        if name and "srgb" in name.lower():
            return ColorSpaceTag(SRGB, label, name)
        return ColorSpaceTag(None, f"{label} without tone curves", name)
    kinds = {_curve_kind(curve) for curve in curves if curve is not None}
    if len(kinds) > 1:
        return ColorSpaceTag(None, f"{label} with different curves per channel", name)
    (kind,) = kinds
    if kind == "gamma 1.0":
        return ColorSpaceTag(LINEAR, f"{label} with gamma 1.0 curves", name)
    if _srgb_like(kind):
        named_srgb = name is not None and "srgb" in name.lower()
        if data_space == b"RGB " and not named_srgb and not _srgb_colorants(tags):
            return ColorSpaceTag(None, f"{label} with {kind} curves and non-sRGB primaries", name)
        return ColorSpaceTag(SRGB, label if named_srgb else f"{label} with {kind} curves", name)
    return ColorSpaceTag(None, f"{label} with {kind} curves", name)


def _srgb_colorants(tags: dict[bytes, bytes]) -> bool:
    """True if rXYZ/gXYZ/bXYZ are sRGB's, or absent (nothing says otherwise)."""
    rows = []
    for signature in (b"rXYZ", b"gXYZ", b"bXYZ"):
        data = tags.get(signature)
        if data is None:
            return True
        if data[:4] != b"XYZ " or len(data) < 20:
            return False
        rows.append(np.frombuffer(data, ">i4", 3, 8) / 65536.0)
    colorants = np.array(rows)
    return any(np.max(np.abs(colorants - ref)) < _COLORANT_TOLERANCE for ref in _SRGB_COLORANTS)


# --------------------------------------------------------------------------- EXIF

_TIFF_TYPE_SIZES = {1: 1, 2: 1, 3: 2, 4: 4, 5: 8, 6: 1, 7: 1, 8: 2, 9: 4, 10: 8, 11: 4, 12: 8}


def _read_ifd(buffer: bytes, order: str, offset: int | None) -> dict[int, tuple[int, bytes]]:
    """One IFD of a classic TIFF structure held in ``buffer``: tag -> (type, value bytes).

    The next-IFD link is never followed and each value is sliced from the
    buffer, so the work is bounded by the buffer's size.
    """
    if offset is None or offset < 8 or offset + 2 > len(buffer):
        return {}
    (count,) = struct.unpack_from(order + "H", buffer, offset)
    count = min(count, (len(buffer) - offset - 2) // 12)
    entries: dict[int, tuple[int, bytes]] = {}
    for i in range(count):
        code, kind, n, raw = struct.unpack_from(order + "HHI4s", buffer, offset + 2 + 12 * i)
        size = _TIFF_TYPE_SIZES.get(kind, 0) * n
        if size == 0 or code in entries:
            continue
        if size <= 4:
            entries[code] = (kind, raw[:size])
        else:
            (where,) = struct.unpack(order + "I", raw)
            if where + size <= len(buffer):
                entries[code] = (kind, buffer[where : where + size])
    return entries


def _ifd_integer(entry: tuple[int, bytes] | None, order: str) -> int | None:
    if entry is None:
        return None
    kind, value = entry
    if kind == 3:
        return struct.unpack_from(order + "H", value)[0]
    if kind in (4, 13):
        return struct.unpack_from(order + "I", value)[0]
    return None


def _ifd_rational(entry: tuple[int, bytes] | None, order: str) -> float | None:
    if entry is None or entry[0] != 5:
        return None
    numerator, denominator = struct.unpack_from(order + "II", entry[1])
    return numerator / denominator if denominator else None


def _ifd_ascii(entry: tuple[int, bytes] | None) -> str | None:
    if entry is None or entry[0] not in (2, 7):
        return None
    return entry[1].split(b"\0", 1)[0].decode("latin-1").strip() or None


def exif_color_space(tiff: bytes) -> ColorSpaceTag | None:
    """Colour space declared by EXIF data (the TIFF structure after "Exif\\0\\0").

    Returns None when the EXIF data say nothing about colour, or are damaged.
    """
    try:
        if len(tiff) < 8:
            return None
        order = {b"II": "<", b"MM": ">"}.get(tiff[:2])
        if order is None or struct.unpack_from(order + "H", tiff, 2)[0] != 42:
            return None
        ifd0 = _read_ifd(tiff, order, struct.unpack_from(order + "I", tiff, 4)[0])
        exif = _read_ifd(tiff, order, _ifd_integer(ifd0.get(0x8769), order))
        interop = _read_ifd(tiff, order, _ifd_integer(exif.get(0xA005), order))
        return _exif_decision(
            _ifd_integer(exif.get(0xA001), order),
            _ifd_rational(exif.get(0xA500), order),
            _ifd_ascii(interop.get(0x0001)),
        )
    except (struct.error, ValueError, IndexError, OverflowError):
        return None


def _exif_decision(colour: int | None, gamma: float | None, index: str | None) -> ColorSpaceTag | None:
    """Map EXIF ColorSpace, Gamma and InteroperabilityIndex to a tag.

    EXIF 2.32 defines ColorSpace 1 (sRGB) and 0xFFFF (uncalibrated); DCF
    cameras in Adobe RGB mode write uncalibrated with index "R03", and some
    write the unofficial value 2.  Gamma (0xA500) is the decoding exponent
    (reproduced = input ** gamma): 1.0 marks linear data, which is how
    :func:`tag_jpeg` labels linear files.
    """
    if colour == 1:
        return ColorSpaceTag(SRGB, "EXIF ColorSpace = sRGB")
    if colour == 2:
        return ColorSpaceTag(None, "EXIF ColorSpace = Adobe RGB (non-standard value 2)", "Adobe RGB")
    if colour is not None and colour != 0xFFFF:
        return ColorSpaceTag(None, f"EXIF ColorSpace = {colour:#x} (not defined by EXIF)")
    prefix = "EXIF ColorSpace = uncalibrated, " if colour == 0xFFFF else "EXIF "
    if index == "R03":
        return ColorSpaceTag(None, prefix + "InteroperabilityIndex R03 (Adobe RGB)", "Adobe RGB")
    if gamma is not None and abs(gamma - 1.0) < 0.02:
        return ColorSpaceTag(LINEAR, prefix + "Gamma = 1.0")
    if gamma is not None and 2.1 <= gamma <= 2.3:
        return ColorSpaceTag(SRGB, prefix + f"Gamma = {gamma:.2f}")
    if index == "R98":
        return ColorSpaceTag(SRGB, prefix + "InteroperabilityIndex R98 (sRGB)")
    if colour == 0xFFFF:
        detail = f", Gamma = {gamma:.2f}" if gamma is not None else ""
        return ColorSpaceTag(None, "EXIF ColorSpace = uncalibrated" + detail)
    return None


# --------------------------------------------------------------------------- containers

# Chunk types read, and the largest payload accepted for each (the colour
# chunks have fixed sizes; iCCP is a compressed profile).
_PNG_CHUNK_LIMITS = {b"sRGB": 1, b"gAMA": 4, b"cICP": 4, b"iCCP": MAX_ICC_BYTES + 4096}

# cICP code points (ITU-T H.273): colour primaries 1 = BT.709/sRGB, 12 =
# SMPTE EG 432 (Display P3); transfer 8 = linear, 13 = sRGB.
_CICP_PRIMARIES = {1: "BT.709/sRGB", 9: "BT.2020", 11: "DCI-P3", 12: "Display P3"}


def _inflate_capped(data: bytes) -> bytes | None:
    """zlib-inflate at most :data:`MAX_ICC_BYTES`; None if damaged or larger."""
    inflater = zlib.decompressobj()
    try:
        out = inflater.decompress(data, MAX_ICC_BYTES)
    except zlib.error:
        return None
    # Output stopped at the cap with input left over (or a match still
    # pending): a zlib bomb or a monster profile, not worth reading.
    if inflater.unconsumed_tail or (not inflater.eof and len(out) >= MAX_ICC_BYTES):
        return None
    return out


def _png_color_space(handle: BinaryIO) -> ColorSpaceTag:
    found: dict[bytes, bytes] = {}
    seen: set[bytes] = set()
    damaged: list[str] = []
    handle.seek(len(_PNG_SIGNATURE))
    for _ in range(MAX_SEGMENTS):
        header = handle.read(8)
        if len(header) < 8:
            break
        length, kind = struct.unpack(">I4s", header)
        if length > 0x7FFFFFFF or kind in (b"IDAT", b"IEND"):  # colour chunks precede IDAT
            break
        limit = _PNG_CHUNK_LIMITS.get(kind)
        if limit is None or kind in seen:
            # Payload and CRC never read: other chunks, and repeats of a colour
            # chunk (which may appear once), so a file cannot make us read a
            # large chunk over and over.
            handle.seek(length + 4, os.SEEK_CUR)
            continue
        seen.add(kind)
        body = handle.read(length + 4) if length <= limit else b""
        if length > limit or len(body) < length + 4:
            damaged.append(kind.decode())
            if length > limit:
                handle.seek(length + 4, os.SEEK_CUR)
                continue
            break  # truncated file
        payload, (crc,) = body[:-4], struct.unpack(">I", body[-4:])
        if zlib.crc32(kind + payload) != crc or (limit < 5 and length != limit):
            damaged.append(kind.decode())
            continue
        found[kind] = payload

    if b"cICP" in found:
        primaries, transfer, matrix, _full = found[b"cICP"]
        name = _CICP_PRIMARIES.get(primaries, f"primaries {primaries}")
        if transfer == 8:
            return ColorSpaceTag(LINEAR, f"PNG cICP linear transfer ({name})")
        if transfer == 13 and primaries == 1:
            return ColorSpaceTag(SRGB, "PNG cICP sRGB")
        return ColorSpaceTag(None, f"PNG cICP transfer {transfer} ({name})")
    if b"iCCP" in found:
        payload = found[b"iCCP"]
        end = payload.find(b"\0", 0, 80)
        if end >= 1 and len(payload) > end + 1 and payload[end + 1] == 0:  # method 0 = zlib
            profile = _inflate_capped(payload[end + 2 :])
            tag = classify_icc_profile(profile) if profile is not None else None
            if tag is not None:
                return tag
        damaged.append("iCCP")
    if b"sRGB" in found and found[b"sRGB"][0] <= 3:  # rendering intent 0-3
        return ColorSpaceTag(SRGB, "PNG sRGB chunk")
    if b"gAMA" in found:
        (gamma,) = struct.unpack(">I", found[b"gAMA"])  # encoding exponent x 100000
        text = f"{gamma / 100000:.5f}".rstrip("0").rstrip(".") if gamma != 100000 else "1.0"
        if 99000 <= gamma <= 101000:
            return ColorSpaceTag(LINEAR, f"PNG gAMA {text}")
        if 43478 <= gamma <= 47620:  # 1/2.3 .. 1/2.1: a 2.2 power, decoded as sRGB
            return ColorSpaceTag(SRGB, f"PNG gAMA {text}")
        if gamma:
            return ColorSpaceTag(None, f"PNG gAMA {text} (gamma {100000 / gamma:.1f})")
    if damaged:
        return _untagged(f"damaged PNG {', '.join(sorted(set(damaged)))} chunk ignored")
    return _untagged()


def _jpeg_color_space(handle: BinaryIO) -> ColorSpaceTag:
    exif: bytes | None = None
    icc_parts: dict[int, bytes] = {}
    icc_counts: set[int] = set()
    icc_bad = False
    handle.seek(2)
    for _ in range(MAX_SEGMENTS):
        byte = handle.read(1)
        if byte != b"\xff":
            break  # end of file or damaged structure
        marker = handle.read(1)
        while marker == b"\xff":  # fill bytes
            marker = handle.read(1)
        if not marker or marker in (b"\xd9", b"\xda"):  # EOI, SOS: no metadata after
            break
        code = marker[0]
        if code == 0x01 or 0xD0 <= code <= 0xD8:  # stand-alone markers
            continue
        raw = handle.read(2)
        if len(raw) < 2:
            break
        (length,) = struct.unpack(">H", raw)
        if length < 2:
            break
        if code not in (0xE1, 0xE2):
            handle.seek(length - 2, os.SEEK_CUR)
            continue
        # Read a segment's identifier first and its body only if it is the
        # first EXIF, or an ICC part while the profile is still consistent: at
        # most one EXIF and 255 ICC parts of 64 KiB are ever read.
        ident = handle.read(min(14, length - 2))
        wanted = (code == 0xE1 and exif is None and ident[:6] in (b"Exif\0\0", b"Exif\0\xff")) or (
            code == 0xE2 and not icc_bad and ident[:12] == b"ICC_PROFILE\0" and len(ident) == 14
        )
        if not wanted:
            handle.seek(length - 2 - len(ident), os.SEEK_CUR)
            continue
        payload = ident + handle.read(length - 2 - len(ident))
        if len(payload) < length - 2:
            break  # truncated
        if code == 0xE1:
            exif = payload[6:]
            continue
        sequence, count = payload[12], payload[13]
        if not 1 <= sequence <= count or sequence in icc_parts:
            icc_bad = True
        icc_parts[sequence] = payload[14:]
        icc_counts.add(count)

    if icc_parts:
        # ICC.1:2010 B.4: segments numbered 1..count, reassembled in order.
        (count,) = icc_counts if len(icc_counts) == 1 else (0,)
        if not icc_bad and count and sorted(icc_parts) == list(range(1, count + 1)):
            profile = b"".join(icc_parts[i] for i in range(1, count + 1))
            tag = classify_icc_profile(profile) if len(profile) <= MAX_ICC_BYTES else None
            if tag is not None:
                return tag
    tag = exif_color_space(exif) if exif is not None else None
    if tag is not None:
        return tag
    if icc_parts:
        return _untagged("damaged JPEG ICC profile ignored")
    return _untagged()


def _tiff_color_space(path: Path) -> ColorSpaceTag:
    try:
        tif = tifffile.TiffFile(path)
        try:
            page = tif.pages.first  # no first page: not an image, as probe_image says
        except BaseException:
            tif.close()
            raise
    except Exception as exc:  # tifffile raises several types for damaged files
        raise InputError(f"{path}: unreadable TIFF ({exc}); re-export the image") from None
    with tif:
        try:
            tags = page.tags
            icc_tag = tags.get(34675)
            icc = None
            if icc_tag is not None and icc_tag.valuebytecount <= MAX_ICC_BYTES:
                value = icc_tag.value
                icc = value.tobytes() if isinstance(value, np.ndarray) else value
            exif_tag = tags.get(34665)
            exif = exif_tag.value if exif_tag is not None else None
            interop = None
            if isinstance(exif, dict) and isinstance(exif.get("InteroperabilityTag"), int) and not tif.is_bigtiff:
                # tifffile leaves the Interoperability IFD as an offset: read
                # that one small IFD ourselves (its index value is inline).
                tif.filehandle.seek(exif["InteroperabilityTag"])
                block = tif.filehandle.read(2 + 12 * 16)
                interop = _read_ifd(b"\0" * 8 + block, tif.byteorder, 8)
        except Exception:  # damaged tags: report untagged, as for PNG and JPEG
            return _untagged("damaged TIFF tags ignored")
    if isinstance(icc, bytes | bytearray):
        tag = classify_icc_profile(bytes(icc))
        if tag is not None:
            return tag
    if isinstance(exif, dict):
        colour = exif.get("ColorSpace")
        gamma = exif.get("Gamma")
        if isinstance(gamma, tuple) and len(gamma) == 2:
            gamma = gamma[0] / gamma[1] if gamma[1] else None
        tag = _exif_decision(
            int(colour) if isinstance(colour, int) else None,
            float(gamma) if isinstance(gamma, int | float) else None,
            _ifd_ascii(interop.get(0x0001)) if interop else None,
        )
        if tag is not None:
            return tag
    if icc is not None:
        return _untagged("damaged TIFF ICC profile ignored")
    return _untagged()


def read_color_space(path: Path) -> ColorSpaceTag:
    """Read the colour encoding an image file declares, from its headers only.

    Parameters
    ----------
    path : Path
        PNG, JPEG or TIFF file.

    Returns
    -------
    tag : ColorSpaceTag
        ``space`` is "srgb", "linear" or None (untagged, damaged metadata,
        or another encoding such as Adobe RGB; see ``declared``).

    Raises
    ------
    InputError
        The file is missing, unreadable, or not a PNG, JPEG or TIFF image.

    Notes
    -----
    PNG precedence is cICP, iCCP, sRGB, gAMA.  A gAMA of 1.0 means linear; a
    gAMA near 0.45455 (a 2.2 power) is reported as "srgb": a pure power is
    not exactly the sRGB curve, but it is the closest decode Selvedge offers
    (within 0.009 of full scale).  In JPEG and TIFF an embedded ICC profile
    wins over EXIF, as it is the more specific statement.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    try:
        with open(path, "rb") as handle:
            head = handle.read(8)
            if head.startswith(_PNG_SIGNATURE):
                return _png_color_space(handle)
            if head.startswith(b"\xff\xd8"):
                return _jpeg_color_space(handle)
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    if head[:4] in (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+"):
        return _tiff_color_space(path)
    raise InputError(f"{path}: not a PNG, JPEG or TIFF image")


# --------------------------------------------------------------------------- writers


def _check_space(color_space: str | None) -> None:
    if color_space not in (None, SRGB, LINEAR):
        raise ValueError(f"color_space must be 'srgb', 'linear' or None, got {color_space!r}")


def png_chunk(kind: bytes, payload: bytes) -> bytes:
    """One PNG chunk: length, type, payload, CRC-32 of type and payload."""
    return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))


def tag_png(encoded: bytes, color_space: str | None) -> bytes:
    """Insert colour chunks right after IHDR of an encoded PNG.

    "srgb" adds sRGB (rendering intent 0, perceptual) with gAMA 45455, the
    pair the PNG specification recommends so that decoders ignoring sRGB
    still get about the right curve; "linear" adds gAMA 100000 (gamma 1.0).
    None returns the bytes unchanged.
    """
    _check_space(color_space)
    if color_space is None:
        return encoded
    if not encoded.startswith(_PNG_SIGNATURE) or encoded[12:16] != b"IHDR":
        raise ValueError("not an encoded PNG (no IHDR after the signature)")
    end = 8 + 12 + struct.unpack(">I", encoded[8:12])[0]
    if color_space == SRGB:
        chunks = png_chunk(b"sRGB", b"\x00") + png_chunk(b"gAMA", struct.pack(">I", 45455))
    else:
        chunks = png_chunk(b"gAMA", struct.pack(">I", 100000))
    return encoded[:end] + chunks + encoded[end:]


def exif_app1(color_space: str) -> bytes:
    """A minimal APP1 EXIF segment declaring ``color_space``.

    Little-endian TIFF structure: IFD0 holding only the Exif IFD pointer
    (0x8769); the Exif IFD holds ExifVersion "0232", ColorSpace (1 = sRGB,
    0xFFFF = uncalibrated) and, for linear data, Gamma = 1/1 (0xA500) since
    EXIF has no ColorSpace value for linear.
    """
    _check_space(color_space)
    if color_space is None:
        raise ValueError("an EXIF segment needs color_space 'srgb' or 'linear'")
    linear = color_space == LINEAR
    exif_ifd = 8 + 2 + 12 + 4  # header, then IFD0 with one entry and its next-IFD link
    n = 3 if linear else 2
    after_exif_ifd = exif_ifd + 2 + 12 * n + 4
    tiff = b"II" + struct.pack("<HI", 42, 8)
    tiff += struct.pack("<HHHII", 1, 0x8769, 4, 1, exif_ifd) + struct.pack("<I", 0)
    tiff += struct.pack("<H", n)
    tiff += struct.pack("<HHI4s", 0x9000, 7, 4, b"0232")
    tiff += struct.pack("<HHIHH", 0xA001, 3, 1, 0xFFFF if linear else 1, 0)
    if linear:
        tiff += struct.pack("<HHII", 0xA500, 5, 1, after_exif_ifd)
    tiff += struct.pack("<I", 0)
    if linear:
        tiff += struct.pack("<II", 1, 1)
    payload = b"Exif\0\0" + tiff
    return b"\xff\xe1" + struct.pack(">H", len(payload) + 2) + payload


def tag_jpeg(encoded: bytes, color_space: str | None) -> bytes:
    """Insert :func:`exif_app1` after SOI (and after an APP0 JFIF segment, if any)."""
    _check_space(color_space)
    if color_space is None:
        return encoded
    if not encoded.startswith(b"\xff\xd8"):
        raise ValueError("not an encoded JPEG (no SOI marker)")
    at = 2
    while encoded[at : at + 2] == b"\xff\xe0":  # JFIF (and JFXX) come first by convention
        at += 2 + struct.unpack(">H", encoded[at + 2 : at + 4])[0]
    return encoded[:at] + exif_app1(color_space) + encoded[at:]
