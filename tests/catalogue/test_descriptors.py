"""Colour and surface descriptors: colorimetry against published values, relief against real captures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from selvedge.capture.pipeline import run_capture
from selvedge.catalogue import descriptors as D
from selvedge.maps.encoding import decode_normals, srgb_to_linear
from selvedge.maps.io import read_image, read_tiff
from selvedge.synth import default_lights, make_surface, synthesize

NAVY = "#1f2a48"

# --------------------------------------------------------------------------- colour


def test_srgb_to_lab_known_values():
    np.testing.assert_allclose(D.srgb_to_lab([1.0, 1.0, 1.0]), [100.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(D.srgb_to_lab([0.0, 0.0, 0.0]), [0.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(D.srgb_to_lab([1.0, 0.0, 0.0]), [53.24, 80.09, 67.20], atol=0.05)
    np.testing.assert_allclose(D.srgb_to_lab(np.array([255, 0, 0], np.uint8)), [53.24, 80.09, 67.20], atol=0.05)
    np.testing.assert_allclose(D.srgb_to_lab([0.0, 0.0, 1.0]), [32.30, 79.19, -107.86], atol=0.05)
    # Linear and encoded entry points agree; Lab -> sRGB inverts (inside the gamut).
    rgb = np.random.default_rng(0).uniform(0, 1, (50, 3))
    np.testing.assert_allclose(D.linear_to_lab(srgb_to_linear(rgb)), D.srgb_to_lab(rgb), atol=1e-9)
    np.testing.assert_allclose(D.lab_to_srgb(D.srgb_to_lab(rgb)), rgb, atol=1e-5)
    assert D.lab_to_hex(D.hex_to_lab(NAVY)) == NAVY and D.lab_to_hex(D.hex_to_lab("#fff")) == "#ffffff"


# Sharma, Wu & Dalal (2005), Table 1: (L1, a1, b1), (L2, a2, b2), ΔE00.
SHARMA = [
    ((50.0000, 2.6772, -79.7751), (50.0000, 0.0000, -82.7485), 2.0425),
    ((50.0000, 3.1571, -77.2803), (50.0000, 0.0000, -82.7485), 2.8615),
    ((50.0000, -1.3802, -84.2814), (50.0000, 0.0000, -82.7485), 1.0000),
    ((50.0000, 0.0000, 0.0000), (50.0000, -1.0000, 2.0000), 2.3669),
    ((50.0000, 2.4900, -0.0010), (50.0000, -2.4900, 0.0009), 7.1792),
    ((50.0000, 2.4900, -0.0010), (50.0000, -2.4900, 0.0011), 7.2195),
    ((50.0000, -0.0010, 2.4900), (50.0000, 0.0011, -2.4900), 4.7461),
    ((50.0000, 2.5000, 0.0000), (73.0000, 25.0000, -18.0000), 27.1492),
    ((50.0000, 2.5000, 0.0000), (56.0000, -27.0000, -3.0000), 31.9030),
    ((60.2574, -34.0099, 36.2677), (60.4626, -34.1751, 39.4387), 1.2644),
    ((22.7233, 20.0904, -46.6940), (23.0331, 14.9730, -42.5619), 2.0373),
    ((90.8027, -2.0831, 1.4410), (91.1528, -1.6435, 0.0447), 1.4441),
    ((2.0776, 0.0795, -1.1350), (0.9033, -0.0636, -0.5514), 0.9082),
]


def test_ciede2000_matches_sharma_test_data():
    first = np.array([row[0] for row in SHARMA])
    second = np.array([row[1] for row in SHARMA])
    expected = np.array([row[2] for row in SHARMA])
    np.testing.assert_allclose(D.delta_e(first, second), expected, atol=1e-4)
    np.testing.assert_allclose(D.delta_e(second, first), expected, atol=1e-4)  # symmetric
    # Broadcasting: every pair of two palettes at once, and a single pair as a float.
    table = D.delta_e(first[:, None, :], second[None, :, :])
    assert table.shape == (len(SHARMA), len(SHARMA))
    np.testing.assert_allclose(np.diag(table), expected, atol=1e-4)
    assert isinstance(D.delta_e(first[0], second[0]), float)
    assert D.delta_e(first[3], first[3]) == 0.0


def test_dominant_colours_of_a_two_colour_image():
    navy = srgb_to_linear(np.array([0x1F, 0x2A, 0x48]) / 255.0)
    ecru = srgb_to_linear(np.array([0xE2, 0xDC, 0xCB]) / 255.0)
    image = np.empty((100, 120, 3), np.float32)
    image[:, :84] = navy  # 70 %
    image[:, 84:] = ecru  # 30 %
    image *= 1.0 + 0.01 * np.random.default_rng(1).standard_normal((100, 120, 1)).astype(np.float32)
    colours = D.dominant_colours(image, count=5)
    assert len(colours) == 2
    (lab1, w1), (lab2, w2) = colours
    assert w1 == pytest.approx(0.7, abs=0.01) and w2 == pytest.approx(0.3, abs=0.01)
    assert D.delta_e(lab1, D.hex_to_lab(NAVY)) < 1.0 and D.delta_e(lab2, D.hex_to_lab("#e2dccb")) < 1.0
    assert D.colour_family(lab1) == "navy" and D.colour_family(lab2) == "beige"
    # Deterministic, and a mask leaves out what is outside it.
    again = D.dominant_colours(image, count=5)
    np.testing.assert_array_equal(again[0][0], lab1)
    mask = np.zeros(image.shape[:2], bool)
    mask[:, :60] = True
    only = D.dominant_colours(image, mask=mask)
    assert len(only) == 1 and only[0][1] == 1.0


def test_dominant_colours_subsample_a_large_image_quickly():
    rng = np.random.default_rng(2)
    image = rng.uniform(0, 1, (800, 800, 3)).astype(np.float32)
    colours = D.dominant_colours(image, count=4, seed=3)
    assert 1 <= len(colours) <= 4 and sum(w for _, w in colours) == pytest.approx(1.0)
    assert all(colours[k][1] >= colours[k + 1][1] for k in range(len(colours) - 1))


@pytest.mark.parametrize(
    "code, family",
    [
        ("#000000", "black"), ("#1a1a1a", "black"), ("#808080", "grey"), ("#36454f", "grey"),
        ("#ffffff", "white"), ("#fffff0", "white"), ("#e2dccb", "beige"), ("#c9b89b", "beige"),
        ("#8a6a4a", "brown"), ("#7b3f00", "brown"), ("#ff0000", "red"), ("#800000", "red"),
        ("#9b3b45", "red"), ("#ff8c00", "orange"), ("#ffff00", "yellow"), ("#ffd700", "yellow"),
        ("#008000", "green"), ("#808000", "green"), ("#008080", "teal"), ("#40e0d0", "teal"),
        ("#0000ff", "blue"), ("#2f4f86", "blue"), ("#87ceeb", "blue"), ("#000080", "navy"),
        (NAVY, "navy"), ("#800080", "purple"), ("#b57edc", "purple"), ("#ffc0cb", "pink"),
        ("#ff69b4", "pink"),
    ],
)
def test_colour_family_of_obvious_colours(code, family):
    assert D.colour_family(D.hex_to_lab(code)) == family


def test_colour_family_is_vectorised_and_in_the_vocabulary():
    rng = np.random.default_rng(0)
    labs = D.srgb_to_lab(rng.uniform(0, 1, (500, 3)))
    families = D.colour_family(labs.reshape(20, 25, 3))
    assert families.shape == (20, 25)
    assert set(np.unique(families)) <= set(D.COLOUR_FAMILIES)
    assert len(set(np.unique(families))) >= 12  # random colours visit nearly every family


def test_colour_distance_between_palettes():
    navy, white = D.hex_to_lab(NAVY), D.hex_to_lab("#ffffff")
    plain = [(navy, 1.0)]
    stripe = [{"lab": list(navy), "weight": 0.5}, {"lab": list(white), "weight": 0.5}]  # as stored
    gap = D.delta_e(navy, white)
    assert D.colour_distance(plain, plain) == 0.0
    assert D.colour_distance(navy, stripe) == pytest.approx(0.25 * gap)  # ½ (0 + ½ gap)
    assert D.colour_distance(stripe, navy) == pytest.approx(D.colour_distance(navy, stripe))
    assert D.colour_distance(navy, white) == pytest.approx(gap)
    assert D.colour_similarity(plain, plain) == 1.0 > D.colour_similarity(navy, stripe) > D.colour_similarity(navy, white)


# --------------------------------------------------------------------------- surface


def capture(root: Path, name: str, **options) -> dict:
    """Synthesize and capture a swatch; the maps the catalogue reads from the capture's output."""
    folder = synthesize(root / name, **options)
    out = root / f"{name}-maps"
    run_capture(folder, out)
    record = json.loads((out / "capture.json").read_text())
    scale = record["maps"]["albedo.png"]["scale"]
    return {
        "height": read_tiff(out / "height.tif"),
        "normals": decode_normals(read_image(out / "normal.png")),
        "albedo": srgb_to_linear(read_image(out / "albedo.png") / 255.0) / scale,
        "pixel_size_mm": record["pixel_size_mm"],
    }


def describe(maps: dict) -> np.ndarray:
    return D.surface_descriptor(maps["height"], maps["normals"], pixel_size_mm=maps["pixel_size_mm"])


@pytest.fixture(scope="module")
def swatches(tmp_path_factory) -> dict:
    root = tmp_path_factory.mktemp("swatches")
    lights_a = default_lights(8, slant=45.0)
    lights_b = default_lights(6, slant=35.0, tilt_offset=20.0)
    size = (160, 160)
    return {
        "a": capture(root, "a", kind="jersey", size=size, lights=lights_a, colours=[NAVY], seed=0),
        "b": capture(root, "b", kind="jersey", size=size, lights=lights_b, colours=["#b3262e"], seed=1, noise=0.002),
        "c": capture(root, "c", kind="twill", size=size, lights=lights_a, colours=[NAVY, NAVY], seed=0),
        "d": capture(root, "d", kind="rib", size=size, lights=lights_a, colours=["#3f7f4f"], seed=2),
    }


def test_surface_descriptor_ranks_by_relief_not_colour_or_lighting(swatches):
    vectors = {key: describe(maps) for key, maps in swatches.items()}
    sim = {(i, j): D.surface_similarity(vectors[i], vectors[j]) for i in vectors for j in vectors}
    # Same knit, different colour, lights and seed: nearer than another structure in the same colour
    # and lights (twill) or another knit (rib) -- from either jersey.
    for me, twin in (("a", "b"), ("b", "a")):
        assert sim[me, twin] > sim[me, "c"] + 0.01
        assert sim[me, twin] > sim[me, "d"] + 0.01
        assert sim[me, twin] > 0.99  # measured 0.9999
    assert sim["c", "a"] < sim["a", "b"] and sim["d", "a"] < sim["a", "b"]

    # Colour disagrees, as it should: the navy twill is the navy jersey's nearest colour.
    palettes = {key: D.dominant_colours(maps["albedo"]) for key, maps in swatches.items()}
    distance = {key: D.colour_distance(palettes["a"], palettes[key]) for key in "bcd"}
    assert min(distance, key=distance.get) == "c"
    assert distance["c"] < 2.0 < 20.0 < min(distance["b"], distance["d"])
    assert D.colour_family(palettes["a"][0][0]) == "navy" and D.colour_family(palettes["b"][0][0]) == "red"


def test_surface_descriptor_does_not_depend_on_the_pixel_size(tmp_path):
    # The same 9.6 mm swatch at 0.05 mm/px and at 0.025 mm/px (repeat 32 px and 64 px).
    lights = default_lights(8, slant=45.0)
    coarse = capture(tmp_path, "coarse", kind="jersey", size=(192, 192), lights=lights, pixel_size_mm=0.05)
    fine = capture(
        tmp_path, "fine", kind="jersey", size=(384, 384), lights=lights, pixel_size_mm=0.025, period_px=(64, 64)
    )
    assert D.surface_similarity(describe(coarse), describe(fine)) > 0.95  # measured 0.9999


def test_surface_descriptor_layout_and_invariances():
    surface = make_surface("twill", shape=(256, 256))
    vector = D.surface_descriptor(surface.height[:192, :192], surface.normal[:192, :192], pixel_size_mm=0.05)
    assert vector.shape == (D.SURFACE_DESCRIPTOR_SIZE,) and vector.dtype == np.float32
    assert np.linalg.norm(vector) == pytest.approx(1.0, abs=1e-6) and np.all(vector >= 0)
    slices = sorted(D.SURFACE_DESCRIPTOR_LAYOUT.values(), key=lambda s: s.start)
    assert slices[0].start == 0 and slices[-1].stop == D.SURFACE_DESCRIPTOR_SIZE
    assert all(a.stop == b.start for a, b in zip(slices, slices[1:], strict=False))
    for name, where in D.SURFACE_DESCRIPTOR_LAYOUT.items():  # each group weighs its share
        assert np.sum(vector[where].astype(np.float64) ** 2) == pytest.approx(D.GROUP_SHARES[name], rel=1e-4)

    # Translation: a crop starting elsewhere.
    shifted = D.surface_descriptor(surface.height[37:229, 21:213], surface.normal[37:229, 21:213], pixel_size_mm=0.05)
    assert D.surface_similarity(vector, shifted) > 0.999

    # A mask: garbage outside it changes nothing that matters.
    yy, xx = np.mgrid[:256, :256]
    mask = ((yy - 128) / 110.0) ** 2 + ((xx - 128) / 90.0) ** 2 < 1
    height = surface.height.copy()
    height[~mask] = 50 * np.random.default_rng(0).standard_normal(int((~mask).sum()))
    normals = surface.normal.copy()
    normals[~mask] = np.nan
    masked = D.surface_descriptor(height, normals, pixel_size_mm=0.05, mask=mask)
    assert D.surface_similarity(vector, masked) > 0.995

    # More relief: the same structure, the amplitude and slope groups move.
    steep = make_surface("twill", shape=(192, 192), relief=12.0)
    other = D.surface_descriptor(steep.height, steep.normal, pixel_size_mm=0.05)
    spectrum = D.SURFACE_DESCRIPTOR_LAYOUT["spectrum"]
    amplitude = D.SURFACE_DESCRIPTOR_LAYOUT["amplitude"]
    cosine = lambda u, v: float(np.dot(u, v) / np.linalg.norm(u) / np.linalg.norm(v))  # noqa: E731
    assert cosine(vector[spectrum], other[spectrum]) > 0.99
    assert cosine(vector[amplitude], other[amplitude]) < 0.99


def test_surface_similarity_of_a_stack():
    rng = np.random.default_rng(0)
    stack = np.abs(rng.standard_normal((5, D.SURFACE_DESCRIPTOR_SIZE))).astype(np.float32)
    stack /= np.linalg.norm(stack, axis=1, keepdims=True)
    scores = D.surface_similarity(stack, stack[2])
    assert scores.shape == (5,) and scores[2] == pytest.approx(1.0) and np.all(scores <= 1.0 + 1e-6)
    assert D.surface_similarity(np.zeros((0, D.SURFACE_DESCRIPTOR_SIZE)), stack[0]).shape == (0,)
    with pytest.raises(ValueError, match="same version"):
        D.surface_similarity(stack[:, :10], stack[0])


def test_bad_input_is_explained():
    height = np.zeros((32, 32))
    normals = np.dstack([np.zeros((32, 32)), np.zeros((32, 32)), np.ones((32, 32))])
    with pytest.raises(ValueError, match="pixel_size_mm"):
        D.surface_descriptor(height, normals, pixel_size_mm=None)
    with pytest.raises(ValueError, match=r"\(32, 32, 3\)"):
        D.surface_descriptor(height, normals[..., :2], pixel_size_mm=0.05)
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        D.dominant_colours(np.zeros((10, 10)))
    with pytest.raises(ValueError, match="hex"):
        D.hex_to_lab("navy")
    flat = D.surface_descriptor(height, normals, pixel_size_mm=0.05)  # no relief: defined, not NaN
    assert np.all(np.isfinite(flat)) and np.linalg.norm(flat) == pytest.approx(1.0, abs=1e-6)
