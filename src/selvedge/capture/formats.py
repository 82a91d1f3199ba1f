"""Capture folders: the project's ``capture.toml``, DiLiGenT and ``.lp`` layouts.

Each reader turns a folder into a :class:`CaptureSpec` (file paths, light
vectors, intensities, options); nothing is decoded here.  When a folder holds
more than one layout, ``capture.toml`` wins, then DiLiGenT, then ``.lp``.

``.lp`` files (RTIBuilder, Relight) hold a count line, then one
``filename x y z`` line per image: the vector toward the light in a frame
with x to the image's right, y to its top and z toward the camera, the same
frame as ours.  Vectors need not be unit length (positions on a dome are
normalised to directions).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.errors import InputError

FORMAT_TOML = "capture.toml"
FORMAT_DILIGENT = "diligent"
FORMAT_LP = "lp"

TOML_KEYS = {"version", "pixel_size_mm", "color_space", "mask", "saturation", "metadata", "image"}
IMAGE_KEYS = {"file", "tilt", "slant", "direction", "intensity"}


@dataclass(frozen=True)
class CaptureSpec:
    """What a capture folder declares: images, their lights, and options."""

    folder: Path
    format: str
    images: tuple[Path, ...]
    directions: np.ndarray  # (K, 3) as given, not yet validated
    intensities: np.ndarray | None = None  # (K, 3) per-image light colour/intensity
    mask: Path | None = None
    pixel_size_mm: float | None = None
    color_space: str = "linear"
    saturation: float | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [path.name for path in self.images]


def detect_format(folder: Path) -> str:
    """Which layout a folder holds, by the precedence capture.toml > DiLiGenT > .lp."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a folder; give the folder that holds the capture")
    if (folder / "capture.toml").is_file():
        return FORMAT_TOML
    if (folder / "light_directions.txt").is_file() or (folder / "filenames.txt").is_file():
        return FORMAT_DILIGENT
    if sorted(folder.glob("*.lp")):
        return FORMAT_LP
    raise InputError(
        f"{folder}: no capture.toml, DiLiGenT files (filenames.txt, light_directions.txt) or .lp file; "
        "add one that lists the images and their lights"
    )


def read_capture_folder(folder: Path) -> CaptureSpec:
    """Read a capture folder in whichever layout it holds (see :func:`detect_format`)."""
    folder = Path(folder)
    kind = detect_format(folder)
    reader = {FORMAT_TOML: read_capture_toml, FORMAT_DILIGENT: read_diligent, FORMAT_LP: read_lp}[kind]
    return reader(folder)


def _image_path(folder: Path, name: str, source: str) -> Path:
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{source}: an image entry has no file name")
    path = (folder / name.strip()).resolve()
    if not path.is_relative_to(folder.resolve()):
        raise InputError(f"{source}: image {name!r} lies outside the capture folder")
    if not path.is_file():
        raise InputError(f"{source}: image {name!r} not found in {folder}")
    return path


def _number(value: Any, what: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{source}: {what} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(f"{source}: {what} must be finite, got {value!r}")
    return float(value)


def _intensity(value: Any, what: str, source: str) -> np.ndarray:
    if isinstance(value, list):
        if len(value) != 3:
            raise InputError(f"{source}: {what} must be a number or [r, g, b], got {len(value)} values")
        rgb = np.array([_number(v, what, source) for v in value])
    else:
        rgb = np.full(3, _number(value, what, source))
    if np.any(rgb <= 0):
        raise InputError(f"{source}: {what} must be positive, got {value!r}")
    return rgb


def read_capture_toml(folder: Path) -> CaptureSpec:
    """Read the project's own ``capture.toml`` (documented in README)."""
    folder = Path(folder)
    path = folder / "capture.toml"
    source = str(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{source}: not valid TOML ({exc})") from None
    unknown = set(doc) - TOML_KEYS
    if unknown:
        raise InputError(f"{source}: unknown key(s) {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(TOML_KEYS))}")
    version = doc.get("version", 1)
    if version != 1:
        raise InputError(f"{source}: version {version!r} is not supported (this Selvedge reads version 1)")
    entries = doc.get("image")
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{source}: no [[image]] entries; add one per photograph with its light")
    images, directions, intensities = [], [], []
    any_intensity = False
    for k, entry in enumerate(entries, start=1):
        where = f"{source}: image {k}"
        if not isinstance(entry, dict):
            raise InputError(f"{where} is not a table")
        extra = set(entry) - IMAGE_KEYS
        if extra:
            raise InputError(f"{where}: unknown key(s) {', '.join(sorted(extra))}")
        images.append(_image_path(folder, entry.get("file", ""), where))
        has_angles = "tilt" in entry or "slant" in entry
        if has_angles and "direction" in entry:
            raise InputError(f"{where}: give either tilt/slant or direction, not both")
        if has_angles:
            if "tilt" not in entry or "slant" not in entry:
                raise InputError(f"{where}: tilt and slant go together; give both")
            tilt = _number(entry["tilt"], "tilt", where)
            slant = _number(entry["slant"], "slant", where)
            directions.append(direction_from_tilt_slant(tilt, slant))
        elif "direction" in entry:
            vector = entry["direction"]
            if not isinstance(vector, list) or len(vector) != 3:
                raise InputError(f"{where}: direction must be [x, y, z]")
            directions.append(np.array([_number(v, "direction", where) for v in vector]))
        else:
            raise InputError(f"{where}: no light; give tilt and slant (degrees) or direction = [x, y, z]")
        if "intensity" in entry:
            any_intensity = True
            intensities.append(_intensity(entry["intensity"], "intensity", where))
        else:
            intensities.append(np.ones(3))
    color_space = doc.get("color_space", "linear")
    if color_space not in ("linear", "srgb"):
        raise InputError(f"{source}: color_space must be \"linear\" or \"srgb\", got {color_space!r}")
    pixel_size = doc.get("pixel_size_mm")
    if pixel_size is not None:
        pixel_size = _number(pixel_size, "pixel_size_mm", source)
        if pixel_size <= 0:
            raise InputError(f"{source}: pixel_size_mm must be positive, got {pixel_size}")
    saturation = doc.get("saturation")
    if saturation is not None:
        saturation = _number(saturation, "saturation", source)
        if not 0 < saturation <= 1:
            raise InputError(f"{source}: saturation is a fraction of full scale in (0, 1], got {saturation}")
    mask = doc.get("mask")
    metadata = doc.get("metadata", {})
    if not isinstance(metadata, dict):
        raise InputError(f"{source}: [metadata] must be a table")
    return CaptureSpec(
        folder=folder,
        format=FORMAT_TOML,
        images=tuple(images),
        directions=np.array(directions, dtype=np.float64),
        intensities=np.array(intensities) if any_intensity else None,
        mask=_image_path(folder, mask, f"{source}: mask") if mask is not None else None,
        pixel_size_mm=pixel_size,
        color_space=color_space,
        saturation=saturation,
        metadata=dict(metadata),
    )


def read_number_rows(path: Path, columns: int) -> np.ndarray:
    """Rows of ``columns`` numbers from a text file (blank lines and # comments skipped)."""
    rows = []
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.replace(",", " ").split()
        if len(parts) != columns:
            raise InputError(f"{path}:{number}: expected {columns} numbers, got {len(parts)}")
        try:
            rows.append([float(v) for v in parts])
        except ValueError:
            raise InputError(f"{path}:{number}: {line!r} is not {columns} numbers") from None
    return np.array(rows, dtype=np.float64).reshape(-1, columns)


def read_diligent(folder: Path) -> CaptureSpec:
    """Read the DiLiGenT layout: filenames.txt, light_directions.txt,
    optional light_intensities.txt (observations are divided by them) and mask.png."""
    folder = Path(folder)
    names_file = folder / "filenames.txt"
    lights_file = folder / "light_directions.txt"
    for needed in (names_file, lights_file):
        if not needed.is_file():
            raise InputError(f"{folder}: DiLiGenT layout needs {needed.name}; add it")
    names = [n.strip() for n in names_file.read_text(encoding="utf-8").splitlines() if n.strip()]
    directions = read_number_rows(lights_file, 3)
    if len(names) != len(directions):
        raise InputError(
            f"{folder}: {len(names)} images in filenames.txt but {len(directions)} lights in "
            "light_directions.txt; give one light per image"
        )
    intensities = None
    intensity_file = folder / "light_intensities.txt"
    if intensity_file.is_file():
        intensities = read_number_rows(intensity_file, 3)
        if len(intensities) != len(names):
            raise InputError(
                f"{intensity_file}: {len(intensities)} rows for {len(names)} images; give one per image"
            )
        if np.any(~np.isfinite(intensities)) or np.any(intensities <= 0):
            raise InputError(f"{intensity_file}: intensities must be positive numbers")
    mask = folder / "mask.png"
    return CaptureSpec(
        folder=folder,
        format=FORMAT_DILIGENT,
        images=tuple(_image_path(folder, n, str(names_file)) for n in names),
        directions=directions,
        intensities=intensities,
        mask=mask if mask.is_file() else None,
    )


def read_lp(folder: Path) -> CaptureSpec:
    """Read an RTIBuilder / Relight ``.lp`` light-position file (the first, by name)."""
    folder = Path(folder)
    candidates = sorted(folder.glob("*.lp"))
    if not candidates:
        raise InputError(f"{folder}: no .lp file")
    return read_lp_file(candidates[0])


def read_lp_file(path: Path) -> CaptureSpec:
    """Read one ``.lp`` file; image names are resolved beside it."""
    path = Path(path)
    folder = path.parent
    lines = [ln.strip() for ln in path.read_text(encoding="utf-8", errors="replace").splitlines()]
    lines = [ln for ln in lines if ln and not ln.startswith("#")]
    if not lines:
        raise InputError(f"{path}: empty; it needs a count line and one 'filename x y z' line per image")
    try:
        count = int(lines[0].split()[0])
    except ValueError:
        raise InputError(f"{path}: the first line must be the number of images, got {lines[0]!r}") from None
    rows = lines[1:]
    if count != len(rows):
        raise InputError(f"{path}: says {count} images but lists {len(rows)}; make them agree")
    images, directions = [], []
    for number, row in enumerate(rows, start=2):
        parts = row.split()
        if len(parts) < 4:
            raise InputError(f"{path}:{number}: expected 'filename x y z', got {row!r}")
        name = " ".join(parts[:-3])
        try:
            directions.append([float(v) for v in parts[-3:]])
        except ValueError:
            raise InputError(f"{path}:{number}: {' '.join(parts[-3:])!r} is not three numbers") from None
        # .lp files often carry absolute paths from the capturing machine: keep the name only
        # when the path as written does not exist inside the folder.
        candidate = folder / name
        if not candidate.is_file():
            name = Path(name.replace("\\", "/")).name
        images.append(_image_path(folder, name, f"{path}:{number}"))
    return CaptureSpec(
        folder=folder, format=FORMAT_LP, images=tuple(images), directions=np.array(directions, dtype=np.float64)
    )
