"""The robust solver on external data with ground truth: the specular bunny, with all and with few lights.

Light subsets are picked by farthest-point sampling on the light directions
(angular distance), starting from the light closest to +z (the first on a
tie), so they are spread as evenly as the rig allows.  Figures measured
2026-12 on this data (mean angular error over the mask, see
bench/solvers/results.md): robust 6.0° / 4.8° / 3.5° with 6 / 12 / 50
lights, least squares 11.5° / 12.3° / 14.0°, RPCA 12.6° / 5.4° / 3.8°.
"""

from __future__ import annotations

import numpy as np
import pytest

from selvedge.capture.formats import read_capture_folder
from selvedge.capture.lights import validate_lights
from selvedge.capture.planning import spread_subset
from selvedge.capture.solvers import solve_least_squares, solve_robust
from selvedge.maps.io import read_image


def angular_error_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = np.nan_to_num(np.asarray(a, np.float64))
    cosine = np.sum(a * b, axis=-1) / np.maximum(np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-12)
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


@pytest.fixture(scope="module")
def bunny(shared_data):
    """(observations (K, N, 3) linear in [0, 1], lights (K, 3), true normals (N, 3)) over the mask."""
    folder = shared_data / "bunny-specular"
    spec = read_capture_folder(folder)
    lights = validate_lights(spec.directions)
    mask = read_image(folder / "mask.png") > 0
    if mask.ndim == 3:
        mask = mask.any(axis=2)
    stack = np.stack([read_image(path) for path in spec.images])
    observations = stack[:, mask].astype(np.float32) / 255.0
    return observations, lights, np.load(folder / "normals.npy")[mask]


def errors(bunny, count: int) -> tuple[float, float, np.ndarray]:
    observations, lights, truth = bunny
    pick = spread_subset(lights, count)
    images, subset = observations[pick], lights[pick]
    valid = (images < 0.995).all(axis=2)  # what the pipeline passes: no clipped channel
    plain = solve_least_squares(images, subset)
    robust = solve_robust(images, subset, valid=valid)
    return (
        float(angular_error_deg(plain.normals, truth).mean()),
        float(angular_error_deg(robust.normals, truth).mean()),
        robust.fallback,
    )


def test_light_subsets_are_deterministic_and_spread(bunny):
    _, lights, _ = bunny
    assert sorted(spread_subset(lights, 6).tolist()) == [11, 29, 33, 39, 43, 48]
    pick = spread_subset(lights, 12)
    assert len(set(pick.tolist())) == 12
    angles = np.degrees(np.arccos(np.clip(lights[pick] @ lights[pick].T, -1, 1)))
    assert (angles + 180 * np.eye(12)).min() > 20  # no two lights of the 12 within 20°


def test_bunny_twelve_lights_under_five_degrees(bunny):
    plain, robust, fallback = errors(bunny, 12)
    assert robust < 5.0  # 4.8° measured; RPCA gives 5.4°, the old robust solver 5.2°
    assert plain > 11.0  # least squares is far off: the test set is not an easy one
    assert 0.1 < fallback.mean() < 0.9  # both fits are kept somewhere


def test_bunny_six_lights_beats_least_squares_and_rpca(bunny):
    plain, robust, _ = errors(bunny, 6)
    assert robust < plain - 3.0  # 6.0° against 11.5°
    assert robust < 7.0  # measured 6.0°; RPCA gives 12.6°


def test_bunny_all_fifty_lights_under_four_degrees(bunny):
    _, robust, fallback = errors(bunny, 50)
    assert robust < 4.0  # 3.5° measured
    assert fallback.mean() < 0.05  # with 50 lights the highlights are always worth discounting
