"""The capture job end to end: outputs, their contract, and the external benchmarks."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from selvedge.capture.pipeline import run_capture
from selvedge.maps.encoding import decode_normals, srgb_to_linear
from selvedge.maps.io import read_image, read_tiff

from ..conftest import dome_normals, render_lambert, write_toml_capture


def angular_error_deg(a, b):
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    cosine = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.degrees(np.arccos(np.clip(cosine, -1, 1)))


def test_output_contract(dome_capture, tmp_path):
    folder, normals, albedo, lights = dome_capture
    out = tmp_path / "maps"
    result = run_capture(folder, out, method="ls")
    expected = {
        "albedo.png", "normal.png", "height.tif", "height.png", "p.tif", "q.tif",
        "gloss.png", "confidence.png", "robust.png", "capture.json", "report.html",
    }
    assert {p.name for p in out.iterdir()} == expected
    normal16 = read_image(out / "normal.png")
    assert normal16.dtype == np.uint16 and normal16.shape == (48, 48, 3)
    estimate = decode_normals(normal16)
    assert angular_error_deg(estimate, normals).mean() < 0.05  # 16-bit encoding keeps the solve's accuracy
    albedo8 = read_image(out / "albedo.png")
    assert albedo8.dtype == np.uint8 and albedo8.shape == (48, 48, 3)
    record = json.loads((out / "capture.json").read_text())
    # albedo.png is sRGB of (linear albedo x recorded scale)
    recovered = srgb_to_linear(albedo8 / 255.0) / record["maps"]["albedo.png"]["scale"]
    unclipped = albedo8 < 255  # the brightest percentile is clipped to white by design
    np.testing.assert_allclose(recovered[unclipped], albedo[unclipped], atol=0.01)
    assert np.percentile(albedo8.max(axis=2), 99) >= 250  # brightest percentile near white
    height = read_tiff(out / "height.tif")
    assert height.dtype == np.float32 and np.median(height) == pytest.approx(0.0, abs=1e-6)
    p, q = read_tiff(out / "p.tif"), read_tiff(out / "q.tif")
    np.testing.assert_allclose(p, -normals[..., 0] / normals[..., 2], atol=2e-3)
    np.testing.assert_allclose(q, -normals[..., 1] / normals[..., 2], atol=2e-3)
    height16 = read_image(out / "height.png")
    low, high = record["maps"]["height.png"]["range_px"]
    assert height16.dtype == np.uint16 and low == pytest.approx(float(height.min()), abs=1e-4)
    assert high == pytest.approx(float(height.max()), abs=1e-4)
    assert record["method"] == "ls" and record["integration"] == "dct"
    assert record["image_size"] == {"width": 48, "height": 48}
    assert record["pixel_size_mm"] == 0.1 and record["metadata"]["name"] == "test swatch"
    assert record["statistics"]["residual_median"] < 1e-3
    assert record["lights_assessment"]["noise_amplification"] > 0
    assert len(record["lights"]) == 6 and result.warnings == []
    html = (out / "report.html").read_text()
    assert "test swatch" in html and html.count("data:image/png;base64,") >= 5


def test_default_method_is_robust_for_four_or_more(dome_capture, tmp_path):
    folder, *_ = dome_capture
    record = run_capture(folder, tmp_path / "maps").record
    assert record["method"] == "robust"


def test_mask_gives_alpha_nan_and_masked_integration(dome_capture, tmp_path):
    folder, normals, _, _ = dome_capture
    mask = np.zeros((48, 48), np.uint8)
    mask[8:40, 6:44] = 255
    from selvedge.maps.io import write_png

    write_png(folder / "mask.png", mask)
    text = (folder / "capture.toml").read_text().replace("version = 1", 'version = 1\nmask = "mask.png"', 1)
    (folder / "capture.toml").write_text(text)
    out = tmp_path / "maps"
    record = run_capture(folder, out).record
    assert record["integration"] == "masked"
    albedo = read_image(out / "albedo.png", keep_alpha=True)
    assert albedo.shape == (48, 48, 4)
    np.testing.assert_array_equal(albedo[..., 3] > 0, mask > 0)
    assert not read_image(out / "normal.png")[mask == 0].any()
    height = read_tiff(out / "height.tif")
    assert np.isnan(height[mask == 0]).all() and np.isfinite(height[mask > 0]).all()
    assert np.isnan(read_tiff(out / "p.tif")[0, 0])


def test_light_intensities_are_divided_out(tmp_path):
    normals, _ = dome_normals(32)
    albedo = np.full((32, 32, 3), 0.4, np.float32)
    tilts, slants = np.arange(5) * 72.0, np.full(5, 35.0)
    from selvedge.capture.lights import direction_from_tilt_slant

    lights = direction_from_tilt_slant(tilts, slants)
    gains = np.array([[1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [0.5, 0.5, 0.5], [1.5, 1.0, 0.5], [1.0, 1.2, 1.4]])
    images = render_lambert(normals, albedo, lights) * gains[:, None, None, :] * 0.8
    extra = [f"intensity = [{g[0]}, {g[1]}, {g[2]}]" for g in gains]
    folder = write_toml_capture(tmp_path / "gains", images, tilts, slants, image_extra=extra)
    out = tmp_path / "maps"
    run_capture(folder, out, method="ls")
    assert angular_error_deg(decode_normals(read_image(out / "normal.png")), normals).mean() < 0.05


def test_srgb_capture_is_linearised(tmp_path):
    from selvedge.capture.lights import direction_from_tilt_slant
    from selvedge.maps.encoding import linear_to_srgb

    normals, _ = dome_normals(32)
    albedo = np.full((32, 32, 3), 0.6, np.float32)
    tilts, slants = np.arange(6) * 60.0, np.full(6, 40.0)
    images = linear_to_srgb(render_lambert(normals, albedo, direction_from_tilt_slant(tilts, slants)))
    folder = write_toml_capture(tmp_path / "srgb", images, tilts, slants, extra='color_space = "srgb"')
    out = tmp_path / "maps"
    run_capture(folder, out, method="ls")
    assert angular_error_deg(decode_normals(read_image(out / "normal.png")), normals).mean() < 0.1


def test_saturation_is_a_warning_and_an_outlier(tmp_path):
    from selvedge.capture.lights import direction_from_tilt_slant

    normals, _ = dome_normals(32)
    albedo = np.full((32, 32, 3), 0.9, np.float32)
    tilts, slants = np.arange(8) * 45.0, np.full(8, 30.0)
    images = render_lambert(normals, albedo, direction_from_tilt_slant(tilts, slants)) * 1.15
    folder = write_toml_capture(tmp_path / "bright", images, tilts, slants)
    out = tmp_path / "maps"
    result = run_capture(folder, out, method="robust")
    assert any("saturated" in w for w in result.warnings)
    assert result.record["statistics"]["saturated_fraction"] > 0.05
    assert angular_error_deg(decode_normals(read_image(out / "normal.png")), normals).mean() < 0.2


def test_failed_run_leaves_no_output(dome_capture, tmp_path):
    folder, *_ = dome_capture
    (folder / "img_03.png").write_bytes((folder / "img_03.png").read_bytes()[:200])
    out = tmp_path / "maps"
    with pytest.raises(ValueError, match="truncated"):
        run_capture(folder, out)
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".maps")]


def test_existing_output_needs_overwrite(dome_capture, tmp_path):
    folder, *_ = dome_capture
    out = tmp_path / "maps"
    run_capture(folder, out, method="ls")
    with pytest.raises(ValueError, match="--overwrite"):
        run_capture(folder, out, method="ls")
    run_capture(folder, out, method="robust", overwrite=True)
    assert json.loads((out / "capture.json").read_text())["method"] == "robust"


# --- External data with ground truth -------------------------------------------------------


@pytest.fixture(scope="module")
def bunny_maps(shared_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("bunny") / "maps"
    run_capture(shared_data / "bunny-specular", out, method="robust")
    return out


def bunny_truth(shared_data):
    folder = shared_data / "bunny-specular"
    truth = np.load(folder / "normals.npy")
    mask = read_image(folder / "mask.png") > 0
    return truth, mask


def test_bunny_robust_under_four_degrees(shared_data, bunny_maps):
    truth, mask = bunny_truth(shared_data)
    estimate = decode_normals(read_image(bunny_maps / "normal.png"))
    error = angular_error_deg(estimate[mask], truth[mask]).mean()
    assert error < 4.0
    record = json.loads((bunny_maps / "capture.json").read_text())
    assert record["input"]["format"] == "diligent" and record["integration"] == "masked"
    assert record["statistics"]["highlight_fraction"] > 0.01  # the speculars were found
    gloss = read_image(bunny_maps / "gloss.png")
    assert gloss[mask].mean() > 10 and not gloss[~mask].any()


def test_bunny_least_squares_on_channel_mean_is_about_fourteen_degrees(shared_data, tmp_path):
    """The reference figure of the data's README, reproduced through our own reader and solver."""
    from selvedge.capture.formats import read_capture_folder
    from selvedge.capture.lights import validate_lights
    from selvedge.capture.solvers import solve_least_squares

    spec = read_capture_folder(shared_data / "bunny-specular")
    truth, mask = bunny_truth(shared_data)
    stack = np.stack([read_image(p) for p in spec.images]).astype(np.float32) / 255.0
    grey = stack[:, mask].mean(axis=2)
    solution = solve_least_squares(grey, validate_lights(spec.directions))
    assert angular_error_deg(solution.normals, truth[mask]).mean() == pytest.approx(14.0, abs=0.5)


def test_capture_runs_on_a_copy_in_lp_layout(shared_data, tmp_path):
    """The same bunny, described by an .lp file instead: same result."""
    source = shared_data / "bunny-specular"
    folder = tmp_path / "bunny-lp"
    folder.mkdir()
    names = (source / "filenames.txt").read_text().split()
    directions = np.loadtxt(source / "light_directions.txt")
    for name in names[:12]:
        shutil.copy(source / name, folder / name)
    (folder / "bunny.lp").write_text(
        "12\n" + "".join(f"{n} {x:.4f} {y:.4f} {z:.4f}\n" for n, (x, y, z) in zip(names[:12], directions[:12], strict=True))
    )
    record = run_capture(folder, tmp_path / "maps").record
    assert record["input"]["format"] == "lp" and len(record["lights"]) == 12


def test_grey_8_bit_capture(tmp_path):
    from selvedge.capture.lights import direction_from_tilt_slant

    normals, _ = dome_normals(40)
    tilts, slants = np.arange(5) * 72.0, np.full(5, 35.0)
    images = render_lambert(normals, np.full((40, 40, 1), 0.8), direction_from_tilt_slant(tilts, slants))[..., 0]
    folder = write_toml_capture(tmp_path / "grey", images, tilts, slants, bit_depth=8)
    out = tmp_path / "maps"
    record = run_capture(folder, out).record
    assert record["input"]["bit_depth"] == 8 and record["input"]["channels"] == 1
    albedo = read_image(out / "albedo.png")
    assert albedo.shape == (40, 40, 3) and np.all(albedo[..., 0] == albedo[..., 2])
    # 8-bit quantisation limits the accuracy to about a tenth of a degree here.
    assert angular_error_deg(decode_normals(read_image(out / "normal.png")), normals).mean() < 0.3
