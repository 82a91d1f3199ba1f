"""Light calibration numerics: sphere geometry, light directions and positions, confidence, intensities, flat fields.

Arrays in, arrays out; no file input or output (the file is
:mod:`selvedge.capture.calibfile`, the job that reads the photographs and
writes it :mod:`selvedge.capture.calibrate`).  Finding the spheres and
their highlights in the photographs is :mod:`selvedge.capture.sphere_images`.

Coordinates.  *Image* positions are ``(x, y)`` = (column, row) with the
top-left pixel's centre at (0, 0), as image viewers show them; circles are
``(cx, cy, r)`` in those pixels.  The *capture frame* (see
:mod:`selvedge.capture.lights`) has its origin at the image centre on the
swatch plane z = 0, x right, y to the image's top, z toward the camera,
in mm: pixel (x, y) of an (H, W) image is at
``((x - (W - 1) / 2) · s, ((H - 1) / 2 - y) · s, 0)`` for pixel size s.

The method.  A mirror sphere photographed under one light shows it as a
small bright blob; at the blob's sub-pixel, intensity-weighted centroid
(:func:`selvedge.capture.sphere_images.find_highlight`) the sphere's
normal n bisects the view vector v and the light direction, so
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
Vision 60, 2018 (intensities and flat fields from a white card).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from selvedge.capture.lights import NearLights, pixel_points
from selvedge.capture.sphere_images import CircleFit, Highlight

#: A second blob at least this bright (relative to the highlight, above the background) is an error.
SECOND_HIGHLIGHT_ERROR = 0.5
#: … and at least this bright a warning.
SECOND_HIGHLIGHT_WARNING = 0.15
#: A highlight larger than this fraction of the sphere's disc is not a point light's reflection.
MAX_HIGHLIGHT_FRACTION = 0.02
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
        # A perspective sphere is placed in mm (sphere_geometry needs the pixel size for a camera distance).
        assert self.pixel_size_mm is not None and self.centre_mm is not None and self.radius_mm is not None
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
    if isinstance(fit, CircleFit):
        circle = fit.circle
    else:
        fx, fy, fr = (float(v) for v in fit)
        circle = (fx, fy, fr)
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
    cos_alpha = float(1.0 / np.linalg.norm(a_scaled))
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
