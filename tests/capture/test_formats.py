"""Capture folder layouts: capture.toml, DiLiGenT, .lp, and which one wins."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selvedge.capture import formats
from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.errors import InputError
from selvedge.maps.io import write_png


def blank_images(folder: Path, count: int, *, prefix: str = "img") -> list[str]:
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for k in range(count):
        name = f"{prefix}_{k}.png"
        write_png(folder / name, np.full((4, 4), 100 + k, np.uint8))
        names.append(name)
    return names


def test_capture_toml_angles_vectors_intensities_and_options(tmp_path):
    names = blank_images(tmp_path, 3)
    write_png(tmp_path / "mask.png", np.full((4, 4), 255, np.uint8))
    (tmp_path / "capture.toml").write_text(
        f"""
version = 1
pixel_size_mm = 0.04
color_space = "srgb"
mask = "mask.png"
saturation = 0.9
[metadata]
name = "Navy jersey"
fibre = "cotton 95%, elastane 5%"
[[image]]
file = "{names[0]}"
tilt = 90.0
slant = 30.0
intensity = 2.0
[[image]]
file = "{names[1]}"
direction = [0.0, 0.0, 2.0]
intensity = [1.0, 0.5, 0.25]
[[image]]
file = "{names[2]}"
tilt = 0
slant = 45
""",
        encoding="utf-8",
    )
    spec = formats.read_capture_folder(tmp_path)
    assert spec.format == formats.FORMAT_TOML
    np.testing.assert_allclose(spec.directions[0], [0.0, 0.5, np.sqrt(3) / 2], atol=1e-12)
    np.testing.assert_allclose(spec.directions[1], [0.0, 0.0, 2.0])
    np.testing.assert_allclose(spec.directions[2], direction_from_tilt_slant(0.0, 45.0))
    np.testing.assert_allclose(spec.intensities, [[2, 2, 2], [1, 0.5, 0.25], [1, 1, 1]])
    assert spec.pixel_size_mm == 0.04 and spec.color_space == "srgb" and spec.saturation == 0.9
    assert spec.mask == (tmp_path / "mask.png").resolve()
    assert spec.metadata["name"] == "Navy jersey"


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ('[[image]]\nfile = "img_0.png"\ntilt = 0\n', "tilt and slant go together"),
        ('[[image]]\nfile = "img_0.png"\ntilt = 0\nslant = 10\ndirection = [0, 0, 1]\n', "not both"),
        ('[[image]]\nfile = "img_0.png"\n', "no light"),
        ('[[image]]\nfile = "missing.png"\ntilt = 0\nslant = 10\n', "not found"),
        ('[[image]]\nfile = "../outside.png"\ntilt = 0\nslant = 10\n', "outside the capture folder"),
        ('[[image]]\nfile = "img_0.png"\ntilt = "left"\nslant = 10\n', "tilt must be a number"),
        ('[[image]]\nfile = "img_0.png"\ntilt = 0\nslant = 10\nintensity = -1\n', "must be positive"),
        ('colour_space = "srgb"\n', "unknown key"),
        ('version = 2\n[[image]]\nfile = "img_0.png"\ntilt = 0\nslant = 10\n', "version 2"),
        ('pixel_size_mm = 0\n[[image]]\nfile = "img_0.png"\ntilt = 0\nslant = 10\n', "pixel_size_mm must be positive"),
        ("this is not toml", "not valid TOML"),
        ("", r"no \[\[image\]\] entries"),
    ],
)
def test_capture_toml_errors_say_what_to_fix(tmp_path, body, message):
    blank_images(tmp_path, 1)
    (tmp_path.parent / "outside.png").write_bytes(b"")
    (tmp_path / "capture.toml").write_text(body, encoding="utf-8")
    with pytest.raises(InputError, match=message):
        formats.read_capture_folder(tmp_path)


def test_diligent_layout(tmp_path):
    names = blank_images(tmp_path, 3, prefix="L")
    (tmp_path / "filenames.txt").write_text("\n".join(names) + "\n")
    (tmp_path / "light_directions.txt").write_text("0 0 1\n0.5 0 0.866\n0 0.5 0.866\n")
    (tmp_path / "light_intensities.txt").write_text("1 1 1\n2 2 2\n0.5 1 2\n")
    spec = formats.read_capture_folder(tmp_path)
    assert spec.format == formats.FORMAT_DILIGENT
    assert spec.names == names
    np.testing.assert_allclose(spec.intensities[2], [0.5, 1, 2])
    assert spec.mask is None


def test_diligent_count_mismatch(tmp_path):
    names = blank_images(tmp_path, 3, prefix="L")
    (tmp_path / "filenames.txt").write_text("\n".join(names))
    (tmp_path / "light_directions.txt").write_text("0 0 1\n0.5 0 0.866\n")
    with pytest.raises(InputError, match="3 images in filenames.txt but 2 lights"):
        formats.read_capture_folder(tmp_path)


def test_lp_file_with_foreign_paths(tmp_path):
    names = blank_images(tmp_path, 3)
    (tmp_path / "lights.lp").write_text(
        "3\n"
        f"C:\\captures\\day1\\{names[0]} 0.5 0 0.866\n"
        f"/home/someone/{names[1]} 0 0.5 0.866\n"
        f"{names[2]} -0.5 0 0.866\n"
    )
    spec = formats.read_capture_folder(tmp_path)
    assert spec.format == formats.FORMAT_LP
    assert spec.names == names
    np.testing.assert_allclose(spec.directions[1], [0, 0.5, 0.866])  # x right, y up, z to the camera


def test_lp_count_must_match(tmp_path):
    names = blank_images(tmp_path, 2)
    (tmp_path / "a.lp").write_text(f"3\n{names[0]} 0 0 1\n{names[1]} 0.5 0 0.8\n")
    with pytest.raises(InputError, match="says 3 images but lists 2"):
        formats.read_capture_folder(tmp_path)


def test_precedence_toml_then_diligent_then_lp(tmp_path):
    names = blank_images(tmp_path, 3)
    (tmp_path / "x.lp").write_text("3\n" + "".join(f"{n} 0 0.1 1\n" for n in names))
    assert formats.detect_format(tmp_path) == formats.FORMAT_LP
    (tmp_path / "filenames.txt").write_text("\n".join(names))
    (tmp_path / "light_directions.txt").write_text("0 0 1\n" * 3)
    assert formats.detect_format(tmp_path) == formats.FORMAT_DILIGENT
    (tmp_path / "capture.toml").write_text("")
    assert formats.detect_format(tmp_path) == formats.FORMAT_TOML


def test_folder_without_a_layout(tmp_path):
    blank_images(tmp_path, 3)
    with pytest.raises(InputError, match="no capture.toml"):
        formats.detect_format(tmp_path)
