"""Synthetic calibration photographs: the scene they promise, and the files they are written as."""

from __future__ import annotations

import json

import numpy as np
import pytest

from selvedge.capture.lights import NearLights, direction_from_tilt_slant
from selvedge.errors import InputError
from selvedge.maps.encoding import srgb_to_linear
from selvedge.maps.io import read_image
from selvedge.synth.render import vignetting_gain
from selvedge.synth.spheres import render_shots, write_calibration_shots

LIGHTS = direction_from_tilt_slant([0.0, 120.0, 240.0], [30.0, 45.0, 60.0])


def mirror_point(light, circle):
    """Image position of a distant light's highlight on a mirror sphere (orthographic camera)."""
    cx, cy, r = circle
    h = np.asarray(light) + np.array([0.0, 0.0, 1.0])
    n = h / np.linalg.norm(h)
    return cx + r * n[0], cy - r * n[1]


def test_chrome_highlight_sits_at_the_mirror_point():
    circle = (160.3, 120.7, 90.0)
    # No diffuse term: only the highlight rises above the flat mirror image around it.
    images = render_shots("chrome", LIGHTS, image_size=(320, 240), pixel_size_mm=0.1, spheres=[circle], diffuse=0.0)
    assert images.shape == (3, 240, 320, 3) and images.dtype == np.float32
    for k, light in enumerate(LIGHTS):
        grey = images[k].mean(axis=2).astype(np.float64)
        x, y = mirror_point(light, circle)
        ys, xs = np.mgrid[0:240, 0:320]
        near = (xs - x) ** 2 + (ys - y) ** 2 < 12**2
        w = np.where(near, np.maximum(grey - np.median(grey[near]), 0.0), 0.0)
        cx, cy = (w * xs).sum() / w.sum(), (w * ys).sum() / w.sum()
        assert np.hypot(cx - x, cy - y) < 0.1, (k, cx - x, cy - y)
        assert grey[int(round(y)), int(round(x))] > 0.5  # bright, and only there
        assert (grey > 0.3).sum() < 200


def test_matte_sphere_and_card_are_lambertian_with_intensities():
    circle = (80.0, 60.0, 40.0)
    e = np.array([[1.0, 0.8, 0.6], [0.5, 0.5, 0.5], [2.0, 1.0, 1.0]])
    matte = render_shots("matte", LIGHTS, image_size=(161, 121), pixel_size_mm=0.1, spheres=[circle],
                         intensities=e, albedo=0.7)
    # At the sphere's top n = z: ρ e l_z.
    np.testing.assert_allclose(matte[:, 60, 80], 0.7 * e * LIGHTS[:, 2:3], rtol=1e-5)
    card = render_shots("card", LIGHTS, image_size=(161, 121), pixel_size_mm=0.1, intensities=e, card_albedo=0.9)
    np.testing.assert_allclose(card[:, 10, 10], 0.9 * e * LIGHTS[:, 2:3], rtol=1e-5)


def test_near_card_follows_the_near_light_field():
    near = NearLights(np.array([[100.0, 50.0, 250.0], [-80.0, 0.0, 300.0]]), anisotropy=np.array([0.0, 2.0]))
    card = render_shots("card", near, image_size=(200, 100), pixel_size_mm=0.5, card_albedo=1.0)
    rows, cols = np.array([0, 50, 99, 20]), np.array([0, 100, 199, 150])
    from selvedge.capture.lights import pixel_points

    points = pixel_points(rows, cols, (100, 200), 0.5)
    directions, falloff = near.field(points)
    expected = falloff * directions[..., 2]
    np.testing.assert_allclose(card[:, rows, cols, 0], expected, rtol=2e-3)


def test_perspective_makes_a_sphere_look_larger():
    circle = (100.0, 100.0, 40.0)
    overhead = np.array([[0.0, 0.0, 1.0]])
    # A mirror showing only a uniform room: each pixel's value is its coverage times 0.6 · 0.03.
    options = dict(image_size=(200, 200), pixel_size_mm=0.1, spheres=[circle], background=0.0, highlight=0.0,
                   diffuse=0.0, plane_extent=0.0, reflectance=0.6, environment=0.03)
    ortho = render_shots("chrome", overhead, **options)[0, ..., 0].sum() / 0.018
    persp = render_shots("chrome", overhead, camera_distance_mm=60.0, **options)[0, ..., 0].sum() / 0.018
    # A 4 mm sphere resting on the swatch, camera 60 mm above: the tangent cone has sin α = 4 / 56 and
    # meets the swatch plane in a circle of 60 tan α = 4.296 mm = 42.96 px.
    r_persp = 60.0 * np.tan(np.arcsin(4.0 / 56.0)) / 0.1
    assert ortho == pytest.approx(np.pi * 40.0**2, rel=1e-3)
    assert persp == pytest.approx(np.pi * r_persp**2, rel=3e-3)


def test_write_calibration_shots_writes_folders_truth_and_codes(tmp_path):
    out = tmp_path / "shots"
    e = np.array([1.0, 0.9, 1.1])
    write_calibration_shots(out, LIGHTS, image_size=(120, 90), pixel_size_mm=0.2, spheres=[(60, 45, 30)],
                            intensities=e, vignetting=0.3, bit_depth=8, color_space="srgb")
    for kind in ("chrome", "matte", "card"):
        names = sorted(p.name for p in (out / kind).iterdir())
        assert names == [f"{kind}_{k:02d}.png" for k in range(3)]
    truth = json.loads((out / "truth.json").read_text())
    assert truth["image_size"] == [120, 90]
    np.testing.assert_allclose(truth["lights"]["directions"], LIGHTS, atol=1e-12)
    np.testing.assert_allclose(np.array(truth["lights"]["intensities"])[:, 0], e, rtol=1e-6)
    assert truth["spheres"]["chrome"][0]["circle"] == [60.0, 45.0, 30.0]
    assert truth["spheres"]["chrome"][0]["radius_mm"] == pytest.approx(6.0)
    card = read_image(out / "card" / "card_00.png")
    assert card.dtype == np.uint8 and card.shape == (90, 120, 3)
    linear = srgb_to_linear(card.astype(np.float32) / 255.0)[..., 0]
    expected = 0.9 * LIGHTS[0, 2] * vignetting_gain((90, 120), 0.3)
    np.testing.assert_allclose(linear, expected, rtol=0.03, atol=0.003)
    with pytest.raises(InputError, match="already exists"):
        write_calibration_shots(out, LIGHTS, image_size=(120, 90), pixel_size_mm=0.2, spheres=[(60, 45, 30)])


def test_sixteen_bit_linear_and_jpeg(tmp_path):
    write_calibration_shots(tmp_path / "a", LIGHTS, image_size=(64, 48), pixel_size_mm=0.2, spheres=[(32, 24, 15)],
                            kinds=("card",), bit_depth=16, color_space="linear")
    card = read_image(tmp_path / "a" / "card" / "card_01.png")
    assert card.dtype == np.uint16
    np.testing.assert_allclose(card[..., 1] / 65535.0, 0.9 * LIGHTS[1, 2], atol=2e-5)
    write_calibration_shots(tmp_path / "b", LIGHTS, image_size=(64, 48), pixel_size_mm=0.2, spheres=[(32, 24, 15)],
                            kinds=("chrome",), file_format="jpeg")
    assert sorted(p.name for p in (tmp_path / "b" / "chrome").iterdir())[0] == "chrome_00.jpg"


def test_bad_options_are_refused(tmp_path):
    with pytest.raises(ValueError, match="kinds"):
        write_calibration_shots(tmp_path / "x", LIGHTS, image_size=(64, 48), pixel_size_mm=0.2, kinds=("mirror",))
    with pytest.raises(ValueError, match="scene option"):
        write_calibration_shots(tmp_path / "x", LIGHTS, image_size=(64, 48), pixel_size_mm=0.2, glitter=1.0)
    with pytest.raises(ValueError, match="JPEG"):
        write_calibration_shots(tmp_path / "x", LIGHTS, image_size=(64, 48), pixel_size_mm=0.2, bit_depth=16,
                                file_format="jpeg")
    assert not (tmp_path / "x").exists()
