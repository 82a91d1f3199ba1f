"""Light calibration numerics: chrome-sphere highlights, near-light triangulation, intensities, flat fields.

Arrays in, arrays out; no file input or output (that is
:mod:`selvedge.capture.calibfile`).

Coordinates.  *Image* positions are ``(x, y)`` = (column, row) with the
top-left pixel's centre at (0, 0), as image viewers show them; circles are
``(cx, cy, r)`` in those pixels.  The *capture frame* (see
:mod:`selvedge.capture.lights`) has its origin at the image centre on the
swatch plane z = 0, x right, y to the image's top, z toward the camera,
in mm: pixel (x, y) of an (H, W) image is at
``((x - (W - 1) / 2) · s, ((H - 1) / 2 - y) · s, 0)`` for pixel size s.

The method.  A mirror sphere photographed under one light shows it as a
small bright blob; at the blob's sub-pixel, intensity-weighted centroid the
sphere's normal n bisects the view vector v and the light direction, so
``l = 2 (n·v) n − v``.  With an orthographic camera v = ẑ and
``n = ((x − cx) / r, −(y − cy) / r, √(1 − …))`` (y up); with a pinhole
camera at height D the highlight's 3D point is where its pixel's ray meets
the sphere and v points from it to the camera.  Spheres at several places
give several rays ``P + t l`` per light; their least-squares closest point
is the light's position.

References
----------
P. Debevec, "Rendering synthetic objects into real scenes", SIGGRAPH 1998
(mirror-ball light probes); W. Zhou and C. Kambhamettu, "Estimation of
illuminant direction and intensity of multiple light sources", ECCV 2002;
J. Ackermann, S. Fuhrmann and M. Goesele, "Geometric point light source
calibration", Vision, Modeling and Visualization 2013 (ray triangulation
with several mirror spheres); Y. Quéau et al., "LED-based photometric
stereo: modeling, calibration and numerical solution", J. Math. Imaging
Vision 60, 2018 (intensities and flat fields from a white card);
R. Halíř and J. Flusser, "Numerically stable direct least squares fitting
of ellipses", 1998, and I. Kåsa, "A circle fitting procedure and its error
analysis", IEEE Trans. Instrum. Meas. 25, 1976.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy import ndimage, optimize

from selvedge.capture.lights import NearLights, pixel_points

#: Highlights fainter than this (linear, fraction of full scale) above the sphere's median are missing.
MIN_HIGHLIGHT_CONTRAST = 0.02
#: A second blob at least this bright (relative to the highlight, above the background) is an error.
SECOND_HIGHLIGHT_ERROR = 0.5
#: … and at least this bright a warning.
SECOND_HIGHLIGHT_WARNING = 0.15
#: Highlights are searched for inside this fraction of the sphere's radius (its rim is unreliable).
HIGHLIGHT_SEARCH = 0.93
#: A highlight larger than this fraction of the sphere's disc is not a point light's reflection.
MAX_HIGHLIGHT_FRACTION = 0.02
#: Bright blobs less round than this (after undoing the sphere's foreshortening) are edges, not lights.
MIN_ROUNDNESS = 0.3
#: Rays from spheres closer than this in angle (degrees) do not locate a light: it is effectively distant.
MIN_RAY_ANGLE_DEG = 0.5


# --------------------------------------------------------------------------- coordinates


def frame_points_mm(x, y, shape: tuple[int, int], pixel_size_mm: float) -> np.ndarray:
    """Capture-frame points (N, 3) in mm on z = 0 of image positions x (columns), y (rows), any floats.

    The same mapping as :func:`selvedge.capture.lights.pixel_points`, which
    does the work; fractional positions are allowed.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    return pixel_points(y, x, shape, pixel_size_mm)


def low_resolution_shape(shape: tuple[int, int], longest: int = 256) -> tuple[int, int]:
    """(h, w) at most ``longest`` on the longest side, keeping the aspect ratio."""
    H, W = shape
    scale = min(1.0, longest / max(H, W))
    return max(1, round(H * scale)), max(1, round(W * scale))


def low_resolution_centres(shape: tuple[int, int], low: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Full-resolution (rows, cols) of a low-resolution grid's pixel centres (OpenCV resize convention)."""
    H, W = shape
    h, w = low
    rows = (np.arange(h) + 0.5) * (H / h) - 0.5
    cols = (np.arange(w) + 0.5) * (W / w) - 0.5
    return rows, cols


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
    mask = (scaled > thr).astype(np.uint8)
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
    iy, ix = np.unravel_index(int(np.argmax(dog)), dog.shape)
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


# --------------------------------------------------------------------------- geometry of the spheres


@dataclass(frozen=True)
class SphereGeometry:
    """A calibration sphere in the capture frame and the camera looking at it.

    ``circle`` image pixels; ``centre_mm``/``radius_mm`` when the pixel
    size is known; ``camera_distance_mm`` None for an orthographic camera.
    """

    circle: tuple[float, float, float]
    shape: tuple[int, int]
    pixel_size_mm: float | None = None
    camera_distance_mm: float | None = None
    centre_mm: np.ndarray | None = field(default=None, repr=False)
    radius_mm: float | None = None

    def surface(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray | None, np.ndarray, np.ndarray, np.ndarray]:
        """The sphere seen at image positions (N,): 3D points (N, 3) mm or None, normals, view vectors, valid."""
        x = np.asarray(x, dtype=np.float64).ravel()
        y = np.asarray(y, dtype=np.float64).ravel()
        cx, cy, r = self.circle
        if self.camera_distance_mm is None:
            nx, ny = (x - cx) / r, -(y - cy) / r
            q = nx * nx + ny * ny
            valid = q < 1.0
            scale = np.where(valid, 1.0, 1.0 / np.sqrt(np.maximum(q, 1e-12)) * (1 - 1e-9))
            nx, ny = nx * scale, ny * scale
            n = np.stack([nx, ny, np.sqrt(np.maximum(1.0 - nx * nx - ny * ny, 0.0))], axis=1)
            v = np.broadcast_to(np.array([0.0, 0.0, 1.0]), n.shape)
            P = None if self.centre_mm is None else self.centre_mm + self.radius_mm * n
            return P, n, v, valid
        O = np.array([0.0, 0.0, self.camera_distance_mm])
        ground = frame_points_mm(x, y, self.shape, self.pixel_size_mm)
        u = ground - O
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        oc = self.centre_mm - O
        proj = u @ oc
        disc = proj * proj - (oc @ oc - self.radius_mm**2)
        valid = disc > 0
        t = proj - np.sqrt(np.maximum(disc, 0.0))
        P = O + t[:, None] * u
        n = (P - self.centre_mm) / self.radius_mm
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return P, n, -u, valid


def sphere_geometry(
    fit: CircleFit | tuple[float, float, float],
    shape: tuple[int, int],
    *,
    pixel_size_mm: float | None = None,
    camera_distance_mm: float | None = None,
    centre_z_mm: float | None = None,
) -> SphereGeometry:
    """Place a sphere seen as ``fit`` in the capture frame.

    Orthographic camera: radius ``R = r · s``, centre over the circle's
    centre at height ``centre_z_mm`` (default R: resting on the swatch
    plane).  Pinhole camera at height D on the z axis: the silhouette is
    the cone from the camera tangent to the sphere; its axis ``a`` and
    half-angle α come from the outline's rays ``u_i`` (``a·u_i = cos α``,
    linear least squares in ``a / cos α``), and the centre is on the axis
    at the height that makes the sphere rest on the plane (or
    ``centre_z_mm``), ``R = |C − O| sin α``.

    Parameters
    ----------
    fit : CircleFit or (cx, cy, r)
        The outline (edge points needed under perspective; otherwise the circle).
    shape : (H, W)
    pixel_size_mm, camera_distance_mm, centre_z_mm : float, optional

    Returns
    -------
    SphereGeometry
    """
    circle = fit.circle if isinstance(fit, CircleFit) else tuple(float(v) for v in fit)
    if camera_distance_mm is not None and pixel_size_mm is None:
        raise ValueError("a camera distance needs the pixel size on the swatch plane too (pixel_size_mm)")
    if pixel_size_mm is None:
        return SphereGeometry(circle, shape)
    cx, cy, r = circle
    if camera_distance_mm is None:
        R = r * pixel_size_mm
        C = frame_points_mm([cx], [cy], shape, pixel_size_mm)[0]
        C[2] = R if centre_z_mm is None else float(centre_z_mm)
        return SphereGeometry(circle, shape, pixel_size_mm, None, C, R)
    D = float(camera_distance_mm)
    O = np.array([0.0, 0.0, D])
    if isinstance(fit, CircleFit) and len(fit.edge_points) >= 12:
        edge = fit.edge_points
    else:
        phi = np.linspace(0, 2 * np.pi, 360, endpoint=False)
        edge = np.stack([cx + r * np.cos(phi), cy - r * np.sin(phi)], axis=1)
    ground = frame_points_mm(edge[:, 0], edge[:, 1], shape, pixel_size_mm)
    u = ground - O
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    a_scaled, *_ = np.linalg.lstsq(u, np.ones(len(u)), rcond=None)
    cos_alpha = 1.0 / np.linalg.norm(a_scaled)
    axis = a_scaled * cos_alpha
    sin_alpha = math.sqrt(max(1.0 - cos_alpha**2, 0.0))
    if axis[2] >= 0 or sin_alpha <= 0:
        raise ValueError("the sphere's outline does not fit a camera looking down at the swatch")
    if centre_z_mm is None:
        t = D / (sin_alpha - axis[2])  # C_z = D + t a_z = R = t sin α
    else:
        t = (D - float(centre_z_mm)) / (-axis[2])
    C = O + t * axis
    R = t * sin_alpha
    return SphereGeometry(circle, shape, pixel_size_mm, D, C, float(R))


def mirror_directions(normals: np.ndarray, views: np.ndarray) -> np.ndarray:
    """Light directions (N, 3) reflected by a mirror: ``l = 2 (n·v) n − v`` for unit normals and views (N, 3)."""
    n = np.asarray(normals, dtype=np.float64)
    v = np.asarray(views, dtype=np.float64)
    return 2.0 * np.sum(n * v, axis=-1, keepdims=True) * n - v


def highlight_ray(geometry: SphereGeometry, x: float, y: float) -> tuple[np.ndarray | None, np.ndarray]:
    """The highlight's 3D point (mm, or None without pixel size) and the unit direction toward the light."""
    P, n, v, _ = geometry.surface(np.array([x]), np.array([y]))
    l = mirror_directions(n, v)[0]
    return (None if P is None else P[0]), l / np.linalg.norm(l)


def closest_point_to_rays(origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares meeting point of rays ``P_i + t l_i``, closed form.

    Minimises ``Σ |(I − l_i l_iᵀ)(X − P_i)|²``: X solves
    ``(Σ (I − l_i l_iᵀ)) X = Σ (I − l_i l_iᵀ) P_i``.

    Parameters
    ----------
    origins, directions : ndarray, shape (M, 3)
        M ≥ 2 rays; directions need not be unit.

    Returns
    -------
    point : ndarray, shape (3,)
    distances : ndarray, shape (M,)
        Each ray's distance to the point.

    Raises
    ------
    ValueError
        Fewer than two rays, or parallel rays (no single closest point).
    """
    P = np.asarray(origins, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    if P.shape != d.shape or P.ndim != 2 or P.shape[1] != 3 or len(P) < 2:
        raise ValueError(f"need at least two rays as origins and directions of shape (M, 3), got {P.shape}, {d.shape}")
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    proj = np.eye(3)[None] - d[:, :, None] * d[:, None, :]
    A = proj.sum(axis=0)
    b = np.einsum("mij,mj->i", proj, P)
    if np.linalg.cond(A) > 1e10:
        raise ValueError("the rays are parallel; they do not meet at one point")
    X = np.linalg.solve(A, b)
    off = X[None] - P
    dist = np.linalg.norm(off - np.sum(off * d, axis=1, keepdims=True) * d, axis=1)
    return X, dist


def max_angle_deg(directions: np.ndarray) -> float:
    """Largest angle (degrees) between any two of the unit vectors (M, 3)."""
    d = np.asarray(directions, dtype=np.float64)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    if len(d) < 2:
        return 0.0
    cos = np.clip(d @ d.T, -1.0, 1.0)
    return float(np.degrees(np.arccos(cos.min())))


def highlight_confidence(h: Highlight) -> float:
    """Confidence in [0, 1] of one highlight: round, compact, high-contrast, alone."""
    if not h.found:
        return 0.0
    shape = float(np.clip((h.roundness - 0.5) / 0.35, 0.0, 1.0))
    relative = h.contrast / max(h.peak, 1e-12)
    contrast = float(np.clip((relative - 0.3) / 0.4, 0.0, 1.0))
    alone = 1.0 - float(np.clip(h.second, 0.0, 1.0))
    compact = 1.0 if h.disc_fraction <= MAX_HIGHLIGHT_FRACTION else float(
        np.clip(MAX_HIGHLIGHT_FRACTION / h.disc_fraction, 0.0, 1.0)
    )
    return shape * contrast * alone * compact


def agreement_confidence(*, spread_deg: float | None = None, miss_mm: float | None = None,
                         distance_mm: float | None = None) -> float:
    """Confidence in [0, 1] from how well several spheres agree.

    Distant lights: ``exp(-(spread / 1°)²)`` of the largest angle between
    the spheres' directions; near lights: ``exp(-(miss / (1 % of the
    distance))²)`` of the rays' rms miss distance.
    """
    if miss_mm is not None and distance_mm:
        return float(math.exp(-((miss_mm / (0.01 * distance_mm)) ** 2)))
    if spread_deg is not None:
        return float(math.exp(-((spread_deg / 1.0) ** 2)))
    return 1.0


# --------------------------------------------------------------------------- intensities and flat fields


def shading(
    points: np.ndarray | None,
    normals: np.ndarray,
    *,
    directions: np.ndarray | None = None,
    near: NearLights | None = None,
) -> np.ndarray:
    """Relative irradiance ``a_k(X) max(0, l_k(X)·n)`` (K, N) of surface points under the lights.

    ``near`` (with ``points`` in mm): per-point directions and fall-off from
    :meth:`NearLights.field`; otherwise distant ``directions`` (K, 3), a = 1.
    """
    n = np.asarray(normals, dtype=np.float64)
    if near is not None:
        if points is None:
            raise ValueError("near lights need the surface points in mm (give the pixel size)")
        l, a = near.field(np.asarray(points, dtype=np.float64))
        return a.astype(np.float64) * np.maximum(np.einsum("knc,nc->kn", l.astype(np.float64), n), 0.0)
    if directions is None:
        raise ValueError("give the light directions (K, 3) or near lights")
    L = np.asarray(directions, dtype=np.float64)
    return np.maximum(L @ n.T, 0.0)


def fit_intensities(observed: np.ndarray, model: np.ndarray, *, min_shading: float = 0.15) -> tuple[np.ndarray, np.ndarray]:
    """Per-light RGB scale of a Lambertian target: least squares ``observed ≈ e_k · model``.

    Parameters
    ----------
    observed : ndarray, shape (K, N, C)
        Linear values of N target pixels in each photograph.
    model : ndarray, shape (K, N)
        The target's relative shading, e.g. from :func:`shading`.
    min_shading : float
        Pixels a light reaches at less than this fraction of its maximum
        shading are left out (terminator, rim).

    Returns
    -------
    scale : ndarray, shape (K, C)
        ``Σ I S / Σ S²`` per light and channel.
    residual : ndarray, shape (K,)
        RMS misfit relative to the fitted level.
    """
    I = np.asarray(observed, dtype=np.float64)
    S = np.asarray(model, dtype=np.float64)
    if I.ndim != 3 or S.shape != I.shape[:2]:
        raise ValueError(f"observed must be (K, N, C) and model (K, N); got {I.shape} and {S.shape}")
    use = S >= min_shading * S.max(axis=1, keepdims=True)
    Sw = np.where(use, S, 0.0)
    denom = (Sw * Sw).sum(axis=1)
    if np.any(denom <= 0):
        k = int(np.argmax(denom <= 0))
        raise ValueError(f"light {k + 1} does not light the target; check the photograph")
    scale = np.einsum("kn,knc->kc", Sw, I) / denom[:, None]
    fitted = scale[:, None, :] * S[..., None]
    err = np.where(use[..., None], I - fitted, 0.0)
    rms = np.sqrt((err**2).sum(axis=(1, 2)) / np.maximum(use.sum(axis=1) * I.shape[2], 1))
    residual = rms / np.maximum(scale.mean(axis=1), 1e-12)
    return scale, residual


def normalise_intensities(scale: np.ndarray) -> np.ndarray:
    """Relative intensities (K, C): the mean over lights of the channel mean is 1."""
    e = np.asarray(scale, dtype=np.float64)
    level = e.mean()
    if not level > 0:
        raise ValueError("every light's intensity came out zero; the photographs are black")
    return e / level


def flat_field_gains(cards: np.ndarray, model: np.ndarray, *, sigma: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Per-light RGB flat-field gain and level from photographs of a matte white card.

    ``gain_k(X) = card_k(X) / (e_k · a_k(X) · max(0, l_k(X)·ẑ))``, smoothed
    with a Gaussian, with ``e_k`` the median over the frame of
    ``card_k / (a_k max(0, l_k·ẑ))`` per channel so each gain's median is 1.

    Parameters
    ----------
    cards : ndarray, shape (K, h, w, C)
        Linear card photographs, already downsampled (area averaging).
    model : ndarray, shape (K, h, w)
        ``a_k(X) max(0, l_k(X)·ẑ)`` at the same pixels.
    sigma : float
        Gaussian smoothing in low-resolution pixels (0: none).

    Returns
    -------
    gains : ndarray, shape (K, h, w, C), float32
    levels : ndarray, shape (K, C)
        ``e_k`` before normalisation.
    """
    I = np.asarray(cards, dtype=np.float64)
    S = np.asarray(model, dtype=np.float64)
    if I.ndim != 4 or S.shape != I.shape[:3]:
        raise ValueError(f"cards must be (K, h, w, C) and model (K, h, w); got {I.shape} and {S.shape}")
    if np.any(S <= 1e-6):
        raise ValueError("a light does not reach part of the card (grazing or behind it); cannot flat-field it")
    raw = I / S[..., None]
    gains = np.empty(I.shape, np.float32)
    levels = np.empty((I.shape[0], I.shape[3]))
    for k in range(I.shape[0]):
        g = raw[k].astype(np.float32)
        if sigma > 0:
            g = cv2.GaussianBlur(g, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)
            if g.ndim == 2:
                g = g[..., None]
        med = np.median(g.reshape(-1, g.shape[-1]), axis=0)
        if np.any(med <= 0):
            raise ValueError(f"card photograph {k + 1} is black; check it")
        levels[k] = med
        gains[k] = g / med.astype(np.float32)
    return gains, levels
