"""What light each pixel received: the per-tile light model of a capture.

Photometric stereo divides every observation by the light that fell on it
and solves with the direction it came from.  For the project's synthetic
rigs that is one direction and one intensity per image; a real rig adds

* a dark (ambient) frame to subtract, in linear light, before anything else;
* a relative RGB intensity per light (from the calibration or capture.toml);
* a flat-field gain per light and pixel (vignetting, uneven LED beams), from
  a white card photographed under each light;
* near point lights (LEDs tens of centimetres away): a direction and an
  inverse-square / LED-emission falloff per pixel, from the pixel's 3D point.

:class:`Illumination` holds these once per capture and hands the solver,
per row tile, the observations' divisor and the lights' directions, so no
full-size float copy of any of them exists.  Numerics only: no files.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selvedge.capture.lights import NearLights, pixel_points


def resize_weights(source: int, target: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear interpolation from ``source`` samples to ``target``, pixel centres aligned.

    The same sampling as OpenCV's ``INTER_LINEAR`` resize: target pixel ``t``
    reads the source at ``(t + 0.5) · source / target - 0.5``, clamped to the
    edge samples.

    Returns
    -------
    lower, upper : ndarray of int, shape (target,)
        The two source samples each target pixel lies between.
    weight : ndarray of float32, shape (target,)
        The upper sample's weight.
    """
    position = (np.arange(target, dtype=np.float64) + 0.5) * (source / target) - 0.5
    position = np.clip(position, 0.0, source - 1)
    lower = np.floor(position).astype(np.intp)
    upper = np.minimum(lower + 1, source - 1)
    return lower, upper, (position - lower).astype(np.float32)


@dataclass(frozen=True)
class FlatField:
    """Per-light RGB gain maps kept at low resolution, read out in row bands.

    Attributes
    ----------
    gains : ndarray, shape (K, h, w, C)
        Gain of each light at low resolution (median 1 over the frame).
    shape : (H, W)
        The capture's image size the maps stretch over.
    """

    gains: np.ndarray
    shape: tuple[int, int]

    def __post_init__(self) -> None:
        gains = np.asarray(self.gains, dtype=np.float32)
        if gains.ndim != 4:
            raise ValueError(f"flat-field gains must have shape (K, h, w, C), got {gains.shape}")
        if not np.all(np.isfinite(gains)) or np.any(gains <= 0):
            raise ValueError("flat-field gains must be finite and positive; recalibrate with an evenly lit card")
        object.__setattr__(self, "gains", gains)
        H, W = self.shape
        object.__setattr__(self, "_rows", resize_weights(gains.shape[1], H))
        object.__setattr__(self, "_cols", resize_weights(gains.shape[2], W))

    def band(self, r0: int, r1: int) -> np.ndarray:
        """Gains of rows ``r0:r1`` at full resolution, shape (K, r1 - r0, W, C) float32."""
        lo, hi, wy = (a[r0:r1] for a in self._rows)  # type: ignore[attr-defined]
        wy = wy[None, :, None, None]
        rows = self.gains[:, lo] * (1 - wy) + self.gains[:, hi] * wy
        lo, hi, wx = self._cols  # type: ignore[attr-defined]
        wx = wx[None, None, :, None]
        return rows[:, :, lo] * (1 - wx) + rows[:, :, hi] * wx


@dataclass(frozen=True)
class Illumination:
    """The light model of one capture, evaluated per tile of pixels.

    Attributes
    ----------
    directions : ndarray, shape (K, 3)
        Unit vectors toward the lights (from the frame's centre for near lights).
    shape : (H, W)
        Image size.
    intensities : ndarray, shape (K, C), optional
        Relative intensity of each light per channel.
    flat_field : FlatField, optional
    near : NearLights, optional
        Near point lights; then ``pixel_size_mm`` places the pixels.
    pixel_size_mm : float, optional
        Places the pixels on the swatch plane (z = 0) for near lights.
    """

    directions: np.ndarray
    shape: tuple[int, int]
    intensities: np.ndarray | None = None
    flat_field: FlatField | None = None
    near: NearLights | None = None
    pixel_size_mm: float | None = None

    def __post_init__(self) -> None:
        if self.near is not None and not (self.pixel_size_mm or 0) > 0:
            raise ValueError("near lights need the pixel size (mm) to place the pixels in the capture frame")

    @property
    def uniform(self) -> bool:
        """True when every pixel sees the same directions and intensities (the solver's fast path)."""
        return self.near is None and self.flat_field is None

    def tile(self, r0: int, r1: int, select: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
        """Directions and divisor for the pixels of rows ``r0:r1`` (``select``: flat indices kept).

        Returns
        -------
        lights : ndarray, shape (K, 3) or (K, n, 3)
            Shared directions, or per pixel for near lights.
        divisor : ndarray, shape (C, K, 1) or (C, K, n), float32, or None
            What each observation is divided by: intensity × flat-field gain
            × near-light falloff (None when all are 1).
        """
        H, W = self.shape
        divisor = None
        if self.intensities is not None:
            divisor = np.ascontiguousarray(self.intensities.T.astype(np.float32)[:, :, None])  # (C, K, 1)
        if self.flat_field is not None:
            band = self.flat_field.band(r0, r1).reshape(len(self.directions), (r1 - r0) * W, -1)
            if select is not None:
                band = band[:, select]
            gains = np.moveaxis(band, 2, 0)  # (C, K, n)
            divisor = gains if divisor is None else divisor * gains
        if self.near is None:
            return self.directions, divisor
        rows, cols = np.divmod(np.arange(r0 * W, r1 * W) if select is None else select + r0 * W, W)
        assert self.pixel_size_mm is not None  # required with near lights (__post_init__)
        points = pixel_points(rows, cols, self.shape, self.pixel_size_mm)
        lights, falloff = self.near.field(points)
        divisor = falloff[None] if divisor is None else divisor * falloff[None]
        return lights, divisor
