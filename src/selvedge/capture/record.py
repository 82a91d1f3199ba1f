"""The capture record: what ``capture.json`` says of a run (inputs, lights, maps, statistics).

Built from the run's :class:`~selvedge.capture.pipeline.CaptureJob` and the
figures it measured; the report page and the catalogue read it.
"""

from __future__ import annotations

import platform
from datetime import datetime, timezone
from typing import TYPE_CHECKING, Any

import numpy as np

from selvedge import __version__
from selvedge.capture.lights import tilt_slant_from_direction

if TYPE_CHECKING:
    from selvedge.capture.pipeline import CaptureJob

#: The albedo is scaled so that this percentile of its brightest channel is white.
WHITE_PERCENTILE = 99.0


def _finite_range(values: np.ndarray) -> list[float]:
    finite = values[np.isfinite(values)]
    return [float(finite.min()), float(finite.max())] if finite.size else [0.0, 0.0]


def _light_records(job: CaptureJob) -> list[dict[str, Any]]:
    spec, lights = job.spec, job.lights
    tilts, slants = tilt_slant_from_direction(lights)
    rows = []
    for k, (name, light, t, s) in enumerate(zip(spec.names, lights, tilts, slants, strict=True)):
        row: dict[str, Any] = {
            "image": name,
            "direction": [round(float(v), 9) for v in light],
            "tilt_deg": round(float(t), 6),
            "slant_deg": round(float(s), 6),
            "intensity": None if spec.intensities is None else [float(v) for v in spec.intensities[k]],
        }
        if spec.near is not None:
            assert spec.near.axes is not None and spec.near.anisotropy is not None  # set in NearLights.__post_init__
            row["position_mm"] = [round(float(v), 6) for v in spec.near.positions[k]]
            row["axis"] = [round(float(v), 9) for v in spec.near.axes[k]]
            row["anisotropy"] = float(spec.near.anisotropy[k])
        if spec.calibration_lights is not None:
            row["calibration_light"] = spec.calibration_lights[k] + 1
        rows.append(row)
    return rows


def capture_record(job: CaptureJob, facts: dict[str, Any]) -> dict[str, Any]:
    """The capture record (capture.json) from the job and what the run measured.

    ``facts``: bit_depth, channels, saturation, white_scale, height_range, p, q, statistics and
    flattened (the :class:`~selvedge.capture.flatness.LowOrderSurface` removed, or None).
    """
    spec, mask = job.spec, job.mask
    width, height = job.width, job.height
    pixel_size = spec.pixel_size_mm
    white_scale, height_range, p, q = facts["white_scale"], facts["height_range"], facts["p"], facts["q"]
    removed = facts["flattened"]
    calibration = spec.calibration
    return {
        "selvedge_version": __version__,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "input": {
            "folder": str(spec.folder.resolve()),
            "format": spec.format,
            "images": spec.names,
            "bit_depth": facts["bit_depth"],
            "channels": facts["channels"],
            "color_space": job.color_space["used"],
            "color_space_detail": job.color_space,
            "mask": spec.mask.name if spec.mask else None,
            "dark": spec.dark.name if spec.dark else None,
            "saturation": facts["saturation"],
        },
        "metadata": spec.metadata,
        "lights": _light_records(job),
        "light_model": {
            "kind": "near point lights" if spec.near is not None else "distant",
            "falloff": "inverse square and LED cos power, 1 at the frame centre" if spec.near is not None else None,
            "flat_field": bool(job.illumination.flat_field is not None),
            "calibration": None if calibration is None else str(calibration.path),
            "camera": "orthographic" if spec.camera_distance_mm is None else "perspective",
            "camera_distance_mm": spec.camera_distance_mm,
        },
        "method": job.method,
        "integration": job.integration_method,
        "flatten": None if removed is None else {
            **removed.to_dict(),
            "removed_bowl_px": removed.peak_to_valley((height, width), mask),
            "note": "a correction for swatches that lay flat: the best-fit low-order surface was removed "
            "from the height and the normals",
        },
        "image_size": {"width": width, "height": height},
        "pixel_size_mm": pixel_size,
        "physical_size_mm": None
        if pixel_size is None
        else {"width": width * pixel_size, "height": height * pixel_size},
        "maps": {
            "albedo.png": {
                "encoding": "sRGB 8-bit" + (" RGBA, alpha = mask" if mask is not None else " RGB"),
                "scale": white_scale,
                "note": f"linear albedo x scale, so the {WHITE_PERCENTILE:g}th percentile is white",
            },
            "normal.png": {"encoding": "16-bit RGB, v = (n + 1) / 2 * 65535, OpenGL (+Y)"},
            "height.tif": {"encoding": "float32, pixel units, median 0", "range_px": list(height_range)},
            "height.png": {
                "encoding": "16-bit; 0 outside the mask, 1..65535 spans range_px linearly",
                "range_px": list(height_range),
                "range_mm": None if pixel_size is None else [v * pixel_size for v in height_range],
            },
            "p.tif": {"encoding": "float32, dz/dx (x right), pixel units", "range": _finite_range(p)},
            "q.tif": {"encoding": "float32, dz/dy (y up), pixel units", "range": _finite_range(q)},
            "gloss.png": {
                "encoding": "8-bit, 255 * (1 - exp(-g)) with g the discounted highlight above the diffuse fit "
                "times the albedo scale (g = 1: as bright as white)",
                "scale": white_scale,
            },
            "confidence.png": {
                "encoding": "8-bit RGB; R fit quality (1 - residual/0.2), G fraction of images used, "
                "B overall confidence"
            },
            "robust.png": {
                "encoding": "8-bit; 255 where the robust solve discounted observations (shadows, highlights), "
                "0 where the least-squares fit to every usable image was kept"
            },
        },
        "statistics": facts["statistics"],
        "lights_assessment": {
            "condition_number": job.assessment.condition_number,
            "noise_amplification": job.assessment.noise_amplification,
            "ideal_noise_amplification": job.assessment.ideal_amplification,
            "efficiency": job.assessment.efficiency,
        },
        "warnings": job.warnings,
        "environment": {"python": platform.python_version(), "machine": platform.machine()},
    }
