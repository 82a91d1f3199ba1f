"""Render photometric-stereo images of a surface from its ground-truth normals.

Per light k with unit direction l (toward the light) and intensity e::

    i = g · (e · f · [ρ · max(0, l·n) + (s · max(0, n·h)^m + c · S) · [l·n > 0]] · v  +  a · ρ)  +  noise

ρ the linear albedo, n the ground-truth normal (exactly ``surface.normal``),
h = normalise(l + (0, 0, 1)) the Blinn-Phong half vector for an orthographic
camera on +z, s the white specular weight, m the shininess, v ∈ {0, 1}
visibility from cast shadows and a the ambient term.  With ``anisotropy`` the
power m becomes the Ashikhmin–Shirley exponent of a highlight stretched along
a direction in the image plane, and ``sheen_colour`` c adds the Charlie sheen
S = π D(n·h) V max(0, l·n) (both as in :mod:`selvedge.capture.material`,
whose lobe functions are used here).  For near lights, l, h
and the falloff f (inverse square and LED emission, 1 at the frame's centre)
are per pixel; otherwise f = 1.  g is the lens's vignetting (1 without).
With the defaults
(no specular, no ambient, no shadows, no noise) the result is exactly
``ρ · max(0, l·n)`` computed in float32.  Values are not clipped here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from selvedge.capture.lights import NearLights, direction_from_tilt_slant, pixel_points
from selvedge.capture.material import charlie_sheen, specular_lobe
from selvedge.synth.surfaces import Surface


@dataclass(frozen=True)
class RenderMasks:
    """Ground truth of what each light did, per image (K, H, W).

    attached : bool — l·n <= 0, the pixel faces away from the light.
    cast : bool — faces the light but another part of the surface blocks it
        (all False without ``cast_shadows``).
    specular : float32 or None — the specular term added (before intensity),
        None when ``specular`` is 0.
    """

    attached: np.ndarray
    cast: np.ndarray
    specular: np.ndarray | None


def _unit_lights(lights) -> np.ndarray:
    d = np.asarray(lights, dtype=np.float64)
    if d.ndim == 1:
        d = d[None, :]
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"lights must have shape (K, 3), got {d.shape}")
    length = np.linalg.norm(d, axis=1)
    if not np.all(np.isfinite(length)) or np.any(length < 1e-12):
        raise ValueError("every light needs a finite, non-zero direction")
    return d / length[:, None]


def light_intensities(intensities, count: int) -> np.ndarray:
    """(K, 3) float32 per-light RGB intensities from None (all 1), a scalar, (K,) or (K, 3)."""
    if intensities is None:
        return np.ones((count, 3), np.float32)
    e = np.asarray(intensities, dtype=np.float64)
    if e.ndim == 0:
        e = np.full((count,), float(e))
    if e.shape == (count,):
        e = np.repeat(e[:, None], 3, axis=1)
    if e.shape != (count, 3):
        raise ValueError(f"intensities must be a scalar, (K,) or (K, 3) for K = {count}, got {e.shape}")
    if not np.all(np.isfinite(e)) or np.any(e < 0):
        raise ValueError("intensities must be finite and non-negative")
    return e.astype(np.float32)


def vignetting_gain(shape: tuple[int, int], strength: float) -> np.ndarray:
    """A lens's radial fall-off of exposure, (H, W) float32, 1 at the centre.

    ``v(r) = 1 - strength * (r / r_corner)²`` with r the distance from the
    image centre in pixels, so ``strength`` is the fraction of light lost in
    the corners (0: none).  The same for every image of a capture: the
    camera's, not the lights'.
    """
    if not 0.0 <= strength < 1.0:
        raise ValueError(f"vignetting strength is the fraction lost in the corners, in [0, 1); got {strength}")
    rows, cols = shape
    y = np.arange(rows, dtype=np.float32) - np.float32((rows - 1) / 2)
    x = np.arange(cols, dtype=np.float32) - np.float32((cols - 1) / 2)
    corner2 = np.float32(max(((rows - 1) / 2) ** 2 + ((cols - 1) / 2) ** 2, 1e-12))
    r2 = y[:, None] ** 2 + x[None, :] ** 2
    return (1.0 - np.float32(strength) * r2 / corner2).astype(np.float32)


def cast_shadow_mask(
    height: np.ndarray, light, *, wrap: bool = False, tolerance: float = 0.02, max_steps: int | None = None
) -> np.ndarray:
    """Pixels (H, W) from which the height field hides the light.

    A horizon test: march from every pixel toward the light in its
    image-plane direction, one pixel per step (bilinear samples, all pixels
    at once), and compare the terrain with the ray, which rises by
    ``l_z / |l_xy|`` pixels of height per pixel travelled.  The march stops
    once the ray has risen over the whole height range.  ``wrap`` treats
    the image as periodic (right for whole repeats); otherwise the edge
    rows and columns are extended.

    Returns True where some sample along the ray is more than ``tolerance``
    pixels above it.  A light straight overhead casts no shadows.
    """
    l = _unit_lights(light)[0]
    h = np.ascontiguousarray(height, dtype=np.float32)
    rows, cols = h.shape
    planar = math.hypot(l[0], l[1])
    if planar < 1e-9:
        return np.zeros(h.shape, bool)
    rise = l[2] / planar
    span = float(np.max(h) - np.min(h))
    limit = max(rows, cols) if max_steps is None else int(max_steps)
    steps = limit if rise <= 0 else min(limit, max(1, math.ceil(span / rise)))
    dcol, drow = l[0] / planar, -l[1] / planar  # image rows grow downward
    border = cv2.BORDER_WRAP if wrap else cv2.BORDER_REPLICATE
    horizon = np.full(h.shape, -np.inf, np.float32)
    for t in range(1, steps + 1):
        shift = np.array([[1, 0, t * dcol], [0, 1, t * drow]], dtype=np.float32)
        sample: np.ndarray = cv2.warpAffine(
            h, shift, (cols, rows), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=border
        )
        sample -= np.float32(t * rise)
        np.maximum(horizon, sample, out=horizon)
    return horizon > h + np.float32(tolerance)


def render(
    surface,
    lights,
    *,
    intensities=None,
    ambient: float = 0.0,
    specular: float = 0.0,
    shininess: float = 40.0,
    anisotropy: float = 0.0,
    anisotropy_angle: float = 0.0,
    sheen_colour=None,
    sheen_roughness: float = 0.5,
    cast_shadows: bool = False,
    noise: float = 0.0,
    seed: int = 0,
    wrap: bool | None = None,
    pixel_size_mm: float | None = None,
    vignetting: float = 0.0,
    return_masks: bool = False,
    progress=None,
):
    """Images (K, H, W, 3) float32, linear, of ``surface`` under each light.

    Distant lights give every pixel the same direction; near lights
    (:class:`~selvedge.capture.lights.NearLights`) give each pixel its own
    direction toward the light and the light's inverse-square and LED
    emission falloff, from the pixel's 3D point (its place on the swatch
    plane and its height), so the images are those of a real rig with LEDs
    a few tens of centimetres away.

    Parameters
    ----------
    surface : Surface, or (normals, albedo) or (normals, albedo, height)
        Normals (H, W, 3) unit, albedo (H, W, 3) or (H, W) linear; height
        (H, W) pixels is needed for ``cast_shadows``.
    lights : array_like (K, 3) or NearLights
        Directions toward distant lights (normalised here), or near point
        lights at positions in mm (then ``pixel_size_mm`` is needed).
    intensities : scalar, (K,) or (K, 3), optional
        Light intensities (RGB per light for (K, 3)); default 1.
    ambient : float
        Ambient light, adds ``ambient * albedo`` to every image.
    specular, shininess : float
        White Blinn-Phong highlight ``specular * max(0, n·h)^shininess``,
        only where the pixel faces the light.
    anisotropy, anisotropy_angle : float
        Stretch the highlight along a direction in the image plane (degrees
        counter-clockwise from +x): strength in [0, 1) as in
        ``KHR_materials_anisotropy``, the power along it from
        :func:`~selvedge.capture.material.anisotropic_exponent` (0: plain
        Blinn-Phong, computed as before).
    sheen_colour : float or (3,) linear RGB, optional
        Adds the Charlie sheen ``c · π D(n·h) V(n·l, n·v) max(0, n·l)``
        (:func:`~selvedge.capture.material.charlie_sheen`, three.js's sheen);
        None (the default) or 0: no sheen.
    sheen_roughness : float
        The sheen's roughness r in (0, 1] (distribution α = r²).
    cast_shadows : bool
        Zero the light's diffuse and specular terms where the height field
        blocks it (:func:`cast_shadow_mask`).
    noise : float
        Standard deviation of additive Gaussian noise, as a fraction of full
        scale (1.0), drawn from ``seed``.
    wrap : bool, optional
        Periodic borders for cast shadows.  A Surface is treated as an
        endless fabric: shadows are found on one whole-pixel tile of repeats
        (:meth:`Surface.tile_px`) and tiled (fast, exactly periodic) unless
        ``wrap=False`` (then the image's edges are extended).  Raw arrays
        default to False.
    pixel_size_mm : float, optional
        Size of a pixel on the swatch, mm: places pixels in the capture frame
        for near lights (heights in pixels are scaled by it too).
    vignetting : float
        The lens's exposure fall-off, the fraction lost in the image corners
        (:func:`vignetting_gain`); applied to every image, ambient included.
    return_masks : bool
        Also return a :class:`RenderMasks`.
    progress : callable(stage, done, total), optional
        Called with ``("render", k, K)`` as each image is done.

    Returns
    -------
    images : ndarray (K, H, W, 3) float32, not clipped
    masks : RenderMasks, only with ``return_masks``
    """
    tile = None  # (rows, cols) of one repeat, when shadows can be found on it
    height: np.ndarray | None
    if isinstance(surface, Surface):
        normals, albedo, height = surface.normal, surface.albedo, surface.height
        if wrap is not False:
            tile = surface.tile_px()
        if wrap is None:
            wrap = surface.whole_repeats
    else:
        parts = tuple(surface)
        if len(parts) not in (2, 3):
            raise ValueError("surface must be a Surface or a tuple (normals, albedo[, height])")
        normals, albedo = parts[0], parts[1]
        height = parts[2] if len(parts) == 3 else None
    wrap = bool(wrap)
    normals = np.asarray(normals, dtype=np.float32)
    if normals.ndim != 3 or normals.shape[2] != 3:
        raise ValueError(f"normals must have shape (H, W, 3), got {normals.shape}")
    rows, cols = normals.shape[:2]
    albedo = np.asarray(albedo, dtype=np.float32)
    if albedo.shape == (rows, cols):
        albedo = np.repeat(albedo[..., None], 3, axis=2)
    if albedo.shape != (rows, cols, 3):
        raise ValueError(f"albedo must have shape {(rows, cols, 3)} or {(rows, cols)}, got {albedo.shape}")
    if cast_shadows and height is None:
        raise ValueError("cast_shadows needs the height field: pass a Surface or (normals, albedo, height)")
    if specular < 0 or ambient < 0 or noise < 0 or shininess <= 0:
        raise ValueError("specular, ambient and noise must be >= 0 and shininess > 0")
    if not 0.0 <= anisotropy < 1.0:
        raise ValueError(f"anisotropy is a strength in [0, 1), got {anisotropy}; 0 renders an isotropic highlight")
    sheen = None
    if sheen_colour is not None:
        sheen = np.broadcast_to(np.asarray(sheen_colour, np.float32), (3,)).copy()
        if not np.all(np.isfinite(sheen)) or np.any(sheen < 0):
            raise ValueError(f"sheen_colour must be a non-negative linear RGB triple or scalar, got {sheen_colour!r}")
        if not np.any(sheen > 0):
            sheen = None
    if sheen is not None and not 0.0 < sheen_roughness <= 1.0:
        raise ValueError(f"sheen_roughness must be in (0, 1], got {sheen_roughness}")

    near = lights if isinstance(lights, NearLights) else None
    if near is not None:
        if pixel_size_mm is None or not pixel_size_mm > 0:
            raise ValueError("near lights need pixel_size_mm > 0 to place the pixels in mm")
        L = near.central_directions()
        relief_mm = None if height is None else np.asarray(height, np.float64) * pixel_size_mm
        points = pixel_points(slice(None), slice(None), (rows, cols), pixel_size_mm, height_mm=relief_mm)
    else:
        L = _unit_lights(lights)
    count = L.shape[0]
    E = light_intensities(intensities, count)
    images = np.empty((count, rows, cols, 3), np.float32)
    attached = np.empty((count, rows, cols), bool) if return_masks else None
    cast = np.zeros((count, rows, cols), bool) if return_masks else None
    spec_terms = np.empty((count, rows, cols), np.float32) if (return_masks and specular > 0) else None
    flat = normals.reshape(-1, 3)
    rng = np.random.default_rng(seed) if noise > 0 else None
    buffer = np.empty((rows, cols, 3), np.float32) if rng is not None else None
    # Below this n·h the highlight is < 1e-30: zero it rather than compute
    # float32 denormals (slow) from the power.
    spec_floor = np.float32(1e-30 ** (1.0 / shininess))
    vignette = vignetting_gain((rows, cols), vignetting)[..., None] if vignetting > 0 else None
    for k in range(count):
        falloff = None
        if near is None:
            ndotl = (flat @ L[k].astype(np.float32)).reshape(rows, cols)
        else:
            directions, falloff = near.light(k).field(points)
            directions, falloff = directions[0], falloff[0].reshape(rows, cols, 1)
            ndotl = np.einsum("nc,nc->n", flat, directions).reshape(rows, cols)
        shade = np.maximum(ndotl, np.float32(0.0))
        if attached is not None:  # return_masks
            attached[k] = ndotl <= 0
        if cast_shadows:
            assert height is not None  # checked above
            if tile is not None:
                # The fabric repeats: march over one repeat with periodic borders.
                ty, tx = tile
                one = cast_shadow_mask(height[:ty, :tx], L[k], wrap=True, max_steps=max(rows, cols))
                blocked = np.tile(one, (-(-rows // ty), -(-cols // tx)))[:rows, :cols]
            else:
                blocked = cast_shadow_mask(height, L[k], wrap=wrap)
            blocked &= ndotl > 0
            shade[blocked] = 0.0
            if cast is not None:  # return_masks
                cast[k] = blocked
        image = images[k]
        np.multiply(albedo, shade[..., None], out=image)
        if specular > 0 or sheen is not None:  # both lobes look along the half vector (camera on +z)
            if near is None:
                half = L[k] + np.array([0.0, 0.0, 1.0])
                half = (half / np.linalg.norm(half)).astype(np.float32)
                ndoth = (flat @ half).reshape(rows, cols)
            else:
                half = directions + np.array([0.0, 0.0, 1.0], dtype=np.float32)
                half /= np.linalg.norm(half, axis=1, keepdims=True)
                ndoth = np.einsum("nc,nc->n", flat, half).reshape(rows, cols)
            # The highlight clamps ndoth in place; the sheen reads it as it is.
            sheen_ndoth = ndoth.copy() if sheen is not None and specular > 0 else ndoth
        if specular > 0:
            dark = (ndoth <= spec_floor) | (shade <= 0)  # no highlight facing away or in a cast shadow
            if anisotropy > 0:
                half_field = half if near is None else half.reshape(rows, cols, 3)
                spec = specular_lobe(normals, half_field, shininess=shininess, anisotropy=anisotropy,
                                     anisotropy_angle=anisotropy_angle)
            else:
                np.maximum(ndoth, spec_floor, out=ndoth)
                spec = np.power(ndoth, np.float32(shininess))
            spec *= np.float32(specular)
            spec[dark] = 0.0
            image += spec[..., None]
            if spec_terms is not None:
                spec_terms[k] = spec
        if sheen is not None:
            # shade is 0 facing away and in cast shadows, so the sheen is too.
            term = charlie_sheen(sheen_ndoth, shade, normals[..., 2], roughness=sheen_roughness)
            image += term[..., None] * sheen
        if not np.all(E[k] == 1.0):
            image *= E[k]
        if falloff is not None:
            image *= falloff
        if ambient > 0:
            image += np.float32(ambient) * albedo
        if vignette is not None:
            image *= vignette
        if rng is not None:
            assert buffer is not None  # allocated with rng
            rng.standard_normal(out=buffer, dtype=np.float32)
            buffer *= np.float32(noise)
            image += buffer
        if progress is not None:
            progress("render", k + 1, count)
    if return_masks:
        assert attached is not None and cast is not None  # allocated with return_masks
        return images, RenderMasks(attached=attached, cast=cast, specular=spec_terms)
    return images


def default_lights(count: int = 8, slant: float = 45.0, *, tilt_offset: float = 0.0):
    """A ring of ``count`` lights at one ``slant`` (degrees), tilts every 360/count degrees.

    Returns unit directions (count, 3), tilts ``tilt_offset + k * 360 / count``.
    The default 8 lights at 45° keep every normal up to 45° from the camera
    lit by at least half of them.
    """
    count = int(count)
    if count < 3:
        raise ValueError(f"photometric stereo needs at least 3 lights, got {count}")
    if not 0.0 < slant < 90.0:
        raise ValueError(f"slant must be between 0 and 90 degrees, got {slant}")
    tilts = float(tilt_offset) + np.arange(count) * (360.0 / count)
    return direction_from_tilt_slant(tilts, np.full(count, float(slant)))
