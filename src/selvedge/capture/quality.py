"""Fit quality: the per-pixel confidence map and the capture's statistics.

Pure functions over the solver's per-pixel figures; nothing here reads or
writes files.
"""

from __future__ import annotations

import numpy as np

#: A residual (RMS, relative to albedo) at or above this counts as no fit at all.
RESIDUAL_FOR_ZERO_FIT = 0.2


def fit_quality(residual: np.ndarray) -> np.ndarray:
    """Map relative RMS residuals to a fit quality in [0, 1] (1 = perfect, linear falloff)."""
    quality = 1.0 - np.asarray(residual, dtype=np.float32) / RESIDUAL_FOR_ZERO_FIT
    return np.clip(np.nan_to_num(quality, nan=0.0), 0.0, 1.0)


def confidence_channels(
    residual: np.ndarray, used: np.ndarray, image_count: int, *, mask: np.ndarray | None = None
) -> np.ndarray:
    """The three channels of ``confidence.png``, each in [0, 1].

    Parameters
    ----------
    residual : ndarray, shape (H, W)
        RMS residual of the fit, relative to the pixel's albedo.
    used : ndarray, shape (H, W)
        Number of images used at each pixel.
    image_count : int
        Number of images in the capture.
    mask : ndarray of bool, shape (H, W), optional

    Returns
    -------
    channels : ndarray, shape (H, W, 3), float32
        R: fit quality (1 − residual / 0.2, clipped); G: fraction of the
        images used; B: overall confidence, the product of R and how far
        the used images exceed the three a normal needs
        (``(used − 2) / (K − 2)``, clipped).  0 outside the mask.
    """
    quality = fit_quality(residual)
    fraction = np.clip(np.asarray(used, np.float32) / max(image_count, 1), 0.0, 1.0)
    redundancy = np.clip((np.asarray(used, np.float32) - 2.0) / max(image_count - 2, 1), 0.0, 1.0)
    channels = np.stack([quality, fraction, quality * redundancy], axis=-1).astype(np.float32)
    if mask is not None:
        channels[~mask] = 0.0
    return channels


def residual_histogram(residual: np.ndarray, *, bins: int = 40, upper: float = RESIDUAL_FOR_ZERO_FIT):
    """Histogram of finite residuals on [0, upper], the last bin holding everything above.

    Returns ``(counts (bins,), edges (bins + 1,))``.
    """
    values = np.asarray(residual, dtype=np.float64)
    values = values[np.isfinite(values)]
    edges = np.linspace(0.0, upper, bins + 1)
    counts, _ = np.histogram(np.minimum(values, upper), bins=edges)
    return counts, edges


def summary_statistics(
    *,
    residual: np.ndarray,
    used: np.ndarray,
    shadowed: np.ndarray,
    highlight: np.ndarray,
    saturated: np.ndarray,
    image_count: int,
) -> dict[str, float]:
    """Capture-wide figures over the solved pixels (1-D arrays over the mask)."""
    observations = max(residual.size * image_count, 1)
    finite = residual[np.isfinite(residual)]
    stats = {
        "pixels": int(residual.size),
        "residual_mean": float(finite.mean()) if finite.size else float("nan"),
        "residual_median": float(np.median(finite)) if finite.size else float("nan"),
        "residual_p95": float(np.percentile(finite, 95)) if finite.size else float("nan"),
        "images_used_mean": float(used.mean()) if used.size else 0.0,
        "shadowed_fraction": float(shadowed.sum() / observations),
        "highlight_fraction": float(highlight.sum() / observations),
        "saturated_fraction": float(saturated.sum() / observations),
        "underdetermined_fraction": float(np.mean(used < 3)) if used.size else 0.0,
    }
    return stats
