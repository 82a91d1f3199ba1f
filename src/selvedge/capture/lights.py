"""Light directions: conversions, validation and the layout's error figures.

Frame: x to the image's right, y to its top, z toward the camera.  A light
is the unit vector toward it; tilt τ is measured from +x toward +y, slant σ
from +z, so ``l = (cos τ sin σ, sin τ sin σ, cos σ)``.
"""

from __future__ import annotations

import numpy as np

#: Two lights closer than this (degrees) count as the same light.
REPEATED_ANGLE_DEG = 0.5
#: Layouts whose light matrix is worse conditioned than this are refused.
MAX_CONDITION = 1e3


def direction_from_tilt_slant(tilt: np.ndarray | float, slant: np.ndarray | float) -> np.ndarray:
    """Unit light vectors from tilt and slant in degrees.

    Returns
    -------
    directions : ndarray, shape (..., 3)
    """
    tau = np.radians(np.asarray(tilt, dtype=np.float64))
    sigma = np.radians(np.asarray(slant, dtype=np.float64))
    tau, sigma = np.broadcast_arrays(tau, sigma)
    return np.stack(
        [np.cos(tau) * np.sin(sigma), np.sin(tau) * np.sin(sigma), np.cos(sigma)], axis=-1
    )


def tilt_slant_from_direction(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tilt in [0, 360) and slant in [0, 180] degrees of light vectors (..., 3)."""
    d = np.asarray(directions, dtype=np.float64)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    tilt = np.degrees(np.arctan2(d[..., 1], d[..., 0])) % 360.0
    slant = np.degrees(np.arccos(np.clip(d[..., 2], -1.0, 1.0)))
    return tilt, slant


def validate_lights(directions: np.ndarray, *, names: list[str] | None = None) -> np.ndarray:
    """Check a light layout and return it as unit vectors.

    Parameters
    ----------
    directions : array_like, shape (K, 3)
        Vectors toward the lights, any length.
    names : list of str, optional
        Image names, to say which light is wrong.

    Returns
    -------
    lights : ndarray, shape (K, 3), float64, unit rows.

    Raises
    ------
    ValueError
        Fewer than 3 lights; NaN, infinite or zero vectors; lights at or below
        the surface (z <= 0); two lights in the same direction; a layout whose
        directions are (nearly) coplanar, so the normal is not determined.
    """
    d = np.asarray(directions, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"light directions must have shape (K, 3), got {d.shape}")
    label = (lambda k: names[k]) if names is not None else (lambda k: f"light {k + 1}")
    if d.shape[0] < 3:
        raise ValueError(f"photometric stereo needs at least 3 lights, got {d.shape[0]}")
    bad = ~np.all(np.isfinite(d), axis=1)
    if np.any(bad):
        raise ValueError(f"{label(int(np.argmax(bad)))} has a NaN or infinite direction; fix its vector")
    length = np.linalg.norm(d, axis=1)
    if np.any(length < 1e-9):
        raise ValueError(f"{label(int(np.argmin(length)))} has a zero direction vector; give its direction")
    unit = d / length[:, None]
    below = unit[:, 2] <= 1e-6
    if np.any(below):
        k = int(np.argmax(below))
        raise ValueError(
            f"{label(k)} is at or below the surface (z = {unit[k, 2]:.3f}); lights must have z > 0 "
            "(toward the camera)"
        )
    cosines = unit @ unit.T
    np.fill_diagonal(cosines, -1.0)
    a, b = np.unravel_index(np.argmax(cosines), cosines.shape)
    if cosines[a, b] > np.cos(np.radians(REPEATED_ANGLE_DEG)):
        raise ValueError(
            f"{label(int(a))} and {label(int(b))} have the same direction; each image needs its own light"
        )
    cond = condition_number(unit)
    if cond > MAX_CONDITION:
        raise ValueError(
            f"the lights are (nearly) coplanar (condition number {cond:.3g}); spread their tilts and slants"
        )
    return unit


def condition_number(lights: np.ndarray) -> float:
    """2-norm condition number of the (K, 3) light matrix (inf when rank-deficient)."""
    s = np.linalg.svd(np.asarray(lights, dtype=np.float64), compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def noise_amplification(lights: np.ndarray) -> float:
    """How image noise grows into error of the scaled normal ρn under least squares.

    With i = L (ρn) + e and i.i.d. noise of standard deviation s, the
    least-squares estimate has covariance s² (LᵀL)⁻¹, so its RMS error is
    ``s * sqrt(trace((LᵀL)⁻¹))``.  The returned factor is that square root:
    lower is better.  Its least possible value is ``3 / sqrt(K)``, reached
    when LᵀL = (K/3) I, e.g. K lights evenly spread in tilt at 54.7° slant.
    """
    L = np.asarray(lights, dtype=np.float64)
    gram = L.T @ L
    try:
        return float(np.sqrt(np.trace(np.linalg.inv(gram))))
    except np.linalg.LinAlgError:
        return float("inf")
