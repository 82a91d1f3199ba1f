"""The photo check on synthetic swatches with ground truth: the demo's six kinds of swatch as ``selvedge demo``
makes them and a glossy satin, captured, fitted and re-solved as ingest does (without a catalogue), each
photograph checked as the sample page checks it (:func:`selvedge.capture.material.photo_check`).  Used by
the material benchmark (bench/material/run.py) and tests/capture/test_photo_check.py."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any
from pathlib import Path

import numpy as np

from selvedge.capture.formats import read_capture_folder
from selvedge.capture.material import PhotoCheck, ShadingFit, fit_capture, photo_check
from selvedge.capture.pipeline import run_capture
from selvedge.catalogue.ingest import photo_check_inputs, store_refined_normals
from selvedge.maps.encoding import decode_normals
from selvedge.maps.io import read_image, read_tiff
from selvedge.demo import DEMO_SAMPLES
from selvedge.synth import default_lights, synthesize

#: The glossy satin beside the demo's (champagne): a strong highlight stretched along the floats, and a sheen.
GLOSSY_SATIN: dict[str, Any] = dict(specular=0.3, shininess=80.0, anisotropy=0.8, anisotropy_angle=120.0,
                    sheen_colour=(0.5, 0.5, 0.6), sheen_roughness=0.5)


@dataclass(frozen=True)
class Swatch:
    name: str
    kind: str
    options: dict  # the render options (the ground truth of the lobes)
    folder: Path


@dataclass(frozen=True)
class Measured:
    swatch: Swatch
    fit: ShadingFit
    fit_seconds: float
    refine_seconds: float
    checks: list[PhotoCheck]
    normal_error_ps: float  # mean angle (degrees) of photometric stereo's normals from the truth
    normal_error_refined: float  # the same for the normals ingest stores (re-solved under the lobes)


def demo_swatches(base: Path, *, size: int = 256) -> list[Swatch]:
    """The first demo sample of each kind, synthesised exactly as :func:`selvedge.demo.build_demo` does
    (its lights, its specular, cast shadows, noise, colours and seed), and the glossy satin."""
    swatches = []
    seen = set()
    for index, sample in enumerate(DEMO_SAMPLES):
        kind = sample[0]
        if kind in seen:
            continue
        seen.add(kind)
        if index == 0:  # the demo's first capture: 12 lights at 45°, specular 0.15
            lights, specular = default_lights(12, slant=45.0), 0.15
        else:
            lights = default_lights(8 + 2 * (index % 3), slant=40.0 + 5 * (index % 2), tilt_offset=10.0 * index)
            specular = 0.25 if kind == "satin" else 0.1
        options: dict[str, Any] = dict(specular=specular, cast_shadows=True, noise=0.001)
        folder = synthesize(base / f"{index:02d}-{kind}", kind=kind, size=(size, size), lights=lights,
                            colours=list(sample[1]), seed=index if index else 1, overwrite=True, **options)
        swatches.append(Swatch(sample[2], kind, options, folder))
    options = {**GLOSSY_SATIN, "cast_shadows": True, "noise": 0.001}
    folder = synthesize(base / "glossy-satin", kind="satin", size=(size, size), lights=default_lights(8, slant=45.0),
                        colours=["d8c08f"], seed=3, overwrite=True, **options)
    swatches.append(Swatch("Glossy satin (anisotropic, sheen)", "satin", options, folder))
    return swatches


def measure(swatch: Swatch, maps: Path) -> Measured:
    """Capture the swatch, fit its material and re-solve its normals from the photographs as ingest does,
    and run the photo check on every photograph."""
    result = run_capture(swatch.folder, maps, overwrite=True)
    srgb = result.record["input"]["color_space"] == "srgb"
    spec = read_capture_folder(swatch.folder)
    truth = read_tiff(swatch.folder / "truth" / "normal.tif")
    before = decode_normals(read_image(maps / "normal.png"))
    start = time.perf_counter()
    with np.errstate(all="ignore"):
        fit, solved = fit_capture(spec, maps, srgb=srgb, full_output=True)
        fitted = time.perf_counter()
        if fit.specular > 0 or fit.sheen_roughness is not None:
            store_refined_normals(spec, maps, fit, srgb, solved)
    refined = time.perf_counter()
    after = decode_normals(read_image(maps / "normal.png"))
    photos, albedo, normal = photo_check_inputs(spec, maps, srgb=srgb)
    checks = [photo_check(photo, albedo, normal, light, fit) for photo, light in zip(photos, spec.directions, strict=True)]
    return Measured(swatch, fit, fitted - start, refined - fitted, checks, _angle(before, truth), _angle(after, truth))


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    cosine = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    return float(np.nanmean(np.degrees(np.arccos(cosine))))
