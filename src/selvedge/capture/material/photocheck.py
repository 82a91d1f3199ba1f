"""The sample page's photo check, computed in Python as its shader and script compute it.

Each photograph is re-rendered from the web maps under its own light, once with the sample's fitted
material and once with the fixed parameters, and compared with the photograph
(``web/src/sample/photoCheck.ts``; the catalogue's :mod:`selvedge.catalogue.photocheck` runs it on
synthetic swatches with ground truth).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selvedge.capture.material.lobes import ShadingFit, charlie_sheen, specular_lobe

__all__ = ["PhotoCheck", "photo_check"]


@dataclass(frozen=True)
class PhotoCheck:
    """The sample page's photo check of one photograph, as :func:`photo_check` computes it.

    Attributes
    ----------
    fitted_mean, fitted_rms : float or None
        Mean and RMS of |photo − re-render| with the fitted material, % of the photo's mean luminance;
        None without a fit.
    fitted_gain : float or None
        The exposure fitted to the photo for that re-render.
    fixed_mean, fixed_rms : float
        The same with the fixed parameters (Blinn-Phong power 40 × the gloss map).
    fixed_gain, fixed_level : float
        Their exposure and highlight level, both fitted to the photo.
    """

    fitted_mean: float | None
    fitted_rms: float | None
    fitted_gain: float | None
    fixed_mean: float
    fixed_rms: float
    fixed_gain: float
    fixed_level: float


def _srgb_decode8(values: np.ndarray) -> np.ndarray:
    c = np.arange(256) / 255.0
    table = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return table[values]


def _gpu_output8(linear: np.ndarray) -> np.ndarray:
    """three.js's sRGB output (``sRGBTransferOETF``, clamped) written to an 8-bit canvas, then read back."""
    v = np.clip(linear.astype(np.float32), 0.0, None)
    encoded = np.where(v <= 0.0031308, v * 12.92, np.power(v, np.float32(0.41666)) * 1.055 - 0.055)
    return np.round(np.clip(encoded, 0.0, 1.0) * 255.0).astype(np.uint8)


def _photo_compare(photo_linear, render8, highlight8):
    """photoCheck.ts's compare(): gain (and highlight level), mean and RMS % of the photo's mean."""
    weights = np.array([0.2126, 0.7152, 0.0722])
    yp = photo_linear @ weights
    render = _srgb_decode8(render8)
    yd = render @ weights
    yh = _srgb_decode8(highlight8[..., 0]) if highlight8 is not None else np.zeros_like(yd)
    pd, dd, ph, hh, dh = (float(np.sum(a * b)) for a, b in ((yp, yd), (yd, yd), (yp, yh), (yh, yh), (yd, yh)))
    gain, level = (pd / dd if dd > 0 else 1.0), 0.0
    determinant = dd * hh - dh * dh
    if highlight8 is not None and determinant > 1e-12 * dd * hh:
        g, lv = (pd * hh - ph * dh) / determinant, (ph * dd - pd * dh) / determinant
        if lv > 0 and g > 0:
            gain, level = g, lv
    scaled = gain * render + level * yh[..., None]
    error = np.abs(photo_linear - scaled)
    photo_mean = float(yp.mean())
    if photo_mean <= 0:
        return gain, level, 0.0, 0.0
    return gain, level, 100.0 * float(error.mean()) / photo_mean, 100.0 * float(np.sqrt((error**2).mean())) / photo_mean


def photo_check(
    photo: np.ndarray,
    albedo: np.ndarray,
    normal: np.ndarray,
    light,
    fit: ShadingFit | dict | None = None,
    *,
    power: float = 40.0,
) -> PhotoCheck:
    """The sample page's check of one photograph, computed as its shader and script compute it.

    The flat swatch is re-rendered head-on under the photograph's light (directional, no ambient) from
    the web maps, in linear light, written as 8-bit sRGB and read back, as the browser does, two ways:
    with the fitted material (Lambert + the fit's specular lobe and sheen, :func:`specular_lobe` and
    :func:`charlie_sheen`; one exposure gain fitted by least squares on linear luminance) and with the
    fixed parameters (Lambert + ``gloss · max(0, n·h)^power``, gain and highlight level fitted).  The
    difference is the per-channel mean (and RMS) of |photo − scaled render| in linear light, in % of the
    photo's mean luminance (``web/src/sample/photoCheck.ts``).

    Parameters
    ----------
    photo : ndarray, shape (H, W, 3), uint8
        The photograph's web copy (sRGB), decoded.
    albedo : ndarray, shape (H, W, 3) or (H, W, 4), uint8
        The web albedo (sRGB reflectance; alpha ignored).
    normal : ndarray, shape (H, W, 4), uint8
        The web normal map: RGB = (n + 1) / 2, alpha = gloss.
    light : array_like, shape (3,)
        Direction toward the photograph's light (capture frame).
    fit : ShadingFit or its ``to_dict()``, optional
        The sample's fitted material; None (or a fit without lobes): no fitted figures.
    power : float
        The fixed Blinn-Phong power.

    Returns
    -------
    PhotoCheck

    Raises
    ------
    ValueError
        Images of other shapes or sizes than each other (resize the maps to the photograph first).
    """
    photo = np.asarray(photo)
    albedo = np.asarray(albedo)
    normal = np.asarray(normal)
    if photo.ndim != 3 or photo.shape[2] != 3 or photo.dtype != np.uint8:
        raise ValueError(f"photo must be an (H, W, 3) uint8 sRGB image, got {photo.shape} {photo.dtype}")
    if albedo.shape[:2] != photo.shape[:2] or albedo.ndim != 3 or albedo.shape[2] not in (3, 4):
        raise ValueError(f"albedo must be (H, W, 3 or 4) = {photo.shape[:2]} like the photo, got {albedo.shape}; "
                         "resize the web maps to the photograph")
    if normal.shape != (*photo.shape[:2], 4):
        raise ValueError(f"normal must be (H, W, 4) = ({photo.shape[0]}, {photo.shape[1]}, 4), got {normal.shape}")
    direction = np.asarray(light, np.float64).reshape(3)
    direction = (direction / np.linalg.norm(direction)).astype(np.float32)
    texel = normal.astype(np.float32) / 255.0
    n = texel[..., :3] * 2.0 - 1.0
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    gloss = texel[..., 3]
    rho = _srgb_decode8(albedo[..., :3]).astype(np.float32)
    ndotl = n @ direction
    diffuse = np.maximum(ndotl, 0.0)
    half = direction + np.array([0.0, 0.0, 1.0], np.float32)
    half = half / np.linalg.norm(half)
    ndoth = n @ half
    highlight = np.where(diffuse > 0, gloss * np.power(np.maximum(ndoth, 0.0), np.float32(power)), 0.0)
    photo_linear = _srgb_decode8(photo)
    base = rho * diffuse[..., None]
    fixed = _photo_compare(photo_linear, _gpu_output8(base), _gpu_output8(np.repeat(highlight[..., None], 3, -1)))

    if isinstance(fit, ShadingFit):
        fit = fit.to_dict()
    specular = float(fit.get("specular") or 0.0) if fit else 0.0
    shininess = fit.get("shininess") if fit else None
    sheen_roughness = fit.get("sheen_roughness") if fit else None
    colour = np.asarray(fit.get("sheen_colour") or (0.0, 0.0, 0.0), np.float32) if fit else np.zeros(3, np.float32)
    has_specular = specular > 0 and shininess is not None
    has_sheen = sheen_roughness is not None and float(colour.max()) > 0
    fitted = None
    if has_specular or has_sheen:
        render = base.copy()
        lit = diffuse > 0
        if has_specular:
            assert fit is not None
            strength = float(fit.get("anisotropy") or 0.0)
            angle = fit.get("anisotropy_angle")
            lobe = specular_lobe(n, half, shininess=float(shininess or 0.0),
                                 anisotropy=strength if angle is not None else 0.0,
                                 anisotropy_angle=float(angle or 0.0))
            render += np.where(lit, np.float32(specular) * lobe, 0.0)[..., None]
        if has_sheen:
            sheen = charlie_sheen(ndoth, ndotl, n[..., 2], roughness=float(sheen_roughness or 1.0))
            render += np.where(lit, sheen, 0.0)[..., None] * colour
        fitted = _photo_compare(photo_linear, _gpu_output8(render), None)
    return PhotoCheck(
        fitted_mean=None if fitted is None else fitted[2], fitted_rms=None if fitted is None else fitted[3],
        fitted_gain=None if fitted is None else fitted[0],
        fixed_mean=fixed[2], fixed_rms=fixed[3], fixed_gain=fixed[0], fixed_level=fixed[1],
    )
