"""The capture job: a capture folder in, the map set of the output contract out.

This is the one module of ``capture`` that touches files: it reads the folder
(:mod:`selvedge.capture.formats`), decodes the photographs once into a stack
kept at its native sample type, solves photometric stereo in row tiles (so
float copies never exist for the whole stack), integrates the gradients and
writes the maps into a temporary folder that is renamed into place only when
everything is written.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from selvedge.capture import flatness, integration, planning, quality, report, solvers
from selvedge.capture.record import WHITE_PERCENTILE, capture_record
from selvedge.capture.formats import CaptureSpec, decide_color_space, read_capture_folder
from selvedge.capture.illumination import FlatField, Illumination
from selvedge.capture.lights import validate_lights
from selvedge.errors import InputError
from selvedge.files import atomic_directory, uninterrupted
from selvedge.maps import encoding
from selvedge.maps.io import (
    DEFAULT_MAX_PIXELS, encode_png, full_scale, probe_image, read_image, read_tiff, write_png, write_tiff,
)

METHODS = ("ls", "robust")
#: Pixels solved per tile: small enough for the tile's float copies to stay in cache.
TILE_PIXELS = 1 << 15
#: Default fraction of full scale at which a sample counts as clipped.
DEFAULT_SATURATION = 0.995
#: Longest side of the map previews embedded in report.html.
PREVIEW_SIZE = 512

#: An image is black when its brightest pixels (the 99.9th percentile) stay under this fraction
#: of full scale: its light did not fire, the lens was capped, the exposure was far too short.
BLACK_LEVEL = 0.01
#: An image is saturated when at least this fraction of its pixels is clipped in some channel.
SATURATED_PIXELS = 0.95
#: NaN and infinite samples (float images) are left out of the fit as missing observations
#: while they are at most this fraction of an image's samples; an image with more is refused.
NONFINITE_LIMIT = 0.01
#: Pixels of each image sampled (on a regular grid) to measure its brightness and clipping.
STATS_PIXELS = 1 << 18

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class ImageStats:
    """What one decoded image says about its usability (see :func:`check_images`)."""

    name: str
    bright: float  # 99.9th percentile of the finite samples, fraction of full scale
    clipped: float  # fraction of pixels clipped in some channel
    nonfinite: int  # NaN or infinite samples (inside the mask, if any)
    samples: int  # samples counted for ``nonfinite``


def image_stats(name: str, image: np.ndarray, *, saturation: float, mask: np.ndarray | None = None) -> ImageStats:
    """Brightness, clipping and non-finite samples of one image, from a grid sample (NaN/inf: every sample).

    For integer images a sample is clipped at ``saturation`` of full scale;
    float images have no full scale, so a plateau at the image's own maximum
    counts as clipped.
    """
    height, width = image.shape[:2]
    stride = max(1, int(np.sqrt(height * width / STATS_PIXELS)))
    sub = image[::stride, ::stride]
    grid = sub.reshape(sub.shape[0], sub.shape[1], -1)
    top = full_scale(image.dtype)
    nonfinite = 0
    samples = image.size if mask is None else int(mask.sum()) * (image.size // (height * width))
    if image.dtype.kind == "f":
        bad = ~np.isfinite(image)
        if mask is not None:
            bad = bad[mask]
        nonfinite = int(np.count_nonzero(bad))
        finite = np.isfinite(grid)
        values = grid[finite]
        clip = float(values.max()) if values.size else 0.0
        clipped_px = (np.where(finite, grid, -np.inf) >= clip).any(axis=2) if clip > 0 else np.zeros(grid.shape[:2], bool)
    else:
        values = grid.ravel()
        clipped_px = (grid >= saturation * top).any(axis=2)
    bright = float(np.percentile(values, 99.9)) / top if values.size else 0.0
    return ImageStats(name, bright, float(clipped_px.mean()), nonfinite, samples)


def _names(stats: list[ImageStats], limit: int = 3) -> str:
    names = [s.name for s in stats]
    if len(names) <= limit:
        return " and ".join([", ".join(names[:-1]), names[-1]]) if len(names) > 1 else names[0]
    return f"{', '.join(names[:limit])} and {len(names) - limit} more"


def _refuse_unless(
    allowed: bool, bad: list[ImageStats], every: int, *, word: str, option: str, measure: str,
    fix_all: str, fix_some, note: str = "",
) -> list[str]:
    """Refuse ``bad`` images (InputError naming them, and how to fix it) unless ``allowed``; else a warning."""
    one = len(bad) == 1
    if allowed:
        return [f"{_names(bad)} {'is' if one else 'are'} {word}; used anyway ({option}){note}"]
    if len(bad) == every:
        raise InputError(f"every image is {word} ({measure}): {fix_all.rstrip(';')}; pass {option} to use them anyway")
    raise InputError(
        f"{_names(bad)} {'is' if one else 'are'} {word} ({measure}): {fix_some(one)} pass {option} to use "
        f"{'it' if one else 'them'} anyway"
    )


def check_images(
    stats: list[ImageStats], *, allow_dark: bool = False, allow_saturated: bool = False
) -> list[str]:
    """Refuse an unusable image set (InputError); returns warnings for what is used anyway.

    - NaN or infinite samples: never usable.  Up to :data:`NONFINITE_LIMIT` of
      an image's samples (an HDR merge's dead pixels) are left out of the fit
      like saturated samples, with a warning; an image with more is refused.
    - Black images (:data:`BLACK_LEVEL`) are refused unless ``allow_dark``.
    - Saturated images (:data:`SATURATED_PIXELS`) are refused unless ``allow_saturated``.
    """
    warnings: list[str] = []
    for s in stats:
        if s.samples and s.nonfinite / s.samples > NONFINITE_LIMIT:
            raise InputError(
                f"{s.name}: {s.nonfinite / s.samples:.1%} of its samples are NaN or infinite, which no "
                f"photograph holds; re-export it with finite values (up to {NONFINITE_LIMIT:.0%} are left out "
                "as missing observations)"
            )
    nonfinite = [s for s in stats if s.nonfinite]
    if nonfinite:
        total = sum(s.nonfinite for s in nonfinite)
        warnings.append(
            f"{total:,} NaN or infinite sample(s) in {_names(nonfinite)}; they were left out of the fit "
            "as missing observations"
        )
    dark = [s for s in stats if s.bright < BLACK_LEVEL]
    if dark:
        level = max(s.bright for s in dark)
        warnings += _refuse_unless(
            allow_dark, dark, len(stats), word="black", option="--allow-dark",
            measure=f"the brightest pixels reach {level:.1%} of full scale",
            fix_all="the lights did not fire, the lens is capped or the exposure is far too short",
            fix_some=lambda one: f"{'its light' if one else 'their lights'} did not fire or the exposure is far too "
            f"short; reshoot {'it' if one else 'them'}, or",
        )
    saturated = [s for s in stats if s.clipped >= SATURATED_PIXELS and s not in dark]
    if saturated:
        share = min(s.clipped for s in saturated)
        warnings += _refuse_unless(
            allow_saturated, saturated, len(stats), word="saturated", option="--allow-saturated",
            measure=f"at least {share:.0%} of the pixels at full scale",
            fix_all="lower the exposure or the lights' power;",
            fix_some=lambda one: "lower the exposure or " + ("that light's" if one else "those lights'") + " power;",
            note=": clipped samples are left out of the fit",
        )
    return warnings


@dataclass
class CaptureResult:
    """Where the maps went and the run's record (the content of capture.json)."""

    output: Path
    record: dict[str, Any]
    warnings: list[str] = field(default_factory=list)


def _no_progress(stage: str, done: int, total: int) -> None:
    return None


def _workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


class _Pool(ThreadPoolExecutor):
    """A thread pool that an interrupting signal cannot leave running behind the job.

    A signal handler that raises (as the command line's do) could otherwise
    fire inside ``submit`` while it starts a thread: the thread would run,
    unknown to the pool, after the job unwound and its temporary folder was
    removed.  Submissions are :func:`~selvedge.files.uninterrupted`, so
    threads start whole; leaving the ``with`` block on an exception cancels
    the queued work and waits for the running tasks.
    """

    def submit(self, fn, /, *args, **kwargs):
        with uninterrupted():
            return super().submit(fn, *args, **kwargs)

    def __exit__(self, exc_type, exc_val, exc_tb):
        self.shutdown(wait=True, cancel_futures=exc_type is not None)
        return False


def _check_sizes(spec: CaptureSpec, *, max_pixels: int | None) -> tuple[int, int]:
    """(height, width) shared by every image, from their headers; refuses mismatches and oversize."""
    infos = [probe_image(path) for path in spec.images]
    first = infos[0]
    for path, info in zip(spec.images, infos, strict=True):
        if (info.width, info.height) != (first.width, first.height):
            raise InputError(
                f"{path.name} is {info.width}x{info.height} but {spec.images[0].name} is "
                f"{first.width}x{first.height}; all images of a capture must have the same size"
            )
        if max_pixels is not None and info.pixels > max_pixels:
            raise InputError(
                f"{path.name}: {info.width}x{info.height} has {info.pixels:,} pixels, over the limit of "
                f"{max_pixels:,}; downscale the images or raise --max-pixels"
            )
    return first.height, first.width


def _load_stack(
    spec: CaptureSpec, height: int, width: int, *, max_pixels, progress: Progress,
    saturation: float = DEFAULT_SATURATION, mask: np.ndarray | None = None, stats: list[ImageStats] | None = None,
) -> np.ndarray:
    """Decode every image into one (K, H, W, C) array of the images' own sample type.

    ``stats``, if given, receives each image's :class:`ImageStats` (measured on
    the decoding threads).
    """
    K = len(spec.images)
    stack: np.ndarray | None = None
    channels = None
    done = 0

    def decode(path: Path) -> tuple[np.ndarray, ImageStats | None]:
        image = read_image(path, max_pixels=max_pixels)
        if stats is None or image.shape[:2] != (height, width):
            return image, None
        return image, image_stats(path.name, image, saturation=saturation, mask=mask)

    with _Pool(_workers()) as pool:
        for k, (image, image_stat) in enumerate(pool.map(decode, spec.images)):
            if stats is not None and image_stat is not None:
                stats.append(image_stat)
            if image.shape[:2] != (height, width):
                raise InputError(f"{spec.images[k].name}: decoded size differs from its header; re-export it")
            if stack is None:
                channels = 1 if image.ndim == 2 else image.shape[2]
                stack = np.empty((K, height, width, channels), image.dtype)
            elif image.dtype != stack.dtype:
                raise InputError(
                    f"{spec.images[k].name} has {image.dtype} samples but {spec.images[0].name} has "
                    f"{stack.dtype}; give every image the same bit depth"
                )
            c = 1 if image.ndim == 2 else image.shape[2]
            if c != channels:
                raise InputError(
                    f"{spec.images[k].name} has {c} channel(s) but {spec.images[0].name} has {channels}; "
                    "give every image the same colour layout"
                )
            stack[k] = image.reshape(height, width, channels)
            done += 1
            progress("decode", done, K)
    assert stack is not None
    return stack


def _load_mask(spec: CaptureSpec, height: int, width: int) -> np.ndarray | None:
    if spec.mask is None:
        return None
    image = read_image(spec.mask, max_pixels=None)
    if image.shape[:2] != (height, width):
        raise InputError(
            f"mask {spec.mask.name} is {image.shape[1]}x{image.shape[0]} but the images are {width}x{height}; "
            "give a mask of the images' size"
        )
    mask = image > 0 if image.ndim == 2 else np.any(image > 0, axis=2)
    if not mask.any():
        raise InputError(f"mask {spec.mask.name} is empty; mark the sample with non-zero pixels")
    return mask


def _linear(raw: np.ndarray, lut: np.ndarray | None, top: float, srgb: bool) -> np.ndarray:
    """Code values (any layout) as linear float32 light, full scale 1."""
    if lut is not None and srgb:
        return lut[raw]
    values = raw.astype(np.float32)
    if top != 1.0:
        values *= np.float32(1.0 / top)
    return values


def _solve_tiles(
    stack: np.ndarray,
    illumination: Illumination,
    *,
    mask: np.ndarray | None,
    dark: np.ndarray | None,
    srgb: bool,
    saturation: float,
    method: str,
    progress: Progress,
) -> dict[str, np.ndarray]:
    """Solve over row tiles of the stack; returns full-size per-pixel arrays.

    ``dark`` (H, W, C), of the stack's sample type, is subtracted from every
    image in linear light before the observations are divided by the light.
    """
    K, H, W, C = stack.shape
    lut = encoding.decode_lut(stack.dtype, srgb=srgb)
    top = full_scale(stack.dtype)
    clip_code = saturation * top if stack.dtype.kind != "f" else np.inf
    out: dict[str, np.ndarray] = {
        "normals": np.full((H, W, 3), np.nan, np.float32),
        "albedo": np.zeros((H, W, C), np.float32),
        "residual": np.full((H, W), np.nan, np.float32),
        "used": np.zeros((H, W), np.uint16),
        "shadowed": np.zeros((H, W), np.uint16),
        "highlight": np.zeros((H, W), np.uint16),
        "saturated": np.zeros((H, W), np.uint16),
        "gloss": np.zeros((H, W), np.float32),
        "fallback": np.ones((H, W), bool),
    }
    rows = max(1, TILE_PIXELS // W)
    starts = list(range(0, H, rows))
    solve = solvers.solve_robust if method == "robust" else solvers.solve_least_squares

    def work(r0: int) -> None:
        with np.errstate(all="ignore"):  # masked-out and unsolvable pixels divide by zero by design
            _work(r0)

    def _work(r0: int) -> None:
        r1 = min(H, r0 + rows)
        raw = stack[:, r0:r1].reshape(K, (r1 - r0) * W, C)
        select = None
        if mask is not None:
            select = np.flatnonzero(mask[r0:r1].ravel())
            if select.size == 0:
                return
            raw = raw[:, select]
        # Channel planes (C, K, n) for the solvers, converted to linear float in one pass.
        planar = np.moveaxis(raw, 2, 0)
        values = _linear(planar, lut, top, srgb)
        if dark is not None:
            ambient = dark[r0:r1].reshape((r1 - r0) * W, C)
            ambient = _linear(np.moveaxis(ambient if select is None else ambient[select], 1, 0), lut, top, srgb)
            values -= ambient[:, None]
            np.maximum(values, 0.0, out=values)
        lights, divisor = illumination.tile(r0, r1, select)
        if divisor is not None:
            values /= divisor if C == divisor.shape[0] else divisor.mean(axis=0, keepdims=True)
        valid = None
        if stack.dtype.kind == "f":
            finite = np.isfinite(values)
            if not finite.all():  # NaN/inf: missing observations (check_images bounds how many)
                values[~finite] = 0.0
                valid = finite.all(axis=0)
        elif raw.max() >= clip_code:
            valid = np.all(planar < clip_code, axis=0)
        solution = solve(values, lights, valid=valid, channel_axis=0)
        for name in out:
            target = out[name][r0:r1].reshape((r1 - r0) * W, *out[name].shape[2:])
            source = getattr(solution, name)
            if select is None:
                target[...] = source
            else:
                target[select] = source

    done = 0
    # The tiles already keep every core busy: BLAS threads inside them would
    # only compete for the same cores.
    with threadpool_limits(limits=1, user_api="blas"), _Pool(_workers()) as pool:
        for _ in pool.map(work, starts):
            done += 1
            progress("solve", done, len(starts))
    return out


def _albedo_scale(albedo: np.ndarray, mask: np.ndarray | None) -> float:
    # A percentile of up to ~1M pixels on a regular grid is as good a white
    # point as one of all 24M, at a fraction of the sort.
    stride = max(1, int(np.sqrt(albedo.shape[0] * albedo.shape[1] / 1_000_000)))
    brightest = albedo[::stride, ::stride].max(axis=2)
    values = brightest[mask[::stride, ::stride]] if mask is not None else brightest.ravel()
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return 1.0
    white = float(np.percentile(values, WHITE_PERCENTILE))
    return 1.0 / white if white > 0 else 1.0


def _preview(image: np.ndarray) -> bytes:
    """A downscaled copy (longest side PREVIEW_SIZE) as PNG bytes for the report."""
    import cv2

    h, w = image.shape[:2]
    factor = PREVIEW_SIZE / max(h, w)
    if factor < 1:
        image = cv2.resize(image, (max(1, round(w * factor)), max(1, round(h * factor))), interpolation=cv2.INTER_AREA)
    if image.dtype == np.uint16:
        image = (image >> 8).astype(np.uint8)
    return encode_png(image)


@dataclass
class CaptureJob:
    """Everything one capture run decided before the pixels are decoded."""

    spec: CaptureSpec
    lights: np.ndarray
    assessment: planning.LayoutAssessment
    warnings: list[str]
    mask: np.ndarray | None
    method: str
    integration_method: str
    height: int
    width: int
    max_pixels: int | None
    progress: Progress
    color_space: dict[str, Any]
    flatten: int
    allow_dark: bool = False
    allow_saturated: bool = False
    illumination: Illumination = field(init=False)

    @property
    def srgb(self) -> bool:
        return self.color_space["used"] == "srgb"


def _illumination(spec: CaptureSpec, lights: np.ndarray, height: int, width: int) -> Illumination:
    """The capture's light model: intensities, flat fields from the calibration, near lights."""
    flat = None
    calibration = spec.calibration
    if calibration is not None and calibration.flat_field_files:
        if tuple(calibration.image_size) != (width, height):
            raise InputError(
                f"the calibration's photographs are {calibration.image_size[0]}x{calibration.image_size[1]} but "
                f"the capture's images are {width}x{height}; calibrate with the capture's camera and framing"
            )
        chosen = spec.calibration_lights or tuple(range(len(lights)))
        gains = np.stack([read_tiff(calibration.flat_field_files[k]) for k in chosen])
        flat = FlatField(gains, (height, width))
    return Illumination(
        directions=lights,
        shape=(height, width),
        intensities=spec.intensities,
        flat_field=flat,
        near=spec.near,
        pixel_size_mm=spec.pixel_size_mm,
    )


def run_capture(
    folder: Path,
    output: Path,
    *,
    method: str | None = None,
    integration_method: str | None = None,
    max_pixels: int | None = DEFAULT_MAX_PIXELS,
    overwrite: bool = False,
    progress: Progress | None = None,
    color_space: str | None = None,
    flatten: int | None = None,
    outside_files: bool = False,
    allow_dark: bool = False,
    allow_saturated: bool = False,
) -> CaptureResult:
    """Run photometric stereo on a capture folder and write the map set to ``output``.

    Parameters
    ----------
    folder : Path
        A capture folder (capture.toml, DiLiGenT or .lp layout).
    output : Path
        Output folder; written atomically (a failed run leaves nothing).
    method : {"ls", "robust"}, optional
        Solver; default ``robust`` for 4 or more images, ``ls`` for 3.
    integration_method : {"fc", "dct", "masked"}, optional
        Normal integration; default ``masked`` when the capture has a mask,
        ``dct`` otherwise.
    max_pixels : int, optional
        Refuse images with more pixels (checked before decoding).
    overwrite : bool
        Replace an existing output folder.
    progress : callable(stage, done, total), optional
        Called as the work advances.
    color_space : {"auto", "linear", "srgb"}, optional
        How pixel values encode light, over the capture's own ``color_space``.
    flatten : int, optional
        Degree of the low-order surface to remove from the height (0: none),
        over the capture's own ``flatten``.
    outside_files : bool
        Let capture.toml's calibration file lie outside the folder.
    allow_dark, allow_saturated : bool
        Use black or saturated images instead of refusing the capture (see
        :func:`check_images`; NaN and infinite samples are never used).
    """
    progress = progress or _no_progress
    started = time.perf_counter()
    folder = Path(folder)
    output = Path(output)
    if output.exists() and not overwrite and (not output.is_dir() or any(output.iterdir())):
        raise InputError(f"{output} already exists; choose another output or pass --overwrite")
    spec = read_capture_folder(folder, outside_files=outside_files)
    warnings: list[str] = list(spec.notes)
    try:
        lights = validate_lights(spec.directions, names=spec.names)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    K = len(lights)
    if method is None:
        method = "robust" if K >= 4 else "ls"
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    if method == "robust" and K < 4:
        raise InputError(f"the robust solver needs at least 4 images, this capture has {K}; use --method ls")
    height, width = _check_sizes(spec, max_pixels=max_pixels)
    mask = _load_mask(spec, height, width)
    if integration_method is None:
        integration_method = "masked" if mask is not None else "dct"
    if integration_method not in integration.METHODS:
        raise InputError(
            f"unknown integration method {integration_method!r}; use one of {', '.join(integration.METHODS)}"
        )
    degree = spec.flatten if flatten is None else int(flatten)
    if not 0 <= degree <= 4:
        raise InputError(f"flatten takes the degree of the surface to remove, 1 to 4 (0: off), got {degree}")
    assessment = planning.assess_layout(lights, names=spec.names)
    warnings.extend(assessment.warnings)
    job = CaptureJob(
        spec=spec, lights=lights, assessment=assessment, warnings=warnings, mask=mask, method=method,
        integration_method=integration_method, height=height, width=width, max_pixels=max_pixels,
        progress=progress, color_space=decide_color_space(spec, color_space, warnings), flatten=degree,
        allow_dark=allow_dark, allow_saturated=allow_saturated,
    )
    job.illumination = _illumination(spec, lights, height, width)

    # Maps are encoded on a writer pool as soon as each is ready, overlapping
    # the encoding (single-threaded in OpenCV) with the rest of the work.
    with atomic_directory(output, overwrite=overwrite) as staging, _Pool(_workers()) as writer:
        pending = []

        def save(write: Callable, name: str, data: np.ndarray) -> None:
            pending.append(writer.submit(write, staging / name, data))

        with np.errstate(all="ignore"):  # unsolved pixels are NaN by design; no floating-point warnings
            record = _capture_into(staging, save, job)
        for future in pending:
            future.result()
        record["elapsed_s"] = round(time.perf_counter() - started, 3)
        record_text = json.dumps(record, indent=2, allow_nan=False, default=_json_default)
        (staging / "capture.json").write_text(record_text, encoding="utf-8")
    progress("write", 1, 1)
    return CaptureResult(output=output, record=record, warnings=warnings)


def _load_dark(job: CaptureJob, stack: np.ndarray) -> np.ndarray | None:
    """The dark frame, checked against the stack's size and sample type."""
    path = job.spec.dark
    if path is None:
        return None
    dark = read_image(path, max_pixels=job.max_pixels)
    if dark.dtype.kind == "f" and not np.isfinite(dark).all():
        raise InputError(
            f"dark frame {path.name} has NaN or infinite samples; re-export it with finite values"
        )
    channels = stack.shape[3]
    if dark.ndim == 2:
        dark = dark[..., None]
    if dark.shape[:2] != (job.height, job.width) or dark.shape[2] != channels or dark.dtype != stack.dtype:
        raise InputError(
            f"dark frame {path.name} is {dark.shape[1]}x{dark.shape[0]}, {dark.shape[2]} channel(s), {dark.dtype}; "
            f"it must match the images ({job.width}x{job.height}, {channels} channel(s), {stack.dtype}): "
            "shoot it with the same camera settings, lights off"
        )
    return dark


def _solve(job: CaptureJob, stack: np.ndarray, dark: np.ndarray | None) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve the normals and integrate them: (solved arrays, normals, height, p, q).

    Near lights are evaluated at each pixel's point on the swatch plane: a
    second pass at the integrated height was tried and changes a textile's
    normals by under 0.02° at 300 mm (its relief is a millimetre or two),
    while any bend in the first pass's height would feed back into the lights.
    """
    spec, mask = job.spec, job.mask
    saturation = spec.saturation if spec.saturation is not None else DEFAULT_SATURATION
    solved = _solve_tiles(
        stack, job.illumination, mask=mask, dark=dark, srgb=job.srgb, saturation=saturation,
        method=job.method, progress=job.progress,
    )
    region = mask if mask is not None else np.ones((job.height, job.width), bool)
    normals = solved["normals"]
    solved_px = region & np.isfinite(normals).all(axis=2)
    normals[region & ~solved_px] = (0.0, 0.0, 1.0)
    job.progress("integrate", 0, 1)
    p, q = integration.gradients_from_normals(normals, mask=mask)
    height_map = integration.integrate_gradients(p, q, method=job.integration_method, mask=mask)
    job.progress("integrate", 1, 1)
    solved["unsolved"] = region & ~solved_px
    return solved, normals, height_map, p, q


def _capture_into(staging: Path, save: Callable[[Callable, str, np.ndarray], None], job: CaptureJob) -> dict[str, Any]:
    """Solve, integrate and hand each map to ``save``; returns the capture record."""
    spec, lights, mask, warnings = job.spec, job.lights, job.mask, job.warnings
    height, width = job.height, job.width
    K = len(lights)
    saturation = spec.saturation if spec.saturation is not None else DEFAULT_SATURATION
    per_image: list[ImageStats] = []
    stack = _load_stack(
        spec, height, width, max_pixels=job.max_pixels, progress=job.progress, saturation=saturation,
        mask=mask, stats=per_image,
    )
    warnings.extend(check_images(per_image, allow_dark=job.allow_dark, allow_saturated=job.allow_saturated))
    channels = stack.shape[3]
    solved, normals, height_map, p, q = _solve(job, stack, _load_dark(job, stack))
    bit_depth = int(stack.dtype.itemsize * 8)
    floating = stack.dtype.kind == "f"  # no full scale: what the fit left out was NaN/inf, reported above
    del stack

    region = mask if mask is not None else np.ones((height, width), bool)
    unsolved = int(solved.pop("unsolved").sum())
    if unsolved:
        warnings.append(
            f"{unsolved:,} pixel(s) had fewer than three usable images and no normal; "
            "they are flat in the maps"
        )
    removed = None
    if job.flatten:
        height_map, normals, removed = flatness.flatten_surface(height_map, normals, mask=mask, degree=job.flatten)
        p, q = integration.gradients_from_normals(normals, mask=mask)
    normal16 = encoding.encode_normals(normals, mask=mask)
    save(write_png, "normal.png", normal16)
    stats = quality.summary_statistics(
        residual=solved["residual"][region],
        used=solved["used"][region],
        shadowed=solved["shadowed"][region],
        highlight=solved["highlight"][region],
        saturated=solved["saturated"][region],
        image_count=K,
    )
    if stats["saturated_fraction"] > 0 and not floating:
        warnings.append(
            f"{stats['saturated_fraction']:.2%} of the observations are saturated (at or above "
            f"{saturation:.3g} of full scale); they were treated as outliers. Lower the exposure to keep them"
        )
    if stats["residual_median"] > 0.1:
        warnings.append(
            f"median fit residual is {stats['residual_median']:.1%} of the albedo: the lights or the "
            "images may not match (check the light file and the image order)"
        )

    albedo = solved["albedo"]
    if channels == 1:
        albedo = np.repeat(albedo, 3, axis=2)
    white_scale = _albedo_scale(albedo, mask)
    albedo8 = encoding.linear_to_srgb8(albedo * white_scale)
    if mask is not None:
        albedo8 = np.dstack([albedo8, mask.astype(np.uint8) * 255])
        albedo8[~mask, :3] = 0
    save(write_png, "albedo.png", albedo8)
    # Highlights are often brighter than white: compress so strong ones stay distinguishable.
    gloss8 = encoding.quantize(1.0 - np.exp(-solved["gloss"] * white_scale), np.uint8)
    if mask is not None:
        gloss8[~mask] = 0
    save(write_png, "gloss.png", gloss8)
    confidence8 = encoding.quantize(
        quality.confidence_channels(solved["residual"], solved["used"], K, mask=mask), np.uint8
    )
    save(write_png, "confidence.png", confidence8)
    # Which fit each pixel kept: the robust one only where discounting its outliers was significant.
    robust8 = np.where(solved["fallback"], 0, 255).astype(np.uint8)
    if mask is not None:
        robust8[~mask] = 0
    save(write_png, "robust.png", robust8)
    stats["robust_fraction"] = float(np.mean(~solved["fallback"][region])) if job.method == "robust" else 0.0

    if mask is not None:
        p = np.where(mask, p, np.nan).astype(np.float32)
        q = np.where(mask, q, np.nan).astype(np.float32)
    height16, height_range = encoding.encode_height(height_map, mask=mask)
    save(write_png, "height.png", height16)
    for name, data in (("height.tif", height_map), ("p.tif", p), ("q.tif", q)):
        save(write_tiff, name, data)
    job.progress("write", 0, 1)

    record = capture_record(job, {
        "bit_depth": bit_depth, "channels": channels, "saturation": saturation, "white_scale": white_scale,
        "height_range": height_range, "p": p, "q": q, "statistics": stats, "flattened": removed,
    })
    previews = {
        "albedo": _preview(albedo8),
        "normal": _preview(normal16),
        "height": _preview(height16),
        "gloss": _preview(gloss8),
        "confidence": _preview(confidence8),
        "robust": _preview(robust8),
    }
    html = report.render_report(
        {
            **record,
            "input": record["input"]["folder"],
            "format": spec.format,
            "date": record["created"],
            "image_size": [width, height],
            "lights_assessment": job.assessment,
            "light_names": spec.names,
            **_report_facts(job, record),
        },
        images=previews,
        lights=lights,
        residual_histogram=quality.residual_histogram(solved["residual"][region]),
        warnings=warnings,
    )
    (staging / "report.html").write_text(html, encoding="utf-8")
    return record


def _report_facts(job: CaptureJob, record: dict[str, Any]) -> dict[str, str]:
    """Short texts for the report's facts: how the lights were modelled, the colour space, flattening."""
    model = record["light_model"]
    light = model["kind"] + (" with flat fields" if model["flat_field"] else "")
    if model["calibration"]:
        light += f" (calibration {Path(model['calibration']).name})"
    space = job.color_space
    facts = {"light_model": light, "color_space": f"{space['used']} ({space['declared']}; file: {space['file_tag']})"}
    if record["flatten"]:
        facts["flatten"] = f"degree {record['flatten']['degree']}, {record['flatten']['removed_bowl_px']:.2f} px removed"
    return facts


def _json_default(value: Any) -> Any:
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
