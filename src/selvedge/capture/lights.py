"""Light directions: conversions, validation and the layout's error figures.

Frame: x to the image's right, y to its top, z toward the camera.  A light
is the unit vector toward it; tilt τ is measured from +x toward +y, slant σ
from +z, so ``l = (cos τ sin σ, sin τ sin σ, cos σ)``.
"""

from __future__ import annotations

from dataclasses import dataclass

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


@dataclass(frozen=True)
class NearLights:
    """Point lights at known positions near the swatch (LEDs a few tens of centimetres away).

    Positions are in millimetres in the capture frame: origin at the image
    centre on the swatch plane z = 0, x to the image's right, y to its top,
    z toward the camera.  A point X on the swatch sees light k from the
    direction ``l = (P_k - X) / |P_k - X|`` with the relative irradiance

    ``a_k(X) = (|P_k - O|² / |P_k - X|²) · (cos θ_k(X) / cos θ_k(O))^μ_k``

    (inverse-square falloff and an LED's cos-power emission about its axis
    ``d_k``, ``cos θ = d_k · (X - P_k) / |X - P_k|``), normalised to 1 at the
    frame's centre O, so a light's intensity keeps its meaning: the
    irradiance it gives the centre of the swatch.

    Attributes
    ----------
    positions : ndarray, shape (K, 3)
        Light positions, mm; every z must be positive.
    axes : ndarray, shape (K, 3), optional
        Unit vectors along which each LED emits most; default: from the
        light toward the frame's centre.
    anisotropy : ndarray, shape (K,), optional
        Cos-power μ of each LED's emission (0, the default: isotropic).

    References
    ----------
    R. Mecca, A. Wetzler, A. M. Bruckstein and R. Kimmel, "Near field
    photometric stereo with point light sources", SIAM J. Imaging Sciences
    7(4), 2014; Y. Quéau, B. Durix, T. Wu, D. Cremers, F. Lauze and
    J.-D. Durou, "LED-based photometric stereo: modeling, calibration and
    numerical solution", J. Math. Imaging Vision 60, 2018.
    """

    positions: np.ndarray
    axes: np.ndarray | None = None
    anisotropy: np.ndarray | None = None

    def __post_init__(self) -> None:
        positions = np.asarray(self.positions, dtype=np.float64)
        if positions.ndim != 2 or positions.shape[1] != 3:
            raise ValueError(f"light positions must have shape (K, 3) in mm, got {positions.shape}")
        if not np.all(np.isfinite(positions)):
            raise ValueError("light positions must be finite numbers (mm)")
        if np.any(positions[:, 2] <= 0):
            k = int(np.argmax(positions[:, 2] <= 0))
            raise ValueError(
                f"light {k + 1} is at z = {positions[k, 2]:g} mm, at or below the swatch plane; "
                "near lights must have z > 0 (toward the camera)"
            )
        count = len(positions)
        if self.axes is None:
            axes = -positions / np.linalg.norm(positions, axis=1, keepdims=True)
        else:
            axes = np.asarray(self.axes, dtype=np.float64)
            if axes.shape != (count, 3):
                raise ValueError(f"LED axes must have shape ({count}, 3), got {axes.shape}")
            length = np.linalg.norm(axes, axis=1, keepdims=True)
            if not np.all(np.isfinite(length)) or np.any(length < 1e-12):
                raise ValueError("every LED axis needs a finite, non-zero vector")
            axes = axes / length
        mu = np.zeros(count) if self.anisotropy is None else np.broadcast_to(
            np.asarray(self.anisotropy, dtype=np.float64), (count,)
        ).copy()
        if not np.all(np.isfinite(mu)) or np.any(mu < 0):
            raise ValueError("LED anisotropy (cos power) must be a finite number >= 0")
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "anisotropy", mu)

    def __len__(self) -> int:
        return len(self.positions)

    def light(self, k: int) -> "NearLights":
        """Light ``k`` alone (its field costs K times less memory than all of them)."""
        assert self.axes is not None and self.anisotropy is not None  # set in __post_init__
        return NearLights(self.positions[k : k + 1], self.axes[k : k + 1], self.anisotropy[k : k + 1])

    def central_directions(self) -> np.ndarray:
        """(K, 3) unit directions toward each light from the frame's centre."""
        return self.positions / np.linalg.norm(self.positions, axis=1, keepdims=True)

    def field(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Directions toward the lights and relative irradiance at surface points.

        Parameters
        ----------
        points : ndarray, shape (N, 3)
            Points in mm in the capture frame (see :func:`pixel_points`).

        Returns
        -------
        directions : ndarray, shape (K, N, 3), float32
            Unit vectors from each point toward each light.
        falloff : ndarray, shape (K, N), float32
            ``a_k(X)`` above: 1 at the frame's centre.
        """
        X = np.asarray(points, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != 3:
            raise ValueError(f"points must have shape (N, 3) in mm, got {X.shape}")
        offset = self.positions[:, None, :] - X[None]  # (K, N, 3) toward the light
        distance2 = np.einsum("knc,knc->kn", offset, offset)
        distance = np.sqrt(distance2)
        directions = offset / distance[..., None]
        centre2 = np.einsum("kc,kc->k", self.positions, self.positions)
        falloff = centre2[:, None] / distance2
        assert self.axes is not None and self.anisotropy is not None  # set in __post_init__
        if np.any(self.anisotropy > 0):
            cos = np.maximum(-np.einsum("knc,kc->kn", directions, self.axes), 0.0)
            cos0 = np.maximum(-(self.central_directions() * self.axes).sum(axis=1), 1e-9)
            falloff *= (cos / cos0[:, None]) ** self.anisotropy[:, None]
        return directions.astype(np.float32), falloff.astype(np.float32)


def pixel_points(
    rows: slice | np.ndarray,
    cols: slice | np.ndarray,
    shape: tuple[int, int],
    pixel_size_mm: float,
    *,
    height_mm: np.ndarray | None = None,
) -> np.ndarray:
    """Capture-frame points (mm) of pixel centres, for near-light fields.

    The origin is the image centre on the swatch plane z = 0, x to the
    right, y up: pixel (row r, col c) of an (H, W) image is at
    ``x = (c - (W - 1) / 2) · s``, ``y = ((H - 1) / 2 - r) · s``.

    Parameters
    ----------
    rows, cols : slice or ndarray of int
        The pixels: a grid (slices) or matching index arrays.
    shape : (H, W)
        Image size.
    pixel_size_mm : float
        Size of a pixel on the swatch plane, mm.
    height_mm : ndarray, optional
        z of each point (same shape as the selected pixels), default 0.

    Returns
    -------
    points : ndarray, shape (N, 3), float64
    """
    if not pixel_size_mm > 0:
        raise ValueError(f"pixel_size_mm must be positive, got {pixel_size_mm}")
    H, W = shape
    if isinstance(rows, slice) or isinstance(cols, slice):
        r = np.arange(H)[rows] if isinstance(rows, slice) else np.asarray(rows)
        c = np.arange(W)[cols] if isinstance(cols, slice) else np.asarray(cols)
        r, c = (a.ravel() for a in np.meshgrid(r, c, indexing="ij"))
    else:
        r, c = np.asarray(rows).ravel(), np.asarray(cols).ravel()
    x = (c - (W - 1) / 2.0) * pixel_size_mm
    y = ((H - 1) / 2.0 - r) * pixel_size_mm
    z = np.zeros_like(x, dtype=np.float64) if height_mm is None else np.asarray(height_mm, np.float64).ravel()
    return np.stack([x, y, z], axis=1)
