"""Camera encodings: colour space from the files' tags, sRGB and JPEG captures, dark frames."""

from __future__ import annotations

import re

import numpy as np
import pytest

from selvedge.capture.pipeline import run_capture
from selvedge.maps.encoding import decode_normals
from selvedge.maps.io import read_image, read_tiff
from selvedge.synth import default_lights, synthesize
from tests.conftest import dome_normals, render_lambert, write_toml_capture

SIZE = (128, 128)
LIGHTS = default_lights(8, 45.0)


def angular_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((a * b).sum(axis=-1), -1.0, 1.0))).mean())


def capture_error(folder, out, **options) -> tuple[float, dict]:
    result = run_capture(folder, out, method="ls", **options)
    truth = read_tiff(folder / "truth" / "normal.tif")
    return angular_error(decode_normals(read_image(out / "normal.png")), truth), result


def swatch(folder, **options):
    return synthesize(folder, kind="twill", size=SIZE, lights=LIGHTS, seed=5, **options)


@pytest.fixture(scope="module")
def linear_reference(tmp_path_factory):
    root = tmp_path_factory.mktemp("linear")
    folder = swatch(root / "capture")
    return capture_error(folder, root / "maps")[0]


def test_srgb_capture_declared_srgb_matches_the_linear_one(tmp_path, linear_reference):
    folder = swatch(tmp_path / "srgb", bit_depth=8, color_space="srgb")
    assert 'color_space = "srgb"' in (folder / "capture.toml").read_text()
    error, result = capture_error(folder, tmp_path / "maps")
    assert result.record["input"]["color_space"] == "srgb"
    assert abs(error - linear_reference) < 0.5, (error, linear_reference)


def test_colour_space_is_read_from_the_files_when_not_declared(tmp_path, linear_reference):
    folder = swatch(tmp_path / "srgb", bit_depth=8, color_space="srgb")
    toml = folder / "capture.toml"
    toml.write_text(re.sub(r"^color_space = .*$", "", toml.read_text(), flags=re.M))
    error, result = capture_error(folder, tmp_path / "maps")
    detail = result.record["input"]["color_space_detail"]
    assert detail["declared"] == "auto" and detail["file"] == "srgb" and detail["used"] == "srgb"
    assert abs(error - linear_reference) < 0.5
    assert not any("colour-space" in w or "taken as linear" in w for w in result.warnings)


def test_jpeg_capture_is_decoded_as_srgb(tmp_path, linear_reference):
    folder = swatch(tmp_path / "jpeg", bit_depth=8, color_space="srgb", image_format="jpeg:92")
    assert sorted(p.suffix for p in folder.glob("img_*")) == [".jpg"] * len(LIGHTS)
    toml = folder / "capture.toml"
    toml.write_text(re.sub(r"^color_space = .*$", "", toml.read_text(), flags=re.M))
    error, result = capture_error(folder, tmp_path / "maps")
    assert result.record["input"]["color_space"] == "srgb"
    # JPEG's blocks and halved chroma cost accuracy on a 128-px twill (2.3° at quality 92), but far
    # less than decoding it as if it were linear light (9°).
    wrong, _ = capture_error(folder, tmp_path / "maps-linear", color_space="linear")
    assert error < 3.0 and wrong > 3 * error, (error, wrong)


def test_declared_colour_space_wins_over_the_tag_with_a_warning(tmp_path):
    folder = swatch(tmp_path / "srgb", bit_depth=8, color_space="srgb")
    toml = folder / "capture.toml"
    toml.write_text(toml.read_text().replace('color_space = "srgb"', 'color_space = "linear"'))
    result = run_capture(folder, tmp_path / "maps", method="ls")
    assert result.record["input"]["color_space"] == "linear"
    assert any("say they are srgb" in w and "using linear as declared" in w for w in result.warnings)


def test_untagged_8_bit_images_taken_as_linear_get_a_warning(tmp_path):
    normals, _ = dome_normals(24)
    tilts, slants = np.arange(6) * 60.0, np.full(6, 40.0)
    from selvedge.capture.lights import direction_from_tilt_slant

    images = render_lambert(normals, np.full((24, 24, 3), 0.5, np.float32), direction_from_tilt_slant(tilts, slants))
    folder = write_toml_capture(tmp_path / "c", images, tilts, slants, bit_depth=8)
    result = run_capture(folder, tmp_path / "maps", method="ls")
    assert any("taken as linear" in w and "srgb" in w for w in result.warnings)
    # Declaring it, or saying so on the command line, silences the warning.
    quiet = run_capture(folder, tmp_path / "maps2", method="ls", color_space="linear")
    assert not any("taken as linear" in w for w in quiet.warnings)


def test_dark_frame_is_subtracted(tmp_path, linear_reference):
    folder = swatch(tmp_path / "ambient", ambient=0.15, dark_frame=True)
    assert (folder / "dark.png").is_file() and 'dark = "dark.png"' in (folder / "capture.toml").read_text()
    error, result = capture_error(folder, tmp_path / "maps")
    assert result.record["input"]["dark"] == "dark.png"
    assert abs(error - linear_reference) < 0.1, (error, linear_reference)
    # Without it the ambient light reads as shading that is the same from every side: the relief flattens.
    toml = folder / "capture.toml"
    toml.write_text(re.sub(r"^dark = .*$", "", toml.read_text(), flags=re.M))
    without, _ = capture_error(folder, tmp_path / "maps-no-dark")
    assert without > error + 0.5, (without, error)


def test_a_dark_frame_of_another_size_is_refused(tmp_path):
    from selvedge.errors import InputError
    from selvedge.maps.io import write_png

    folder = swatch(tmp_path / "ambient", ambient=0.1, dark_frame=True)
    write_png(folder / "dark.png", np.zeros((10, 10, 3), np.uint16))
    with pytest.raises(InputError, match="dark frame dark.png is 10x10"):
        run_capture(folder, tmp_path / "maps")
