"""Image files: 16 bits kept, RGB order, headers probed before decoding."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import tifffile

from selvedge.errors import InputError
from selvedge.maps.io import probe_image, read_image, read_tiff, write_png, write_tiff


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
def test_png_round_trip_keeps_depth_and_rgb_order(tmp_path, dtype):
    rng = np.random.default_rng(0)
    image = rng.integers(0, np.iinfo(dtype).max, (5, 7, 3), endpoint=True).astype(dtype)
    image[0, 0] = (np.iinfo(dtype).max, 0, 0)  # pure red, to catch a BGR swap
    write_png(tmp_path / "a.png", image)
    back = read_image(tmp_path / "a.png")
    assert back.dtype == dtype
    np.testing.assert_array_equal(back, image)
    # An independent decoder agrees that channel 0 is red.
    assert cv2.imread(str(tmp_path / "a.png"), cv2.IMREAD_UNCHANGED)[0, 0, 2] == np.iinfo(dtype).max
    info = probe_image(tmp_path / "a.png")
    assert (info.width, info.height, info.channels, info.bit_depth) == (7, 5, 3, np.dtype(dtype).itemsize * 8)


def test_grey_and_alpha(tmp_path):
    grey = np.arange(12, dtype=np.uint16).reshape(3, 4) * 5000
    write_png(tmp_path / "g.png", grey)
    np.testing.assert_array_equal(read_image(tmp_path / "g.png"), grey)
    rgba = np.zeros((2, 2, 4), np.uint8)
    rgba[..., 0] = 200
    rgba[..., 3] = 255
    write_png(tmp_path / "a.png", rgba)
    assert read_image(tmp_path / "a.png").shape == (2, 2, 3)
    np.testing.assert_array_equal(read_image(tmp_path / "a.png", keep_alpha=True), rgba)


def test_tiff_float_and_16_bit(tmp_path):
    values = np.linspace(-1, 1, 24, dtype=np.float32).reshape(4, 6)
    write_tiff(tmp_path / "f.tif", values)
    np.testing.assert_array_equal(read_tiff(tmp_path / "f.tif"), values)
    rgb16 = (np.arange(4 * 6 * 3).reshape(4, 6, 3) * 900).astype(np.uint16)
    tifffile.imwrite(tmp_path / "c.tif", rgb16, photometric="rgb")
    np.testing.assert_array_equal(read_image(tmp_path / "c.tif"), rgb16)
    assert probe_image(tmp_path / "c.tif").bit_depth == 16


def test_jpeg_is_read_as_rgb(tmp_path):
    image = np.zeros((16, 16, 3), np.uint8)
    image[..., 0] = 220  # red
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    (tmp_path / "a.jpg").write_bytes(data.tobytes())
    back = read_image(tmp_path / "a.jpg")
    assert back[..., 0].mean() > 200 and back[..., 2].mean() < 20
    assert probe_image(tmp_path / "a.jpg").format == "jpeg"


def test_limit_is_checked_from_the_header(tmp_path):
    write_png(tmp_path / "a.png", np.zeros((30, 40), np.uint8))
    with pytest.raises(InputError, match="over the limit"):
        read_image(tmp_path / "a.png", max_pixels=1000)


@pytest.mark.parametrize(
    ("content", "message"),
    [(b"", "not a PNG, JPEG or TIFF"), (b"GIF89a....", "not a PNG, JPEG or TIFF"), (b"\x89PNG\r\n\x1a\n", "IHDR")],
)
def test_bad_files(tmp_path, content, message):
    (tmp_path / "x.png").write_bytes(content)
    with pytest.raises(InputError, match=message):
        read_image(tmp_path / "x.png")
