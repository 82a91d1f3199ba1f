"""Lobes, normals and albedo solved together from the photographs (``fit_shading(..., joint=True)``).

Lobes fitted on normals a highlight has bent are far off (a broad lobe fits highlights seen in the wrong
place), and normals refined under such lobes stay bent.  :func:`joint_fit` therefore (1) asks whether
there is anything beyond Lambert at all; (2) judges the lobe shapes of a coarse grid by what the whole
model leaves once a subset of pixels has had its normals and albedo re-solved under each, coarse to fine
(every shape on 100 pixels of the channels' mean, the best few on 400 in colour; the shapes of a step in
one batch, the subset's pixels repeated once per shape); (3) from the best shape runs Levenberg–Marquardt
over every unknown at once (:func:`joint_lm`; first on a quarter of the pixels, :func:`_staged_lm`), the
pixels it leaves far off searched again (:func:`~selvedge.capture.material.refine.solve_stuck`); (4)
keeps each lobe only if the joint model with it beats the joint model without it, solved the same way;
(5) re-fits the weights by variable projection at the refined normals.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from scipy import stats

from selvedge.capture.material.lobes import _SHEEN_MIN, ShadingFit
from selvedge.capture.material.pixels import Observations
from selvedge.capture.material.project import fit_lobes
from selvedge.capture.material.refine import residuals, solve_pixels, solve_stuck
from selvedge.capture.material.terms import Lobes, evaluate, unit

#: Fewest pixels the coarse stage of Levenberg–Marquardt runs on (see _staged_lm).
_LM_COARSE = 500
#: Shapes of the coarse step of the shape search judged again on all the search's pixels.
_KEEP = 3
#: Lobe shapes the joint fit tries first: (Blinn-Phong power, anisotropy strength, angle, sheen roughness).
SHAPES = [(m, a, angle, r) for m in (10.0, 30.0, 100.0)
          for a, angle in ((0.0, 0.0), (0.6, 0.0), (0.6, 45.0), (0.6, 90.0), (0.6, 135.0)) for r in (0.35, 0.8)]


# ------------------------------------------------------------------------------ the joint parameters


def _layout(fit: ShadingFit, channels: int):
    """The global vector g of a fit's lobes, its bounds, which entries move, and where each lobe sits."""
    has_spec = fit.specular > 0 and fit.shininess is not None
    has_sheen = fit.sheen_roughness is not None and max(fit.sheen_colour) > 0
    aniso = has_spec and fit.anisotropy > 0
    g: list[float] = []
    lower: list[float] = []
    upper: list[float] = []
    layout: dict[str, Any] = {"C": channels, "aniso": aniso, "spec": None, "sheen": None}
    if has_spec:
        layout["spec"] = len(g)
        g += [fit.specular, math.log(float(fit.shininess or 1.0)), fit.anisotropy, float(fit.anisotropy_angle or 0.0)]
        lower += [0.0, math.log(2.0), 0.0, -np.inf]
        upper += [np.inf, math.log(5000.0), 0.98 if aniso else 0.0, np.inf]
    if has_sheen:
        layout["sheen"] = len(g)
        colour = np.asarray(fit.sheen_colour, np.float64)
        g += list(colour[:channels] if channels == 3 else [float(colour.mean())]) + [float(fit.sheen_roughness or 0.5)]
        lower += [0.0] * channels + [_SHEEN_MIN]
        upper += [np.inf] * channels + [1.0]
    free = np.ones(len(g), bool)
    if has_spec and not aniso:
        free[layout["spec"] + 2:layout["spec"] + 4] = False  # isotropic: no strength, no direction
    return np.array(g), np.array(lower), np.array(upper), free, layout


def _fit_of(g, layout) -> ShadingFit:
    """A ShadingFit (shape and weights only) from the joint step's global vector g."""
    spec, sheen, C = layout["spec"], layout["sheen"], layout["C"]
    colour = tuple(float(v) for v in g[sheen:sheen + C]) if sheen is not None else (0.0,) * C
    if C == 1:
        colour = colour * 3
    return ShadingFit(
        specular=float(g[spec]) if spec is not None else 0.0,
        shininess=float(math.exp(g[spec + 1])) if spec is not None else None, roughness=None,
        anisotropy=float(g[spec + 2]) if spec is not None and layout["aniso"] else 0.0,
        anisotropy_angle=float(g[spec + 3]) if spec is not None and layout["aniso"] else None,
        sheen_colour=(colour[0], colour[1], colour[2]),
        sheen_roughness=float(g[sheen + C]) if sheen is not None else None,
        pixels=0, observations=0, rms_lambert=0.0, rms=0.0)


def _lobes_of(g, layout) -> Lobes:
    """The lobes of g with every term the layout has, even at a zero weight (its derivative is needed)."""
    spec, sheen, C = layout["spec"], layout["sheen"], layout["C"]
    return Lobes(
        weight=np.float64(g[spec] if spec is not None else 0.0),
        shininess=np.float64(math.exp(g[spec + 1]) if spec is not None else 1.0),
        strength=np.float64(g[spec + 2] if spec is not None and layout["aniso"] else 0.0),
        angle=np.float64(g[spec + 3] if spec is not None and layout["aniso"] else 0.0),
        colour=np.asarray(g[sheen:sheen + C] if sheen is not None else np.zeros(C), np.float64)[:, None],
        roughness=np.float64(g[sheen + C] if sheen is not None else 1.0),
        specular=spec is not None, sheen=sheen is not None, anisotropic=spec is not None and layout["aniso"])


# ---------------------------------------------------------------------------- Levenberg–Marquardt
#: A step under this fraction of every parameter's standard error is converged (the photographs' noise
#: moves the parameters by more than that).
_CONVERGED = 0.5


def _state(ob: Observations, n, rho, lobes: Lobes, *, derivatives: bool):
    """Prediction (C, K, P), the observations used (K, P, 0/1 in the observations' dtype), and the terms."""
    terms = evaluate(lobes, n, ob.lights, ob.half, normal=derivatives, shape=derivatives)
    colour = lobes.colour.astype(n.dtype)[:, None, :]
    predicted = rho.T[:, None, :] * terms.shade[None] + terms.spec[None] + colour * terms.sheen[None]
    w = (ob.usable & (terms.nl > ob.min_shading) & (ob.total >= 0.5 * terms.shade * rho.sum(axis=1)))
    return predicted, w.astype(n.dtype), terms


def _global_jacobian(terms, lobes: Lobes, layout, free, C):
    """d(prediction)/d(g) for the entries of g, as bases (G, K, P) and channel factors (G, C): channel c's
    derivative by g_i is ``factors[i, c] · bases[i]`` (the specular terms are white, a sheen colour moves
    one channel, the sheen roughness every channel in its colour's proportion); zero where not free."""
    K, P = terms.shade.shape
    G = free.size
    bases = np.zeros((G, K, P), terms.shade.dtype)
    factors = np.zeros((G, C))
    spec, sheen = layout["spec"], layout["sheen"]
    if spec is not None:
        for offset, rate in enumerate((terms.lobe, terms.dspec_log_m, terms.dspec_strength, terms.dspec_angle)):
            if free[spec + offset]:
                bases[spec + offset] = rate
                factors[spec + offset] = 1.0
    if sheen is not None:
        for c in range(C):
            if free[sheen + c]:
                bases[sheen + c] = terms.sheen
                factors[sheen + c, c] = 1.0
        if free[sheen + C]:
            bases[sheen + C] = terms.dsheen_roughness
            factors[sheen + C] = lobes.colour[:, 0]
    return bases, factors


def _block_inverse(a00, a01, a11, cross, d, enough):
    """Inverses (P, 2 + C, 2 + C) of the per-pixel blocks [[A, B], [Bᵀ, d·I]] (A the 2×2 normal block, B =
    ``cross`` (C, 2, P) the normal × albedo block), in closed form through the Schur complement of d·I;
    the identity where a pixel has too few observations."""
    C, _, P = cross.shape
    m00 = a00 - (cross[:, 0] ** 2).sum(axis=0) / d
    m01 = a01 - (cross[:, 0] * cross[:, 1]).sum(axis=0) / d
    m11 = a11 - (cross[:, 1] ** 2).sum(axis=0) / d
    det = m00 * m11 - m01 * m01
    det = np.where(enough & (np.abs(det) > 1e-300), det, 1.0)
    minv = np.stack([np.stack([m11, -m01]), np.stack([-m01, m00])]) / det  # (2, 2, P)
    mb = np.einsum("abp,cbp->acp", minv, cross)  # M⁻¹ B, (2, C, P)
    inv = np.zeros((P, 2 + C, 2 + C))
    inv[:, :2, :2] = minv.transpose(2, 0, 1)
    inv[:, :2, 2:] = -(mb / d).transpose(2, 0, 1)
    inv[:, 2:, :2] = np.transpose(inv[:, :2, 2:], (0, 2, 1))
    inv[:, 2:, 2:] = (np.einsum("cap,aep->pce", cross, mb) / (d * d)[:, None, None]
                      + np.eye(C)[None] / d[:, None, None])
    inv[~enough] = np.eye(2 + C)
    return inv


def _bounded_step(S, rhs, g, lo, hi, free):
    """The step ``S dg = rhs`` over the free entries of g, those at a bound the step would cross held there
    (an active set: a step clipped at the bound afterwards is not the step the linearisation predicted,
    and Levenberg–Marquardt would then shrink every step to crawl along the bound)."""
    G = g.size
    moving = free.copy()
    for _ in range(G):
        A = S.copy()
        b = rhs.copy()
        A[~moving] = 0.0
        A[:, ~moving] = 0.0
        A[~moving, ~moving] = 1.0
        b[~moving] = 0.0
        A += 1e-12 * max(float(np.trace(A)), 1e-30) * np.eye(G)
        dg = np.linalg.solve(A, b)
        held = moving & (((g <= lo) & (dg < 0)) | ((g >= hi) & (dg > 0)))
        if not held.any():
            return dg
        moving &= ~held
    return dg


def joint_lm(ob: Observations, n, rho, fit: ShadingFit, *, iterations=12, tolerance=1e-4):
    """Levenberg–Marquardt over every unknown at once: each pixel's normal (two tangent angles) and albedo,
    and the lobes' weights and shapes, the per-pixel blocks eliminated by their Schur complement (as in
    bundle adjustment, Triggs et al. 2000), so a step costs closed-form per-pixel inverses and one small
    dense solve.  Returns (fit, normals, albedo); weights and shapes stay in their bounds.

    The per-pixel arrays are in the observations' dtype (float32 in the fit); everything summed over the
    pixels — the global normal equations, the Schur complement, the costs — in float64.  Stops early once
    an accepted step lowers the cost by less than ``tolerance`` of it: the lobes' parameters are then
    within a few standard errors of the optimum (a relative 1e-4 of the cost is ~10 χ² units per 10⁵
    observations).
    """
    C, K, P = ob.planes.shape
    dtype = ob.planes.dtype
    data = ob.planes
    good = np.isfinite(n).all(axis=1) & np.isfinite(rho).all(axis=1)
    n = np.where(good[:, None], n, (0.0, 0.0, 1.0)).astype(dtype)
    rho = np.where(good[:, None], rho, 0.0).astype(dtype)
    ob = replace(ob, usable=ob.usable & good[None])
    g, lo, hi, free, layout = _layout(fit, C)
    if layout["spec"] is None and layout["sheen"] is None:
        return fit, n, rho
    G = g.size
    lam = 1e-3
    lobes = _lobes_of(g, layout)
    predicted, w, terms = _state(ob, n, rho, lobes, derivatives=True)
    residual = (data - predicted) * w[None]

    def pixel_weights(w, residual):
        # A pixel the model cannot explain (a normal caught in a wrong minimum, a defect) must not bend the
        # lobes: pixels whose RMS residual is beyond three robust scales count less (Cauchy-like).
        used = w.sum(axis=0) * C
        rms = np.sqrt((residual**2).sum(axis=(0, 1)) / np.maximum(used, 1.0))
        robust = 1.4826 * float(np.median(rms[used > 0])) if (used > 0).any() else 0.0
        if robust <= 0:
            return w
        return w * np.minimum(1.0, (3.0 * robust / np.maximum(rms, 1e-30)) ** 2).astype(dtype)[None]

    for _ in range(int(iterations)):
        w = pixel_weights(w, residual)
        residual = (data - predicted) * (w > 0)[None]
        cost = float(np.sum(w[None] * residual**2, dtype=np.float64))
        colour = lobes.colour.astype(dtype)[:, None, :]
        assert terms.dshade is not None and terms.dspec is not None and terms.dsheen is not None
        # The per-pixel Jacobian: normal (C, 2, K, P), albedo (shade in its own channel).
        jn = rho.T[:, None, None, :] * terms.dshade[None] + terms.dspec[None] + colour[:, None] * terms.dsheen[None]
        bases, factors = _global_jacobian(terms, lobes, layout, free, C)
        shade = terms.shade
        jnw = jn * w
        ws = w * shade
        a00 = np.einsum("cakp,cakp->p", jnw[:, :1], jn[:, :1]).astype(np.float64)
        a01 = np.einsum("cakp,cakp->p", jnw[:, :1], jn[:, 1:]).astype(np.float64)
        a11 = np.einsum("cakp,cakp->p", jnw[:, 1:], jn[:, 1:]).astype(np.float64)
        cross = np.einsum("cakp,kp->cap", jnw, shade).astype(np.float64)  # (C, 2, P)
        d = np.einsum("kp,kp->p", ws, shade).astype(np.float64)
        # W (P, 2 + C, G): the per-pixel × global blocks, each global column's channels combined first
        # (sums over a pixel's 24-odd observations: the dtype's).
        W = np.zeros((P, 2 + C, G))
        combined: dict[tuple[float, ...], np.ndarray] = {}
        for i in np.flatnonzero(free):
            key = tuple(factors[i])
            if key not in combined:
                combined[key] = np.einsum("c,cakp->akp", factors[i].astype(dtype), jnw)
            W[:, :2, i] = np.einsum("akp,kp->pa", combined[key], bases[i])
        W[:, 2:] = np.einsum("gkp,kp->pg", bases, ws)[:, None, :] * factors.T[None]
        flat = bases.reshape(G, -1).astype(np.float64)
        V = (factors @ factors.T) * ((flat * w.ravel()) @ flat.T)
        ep = np.concatenate([np.einsum("cakp,ckp->pa", jnw, residual), np.einsum("kp,ckp->pc", ws, residual)],
                            axis=1).astype(np.float64)
        eg = np.sum(factors * (flat @ (w[None] * residual).reshape(C, -1).T.astype(np.float64)), axis=1)
        enough = w.sum(axis=0) >= 3
        trace = a00 + a11 + C * d
        while True:
            eps = 1e-9 * (1.0 + trace)
            inv = _block_inverse(a00 * (1 + lam) + eps, a01, a11 * (1 + lam) + eps, cross, d * (1 + lam) + eps,
                                 enough)
            Y = np.matmul(W.transpose(0, 2, 1), inv) * enough[:, None, None]  # (P, G, 2 + C)
            S = V + lam * np.diag(np.diag(V)) - Y.transpose(1, 0, 2).reshape(G, -1) @ W.reshape(-1, G)
            rhs = eg - np.einsum("pgi,pi->g", Y, ep)
            try:
                dg = _bounded_step(S, rhs, g, lo, hi, free)
            except np.linalg.LinAlgError:
                return _fit_of(g, layout), n, rho
            dp = np.matmul(inv, (ep - W @ dg)[..., None])[..., 0]
            dp[~enough] = 0.0
            turn = np.hypot(dp[:, 0], dp[:, 1])
            dp[:, :2] *= np.minimum(1.0, 0.2 / np.maximum(turn, 1e-12))[:, None]  # at most ~11° a step
            trial_g = np.clip(g + dg, lo, hi)
            trial_n = unit(n + (dp[:, :1] * terms.e1 + dp[:, 1:2] * terms.e2).astype(dtype))
            trial_rho = np.maximum(rho + dp[:, 2:].astype(dtype), 0.0)
            trial_lobes = _lobes_of(trial_g, layout)
            trial_predicted, _, _ = _state(ob, trial_n, trial_rho, trial_lobes, derivatives=False)
            # Judged on the observations used now, so a step cannot win by dropping some.
            trial_cost = float(np.sum(w[None] * (data - trial_predicted) ** 2, dtype=np.float64))
            # The step in standard errors of the lobes' parameters (σ² S⁻¹, σ² from the cost): a step a
            # small fraction of its standard error that does not lower the cost means convergence.
            dof = max(float(w.sum()) * C - P * (2 + C) - G, 1.0)
            moving = free & (np.abs(dg) > 0)
            se = np.sqrt(np.abs(np.diag(np.linalg.pinv(S[np.ix_(moving, moving)]))) * cost / dof)
            relative = float(np.max(np.abs(dg[moving]) / np.maximum(se, 1e-300))) if moving.any() else 0.0
            if trial_cost < cost:
                lam = max(lam / 3.0, 1e-7)
                g = trial_g
                lobes = trial_lobes
                # The pixels' own Gauss–Newton steps, each accepted on its own, under the new lobes.
                n, rho = solve_pixels(ob, trial_n, trial_rho, lobes, iterations=1)
                predicted, w, terms = _state(ob, n, rho, lobes, derivatives=True)
                residual = (data - predicted) * w[None]
                break
            if relative < _CONVERGED:
                return _fit_of(g, layout), n, rho
            lam *= 4.0
            if lam > 1e6:
                return _fit_of(g, layout), n, rho
        if cost - trial_cost <= tolerance * cost or relative < _CONVERGED:
            break
    return _fit_of(g, layout), n, rho


# ------------------------------------------------------------------------------------- the joint fit


def _earns_place(ob: Observations, full, reduced, *, q, significance) -> bool:
    """F test of the joint model with a lobe against the joint model without it (normals re-solved in both).

    Pixels the full model leaves beyond three robust scales (RMS per pixel) are left out of both sums,
    as in the joint fit's own weights.
    """
    C = ob.planes.shape[0]
    per_pixel, used = residuals(ob, full[0], full[1], Lobes.of(full[2], C))
    per_pixel_without, _ = residuals(ob, reduced[0], reduced[1], Lobes.of(reduced[2], C))
    rms = np.sqrt(per_pixel / np.maximum(used, 1))
    scale = 1.4826 * float(np.median(rms[used > 0])) if (used > 0).any() else 0.0
    keep = (used > 0) & (rms <= 3.0 * scale)
    rss, rss_without = float(per_pixel[keep].sum()), float(per_pixel_without[keep].sum())
    dof = max(int(used[keep].sum()) - int(keep.sum()) * (2 + C) - (5 + C), 1)
    if rss <= 0:
        return rss_without > 0
    return bool(((rss_without - rss) / q) / (rss / dof) > stats.f.ppf(1.0 - significance, q, dof))


def _fits_for_shapes(ob, normals, albedo, shapes, index, options, **flags):
    """Weights by least squares for each shape ``shapes[i]`` (i in ``index``), shape i's pixels at
    ``normals[j]``, ``albedo[j]`` for its place j in ``index``: the (i, fit) of the shapes that keep a lobe."""
    kept = []
    for j, i in enumerate(index):
        try:
            fit, x = fit_lobes(ob, normals[j], albedo[j], start=shapes[i], refine_shape=False, **flags, **options)
        except ValueError:
            continue
        if x is not None:
            kept.append((i, j, fit))
    return kept


def _shape_costs(ob: Observations, n, rho, shapes, options) -> np.ndarray:
    """What the whole model leaves on these pixels (mean squared residual) under each lobe shape once the
    pixels' normals and albedo are re-solved under it (weights by least squares at the given normals, the
    normals re-solved, the weights again, the normals again): inf where a shape keeps no lobe.  Every
    shape's re-solve runs in one batch, the pixels repeated once per shape."""
    P, C = ob.pixels, ob.planes.shape[0]
    costs = np.full(len(shapes), np.inf)
    first = _fits_for_shapes(ob, [n] * len(shapes), [rho] * len(shapes), shapes, range(len(shapes)), options)
    if not first:
        return costs
    lobes = Lobes.stack([Lobes.of(fit, C) for _, _, fit in first], P)
    n1, rho1 = solve_pixels(ob.repeat(len(first)), np.tile(n, (len(first), 1)), np.tile(rho, (len(first), 1)),
                            lobes, iterations=2, search=32.0)
    n1, rho1 = n1.reshape(len(first), P, 3), rho1.reshape(len(first), P, C)
    order = [i for i, _, _ in first]
    second = _fits_for_shapes(ob, n1, rho1, shapes, order, options, eliminate_albedo=False)
    if not second:
        return costs
    rows = [j for _, j, _ in second]
    lobes = Lobes.stack([Lobes.of(fit, C) for _, _, fit in second], P)
    batch = ob.repeat(len(second))
    n2, rho2 = solve_pixels(batch, n1[rows].reshape(-1, 3), rho1[rows].reshape(-1, C), lobes, iterations=2,
                            search=12.0)
    per_pixel, used = residuals(batch, n2, rho2, lobes)
    totals = per_pixel.reshape(len(second), P).sum(axis=1) / np.maximum(used.reshape(len(second), P).sum(axis=1), 1)
    costs[[i for i, _, _ in second]] = totals
    return costs


def _staged_lm(ob: Observations, n, rho, fit: ShadingFit, *, iterations: int, given):
    """:func:`joint_lm` coarse to fine in the pixels: from far off, first on every 4th pixel (a step costs
    a quarter), then — every pixel re-solved under those lobes, from the better of where it is and the
    ``given`` normals, the few still far off searched (a pixel left where the first lobes put it can sit
    in another minimum under the new ones) — on all of them, which is then a few steps from converged
    (the subset's optimum is within a couple of the whole's standard errors)."""
    P, C = ob.pixels, ob.planes.shape[0]
    if P >= 4 * _LM_COARSE:
        few = np.arange(0, P, 4)
        fit, n_few, rho_few = joint_lm(ob.take(few), n[few], rho[few], fit, iterations=iterations)
        n, rho = np.array(n, n_few.dtype), np.array(rho, rho_few.dtype)
        n[few], rho[few] = n_few, rho_few
        n, rho = solve_stuck(ob, n, rho, Lobes.of(fit, C), iterations=2, also=given)
    return joint_lm(ob, n, rho, fit, iterations=iterations)


def _joint_solve(ob: Observations, n, rho, fit: ShadingFit, *, rounds: int, given):
    """Levenberg–Marquardt from these lobes (:func:`_staged_lm`); then the pixels still caught in a wrong
    minimum look again under the joint lobes (:func:`~selvedge.capture.material.refine.solve_stuck`, from
    where they are and from the ``given`` normals and albedo), and the joint step runs once more."""
    C = ob.planes.shape[0]
    joint, n, rho = _staged_lm(ob, n, rho, fit, iterations=4 * int(rounds), given=given)
    n, rho = solve_stuck(ob, n, rho, Lobes.of(joint, C), iterations=2, also=given)
    return joint_lm(ob, n, rho, joint, iterations=int(rounds))


def joint_fit(ob: Observations, n, rho, *, rounds, significance, anisotropy_floor, search_pixels=400):
    """Lobes and per-pixel normals and albedo together: (fit, normals, albedo); see the module."""
    P = ob.pixels
    options = dict(significance=significance, anisotropy_floor=anisotropy_floor)
    if rounds == 0:
        fit, x = fit_lobes(ob, n, rho, start=None, **options)
        return fit, n, rho
    # Whether there is anything beyond Lambert at all (the F test on the grid's best shape).
    fit, x = fit_lobes(ob, n, rho, start=None, refine_shape=False, **options)
    if x is None:  # matte: nothing to discount from the normals
        return fit, n, rho
    # 1. The lobe shape: a grid, each judged on a subset after re-solving its normals — coarse to fine:
    # every shape on a quarter of the subset (in grey), then the few best on all of it.
    sub = np.linspace(0, P - 1, min(int(search_pixels), P)).round().astype(np.int64)
    shapes = [(math.log(m), a, angle, r) for m, a, angle, r in SHAPES] + [tuple(float(v) for v in x)]
    coarse = sub[::4] if sub.size >= 4 * 25 else sub
    if coarse.size < sub.size:  # the coarse step on the channels' mean too (a third of the observations)
        costs = _shape_costs(ob.take(coarse).grey(), n[coarse], rho[coarse].mean(axis=1, keepdims=True), shapes,
                             options)
    else:
        costs = _shape_costs(ob.take(coarse), n[coarse], rho[coarse], shapes, options)
    if not np.isfinite(costs).any():
        return fit, n, rho
    if coarse.size < sub.size:
        order = np.argsort(costs)
        best = [int(i) for i in order[:_KEEP] if np.isfinite(costs[i])]
        fine = _shape_costs(ob.take(sub), n[sub], rho[sub], [shapes[i] for i in best], options)
        costs = np.full(len(shapes), np.inf)
        costs[best] = fine
        if not np.isfinite(costs).any():
            return fit, n, rho
    # 2. Alternate over all the pixels from the best shape, refining it.
    x = np.array(shapes[int(np.argmin(costs))], float)
    fit, x = fit_lobes(ob, n, rho, start=x, refine_shape=False, **options)
    if x is None:
        return fit, n, rho
    C = ob.planes.shape[0]
    given = (n, rho)
    n, rho = solve_stuck(ob, n, rho, Lobes.of(fit, C), iterations=2)
    joint, n, rho = _joint_solve(ob, n, rho, fit, rounds=rounds, given=given)
    start_n, start_rho = n, rho
    # Each lobe must earn its place in the joint model too: normals refined under a lobe have adapted to
    # it, so the lobe's F test is made against the joint fit without it, solved the same way (its normals
    # re-solved, those caught in another minimum searched again: a lobe that only makes up for such pixels
    # under the other model must not win).
    for lobe in ("sheen", "specular"):
        present = joint.sheen_roughness is not None if lobe == "sheen" else joint.shininess is not None
        if not present:
            continue
        other = joint.sheen_roughness is not None if lobe == "specular" else joint.shininess is not None
        if not other:
            continue  # the only lobe: the F test at the end decides
        without = replace(joint, sheen_colour=(0.0, 0.0, 0.0), sheen_roughness=None) if lobe == "sheen" else \
            replace(joint, specular=0.0, shininess=None, anisotropy=0.0, anisotropy_angle=None)
        alt, alt_n, alt_rho = _joint_solve(ob, start_n, start_rho, without, rounds=rounds, given=given)
        if not _earns_place(ob, (n, rho, joint), (alt_n, alt_rho, alt), q=C + 1 if lobe == "sheen" else 4,
                            significance=significance):
            joint, n, rho = alt, alt_n, alt_rho
    # The weights once more by linear least squares at the refined normals, with the F tests for each lobe.
    x = np.array([math.log(joint.shininess) if joint.shininess else x[0], joint.anisotropy,
                  joint.anisotropy_angle if joint.anisotropy_angle is not None else 0.0,
                  joint.sheen_roughness if joint.sheen_roughness is not None else x[3]])
    fit, _ = fit_lobes(ob, n, rho, start=x, refine_shape=False, **options)
    return fit, n, rho
