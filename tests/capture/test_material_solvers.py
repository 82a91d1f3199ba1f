"""The shading fit's solver pieces (selvedge.capture.material.terms, .refine, .joint) against direct
computations: analytic derivatives against finite differences, closed-form eliminations against dense
solves, the batched shape evaluation against one shape at a time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from selvedge.capture.material import ShadingFit, charlie_sheen, specular_lobe
from selvedge.capture.material.joint import _block_inverse
from selvedge.capture.material.pixels import Observations
from selvedge.capture.material.refine import _step, predicted_starts, residuals, solve_pixels, solve_stuck
from selvedge.capture.material.terms import Lobes, evaluate, unit
from selvedge.synth import default_lights, make_surface, render

LIGHTS = unit(np.asarray(default_lights(8), np.float64))
HALF = unit(LIGHTS + [0.0, 0.0, 1.0])


def _fit(**changes) -> ShadingFit:
    values = dict(specular=0.3, shininess=60.0, roughness=None, anisotropy=0.7, anisotropy_angle=30.0,
                  sheen_colour=(0.5, 0.4, 0.3), sheen_roughness=0.6, pixels=0, observations=0, rms_lambert=0.0,
                  rms=0.0)
    return ShadingFit(**{**values, **changes})


def _normals(count=400, seed=1):
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(count, 3))
    n[:, 2] = np.abs(n[:, 2]) * 2 + 0.5
    return unit(n)


@pytest.mark.parametrize("anisotropy", [0.0, 0.7])
def test_terms_are_the_reference_lobes(anisotropy):
    n = _normals()
    fit = _fit(anisotropy=anisotropy, anisotropy_angle=30.0 if anisotropy else None)
    terms = evaluate(Lobes.of(fit, 3), n, LIGHTS, HALF, fast=False)
    nl = LIGHTS @ n.T
    lobe = specular_lobe(n[None], HALF[:, None], shininess=60.0, anisotropy=anisotropy, anisotropy_angle=30.0)
    assert np.allclose(terms.spec, np.where(nl > 0, 0.3 * lobe, 0.0), rtol=1e-12, atol=1e-15)
    assert np.allclose(terms.sheen, charlie_sheen(HALF @ n.T, nl, n[:, 2][None], roughness=0.6), rtol=1e-12)
    # float32 powers: within a few parts in a million of the reference
    fast = evaluate(Lobes.of(fit, 3), n, LIGHTS, HALF)
    assert np.abs(fast.spec - terms.spec).max() < 1e-5 * terms.spec.max()


@pytest.mark.parametrize("anisotropy", [0.0, 0.7])
def test_analytic_derivatives_match_central_differences(anisotropy):
    n = _normals()
    fit = _fit(anisotropy=anisotropy, anisotropy_angle=30.0 if anisotropy else None)
    lobes = Lobes.of(fit, 3)
    terms = evaluate(lobes, n, LIGHTS, HALF, normal=True, shape=True, fast=False)
    eps = 1e-6
    for j, e in enumerate((terms.e1, terms.e2)):
        plus = evaluate(lobes, unit(n + eps * e), LIGHTS, HALF, fast=False)
        minus = evaluate(lobes, unit(n - eps * e), LIGHTS, HALF, fast=False)
        for name, rate in (("shade", terms.dshade), ("spec", terms.dspec), ("sheen", terms.dsheen)):
            numeric = (getattr(plus, name) - getattr(minus, name)) / (2 * eps)
            assert np.abs(numeric - rate[j]).max() < 1e-6 * max(np.abs(numeric).max(), 1e-12), (name, j)

    def at(change):
        return evaluate(Lobes.of(_fit(**{**fit.__dict__, **change}), 3), n, LIGHTS, HALF, fast=False)

    shape_rates = [("spec", lambda s: dict(shininess=60.0 * math.exp(s)), terms.dspec_log_m),
                   ("sheen", lambda s: dict(sheen_roughness=0.6 + s), terms.dsheen_roughness)]
    if anisotropy:
        shape_rates += [("spec", lambda s: dict(anisotropy=anisotropy + s), terms.dspec_strength),
                        ("spec", lambda s: dict(anisotropy_angle=30.0 + s), terms.dspec_angle)]
    eps = 1e-5
    for name, change, rate in shape_rates:
        numeric = (getattr(at(change(eps)), name) - getattr(at(change(-eps)), name)) / (2 * eps)
        assert np.abs(numeric - rate).max() < 1e-5 * np.abs(numeric).max(), name


def test_batched_lobes_evaluate_as_each_set_alone():
    n = _normals(50)
    sets = [Lobes.of(_fit(), 3), Lobes.of(_fit(anisotropy=0.0, anisotropy_angle=None, shininess=20.0), 3),
            Lobes.of(_fit(specular=0.0, shininess=None), 3)]
    batch = evaluate(Lobes.stack(sets, 50), np.tile(n, (3, 1)), LIGHTS, HALF, normal=True, fast=False)
    for i, lobes in enumerate(sets):
        alone = evaluate(lobes, n, LIGHTS, HALF, normal=True, fast=False)
        part = slice(50 * i, 50 * (i + 1))
        assert np.allclose(batch.spec[:, part], alone.spec, rtol=1e-12, atol=1e-15)
        assert np.allclose(batch.dspec[:, :, part], alone.dspec, rtol=1e-10, atol=1e-13)
        assert np.allclose(batch.sheen[:, part] * lobes.colour[0, 0], alone.sheen * lobes.colour[0, 0])


def _observations(fit, count=300, noise=0.0, seed=3):
    n = _normals(count, seed)
    rho = np.random.default_rng(seed).uniform(0.2, 0.8, size=(count, 3))
    terms = evaluate(Lobes.of(fit, 3), n, LIGHTS, HALF, fast=False)
    colour = np.asarray(fit.sheen_colour)[:, None, None]
    planes = rho.T[:, None, :] * terms.shade[None] + terms.spec[None] + colour * terms.sheen[None]
    planes += noise * np.random.default_rng(seed + 1).normal(size=planes.shape)
    return np.moveaxis(planes, 0, 2), n, rho


def test_gauss_newton_step_is_the_dense_least_squares_step():
    fit = _fit()
    obs, n, rho = _observations(fit, count=60)
    ob = Observations.build(obs, LIGHTS, saturation=None, min_shading=0.05)
    start = unit(n + 0.05 * np.random.default_rng(0).normal(size=n.shape))
    lobes = Lobes.of(fit, 3)
    terms = evaluate(lobes, start, LIGHTS, HALF, normal=True, fast=False)
    turn, albedo_step, _, w, solvable = _step(ob, terms, rho, lobes.colour)
    for p in np.flatnonzero(solvable)[:20]:
        rows, target = [], []
        for c in range(3):
            for k in np.flatnonzero(w[:, p]):
                row = np.zeros(5)
                row[0] = rho[p, c] * terms.dshade[0, k, p] + terms.dspec[0, k, p] + lobes.colour[c, 0] * terms.dsheen[0, k, p]
                row[1] = rho[p, c] * terms.dshade[1, k, p] + terms.dspec[1, k, p] + lobes.colour[c, 0] * terms.dsheen[1, k, p]
                row[2 + c] = terms.shade[k, p]
                rows.append(row)
                predicted = rho[p, c] * terms.shade[k, p] + terms.spec[k, p] + lobes.colour[c, 0] * terms.sheen[k, p]
                target.append(ob.planes[c, k, p] - predicted)
        J = np.array(rows)
        A = J.T @ J
        A += 1e-6 * np.trace(A) * np.eye(5)  # the step's damping
        dense = np.linalg.solve(A, J.T @ np.array(target))
        cap = min(1.0, 0.2 / max(np.hypot(dense[0], dense[1]), 1e-12))
        assert np.allclose(turn[:, p], cap * dense[:2], rtol=1e-6, atol=1e-12)
        assert np.allclose(albedo_step[p], cap * dense[2:], rtol=1e-6, atol=1e-12)


def test_block_inverse_is_the_inverse():
    rng = np.random.default_rng(2)
    P, C = 7, 3
    J = rng.normal(size=(P, 24, 2))
    shade = rng.uniform(0.1, 1.0, size=(P, 8))
    cross = np.zeros((C, 2, P))
    d = (shade**2).sum(axis=1)
    blocks = np.zeros((P, 2 + C, 2 + C))
    for p in range(P):
        A = J[p].T @ J[p] + np.eye(2)
        B = rng.normal(size=(2, C)) * 0.3
        blocks[p, :2, :2], blocks[p, :2, 2:], blocks[p, 2:, :2] = A, B, B.T
        blocks[p, 2:, 2:] = d[p] * np.eye(C)
        cross[:, :, p] = B.T
    enough = np.ones(P, bool)
    enough[3] = False
    inv = _block_inverse(blocks[:, 0, 0], blocks[:, 0, 1], blocks[:, 1, 1], cross, d, enough)
    for p in range(P):
        expected = np.eye(2 + C) if p == 3 else np.linalg.inv(blocks[p])
        assert np.allclose(inv[p], expected, rtol=1e-10, atol=1e-12)


def test_solved_pixels_reach_the_rendered_normals_from_bent_ones():
    fit = _fit()
    obs, n, rho = _observations(fit, noise=0.0)
    ob = Observations.build(obs, LIGHTS, saturation=None, min_shading=0.05)
    bent = unit(n + 0.03 * np.random.default_rng(5).normal(size=n.shape))
    solved, albedo = solve_pixels(ob, bent, rho * 1.1, Lobes.of(fit, 3), iterations=8)
    error = np.degrees(np.arccos(np.clip(np.sum(solved * n, axis=1), -1.0, 1.0)))
    assert np.median(error) < 1e-3 and np.mean(error < 0.01) > 0.95
    per_pixel, used = residuals(ob, solved, albedo, Lobes.of(fit, 3))
    assert np.median(per_pixel / np.maximum(used, 1)) < 1e-12


def test_predicted_starts_are_closer_than_photometric_stereos():
    from selvedge.capture.solvers import solve_robust

    options = dict(specular=0.25, shininess=50.0, anisotropy=0.7, anisotropy_angle=30.0)
    surface = make_surface("twill", shape=(128, 128), seed=2)
    lights = default_lights()
    photos = render(surface, lights, noise=0.002, seed=5, **options)
    K = len(lights)
    solution = solve_robust(photos.reshape(K, -1, 3), lights)
    ob = Observations.build(photos.reshape(K, -1, 3), lights, saturation=None, min_shading=0.05, dtype=np.float32)
    fit = ShadingFit(specular=0.25, shininess=50.0, roughness=None, anisotropy=0.7, anisotropy_angle=30.0,
                     sheen_colour=(0.0, 0.0, 0.0), sheen_roughness=None, pixels=0, observations=0, rms_lambert=0.0,
                     rms=0.0)
    sample = np.linspace(0, solution.normals.shape[0] - 1, 4000).round().astype(np.int64)
    solved, _ = solve_stuck(ob.take(sample), solution.normals[sample], solution.albedo[sample], Lobes.of(fit, 3),
                            iterations=4)
    start = predicted_starts(solution.normals, solution.albedo, sample, solved)
    truth = surface.normal.reshape(-1, 3)

    def error(normals):
        return float(np.degrees(np.arccos(np.clip(np.sum(normals * truth, axis=1), -1, 1))).mean())

    assert error(solution.normals) > 8.0  # the highlight bends photometric stereo's normals
    assert error(start) < 0.25 * error(solution.normals)
