"""Colour-space tags: read from PNG/JPEG/TIFF headers, written by the PNG/JPEG writers.

The ICC profiles, EXIF structures and container surgery here are built
independently of :mod:`selvedge.maps.colorspace` (from ICC.1:2001-04, EXIF 2.32
and the PNG specification), so the parser is checked against the formats
rather than against its own writer.
"""

from __future__ import annotations

import io
import struct
import subprocess
import sys
import threading
import tracemalloc
import zlib

import cv2
import numpy as np
import pytest
import tifffile

from selvedge.errors import InputError
from selvedge.maps import colorspace
from selvedge.maps.colorspace import ColorSpaceTag, classify_icc_profile, exif_color_space
from selvedge.maps.encoding import linear_to_srgb
from selvedge.maps.io import encode_png, probe_image, read_color_space, read_image, write_jpeg, write_png

# --------------------------------------------------------------------------- ICC profile builder (tests only)

D50 = (0.9642, 1.0, 0.8249)
SRGB_XYZ = ((0.4361, 0.2225, 0.0139), (0.3851, 0.7169, 0.0971), (0.1431, 0.0606, 0.7141))
ADOBE_XYZ = ((0.6097, 0.3111, 0.0195), (0.2053, 0.6257, 0.0609), (0.1492, 0.0632, 0.7446))
P3_XYZ = ((0.5151, 0.2412, -0.0011), (0.2919, 0.6922, 0.0419), (0.1571, 0.0666, 0.7841))
SRGB_PARA = (2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045)


def s15(value: float) -> bytes:
    return struct.pack(">i", round(value * 65536))


def xyz(values) -> bytes:
    return b"XYZ \0\0\0\0" + b"".join(s15(v) for v in values)


def desc(name: str) -> bytes:
    """ICC v2 textDescriptionType: ASCII, empty Unicode and ScriptCode parts."""
    ascii_part = name.encode("latin-1") + b"\0"
    return b"desc\0\0\0\0" + struct.pack(">I", len(ascii_part)) + ascii_part + struct.pack(">IIHB", 0, 0, 0, 0) + bytes(67)


def mluc(name: str) -> bytes:
    """ICC v4 multiLocalizedUnicodeType with a German and an English record."""
    german, english = "Anzeige P3".encode("utf-16-be"), name.encode("utf-16-be")
    head = b"mluc\0\0\0\0" + struct.pack(">II", 2, 12)
    start = len(head) + 2 * 12
    records = b"deDE" + struct.pack(">II", len(german), start) + b"enUS" + struct.pack(">II", len(english), start + len(german))
    return head + records + german + english


def curv_gamma(gamma: float) -> bytes:
    return b"curv\0\0\0\0" + struct.pack(">IH", 1, round(gamma * 256)) + b"\0\0"


def curv_table(values: np.ndarray) -> bytes:
    return b"curv\0\0\0\0" + struct.pack(">I", len(values)) + np.round(values * 65535).astype(">u2").tobytes()


def para(function: int, params) -> bytes:
    return b"para\0\0\0\0" + struct.pack(">HH", function, 0) + b"".join(s15(p) for p in params)


def srgb_decode(x: np.ndarray) -> np.ndarray:
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


def icc_profile(tags: dict[bytes, bytes], *, space: bytes = b"RGB ", version: int = 0x02100000) -> bytes:
    """A display profile: 128-byte header, tag table, 4-byte aligned tag data.

    Identical tag data share one offset, as the three TRCs of real profiles do.
    """
    table, data, placed = [], b"", {}
    first = 128 + 4 + 12 * len(tags)
    for signature, payload in tags.items():
        if payload not in placed:
            placed[payload] = first + len(data)
            data += payload + bytes(-len(payload) % 4)
        table.append(struct.pack(">4sII", signature, placed[payload], len(payload)))
    size = first + len(data)
    header = (
        struct.pack(">I4sI4s4s4s", size, b"\0\0\0\0", version, b"mntr", space, b"XYZ ")
        + struct.pack(">6H", 2024, 1, 1, 0, 0, 0)
        + b"acsp"
        + bytes(4 + 4 + 4 + 4 + 8)  # platform, flags, manufacturer, model, attributes
        + struct.pack(">I", 0)  # rendering intent
        + b"".join(s15(v) for v in D50)
        + bytes(4 + 16 + 28)  # creator, profile ID, reserved
    )
    assert len(header) == 128
    return header + struct.pack(">I", len(tags)) + b"".join(table) + data


def rgb_profile(name: str | None, trc: bytes, colorants=SRGB_XYZ, *, description=desc) -> bytes:
    tags = {} if name is None else {b"desc": description(name)}
    tags.update({b"wtpt": xyz(D50), b"rXYZ": xyz(colorants[0]), b"gXYZ": xyz(colorants[1]), b"bXYZ": xyz(colorants[2])})
    tags.update({b"rTRC": trc, b"gTRC": trc, b"bTRC": trc})
    return icc_profile(tags)


LINEAR_ICC = rgb_profile("Linear sRGB", curv_gamma(1.0))
SRGB_PARA_ICC = rgb_profile("sRGB IEC61966-2.1", para(3, SRGB_PARA))
SRGB_TABLE_ICC = rgb_profile("Camera RGB", curv_table(srgb_decode(np.linspace(0, 1, 1024))))
ADOBE_ICC = rgb_profile("Adobe RGB (1998)", curv_gamma(563 / 256), ADOBE_XYZ)


# --------------------------------------------------------------------------- container helpers (tests only)


def chunk(kind: bytes, payload: bytes) -> bytes:
    return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))


def png_with(chunks: bytes, image: np.ndarray | None = None) -> bytes:
    """OpenCV's PNG of ``image`` with ``chunks`` inserted after IHDR."""
    image = np.zeros((4, 5, 3), np.uint8) if image is None else image
    encoded = cv2.imencode(".png", image)[1].tobytes()
    return encoded[:33] + chunks + encoded[33:]


def iccp(profile: bytes, name: bytes = b"ICC profile") -> bytes:
    return chunk(b"iCCP", name + b"\0\0" + zlib.compress(profile))


def segment(marker: int, payload: bytes) -> bytes:
    return struct.pack(">BBH", 0xFF, marker, len(payload) + 2) + payload


def jpeg_with(segments: bytes, image: np.ndarray | None = None) -> bytes:
    """OpenCV's JPEG of ``image`` with ``segments`` inserted after SOI and JFIF."""
    image = np.full((8, 8, 3), 128, np.uint8) if image is None else image
    encoded = cv2.imencode(".jpg", image)[1].tobytes()
    assert encoded[2:4] == b"\xff\xe0"
    at = 4 + struct.unpack(">H", encoded[4:6])[0]
    return encoded[:at] + segments + encoded[at:]


def icc_segments(profile: bytes, parts: int) -> bytes:
    size = -(-len(profile) // parts)
    pieces = [profile[i * size : (i + 1) * size] for i in range(parts)]
    return b"".join(segment(0xE2, b"ICC_PROFILE\0" + bytes([i + 1, parts]) + p) for i, p in enumerate(pieces))


TYPE_SIZES = {1: 1, 2: 1, 3: 2, 4: 4, 5: 8, 7: 1}


def tiff_structure(order: str, ifds: list[list[tuple]], pixels: bytes = b"") -> bytes:
    """A classic TIFF structure: header, the IFDs in order, their long values, pixels.

    Each IFD entry is (tag, type, value): value is bytes (already in ``order``),
    ("ifd", k) for a pointer to IFD k, or "pixels" for a pointer to ``pixels``.
    """
    offsets, at = [], 8
    for ifd in ifds:
        offsets.append(at)
        at += 2 + 12 * len(ifd) + 4
    heap_start, heap = at, b""
    packed = []
    for ifd in ifds:
        body = b""
        for tag, kind, value in sorted(ifd, key=lambda e: e[0]):
            if isinstance(value, tuple) or value == "pixels":
                target = offsets[value[1]] if isinstance(value, tuple) else None
                value = struct.pack(order + "I", target if target is not None else 0)
                placeholder = target is None
            else:
                placeholder = False
            count = len(value) // TYPE_SIZES[kind]
            if len(value) <= 4:
                field = value + bytes(4 - len(value))
            else:
                field = struct.pack(order + "I", heap_start + len(heap))
                heap += value + bytes(len(value) % 2)
            body += struct.pack(order + "HHI", tag, kind, count) + (b"PIXL" if placeholder else field)
        packed.append(struct.pack(order + "H", len(ifd)) + body + struct.pack(order + "I", 0))
    pixel_offset = heap_start + len(heap)
    out = (b"II" if order == "<" else b"MM") + struct.pack(order + "HI", 42, 8) + b"".join(packed) + heap
    out = out.replace(b"PIXL", struct.pack(order + "I", pixel_offset))
    return out + pixels


def exif_ifds(order: str, colour: int | None = None, gamma=None, index: bytes | None = None) -> list[list[tuple]]:
    exif = [(0x9000, 7, b"0230")]
    if colour is not None:
        exif.append((0xA001, 3, struct.pack(order + "H", colour)))
    if gamma is not None:
        exif.append((0xA500, 5, struct.pack(order + "II", *gamma)))
    ifds = [[(0x8769, 4, ("ifd", 1))], exif]
    if index is not None:
        exif.append((0xA005, 4, ("ifd", 2)))
        ifds.append([(0x0001, 2, index + b"\0")])
    return ifds


def app1_exif(tiff: bytes) -> bytes:
    return segment(0xE1, b"Exif\0\0" + tiff)


def finishes(function, *args, seconds: float = 120.0):
    """Run ``function`` in a thread; fail (instead of hanging the suite) if it never ends: a hang guard, not a speed test."""
    result: list = []

    def run():
        try:
            result.append(function(*args))
        except BaseException as exc:  # handed back to the test
            result.append(exc)

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(seconds)
    assert not worker.is_alive(), f"{function.__name__} did not return within {seconds} s"
    if isinstance(result[0], BaseException):
        raise result[0]
    return result[0]


def stderr_of_opencv_decoding(paths) -> str:
    """What libpng/libjpeg print while OpenCV decodes ``paths`` in a fresh process.

    A fresh process because :mod:`selvedge.maps.io` silences native stderr
    while decoding; here we want to see any warning the chunks provoke.
    """
    code = "import sys, cv2\nfor p in sys.argv[1:]:\n    assert cv2.imread(p, cv2.IMREAD_UNCHANGED) is not None, p\n"
    done = subprocess.run([sys.executable, "-c", code, *map(str, paths)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stderr


# --------------------------------------------------------------------------- writers round trip


@pytest.mark.parametrize("color_space", ["srgb", "linear", None])
@pytest.mark.parametrize(("dtype", "channels"), [(np.uint8, 3), (np.uint16, 3), (np.uint8, 1), (np.uint16, 4)])
def test_png_writer_tags_round_trip(tmp_path, color_space, dtype, channels):
    rng = np.random.default_rng(1)
    shape = (6, 7) if channels == 1 else (6, 7, channels)
    image = rng.integers(0, np.iinfo(dtype).max, shape, endpoint=True).astype(dtype)
    path = tmp_path / "a.png"
    write_png(path, image, compression=3, color_space=color_space)
    tag = read_color_space(path)
    assert tag.space == color_space
    assert tag.declared == (color_space is not None)
    assert tag.source == {"srgb": "PNG sRGB chunk", "linear": "PNG gAMA 1.0", None: "no colour-space tag"}[color_space]
    np.testing.assert_array_equal(read_image(path, keep_alpha=True), image)
    info = probe_image(path)
    assert (info.width, info.height, info.bit_depth) == (7, 6, np.dtype(dtype).itemsize * 8)


def test_png_writer_chunks_follow_the_spec(tmp_path):
    data = encode_png(np.zeros((2, 2, 3), np.uint8), color_space="srgb")
    # Right after the 8-byte signature and 25-byte IHDR: sRGB intent 0, then gAMA 45455.
    assert data[33:].startswith(chunk(b"sRGB", b"\0") + chunk(b"gAMA", struct.pack(">I", 45455)))
    data = encode_png(np.zeros((2, 2), np.uint16), color_space="linear")
    assert data[33:].startswith(chunk(b"gAMA", struct.pack(">I", 100000)))
    assert encode_png(np.zeros((2, 2), np.uint8)) == cv2.imencode(".png", np.zeros((2, 2), np.uint8))[1].tobytes()
    with pytest.raises(ValueError, match="color_space"):
        write_png(tmp_path / "x.png", np.zeros((2, 2), np.uint8), color_space="adobe")


@pytest.mark.parametrize("color_space", ["srgb", "linear", None])
def test_jpeg_writer_tags_round_trip(tmp_path, color_space):
    rng = np.random.default_rng(2)
    image = (linear_to_srgb(rng.random((16, 16, 3))) * 255).astype(np.uint8)
    path = tmp_path / "a.jpg"
    write_jpeg(path, image, quality=95, color_space=color_space)
    tag = read_color_space(path)
    assert tag.space == color_space
    expected = {
        "srgb": "EXIF ColorSpace = sRGB",
        "linear": "EXIF ColorSpace = uncalibrated, Gamma = 1.0",
        None: "no colour-space tag",
    }
    assert tag.source == expected[color_space]
    # The EXIF segment does not change the decoded pixels.
    plain = cv2.imdecode(cv2.imencode(".jpg", image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 95])[1], cv2.IMREAD_COLOR)
    np.testing.assert_array_equal(read_image(path), plain[..., ::-1])
    assert probe_image(path).format == "jpeg"


def test_jpeg_writer_exif_is_read_by_tifffile(tmp_path):
    # An independent EXIF reader agrees on the structure write_jpeg embeds.
    for color_space, expected in [("srgb", {"ColorSpace": 1}), ("linear", {"ColorSpace": 0xFFFF, "Gamma": (1, 1)})]:
        write_jpeg(tmp_path / "a.jpg", np.zeros((8, 8), np.uint8), color_space=color_space)
        data = (tmp_path / "a.jpg").read_bytes()
        start = data.index(b"Exif\0\0") + 6
        (length,) = struct.unpack(">H", data[start - 8 : start - 6])
        assert data[2:4] == b"\xff\xe0" and data[start - 10 : start - 8] == b"\xff\xe1"  # after JFIF
        with tifffile.TiffFile(io.BytesIO(data[start : start - 8 + length])) as tif:
            exif = tif.pages.first.tags[34665].value
        assert {k: exif[k] for k in expected} == expected
    with pytest.raises(ValueError, match="uint8"):
        write_jpeg(tmp_path / "b.jpg", np.zeros((4, 4), np.uint16))


def test_tagged_files_decode_without_native_warnings(tmp_path):
    paths = []
    for i, color_space in enumerate(["srgb", "linear"]):
        for dtype in (np.uint8, np.uint16):
            paths.append(tmp_path / f"{i}{np.dtype(dtype).name}.png")
            write_png(paths[-1], np.full((3, 3, 3), 7, dtype), color_space=color_space)
        paths.append(tmp_path / f"{i}.jpg")
        write_jpeg(paths[-1], np.full((8, 8, 3), 7, np.uint8), color_space=color_space)
    for name, profile in [("lin", LINEAR_ICC), ("srgb", SRGB_PARA_ICC), ("table", SRGB_TABLE_ICC)]:
        paths.append(tmp_path / f"{name}.png")
        paths[-1].write_bytes(png_with(iccp(profile)))
        paths.append(tmp_path / f"{name}.jpg")
        paths[-1].write_bytes(jpeg_with(icc_segments(profile, 2)))
    assert stderr_of_opencv_decoding(paths) == ""


# --------------------------------------------------------------------------- PNG chunks


@pytest.mark.parametrize(
    ("chunks", "space", "source"),
    [
        (chunk(b"sRGB", b"\x01"), "srgb", "PNG sRGB chunk"),
        (chunk(b"gAMA", struct.pack(">I", 100000)), "linear", "PNG gAMA 1.0"),
        (chunk(b"gAMA", struct.pack(">I", 45455)), "srgb", "PNG gAMA 0.45455"),
        (chunk(b"gAMA", struct.pack(">I", 55556)), None, "PNG gAMA 0.55556 (gamma 1.8)"),
        (chunk(b"cICP", bytes([1, 13, 0, 1])), "srgb", "PNG cICP sRGB"),
        (chunk(b"cICP", bytes([1, 8, 0, 1])), "linear", "PNG cICP linear transfer (BT.709/sRGB)"),
        (chunk(b"cICP", bytes([12, 13, 0, 1])), None, "PNG cICP transfer 13 (Display P3)"),
        # Precedence (PNG 3rd edition): cICP over iCCP over sRGB over gAMA.
        (chunk(b"gAMA", struct.pack(">I", 100000)) + chunk(b"sRGB", b"\0"), "srgb", "PNG sRGB chunk"),
        (chunk(b"sRGB", b"\0") + iccp(LINEAR_ICC), "linear", "ICC profile 'Linear sRGB' with gamma 1.0 curves"),
        (iccp(SRGB_PARA_ICC) + chunk(b"cICP", bytes([1, 8, 0, 1])), "linear", "PNG cICP linear transfer (BT.709/sRGB)"),
        (chunk(b"tEXt", b"Comment\0hello"), None, "no colour-space tag"),
    ],
)
def test_png_chunks(tmp_path, chunks, space, source):
    path = tmp_path / "a.png"
    path.write_bytes(png_with(chunks))
    tag = read_color_space(path)
    assert (tag.space, tag.source) == (space, source)
    assert read_image(path).shape == (4, 5, 3)


def test_png_chunks_after_idat_are_not_colour_information(tmp_path):
    data = png_with(b"")
    iend = data.rindex(b"IEND") - 4
    (tmp_path / "late.png").write_bytes(data[:iend] + chunk(b"sRGB", b"\0") + data[iend:])
    assert read_color_space(tmp_path / "late.png").space is None


# --------------------------------------------------------------------------- ICC profiles in three containers

PROFILE_CASES = [
    (LINEAR_ICC, "linear", "ICC profile 'Linear sRGB' with gamma 1.0 curves"),
    (SRGB_PARA_ICC, "srgb", "ICC profile 'sRGB IEC61966-2.1'"),
    (SRGB_TABLE_ICC, "srgb", "ICC profile 'Camera RGB' with sRGB curves"),
    (ADOBE_ICC, None, "ICC profile 'Adobe RGB (1998)' with gamma 2.2 curves and non-sRGB primaries"),
]


@pytest.mark.parametrize(("profile", "space", "source"), PROFILE_CASES)
def test_icc_profile_in_png_jpeg_and_tiff(tmp_path, profile, space, source):
    image = np.full((8, 8, 3), 100, np.uint8)
    (tmp_path / "a.png").write_bytes(png_with(iccp(profile), image))
    (tmp_path / "a.jpg").write_bytes(jpeg_with(icc_segments(profile, 1), image))
    (tmp_path / "split.jpg").write_bytes(jpeg_with(icc_segments(profile, 2), image))
    tifffile.imwrite(tmp_path / "a.tif", image, photometric="rgb", iccprofile=profile)
    tifffile.imwrite(tmp_path / "b.tif", image, photometric="rgb", extratags=[(34675, 7, len(profile), profile, True)])
    for name in ("a.png", "a.jpg", "split.jpg", "a.tif", "b.tif"):
        tag = read_color_space(tmp_path / name)
        assert (tag.space, tag.source) == (space, source), name
        assert tag.profile_name == source.split("'")[1]
        np.testing.assert_allclose(read_image(tmp_path / name), image, atol=2)


def test_jpeg_icc_segments_reassembled_by_sequence_number(tmp_path):
    # Segments may be stored out of order (ICC.1:2010 B.4 numbers them).
    segments = icc_segments(LINEAR_ICC, 3)
    parts, at = [], 0
    while at < len(segments):
        length = struct.unpack(">H", segments[at + 2 : at + 4])[0]
        parts.append(segments[at : at + 2 + length])
        at += 2 + length
    (tmp_path / "a.jpg").write_bytes(jpeg_with(parts[2] + parts[0] + parts[1]))
    assert read_color_space(tmp_path / "a.jpg").space == "linear"
    # A missing, duplicated or impossible segment makes the profile unreadable.
    for bad in (parts[0] + parts[1], parts[0] + parts[0] + parts[1] + parts[2], parts[0] + parts[1] + parts[2].replace(b"\x03\x03", b"\x04\x03", 1)):
        (tmp_path / "b.jpg").write_bytes(jpeg_with(bad))
        tag = read_color_space(tmp_path / "b.jpg")
        assert (tag.space, tag.declared) == (None, False)
        assert "damaged JPEG ICC profile" in tag.source


def test_jpeg_icc_profile_wins_over_exif(tmp_path):
    exif = app1_exif(tiff_structure("<", exif_ifds("<", colour=1)))
    (tmp_path / "a.jpg").write_bytes(jpeg_with(exif + icc_segments(LINEAR_ICC, 1)))
    assert read_color_space(tmp_path / "a.jpg").space == "linear"


@pytest.mark.parametrize(
    ("profile", "space", "source"),
    [
        (rgb_profile(None, curv_gamma(1.0)), "linear", "ICC profile with gamma 1.0 curves"),
        (rgb_profile(None, b"curv\0\0\0\0" + bytes(4)), "linear", "ICC profile with gamma 1.0 curves"),  # identity
        (rgb_profile(None, para(0, [1.0])), "linear", "ICC profile with gamma 1.0 curves"),
        (rgb_profile(None, curv_table(np.linspace(0, 1, 2))), "linear", "ICC profile with gamma 1.0 curves"),
        (rgb_profile(None, para(3, SRGB_PARA)), "srgb", "ICC profile with sRGB curves"),
        (rgb_profile(None, para(4, (*SRGB_PARA, 0.0, 0.0))), "srgb", "ICC profile with sRGB curves"),
        (rgb_profile(None, curv_gamma(2.2)), "srgb", "ICC profile with gamma 2.2 curves"),
        (rgb_profile(None, curv_table(np.linspace(0, 1, 4096) ** 2.2)), "srgb", "ICC profile with gamma 2.2 curves"),
        (rgb_profile("ProPhoto RGB", curv_gamma(1.8), ADOBE_XYZ), None, "ICC profile 'ProPhoto RGB' with gamma 1.8 curves"),
        (
            rgb_profile("Display P3", para(3, SRGB_PARA), P3_XYZ, description=mluc),
            None,
            "ICC profile 'Display P3' with sRGB curves and non-sRGB primaries",
        ),
        # The name counts when the colorants are odd, or when there are no curves at all.
        (rgb_profile("sRGB built-in", curv_gamma(2.2), P3_XYZ), "srgb", "ICC profile 'sRGB built-in'"),
        (icc_profile({b"desc": desc("sRGB v4 ICC preference"), b"A2B0": b"mAB " + bytes(28)}), "srgb", "ICC profile 'sRGB v4 ICC preference'"),
        (icc_profile({b"A2B0": b"mAB " + bytes(28)}), None, "ICC profile without tone curves"),
        # Curves win over the name: linear light is linear whatever it is called.
        (rgb_profile("sRGB linear", curv_gamma(1.0)), "linear", "ICC profile 'sRGB linear' with gamma 1.0 curves"),
        (icc_profile({b"kTRC": curv_gamma(1.0)}, space=b"GRAY"), "linear", "ICC profile with gamma 1.0 curves"),
        (icc_profile({b"kTRC": para(0, [2.2])}, space=b"GRAY"), "srgb", "ICC profile with gamma 2.2 curves"),
        (icc_profile({b"desc": desc("Coated FOGRA39")}, space=b"CMYK"), None, "ICC profile 'Coated FOGRA39' for CMYK data"),
        (
            icc_profile({b"rTRC": curv_gamma(1.0), b"gTRC": curv_gamma(2.2), b"bTRC": curv_gamma(1.0)}),
            None,
            "ICC profile with different curves per channel",
        ),
        (rgb_profile(None, curv_table(np.linspace(0, 1, 64) ** 0.5 * 0.5)), None, "ICC profile with unrecognised curves"),
    ],
)
def test_icc_classification(profile, space, source):
    tag = classify_icc_profile(profile)
    assert (tag.space, tag.source) == (space, source)


def test_icc_v4_mluc_prefers_english():
    tag = classify_icc_profile(rgb_profile("Display P3", para(3, SRGB_PARA), P3_XYZ, description=mluc))
    assert tag.profile_name == "Display P3"


@pytest.mark.parametrize(
    "profile",
    [
        b"",
        bytes(200),
        LINEAR_ICC[:100],
        LINEAR_ICC[:-10],  # shorter than its declared size
        LINEAR_ICC[:128] + b"\xff\xff\xff\xff" + LINEAR_ICC[132:],  # absurd tag count
        # Tag offsets and curve counts pointing far beyond the profile.
        LINEAR_ICC.replace(b"curv\0\0\0\0\0\0\0\x01", b"curv\0\0\0\0\xff\xff\xff\xff"),
        LINEAR_ICC[:132] + b"rTRC\xff\xff\xff\x00\x00\x00\x00\x10" + LINEAR_ICC[144:],
        rgb_profile(None, para(9, [1.0])),
        rgb_profile(None, para(3, [2.4, 0.0, 0.0, 0.0, 0.5])),
    ],
)
def test_icc_damaged_profiles_never_raise(profile):
    tag = finishes(classify_icc_profile, profile)
    assert tag is None or tag.space is None or tag.space in ("srgb", "linear")


# --------------------------------------------------------------------------- EXIF


@pytest.mark.parametrize("order", ["<", ">"])
@pytest.mark.parametrize(
    ("fields", "space", "source"),
    [
        ({"colour": 1}, "srgb", "EXIF ColorSpace = sRGB"),
        ({"colour": 0xFFFF}, None, "EXIF ColorSpace = uncalibrated"),
        ({"colour": 0xFFFF, "index": b"R03"}, None, "EXIF ColorSpace = uncalibrated, InteroperabilityIndex R03 (Adobe RGB)"),
        ({"colour": 0xFFFF, "gamma": (10, 10)}, "linear", "EXIF ColorSpace = uncalibrated, Gamma = 1.0"),
        ({"colour": 0xFFFF, "gamma": (22, 10)}, "srgb", "EXIF ColorSpace = uncalibrated, Gamma = 2.20"),
        ({"index": b"R98"}, "srgb", "EXIF InteroperabilityIndex R98 (sRGB)"),
        ({"colour": 2}, None, "EXIF ColorSpace = Adobe RGB (non-standard value 2)"),
        ({"colour": 7}, None, "EXIF ColorSpace = 0x7 (not defined by EXIF)"),
        ({}, None, "no colour-space tag"),
    ],
)
def test_exif_in_jpeg_and_tiff(tmp_path, order, fields, space, source):
    ifds = exif_ifds(order, **fields)
    (tmp_path / "a.jpg").write_bytes(jpeg_with(app1_exif(tiff_structure(order, ifds))))
    # The same Exif IFD in a one-pixel grey TIFF file.
    short = lambda v: struct.pack(order + "H", v)  # noqa: E731
    image_tags = [(256, 3, short(1)), (257, 3, short(1)), (258, 3, short(8)), (259, 3, short(1)), (262, 3, short(1))]
    image_tags += [(273, 4, "pixels"), (277, 3, short(1)), (278, 3, short(1)), (279, 4, struct.pack(order + "I", 1))]
    ifds[0] += image_tags
    (tmp_path / "a.tif").write_bytes(tiff_structure(order, ifds, pixels=b"\x80"))
    assert read_image(tmp_path / "a.tif").tolist() == [[128]]
    for name in ("a.jpg", "a.tif"):
        tag = read_color_space(tmp_path / name)
        assert (tag.space, tag.source) == (space, source), name


def test_exif_ifd_loops_and_absurd_counts_return_quickly():
    # IFD0 at 8: ExifIFD pointer, Interop pointer and next-IFD link all point at IFD0 itself.
    loop = b"II*\0" + struct.pack("<I", 8) + struct.pack("<H", 2)
    loop += struct.pack("<HHII", 0x8769, 4, 1, 8) + struct.pack("<HHII", 0xA005, 4, 1, 8) + struct.pack("<I", 8)
    assert finishes(exif_color_space, loop) is None
    # An Exif IFD claiming 65535 entries in a short buffer, and values beyond the end.
    absurd = b"MM\0*" + struct.pack(">I", 8) + struct.pack(">H", 1) + struct.pack(">HHII", 0x8769, 4, 1, 26) + bytes(4)
    absurd += struct.pack(">H", 0xFFFF) + struct.pack(">HHII", 0xA500, 5, 0x0FFFFFFF, 0xFFFFFF00)
    assert finishes(exif_color_space, absurd) is None
    for data in (b"", b"II*\0", b"XX*\0\x08\0\0\0", b"II+\0" + bytes(12), loop[:17]):
        assert finishes(exif_color_space, data) is None


# --------------------------------------------------------------------------- hostile files


def test_truncated_files_never_raise_unexpectedly(tmp_path):
    path = tmp_path / "t"
    png = png_with(chunk(b"sRGB", b"\0") + iccp(SRGB_PARA_ICC))
    write_jpeg(tmp_path / "x.jpg", np.zeros((8, 8, 3), np.uint8))
    jpeg = jpeg_with(icc_segments(LINEAR_ICC, 2))
    for data, header_end in ((png, png.index(b"IDAT") + 8), (jpeg, jpeg.index(b"\xff\xdb") + 4)):
        for cut in range(header_end):
            path.write_bytes(data[:cut])
            try:
                tag = finishes(read_color_space, path)
            except InputError:
                assert cut < 8  # only a file too short to recognise is "not an image"
                continue
            assert isinstance(tag, ColorSpaceTag)
    # Cut inside the sRGB chunk: nothing readable is left.
    path.write_bytes(png_with(chunk(b"sRGB", b"\0"))[:40])
    assert read_color_space(path).space is None


def test_random_damage_never_raises_unexpectedly(tmp_path):
    rng = np.random.default_rng(3)
    (tmp_path / "s.png").write_bytes(png_with(chunk(b"cICP", bytes([1, 13, 0, 1])) + iccp(ADOBE_ICC) + chunk(b"sRGB", b"\0")))
    exif = app1_exif(tiff_structure(">", exif_ifds(">", colour=0xFFFF, gamma=(1, 1), index=b"R98")))
    (tmp_path / "s.jpg").write_bytes(jpeg_with(exif + icc_segments(SRGB_TABLE_ICC, 2)))
    tifffile.imwrite(tmp_path / "s.tif", np.zeros((4, 4, 3), np.uint8), photometric="rgb", iccprofile=SRGB_PARA_ICC)
    for name in ("s.png", "s.jpg", "s.tif"):
        original = bytearray((tmp_path / name).read_bytes())
        for _ in range(150):
            damaged = original.copy()
            for at in rng.integers(8, min(len(original), 1500), rng.integers(1, 8)):  # past the signatures
                damaged[at] = rng.integers(0, 256)
            (tmp_path / "d").write_bytes(bytes(damaged))
            try:
                tag = finishes(read_color_space, tmp_path / "d")
            except InputError:
                assert name == "s.tif"  # tifffile may refuse a damaged TIFF outright
                continue
            assert tag.space in (None, "srgb", "linear")


def test_absurd_png_chunk_lengths(tmp_path):
    huge_iccp = struct.pack(">I", 0x7FFFFFF0) + b"iCCP" + b"name\0\0" + bytes(10)
    (tmp_path / "a.png").write_bytes(png_with(b"")[:33] + huge_iccp)
    tag = finishes(read_color_space, tmp_path / "a.png")
    assert (tag.space, tag.declared) == (None, False)
    # A length over PNG's 2**31 - 1 limit ends the chunk walk.
    (tmp_path / "b.png").write_bytes(png_with(struct.pack(">I", 0xFFFFFFFF) + b"tEXt" + chunk(b"sRGB", b"\0")))
    assert finishes(read_color_space, tmp_path / "b.png").space is None
    # A bad CRC discards the chunk, as libpng does for ancillary chunks.
    bad_crc = chunk(b"gAMA", struct.pack(">I", 100000))[:-1] + b"\0"
    (tmp_path / "c.png").write_bytes(png_with(bad_crc))
    assert "damaged PNG gAMA" in read_color_space(tmp_path / "c.png").source
    # Colour chunks of the wrong size are damaged too.
    (tmp_path / "d.png").write_bytes(png_with(chunk(b"sRGB", b"\0\0") + chunk(b"cICP", b"\x01")))
    assert read_color_space(tmp_path / "d.png").space is None


def test_iccp_zlib_bomb_is_capped(tmp_path):
    # A valid linear profile padded with zeros to 64 MiB: 64 KiB compressed.
    # Read in full it would say "linear"; capped at MAX_ICC_BYTES it is ignored.
    size = 4 * colorspace.MAX_ICC_BYTES
    head = struct.pack(">I", size) + LINEAR_ICC[4:]
    packer = zlib.compressobj(9)
    compressed = packer.compress(head)
    block = bytes(1 << 20)
    for _ in range(size // len(block)):
        compressed += packer.compress(block)
    compressed += packer.flush()
    assert len(compressed) < 200_000
    (tmp_path / "bomb.png").write_bytes(png_with(chunk(b"iCCP", b"bomb\0\0" + compressed) + chunk(b"gAMA", struct.pack(">I", 45455))))
    tracemalloc.start()
    try:
        tag = finishes(read_color_space, tmp_path / "bomb.png")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2 * colorspace.MAX_ICC_BYTES + (4 << 20)
    assert (tag.space, tag.source) == ("srgb", "PNG gAMA 0.45455")  # falls back to the next chunk
    # Without the fallback chunk, untagged.
    (tmp_path / "bomb2.png").write_bytes(png_with(chunk(b"iCCP", b"bomb\0\0" + compressed)))
    tag = finishes(read_color_space, tmp_path / "bomb2.png")
    assert (tag.space, tag.declared) == (None, False)
    # Damaged zlib data and unknown compression methods are ignored the same way.
    for payload in (b"x\0\0" + b"not zlib", b"x\0\x01" + zlib.compress(LINEAR_ICC), b"\0\0" + zlib.compress(LINEAR_ICC)):
        (tmp_path / "z.png").write_bytes(png_with(chunk(b"iCCP", payload)))
        assert read_color_space(tmp_path / "z.png").space is None


def test_damaged_jpeg_segments(tmp_path):
    base = jpeg_with(b"")
    # An APP1 whose length runs past the end of the file.
    (tmp_path / "a.jpg").write_bytes(base[:2] + b"\xff\xe1\xff\xf0Exif\0\0II*\0")
    assert finishes(read_color_space, tmp_path / "a.jpg").space is None
    # Garbage where a marker should be, and a zero segment length.
    (tmp_path / "b.jpg").write_bytes(base[:2] + b"\x00\x01" + base[2:])
    assert read_color_space(tmp_path / "b.jpg").space is None
    (tmp_path / "c.jpg").write_bytes(base[:2] + b"\xff\xe1\x00\x00" + base[2:])
    assert read_color_space(tmp_path / "c.jpg").space is None
    # EXIF after the start of scan is not metadata.
    sos = base.index(b"\xff\xda")
    (tmp_path / "d.jpg").write_bytes(base[:sos] + base[sos:-2] + app1_exif(tiff_structure("<", exif_ifds("<", 1))) + base[-2:])
    assert read_color_space(tmp_path / "d.jpg").space is None


def test_files_that_are_not_images(tmp_path):
    (tmp_path / "notes.png").write_text("not an image at all")
    (tmp_path / "empty.jpg").write_bytes(b"")
    (tmp_path / "bad.tif").write_bytes(b"II*\0" + b"\xff" * 40)
    for name in ("notes.png", "empty.jpg", "missing.png", "bad.tif"):
        with pytest.raises(InputError):
            read_color_space(tmp_path / name)
    with pytest.raises(InputError, match="not found"):
        read_color_space(tmp_path)


def test_untagged_tiff(tmp_path):
    tifffile.imwrite(tmp_path / "a.tif", np.zeros((3, 3), np.uint16))
    tag = read_color_space(tmp_path / "a.tif")
    assert tag == ColorSpaceTag(None, "no colour-space tag", None, declared=False)


def test_many_segments_are_skipped_without_reading_them(tmp_path):
    # Thousands of XMP-like APP1 segments before the EXIF one: skipped by seeking.
    xmp = segment(0xE1, b"http://ns.adobe.com/xap/1.0/\0" + bytes(60_000))
    exif = app1_exif(tiff_structure("<", exif_ifds("<", colour=1)))
    (tmp_path / "a.jpg").write_bytes(jpeg_with(xmp * 2000 + exif))
    assert finishes(read_color_space, tmp_path / "a.jpg").space == "srgb"
    # A repeated colour chunk is read once: the first one counts (PNG allows one).
    twice = chunk(b"gAMA", struct.pack(">I", 100000)) + chunk(b"gAMA", struct.pack(">I", 45455))
    (tmp_path / "a.png").write_bytes(png_with(twice))
    assert read_color_space(tmp_path / "a.png").space == "linear"
