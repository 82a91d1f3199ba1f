"""A rig as a person runs it: calibration shots, `calibrate`, then a capture that reads calib.toml."""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from selvedge.capture.calibfile import read_calibration
from selvedge.capture.calibrate import run_calibration
from selvedge.capture.flatness import fit_low_order_surface
from selvedge.capture.formats import read_capture_folder
from selvedge.capture.lights import NearLights
from selvedge.capture.pipeline import run_capture
from selvedge.errors import InputError
from selvedge.maps.encoding import decode_normals
from selvedge.maps.io import read_image, read_tiff
from selvedge.synth import default_lights, synthesize

SIZE = 384
PIXEL_MM = 150.0 / SIZE
LEDS = NearLights(default_lights(8, 45.0) * 300.0, anisotropy=2.0)


def normal_error(maps, capture) -> float:
    estimate = decode_normals(read_image(maps / "normal.png"))
    truth = read_tiff(capture / "truth" / "normal.tif")
    return float(np.degrees(np.arccos(np.clip((estimate * truth).sum(axis=-1), -1.0, 1.0))).mean())


def bowl(maps) -> float:
    height = read_tiff(maps / "height.tif")
    return fit_low_order_surface(height, degree=2).peak_to_valley(height.shape)


@pytest.fixture(scope="module")
def calibrated_rig(tmp_path_factory):
    """A plain weave under 8 LEDs with a cos² beam and 30 % vignetting, calibrated from its own shots."""
    root = tmp_path_factory.mktemp("rig")
    folder = synthesize(
        root / "rig", kind="plain", size=(SIZE, SIZE), lights=LEDS, pixel_size_mm=PIXEL_MM, noise=0.0005,
        seed=3, vignetting=0.3, calibration_shots=True,
    )
    shots = folder / "calibration"
    run_calibration(shots / "chrome", folder / "calib.toml", card=shots / "card", pixel_size_mm=PIXEL_MM)
    maps = root / "maps"
    result = run_capture(folder, maps, method="robust")
    return folder, maps, result


def test_capture_takes_its_lights_intensities_and_flat_fields_from_the_calibration(calibrated_rig):
    folder, maps, result = calibrated_rig
    spec = read_capture_folder(folder)
    assert spec.near is not None and spec.calibration_lights == tuple(range(8))
    relative = np.linalg.norm(spec.near.positions - LEDS.positions, axis=1) / np.linalg.norm(LEDS.positions, axis=1)
    assert relative.max() < 0.02
    model = result.record["light_model"]
    assert model["kind"] == "near point lights" and model["flat_field"] and model["calibration"].endswith("calib.toml")
    assert [light["calibration_light"] for light in result.record["lights"]] == list(range(1, 9))
    assert normal_error(maps, folder) < 0.5
    assert bowl(maps) < 2.0


def test_flat_fields_undo_vignetting_and_the_led_beam(calibrated_rig, tmp_path):
    folder, maps, _ = calibrated_rig
    copy = tmp_path / "rig"
    shutil.copytree(folder, copy)
    calib = copy / "calib.toml"
    calib.write_text(re.sub(r"^flat_field = .*$", "", calib.read_text(), flags=re.M))
    without = tmp_path / "maps"
    run_capture(copy, without, method="robust")
    # Vignetting and the beam leave the albedo dark in the corners without the flat fields.
    truth = read_tiff(folder / "truth" / "albedo.tif")

    def corner_to_centre(maps_dir):
        albedo = read_image(maps_dir / "albedo.png").astype(np.float64)
        ratio = albedo.mean(axis=2) / np.maximum(truth.mean(axis=2), 1e-3)
        return ratio[:48, :48].mean() / ratio[168:216, 168:216].mean()

    assert abs(corner_to_centre(maps) - 1.0) < 0.05
    assert corner_to_centre(without) < 0.85
    assert normal_error(without, folder) > normal_error(maps, folder)


def test_a_light_given_in_capture_toml_overrides_the_calibration_with_a_warning(calibrated_rig, tmp_path):
    folder, _, _ = calibrated_rig
    copy = tmp_path / "rig"
    shutil.copytree(folder, copy)
    toml = copy / "capture.toml"
    toml.write_text(toml.read_text().replace('file = "img_03.png"', 'file = "img_03.png"\nintensity = 1.0', 1))
    spec = read_capture_folder(copy)
    assert any("img_03.png" in note and "overrides calibration light 4" in note for note in spec.notes)
    text = toml.read_text().replace('file = "img_02.png"', 'file = "img_02.png"\nposition = [0.0, 212.1, 212.1]', 1)
    toml.write_text(text)
    result = run_capture(copy, tmp_path / "maps", method="ls")
    assert any("the light given in capture.toml overrides calibration light 3" in w for w in result.warnings)


def test_image_and_light_counts_must_agree(calibrated_rig, tmp_path):
    folder, _, _ = calibrated_rig
    copy = tmp_path / "rig"
    shutil.copytree(folder, copy)
    toml = copy / "capture.toml"
    text = toml.read_text()
    toml.write_text(text[: text.rindex("[[image]]")])  # drop the last image
    with pytest.raises(InputError, match="calibration has 8 lights but 7 images"):
        read_capture_folder(copy)
    # Naming the lights makes a subset fine.
    toml.write_text(toml.read_text().replace('file = "img_06.png"', 'file = "img_06.png"\nlight = 7'))
    assert read_capture_folder(copy).calibration_lights == tuple(range(7))


def test_a_calibration_outside_the_folder_needs_permission(calibrated_rig, tmp_path):
    folder, _, _ = calibrated_rig
    copy = tmp_path / "rig"
    shutil.copytree(folder, copy)
    shutil.move(copy / "calib.toml", tmp_path / "calib.toml")
    shutil.move(copy / "calib", tmp_path / "calib")
    toml = copy / "capture.toml"
    toml.write_text(toml.read_text().replace('calibration = "calib.toml"', 'calibration = "../calib.toml"'))
    with pytest.raises(InputError, match="lies outside the capture folder"):
        read_capture_folder(copy)
    spec = read_capture_folder(copy, outside_files=True)
    assert spec.calibration.path == (tmp_path / "calib.toml").resolve()


def test_a_calibration_of_another_camera_size_is_refused(calibrated_rig, tmp_path):
    folder, _, _ = calibrated_rig
    copy = tmp_path / "rig"
    shutil.copytree(folder, copy)
    calib = copy / "calib.toml"
    calib.write_text(re.sub(r"^image_size = .*$", "image_size = [640, 480]", calib.read_text(), flags=re.M))
    assert read_calibration(calib).image_size == (640, 480)
    with pytest.raises(InputError, match="calibrate with the capture's camera"):
        run_capture(copy, tmp_path / "maps")
