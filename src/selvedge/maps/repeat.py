"""Seamless repeat tiles: find a textile's repeat and cut a tile that wraps without a seam.

Textiles are shown tiled over large 3D models, so a visible seam at every
tile boundary ruins them.  The pieces, all pure functions over arrays:

* :func:`find_repeat` — the repeat (period along x and along y, sub-pixel)
  from the autocorrelation of the height map, with a confidence;
* :func:`plan_tile` — where to crop and how many repeats to take (a whole
  number of periods, as close to a whole number of pixels as possible);
* :func:`repeat_tile` — crop every map of a sample to that tile and
  cross-fade what still seams;
* :func:`seam_score` — how visible a tile's wrap-around seam is.

Lattice model: a **rectangular** lattice, ``f(x + Px, y) = f(x, y + Py) =
f(x, y)``.  That is what a tile needs (tiles are placed on a rectangular
grid).  A sheared lattice — a twill whose pattern also repeats one yarn up
and one yarn across — is reported as its smallest rectangular super-cell
(a 4-yarn twill at 16 px pitch: 64 × 64 px, not the (16, 16) step).

Frame: arrays are ``[row, column]``; x runs along columns, y along rows
(its sign is irrelevant for a period).  ``period_px`` is ``(px, py)``, the
x (column) period first, like every (x, y) pair in Selvedge.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import cast

import numpy as np
from scipy import fft as sfft

from selvedge.maps.encoding import within_mask

__all__ = [
    "RELIABLE_CONFIDENCE",
    "Repeat",
    "TilePlan",
    "find_repeat",
    "plan_tile",
    "repeat_tile",
    "seam_score",
]

#: Below this confidence a repeat is not trusted (:func:`plan_tile` falls back to the whole image).
RELIABLE_CONFIDENCE = 0.5
#: A candidate period is kept over a longer one if its harmonic score is within this of the best.
_HARMONIC_TOLERANCE = 0.03
#: An axis whose autocorrelation never falls below this is taken as invariant along it (stripes).
_INVARIANT_LEVEL = 0.9
#: Multiples of a candidate period are looked for up to this fraction of the image's extent.
_HARMONIC_REACH = 0.75
#: Lags where the window overlaps itself less than this (relative to lag 0) are not used.
_MIN_OVERLAP = 0.15
#: At most this many multiples of a candidate period are scored and fitted.
_MAX_MULTIPLES = 16
#: Taper of the window (fraction of each side's length given to a cosine ramp).
_TAPER = 0.2
#: Keys holding unit normals (renormalised after blending).
_NORMAL_KEYS = ("normal", "normals")


@dataclass(frozen=True)
class Repeat:
    """The repeat of a periodic surface on a rectangular lattice.

    Attributes
    ----------
    period_px : (float, float)
        Period along x (columns) and along y (rows), pixels, sub-pixel.
        NaN along an axis where no candidate was found.  1.0 along an axis
        the surface does not vary along (any length repeats).
    confidence : float
        In [0, 1]: the lower of the two axes' confidences, each the mean
        normalised autocorrelation at the period's multiples (1 for an
        exactly periodic surface).  Below :data:`RELIABLE_CONFIDENCE` the
        repeat should not be used.
    axis_confidence : (float, float)
        Confidence along x and along y.
    period_mm : (float, float) or None
        ``period_px`` times the pixel size, when it was given.
    """

    period_px: tuple[float, float]
    confidence: float
    axis_confidence: tuple[float, float] = (0.0, 0.0)
    period_mm: tuple[float, float] | None = None

    @property
    def reliable(self) -> bool:
        """The confidence reaches :data:`RELIABLE_CONFIDENCE` and both periods are finite."""
        return self.confidence >= RELIABLE_CONFIDENCE and all(math.isfinite(p) for p in self.period_px)


@dataclass(frozen=True)
class TilePlan:
    """Where :func:`repeat_tile` crops and how it blends.

    Attributes
    ----------
    origin : (int, int)
        (row, column) of the tile's top-left pixel in the source maps.
    size_px : (int, int)
        Tile width and height, pixels (x, y).
    repeats : (int, int)
        Whole repeats the tile holds along x and y (1 and the whole usable
        extent when the repeat was not reliable).
    residual_px : (float, float)
        ``repeats * period - size``: how far the tile is from an exact whole
        number of periods (what the blend has to hide), pixels.
    blend_px : (int, int)
        Width of the cross-fade along x and along y; the crop reads this many
        pixels beyond the tile's right and bottom edges.
    fallback : bool
        True when the repeat was not reliable and the tile is the whole
        image less the blend margin.
    """

    origin: tuple[int, int]
    size_px: tuple[int, int]
    repeats: tuple[int, int]
    residual_px: tuple[float, float]
    blend_px: tuple[int, int]
    fallback: bool = False


# --------------------------------------------------------------------------- find_repeat


def _taper(n: int) -> np.ndarray:
    """Tukey window of length n (cosine ramps over _TAPER of the length, flat between)."""
    ramp = max(1, int(round(0.5 * _TAPER * n)))
    w = np.ones(n)
    t = 0.5 - 0.5 * np.cos(np.pi * (np.arange(ramp) + 0.5) / ramp)
    w[:ramp] = t
    w[n - ramp :] = t[::-1]
    return w


def _detrend(height: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Height less its weighted best-fit quadratic (removes integration drift, tilt and bowl), float32."""
    H, W = height.shape
    step = max(1, int(math.sqrt(H * W / 50_000)))
    y, x = np.mgrid[0:H:step, 0:W:step].astype(np.float64)
    x = x / W - 0.5
    y = y / H - 0.5
    basis = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=-1).reshape(-1, 6)
    sw = np.sqrt(weight[::step, ::step].ravel())
    z = height[::step, ::step].ravel()
    coef, *_ = np.linalg.lstsq(basis * sw[:, None], z * sw, rcond=None)
    ys = np.arange(H) / H - 0.5
    xs = np.arange(W) / W - 0.5
    # The quadratic, separably: row terms + column terms + the x·y outer product.
    trend = np.multiply.outer(ys, coef[2] + coef[4] * xs).astype(np.float32)
    trend += (coef[0] + coef[1] * xs + coef[3] * xs * xs).astype(np.float32)[None, :]
    trend += (coef[5] * ys * ys).astype(np.float32)[:, None]
    out = height.astype(np.float32)
    out -= trend
    out[weight <= 0] = 0.0
    return out


def _axis_autocorrelation(
    values: np.ndarray, weight: np.ndarray, axis: int, separable: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Normalised autocorrelation along ``axis`` at lags 0..n-1, summed over the other axis.

    Each line along ``axis`` has its weighted mean removed first.  Linear (zero-padded) correlation of the weighted values, divided by the
    correlation of the weights themselves (so each lag is an unbiased
    covariance estimate whatever the overlap), then by its value at lag 0.
    ``separable`` gives the weight as an outer product (column taper, row
    taper), so its correlation is computed in 1-D.  Returns the
    autocorrelation and the weights' overlap at each lag (1 at lag 0).
    """
    n = values.shape[axis]
    nfft = sfft.next_fast_len(2 * n, real=True)
    # Only variation along the axis counts: what is constant along it (a
    # pattern varying only across it) would correlate at every lag.
    wsum = weight.sum(axis=axis, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        line_mean = np.where(wsum > 0, (values * weight).sum(axis=axis, keepdims=True) / wsum, 0.0)
    spectrum = sfft.rfft((values - line_mean.astype(np.float32)) * weight, n=nfft, axis=axis, workers=-1)
    power = np.sum(spectrum.real.astype(np.float64) ** 2 + spectrum.imag.astype(np.float64) ** 2, axis=1 - axis)
    acf = sfft.irfft(power, n=nfft)[:n]
    if separable is not None:
        along, across = separable[0] if axis == 0 else separable[1], separable[1] if axis == 0 else separable[0]
        wspec = sfft.rfft(along, n=nfft)
        overlap = sfft.irfft(np.abs(wspec) ** 2, n=nfft)[:n] * np.sum(across**2)
    else:
        wspec = sfft.rfft(weight, n=nfft, axis=axis, workers=-1)
        wpower = np.sum(wspec.real**2 + wspec.imag**2, axis=1 - axis)
        overlap = sfft.irfft(wpower, n=nfft)[:n]
    with np.errstate(invalid="ignore", divide="ignore"):
        r = acf / overlap
    if not (r[0] > 0 and overlap[0] > 0):
        return np.zeros(n), np.zeros(n)
    return r / r[0], overlap / overlap[0]


def _parabolic(r: np.ndarray, k: int) -> tuple[float, float]:
    """Sub-sample position and value of the peak of ``r`` at integer ``k`` (parabola through 3 samples)."""
    if k <= 0 or k >= len(r) - 1:
        return float(k), float(r[k])
    a, b, c = r[k - 1], r[k], r[k + 1]
    denom = a - 2.0 * b + c
    if denom >= 0:  # not a maximum: keep the sample
        return float(k), float(b)
    delta = float(np.clip(0.5 * (a - c) / denom, -0.5, 0.5))
    return k + delta, float(b - 0.25 * (a - c) * delta)


def _axis_period(r: np.ndarray, *, min_lag: int, max_lag: int, reach: int) -> tuple[float, float]:
    """(period, confidence) along one axis from its autocorrelation ``r``."""
    top = min(max_lag, len(r) - 2)
    if top < min_lag:
        return math.nan, 0.0
    inner = r[1 : reach + 1]
    if inner.size and np.all(inner >= _INVARIANT_LEVEL):
        return 1.0, float(np.clip(inner.min(), 0.0, 1.0))
    lags = np.arange(max(min_lag, 1), top + 1)
    is_peak = (r[lags] >= r[lags - 1]) & (r[lags] > r[lags + 1]) & (r[lags] > 0)
    candidates = lags[is_peak]
    if candidates.size == 0:
        return math.nan, 0.0
    results = []
    for lag in candidates:
        period, _ = _parabolic(r, int(lag))
        # Harmonic score: a true period is matched at every multiple; a
        # half-period (a harmonic of the pattern) only at the even ones.
        values, positions, orders = [], [], []
        estimate = period
        multiple = 1
        while multiple <= _MAX_MULTIPLES and multiple * estimate <= reach:
            centre = multiple * estimate
            half = max(1, int(round(min(0.05 * centre, 0.25 * period))))
            lo = max(1, int(math.floor(centre)) - half)
            hi = min(len(r) - 2, int(math.ceil(centre)) + half)
            if hi < lo:
                break
            k = lo + int(np.argmax(r[lo : hi + 1]))
            pos, val = _parabolic(r, k)
            values.append(val)
            if multiple == 1 or abs(pos - centre) <= max(1.0, 0.05 * centre):
                positions.append(pos)
                orders.append(multiple)
                # Least-squares period through the origin over the peaks found so far.
                o = np.asarray(orders, float)
                estimate = float(np.dot(o, positions) / np.dot(o, o))
            multiple += 1
        if not values:
            continue
        score = float(np.mean(values))
        refined = estimate
        results.append((refined, score))
    if not results:
        return math.nan, 0.0
    best = max(score for _, score in results)
    for period, score in results:  # in increasing lag order
        if score >= best - _HARMONIC_TOLERANCE:
            return period, float(np.clip(score, 0.0, 1.0))
    raise AssertionError("unreachable")


def find_repeat(
    height: np.ndarray,
    *,
    pixel_size_mm: float | None = None,
    min_period_px: float = 6,
    max_fraction: float = 0.5,
    mask: np.ndarray | None = None,
) -> Repeat:
    """Find the repeat of a periodic surface from its height map's autocorrelation.

    Parameters
    ----------
    height : ndarray, shape (H, W)
        Height (any unit; pixel units as in ``height.tif``).  NaN pixels
        (outside a mask) are ignored.
    pixel_size_mm : float, optional
        Pixel size; fills :attr:`Repeat.period_mm`.
    min_period_px : float
        Shortest period considered along each axis, pixels.
    max_fraction : float
        Longest period considered, as a fraction of the image's extent along
        that axis (0.5: the image must hold at least two repeats).
    mask : ndarray of bool, shape (H, W), optional
        Pixels to use (besides the finite ones).

    Returns
    -------
    Repeat
        Periods along x and y, sub-pixel, and a confidence in [0, 1]; when
        ``confidence < RELIABLE_CONFIDENCE`` (:attr:`Repeat.reliable` is
        False) the surface has no trustworthy repeat and a caller should use
        the whole image.

    Notes
    -----
    The height, less a weighted best-fit quadratic (integration drift), is
    tapered by a Tukey window.  Along each axis, each line less its own mean
    (what is constant along the axis cannot reveal a period along it), the
    linear autocorrelation at lags along that axis (summed over the lines, by
    zero-padded FFT) is
    divided by the window's own autocorrelation and normalised to 1 at lag
    0 (the unbiased estimate of [1]_).  Every local maximum between
    ``min_period_px`` and ``max_fraction`` of the extent is a candidate; its
    peak is refined by a parabola through three samples [2]_ and it is
    scored by the mean autocorrelation at its multiples up to 3/4 of the
    extent (a half period — a harmonic of the pattern — matches only at
    every other multiple, so scores lower).  The shortest candidate scoring
    within 0.03 of the best wins, and its period is the least-squares fit
    through the origin of the sub-pixel peaks at its multiples.  The score
    is the axis's confidence: near 1 for a periodic surface, low (about 0.2)
    for a random one.  An axis along which the autocorrelation stays above
    0.9 is invariant along it (period 1).

    References
    ----------
    .. [1] J. S. Bendat and A. G. Piersol, *Random Data: Analysis and
       Measurement Procedures*, 4th ed., Wiley, 2010, §11.4 (correlation
       estimates via FFT with zero padding).
    .. [2] J. O. Smith, *Spectral Audio Signal Processing*, W3K, 2011,
       "Quadratic interpolation of spectral peaks".
    """
    h = np.asarray(height, dtype=np.float64)
    if h.ndim != 2:
        raise ValueError(f"height must have shape (H, W), got {h.shape}; pass a single-channel height map")
    H, W = h.shape
    if not 0.0 < max_fraction <= 1.0:
        raise ValueError(f"max_fraction must be in (0, 1], got {max_fraction}")
    if min_period_px < 2:
        raise ValueError(f"min_period_px must be at least 2, got {min_period_px}")
    if min(H, W) < 2 * min_period_px:
        raise ValueError(
            f"height of shape {h.shape} is too small for periods of at least {min_period_px} px; "
            "pass a larger crop or lower min_period_px"
        )
    valid = within_mask(np.isfinite(h), mask)
    if valid.sum() < 16:
        raise ValueError("height has fewer than 16 finite (masked) pixels; nothing to analyse")
    row_taper, col_taper = _taper(H), _taper(W)
    window = np.outer(row_taper, col_taper).astype(np.float32)
    separable: tuple[np.ndarray, np.ndarray] | None = (row_taper, col_taper)
    if not valid.all():
        window *= valid
        separable = None
    values = _detrend(np.where(valid, h, 0.0), window)
    periods, confidences = [], []
    for axis in (1, 0):
        # Extent of the sample along the axis, and how far lags still overlap enough to be measured.
        present = np.flatnonzero(valid.any(axis=1 - axis))
        n = int(present[-1] - present[0] + 1)
        r, overlap = _axis_autocorrelation(values, window, axis, separable)
        measurable = np.flatnonzero(overlap < _MIN_OVERLAP)
        limit = int(measurable[0]) - 1 if measurable.size else len(r) - 1
        period, conf = _axis_period(
            r,
            min_lag=int(math.ceil(min_period_px)),
            max_lag=min(limit, int(math.floor(max_fraction * n))),
            reach=min(limit, int(math.floor(_HARMONIC_REACH * n))),
        )
        periods.append(period)
        confidences.append(conf)
    confidence = min(confidences) if all(math.isfinite(p) for p in periods) else 0.0
    period_mm = None
    if pixel_size_mm is not None:
        period_mm = (periods[0] * float(pixel_size_mm), periods[1] * float(pixel_size_mm))
    return Repeat(
        period_px=(float(periods[0]), float(periods[1])),
        confidence=float(confidence),
        axis_confidence=(float(confidences[0]), float(confidences[1])),
        period_mm=period_mm,
    )


# --------------------------------------------------------------------------- tiles


def _axis_plan(
    period: float, extent: int, *, min_size: int, blend: int | None, max_residual: float
) -> tuple[int, int, float, int]:
    """(repeats, length, residual, blend) along one axis."""
    if blend is None:
        blend = int(np.clip(round(0.25 * period), 2, 64)) if period > 1.5 else 2
    blend = max(0, int(blend))
    usable = extent - blend
    n_max = int(math.floor(usable / period + 1e-9))
    if n_max < 1:
        raise ValueError(
            f"a period of {period:.2f} px plus a {blend} px blend margin does not fit in {extent} px; "
            "pass a larger image or a smaller blend_px"
        )
    n_min = min(n_max, max(1, int(math.ceil((min_size - 0.5) / period))))  # round(n * period) >= min_size
    counts = np.arange(n_min, n_max + 1)
    lengths = counts * period
    residuals = np.abs(lengths - np.round(lengths))
    # The shortest tile whose residual is small enough, else the least residual.
    ok = np.flatnonzero(residuals <= max_residual)
    pick = int(ok[0]) if ok.size else int(np.argmin(residuals))
    n = int(counts[pick])
    length = int(round(n * period))
    if length + blend > extent:  # rounding up past the edge: shorten the blend
        blend = extent - length
    return n, length, float(n * period - length), blend


def _pair_costs(guide: Mapping[str, np.ndarray], rows: slice, cols: slice, axis: int) -> np.ndarray | None:
    """Per neighbour pair along ``axis`` (columns for 1, rows for 0): how much the maps change across it.

    Each map's channel-summed absolute difference, averaged over the other
    axis within ``rows``/``cols`` and divided by its mean, summed over maps.
    """
    total = None
    for value in guide.values():
        block = np.asarray(value)[rows, cols].astype(np.float64)
        if block.ndim == 3:
            diff = np.abs(np.diff(block, axis=axis)).sum(axis=2)
        else:
            diff = np.abs(np.diff(block, axis=axis))
        finite = np.isfinite(diff)
        count = finite.sum(axis=1 - axis)
        sums = np.where(finite, diff, 0.0).sum(axis=1 - axis)
        if not count.any():
            continue
        scale = sums.sum() / count.sum()
        if not scale > 0:
            continue
        with np.errstate(invalid="ignore", divide="ignore"):
            profile = np.where(count > 0, sums / np.maximum(count, 1) / scale, np.inf)
        total = profile if total is None else total + profile
    return total


def _place(cost: np.ndarray | None, length: int, blend: int, extent: int, period: float) -> int:
    """Origin along one axis: centred, moved by up to half a period to put the wrap where the maps change least."""
    slack = extent - length - blend
    centre = slack // 2
    if cost is None or blend == 0 or not math.isfinite(period):
        return centre
    half = int(period // 2)
    origins = np.arange(max(0, centre - half), min(slack, centre + half) + 1)
    pairs = cost[origins + length - 1]  # the wrap: the tile's last sample and the one past it
    best = np.flatnonzero(pairs <= pairs.min() + 1e-9)
    return int(origins[best[np.argmin(np.abs(origins[best] - centre))]])


def plan_tile(
    shape: tuple[int, ...],
    repeat: Repeat | tuple[float, float],
    *,
    min_size_px: int = 256,
    blend_px: int | tuple[int, int] | None = None,
    max_residual_px: float = 0.1,
    min_confidence: float = RELIABLE_CONFIDENCE,
    guide: Mapping[str, np.ndarray] | np.ndarray | None = None,
) -> TilePlan:
    """Choose the crop of :func:`repeat_tile`: a whole number of repeats and a blend margin.

    Parameters
    ----------
    shape : tuple
        Shape of the maps, ``(H, W[, C])``.
    repeat : Repeat or (float, float)
        From :func:`find_repeat`, or periods (px, py) taken as certain.
    min_size_px : int
        Wanted least tile side, pixels: the fewest repeats reaching it are
        taken when the image has room, else as many as fit.
    blend_px : int or (int, int), optional
        Cross-fade width along x and y; default a quarter period (2–64 px).
        0 crops without blending.
    max_residual_px : float
        With a fractional period, the fewest repeats (from the least that
        reach ``min_size_px``) whose length is within this of a whole number
        of pixels; when none is, the count with the least residual.
    min_confidence : float
        A repeat less confident than this is not used: the tile is then the
        whole image less the blend margin (default an eighth of each side),
        made to wrap by the cross-fade alone.
    guide : mapping of str to ndarray or ndarray, optional
        Maps ``(H, W[, C])`` used to place the tile.  The crop is centred,
        then moved by up to half a period along each axis so that its wrap
        boundary falls where the maps change least between neighbours (a
        repeat's phase is free: any start holds the same whole repeats).
        There a fractional period's sub-pixel residual, or a sample not
        quite periodic, leaves the least visible seam.  Without a guide the
        crop is centred.

    Returns
    -------
    TilePlan
    """
    if len(shape) < 2:
        raise ValueError(f"shape must be (H, W[, C]), got {shape}")
    H, W = int(shape[0]), int(shape[1])
    periods: tuple[float, ...]
    if isinstance(repeat, Repeat):
        periods = repeat.period_px
        usable = repeat.confidence >= min_confidence and all(math.isfinite(p) and p > 0 for p in periods)
    else:
        periods = tuple(float(v) for v in repeat)
        if len(periods) != 2:
            raise ValueError(f"repeat must be a Repeat or a pair (px, py), got {repeat!r}")
        usable = all(math.isfinite(p) and p > 0 for p in periods)
    # np.isscalar does not narrow, hence the casts.
    blends: tuple[int | None, ...]
    if blend_px is None or np.isscalar(blend_px):
        blends = (cast("int | None", blend_px),) * 2
    else:
        blends = tuple(cast("tuple[int, int]", blend_px))
    if not usable:
        plans = []
        for extent, blend in zip((W, H), blends, strict=True):
            b = max(2, extent // 8) if blend is None else int(blend)
            if extent - b < 2:
                raise ValueError(f"an extent of {extent} px leaves no tile beside a {b} px blend margin")
            plans.append((1, extent - b, 0.0, b))
        periods = (math.nan, math.nan)
    else:
        plans = [
            _axis_plan(p, extent, min_size=int(min_size_px), blend=b, max_residual=float(max_residual_px))
            for p, extent, b in zip(periods, (W, H), blends, strict=True)
        ]
    (nx, lx, rx, bx), (ny, ly, ry, by) = plans
    r0 = (H - ly - by) // 2
    c0 = (W - lx - bx) // 2
    if guide is not None:
        if not isinstance(guide, Mapping):
            guide = {"guide": guide}
        for key, value in guide.items():
            if np.shape(value)[:2] != (H, W):
                raise ValueError(f"guide {key!r} has shape {np.shape(value)} but the maps are {(H, W)}")
        cost = _pair_costs(guide, slice(r0, r0 + ly + by), slice(None), axis=1)
        c0 = _place(cost, lx, bx, W, periods[0])
        cost = _pair_costs(guide, slice(None), slice(c0, c0 + lx + bx), axis=0)
        r0 = _place(cost, ly, by, H, periods[1])
    return TilePlan(
        origin=(r0, c0), size_px=(lx, ly), repeats=(nx, ny), residual_px=(rx, ry), blend_px=(bx, by),
        fallback=not usable,
    )


def _cross_fade(block: np.ndarray, length: int, blend: int, axis: int) -> np.ndarray:
    """First ``length`` samples of ``block`` along ``axis``, its first ``blend`` faded from the margin beyond.

    ``block`` holds ``length + blend`` samples along ``axis``.  Sample 0 of
    the result is the sample just past the tile (so the wrap from the last
    sample to the first is a real neighbour pair), easing back to the tile's
    own content by sample ``blend``.
    """
    tile = np.take(block, np.arange(length), axis=axis).copy()
    if blend == 0:
        return tile
    margin = np.take(block, np.arange(length, length + blend), axis=axis)
    head = np.take(tile, np.arange(blend), axis=axis)
    w = 0.5 + 0.5 * np.cos(np.pi * np.arange(blend) / blend)  # 1 at the wrap, -> 0
    shape = [1] * block.ndim
    shape[axis] = blend
    w = w.reshape(shape)
    index = [slice(None)] * block.ndim
    index[axis] = slice(0, blend)
    tile[tuple(index)] = w * margin + (1.0 - w) * head
    return tile


def repeat_tile(
    maps: Mapping[str, np.ndarray],
    repeat: Repeat | tuple[float, float],
    *,
    min_size_px: int = 256,
    blend_px: int | tuple[int, int] | None = None,
    max_residual_px: float = 0.1,
    min_confidence: float = RELIABLE_CONFIDENCE,
) -> dict[str, np.ndarray]:
    """Crop a sample's maps to a seamless repeat tile.

    Parameters
    ----------
    maps : mapping of str to ndarray, each shape (H, W) or (H, W, C)
        The sample's maps (albedo, normal, height, gloss, ...), all of the
        same (H, W); float or integer.  ``"normal"`` (or ``"normals"``)
        holds unit vectors and is renormalised after blending.
    repeat : Repeat or (float, float)
        From :func:`find_repeat`, or periods (px, py).
    min_size_px, blend_px, max_residual_px, min_confidence
        See :func:`plan_tile`.  The plan used — origin, repeats, residual —
        is ``plan_tile(shape, repeat, ..., guide=maps)`` with the same
        options.

    Returns
    -------
    dict of str to ndarray
        The same keys, each ``(h, w[, C])`` with ``(w, h) = plan.size_px``,
        of the input's dtype.

    Notes
    -----
    The crop holds a whole number of repeats (to the plan's residual), sits
    near the centre with its wrap boundary where the maps change least
    between neighbours (``guide`` of :func:`plan_tile`), and is read with a
    margin of ``blend_px`` beyond its right and bottom edges.
    Along x then y, the margin is cross-faded (raised-cosine weights) onto
    the tile's first columns/rows: the first column becomes the one just past
    the tile, so the wrap from the last column to the first is a real pair of
    neighbours, and the fade hides whatever mismatch a fractional period or
    a not-quite-periodic sample leaves — the "cross-fade" seam removal of
    texture tiling (e.g. [1]_).  With an exactly periodic sample the margin
    equals the tile's first columns and the blend changes nothing.  Integer
    maps are blended in float and rounded back (clipped to their type);
    boolean maps are blended and thresholded at 0.5.  NaN (outside a mask)
    propagates: crop inside the sample.

    References
    ----------
    .. [1] P. Burt and E. Adelson, "A multiresolution spline with application
       to image mosaics", ACM Trans. Graphics 2(4):217-236, 1983 (blending
       across a seam).
    """
    if not maps:
        raise ValueError("maps is empty; pass at least one map, e.g. {'height': height}")
    shapes = {key: np.shape(value)[:2] for key, value in maps.items()}
    first = next(iter(shapes.values()))
    for key, value in maps.items():
        if np.ndim(value) not in (2, 3):
            raise ValueError(f"map {key!r} has shape {np.shape(value)}; maps must be (H, W) or (H, W, C)")
        if shapes[key] != first:
            raise ValueError(
                f"map {key!r} is {shapes[key]} but the others are {first}; give every map the same (H, W)"
            )
    plan = plan_tile(
        first, repeat, min_size_px=min_size_px, blend_px=blend_px,
        max_residual_px=max_residual_px, min_confidence=min_confidence, guide=maps,
    )
    r0, c0 = plan.origin
    (lx, ly), (bx, by) = plan.size_px, plan.blend_px
    out: dict[str, np.ndarray] = {}
    for key, value in maps.items():
        source = np.asarray(value)
        block = source[r0 : r0 + ly + by, c0 : c0 + lx + bx].astype(np.float64)
        tile = _cross_fade(block, lx, bx, axis=1)
        tile = _cross_fade(tile, ly, by, axis=0)
        if key in _NORMAL_KEYS and tile.ndim == 3:
            with np.errstate(invalid="ignore", divide="ignore"):
                tile = tile / np.linalg.norm(tile, axis=2, keepdims=True)
        if source.dtype == bool:
            tile = tile >= 0.5
        elif source.dtype.kind in "iu":
            info = np.iinfo(source.dtype)
            tile = np.clip(np.rint(tile), info.min, info.max)
        out[key] = np.ascontiguousarray(tile.astype(source.dtype))
    return out


def seam_score(tile: np.ndarray) -> float:
    """How visible a tile's wrap-around seam is: ≈ 1 seamless, ≫ 1 a seam.

    Parameters
    ----------
    tile : ndarray, shape (H, W) or (H, W, C)
        A tile meant to repeat (NaN samples are ignored).

    Returns
    -------
    float
        The worse of the two axes' ratios of the mean absolute difference
        across the wrap boundary (last column against first; last row
        against first) to the mean absolute difference between adjacent
        interior columns (rows).  A seamless tile's wrap pair is one more
        pair of neighbours, so its ratio is about 1 (it varies with the
        pattern's phase at the boundary, typically 0.5–1.5); a seam is a
        jump, typically several times the neighbour differences.  NaN for a
        constant tile.
    """
    t = np.asarray(tile, dtype=np.float64)
    if t.ndim not in (2, 3) or t.shape[0] < 3 or t.shape[1] < 3:
        raise ValueError(f"tile must have shape (H, W) or (H, W, C) with H, W >= 3, got {t.shape}")
    ratios = []
    for axis in (1, 0):
        wrap = np.abs(np.take(t, 0, axis=axis) - np.take(t, -1, axis=axis))
        inner = np.abs(np.diff(t, axis=axis))
        reference = np.nanmean(inner)
        ratios.append(np.nanmean(wrap) / reference if reference > 0 else math.nan)
    return float(np.nanmax(ratios)) if not all(math.isnan(r) for r in ratios) else math.nan
