"""Reference solver for the benchmark: RPCA photometric stereo (Wu et al. 2010), written for this bench.

Not part of the package.  The observation matrix D (N pixels × K images) of a
Lambertian surface is ρ n·l: rank 3.  Specular highlights, shadows and
defects are sparse, so D = A + E with A low rank and E sparse, found by
principal component pursuit (min ‖A‖_* + λ‖E‖_1 subject to D = A + E) with
the inexact augmented Lagrange multiplier method; the normals then come from
least squares on A.

References
----------
L. Wu, A. Ganesh, B. Shi, Y. Matsushita, Y. Wang, Y. Ma, "Robust photometric
stereo via low-rank matrix completion and recovery", ACCV 2010.
Z. Lin, M. Chen, Y. Ma, "The augmented Lagrange multiplier method for exact
recovery of corrupted low-rank matrices", arXiv:1009.5055, 2010.
"""

from __future__ import annotations

import numpy as np


def rpca_inexact_alm(
    matrix: np.ndarray, *, lam: float | None = None, tol: float = 1e-7, max_iter: int = 1000, rho: float = 1.5
) -> tuple[np.ndarray, np.ndarray, int]:
    """Low-rank + sparse split D = A + E of an (m, n) matrix by inexact ALM; returns (A, E, iterations)."""
    D = np.asarray(matrix, np.float64)
    m, n = D.shape
    if lam is None:
        lam = 1.0 / np.sqrt(max(m, n))
    norm_two = np.linalg.norm(D, 2)
    norm_inf = np.abs(D).max() / lam
    Y = D / max(norm_two, norm_inf)  # dual start: feasible for the dual norm
    mu = 1.25 / norm_two
    mu_max = mu * 1e7
    d_norm = np.linalg.norm(D)
    A = np.zeros_like(D)
    E = np.zeros_like(D)
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007 - the count is returned
        # Sparse part: soft threshold of what the low-rank part does not explain.
        T = D - A + Y / mu
        E = np.sign(T) * np.maximum(np.abs(T) - lam / mu, 0.0)
        # Low-rank part: singular value thresholding.
        U, s, Vt = np.linalg.svd(D - E + Y / mu, full_matrices=False)
        keep = s > 1.0 / mu
        A = (U[:, keep] * (s[keep] - 1.0 / mu)) @ Vt[keep]
        Z = D - A - E
        Y += mu * Z
        mu = min(mu * rho, mu_max)
        if np.linalg.norm(Z) / d_norm < tol:
            break
    return A, E, it


def solve_rpca(observations: np.ndarray, lights: np.ndarray, *, per_channel: bool = False) -> np.ndarray:
    """Normals (N, 3) by RPCA then least squares; ``observations`` (K, N, C), ``lights`` (K, 3).

    ``per_channel``: split each channel separately and sum the channels' scaled
    normals; otherwise split the channel mean (grey) image.
    """
    obs = np.asarray(observations, np.float64)
    if obs.ndim == 2:
        obs = obs[..., None]
    pinv = np.linalg.pinv(np.asarray(lights, np.float64))  # (3, K)
    planes = [obs[..., c] for c in range(obs.shape[2])] if per_channel else [obs.mean(axis=2)]
    scaled = np.zeros((obs.shape[1], 3))
    for plane in planes:
        A, _, _ = rpca_inexact_alm(plane.T)  # (N, K)
        scaled += A @ pinv.T
    length = np.linalg.norm(scaled, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return scaled / length
