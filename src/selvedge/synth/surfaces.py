"""Procedural textile surfaces with exact ground truth.

Every generator returns a :class:`Surface`: a height field (pixel units), a
linear albedo, the unit normals of that height and the repeat of the pattern.

Frame (shared by all of Selvedge): x to the image's right, y to its TOP, z
toward the camera.  Pixel (row r, column c) sits at x = c, y = -r, so the
pattern is anchored at the top-left pixel whatever the image size.

Ground-truth normals are **central differences of the stored float32 height**
(the same numbers ``np.gradient`` gives inside the image), with the y sign of
the frame::

    p = dz/dx = (h[r, c+1] - h[r, c-1]) / 2
    q = dz/dy = (h[r-1, c] - h[r+1, c]) / 2        (rows grow downward)
    n = (-p, -q, 1) / sqrt(p² + q² + 1)

At the image border the neighbour outside the image is the continuation of
the (continuous, periodic) pattern, not a one-sided difference, so border
normals are as exact as interior ones.

Periodicity: heights, albedo, noise and texture are functions of the
position modulo the repeat, built only from terms that are periodic in it.
With an integral ``period_px`` the repeat is evaluated once and tiled, so
``np.roll(surface.height, period, axis)`` equals the height bit for bit when
the image is a whole number of repeats.  A non-integral period is tiled
the same way over the fewest repeats that span whole pixels (21.5 px: two
repeats, 43 px), else sampled over the whole image.

Yarns are tubes with a cosine cross-section, continued linearly below their
edge so neighbouring yarns meet without cliffs; their centre lines undulate
over and under the crossing yarns, and a smooth maximum (log-sum-exp) picks
the visible yarn.  The height is therefore continuous everywhere and smooth
except for soft creases where yarns meet.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from selvedge.maps.encoding import srgb_to_linear

#: Every surface kind, in a stable order.
KINDS = ("jersey", "rib", "plain", "twill", "satin", "basket")
#: Knit or woven, per kind.
CONSTRUCTION = {
    "jersey": "knit",
    "rib": "knit",
    "plain": "woven",
    "twill": "woven",
    "satin": "woven",
    "basket": "woven",
}

#: Default repeat (x, y) in pixels: powers of two, so 256² and 2048² images
#: hold whole repeats.
DEFAULT_PERIOD_PX = {
    "jersey": (32.0, 32.0),
    "rib": (32.0, 16.0),
    "plain": (32.0, 32.0),
    "twill": (64.0, 64.0),
    "satin": (64.0, 64.0),
    "basket": (64.0, 64.0),
}

#: Default yarn colours (sRGB hex) and their names: warp then weft for woven kinds.
DEFAULT_COLOURS: dict[str, tuple[tuple[str, str], ...]] = {
    "jersey": (("#4f6d9a", "heather blue"),),
    "rib": (("#9b3b45", "burgundy"),),
    "plain": (("#5d7fae", "chambray blue"), ("#ece8dc", "white")),
    "twill": (("#2f4f86", "indigo"), ("#e2dccb", "ecru")),
    "satin": (("#d8c39a", "champagne"), ("#b9a57f", "gold")),
    "basket": (("#c9b89b", "oatmeal"), ("#8a6a4a", "walnut")),
}


@dataclass(frozen=True, eq=False)
class Surface:
    """A textile surface and its ground truth.

    Attributes
    ----------
    height : ndarray (H, W) float32
        Pixel units, toward the camera.
    albedo : ndarray (H, W, 3) float32
        Linear RGB reflectance in [0, 1].
    period_px : (float, float)
        The repeat in x and y, pixels.
    kind : str
        One of :data:`KINDS`.
    yarn_id : ndarray (H, W) int32 or None
        Which yarn element is on top: woven — warp k of the repeat is k,
        weft k is ``n_warp + k``; knit — 0/1 left/right leg of the knit
        stitch, 2 a purl loop (rib); -1 a gap between yarns.
    normal : ndarray (H, W, 3) float32
        Unit normals, central differences of ``height`` (see the module
        docstring).  Computed from ``height`` if not given (periodic
        differences when the image holds whole repeats, else ``np.gradient``).
    relief : float
        Height amplitude the generator was asked for, pixels.
    seed : int
    yarn_colours : tuple of (r, g, b)
        The yarn colours as sRGB in [0, 1] (warp, weft for woven kinds).
    colour_names : tuple of str
        Names of those colours (hex codes when the caller gave the colours).
    info : mapping
        Kind-specific parameters (weave matrix, float lengths, ...), JSON-able.
    """

    height: np.ndarray
    albedo: np.ndarray
    period_px: tuple[float, float]
    kind: str
    yarn_id: np.ndarray | None = None
    normal: np.ndarray | None = None
    relief: float = 0.0
    seed: int = 0
    yarn_colours: tuple[tuple[float, float, float], ...] = ()
    colour_names: tuple[str, ...] = ()
    info: Mapping = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.height.ndim != 2:
            raise ValueError(f"height must be (H, W), got {self.height.shape}")
        if self.albedo.shape != self.height.shape + (3,):
            raise ValueError(f"albedo must be (H, W, 3) = {self.height.shape + (3,)}, got {self.albedo.shape}")
        if self.normal is None:
            object.__setattr__(self, "normal", normals_from_height(self.height, wrap=self.whole_repeats))
        elif self.normal.shape != self.height.shape + (3,):
            raise ValueError(f"normal must be (H, W, 3), got {self.normal.shape}")

    @property
    def shape(self) -> tuple[int, int]:
        return self.height.shape  # type: ignore[return-value]

    @property
    def construction(self) -> str:
        """``"knit"`` or ``"woven"``."""
        return CONSTRUCTION.get(self.kind, "unknown")

    @property
    def whole_repeats(self) -> bool:
        """The image holds a whole number of repeats in x and in y.

        Then the surface is seamless across opposite edges (with an
        integral period, ``np.roll`` by the period leaves every map
        unchanged).
        """
        h, w = self.height.shape
        px, py = (float(v) for v in self.period_px)
        return _is_whole(w / px) and _is_whole(h / py)

    def tile_px(self) -> tuple[int, int] | None:
        """(rows, cols) of the smallest whole-pixel tile holding whole repeats, if the image holds it."""
        h, w = self.height.shape
        tx = _tile_length(float(self.period_px[0]), w)
        ty = _tile_length(float(self.period_px[1]), h)
        return (ty, tx) if tx and ty and tx <= w and ty <= h else None

    def gradients(self) -> tuple[np.ndarray, np.ndarray]:
        """(p, q) = (dz/dx, dz/dy) implied by the normals, float64."""
        assert self.normal is not None  # set in __post_init__
        n = self.normal.astype(np.float64)
        return -n[..., 0] / n[..., 2], -n[..., 1] / n[..., 2]


# --------------------------------------------------------------------------- helpers


def normals_from_height(height: np.ndarray, *, wrap: bool = False) -> np.ndarray:
    """Unit normals (H, W, 3) float32 of a height field by central differences.

    ``wrap`` uses periodic differences at the border (right for an image that
    holds whole repeats); otherwise ``np.gradient``'s one-sided edges.
    """
    h = np.asarray(height, dtype=np.float64)
    if wrap:
        p = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) * 0.5
        q = (np.roll(h, 1, axis=0) - np.roll(h, -1, axis=0)) * 0.5
    else:
        p = np.gradient(h, axis=1)
        q = -np.gradient(h, axis=0)
    return _normals_from_pq(p, q)


def _normals_from_pq(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    inv = 1.0 / np.sqrt(p * p + q * q + 1.0)
    return np.stack([-p * inv, -q * inv, inv], axis=-1).astype(np.float32)


def parse_colour(colour) -> tuple[float, float, float]:
    """An sRGB colour as floats in [0, 1].

    Accepts ``"#rrggbb"``, ``"rrggbb"``, ``"#rgb"``, a triple of ints
    (0–255) or a triple of floats (0–1).
    """
    if isinstance(colour, str):
        text = colour.strip().lstrip("#")
        if len(text) == 3:
            text = "".join(ch * 2 for ch in text)
        if len(text) != 6 or any(ch not in "0123456789abcdefABCDEF" for ch in text):
            raise ValueError(f"colour {colour!r} is not a hex code like '#1f2a48'")
        return tuple(int(text[k : k + 2], 16) / 255.0 for k in (0, 2, 4))  # type: ignore[return-value]
    values = list(colour)
    if len(values) != 3:
        raise ValueError(f"colour {colour!r} must have 3 components (r, g, b)")
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values):
        if any(not 0 <= v <= 255 for v in values):
            raise ValueError(f"colour {colour!r}: integer components must be 0–255")
        return tuple(v / 255.0 for v in values)  # type: ignore[return-value]
    floats = [float(v) for v in values]
    if any(not (0.0 <= v <= 1.0) for v in floats):
        raise ValueError(f"colour {colour!r}: float components must be in [0, 1] (ints are read as 0–255)")
    return tuple(floats)  # type: ignore[return-value]


def _hex(rgb: Sequence[float]) -> str:
    return "#" + "".join(f"{round(v * 255):02x}" for v in rgb)


def _colours(kind: str, yarn_colours, count: int) -> tuple[list[tuple[float, float, float]], list[str]]:
    """Parse ``count`` colours (a single colour is used for all), with names."""
    if yarn_colours is None:
        defaults = DEFAULT_COLOURS[kind]
        srgb = [parse_colour(code) for code, _ in defaults]
        names = [name for _, name in defaults]
    else:
        if isinstance(yarn_colours, str) or (
            len(yarn_colours) == 3 and all(isinstance(v, (int, float, np.number)) for v in yarn_colours)
        ):
            yarn_colours = [yarn_colours]
        srgb = [parse_colour(c) for c in yarn_colours]
        names = [_hex(c) for c in srgb]
    if not srgb:
        raise ValueError("yarn_colours must hold at least one colour")
    if len(srgb) > count:
        raise ValueError(f"{kind} takes at most {count} yarn colour(s), got {len(srgb)}")
    while len(srgb) < count:
        srgb.append(srgb[-1])
        names.append(names[-1])
    return srgb, names


def _period(kind: str, period_px) -> tuple[float, float]:
    if period_px is None:
        return DEFAULT_PERIOD_PX[kind]
    if np.isscalar(period_px):
        period_px = (period_px, period_px)
    px, py = (float(v) for v in period_px)
    if not (math.isfinite(px) and math.isfinite(py)) or px < 4 or py < 4:
        raise ValueError(f"period_px must be at least 4 pixels in x and y, got {period_px}")
    return px, py


def _shape(shape) -> tuple[int, int]:
    h, w = (int(v) for v in shape)
    if h < 3 or w < 3:
        raise ValueError(f"shape must be at least 3x3 pixels, got {shape}")
    return h, w


def _smooth_max(candidates: list[np.ndarray], softness: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """Log-sum-exp maximum and the softmax weight of each candidate."""
    top = candidates[0]
    for c in candidates[1:]:
        top = np.maximum(top, c)
    weights = [np.exp((c - top) / softness) for c in candidates]
    total = weights[0].copy()
    for w in weights[1:]:
        total += w
    result = top + softness * np.log(total)
    return result, [w / total for w in weights]


def _tube(s: np.ndarray) -> np.ndarray:
    """Cosine yarn cross-section at normalised distance s (1 = the yarn's edge).

    Continued linearly (same slope) beyond the edge, so it is C¹ and keeps
    falling, letting neighbouring yarns meet in soft creases.
    """
    a = np.abs(s)
    return np.where(a <= 1.0, np.cos(0.5 * np.pi * np.minimum(a, 1.0)), 0.5 * np.pi * (1.0 - a))


#: How much darker the deepest crevices look than the yarn tops (fibres
#: shade each other there); part of the albedo, as a capture would measure it.
CAVITY_WOVEN = 0.3
CAVITY_KNIT = 0.4


def _cavity(height: np.ndarray, low: float, high: float, strength: float) -> np.ndarray:
    """Albedo factor 1 on the tops falling to ``1 - strength`` at ``low`` (fixed bounds, so periodic)."""
    depth = np.clip((high - height) / (high - low), 0.0, 1.0)
    return 1.0 - strength * depth * depth


def _fourier_noise(
    x: np.ndarray,
    y: np.ndarray,
    period: tuple[float, float],
    rng: np.random.Generator,
    *,
    wavelength: tuple[float, float],
    angle: float = 0.0,
    spread: float = np.pi,
    count: int = 128,
) -> np.ndarray:
    """Zero-mean, unit-variance noise (len(y), len(x)) periodic in ``period``.

    A sum of ``count`` cosines with wavelengths in ``wavelength`` (pixels)
    and wave vectors at ``angle ± spread/2`` (radians from +x; the default
    spread is isotropic, a narrow one gives streaks across that direction),
    rounded to whole cycles per repeat so the noise tiles exactly.
    Evaluated as two matrix products (cos(a + b) = cos a cos b - sin a sin b),
    so it costs little on any grid.
    """
    px, py = period
    lo, hi = wavelength
    freq = 1.0 / rng.uniform(max(lo, 2.5), max(hi, lo, 2.5), count)  # cycles per pixel
    theta = angle + rng.uniform(-0.5 * spread, 0.5 * spread, count)
    kx = np.rint(freq * np.cos(theta) * px)
    ky = np.rint(freq * np.sin(theta) * py)
    keep = (kx != 0) | (ky != 0)
    kx, ky = kx[keep], ky[keep]
    n = int(kx.size)
    if n == 0:
        return np.zeros((y.size, x.size))
    phase = rng.uniform(0.0, 2.0 * np.pi, n)
    ax = 2.0 * np.pi * kx[:, None] * (x[None, :] / px)
    by = 2.0 * np.pi * ky[:, None] * (y[None, :] / py) + phase[:, None]
    field_ = np.cos(by).T @ np.cos(ax) - np.sin(by).T @ np.sin(ax)
    return field_ / math.sqrt(n / 2.0)


@dataclass
class _Fields:
    height: np.ndarray  # (h, w) float64
    albedo: np.ndarray  # (h, w, 3) float64
    yarn_id: np.ndarray  # (h, w) int32


def _is_whole(value: float) -> bool:
    return abs(value - round(value)) < 1e-7 and round(value) >= 1


def _tile_length(period: float, extent: int, *, max_repeats: int = 64) -> int | None:
    """Smallest whole number of pixels holding a whole number of repeats, if below ``extent``.

    A period of 32 gives 32; 21.5 gives 43; 25.6 gives 128.  None when no
    such tile (of at most ``max_repeats`` repeats) is shorter than the image.
    """
    for m in range(1, max_repeats + 1):
        length = m * period
        if length > extent + 2:
            return None
        if _is_whole(length):
            return int(round(length))
    return None


def _in_bands(fields: Callable[[np.ndarray, np.ndarray], _Fields], xs: np.ndarray, ys: np.ndarray) -> _Fields:
    """``fields(xs, ys)``, computed a band of rows at a time to bound memory (same numbers)."""
    band = max(1, BAND_SAMPLES // max(1, xs.size))
    if ys.size <= band:
        return fields(xs, ys)
    parts = [fields(xs, ys[start : start + band]) for start in range(0, ys.size, band)]
    return _Fields(
        np.concatenate([f.height for f in parts]),
        np.concatenate([f.albedo for f in parts]),
        np.concatenate([f.yarn_id for f in parts]),
    )


#: Samples per band when a pattern is evaluated over a large grid.
BAND_SAMPLES = 1 << 19


def _evaluate(
    fields: Callable[[np.ndarray, np.ndarray], _Fields],
    shape: tuple[int, int],
    period: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sample a periodic pattern on the image grid, with its central-difference normals.

    ``fields(x, y)`` evaluates the pattern at column coordinates ``x`` (w,)
    and row coordinates ``y`` (h,) (y up).  Along each axis, when a whole
    number of pixels holds a whole number of repeats (always, for an
    integral period) that tile is evaluated once, differenced periodically
    and tiled, so the result is exactly periodic; otherwise the whole axis
    is evaluated with a one-pixel margin for the differences.
    """
    h, w = shape
    tx = _tile_length(period[0], w)
    ty = _tile_length(period[1], h)
    xs = np.arange(tx, dtype=np.float64) if tx else np.arange(-1, w + 1, dtype=np.float64)
    ys = -(np.arange(ty, dtype=np.float64) if ty else np.arange(-1, h + 1, dtype=np.float64))
    f = _in_bands(fields, xs, ys)
    z = f.height.astype(np.float32)
    z64 = z.astype(np.float64)
    cols = slice(None) if tx else slice(1, -1)  # strip the margin, where there is one
    rows = slice(None) if ty else slice(1, -1)
    if tx:
        p = (np.roll(z64, -1, axis=1) - np.roll(z64, 1, axis=1)) * 0.5
    else:
        p = (z64[:, 2:] - z64[:, :-2]) * 0.5
    if ty:
        q = (np.roll(z64, 1, axis=0) - np.roll(z64, -1, axis=0)) * 0.5
    else:
        q = (z64[:-2, :] - z64[2:, :]) * 0.5
    normal = _normals_from_pq(p[rows, :], q[:, cols])
    height, albedo, yarn_id = z[rows, cols], f.albedo[rows, cols].astype(np.float32), f.yarn_id[rows, cols]
    reps = (-(-h // ty) if ty else 1, -(-w // tx) if tx else 1)
    if reps != (1, 1):
        height = np.tile(height, reps)
        normal = np.tile(normal, reps + (1,))
        albedo = np.tile(albedo, reps + (1,))
        yarn_id = np.tile(yarn_id, reps)
    return (
        np.ascontiguousarray(height[:h, :w]),
        np.ascontiguousarray(np.clip(albedo[:h, :w], 0.0, 1.0)),
        np.ascontiguousarray(normal[:h, :w]),
        np.ascontiguousarray(yarn_id[:h, :w].astype(np.int32)),
    )


# --------------------------------------------------------------------------- woven


def _woven_fields(
    weave: np.ndarray,
    period: tuple[float, float],
    relief: float,
    colours_lin: np.ndarray,
    rng: np.random.Generator,
    *,
    width: float,
    lift: float,
    spread: float = 0.0,
    twist: float = 0.05,
    edge_dark: float = 0.28,
) -> Callable[[np.ndarray, np.ndarray], _Fields]:
    """Pattern function of a woven structure.

    ``weave[i, j]`` is True where warp i (running along y) passes over weft
    j (running along x).  Warp i's centre is at x = (i + ½) pitch_x, weft
    j's at y = (j + ½) pitch_y, within the repeat.

    width : yarn width as a fraction of the pitch.
    lift : fraction of ``relief`` spent on the over/under undulation (the
        rest is the tube's own cross-section).
    spread : how much a yarn widens where it floats over (0–0.3).
    twist : height of the twist ridges as a fraction of ``relief``.
    """
    weave = np.asarray(weave, dtype=bool)
    nx, ny = weave.shape
    px, py = period
    sx, sy = px / nx, py / ny
    a = relief * lift * 0.5  # centre line moves between -a and +a
    b = relief - 2.0 * a  # tube cross-section height
    softness = max(0.04 * relief, 0.05)
    floor = -a - 0.6 * b

    warp_level = np.where(weave, a, -a)  # (nx, ny): warp centre line at each crossing
    weft_level = np.where(weave, -a, a)
    warp_state = np.where(weave, 1.0, 0.0)
    weft_state = 1.0 - warp_state

    warp_tone = 1.0 + 0.05 * rng.standard_normal(nx)
    weft_tone = 1.0 + 0.05 * rng.standard_normal(ny)
    warp_phase = rng.uniform(0, 2 * np.pi, nx)
    weft_phase = rng.uniform(0, 2 * np.pi, ny)
    noise_seed = int(rng.integers(2**63))
    # Twist ridges: a whole number per repeat along each yarn.
    twist_warp = max(1, round(py / (0.45 * min(sx, sy))))
    twist_weft = max(1, round(px / (0.45 * min(sx, sy))))

    def fields(x: np.ndarray, y: np.ndarray) -> _Fields:
        u = np.mod(x, px)[None, :]  # (1, w)
        v = np.mod(y, py)[:, None]  # (h, 1)
        noise_rng = np.random.default_rng(noise_seed)
        # Fibre streaks: fast across a yarn, slow along it.
        fine = 0.4 * min(sx, sy)
        streak_warp = _fourier_noise(x, y, period, noise_rng, wavelength=(2.5, fine), spread=0.25)
        streak_weft = _fourier_noise(x, y, period, noise_rng, wavelength=(2.5, fine), angle=0.5 * np.pi, spread=0.25)
        mottle = _fourier_noise(x, y, period, noise_rng, wavelength=(min(sx, sy), max(px, py)), count=24)

        heights, tones, ids, colour_of = [], [], [], []

        def yarns(across, along, pitch_across, pitch_along, n_across, n_along, level_of, state_of, tone_of,
                  phase_of, twists, period_along, streak, first_id, colour) -> None:
            """The three yarns of one family nearest each pixel (tables indexed [across, along])."""
            position = along / pitch_along - 0.5  # position along the yarn, in crossings
            k0 = np.floor(position).astype(np.int64)
            ease = 0.5 - 0.5 * np.cos(np.pi * (position - k0))
            a0, a1 = np.mod(k0, n_along), np.mod(k0 + 1, n_along)
            base = np.floor(across / pitch_across).astype(np.int64)
            for off in (-1, 0, 1):
                c = base + off
                idx = np.mod(c, n_across)
                level = level_of[idx, a0] + (level_of[idx, a1] - level_of[idx, a0]) * ease
                over = state_of[idx, a0] + (state_of[idx, a1] - state_of[idx, a0]) * ease
                half = 0.5 * width * pitch_across * (1.0 + spread * over)
                s = (across - (c + 0.5) * pitch_across) / half
                body = np.clip(1.0 - s * s, 0.0, 1.0)
                ridge = np.cos(2 * np.pi * twists * along / period_along + 2.2 * s + phase_of[idx])
                z = level + b * _tube(s) + relief * body * (twist * ridge + 0.03 * streak)
                heights.append(z)
                tones.append(tone_of[idx] * (1.0 - edge_dark * np.clip(np.abs(s), 0, 1) ** 2) * (1.0 + 0.07 * streak))
                ids.append(np.broadcast_to(first_id + idx, z.shape))
                colour_of.append(colour)

        # Warp yarns run vertically (across = x), weft yarns horizontally (across = y).
        yarns(u, v, sx, sy, nx, ny, warp_level, warp_state, warp_tone, warp_phase, twist_warp, py, streak_warp, 0, 0)
        yarns(v, u, sy, sx, ny, nx, weft_level.T, weft_state.T, weft_tone, weft_phase, twist_weft, px, streak_weft,
              nx, 1)

        shape = np.broadcast_shapes(*(z.shape for z in heights))
        heights = [np.broadcast_to(z, shape) for z in heights]
        heights.append(np.full(shape, floor))
        height, weights = _smooth_max(heights, softness)

        gap_colour = 0.35 * colours_lin.mean(axis=0)
        albedo = np.zeros(shape + (3,))
        for wgt, tone, which in zip(weights[:-1], tones, colour_of, strict=True):
            albedo += (wgt * np.broadcast_to(tone, shape))[..., None] * colours_lin[which]
        albedo += weights[-1][..., None] * gap_colour
        albedo *= ((1.0 + 0.04 * mottle) * _cavity(height, floor, a + b, CAVITY_WOVEN))[..., None]

        stacked = np.stack([np.broadcast_to(k, shape) for k in ids] + [np.full(shape, -1)])
        winner = np.argmax(np.stack(heights), axis=0)
        yarn_id = np.take_along_axis(stacked, winner[None], axis=0)[0]
        return _Fields(height, albedo, yarn_id)

    return fields


def _woven(
    kind: str,
    weave: np.ndarray,
    *,
    shape,
    period_px,
    yarn_colours,
    relief,
    seed: int,
    width: float,
    lift: float,
    spread: float,
    relief_scale: float,
    info: dict,
    twist: float = 0.05,
    edge_dark: float = 0.28,
) -> Surface:
    shape = _shape(shape)
    period = _period(kind, period_px)
    nx, ny = np.asarray(weave).shape
    pitch = min(period[0] / nx, period[1] / ny)
    if relief is None:
        relief = relief_scale * pitch
    relief = float(relief)
    if not relief > 0:
        raise ValueError(f"relief must be positive, got {relief}")
    srgb, names = _colours(kind, yarn_colours, 2)
    colours_lin = srgb_to_linear(np.array(srgb)).astype(np.float64)
    rng = np.random.default_rng(seed)
    fields = _woven_fields(
        weave, period, relief, colours_lin, rng, width=width, lift=lift, spread=spread, twist=twist, edge_dark=edge_dark
    )
    height, albedo, normal, yarn_id = _evaluate(fields, shape, period)
    info = dict(info, weave=np.asarray(weave, dtype=int).tolist(), pitch_px=[period[0] / nx, period[1] / ny])
    return Surface(
        height=height,
        albedo=albedo,
        period_px=period,
        kind=kind,
        yarn_id=yarn_id,
        normal=normal,
        relief=relief,
        seed=int(seed),
        yarn_colours=tuple(srgb),
        colour_names=tuple(names),
        info=info,
    )


def plain(*, shape=(256, 256), period_px=None, yarn_colours=None, relief=None, seed=0) -> Surface:
    """Plain (tabby) weave 1/1: every warp over one weft, under the next.

    The repeat holds 2 warps × 2 wefts; default period 32 px (16 px pitch),
    default relief 0.3 × pitch.  Colours: warp, weft (default chambray:
    blue warp, white weft).
    """
    weave = (np.add.outer(np.arange(2), np.arange(2)) % 2) == 0
    return _woven(
        "plain", weave, shape=shape, period_px=period_px, yarn_colours=yarn_colours, relief=relief,
        seed=seed, width=0.86, lift=0.45, spread=0.08, relief_scale=0.3, info={"weave_name": "plain 1/1"},
    )


def twill(*, shape=(256, 256), period_px=None, yarn_colours=None, relief=None, seed=0, over=3, under=1) -> Surface:
    """Twill: warp over ``over`` wefts, under ``under``, stepping one each pick.

    The diagonal runs up to the right ("/", right-hand twill, like denim).
    Default 3/1 (warp-faced denim: indigo warp, ecru weft), repeat of 4 × 4
    yarns over 64 px (16 px pitch), relief 0.3 × pitch.
    """
    over, under = int(over), int(under)
    if over < 1 or under < 1 or over + under < 3:
        raise ValueError(f"a twill needs over, under >= 1 and over + under >= 3, got {over}/{under}")
    n = over + under
    i = np.arange(n)[:, None]
    j = np.arange(n)[None, :]
    weave = np.mod(j - i, n) < over
    return _woven(
        "twill", weave, shape=shape, period_px=period_px, yarn_colours=yarn_colours, relief=relief,
        seed=seed, width=0.9, lift=0.4, spread=0.1, relief_scale=0.3,
        info={"weave_name": f"twill {over}/{under}", "over": over, "under": under, "direction": "right-hand (/)"},
    )


def satin(*, shape=(256, 256), period_px=None, yarn_colours=None, relief=None, seed=0, move=2) -> Surface:
    """Warp-faced 5-end satin: each warp floats over 4 wefts and binds under 1.

    Binding points step by ``move`` (2 or 3) wefts from one warp to the
    next, so they never touch and the face is smooth long floats.  Repeat
    5 × 5 yarns over 64 px (12.8 px pitch); flatter, denser yarns (relief
    0.22 × pitch).
    """
    n = 5
    if move not in (2, 3):
        raise ValueError(f"a 5-end satin moves by 2 or 3, got {move}")
    i = np.arange(n)[:, None]
    j = np.arange(n)[None, :]
    weave = j != np.mod(move * i, n)
    return _woven(
        "satin", weave, shape=shape, period_px=period_px, yarn_colours=yarn_colours, relief=relief,
        seed=seed, width=1.0, lift=0.5, spread=0.15, relief_scale=0.22, twist=0.012, edge_dark=0.15,
        info={"weave_name": "5-end satin", "move": move, "float": 4},
    )


def basket(*, shape=(256, 256), period_px=None, yarn_colours=None, relief=None, seed=0) -> Surface:
    """Basket (hopsack) 2/2: pairs of warps over pairs of wefts, like a plain weave of doubled yarns.

    Repeat 4 × 4 yarns over 64 px (16 px pitch).
    """
    k = np.arange(4) // 2
    weave = (np.add.outer(k, k) % 2) == 0
    return _woven(
        "basket", weave, shape=shape, period_px=period_px, yarn_colours=yarn_colours, relief=relief,
        seed=seed, width=0.9, lift=0.45, spread=0.05, relief_scale=0.3, info={"weave_name": "basket 2/2"},
    )


# --------------------------------------------------------------------------- knit


# Knit geometry, as fractions of the wale width (x) and course height (y),
# tuned by eye against photographs of single jersey and 1x1 rib.
V_RADIUS = 0.21  # leg half-width / wale
V_REACH = 0.5  # leg end above/below the stitch centre / course (legs overlap the next course)
V_TOP = 0.33  # top end's offset from the wale centre / wale
V_BOTTOM = 0.1  # bottom end's offset / wale
KNIT_LIFT = 0.4  # share of the relief spent on the legs' dip at their ends
KNIT_TWIST = 0.03  # twist ridge height / relief
TWIST_PITCH = 1.3  # twist ridge spacing / leg half-width
TWIST_SKEW = 1.0  # slant of the twist ridges across the leg
RIB_WAVE = 0.25  # rib undulation across the repeat / relief
RIB_KNIT = 0.64  # knit wale's share of the rib repeat
PURL_HALF = 0.1  # purl loop half-length / repeat width
PURL_R = 0.34  # purl loop half-height / course
PURL_BASE = -0.45  # purl loop depth / relief
PURL_FLAT = 0.6  # purl loop cross-section height relative to a leg's


@dataclass(frozen=True)
class _Segment:
    """A yarn piece as a capsule, in repeat coordinates (y up).

    ``top`` and ``bottom`` are its end points; the centre line rises from
    ``end_levels[0]`` at the top end to +1 at fraction ``peak_at`` of its
    length and falls to ``end_levels[1]`` at the bottom end (in units of the
    lift: the top ends dip behind the stitch above).
    """

    top: tuple[float, float]
    bottom: tuple[float, float]
    radius: float
    element: int
    base: float = 0.0  # added to the centre line, pixels
    end_levels: tuple[float, float] = (-1.0, -0.1)
    peak_at: float = 0.6
    flatten: float = 1.0  # scales the tube's cross-section height


def _knit_fields(
    segments: list[_Segment],
    period: tuple[float, float],
    relief: float,
    colour_lin: np.ndarray,
    rng: np.random.Generator,
    *,
    lift: float,
    rib_wave: float = 0.0,
    rib_centre: float = 0.0,
) -> Callable[[np.ndarray, np.ndarray], _Fields]:
    px, py = period
    a = relief * lift * 0.5
    b = relief - 2.0 * a
    softness = max(0.04 * relief, 0.05)
    floor = -a - 0.8 * b + (-rib_wave if rib_wave else 0.0)
    tones = 1.0 + 0.04 * rng.standard_normal(len(segments))
    phases = rng.uniform(0, 2 * np.pi, len(segments))
    noise_seed = int(rng.integers(2**63))
    mean_r = float(np.mean([s.radius for s in segments]))

    def centre_line(t: np.ndarray, seg: _Segment) -> np.ndarray:
        top, bottom = seg.end_levels
        k = seg.peak_at
        rising = top + (1.0 - top) * np.sin(0.5 * np.pi * np.clip(t / k, 0, 1)) ** 2
        falling = 1.0 + (bottom - 1.0) * np.sin(0.5 * np.pi * np.clip((t - k) / (1 - k), 0, 1)) ** 2
        return a * np.where(t < k, rising, falling)

    def fields(x: np.ndarray, y: np.ndarray) -> _Fields:
        u = np.mod(x, px)[None, :]
        v = np.mod(y, py)[:, None]
        noise_rng = np.random.default_rng(noise_seed)
        hair = _fourier_noise(x, y, period, noise_rng, wavelength=(2.5, mean_r), count=256)
        mottle = _fourier_noise(x, y, period, noise_rng, wavelength=(0.5 * min(px, py), max(px, py)), count=24)
        shape = (v.shape[0], u.shape[1])
        heights, shade, ids = [], [], []
        for k, seg in enumerate(segments):
            (tx, ty), (bx, by) = seg.top, seg.bottom
            ex, ey = bx - tx, by - ty
            length = math.hypot(ex, ey)
            ux_, uy_ = ex / length, ey / length
            for oy in (-1, 0, 1):
                for ox in (-1, 0, 1):
                    dx = u - (tx + ox * px)
                    dy = v - (ty + oy * py)
                    along = dx * ux_ + dy * uy_
                    across = dx * uy_ - dy * ux_
                    t = np.clip(along / length, 0.0, 1.0)
                    beyond = along - t * length
                    dist = np.sqrt(beyond * beyond + across * across)
                    s = dist / seg.radius
                    body = np.clip(1.0 - s * s, 0.0, 1.0)
                    ridge = np.cos(
                        2 * np.pi * along / (TWIST_PITCH * seg.radius) + TWIST_SKEW * across / seg.radius + phases[k]
                    )
                    z = (
                        seg.base
                        + centre_line(t, seg)
                        + seg.flatten * b * _tube(s)
                        + relief * body * (KNIT_TWIST * ridge + 0.025 * hair)
                    )
                    heights.append(np.broadcast_to(z, shape))
                    shade.append(tones[k] * (1.0 - 0.3 * np.clip(s, 0, 1) ** 2) * (1.0 + 0.06 * hair))
                    ids.append(seg.element)
        heights.append(np.full(shape, floor))
        height, weights = _smooth_max(heights, softness)
        tone = weights[-1] * 0.35
        for wgt, sh in zip(weights[:-1], shade, strict=True):
            tone = tone + wgt * sh
        tone = tone * (1.0 + 0.04 * mottle)
        if rib_wave:
            height = height + rib_wave * np.cos(2 * np.pi * (u - rib_centre) / px)
        tone = tone * _cavity(height, floor, a + b + rib_wave, CAVITY_KNIT)
        albedo = tone[..., None] * colour_lin
        winner = np.argmax(np.stack(heights), axis=0)
        lookup = np.array(ids + [-1], dtype=np.int32)
        return _Fields(height, albedo, lookup[winner])

    return fields


def _v_stitch(cx: float, cy: float, wale: float, course: float, element_base: int = 0, base: float = 0.0) -> list[_Segment]:
    """The two legs of a knit stitch centred at (cx, cy): a V, interlocking with the courses above and below."""
    radius = V_RADIUS * wale
    reach = V_REACH * course
    left = _Segment(
        top=(cx - V_TOP * wale, cy + reach), bottom=(cx - V_BOTTOM * wale, cy - reach),
        radius=radius, element=element_base, base=base,
    )
    right = _Segment(
        top=(cx + V_TOP * wale, cy + reach), bottom=(cx + V_BOTTOM * wale, cy - reach),
        radius=radius, element=element_base + 1, base=base,
    )
    return [left, right]


def jersey(*, shape=(256, 256), period_px=None, yarn_colours=None, relief=None, seed=0) -> Surface:
    """Single jersey, technical face: columns (wales) of V-shaped stitches.

    Each stitch is two slanted legs whose top ends dip behind the stitch
    above (its loop is pulled through them) and whose lower ends lie over
    the head of the stitch below.  The repeat is one wale (x) by one course
    (y); default 32 × 32 px, relief 0.16 × wale width.
    """
    kind = "jersey"
    shape = _shape(shape)
    period = _period(kind, period_px)
    if relief is None:
        relief = 0.16 * period[0]
    relief = float(relief)
    if not relief > 0:
        raise ValueError(f"relief must be positive, got {relief}")
    srgb, names = _colours(kind, yarn_colours, 1)
    colour_lin = srgb_to_linear(np.array(srgb[0])).astype(np.float64)
    rng = np.random.default_rng(seed)
    px, py = period
    segments = _v_stitch(0.5 * px, 0.5 * py, px, py)
    fields = _knit_fields(segments, period, relief, colour_lin, rng, lift=KNIT_LIFT)
    height, albedo, normal, yarn_id = _evaluate(fields, shape, period)
    return Surface(
        height=height, albedo=albedo, period_px=period, kind=kind, yarn_id=yarn_id, normal=normal,
        relief=relief, seed=int(seed), yarn_colours=tuple(srgb), colour_names=tuple(names),
        info={"stitch": "single jersey, face", "wales_per_repeat": 1, "courses_per_repeat": 1},
    )


def rib(*, shape=(256, 256), period_px=None, yarn_colours=None, relief=None, seed=0) -> Surface:
    """1×1 rib: raised knit wales (V stitches) between sunken purl wales.

    The repeat is two wales (one knit, one purl) by one course; default
    32 × 16 px.  The knit wale takes 64 % of the width, as in a relaxed rib
    where the knit wales close over the purls; relief 0.16 × knit wale width.
    """
    kind = "rib"
    shape = _shape(shape)
    period = _period(kind, period_px)
    px, py = period
    if relief is None:
        relief = 0.16 * RIB_KNIT * px
    relief = float(relief)
    if not relief > 0:
        raise ValueError(f"relief must be positive, got {relief}")
    srgb, names = _colours(kind, yarn_colours, 1)
    colour_lin = srgb_to_linear(np.array(srgb[0])).astype(np.float64)
    rng = np.random.default_rng(seed)
    knit_centre = 0.5 * RIB_KNIT * px
    purl_centre = 0.5 * (1.0 + RIB_KNIT) * px
    segments = _v_stitch(knit_centre, 0.5 * py, RIB_KNIT * px, py)
    # Purl loop heads: short horizontal arcs in the sunken wale.
    segments.append(
        _Segment(
            top=(purl_centre - PURL_HALF * px, 0.5 * py), bottom=(purl_centre + PURL_HALF * px, 0.5 * py),
            radius=PURL_R * py, element=2, base=PURL_BASE * relief, end_levels=(-0.6, -0.6), peak_at=0.5,
            flatten=PURL_FLAT,
        )
    )
    fields = _knit_fields(
        segments, period, relief, colour_lin, rng, lift=0.4, rib_wave=RIB_WAVE * relief, rib_centre=knit_centre
    )
    height, albedo, normal, yarn_id = _evaluate(fields, shape, period)
    return Surface(
        height=height, albedo=albedo, period_px=period, kind=kind, yarn_id=yarn_id, normal=normal,
        relief=relief, seed=int(seed), yarn_colours=tuple(srgb), colour_names=tuple(names),
        info={"stitch": "1x1 rib, face", "wales_per_repeat": 2, "courses_per_repeat": 1},
    )


GENERATORS: dict[str, Callable[..., Surface]] = {
    "jersey": jersey,
    "rib": rib,
    "plain": plain,
    "twill": twill,
    "satin": satin,
    "basket": basket,
}


def make_surface(kind: str, **options) -> Surface:
    """The generator of ``kind`` called with ``options`` (shape, period_px, yarn_colours, relief, seed, ...)."""
    try:
        generator = GENERATORS[kind]
    except KeyError:
        raise ValueError(f"unknown surface kind {kind!r}; choose one of {', '.join(KINDS)}") from None
    return generator(**options)
