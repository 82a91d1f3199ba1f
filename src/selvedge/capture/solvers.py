"""Photometric stereo solvers: least squares (Woodham) and a robust variant.

Both work on observations flattened to pixels: K images, N pixels, C colour
channels, linear intensity already divided by each light's intensity —
``(K, N, C)`` by default, or any order given by ``channel_axis`` (the
capture pipeline passes channel planes ``(C, K, N)``, ``channel_axis=0``).
They recover one unit normal per pixel and an albedo per channel, from the
Lambertian model ``i_kc = ρ_c max(0, l_k · n)``.

Lights are either shared by every pixel, ``(K, 3)`` (distant lights), or
given per pixel, ``(K, N, 3)`` (near point lights: each pixel sees its own
directions).  A shared array broadcast to ``(K, N, 3)`` (stride 0 along the
pixels, e.g. ``np.broadcast_to``) takes the shared path, so it gives exactly
the shared result.

All per-pixel work is vectorised over channel planes: the 3×3 normal
equations of every pixel are assembled with matrix products over the light
axis (one BLAS product for shared lights, an einsum over the light axis for
per-pixel lights) and solved in closed form (adjugate / determinant), never
in a Python loop over pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import betaincinv, gammaincinv


@dataclass(frozen=True)
class StereoSolution:
    """Per-pixel result of a photometric-stereo solve over N pixels.

    Attributes
    ----------
    normals : ndarray, shape (N, 3)
        Unit normals (x right, y up, z toward the camera); NaN where unsolved.
    albedo : ndarray, shape (N, C)
        Linear albedo per channel.
    residual : ndarray, shape (N,)
        RMS of the model residual over the observations used, relative to the
        pixel's mean albedo (so it is comparable between dark and light yarns).
    used : ndarray, shape (N,)
        Number of images whose observation was used.
    shadowed, highlight, saturated : ndarray, shape (N,)
        Number of images discounted per pixel as shadowed (darker than the
        model), highlight (brighter: specular), or clipped by the sensor.
    gloss : ndarray, shape (N,)
        Strength of the brightest discounted highlight above the Lambertian
        prediction, in the same linear units as the observations (0 where none).
    fallback : ndarray of bool, shape (N,)
        True where the least-squares fit to every usable (unsaturated)
        observation was kept: no observation was discounted, ``used`` counts
        all usable images and ``shadowed``, ``highlight`` and ``gloss`` are 0.
        Always True from :func:`solve_least_squares`; from
        :func:`solve_robust`, True where discounting did not improve the fit
        significantly (False: the robust fit was used).
    """

    normals: np.ndarray
    albedo: np.ndarray
    residual: np.ndarray
    used: np.ndarray
    shadowed: np.ndarray
    highlight: np.ndarray
    saturated: np.ndarray
    gloss: np.ndarray
    fallback: np.ndarray


def _truncated_rms(cut: float) -> float:
    """RMS of a unit normal variable truncated to |x| <= cut.

    Dividing the RMS of the residuals kept by a cut at ``cut`` scales by this
    keeps the scale estimate consistent, instead of shrinking each pass.
    """
    density = math.exp(-0.5 * cut * cut) / math.sqrt(2 * math.pi)
    inside = math.erf(cut / math.sqrt(2))
    return math.sqrt(max(1.0 - 2.0 * cut * density / inside, 1e-6))


def _outer_products(lights: np.ndarray) -> np.ndarray:
    """(..., 6) products l_i l_j for the six entries of a symmetric 3×3 matrix."""
    x, y, z = (lights[..., i] for i in range(3))
    return np.stack([x * x, y * y, z * z, x * y, x * z, y * z], axis=-1).astype(np.float32)


class _Lights:
    """Light directions shared by all pixels (K, 3) or per pixel (K, N, 3), with the products the solvers need.

    Shared lights use BLAS products over the light axis; per-pixel lights the
    same sums as einsums, so both paths compute the same quantities.
    """

    __slots__ = ("shared", "directions", "directions32", "outer")

    def __init__(self, directions: np.ndarray):
        self.shared = directions.ndim == 2
        self.directions = directions
        self.directions32 = directions.astype(np.float32)
        self.outer = _outer_products(directions)  # (K, 6) or (K, N, 6)

    def gram(self, weights: np.ndarray) -> np.ndarray:
        """(N, 6) entries of Σ_k w_kn l l^T for weights (K, N)."""
        if self.shared:
            return weights.T @ self.outer
        return np.einsum("kn,knj->nj", weights, self.outer)

    def moment(self, values: np.ndarray) -> np.ndarray:
        """(N, 3) sums Σ_k v_kn l_k for values (K, N)."""
        if self.shared:
            return values.T @ self.directions32
        return np.einsum("kn,knj->nj", values, self.directions32)

    def shade(self, normals: np.ndarray) -> np.ndarray:
        """(K, N) shading l_k · n for unit normals (N, 3) (NaN counted as 0)."""
        n = np.nan_to_num(normals)
        if self.shared:
            return self.directions32 @ n.T
        return np.einsum("knj,nj->kn", self.directions32, n)


def _planes(
    observations: np.ndarray, lights: np.ndarray, valid: np.ndarray | None, channel_axis: int
) -> tuple[np.ndarray, _Lights, np.ndarray | None]:
    """Validate and return channel planes (C, K, N) float32, the lights, usable (K, N) or None."""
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
    L = np.asarray(lights)
    if L.ndim == 3 and L.shape[1:] == (N, 3) and L.strides[1] == 0:
        # A shared light set broadcast over the pixels: solve it as shared (same result, BLAS speed).
        L = L[:, 0]
    if L.ndim == 2 and L.shape[1] == 3:
        L = L.astype(np.float64)
    elif L.ndim == 3 and L.shape[2] == 3:
        if L.shape[1] != N:
            raise ValueError(
                f"per-pixel lights must have shape (K, N, 3) = ({L.shape[0]}, {N}, 3) for {N} pixels, "
                f"got {L.shape}; give one direction per image and pixel"
            )
        L = np.ascontiguousarray(L, dtype=np.float32)
    else:
        raise ValueError(f"lights must have shape (K, 3) or, one set per pixel, (K, N, 3), got {L.shape}")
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
    return planes, _Lights(L), usable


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


def _squared_residual(
    planes: np.ndarray, shading: np.ndarray, albedo: np.ndarray, inverse_variance: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Σ_c w_c (i_kc − ρ_c s_k)² and Σ_c √w_c (i_kc − ρ_c s_k), each (K, N), for shading s (K, N) and albedo (C, N).

    ``inverse_variance`` (C,) weighs the channels (1 by default).
    """
    square = np.zeros(shading.shape, np.float32)
    signed = np.zeros(shading.shape, np.float32)
    for c, (plane, rho) in enumerate(zip(planes, albedo, strict=True)):
        r = plane - shading * rho
        if inverse_variance is None:
            square += r * r
            signed += r
        else:
            square += (r * r) * inverse_variance[c]
            signed += r * np.float32(math.sqrt(inverse_variance[c]))
    return square, signed


def _refine(planes, lights: _Lights, weights, normals, albedo, *, passes: int = 1):
    """Weighted least squares of ρ_c (l·n) with channels jointly: alternate the normal (albedo fixed) and the albedo.

    The normal step solves Σ_k w (Σ_c ρ_c²) l lᵀ m = Σ_k w (Σ_c ρ_c i_kc) l, the
    exact joint least-squares normal for the current albedo; pixels whose
    system is singular or has fewer than three weighted images keep their
    normal.  Returns (normals (N, 3), albedo (C, N), shading (K, N)).
    """
    C = planes.shape[0]
    enough = (weights > 0).sum(axis=0) >= 3
    shading = lights.shade(normals)
    for _ in range(passes):
        y = planes[0] * albedo[0]
        for c in range(1, C):
            y += planes[c] * albedo[c]
        rho2 = (albedo * albedo).sum(axis=0)
        m, conditioning = _solve_symmetric(lights.gram(weights) * rho2[:, None], lights.moment(weights * y))
        candidate = _normalise(m)
        ok = np.isfinite(candidate).all(axis=1) & (np.abs(conditioning) > 1e-6) & enough
        normals = np.where(ok[:, None], candidate, normals)
        shading = lights.shade(normals)
        albedo = _plane_albedo(planes, weights, shading)
    return normals, albedo, shading


def _solution(
    normals, albedo, rms, used, *, shadowed=None, highlight=None, saturated=None, gloss=None, fallback=None
):
    N = normals.shape[0]
    zeros = np.zeros(N, np.int32)
    mean_albedo = np.maximum(albedo.mean(axis=0), 1e-6)
    return StereoSolution(
        normals=normals,
        albedo=np.ascontiguousarray(albedo.T),
        residual=(rms / mean_albedo).astype(np.float32),
        used=used.astype(np.int32),
        shadowed=zeros if shadowed is None else shadowed.astype(np.int32),
        highlight=zeros if highlight is None else highlight.astype(np.int32),
        saturated=zeros if saturated is None else saturated.astype(np.int32),
        gloss=np.zeros(N, np.float32) if gloss is None else gloss.astype(np.float32),
        fallback=np.ones(N, bool) if fallback is None else fallback.astype(bool),
    )


def solve_least_squares(
    observations: np.ndarray,
    lights: np.ndarray,
    *,
    valid: np.ndarray | None = None,
    channel_axis: int = -1,
) -> StereoSolution:
    """Woodham's photometric stereo: exact inverse for 3 lights, least squares for more.

    Per channel c the scaled normal is ``t_c = (LᵀL)⁻¹ Lᵀ i_c``; the pixel's
    normal is the direction of ``Σ_c t_c`` (channels weighted by their
    brightness) and each channel's albedo is the least-squares fit
    ``ρ_c = (L n)·i_c / |L n|²`` along it.

    Parameters
    ----------
    observations : ndarray, shape (K, N[, C])
        Linear intensities, divided by each light's intensity.
    lights : ndarray, shape (K, 3) or (K, N, 3)
        Unit vectors toward the lights, shared by all pixels or one set per
        pixel (near lights).
    valid : ndarray of bool, shape (K, N), optional
        Observations to use (e.g. not saturated in any channel); all by
        default.  Pixels left with fewer than three usable images are NaN.
    channel_axis : int
        Axis of ``observations`` that holds the colour channels.

    Returns
    -------
    StereoSolution
        ``fallback`` is True everywhere.

    References
    ----------
    R. J. Woodham, "Photometric method for determining surface orientation
    from multiple images", Optical Engineering 19(1), 1980.
    """
    planes, lights_, usable = _planes(observations, lights, valid, channel_axis)
    C, K, N = planes.shape
    if usable is None and lights_.shared:
        # Everything follows from b_c = Lᵀ i_c (BLAS products) and G = LᵀL:
        # t_c = G⁻¹ b_c, ρ_c = n·b_c / nᵀGn, |i − ρLn|² = |i|² − 2ρ n·b + ρ² nᵀGn.
        L = lights_.directions
        lights32 = lights_.directions32
        gram = (L.T @ L).astype(np.float32)
        b = [lights32.T @ plane for plane in planes]  # C × (3, N)
        normals = _normalise((np.linalg.inv(gram) @ sum(b)).T)
        n = np.nan_to_num(normals).T  # (3, N)
        ngn = (n * (gram @ n)).sum(axis=0)
        nb = np.stack([(n * bc).sum(axis=0) for bc in b])  # (C, N)
        with np.errstate(divide="ignore", invalid="ignore"):
            albedo = np.where(ngn > 0, nb / ngn, 0.0).astype(np.float32)
        energy = np.stack([(plane * plane).sum(axis=0) for plane in planes])
        square = np.maximum(energy - 2 * albedo * nb + albedo * albedo * ngn, 0.0)
        rms = np.sqrt(square.sum(axis=0) / (K * C))
        return _solution(normals, albedo, rms, np.full(N, K))
    weights = np.ones((K, N), np.float32) if usable is None else usable.astype(np.float32)
    grey = planes.sum(axis=0)
    m, _ = _solve_symmetric(lights_.gram(weights), lights_.moment(weights * grey))
    normals = _normalise(m)
    used = (weights > 0).sum(axis=0)
    normals[used < 3] = np.nan
    shading = lights_.shade(normals)  # (K, N)
    albedo = _plane_albedo(planes, weights, shading)
    square, _ = _squared_residual(planes, shading, albedo)
    rms = np.sqrt((square * weights).sum(axis=0) / np.maximum(used * C, 1))
    return _solution(normals, albedo, rms, used, saturated=K - used)


def _noise_scale(planes: np.ndarray, residual_of, select: np.ndarray, parameters: float) -> np.ndarray:
    """Per-channel noise σ_c (C,) of the images, from the residuals of a fit over all the pixels given.

    1.4826 × the median absolute residual over the selected observations (a
    robust scale: up to half of them may be outliers), divided by
    √(1 − p/n) for the p parameters fitted to each pixel's n values.
    """
    sigma = np.empty(planes.shape[0])
    for c in range(planes.shape[0]):
        r = residual_of(c)[select]
        # A regular subsample of ~65k residuals pins the median down to ~0.5 %, at a fraction of the cost.
        r = r[:: max(1, r.size >> 16)]
        sigma[c] = 1.4826 * float(np.median(np.abs(r))) if r.size else 0.0
    return sigma / math.sqrt(max(1.0 - parameters, 0.25))


def _f_critical(numerator_dof: np.ndarray, denominator_dof: np.ndarray, significance: float) -> np.ndarray:
    """Upper ``significance`` point of the F(q, d) distribution, per pixel, computed once per (q, d) pair."""
    base = int(denominator_dof.max(initial=1)) + 1
    pairs, inverse = np.unique(numerator_dof.astype(np.int64) * base + denominator_dof, return_inverse=True)
    q = (pairs // base).astype(np.float64)
    d = (pairs % base).astype(np.float64)
    # If X ~ Beta(d/2, q/2) then (d/q)(1/X − 1) ~ F(q, d): the lower tail of X is the upper tail of F.
    x = betaincinv(d / 2, q / 2, significance)
    return ((d / q) * (1.0 / x - 1.0))[inverse.reshape(-1)]


def solve_robust(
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
    significance: float = 1e-5,
) -> StereoSolution:
    """Photometric stereo that discounts shadowed, saturated and specular observations where that helps.

    The Lambertian model holds only for observations that are lit (l·n > 0),
    not cast into shadow, not clipped by the sensor and free of specular
    highlights.  Those that break it are outliers of a known sign: shadows
    are darker than the model, highlights brighter.  Per pixel the solver
    computes two fits and keeps one:

    * the *least-squares fit* of ``ρ_c (l·n)`` to every usable observation,
      the channels jointly (Woodham's solution refined by two alternations
      of normal and albedo, which weighs the channels by their albedo as the
      joint least squares does);
    * the *robust fit*: start from a trimmed estimate (per pixel, the
      darkest and brightest ``trim`` fraction of the images by total
      intensity and any saturated observation left out; at least three
      kept), then ``iterations`` passes that predict ``ρ_c max(0, l·n)``,
      estimate the pixel's residual scale (RMS over the accepted images,
      corrected for the truncation at the threshold, floored by
      ``noise_floor`` times the albedo), accept the images within
      ``threshold`` scales whose shading exceeds ``min_shading``, and
      re-solve.  Observations in attached shadow (l·n <= 0) that are dark
      within the image noise are inliers of the ``max(0, ·)`` model: they
      count as fitted, not as discounted.

    The robust fit is kept only where discounting its outliers reduces the
    residual significantly: an F test of the outlier-shift model (each
    discounted image gets its own value) against the plain model,
    ``F = ((RSS_ls − RSS_robust) / q) / (RSS_robust / (n − p))`` with ``q``
    discounted values, ``n`` values kept and ``p = 2 + C`` parameters,
    against the upper ``significance`` point of F(q, n − p).  The test is
    scale-free, so a pixel whose own residuals are small needs only small
    outliers to be discounted, and a pixel whose residuals are noise keeps
    all its observations.  The channels are weighed in the test by the
    image noise ``σ_c``, estimated from the data of the call itself (1.4826
    × the median absolute residual of the robust fits over all lit
    observations, corrected for the fitted parameters), and a pixel's
    residual variance is taken as at least 1 % of that noise variance, so
    that fits exact to rounding do not make any difference significant.

    An image is accepted or rejected as a whole at each pixel, so a defect
    in any one channel (e.g. an 8-bit value that wrapped around) rejects it.
    Rejected images brighter than the model are highlights; their excess
    gives the gloss strength.

    Parameters
    ----------
    observations : ndarray, shape (K, N[, C])
        Linear intensities divided by each light's intensity; K >= 4.
    lights : ndarray, shape (K, 3) or (K, N, 3)
        Unit vectors toward the lights, shared by all pixels or one set per
        pixel (near lights).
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
        Observations predicted darker than this (l·n) are left out of the
        robust fit: near the terminator the Lambertian model is least
        reliable.  (The significance test decides whether that helps.)
    significance : float
        Probability, for a pixel without outliers, that its least-squares
        fit is replaced; small because the discounted images are chosen as
        the worst, which inflates F.

    Returns
    -------
    StereoSolution
        ``fallback`` is True where the least-squares fit was kept.

    References
    ----------
    Outlier-rejecting photometric stereo is surveyed with the DiLiGenT
    benchmark in B. Shi et al., "A benchmark dataset and evaluation for
    non-Lambertian and uncalibrated photometric stereo", IEEE TPAMI 41(2),
    2019.  The reweighting is iteratively reweighted least squares with
    hard rejection (P. J. Huber, "Robust Statistics", Wiley, 1981); the
    outlier test is the F test of a linear model against one with a shift
    per suspect observation (R. D. Cook and S. Weisberg, "Residuals and
    Influence in Regression", Chapman & Hall, 1982, ch. 2.2).
    """
    planes, lights_, usable = _planes(observations, lights, valid, channel_axis)
    C, K, N = planes.shape
    if K < 4:
        raise ValueError(
            f"the robust solver needs at least 4 images to discount outliers, got {K}; use method 'ls'"
        )
    if usable is None:
        usable = np.ones((K, N), bool)
    all_weights = usable.astype(np.float32)
    n_usable = usable.sum(axis=0)
    grey = planes.sum(axis=0)  # (K, N)

    # Woodham's solution, shared with solve_least_squares, starts both fits.
    m, _ = _solve_symmetric(lights_.gram(all_weights), lights_.moment(all_weights * grey))
    start = _normalise(m)
    start[~np.isfinite(start).all(axis=1)] = (0.0, 0.0, 1.0)
    albedo = _plane_albedo(planes, all_weights, lights_.shade(start))

    # The least-squares fit: all usable observations, channels jointly.
    ls_normals, ls_albedo, ls_shading = _refine(planes, lights_, all_weights, start, albedo, passes=2)

    # The robust fit. 1. Trimmed start: rank images by total intensity per pixel.
    order = np.argsort(np.where(usable, grey, -np.inf), axis=0)
    ranks = np.empty_like(order)
    np.put_along_axis(ranks, order, np.broadcast_to(np.arange(K)[:, None], (K, N)), axis=0)
    # Trim each end, but keep at least three images to start from.
    n_trim = np.minimum(np.floor(trim * n_usable), np.maximum((n_usable - 3) // 2, 0)).astype(np.int64)
    n_dark = (K - n_usable) + n_trim  # unusable ones sort first
    weights = ((ranks >= n_dark) & (ranks < K - n_trim)).astype(np.float32)
    m, _ = _solve_symmetric(lights_.gram(weights), lights_.moment(weights * grey))
    normals = _normalise(m)
    normals = np.where(np.isfinite(normals).all(axis=1)[:, None], normals, ls_normals)
    shading = lights_.shade(normals)
    albedo = _plane_albedo(planes, weights, shading)
    correction = _truncated_rms(threshold)

    # 2. Reweighting with hard rejection at `threshold` per-pixel scales.
    for step in range(iterations + 1):
        positive = np.maximum(shading, 0.0)
        square, signed = _squared_residual(planes, positive, albedo)
        rho2 = np.maximum((albedo * albedo).sum(axis=0), 1e-12)  # (N,)
        error2 = square / rho2
        count = np.maximum((weights > 0).sum(axis=0), 1)
        scale2 = (error2 * weights).sum(axis=0) / count / (correction * correction)
        scale2 = np.maximum(scale2, noise_floor * noise_floor)
        if step == iterations:
            break
        weights = (usable & (shading > min_shading) & (error2 <= threshold * threshold * scale2)).astype(np.float32)
        normals, albedo, shading = _refine(planes, lights_, weights, normals, albedo, passes=1)

    # 3. Image noise per channel, from the robust fits of all the pixels (lit observations).
    lit = usable & (shading > 0)
    sigma = _noise_scale(
        planes, lambda c: planes[c] - positive * albedo[c], lit, (2 + C) / max(K * C, 1)
    )
    # Noise-free data (renders) leave only rounding: floor σ at 1e-4 of the channel's mean level.
    level = np.array([float(np.abs(plane).mean()) if plane.size else 0.0 for plane in planes])
    sigma = np.maximum(sigma, 1e-4 * level + 1e-12)
    inverse_variance = (1.0 / sigma**2).astype(np.float32)

    # 4. Keep the robust fit only where its discounting helps significantly.
    robust_sq, _ = _squared_residual(planes, positive, albedo, inverse_variance)
    ls_sq, _ = _squared_residual(planes, ls_shading, ls_albedo, inverse_variance)
    accepted = weights > 0
    # Dark observations in attached shadow fit the max(0, ·) model: inliers, though not in the linear solve.
    shadow_fit = usable & (shading <= 0) & (robust_sq <= float(2.0 * gammaincinv(C / 2.0, 1.0 - 1e-3)))
    inliers = accepted | shadow_fit
    parameters = 2 + C
    kept_values = inliers.sum(axis=0) * C
    all_values = n_usable * C
    rss_robust = np.where(inliers, robust_sq, 0.0).sum(axis=0)
    rss_ls = np.where(usable, ls_sq, 0.0).sum(axis=0)
    q = np.maximum(all_values - kept_values, 1)
    dof = np.maximum(kept_values - parameters, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        f_stat = ((rss_ls - rss_robust) / q) / np.maximum(rss_robust / dof, 0.01)
    robust = (kept_values < all_values) & (kept_values - parameters >= 1) & (count >= 3)
    robust &= f_stat > _f_critical(q, dof, significance)

    # 5. Assemble: per pixel the kept fit and its bookkeeping.
    rejected = ~accepted & usable
    bright = (signed > 0) & (shading > min_shading)
    highlight = rejected & bright & robust
    shadowed = rejected & ~bright & robust
    excess = np.where(highlight, signed / C, 0.0).max(axis=0)
    ls_raw, _ = _squared_residual(planes, ls_shading, ls_albedo)
    rms_robust = np.sqrt((square * weights).sum(axis=0) / np.maximum(count * C, 1))
    rms_ls = np.sqrt((ls_raw * all_weights).sum(axis=0) / np.maximum(n_usable * C, 1))
    normals = np.where(robust[:, None], normals, ls_normals)
    albedo = np.where(robust[None], albedo, ls_albedo)
    unsolved = n_usable < 3
    normals[unsolved] = np.nan
    albedo[:, unsolved] = 0.0
    return _solution(
        normals, albedo, np.where(robust, rms_robust, rms_ls), np.where(robust, count, n_usable),
        shadowed=shadowed.sum(axis=0), highlight=highlight.sum(axis=0),
        saturated=(~usable).sum(axis=0), gloss=np.maximum(excess, 0.0), fallback=~robust,
    )
