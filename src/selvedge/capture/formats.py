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
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from selvedge.capture.lights import NearLights, direction_from_tilt_slant
from selvedge.errors import InputError
from selvedge.maps.io import probe_image, read_color_space

FORMAT_TOML = "capture.toml"
FORMAT_DILIGENT = "diligent"
FORMAT_LP = "lp"

TOML_KEYS = {
    "version", "pixel_size_mm", "color_space", "mask", "saturation", "metadata", "image",
    "calibration", "dark", "camera_distance_mm", "flatten",
}
IMAGE_KEYS = {"file", "tilt", "slant", "direction", "position", "axis", "anisotropy", "intensity", "light"}
#: How pixel values encode light: "auto" takes the files' own colour-space tags.
COLOR_SPACES = ("auto", "linear", "srgb")
#: Degree of the surface that ``flatten = true`` removes from the height (a bowl).
DEFAULT_FLATTEN_DEGREE = 2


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
    color_space: str = "auto"
    saturation: float | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    #: Near point lights (positions in mm), when the rig's lights are close; directions are then
    #: the directions from the frame's centre.
    near: NearLights | None = None
    #: The light calibration the capture references (a :class:`~selvedge.capture.calibfile.Calibration`).
    calibration: Any = None
    #: Light k of the calibration used for image k (0-based), when there is a calibration.
    calibration_lights: tuple[int, ...] | None = None
    #: A dark (ambient) frame subtracted from every image in linear light.
    dark: Path | None = None
    camera_distance_mm: float | None = None
    #: Degree of the low-order surface removed from the height (0: none).
    flatten: int = 0
    #: What reading the folder found worth saying (e.g. a value that overrides the calibration's).
    notes: tuple[str, ...] = ()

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


def read_capture_folder(folder: Path, *, outside_files: bool = False) -> CaptureSpec:
    """Read a capture folder in whichever layout it holds (see :func:`detect_format`).

    ``outside_files`` lets ``capture.toml``'s calibration file lie outside the
    folder (a rig's one calibration shared by its captures); folders that
    arrive from elsewhere (uploads) keep every file they name inside them.
    """
    folder = Path(folder)
    kind = detect_format(folder)
    if kind == FORMAT_TOML:
        spec = read_capture_toml(folder, outside_files=outside_files)
    else:
        spec = {FORMAT_DILIGENT: read_diligent, FORMAT_LP: read_lp}[kind](folder)
    check_distinct_images(spec.images)
    return spec


def check_distinct_images(images: tuple[Path, ...] | list[Path]) -> None:
    """Refuse a capture that lists one photograph more than once (by any spelling of its path).

    One photograph cannot have been taken under two lights: listing it twice
    is a copy-and-paste slip in the light file, and would bias the fit.
    """
    seen: dict[Any, int] = {}
    for k, path in enumerate(images, start=1):
        try:
            stat = path.stat()
            key: Any = (stat.st_dev, stat.st_ino)  # also catches hard links and symlinks to one file
        except OSError:
            key = Path(path).resolve()
        if key in seen:
            first = seen[key]
            same = Path(images[first - 1]).name
            name = path.name if path.name == same else f"{same} (as {path.name})"
            raise InputError(
                f"{name} is listed twice (images {first} and {k}); each image must be its own photograph "
                "under its own light"
            )
        seen[key] = k


def _image_path(folder: Path, name: str, source: str, *, what: str = "image", outside: bool = False) -> Path:
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{source}: an {what} entry has no file name")
    path = (folder / name.strip()).resolve()
    if not outside and not path.is_relative_to(folder.resolve()):
        raise InputError(f"{source}: {what} {name!r} lies outside the capture folder")
    if not path.is_file():
        raise InputError(f"{source}: {what} {name!r} not found in {folder}")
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


def _vector(value: Any, what: str, source: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != 3:
        raise InputError(f"{source}: {what} must be [x, y, z]")
    return np.array([_number(v, what, source) for v in value])


@dataclass(frozen=True)
class _ImageLight:
    """What one ``[[image]]`` table says of its light (None: nothing, the calibration's then)."""

    direction: np.ndarray | None = None
    position: np.ndarray | None = None
    axis: np.ndarray | None = None
    anisotropy: float | None = None
    intensity: np.ndarray | None = None
    light: int | None = None


def _image_light(entry: dict, where: str) -> _ImageLight:
    has_angles = "tilt" in entry or "slant" in entry
    given = [key for key, present in (("tilt/slant", has_angles), ("direction", "direction" in entry),
                                      ("position", "position" in entry)) if present]
    if len(given) > 1:
        raise InputError(f"{where}: {' and '.join(given)} given; give one of tilt/slant, direction or position, not both")
    direction = position = None
    if has_angles:
        if "tilt" not in entry or "slant" not in entry:
            raise InputError(f"{where}: tilt and slant go together; give both")
        direction = direction_from_tilt_slant(_number(entry["tilt"], "tilt", where),
                                              _number(entry["slant"], "slant", where))
    elif "direction" in entry:
        direction = _vector(entry["direction"], "direction", where)
    elif "position" in entry:
        position = _vector(entry["position"], "position (mm)", where)
    if position is None and ("axis" in entry or "anisotropy" in entry):
        raise InputError(f"{where}: axis and anisotropy describe a near LED; give its position = [x, y, z] in mm")
    anisotropy = None
    if "anisotropy" in entry:
        anisotropy = _number(entry["anisotropy"], "anisotropy", where)
        if anisotropy < 0:
            raise InputError(f"{where}: anisotropy is the LED's cos power, >= 0; got {anisotropy:g}")
    light = entry.get("light")
    if light is not None and (isinstance(light, bool) or not isinstance(light, int) or light < 1):
        raise InputError(f"{where}: light is the number (1, 2, ...) of a light in the calibration, got {light!r}")
    return _ImageLight(
        direction=direction,
        position=position,
        axis=_vector(entry["axis"], "axis", where) if "axis" in entry else None,
        anisotropy=anisotropy,
        intensity=_intensity(entry["intensity"], "intensity", where) if "intensity" in entry else None,
        light=None if light is None else light - 1,
    )


def _near_lights(positions: list, axes: list, anisotropy: list, source: str) -> NearLights:
    try:
        return NearLights(
            np.array(positions, dtype=np.float64),
            axes=None if all(a is None for a in axes) else np.array(
                [a if a is not None else -p for a, p in zip(axes, positions, strict=True)], dtype=np.float64),
            anisotropy=np.array([0.0 if m is None else m for m in anisotropy]),
        )
    except ValueError as exc:
        raise InputError(f"{source}: {exc}") from None


def _resolve_lights(lights: list[_ImageLight], calibration: Any, names: list[str], source: str):
    """Directions, near lights, intensities and the calibration's lights used, with override notes.

    A light or intensity that an image gives overrides the calibration's (noted: it is usually a
    leftover of an older setup); images without one take the calibration's light of their number.
    """
    notes: list[str] = []
    chosen: list[int] | None = None
    if calibration is not None:
        count = len(calibration.directions)
        explicit = [light.light for light in lights]
        if any(k is not None for k in explicit):
            chosen = [k if k is not None else i for i, k in enumerate(explicit)]
        else:
            if len(lights) != count:
                raise InputError(
                    f"{source}: the calibration has {count} lights but {len(lights)} images are listed; "
                    "list one image per light in firing order, or give each image its light = N"
                )
            chosen = list(range(count))
        for i, index in enumerate(chosen):
            if index >= count:
                raise InputError(f"{source}: image {names[i]} names light {index + 1}, the calibration has {count}")
    directions: list[np.ndarray] = []
    positions: list[np.ndarray | None] = []
    axes: list[np.ndarray | None] = []
    mus: list[float | None] = []
    intensities: list[np.ndarray | None] = []
    for i, light in enumerate(lights):
        k = None if chosen is None else chosen[i]
        own = light.direction is not None or light.position is not None
        if own and k is not None:
            notes.append(f"{names[i]}: the light given in capture.toml overrides calibration light {k + 1}")
        if light.direction is not None:
            directions.append(light.direction)
            positions.append(None)
        elif light.position is not None:
            positions.append(light.position)
            directions.append(light.position)
        elif k is not None:
            near = calibration.near
            positions.append(None if near is None else near.positions[k])
            directions.append(calibration.directions[k])
            if near is not None:  # the calibration's LED beam, unless the image gives its own
                assert near.axes is not None and near.anisotropy is not None  # NearLights fills both
                light = replace(
                    light,
                    axis=light.axis if light.axis is not None else near.axes[k],
                    anisotropy=light.anisotropy if light.anisotropy is not None else float(near.anisotropy[k]),
                )
        else:
            raise InputError(
                f"{source}: image {names[i]} has no light; give tilt and slant (degrees), direction = [x, y, z], "
                "position = [x, y, z] (mm), or a calibration"
            )
        axes.append(light.axis)
        mus.append(light.anisotropy)
        if light.intensity is not None:
            if k is not None and calibration.intensities is not None:
                notes.append(f"{names[i]}: the intensity given in capture.toml overrides calibration light {k + 1}'s")
            intensities.append(light.intensity)
        elif k is not None and calibration.intensities is not None:
            intensities.append(np.asarray(calibration.intensities[k], dtype=np.float64))
        else:
            intensities.append(None)
    near = None
    placed = [p is not None for p in positions]
    if any(placed):
        if not all(placed):
            raise InputError(
                f"{source}: some lights have positions (near lights) and some only directions; "
                "give every image a position in mm, or none"
            )
        near = _near_lights(positions, axes, mus, source)
        directions = list(near.central_directions())
    any_intensity = any(e is not None for e in intensities)
    intensity = np.array([np.ones(3) if e is None else e for e in intensities]) if any_intensity else None
    return np.array(directions, dtype=np.float64), near, intensity, chosen, notes


def _optional_positive(doc: dict, key: str, source: str) -> float | None:
    value = doc.get(key)
    if value is None:
        return None
    value = _number(value, key, source)
    if value <= 0:
        raise InputError(f"{source}: {key} must be positive, got {value:g}")
    return value


def _flatten_degree(value: Any, source: str) -> int:
    if value is True:
        return DEFAULT_FLATTEN_DEGREE
    if value is False or value is None:
        return 0
    if isinstance(value, int) and 1 <= value <= 4:
        return value
    raise InputError(f"{source}: flatten is true, false or the degree (1 to 4) of the surface to remove, got {value!r}")


def read_capture_toml(folder: Path, *, outside_files: bool = False) -> CaptureSpec:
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
    images, lights = [], []
    for k, entry in enumerate(entries, start=1):
        where = f"{source}: image {k}"
        if not isinstance(entry, dict):
            raise InputError(f"{where} is not a table")
        extra = set(entry) - IMAGE_KEYS
        if extra:
            raise InputError(f"{where}: unknown key(s) {', '.join(sorted(extra))}")
        images.append(_image_path(folder, entry.get("file", ""), where))
        lights.append(_image_light(entry, where))
    calibration = None
    if doc.get("calibration") is not None:
        from selvedge.capture.calibfile import read_calibration

        calibration = read_calibration(
            _image_path(folder, doc["calibration"], source, what="calibration file", outside=outside_files)
        )
    names = [image.name for image in images]
    directions, near, intensities, chosen, notes = _resolve_lights(lights, calibration, names, source)
    color_space = doc.get("color_space", "auto")
    if color_space not in COLOR_SPACES:
        raise InputError(f"{source}: color_space must be one of {', '.join(map(repr, COLOR_SPACES))}, got {color_space!r}")
    pixel_size = _optional_positive(doc, "pixel_size_mm", source)
    if pixel_size is None and calibration is not None:
        pixel_size = calibration.pixel_size_mm
    camera_distance = _optional_positive(doc, "camera_distance_mm", source)
    if camera_distance is None and calibration is not None:
        camera_distance = calibration.camera_distance_mm
    if near is not None and pixel_size is None:
        raise InputError(f"{source}: near lights (positions in mm) need pixel_size_mm to place the pixels")
    saturation = doc.get("saturation")
    if saturation is not None:
        saturation = _number(saturation, "saturation", source)
        if not 0 < saturation <= 1:
            raise InputError(f"{source}: saturation is a fraction of full scale in (0, 1], got {saturation}")
    mask = doc.get("mask")
    dark = doc.get("dark")
    metadata = doc.get("metadata", {})
    if not isinstance(metadata, dict):
        raise InputError(f"{source}: [metadata] must be a table")
    return CaptureSpec(
        folder=folder,
        format=FORMAT_TOML,
        images=tuple(images),
        directions=directions,
        intensities=intensities,
        mask=_image_path(folder, mask, source, what="mask") if mask is not None else None,
        pixel_size_mm=pixel_size,
        color_space=color_space,
        saturation=saturation,
        metadata=dict(metadata),
        near=near,
        calibration=calibration,
        calibration_lights=None if chosen is None else tuple(chosen),
        dark=_image_path(folder, dark, source, what="dark frame") if dark is not None else None,
        camera_distance_mm=camera_distance,
        flatten=_flatten_degree(doc.get("flatten"), source),
        notes=tuple(notes),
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


def decide_color_space(spec: CaptureSpec, override: str | None, warnings: list[str]) -> dict[str, Any]:
    """Decide how the images encode light: declared, else the files' own tags; warn where unsure.

    Returns the record's ``color_space`` entry: what was declared, what the files say, what was used.
    """
    declared = override or spec.color_space
    if declared not in COLOR_SPACES:
        raise InputError(f"unknown color space {declared!r}; use one of {', '.join(COLOR_SPACES)}")
    tags = [read_color_space(path) for path in spec.images]
    spaces = {tag.space for tag in tags}
    first = tags[0]
    info = probe_image(spec.images[0])
    said = first.space if len(spaces) == 1 else None
    if len(spaces) > 1:
        warnings.append(
            "the images' colour-space tags differ (" + ", ".join(sorted(str(s) for s in spaces)) + "); "
            "export every photograph the same way"
        )
    if declared != "auto":
        used = declared
        if said is not None and said != declared:
            warnings.append(
                f"the images say they are {said} ({first.source}) but the capture declares {declared}; "
                f"using {declared} as declared"
            )
    elif said is not None:
        used = said
    else:
        # Untagged, or tagged with a space we do not decode (Adobe RGB, uncalibrated...).
        used = "srgb" if info.format == "jpeg" else "linear"
        if first.declared and len(spaces) == 1:
            warnings.append(
                f"the images' colour space ({first.source}) is neither sRGB nor linear; decoded as {used}: "
                "convert them to sRGB or linear light for exact shading"
            )
        elif used == "linear" and info.bit_depth == 8:
            warnings.append(
                "8-bit images with no colour-space tag are taken as linear light; camera images are "
                "usually sRGB-encoded: declare color_space = \"srgb\" (or --color-space srgb) if these are, "
                "or shoot 16-bit linear TIFF/PNG from a raw converter"
            )
    return {"declared": declared, "file": said, "file_tag": first.source, "used": used}
