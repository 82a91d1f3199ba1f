"""Near point lights: the light model, and captures of flat swatches lit by LEDs 300 mm away."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from selvedge.capture.flatness import fit_low_order_surface
from selvedge.capture.lights import NearLights, pixel_points
from selvedge.capture.pipeline import run_capture
from selvedge.errors import InputError
from selvedge.maps.encoding import decode_normals
from selvedge.maps.io import read_image, read_tiff
from selvedge.synth import default_lights, synthesize

#: The rig of the issue: 8 LEDs on a ring 300 mm from the centre of a 150 mm swatch.
SIZE = 512
SWATCH_MM = 150.0
PIXEL_MM = SWATCH_MM / SIZE
DISTANCE_MM = 300.0


def angular_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip((a * b).sum(axis=-1), -1.0, 1.0)))


def test_field_points_toward_the_light_and_falls_off_as_the_inverse_square():
    near = NearLights(np.array([[0.0, 0.0, 100.0], [100.0, 0.0, 100.0]]))
    points = np.array([[0.0, 0.0, 0.0], [30.0, 40.0, 0.0]])
    directions, falloff = near.field(points)
    expected = near.positions[:, None] - points[None]
    expected /= np.linalg.norm(expected, axis=2, keepdims=True)
    np.testing.assert_allclose(directions, expected, atol=1e-6)
    np.testing.assert_allclose(falloff[:, 0], 1.0)  # normalised at the frame's centre
    np.testing.assert_allclose(falloff[0, 1], 100.0**2 / (30**2 + 40**2 + 100**2), rtol=1e-6)


def test_led_anisotropy_dims_the_edge_of_the_beam():
    iso = NearLights(np.array([[0.0, 0.0, 100.0]]))
    led = NearLights(np.array([[0.0, 0.0, 100.0]]), anisotropy=2.0)
    edge = np.array([[100.0, 0.0, 0.0]])
    _, a = iso.field(edge)
    _, b = led.field(edge)
    cos = 100.0 / np.hypot(100.0, 100.0)
    np.testing.assert_allclose(b[0, 0], a[0, 0] * cos**2, rtol=1e-6)


def test_far_lights_are_distant_lights():
    directions = default_lights(8, 45.0)
    near = NearLights(directions * 1e8)
    points = pixel_points(slice(None), slice(None), (5, 7), 1.0)
    field, falloff = near.field(points)
    np.testing.assert_allclose(field, np.broadcast_to(directions[:, None], field.shape), atol=1e-6)
    np.testing.assert_allclose(falloff, 1.0, atol=1e-6)


def test_pixel_points_put_the_origin_at_the_centre_with_y_up():
    points = pixel_points(slice(None), slice(None), (3, 5), 2.0)
    assert points.shape == (15, 3)
    np.testing.assert_allclose(points[0], [-4.0, 2.0, 0.0])  # top-left pixel: left and up
    np.testing.assert_allclose(points[7], [0.0, 0.0, 0.0])  # the centre pixel
    np.testing.assert_allclose(points[-1], [4.0, -2.0, 0.0])


@pytest.mark.parametrize(
    "positions, message",
    [(np.array([[0.0, 0.0, -5.0]] * 3), "below the swatch plane"), (np.zeros((3, 2)), r"shape \(K, 3\)")],
)
def test_bad_positions_say_what_to_fix(positions, message):
    with pytest.raises(ValueError, match=message):
        NearLights(positions)


def _treated_as_distant(folder):
    """The same capture with each LED's position given as a direction (a distant light there)."""
    toml = folder / "capture.toml"
    toml.write_text(re.sub(r"^position = (\[.*?\]).*$", r"direction = \1", toml.read_text(), flags=re.M))
    return folder


@pytest.fixture(scope="module")
def led_rig(tmp_path_factory):
    """A flat plain weave, 150 mm across, under 8 LEDs 300 mm away; captured with and without the near model."""
    root = tmp_path_factory.mktemp("leds")
    lights = NearLights(default_lights(8, 45.0) * DISTANCE_MM)
    truth = {}
    maps = {}
    for name in ("near", "distant"):
        folder = synthesize(
            root / name, kind="plain", size=(SIZE, SIZE), lights=lights, pixel_size_mm=PIXEL_MM,
            noise=0.0005, seed=3,
        )
        if name == "distant":
            _treated_as_distant(folder)
        maps[name] = root / f"{name}-maps"
        run_capture(folder, maps[name], method="ls")
        truth[name] = read_tiff(folder / "truth" / "normal.tif")
    return truth["near"], maps


def _bowl(maps) -> float:
    height = read_tiff(maps / "height.tif")
    return fit_low_order_surface(height, degree=2).peak_to_valley(height.shape)


def test_near_light_solve_keeps_a_flat_swatch_flat(led_rig):
    _, maps = led_rig
    distant, near = _bowl(maps["distant"]), _bowl(maps["near"])
    # Treated as distant, the LEDs bend the 512-px swatch into a bowl tens of pixels deep.
    assert distant > 20.0
    assert near < 0.01 * distant, (near, distant)


def test_near_light_normals_are_under_a_degree(led_rig):
    truth, maps = led_rig
    errors = {
        name: float(angular_error(decode_normals(read_image(maps[name] / "normal.png")), truth).mean())
        for name in ("near", "distant")
    }
    assert errors["near"] < 1.0, errors
    assert errors["distant"] > 3 * errors["near"], errors


def test_capture_record_says_how_the_lights_were_modelled(led_rig):
    _, maps = led_rig
    record = json.loads((maps["near"] / "capture.json").read_text())
    model = record["light_model"]
    assert model["kind"] == "near point lights" and model["camera"] == "orthographic"
    assert record["lights"][0]["position_mm"] == pytest.approx(list(default_lights(8, 45.0)[0] * DISTANCE_MM))
    assert json.loads((maps["distant"] / "capture.json").read_text())["light_model"]["kind"] == "distant"


def test_flatten_removes_the_bowl_and_records_it(led_rig, tmp_path):
    _, maps = led_rig
    folder = maps["distant"].parent / "distant"
    out = tmp_path / "flat"
    result = run_capture(folder, out, method="ls", flatten=2)
    assert _bowl(out) < 0.01 * _bowl(maps["distant"])
    removed = result.record["flatten"]
    assert removed["degree"] == 2 and removed["removed_bowl_px"] > 20.0
    # The normal map is bent with the height, so the two still describe one surface.
    height = read_tiff(out / "height.tif")
    normals = decode_normals(read_image(out / "normal.png"))
    slope_from_normals = -normals[..., 0] / normals[..., 2]
    slope_from_height = np.gradient(height, axis=1)
    inner = (slice(8, -8), slice(8, -8))
    assert np.corrcoef(slope_from_normals[inner].ravel(), slope_from_height[inner].ravel())[0, 1] > 0.95


def test_near_lights_need_the_pixel_size(tmp_path):
    folder = synthesize(tmp_path / "c", kind="jersey", size=(32, 32), lights=NearLights(default_lights(4) * 300.0))
    toml = folder / "capture.toml"
    toml.write_text(re.sub(r"^pixel_size_mm = .*$", "", toml.read_text(), flags=re.M))
    with pytest.raises(InputError, match="pixel_size_mm"):
        run_capture(folder, tmp_path / "out")


def test_mixing_near_and_distant_lights_is_refused(tmp_path):
    folder = synthesize(tmp_path / "c", kind="jersey", size=(32, 32), lights=NearLights(default_lights(4) * 300.0))
    toml = folder / "capture.toml"
    text = toml.read_text()
    first = re.search(r"^position = (\[.*?\]).*$", text, flags=re.M)
    toml.write_text(text[: first.start()] + f"direction = {first.group(1)}" + text[first.end():])
    with pytest.raises(InputError, match="give every image a position"):
        run_capture(folder, tmp_path / "out")
