"""Light calibration against synthetic ground truth: directions, positions, intensities, flat fields, bad input."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from selvedge.capture import calibration as cal
from selvedge.capture import sphere_images
from selvedge.capture.calibrate import run_calibration
from selvedge.capture.lights import NearLights, direction_from_tilt_slant, pixel_points
from selvedge.errors import InputError
from selvedge.maps.io import read_image, write_png
from selvedge.synth.render import vignetting_gain
from selvedge.synth.spheres import write_calibration_shots

# 12 distant lights, one chrome sphere 400 px across in a 640 x 480 8-bit sRGB photograph.
TWELVE = direction_from_tilt_slant(np.arange(12) * 30.0 + 7.0, np.tile([25.0, 45.0, 65.0, 80.0], 3))
SINGLE = dict(image_size=(640, 480), pixel_size_mm=0.1, spheres=[(321.3, 238.6, 200.0)])

# 8 LEDs about 300 mm from the frame centre; two chrome spheres 40 mm across, 76 mm apart.
LED_DIRECTIONS = direction_from_tilt_slant(np.arange(8) * 45.0 + 10.0, np.tile([40.0, 55.0], 4))
LEDS = NearLights(LED_DIRECTIONS * np.array([300.0, 310.0, 290.0, 305.0, 295.0, 300.0, 315.0, 285.0])[:, None])
NEAR = dict(image_size=(1600, 1000), pixel_size_mm=0.1)
TWO_SPHERES = [(420.0, 500.0, 200.0), (1180.0, 520.0, 200.0)]


def angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip((a * b).sum(-1), -1.0, 1.0)))


def position_errors(calibration, near: NearLights) -> np.ndarray:
    """Each light's position error as a fraction of its distance."""
    assert calibration.near is not None
    return np.linalg.norm(calibration.near.positions - near.positions, axis=1) / np.linalg.norm(near.positions, axis=1)


@pytest.fixture(scope="module")
def twelve(tmp_path_factory):
    root = tmp_path_factory.mktemp("twelve")
    return write_calibration_shots(root / "shots", TWELVE, kinds=("chrome",), noise=0.001, seed=4, **SINGLE)


@pytest.fixture(scope="module")
def near_shots(tmp_path_factory):
    """Chrome (two spheres), matte and card photographs under the LEDs, with colours, vignetting, LED beams."""
    root = tmp_path_factory.mktemp("near")
    rng = np.random.default_rng(7)
    intensities = rng.uniform(0.6, 1.4, (8, 3))
    beams = NearLights(LEDS.positions, anisotropy=np.linspace(0.5, 2.0, 8))
    write_calibration_shots(root / "shots", beams, spheres=TWO_SPHERES, matte_spheres=[(800.0, 500.0, 220.0)],
                            intensities=intensities, vignetting=0.25, noise=0.001, seed=1, albedo=0.55,
                            card_albedo=0.55, **NEAR)  # grey targets: the brightest light must not clip them
    return root / "shots", beams, intensities


# --------------------------------------------------------------------------- numerics


def test_fit_circle_is_robust_to_outliers():
    rng = np.random.default_rng(0)
    phi = rng.uniform(0, 2 * np.pi, 400)
    pts = np.stack([50.3 + 80.0 * np.cos(phi), 40.7 + 80.0 * np.sin(phi)], axis=1) + rng.normal(0, 0.05, (400, 2))
    pts[:40] += rng.uniform(5, 20, (40, 2))  # a tenth of the edges are wrong (a reflection, a shadow)
    (cx, cy, r), keep, rms = sphere_images.fit_circle(pts)
    assert abs(cx - 50.3) < 0.02 and abs(cy - 40.7) < 0.02 and abs(r - 80.0) < 0.02
    assert not keep[:40].any() and rms < 0.1


def test_closest_point_to_rays_is_exact_and_refuses_parallel_rays():
    X = np.array([10.0, -20.0, 300.0])
    origins = np.array([[0.0, 0.0, 10.0], [50.0, 0.0, 10.0], [0.0, 40.0, 5.0]])
    point, miss = cal.closest_point_to_rays(origins, X - origins)
    np.testing.assert_allclose(point, X, atol=1e-9)
    assert np.all(miss < 1e-9)
    # Rays moved 1 mm sideways each: none misses the least-squares point by more than that.
    d = X - origins
    off = np.cross(d, [0, 0, 1.0])
    off /= np.linalg.norm(off, axis=1, keepdims=True)
    point, miss = cal.closest_point_to_rays(origins + off, d)
    assert np.all(miss < 1.0 + 1e-9) and np.linalg.norm(point - X) < 20.0
    with pytest.raises(ValueError, match="parallel"):
        cal.closest_point_to_rays(origins[:2], np.array([[0, 0, 1.0], [0, 0, 1.0]]))


def test_mirror_reflects_the_view_about_the_normal():
    n = np.array([[0.0, 0.0, 1.0], [np.sin(0.3), 0.0, np.cos(0.3)]])
    v = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    l = cal.mirror_directions(n, v)
    np.testing.assert_allclose(l[0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(l[1], [np.sin(0.6), 0, np.cos(0.6)], atol=1e-12)


def gaussian_spot(shape, x, y, sigma, peak, floor=0.05):
    yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
    return (floor + peak * np.exp(-((xx - x) ** 2 + (yy - y) ** 2) / (2 * sigma**2))).astype(np.float32)


def test_highlight_centroid_is_sub_pixel_even_when_clipped():
    circle = (100.0, 100.0, 90.0)
    for x, y in ((120.37, 80.81), (71.62, 130.25)):
        spot = gaussian_spot((200, 200), x, y, 1.6, 0.9)
        h = sphere_images.find_highlight(spot, circle)
        assert h.found and abs(h.x - x) < 0.03 and abs(h.y - y) < 0.03 and h.roundness > 0.8
        # Clipped at a third of its peak: a round plateau, whose centroid is still where it was.
        clipped = np.minimum(gaussian_spot((200, 200), x, y, 1.6, 3.0), 0.35)
        h = sphere_images.find_highlight(clipped, circle, clipped=clipped >= 0.35)
        assert h.found and h.saturated > 0 and abs(h.x - x) < 0.05 and abs(h.y - y) < 0.05


def test_highlight_missing_and_doubled_are_told_apart():
    circle = (100.0, 100.0, 90.0)
    flat = np.full((200, 200), 0.05, np.float32) + np.random.default_rng(1).normal(0, 0.002, (200, 200)).astype(
        np.float32)
    assert not sphere_images.find_highlight(flat, circle).found
    two = gaussian_spot((200, 200), 80.0, 90.0, 1.5, 0.9) + gaussian_spot((200, 200), 130.0, 120.0, 1.5, 0.8, 0.0)
    assert sphere_images.find_highlight(two, circle).second > cal.SECOND_HIGHLIGHT_ERROR
    # A broad glow (the lit swatch seen near the rim) is not a second highlight.
    glow = gaussian_spot((200, 200), 80.0, 90.0, 1.5, 0.9) + gaussian_spot((200, 200), 150.0, 100.0, 25.0, 0.9, 0.0)
    h = sphere_images.find_highlight(glow, circle)
    assert h.found and abs(h.x - 80.0) < 0.1 and h.second < cal.SECOND_HIGHLIGHT_WARNING


def test_flat_field_gains_have_median_one_and_keep_the_level():
    rng = np.random.default_rng(3)
    truth = 1.0 + 0.2 * np.linspace(-1, 1, 64)[None, :, None] * np.ones((48, 64, 3))
    cards = np.stack([2.0 * truth * 0.5, 3.0 * truth * 0.8]) + rng.normal(0, 0.001, (2, 48, 64, 3))
    model = np.stack([np.full((48, 64), 0.5), np.full((48, 64), 0.8)])
    gains, levels = cal.flat_field_gains(cards, model, sigma=1.0)
    np.testing.assert_allclose(np.median(gains.reshape(2, -1, 3), axis=1), 1.0, atol=1e-6)
    np.testing.assert_allclose(levels[:, 0] / levels[0, 0], [1.0, 1.5], rtol=1e-3)
    np.testing.assert_allclose(gains[0, 5:-5, 5:-5], truth[5:-5, 5:-5] / np.median(truth), rtol=5e-3)


# --------------------------------------------------------------------------- directions


def test_twelve_directions_within_half_a_degree(twelve, tmp_path):
    result = run_calibration(twelve / "chrome", tmp_path / "calib.toml")
    errors = angles_deg(result.calibration.directions, TWELVE)
    assert errors.max() < 0.5, errors  # the worst light, not the mean
    assert errors.max() < 0.1  # in fact far better on clean 8-bit images
    cx, cy, r = result.spheres[0]
    assert abs(cx - 321.3) < 0.2 and abs(cy - 238.6) < 0.2 and abs(r - 200.0) < 0.2
    assert result.calibration.near is None  # one sphere: directions only
    assert np.all(result.calibration.confidence > 0.8)
    assert result.calibration.names == tuple(f"chrome_{k:02d}.png" for k in range(12))


def test_detection_given_circle_and_mask_agree(twelve, tmp_path):
    auto = run_calibration(twelve / "chrome", tmp_path / "auto.toml", report=False)
    given = run_calibration(twelve / "chrome", tmp_path / "given.toml", spheres=[(318.0, 241.0, 196.0)], report=False)
    yy, xx = np.mgrid[0:480, 0:640]
    mask = (((xx - 322.0) ** 2 + (yy - 238.0) ** 2) < 203.0**2).astype(np.uint8) * 255  # painted roughly
    write_png(tmp_path / "mask.png", mask)
    masked = run_calibration(twelve / "chrome", tmp_path / "mask.toml", sphere_mask=tmp_path / "mask.png", report=False)
    for other in (given, masked):
        assert np.abs(np.subtract(other.spheres[0], auto.spheres[0])).max() < 0.05
        assert angles_deg(other.calibration.directions, auto.calibration.directions).max() < 0.01


def test_saturated_highlights_are_a_warning_and_still_accurate(tmp_path):
    shots = write_calibration_shots(tmp_path / "shots", TWELVE[:4], kinds=("chrome",), highlight=4.0, **SINGLE)
    result = run_calibration(shots / "chrome", tmp_path / "calib.toml", report=False)
    assert angles_deg(result.calibration.directions, TWELVE[:4]).max() < 0.2
    for light in result.lights:
        assert any("saturated" in w and "centroid is still accurate" in w for w in light.warnings), light.warnings
    assert "saturated" in (tmp_path / "calib.toml").read_text()


# --------------------------------------------------------------------------- near lights


def test_two_spheres_locate_the_leds(near_shots, tmp_path):
    shots, beams, _ = near_shots
    result = run_calibration(shots / "chrome", tmp_path / "calib.toml", pixel_size_mm=0.1, report=False)
    errors = position_errors(result.calibration, beams)
    assert errors.max() < 0.02, errors
    assert np.all(result.calibration.miss_mm < 1.0)
    # Directions are the positions' from the frame centre.
    assert angles_deg(result.calibration.directions, beams.central_directions()).max() < 0.5
    truth = json.loads((shots / "truth.json").read_text())
    for found, expected in zip(result.spheres, truth["spheres"]["chrome"], strict=True):
        assert np.abs(np.subtract(found, expected["circle"])).max() < 0.2


def test_one_sphere_at_two_places_locates_the_leds(tmp_path):
    first = write_calibration_shots(tmp_path / "a", LEDS, spheres=TWO_SPHERES[:1], kinds=("chrome",), **NEAR)
    second = write_calibration_shots(tmp_path / "b", LEDS, spheres=TWO_SPHERES[1:], kinds=("chrome",), **NEAR)
    result = run_calibration(first / "chrome", tmp_path / "calib.toml", second=second / "chrome",
                             pixel_size_mm=0.1, report=False)
    assert position_errors(result.calibration, LEDS).max() < 0.02
    assert len(result.spheres) == 2


def test_perspective_camera_positions(tmp_path):
    shots = write_calibration_shots(tmp_path / "shots", LEDS, spheres=TWO_SPHERES, kinds=("chrome",),
                                    camera_distance_mm=450.0, **NEAR)
    result = run_calibration(shots / "chrome", tmp_path / "calib.toml", pixel_size_mm=0.1,
                             camera_distance_mm=450.0, report=False)
    assert position_errors(result.calibration, LEDS).max() < 0.02
    assert result.calibration.camera_distance_mm == 450.0


def test_matte_sphere_gives_relative_intensities(near_shots, tmp_path):
    shots, beams, intensities = near_shots
    result = run_calibration(shots / "chrome", tmp_path / "calib.toml", pixel_size_mm=0.1, matte=shots / "matte",
                             report=False)
    # The beams' cos-power is not in the calibration's model (no card here): the matte sphere sits at the
    # frame centre, where that factor is 1 by definition, so the intensities still come out.
    expected = intensities / intensities.mean()
    found = result.calibration.intensities
    assert np.abs(found / expected - 1.0).max() < 0.02, found / expected


def test_card_flat_field_recovers_vignetting_and_led_beams(near_shots, tmp_path):
    shots, beams, intensities = near_shots
    result = run_calibration(shots / "chrome", tmp_path / "calib.toml", pixel_size_mm=0.1, card=shots / "card")
    calib = result.calibration
    H, W = 1000, 1600
    # What the capture will divide by: e_k · gain_k(X) · a_k(X) with a_k from the calibrated, isotropic model.
    step = 8
    points = pixel_points(slice(0, H, step), slice(0, W, step), (H, W), 0.1)
    _, a_model = calib.near.field(points)
    _, a_true = beams.field(points)
    vignette = vignetting_gain((H, W), 0.25)[::step, ::step].reshape(-1)
    ratios = []
    for k in range(8):
        gain = calib.flat_field(k, (H, W))[::step, ::step].reshape(-1, 3)
        divided = calib.intensities[k] * gain * a_model[k][:, None]
        truth = intensities[k] * vignette[:, None] * a_true[k][:, None]
        ratios.append(divided / truth)
    ratios = np.array(ratios)
    ratios /= np.median(ratios)
    # One constant (the card's albedo) for every light, channel and pixel, to a few per cent.
    assert np.abs(ratios - 1.0).max() < 0.03, np.abs(ratios - 1.0).max()
    assert calib.flat_field(0, (H, W)).shape == (H, W, 3)
    assert not result.warnings
    assert result.report.is_file() and "Flat fields" in result.report.read_text()


# --------------------------------------------------------------------------- bad input


def test_no_sphere_is_an_error(near_shots, tmp_path):
    shots, _, _ = near_shots
    with pytest.raises(InputError, match="no sphere found"):
        run_calibration(shots / "card", tmp_path / "calib.toml")
    assert not (tmp_path / "calib.toml").exists()


def test_sphere_cut_by_the_frame_is_an_error(tmp_path):
    shots = write_calibration_shots(tmp_path / "shots", TWELVE[:3], kinds=("chrome",), image_size=(640, 480),
                                    pixel_size_mm=0.1, spheres=[(120.0, 240.0, 200.0)])
    with pytest.raises(InputError, match="cut by the frame"):
        run_calibration(shots / "chrome", tmp_path / "calib.toml")
    with pytest.raises(InputError, match="cut by the frame"):
        run_calibration(shots / "chrome", tmp_path / "calib.toml", spheres=[(120.0, 240.0, 200.0)])


def test_missing_and_double_highlights_are_errors(twelve, tmp_path):
    dark = write_calibration_shots(tmp_path / "dark", TWELVE[:1], kinds=("chrome",), highlight=0.0, **SINGLE)
    folder = tmp_path / "missing"
    shutil.copytree(twelve / "chrome", folder)
    shutil.copy(dark / "chrome" / "chrome_00.png", folder / "chrome_05.png")
    with pytest.raises(InputError, match=r"chrome_05\.png: no highlight"):
        run_calibration(folder, tmp_path / "calib.toml")
    folder = tmp_path / "double"
    shutil.copytree(twelve / "chrome", folder)
    both = np.maximum(read_image(folder / "chrome_02.png"), read_image(folder / "chrome_07.png"))
    write_png(folder / "chrome_02.png", both)
    with pytest.raises(InputError, match=r"chrome_02\.png: several highlights"):
        run_calibration(folder, tmp_path / "calib.toml")


def test_matte_and_card_must_match_the_chrome_photographs(near_shots, tmp_path):
    shots, _, _ = near_shots
    fewer = tmp_path / "fewer"
    shutil.copytree(shots / "matte", fewer)
    (fewer / "matte_07.png").unlink()
    with pytest.raises(InputError, match="has 7 photographs but the chrome sphere has 8"):
        run_calibration(shots / "chrome", tmp_path / "calib.toml", pixel_size_mm=0.1, matte=fewer)
    small = write_calibration_shots(tmp_path / "small", LEDS, kinds=("card",), image_size=(800, 500),
                                    pixel_size_mm=0.2)
    with pytest.raises(InputError, match="800x500 but the chrome photographs are 1600x1000"):
        run_calibration(shots / "chrome", tmp_path / "calib.toml", pixel_size_mm=0.1, card=small / "card")


def test_photographs_of_different_sizes_are_an_error(twelve, tmp_path):
    folder = tmp_path / "mixed"
    shutil.copytree(twelve / "chrome", folder)
    write_png(folder / "chrome_03.png", read_image(folder / "chrome_03.png")[:400])
    with pytest.raises(InputError, match="same camera framing"):
        run_calibration(folder, tmp_path / "calib.toml")


def test_colour_space_from_the_files_tags_or_the_option(tmp_path):
    # 16-bit linear PNGs, tagged linear: read as linear without being told.
    shots = write_calibration_shots(tmp_path / "lin16", TWELVE[:4], kinds=("chrome",), bit_depth=16,
                                    color_space="linear", **SINGLE)
    result = run_calibration(shots / "chrome", tmp_path / "a.toml", report=False)
    assert result.calibration.color_space == "linear" and not result.warnings
    assert angles_deg(result.calibration.directions, TWELVE[:4]).max() < 0.1
    # Told otherwise, the option wins and the disagreement is a warning.
    result = run_calibration(shots / "chrome", tmp_path / "b.toml", color_space="srgb", report=False)
    assert result.calibration.color_space == "srgb"
    assert any("say they are linear" in w for w in result.warnings)
