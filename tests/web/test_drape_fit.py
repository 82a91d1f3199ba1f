"""The viewer's drape: web/tools/drape_fit.py reproduces the committed control points and fits its cloth.

The script simulates a gathered curtain (position-based dynamics, seeded) and fits it by least squares with
a uniform bicubic B-spline surface (6 × 16 Bézier patches); web/src/viewer/models/drapeNet.generated.ts holds
the result. Rerunning it must give the same control points (to the 0.01 mm they are written with), and the
surface must lie close to the simulated cloth: RMS under 1 mm and no particle further than 4 mm away.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "web" / "tools" / "drape_fit.py"
#: Fit tolerances, mm: the drape is a ~320 × 470 mm curtain with folds 30–60 mm apart.
RMS_MM, MAX_MM = 1.0, 4.0


@pytest.fixture(scope="module")
def drape_fit():
    spec = importlib.util.spec_from_file_location("drape_fit", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["drape_fit"] = module  # dataclasses look their module up
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.modules.pop("drape_fit", None)


@pytest.fixture(scope="module")
def rerun(drape_fit):
    return drape_fit.drape(drape_fit.SEED)


def test_rerun_reproduces_the_committed_control_points(drape_fit, rerun):
    numbers, committed = drape_fit.read_module()
    assert numbers["seed"] == drape_fit.SEED
    assert (numbers["rows"], numbers["cols"]) == (rerun.rows, rerun.cols)
    assert committed.shape == rerun.control.shape == (rerun.rows + 3, rerun.cols + 3, 3)
    # Written with two decimals: the same run gives the same numbers (a last-digit rounding tie at most).
    assert np.abs(committed - rerun.control).max() <= 0.0101
    assert numbers["fitRmsMm"] == pytest.approx(rerun.rms_mm, abs=1e-3)
    assert numbers["fitMaxMm"] == pytest.approx(rerun.max_mm, abs=1e-3)
    # And the module is exactly what the script writes.
    assert drape_fit.OUTPUT.read_text(encoding="utf-8") == drape_fit.module_text(rerun, drape_fit.SEED)


def test_the_fit_is_close_to_the_simulated_cloth(drape_fit, rerun):
    rms, worst = drape_fit.fit_error(rerun.control, rerun.particles)
    assert rms < RMS_MM, f"RMS {rms:.2f} mm"
    assert worst < MAX_MM, f"max {worst:.2f} mm"
    # The Bézier net is the B-spline's: C¹ across every patch edge (collinear, equal handles), both ways.
    net = rerun.net
    assert net.shape == (3 * rerun.rows + 1, 3 * rerun.cols + 1, 3)
    for k in range(3, net.shape[1] - 1, 3):
        assert np.allclose(net[:, k] - net[:, k - 1], net[:, k + 1] - net[:, k], atol=1e-9)
    for k in range(3, net.shape[0] - 1, 3):
        assert np.allclose(net[k] - net[k - 1], net[k + 1] - net[k], atol=1e-9)


def test_the_simulation_settled_into_a_hanging_cloth(drape_fit, rerun):
    """The cloth kept its size (stretch under 5 %), hangs from the top, and buckled into folds."""
    p = rerun.particles
    dx = drape_fit.WIDTH_MM / (drape_fit.NX - 1)
    dy = drape_fit.HEIGHT_MM / (drape_fit.NY - 1)
    across = np.linalg.norm(np.diff(p, axis=1), axis=-1) / dx
    down = np.linalg.norm(np.diff(p, axis=0), axis=-1) / dy
    assert 0.95 < across.mean() < 1.05 and 0.95 < down.mean() < 1.05
    assert p[-1, :, 1].min() > p[0, :, 1].max()  # the top row is above the hem
    width = np.ptp(p[..., 0])
    assert width < 0.9 * drape_fit.WIDTH_MM  # gathered
    assert np.ptp(p[..., 2]) > 30  # folds front to back
    # Centred on the origin, as the viewer frames it.
    box = np.stack([p.reshape(-1, 3).min(axis=0), p.reshape(-1, 3).max(axis=0)])
    assert np.abs(box.mean(axis=0)).max() < 1e-9

