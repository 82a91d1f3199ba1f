"""Low-order surfaces of a height map: measure a bowl, and remove it from a swatch that lay flat.

Integrated normals turn small systematic errors of the lights (a near LED
treated as distant, an uneven beam) into a large, smooth bend of the whole
height map — typically a bowl.  A fabric that lay flat on the rig has no
such bend, so the least-squares polynomial of low degree over the frame is
an error to be removed.  That is a correction, not a substitute for
calibrating the lights: it also removes any real large-scale shape.

Coordinates are normalised (``u = x / s``, ``v = y / s`` with ``s`` half the
longest side, y up) so the fit is well conditioned at any image size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Pixels used for the fit at most (a regular subsample beyond that).
MAX_FIT_SAMPLES = 250_000


def _exponents(degree: int) -> list[tuple[int, int]]:
    return [(i - j, j) for i in range(degree + 1) for j in range(i + 1)]


@dataclass(frozen=True)
class LowOrderSurface:
    """A polynomial surface ``Σ c_ij u^i v^j`` fitted to a height map.

    Attributes
    ----------
    degree : int
    exponents : list of (i, j)
        Powers of u and v, one per coefficient.
    coefficients : ndarray, shape (M,)
        In the height's units.
    scale_px : float
        ``s``: pixels per unit of u and v.
    centre : (row, col)
        The image point where u = v = 0.
    """

    degree: int
    exponents: list[tuple[int, int]]
    coefficients: np.ndarray
    scale_px: float
    centre: tuple[float, float]

    def _coordinates(self, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        rows, cols = shape
        u = (np.arange(cols, dtype=np.float64) - self.centre[1]) / self.scale_px
        v = (self.centre[0] - np.arange(rows, dtype=np.float64)) / self.scale_px
        return u[None, :], v[:, None]

    def evaluate(self, shape: tuple[int, int]) -> np.ndarray:
        """The surface over an (H, W) image, float32."""
        u, v = self._coordinates(shape)
        total = np.zeros(shape)
        for (i, j), c in zip(self.exponents, self.coefficients, strict=True):
            total = total + c * (u**i) * (v**j)
        return total.astype(np.float32)

    def gradient(self, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """(∂/∂x, ∂/∂y) of the surface per pixel (x right, y up), each (H, W) float32."""
        u, v = self._coordinates(shape)
        dx = np.zeros(shape)
        dy = np.zeros(shape)
        for (i, j), c in zip(self.exponents, self.coefficients, strict=True):
            if i:
                dx = dx + c * i * (u ** (i - 1)) * (v**j)
            if j:
                dy = dy + c * j * (u**i) * (v ** (j - 1))
        return (dx / self.scale_px).astype(np.float32), (dy / self.scale_px).astype(np.float32)

    def peak_to_valley(self, shape: tuple[int, int], mask: np.ndarray | None = None) -> float:
        """Range of the surface without its plane (degree ≥ 2 terms) over the image or mask.

        A tilt is not a bend: only the curvature terms count, so this is the
        depth of the bowl (or height of the dome) in the height's units.
        """
        curved = LowOrderSurface(
            self.degree, self.exponents,
            np.array([c if i + j >= 2 else 0.0 for (i, j), c in zip(self.exponents, self.coefficients, strict=True)]),
            self.scale_px, self.centre,
        ).evaluate(shape)
        values = curved[mask] if mask is not None else curved
        return float(values.max() - values.min()) if values.size else 0.0

    def to_dict(self) -> dict:
        return {
            "degree": self.degree,
            "basis": "sum c_ij u^i v^j, u = (col - centre_col) / scale_px, v = (centre_row - row) / scale_px",
            "exponents": [list(e) for e in self.exponents],
            "coefficients_px": [float(c) for c in self.coefficients],
            "scale_px": self.scale_px,
            "centre": [float(v) for v in self.centre],
        }


def fit_low_order_surface(
    height: np.ndarray, *, mask: np.ndarray | None = None, degree: int = 2
) -> LowOrderSurface:
    """Least-squares polynomial surface of ``degree`` through a height map.

    Parameters
    ----------
    height : ndarray, shape (H, W)
        Height, any units; NaN ignored.
    mask : ndarray of bool, shape (H, W), optional
        Pixels to fit (default all finite ones).
    degree : int
        1 (a plane), 2 (a bowl or saddle, the default) up to 4.

    Returns
    -------
    LowOrderSurface
    """
    h = np.asarray(height, dtype=np.float64)
    if h.ndim != 2:
        raise ValueError(f"height must have shape (H, W), got {h.shape}")
    if not 1 <= degree <= 4:
        raise ValueError(f"degree must be 1 to 4, got {degree}")
    rows, cols = h.shape
    region = np.isfinite(h) if mask is None else (np.asarray(mask, bool) & np.isfinite(h))
    stride = max(1, int(np.ceil(np.sqrt(region.sum() / MAX_FIT_SAMPLES))))
    r, c = np.nonzero(region[::stride, ::stride])
    r, c = r * stride, c * stride
    exponents = _exponents(degree)
    if r.size < len(exponents):
        raise ValueError(f"{r.size} pixels cannot fit a degree-{degree} surface; it needs {len(exponents)}")
    centre = ((rows - 1) / 2.0, (cols - 1) / 2.0)
    scale = max(rows, cols) / 2.0
    u = (c - centre[1]) / scale
    v = (centre[0] - r) / scale
    design = np.stack([(u**i) * (v**j) for i, j in exponents], axis=1)
    coefficients, *_ = np.linalg.lstsq(design, h[r, c], rcond=None)
    return LowOrderSurface(degree, exponents, coefficients, scale, centre)


def flatten_surface(
    height: np.ndarray,
    normals: np.ndarray,
    *,
    mask: np.ndarray | None = None,
    degree: int = 2,
) -> tuple[np.ndarray, np.ndarray, LowOrderSurface]:
    """Remove the best-fit low-order surface from a height map and its normals.

    The normals are bent by the removed surface's gradient too, so the normal
    map and the height keep describing the same surface:
    ``n' ∝ (n_x / n_z + ∂S/∂x, n_y / n_z + ∂S/∂y, 1)``.

    Parameters
    ----------
    height : ndarray, shape (H, W)
        Pixel units.
    normals : ndarray, shape (H, W, 3)
        Unit normals the height was integrated from.
    mask : ndarray of bool, shape (H, W), optional
    degree : int

    Returns
    -------
    height : ndarray, shape (H, W), float32
        With the surface removed (median 0 again over the region).
    normals : ndarray, shape (H, W, 3), float32
    surface : LowOrderSurface
        What was removed.
    """
    surface = fit_low_order_surface(height, mask=mask, degree=degree)
    shape = height.shape
    flat = np.asarray(height, np.float32) - surface.evaluate(shape)
    region = np.isfinite(flat) if mask is None else (mask & np.isfinite(flat))
    if region.any():
        flat -= np.float32(np.median(flat[region]))
    dx, dy = surface.gradient(shape)
    n = np.asarray(normals, np.float32)
    with np.errstate(divide="ignore", invalid="ignore"):
        nz = np.maximum(n[..., 2], np.float32(1e-3))
        bent = np.dstack([n[..., 0] / nz + dx, n[..., 1] / nz + dy, np.ones(shape, np.float32)])
    bent /= np.linalg.norm(bent, axis=2, keepdims=True)
    if mask is not None:
        bent[~mask] = n[~mask]
    return flat, bent.astype(np.float32), surface
