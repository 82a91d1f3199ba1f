"""Tests of normal integration (selvedge.capture.integration)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selvedge.capture.integration import (
    METHODS,
    frankot_chellappa,
    gradients_from_normals,
    integrate_gradients,
    masked_least_squares,
    poisson_dct,
)

H, W = 128, 160  # non-square on purpose


def shared_data() -> Path:
    """``<repo>/../shared/data``, the external test data (never copied into the repo)."""
    return Path(__file__).resolve().parents[2].parent / "shared" / "data"


@pytest.fixture(scope="module")
def vase():
    """Vase data converted to our frame: p = ∂z/∂x (right), q = ∂z/∂y (up)."""
    path = shared_data() / "vase" / "vase.mat"
    if not path.is_file():
        pytest.skip(f"external test data not found at {path}")
    from scipy.io import loadmat

    d = loadmat(path)
    # vase p = dz/drow (down), vase q = dz/dcol (right)
    return {"p": d["q"], "q": -d["p"], "u": d["u"], "mask": d["mask"] > 0}


def grid(h=H, w=W):
    """Pixel-centre coordinates in our frame: x = col, y = -row."""
    r, c = np.mgrid[:h, :w].astype(np.float64)
    return c, -r


def rmse_offset(z, ref, mask=None):
    """RMSE after removing the best constant offset."""
    e = (z - ref) if mask is None else (z - ref)[mask]
    e = e - e.mean()
    return float(np.sqrt(np.mean(e**2)))


def gaussians(h=H, w=W):
    """Sum of Gaussian bumps (non-periodic, flat at the borders) and its analytic gradients."""
    x, y = grid(h, w)
    z = np.zeros_like(x)
    p = np.zeros_like(x)
    q = np.zeros_like(x)
    for amp, cx, cy, s in [(12.0, 50, -40, 14.0), (-8.0, 110, -80, 18.0), (6.0, 80, -60, 9.0)]:
        g = amp * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * s * s))
        z += g
        p += -g * (x - cx) / (s * s)
        q += -g * (y - cy) / (s * s)
    return z, p, q


def disc_mask(h=H, w=W, cx=80, cy=64, r=55):
    rr, cc = np.mgrid[:h, :w]
    return (cc - cx) ** 2 + (rr - cy) ** 2 < r * r


# --------------------------------------------------------------------------
# real data: the vase of Quéau et al.
# --------------------------------------------------------------------------


def test_vase_masked_least_squares_matches_ground_truth(vase):
    m = vase["mask"]
    z = integrate_gradients(vase["p"], vase["q"], method="masked", mask=m)
    err = rmse_offset(z, vase["u"], m)
    assert err < 0.2, f"masked RMSE {err:.3f} px (README: ~0.1)"
    assert z.dtype == np.float32
    assert np.all(np.isnan(z[~m])) and np.all(np.isfinite(z[m]))


@pytest.mark.parametrize("method", ["fc", "dct"])
def test_vase_whole_rectangle_methods_are_much_worse(vase, method):
    m = vase["mask"]
    z = integrate_gradients(vase["p"], vase["q"], method=method, mask=m)
    err = rmse_offset(z, vase["u"], m)
    assert 1.0 < err < 4.0, f"{method} RMSE {err:.3f} px (README: ~2.1)"


def test_vase_cg_and_direct_solvers_agree(vase):
    m = vase["mask"]
    direct = masked_least_squares(vase["p"], vase["q"], m, solver="direct")
    cg = masked_least_squares(vase["p"], vase["q"], m, solver="cg")
    e = (cg - direct)[m]
    assert np.abs(e - np.median(e)).max() < 1e-3


# --------------------------------------------------------------------------
# synthetic surfaces with analytic gradients
# --------------------------------------------------------------------------


def test_fc_recovers_periodic_surface_exactly():
    x, y = grid()
    kx, ky = 2 * np.pi / W, 2 * np.pi / H
    z = 5 * np.sin(3 * kx * x) * np.cos(2 * ky * y) + 2 * np.cos(kx * x + 5 * ky * y)
    p = 15 * kx * np.cos(3 * kx * x) * np.cos(2 * ky * y) - 2 * kx * np.sin(kx * x + 5 * ky * y)
    q = -10 * ky * np.sin(3 * kx * x) * np.sin(2 * ky * y) - 10 * ky * np.sin(kx * x + 5 * ky * y)
    zr = frankot_chellappa(p, q)
    assert zr.shape == (H, W) and zr.dtype == np.float64
    assert np.abs(zr - (z - z.mean())).max() < 1e-8


@pytest.mark.parametrize("method", ["fc", "dct"])
def test_rectangle_methods_recover_smooth_surface(method):
    z, p, q = gaussians()
    zr = integrate_gradients(p, q, method=method)
    assert np.corrcoef(zr.ravel(), z.ravel())[0, 1] > 0.999
    assert rmse_offset(zr, z) < 0.01 * np.ptp(z)


def quadratic(h=H, w=W):
    x, y = grid(h, w)
    a, b, c, d, e = 0.002, -0.0015, 0.003, 0.2, -0.35
    z = a * x * x + b * x * y + c * y * y + d * x + e * y
    return z, 2 * a * x + b * y + d, b * x + 2 * c * y + e


def test_dct_exact_on_quadratic():
    # Edge-averaged gradients equal the edge differences of a quadratic, so
    # the DCT least-squares solution is exact up to rounding.
    z, p, q = quadratic()
    zr = poisson_dct(p, q)
    assert np.abs(zr - (z - z.mean())).max() < 1e-6


@pytest.mark.parametrize("solver", ["direct", "cg"])
def test_sparse_system_on_full_mask_is_dct(solver):
    # The public functions send a full mask to poisson_dct; check that the
    # sparse system really is the same problem by forcing it.
    from selvedge.capture.integration import _masked

    z, p, q = gaussians(40, 52)
    sparse = _masked(p, q, np.ones(z.shape, bool), solver=solver, rtol=1e-12)
    dct = poisson_dct(p, q)
    e = sparse - dct
    assert np.abs(e - e.mean()).max() < 1e-8


@pytest.mark.parametrize("solver", ["direct", "cg"])
def test_masked_exact_on_quadratic_in_disc(solver):
    z, p, q = quadratic()
    m = disc_mask()
    p[~m] = np.nan  # ignored outside the mask
    zr = masked_least_squares(p, q, m, solver=solver)
    e = (zr - z)[m]
    assert np.abs(e - e.mean()).max() < 1e-4
    assert np.all(np.isnan(zr[~m]))


def test_masked_disc_smooth_surface():
    z, p, q = gaussians()
    m = disc_mask()
    zr = integrate_gradients(p, q, method="masked", mask=m)
    assert np.corrcoef(zr[m], z[m])[0, 1] > 0.999
    assert rmse_offset(zr, z, m) < 0.01 * np.ptp(z[m])
    assert abs(float(np.median(zr[m]))) < 1e-5
    # the whole-rectangle methods lose the silhouette's free boundary
    zd = integrate_gradients(p, q, method="dct", mask=m)
    assert rmse_offset(zd, z, m) > 2 * rmse_offset(zr, z, m)


@pytest.mark.parametrize("solver", ["direct", "cg"])
def test_masked_two_components(solver):
    z, p, q = gaussians()
    m = disc_mask(cx=40, cy=64, r=35) | disc_mask(cx=120, cy=64, r=35)
    from scipy.ndimage import label

    lab, k = label(m)
    assert k == 2
    zr = masked_least_squares(p, q, m, solver=solver)
    for i in (1, 2):
        part = lab == i
        assert abs(float(np.median(zr[part]))) < 1e-6  # own constant, median 0
        assert rmse_offset(zr, z, part) < 0.01 * np.ptp(z[part])
        assert np.corrcoef(zr[part], z[part])[0, 1] > 0.999


# --------------------------------------------------------------------------
# frame / sign convention
# --------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_ramp_sign_convention(method):
    a, b = 0.3, 0.7  # z = a·x + b·y, x = col, y = -row
    x, y = grid()
    z = a * x + b * y
    zr = integrate_gradients(np.full((H, W), a), np.full((H, W), b), method=method)
    assert zr[:, -1].mean() > zr[:, 0].mean()  # higher to the right
    assert zr[0].mean() > zr[-1].mean()  # higher toward the top (row 0)
    assert np.abs(zr - (z - np.median(z))).max() < 1e-3


def test_ramp_sign_convention_masked_domain():
    a, b = -0.4, 0.25
    x, y = grid()
    m = disc_mask()
    zr = integrate_gradients(np.full((H, W), a), np.full((H, W), b), method="masked", mask=m)
    e = (zr - (a * x + b * y))[m]
    assert np.abs(e - e.mean()).max() < 1e-4


def test_forward_differences_of_a_surface_are_consistent():
    # p ≈ z[r, c+1] - z[r, c] and q ≈ z[r-1, c] - z[r, c] (y up)
    z, _, _ = gaussians()
    p = np.zeros_like(z)
    q = np.zeros_like(z)
    p[:, :-1] = z[:, 1:] - z[:, :-1]
    q[1:] = z[:-1] - z[1:]
    zr = integrate_gradients(p, q, method="dct")
    assert np.corrcoef(zr.ravel(), z.ravel())[0, 1] > 0.999


# --------------------------------------------------------------------------
# normals -> gradients
# --------------------------------------------------------------------------


def test_gradients_from_normals_roundtrip():
    z, p, q = gaussians()
    n = np.stack([-p, -q, np.ones_like(p)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    pr, qr = gradients_from_normals(n)
    assert pr.dtype == np.float32 and pr.shape == (H, W)
    assert np.allclose(pr, p, atol=1e-5) and np.allclose(qr, q, atol=1e-5)
    zr = integrate_gradients(pr, qr, method="dct")
    assert np.corrcoef(zr.ravel(), z.ravel())[0, 1] > 0.999


def test_gradients_from_normals_clips_and_cleans():
    n = np.zeros((2, 4, 3))
    n[0, 0] = [-0.6, 0.0, 0.8]  # ordinary: p = 0.75
    n[0, 1] = [-1.0, 0.0, 1e-6]  # near-horizontal: clipped to max_slope
    n[0, 2] = [0.0, 1.0, -0.2]  # beyond the horizon: direction kept, magnitude max_slope
    n[0, 3] = [np.nan, 0.0, 1.0]  # invalid
    n[1, 0] = [0.0, 0.0, 0.0]  # zero vector
    n[1, 1] = [0.0, 0.0, -1.0]  # pointing straight away
    n[1, 2] = [0.3, -0.4, 0.866]
    n[1, 3] = [0.3, -0.4, 0.866]
    mask = np.ones((2, 4), bool)
    mask[1, 3] = False
    p, q = gradients_from_normals(n, mask=mask, max_slope=5.0)
    assert p[0, 0] == pytest.approx(0.75) and q[0, 0] == 0
    assert np.hypot(p[0, 1], q[0, 1]) == pytest.approx(5.0) and p[0, 1] > 0
    assert np.hypot(p[0, 2], q[0, 2]) == pytest.approx(5.0) and q[0, 2] < 0
    for rc in [(0, 3), (1, 0), (1, 1), (1, 3)]:
        assert p[rc] == 0 and q[rc] == 0
    assert p[1, 2] == pytest.approx(-0.3 / 0.866) and q[1, 2] == pytest.approx(0.4 / 0.866)


# --------------------------------------------------------------------------
# output contract and validation
# --------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_output_contract(method):
    _, p, q = gaussians()
    m = disc_mask()
    z = integrate_gradients(p, q, method=method, mask=m.astype(np.uint8))
    assert z.dtype == np.float32 and z.shape == (H, W)
    assert np.all(np.isnan(z[~m])) and np.all(np.isfinite(z[m]))
    assert abs(float(np.median(z[m]))) < 1e-5


def test_nan_outside_mask_is_allowed():
    _, p, q = gaussians()
    m = disc_mask()
    p[~m] = np.nan
    q[~m] = np.inf
    for method in METHODS:
        z = integrate_gradients(p, q, method=method, mask=m)
        assert np.all(np.isfinite(z[m]))


def test_shape_mismatch():
    with pytest.raises(ValueError, match=r"p has shape \(4, 5\) but q has shape \(4, 6\)"):
        integrate_gradients(np.zeros((4, 5)), np.zeros((4, 6)))
    with pytest.raises(ValueError, match=r"mask has shape \(3, 5\).*same \(H, W\) shape"):
        integrate_gradients(np.zeros((4, 5)), np.zeros((4, 5)), mask=np.ones((3, 5), bool))
    with pytest.raises(ValueError, match=r"2-D \(H, W\).*\(4, 5, 3\)"):
        integrate_gradients(np.zeros((4, 5, 3)), np.zeros((4, 5, 3)))
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        gradients_from_normals(np.zeros((4, 5)))


def test_empty_mask():
    with pytest.raises(ValueError, match="empty.*at least one"):
        integrate_gradients(np.zeros((4, 5)), np.zeros((4, 5)), method="masked", mask=np.zeros((4, 5)))


def test_nan_inside_domain():
    p = np.zeros((6, 7))
    p[2, 3] = np.nan
    with pytest.raises(ValueError, match=r"p has 1 NaN.*row 2, column 3.*replace them"):
        integrate_gradients(p, np.zeros((6, 7)))
    m = np.ones((6, 7), bool)
    q = np.zeros((6, 7))
    q[4, 1] = np.inf
    with pytest.raises(ValueError, match=r"q has 1 NaN or infinite.*inside the mask.*row 4, column 1"):
        integrate_gradients(np.zeros((6, 7)), q, method="masked", mask=m)


def test_unknown_method():
    with pytest.raises(ValueError, match="fc, dct, masked"):
        integrate_gradients(np.zeros((4, 5)), np.zeros((4, 5)), method="poisson")
