"""Colour and surface descriptors of a sample, for search and facets.

Pure functions: arrays in, arrays out, no files.

Colour
    CIE 1976 L*a*b* (D65) conversions, the CIEDE2000 colour difference,
    a sample's dominant colours (k-means in Lab) and a small colour-family
    vocabulary for facets; distances between palettes for "similar colour".

Surface
    :func:`surface_descriptor`, a fixed-length vector describing the relief
    only — its scale content, orientation structure, slopes and amplitude —
    computed from the recovered geometry (height and normals), so it ignores
    the colour and the lighting of the capture, and in physical units, so
    captures at different pixel sizes compare.  :func:`surface_similarity`
    is the cosine between descriptors.

Frame: x to the image's right, y to its top (rows grow downward), as
everywhere in Selvedge; orientations are angles from +x toward +y.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import cv2
import numpy as np
from scipy import fft as sfft

from selvedge.maps.encoding import linear_to_srgb, srgb_to_linear, within_mask

__all__ = [
    "COLOUR_FAMILIES",
    "SURFACE_DESCRIPTOR_LAYOUT",
    "SURFACE_DESCRIPTOR_SIZE",
    "SURFACE_DESCRIPTOR_VERSION",
    "colour_distance",
    "colour_family",
    "colour_similarity",
    "delta_e",
    "dominant_colours",
    "hex_to_lab",
    "lab_to_hex",
    "lab_to_linear",
    "lab_to_srgb",
    "linear_to_lab",
    "srgb_to_lab",
    "surface_descriptor",
    "surface_similarity",
]

# =========================================================================== colour

#: Linear sRGB (D65) to CIE XYZ, IEC 61966-2-1.
_RGB_TO_XYZ = np.array(
    [
        [0.4124564, 0.3575761, 0.1804375],
        [0.2126729, 0.7151522, 0.0721750],
        [0.0193339, 0.1191920, 0.9503041],
    ]
)
_XYZ_TO_RGB = np.linalg.inv(_RGB_TO_XYZ)
#: D65 reference white, as the matrix maps RGB white (so white is exactly L* = 100, a* = b* = 0).
_WHITE = _RGB_TO_XYZ.sum(axis=1)
_DELTA = 6.0 / 29.0


def _as_rgb(rgb, name: str) -> np.ndarray:
    array = np.asarray(rgb)
    if array.shape[-1:] != (3,):
        raise ValueError(f"{name} must have shape (..., 3) with R, G, B last, got {array.shape}")
    if array.dtype.kind == "u":  # image codes: uint8, uint16
        return array.astype(np.float64) / np.iinfo(array.dtype).max
    if array.dtype == bool:
        raise ValueError(f"{name} must be numeric, got booleans")
    return array.astype(np.float64)


def linear_to_lab(rgb_linear) -> np.ndarray:
    """Linear sRGB (D65) to CIE 1976 L*a*b*.

    Parameters
    ----------
    rgb_linear : array_like, shape (..., 3)
        Linear RGB (reflectance), nominally in [0, 1]; negative values are
        clipped to 0.  Unsigned integer arrays (uint8, uint16 codes) are
        scaled by their type's maximum; other numbers are taken as values.

    Returns
    -------
    lab : ndarray, shape (..., 3), float64
        L* in [0, 100] for [0, 1] input, a*, b*.

    References
    ----------
    .. [1] CIE 015:2018, *Colorimetry*, 4th ed., §8.2.1 (CIELAB).
    .. [2] IEC 61966-2-1:1999, sRGB primaries and D65 white.
    """
    rgb = np.maximum(_as_rgb(rgb_linear, "rgb_linear"), 0.0)
    xyz = (rgb @ _RGB_TO_XYZ.T) / _WHITE
    f = np.where(xyz > _DELTA**3, np.cbrt(xyz), xyz / (3 * _DELTA**2) + 4.0 / 29.0)
    return np.stack(
        [116.0 * f[..., 1] - 16.0, 500.0 * (f[..., 0] - f[..., 1]), 200.0 * (f[..., 1] - f[..., 2])], axis=-1
    )


def srgb_to_lab(rgb) -> np.ndarray:
    """sRGB-encoded colour (values in [0, 1], or uint8/uint16 codes) to CIE L*a*b* (D65), shape (..., 3).

    sRGB red (1, 0, 0) is (53.24, 80.09, 67.20); white is (100, 0, 0).
    See :func:`linear_to_lab`.
    """
    rgb = np.clip(_as_rgb(rgb, "rgb"), 0.0, 1.0)
    return linear_to_lab(srgb_to_linear(rgb).astype(np.float64))


def lab_to_linear(lab) -> np.ndarray:
    """CIE L*a*b* (D65) to linear sRGB, shape (..., 3), float64, not clipped (out-of-gamut values stay)."""
    lab = np.asarray(lab, dtype=np.float64)
    if lab.shape[-1:] != (3,):
        raise ValueError(f"lab must have shape (..., 3) with L*, a*, b* last, got {lab.shape}")
    fy = (lab[..., 0] + 16.0) / 116.0
    f = np.stack([fy + lab[..., 1] / 500.0, fy, fy - lab[..., 2] / 200.0], axis=-1)
    xyz = np.where(f > _DELTA, f**3, 3 * _DELTA**2 * (f - 4.0 / 29.0)) * _WHITE
    return xyz @ _XYZ_TO_RGB.T


def lab_to_srgb(lab) -> np.ndarray:
    """CIE L*a*b* (D65) to sRGB-encoded values in [0, 1], shape (..., 3), float64.

    Colours outside the sRGB gamut are clipped per channel.
    """
    return linear_to_srgb(np.clip(lab_to_linear(lab), 0.0, 1.0)).astype(np.float64)


def hex_to_lab(code: str) -> np.ndarray:
    """``"#rrggbb"`` (or ``"rrggbb"``, ``"#rgb"``) sRGB to L*a*b*, shape (3,)."""
    text = str(code).strip().lstrip("#")
    if len(text) == 3:
        text = "".join(ch * 2 for ch in text)
    if len(text) != 6 or any(ch not in "0123456789abcdefABCDEF" for ch in text):
        raise ValueError(f"colour {code!r} is not a hex code like '#1f2a48'")
    return srgb_to_lab(np.array([int(text[k : k + 2], 16) for k in (0, 2, 4)], np.uint8))


def lab_to_hex(lab) -> str:
    """L*a*b* (3,) to the nearest ``"#rrggbb"`` sRGB code (out-of-gamut colours clipped)."""
    rgb = lab_to_srgb(np.asarray(lab, dtype=np.float64).reshape(3))
    return "#" + "".join(f"{int(round(v * 255)):02x}" for v in rgb)


def delta_e(lab1, lab2, *, kL: float = 1.0, kC: float = 1.0, kH: float = 1.0) -> np.ndarray | float:
    """CIEDE2000 colour difference, vectorised with broadcasting.

    Parameters
    ----------
    lab1, lab2 : array_like, shape (..., 3)
        CIE L*a*b* colours; broadcast against each other.
    kL, kC, kH : float
        Parametric weights (1 for the reference conditions).

    Returns
    -------
    ndarray, shape (...)
        ΔE00 (about 1: a just noticeable difference); a float for two
        single colours.

    References
    ----------
    .. [1] G. Sharma, W. Wu and E. N. Dalal, "The CIEDE2000 color-difference
       formula: implementation notes, supplementary test data, and
       mathematical observations", Color Res. Appl. 30(1):21-30, 2005.
    """
    a = np.asarray(lab1, dtype=np.float64)
    b = np.asarray(lab2, dtype=np.float64)
    if a.shape[-1:] != (3,) or b.shape[-1:] != (3,):
        raise ValueError(f"lab1 and lab2 must have shape (..., 3), got {a.shape} and {b.shape}")
    L1, a1, b1 = a[..., 0], a[..., 1], a[..., 2]
    L2, a2, b2 = b[..., 0], b[..., 1], b[..., 2]
    C_bar = 0.5 * (np.hypot(a1, b1) + np.hypot(a2, b2))
    C7 = C_bar**7
    G = 0.5 * (1.0 - np.sqrt(C7 / (C7 + 25.0**7)))
    a1p, a2p = (1.0 + G) * a1, (1.0 + G) * a2
    C1p, C2p = np.hypot(a1p, b1), np.hypot(a2p, b2)
    h1p = np.degrees(np.arctan2(b1, a1p)) % 360.0
    h2p = np.degrees(np.arctan2(b2, a2p)) % 360.0
    achromatic = (C1p * C2p) == 0.0

    dLp = L2 - L1
    dCp = C2p - C1p
    dh = h2p - h1p
    dh = np.where(dh > 180.0, dh - 360.0, np.where(dh < -180.0, dh + 360.0, dh))
    dh = np.where(achromatic, 0.0, dh)
    dHp = 2.0 * np.sqrt(C1p * C2p) * np.sin(np.radians(dh) / 2.0)

    Lp_bar = 0.5 * (L1 + L2)
    Cp_bar = 0.5 * (C1p + C2p)
    hsum = h1p + h2p
    hp_bar = np.where(
        np.abs(h1p - h2p) <= 180.0, 0.5 * hsum, np.where(hsum < 360.0, 0.5 * (hsum + 360.0), 0.5 * (hsum - 360.0))
    )
    hp_bar = np.where(achromatic, hsum, hp_bar)
    T = (
        1.0
        - 0.17 * np.cos(np.radians(hp_bar - 30.0))
        + 0.24 * np.cos(np.radians(2.0 * hp_bar))
        + 0.32 * np.cos(np.radians(3.0 * hp_bar + 6.0))
        - 0.20 * np.cos(np.radians(4.0 * hp_bar - 63.0))
    )
    d_theta = 30.0 * np.exp(-(((hp_bar - 275.0) / 25.0) ** 2))
    Cp7 = Cp_bar**7
    R_C = 2.0 * np.sqrt(Cp7 / (Cp7 + 25.0**7))
    L50 = (Lp_bar - 50.0) ** 2
    S_L = 1.0 + 0.015 * L50 / np.sqrt(20.0 + L50)
    S_C = 1.0 + 0.045 * Cp_bar
    S_H = 1.0 + 0.015 * Cp_bar * T
    R_T = -np.sin(np.radians(2.0 * d_theta)) * R_C
    tL, tC, tH = dLp / (kL * S_L), dCp / (kC * S_C), dHp / (kH * S_H)
    result = np.sqrt(np.maximum(tL * tL + tC * tC + tH * tH + R_T * tC * tH, 0.0))
    return result if result.ndim else float(result)


#: The colour-family vocabulary, a facet; see :func:`colour_family` for the rules.
COLOUR_FAMILIES = (
    "black", "grey", "white", "beige", "brown", "red", "orange", "yellow",
    "green", "teal", "blue", "navy", "purple", "pink",
)

#: Hue ranges (degrees of CIELAB h_ab, start inclusive) of the chromatic families, in order.
_HUES = (
    (50.0, "orange"),
    (80.0, "yellow"),
    (110.0, "green"),
    (175.0, "teal"),
    (230.0, "blue"),
    (310.0, "purple"),
    (350.0, "red"),
)


def colour_family(lab):
    """The colour family of a CIE L*a*b* colour: a small fixed vocabulary for facets.

    Parameters
    ----------
    lab : array_like, shape (3,) or (..., 3)

    Returns
    -------
    str, or ndarray of str with shape (...)
        One of :data:`COLOUR_FAMILIES`.

    Notes
    -----
    With lightness L*, chroma C* = √(a*² + b*²) and hue angle h = atan2(b*, a*)
    in degrees, the first rule that matches wins:

    1. **black** — L* < 12, or L* < 25 and C* < 10;
    2. **white** — L* ≥ 90 and C* < 8;
    3. **beige** — light, low-chroma, warm: L* ≥ 60, 5 ≤ C* < 35, 50° ≤ h < 115°
       (ecru, oatmeal, tan, khaki, champagne, cream);
    4. **grey** — C* < 12 (white above L* 90, black below L* 25);
    5. **brown** — dark warm: L* < 60 and 45° ≤ h < 95° (walnut, chocolate, rust);
       dark yellow-green (95° ≤ h < 115°, L* < 60: olive) is **green**;
    6. **pink** — light reds and magentas: L* ≥ 60 and h ≥ 330° or h < 40°;
    7. by hue: **red** 350°–50°, **orange** 50°–80°, **yellow** 80°–110°,
       **green** 110°–175°, **teal** 175°–230°, **blue** 230°–310°
       (**navy** when L* < 30), **purple** 310°–350°.

    sRGB red sits at h = 40°, yellow 103°, green 136°, cyan 196°, blue 306°
    and magenta 328° (CIELAB hue angles are not the HSV ones).
    """
    lab = np.asarray(lab, dtype=np.float64)
    if lab.shape[-1:] != (3,):
        raise ValueError(f"lab must have shape (3,) or (..., 3), got {lab.shape}")
    L, a, b = lab[..., 0], lab[..., 1], lab[..., 2]
    C = np.hypot(a, b)
    h = np.degrees(np.arctan2(b, a)) % 360.0
    hue_edges = np.array([edge for edge, _ in _HUES])
    hue_names = np.array([_HUES[-1][1]] + [name for _, name in _HUES])
    by_hue = hue_names[np.searchsorted(hue_edges, h, side="right")]
    by_hue = np.where((by_hue == "blue") & (L < 30.0), "navy", by_hue)
    conditions = [
        (L < 12.0) | ((L < 25.0) & (C < 10.0)),
        (L >= 90.0) & (C < 8.0),
        (L >= 60.0) & (C >= 5.0) & (C < 35.0) & (h >= 50.0) & (h < 115.0),
        C < 12.0,
        (L < 60.0) & (h >= 45.0) & (h < 95.0),
        (L < 60.0) & (h >= 95.0) & (h < 115.0),
        (L >= 60.0) & ((h >= 330.0) | (h < 40.0)),
    ]
    grey = np.where(L >= 90.0, "white", np.where(L < 25.0, "black", "grey"))
    choices: list[str | np.ndarray] = ["black", "white", "beige", grey, "brown", "green", "pink"]
    family = np.select(conditions, [np.broadcast_to(c, L.shape) for c in choices], default=by_hue)
    return str(family) if family.ndim == 0 else family.astype(str)


#: Most pixels :func:`dominant_colours` clusters (a deterministic random subsample).
MAX_CLUSTER_PIXELS = 50_000
#: Clusters closer than this (CIEDE2000) are merged into one colour.
MERGE_DELTA_E = 3.0


def dominant_colours(
    albedo_linear: np.ndarray,
    *,
    mask: np.ndarray | None = None,
    count: int = 5,
    seed: int = 0,
) -> list[tuple[np.ndarray, float]]:
    """A sample's dominant colours: k-means in CIE L*a*b* of its linear albedo.

    Parameters
    ----------
    albedo_linear : ndarray, shape (H, W, 3)
        Linear RGB albedo (reflectance; the capture's ``albedo.png``
        decoded and divided by its ``scale``).  Non-finite pixels are
        ignored; negative values are clipped to 0.
    mask : ndarray of bool, shape (H, W), optional
        The sample's pixels.
    count : int
        Most colours to return.
    seed : int
        Seeds the subsample and the k-means++ initialisation: the same
        input and seed give the same colours.

    Returns
    -------
    list of (lab ndarray (3,), weight float)
        Cluster centres in L*a*b* and the fraction of the pixels in each,
        heaviest first; weights sum to 1.  Clusters closer than
        ``MERGE_DELTA_E`` (3 ΔE00) are merged, so an image of two colours
        gives two entries even with ``count=5``.

    Notes
    -----
    At most :data:`MAX_CLUSTER_PIXELS` pixels (a random subsample drawn
    from ``seed``) are clustered with OpenCV's k-means (k-means++ seeding,
    3 attempts) [1]_ in L*a*b*, where Euclidean distance is roughly
    perceptual; the weights are the subsample's shares, within about
    ±0.5 % of the whole image's.

    References
    ----------
    .. [1] D. Arthur and S. Vassilvitskii, "k-means++: the advantages of
       careful seeding", Proc. SODA, 2007.
    """
    albedo = np.asarray(albedo_linear)
    if albedo.ndim != 3 or albedo.shape[2] != 3:
        raise ValueError(f"albedo_linear must have shape (H, W, 3), got {albedo.shape}; pass an RGB albedo")
    if count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    flat = albedo.reshape(-1, 3)
    valid = within_mask(np.isfinite(albedo).all(axis=2), mask, what="the albedo").ravel()
    index = np.flatnonzero(valid)
    if index.size == 0:
        raise ValueError("the albedo has no finite pixels inside the mask; nothing to cluster")
    rng = np.random.default_rng(seed)
    if index.size > MAX_CLUSTER_PIXELS:
        index = np.sort(rng.choice(index, size=MAX_CLUSTER_PIXELS, replace=False))
    lab = linear_to_lab(flat[index].astype(np.float64)).astype(np.float32)
    k = int(min(count, len(lab)))
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 0.01)
    cv2.setRNGSeed(int(rng.integers(2**31 - 1)))
    # OpenCV's stubs do not allow bestLabels=None, which the binding accepts (and this call needs).
    _, labels, found = cv2.kmeans(  # type: ignore[call-overload]
        np.ascontiguousarray(lab), k, None, criteria, 3, cv2.KMEANS_PP_CENTERS
    )
    counts = np.bincount(labels.ravel(), minlength=k).astype(np.float64)
    keep = counts > 0
    centres, weights = list(found.astype(np.float64)[keep]), list(counts[keep])
    # Merge near-identical clusters (k above the number of distinct colours).
    while len(centres) > 1:
        stack = np.array(centres)
        distance = np.asarray(delta_e(stack[:, None, :], stack[None, :, :]))
        np.fill_diagonal(distance, np.inf)
        i, j = np.unravel_index(int(np.argmin(distance)), distance.shape)
        if distance[i, j] >= MERGE_DELTA_E:
            break
        total = weights[i] + weights[j]
        centres[i] = (centres[i] * weights[i] + centres[j] * weights[j]) / total
        weights[i] = total
        del centres[j], weights[j]
    total = float(sum(weights))
    order = np.argsort(-np.array(weights), kind="stable")
    return [(np.asarray(centres[i]), float(weights[i] / total)) for i in order]


def _palette(colours) -> tuple[np.ndarray, np.ndarray]:
    """Labs (K, 3) and weights (K,) summing to 1, from any palette form.

    Accepts a single L*a*b* (3,), an array (K, 3) (equal weights), a list of
    ``(lab, weight)`` pairs (as :func:`dominant_colours` returns) or of
    mappings with ``"lab"`` and ``"weight"`` keys (as stored in the
    catalogue).
    """
    if isinstance(colours, np.ndarray) or (
        isinstance(colours, Sequence) and len(colours) and np.isscalar(colours[0])
    ):
        labs = np.asarray(colours, dtype=np.float64).reshape(-1, 3)
        return labs, np.full(len(labs), 1.0 / len(labs))
    lab_items, weight_items = [], []
    for item in colours:
        if isinstance(item, Mapping):
            lab_items.append(item["lab"])
            weight_items.append(item.get("weight", 1.0))
        else:
            lab, weight = item
            lab_items.append(lab)
            weight_items.append(weight)
    if not lab_items:
        raise ValueError("a palette needs at least one colour")
    labs_a = np.asarray(lab_items, dtype=np.float64).reshape(-1, 3)
    w = np.asarray(weight_items, dtype=np.float64)
    if np.any(w < 0) or not w.sum() > 0:
        raise ValueError(f"palette weights must be non-negative and not all zero, got {w.tolist()}")
    return labs_a, w / w.sum()


def colour_distance(a, b) -> float:
    """How far apart two samples' colours are: symmetric weighted nearest-colour CIEDE2000.

    Parameters
    ----------
    a, b : palette
        Dominant colours — a list of ``(lab, weight)`` (from
        :func:`dominant_colours`), of ``{"lab": ..., "weight": ...}``
        mappings, an array (K, 3) of equally weighted colours, or one
        L*a*b* colour (3,) (a colour query).

    Returns
    -------
    float
        ``½ (d(a→b) + d(b→a))`` where ``d(a→b) = Σᵢ wᵢ minⱼ ΔE00(aᵢ, bⱼ)``:
        each colour of one sample is matched to the nearest colour of the
        other, weighted by how much of the sample it covers.  0 for the
        same palette; a navy query against a navy-and-white stripe is about
        half the navy–white difference, against plain navy 0.
    """
    la, wa = _palette(a)
    lb, wb = _palette(b)
    d = np.asarray(delta_e(la[:, None, :], lb[None, :, :]))  # (Ka, Kb)
    return float(0.5 * (np.dot(wa, d.min(axis=1)) + np.dot(wb, d.min(axis=0))))


def colour_similarity(a, b, *, scale: float = 10.0) -> float:
    """Colour similarity in (0, 1]: ``exp(-colour_distance(a, b) / scale)`` (scale in ΔE00)."""
    return float(math.exp(-colour_distance(a, b) / float(scale)))


# =========================================================================== surface

#: Bump when the layout or the computation of :func:`surface_descriptor` changes
#: (descriptors of different versions must not be compared).
SURFACE_DESCRIPTOR_VERSION = 1

#: Physical band of the scale and orientation groups: wavelengths 12.8 mm down to 0.2 mm.
BAND_MM = (12.8, 0.2)
#: Log-spaced bins over the band: half an octave each.
SPECTRUM_BINS = 12
#: Orientation bins over 180° (15° each).
ORIENTATION_BINS = 12
#: Quantiles of the normals' tilt from vertical.
TILT_QUANTILES = (0.1, 0.25, 0.5, 0.75, 0.9)
#: Tilt mapped onto a quarter circle: 0° → 0, TILT_RANGE_DEG and beyond → 90°.
TILT_RANGE_DEG = 45.0
#: RMS relief (mm) mapped onto a quarter circle, logarithmically: 3 µm → 0, 0.3 mm → 90°.
AMPLITUDE_RANGE_MM = (0.003, 0.3)
#: Scale of the smoothing of the normals before the slope statistics (Gaussian σ, mm).
SLOPE_SMOOTHING_MM = 0.05
#: Width of the taper inside a mask's edge, mm.
MASK_TAPER_MM = 0.5
#: Share of each group in the cosine similarity (they sum to 1).  Chosen so the groups
#: contribute comparably: between captures of the six synthetic kinds (160², 0.05 mm/px)
#: the groups' mean dissimilarities (1 - cosine) are 0.23 (spectrum), 0.11 (orientation),
#: 0.033 (slope) and 0.035 (amplitude), so these shares make each group's part of the
#: mean distance 0.011-0.023, within a factor 2 of the others.
GROUP_SHARES = {"spectrum": 0.1, "orientation": 0.2, "slope": 0.35, "amplitude": 0.35}


def _layout() -> dict[str, slice]:
    sizes = {
        "spectrum": SPECTRUM_BINS,
        "orientation": ORIENTATION_BINS,
        "slope": 2 * len(TILT_QUANTILES),
        "amplitude": 2,
    }
    layout, start = {}, 0
    for name, size in sizes.items():
        layout[name] = slice(start, start + size)
        start += size
    return layout


#: Where each group sits in the descriptor.
SURFACE_DESCRIPTOR_LAYOUT: dict[str, slice] = _layout()
#: Length D of the descriptor.
SURFACE_DESCRIPTOR_SIZE = max(s.stop for s in SURFACE_DESCRIPTOR_LAYOUT.values())


def _hann(n: int) -> np.ndarray:
    return (0.5 - 0.5 * np.cos(2.0 * np.pi * (np.arange(n) + 0.5) / n)).astype(np.float32)


def _window(valid: np.ndarray, taper_px: float) -> np.ndarray:
    """Hann window over the valid pixels' bounding box, times a cosine taper inside the mask's edge."""
    H, W = valid.shape
    rows = np.flatnonzero(valid.any(axis=1))
    cols = np.flatnonzero(valid.any(axis=0))
    window = np.zeros((H, W), np.float32)
    r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    window[r0:r1, c0:c1] = np.outer(_hann(r1 - r0), _hann(c1 - c0))
    if not valid[r0:r1, c0:c1].all():
        distance = cv2.distanceTransform(valid.astype(np.uint8), cv2.DIST_L2, 5)
        ramp = np.clip(distance / max(taper_px, 1.0), 0.0, 1.0)
        window *= (0.5 - 0.5 * np.cos(np.pi * ramp)).astype(np.float32)
    return window


def _detrend(height: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Height less its weighted least-squares plane (float32, 0 where the weight is 0)."""
    H, W = height.shape
    step = max(1, int(math.sqrt(H * W / 50_000)))
    y, x = np.mgrid[0:H:step, 0:W:step].astype(np.float64)
    sw = np.sqrt(weight[::step, ::step].ravel().astype(np.float64))
    basis = np.stack([np.ones(x.size), x.ravel() / W, y.ravel() / H], axis=1)
    coef, *_ = np.linalg.lstsq(basis * sw[:, None], height[::step, ::step].ravel() * sw, rcond=None)
    trend = (coef[0] + coef[1] * np.arange(W) / W)[None, :] + (coef[2] * np.arange(H) / H)[:, None]
    out = (height - trend).astype(np.float32)
    out[weight <= 0] = 0.0
    return out


def _angles(phi: np.ndarray) -> np.ndarray:
    """Values mapped to angles in [0, π/2] as interleaved (cos, sin) pairs: a unit vector per value."""
    return np.stack([np.cos(phi), np.sin(phi)], axis=-1).ravel()


def _unit_sqrt(shares: np.ndarray) -> np.ndarray:
    """Square roots of non-negative shares, normalised to a unit vector (uniform if all zero)."""
    total = float(shares.sum())
    if not total > 0:
        return np.full(shares.shape, 1.0 / math.sqrt(shares.size))
    return np.sqrt(shares / total)


def _unit(values: np.ndarray) -> np.ndarray:
    """Non-negative values scaled to unit L2 norm (uniform if all zero)."""
    norm = float(np.linalg.norm(values))
    if not norm > 0:
        return np.full(values.shape, 1.0 / math.sqrt(values.size))
    return values / norm


def surface_descriptor(
    height: np.ndarray,
    normals: np.ndarray,
    *,
    pixel_size_mm: float,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """A fixed-length description of a sample's relief, for "similar surface" search.

    Parameters
    ----------
    height : ndarray, shape (H, W)
        Height in pixel units (``height.tif``); NaN outside a mask.
    normals : ndarray, shape (H, W, 3)
        Unit normals, OpenGL frame (``normal.png`` decoded); NaN outside.
    pixel_size_mm : float
        Size of a pixel on the sample: frequencies and amplitudes are
        physical, so captures at different resolutions compare.
    mask : ndarray of bool, shape (H, W), optional
        The sample's pixels (besides the finite ones).

    Returns
    -------
    ndarray, shape (SURFACE_DESCRIPTOR_SIZE,), float32
        Unit L2 norm.  Layout (:data:`SURFACE_DESCRIPTOR_LAYOUT`), version
        :data:`SURFACE_DESCRIPTOR_VERSION`:

        ===========  =====  ==================================================
        group        dims   content
        ===========  =====  ==================================================
        spectrum     12     √ of the share of the height's power in each
                            half-octave band of wavelength, 12.8 mm → 0.2 mm
        orientation  12     √ of the share of the gradient energy whose
                            direction lies in each 15° sector of 0°–180°
                            (from +x toward +y; bin k centred on 15° k)
        slope        10     tilt of the normals from vertical at the 10, 25,
                            50, 75, 90 % quantiles, each as (cos φ, sin φ)
                            with φ = 90° · tilt / 60° (clipped)
        amplitude    2      RMS height in the band, (cos φ, sin φ) with φ
                            running 0–90° as log RMS runs 3 µm – 0.3 mm
        ===========  =====  ==================================================

        Every group is a unit vector scaled by the square root of its share
        (:data:`GROUP_SHARES`: 0.3, 0.3, 0.25, 0.15), so the cosine of two
        descriptors is the share-weighted mean of the groups' own cosines.

    Notes
    -----
    Only geometry enters — the albedo is not an input and the normals and
    height are what photometric stereo recovered — so the colour and the
    capture's lighting do not change the descriptor beyond their effect on
    the recovered relief.

    *Scale.*  The height, less its weighted plane, is windowed (Hann over
    the sample's bounding box, times a cosine taper 0.5 mm inside a mask's
    edge) and Fourier transformed; its power is summed in log-spaced rings
    of physical frequency (cycles/mm), the radially averaged power spectrum
    of surface metrology [1]_.  Each band's share of the total makes the
    spectrum independent of the amplitude, which is its own group.  Power
    spectra do not depend on where the crop starts.  Bands beyond a
    capture's Nyquist frequency are empty.

    *Orientation.*  A Fourier component's gradient points along its
    frequency vector, so binning the gradient energy f²·P(f) of the in-band
    components by the (doubled, i.e. modulo 180°) angle of f, with linear
    interpolation between bins, gives the gradient-orientation histogram
    weighted by gradient energy [2]_ of the band-limited relief — a
    twill's diagonal ridges put their energy across the diagonal, a rib's
    vertical wales at 0° — without the pixel-scale noise a per-pixel
    histogram would count differently at each resolution.

    *Slope.*  The normals are smoothed (Gaussian σ = 0.05 mm, renormalised)
    so that both resolutions see the same physical scale, and the
    quantiles of their tilt arccos(n_z) are taken over the mask.

    The half-angle encodings (cos φ, sin φ) make a scalar contribute a cosine
    of cos Δφ: a 10° change of a tilt quantile costs 1 − cos 15° = 0.034 of
    that group's similarity, a factor 2 in RMS relief 1 − cos 13.5° = 0.028.

    References
    ----------
    .. [1] T. R. Thomas, *Rough Surfaces*, 2nd ed., Imperial College Press,
       1999, ch. 5 (power spectral density of surface height).
    .. [2] N. Dalal and B. Triggs, "Histograms of oriented gradients for
       human detection", Proc. CVPR, 2005 (orientation histograms weighted
       by gradient magnitude).
    """
    h = np.asarray(height)
    n = np.asarray(normals)
    if h.ndim != 2:
        raise ValueError(f"height must have shape (H, W), got {h.shape}; pass a single-channel height map")
    if n.shape != h.shape + (3,):
        raise ValueError(f"normals must have shape {h.shape + (3,)} (the height's (H, W) and 3), got {n.shape}")
    if pixel_size_mm is None or not (float(pixel_size_mm) > 0 and math.isfinite(float(pixel_size_mm))):
        raise ValueError(
            f"pixel_size_mm must be a positive number of mm, got {pixel_size_mm!r}; the descriptor is physical, "
            "so give the capture's pixel size (capture.json's pixel_size_mm)"
        )
    pixel = float(pixel_size_mm)
    H, W = h.shape
    if min(H, W) < 8:
        raise ValueError(f"height of shape {h.shape} is too small; pass at least 8 x 8 pixels")
    valid = within_mask(np.isfinite(h) & np.isfinite(n).all(axis=2), mask)
    if valid.sum() < 64:
        raise ValueError("fewer than 64 valid (finite, masked) pixels; nothing to describe")

    # ---- spectrum and orientation, from one windowed FFT of the height
    window = _window(valid, MASK_TAPER_MM / pixel)
    values = _detrend(np.where(valid, h, 0.0).astype(np.float64), window)
    values *= window
    spectrum = sfft.rfft2(values, workers=-1)
    fy = sfft.fftfreq(H, d=pixel).astype(np.float32)[:, None]  # cycles/mm along rows (down)
    fx = sfft.rfftfreq(W, d=pixel).astype(np.float32)[None, :]  # cycles/mm along columns (right)
    freq = np.hypot(fx, fy)
    low, high = 1.0 / BAND_MM[0], 1.0 / BAND_MM[1]
    inside = (freq >= low) & (freq < high)
    rows_in, cols_in = np.nonzero(inside)
    coefficients = spectrum[rows_in, cols_in]
    power = coefficients.real.astype(np.float64) ** 2 + coefficients.imag.astype(np.float64) ** 2
    # rfft2 keeps half the plane: every column but the first (and Nyquist) stands for two.
    doubled = (cols_in > 0) & ~((W % 2 == 0) & (cols_in == W // 2))
    power *= np.where(doubled, 2.0, 1.0)
    f_in = freq[rows_in, cols_in].astype(np.float64)
    edges = low * (high / low) ** (np.arange(SPECTRUM_BINS + 1) / SPECTRUM_BINS)
    band = np.clip(np.searchsorted(edges, f_in, side="right") - 1, 0, SPECTRUM_BINS - 1)
    band_power = np.bincount(band, weights=power, minlength=SPECTRUM_BINS)
    spectrum_vec = _unit_sqrt(band_power)

    # Orientation of each component's gradient in the frame (y up: rows grow downward).
    theta = np.arctan2(-fy[rows_in, 0].astype(np.float64), fx[0, cols_in].astype(np.float64)) % np.pi
    energy = f_in * f_in * power
    position = theta * (ORIENTATION_BINS / np.pi)  # bin k centred on k * 15°
    lower = np.floor(position)
    frac = position - lower
    lower = lower.astype(np.int64) % ORIENTATION_BINS
    orientation = np.bincount(lower, weights=energy * (1.0 - frac), minlength=ORIENTATION_BINS)
    orientation += np.bincount((lower + 1) % ORIENTATION_BINS, weights=energy * frac, minlength=ORIENTATION_BINS)
    orientation_vec = _unit(orientation)

    # RMS height in the band (Parseval, corrected for the window's energy), mm.
    variance = band_power.sum() / (H * W * float(np.sum(window.astype(np.float64) ** 2)))
    rms_mm = math.sqrt(max(variance, 0.0)) * pixel
    lo_mm, hi_mm = AMPLITUDE_RANGE_MM
    t = (math.log10(max(rms_mm, 1e-12)) - math.log10(lo_mm)) / (math.log10(hi_mm) - math.log10(lo_mm))
    amplitude_vec = _angles(np.array([0.5 * math.pi * min(max(t, 0.0), 1.0)]))

    # ---- slope: tilt quantiles of the smoothed normals
    everywhere = bool(valid.all())
    smooth: np.ndarray = (n if everywhere else np.where(valid[..., None], n, 0.0)).astype(np.float32)
    sigma = SLOPE_SMOOTHING_MM / pixel
    if sigma >= 0.3:
        # Normalised convolution inside a mask; the renormalisation below undoes the weight anyway.
        smooth = cv2.GaussianBlur(smooth, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)
    step = max(1, int(math.sqrt(H * W / 1_000_000)))
    sample = smooth[::step, ::step][valid[::step, ::step]]
    length = np.linalg.norm(sample, axis=1)
    cos_tilt = np.clip(sample[:, 2] / np.maximum(length, 1e-12), -1.0, 1.0)
    tilt = np.degrees(np.arccos(cos_tilt))
    quantiles = np.quantile(tilt, TILT_QUANTILES)
    slope_vec = _angles(0.5 * np.pi * np.clip(quantiles / TILT_RANGE_DEG, 0.0, 1.0)) / math.sqrt(len(TILT_QUANTILES))

    groups = {"spectrum": spectrum_vec, "orientation": orientation_vec, "slope": slope_vec, "amplitude": amplitude_vec}
    out = np.empty(SURFACE_DESCRIPTOR_SIZE, np.float64)
    for name, where in SURFACE_DESCRIPTOR_LAYOUT.items():
        out[where] = math.sqrt(GROUP_SHARES[name]) * groups[name]
    out /= np.linalg.norm(out)
    return out.astype(np.float32)


def surface_similarity(a, b) -> np.ndarray | float:
    """Cosine similarity of surface descriptors.

    Parameters
    ----------
    a : array_like, shape (D,) or (N, D)
        One descriptor or a stack of them.
    b : array_like, shape (D,)
        The descriptor to compare against.

    Returns
    -------
    float or ndarray, shape (N,)
        1 for identical reliefs; descriptors of this version are
        non-negative, so scores lie in [0, 1].
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if b.ndim != 1:
        raise ValueError(f"b must be one descriptor of shape (D,), got {b.shape}")
    if a.ndim == 2 and a.shape[0] == 0:
        return np.zeros(0)
    if a.shape[-1] != b.shape[0] or a.ndim not in (1, 2):
        raise ValueError(
            f"a must have shape (D,) or (N, D) with D = {b.shape[0]} like b, got {a.shape}; "
            "compare descriptors of the same version"
        )
    nb = np.linalg.norm(b)
    na = np.linalg.norm(a, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        scores = (a @ b) / (na * nb)
    scores = np.nan_to_num(scores, nan=0.0)
    return float(scores) if np.ndim(scores) == 0 else scores
