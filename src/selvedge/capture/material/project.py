"""The lobes fitted for fixed normals and albedo: variable projection over the albedo correction.

What the Lambertian model leaves, ``photo − ρ max(0, l·n)``, is fitted by the lobes pooled over the
pixels.  The albedo absorbs whatever part of a lobe varies like ``max(0, l·n)`` over a pixel's lights, so
each pixel also gets an albedo correction δρ, eliminated in closed form (variable projection, Golub &
Pereyra 2003).  Given the lobes' shape (power, anisotropy strength and angle, sheen roughness) the weights
s and c are a non-negative linear least squares in 1 + C unknowns; :class:`_Problem` keeps, per shape, the
projected bases and their (1 + C)² normal equations, so trying the fit with or without a lobe (the F
tests) costs a tiny solve, not another pass over the observations.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize, stats

from selvedge.capture.material.lobes import _SHEEN_MIN, ShadingFit, shininess_roughness
from selvedge.capture.material.pixels import Observations
from selvedge.capture.material.terms import Lobes, dots, evaluate

#: The shape parameters' bounds: log power, anisotropy strength, angle (degrees), sheen roughness.
LOWER = (math.log(2.0), 0.0, -np.inf, _SHEEN_MIN)
UPPER = (math.log(5000.0), 0.98, np.inf, 1.0)


def unit_lobes(x, channels: int) -> Lobes:
    """Unit-weight lobes (s = 1, sheen colour 1) of shape x = (log m, strength, angle, sheen roughness)."""
    log_m, strength, angle, roughness = (float(v) for v in x)
    return Lobes(weight=np.float64(1.0), shininess=np.float64(math.exp(log_m)), strength=np.float64(strength),
                 angle=np.float64(angle), colour=np.ones((channels, 1)), roughness=np.float64(roughness),
                 specular=True, sheen=True, anisotropic=strength > 0)


class _Problem:
    """Pooled observations with the Lambertian part removed, and the variable projection over the albedo."""

    def __init__(self, residual, shade, weight, normals, lights, half, *, eliminate_albedo=True, fast=True):
        self.eliminate_albedo = eliminate_albedo
        self.fast = fast  # float32 powers (see terms); False where finite differences need smooth costs
        self.residual = residual  # (C, K, P)
        self.shade = shade  # (K, P) max(0, l·n)
        self.normals, self.lights, self.half = normals, lights, half
        self.set_weight(weight)

    def set_weight(self, weight: np.ndarray) -> None:
        """Observation weights (K, P): 0/1 validity × robust weight."""
        self.weight = weight
        ws = weight * self.shade
        den = (ws * self.shade).sum(axis=0)
        self._ws = ws
        self._inv = np.where(den > 1e-12, 1.0 / np.maximum(den, 1e-12), 0.0)
        self._target = self.project(self.residual)
        self._target_ss = float(np.sum(weight * (self._target**2).sum(axis=0)))
        self._systems: dict[tuple[float, ...], tuple] = {}

    def project(self, x: np.ndarray) -> np.ndarray:
        """x (..., K, P) minus its weighted fit by δ·max(0, l·n) per pixel (the albedo correction eliminated)."""
        if not self.eliminate_albedo:
            return x
        coefficient = (self._ws * x).sum(axis=-2) * self._inv
        return x - coefficient[..., None, :] * self.shade

    def bases(self, x) -> tuple[np.ndarray, np.ndarray]:
        """The unit lobe B (masked to l·n > 0) and unit sheen S (K, P) of shape x."""
        terms = evaluate(unit_lobes(x, self.residual.shape[0]), self.normals, self.lights, self.half,
                         fast=self.fast)
        return terms.spec.astype(np.float64), terms.sheen.astype(np.float64)

    def system(self, x):
        """Shape x's projected bases and full normal equations (columns b, q_1 … q_C), cached per shape."""
        key = tuple(float(v) for v in x)
        cached = self._systems.get(key)
        if cached is not None:
            return cached
        lobe, sheen = self.bases(x)
        bt, qt = self.project(lobe), self.project(sheen)
        w, rt = self.weight, self._target
        C = rt.shape[0]
        wb, wq = w * bt, w * qt
        gram = np.zeros((1 + C, 1 + C))
        rhs = np.zeros(1 + C)
        gram[0, 0] = C * float(np.sum(wb * bt))
        rhs[0] = float(np.sum(wb[None] * rt))
        cross = float(np.sum(wq * bt))
        sheen_ss = float(np.sum(wq * qt))
        for c in range(C):
            gram[1 + c, 1 + c] = sheen_ss
            gram[0, 1 + c] = gram[1 + c, 0] = cross
            rhs[1 + c] = float(np.sum(wq * rt[c]))
        if len(self._systems) > 64:
            self._systems.clear()
        self._systems[key] = (bt, qt, gram, rhs)
        return self._systems[key]

    def solve(self, x, *, use_specular=True, use_sheen=True) -> tuple[np.ndarray, float]:
        """Non-negative (s, c_1 … c_C) for shape x (only the columns used), and the weighted RSS.

        The RSS comes from the normal equations, ``|r|² − 2 βᵀb + βᵀGβ``, not from another pass over the
        observations.
        """
        C = self.residual.shape[0]
        columns = ([0] if use_specular else []) + (list(range(1, 1 + C)) if use_sheen else [])
        if not columns:
            return np.zeros(0), self._target_ss
        _, _, gram_full, rhs_full = self.system(x)
        gram = gram_full[np.ix_(columns, columns)]
        rhs = rhs_full[columns]
        regular = gram + np.eye(len(columns)) * (1e-12 * max(float(np.trace(gram)), 1e-30))
        try:
            upper = np.linalg.cholesky(regular).T
            coefficients, _ = optimize.nnls(upper, np.linalg.solve(upper.T, rhs))
        except np.linalg.LinAlgError:
            coefficients = np.zeros(len(columns))
        rss = self._target_ss - 2.0 * float(coefficients @ rhs) + float(coefficients @ gram @ coefficients)
        return coefficients, max(rss, 0.0)

    def weighted_residual(self, x, coefficients=None, *, use_specular=True, use_sheen=True) -> np.ndarray:
        """The weighted residual (C, K, P) of the fit at shape x (the solve's coefficients unless given)."""
        if coefficients is None:
            coefficients, _ = self.solve(x, use_specular=use_specular, use_sheen=use_sheen)
        bt, qt, _, _ = self.system(x)
        fitted = self._target.copy()
        k = 0
        if use_specular:
            fitted -= coefficients[0] * bt[None]
            k = 1
        if use_sheen:
            fitted -= coefficients[k:k + fitted.shape[0], None, None] * qt[None]
        return fitted * np.sqrt(self.weight)[None]


def fit_lobes(ob: Observations, n: np.ndarray, rho: np.ndarray, *, start, significance: float,
              anisotropy_floor: float, eliminate_albedo: bool = True, refine_shape: bool = True):
    """One fit of the lobes for fixed normals and albedo: (ShadingFit, shape parameters, or None if matte).

    Raises a ValueError when too few observations are usable.
    """
    C, K, P = ob.planes.shape
    good_pixel = np.isfinite(n).all(axis=1) & np.isfinite(rho).all(axis=1)
    # The bases are evaluated in the observations' dtype, the linear least squares summed in float64.
    normals = np.nan_to_num(n).astype(ob.planes.dtype)
    shade_nl = dots(ob.lights, normals).astype(np.float64)
    shade = np.maximum(shade_nl, 0.0)
    predicted = np.nan_to_num(rho).astype(np.float64).T[:, None, :] * shade[None]  # (C, K, P)
    # Lobes only add light: an observation far darker than the Lambertian prediction is cast into shadow.
    valid = (ob.usable & good_pixel[None, :] & (shade_nl > ob.min_shading)
             & (ob.total >= 0.5 * predicted.sum(axis=0)))
    residual = np.where(valid[None], ob.planes - predicted, 0.0)
    used = int(valid.sum())
    pixels = int((valid.sum(axis=0) >= 3).sum())
    if used < 50 or pixels < 10:
        raise ValueError(f"only {used} usable observations over {pixels} pixels (lit, unsaturated, unshadowed); "
                         "give more pixels or check the lights and the normals")
    valid &= (valid.sum(axis=0) >= 3)[None]  # the albedo correction needs a few lights per pixel
    rms_lambert = float(np.sqrt((residual**2).sum(axis=0)[valid].sum() / max(valid.sum() * C, 1)))

    problem = _Problem(residual, shade, valid.astype(np.float64), normals, ob.lights, ob.half,
                       eliminate_albedo=eliminate_albedo, fast=not refine_shape)

    def cost(x, **flags) -> float:
        return problem.solve(x, **flags)[1]

    # Start from a coarse grid (the cost has local minima in the power and the direction), then refine.
    if start is None:
        grid = [(math.log(m), 0.0, 0.0, r) for m in (8.0, 25.0, 80.0, 250.0) for r in (0.3, 0.55, 0.9)]
        start = min(grid, key=cost)
        turned = [(start[0], 0.6, angle, start[3]) for angle in (0.0, 45.0, 90.0, 135.0)]
        start = min([start, *turned], key=cost)
    start = tuple(float(v) for v in start)

    def refine(x0):
        if not refine_shape:
            return np.asarray(x0, float)
        result = optimize.least_squares(lambda x: problem.weighted_residual(x).ravel(), np.clip(x0, LOWER, UPPER),
                                        bounds=(LOWER, UPPER), x_scale=[0.5, 0.2, 20.0, 0.1], diff_step=1e-4,
                                        xtol=1e-7, ftol=1e-9, max_nfev=40)
        return result.x

    count = int(valid.sum()) * C
    dof = max(count - (int(valid.any(axis=0).sum()) * C + 4 + C), 1)
    plain = cost(start, use_specular=False, use_sheen=False)
    best = cost(start)
    if best <= 0 or ((plain - best) / (4 + C)) / (best / dof) <= stats.f.ppf(1.0 - significance, 4 + C, dof):
        # Nothing beyond Lambert (within the noise): a matte sample; no shape to refine.
        rms = float(np.sqrt(plain / max(count, 1)))
        return ShadingFit(specular=0.0, shininess=None, roughness=None, anisotropy=0.0, anisotropy_angle=None,
                          sheen_colour=(0.0, 0.0, 0.0), sheen_roughness=None, pixels=pixels, observations=used,
                          rms_lambert=rms_lambert, rms=rms), None
    x = refine(np.array(start, float))
    # One round of Huber weights (observation by observation, channels together), then refine again.
    r = np.abs(problem.weighted_residual(x)).max(axis=0)
    kept = problem.weight > 0
    sigma = 1.4826 * float(np.median(r[kept])) if kept.any() else 0.0
    if sigma > 0:
        problem.set_weight(np.where(kept, np.minimum(1.0, 1.345 * sigma / np.maximum(r, 1e-30)), 0.0))
        x = refine(x)

    coefficients, rss = problem.solve(x)
    count = int((problem.weight > 0).sum()) * C
    dof = max(count - (int(valid.any(axis=0).sum()) * C + 4 + C), 1)

    def significant(rss_without: float, q: int) -> bool:
        if rss <= 0:
            return rss_without > 0
        f_value = ((rss_without - rss) / q) / (rss / dof)
        return bool(f_value > stats.f.ppf(1.0 - significance, q, dof))

    specular = float(coefficients[0])
    sheen = tuple(float(v) for v in coefficients[1:1 + C])
    has_specular = specular > 0 and significant(cost(x, use_specular=False), 4)
    has_sheen = max(sheen) > 0 and significant(cost(x, use_sheen=False), C + 1)
    final_rss = rss
    if has_specular != (specular > 0) or has_sheen != (max(sheen) > 0):
        coefficients, final_rss = problem.solve(x, use_specular=has_specular, use_sheen=has_sheen)
        specular = float(coefficients[0]) if has_specular else 0.0
        sheen = tuple(float(v) for v in coefficients[int(has_specular):int(has_specular) + C]) if has_sheen \
            else (0.0,) * C
    strength = float(x[1]) if has_specular and x[1] >= anisotropy_floor else 0.0
    shininess = float(math.exp(x[0])) if has_specular else None
    colour = tuple(sheen) if C == 3 else (sheen[0],) * 3
    rms = float(np.sqrt(final_rss / max(np.sum(problem.weight) * C, 1)))
    fit = ShadingFit(
        specular=specular,
        shininess=shininess,
        roughness=None if shininess is None else shininess_roughness(shininess),
        anisotropy=strength,
        anisotropy_angle=float(x[2] % 180.0) if strength > 0 else None,
        sheen_colour=(float(colour[0]), float(colour[1]), float(colour[2])),
        sheen_roughness=float(x[3]) if has_sheen else None,
        pixels=pixels,
        observations=used,
        rms_lambert=rms_lambert,
        rms=rms,
    )
    return fit, x
