"""The job that makes a light calibration from photographs.

``selvedge calibrate CHROME -o calib.toml`` reads photographs of one or more
chrome (mirror) spheres, one photograph per light with every sphere in it,
and writes ``calib.toml`` (the format is in :mod:`selvedge.capture.calibfile`),
the flat fields beside it (``calib/flat_00.tif`` …, when a white card was
photographed) and a report page ``calib-report.html``.  Photographs given
as a folder are taken in name order, and that order is the light order:
light k of the calibration is meant for the k-th image of a capture (name
them ``00.png``, ``01.png`` … or ``chrome_00.png`` … so the order is
unambiguous).

The job decodes each set of photographs once (with small overview images
to find the spheres on), finds or refines the spheres' outlines, locates
every light's highlight on every chrome sphere, turns the highlights into
directions (and positions, for near lights) with their confidence, fits
intensities to a matte sphere and flat fields to a white card, then writes
the file and the report.  The numerics are in
:mod:`selvedge.capture.sphere_images` (spheres and highlights in the
images) and :mod:`selvedge.capture.calibration` (the rest).
"""

from __future__ import annotations

import math
import os
import shutil
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import cv2
import numpy as np

from selvedge.capture import calibration as cal
from selvedge.capture import sphere_images
from selvedge.capture.calibfile import Calibration, read_calibration, write_calibration
from selvedge.capture.lights import NearLights
from selvedge.errors import InputError
from selvedge.maps import encoding
from selvedge.maps.io import (
    DEFAULT_MAX_PIXELS,
    IMAGE_SUFFIXES,
    probe_image,
    read_color_space,
    read_image,
)

#: Longest side of the stored flat fields.
FLAT_FIELD_SIZE = 256
#: Longest side of the overview images spheres are first found on.
OVERVIEW_SIZE = 1024
#: Photographs whose deviation from the background shows a sphere's outline, at most.
DEVIATION_PHOTOS = 6
#: Matte-sphere pixels used for the intensity fit (evenly subsampled).
MATTE_SAMPLES = 20_000

Progress = Callable[[str, int, int], None]


def _no_progress(stage: str, done: int, total: int) -> None:
    pass


def _workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


# --------------------------------------------------------------------------- photographs


@dataclass
class _Photos:
    """A set of calibration photographs, decoded, with the overview images to find spheres on."""

    label: str
    paths: list[Path]
    images: list[np.ndarray]
    overview: np.ndarray  # (K, h, w) float32 linear luminance of every step-th pixel
    step: int
    srgb: bool
    lut: np.ndarray | None
    top: float  # the clipping code

    @property
    def shape(self) -> tuple[int, int]:
        return self.images[0].shape[:2]

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.paths]

    def linear(self, k: int, rows: slice, cols: slice) -> np.ndarray:
        """Linear RGB (h, w, 3) float32 of a crop of photograph k."""
        raw = self.images[k][rows, cols]
        rgb = raw if raw.ndim == 3 else raw[..., None]
        if rgb.shape[2] == 1:
            rgb = np.repeat(rgb, 3, axis=2)
        if self.lut is not None:
            return self.lut[rgb]
        return np.asarray(rgb, dtype=np.float32)

    def luma(self, k: int, rows: slice, cols: slice) -> np.ndarray:
        """Linear luminance (mean of r, g, b) (h, w) float32 of a crop of photograph k."""
        raw = self.images[k][rows, cols]
        if self.lut is None:
            return (raw.mean(axis=2) if raw.ndim == 3 else raw).astype(np.float32)
        if raw.ndim == 2:
            return self.lut[raw]
        total = self.lut[raw[..., 0]]
        total += self.lut[raw[..., 1]]
        total += self.lut[raw[..., 2]]
        total *= np.float32(1.0 / 3.0)
        return total

    def thumbnail(self, k: int, rows: slice, cols: slice, size: tuple[int, int]) -> np.ndarray:
        """Linear RGB (h, w, 3) float32 of a crop of photograph k downsampled to ``size`` (w, h), cheaply.

        The codes are area-averaged before decoding: good enough to look at, not to measure.
        """
        raw = self.images[k][rows, cols]
        small = cv2.resize(raw, size, interpolation=cv2.INTER_AREA)
        if small.ndim == 2:
            small = np.repeat(small[..., None], 3, axis=2)
        if self.lut is not None:
            return self.lut[small]
        return np.asarray(small, dtype=np.float32)

    def clipped(self, k: int, rows: slice, cols: slice) -> np.ndarray:
        raw = self.images[k][rows, cols]
        c = raw >= self.top
        return c if c.ndim == 2 else np.any(c, axis=2)


def list_photos(source: Path | Sequence[Path], what: str) -> list[Path]:
    """The photographs of a folder (image files in name order) or an explicit list (in its order)."""
    if isinstance(source, (str, os.PathLike)):
        source = Path(source)
        if source.is_dir():
            files = sorted(
                (p for p in source.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and not p.name.startswith(".")
                 and p.is_file()),
                key=lambda p: p.name,
            )
            if not files:
                raise InputError(f"{source}: no PNG, JPEG or TIFF photographs in the {what} folder")
            return files
        if not source.exists():
            raise InputError(f"{source}: {what} folder not found")
        source = [source]
    files = [Path(p) for p in source]
    if not files:
        raise InputError(f"no {what} photographs given")
    for p in files:
        if p.is_dir():
            raise InputError(f"{p}: give one folder or a list of photographs for the {what}, not several folders")
        if not p.is_file():
            raise InputError(f"{p}: {what} photograph not found")
    return files


def _decide_srgb(color_space: str | None, paths: list[Path], bit_depth: int, label: str, warnings: list[str]) -> bool:
    """sRGB or linear: as the user says, else as the files' tags say, else sRGB for 8-bit and linear otherwise."""
    if color_space not in (None, "auto", "srgb", "linear"):
        raise InputError(f"--color-space must be srgb, linear or auto, got {color_space!r}")
    tags = [read_color_space(p) for p in paths]
    spaces = {t.space for t in tags}
    said = tags[0].space if len(spaces) == 1 else None
    if len(spaces) > 1:
        warnings.append(f"{label}: the photographs' colour-space tags differ "
                        f"({', '.join(sorted(str(s) for s in spaces))}); export every photograph the same way")
    if color_space in ("srgb", "linear"):
        if said is not None and said != color_space:
            warnings.append(f"{label}: the photographs say they are {said} ({tags[0].source}) but --color-space "
                            f"says {color_space}; using {color_space}")
        return color_space == "srgb"
    if said is not None:
        return said == "srgb"
    # Untagged: 8-bit camera images are sRGB-encoded; 16-bit and float ones come from raw converters, linear.
    used = "srgb" if bit_depth == 8 else "linear"
    if tags[0].declared and len(spaces) == 1:
        warnings.append(f"{label}: the photographs' colour space ({tags[0].source}) is neither sRGB nor linear; "
                        f"decoded as {used}: convert them to sRGB or linear light, or pass --color-space")
    return used == "srgb"


def _load_photos(
    paths: list[Path],
    label: str,
    *,
    color_space: str | None,
    warnings: list[str],
    max_pixels: int | None,
    expect: tuple[int, tuple[int, int]] | None,
    progress: Progress,
    stage: str,
) -> _Photos:
    infos = [probe_image(p) for p in paths]
    first = infos[0]
    for p, info in zip(paths, infos, strict=True):
        if (info.width, info.height) != (first.width, first.height):
            raise InputError(
                f"{p.name} is {info.width}x{info.height} but {paths[0].name} is {first.width}x{first.height}; "
                "every calibration photograph must come from the same camera framing"
            )
        if info.bit_depth != first.bit_depth:
            raise InputError(f"{p.name} is {info.bit_depth}-bit but {paths[0].name} is {first.bit_depth}-bit; "
                             "give every photograph the same bit depth")
        if max_pixels is not None and info.pixels > max_pixels:
            raise InputError(f"{p.name}: {info.pixels:,} pixels is over the limit of {max_pixels:,}; raise --max-pixels")
    if expect is not None:
        count, (W, H) = expect
        if len(paths) != count:
            raise InputError(
                f"{label} has {len(paths)} photographs but the chrome sphere has {count}; give one per light, "
                "in the same (name) order"
            )
        if (first.width, first.height) != (W, H):
            raise InputError(
                f"{label} photographs are {first.width}x{first.height} but the chrome photographs are {W}x{H}; "
                "photograph every target with the same camera framing"
            )
    srgb = _decide_srgb(color_space, paths, first.bit_depth, label, warnings)
    H, W = first.height, first.width
    f = max(1, math.ceil(max(H, W) / OVERVIEW_SIZE))
    small = (max(1, W // f), max(1, H // f))
    luts: dict = {}

    def decode(path: Path) -> tuple[np.ndarray, np.ndarray]:
        image = read_image(path, max_pixels=max_pixels)
        if image.shape[:2] != (H, W):
            raise InputError(f"{path.name}: decoded size differs from its header; re-export it")
        # Every f-th pixel: enough to find spheres (refined later at full resolution), and nearly free.
        view = image[f // 2 :: f, f // 2 :: f][: small[1], : small[0]] if f > 1 else image
        lut = luts.get(view.dtype)
        lin = (lut[view] if lut is not None else np.asarray(view, np.float32))
        luma = lin.mean(axis=2) if lin.ndim == 3 else lin
        return image, luma.astype(np.float32)

    if first.bit_depth in (8, 16):
        code_dtype = np.dtype(np.uint8) if first.bit_depth == 8 else np.dtype(np.uint16)
        luts[code_dtype] = encoding.decode_lut(code_dtype, srgb=srgb)
    images, overview = [], []
    with ThreadPoolExecutor(_workers()) as pool:
        for k, (image, luma) in enumerate(pool.map(decode, paths)):
            images.append(image)
            overview.append(luma)
            progress(stage, k + 1, len(paths))
    dtype = images[0].dtype
    for p, image in zip(paths, images, strict=True):
        if image.dtype != dtype:
            raise InputError(f"{p.name} has {image.dtype} samples but {paths[0].name} has {dtype}; give every "
                             "photograph the same bit depth")
    lut = encoding.decode_lut(dtype, srgb=srgb)
    if lut is None and srgb:
        if color_space == "srgb":
            raise InputError(f"{paths[0].name}: float images are linear; --color-space srgb applies to 8/16-bit images")
        srgb = False
    top = float(np.iinfo(dtype).max) if dtype.kind in "ui" else 1.0
    return _Photos(label, paths, images, np.stack(overview), f, srgb, lut, top)


# --------------------------------------------------------------------------- spheres


def _crop_box(circle, shape, margin: float) -> tuple[slice, slice]:
    cx, cy, r = circle
    H, W = shape
    m = margin * r + 3
    return (slice(max(0, int(cy - m)), min(H, int(math.ceil(cy + m)) + 1)),
            slice(max(0, int(cx - m)), min(W, int(math.ceil(cx + m)) + 1)))


def _deviation_crop(photos: _Photos, rows: slice, cols: slice, circle) -> np.ndarray:
    """A crop's :func:`~selvedge.capture.sphere_images.deviation_image` over a few photographs.

    The background of each is fitted outside 1.35 times the guessed radius.
    """
    K = len(photos.paths)
    chosen = np.unique(np.linspace(0, K - 1, min(K, DEVIATION_PHOTOS)).round().astype(int))
    stack = np.stack([photos.luma(int(k), rows, cols) for k in chosen])
    h, w = stack.shape[1:]
    cx, cy, r = circle
    outside = ~sphere_images.sphere_disc((h, w), (cx, cy, r), 1.35)
    if outside.sum() < 0.1 * h * w:  # a crop cut by the frame's edge: use what there is
        outside = ~sphere_images.sphere_disc((h, w), (cx, cy, r), 1.15)
    return sphere_images.deviation_image(stack, outside)


def _check_inside(circle, shape, what: str) -> None:
    cx, cy, r = circle
    H, W = shape
    if cx - r < -0.5 or cy - r < -0.5 or cx + r > W - 0.5 or cy + r > H - 0.5:
        raise InputError(
            f"{what} at ({cx:.0f}, {cy:.0f}) with radius {r:.0f} px is cut by the frame's edge; "
            "move it fully into view and photograph again"
        )


def _refine(photos: _Photos, circle, search, what: str, warnings: list[str]) -> sphere_images.CircleFit:
    shape = photos.shape
    rows, cols = _crop_box(circle, shape, max(search[1] + 0.1, 1.7))
    local = (circle[0] - cols.start, circle[1] - rows.start, circle[2])
    crop = _deviation_crop(photos, rows, cols, local)
    try:
        fit = sphere_images.refine_circle(crop, local, search=search)
    except ValueError:
        raise InputError(
            f"{what} at ({circle[0]:.0f}, {circle[1]:.0f}): no sharp outline found; check the photographs "
            "(focus, contrast against the background) or give the circle with --sphere cx,cy,r"
        ) from None
    cx, cy, r = fit.circle
    full = (cx + cols.start, cy + rows.start, r)
    if fit.inliers < 0.5 or fit.rms > 0.02 * r + 0.5:
        warnings.append(
            f"{what} at ({full[0]:.0f}, {full[1]:.0f}): its outline is irregular (rms {fit.rms:.2f} px, "
            f"{fit.inliers:.0%} of it fits a circle); check it in the report"
        )
    _check_inside(full, shape, what)
    return sphere_images.CircleFit(full, fit.edge_points + np.array([cols.start, rows.start]), fit.rms, fit.inliers)


def _locate_spheres(
    photos: _Photos,
    *,
    circles: Sequence[tuple[float, float, float]] | None,
    mask: np.ndarray | None,
    what: str,
    warnings: list[str],
    largest_only: bool = False,
) -> list[sphere_images.CircleFit]:
    """The spheres of a set of photographs: given circles or a mask refined, or found automatically."""
    shape = photos.shape
    H, W = shape
    if circles:
        for c in circles:
            _check_inside(c, shape, what)
        return [_refine(photos, c, (0.85, 1.15), f"{what} {i + 1}", warnings) for i, c in enumerate(circles)]
    if mask is not None:
        found = sphere_images.circles_from_mask(mask)
        if not found:
            raise InputError("the sphere mask marks no sphere; paint each sphere with non-zero pixels")
        return [_refine(photos, c, (0.85, 1.15), f"{what} {i + 1}", warnings) for i, c in enumerate(found)]
    f = photos.step
    K = len(photos.paths)
    spread = np.unique(np.linspace(0, K - 1, min(K, DEVIATION_PHOTOS)).round().astype(int))
    candidates = sphere_images.find_spheres(photos.overview[spread])
    to_full = lambda c: (f // 2 + c[0] * f, f // 2 + c[1] * f, c[2] * f)  # noqa: E731
    biggest = candidates.circles[0][2] if candidates.circles else None
    for c in candidates.cut:
        if biggest is None or c[2] <= 2.0 * biggest:
            full = to_full(c)
            raise InputError(
                f"{what} at ({full[0]:.0f}, {full[1]:.0f}) is cut by the frame's edge; move it fully into view "
                "and photograph again (or give the whole spheres with --sphere cx,cy,r)"
            )
    if not candidates.circles:
        raise InputError(
            f"no sphere found in the {photos.label} photographs; check they show the sphere against a "
            "plainer background, or give it with --sphere cx,cy,r (pixels) or --sphere-mask"
        )
    chosen = candidates.circles[:1] if largest_only else candidates.circles
    # The coarse blob may be only the sphere's inner part: search well outward for its outermost edge.
    with ThreadPoolExecutor(_workers()) as pool:
        fits = list(pool.map(lambda ic: _refine(photos, to_full(ic[1]), (0.85, 1.6), f"{what} {ic[0] + 1}", warnings),
                             enumerate(chosen)))
    fits.sort(key=lambda f: (f.circle[0], f.circle[1]))
    return fits


# --------------------------------------------------------------------------- the job


@dataclass(frozen=True)
class LightReport:
    """What the calibration found for one light (for the report and the command's output)."""

    name: str
    direction: np.ndarray
    confidence: float
    position_mm: np.ndarray | None
    miss_mm: float | None
    intensity: np.ndarray | None
    warnings: tuple[str, ...]
    highlights: tuple[tuple[float, float] | None, ...]  # per chrome sphere (all sets), image pixels
    matte_intensity: np.ndarray | None = None


@dataclass(frozen=True)
class CalibrationResult:
    """The outcome of :func:`run_calibration`."""

    path: Path
    report: Path
    calibration: Calibration
    lights: tuple[LightReport, ...]
    spheres: tuple[tuple[float, float, float], ...]
    warnings: tuple[str, ...] = ()
    elapsed_s: float = 0.0
    extras: dict = field(default_factory=dict)


def _parse_output(output: Path) -> Path:
    output = Path(output)
    if output.is_dir():
        output = output / "calib.toml"
    if output.suffix.lower() != ".toml":
        raise InputError(f"{output}: the calibration file is TOML; name it .toml (e.g. calib.toml)")
    return output


def _sphere_highlights(photos: _Photos, fits: list[sphere_images.CircleFit]) -> list[list[sphere_images.Highlight]]:
    """Per light, per sphere: the Highlight (image pixels), every (sphere, light) pair on one thread pool."""
    K = len(photos.paths)
    jobs = []
    for s, fit in enumerate(fits):
        rows, cols = _crop_box(fit.circle, photos.shape, 1.0)
        local = (fit.circle[0] - cols.start, fit.circle[1] - rows.start, fit.circle[2])
        disc = sphere_images.sphere_disc((rows.stop - rows.start, cols.stop - cols.start), local)
        jobs += [(s, k, rows, cols, local, disc) for k in range(K)]

    def one(job):
        s, k, rows, cols, local, disc = job
        return sphere_images.find_highlight(photos.luma(k, rows, cols), local, clipped=photos.clipped(k, rows, cols),
                                  offset=(cols.start, rows.start), disc=disc)

    out: list[list] = [[None] * len(fits) for _ in range(K)]
    with ThreadPoolExecutor(_workers()) as pool:
        for (s, k, *_), h in zip(jobs, pool.map(one, jobs), strict=True):
            out[k][s] = h
    return out


def run_calibration(
    chrome: Path | Sequence[Path],
    output: Path,
    *,
    spheres: Sequence[tuple[float, float, float]] | None = None,
    sphere_mask: Path | None = None,
    second: Path | Sequence[Path] | None = None,
    matte: Path | Sequence[Path] | None = None,
    card: Path | Sequence[Path] | None = None,
    pixel_size_mm: float | None = None,
    camera_distance_mm: float | None = None,
    sphere_z_mm: float | None = None,
    color_space: str | None = None,
    max_pixels: int | None = DEFAULT_MAX_PIXELS,
    overwrite: bool = False,
    progress: Progress | None = None,
    report: bool = True,
) -> CalibrationResult:
    """Calibrate the lights from photographs and write the calibration file, flat fields and report.

    Parameters
    ----------
    chrome : Path or sequence of Path
        A folder of chrome-sphere photographs (taken in name order) or the
        photographs in light order; one per light, every sphere in each.
    output : Path
        The calibration file (``.toml``; a folder means ``folder/calib.toml``).
        Flat fields go to the folder named after its stem, the report to
        ``{stem}-report.html`` beside it.
    spheres : sequence of (cx, cy, r), optional
        The chrome spheres' circles in image pixels (refined on the images);
        default: found automatically.
    sphere_mask : Path, optional
        An image, non-zero on the spheres (instead of ``spheres``).
    second : Path or sequence of Path, optional
        The same lights photographed with the sphere(s) moved elsewhere: more
        rays for the lights' positions.
    matte : Path or sequence of Path, optional
        Photographs of a matte white or grey sphere under each light:
        relative RGB intensities.
    card : Path or sequence of Path, optional
        Photographs of a matte white card filling the frame under each light:
        relative intensities and a flat-field gain per light.
    pixel_size_mm : float, optional
        Pixel size on the swatch plane; needed for light positions.
    camera_distance_mm : float, optional
        A pinhole camera on the z axis this high above the swatch plane
        (default: orthographic).  Needs ``pixel_size_mm``.
    sphere_z_mm : float, optional
        Height of the sphere centres above the swatch plane (default: the
        spheres rest on it, so their radius).
    color_space : "srgb", "linear" or "auto", optional
        How the photographs encode light.  Default (or "auto"): what the
        files' colour-space tags say (PNG sRGB/gAMA/iCCP, JPEG/TIFF EXIF or
        ICC, :func:`selvedge.maps.io.read_color_space`); untagged, sRGB for
        8-bit images and linear for 16-bit and float ones.
    max_pixels : int, optional
    overwrite : bool
        Replace an existing calibration file (and its flat fields and report).
    progress : callable (stage, done, total), optional
    report : bool
        Write the report page.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        Bad input, with a one-line message saying what to fix.
    """
    started = time.perf_counter()
    progress = progress or _no_progress
    output = _parse_output(output)
    report_path = output.with_name(f"{output.stem}-report.html")
    flat_folder = output.with_suffix("")
    if not overwrite:
        for p in (output, report_path) + ((flat_folder,) if card is not None else ()):
            if p.exists():
                raise InputError(f"{p} already exists; choose another output or pass --overwrite")
    if pixel_size_mm is not None and not (math.isfinite(pixel_size_mm) and pixel_size_mm > 0):
        raise InputError(f"--pixel-size must be a positive number of mm, got {pixel_size_mm}")
    if camera_distance_mm is not None:
        if not (math.isfinite(camera_distance_mm) and camera_distance_mm > 0):
            raise InputError(f"--camera-distance must be a positive number of mm, got {camera_distance_mm}")
        if pixel_size_mm is None:
            raise InputError("--camera-distance needs --pixel-size (the pixel size on the swatch plane, mm)")
    if sphere_z_mm is not None and pixel_size_mm is None:
        raise InputError("--sphere-z needs --pixel-size (the sphere's height is in mm)")
    if spheres and sphere_mask is not None:
        raise InputError("give the spheres with --sphere or with --sphere-mask, not both")
    warnings: list[str] = []

    chrome_paths = list_photos(chrome, "chrome sphere")
    photos = _load_photos(chrome_paths, "the chrome sphere", color_space=color_space, warnings=warnings,
                          max_pixels=max_pixels, expect=None, progress=progress, stage="Decoding chrome")
    K = len(chrome_paths)
    H, W = photos.shape
    if K < 1:
        raise InputError("no chrome photographs")
    mask = None
    if sphere_mask is not None:
        m = read_image(Path(sphere_mask), max_pixels=None)
        if m.shape[:2] != (H, W):
            raise InputError(f"{sphere_mask}: the sphere mask is {m.shape[1]}x{m.shape[0]} but the photographs "
                             f"are {W}x{H}; give a mask of their size")
        mask = m > 0 if m.ndim == 2 else np.any(m > 0, axis=2)
    fits = _locate_spheres(photos, circles=spheres, mask=mask, what="chrome sphere", warnings=warnings)
    progress("Finding highlights", 0, 1)
    sets = [(photos, fits)]
    if second is not None:
        second_photos = _load_photos(list_photos(second, "second chrome"), "the second chrome folder",
                                     color_space=color_space, warnings=warnings, max_pixels=max_pixels,
                                     expect=(K, (W, H)),
                                     progress=progress, stage="Decoding second")
        second_fits = _locate_spheres(second_photos, circles=None, mask=None, what="second-folder sphere",
                                      warnings=warnings)
        sets.append((second_photos, second_fits))
    geometries = []
    highlights: list[list[sphere_images.Highlight]] = [[] for _ in range(K)]
    labels: list[tuple[_Photos, str]] = []
    for index, (ph, fs) in enumerate(sets):
        try:
            geos = [cal.sphere_geometry(f, (H, W), pixel_size_mm=pixel_size_mm, camera_distance_mm=camera_distance_mm,
                                        centre_z_mm=sphere_z_mm) for f in fs]
        except ValueError as exc:
            raise InputError(str(exc)) from None
        geometries += geos
        found = _sphere_highlights(ph, fs)
        for k in range(K):
            highlights[k] += found[k]
        labels += [(ph, f"sphere {len(labels) + i + 1}" if index == 0 else f"sphere {len(labels) + i + 1} "
                    "(second folder)") for i in range(len(fs))]
    progress("Finding highlights", 1, 1)

    names = photos.names
    directions = np.zeros((K, 3))
    positions = np.full((K, 3), np.nan)
    miss = np.full(K, np.nan)
    confidence = np.zeros(K)
    light_warnings: list[list[str]] = [[] for _ in range(K)]
    for k in range(K):
        origins, rays, confs = [], [], []
        for s, h in enumerate(highlights[k]):
            ph, label = labels[s]
            name = ph.names[k]
            cx, cy, r = geometries[s].circle
            if not h.found:
                raise InputError(
                    f"{name}: no highlight on the chrome {label} at ({cx:.0f}, {cy:.0f}); the light was off, "
                    "behind the sphere or outside the photograph — retake it or leave the photograph out"
                )
            if h.second >= cal.SECOND_HIGHLIGHT_ERROR:
                raise InputError(
                    f"{name}: several highlights on the chrome {label} at ({cx:.0f}, {cy:.0f}) (a second one "
                    f"{h.second:.0%} as bright); photograph one light at a time and hide reflections"
                )
            if h.second >= cal.SECOND_HIGHLIGHT_WARNING:
                light_warnings[k].append(f"{label}: a second, fainter blob ({h.second:.0%} as bright) beside the "
                                         "highlight: a reflection or stray light")
            if h.saturated:
                state = ("its centroid is still accurate while it is round (roundness "
                         f"{h.roundness:.2f})") if h.roundness >= 0.7 else (
                         f"it is not round (roundness {h.roundness:.2f}): lower the exposure")
                light_warnings[k].append(f"{label}: highlight saturated ({h.saturated} px clipped); a clipped "
                                         f"highlight is a plateau and {state}")
            elif h.roundness < 0.7:
                light_warnings[k].append(f"{label}: highlight is not round (roundness {h.roundness:.2f}); "
                                         "a large or doubled light, or a dented sphere")
            if h.disc_fraction > cal.MAX_HIGHLIGHT_FRACTION:
                light_warnings[k].append(f"{label}: the highlight covers {h.disc_fraction:.1%} of the sphere; the "
                                         "light is large or the sphere not a mirror")
            P, l = cal.highlight_ray(geometries[s], h.x, h.y)
            origins.append(P)
            rays.append(l)
            confs.append(cal.highlight_confidence(h))
        rays_a = np.array(rays)
        spread = cal.max_angle_deg(rays_a)
        agree = 1.0
        position = None
        if pixel_size_mm is not None and len(rays) >= 2:
            if spread < cal.MIN_RAY_ANGLE_DEG:
                light_warnings[k].append(
                    f"the spheres see this light within {spread:.2f}° of each other: it is too far to locate "
                    "(effectively distant); place the spheres further apart for its position"
                )
            else:
                X, dist = cal.closest_point_to_rays(np.array(origins), rays_a)
                ahead = np.einsum("mc,mc->m", X[None] - np.array(origins), rays_a)
                if X[2] <= 0 or np.any(ahead <= 0):
                    light_warnings[k].append("the spheres' rays meet behind the spheres or below the swatch: "
                                             "no position; check the spheres' places and --sphere-z")
                else:
                    position = X
                    positions[k] = X
                    miss[k] = float(np.sqrt(np.mean(dist**2)))
                    agree = cal.agreement_confidence(miss_mm=miss[k], distance_mm=float(np.linalg.norm(X)))
        if position is not None:
            directions[k] = position / np.linalg.norm(position)
        else:
            mean = rays_a.sum(axis=0)
            directions[k] = mean / np.linalg.norm(mean)
            if len(rays) >= 2:
                agree = cal.agreement_confidence(spread_deg=spread)
                if spread > 1.0 and pixel_size_mm is None:
                    light_warnings[k].append(
                        f"the spheres disagree by {spread:.1f}° about this light: it is near; give --pixel-size "
                        "to locate it"
                    )
        if directions[k, 2] <= 0:
            raise InputError(f"{names[k]}: the light comes out at or below the swatch plane; check the photograph")
        confidence[k] = min(confs) * agree
    has_position = np.all(np.isfinite(positions), axis=1)
    if has_position.any() and not has_position.all():
        missing = ", ".join(names[k] for k in np.flatnonzero(~has_position))
        warnings.append(f"only some lights have a position (not {missing}); the calibration is used as distant lights")
    near = NearLights(positions) if has_position.all() else None

    intensities = None
    matte_intensity = None
    flat_fields = None
    extras: dict = {}
    if matte is not None:
        matte_intensity, matte_warnings, matte_fit = _matte_intensities(
            matte, K=K, size=(W, H), directions=directions, near=near, pixel_size_mm=pixel_size_mm,
            camera_distance_mm=camera_distance_mm, sphere_z_mm=sphere_z_mm, color_space=color_space,
            max_pixels=max_pixels, progress=progress,
        )
        warnings += matte_warnings
        extras["matte_sphere"] = matte_fit
        intensities = matte_intensity
    if card is not None:
        card_intensity, flat_fields, card_warnings = _card_flat_fields(
            card, K=K, size=(W, H), directions=directions, near=near, pixel_size_mm=pixel_size_mm,
            color_space=color_space, max_pixels=max_pixels, progress=progress,
        )
        warnings += card_warnings
        if matte_intensity is not None:
            diff = float(np.max(np.abs(matte_intensity / card_intensity - 1.0)))
            extras["matte_card_difference"] = diff
            if diff > 0.05:
                warnings.append(f"the matte sphere's and the card's intensities differ by up to {diff:.0%}; the "
                                "card's are used (they match its flat fields)")
        intensities = card_intensity
    all_circles = [(float(cx), float(cy), float(r)) for cx, cy, r in (g.circle for g in geometries)]
    created = datetime.now(timezone.utc)
    progress("Writing", 0, 1)
    try:
        write_calibration(
            output, names=names, directions=directions, confidence=confidence, image_size=(W, H),
            positions_mm=positions if has_position.any() else None, miss_mm=miss if has_position.any() else None,
            intensities=intensities, flat_fields=flat_fields, spheres=all_circles, pixel_size_mm=pixel_size_mm,
            camera_distance_mm=camera_distance_mm, color_space="srgb" if photos.srgb else "linear",
            warnings=light_warnings, created=created,
        )
        calibration = read_calibration(output)
        lights = tuple(
            LightReport(
                name=names[k], direction=directions[k], confidence=float(confidence[k]),
                position_mm=positions[k] if has_position[k] else None,
                miss_mm=float(miss[k]) if has_position[k] else None,
                intensity=None if intensities is None else np.asarray(intensities[k]),
                warnings=tuple(light_warnings[k]),
                highlights=tuple((h.x, h.y) for h in highlights[k]),
                matte_intensity=None if matte_intensity is None else np.asarray(matte_intensity[k]),
            )
            for k in range(K)
        )
        if report:
            from selvedge.capture.calibration_report import write_calibration_report

            write_calibration_report(
                report_path, calibration=calibration, lights=lights, sets=[(ph, fs) for ph, fs in sets],
                flat_fields=flat_fields, warnings=warnings, inputs={
                    "chrome": str(chrome if isinstance(chrome, (str, os.PathLike)) else chrome_paths[0].parent),
                    "second": None if second is None else str(second),
                    "matte": None if matte is None else str(matte),
                    "card": None if card is None else str(card),
                }, created=created, extras=extras,
            )
    except BaseException:
        output.unlink(missing_ok=True)
        if flat_fields is not None:
            shutil.rmtree(flat_folder, ignore_errors=True)
        raise
    progress("Writing", 1, 1)
    return CalibrationResult(
        path=output, report=report_path, calibration=calibration, lights=lights, spheres=tuple(all_circles),
        warnings=tuple(warnings), elapsed_s=time.perf_counter() - started, extras=extras,
    )


def _matte_intensities(source, *, K, size, directions, near, pixel_size_mm, camera_distance_mm, sphere_z_mm,
                       color_space, max_pixels, progress):
    """Relative RGB intensities (K, 3) from a matte sphere, warnings, and the fit's figures."""
    warnings: list[str] = []
    photos = _load_photos(list_photos(source, "matte sphere"), "the matte sphere", color_space=color_space,
                          warnings=warnings, max_pixels=max_pixels, expect=(K, size), progress=progress,
                          stage="Decoding matte")
    fit = _locate_spheres(photos, circles=None, mask=None, what="matte sphere", warnings=warnings,
                          largest_only=True)[0]
    H, W = photos.shape
    geometry = cal.sphere_geometry(fit, (H, W), pixel_size_mm=pixel_size_mm, camera_distance_mm=camera_distance_mm,
                                   centre_z_mm=sphere_z_mm)
    rows, cols = _crop_box(fit.circle, (H, W), 1.0)
    cx, cy, r = fit.circle
    yy, xx = np.mgrid[rows, cols]
    inside = ((xx - cx) ** 2 + (yy - cy) ** 2) < (0.9 * r) ** 2
    stride = max(1, int(math.sqrt(inside.sum() / MATTE_SAMPLES)))
    sel = inside[::stride, ::stride]
    xs, ys = xx[::stride, ::stride][sel], yy[::stride, ::stride][sel]
    P, n, _, valid = geometry.surface(xs, ys)
    observed = np.empty((K, len(xs), 3))
    clipped = np.zeros(len(xs), bool)
    for k in range(K):
        crop = photos.linear(k, rows, cols)[::stride, ::stride][sel]
        observed[k] = crop
        clipped |= photos.clipped(k, rows, cols)[::stride, ::stride][sel]
    use = valid & ~clipped
    if clipped.mean() > 0.2:
        warnings.append(f"the matte sphere is clipped on {clipped.mean():.0%} of its pixels; lower the exposure")
    if use.sum() < 100:
        raise InputError("the matte sphere has too few usable pixels (clipped or too small); lower the exposure")
    try:
        model = cal.shading(None if P is None else P[use], n[use], directions=directions, near=near)
        scale, residual = cal.fit_intensities(observed[:, use], model)
    except ValueError as exc:
        raise InputError(f"matte sphere: {exc}") from None
    for k in np.flatnonzero(residual > 0.08):
        warnings.append(f"{photos.names[k]}: the matte sphere fits a Lambertian sphere poorly "
                        f"({residual[k]:.0%} rms); a shadow on it or a glossy sphere?")
    return cal.normalise_intensities(scale), warnings, {"circle": fit.circle, "residual": residual.tolist()}


def _card_flat_fields(source, *, K, size, directions, near, pixel_size_mm, color_space, max_pixels, progress):
    """Relative intensities (K, 3), flat-field gains (K, h, w, 3) and warnings from a white card."""
    paths = list_photos(source, "white card")
    warnings: list[str] = []
    photos = _load_photos(paths, "the white card", color_space=color_space, warnings=warnings,
                          max_pixels=max_pixels, expect=(K, size), progress=progress, stage="Decoding card")
    H, W = photos.shape
    h, w = cal.low_resolution_shape((H, W), FLAT_FIELD_SIZE)
    full = (slice(0, H), slice(0, W))
    lows = []
    clipped_any = 0.0
    for k in range(K):
        lin = photos.linear(k, *full)
        lows.append(cv2.resize(lin, (w, h), interpolation=cv2.INTER_AREA))
        clipped_any = max(clipped_any, float(photos.clipped(k, *full).mean()))
    photos.images.clear()
    cards = np.stack(lows)
    rows, cols = cal.low_resolution_centres((H, W), (h, w))
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    if clipped_any > 0.001:
        warnings.append(f"the card is clipped on up to {clipped_any:.1%} of a photograph; lower the exposure")
    if near is not None:
        points = cal.frame_points_mm(cc.ravel(), rr.ravel(), (H, W), pixel_size_mm)
        model = cal.shading(points, np.broadcast_to([0.0, 0.0, 1.0], points.shape), near=near).reshape(K, h, w)
    else:
        model = np.broadcast_to(np.maximum(directions[:, 2], 0.0)[:, None, None], (K, h, w))
    sigma = 1.0
    try:
        gains, levels = cal.flat_field_gains(cards, model, sigma=sigma)
    except ValueError as exc:
        raise InputError(f"white card: {exc}") from None
    low, high = float(gains.min()), float(gains.max())
    if low < 0.3 or high > 3.0:
        warnings.append(f"the card's flat fields range from {low:.2f} to {high:.2f}; does the card fill the frame, "
                        "evenly lit and clean?")
    return cal.normalise_intensities(levels), gains, warnings


__all__ = [
    "CalibrationResult",
    "LightReport",
    "list_photos",
    "run_calibration",
]
