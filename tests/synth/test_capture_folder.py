"""Capture folders written from synthetic surfaces: files, capture.toml, ground truth."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.errors import InputError
from selvedge.maps.encoding import decode_normals
from selvedge.maps.io import read_image, read_tiff
from selvedge.synth import capture_toml, default_lights, make_surface, render, synthesize, write_capture_folder


def toml_lights(config: dict) -> np.ndarray:
    return np.array([direction_from_tilt_slant(image["tilt"], image["slant"]) for image in config["image"]])


def test_synthesize_writes_a_complete_capture_folder(tmp_path):
    folder = synthesize(tmp_path / "cap", kind="twill", size=(64, 96), seed=4)
    assert folder == tmp_path / "cap"
    names = sorted(p.name for p in folder.iterdir())
    assert names == ["capture.toml"] + [f"img_{k:02d}.png" for k in range(8)] + ["truth"]
    truth_names = {p.name for p in (folder / "truth").iterdir()}
    assert {"normal.tif", "height.tif", "albedo.tif", "normal.png", "yarn_id.tif", "truth.json"} <= truth_names
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left behind

    config = tomllib.loads((folder / "capture.toml").read_text(encoding="utf-8"))
    assert config["version"] == 1
    assert config["pixel_size_mm"] == 0.05
    assert config["color_space"] == "linear"
    meta = config["metadata"]
    assert meta["construction"] == "woven" and meta["structure"] == "twill" and meta["kind"] == "twill"
    assert meta["synthetic"] is True and meta["seed"] == 4
    assert meta["name"] and meta["fibre"]
    assert meta["period_mm"] == pytest.approx([3.2, 3.2])
    assert [image["file"] for image in config["image"]] == [f"img_{k:02d}.png" for k in range(8)]
    assert np.max(np.abs(toml_lights(config) - default_lights())) < 1e-9
    assert config["image"][1]["tilt"] == 45.0 and config["image"][1]["slant"] == 45.0  # rounded sensibly

    # Images: 16-bit RGB, linear, the render quantised.
    surface = make_surface("twill", shape=(64, 96), seed=4)
    expected = render(surface, default_lights())
    for k in range(8):
        image = read_image(folder / f"img_{k:02d}.png")
        assert image.dtype == np.uint16 and image.shape == (64, 96, 3)
        assert np.max(np.abs(image / 65535.0 - expected[k])) <= 0.5 / 65535 + 1e-7

    # Ground truth equals the surface.
    np.testing.assert_array_equal(read_tiff(folder / "truth" / "normal.tif"), surface.normal)
    np.testing.assert_array_equal(read_tiff(folder / "truth" / "height.tif"), surface.height)
    np.testing.assert_array_equal(read_tiff(folder / "truth" / "albedo.tif"), surface.albedo)
    np.testing.assert_array_equal(read_tiff(folder / "truth" / "yarn_id.tif"), surface.yarn_id)
    png = decode_normals(read_image(folder / "truth" / "normal.png"))
    assert np.max(np.abs(png - surface.normal)) < 1e-4
    record = json.loads((folder / "truth" / "truth.json").read_text(encoding="utf-8"))
    assert record["kind"] == "twill" and record["construction"] == "woven"
    assert record["period_px"] == [64.0, 64.0] and record["period_mm"] == pytest.approx([3.2, 3.2])
    assert record["relief_px"] == pytest.approx(surface.relief)
    assert record["shape"] == [64, 96]
    np.testing.assert_allclose([entry["direction"] for entry in record["lights"]], default_lights())
    assert record["render"]["specular"] == 0.0 and record["render"]["cast_shadows"] is False


def test_arbitrary_lights_round_trip_through_tilt_and_slant(tmp_path):
    rng = np.random.default_rng(0)
    lights = rng.normal(size=(7, 3))
    lights[:, 2] = np.abs(lights[:, 2]) + 0.5
    lights /= np.linalg.norm(lights, axis=1, keepdims=True)
    lights[0] = [0.0, 0.0, 1.0]  # overhead: any tilt
    surface = make_surface("plain", shape=(32, 32))
    folder = write_capture_folder(tmp_path / "c", surface, lights)
    config = tomllib.loads((folder / "capture.toml").read_text(encoding="utf-8"))
    assert np.max(np.abs(toml_lights(config) - lights)) < 1e-9


def test_specular_saturates_and_shadow_truth_is_written(tmp_path):
    folder = synthesize(
        tmp_path / "s", kind="satin", size=(64, 64), specular=1.5, shininess=20.0, cast_shadows=True,
        lights=default_lights(6, slant=75.0),
    )
    images = np.stack([read_image(folder / f"img_{k:02d}.png") for k in range(6)])
    assert images.max() == 65535  # clipped at full scale, like a camera
    record = json.loads((folder / "truth" / "truth.json").read_text(encoding="utf-8"))
    assert record["render"]["cast_shadows"] is True and record["render"]["specular"] == 1.5
    assert any(entry["saturated_fraction"] > 0 for entry in record["lights"])
    shadows = np.stack([read_image(folder / "truth" / f"shadow_{k:02d}.png") for k in range(6)])
    assert shadows.any() and set(np.unique(shadows)) <= {0, 255}
    fractions = [entry["cast_shadow_fraction"] for entry in record["lights"]]
    np.testing.assert_allclose(fractions, (shadows > 0).mean(axis=(1, 2)))


def test_existing_folder_needs_overwrite(tmp_path):
    folder = synthesize(tmp_path / "x", kind="rib", size=(32, 32))
    with pytest.raises(InputError, match="overwrite"):
        synthesize(folder, kind="jersey", size=(32, 32))
    synthesize(folder, kind="jersey", size=(32, 32), overwrite=True)
    config = tomllib.loads((folder / "capture.toml").read_text(encoding="utf-8"))
    assert config["metadata"]["structure"] == "jersey" and config["metadata"]["construction"] == "knit"


def test_metadata_strings_intensities_and_8_bit(tmp_path):
    surface = make_surface("basket", shape=(32, 32))
    metadata = {
        "name": 'Odd "quoted" name \\ with\nnewline and ünïcode',
        "fibre": None,  # drops the default
        "mill code": "A-17",
        "weights": [1, 2.5, True],
    }
    folder = write_capture_folder(
        tmp_path / "m", surface, default_lights(4, 50.0), bit_depth=8, metadata=metadata,
        intensities=np.array([[1, 1, 1], [0.5, 0.5, 0.5], [1.0, 0.9, 0.8], [2, 2, 2]]),
    )
    config = tomllib.loads((folder / "capture.toml").read_text(encoding="utf-8"))
    meta = config["metadata"]
    assert meta["name"] == metadata["name"]
    assert "fibre" not in meta
    assert meta["mill code"] == "A-17" and meta["weights"] == [1, 2.5, True]
    assert [image["intensity"] for image in config["image"]] == [1.0, 0.5, [1.0, 0.9, 0.8], 2.0]
    assert read_image(folder / "img_00.png").dtype == np.uint8


def test_capture_toml_refuses_what_it_cannot_write():
    with pytest.raises(ValueError, match="nested"):
        capture_toml(["a.png"], default_lights(3)[:1], pixel_size_mm=0.1, metadata={"a": {"b": 1}})
    with pytest.raises(ValueError, match="non-finite"):
        capture_toml(["a.png"], default_lights(3)[:1], pixel_size_mm=float("nan"))


def test_writer_checks_its_input(tmp_path):
    surface = make_surface("plain", shape=(32, 32))
    with pytest.raises(ValueError, match="at least 3"):
        write_capture_folder(tmp_path / "a", surface, default_lights(3)[:2])
    with pytest.raises(ValueError, match="shape"):
        write_capture_folder(tmp_path / "b", surface, default_lights(3), images=np.zeros((3, 8, 8, 3)))
    with pytest.raises(ValueError, match="bit_depth"):
        write_capture_folder(tmp_path / "c", surface, default_lights(3), bit_depth=12)
    assert not list(Path(tmp_path).iterdir())
