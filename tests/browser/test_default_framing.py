"""The flat swatch's default camera shows the map's texels about 1:1; the scale bar measures the view."""

from __future__ import annotations

import math

import pytest

from .conftest import STILL

FOV_DEG = 35.0


def _view(viewer) -> dict:
    return viewer.page.evaluate("""() => {
        const light = window.selvedgeViewer.lightOnScreen();
        const line = document.querySelector('.scale-bar-line');
        const label = document.querySelector('.scale-bar-label');
        return {distance: light.cameraDistanceMm, height: light.height, fov: light.verticalFovDeg,
                bar: line ? line.getBoundingClientRect().width : null, label: label ? label.textContent : null,
                hidden: document.querySelector('.scale-bar')?.hidden ?? true};
    }""")


def _mm_per_pixel(view: dict) -> float:
    return 2 * view["distance"] * math.tan(math.radians(view["fov"] / 2)) / view["height"]


def test_swatch_default_camera_shows_texels_one_to_one(viewer, site):
    viewer.open("rib", **STILL)
    sample = site.samples["rib"]
    texel_mm = sample["repeat"]["x_mm"] / sample["files"]["tile/albedo"]["width"]
    view = _view(viewer)
    assert view["fov"] == pytest.approx(FOV_DEG)
    # One texel of the full-resolution map is one CSS pixel at the canvas's height.
    assert _mm_per_pixel(view) == pytest.approx(texel_mm, rel=1e-3)
    assert viewer.state()["camera"] is None  # the default view stays out of the URL

    # The scale bar: a round length under 120 px, as long on screen as that length at the swatch.
    assert not view["hidden"]
    value = float(view["label"].removesuffix(" mm"))
    mantissa = value / 10 ** math.floor(math.log10(value))
    assert round(mantissa, 6) in (1, 2, 5), view["label"]
    assert 120 / 2.5 - 1 <= view["bar"] <= 121
    assert value / _mm_per_pixel(view) == pytest.approx(view["bar"], abs=1.5)

    # Zoomed out, the bar follows.
    viewer.set_state(camera={"azimuth": 0, "elevation": 0, "distance": 900})
    far = _view(viewer)
    assert float(far["label"].removesuffix(" mm")) / _mm_per_pixel(far) == pytest.approx(far["bar"], abs=1.5)
    assert far["label"] != view["label"]


def test_coarse_capture_and_models_are_framed_whole(viewer):
    # The dome's texels are 1.56 mm: 1:1 would leave it small in the view, so it is framed whole.
    viewer.open("dome", **STILL)
    whole = _view(viewer)["distance"]
    assert whole == pytest.approx(1.08 * 100 * math.sqrt(2) / math.sin(math.radians(FOV_DEG / 2)), rel=1e-3)
    viewer.set_state(model="drape")
    assert _view(viewer)["distance"] > 0.5 * whole  # the drape framed whole too, not at the rib's 1:1
    assert viewer.state()["camera"] is None
