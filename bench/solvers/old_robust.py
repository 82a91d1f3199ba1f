"""The robust solver as it was before the "Capture from real rigs" rework, kept only for comparison in this bench.

A verbatim copy of the previous ``selvedge.capture.solvers.solve_robust`` and
the helpers it used (shared (K, 3) lights only); it returns
(normals (N, 3), used (N,)) instead of a StereoSolution.
"""

from __future__ import annotations

import math

import numpy as np


def _truncated_rms(cut: float) -> float:
    """RMS of a unit normal variable truncated to |x| <= cut.

    Dividing the RMS of the residuals kept by a cut at ``cut`` scales by this
    keeps the scale estimate consistent, instead of shrinking each pass.
    """
    density = math.exp(-0.5 * cut * cut) / math.sqrt(2 * math.pi)
    inside = math.erf(cut / math.sqrt(2))
    return math.sqrt(max(1.0 - 2.0 * cut * density / inside, 1e-6))


def _planes(
    observations: np.ndarray, lights: np.ndarray, valid: np.ndarray | None, channel_axis: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Validate and return channel planes (C, K, N) float32, lights (K, 3), usable (K, N) or None."""
    obs = np.asarray(observations)
    if obs.ndim == 2:
        obs = obs[None]
    elif obs.ndim == 3:
        obs = np.moveaxis(obs, channel_axis, 0)
    else:
        raise ValueError(
            f"observations must have shape (K, N) or (K, N, C), got {obs.shape}; flatten the images first"
        )
    planes = np.ascontiguousarray(obs, dtype=np.float32)
    C, K, N = planes.shape
    L = np.asarray(lights, dtype=np.float64)
    if L.ndim != 2 or L.shape[1] != 3:
        raise ValueError(f"lights must have shape (K, 3), got {L.shape}")
    if L.shape[0] != K:
        raise ValueError(f"{K} images but {L.shape[0]} lights; give one light direction per image")
    if K < 3:
        raise ValueError(f"photometric stereo needs at least 3 images, got {K}")
    usable = None
    if valid is not None:
        usable = np.asarray(valid, bool)
        if usable.shape != (K, N):
            raise ValueError(f"valid must have shape (K, N) = ({K}, {N}), got {usable.shape}")
        if usable.all():
            usable = None
    return planes, L, usable


def _outer_products(lights: np.ndarray) -> np.ndarray:
    """(K, 6) products l_i l_j for the six entries of a symmetric 3×3 matrix."""
    x, y, z = lights.T
    return np.stack([x * x, y * y, z * z, x * y, x * z, y * z], axis=1).astype(np.float32)


def _solve_symmetric(gram: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve N symmetric 3×3 systems given as (N, 6) entries [xx, yy, zz, xy, xz, yz].

    Returns the (N, 3) solutions and the (N,) determinants relative to the
    matrix scale (near 0: ill-conditioned pixel).
    """
    a, d, f, b, c, e = (gram[:, i].astype(np.float64) for i in range(6))
    # adjugate of [[a b c] [b d e] [c e f]]
    A = d * f - e * e
    B = c * e - b * f
    C = b * e - c * d
    D = a * f - c * c
    E = b * c - a * e
    F = a * d - b * b
    det = a * A + b * B + c * C
    scale = (a + d + f) ** 3 / 27.0
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_det = np.where(np.abs(det) > 1e-12 * np.maximum(scale, 1e-30), 1.0 / det, 0.0)
    r0, r1, r2 = rhs[:, 0], rhs[:, 1], rhs[:, 2]
    solution = np.stack(
        [(A * r0 + B * r1 + C * r2), (B * r0 + D * r1 + E * r2), (C * r0 + E * r1 + F * r2)], axis=1
    ) * inv_det[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(scale > 0, det / scale, 0.0)
    return solution, relative


def _normalise(vectors: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = vectors / length
    unit[~np.isfinite(unit).all(axis=1) | (length[:, 0] == 0)] = np.nan
    return unit.astype(np.float32)


def _plane_albedo(planes: np.ndarray, weights: np.ndarray, shading: np.ndarray) -> np.ndarray:
    """Per-channel albedo (C, N): ρ_c = Σ_k w s i_kc / Σ_k w s² for channel planes (C, K, N)."""
    ws = weights * shading
    den = (ws * shading).sum(axis=0)
    num = np.stack([(ws * plane).sum(axis=0) for plane in planes])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / den, 0.0).astype(np.float32)


def _squared_residual(planes: np.ndarray, shading: np.ndarray, albedo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Σ_c (i_kc − ρ_c s_k)² and Σ_c (i_kc − ρ_c s_k), each (K, N), for shading s (K, N) and albedo (C, N)."""
    square = np.zeros(shading.shape, np.float32)
    signed = np.zeros(shading.shape, np.float32)
    for plane, rho in zip(planes, albedo, strict=True):
        r = plane - shading * rho
        square += r * r
        signed += r
    return square, signed


def solve_robust_old(
    observations: np.ndarray,
    lights: np.ndarray,
    *,
    valid: np.ndarray | None = None,
    channel_axis: int = -1,
    iterations: int = 3,
    threshold: float = 1.5,
    noise_floor: float = 0.004,
    trim: float = 0.3,
    min_shading: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """Photometric stereo that discounts shadowed, saturated and specular observations.

    The Lambertian model holds only for observations that are lit (l·n > 0),
    not cast into shadow, not clipped by the sensor and free of specular
    highlights.  Those that break it are outliers of a known sign: shadows
    are darker than the model, highlights brighter.  The solver

    1. starts from a trimmed estimate: per pixel, the darkest and brightest
       ``trim`` fraction of the images (by total intensity; at least three
       kept) and any saturated observation are left out, and least squares
       is solved on the rest;
    2. iterates: predict ``ρ_c max(0, l·n)``, estimate the pixel's residual
       scale (RMS over the accepted images, corrected for the truncation at
       the threshold so it does not shrink pass after pass, floored by
       ``noise_floor`` times the albedo), accept the images whose residual
       is within ``threshold`` scales and whose shading exceeds
       ``min_shading``, and re-solve the normal (jointly over channels,
       albedo fixed) and the albedo (per channel, normal fixed).

    An image is accepted or rejected as a whole at each pixel, so a defect
    in any one channel (e.g. an 8-bit value that wrapped around) rejects it.
    Rejected images brighter than the model are highlights; their excess
    gives the gloss strength.

    Parameters
    ----------
    observations : ndarray, shape (K, N[, C])
        Linear intensities divided by each light's intensity; K >= 4.
    lights : ndarray, shape (K, 3)
        Unit vectors toward the lights.
    valid : ndarray of bool, shape (K, N), optional
        False for observations known to be unusable (saturated).
    channel_axis : int
        Axis of ``observations`` that holds the colour channels.
    iterations : int
        Reweighting passes after the trimmed start.
    threshold : float
        Residuals beyond this many robust scales are outliers.
    noise_floor : float
        Least residual scale, as a fraction of the pixel's albedo.
    trim : float
        Fraction of darkest and of brightest images left out of the start.
    min_shading : float
        Observations predicted darker than this (l·n) are treated as attached
        shadow: near the terminator the Lambertian model is least reliable.

    Returns
    -------
    StereoSolution

    References
    ----------
    Outlier-rejecting photometric stereo is surveyed with the DiLiGenT
    benchmark in B. Shi et al., "A benchmark dataset and evaluation for
    non-Lambertian and uncalibrated photometric stereo", IEEE TPAMI 41(2),
    2019.  The reweighting is iteratively reweighted least squares with
    hard rejection (P. J. Huber, "Robust Statistics", Wiley, 1981).
    """
    planes, L, usable = _planes(observations, lights, valid, channel_axis)
    C, K, N = planes.shape
    if K < 4:
        raise ValueError(
            f"the robust solver needs at least 4 images to discount outliers, got {K}; use method 'ls'"
        )
    lights32 = L.astype(np.float32)
    outer = _outer_products(L)
    if usable is None:
        usable = np.ones((K, N), bool)
    grey = planes.sum(axis=0)  # (K, N)

    # 1. Trimmed start: rank images by total intensity per pixel.
    order = np.argsort(np.where(usable, grey, -np.inf), axis=0)
    ranks = np.empty_like(order)
    np.put_along_axis(ranks, order, np.broadcast_to(np.arange(K)[:, None], (K, N)), axis=0)
    n_usable = usable.sum(axis=0)
    # Trim each end, but keep at least three images to start from.
    n_trim = np.minimum(np.floor(trim * n_usable), np.maximum((n_usable - 3) // 2, 0)).astype(np.int64)
    n_dark = (K - n_usable) + n_trim  # unusable ones sort first
    weights = ((ranks >= n_dark) & (ranks < K - n_trim)).astype(np.float32)
    m, _ = _solve_symmetric(weights.T @ outer, (weights * grey).T @ lights32)
    normals = _normalise(m)
    shading = lights32 @ np.nan_to_num(normals).T
    albedo = _plane_albedo(planes, weights, shading)
    correction = _truncated_rms(threshold)

    for step in range(iterations + 1):
        lit = shading > min_shading
        positive = np.maximum(shading, 0.0)
        square, signed = _squared_residual(planes, positive, albedo)
        rho2 = np.maximum((albedo * albedo).sum(axis=0), 1e-12)  # (N,)
        error = np.sqrt(square / rho2)
        accepted = weights > 0
        count = np.maximum(accepted.sum(axis=0), 1)
        scale = np.sqrt((error * error * weights).sum(axis=0) / count) / correction
        scale = np.maximum(scale, noise_floor)
        if step == iterations:
            break
        weights = (usable & lit & (error <= threshold * scale)).astype(np.float32)
        y = planes[0] * albedo[0]
        for c in range(1, C):
            y += planes[c] * albedo[c]
        gram = (weights.T @ outer) * rho2[:, None]
        m, conditioning = _solve_symmetric(gram, (weights * y).T @ lights32)
        candidate = _normalise(m)
        ok = np.isfinite(candidate).all(axis=1) & (np.abs(conditioning) > 1e-6) & (weights.sum(axis=0) >= 3)
        normals = np.where(ok[:, None], candidate, normals)
        shading = lights32 @ np.nan_to_num(normals).T
        albedo = _plane_albedo(planes, weights, shading)

    return normals, (weights > 0).sum(axis=0)
