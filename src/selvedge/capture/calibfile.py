"""The light-calibration file: its format, writing it and reading it.

``selvedge calibrate`` (:mod:`selvedge.capture.calibrate`) writes
``calib.toml`` and, when a white card was photographed, the flat fields
beside it (``calib/flat_00.tif`` …); a capture's ``capture.toml``
references the file, and light k of the calibration is meant for the k-th
image of the capture.

The file (TOML, written atomically)::

    format = "selvedge-calibration"
    version = 1
    created = "2026-12-17T10:00:00+00:00"
    image_size = [6000, 4000]        # [W, H] of the calibration photographs (the capture's camera)
    pixel_size_mm = 0.05             # optional; pixel size on the swatch plane, needed for positions
    camera_distance_mm = 600.0       # optional; absent: an orthographic camera was assumed
    color_space = "srgb"             # how the photographs' codes were read
    spheres = [[cx, cy, r], ...]     # chrome spheres, image pixels (column, row from the
                                     # top-left pixel's centre; radius), as found and refined

    [[light]]
    name = "chrome_00.png"           # its calibration photograph
    direction = [x, y, z]            # unit, toward the light from the frame centre
    confidence = 0.97                # [0, 1]
    position_mm = [x, y, z]          # near lights only (two or more spheres, or a second folder)
    miss_mm = 0.12                   # near lights only: rms distance of the spheres' rays to the position
    intensity = [r, g, b]            # optional, relative: mean over lights of the channel mean is 1
    flat_field = "calib/flat_00.tif" # optional, relative to this file: float32 RGB gain, median 1
    warnings = ["..."]               # optional
    # optional, hand-entered only: axis = [x, y, z] (LED axis), anisotropy = 1.0 (cos power)

Frame: origin at the image centre on the swatch plane z = 0, x to the
image's right, y to its top, z toward the camera; positions in mm.  The
observation model a capture uses with it: under light k a Lambertian point
X with albedo ρ and normal n records
``e_k · gain_k(X) · a_k(X) · ρ · max(0, l_k(X)·n)``, with ``a_k`` and ``l_k``
from :class:`~selvedge.capture.lights.NearLights` when positions are known
(else a = 1 and l = direction), ``e_k`` the intensity and ``gain_k`` the flat
field upsampled bilinearly (:meth:`Calibration.flat_field`).
"""

from __future__ import annotations

import functools
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import cv2
import numpy as np

from selvedge.capture.lights import NearLights
from selvedge.errors import InputError
from selvedge.tomltext import toml_float, toml_string
from selvedge.files import atomic_directory, atomic_file
from selvedge.maps.io import read_tiff, write_tiff

FORMAT = "selvedge-calibration"
VERSION = 1


@dataclass(frozen=True)
class Calibration:
    """A light calibration as read from its file (see the module docstring).

    Attributes
    ----------
    path : Path
        The calibration file.
    names : tuple of str
        The calibration photograph of each light, in light order.
    directions : ndarray, shape (K, 3)
        Unit vectors toward the lights from the frame centre.
    confidence : ndarray, shape (K,)
    near : NearLights or None
        From ``position_mm`` when every light has one.
    intensities : ndarray, shape (K, 3), or None
        Relative RGB intensities.
    flat_field_files : tuple of Path, or None
        One float32 RGB TIFF per light (absolute paths).
    pixel_size_mm, camera_distance_mm : float or None
    image_size : (W, H)
    """

    path: Path
    names: tuple[str, ...]
    directions: np.ndarray
    confidence: np.ndarray
    near: NearLights | None
    intensities: np.ndarray | None
    flat_field_files: tuple[Path, ...] | None
    pixel_size_mm: float | None
    camera_distance_mm: float | None
    image_size: tuple[int, int]
    miss_mm: np.ndarray | None = None
    spheres: tuple[tuple[float, float, float], ...] = ()
    warnings: tuple[tuple[str, ...], ...] = ()
    color_space: str | None = None

    def __len__(self) -> int:
        return len(self.names)

    def flat_field(self, k: int, shape: tuple[int, int]) -> np.ndarray:
        """Light k's flat-field gain at an image size, (H, W, 3) float32.

        The stored low-resolution gain is upsampled bilinearly (pixel
        centres aligned, OpenCV's ``resize`` convention).  Without flat
        fields the gain is 1 everywhere.

        Parameters
        ----------
        k : int
            Light index, 0-based.
        shape : (H, W)
            Size of the capture's images; their aspect ratio must be the
            calibration photographs'.

        Raises
        ------
        ValueError
            ``k`` out of range or an image of another aspect ratio.
        InputError
            The flat-field file is missing or not a float RGB image.
        """
        if not 0 <= k < len(self.names):
            raise ValueError(f"light index {k} is out of range for {len(self.names)} lights")
        H, W = (int(v) for v in shape)
        if H < 1 or W < 1:
            raise ValueError(f"shape is (H, W) in pixels, got {shape}")
        cw, ch = self.image_size
        if abs((W / H) / (cw / ch) - 1.0) > 0.01:
            raise ValueError(
                f"images of {W}x{H} do not have the calibration's aspect ratio ({cw}x{ch}); "
                "calibrate with the capture's camera framing"
            )
        if self.flat_field_files is None:
            return np.ones((H, W, 3), np.float32)
        path = self.flat_field_files[k]
        try:
            mtime = path.stat().st_mtime_ns
        except OSError:
            raise InputError(f"{path}: flat field of light {k + 1} not found; recalibrate or restore the file") from None
        gain = _read_gain(str(path), mtime)
        if gain.shape[:2] == (H, W):
            return gain.copy()
        return cv2.resize(gain, (W, H), interpolation=cv2.INTER_LINEAR)


@functools.lru_cache(maxsize=64)
def _read_gain(path: str, mtime: int) -> np.ndarray:
    gain = read_tiff(Path(path))
    if gain.ndim == 2:
        gain = np.repeat(gain[..., None], 3, axis=2)
    if gain.ndim != 3 or gain.shape[2] != 3 or gain.dtype.kind != "f":
        raise InputError(f"{path}: a flat field must be a float RGB TIFF, got {gain.dtype} of shape {gain.shape}")
    if not np.all(np.isfinite(gain)) or np.any(gain <= 0):
        raise InputError(f"{path}: a flat field must hold positive finite gains; recalibrate")
    gain = np.ascontiguousarray(gain, dtype=np.float32)
    gain.setflags(write=False)
    return gain


def _toml_list(values, digits: int) -> str:
    return "[" + ", ".join(toml_float(v, digits) for v in values) + "]"


def write_calibration(
    path: Path,
    *,
    names: Sequence[str],
    directions: np.ndarray,
    confidence: np.ndarray,
    image_size: tuple[int, int],
    positions_mm: np.ndarray | None = None,
    miss_mm: np.ndarray | None = None,
    intensities: np.ndarray | None = None,
    flat_fields: np.ndarray | None = None,
    spheres: Sequence[tuple[float, float, float]] = (),
    pixel_size_mm: float | None = None,
    camera_distance_mm: float | None = None,
    color_space: str | None = None,
    warnings: Sequence[Sequence[str]] | None = None,
    created: datetime | None = None,
) -> Path:
    """Write a calibration file atomically, with its flat fields beside it.

    Parameters
    ----------
    path : Path
        The ``.toml`` file; flat fields go to the folder named after its
        stem (``calib.toml`` → ``calib/flat_00.tif`` …), replaced as a whole.
    names : sequence of str, length K
    directions : ndarray, shape (K, 3)
        Normalised here.
    confidence : ndarray, shape (K,)
    image_size : (W, H)
    positions_mm, miss_mm : ndarray, shape (K, 3) and (K,), optional
        NaN rows: that light has no position.
    intensities : ndarray, shape (K, 3), optional
    flat_fields : ndarray, shape (K, h, w, 3), optional
        float32 gains (median 1).
    spheres : sequence of (cx, cy, r)
    pixel_size_mm, camera_distance_mm : float, optional
    color_space : str, optional
    warnings : sequence of sequences of str, optional
        Per light.
    created : datetime, optional
        Default now (UTC).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    K = len(names)
    d = np.asarray(directions, dtype=np.float64)
    if d.shape != (K, 3):
        raise ValueError(f"directions must have shape ({K}, 3) for {K} names, got {d.shape}")
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    conf = np.asarray(confidence, dtype=np.float64).reshape(-1)
    if conf.shape != (K,):
        raise ValueError(f"confidence must have shape ({K},), got {conf.shape}")
    pos = None if positions_mm is None else np.asarray(positions_mm, dtype=np.float64).reshape(K, 3)
    miss = None if miss_mm is None else np.asarray(miss_mm, dtype=np.float64).reshape(K)
    inten = None if intensities is None else np.asarray(intensities, dtype=np.float64).reshape(K, 3)
    if flat_fields is not None and (np.ndim(flat_fields) != 4 or len(flat_fields) != K or np.shape(flat_fields)[3] != 3):
        raise ValueError(f"flat_fields must have shape ({K}, h, w, 3), got {np.shape(flat_fields)}")
    created = created or datetime.now(timezone.utc)
    W, H = (int(v) for v in image_size)
    lines = [
        "# Selvedge light calibration: see selvedge.capture.calibfile for the format.",
        f"format = {toml_string(FORMAT)}",
        f"version = {VERSION}",
        f"created = {toml_string(created.replace(microsecond=0).isoformat())}",
        f"image_size = [{W}, {H}]",
    ]
    if pixel_size_mm is not None:
        lines.append(f"pixel_size_mm = {toml_float(pixel_size_mm, 9)}")
    if camera_distance_mm is not None:
        lines.append(f"camera_distance_mm = {toml_float(camera_distance_mm, 6)}")
    if color_space is not None:
        lines.append(f"color_space = {toml_string(color_space)}")
    lines.append("spheres = [" + ", ".join(_toml_list(s, 3) for s in spheres) + "]")
    folder = path.with_suffix("")
    for k in range(K):
        lines += ["", "[[light]]", f"name = {toml_string(names[k])}", f"direction = {_toml_list(d[k], 7)}",
                  f"confidence = {toml_float(np.clip(conf[k], 0.0, 1.0), 4)}"]
        if pos is not None and np.all(np.isfinite(pos[k])):
            lines.append(f"position_mm = {_toml_list(pos[k], 4)}")
            if miss is not None and np.isfinite(miss[k]):
                lines.append(f"miss_mm = {toml_float(miss[k], 4)}")
        if inten is not None:
            lines.append(f"intensity = {_toml_list(inten[k], 6)}")
        if flat_fields is not None:
            lines.append(f"flat_field = {toml_string(f'{folder.name}/flat_{k:02d}.tif')}")
        if warnings is not None and len(warnings) > k and warnings[k]:
            lines.append("warnings = [" + ", ".join(toml_string(w) for w in warnings[k]) + "]")
    text = "\n".join(lines) + "\n"
    if flat_fields is not None:
        with atomic_directory(folder, overwrite=True) as staging:
            for k in range(K):
                write_tiff(staging / f"flat_{k:02d}.tif", np.ascontiguousarray(flat_fields[k], dtype=np.float32))
    with atomic_file(path) as staging:
        staging.write_text(text, encoding="utf-8")
    return path


def _vector(value, what: str, length: int, path: Path) -> np.ndarray:
    if not isinstance(value, list) or len(value) != length or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
    ):
        raise InputError(f"{path}: {what} must be a list of {length} numbers, got {value!r}")
    a = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise InputError(f"{path}: {what} must be finite numbers, got {value!r}")
    return a


def _number(value, what: str, path: Path, *, positive: bool = False) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise InputError(f"{path}: {what} must be a number, got {value!r}")
    if positive and not value > 0:
        raise InputError(f"{path}: {what} must be positive, got {value!r}")
    return float(value)


LIGHT_KEYS = {"name", "direction", "confidence", "position_mm", "miss_mm", "intensity", "flat_field",
              "warnings", "axis", "anisotropy"}
TOP_KEYS = {"format", "version", "created", "image_size", "pixel_size_mm", "camera_distance_mm", "spheres",
            "light", "color_space"}


def read_calibration(path: Path) -> Calibration:
    """Read and check a calibration file.

    Raises
    ------
    InputError
        With a one-line message naming the file and what to fix: not found,
        not TOML, not a Selvedge calibration, an unsupported version,
        missing or malformed entries, a missing flat-field file.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: calibration file not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder; give the calibration file (calib.toml)") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        doc = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file; give the calibration file (calib.toml)") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc}); fix the file or recalibrate") from None
    if doc.get("format") != FORMAT:
        raise InputError(f"{path}: not a Selvedge calibration file (format = {doc.get('format')!r}, expected {FORMAT!r})")
    if doc.get("version") != VERSION:
        raise InputError(
            f"{path}: calibration file version {doc.get('version')!r} is not supported (this Selvedge reads "
            f"version {VERSION}); recalibrate or upgrade Selvedge"
        )
    unknown = sorted(set(doc) - TOP_KEYS)
    if unknown:
        raise InputError(f"{path}: unknown entry {unknown[0]!r}; remove it (known: {', '.join(sorted(TOP_KEYS))})")
    size = doc.get("image_size")
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and not isinstance(v, bool) and v > 0
                                                              for v in size)):
        raise InputError(f"{path}: image_size must be [width, height] in pixels, got {size!r}")
    pixel = doc.get("pixel_size_mm")
    pixel = None if pixel is None else _number(pixel, "pixel_size_mm", path, positive=True)
    camera = doc.get("camera_distance_mm")
    camera = None if camera is None else _number(camera, "camera_distance_mm", path, positive=True)
    spheres_doc = doc.get("spheres", [])
    if not isinstance(spheres_doc, list):
        raise InputError(f"{path}: spheres must be a list of [cx, cy, r]")
    spheres: list[tuple[float, float, float]] = []
    for s in spheres_doc:
        cx, cy, r = (float(v) for v in _vector(s, "each sphere", 3, path))  # _vector checks the length
        spheres.append((cx, cy, r))
    colour = doc.get("color_space")
    if colour is not None and colour not in ("srgb", "linear"):
        raise InputError(f"{path}: color_space must be \"srgb\" or \"linear\", got {colour!r}")
    lights = doc.get("light")
    if not isinstance(lights, list) or not lights:
        raise InputError(f"{path}: no [[light]] entries; the file must list one per light")
    names: list[str] = []
    dirs: list[np.ndarray] = []
    conf: list[float] = []
    pos: list[np.ndarray | None] = []
    miss: list[float] = []
    inten: list[np.ndarray | None] = []
    flats: list[Path | None] = []
    warns: list[tuple[str, ...]] = []
    axes: list[np.ndarray | None] = []
    aniso: list[float | None] = []
    for k, light in enumerate(lights):
        where = f"light {k + 1}"
        if not isinstance(light, dict):
            raise InputError(f"{path}: {where} is not a table")
        unknown = sorted(set(light) - LIGHT_KEYS)
        if unknown:
            raise InputError(f"{path}: {where} has an unknown entry {unknown[0]!r}; remove it")
        name = light.get("name")
        if not isinstance(name, str) or not name:
            raise InputError(f"{path}: {where} needs a name (its calibration photograph)")
        where = f"light {k + 1} ({name})"
        if "direction" not in light:
            raise InputError(f"{path}: {where} has no direction")
        d = _vector(light["direction"], f"{where}: direction", 3, path)
        length = np.linalg.norm(d)
        if length < 1e-9:
            raise InputError(f"{path}: {where}: direction is the zero vector")
        if abs(length - 1.0) > 1e-3:
            raise InputError(f"{path}: {where}: direction must be a unit vector, its length is {length:.4g}")
        if d[2] <= 0:
            raise InputError(f"{path}: {where}: direction points at or below the swatch plane (z = {d[2]:.3g})")
        dirs.append(d / length)
        names.append(name)
        c = _number(light.get("confidence", 1.0), f"{where}: confidence", path)
        if not 0.0 <= c <= 1.0:
            raise InputError(f"{path}: {where}: confidence must be in [0, 1], got {c}")
        conf.append(c)
        if "position_mm" in light:
            p = _vector(light["position_mm"], f"{where}: position_mm", 3, path)
            if p[2] <= 0:
                raise InputError(f"{path}: {where}: position_mm is at or below the swatch plane (z = {p[2]:g} mm)")
            pos.append(p)
        else:
            pos.append(None)
        miss.append(_number(light["miss_mm"], f"{where}: miss_mm", path) if "miss_mm" in light else math.nan)
        if "intensity" in light:
            e = _vector(light["intensity"], f"{where}: intensity", 3, path)
            if np.any(e < 0) or not np.any(e > 0):
                raise InputError(f"{path}: {where}: intensity must be non-negative and not all zero")
            inten.append(e)
        else:
            inten.append(None)
        flat = light.get("flat_field")
        if flat is not None:
            if not isinstance(flat, str) or not flat:
                raise InputError(f"{path}: {where}: flat_field must be a file name relative to the calibration file")
            flat_path = (path.parent / flat)
            if not flat_path.is_file():
                raise InputError(f"{path}: {where}: flat field {flat} not found beside the file; recalibrate or restore it")
            flats.append(flat_path.resolve())
        else:
            flats.append(None)
        w = light.get("warnings", [])
        if not isinstance(w, list) or not all(isinstance(x, str) for x in w):
            raise InputError(f"{path}: {where}: warnings must be a list of strings")
        warns.append(tuple(w))
        axes.append(_vector(light["axis"], f"{where}: axis", 3, path) if "axis" in light else None)
        aniso.append(_number(light["anisotropy"], f"{where}: anisotropy", path) if "anisotropy" in light else None)
    for what, values in (("intensity", inten), ("flat_field", flats)):
        present = [v is not None for v in values]
        if any(present) and not all(present):
            k = present.index(False)
            raise InputError(f"{path}: light {k + 1} has no {what} but others do; give every light one or none")
    near = None
    if all(p is not None for p in pos):
        axis_given = [a is not None for a in axes]
        if any(axis_given) and not all(axis_given):
            raise InputError(f"{path}: some lights have an LED axis and some do not; give every light one or none")
        mu = [0.0 if a is None else a for a in aniso]
        try:
            near = NearLights(np.array(pos), np.array(axes) if all(axis_given) else None, np.array(mu))
        except ValueError as exc:
            raise InputError(f"{path}: {exc}") from None
    return Calibration(
        path=path,
        names=tuple(names),
        directions=np.array(dirs),
        confidence=np.array(conf),
        near=near,
        intensities=np.array(inten) if inten[0] is not None else None,
        flat_field_files=tuple(f for f in flats if f is not None) if flats[0] is not None else None,  # all or none
        pixel_size_mm=pixel,
        camera_distance_mm=camera,
        image_size=(int(size[0]), int(size[1])),
        miss_mm=np.array(miss) if near is not None else None,
        spheres=tuple(spheres),
        warnings=tuple(warns),
        color_space=colour,
    )



__all__ = [
    "FORMAT",
    "VERSION",
    "Calibration",
    "read_calibration",
    "write_calibration",
]
