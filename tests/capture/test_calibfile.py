"""The calibration file: writing, reading, refusing bad files, flat fields; ``selvedge calibrate`` as a user runs it."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from selvedge.capture.calibfile import Calibration, read_calibration, write_calibration
from selvedge.capture.calibrate import run_calibration
from selvedge.capture.lights import NearLights, direction_from_tilt_slant
from selvedge.errors import InputError
from selvedge.maps.io import write_tiff
from selvedge.synth.spheres import write_calibration_shots

SELVEDGE = Path(sys.executable).with_name("selvedge")
LIGHTS = direction_from_tilt_slant(np.arange(6) * 60.0 + 15.0, np.tile([30.0, 50.0, 70.0], 2))
SHOTS = dict(image_size=(320, 240), pixel_size_mm=0.2, spheres=[(160.0, 120.0, 100.0)])


def run(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(SELVEDGE), *map(str, args)], capture_output=True, text=True, timeout=300)


def assert_user_error(result: subprocess.CompletedProcess, fragment: str) -> None:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert fragment.lower() in lines[0].lower(), lines[0]


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    return write_calibration_shots(tmp_path_factory.mktemp("cf") / "shots", LIGHTS, **SHOTS)


def sample_file(tmp_path: Path, *, near: bool = True, flats: bool = True) -> Path:
    K = 3
    d = direction_from_tilt_slant([0.0, 120.0, 240.0], [40.0, 40.0, 40.0])
    gains = np.ones((K, 6, 8, 3), np.float32)
    gains[1, :, :4] = 0.8
    return write_calibration(
        tmp_path / "calib.toml", names=["a.png", "b.png", "c.png"], directions=d * 2.0, confidence=[0.9, 1.0, 0.5],
        image_size=(80, 60), positions_mm=d * 300.0 if near else None, miss_mm=[0.1, 0.2, 0.3] if near else None,
        intensities=[[1.0, 1.0, 1.0], [0.9, 1.0, 1.1], [1.1, 1.0, 0.9]], flat_fields=gains if flats else None,
        spheres=[(40.0, 30.0, 20.0)], pixel_size_mm=0.5, camera_distance_mm=None,
        warnings=[[], ['light "b" is "odd"'], []],
    )


def test_round_trip(tmp_path):
    path = sample_file(tmp_path)
    calib = read_calibration(path)
    assert isinstance(calib, Calibration)
    assert calib.names == ("a.png", "b.png", "c.png") and calib.image_size == (80, 60)
    np.testing.assert_allclose(np.linalg.norm(calib.directions, axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(calib.confidence, [0.9, 1.0, 0.5])
    assert isinstance(calib.near, NearLights) and calib.near.positions.shape == (3, 3)
    np.testing.assert_allclose(calib.miss_mm, [0.1, 0.2, 0.3])
    assert calib.intensities.shape == (3, 3) and calib.pixel_size_mm == 0.5 and calib.camera_distance_mm is None
    assert [p.name for p in calib.flat_field_files] == ["flat_00.tif", "flat_01.tif", "flat_02.tif"]
    assert calib.warnings[1] == ('light "b" is "odd"',)
    doc = tomllib.loads(path.read_text())
    assert doc["format"] == "selvedge-calibration" and doc["version"] == 1
    assert doc["light"][1]["flat_field"] == "calib/flat_01.tif"


def test_flat_field_upsamples_bilinearly_and_defaults_to_one(tmp_path):
    calib = read_calibration(sample_file(tmp_path))
    gain = calib.flat_field(1, (60, 80))
    assert gain.shape == (60, 80, 3) and gain.dtype == np.float32
    assert gain[30, 5, 0] == pytest.approx(0.8) and gain[30, 75, 0] == pytest.approx(1.0)
    assert 0.8 < gain[30, 40, 0] < 1.0  # bilinear across the step
    assert calib.flat_field(0, (30, 40)).shape == (30, 40, 3)  # half resolution, same framing
    with pytest.raises(ValueError, match="aspect ratio"):
        calib.flat_field(0, (60, 60))
    with pytest.raises(ValueError, match="out of range"):
        calib.flat_field(3, (60, 80))
    plain = read_calibration(sample_file(tmp_path / "plain", near=False, flats=False))
    assert plain.near is None and plain.flat_field_files is None
    assert np.all(plain.flat_field(2, (6, 8)) == 1.0)


def edit(path: Path, old: str, new: str) -> Path:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    "old, new, fragment",
    [
        ('format = "selvedge-calibration"', 'format = "something-else"', "not a Selvedge calibration file"),
        ("version = 1", "version = 2", "version 2 is not supported"),
        ("image_size = [80, 60]", "image_size = [80]", "image_size must be [width, height]"),
        ("direction = [", "direction = [0.0, ", "direction must be a list of 3 numbers"),
        ("confidence = 0.9\n", "confidence = 1.5\n", "confidence must be in [0, 1]"),
        ('name = "a.png"', 'name = ""', "needs a name"),
        ("miss_mm = 0.1", "miss_mm = 0.1\nlamp = 3", "unknown entry 'lamp'"),
        ("format =", "colour = 1\nformat =", "unknown entry 'colour'"),
        ('flat_field = "calib/flat_00.tif"', 'flat_field = "calib/none.tif"', "flat field calib/none.tif not found"),
        ('intensity = [1.0, 1.0, 1.0]\n', "", "light 1 has no intensity but others do"),
        ("[[light]]", "[[light]\n", "not valid TOML"),
    ],
)
def test_bad_files_are_refused_in_one_line(tmp_path, old, new, fragment):
    path = edit(sample_file(tmp_path), old, new)
    with pytest.raises(InputError, match=None) as info:
        read_calibration(path)
    message = str(info.value)
    assert fragment in message and "\n" not in message and str(path) in message


def test_non_unit_direction_and_missing_file(tmp_path):
    path = sample_file(tmp_path)
    text = path.read_text()
    first = text.index("direction = [")
    end = text.index("]", first)
    path.write_text(text[:first] + "direction = [0.0, 0.0, 2.0" + text[end:])
    with pytest.raises(InputError, match="unit vector"):
        read_calibration(path)
    with pytest.raises(InputError, match="calibration file not found"):
        read_calibration(tmp_path / "nope.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InputError, match="not a text file"):
        read_calibration(tmp_path / "bin.toml")


def test_a_flat_field_of_the_wrong_kind_is_refused(tmp_path):
    calib = read_calibration(sample_file(tmp_path))
    write_tiff(calib.flat_field_files[2], np.ones((6, 8), np.uint16))
    with pytest.raises(InputError, match="float RGB TIFF"):
        calib.flat_field(2, (60, 80))


def test_run_refuses_to_overwrite_and_writes_all_three(shots, tmp_path):
    out = tmp_path / "rig" / "calib.toml"
    result = run_calibration(shots / "chrome", out, card=shots / "card", matte=shots / "matte")
    assert out.is_file() and result.report == tmp_path / "rig" / "calib-report.html" and result.report.is_file()
    assert sorted(p.name for p in (tmp_path / "rig" / "calib").iterdir()) == [f"flat_{k:02d}.tif" for k in range(6)]
    assert not [p for p in (tmp_path / "rig").iterdir() if p.name.startswith(".")]  # no temporaries left
    with pytest.raises(InputError, match="already exists"):
        run_calibration(shots / "chrome", out)
    again = run_calibration(shots / "chrome", out, overwrite=True)
    assert again.calibration.flat_field_files is None


def test_report_shows_every_light_with_its_crops(shots, tmp_path):
    result = run_calibration(shots / "chrome", tmp_path / "calib.toml")
    html = result.report.read_text()
    assert html.startswith("<!DOCTYPE html>") and "http://" not in html and "https://" not in html
    for k in range(6):
        assert f"chrome_{k:02d}.png" in html
    assert html.count("data:image/png;base64,") >= 12  # a crop and a magnified highlight per light
    assert '<circle class="light"' in html  # the polar plot


def test_cli_calibrate_end_to_end(shots, tmp_path):
    out = tmp_path / "calib.toml"
    result = run("calibrate", shots / "chrome", "-o", out, "--card", shots / "card", "--pixel-size", "0.2")
    assert result.returncode == 0, result.stderr
    assert "calib-report.html" in result.stdout and "calib.toml" in result.stdout
    calib = read_calibration(out)
    errors = np.degrees(np.arccos(np.clip((calib.directions * LIGHTS).sum(axis=1), -1, 1)))
    assert errors.max() < 0.5
    assert calib.flat_field_files is not None and (tmp_path / "calib-report.html").is_file()
    # Given files in light order rather than a folder; a given circle.
    files = sorted((shots / "chrome").iterdir())
    result = run("calibrate", *files, "-o", tmp_path / "b.toml", "--sphere", "160,120,100")
    assert result.returncode == 0, result.stderr


def test_cli_bad_input_is_one_line(shots, tmp_path):
    assert_user_error(run("calibrate", shots / "card", "-o", tmp_path / "c.toml"), "no sphere found")
    assert_user_error(run("calibrate", shots / "chrome", "-o", tmp_path / "c.toml", "--sphere", "1,2"),
                      "is not cx,cy,r")
    assert_user_error(run("calibrate", shots / "chrome", "-o", tmp_path / "c.txt"), "name it .toml")
    assert_user_error(run("calibrate", tmp_path / "missing", "-o", tmp_path / "c.toml"), "folder not found")
    assert_user_error(run("calibrate", shots / "chrome", "-o", tmp_path / "c.toml", "--camera-distance", "500"),
                      "needs --pixel-size")
    assert_user_error(run("calibrate", shots / "chrome", "-o", tmp_path / "c.toml", "--color-space", "rgb"),
                      "use srgb, linear or auto")
    assert not (tmp_path / "c.toml").exists()
