"""Planning a light layout and judging one before the capture.

The error figures come from least squares: with ``i = L (ρn) + e`` and i.i.d.
image noise of standard deviation s, the estimate of the scaled normal ρn has
covariance ``s² (LᵀL)⁻¹``.  Everything here is a property of that matrix.

For ``K >= 3`` lights evenly spaced in tilt at one slant σ,
``LᵀL = diag(K/2 sin²σ, K/2 sin²σ, K cos²σ)``, so the noise amplification is
``sqrt(4 / (K sin²σ) + 1 / (K cos²σ))``.  Setting its derivative in ``sin²σ``
to zero gives ``sin²σ = 2/3``, i.e. ``σ = arctan(√2) ≈ 54.74°``
(:data:`OPTIMAL_RING_SLANT`), where ``LᵀL = (K/3) I`` and the amplification
reaches its bound ``3 / sqrt(K)``.  Frame and angles as in
:mod:`selvedge.capture.lights`.
"""

from __future__ import annotations

import math
import operator
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from selvedge.capture.lights import (
    condition_number,
    direction_from_tilt_slant,
    noise_amplification,
    tilt_slant_from_direction,
    validate_lights,
)

#: Slant (degrees) that minimises the noise amplification of an even ring: arctan(√2).
OPTIMAL_RING_SLANT = math.degrees(math.atan(math.sqrt(2.0)))

#: Condition numbers above this earn a "near-degenerate" warning.
WARN_CONDITION = 30.0
#: Two lights closer than this (degrees) earn a warning.
WARN_SEPARATION_DEG = 5.0
#: All lights within this slant of the camera axis: x/y of the normal poorly determined.
WARN_LOW_SLANT_DEG = 15.0
#: Lights beyond this slant are grazing: cast shadows, and a poor z if all are.
WARN_HIGH_SLANT_DEG = 75.0
#: A largest gap between neighbouring tilts wider than this means a one-sided layout.
WARN_TILT_GAP_DEG = 180.0
#: Tilt imbalance (0 for an even ring, see :class:`LayoutAssessment`) above this is "uneven".
WARN_TILT_IMBALANCE = 0.1
#: Lights within this slant of the axis have no meaningful tilt; tilt checks skip them.
OVERHEAD_SLANT_DEG = 1.0


@dataclass(frozen=True)
class LayoutAssessment:
    """The error figures of a light layout and what is wrong with it.

    Attributes
    ----------
    count : int
        Number of lights K.
    names : tuple of str
        A label per light (image names, or ``"light 1"``...).
    tilts, slants : tuple of float
        Per light, in degrees (tilt in [0, 360), from +x toward +y).
    condition_number : float
        2-norm condition number of the (K, 3) light matrix; 1 is ideal.
    noise_amplification : float
        ``sqrt(trace((LᵀL)⁻¹))``: RMS error of ρn per unit image noise.
    ideal_amplification : float
        The least possible amplification for K lights, ``3 / sqrt(K)``.
    efficiency : float
        ``ideal_amplification / noise_amplification``, in (0, 1]; 1 is optimal.
    min_separation : float
        Smallest angle between two lights, degrees.
    axis_noise : tuple of float
        ``sqrt(diag((LᵀL)⁻¹))``: the x, y and z parts of the amplification.
        High slants leave z weak, low slants leave x and y weak.
    largest_tilt_gap : float
        Widest empty sector between neighbouring tilts, degrees (lights
        within 1° of overhead are left out; 360 when fewer than two remain).
    tilt_imbalance : float
        How far the tilts are from an even ring, 0 (balanced) to 1 (all
        lights at one tilt): the larger of the normalised first and second
        circular harmonics ``|Σ w e^{iτ}| / Σ w`` (w = sin σ cos σ, which
        couples x/y with z) and ``|Σ sin²σ e^{2iτ}| / Σ sin²σ`` (which makes
        x and y unequal).  Two even rings together are still balanced.
    warnings : tuple of str
        Plain-language problems, each saying what to change; empty when the
        layout is good.
    """

    count: int
    names: tuple[str, ...]
    tilts: tuple[float, ...]
    slants: tuple[float, ...]
    condition_number: float
    noise_amplification: float
    ideal_amplification: float
    efficiency: float
    min_separation: float
    axis_noise: tuple[float, float, float]
    largest_tilt_gap: float
    tilt_imbalance: float
    warnings: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (lists instead of tuples)."""
        out = asdict(self)
        for key, value in out.items():
            if isinstance(value, tuple):
                out[key] = list(value)
        return out


def plan_lights(count: int, *, slant: float, tilt_offset: float = 0.0) -> np.ndarray:
    """A ring of lights evenly spaced in tilt at one slant.

    Parameters
    ----------
    count : int
        Number of lights, at least 3.
    slant : float
        Angle from the camera axis in degrees, strictly between 0 and 90.
        :data:`OPTIMAL_RING_SLANT` (≈ 54.74°) gives the least noise.
    tilt_offset : float, optional
        Tilt of the first light in degrees (0: to the image's right).

    Returns
    -------
    lights : ndarray, shape (count, 3)
        Unit vectors toward the lights; light k has tilt
        ``tilt_offset + 360 k / count``.

    Raises
    ------
    ValueError
        ``count`` not an integer >= 3, or ``slant`` outside (0, 90).

    Examples
    --------
    >>> plan_lights(4, slant=45.0).round(3)
    array([[ 0.707,  0.   ,  0.707],
           [ 0.   ,  0.707,  0.707],
           [-0.707,  0.   ,  0.707],
           [-0.   , -0.707,  0.707]])
    """
    if isinstance(count, bool):
        raise ValueError(f"count must be an integer >= 3, got {count!r}")
    try:
        count = operator.index(count)
    except TypeError:
        raise ValueError(f"count must be an integer >= 3, got {count!r}") from None
    if count < 3:
        raise ValueError(f"photometric stereo needs at least 3 lights; got count={count}, use 3 or more")
    slant = float(slant)
    if not (0.0 < slant < 90.0):
        raise ValueError(
            f"slant must be strictly between 0 and 90 degrees, got {slant}; "
            f"{OPTIMAL_RING_SLANT:.1f} gives the least noise"
        )
    tilt_offset = float(tilt_offset)
    if not math.isfinite(tilt_offset):
        raise ValueError(f"tilt_offset must be a finite angle in degrees, got {tilt_offset}")
    tilts = tilt_offset + 360.0 * np.arange(count) / count
    return direction_from_tilt_slant(tilts, np.full(count, slant))


def spread_subset(lights: np.ndarray, count: int) -> np.ndarray:
    """Indices of ``count`` lights of a layout spread as evenly as they allow.

    Farthest-point sampling on the sphere of directions: start from the light
    closest to the camera axis (the first on a tie), then repeatedly add the
    light farthest in angle from those chosen.  For testing a capture with
    fewer lights than were photographed, or planning which to keep.

    Parameters
    ----------
    lights : ndarray, shape (K, 3)
        Unit vectors toward the lights.
    count : int
        How many to pick, 1 to K.

    Returns
    -------
    indices : ndarray of int, shape (count,)
        In the order they were picked.
    """
    L = np.asarray(lights, dtype=np.float64)
    if L.ndim != 2 or L.shape[1] != 3:
        raise ValueError(f"lights must have shape (K, 3), got {L.shape}")
    if not 1 <= count <= len(L):
        raise ValueError(f"cannot pick {count} of {len(L)} lights; give 1 to {len(L)}")
    chosen = [int(np.argmax(L[:, 2]))]
    nearest = np.full(len(L), np.inf)
    for _ in range(count - 1):
        nearest = np.minimum(nearest, np.arccos(np.clip(L @ L[chosen[-1]], -1.0, 1.0)))
        nearest[chosen] = -1.0
        chosen.append(int(np.argmax(nearest)))
    return np.array(chosen)


def _tilt_gaps(tilts: np.ndarray, slants: np.ndarray) -> tuple[float, int, int]:
    """Largest circular gap between neighbouring tilts, and the lights bounding it."""
    usable = np.flatnonzero(slants >= OVERHEAD_SLANT_DEG)
    if usable.size < 2:
        first = int(usable[0]) if usable.size else -1
        return 360.0, first, first
    order = usable[np.argsort(tilts[usable], kind="stable")]
    sorted_tilts = tilts[order]
    gaps = np.diff(np.append(sorted_tilts, sorted_tilts[0] + 360.0))
    k = int(np.argmax(gaps))
    return float(gaps[k]), int(order[k]), int(order[(k + 1) % order.size])


def _tilt_imbalance(tilts: np.ndarray, slants: np.ndarray) -> float:
    tau = np.radians(tilts)
    sigma = np.radians(slants)
    w1 = np.sin(sigma) * np.cos(sigma)
    w2 = np.sin(sigma) ** 2
    parts = []
    if w1.sum() > 1e-9:
        parts.append(abs(np.sum(w1 * np.exp(1j * tau))) / w1.sum())
    if w2.sum() > 1e-9:
        parts.append(abs(np.sum(w2 * np.exp(2j * tau))) / w2.sum())
    return float(max(parts)) if parts else 0.0


def _list(labels: list[str], limit: int = 4) -> str:
    if len(labels) <= limit:
        return ", ".join(labels)
    return ", ".join(labels[:limit]) + f" and {len(labels) - limit} more"


def assess_layout(lights: np.ndarray, *, names: list[str] | None = None) -> LayoutAssessment:
    """Error figures and warnings for a light layout.

    Parameters
    ----------
    lights : array_like, shape (K, 3)
        Vectors toward the lights (any length; they are normalised).
    names : list of str, optional
        A label per light, used in the warnings (e.g. image names).

    Returns
    -------
    assessment : LayoutAssessment
        Mildly bad layouts are reported in ``assessment.warnings``, never
        refused: a near-degenerate matrix (condition number above 30, or two
        lights within 5° of each other), lights all to one side (a tilt gap
        over 180°), all lights within 15° of the camera axis, grazing lights
        beyond 75°, only 3 lights (no redundancy), and uneven tilt spacing.

    Raises
    ------
    ValueError
        The layouts :func:`~selvedge.capture.lights.validate_lights` refuses
        (fewer than 3 lights, NaN or zero vectors, lights at or below the
        surface, repeated or coplanar directions), or ``names`` of the wrong
        length.
    """
    raw = np.asarray(lights, dtype=np.float64)
    if names is not None:
        names = [str(name) for name in names]
        if raw.ndim == 2 and len(names) != raw.shape[0]:
            raise ValueError(f"got {len(names)} names for {raw.shape[0]} lights; give one name per light")
    unit = validate_lights(raw, names=names)
    count = unit.shape[0]
    labels = names if names is not None else [f"light {k + 1}" for k in range(count)]
    tilts, slants = tilt_slant_from_direction(unit)
    overhead = slants < OVERHEAD_SLANT_DEG
    tilts = np.where(overhead, 0.0, tilts)

    cond = condition_number(unit)
    amplification = noise_amplification(unit)
    ideal = 3.0 / math.sqrt(count)
    axis = np.sqrt(np.diag(np.linalg.inv(unit.T @ unit)))
    cosines = np.clip(unit @ unit.T, -1.0, 1.0)
    np.fill_diagonal(cosines, -1.0)
    a, b = np.unravel_index(np.argmax(cosines), cosines.shape)
    separation = math.degrees(math.acos(cosines[a, b]))
    gap, gap_from, gap_to = _tilt_gaps(tilts, slants)
    imbalance = _tilt_imbalance(tilts, slants)

    warnings: list[str] = []
    if cond > WARN_CONDITION:
        warnings.append(
            f"the layout is near-degenerate (condition number {cond:.1f}, over {WARN_CONDITION:g}): "
            "noise is strongly amplified along one direction; spread the lights in tilt and slant"
        )
    if separation < WARN_SEPARATION_DEG:
        warnings.append(
            f"{labels[a]} and {labels[b]} are only {separation:.1f}° apart: the second adds little "
            "information; move one of them to an empty part of the hemisphere"
        )
    one_sided = gap > WARN_TILT_GAP_DEG + 1e-6
    if one_sided:
        if gap_from >= 0 and gap_from != gap_to:
            where = f" (nothing between {labels[gap_from]} and {labels[gap_to]})"
        else:
            where = ""
        warnings.append(
            f"all lights lie within a {360.0 - gap:.0f}° sector of tilt{where}: normals facing away "
            "from them are badly determined and shadows bias them; add lights on the empty side"
        )
    if float(slants.max()) < WARN_LOW_SLANT_DEG:
        warnings.append(
            f"every light is within {WARN_LOW_SLANT_DEG:g}° of the camera axis (largest slant "
            f"{float(slants.max()):.1f}°): the x/y tilt of the normal is poorly determined "
            f"(x/y noise {axis[0]:.2f}/{axis[1]:.2f}); lower the lights to 30-60° slant"
        )
    grazing = [labels[k] for k in np.flatnonzero(slants > WARN_HIGH_SLANT_DEG)]
    if grazing:
        if len(grazing) == count:
            warnings.append(
                f"every light is grazing (slant over {WARN_HIGH_SLANT_DEG:g}°): the z of the normal is "
                f"poorly determined (z noise {axis[2]:.2f}) and the fabric's texture casts shadows; "
                "raise the lights to 30-60° slant"
            )
        else:
            warnings.append(
                f"{_list(grazing)} {'is' if len(grazing) == 1 else 'are'} grazing (slant over "
                f"{WARN_HIGH_SLANT_DEG:g}°): expect cast shadows on textured fabric; raise "
                f"{'it' if len(grazing) == 1 else 'them'} below {WARN_HIGH_SLANT_DEG:g}° slant"
            )
    if count == 3:
        warnings.append(
            "only 3 lights: no redundancy, so the robust solver cannot discount a shadowed or specular "
            "observation; use 4 or more (6-12 is typical)"
        )
    if imbalance > WARN_TILT_IMBALANCE and not one_sided:
        warnings.append(
            f"the lights are unevenly spaced in tilt (imbalance {imbalance:.2f}, 0 for an even ring; "
            f"largest gap {gap:.0f}°): x, y and z errors become unequal and correlated; space each "
            "ring's lights 360/N apart"
        )

    return LayoutAssessment(
        count=count,
        names=tuple(labels),
        tilts=tuple(float(t) for t in tilts),
        slants=tuple(float(s) for s in slants),
        condition_number=cond,
        noise_amplification=amplification,
        ideal_amplification=ideal,
        efficiency=ideal / amplification,
        min_separation=separation,
        axis_noise=(float(axis[0]), float(axis[1]), float(axis[2])),
        largest_tilt_gap=gap,
        tilt_imbalance=imbalance,
        warnings=tuple(warnings),
    )


def compare_three_light_spacings(*, slant: float) -> dict[str, LayoutAssessment]:
    """Three lights 120° apart in tilt against three 90° apart, at one slant.

    The even 120° layout always wins: its noise amplification is
    ``sqrt(4/(3 sin²σ) + 1/(3 cos²σ))`` against ``sqrt(2/sin²σ + 1/(2 cos²σ))``
    for tilts (0, 90, 180), and its condition number is lower.

    Parameters
    ----------
    slant : float
        Slant of all three lights in degrees, in (0, 90).

    Returns
    -------
    dict
        ``{"120": assessment of tilts (0, 120, 240), "90": assessment of
        tilts (0, 90, 180)}``, both :class:`LayoutAssessment`.
    """
    even = plan_lights(3, slant=slant)
    square = direction_from_tilt_slant(np.array([0.0, 90.0, 180.0]), np.full(3, float(slant)))
    return {"120": assess_layout(even), "90": assess_layout(square)}
