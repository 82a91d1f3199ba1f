"""Zip archives for upload tests: good ones from capture folders, and hostile ones built byte by byte."""

from __future__ import annotations

import stat
import struct
import zipfile
import zlib
from pathlib import Path

MiB = 1 << 20


def zip_capture(folder: Path, archive: Path, *, top: str | None = "capture", extra: dict[str, bytes] | None = None,
                skip: tuple[str, ...] = ()) -> Path:
    """Zip the top-level files of a capture folder (not its truth/ folder), inside ``top`` or at the root."""
    prefix = f"{top}/" if top else ""
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(p for p in Path(folder).iterdir() if p.is_file() and p.name not in skip):
            zf.write(path, prefix + path.name)
        for name, data in (extra or {}).items():
            zf.writestr(prefix + name if "/" not in name else name, data)
    return archive


def png_header_only(width: int, height: int) -> bytes:
    """A PNG whose header claims width x height, with a tiny (wrong) body and a proper end."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", width, height, 16, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\x00" * 16)) + chunk(b"IEND", b"")


def zip_entries(archive: Path, entries: dict[str, bytes], *, symlinks: dict[str, str] | None = None) -> Path:
    """A zip of the given entries (names used exactly as given) and symbolic-link entries."""
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in entries.items():
            info = zipfile.ZipInfo(name)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (stat.S_IFREG | 0o644) << 16
            zf.writestr(info, data)
        for name, target in (symlinks or {}).items():
            info = zipfile.ZipInfo(name)
            info.create_system = 3
            info.external_attr = (stat.S_IFLNK | 0o777) << 16
            zf.writestr(info, target)
    return archive


def _central_directory(data: bytes) -> tuple[int, int]:
    """(offset of the central directory, entry count) from the end record."""
    end = data.rindex(b"PK\x05\x06")
    count, _size, offset = struct.unpack("<HII", data[end + 10 : end + 20])
    return offset, count


def patch_entry(archive: Path, index: int, *, set_flags: int = 0, file_size: int | None = None,
                header_offset_of: int | None = None) -> Path:
    """Rewrite fields of one central-directory entry (and its local header's flags) in place."""
    data = bytearray(archive.read_bytes())
    pos, count = _central_directory(bytes(data))
    offsets = []
    for _ in range(count):
        assert data[pos : pos + 4] == b"PK\x01\x02"
        name_len, extra_len, comment_len = struct.unpack("<HHH", data[pos + 28 : pos + 34])
        offsets.append((pos, struct.unpack("<I", data[pos + 42 : pos + 46])[0]))
        pos += 46 + name_len + extra_len + comment_len
    central, local = offsets[index]
    if set_flags:
        flags = struct.unpack("<H", data[central + 8 : central + 10])[0] | set_flags
        data[central + 8 : central + 10] = struct.pack("<H", flags)
        data[local + 6 : local + 8] = struct.pack("<H", flags)
    if file_size is not None:
        data[central + 24 : central + 28] = struct.pack("<I", file_size)
    if header_offset_of is not None:
        data[central + 42 : central + 46] = struct.pack("<I", offsets[header_offset_of][1])
    archive.write_bytes(bytes(data))
    return archive


def zeros_bomb(archive: Path, *, name: str = "capture/img_00.png", size: int = 1 << 30,
               others: dict[str, bytes] | None = None) -> Path:
    """A zip whose one entry is ``size`` bytes of zeros deflated to about size / 1000.

    The deflate stream is one compressed MiB of zeros (ending in a full flush,
    so it stands alone) repeated, then a final empty block: fast to build and
    never held in memory expanded.  Declared sizes are honest.
    """
    assert size % MiB == 0 and size < 1 << 32
    zero = bytes(MiB)
    compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = compressor.compress(zero) + compressor.flush(zlib.Z_FULL_FLUSH)
    final = zlib.compressobj(9, zlib.DEFLATED, -15).flush(zlib.Z_FINISH)
    count = size // MiB
    crc = 0
    for _ in range(count):
        crc = zlib.crc32(zero, crc)
    compressed_size = len(block) * count + len(final)
    encoded = name.encode()
    local = struct.pack("<4sHHHHHIIIHH", b"PK\x03\x04", 20, 0, 8, 0, 0x21, crc, compressed_size, size, len(encoded), 0)
    with open(archive, "wb") as out:
        out.write(local + encoded)
        for _ in range(count):
            out.write(block)
        out.write(final)
        entries = [(encoded, crc, compressed_size, size, 0)]
        # Small honest entries after the bomb (stored).
        for other, data in (others or {}).items():
            offset = out.tell()
            other_name = other.encode()
            other_crc = zlib.crc32(data)
            out.write(struct.pack("<4sHHHHHIIIHH", b"PK\x03\x04", 20, 0, 0, 0, 0x21, other_crc, len(data), len(data),
                                  len(other_name), 0) + other_name + data)
            entries.append((other_name, other_crc, len(data), len(data), offset))
        start = out.tell()
        for entry_name, entry_crc, csize, usize, offset in entries:
            method = 8 if entry_name == encoded else 0
            out.write(struct.pack("<4sHHHHHHIIIHHHHHII", b"PK\x01\x02", 0x0314, 20, 0, method, 0, 0x21, entry_crc, csize,
                                  usize, len(entry_name), 0, 0, 0, 0, (stat.S_IFREG | 0o644) << 16, offset) + entry_name)
        end = out.tell()
        out.write(struct.pack("<4sHHHHIIH", b"PK\x05\x06", 0, 0, len(entries), len(entries), end - start, start, 0))
    return archive
