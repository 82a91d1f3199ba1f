"""Synthetic calibration photographs with ground truth: chrome and matte spheres, a white card.

What ``selvedge calibrate`` reads, rendered under known lights so its
results can be checked::

    from selvedge.synth.spheres import write_calibration_shots
    write_calibration_shots("shots", near_lights, image_size=(1600, 1000), pixel_size_mm=0.1,
                            spheres=[(400, 500, 200), (1200, 500, 200)])

writes ``shots/chrome/chrome_00.png …``, ``shots/matte/matte_00.png …``,
``shots/card/card_00.png …`` (one photograph per light, names in light
order) and ``shots/truth.json``.

The scene (capture frame: origin at the image centre on the swatch plane
z = 0, x right, y up, z toward the camera, mm):

* the swatch plane, a matte grey of albedo ``background`` (a matte white
  card of albedo ``card_albedo`` filling the frame in the card shots);
* spheres of radius ``R = r_px · pixel_size_mm`` resting on the plane
  (centre height R, or ``sphere_z_mm``), centred over the image pixel
  ``(cx, cy)`` (column, row from the top-left pixel);
* a light per photograph: a distant direction, or a point of
  :class:`~selvedge.capture.lights.NearLights` (irradiance and direction per
  surface point from its ``field``);
* an orthographic camera looking down -z, or with ``camera_distance_mm`` a
  pinhole on the z axis at that height (``pixel_size_mm`` is then the pixel
  size on the swatch plane; a sphere's image becomes slightly elliptical).

Per pixel, in linear light before the camera's vignetting
(:func:`~selvedge.synth.render.vignetting_gain`)::

    plane:   ρ_plane · e_k · a_k(X) · max(0, l_k(X) · ẑ)
    chrome:  highlight · e_k · p(γ)                       the light, seen in the mirror
             + reflectance · (plane radiance where the mirror ray meets z = 0 within
               ``plane_extent`` frame sizes, or ``environment`` beyond)
             + diffuse · e_k · a_k(P) · max(0, l_k(P) · n)
    matte:   albedo · e_k · a_k(P) · max(0, l_k(P) · n)

with m = 2(n·v)n − v the mirror direction, γ the angle between m and the
light, and p(γ) the light's disc of angular radius ``source_radius_deg`` with
a soft limb at least 1.5 pixels wide (so the highlight is a small, round,
band-limited blob whose intensity-weighted centroid is the mirror point of
the light's centre).  Sphere edges are anti-aliased by their pixel coverage.
Spheres cast no shadows and do not reflect each other.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from selvedge.capture.lights import NearLights, tilt_slant_from_direction
from selvedge.files import atomic_directory
from selvedge.maps.encoding import linear_to_srgb, linear_to_srgb8, quantize
from selvedge.maps.io import write_jpeg, write_png
from selvedge.synth.render import light_intensities, vignetting_gain

KINDS = ("chrome", "matte", "card")
#: The scene's defaults (see :func:`render_shots`).
SCENE_DEFAULTS = {
    "source_radius_deg": 1.5,
    "highlight": 0.85,
    "reflectance": 0.6,
    "environment": 0.03,
    "diffuse": 0.03,
    "background": 0.3,
    "albedo": 0.8,
    "card_albedo": 0.9,
    "plane_extent": 1.25,
}
#: PNG zlib level: fast to write, and these smooth images still compress well.
PNG_COMPRESSION = 1
#: JPEG quality when ``file_format="jpeg"``.
JPEG_QUALITY = 95


# --------------------------------------------------------------------------- geometry


def _frame_mm(x: np.ndarray | float, y: np.ndarray | float, shape: tuple[int, int], pixel_size_mm: float) -> np.ndarray:
    """(…, 3) frame points on z = 0 of image positions x (column) and y (row), any floats."""
    H, W = shape
    X = (x - (W - 1) / 2.0) * pixel_size_mm
    Y = ((H - 1) / 2.0 - y) * pixel_size_mm
    return np.stack(np.broadcast_arrays(X, Y, np.zeros_like(X)), axis=-1)


class _Lights:
    """One light's irradiance and direction at points: distant or near (through NearLights.field)."""

    def __init__(self, lights, k: int) -> None:
        self.near: NearLights | None
        self.direction: np.ndarray | None
        if isinstance(lights, NearLights):
            self.near = lights.light(k)
            self.direction = None
        else:
            self.near = None
            self.direction = np.asarray(lights[k], dtype=np.float64)

    def at(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Directions (..., 3) toward the light and relative irradiance (...) at points (..., 3) mm."""
        shape = points.shape[:-1]
        if self.near is None:
            assert self.direction is not None  # a distant light
            d = np.broadcast_to(self.direction, points.shape)
            return d, np.ones(shape)
        directions, falloff = self.near.field(points.reshape(-1, 3))
        return directions[0].astype(np.float64).reshape(points.shape), falloff[0].astype(np.float64).reshape(shape)


def _plane_shading(light: _Lights, shape: tuple[int, int], pixel_size_mm: float) -> np.ndarray:
    """(H, W) a·max(0, l·ẑ) of the swatch plane, computed on a grid of ≤ 1024 px and upsampled bilinearly."""
    H, W = shape
    step = max(1, math.ceil(max(H, W) / 1024))
    h, w = max(2, math.ceil(H / step)), max(2, math.ceil(W / step))
    # Centres of the coarse grid's pixels in full-resolution coordinates (OpenCV's resize convention).
    ys = (np.arange(h) + 0.5) * (H / h) - 0.5
    xs = (np.arange(w) + 0.5) * (W / w) - 0.5
    points = _frame_mm(xs[None, :], ys[:, None], shape, pixel_size_mm)
    directions, falloff = light.at(points)
    coarse = (falloff * np.maximum(directions[..., 2], 0.0)).astype(np.float32)
    if (h, w) == (H, W):
        return coarse
    return cv2.resize(coarse, (W, H), interpolation=cv2.INTER_LINEAR)


class _Sphere:
    """A sphere's 3D place and how the camera sees it."""

    def __init__(self, circle, shape, pixel_size_mm: float, camera_distance_mm: float | None, z_mm: float | None):
        cx, cy, r = (float(v) for v in circle)
        if not r > 0:
            raise ValueError(f"sphere radius must be positive pixels, got {r}")
        self.circle = (cx, cy, r)
        self.radius_mm = r * pixel_size_mm
        centre = _frame_mm(np.float64(cx), np.float64(cy), shape, pixel_size_mm)
        centre[2] = self.radius_mm if z_mm is None else float(z_mm)
        if centre[2] < self.radius_mm - 1e-9:
            raise ValueError(f"sphere_z_mm {centre[2]} puts the sphere below the swatch plane (radius {self.radius_mm} mm)")
        self.camera = None if camera_distance_mm is None else np.array([0.0, 0.0, float(camera_distance_mm)])
        if self.camera is not None:
            # (cx, cy) is where the centre projects: move the centre along that camera ray to its height.
            ground = centre.copy()
            ground[2] = 0.0
            t = (self.camera[2] - centre[2]) / self.camera[2]
            centre = self.camera + t * (ground - self.camera)
            if self.camera[2] <= centre[2] + self.radius_mm * 1.5:
                raise ValueError("camera_distance_mm must be well above the spheres")
        self.centre = centre
        self.shape = shape
        self.pixel_size_mm = pixel_size_mm

    def apparent_circle(self) -> tuple[float, float, float]:
        """Centre (column, row) and radius (px) of the sphere's outline; under perspective a fit of its ellipse."""
        if self.camera is None:
            return self.circle
        edge = self.outline(720)
        x, y = edge[:, 0], edge[:, 1]
        A = np.stack([x, y, np.ones_like(x)], axis=1)
        sol, *_ = np.linalg.lstsq(A, x * x + y * y, rcond=None)
        cx, cy = sol[0] / 2, sol[1] / 2
        return float(cx), float(cy), float(np.sqrt(sol[2] + cx * cx + cy * cy))

    def outline(self, count: int) -> np.ndarray:
        """(count, 2) image points (column, row) of the silhouette."""
        H, W = self.shape
        s = self.pixel_size_mm
        if self.camera is None:
            phi = np.linspace(0, 2 * np.pi, count, endpoint=False)
            cx, cy, r = self.circle
            return np.stack([cx + r * np.cos(phi), cy - r * np.sin(phi)], axis=1)
        axis = self.centre - self.camera
        dist = np.linalg.norm(axis)
        axis /= dist
        alpha = math.asin(self.radius_mm / dist)
        helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = np.cross(axis, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        phi = np.linspace(0, 2 * np.pi, count, endpoint=False)
        rays = math.cos(alpha) * axis + math.sin(alpha) * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
        t = -self.camera[2] / rays[:, 2]
        ground = self.camera + t[:, None] * rays
        return np.stack([ground[:, 0] / s + (W - 1) / 2, (H - 1) / 2 - ground[:, 1] / s], axis=1)

    def box(self) -> tuple[slice, slice]:
        H, W = self.shape
        edge = self.outline(360)
        x0 = max(0, int(math.floor(edge[:, 0].min())) - 2)
        x1 = min(W, int(math.ceil(edge[:, 0].max())) + 3)
        y0 = max(0, int(math.floor(edge[:, 1].min())) - 2)
        y1 = min(H, int(math.ceil(edge[:, 1].max())) + 3)
        return slice(y0, y1), slice(x0, x1)

    def surface(self, rows: slice, cols: slice):
        """Coverage, surface points P, normals n, view vectors v (toward the camera) of a pixel block."""
        H, W = self.shape
        ys = np.arange(rows.start, rows.stop, dtype=np.float64)[:, None]
        xs = np.arange(cols.start, cols.stop, dtype=np.float64)[None, :]
        cx, cy, r = self.circle
        C, R = self.centre, self.radius_mm
        if self.camera is None:
            dx, dy = xs - cx, -(ys - cy)
            d = np.hypot(dx, dy)
            coverage = np.clip(r - d + 0.5, 0.0, 1.0)
            scale = np.minimum(1.0, (1.0 - 1e-9) * r / np.maximum(d, 1e-12))
            nx, ny = dx * scale / r, dy * scale / r
            nz = np.sqrt(np.maximum(1.0 - nx * nx - ny * ny, 0.0))
            n = np.stack(np.broadcast_arrays(nx, ny, nz), axis=-1)
            view = np.broadcast_to(np.array([0.0, 0.0, 1.0]), n.shape)
        else:
            O = self.camera
            ground = _frame_mm(xs, ys, (H, W), self.pixel_size_mm)
            u = ground - O
            u /= np.linalg.norm(u, axis=-1, keepdims=True)
            axis = (C - O) / np.linalg.norm(C - O)
            dist = np.linalg.norm(C - O)
            alpha = math.asin(R / dist)
            beta = np.arccos(np.clip(u @ axis, -1.0, 1.0))
            # Angle a pixel spans seen from the camera (radially; enough for coverage).
            pixel_angle = self.pixel_size_mm * u[..., 2] ** 2 / O[2]
            coverage = np.clip((alpha - beta) / pixel_angle + 0.5, 0.0, 1.0)
            # Rays that miss are bent onto the silhouette (their tangent point) for the rim colour.
            b = np.minimum(beta, alpha * (1 - 1e-9))
            perp = u - np.cos(beta)[..., None] * axis
            perp_n = np.linalg.norm(perp, axis=-1, keepdims=True)
            perp = np.where(perp_n > 1e-12, perp / np.maximum(perp_n, 1e-12), 0.0)
            u = np.cos(b)[..., None] * axis + np.sin(b)[..., None] * perp
            oc = C - O
            proj = u @ oc
            disc = np.maximum(proj * proj - (oc @ oc - R * R), 0.0)
            t = proj - np.sqrt(disc)
            P = O + t[..., None] * u
            n = (P - C) / R
            n /= np.linalg.norm(n, axis=-1, keepdims=True)
            view = -u
            return coverage, P, n, view
        P = C + R * n
        return coverage, P, n, view


# --------------------------------------------------------------------------- rendering


def _check_lights(lights):
    """Near lights as they are, or (K, 3) unit directions."""
    if isinstance(lights, NearLights):
        return lights, len(lights)
    d = np.asarray(lights, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"lights must be NearLights or directions of shape (K, 3), got {d.shape}")
    length = np.linalg.norm(d, axis=1)
    if not np.all(np.isfinite(length)) or np.any(length < 1e-12):
        raise ValueError("every light needs a finite, non-zero direction")
    return d / length[:, None], len(d)


def _source_profile(gamma: np.ndarray, radius: float, width: np.ndarray) -> np.ndarray:
    """The light's disc seen in the mirror: 1 inside, 0 outside, a linear limb ``width`` wide (radians)."""
    return np.clip((radius - gamma) / width + 0.5, 0.0, 1.0)


def render_shots(
    kind: str,
    lights,
    *,
    image_size: tuple[int, int],
    pixel_size_mm: float,
    spheres: Sequence[tuple[float, float, float]] = (),
    intensities=None,
    camera_distance_mm: float | None = None,
    sphere_z_mm: float | None = None,
    source_radius_deg: float = 1.5,
    highlight: float = 0.85,
    reflectance: float = 0.6,
    environment: float = 0.03,
    diffuse: float = 0.03,
    background: float = 0.3,
    albedo: float = 0.8,
    card_albedo: float = 0.9,
    plane_extent: float = 1.25,
) -> np.ndarray:
    """Linear images of one kind of calibration target under each light.

    Parameters
    ----------
    kind : {"chrome", "matte", "card"}
    lights : array_like, shape (K, 3), or NearLights
        Distant directions toward the lights, or near point lights.
    image_size : (W, H)
        Width and height in pixels (the calibration file's order).
    pixel_size_mm : float
        Pixel size on the swatch plane.
    spheres : sequence of (cx, cy, r)
        Column and row of the centre's image, radius in pixels (R = r · pixel size).
        Ignored for the card.
    intensities : scalar, (K,) or (K, 3), optional
        Relative RGB intensity of each light.
    camera_distance_mm, sphere_z_mm : float, optional
        Pinhole camera height (default orthographic) and sphere centre height (default R).
    source_radius_deg, highlight, reflectance, environment, diffuse, background, albedo, card_albedo
        The scene, see the module docstring.
    plane_extent : float
        The swatch plane the mirror reflects ends this many frame sizes across (centred).

    Returns
    -------
    images : ndarray, shape (K, H, W, 3), float32
        Linear, before vignetting, not clipped.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    W, H = (int(v) for v in image_size)
    if W < 8 or H < 8:
        raise ValueError(f"image_size is (W, H) in pixels, at least 8 each; got {image_size}")
    if not pixel_size_mm > 0:
        raise ValueError(f"pixel_size_mm must be positive, got {pixel_size_mm}")
    lights, K = _check_lights(lights)
    e = light_intensities(intensities, K)
    shape = (H, W)
    models = [] if kind == "card" else [
        _Sphere(c, shape, pixel_size_mm, camera_distance_mm, sphere_z_mm) for c in spheres
    ]
    params = dict(source_radius_deg=source_radius_deg, highlight=highlight, reflectance=reflectance,
                  environment=environment, diffuse=diffuse, background=background, albedo=albedo,
                  card_albedo=card_albedo, plane_extent=plane_extent)
    images = np.empty((K, H, W, 3), np.float32)
    for k, image in enumerate(_render_lights(kind, lights, e, shape, pixel_size_mm, models, **params)):
        images[k] = image
    return images


def _render_lights(kind, lights, e, shape, pixel_size_mm, models, *, source_radius_deg, highlight, reflectance,
                   environment, diffuse, background, albedo, card_albedo, plane_extent):
    """Yield each light's (H, W, 3) float32 linear image."""
    H, W = shape
    K = len(e)
    delta = math.radians(source_radius_deg)
    plane_half = (plane_extent * W * pixel_size_mm / 2.0, plane_extent * H * pixel_size_mm / 2.0)
    for k in range(K):
        light = _Lights(lights, k)
        plane = _plane_shading(light, shape, pixel_size_mm)
        value = (card_albedo if kind == "card" else background) * plane
        image = np.repeat(value[..., None], 3, axis=2) * e[k][None, None, :]
        for sphere in models:
            rows, cols = sphere.box()
            coverage, P, n, v = sphere.surface(rows, cols)
            l, a = light.at(P)
            lambert = a * np.maximum(np.einsum("...c,...c->...", l, n), 0.0)
            if kind == "matte":
                grey = albedo * lambert
                rgb = grey[..., None] * e[k]
            else:
                m = 2.0 * np.einsum("...c,...c->...", n, v)[..., None] * n - v
                gamma = np.arccos(np.clip(np.einsum("...c,...c->...", m, l), -1.0, 1.0))
                # Mirror-space angle a pixel spans: twice the normal's change per pixel, radially.
                r_px = sphere.circle[2]
                footprint = 2.0 / (r_px * np.maximum(n[..., 2], 0.05))
                spot = highlight * _source_profile(gamma, delta, np.maximum(1.5 * footprint, 0.25 * delta))
                # What else the mirror shows: the lit swatch plane below the horizon, the room above it.
                down = m[..., 2] < -1e-6
                t = np.where(down, -P[..., 2] / np.where(down, m[..., 2], -1.0), 0.0)
                hit = P + t[..., None] * m
                # The swatch plane ends a little beyond the frame; past it the mirror sees the dark room.
                down &= (np.abs(hit[..., 0]) <= plane_half[0]) & (np.abs(hit[..., 1]) <= plane_half[1])
                lh, ah = light.at(hit)
                plane_seen = background * ah * np.maximum(lh[..., 2], 0.0)
                lit = spot + diffuse * lambert + reflectance * np.where(down, plane_seen, 0.0)
                rgb = lit[..., None] * e[k] + (reflectance * environment * ~down)[..., None]
            cov = coverage[..., None]
            block = image[rows, cols]
            image[rows, cols] = cov * rgb + (1.0 - cov) * block
        yield image


def encode_shots(
    images: np.ndarray,
    *,
    vignetting: float = 0.0,
    bit_depth: int = 8,
    color_space: str = "srgb",
    noise: float = 0.0,
    seed: int = 0,
) -> np.ndarray:
    """Camera: vignetting, Gaussian noise (fraction of full scale, in linear light), encoding, quantisation.

    Parameters
    ----------
    images : ndarray, shape (K, H, W, 3)
        Linear, from :func:`render_shots`.

    Returns
    -------
    codes : ndarray, shape (K, H, W, 3), uint8 or uint16
    """
    rng = np.random.default_rng(seed)
    return np.stack([
        _encode(image, vignetting=vignetting, bit_depth=bit_depth, color_space=color_space, noise=noise, rng=rng)
        for image in images
    ])


def _encode(image: np.ndarray, *, vignetting, bit_depth, color_space, noise, rng) -> np.ndarray:
    if bit_depth not in (8, 16):
        raise ValueError(f"bit_depth must be 8 or 16, got {bit_depth}")
    if color_space not in ("srgb", "linear"):
        raise ValueError(f"color_space must be 'srgb' or 'linear', got {color_space!r}")
    H, W = image.shape[:2]
    v = image * vignetting_gain((H, W), vignetting)[..., None] if vignetting else image.copy()
    if noise:
        v += rng.normal(0.0, noise, v.shape).astype(np.float32)
    if color_space == "srgb" and bit_depth == 8:
        return linear_to_srgb8(v)  # a table: exact to the 8-bit code, and fast on large images
    v = np.clip(v, 0.0, 1.0)
    if color_space == "srgb":
        v = linear_to_srgb(v)
    return quantize(v, np.dtype(np.uint8) if bit_depth == 8 else np.dtype(np.uint16))


def _write_image(path: Path, image: np.ndarray, file_format: str, color_space: str) -> None:
    """PNG or JPEG, tagged with its colour space (PNG sRGB/gAMA chunks, JPEG EXIF)."""
    if file_format == "png":
        write_png(path, image, compression=PNG_COMPRESSION, color_space=color_space)
    else:
        write_jpeg(path, image, quality=JPEG_QUALITY, color_space=color_space)


def write_calibration_shots(
    out: Path,
    lights,
    *,
    image_size: tuple[int, int],
    pixel_size_mm: float,
    spheres: Sequence[tuple[float, float, float]] | None = None,
    kinds: Sequence[str] = KINDS,
    intensities=None,
    vignetting: float = 0.0,
    bit_depth: int = 8,
    color_space: str = "srgb",
    noise: float = 0.0,
    seed: int = 0,
    overwrite: bool = False,
    camera_distance_mm: float | None = None,
    sphere_z_mm: float | None = None,
    matte_spheres: Sequence[tuple[float, float, float]] | None = None,
    file_format: str = "png",
    **scene,
) -> Path:
    """Write calibration photographs of chrome spheres, matte spheres and a white card, with truth.

    Parameters
    ----------
    out : Path
        Folder to create (atomic; an existing non-empty one needs ``overwrite``).
    lights : array_like, shape (K, 3), or NearLights
        Distant directions toward the lights or near point lights (positions mm).
    image_size : (W, H)
        Width and height in pixels (the calibration file's order).
    pixel_size_mm : float
        Pixel size on the swatch plane (spheres' radius R = r · pixel size).
    spheres : sequence of (cx, cy, r)
        Chrome spheres, image pixels (column, row from the top-left pixel, radius).
        Default one sphere at the image centre with radius 0.3 · min(W, H).
    kinds : subset of ("chrome", "matte", "card")
        Which folders to write: ``chrome/``, ``matte/``, ``card/``.
    intensities : scalar, (K,) or (K, 3), optional
        Relative RGB light intensities (the truth the matte sphere and the card recover).
    vignetting : float
        The lens's fraction of light lost in the corners (:func:`vignetting_gain`).
    bit_depth : 8 or 16
    color_space : "srgb" or "linear"
        How the codes encode light; the files say so in their tags (PNG
        sRGB/gAMA chunks, JPEG EXIF).
    noise : float
        Gaussian noise, fraction of full scale, in linear light.
    seed : int
    overwrite : bool
    camera_distance_mm : float, optional
        Pinhole camera height above the swatch plane (default orthographic).
    sphere_z_mm : float, optional
        Height of the sphere centres (default: resting on the plane, R).
    matte_spheres : sequence of (cx, cy, r), optional
        Where the matte sphere is in its photographs (default: where the first chrome sphere is).
    file_format : "png" or "jpeg"
        JPEG is 8-bit only.
    **scene
        Passed to :func:`render_shots` (``source_radius_deg``, ``highlight``, ``environment``, …).

    Returns
    -------
    Path
        ``out``; photographs are named ``{kind}_{k:02d}.png`` (or ``.jpg``) in light order,
        ``truth.json`` holds the lights, intensities, spheres and options.
    """
    out = Path(out)
    W, H = (int(v) for v in image_size)
    kinds = tuple(kinds)
    bad = [k for k in kinds if k not in KINDS]
    if bad or not kinds:
        raise ValueError(f"kinds must be a non-empty subset of {KINDS}, got {kinds}")
    if file_format not in ("png", "jpeg"):
        raise ValueError(f"file_format must be 'png' or 'jpeg', got {file_format!r}")
    if file_format == "jpeg" and bit_depth != 8:
        raise ValueError("JPEG is 8-bit; use bit_depth=8 or file_format='png'")
    if spheres is None:
        spheres = [((W - 1) / 2.0, (H - 1) / 2.0, 0.3 * min(W, H))]
    chrome = [tuple(float(v) for v in s) for s in spheres]
    matte = [tuple(float(v) for v in s) for s in (matte_spheres or chrome[:1])]
    lights_checked, K = _check_lights(lights)
    e = light_intensities(intensities, K)
    suffix = ".png" if file_format == "png" else ".jpg"
    unknown = sorted(set(scene) - set(SCENE_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown scene option {unknown[0]!r}; use {', '.join(SCENE_DEFAULTS)}")
    models = {
        "chrome": [_Sphere(c, (H, W), pixel_size_mm, camera_distance_mm, sphere_z_mm) for c in chrome],
        "matte": [_Sphere(c, (H, W), pixel_size_mm, camera_distance_mm, sphere_z_mm) for c in matte],
    }
    with atomic_directory(out, overwrite=overwrite) as staging:
        files: dict[str, list[str]] = {}
        params = {**SCENE_DEFAULTS, **scene}
        for index, kind in enumerate(kinds):
            rng = np.random.default_rng(seed + 1000 * index)
            folder = staging / kind
            folder.mkdir()
            files[kind] = []
            images = _render_lights(kind, lights_checked, e, (H, W), pixel_size_mm, models.get(kind, []), **params)
            for k, image in enumerate(images):
                codes = _encode(image, vignetting=vignetting, bit_depth=bit_depth, color_space=color_space,
                                noise=noise, rng=rng)
                name = f"{kind}_{k:02d}{suffix}"
                _write_image(folder / name, codes, file_format, color_space)
                files[kind].append(f"{kind}/{name}")
        axes = anisotropy = None
        if isinstance(lights_checked, NearLights):
            directions = lights_checked.central_directions()
            assert lights_checked.axes is not None and lights_checked.anisotropy is not None  # set in __post_init__
            axes, anisotropy = lights_checked.axes.tolist(), lights_checked.anisotropy.tolist()
        else:
            directions = lights_checked
        tilt, slant = tilt_slant_from_direction(directions)
        truth = {
            "format": "selvedge-calibration-truth",
            "version": 1,
            "conventions": "frame: origin image centre on the swatch plane z = 0, x right, y up, z toward the "
            "camera, mm; circles: image pixels (column, row from the top-left pixel centre, radius)",
            "image_size": [W, H],
            "pixel_size_mm": float(pixel_size_mm),
            "camera_distance_mm": None if camera_distance_mm is None else float(camera_distance_mm),
            "lights": {
                "near": isinstance(lights_checked, NearLights),
                "directions": directions.tolist(),
                "tilt_deg": tilt.tolist(),
                "slant_deg": slant.tolist(),
                "positions_mm": lights_checked.positions.tolist() if isinstance(lights_checked, NearLights) else None,
                "axes": axes,
                "anisotropy": anisotropy,
                "intensities": e.astype(np.float64).tolist(),
            },
            "spheres": {
                kind: [
                    {
                        "circle": list(s.circle),
                        "apparent_circle": list(s.apparent_circle()),
                        "centre_mm": s.centre.tolist(),
                        "radius_mm": s.radius_mm,
                    }
                    for s in models[kind]
                ]
                for kind in ("chrome", "matte")
                if kind in kinds
            },
            "camera": {
                "vignetting": float(vignetting),
                "bit_depth": int(bit_depth),
                "color_space": color_space,
                "noise": float(noise),
                "format": file_format,
            },
            "scene": {k: float(v) for k, v in params.items()},
            "files": files,
            "seed": int(seed),
        }
        (staging / "truth.json").write_text(json.dumps(truth, indent=2) + "\n", encoding="utf-8")
    return out
