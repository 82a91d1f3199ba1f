"""Synthetic textiles with exact ground truth: procedural surfaces, rendering, capture folders.

``synthesize`` is what ``selvedge synth OUT --kind ...`` calls::

    from selvedge.synth import synthesize
    synthesize("out/twill", kind="twill", size=(512, 512), specular=0.2)

The pieces: :mod:`~selvedge.synth.surfaces` (pure numerics, a
:class:`Surface` per kind), :mod:`~selvedge.synth.render` (images from the
ground-truth normals) and :mod:`~selvedge.synth.capture_folder` (files).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import SupportsInt, cast

import numpy as np

from selvedge.synth.capture_folder import capture_toml, write_capture_folder
from selvedge.synth.render import RenderMasks, cast_shadow_mask, default_lights, render
from selvedge.synth.surfaces import (
    CONSTRUCTION,
    DEFAULT_PERIOD_PX,
    KINDS,
    Surface,
    basket,
    jersey,
    make_surface,
    normals_from_height,
    parse_colour,
    plain,
    rib,
    satin,
    twill,
)

__all__ = [
    "CONSTRUCTION",
    "DEFAULT_PERIOD_PX",
    "KINDS",
    "RenderMasks",
    "Surface",
    "basket",
    "capture_toml",
    "cast_shadow_mask",
    "default_lights",
    "jersey",
    "make_surface",
    "normals_from_height",
    "parse_colour",
    "plain",
    "render",
    "rib",
    "satin",
    "synthesize",
    "twill",
    "write_capture_folder",
]


def synthesize(
    out: Path,
    *,
    kind: str = "jersey",
    size: tuple[int, int] = (256, 256),
    lights=None,
    specular: float = 0.0,
    shininess: float = 40.0,
    anisotropy: float = 0.0,
    anisotropy_angle: float = 0.0,
    sheen_colour=None,
    sheen_roughness: float = 0.5,
    ambient: float = 0.0,
    cast_shadows: bool = False,
    noise: float = 0.0,
    colours=None,
    period_px=None,
    relief: float | None = None,
    intensities=None,
    bit_depth: int = 16,
    pixel_size_mm: float = 0.05,
    seed: int = 0,
    metadata: Mapping | None = None,
    vignetting: float = 0.0,
    color_space: str = "linear",
    image_format: str = "png",
    dark_frame: bool = False,
    calibration_shots: bool = False,
    progress=None,
    overwrite: bool = False,
) -> Path:
    """Generate a ``kind`` surface, render it and write it as a capture folder.

    Parameters
    ----------
    out : Path
        Folder to create (atomic; an existing non-empty one needs ``overwrite``).
    kind : str
        One of :data:`KINDS`: jersey, rib, plain, twill, satin, basket.
    size : (H, W)
        Image size in pixels.
    lights : array_like (K, 3), NearLights or int, optional
        Directions toward the lights, near point lights (positions in mm),
        or a count for :func:`default_lights`; default 8 lights every 45° of
        tilt at 45° slant.
    specular, shininess, ambient, cast_shadows, noise
        Rendering options, see :func:`render` (noise is drawn from ``seed``).
    anisotropy, anisotropy_angle, sheen_colour, sheen_roughness
        The anisotropic highlight and the sheen, see :func:`render`; the
        defaults render neither.  Recorded in ``truth/truth.json`` (``render``
        and, as the shading fit reports them, ``material``).
    colours : optional
        Yarn colours, sRGB hex strings or RGB triples (warp, weft for woven
        kinds); default a palette per kind.
    period_px, relief : optional
        The repeat (x, y) and height amplitude in pixels; defaults per kind.
    intensities : optional
        Light intensities, scalar, (K,) or (K, 3); written to capture.toml.
    bit_depth : 8 or 16
    pixel_size_mm : float
    seed : int
        Surface variation and image noise.
    metadata : mapping, optional
        Extra or replacement ``[metadata]`` entries.
    vignetting : float
        The lens's exposure fall-off (fraction lost in the corners).
    color_space, image_format, dark_frame
        How the photographs are encoded and whether a dark frame is written
        (see :func:`write_capture_folder`).
    calibration_shots : bool
        Also photograph two chrome spheres, a matte sphere and a white card
        under the same lights into ``calibration/`` (the rig's calibration
        shoot), and let capture.toml take its lights from ``calib.toml``,
        which ``selvedge calibrate`` makes from them.
    progress : callable(stage, done, total), optional
        Called as images are rendered and written.

    Returns
    -------
    Path
        ``out``.
    """
    if lights is None:
        lights = default_lights()
    elif np.isscalar(lights):
        lights = default_lights(int(cast(SupportsInt, lights)))  # np.isscalar narrows too widely for int()
    surface = make_surface(kind, shape=size, period_px=period_px, yarn_colours=colours, relief=relief, seed=seed)
    options = {
        "specular": float(specular),
        "shininess": float(shininess),
        "anisotropy": float(anisotropy),
        "anisotropy_angle": float(anisotropy_angle),
        "sheen_colour": None if sheen_colour is None else [float(v) for v in np.broadcast_to(
            np.asarray(sheen_colour, float), (3,))],
        "sheen_roughness": float(sheen_roughness),
        "ambient": float(ambient),
        "cast_shadows": bool(cast_shadows),
        "noise": float(noise),
        "seed": int(seed),
        "vignetting": float(vignetting),
    }
    extras = None
    if calibration_shots:
        from selvedge.synth.spheres import write_calibration_shots

        rows, cols = size
        radius = max(8, min(rows, cols) // 8)
        spheres = [(cols * 0.25, rows * 0.5, radius), (cols * 0.75, rows * 0.5, radius)]

        def extras(folder: Path) -> None:
            write_calibration_shots(
                folder / "calibration", lights, image_size=(cols, rows), pixel_size_mm=pixel_size_mm,
                spheres=spheres, intensities=intensities, vignetting=vignetting,
                bit_depth=8 if image_format != "png" else bit_depth, color_space=color_space,
                file_format="png" if image_format == "png" else "jpeg", noise=noise, seed=seed,
            )

    return write_capture_folder(
        Path(out),
        surface,
        lights,
        bit_depth=bit_depth,
        pixel_size_mm=pixel_size_mm,
        metadata=metadata,
        intensities=intensities,
        render_options=options,
        color_space=color_space,
        image_format=image_format,
        dark_frame=dark_frame,
        calibration="calib.toml" if calibration_shots else None,
        extras=extras,
        progress=progress,
        overwrite=overwrite,
    )
