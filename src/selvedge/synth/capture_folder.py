"""Write a synthetic surface as a Selvedge capture folder, with its ground truth.

Layout::

    OUT/
      capture.toml          the capture description (Selvedge capture format, version 1)
      img_00.png ...        one image per light, RGB, linear, clipped to [0, 1]
      truth/
        normal.tif          float32 (H, W, 3) unit normals (x right, y up, z to camera)
        height.tif          float32 (H, W) pixel units
        albedo.tif          float32 (H, W, 3) linear
        yarn_id.tif         int32 (H, W), -1 between yarns
        normal.png          16-bit OpenGL normal map, for eyeballing
        shadow_00.png ...   8-bit, 255 = cast shadow (only when rendered with cast shadows)
        truth.json          kind, period, relief, lights, render options, conventions

The folder is written atomically: it appears complete or not at all.
"""

from __future__ import annotations

import inspect
import json
import math
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from selvedge.capture.lights import NearLights, direction_from_tilt_slant, tilt_slant_from_direction, validate_lights
from selvedge.files import atomic_directory
from selvedge.maps.encoding import encode_normals, linear_to_srgb, quantize, srgb_to_linear
from selvedge.maps.io import write_jpeg, write_png, write_tiff
from selvedge.synth.render import RenderMasks, render, vignetting_gain
from selvedge.synth.surfaces import Surface
from selvedge.tomltext import toml_float, toml_key, toml_string, toml_value

#: Default fibre content written to the metadata, per kind.
DEFAULT_FIBRE = {
    "jersey": "cotton 95%, elastane 5%",
    "rib": "merino wool 100%",
    "plain": "cotton 100%",
    "twill": "cotton 100%",
    "satin": "silk 100%",
    "basket": "linen 100%",
}

#: Every image's light directions, recomputed from the written tilt/slant,
#: match the rendering directions to this (far below the 1e-9 promised).
DIRECTION_TOLERANCE = 1e-12

#: render()'s option defaults, recorded in truth.json next to the options used.
RENDER_DEFAULTS = {
    name: param.default
    for name, param in inspect.signature(render).parameters.items()
    if param.kind is inspect.Parameter.KEYWORD_ONLY and name not in ("intensities", "return_masks")
}

#: zlib level for the PNGs: fast, and small for these periodic images
#: (OpenCV's default setting is slower here and barely compresses).
PNG_COMPRESSION = 1

# --------------------------------------------------------------------------- TOML


def _angle_text(value: float, check) -> str:
    """The shortest decimal rounding of an angle that still passes ``check``."""
    for digits in (1, 3, 6, 9, 12):
        rounded = round(float(value), digits)
        if check(rounded):
            return toml_float(rounded)
    return toml_float(value)


def _tilt_slant_texts(direction: np.ndarray) -> tuple[str, str]:
    """Tilt and slant (degrees) as TOML numbers that reproduce ``direction``."""
    tilt, slant = (float(v) for v in tilt_slant_from_direction(direction))

    def error(t: float, s: float) -> float:
        return float(np.max(np.abs(direction_from_tilt_slant(t, s) - direction)))

    slant_text = _angle_text(slant, lambda s: error(tilt, s) <= 0.25 * DIRECTION_TOLERANCE)
    slant_value = float(slant_text)
    tilt_text = _angle_text(tilt, lambda t: error(t, slant_value) <= DIRECTION_TOLERANCE)
    if error(float(tilt_text), slant_value) > DIRECTION_TOLERANCE:  # pragma: no cover - repr always works
        tilt_text, slant_text = toml_float(tilt), toml_float(slant)
    return tilt_text, slant_text


def capture_toml(
    files: list[str],
    lights: np.ndarray | NearLights,
    *,
    pixel_size_mm: float,
    color_space: str = "linear",
    metadata: Mapping | None = None,
    intensities: np.ndarray | None = None,
    saturation: float | None = None,
    mask: str | None = None,
    dark: str | None = None,
    calibration: str | None = None,
) -> str:
    """The text of a ``capture.toml`` (format version 1) for these images and lights.

    Each image gets the tilt and slant of its light, as the shortest
    decimals that reproduce the direction to 1e-12, or, for
    :class:`NearLights`, its position in mm (with its LED axis and
    anisotropy when they are not the defaults); ``intensities`` (scalar,
    (K,) or (K, 3)) adds an ``intensity`` per image.  With ``calibration``
    (a calibration file's name) the images name no light: the calibration
    gives them.
    """
    near = lights if isinstance(lights, NearLights) else None
    lights = near.central_directions() if near is not None else np.asarray(lights, dtype=np.float64)
    intensities = _as_intensities(intensities, len(files))
    lines = [
        "# Selvedge capture",
        "version = 1",
        f"pixel_size_mm = {toml_float(pixel_size_mm)}          # size of one pixel on the swatch",
        f"color_space = {toml_string(color_space)}        # how pixel values encode light",
    ]
    if mask is not None:
        lines.append(f"mask = {toml_string(mask)}")
    if saturation is not None:
        lines.append(f"saturation = {toml_float(saturation)}")
    if dark is not None:
        lines.append(f"dark = {toml_string(dark)}                 # ambient frame, lights off: subtracted")
    if calibration is not None:
        lines.append(f"calibration = {toml_string(calibration)}   # lights from `selvedge calibrate`")
    lines.append("")
    if metadata:
        lines.append("[metadata]")
        for key, value in metadata.items():
            if value is None:
                continue
            if isinstance(value, Mapping):
                raise ValueError(f"metadata {key!r}: nested tables are not supported; flatten the keys")
            lines.append(f"{toml_key(key)} = {toml_value(value)}")
        lines.append("")
    for k, name in enumerate(files):
        lines += ["[[image]]", f"file = {toml_string(name)}"]
        if calibration is not None:
            pass
        elif near is not None:
            lines.append(f"position = {toml_value([round(float(v), 9) + 0.0 for v in near.positions[k]])}   # mm")
            assert near.axes is not None and near.anisotropy is not None  # set in NearLights.__post_init__
            default_axis = -near.positions[k] / np.linalg.norm(near.positions[k])
            if not np.allclose(near.axes[k], default_axis, atol=1e-12):
                lines.append(f"axis = {toml_value([float(v) for v in near.axes[k]])}")
            if near.anisotropy[k] > 0:
                lines.append(f"anisotropy = {toml_float(near.anisotropy[k])}")
        else:
            tilt, slant = _tilt_slant_texts(lights[k])
            lines += [f"tilt = {tilt}", f"slant = {slant}"]
        if intensities is not None and calibration is None:
            e = intensities[k]
            if np.all(e == e[0]):
                lines.append(f"intensity = {toml_float(e[0])}")
            else:
                lines.append(f"intensity = {toml_value([float(v) for v in e])}")
        lines.append("")
    return "\n".join(lines)


# --------------------------------------------------------------------------- folder


def _default_metadata(surface: Surface, pixel_size_mm: float) -> dict:
    names = list(surface.colour_names)
    named = bool(names) and not any(name.startswith("#") for name in names)
    colour: str | None
    if surface.construction == "woven" and len(names) == 2 and names[0] != names[1]:
        colour = f"{names[0]} warp, {names[1]} weft"
    else:
        colour = names[0] if names else None
    px, py = surface.period_px
    return {
        "name": f"Synthetic {names[0]} {surface.kind}" if named else f"Synthetic {surface.kind}",
        "construction": surface.construction,
        "structure": surface.kind,
        "fibre": DEFAULT_FIBRE.get(surface.kind, "unknown"),
        "colour": colour,
        "synthetic": True,
        "kind": surface.kind,
        "seed": int(surface.seed),
        "period_px": [float(px), float(py)],
        "period_mm": [round(float(px) * pixel_size_mm, 9), round(float(py) * pixel_size_mm, 9)],
        "relief_px": round(float(surface.relief), 6),
        "generator": "selvedge.synth",
    }


def shading_truth(options: Mapping) -> dict:
    """The lobes a render used, as :class:`~selvedge.capture.material.ShadingFit` names them (absent: 0 / None)."""
    from selvedge.capture.material import MODEL, shininess_roughness

    specular = float(options.get("specular") or 0.0)
    shininess = float(options.get("shininess", 40.0))
    anisotropy = float(options.get("anisotropy") or 0.0) if specular > 0 else 0.0
    colour = options.get("sheen_colour")
    sheen = [0.0, 0.0, 0.0] if colour is None else [float(v) for v in np.broadcast_to(np.asarray(colour, float), (3,))]
    has_sheen = any(v > 0 for v in sheen)
    return {
        "model": MODEL,
        "specular": specular,
        "shininess": shininess if specular > 0 else None,
        "roughness": shininess_roughness(shininess) if specular > 0 else None,
        "anisotropy": anisotropy,
        "anisotropy_angle": float(options.get("anisotropy_angle") or 0.0) % 180.0 if anisotropy > 0 else None,
        "sheen_colour": sheen,
        "sheen_roughness": float(options.get("sheen_roughness", 0.5)) if has_sheen else None,
    }


def _saturated_fraction(image: np.ndarray) -> float:
    """Fraction of pixels with some channel at or above full scale (clipped when written)."""
    clipped = image[..., 0] >= 1.0
    for c in range(1, image.shape[-1]):
        clipped |= image[..., c] >= 1.0
    return float(np.count_nonzero(clipped)) / clipped.size


def _as_intensities(intensities, count: int) -> np.ndarray | None:
    if intensities is None:
        return None
    e = np.asarray(intensities, dtype=np.float64)
    if e.ndim == 0:
        e = np.full((count,), float(e))
    if e.ndim == 1:
        e = np.repeat(e[:, None], 3, axis=1)
    if e.shape != (count, 3):
        raise ValueError(f"intensities must be a scalar, (K,) or (K, 3) for K = {count}, got {e.shape}")
    return e


def _image_format(image_format: str, bit_depth: int) -> tuple[str, int | None]:
    """(file suffix, JPEG quality or None) from ``"png"``, ``"jpeg"`` or ``"jpeg:Q"``."""
    kind, _, quality = str(image_format).partition(":")
    if kind == "png" and not quality:
        return "png", None
    if kind in ("jpeg", "jpg"):
        if bit_depth != 8:
            raise ValueError("JPEG holds 8-bit samples; pass bit_depth=8 with image_format='jpeg'")
        value = int(quality) if quality.isdigit() else (92 if not quality else -1)
        if not 1 <= value <= 100:
            raise ValueError(f"JPEG quality must be 1 to 100, got {quality!r}")
        return "jpg", value
    raise ValueError(f"image_format must be 'png', 'jpeg' or 'jpeg:QUALITY', got {image_format!r}")


def _dark_frame(surface: Surface, options: Mapping) -> np.ndarray:
    """What the camera sees with every light off: the ambient light, vignetted, with the noise."""
    ambient = float(options.get("ambient", 0.0))
    frame = np.float32(ambient) * surface.albedo.astype(np.float32)
    if options.get("vignetting"):
        frame = frame * vignetting_gain(surface.shape, float(options["vignetting"]))[..., None]
    if options.get("noise"):
        rng = np.random.default_rng(int(options.get("seed", 0)) + 7919)
        frame = frame + rng.standard_normal(frame.shape, dtype=np.float32) * np.float32(options["noise"])
    return frame


def write_capture_folder(
    out: Path,
    surface: Surface,
    lights,
    *,
    images: np.ndarray | None = None,
    bit_depth: int = 16,
    pixel_size_mm: float = 0.05,
    metadata: Mapping | None = None,
    intensities=None,
    render_options: Mapping | None = None,
    masks: RenderMasks | None = None,
    color_space: str = "linear",
    saturation: float | None = None,
    image_format: str = "png",
    dark_frame: bool = False,
    calibration: str | None = None,
    extras: Callable[[Path], None] | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    overwrite: bool = False,
) -> Path:
    """Write ``surface`` seen under ``lights`` as a capture folder with ground truth.

    Parameters
    ----------
    out : Path
        The folder to create (atomically).  An existing non-empty folder is
        an error unless ``overwrite``.
    surface : Surface
    lights : array_like (K, 3) or NearLights
        Directions toward the lights (validated like a real capture's:
        at least 3, above the surface, not coplanar), or near point lights
        (positions in mm, written as ``position`` per image).
    images : ndarray (K, H, W, 3), optional
        Linear renders of the surface.  Default: :func:`render` with
        ``render_options`` (and ``intensities``), inside the atomic write.
    bit_depth : 8 or 16
        PNG sample depth.  Values are clipped to [0, 1] first, so strong
        highlights saturate as a camera's would.
    pixel_size_mm : float
        Size of one pixel on the swatch, for ``capture.toml``.
    metadata : mapping, optional
        Entries for ``[metadata]``, over the defaults (name, construction,
        structure, fibre, colour, synthetic = true, kind, seed, period_px,
        period_mm, relief_px).  A value of None drops a default key.
    intensities : scalar, (K,) or (K, 3), optional
        Light intensities, written per image (and used when rendering here).
    render_options : mapping, optional
        Keyword arguments of :func:`render` (specular, cast_shadows, noise,
        ...); recorded in ``truth.json``.
    masks : RenderMasks, optional
        Shadow ground truth of given ``images`` (computed when rendering here).
    color_space : "linear" or "srgb"
        How the PNG values encode light; "srgb" applies the sRGB curve.
    saturation : float, optional
        Written to ``capture.toml`` as the fraction of full scale counted as clipped.
    image_format : "png" or "jpeg" (or "jpeg:Q", quality Q, default 92)
        How the photographs are written: 8/16-bit PNG, or 8-bit JPEG (lossy,
        as a camera writes it), each tagged with its colour space.
    dark_frame : bool
        Also write ``dark.png``, the frame with every light off (the render's
        ambient term, vignetted), and reference it as ``dark``.
    calibration : str, optional
        Name a calibration file for the lights instead of writing them
        (made from calibration shots with ``selvedge calibrate``); the true
        lights stay in ``truth/truth.json``.
    extras : callable(folder), optional
        Writes more into the folder before it appears (e.g. calibration shots).
    progress : callable(stage, done, total), optional
        Called as images are rendered ("render") and written ("write").
    overwrite : bool

    Returns
    -------
    Path
        ``out``.
    """
    out = Path(out)
    if bit_depth not in (8, 16):
        raise ValueError(f"bit_depth must be 8 or 16, got {bit_depth}")
    if color_space not in ("linear", "srgb"):
        raise ValueError(f"color_space must be 'linear' or 'srgb', got {color_space!r}")
    if not (math.isfinite(pixel_size_mm) and pixel_size_mm > 0):
        raise ValueError(f"pixel_size_mm must be positive, got {pixel_size_mm}")
    near = lights if isinstance(lights, NearLights) else None
    L = validate_lights(near.central_directions() if near is not None else np.asarray(lights, dtype=np.float64))
    count = L.shape[0]
    suffix, jpeg_quality = _image_format(image_format, bit_depth)
    rows, cols = surface.shape
    E = _as_intensities(intensities, count)
    options = dict(render_options or {})
    for key in ("intensities", "return_masks"):
        if key in options:
            raise ValueError(f"render_options must not set {key!r}; pass intensities= to this function")
    if images is not None:
        images = np.asarray(images)
        if images.shape != (count, rows, cols, 3):
            raise ValueError(f"images must have shape {(count, rows, cols, 3)}, got {images.shape}")

    files = [f"img_{k:02d}.{suffix}" for k in range(count)]
    meta = _default_metadata(surface, pixel_size_mm)
    if metadata:
        meta.update(metadata)
    meta = {k: v for k, v in meta.items() if v is not None}
    dtype = np.dtype(np.uint16) if bit_depth == 16 else np.dtype(np.uint8)

    rendered = images is None
    effective = {**RENDER_DEFAULTS, **options}
    with atomic_directory(out, overwrite=overwrite) as staging:
        if rendered:
            images, masks = render(
                surface, near if near is not None else L, intensities=E, return_masks=True,
                pixel_size_mm=pixel_size_mm, progress=progress, **options,
            )
        assert images is not None  # given, or rendered just above

        def save(name: str, linear: np.ndarray) -> None:
            values = linear_to_srgb(linear) if color_space == "srgb" else linear
            if jpeg_quality is not None:
                write_jpeg(staging / name, quantize(values, np.dtype(np.uint8)), quality=jpeg_quality, color_space=color_space)
            else:
                write_png(staging / name, quantize(values, dtype), compression=PNG_COMPRESSION, color_space=color_space)

        for k, name in enumerate(files):
            save(name, images[k])
            if progress is not None:
                progress("write", k + 1, count)
        dark = None
        if dark_frame:
            dark = f"dark.{suffix}"
            save(dark, _dark_frame(surface, options))
        (staging / "capture.toml").write_text(
            capture_toml(
                files, near if near is not None else L, pixel_size_mm=pixel_size_mm, color_space=color_space,
                metadata=meta, intensities=E, saturation=saturation, dark=dark, calibration=calibration,
            ),
            encoding="utf-8",
        )

        truth = staging / "truth"
        truth.mkdir()
        assert surface.normal is not None  # set in Surface.__post_init__
        write_tiff(truth / "normal.tif", surface.normal.astype(np.float32))
        write_tiff(truth / "height.tif", surface.height.astype(np.float32))
        write_tiff(truth / "albedo.tif", surface.albedo.astype(np.float32))
        truth_files = ["normal.tif", "height.tif", "albedo.tif", "normal.png"]
        if surface.yarn_id is not None:
            write_tiff(truth / "yarn_id.tif", surface.yarn_id.astype(np.int32))
            truth_files.append("yarn_id.tif")
        write_png(truth / "normal.png", encode_normals(surface.normal), compression=PNG_COMPRESSION)
        shadow_files = []
        if masks is not None and options.get("cast_shadows"):
            for k in range(count):
                name = f"shadow_{k:02d}.png"
                write_png(truth / name, masks.cast[k].astype(np.uint8) * 255, compression=PNG_COMPRESSION)
                shadow_files.append(name)

        tilt, slant = tilt_slant_from_direction(L)
        saturated = [_saturated_fraction(images[k]) for k in range(count)]
        px, py = surface.period_px
        anisotropy = None if near is None else near.anisotropy
        record = {
            "format": "selvedge-synth-truth",
            "version": 1,
            "kind": surface.kind,
            "construction": surface.construction,
            "shape": [rows, cols],
            "period_px": [float(px), float(py)],
            "period_mm": [float(px) * pixel_size_mm, float(py) * pixel_size_mm],
            "whole_repeats": surface.whole_repeats,
            "pixel_size_mm": pixel_size_mm,
            "relief_px": float(surface.relief),
            "height_range_px": [float(np.min(surface.height)), float(np.max(surface.height))],
            "seed": int(surface.seed),
            "yarn_colours": [
                {"name": name, "srgb": list(rgb), "linear": srgb_to_linear(np.array(rgb)).tolist()}
                for name, rgb in zip(surface.colour_names, surface.yarn_colours, strict=True)
            ],
            "structure": dict(surface.info),
            "conventions": {
                "frame": "x right, y up (image top), z toward the camera; pixel (row r, col c) at x = c, y = -r",
                "height": "float32 pixel units",
                "normal": (
                    "unit (-p, -q, 1)/|.| with p = dz/dx, q = dz/dy the central differences of the float32 "
                    "height (periodic continuation at the border)"
                ),
                "albedo": "linear RGB",
                "images": (f"8-bit JPEG (quality {jpeg_quality})" if jpeg_quality else f"{bit_depth}-bit PNG")
                + f", {color_space}, clipped to [0, 1]",
                "positions": "mm, capture frame: origin at the image centre on the swatch plane z = 0",
                "yarn_id": "woven: warp k -> k, weft k -> n_warp + k; knit: 0/1 stitch legs, 2 purl loop; -1 gap",
            },
            "lights": [
                {
                    "file": files[k],
                    "direction": L[k].tolist(),
                    "position_mm": None if near is None else near.positions[k].tolist(),
                    "anisotropy": None if anisotropy is None else float(anisotropy[k]),
                    "tilt": float(tilt[k]),
                    "slant": float(slant[k]),
                    "intensity": None if E is None else E[k].tolist(),
                    "saturated_fraction": saturated[k],
                    "cast_shadow_fraction": (
                        float(np.mean(masks.cast[k])) if masks is not None else None
                    ),
                    "attached_shadow_fraction": (
                        float(np.mean(masks.attached[k])) if masks is not None else None
                    ),
                }
                for k in range(count)
            ],
            "render": {
                "model": "i = e * (albedo * max(0, l.n) + specular * max(0, n.h)^shininess "
                "+ sheen_colour * pi D_charlie(n.h) V_neubelt max(0, l.n)) * visible + ambient * albedo + noise; "
                "with anisotropy the power is the Ashikhmin-Shirley exponent along anisotropy_angle "
                "(selvedge.capture.material)",
                "rendered_by_writer": rendered,
                **{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in effective.items()},
            },
            # The shading parameters in the form selvedge.capture.material.fit_shading reports them.
            "material": shading_truth(effective),
            "files": {"images": files, "dark": dark, "truth": truth_files + shadow_files},
        }
        (truth / "truth.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
        if extras is not None:
            extras(staging)
    return out
