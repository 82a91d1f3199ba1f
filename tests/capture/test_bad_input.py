"""Unusable image sets: `selvedge capture` refuses them in one line (exit 2) and writes nothing.

Black and saturated images can be used anyway with --allow-dark and
--allow-saturated; NaN and infinite samples never are (a few are left out of
the fit as missing observations); a photograph listed twice and a damaged
TIFF are always refused.  No NumPy warning is ever printed.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tifffile

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.maps.io import write_png

from ..conftest import dome_normals, render_lambert, write_toml_capture

SELVEDGE = Path(sys.executable).with_name("selvedge")
SIZE = 32


def run(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(SELVEDGE), *map(str, args)], capture_output=True, text=True, timeout=120)


def images(count: int = 6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    normals, _ = dome_normals(SIZE)
    tilts = np.arange(count) * (360.0 / count) + 10.0
    slants = np.full(count, 40.0)
    rendered = render_lambert(normals, np.full((SIZE, SIZE, 3), 0.6), direction_from_tilt_slant(tilts, slants))
    return rendered.astype(np.float32), tilts, slants


def png_capture(folder: Path, count: int = 6) -> Path:
    rendered, tilts, slants = images(count)
    return write_toml_capture(folder, rendered, tilts, slants)


def tiff_capture(folder: Path, rendered: np.ndarray | None = None) -> Path:
    """A capture of float32 TIFFs (linear light)."""
    own, tilts, slants = images()
    rendered = own if rendered is None else rendered
    folder.mkdir(parents=True)
    lines = ["version = 1", "pixel_size_mm = 0.1", 'color_space = "linear"', ""]
    for k, image in enumerate(rendered):
        tifffile.imwrite(folder / f"img_{k:02d}.tif", image.astype(np.float32), photometric="rgb")
        lines += ["[[image]]", f'file = "img_{k:02d}.tif"', f"tilt = {float(tilts[k])!r}", f"slant = {float(slants[k])!r}", ""]
    (folder / "capture.toml").write_text("\n".join(lines), encoding="utf-8")
    return folder


def refused(tmp_path: Path, folder: Path, *fragments: str, extra: tuple[str, ...] = ()) -> str:
    """Exit 2, one `error:` line holding every fragment, no output and no temporary folder."""
    out = tmp_path / "out"
    result = run("capture", folder, "-o", out, *extra)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert "Warning" not in result.stderr and "Traceback" not in result.stderr
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]
    return lines[0]


def accepted(tmp_path: Path, folder: Path, *extra: str) -> list[str]:
    """Exit 0 with maps; returns the stderr lines, each one of our warnings (never NumPy's)."""
    out = tmp_path / "accepted"
    result = run("capture", folder, "-o", out, *extra)
    assert result.returncode == 0, result.stderr
    assert (out / "normal.png").is_file()
    lines = result.stderr.strip().splitlines()
    assert all(line.startswith("warning: ") for line in lines), result.stderr
    assert "RuntimeWarning" not in result.stderr
    return lines


@pytest.mark.parametrize("damage", ["first-page offset", "header zeroed"])
def test_corrupt_tiff_is_one_line_without_an_index(tmp_path, damage):
    folder = tiff_capture(tmp_path / "cap")
    path = folder / "img_02.tif"
    data = bytearray(path.read_bytes())
    if damage == "first-page offset":
        data[4:8] = b"\xff\xff\xff\x00"  # points past the end: tifffile logs, then raises IndexError(0)
    else:
        data[8 : len(data) // 2] = bytes(len(data) // 2 - 8)
    path.write_bytes(bytes(data))
    line = refused(tmp_path, folder, "img_02.tif: unreadable TIFF", "re-export")
    assert "(0)" not in line


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
def test_float_tiffs_with_many_non_finite_samples_are_refused(tmp_path, value):
    rendered, _, _ = images()
    rendered[3, :, : SIZE // 4] = value  # a quarter of one image
    folder = tiff_capture(tmp_path / "cap", rendered)
    refused(tmp_path, folder, "img_03.tif", "NaN or infinite")


def test_a_few_non_finite_samples_are_left_out_without_numpy_warnings(tmp_path):
    rendered, _, _ = images()
    rendered[1, 5, 5] = np.nan
    rendered[2, 9, 9:11] = np.inf
    folder = tiff_capture(tmp_path / "cap", rendered)
    lines = accepted(tmp_path, folder)
    assert len(lines) == 1 and "NaN or infinite" in lines[0] and "left out of the fit" in lines[0], lines


def test_all_black_images_are_refused_unless_allowed(tmp_path):
    folder = png_capture(tmp_path / "cap")
    for path in sorted(folder.glob("img_*.png")):
        write_png(path, np.zeros((SIZE, SIZE, 3), np.uint16))
    refused(tmp_path, folder, "every image is black", "--allow-dark")
    lines = accepted(tmp_path, folder, "--allow-dark")
    assert any("black" in line for line in lines), lines


def test_one_black_image_is_named(tmp_path):
    folder = png_capture(tmp_path / "cap")
    write_png(folder / "img_04.png", np.full((SIZE, SIZE, 3), 100, np.uint16))  # 0.15% of full scale
    refused(tmp_path, folder, "img_04.png is black", "--allow-dark")


def test_all_saturated_images_are_refused_unless_allowed(tmp_path):
    folder = png_capture(tmp_path / "cap")
    for path in sorted(folder.glob("img_*.png")):
        write_png(path, np.full((SIZE, SIZE, 3), 65535, np.uint16))
    refused(tmp_path, folder, "every image is saturated", "--allow-saturated")
    lines = accepted(tmp_path, folder, "--allow-saturated")
    assert any("saturated" in line for line in lines), lines


def test_one_saturated_image_is_named(tmp_path):
    folder = png_capture(tmp_path / "cap")
    write_png(folder / "img_01.png", np.full((SIZE, SIZE, 3), 65535, np.uint16))
    refused(tmp_path, folder, "img_01.png is saturated", "--allow-saturated")
    accepted(tmp_path, folder, "--allow-saturated")


def test_same_image_listed_twice_in_capture_toml(tmp_path):
    folder = png_capture(tmp_path / "cap", count=8)
    toml = (folder / "capture.toml").read_text()
    (folder / "capture.toml").write_text(toml.replace('file = "img_06.png"', 'file = "img_03.png"'))
    refused(tmp_path, folder, "img_03.png is listed twice (images 4 and 7)")


def test_same_image_listed_twice_in_an_lp_file(tmp_path):
    folder = png_capture(tmp_path / "cap")
    (folder / "capture.toml").unlink()
    _, tilts, slants = images()
    directions = direction_from_tilt_slant(tilts, slants)
    names = [f"img_{k:02d}.png" for k in range(6)]
    names[5] = "./img_00.png"  # another spelling of the same file
    rows = [f"{name} {x:.6f} {y:.6f} {z:.6f}" for name, (x, y, z) in zip(names, directions, strict=True)]
    (folder / "lights.lp").write_text("6\n" + "\n".join(rows) + "\n")
    refused(tmp_path, folder, "img_00.png is listed twice (images 1 and 6)")
