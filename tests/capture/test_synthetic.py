"""Capture of synthetic textiles against their exact ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from selvedge.capture.pipeline import run_capture
from selvedge.maps.encoding import decode_normals
from selvedge.maps.io import read_image, read_tiff
from selvedge.synth import default_lights, synthesize


def mean_angular_error(estimate: np.ndarray, truth: np.ndarray) -> float:
    cosine = np.sum(estimate.astype(np.float64) * truth, axis=-1)
    cosine /= np.linalg.norm(estimate, axis=-1) * np.linalg.norm(truth, axis=-1)
    return float(np.degrees(np.arccos(np.clip(cosine, -1, 1))).mean())


@pytest.mark.parametrize("kind", ["jersey", "twill"])
def test_lambertian_textile_least_squares_under_half_a_degree(tmp_path, kind):
    # Sensor noise of 0.1 % of full scale: the error is the noise's, amplified by the layout
    # (about 0.2° here); without noise it is the 16-bit encoding's, about 0.001°.
    folder = synthesize(
        tmp_path / kind, kind=kind, size=(160, 160), lights=default_lights(8, slant=40.0), noise=0.001, seed=2
    )
    out = tmp_path / "maps"
    run_capture(folder, out, method="ls")
    truth = read_tiff(folder / "truth" / "normal.tif")
    estimate = decode_normals(read_image(out / "normal.png"))
    assert mean_angular_error(estimate, truth) < 0.5


def test_full_frame_height_correlates_with_truth(tmp_path):
    folder = synthesize(tmp_path / "rib", kind="rib", size=(192, 192), lights=default_lights(8, slant=45.0), seed=5)
    out = tmp_path / "maps"
    run_capture(folder, out, method="ls")
    truth = read_tiff(folder / "truth" / "height.tif")
    height = read_tiff(out / "height.tif")
    assert np.corrcoef(height.ravel(), truth.ravel())[0, 1] > 0.99


def test_robust_beats_least_squares_with_specular_and_shadows(tmp_path):
    folder = synthesize(
        tmp_path / "satin", kind="satin", size=(160, 160), lights=default_lights(12, slant=50.0),
        specular=0.5, cast_shadows=True, noise=0.003, seed=7,
    )
    truth = read_tiff(folder / "truth" / "normal.tif")
    errors = {}
    for method in ("ls", "robust"):
        out = tmp_path / method
        run_capture(folder, out, method=method)
        errors[method] = mean_angular_error(decode_normals(read_image(out / "normal.png")), truth)
    assert errors["robust"] < 0.4 * errors["ls"]  # about 2° against 6°
    assert errors["robust"] < 2.5
    gloss = read_image(tmp_path / "robust" / "gloss.png")
    assert (gloss > 0).mean() > 0.05  # highlights found and reported
