"""Finding chrome spheres and their highlights in photographs.

Arrays in, arrays out; no file input or output.  The calibration job
(:mod:`selvedge.capture.calibrate`) finds the spheres and highlights here
and turns the highlights into lights with
:mod:`selvedge.capture.calibration`.  Image positions are ``(x, y)`` =
(column, row) with the top-left pixel's centre at (0, 0), as image viewers
show them; circles are ``(cx, cy, r)`` in those pixels.

The method.  Against the swatch's smooth background (vignetting, light
fall-off: a robust quadratic surface per photograph) a sphere stands out in
every photograph, dark or bright, mirror or matte: the RMS over the
photographs of the relative deviation from the background
(:func:`deviation_image`) shows it as a round blob (:func:`find_spheres`).
Its outline is the outermost strong edge along rays from the blob's centre,
located to a fraction of a pixel and fitted with a robust circle
(:func:`refine_circle`, :func:`fit_circle`).  A mirror sphere photographed
under one light shows it as a small bright blob; the highlight is that
blob's sub-pixel, intensity-weighted centroid (:func:`find_highlight`).

References
----------
R. Halíř and J. Flusser, "Numerically stable direct least squares fitting
of ellipses", 1998, and I. Kåsa, "A circle fitting procedure and its error
analysis", IEEE Trans. Instrum. Meas. 25, 1976.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage, optimize

#: Highlights fainter than this (linear, fraction of full scale) above the sphere's median are missing.
MIN_HIGHLIGHT_CONTRAST = 0.02
#: Highlights are searched for inside this fraction of the sphere's radius (its rim is unreliable).
HIGHLIGHT_SEARCH = 0.93
#: Bright blobs less round than this (after undoing the sphere's foreshortening) are edges, not lights.
MIN_ROUNDNESS = 0.3


# --------------------------------------------------------------------------- spheres in images


@dataclass(frozen=True)
class CircleFit:
    """A sphere's outline refined on the image: circle, the edge points used, and fit quality."""

    circle: tuple[float, float, float]
    edge_points: np.ndarray  # (M, 2) image (x, y) of silhouette points used in the fit
    rms: float  # px, distance of those points to the circle
    inliers: float  # fraction of rays whose edge fitted


def fit_circle(points: np.ndarray, *, iterations: int = 4) -> tuple[tuple[float, float, float], np.ndarray, float]:
    """Robust least-squares circle through points (N, 2).

    Kåsa's algebraic fit, outliers beyond 3 robust standard deviations
    dropped and refitted, then the geometric fit (distances to the circle)
    by Levenberg-Marquardt from it.

    Returns
    -------
    circle : (cx, cy, r)
    inliers : ndarray of bool, shape (N,)
    rms : float
        Root mean square distance of the inliers to the circle.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise ValueError(f"a circle needs at least 3 points of shape (N, 2), got {pts.shape}")
    keep = np.ones(len(pts), bool)
    cx = cy = r = 0.0
    for _ in range(iterations):
        p = pts[keep]
        if len(p) < 3:
            break
        A = np.column_stack([p[:, 0], p[:, 1], np.ones(len(p))])
        sol, *_ = np.linalg.lstsq(A, (p * p).sum(axis=1), rcond=None)
        cx, cy = sol[0] / 2.0, sol[1] / 2.0
        r = math.sqrt(max(sol[2] + cx * cx + cy * cy, 1e-12))
        resid = np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) - r
        scale = 1.4826 * np.median(np.abs(resid[keep] - np.median(resid[keep])))
        new = np.abs(resid) <= max(3.0 * scale, 0.25)
        if new.sum() < 3 or np.array_equal(new, keep):
            keep = new if new.sum() >= 3 else keep
            break
        keep = new
    p = pts[keep]

    def residual(c):
        return np.hypot(p[:, 0] - c[0], p[:, 1] - c[1]) - c[2]

    sol = optimize.least_squares(residual, [cx, cy, r], method="lm")
    cx, cy, r = (float(v) for v in sol.x)
    rms = float(np.sqrt(np.mean(residual(sol.x) ** 2)))
    return (cx, cy, abs(r)), keep, rms


def _outermost_edges(
    image: np.ndarray, circle, inner: float, outer: float, rays: int, step: float = 0.25
) -> tuple[np.ndarray, np.ndarray]:
    """Along ``rays`` rays from the circle's centre, the outermost strong edge between inner·r and outer·r.

    Returns edge points (M, 2) image (x, y) and the ray indices that had one.
    """
    cx, cy, r = circle
    radii = np.arange(inner * r, outer * r + step, step, dtype=np.float64)
    phi = np.linspace(0.0, 2.0 * np.pi, rays, endpoint=False)
    cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
    map_x = (cx + radii[None, :] * cos).astype(np.float32)
    map_y = (cy - radii[None, :] * sin).astype(np.float32)
    profiles = cv2.remap(
        np.ascontiguousarray(image, dtype=np.float32), map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    ).astype(np.float64)
    smooth = ndimage.gaussian_filter1d(profiles, sigma=0.6 / step, axis=1, mode="nearest")
    grad = np.abs(np.gradient(smooth, step, axis=1))
    peak = grad.max(axis=1, keepdims=True)
    is_max = np.zeros_like(grad, bool)
    is_max[:, 1:-1] = (grad[:, 1:-1] >= grad[:, :-2]) & (grad[:, 1:-1] > grad[:, 2:])
    strong = is_max & (grad >= 0.3 * peak) & (peak > 0)
    has = strong.any(axis=1)
    # The outermost strong maximum of each ray.
    last = grad.shape[1] - 1 - np.argmax(strong[:, ::-1], axis=1)
    j = np.clip(last, 1, grad.shape[1] - 2)
    idx = np.arange(rays)
    g0, g1, g2 = grad[idx, j - 1], grad[idx, j], grad[idx, j + 1]
    denom = g0 - 2.0 * g1 + g2
    offset = np.where(np.abs(denom) > 1e-12, 0.5 * (g0 - g2) / np.where(np.abs(denom) > 1e-12, denom, 1.0), 0.0)
    rho = radii[j] + np.clip(offset, -1.0, 1.0) * step
    # Edges must be real: above noise relative to the profile's span.
    span = profiles.max(axis=1) - profiles.min(axis=1)
    has &= span > 1e-4
    pts = np.stack([cx + rho * cos[:, 0], cy - rho * sin[:, 0]], axis=1)
    return pts[has], idx[has]


def refine_circle(
    image: np.ndarray,
    circle: tuple[float, float, float],
    *,
    search: tuple[float, float] = (0.8, 1.6),
    rays: int = 720,
) -> CircleFit:
    """Sub-pixel outline of a sphere from a first guess.

    Along rays from the guessed centre, the outermost strong intensity edge
    (either polarity: a dark mirror on a bright swatch or the reverse)
    between ``search[0]·r`` and ``search[1]·r`` is located to a fraction of
    a pixel; a robust circle fit follows, then a second, narrow pass around
    that circle.  The outermost edge is the silhouette even when the sphere
    shows reflections with edges of their own inside it.

    Parameters
    ----------
    image : ndarray, shape (H, W)
        Linear intensity (e.g. the median over the photographs, so no
        highlight remains), float.
    circle : (cx, cy, r)
        First guess, image pixels.
    search : (inner, outer)
        Radial search range, fractions of the guessed radius.
    rays : int

    Returns
    -------
    CircleFit

    Raises
    ------
    ValueError
        Too few edges found to fit a circle (no sphere there).
    """
    img = np.asarray(image)
    if img.ndim != 2:
        raise ValueError(f"refine_circle needs a (H, W) intensity image, got shape {img.shape}")
    cx, cy, r = (float(v) for v in circle)
    if not r > 1:
        raise ValueError(f"circle radius must be more than a pixel, got {r}")
    total = 0
    pts = np.zeros((0, 2))
    rms = float("inf")
    keep = np.zeros(0, bool)
    for inner, outer in (search, (0.94, 1.06), (0.97, 1.03)):
        pts, _ = _outermost_edges(img, (cx, cy, r), inner, outer, rays)
        total = rays
        if len(pts) < max(12, rays // 10):
            raise ValueError(f"no sphere outline found around ({cx:.0f}, {cy:.0f}) with radius {r:.0f} px")
        (cx, cy, r), keep, rms = fit_circle(pts)
    return CircleFit((cx, cy, r), pts[keep], rms, float(keep.sum()) / total)


class _Quadratic:
    """Robust quadratic surfaces fitted to the same sample pixels of several images."""

    def __init__(self, shape: tuple[int, int], where: np.ndarray, samples: int = 20000) -> None:
        h, w = shape
        ys, xs = np.nonzero(where)
        step = max(1, len(ys) // samples)
        self.ys, self.xs = ys[::step], xs[::step]
        scale = float(max(h, w))
        X, Y = (self.xs - w / 2) / scale, (self.ys - h / 2) / scale
        self.A = np.column_stack([np.ones_like(X), X, Y, X * X, X * Y, Y * Y])
        self.X = ((np.arange(w) - w / 2) / scale).astype(np.float32)
        self.Y = ((np.arange(h) - h / 2) / scale).astype(np.float32)

    def fit(self, image: np.ndarray, iterations: int = 5) -> np.ndarray:
        """(h, w) float32 background of one image."""
        if len(self.ys) < 12:
            return np.full((len(self.Y), len(self.X)), float(np.median(image)), np.float32)
        b = image[self.ys, self.xs].astype(np.float64)
        spread = 1.4826 * np.median(np.abs(b - np.median(b))) + 1e-9
        keep = np.abs(b - np.median(b)) <= 3.0 * spread
        if keep.sum() < 12:
            keep = np.ones(len(b), bool)
        c = np.zeros(6)
        for _ in range(iterations):
            c, *_ = np.linalg.lstsq(self.A[keep], b[keep], rcond=None)
            resid = b - self.A @ c
            sigma = 1.4826 * np.median(np.abs(resid[keep])) + 1e-9
            new = np.abs(resid) <= 3.0 * sigma + 1e-6 * abs(c[0])
            if new.sum() < 12 or np.array_equal(new, keep):
                break
            keep = new
        X, Y = self.X, self.Y
        rows = (c[0] + c[2] * Y + c[5] * Y * Y).astype(np.float32)
        cols = (c[1] * X + c[3] * X * X).astype(np.float32)
        out = np.multiply.outer(np.float32(c[4]) * Y, X)
        out += rows[:, None]
        out += cols[None, :]
        return out


def fit_background(image: np.ndarray, where: np.ndarray, *, iterations: int = 5, samples: int = 20000) -> np.ndarray:
    """A smooth background (vignetting, light fall-off): a quadratic surface fitted robustly to some pixels.

    The fit starts from the pixels whose value is within 3 robust standard
    deviations of the median (so a sphere covering part of ``where`` does
    not pull it) and drops outliers beyond 3 robust standard deviations of
    the residual on each iteration.

    Parameters
    ----------
    image : ndarray, shape (h, w)
    where : ndarray of bool, shape (h, w)
        Pixels that are mostly background (e.g. a band along the frame's border).
    iterations, samples : int
        Refits, and the most pixels used (evenly subsampled).

    Returns
    -------
    background : ndarray, shape (h, w), float32
    """
    return _Quadratic(image.shape, where, samples).fit(image, iterations)


def deviation_image(images: np.ndarray, where: np.ndarray) -> np.ndarray:
    """How far each pixel is from the swatch's background: RMS over photographs of ``(I_k − B_k) / B_k``.

    ``B_k`` is each photograph's :func:`fit_background` on ``where``.  The
    swatch plane follows its background in every photograph (≈ 0); a sphere
    does not, whether it is dark or bright, mirror or matte.  The result is
    linear in a pixel's coverage by the sphere, so its outline's
    steepest-gradient points are unbiased.

    Parameters
    ----------
    images : ndarray, shape (K, h, w) or (h, w)
        Linear intensities.
    where : ndarray of bool, shape (h, w)
        Pixels that are mostly background.

    Returns
    -------
    deviation : ndarray, shape (h, w), float32
    """
    stack = np.asarray(images, dtype=np.float32)
    if stack.ndim == 2:
        stack = stack[None]
    if stack.ndim != 3 or stack.shape[1:] != where.shape:
        raise ValueError(f"images must be (K, h, w) with where (h, w); got {stack.shape} and {where.shape}")
    model = _Quadratic(stack.shape[1:], where)
    total = np.zeros(stack.shape[1:], np.float32)
    for image in stack:
        background = model.fit(image)
        level = max(float(np.median(np.abs(background[:: max(1, len(background) // 64)]))), 1e-6)
        np.maximum(background, np.float32(0.05 * level), out=background)
        r = image - background
        r /= background
        r *= r
        total += r
    total *= np.float32(1.0 / len(stack))
    return np.sqrt(total)


def border_band(shape: tuple[int, int], fraction: float = 0.05) -> np.ndarray:
    """(h, w) bool: a band along the frame's edges, ``fraction`` of the smaller side wide (at least 3 px)."""
    h, w = shape
    band = max(3, int(fraction * min(h, w)))
    mask = np.zeros((h, w), bool)
    mask[:band] = mask[-band:] = True
    mask[:, :band] = mask[:, -band:] = True
    return mask


@dataclass(frozen=True)
class SphereCandidates:
    """Round blobs found in an overview image: complete ones and ones cut by the frame."""

    circles: list[tuple[float, float, float]]
    cut: list[tuple[float, float, float]]


def find_spheres(images: np.ndarray, *, min_radius: float = 6.0, relative_size: float = 0.4) -> SphereCandidates:
    """Find spheres in overview images (e.g. downsampled calibration photographs).

    Pixels whose :func:`deviation_image` from the swatch's background (fitted
    on a band along the frame's border) exceeds Otsu's threshold (and 6 %)
    form blobs; blobs whose filled outline is round and covers most of its
    enclosing circle are spheres.  Blobs touching the frame's edge whose
    visible outline is a circular arc are reported as ``cut``.

    Parameters
    ----------
    images : ndarray, shape (K, h, w) or (h, w)
        Linear intensity, float: one per light.
    min_radius : float
        Smallest sphere, pixels.
    relative_size : float
        Drop round blobs smaller than this fraction of the largest one's radius.

    Returns
    -------
    SphereCandidates
        Circles ``(cx, cy, r)`` largest first, in the overview's pixels.
    """
    stack = np.asarray(images, dtype=np.float32)
    if stack.ndim == 2:
        stack = stack[None]
    if stack.ndim != 3:
        raise ValueError(f"find_spheres needs (K, h, w) or (h, w) intensity images, got shape {stack.shape}")
    h, w = stack.shape[1:]
    smooth = np.stack([cv2.GaussianBlur(im, (0, 0), 1.0) for im in stack])
    dev = deviation_image(smooth, border_band((h, w)))
    top = float(np.percentile(dev, 99.9))
    if not top > 0.06:
        return SphereCandidates([], [])
    scaled = np.clip(dev / top * 255.0, 0, 255).astype(np.uint8)
    otsu, _ = cv2.threshold(scaled, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    thr = max(otsu, 255.0 * 0.06 / top)  # at least 6 % from the background
    mask: np.ndarray = (scaled > thr).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    found: list[tuple[float, float, float]] = []
    cut: list[tuple[float, float, float]] = []
    for contour in contours:
        if len(contour) < 12:
            continue
        (cx, cy), r = cv2.minEnclosingCircle(contour)
        if r < min_radius:
            continue
        pts = contour[:, 0, :].astype(np.float64)
        x0, y0, bw, bh = cv2.boundingRect(contour)
        touches = x0 <= 1 or y0 <= 1 or x0 + bw >= w - 1 or y0 + bh >= h - 1
        if touches:
            inside = (pts[:, 0] > 2) & (pts[:, 0] < w - 3) & (pts[:, 1] > 2) & (pts[:, 1] < h - 3)
            arc = pts[inside]
            if len(arc) < 20:
                continue
            (ax, ay, ar), keep, rms = fit_circle(arc)
            angles = np.arctan2(arc[keep, 1] - ay, arc[keep, 0] - ax)
            spread = np.ptp(np.unwrap(np.sort(angles)))
            if ar >= min_radius and rms < 0.05 * ar + 1.0 and keep.mean() > 0.8 and spread > np.pi / 2:
                if ax - ar < 0 or ay - ar < 0 or ax + ar > w - 1 or ay + ar > h - 1:
                    cut.append((ax, ay, ar))
            continue
        area = cv2.contourArea(contour)
        hull = cv2.contourArea(cv2.convexHull(contour))
        if area < 0.7 * math.pi * r * r or hull <= 0 or area / hull < 0.9:
            continue
        # Refine the blob's circle from its outline (the enclosing circle is pulled out by bumps).
        (fx, fy, fr), keep, rms = fit_circle(pts)
        if rms > 0.08 * fr + 1.0:
            continue
        found.append((fx, fy, fr))
    found.sort(key=lambda c: -c[2])
    if found:
        biggest = found[0][2]
        found = [c for c in found if c[2] >= relative_size * biggest]
        cut = [c for c in cut if c[2] >= relative_size * biggest]
    return SphereCandidates(found, cut)


def circles_from_mask(mask: np.ndarray, *, min_radius: float = 4.0) -> list[tuple[float, float, float]]:
    """Circles (cx, cy, r) of the connected regions of a sphere mask (H, W) bool, largest first.

    Centre from the region's centroid, radius from its area (``√(A/π)``).
    """
    m = np.asarray(mask).astype(np.uint8)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(m, connectivity=8)
    circles = []
    for i in range(1, count):
        area = float(stats[i, cv2.CC_STAT_AREA])
        r = math.sqrt(area / math.pi)
        if r >= min_radius:
            circles.append((float(centroids[i, 0]), float(centroids[i, 1]), r))
    circles.sort(key=lambda c: -c[2])
    return circles


# --------------------------------------------------------------------------- highlights


@dataclass(frozen=True)
class Highlight:
    """The specular highlight of one light on one sphere.

    ``x, y`` image pixels of the intensity-weighted centroid; ``peak`` and
    ``contrast`` (peak − the sphere's median) linear; ``area`` px;
    ``roundness`` in [0, 1] (1: round once the sphere's foreshortening is
    undone); ``second`` the brightest other blob's contrast relative to
    this one (0: none); ``saturated`` clipped pixels in the blob.
    """

    found: bool
    x: float = float("nan")
    y: float = float("nan")
    peak: float = 0.0
    contrast: float = 0.0
    area: int = 0
    roundness: float = 0.0
    second: float = 0.0
    saturated: int = 0
    disc_fraction: float = 0.0


def sphere_disc(shape: tuple[int, int], circle: tuple[float, float, float], fraction: float = HIGHLIGHT_SEARCH) -> np.ndarray:
    """(h, w) bool: pixels within ``fraction`` of the circle's radius (the highlight search area)."""
    h, w = shape
    cx, cy, r = circle
    dy = (np.arange(h) - cy)[:, None] ** 2
    dx = (np.arange(w) - cx)[None, :] ** 2
    return (dx + dy) < (fraction * r) ** 2


def find_highlight(
    luma: np.ndarray,
    circle: tuple[float, float, float],
    *,
    clipped: np.ndarray | None = None,
    offset: tuple[int, int] = (0, 0),
    disc: np.ndarray | None = None,
) -> Highlight:
    """Locate the specular highlight on a mirror sphere to a fraction of a pixel.

    The strongest compact bright spot inside ``HIGHLIGHT_SEARCH`` of the
    radius (the maximum of a difference of Gaussians, so broad glows such as
    the lit swatch reflected near the rim do not compete) seeds a blob:
    pixels above the local background plus a quarter of the peak contrast,
    connected to it.  Its centroid weighted by the intensity above the local
    background (the median of a ring around it) is the highlight.  A clipped
    highlight is a plateau: its centroid is still accurate while the plateau
    is round.  Other compact spots are reported through ``second``.

    Parameters
    ----------
    luma : ndarray, shape (h, w)
        Linear intensity of a crop around the sphere, float.
    circle : (cx, cy, r)
        The sphere in the crop's pixels.
    clipped : ndarray of bool, shape (h, w), optional
        Pixels at the sensor's full scale in any channel.
    offset : (x0, y0)
        The crop's top-left pixel in the full image; added to the result.
    disc : ndarray of bool, shape (h, w), optional
        :func:`sphere_disc` of the crop, when several lights share it.

    Returns
    -------
    Highlight
    """
    L = np.ascontiguousarray(luma, dtype=np.float32)
    if L.ndim != 2:
        raise ValueError(f"find_highlight needs a (h, w) intensity crop, got shape {L.shape}")
    h, w = L.shape
    cx, cy, r = circle
    if disc is None:
        disc = sphere_disc((h, w), circle)
    if disc.shape != (h, w):
        raise ValueError(f"disc must have the crop's shape {(h, w)}, got {disc.shape}")
    if not disc.any():
        return Highlight(False)
    sample = L[::3, ::3][disc[::3, ::3]]
    if sample.size < 16:
        sample = L[disc]
    median = float(np.median(sample))
    noise = 1.4826 * float(np.median(np.abs(sample - median)))
    smooth = cv2.GaussianBlur(L, (0, 0), 1.0)
    size = 2 * max(4, int(0.04 * r)) + 1
    dog = smooth - cv2.blur(smooth, (size, size), borderType=cv2.BORDER_REFLECT)
    dog[~disc] = -np.inf
    iy, ix = (int(v) for v in np.unravel_index(int(np.argmax(dog)), dog.shape))
    strength = float(dog[iy, ix])
    # The local background: the median of the search area near the seed.
    half = size + 8
    ys, ye = max(0, iy - half), min(h, iy + half + 1)
    xs, xe = max(0, ix - half), min(w, ix + half + 1)
    box = L[ys:ye, xs:xe][disc[ys:ye, xs:xe]]
    local = float(np.median(box)) if box.size else median
    peak = float(L[max(0, iy - 2) : iy + 3, max(0, ix - 2) : ix + 3].max())
    contrast = peak - local
    if contrast < max(MIN_HIGHLIGHT_CONTRAST, 8.0 * noise) or not strength > 0:
        return Highlight(False, peak=peak, contrast=contrast)
    blob = None
    for _ in range(2):  # threshold, then again with the background measured around the blob found
        above = ((L[ys:ye, xs:xe] > local + 0.25 * contrast) & disc[ys:ye, xs:xe]).astype(np.uint8)
        count, labels = cv2.connectedComponents(above, connectivity=8)
        main = labels[iy - ys, ix - xs]
        if main == 0:
            near = labels[max(0, iy - ys - 2) : iy - ys + 3, max(0, ix - xs - 2) : ix - xs + 3]
            main = int(near.max())
            if main == 0:
                return Highlight(False, peak=peak, contrast=contrast)
        blob = labels == main
        bys, bxs = np.nonzero(blob)
        touches = bys.min() == 0 or bxs.min() == 0 or bys.max() == blob.shape[0] - 1 or bxs.max() == blob.shape[1] - 1
        if touches and (ys > 0 or xs > 0 or ye < h or xe < w):
            # A large (saturated) highlight: widen the window around it and start again.
            half = 2 * half + int(max(np.ptp(bys), np.ptp(bxs)))
            ys, ye = max(0, iy - half), min(h, iy + half + 1)
            xs, xe = max(0, ix - half), min(w, ix + half + 1)
            continue
        guard = cv2.dilate(blob.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
        ring = ~guard & disc[ys:ye, xs:xe]
        if ring.sum() >= 8:
            local = float(np.median(L[ys:ye, xs:xe][ring]))
            contrast = peak - local
    assert blob is not None
    sub = L[ys:ye, xs:xe]
    support = cv2.dilate(blob.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool) & disc[ys:ye, xs:xe]
    weights = np.where(support, np.maximum(sub - local, 0.0), 0.0).astype(np.float64)
    total = weights.sum()
    if not total > 0:
        return Highlight(False, peak=peak, contrast=contrast)
    gy, gx = np.mgrid[ys:ye, xs:xe]
    mx = float((weights * gx).sum() / total)
    my = float((weights * gy).sum() / total)
    # Second moments in the sphere's radial/tangential frame; the radial one is foreshortened by n_z.
    dx, dy = gx - mx, gy - my
    radial = np.array([mx - cx, my - cy])
    rn = float(np.linalg.norm(radial))
    u = radial / rn if rn > 1e-9 else np.array([1.0, 0.0])
    pr = dx * u[0] + dy * u[1]
    pt = -dx * u[1] + dy * u[0]
    var_r = float((weights * pr * pr).sum() / total) + 1.0 / 12
    var_t = float((weights * pt * pt).sum() / total) + 1.0 / 12
    nz = math.sqrt(max(1.0 - (rn / r) ** 2, 0.05**2))
    ratio = math.sqrt(var_r / var_t) / nz
    roundness = min(ratio, 1.0 / ratio)
    area = int(blob.sum())
    disc_fraction = area / (math.pi * (HIGHLIGHT_SEARCH * r) ** 2)
    if roundness < MIN_ROUNDNESS or disc_fraction > 0.1:
        # A long bright edge (the lit swatch seen in the mirror meeting the dark room), not a light.
        return Highlight(False, peak=peak, contrast=contrast, area=area, roundness=float(roundness))
    # Other compact spots anywhere on the sphere: maxima of the difference of Gaussians away from this one.
    others = dog > 0.3 * strength
    cut = cv2.dilate(blob.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    others[ys:ye, xs:xe] &= ~cut
    second = 0.0
    if others.any():
        count, labels, stats, _ = cv2.connectedComponentsWithStats(others.astype(np.uint8), connectivity=8)
        areas = stats[1:, cv2.CC_STAT_AREA]
        sides = np.maximum(stats[1:, cv2.CC_STAT_WIDTH], stats[1:, cv2.CC_STAT_HEIGHT])
        thin = np.minimum(stats[1:, cv2.CC_STAT_WIDTH], stats[1:, cv2.CC_STAT_HEIGHT])
        # Spots, not edges: small, filling their box, not much longer than wide.
        compact = np.flatnonzero(
            (areas >= 2) & (areas <= max(4 * area, 50)) & (sides <= 3 * thin + 2) & (areas >= 0.3 * sides * thin)
        ) + 1
        if len(compact):
            best = ndimage.maximum(dog, labels, index=compact)
            second = float(np.max(best)) / strength
    saturated = 0
    if clipped is not None:
        saturated = int(clipped[ys:ye, xs:xe][blob].sum())
    return Highlight(
        True,
        x=mx + offset[0],
        y=my + offset[1],
        peak=peak,
        contrast=contrast,
        area=area,
        roundness=float(roundness),
        second=float(second),
        saturated=saturated,
        disc_fraction=disc_fraction,
    )
