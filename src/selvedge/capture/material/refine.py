"""Per-pixel normals and albedo re-solved with the lobes held fixed.

Each pixel's unknowns are its normal (two tangent angles) and its albedo (one per channel).  Gauss–Newton
runs on every pixel at once: the derivatives are :mod:`~selvedge.capture.material.terms`'s analytic ones,
and since the albedo enters linearly and alike in every channel, its block of the normal equations is
diagonal and is eliminated in closed form (a Schur complement), leaving one 2×2 solve per pixel — no
per-pixel loop and no batched LU.  A pixel stops once its step is below ``tolerance`` or fails to lower
its cost (it would take the same step again), so later iterations only touch the pixels still moving.

Where a strong lobe moves between lights a pixel's cost has several minima, and Gauss–Newton from
photometric stereo's normal (bent by the lobes) can end in the wrong one.  :func:`solve_pixels` can start
each pixel from the best of a cap of normals; :func:`solve_stuck` searches only the pixels left far off;
:func:`refine_capture_normals`, for a whole image, starts every pixel from its normal turned as the fit's
solved look-alikes turned (:func:`predicted_starts`), and gives the few left far off their neighbours'
solutions and the cap.
"""

from __future__ import annotations

import math

import numpy as np

from selvedge.capture.material.lobes import ShadingFit
from selvedge.capture.material.pixels import Observations, capture_pixels, pixel_inputs
from selvedge.capture.material.terms import Lobes, Terms, evaluate, tangent_basis, unit

__all__ = ["refine_capture_normals", "refine_normals"]

#: Largest turn of a normal in one step (radians, ~11°): a linearisation is not trusted further.
_MAX_TURN = 0.2
#: A stored normal stops moving once its step is under this (radians, 0.006°): the noise leaves the normals
#: a tenth of a degree or more from the surface's, and Gauss–Newton's next step is far smaller still.
_STORED_TOLERANCE = 1e-4
#: Step lengths tried in turn until one lowers a pixel's cost.
_BACKTRACK = (1.0, 0.5, 0.25)


def _weights(ob: Observations, terms: Terms, rho: np.ndarray) -> np.ndarray:
    """Observations used (K, P): usable, lit beyond ``min_shading``, and not cast into shadow (an observation
    far darker than the diffuse part alone: the lobes only add light)."""
    return ob.usable & (terms.nl > ob.min_shading) & (ob.total >= 0.5 * terms.shade * rho.sum(axis=1))


def _predict(terms: Terms, rho: np.ndarray, colour: np.ndarray) -> np.ndarray:
    """The model (C, K, P): ``ρ max(0, l·n) + s B + c S``."""
    return rho.T[:, None, :] * terms.shade[None] + terms.spec[None] + colour[:, None, :] * terms.sheen[None]


def residuals(ob: Observations, n: np.ndarray, rho: np.ndarray, lobes: Lobes) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel: the whole model's squared residual summed over lights and channels, and the values used."""
    normals = np.nan_to_num(n).astype(ob.planes.dtype)
    albedo = np.nan_to_num(rho).astype(ob.planes.dtype)
    terms = evaluate(lobes, normals, ob.lights, ob.half)
    w = _weights(ob, terms, albedo)
    residual = (ob.planes - _predict(terms, albedo, lobes.colour.astype(albedo.dtype))) * w[None]
    return (residual**2).sum(axis=(0, 1)), w.sum(axis=0) * ob.planes.shape[0]


def _candidates(n: np.ndarray, search: float, starts):
    """Starting normals to judge: each given start, the normals given, and with ``search`` > 0 the cap
    within ``search`` degrees of them (rings of 12 at 1/4 … 4/4 of it)."""
    yield from starts
    yield n
    if search > 0:
        e1, e2 = tangent_basis(n)
        for ring in (search * (i + 1) / 4 for i in range(4)):
            tilt = math.radians(ring)
            for phi in np.arange(12) * (2 * math.pi / 12):
                yield unit(math.cos(tilt) * n + math.sin(tilt) * (math.cos(phi) * e1 + math.sin(phi) * e2))


def _search(ob: Observations, n: np.ndarray, rho: np.ndarray, lobes: Lobes, search: float, starts=()):
    """The best starting normal of each pixel among :func:`_candidates`, each judged with its least-squares
    albedo for the lobes' prediction there (mean squared residual over the observations it uses).

    In float32 whatever the observations' dtype: it only ranks starting points for Gauss–Newton.
    """
    ob = ob.astype(np.float32)
    n = n.astype(np.float32)
    data = ob.planes
    colour = lobes.colour.astype(data.dtype)[:, None, :]
    best_cost = np.full(n.shape[0], np.inf, np.float32)
    best_n, best_rho = n.copy(), rho.astype(np.float32)
    for cand in _candidates(n, search, [np.asarray(v, np.float32) for v in starts]):
        terms = evaluate(lobes, cand, ob.lights, ob.half)
        shade = terms.shade
        lobe = terms.spec[None] + colour * terms.sheen[None]
        w = ob.usable & (shade > ob.min_shading)
        ws = w * shade
        den = (ws * shade).sum(axis=0)
        albedo = np.maximum(((data - lobe) * ws[None]).sum(axis=1) / np.maximum(den, 1e-12), 0.0)  # (C, P)
        # observations cast into shadow are left out, as in the Gauss–Newton steps
        w &= ob.total >= 0.5 * shade * albedo.sum(axis=0)
        res = (data - albedo[:, None, :] * shade[None] - lobe) * w[None]
        count = w.sum(axis=0)
        total = (res**2).sum(axis=(0, 1)) / np.maximum(count, 1)
        better = (total < best_cost) & (count >= 3) & (cand[:, 2] > 0.05)
        best_cost = np.where(better, total, best_cost)
        best_n[better], best_rho[better] = cand[better], albedo.T[better]
    return best_n, best_rho


def _step(ob: Observations, terms: Terms, rho: np.ndarray, colour: np.ndarray):
    """One Gauss–Newton step per pixel, colour (C, 1) or (C, P): (normal step (2, P), albedo step (P, C),
    cost (P,), the observations used (K, P), whether the step could be solved (P,))."""
    C = rho.shape[1]
    data = ob.planes
    w = _weights(ob, terms, rho)
    wf = w.astype(data.dtype)
    residual = data - _predict(terms, rho, colour)
    residual *= wf
    cost = np.einsum("ckp,ckp->p", residual, residual)
    enough = w.sum(axis=0) >= 3
    assert terms.dshade is not None and terms.dspec is not None and terms.dsheen is not None
    # d(prediction_c)/d(angle j), (C, 2, K, P), zero where an observation is not used (the weights are 0/1,
    # so the products below need them once); d/d(albedo_c) = shade in channel c alone.  The reductions
    # are einsums: fused products and sums, no temporaries the size of the Jacobian.
    jac = rho.T[:, None, None, :] * terms.dshade[None]
    jac += terms.dspec[None]
    jac += colour[:, None, None, :] * terms.dsheen[None]
    jac *= wf
    shade = terms.shade
    a00 = np.einsum("ckp,ckp->p", jac[:, 0], jac[:, 0])
    a01 = np.einsum("ckp,ckp->p", jac[:, 0], jac[:, 1])
    a11 = np.einsum("ckp,ckp->p", jac[:, 1], jac[:, 1])
    cross = np.einsum("cakp,kp->cap", jac, shade)  # (C, 2, P): normal × albedo blocks
    d = np.einsum("kp,kp->p", wf * shade, shade)
    bn = np.stack([np.einsum("ckp,ckp->p", jac[:, j], residual) for j in (0, 1)])  # (2, P)
    br = np.einsum("kp,ckp->cp", shade, residual)  # (C, P)
    damping = 1e-6 * np.maximum(a00 + a11 + C * d, 1e-12)  # keeps a flat direction from an endless step
    a00, a11, d = a00 + damping, a11 + damping, d + damping
    # The albedo block is d·I: eliminate it (Schur complement), solve the 2×2, back-substitute.
    m00 = a00 - (cross[:, 0] ** 2).sum(axis=0) / d
    m01 = a01 - (cross[:, 0] * cross[:, 1]).sum(axis=0) / d
    m11 = a11 - (cross[:, 1] ** 2).sum(axis=0) / d
    g0 = bn[0] - (cross[:, 0] * br).sum(axis=0) / d
    g1 = bn[1] - (cross[:, 1] * br).sum(axis=0) / d
    det = m00 * m11 - m01 * m01
    solvable = enough & (det > 1e-12 * np.maximum(m00 * m11, 1e-30))
    det = np.where(solvable, det, 1.0)
    turn = np.stack([(m11 * g0 - m01 * g1) / det, (m00 * g1 - m01 * g0) / det])
    albedo_step = (br - cross[:, 0] * turn[0] - cross[:, 1] * turn[1]) / d  # (C, P)
    size = np.hypot(turn[0], turn[1])
    cap = np.minimum(1.0, _MAX_TURN / np.maximum(size, 1e-12))  # at most ~11° a step
    turn *= cap
    albedo_step *= cap
    turn[:, ~solvable] = 0.0
    albedo_step[:, ~solvable] = 0.0
    return turn, albedo_step.T, cost, w, solvable


def _gauss_newton(ob, n, rho, lobes, good, *, iterations, tolerance):
    """Gauss–Newton on the pixels in ``good`` (see the module); n and rho updated in place."""
    active = np.flatnonzero(good)
    for _ in range(int(iterations)):
        if active.size == 0:
            break
        everyone = active.size == n.shape[0]
        o = ob if everyone else ob.take(active)
        lb = lobes if everyone else lobes.take(active)
        na, ra = n[active], rho[active]
        terms = evaluate(lb, na, o.lights, o.half, normal=True)
        turn, albedo_step, cost, w, solvable = _step(o, terms, ra, lb.colour.astype(ra.dtype))
        assert terms.e1 is not None and terms.e2 is not None
        moved = np.zeros(active.size, bool)
        length = np.zeros(active.size)
        pending = np.flatnonzero(solvable)
        for scale in _BACKTRACK:
            if pending.size == 0:
                break
            whole = pending.size == active.size  # (the first try, usually: no copies)
            sub = o if whole else o.take(pending)
            lt = lb if whole else lb.take(pending)
            wp = w if whole else w[:, pending]
            step = turn[:, pending]
            trial_n = unit(na[pending] + scale * (step[0, :, None] * terms.e1[pending]
                                                  + step[1, :, None] * terms.e2[pending]))
            trial_rho = np.maximum(ra[pending] + scale * albedo_step[pending], 0.0)
            trial = evaluate(lt, trial_n, sub.lights, sub.half)
            residual = sub.planes - _predict(trial, trial_rho, lt.colour.astype(trial_rho.dtype))
            residual *= wp
            better = np.einsum("ckp,ckp->p", residual, residual) < cost[pending]
            chosen = pending[better]
            na[chosen], ra[chosen] = trial_n[better], trial_rho[better]
            moved[chosen] = True
            length[chosen] = scale * np.hypot(step[0, better], step[1, better])
            pending = pending[~better]
        n[active], rho[active] = na, ra
        # A pixel whose step failed would take the same step again; one whose step was tiny has converged.
        active = active[moved & (length > tolerance)]


def solve_pixels(ob: Observations, n: np.ndarray, rho: np.ndarray, lobes: Lobes, *, iterations: int,
                 search: float = 0.0, starts=(), tolerance: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """Normals (P, 3) and albedo (P, C) re-solved under fixed lobes: the cap search, then Gauss–Newton.

    ``starts``: other starting normals (P, 3), each pixel starting from whichever of them, the normal
    given and its cap explains it best.  Pixels with a non-finite normal or albedo come back NaN; pixels
    with fewer than three usable observations as they were.  ``tolerance``: a pixel stops when its
    normal's step is below it (radians; 1e-5 is 0.0006°).
    """
    dtype = ob.planes.dtype
    n = np.asarray(n, dtype).copy()
    rho = np.asarray(rho, dtype).copy()
    good = np.isfinite(n).all(axis=1) & np.isfinite(rho).all(axis=1)
    n[~good] = (0.0, 0.0, 1.0)
    rho[~good] = 0.0
    # The per-pixel cost has several minima where a highlight is strong (a normal that puts the highlight
    # under another light explains the data nearly as well): start from the best of a cap of normals
    # around the one given, each with its least-squares albedo for the lobes' prediction at it.
    if search > 0 or len(starts):
        n, rho = (v.astype(dtype) for v in _search(ob, n, rho, lobes, search, starts))
    _gauss_newton(ob, n, rho, lobes, good, iterations=iterations, tolerance=tolerance)
    n[~good] = np.nan
    rho[~good] = np.nan
    return n, rho


def noise_scale(rms: np.ndarray) -> float:
    """The RMS residual of a pixel that the model explains (its noise), from pixels' RMS residuals.

    The median is that only while most pixels are explained; under a highlight that outshines a dark
    fabric's diffuse light most start in another minimum.  The lowest decile is still among the
    explained ones then, and for a chi-like spread of ~20 observations it sits at ~0.78 of the median:
    ``1.9 × decile`` is the usual 1.4826 × median when most pixels are explained.
    """
    return 1.9 * float(np.percentile(rms, 10)) if rms.size else 0.0


def solve_stuck(ob: Observations, n: np.ndarray, rho: np.ndarray, lobes: Lobes, *, iterations: int,
                search: float = 32.0, threshold: float = 2.0, also=None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`solve_pixels` from where each pixel is, then the cap search only where that leaves a pixel
    caught in another minimum: its RMS residual beyond ``threshold`` times :func:`noise_scale`.

    Most pixels converge from where they are, and a pixel's cost only has other minima where a strong
    lobe moves between lights; searching every pixel's cap (49 starts) costs some 25 solves.  ``also``,
    another start (normals, albedo) — e.g. photometric stereo's, which lobes fitted since have not bent —
    is solved from too, each pixel keeping whichever explains it better, and the search is made around
    it (a pixel caught in another minimum is often further from the truth than where it started).
    """

    def rms_of(sub, normals, albedo, part):
        per_pixel, used = residuals(sub, normals, albedo, part)
        return np.sqrt(per_pixel / np.maximum(used, 1)), used

    n1, rho1 = solve_pixels(ob, n, rho, lobes, iterations=iterations)
    rms, used = rms_of(ob, n1, rho1, lobes)
    if also is not None:
        n2, rho2 = solve_pixels(ob, also[0], also[1], lobes, iterations=iterations)
        rms2, used2 = rms_of(ob, n2, rho2, lobes)
        better = (used2 > 0) & ((rms2 < rms) | (used == 0))
        n1[better], rho1[better], rms[better], used[better] = n2[better], rho2[better], rms2[better], used2[better]
    stuck = np.flatnonzero((used > 0) & (rms > threshold * noise_scale(rms[used > 0])))
    if stuck.size:
        sub = ob.take(stuck)
        part = lobes.take(stuck)
        start_n, start_rho = (n, rho) if also is None else also
        again, albedo = solve_pixels(sub, start_n[stuck], start_rho[stuck], part, iterations=iterations,
                                     search=search)
        keep = rms_of(sub, again, albedo, part)[0] < rms[stuck]
        n1[stuck[keep]], rho1[stuck[keep]] = again[keep], albedo[keep]
    return n1, rho1


def refine_normals(
    observations: np.ndarray,
    lights: np.ndarray,
    normals: np.ndarray,
    albedo: np.ndarray,
    fit: ShadingFit,
    *,
    saturation: float | None = None,
    min_shading: float = 0.05,
    search: float = 32.0,
    iterations: int = 4,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel normals and albedo re-solved with a fit's lobes in the model (the lobes held fixed).

    Photometric stereo explains a highlight or a sheen by tilting the normal toward the light that shows
    it; with the lobes predicted, each pixel's normal (two tangent angles) and albedo (per channel) are
    fitted to ``ρ max(0, l·n) + [l·n > 0] (s B + c S)`` (the package's model) by Gauss–Newton, each pixel
    accepting only steps that lower its own residual.  Where a highlight is strong the cost has several
    minima, so each pixel starts from the best of a cap of normals within ``search`` degrees of the one
    given (each with its least-squares albedo).

    Parameters
    ----------
    observations : ndarray, shape (K, P) or (K, P, C)
        Linear intensities divided by each light's intensity.
    lights : ndarray, shape (K, 3) or (K, P, 3)
        Unit vectors toward the lights.
    normals : ndarray, shape (P, 3)
        Starting normals (e.g. photometric stereo's); NaN rows are left NaN.
    albedo : ndarray, shape (P,) or (P, C)
    fit : ShadingFit
        The lobes (e.g. :func:`~selvedge.capture.material.fit_shading`'s with ``joint=True``).
    saturation, min_shading
        As in :func:`~selvedge.capture.material.fit_shading`.
    search : float
        Half-angle in degrees of the cap of starting normals (0: start from the normals given).
    iterations : int
        Gauss–Newton iterations at most (a pixel stops earlier once its steps are below 1e-6 rad).

    Returns
    -------
    normals : ndarray, shape (P, 3)
    albedo : ndarray, shape (P, C)

    Raises
    ------
    ValueError
        Shapes that disagree (the message names them).
    """
    obs, L, n, rho = pixel_inputs(observations, lights, normals, albedo)
    ob = Observations.build(obs, L, saturation=saturation, min_shading=min_shading)
    n, rho = solve_pixels(ob, n, rho, Lobes.of(fit, obs.shape[2]), iterations=iterations, search=search)
    return n.astype(np.float64), rho.astype(np.float64)


def predicted_starts(n: np.ndarray, rho: np.ndarray, sample: np.ndarray, solved: np.ndarray, *,
                     neighbours: int = 1, position: np.ndarray | None = None) -> np.ndarray:
    """Starting normals (P, 3) for every pixel: its own normal turned as the lobes turned its look-alikes'.

    The lobes bend photometric stereo's normals (``n``) by what they add under each light, so by an
    amount that depends on the normal and on the albedo they are added to: two pixels with similar
    normals and albedo are bent alike.  Given the pixels ``sample`` (indices into the P pixels) solved
    robustly under the lobes (``solved``, (S, 3)), every pixel is turned by the mean correction of its
    ``neighbours`` nearest sampled pixels in (n_x, n_y, 0.3 log luminance[, position]) — for near lights,
    whose directions change across the frame, ``position`` (P, 2) in units of the frame counts too.  The
    nearest one alone predicts best (an average blurs corrections that change quickly with the normal).
    On a twill whose highlight bends the normals by 12°, the starts come within about 1° of the truth
    (median 0.3°) and Gauss–Newton converges from them in two steps, where from photometric stereo's a
    third of the pixels fall into another minimum.
    """
    from scipy.spatial import cKDTree

    C = rho.shape[1]
    weights = np.array([0.2126, 0.7152, 0.0722]) if C == 3 else np.full(C, 1.0 / C)
    columns = [n[:, 0], n[:, 1], 0.3 * np.log(np.maximum(np.nan_to_num(rho) @ weights, 1e-4))]
    if position is not None:
        columns += [position[:, 0], position[:, 1]]
    features = np.column_stack(columns)
    good = np.isfinite(features).all(axis=1)
    usable = good[sample] & np.isfinite(solved).all(axis=1)
    if usable.sum() < int(neighbours):
        return n
    sample, solved = sample[usable], solved[usable]
    correction = solved.astype(np.float64) - n[sample]
    _, nearest = cKDTree(features[sample]).query(np.where(good[:, None], features, 0.0), k=int(neighbours))
    start = unit(n + correction[nearest.reshape(n.shape[0], -1)].mean(axis=1))
    return np.where(good[:, None], start, n)


def refine_capture_normals(spec, maps_dir, fit: ShadingFit, *, srgb: bool, chunk: int = 8192,
                           solved: dict | None = None) -> np.ndarray:
    """Every pixel's normal re-solved under the capture's fitted lobes (:func:`refine_normals` on a capture folder).

    The photographs are linearised as :func:`~selvedge.capture.material.fit_capture` does; returns
    (H, W, 3) unit normals, NaN where ``normal.png`` has none (and the stored normals wherever a pixel has
    too few usable observations).  A matte fit (no lobe) returns the stored normals: they are the model's.

    Each pixel starts from the better of its stored normal and :func:`predicted_starts`' (the stored one
    turned as the lobes turned similar pixels'), and takes Gauss–Newton steps; pixels the model then still
    leaves far off (a normal caught in another minimum) search the cap around the stored normal.  Solved
    in float32, ``chunk`` pixels at a time (arrays that stay in the processor's cache: a step costs a
    third as much per pixel as on the whole image at once); the normals' accuracy (hundredths of a degree)
    is far above float32's resolution.

    Parameters
    ----------
    spec, maps_dir, srgb
        As for :func:`~selvedge.capture.material.fit_capture`.
    fit : ShadingFit
        The lobes.
    chunk : int
        Pixels solved at a time.
    solved : dict, optional
        ``fit_capture(..., full_output=True)``'s pixels — ``index`` (S,) in the flattened image and their
        jointly solved ``normals`` (S, 3) — for the predicted starts; without it a regular sample of 4,000
        pixels is solved here first.
    """
    observations, directions, normals, rho, index, (rows, cols) = capture_pixels(
        spec, maps_dir, srgb=srgb, max_pixels=None, dtype=np.float32)
    refined = np.full((rows * cols, 3), np.nan)
    lobes = Lobes.of(fit, observations.shape[2])
    if not (lobes.specular or lobes.sheen):  # no lobe: photometric stereo's normals are the model's
        refined[index] = normals
        return refined.reshape(rows, cols, 3)
    near = directions.ndim == 3

    def pixels(part):  # the solvers' form of some of the pixels (one chunk at a time: memory stays bounded)
        return Observations.build(observations[:, part], directions[:, part] if near else directions,
                                  saturation=None, min_shading=0.05, dtype=np.float32)

    P = index.size
    if solved is not None and len(solved.get("index", ())):
        at = np.searchsorted(index, np.asarray(solved["index"]))
        ok = (at < P) & (index[np.minimum(at, P - 1)] == np.asarray(solved["index"]))
        sample, sample_normals = at[ok], np.asarray(solved["normals"])[ok]
    else:
        sample = np.linspace(0, P - 1, min(P, 4000)).round().astype(np.int64)
        sample_normals, _ = solve_stuck(pixels(sample), normals[sample], rho[sample], lobes, iterations=4)
    position = None
    if near:  # the bend depends on where the pixel is
        position = np.column_stack([index // cols / max(rows, cols), index % cols / max(rows, cols)])
    start = predicted_starts(normals, rho, sample, sample_normals, position=position)
    result = np.empty((P, 3), np.float32)
    rms = np.zeros(P)
    used = np.zeros(P)
    for begin in range(0, P, int(chunk)):
        part = np.arange(begin, min(begin + int(chunk), P))
        ob = pixels(part)
        n, albedo = solve_pixels(ob, normals[part], rho[part], lobes, iterations=3, starts=(start[part],),
                                 tolerance=_STORED_TOLERANCE)
        per_pixel, used[part] = residuals(ob, n, albedo, lobes)
        rms[part] = np.sqrt(per_pixel / np.maximum(used[part], 1))
        result[part] = n
    limit = 2.0 * noise_scale(rms[used > 0])
    # Pixels still far off start again from the best of their neighbours' solved normals (the surface is
    # continuous: most neighbours converged), the stored normal and the cap around it; those that still
    # explain their photographs badly then try again from their neighbours' (some just fixed) and a cap
    # twice as wide (a steep facet whose photometric-stereo normal is bent by more than 30°).
    stuck = np.flatnonzero((used > 0) & (rms > limit))
    for search in (32.0, 64.0):
        flat = np.full((rows * cols, 3), np.nan, np.float32)
        flat[index] = result
        image = np.pad(flat.reshape(rows, cols, 3), ((1, 1), (1, 1), (0, 0)), constant_values=np.nan)
        for begin in range(0, stuck.size, int(chunk)):
            part = stuck[begin:begin + int(chunk)]
            r, c = np.divmod(index[part], cols)
            around = [image[r + 1 + dr, c + 1 + dc] for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]
            ob = pixels(part)
            again, albedo = solve_pixels(ob, normals[part], rho[part], lobes, iterations=4, search=search,
                                         starts=around, tolerance=_STORED_TOLERANCE)
            per_pixel, count = residuals(ob, again, albedo, lobes)
            # The search's result where it explains the pixel better than the first solve did.
            again_rms = np.sqrt(per_pixel / np.maximum(count, 1))
            better = again_rms < rms[part]
            result[part[better]], rms[part[better]] = again[better], again_rms[better]
        stuck = stuck[rms[stuck] > limit]
    refined[index] = result
    return refined.reshape(rows, cols, 3)
