"""Normal integration: height maps from surface gradients.

Frame: x to the image's right (column index increases), y to the image's top
(row index decreases), z toward the camera.  Gradients are ``p = ∂z/∂x`` and
``q = ∂z/∂y`` in pixel units (height in pixels per pixel), so for an array
``z[row, col]``::

    p ≈ z[r, c + 1] - z[r, c]        q ≈ z[r - 1, c] - z[r, c]

All three integrators solve the same discrete least-squares problem, one
equation per pair of 4-adjacent pixels with the gradients averaged onto the
edge between them::

    z[r, c + 1] - z[r, c] = (p[r, c] + p[r, c + 1]) / 2
    z[r - 1, c] - z[r, c] = (q[r, c] + q[r - 1, c]) / 2

and differ only in the domain and its boundary: a periodic rectangle
(:func:`frankot_chellappa`), the rectangle with a free (natural, Neumann)
boundary (:func:`poisson_dct`), or an arbitrary mask with a free boundary
(:func:`masked_least_squares`).  The edge averaging is what makes planar and
quadratic surfaces exact, and it is worth about an order of magnitude in
depth error on real data against plain forward differences.

References
----------
.. [1] R. T. Frankot and R. Chellappa, "A method for enforcing integrability
   in shape from shading algorithms", IEEE TPAMI 10(4):439-451, 1988.
.. [2] T. Simchony, R. Chellappa and M. Shao, "Direct analytical methods for
   solving Poisson equations in computer vision problems", IEEE TPAMI
   12(5):435-446, 1990.
.. [3] Y. Quéau, J.-D. Durou and J.-F. Aujol, "Normal integration: a survey",
   J. Math. Imaging Vis. 60(4):576-593, 2018.
.. [4] Y. Quéau, J.-D. Durou and J.-F. Aujol, "Variational methods for normal
   integration", J. Math. Imaging Vis. 60(4):609-632, 2018.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.fft as sfft
import scipy.ndimage as ndi
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = [
    "METHODS",
    "integrate_gradients",
    "frankot_chellappa",
    "poisson_dct",
    "masked_least_squares",
    "gradients_from_normals",
]

#: Integration methods accepted by :func:`integrate_gradients`.
METHODS = ("fc", "dct", "masked")

#: Masked problems with at most this many unknowns are solved by sparse LU;
#: larger ones by conjugate gradients.  SuperLU's fill on a 2-D grid makes
#: the direct solve cost ~3 s at 512² and ~13 s at 1024², while the
#: preconditioned CG below takes ~0.3 s and ~1 s.
DIRECT_MAX_UNKNOWNS = 150_000
#: Relative residual at which conjugate gradients stop.
CG_RTOL = 1e-7
#: Iteration cap of conjugate gradients (typical runs need 10-80).
CG_MAXITER = 1000
#: Default gradient-magnitude cap of :func:`gradients_from_normals` (≈ 84.3°).
DEFAULT_MAX_SLOPE = 10.0


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------


def _as_mask(mask, shape: tuple[int, ...]) -> np.ndarray | None:
    """Boolean (H, W) mask, or None for the whole image."""
    if mask is None:
        return None
    m = np.asarray(mask)
    if m.shape != shape:
        raise ValueError(
            f"mask has shape {m.shape} but the gradients have shape {shape}; "
            "give a mask of the same (H, W) shape"
        )
    if m.dtype != bool:
        if not (np.issubdtype(m.dtype, np.integer) or np.issubdtype(m.dtype, np.floating)):
            raise ValueError(
                f"mask must be boolean-like (bool, integer or float, non-zero = inside), got dtype {m.dtype}"
            )
        if np.issubdtype(m.dtype, np.floating) and not np.all(np.isfinite(m)):
            raise ValueError("mask contains NaN or infinite values; use 0 (outside) and 1 (inside)")
        m = m != 0
    if not m.any():
        raise ValueError(
            f"mask of shape {shape} is empty (no pixel inside); give a mask with at least one "
            "non-zero pixel, or mask=None to integrate over the whole image"
        )
    return m


def _validate(p, q, mask=None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Check p, q (and mask); return them as arrays, mask as bool or None."""
    p = np.asarray(p)
    q = np.asarray(q)
    for name, a in (("p", p), ("q", q)):
        if a.ndim != 2:
            raise ValueError(f"{name} must be a 2-D (H, W) gradient image, got shape {a.shape}")
        if a.size == 0:
            raise ValueError(f"{name} is empty (shape {a.shape}); give at least one pixel")
        if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise ValueError(f"{name} must be real-valued (float or integer), got dtype {a.dtype}")
    if p.shape != q.shape:
        raise ValueError(
            f"p has shape {p.shape} but q has shape {q.shape}; both gradients must be (H, W) "
            "images of the same size"
        )
    m = _as_mask(mask, p.shape)
    for name, a in (("p", p), ("q", q)):
        if not np.issubdtype(a.dtype, np.floating):
            continue
        bad = ~np.isfinite(a)
        if m is not None:
            bad &= m
        nbad = int(np.count_nonzero(bad))
        if nbad:
            r, c = np.unravel_index(int(np.argmax(bad)), bad.shape)
            where = "inside the mask" if m is not None else "in the image"
            raise ValueError(
                f"{name} has {nbad} NaN or infinite value(s) {where} (first at row {r}, column {c}); "
                "replace them (e.g. by 0 or by inpainting) or exclude those pixels with the mask"
            )
    if m is not None and m.all():
        m = None
    return p, q, m


# --------------------------------------------------------------------------
# shared discretisation
# --------------------------------------------------------------------------


def _divergence(p: np.ndarray, q: np.ndarray, wh=None, wv=None) -> np.ndarray:
    """Right-hand side ``Dᵀg`` of the normal equations, float64 (H, W).

    ``g`` holds the edge-averaged gradients; ``D`` the forward differences
    along columns and rows (row index increasing, i.e. toward -y).  ``wh``
    (H, W-1) and ``wv`` (H-1, W) are boolean edge masks (None = all edges).
    ``p`` and ``q`` must be finite wherever an edge uses them.
    """
    H, W = p.shape
    b = np.zeros((H, W), dtype=np.float64)
    if W > 1:
        g = np.add(p[:, :-1], p[:, 1:], dtype=np.float64)
        g *= 0.5
        if wh is not None:
            g *= wh
        b[:, 1:] += g
        b[:, :-1] -= g
        del g
    if H > 1:
        # z[r-1] - z[r] = g  <=>  forward row difference z[r] - z[r-1] = -g
        g = np.add(q[:-1], q[1:], dtype=np.float64)
        g *= 0.5
        if wv is not None:
            g *= wv
        b[:-1] += g
        b[1:] -= g
        del g
    return b


def _neumann_eigenvalues(H: int, W: int) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (H,), (W,) of the 1-D Neumann Laplacians DᵀD (DCT-II basis)."""
    ly = 4.0 * np.sin(np.pi * np.arange(H) / (2.0 * H)) ** 2
    lx = 4.0 * np.sin(np.pi * np.arange(W) / (2.0 * W)) ** 2
    return ly, lx


def _inverse_symbol(H: int, W: int) -> np.ndarray:
    """1 / (λy + λx) on the (H, W) DCT grid, with 0 at the constant mode."""
    ly, lx = _neumann_eigenvalues(H, W)
    den = ly[:, None] + lx[None, :]
    den[0, 0] = 1.0
    inv = np.reciprocal(den, out=den)
    inv[0, 0] = 0.0
    return inv


def _dct_solve(b: np.ndarray, inv: np.ndarray | None = None) -> np.ndarray:
    """Solve the rectangle's Neumann Poisson system DᵀD z = b (zero-mean z).

    Overwrites ``b``.  Row blocks keep the temporary of the division small on
    very large images.
    """
    H, W = b.shape
    bh = sfft.dctn(b, type=2, norm="ortho", workers=-1, overwrite_x=True)
    if inv is not None:
        bh *= inv
    else:
        ly, lx = _neumann_eigenvalues(H, W)
        step = max(1, (1 << 22) // W)
        for r0 in range(0, H, step):
            den = ly[r0 : r0 + step, None] + lx[None, :]
            if r0 == 0:
                den[0, 0] = 1.0
            bh[r0 : r0 + step] /= den
        bh[0, 0] = 0.0
    return sfft.idctn(bh, type=2, norm="ortho", workers=-1, overwrite_x=True)


# --------------------------------------------------------------------------
# integrators
# --------------------------------------------------------------------------


def _fc(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    H, W = p.shape
    P = sfft.rfft2(np.asarray(p, dtype=np.float64), workers=-1)
    Q = sfft.rfft2(np.asarray(q, dtype=np.float64), workers=-1)
    mean_p = P[0, 0].real / (H * W)
    mean_q = Q[0, 0].real / (H * W)
    wx = 2.0 * np.pi * sfft.rfftfreq(W)  # along columns (+x)
    wy = 2.0 * np.pi * sfft.fftfreq(H)  # along rows (-y)
    # An odd derivative has no meaning at the Nyquist frequency: drop it there.
    wx_num = wx.copy()
    wy_num = wy.copy()
    if W % 2 == 0:
        wx_num[-1] = 0.0
    if H % 2 == 0:
        wy_num[H // 2] = 0.0
    # In array axes: dz/dcol = p, dz/drow = -q; Z = -i (wx·Gcol + wy·Grow) / |w|²
    P *= wx_num[None, :]
    Q *= wy_num[:, None]
    P -= Q
    del Q
    P *= -1j
    step = max(1, (1 << 22) // P.shape[1])
    for r0 in range(0, H, step):
        den = wy[r0 : r0 + step, None] ** 2 + wx[None, :] ** 2
        if r0 == 0:
            den[0, 0] = 1.0
        P[r0 : r0 + step] /= den
    P[0, 0] = 0.0
    z = sfft.irfft2(P, s=(H, W), workers=-1)
    del P
    # The mean gradient is the plane a Fourier series cannot hold: add it back.
    z += mean_p * (np.arange(W) - (W - 1) / 2.0)[None, :]
    z += mean_q * ((H - 1) / 2.0 - np.arange(H))[:, None]
    return z


def _dct(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    return _dct_solve(_divergence(p, q))


def frankot_chellappa(p, q) -> np.ndarray:
    """Integrate gradients by Fourier projection onto integrable surfaces.

    The gradient field is projected onto the gradients of periodic surfaces
    (plus a plane, which carries the mean gradient), following Frankot &
    Chellappa [1]_: with ``ω`` the angular frequencies,
    ``Ẑ = -i (ωx P̂ + ωy Q̂) / (ωx² + ωy²)``.  The domain is treated as
    periodic, so a surface whose opposite borders do not match is distorted
    near them; use :func:`poisson_dct` for a free boundary.

    Parameters
    ----------
    p, q : array_like, shape (H, W)
        ``∂z/∂x`` (x to the right) and ``∂z/∂y`` (y to the top), pixel units.
        Must be finite.

    Returns
    -------
    z : ndarray, shape (H, W), float64
        Height in pixel units, mean 0.

    References
    ----------
    .. [1] R. T. Frankot and R. Chellappa, "A method for enforcing
       integrability in shape from shading algorithms", IEEE TPAMI
       10(4):439-451, 1988.
    """
    p, q, _ = _validate(p, q)
    return _fc(p, q)


def poisson_dct(p, q) -> np.ndarray:
    """Least-squares integration over the rectangle with a free boundary.

    Minimises the squared residuals of the edge equations (see the module
    docstring) over the whole (H, W) grid.  The normal equations are the
    5-point Poisson equation with natural (Neumann) boundary conditions,
    ``DᵀD z = Dᵀg``, which the 2-D DCT-II diagonalises exactly with
    eigenvalues ``4 sin²(πk/2H) + 4 sin²(πl/2W)`` [2]_ [3]_.  Because the
    right-hand side uses the same edge-averaged discretisation as the
    operator, any surface whose edge differences equal the averaged
    gradients — in particular every plane and quadratic — is recovered
    exactly (to rounding).

    Parameters
    ----------
    p, q : array_like, shape (H, W)
        ``∂z/∂x`` (x to the right) and ``∂z/∂y`` (y to the top), pixel units.
        Must be finite.

    Returns
    -------
    z : ndarray, shape (H, W), float64
        Height in pixel units, mean 0.

    References
    ----------
    .. [2] T. Simchony, R. Chellappa and M. Shao, "Direct analytical methods
       for solving Poisson equations in computer vision problems", IEEE
       TPAMI 12(5):435-446, 1990.
    .. [3] Y. Quéau, J.-D. Durou and J.-F. Aujol, "Normal integration: a
       survey", J. Math. Imaging Vis. 60(4):576-593, 2018.
    """
    p, q, _ = _validate(p, q)
    return _dct(p, q)


def _component_medians_to_zero(z: np.ndarray, mask: np.ndarray, labels: np.ndarray, k: int) -> None:
    """Shift each connected component of ``z[mask]`` to median 0, in place."""
    vals = z[mask]
    if k <= 1:
        vals -= np.median(vals)
    else:
        lab = labels[mask]
        order = np.lexsort((vals, lab))
        counts = np.bincount(lab, minlength=k + 1)[1:]
        starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
        srt = vals[order]
        med = 0.5 * (srt[starts + (counts - 1) // 2] + srt[starts + counts // 2])
        vals -= med[lab - 1]
    z[mask] = vals


def _solve_direct(b, mask, wh, wv, labels, k) -> np.ndarray:
    H, W = mask.shape
    n = int(np.count_nonzero(mask))
    idx = np.full((H, W), -1, dtype=np.int64)
    idx[mask] = np.arange(n)
    i0 = np.concatenate([idx[:, :-1][wh], idx[:-1][wv]])
    i1 = np.concatenate([idx[:, 1:][wh], idx[1:][wv]])
    deg = (np.bincount(i0, minlength=n) + np.bincount(i1, minlength=n)).astype(np.float64)
    # Pin one pixel per component: adding 1 to its diagonal makes the system
    # non-singular and, since the right-hand side sums to 0 over each
    # component, forces that pixel to 0 while leaving the LS solution exact.
    _, first = np.unique(labels[mask], return_index=True)
    deg[first] += 1.0
    ar = np.arange(n)
    A = sp.csc_array(
        (
            np.concatenate([np.full(2 * i0.size, -1.0), deg]),
            (np.concatenate([i0, i1, ar]), np.concatenate([i1, i0, ar])),
        ),
        shape=(n, n),
    )
    lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    z = np.zeros((H, W), dtype=np.float64)
    z[mask] = lu.solve(b[mask])
    return z


def _solve_cg(b, x0, mask, wh, wv, rtol, maxiter) -> tuple[np.ndarray, int]:
    """PCG on the masked normal equations, with vectors on the full grid.

    Vectors are (H·W,) and zero outside the mask.  The preconditioner is the
    rectangle's Neumann Poisson solve (two DCTs) restricted to the mask, a
    domain-embedding preconditioner: it is exact for a full mask and needs
    10-80 iterations on silhouettes, holes and lace-like masks.
    """
    H, W = mask.shape
    inv = _inverse_symbol(H, W)
    maskf = mask.astype(np.float64)

    # Flat edge weights: a horizontal edge joins k and k+1, a vertical one
    # k and k+W; contiguous 1-D slices are much faster than 2-D ones.
    whf = np.zeros((H, W), dtype=np.float64)
    whf[:, :-1] = wh
    whf = whf.ravel()[:-1]
    wvf = wv.astype(np.float64).ravel()

    def matvec(x):
        x = np.ravel(x)
        y = np.zeros_like(x)
        e = x[1:] - x[:-1]
        e *= whf
        y[1:] += e
        y[:-1] -= e
        e = x[W:] - x[:-W]
        e *= wvf
        y[W:] += e
        y[:-W] -= e
        return y

    def precondition(r):
        g = r.reshape(H, W) * maskf
        g = _dct_solve(g, inv)
        g *= maskf
        return g.ravel()

    N = H * W
    A = spla.LinearOperator((N, N), matvec=matvec, dtype=np.float64)
    M = spla.LinearOperator((N, N), matvec=precondition, dtype=np.float64)
    count = [0]

    def callback(_):
        count[0] += 1

    x, info = spla.cg(
        A, b.ravel(), x0=x0.ravel(), rtol=rtol, atol=0.0, maxiter=maxiter, M=M, callback=callback
    )
    if info > 0:
        warnings.warn(
            f"masked integration: conjugate gradients did not reach rtol={rtol:g} in {maxiter} "
            "iterations; the height map may be inaccurate (a mask of many thin pieces converges "
            "slowly: clean the mask, or pass a larger maxiter)",
            RuntimeWarning,
            stacklevel=3,
        )
    return x.reshape(H, W), count[0]


def _masked(p, q, mask, *, solver="auto", rtol=CG_RTOL, maxiter=CG_MAXITER, _info=None) -> np.ndarray:
    if mask is None:
        # The full-rectangle problem is exactly the one poisson_dct solves.
        if _info is not None:
            _info["solver"] = "dct"
        return _dct(p, q)
    H, W = mask.shape
    wh = mask[:, :-1] & mask[:, 1:]
    wv = mask[:-1] & mask[1:]
    p0 = np.where(mask, p, 0.0)
    q0 = np.where(mask, q, 0.0)
    b = _divergence(p0, q0, wh, wv)
    labels, k = ndi.label(mask)
    n = int(np.count_nonzero(mask))
    if solver == "auto":
        solver = "direct" if n <= DIRECT_MAX_UNKNOWNS else "cg"
    if solver == "direct":
        del p0, q0
        z = _solve_direct(b, mask, wh, wv, labels, k)
        iters = 0
    elif solver == "cg":
        x0 = _dct(p0, q0)
        del p0, q0
        x0 *= mask
        z, iters = _solve_cg(b, x0, mask, wh, wv, rtol, maxiter)
    else:
        raise ValueError(f"solver must be 'auto', 'direct' or 'cg', got {solver!r}")
    if _info is not None:
        _info.update(solver=solver, iterations=iters, components=k, unknowns=n)
    z[~mask] = np.nan
    _component_medians_to_zero(z, mask, labels, k)
    return z


def masked_least_squares(
    p, q, mask, *, solver: str = "auto", rtol: float = CG_RTOL, maxiter: int = CG_MAXITER
) -> np.ndarray:
    """Least-squares integration restricted to a mask, free boundary.

    Unknowns are the pixels inside ``mask``; there is one equation per pair
    of horizontally or vertically adjacent pixels that are both inside, with
    the gradients averaged onto the edge between them::

        z[r, c+1] - z[r, c] = (p[r, c] + p[r, c+1]) / 2
        z[r-1, c] - z[r, c] = (q[r, c] + q[r-1, c]) / 2

    so no equation crosses the silhouette, where gradients are unreliable
    and the height is discontinuous [3]_ [4]_.  The normal equations are the
    graph Laplacian of the mask.  Each 4-connected component has its own
    free constant; each component is returned with median 0.

    Systems up to :data:`DIRECT_MAX_UNKNOWNS` unknowns are solved by sparse
    LU (one pixel pinned per component); larger ones by conjugate gradients
    preconditioned with the rectangle's DCT Poisson solve restricted to the
    mask, starting from :func:`poisson_dct` of the gradients zero-filled
    outside the mask.  A full mask is solved by :func:`poisson_dct`, which
    is the same problem.

    Parameters
    ----------
    p, q : array_like, shape (H, W)
        ``∂z/∂x`` (x to the right) and ``∂z/∂y`` (y to the top), pixel units.
        Must be finite inside the mask; values outside are ignored.
    mask : array_like of bool, shape (H, W), or None
        Domain (non-zero = inside).  None means the whole image.
    solver : {'auto', 'direct', 'cg'}, optional
        Force the sparse LU or the conjugate-gradient solver.
    rtol : float, optional
        Relative residual at which conjugate gradients stop.
    maxiter : int, optional
        Iteration cap of conjugate gradients (a RuntimeWarning is issued if
        it is reached).

    Returns
    -------
    z : ndarray, shape (H, W), float64
        Height in pixel units, NaN outside the mask, median 0 on each
        connected component.

    References
    ----------
    .. [3] Y. Quéau, J.-D. Durou and J.-F. Aujol, "Normal integration: a
       survey", J. Math. Imaging Vis. 60(4):576-593, 2018.
    .. [4] Y. Quéau, J.-D. Durou and J.-F. Aujol, "Variational methods for
       normal integration", J. Math. Imaging Vis. 60(4):609-632, 2018.
    """
    p, q, m = _validate(p, q, mask)
    return _masked(p, q, m, solver=solver, rtol=rtol, maxiter=maxiter)


def integrate_gradients(p, q, *, method: str = "dct", mask=None) -> np.ndarray:
    """Height map from surface gradients.

    Parameters
    ----------
    p, q : array_like, shape (H, W)
        ``∂z/∂x`` (x to the image's right) and ``∂z/∂y`` (y to the image's
        top), in pixel units.  Must be finite inside the mask.
    method : {'fc', 'dct', 'masked'}, optional
        ``'fc'``: :func:`frankot_chellappa` (periodic, Frankot & Chellappa
        1988); ``'dct'``: :func:`poisson_dct` (free boundary, Simchony et al.
        1990); ``'masked'``: :func:`masked_least_squares` (free boundary on
        the mask's own silhouette; Quéau, Durou & Aujol 2018).  With a mask,
        ``'fc'`` and ``'dct'`` integrate over the whole rectangle with the
        gradients set to 0 outside the mask; ``'masked'`` is the accurate
        choice for objects with a silhouette.
    mask : array_like of bool, shape (H, W), optional
        Valid domain (non-zero = inside).  Default: the whole image.

    Returns
    -------
    z : ndarray, shape (H, W), float32
        Height in pixel units, median 0 over the valid pixels, NaN outside
        the mask.

    Raises
    ------
    ValueError
        Unknown method; p and q not 2-D, of different shapes or not real;
        mask of another shape, not boolean-like, or empty; NaN or infinite
        gradients inside the domain.

    References
    ----------
    .. [1] R. T. Frankot and R. Chellappa, IEEE TPAMI 10(4):439-451, 1988.
    .. [2] T. Simchony, R. Chellappa and M. Shao, IEEE TPAMI 12(5):435-446,
       1990.
    .. [3] Y. Quéau, J.-D. Durou and J.-F. Aujol, "Normal integration: a
       survey", J. Math. Imaging Vis. 60(4):576-593, 2018.
    """
    if method not in METHODS:
        raise ValueError(f"unknown integration method {method!r}; choose one of {', '.join(METHODS)}")
    p, q, m = _validate(p, q, mask)
    if method == "masked":
        z = _masked(p, q, m)
    else:
        if m is not None:
            p = np.where(m, p, 0.0)
            q = np.where(m, q, 0.0)
        z = _fc(p, q) if method == "fc" else _dct(p, q)
        del p, q
        if m is not None:
            z[~m] = np.nan
    valid = z[m] if m is not None else z
    z -= np.median(valid)
    del valid
    return z.astype(np.float32)


def gradients_from_normals(
    normals, *, mask=None, max_slope: float = DEFAULT_MAX_SLOPE
) -> tuple[np.ndarray, np.ndarray]:
    """Surface gradients from unit (or any-length) normals.

    ``p = -nx / nz`` and ``q = -ny / nz`` in the capture frame (x right,
    y top, z toward the camera; the OpenGL normal-map convention).  A normal
    steeper than ``max_slope`` — including one at or past the horizon,
    ``nz <= 0`` — keeps its direction and gets gradient magnitude
    ``max_slope``: ``(p, q) = -(nx, ny) / max(nz, |(nx, ny)| / max_slope)``.

    Parameters
    ----------
    normals : array_like, shape (H, W, 3)
        Normal vectors (need not be unit length).
    mask : array_like of bool, shape (H, W), optional
        Valid pixels; gradients outside are 0.
    max_slope : float, optional
        Largest gradient magnitude ``sqrt(p² + q²)``; 10 ≈ 84.3° from the
        view direction.

    Returns
    -------
    p, q : ndarray, shape (H, W), float32
        ``∂z/∂x`` and ``∂z/∂y``.  0 for NaN, infinite or zero normals, for
        normals pointing straight away from the camera, and outside the mask.

    References
    ----------
    Y. Quéau, J.-D. Durou and J.-F. Aujol, "Normal integration: a survey",
    J. Math. Imaging Vis. 60(4):576-593, 2018 (Sec. 2).
    """
    n = np.asarray(normals)
    if n.ndim != 3 or n.shape[2] != 3:
        raise ValueError(f"normals must have shape (H, W, 3), got {n.shape}")
    if not (np.issubdtype(n.dtype, np.floating) or np.issubdtype(n.dtype, np.integer)):
        raise ValueError(f"normals must be real-valued, got dtype {n.dtype}")
    if not (np.isfinite(max_slope) and max_slope > 0):
        raise ValueError(f"max_slope must be a positive finite number, got {max_slope!r}")
    m = None
    if mask is not None:
        m = np.asarray(mask)
        if m.shape != n.shape[:2]:
            raise ValueError(
                f"mask has shape {m.shape} but the normals are {n.shape[:2]} (H, W); "
                "give a mask of the same (H, W) shape"
            )
        m = m.astype(bool) if m.dtype == bool else (np.nan_to_num(m) != 0)
    nx = n[..., 0].astype(np.float32)
    ny = n[..., 1].astype(np.float32)
    nz = n[..., 2].astype(np.float32)
    den = np.hypot(nx, ny)
    den /= max_slope
    np.maximum(den, nz, out=den)  # NaN propagates
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.divide(-nx, den)
        q = np.divide(-ny, den)
    del nx, ny, nz
    bad = ~(den > 0) | ~np.isfinite(p) | ~np.isfinite(q)
    if m is not None:
        bad |= ~m
    p[bad] = 0.0
    q[bad] = 0.0
    return p, q
