"""The observations the solvers work on: per-pixel inputs checked once, a capture's photographs linearised.

:func:`capture_pixels` decodes a capture folder's photographs at chosen pixels as the capture did;
:func:`pixel_inputs` checks the shapes of flattened inputs; :class:`Observations` holds what every
solver step needs of them (the data with its unusable values marked, the lights and half vectors).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selvedge.capture.material.terms import VIEW, unit


@dataclass(frozen=True)
class Observations:
    """Pixels' photographs in the solvers' form.

    Attributes
    ----------
    planes : ndarray, shape (C, K, P)
        Linear intensities (divided by each light's intensity), 0 where not finite.
    usable : ndarray of bool, shape (K, P)
        Finite in every channel and below the saturation level (clipped observations are left out).
    total : ndarray, shape (K, P)
        ``planes.sum(axis=0)``, for the cast-shadow test (an observation far darker than its diffuse part).
    lights, half : ndarray, shape (K, 3) or (K, P, 3)
        Unit vectors toward the lights, and the half vectors normalise(l + v).
    min_shading : float
        Observations with l·n at or below this are left out.
    """

    planes: np.ndarray
    usable: np.ndarray
    total: np.ndarray
    lights: np.ndarray
    half: np.ndarray
    min_shading: float

    @classmethod
    def build(cls, observations: np.ndarray, lights: np.ndarray, *, saturation: float | None, min_shading: float,
              dtype=np.float64) -> Observations:
        """From observations (K, P, C) and unit lights (K, 3) or (K, P, 3), in ``dtype``."""
        planes = np.moveaxis(np.asarray(observations), 2, 0)
        usable = np.isfinite(planes).all(axis=0)
        if saturation is not None:  # (a relative 1e-6 below it: a float32 image clipped at 0.9 holds 0.8999999762)
            with np.errstate(invalid="ignore"):
                usable &= ~(planes >= saturation * (1.0 - 1e-6)).any(axis=0)
        data = np.nan_to_num(planes).astype(dtype)
        L = unit(np.asarray(lights, np.float64))
        half = unit(L + VIEW)
        return cls(planes=data, usable=usable, total=data.sum(axis=0), lights=L.astype(dtype),
                   half=half.astype(dtype), min_shading=float(min_shading))

    @property
    def pixels(self) -> int:
        return self.planes.shape[2]

    def take(self, index: np.ndarray) -> Observations:
        """The observations of a subset of the pixels (an index array or a boolean mask)."""
        per_pixel = self.lights.ndim == 3
        return Observations(planes=self.planes[:, :, index], usable=self.usable[:, index],
                            total=self.total[:, index],
                            lights=self.lights[:, index] if per_pixel else self.lights,
                            half=self.half[:, index] if per_pixel else self.half, min_shading=self.min_shading)

    def astype(self, dtype) -> Observations:
        """The same observations in another float dtype (a no-op when they are in it)."""
        if self.planes.dtype == dtype:
            return self
        return Observations(planes=self.planes.astype(dtype), usable=self.usable, total=self.total.astype(dtype),
                            lights=self.lights.astype(dtype), half=self.half.astype(dtype),
                            min_shading=self.min_shading)

    def grey(self) -> Observations:
        """The mean of the channels, as one channel: the model is linear in the channels (the lobes are
        white, the sheen colour averages), so a normal explains the mean as well as it explains each."""
        planes = self.planes.mean(axis=0, keepdims=True)
        return Observations(planes=planes, usable=self.usable, total=planes[0], lights=self.lights, half=self.half,
                            min_shading=self.min_shading)

    def repeat(self, count: int) -> Observations:
        """The pixels ``count`` times over (pixel p of copy i at ``i·P + p``), for a batch of lobe shapes."""
        index = np.tile(np.arange(self.pixels), count)
        return self.take(index)


def pixel_inputs(observations, lights, normals, albedo):
    """Per-pixel inputs as float arrays: obs (K, P, C), lights (K, 3) or (K, P, 3), normals (P, 3), albedo (P, C).

    Raises a ValueError that names the disagreeing shape and how to fix it.
    """
    obs = np.asarray(observations, np.float64)
    if obs.ndim == 2:
        obs = obs[..., None]
    if obs.ndim != 3:
        raise ValueError(f"observations must have shape (K, P) or (K, P, C), got {obs.shape}; flatten the images")
    K, P, C = obs.shape
    L = np.asarray(lights, np.float64)
    if L.shape not in ((K, 3), (K, P, 3)):
        raise ValueError(f"lights must have shape (K, 3) = ({K}, 3) or (K, P, 3), got {L.shape}; "
                         "give one direction per photograph")
    n = np.asarray(normals, np.float64)
    if n.shape != (P, 3):
        raise ValueError(f"normals must have shape (P, 3) = ({P}, 3), got {n.shape}")
    given = np.asarray(albedo, np.float64)
    rho = given.reshape(P, -1) if given.size in (P, P * C) else given
    if rho.shape == (P, 1) and C > 1:
        rho = np.repeat(rho, C, axis=1)
    if rho.shape != (P, C):
        raise ValueError(f"albedo must have shape (P, C) = ({P}, {C}) or (P,), got {given.shape}")
    return obs, L, n, rho


def capture_pixels(spec, maps_dir, *, srgb: bool, max_pixels: int | None, dtype=np.float64):
    """A capture's linear observations at the fit's pixels (all of the swatch's with ``max_pixels`` None):
    (observations (K, P, C) in ``dtype``, lights (K, 3) or (K, P, 3), normals (P, 3), albedo (P, C), index
    (P,) of the pixels in the flattened image, (H, W))."""
    import json
    from pathlib import Path

    from selvedge.capture.lights import validate_lights
    from selvedge.capture.pipeline import DEFAULT_SATURATION, _illumination, _linear, _load_mask, _Pool, _workers
    from selvedge.maps import encoding
    from selvedge.maps.io import full_scale, read_image

    maps_dir = Path(maps_dir)
    record = json.loads((maps_dir / "capture.json").read_text())
    normal16 = read_image(maps_dir / "normal.png", max_pixels=None)
    albedo8 = read_image(maps_dir / "albedo.png", keep_alpha=True, max_pixels=None)
    normals = encoding.decode_normals(normal16)
    rows, cols = normals.shape[:2]
    albedo = encoding.srgb_to_linear(albedo8[..., :3] / 255.0) / float(record["maps"]["albedo.png"]["scale"])
    mask = _load_mask(spec, rows, cols)
    if mask is None and albedo8.shape[2] == 4:
        mask = albedo8[..., 3] > 0
    region = np.ones((rows, cols), bool) if mask is None else mask
    index = np.flatnonzero(region.ravel() & np.isfinite(normals.reshape(-1, 3)).all(axis=1))
    if max_pixels is not None and index.size > max_pixels:
        index = index[np.linspace(0, index.size - 1, int(max_pixels)).round().astype(np.int64)]
    lights = validate_lights(spec.directions, names=spec.names)
    illumination = _illumination(spec, lights, rows, cols)

    def pick(path):  # decoded on the pipeline's threads (the decoder releases the GIL); only the pixels kept
        image = read_image(path, max_pixels=None)
        return (image if image.ndim == 3 else image[..., None]).reshape(rows * cols, -1)[index]

    with _Pool(_workers()) as pool:
        stack = np.stack(list(pool.map(pick, spec.images)))  # (K, P, C), the images' sample type
    planes = np.moveaxis(stack, 2, 0)
    lut = encoding.decode_lut(stack.dtype, srgb=srgb)
    top = full_scale(stack.dtype)
    values = _linear(planes, lut, top, srgb).astype(dtype, copy=False)
    if spec.dark is not None:
        dark = read_image(spec.dark, max_pixels=None)
        dark = (dark if dark.ndim == 3 else dark[..., None]).reshape(rows * cols, -1)[index]
        values = np.maximum(values - _linear(np.moveaxis(dark, 1, 0), lut, top, srgb)[:, None], 0.0)
    saturation = spec.saturation if spec.saturation is not None else DEFAULT_SATURATION
    if stack.dtype.kind != "f":
        values[:, np.any(planes >= saturation * top, axis=0)] = np.nan  # clipped: left out
    directions, divisor = illumination.tile(0, rows, index)
    if divisor is not None:
        values /= divisor if values.shape[0] == divisor.shape[0] else divisor.mean(axis=0, keepdims=True)
    observations = np.moveaxis(values, 0, 2)
    channels = observations.shape[2]
    rho = albedo.reshape(rows * cols, 3)[index]
    if channels == 1:
        rho = rho.mean(axis=1, keepdims=True)
    return observations, directions, normals.reshape(-1, 3)[index], rho, index, (rows, cols)
