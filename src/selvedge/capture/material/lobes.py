"""The lobes beyond Lambert, as the renderer and the viewer draw them, and one sample's fitted parameters.

The model is :mod:`selvedge.capture.material`'s: a Blinn-Phong highlight (Ashikhmin–Shirley when
anisotropic) and a Charlie sheen.  :func:`specular_lobe` and :func:`charlie_sheen` are the reference
implementations (the synthetic renderer draws its ground truth with them); the solvers evaluate the same
functions, with their derivatives, through :mod:`selvedge.capture.material.terms`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = ["MODEL", "ShadingFit", "anisotropic_exponent", "charlie_sheen", "shininess_roughness", "specular_lobe"]

#: The name and version of the model the parameters belong to (stored with them).
MODEL = "selvedge-shading-1"

#: sin²θ_h floor of three.js's Charlie distribution (keeps the power finite at n·h = 1).
_SIN2_FLOOR = 0.0078125
#: Least sheen roughness fitted: sharper sheens are confused with the albedo on flat weaves (a tiny lobe
#: times a large colour), and fabrics' sheens are broad (0.3 to 1).
_SHEEN_MIN = 0.3
#: Below this n·h the highlight is negligible (as in the renderer): zero, not a denormal power.
_SPEC_FLOOR = 1e-30


def shininess_roughness(shininess: float) -> float:
    """Perceptual (glTF) roughness √α of a Blinn-Phong power, ``α = √(2 / (m + 2))`` (Walter et al. 2007)."""
    return float(math.sqrt(math.sqrt(2.0 / (float(shininess) + 2.0))))


def anisotropic_exponent(shininess: float, strength: float) -> float:
    """The power m_t along the anisotropy direction for power m across it and strength a (see :mod:`selvedge.capture.material`)."""
    alpha = math.sqrt(2.0 / (float(shininess) + 2.0))
    alpha_t = alpha + (1.0 - alpha) * float(strength) ** 2
    return max(2.0 / (alpha_t * alpha_t) - 2.0, 0.0)


def specular_lobe(
    normals: np.ndarray,
    half: np.ndarray,
    *,
    shininess: float,
    anisotropy: float = 0.0,
    anisotropy_angle: float = 0.0,
) -> np.ndarray:
    """The specular term ``max(0, n·h)^e(h)`` (weight 1) for normals (..., 3) and half vectors (..., 3).

    Parameters
    ----------
    normals, half : ndarray, shape (..., 3)
        Unit normals and unit half vectors, broadcast against each other.
    shininess : float
        Blinn-Phong power m (across the anisotropy direction).
    anisotropy : float
        Strength a in [0, 1); 0 is plain Blinn-Phong (computed as ``(n·h)^m``).
    anisotropy_angle : float
        Direction t in the image plane, degrees counter-clockwise from +x.

    Returns
    -------
    ndarray, shape of the broadcast (...,)
        float32 when the inputs are float32; 0 where n·h <= 0.
    """
    n = np.asarray(normals)
    h = np.asarray(half)
    dtype = np.result_type(n.dtype, h.dtype, np.float32)
    ndoth = np.einsum("...c,...c->...", n, h).astype(dtype, copy=False)
    floor = dtype.type(_SPEC_FLOOR ** (1.0 / max(float(shininess), 1e-6)))
    dark = ndoth <= floor
    base = np.maximum(ndoth, floor)
    if anisotropy <= 0:
        value = np.power(base, dtype.type(shininess))
    else:
        m_t = anisotropic_exponent(shininess, anisotropy)
        theta = math.radians(float(anisotropy_angle))
        t = np.array([math.cos(theta), math.sin(theta), 0.0], dtype)
        tangent = t - np.einsum("...c,c->...", n, t)[..., None] * n  # t projected onto the tangent plane
        tangent = tangent / np.maximum(np.linalg.norm(tangent, axis=-1, keepdims=True), dtype.type(1e-12))
        ht = np.einsum("...c,...c->...", h, tangent)
        across = np.maximum(1.0 - ndoth * ndoth, 0.0)  # (h·t)² + (h·b)²
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.where(across > 1e-12, np.minimum(ht * ht / np.maximum(across, 1e-30), 1.0), 0.5)
        exponent = (m_t * share + float(shininess) * (1.0 - share)).astype(dtype)
        value = np.power(base, exponent)
    value = np.asarray(value, dtype)
    value[dark] = 0.0
    return value


def charlie_sheen(ndoth: np.ndarray, ndotl: np.ndarray, ndotv: np.ndarray, *, roughness: float) -> np.ndarray:
    """The sheen term ``π D(n·h) V(n·l, n·v) max(0, n·l)`` (colour 1), three.js's ``BRDF_Sheen`` × π n·l.

    Parameters
    ----------
    ndoth, ndotl, ndotv : ndarray
        Cosines (broadcast); ``ndotl`` <= 0 gives 0.
    roughness : float
        Sheen roughness r in (0, 1]; the distribution's α = r².

    Returns
    -------
    ndarray
        Same dtype as ``ndoth`` (float32 or float64).
    """
    if not 0.0 < roughness <= 1.0:
        raise ValueError(f"sheen roughness must be in (0, 1], got {roughness}; 0.3 to 0.8 suits most fabrics")
    h = np.asarray(ndoth)
    dtype = np.result_type(h.dtype, np.float32)
    inv_alpha = 1.0 / (float(roughness) ** 2)
    sin2 = np.maximum(1.0 - h * h, _SIN2_FLOOR)
    distribution = (2.0 + inv_alpha) * np.power(sin2, 0.5 * inv_alpha) / (2.0 * math.pi)
    nl = np.maximum(np.asarray(ndotl), 0.0)
    nv = np.clip(np.asarray(ndotv), 1e-4, 1.0)
    visibility = 1.0 / (4.0 * (nl + nv - nl * nv))
    return np.asarray(math.pi * distribution * visibility * nl, dtype)


@dataclass(frozen=True)
class ShadingFit:
    """One sample's shading parameters beyond Lambert (see :mod:`selvedge.capture.material`).

    Attributes
    ----------
    specular : float
        Weight s of the white specular lobe (linear units of the albedo); 0 when none was found.
    shininess : float or None
        Blinn-Phong power m (across the anisotropy direction); None without a specular lobe.
    roughness : float or None
        The same as a perceptual (glTF) roughness, :func:`shininess_roughness`.
    anisotropy : float
        Strength a in [0, 1) (``KHR_materials_anisotropy``'s); 0: isotropic.
    anisotropy_angle : float or None
        Direction of the stretched highlight in the image plane, degrees in [0, 180) counter-clockwise
        from +x; None when isotropic.
    sheen_colour : (float, float, float)
        Linear RGB sheen colour c (``sheenColorFactor``); zeros when none was found.
    sheen_roughness : float or None
        Sheen roughness r (``sheenRoughnessFactor``); None without sheen.
    pixels, observations : int
        Pixels and (pixel, light) observations the fit pooled.
    rms_lambert, rms : float
        RMS of the residual photo − ρ max(0, l·n) over those observations, and what remains after the fit.
    """

    specular: float
    shininess: float | None
    roughness: float | None
    anisotropy: float
    anisotropy_angle: float | None
    sheen_colour: tuple[float, float, float]
    sheen_roughness: float | None
    pixels: int
    observations: int
    rms_lambert: float
    rms: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the fields rounded to 6 significant digits, the model's name under ``model``."""

        def tidy(value: Any) -> Any:
            if isinstance(value, float):
                return float(f"{value:.6g}")
            if isinstance(value, (tuple, list)):
                return [tidy(v) for v in value]
            return value

        return {"model": MODEL, **{key: tidy(value) for key, value in asdict(self).items()}}
