"""The ``selvedge`` command as a user runs it: a real subprocess, exit status and stderr."""

from __future__ import annotations

import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.maps.io import read_image, write_png

from .conftest import dome_normals, render_lambert, write_toml_capture

SELVEDGE = Path(sys.executable).with_name("selvedge")


def run(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """The CLI as a user runs it; ``timeout`` bounds a hung command (a bound, not a speed check)."""
    return subprocess.run([str(SELVEDGE), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=timeout)


def assert_user_error(result: subprocess.CompletedProcess, fragment: str) -> None:
    """Exit status 2, exactly one line on stderr naming the problem, no traceback."""
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    assert fragment.lower() in lines[0].lower(), lines[0]
    assert "Traceback" not in result.stderr


def small_capture(folder: Path, *, count: int = 4, tilts=None, slants=None, size: int = 24) -> Path:
    normals, _ = dome_normals(size)
    tilts = np.arange(count) * (360.0 / count) if tilts is None else np.asarray(tilts, float)
    slants = np.full(len(tilts), 40.0) if slants is None else np.asarray(slants, float)
    images = render_lambert(normals, np.full((size, size, 3), 0.5), direction_from_tilt_slant(tilts, slants))
    return write_toml_capture(folder, images, tilts, slants)


def test_capture_success_prints_where_the_maps_are(tmp_path):
    folder = small_capture(tmp_path / "cap")
    result = run("capture", folder, "-o", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    assert "report.html" in result.stdout
    assert "capture.toml layout" in result.stdout  # the run says which layout it used
    assert (tmp_path / "out" / "normal.png").is_file()


def expect_capture_error(tmp_path: Path, folder: Path, fragment: str, *extra: str) -> None:
    out = tmp_path / "out"
    result = run("capture", folder, "-o", out, *extra)
    assert_user_error(result, fragment)
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


def test_size_mismatch(tmp_path):
    folder = small_capture(tmp_path / "cap")
    write_png(folder / "img_02.png", np.zeros((20, 24, 3), np.uint16))
    expect_capture_error(tmp_path, folder, "same size")


def test_light_count_not_matching_images(tmp_path):
    folder = tmp_path / "dil"
    folder.mkdir()
    for k in range(4):
        write_png(folder / f"{k}.png", np.full((8, 8), 100, np.uint8))
    (folder / "filenames.txt").write_text("0.png\n1.png\n2.png\n3.png\n")
    (folder / "light_directions.txt").write_text("0 0 1\n0.5 0 0.8\n0 0.5 0.8\n")
    expect_capture_error(tmp_path, folder, "4 images in filenames.txt but 3 lights")


def test_fewer_than_three_images(tmp_path):
    folder = small_capture(tmp_path / "cap", count=2, tilts=[0, 90])
    expect_capture_error(tmp_path, folder, "at least 3")


def test_coplanar_lights(tmp_path):
    # All lights in the x-z plane: the y component of the normal is undetermined.
    folder = small_capture(tmp_path / "cap", tilts=[0, 180, 0, 180], slants=[20, 20, 50, 50])
    expect_capture_error(tmp_path, folder, "coplanar")


def test_repeated_lights(tmp_path):
    folder = small_capture(tmp_path / "cap", tilts=[0, 90, 180, 90])
    expect_capture_error(tmp_path, folder, "same direction")


def test_zero_and_nan_and_below_surface_lights(tmp_path):
    folder = small_capture(tmp_path / "cap")
    toml = (folder / "capture.toml").read_text()
    first = toml.index("tilt = ")
    end = toml.index("\n", toml.index("slant = ", first))
    zero = toml[:first] + "direction = [0.0, 0.0, 0.0]" + toml[end:]
    (folder / "capture.toml").write_text(zero)
    expect_capture_error(tmp_path, folder, "zero direction")
    (folder / "capture.toml").write_text(toml[:first] + "direction = [0.0, nan, 1.0]" + toml[end:])
    expect_capture_error(tmp_path, folder, "must be finite")
    (folder / "capture.toml").write_text(toml[:first] + "direction = [0.5, 0.0, -0.5]" + toml[end:])
    expect_capture_error(tmp_path, folder, "below the surface")


def test_missing_file(tmp_path):
    folder = small_capture(tmp_path / "cap")
    (folder / "img_01.png").unlink()
    expect_capture_error(tmp_path, folder, "not found")


def test_missing_folder(tmp_path):
    expect_capture_error(tmp_path, tmp_path / "nowhere", "not a folder")


def test_truncated_png(tmp_path):
    folder = small_capture(tmp_path / "cap")
    data = (folder / "img_01.png").read_bytes()
    (folder / "img_01.png").write_bytes(data[: len(data) // 2])
    expect_capture_error(tmp_path, folder, "truncated")


def test_damaged_png_data(tmp_path):
    folder = small_capture(tmp_path / "cap")
    data = bytearray((folder / "img_01.png").read_bytes())
    start = data.index(b"IDAT") + 8
    data[start : start + 40] = b"\x00" * 40  # compressed stream ruined, structure intact
    (folder / "img_01.png").write_bytes(bytes(data))
    expect_capture_error(tmp_path, folder, "img_01.png")


def test_truncated_jpeg(tmp_path):
    import cv2

    folder = small_capture(tmp_path / "cap")
    image = cv2.imread(str(folder / "img_00.png"), cv2.IMREAD_UNCHANGED)
    ok, jpeg = cv2.imencode(".jpg", (image >> 8).astype(np.uint8))
    (folder / "img_00.jpg").write_bytes(jpeg.tobytes()[:-300])
    toml = (folder / "capture.toml").read_text().replace("img_00.png", "img_00.jpg")
    (folder / "capture.toml").write_text(toml)
    expect_capture_error(tmp_path, folder, "truncated")


def test_non_image_file(tmp_path):
    folder = small_capture(tmp_path / "cap")
    (folder / "img_02.png").write_text("this is a text file, not a photograph")
    expect_capture_error(tmp_path, folder, "not a PNG, JPEG or TIFF")


def test_unreadable_file(tmp_path):
    import os

    if os.geteuid() == 0:
        # root reads any file regardless of its mode: make it a directory instead
        folder = small_capture(tmp_path / "cap")
        (folder / "img_02.png").unlink()
        (folder / "img_02.png").mkdir()
        expect_capture_error(tmp_path, folder, "img_02.png")
    else:
        folder = small_capture(tmp_path / "cap")
        (folder / "img_02.png").chmod(0)
        expect_capture_error(tmp_path, folder, "cannot be read")


def png_header_only(width: int, height: int) -> bytes:
    """A PNG whose header claims width x height, with a tiny (wrong) body and a proper end."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", width, height, 16, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\x00" * 16)) + chunk(b"IEND", b"")


def test_dimensions_over_the_limit_are_refused_before_decoding(tmp_path):
    folder = small_capture(tmp_path / "cap")
    for k in range(4):  # 60000 x 60000 16-bit RGB would need 21 GB to decode
        (folder / f"img_0{k}.png").write_bytes(png_header_only(60000, 60000))
    # The files hold a header and no pixels: had the decoder run, the error would be "damaged", not the limit.
    expect_capture_error(tmp_path, folder, "over the limit")
    small = small_capture(tmp_path / "cap2")
    expect_capture_error(tmp_path, small, "over the limit", "--max-pixels", "100")


def test_robust_with_three_lights_is_refused(tmp_path):
    folder = small_capture(tmp_path / "cap", count=3)
    expect_capture_error(tmp_path, folder, "--method ls", "--method", "robust")


def test_usage_errors_are_one_line(tmp_path):
    assert_user_error(run("capture", tmp_path), "-o")
    assert_user_error(run("capture", tmp_path, "-o", tmp_path / "x", "--bogus"), "bogus")
    assert_user_error(run("lights", "plan", "--count", "two", "--slant", "40"), "count")
    assert_user_error(run("serve", "--catalogue", tmp_path / "cat", "--workers", "0"), "--workers 0")
    assert_user_error(run("serve", "--catalogue", tmp_path / "cat", "--port", "70000"), "--port 70000")


def test_unknown_method(tmp_path):
    folder = small_capture(tmp_path / "cap")
    expect_capture_error(tmp_path, folder, "unknown method", "--method", "magic")


def test_integrate_command(tmp_path):
    folder = small_capture(tmp_path / "cap", size=32)
    assert run("capture", folder, "-o", tmp_path / "maps").returncode == 0
    for method in ("fc", "dct"):
        result = run("integrate", tmp_path / "maps" / "normal.png", "-o", tmp_path / f"{method}.tif", "--method", method)
        assert result.returncode == 0, result.stderr
    from selvedge.maps.io import read_tiff

    _, truth = dome_normals(32)
    height = read_tiff(tmp_path / "dct.tif")
    assert np.corrcoef(height.ravel(), truth.ravel())[0, 1] > 0.999
    write_png(tmp_path / "mask.png", np.pad(np.full((24, 24), 255, np.uint8), 4))
    result = run("integrate", tmp_path / "maps" / "normal.png", "-o", tmp_path / "m.tif", "--mask", tmp_path / "mask.png")
    assert result.returncode == 0, result.stderr
    assert np.isnan(read_tiff(tmp_path / "m.tif")[0, 0])
    assert_user_error(run("integrate", tmp_path / "maps" / "normal.png", "-o", tmp_path / "h.png"), ".tif")
    assert_user_error(run("integrate", tmp_path / "nothing.png", "-o", tmp_path / "h.tif"), "not found")


def test_lights_plan_and_check(tmp_path):
    result = run("lights", "plan", "--count", "3", "--slant", "45", "-o", tmp_path / "three.txt")
    assert result.returncode == 0, result.stderr
    assert "120° is better" in result.stdout
    rows = np.loadtxt(tmp_path / "three.txt")
    assert rows.shape == (3, 3)
    check = run("lights", "check", tmp_path / "three.txt")
    assert check.returncode == 0 and "only 3 lights" in check.stdout.lower()
    (tmp_path / "flat.txt").write_text("1 0 0.01\n-1 0 0.01\n0.7 0 0.7\n")
    assert_user_error(run("lights", "check", tmp_path / "flat.txt"), "coplanar")
    folder = small_capture(tmp_path / "cap", count=8)
    check = run("lights", "check", folder, "--json")
    assert check.returncode == 0 and '"noise_amplification"' in check.stdout


def test_mask_of_another_size(tmp_path):
    folder = small_capture(tmp_path / "cap")
    write_png(folder / "mask.png", np.full((10, 10), 255, np.uint8))
    text = (folder / "capture.toml").read_text().replace("version = 1", 'version = 1\nmask = "mask.png"', 1)
    (folder / "capture.toml").write_text(text)
    expect_capture_error(tmp_path, folder, "give a mask of the images' size")


def test_mixed_bit_depths(tmp_path):
    folder = small_capture(tmp_path / "cap")
    image = read_image(folder / "img_01.png")
    write_png(folder / "img_01.png", (image >> 8).astype(np.uint8))
    expect_capture_error(tmp_path, folder, "same bit depth")


def test_synth_then_demo(tmp_path):
    result = run("synth", tmp_path / "twill", "--kind", "twill", "--size", "64", "--specular", "0.2", "--shadows")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "twill" / "capture.toml").is_file() and (tmp_path / "twill" / "truth" / "normal.tif").is_file()
    assert_user_error(run("synth", tmp_path / "x", "--kind", "velvet"), "unknown kind")
    # 15 captures, each with the joint shading fit and the normals' re-solve: about 40 s of CPU; the bound
    # leaves room for a 2-core machine that is busy with other work.
    demo = run("demo", tmp_path / "demo", "--no-serve", "--size", "128", timeout=300)
    assert demo.returncode == 0, demo.stderr
    assert "mean normal error vs ground truth" in demo.stdout
    error = float(demo.stdout.split("ground truth")[1].split("°")[0])
    assert error < 2.0
    assert (tmp_path / "demo" / "maps" / "report.html").is_file()
    assert "(15 samples)" in demo.stdout
    again = run("demo", tmp_path / "demo", "--no-serve", "--size", "128", timeout=300)  # idempotent: nothing added twice
    assert again.returncode == 0 and "(15 samples)" in again.stdout


def test_export_and_import(backend, tmp_path):
    assert run("synth", tmp_path / "rib", "--kind", "rib", "--size", "96").returncode == 0
    catalogue, other = tmp_path / "catalogue", tmp_path / "other"
    ingest = run("ingest", tmp_path / "rib", "--catalogue", catalogue, *backend.cli(catalogue), "--meta", "supplier=Sole")
    assert ingest.returncode == 0, ingest.stderr
    sample_id = ingest.stdout.split()[1]
    for fmt, name in (("zip", "rib.zip"), ("glb", "rib.glb")):
        done = run("export", sample_id, "--format", fmt, "-o", tmp_path / name, "--catalogue", catalogue,
                   *backend.cli(catalogue))
        assert done.returncode == 0, done.stderr
        assert (tmp_path / name).stat().st_size > 1000 and str(tmp_path / name) in done.stdout
    imported = run("import", tmp_path / "rib.zip", "--catalogue", other, *backend.cli(other), "--name", "Rib again")
    assert imported.returncode == 0, imported.stderr
    assert imported.stdout.startswith("added") and "Rib again" in imported.stdout
    assert run("import", tmp_path / "rib.zip", "--catalogue", other, *backend.cli(other)).stdout.startswith("exists")

    assert_user_error(run("export", "no-such-id", "-o", tmp_path / "x.zip", "--catalogue", catalogue,
                          *backend.cli(catalogue)), "no sample")
    assert_user_error(run("export", sample_id, "--format", "obj", "-o", tmp_path / "x.obj", "--catalogue", catalogue,
                          *backend.cli(catalogue)),
                      "--format 'obj'")
    assert_user_error(run("export", sample_id, "-o", tmp_path / "x.zip", "--catalogue", tmp_path / "none"),
                      "no catalogue")
    # A glb carries no height map, so it is never imported; exported from a sample this catalogue holds
    # (its copy, imported above), it is recognised as that sample.
    assert run("import", tmp_path / "rib.glb", "--catalogue", other, *backend.cli(other)).stdout.startswith("exists")
    assert_user_error(run("import", tmp_path / "rib.glb", "--catalogue", tmp_path / "third"), "not a zip")
    assert_user_error(run("import", tmp_path / "missing.zip", "--catalogue", other, *backend.cli(other)), "not found")
    assert not (tmp_path / "x.zip").exists()


def test_synth_near_leds_then_capture_with_flatten_and_colour_space(tmp_path):
    """A rig of near LEDs as `selvedge synth` writes it, captured treated as distant and flattened."""
    import json
    import re

    folder = tmp_path / "leds"
    result = run("synth", folder, "--kind", "plain", "--size", "96", "--pixel-size", "0.5", "--near-lights", "120",
                 "--led-anisotropy", "1", "--vignetting", "0.2", "--bit-depth", "8", "--color-space", "srgb",
                 "--format", "jpeg:95", "--ambient", "0.05", "--dark-frame")
    assert result.returncode == 0, result.stderr
    toml = (folder / "capture.toml").read_text()
    assert toml.count("position = ") == 8 and "anisotropy = 1.0" in toml and 'dark = "dark.jpg"' in toml
    assert sorted(p.name for p in folder.glob("img_*.jpg")) == [f"img_{k:02d}.jpg" for k in range(8)]
    (folder / "capture.toml").write_text(re.sub(r"^position = (\[.*?\]).*$", r"direction = \1", toml, flags=re.M)
                                         .replace("anisotropy = 1.0", ""))
    out = tmp_path / "maps"
    result = run("capture", folder, "-o", out, "--flatten", "2", "--color-space", "auto")
    assert result.returncode == 0, result.stderr
    record = json.loads((out / "capture.json").read_text())
    assert record["input"]["color_space"] == "srgb" and record["input"]["dark"] == "dark.jpg"
    assert record["flatten"]["degree"] == 2 and record["flatten"]["removed_bowl_px"] > 1.0


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--near-lights", "-5"), "--near-lights"),
        (("--bit-depth", "12"), "--bit-depth"),
        (("--format", "gif"), "image_format"),
        (("--vignetting", "1.5"), "vignetting"),
    ],
)
def test_synth_rig_options_are_checked(tmp_path, args, fragment):
    result = run("synth", tmp_path / "s", "--size", "32", *args)
    assert_user_error(result, fragment)
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    "args, fragment", [(("--color-space", "adobe"), "color space"), (("--flatten", "7"), "flatten")]
)
def test_capture_rig_options_are_checked(tmp_path, args, fragment):
    expect_capture_error(tmp_path, small_capture(tmp_path / "cap"), fragment, *args)


def test_gc_removes_unreferenced_blobs_and_keeps_the_samples(backend, tmp_path):
    catalogue = tmp_path / "catalogue"
    result = run("ingest", small_capture(tmp_path / "cap"), "--catalogue", catalogue, *backend.cli(catalogue),
                 "--pixel-size", "0.1")
    assert result.returncode == 0, result.stderr
    store = backend.open(catalogue)
    try:
        stray, _ = store.blobs.put_bytes(b"left behind by a crash of an older version")
        kept = {p.name for p in (catalogue / "blobs").rglob("*") if p.is_file()} - {stray}
    finally:
        store.close()
    result = run("gc", "--catalogue", catalogue, *backend.cli(catalogue))
    assert result.returncode == 0, result.stderr
    assert "1 unreferenced file(s) removed" in result.stdout
    left = {p.name for p in (catalogue / "blobs").rglob("*") if p.is_file()}
    assert left == kept and stray not in left
    assert_user_error(run("gc", "--catalogue", tmp_path / "nowhere"), "no catalogue folder")
