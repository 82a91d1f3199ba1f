"""Uploaded capture folders: a zip archive checked entry by entry, then unpacked.

An upload is untrusted.  :func:`extract_capture_zip` refuses, with a message
that says what to fix, anything that is not a plain zip of one capture folder:

* not a zip, encrypted entries, compression methods other than stored,
  deflate, bzip2 and LZMA;
* entry names that are absolute, hold ``..``, a drive letter, a backslash,
  control characters, that are longer than :data:`MAX_NAME_BYTES` per
  component or :data:`MAX_ENTRY_NAME_BYTES` in all (UTF-8), or that repeat
  (case-insensitively) another entry;
  symbolic links and other special files (from the Unix mode in
  ``external_attr``); entries whose data overlaps another's;
* zip bombs: a declared expanded size over :attr:`UploadLimits.max_expanded_bytes`
  or an entry expanding more than :attr:`UploadLimits.max_ratio` times its
  compressed size; the same limits are enforced again on the bytes actually
  written, since declared sizes can lie;
* too many entries or images, files that are neither images nor capture files
  (the allowed names are :data:`IMAGE_SUFFIXES`, :data:`CAPTURE_FILES`,
  ``*.lp`` and small notes: ``*.txt``, ``*.md``, ``*.json``, ``README``),
  files in sub-folders of the capture folder;
* images whose header claims more than :attr:`UploadLimits.max_pixels`
  (read with :func:`selvedge.maps.io.probe_image`, nothing is decoded), or
  that are not the image their name says.

The archive may hold the capture's files at its root or inside one top
folder.  macOS's ``__MACOSX/`` resource forks and ``.DS_Store`` files are
skipped.  On any failure nothing is left in the destination.

The checks of the central directory (:func:`check_entries`) and of each entry
as it is unpacked (:func:`_extract_entry`, :func:`_check_image`) hold for
any untrusted zip and are shared with the imports of map bundles and U3MA
archives (:mod:`selvedge.interchange`); their messages name the entry and the fix
without assuming the zip is a capture.
"""

from __future__ import annotations

import os
import re
import shutil
import stat
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import BinaryIO

from selvedge.errors import InputError
from selvedge.maps.io import probe_image

MiB = 1 << 20

#: Image files a capture folder may hold (photographs and the mask).
IMAGE_SUFFIXES = frozenset({".png", ".jpg", ".jpeg", ".tif", ".tiff"})
#: Capture description files, by exact (case-insensitive) name.
#: A light calibration travels inside an uploaded capture as calib.toml or calibration.toml (with its
#: flat-field TIFFs, which are images).
CAPTURE_FILES = frozenset({
    "capture.toml", "filenames.txt", "light_directions.txt", "light_intensities.txt", "calib.toml", "calibration.toml",
})
#: Small text files that may ride along (notes, exported metadata).
NOTE_SUFFIXES = frozenset({".txt", ".md", ".json", ".lp"})
NOTE_NAMES = frozenset({"readme", "license", "notes"})
#: Skipped without complaint: what macOS and Windows add when zipping a folder.
JUNK_NAMES = frozenset({".ds_store", "thumbs.db", "desktop.ini"})
JUNK_FOLDERS = frozenset({"__macosx"})
#: Compression methods read: stored, deflate, bzip2, LZMA.
COMPRESSION_METHODS = {zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED, zipfile.ZIP_BZIP2, zipfile.ZIP_LZMA}
#: Entries smaller than this are not held to the compression-ratio limit (a
#: short text file of spaces compresses very well and harms nobody).
RATIO_FLOOR_BYTES = 1 * MiB
#: Bytes (UTF-8) of one component of an entry name: a file or folder name, as file systems allow (NAME_MAX).
MAX_NAME_BYTES = 255
#: Bytes (UTF-8) of a whole entry name (a capture nests two levels, a U3MA a few).
MAX_ENTRY_NAME_BYTES = 1024

_DRIVE = re.compile(r"^[A-Za-z]:")
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


@dataclass(frozen=True)
class UploadLimits:
    """What one uploaded capture zip may hold."""

    #: The zip file itself, bytes.
    max_bytes: int = 512 * MiB
    #: Entries in the archive (files and folders).
    max_entries: int = 200
    #: Image files (photographs and mask).
    max_images: int = 64
    #: Pixels per image, from its header.
    max_pixels: int = 100_000_000
    #: All entries expanded, bytes.
    max_expanded_bytes: int = 4096 * MiB
    #: Expanded / compressed size of one entry (above :data:`RATIO_FLOOR_BYTES`).
    max_ratio: float = 200.0
    #: Each non-image file (capture.toml, light files, notes), bytes.
    max_text_bytes: int = 1 * MiB

    def __post_init__(self) -> None:
        for name in ("max_bytes", "max_entries", "max_images", "max_pixels", "max_expanded_bytes", "max_text_bytes"):
            if getattr(self, name) < 1:
                raise ValueError(f"UploadLimits.{name} must be at least 1")
        if not self.max_ratio > 1:
            raise ValueError("UploadLimits.max_ratio must be greater than 1")


@dataclass(frozen=True)
class _Entry:
    info: zipfile.ZipInfo
    parts: tuple[str, ...]  # path components inside the archive
    kind: str  # "image" or "text"


def _size(n: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} GiB"  # pragma: no cover


def _display(name: str) -> str:
    """An entry name safe to put in a message (control characters escaped, length capped)."""
    shown = _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", name)
    return shown if len(shown) <= 120 else shown[:117] + "..."


def _check_name(name: str) -> tuple[str, ...]:
    """The entry's path components, or InputError when the name could escape the destination."""
    shown = _display(name)
    if not name or _CONTROL.search(name):
        raise InputError(f"zip entry {shown!r} has control characters in its name; rename it")
    if "\\" in name:
        raise InputError(f"zip entry {shown!r} has a backslash in its name; re-create the zip with '/' separators")
    if name.startswith("/") or _DRIVE.match(name):
        raise InputError(f"zip entry {shown!r} has an absolute path; re-create the zip with relative paths")
    size = len(name.encode("utf-8", "surrogatepass"))
    if size > MAX_ENTRY_NAME_BYTES:
        raise InputError(f"zip entry {shown!r} has a name of {size:,} bytes; entry names may be at most "
                         f"{MAX_ENTRY_NAME_BYTES:,} bytes, shorten it")
    parts = tuple(p for p in name.rstrip("/").split("/"))
    for part in parts:
        size = len(part.encode("utf-8", "surrogatepass"))
        if size > MAX_NAME_BYTES:
            raise InputError(f"zip entry {shown!r} has a file or folder name of {size:,} bytes; names may be at "
                             f"most {MAX_NAME_BYTES} bytes (UTF-8), rename it")
    if any(p == ".." for p in parts):
        raise InputError(f"zip entry {shown!r} points outside the archive ('..'); remove it")
    if any(p in ("", ".") for p in parts):
        raise InputError(f"zip entry {shown!r} has an empty or '.' path component; re-create the zip")
    if any(_DRIVE.match(p) for p in parts):
        raise InputError(f"zip entry {shown!r} holds a drive letter; re-create the zip with relative paths")
    return parts


def _check_file_type(info: zipfile.ZipInfo) -> None:
    """Only regular files and folders: symbolic links and devices are refused (Unix mode bits)."""
    mode = info.external_attr >> 16
    if not mode:
        return  # no Unix mode recorded (e.g. zipped on Windows): a plain file or folder
    kind = stat.S_IFMT(mode)
    if kind == stat.S_IFLNK:
        raise InputError(f"zip entry {_display(info.filename)!r} is a symbolic link; zip the file it points to instead")
    if kind not in (0, stat.S_IFREG, stat.S_IFDIR):
        raise InputError(f"zip entry {_display(info.filename)!r} is not a regular file; remove it")


def _classify(parts: tuple[str, ...], info: zipfile.ZipInfo, limits: UploadLimits) -> str:
    base = parts[-1]
    lower = base.lower()
    suffix = PurePosixPath(lower).suffix
    if suffix in IMAGE_SUFFIXES:
        return "image"
    if lower in CAPTURE_FILES or suffix in NOTE_SUFFIXES or PurePosixPath(lower).stem in NOTE_NAMES:
        if info.file_size > limits.max_text_bytes:
            raise InputError(
                f"zip entry {_display(info.filename)!r} is {_size(info.file_size)}; text files may be at most "
                f"{_size(limits.max_text_bytes)}"
            )
        return "text"
    raise InputError(
        f"zip entry {_display(info.filename)!r} is not an image or a capture file; a capture zip holds images "
        "(.png .jpg .jpeg .tif .tiff), capture.toml, calib.toml, filenames.txt, light_directions.txt, light_intensities.txt, "
        "*.lp and small notes (.txt .md .json); remove it"
    )


def _is_junk(parts: tuple[str, ...]) -> bool:
    return parts[0].lower() in JUNK_FOLDERS or parts[-1].lower() in JUNK_NAMES or parts[-1].startswith("._")


def _check_overlaps(infos: list[zipfile.ZipInfo], central_directory: int) -> None:
    """Refuse entries whose compressed data overlaps another's or the central directory.

    That is the 'overlapping files' zip bomb, and also bounds every declared
    compressed size by the archive's real layout, so the ratio checks hold.
    """
    ordered = sorted(infos, key=lambda i: i.header_offset)
    for k, entry in enumerate(ordered):
        encoding = "utf-8" if entry.flag_bits & 0x800 else "cp437"
        name_bytes = len(entry.orig_filename.encode(encoding, "replace"))
        # Local header (30 bytes + name) and data: a lower bound of where the next entry may start.
        end = entry.header_offset + 30 + name_bytes + entry.compress_size
        following = ordered[k + 1] if k + 1 < len(ordered) else None
        if following is not None and following.header_offset < end:
            raise InputError(
                f"zip entries {_display(entry.filename)!r} and {_display(following.filename)!r} overlap; "
                "this is not a normal zip archive (re-create it)"
            )
        if following is None and end > central_directory:
            raise InputError(
                f"zip entry {_display(entry.filename)!r} declares more data than the archive holds; re-create the zip"
            )


def _check_entry(info: zipfile.ZipInfo, seen: dict[str, str]) -> tuple[str, ...]:
    """One central-directory entry: a safe name not seen before (``seen``, case-insensitive, is updated),
    a regular file or folder, not encrypted, a compression method we read.  Returns its path components."""
    parts = _check_name(info.filename)
    key = "/".join(parts).casefold()
    if key in seen:
        raise InputError(
            f"zip entry {_display(info.filename)!r} appears twice (as {_display(seen[key])!r}); "
            "keep one copy"
        )
    seen[key] = info.filename
    _check_file_type(info)
    if info.flag_bits & 0x1:
        raise InputError(f"zip entry {_display(info.filename)!r} is encrypted; re-create the zip without encryption")
    if info.compress_type not in COMPRESSION_METHODS:
        raise InputError(
            f"zip entry {_display(info.filename)!r} uses compression method {info.compress_type}; "
            "re-create the zip with standard (deflate) compression"
        )
    return parts


def _check_expansion(
    info: zipfile.ZipInfo,
    declared_so_far: int,
    limits: UploadLimits,
    *,
    smaller: str = "upload a smaller capture",
    real: str = "upload the real capture files",
) -> int:
    """Zip-bomb checks from an entry's declared sizes: the running total of expanded bytes (returned,
    ``info.file_size`` added) and the entry's expansion ratio.  ``smaller`` and ``real`` end the two
    messages with what to do instead."""
    declared = declared_so_far + info.file_size
    if declared > limits.max_expanded_bytes:
        raise InputError(f"the zip expands to more than {_size(limits.max_expanded_bytes)}; {smaller}")
    if info.file_size > RATIO_FLOOR_BYTES and info.file_size > limits.max_ratio * max(info.compress_size, 1):
        raise InputError(
            f"zip entry {_display(info.filename)!r} expands {info.file_size / max(info.compress_size, 1):.0f} "
            f"times (limit {limits.max_ratio:g}); this looks like a zip bomb, {real}"
        )
    return declared


def check_entries(
    archive: zipfile.ZipFile,
    limits: UploadLimits,
    *,
    classify: Callable[[tuple[str, ...], zipfile.ZipInfo], str],
    empty: str,
    what: str = "zip",
    too_many: str = "",
    smaller: str = "upload a smaller capture",
    real: str = "upload the real capture files",
) -> list[_Entry]:
    """Every entry of an untrusted zip checked from its central directory (count, names, type, encryption,
    compression, declared sizes and ratios, overlaps); returns its files, folders and OS junk left out.

    ``classify(parts, info)`` names each file's kind ("image" or "text") or raises for a file that does not
    belong; ``what`` names the archive in messages, ``too_many`` and ``empty`` end the messages for too many
    entries and for no files, ``smaller`` and ``real`` those of the size checks.
    """
    infos = archive.infolist()
    if len(infos) > limits.max_entries:
        raise InputError(f"the {what} holds {len(infos)} entries; the limit is {limits.max_entries}{too_many}")
    seen: dict[str, str] = {}
    entries: list[_Entry] = []
    declared = 0
    for info in infos:
        parts = _check_entry(info, seen)
        if info.is_dir() or _is_junk(parts):
            continue
        declared = _check_expansion(info, declared, limits, smaller=smaller, real=real)
        entries.append(_Entry(info, parts, classify(parts, info)))
    if not entries:
        raise InputError(f"the {what} holds no files; {empty}")
    _check_overlaps([e.info for e in entries], archive.start_dir)
    return entries


def _plan(archive: zipfile.ZipFile, limits: UploadLimits) -> tuple[list[_Entry], str | None]:
    """Check every entry from the central directory; return the files to extract and the top folder (if any)."""
    entries = check_entries(
        archive, limits, classify=lambda parts, info: _classify(parts, info, limits),
        too_many=" (zip only the capture folder)",
        empty="zip the capture folder (images and capture.toml or light files)",
    )

    # The capture folder: the root, or one top folder holding everything.
    tops = {e.parts[0] for e in entries}
    top = None
    if len(tops) == 1 and all(len(e.parts) > 1 for e in entries):
        top = next(iter(tops))
    depth = 1 if top is None else 2
    for entry in entries:
        if len(entry.parts) != depth:
            raise InputError(
                f"zip entry {_display(entry.info.filename)!r} is in a sub-folder; a capture zip holds the capture's "
                "files at its top level or inside one folder"
            )
    images = sum(1 for e in entries if e.kind == "image")
    if images > limits.max_images:
        raise InputError(f"the zip holds {images} images; the limit is {limits.max_images}, leave the others out")
    return entries, top


def _safe_folder_name(name: str | None) -> str:
    """A folder name from an untrusted name: its last component, no control characters, not hidden."""
    last = re.split(r"[/\\]", name or "")[-1]
    cleaned = _CONTROL.sub("", last).strip(" .")
    while len(cleaned.encode("utf-8")) > 200:
        cleaned = cleaned[:-1]
    return cleaned or "capture"


def _extract_entry(
    archive: zipfile.ZipFile,
    entry: _Entry,
    target: Path,
    limits: UploadLimits,
    written_so_far: int,
    *,
    smaller: str = "upload a smaller capture",
    real: str = "upload the real capture files",
) -> int:
    """Copy one entry to ``target`` counting the bytes actually produced; returns how many.

    The declared sizes can lie, so the limits are enforced again on the bytes written; ``smaller``
    and ``real`` end the size and zip-bomb messages as in :func:`_check_expansion`.
    """
    info = entry.info
    shown = _display(info.filename)
    written = 0
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(target, flags, 0o644)
        with os.fdopen(fd, "wb") as out, archive.open(info) as source:
            while chunk := source.read(MiB):
                written += len(chunk)
                if written > info.file_size:
                    raise InputError(f"zip entry {shown!r} holds more data than it declares; re-create the zip")
                if written_so_far + written > limits.max_expanded_bytes:
                    raise InputError(f"the zip expands to more than {_size(limits.max_expanded_bytes)}; {smaller}")
                if written > RATIO_FLOOR_BYTES and written > limits.max_ratio * max(info.compress_size, 1):
                    raise InputError(
                        f"zip entry {shown!r} expands more than {limits.max_ratio:g} times; this looks like a zip "
                        f"bomb, {real}"
                    )
                if entry.kind == "text" and written > limits.max_text_bytes:
                    raise InputError(
                        f"zip entry {shown!r} is over {_size(limits.max_text_bytes)}; text files must be small"
                    )
                out.write(chunk)
    except InputError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError, ValueError) as exc:
        raise InputError(f"zip entry {shown!r} is damaged ({exc}); re-create the zip") from None
    except OSError as exc:
        raise InputError(f"zip entry {shown!r} cannot be unpacked ({exc.strerror or exc}); re-create the zip") from None
    if written != info.file_size:
        raise InputError(f"zip entry {shown!r} is shorter than it declares; re-create the zip")
    return written


def _check_image(path: Path, entry: _Entry, limits: UploadLimits) -> None:
    shown = _display(entry.info.filename)
    try:
        info = probe_image(path)
    except InputError as exc:
        message = str(exc).replace(str(path), repr(shown))
        raise InputError(f"zip entry {message}") from None
    if info.pixels > limits.max_pixels:
        raise InputError(
            f"zip entry {shown!r} is {info.width}x{info.height} = {info.pixels:,} pixels, over the limit of "
            f"{limits.max_pixels:,}; upload smaller images"
        )


def extract_capture_zip(
    source: Path | BinaryIO,
    destination: Path,
    *,
    limits: UploadLimits,
    folder_name: str | None = None,
) -> Path:
    """Check and unpack a zip of one capture folder; returns the capture folder inside ``destination``.

    Parameters
    ----------
    source : Path or binary file
        The archive (a path, or a seekable binary file object).
    destination : Path
        Folder to unpack into (created if missing).  The capture folder is
        ``destination/<top folder of the zip>`` or, when the zip holds its
        files at the root, ``destination/<folder_name>``.
    limits : UploadLimits
    folder_name : str, optional
        Name of the folder for a zip with its files at the root (it becomes the
        sample's default name); default the archive's file name without
        ``.zip``, else ``capture``.

    Raises
    ------
    InputError
        Anything that makes the archive unsafe or not a capture (see the module
        docstring); nothing is left in ``destination``.
    """
    destination = Path(destination)
    if isinstance(source, (str, os.PathLike)):
        source = Path(source)
        if not source.is_file():
            raise InputError(f"{source}: file not found")
        if source.stat().st_size > limits.max_bytes:
            raise InputError(
                f"the zip is {_size(source.stat().st_size)}; uploads may be at most {_size(limits.max_bytes)}"
            )
        if folder_name is None:
            folder_name = source.name[:-4] if source.name.lower().endswith(".zip") else source.stem
    else:
        try:
            size = source.seek(0, os.SEEK_END)
            source.seek(0)
        except (AttributeError, OSError, ValueError):
            raise InputError("the upload cannot be read as a file; send the zip as a file") from None
        if size > limits.max_bytes:
            raise InputError(f"the zip is {_size(size)}; uploads may be at most {_size(limits.max_bytes)}")
    try:
        archive = zipfile.ZipFile(source)
    except zipfile.LargeZipFile:
        raise InputError("the zip needs ZIP64 extensions that are not enabled; re-create it") from None
    except (zipfile.BadZipFile, EOFError, OSError, ValueError):
        raise InputError("the upload is not a zip archive; zip the capture folder and upload the .zip file") from None

    created_destination = not destination.exists()
    capture: Path | None = None
    try:
        with archive:
            entries, top = _plan(archive, limits)
            name = _safe_folder_name(top if top is not None else folder_name)
            destination.mkdir(parents=True, exist_ok=True)
            capture = destination / name
            if capture.exists() or capture.is_symlink():
                capture = None  # not ours: never removed
                raise InputError(f"{destination / name} already exists; unpack into an empty folder")
            capture.mkdir()
            written = 0
            for entry in entries:
                target = capture / entry.parts[-1]
                if target.parent != capture:  # pragma: no cover - names were checked component by component
                    raise InputError(f"zip entry {_display(entry.info.filename)!r} has an unsafe name")
                written += _extract_entry(archive, entry, target, limits, written)
                if entry.kind == "image":
                    _check_image(target, entry, limits)
    except BaseException:
        if capture is not None:
            shutil.rmtree(capture, ignore_errors=True)
        if created_destination:
            shutil.rmtree(destination, ignore_errors=True)
        raise
    return capture
