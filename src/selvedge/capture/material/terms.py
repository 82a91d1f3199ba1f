"""The lobes as the solvers evaluate them: many normals at once, with analytic derivatives.

:func:`evaluate` gives, for unit normals n (P, 3) under K lights, the fit's specular term ``s B`` and
unit-colour sheen term ``S`` (K, P) of :mod:`selvedge.capture.material`'s model — the same functions as
:func:`~selvedge.capture.material.lobes.specular_lobe` and
:func:`~selvedge.capture.material.lobes.charlie_sheen` — and, on request, their derivatives with
respect to the normal's two tangent angles and to the lobes' shape parameters.  The solvers used finite
differences before: one more evaluation per unknown, and steps whose truncation error set their floor.

Two choices keep it fast on a swatch's whole image:

* The powers (``(n·h)^e`` and the sheen's ``sin²θ_h^(1/2r²)``) are taken as ``exp(e log x)`` in float32,
  whose exp and log NumPy vectorises (float64's are an order of magnitude slower); their relative error,
  ~1e-6, is far below any photograph's noise.  Everything else stays in the caller's dtype.
* The parameters may be scalars or one value per pixel (arrays of shape (P,)), so the shape search
  evaluates every candidate shape in one call, its pixels repeated once per shape.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from selvedge.capture.material.lobes import _SIN2_FLOOR, _SPEC_FLOOR, ShadingFit

#: The view direction of the orthographic camera.
VIEW = np.array([0.0, 0.0, 1.0])


def unit(vectors: np.ndarray) -> np.ndarray:
    """Vectors (..., 3) scaled to unit length (zero vectors stay near zero)."""
    if vectors.ndim == 2:
        length = np.sqrt(_pdot(vectors, vectors))  # (np.linalg.norm is several times slower)
    else:
        length = np.sqrt(np.einsum("...c,...c->...", vectors, vectors))
    return vectors / np.maximum(length, 1e-12)[..., None]


def dots(directions: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``d·v`` (K, P) for directions (K, 3) shared by the pixels, or (K, P, 3) per pixel, and vectors (P, 3)."""
    if directions.ndim == 2:
        return directions @ vectors.T
    return np.einsum("kpc,pc->kp", directions, vectors)


def _pdot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot products (P,) of (P, 3) arrays (v may be one (3,) vector); by columns, which is several
    times faster than einsum or a sum over the last axis."""
    if v.ndim == 1:
        return u @ v
    return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (P, 3) orthogonal to unit normals n (P, 3) and to each other: e1 = n × x̂ (n × ŷ
    where n is near x̂), e2 = n × e1, written out by components (np.cross is several times slower)."""
    x, y, z = n[:, 0], n[:, 1], n[:, 2]
    use_x = np.abs(x) < 0.9
    e1 = np.empty_like(n)
    e1[:, 0] = np.where(use_x, 0.0, -z)
    e1[:, 1] = np.where(use_x, z, 0.0)
    e1[:, 2] = np.where(use_x, -y, x)
    e1 /= np.maximum(np.sqrt(_pdot(e1, e1)), 1e-12)[:, None]
    e2 = np.empty_like(n)
    e2[:, 0] = y * e1[:, 2] - z * e1[:, 1]
    e2[:, 1] = z * e1[:, 0] - x * e1[:, 2]
    e2[:, 2] = x * e1[:, 1] - y * e1[:, 0]
    return e1, e2


def _log(x: np.ndarray, fast: bool) -> np.ndarray:
    """``log x`` in float32 when ``fast`` (see the module), in x's dtype either way."""
    return np.log(x.astype(np.float32, copy=False)).astype(x.dtype, copy=False) if fast else np.log(x)


def _power(log_base: np.ndarray, exponent, fast: bool) -> np.ndarray:
    """``exp(exponent · log_base)``, in float32 when ``fast``, returned in log_base's dtype."""
    if not fast:
        return np.exp(exponent * log_base)
    value = np.exp(np.asarray(exponent, np.float32) * log_base.astype(np.float32, copy=False))
    return value.astype(log_base.dtype, copy=False)


@dataclass(frozen=True)
class Lobes:
    """A fit's lobes in the solvers' form: each parameter a scalar, or one value per pixel (shape (P,)).

    ``colour`` is (C, 1) or (C, P), the sheen colour per channel of the observations (their mean for grey
    photographs).  ``specular``, ``sheen`` and ``anisotropic`` say which terms exist; a zero weight or
    strength evaluates as the term's absence (an isotropic shape is the anisotropic formula at a = 0).
    """

    weight: np.ndarray | float
    shininess: np.ndarray | float
    strength: np.ndarray | float
    angle: np.ndarray | float
    colour: np.ndarray
    roughness: np.ndarray | float
    specular: bool
    sheen: bool
    anisotropic: bool
    per_pixel: bool = field(default=False)

    @classmethod
    def of(cls, fit: ShadingFit, channels: int) -> Lobes:
        """The lobes of a :class:`ShadingFit` for observations with ``channels`` channels."""
        has_spec = fit.specular > 0 and fit.shininess is not None
        has_sheen = fit.sheen_roughness is not None and max(fit.sheen_colour) > 0
        colour = np.asarray(fit.sheen_colour, np.float64)
        colour = colour[:channels] if channels == 3 else np.full(channels, float(colour.mean()))
        return cls(
            weight=np.float64(fit.specular if has_spec else 0.0),
            shininess=np.float64(fit.shininess if has_spec else 1.0),
            strength=np.float64(fit.anisotropy if has_spec else 0.0),
            angle=np.float64(fit.anisotropy_angle or 0.0),
            colour=colour[:, None],
            roughness=np.float64(fit.sheen_roughness if has_sheen else 1.0),
            specular=has_spec, sheen=has_sheen, anisotropic=has_spec and fit.anisotropy > 0)

    @classmethod
    def stack(cls, sets: list[Lobes], repeat: int) -> Lobes:
        """Several scalar sets as one per-pixel set: set i on pixels ``i·repeat … (i+1)·repeat − 1``."""

        def tile(values):
            return np.repeat(np.asarray(values, np.float64), repeat, axis=-1)

        return cls(
            weight=tile([s.weight for s in sets]), shininess=tile([s.shininess for s in sets]),
            strength=tile([s.strength for s in sets]), angle=tile([s.angle for s in sets]),
            colour=tile(np.concatenate([s.colour for s in sets], axis=1)),
            roughness=tile([s.roughness for s in sets]),
            specular=any(s.specular for s in sets), sheen=any(s.sheen for s in sets),
            anisotropic=any(s.anisotropic for s in sets), per_pixel=True)

    def take(self, index: np.ndarray) -> Lobes:
        """The lobes of a subset of the pixels (a no-op for shared parameters)."""
        if not self.per_pixel:
            return self
        def at(values):
            return np.asarray(values)[index]

        return replace(self, weight=at(self.weight), shininess=at(self.shininess), strength=at(self.strength),
                       angle=at(self.angle), colour=self.colour[:, index], roughness=at(self.roughness))


@dataclass
class Terms:
    """What :func:`evaluate` computes at normals n (P, 3) under K lights; (K, P) arrays unless noted.

    nl : l·n.  shade : max(0, l·n).  spec : the specular term s·B (0 where l·n <= 0).  sheen : S, the sheen
    of unit colour.  With ``normal=True``: e1, e2 (P, 3) the tangent directions and dshade, dspec, dsheen
    (2, K, P) the derivatives along them (for n' = normalise(n + a e1 + b e2) at a = b = 0).  With
    ``shape=True``: lobe (B, unit weight) and the derivatives of s·B by log m, strength and angle (degrees)
    and of S by the sheen roughness.
    """

    nl: np.ndarray
    shade: np.ndarray
    spec: np.ndarray
    sheen: np.ndarray
    e1: np.ndarray | None = None
    e2: np.ndarray | None = None
    dshade: np.ndarray | None = None
    dspec: np.ndarray | None = None
    dsheen: np.ndarray | None = None
    lobe: np.ndarray | None = None
    dspec_log_m: np.ndarray | None = None
    dspec_strength: np.ndarray | None = None
    dspec_angle: np.ndarray | None = None
    dsheen_roughness: np.ndarray | None = None


def _exponent_rates(m, a):
    """m_t (the power along t) and its derivatives by m and by a, elementwise (the package's model)."""
    alpha = np.sqrt(2.0 / (m + 2.0))
    alpha_t = alpha + (1.0 - alpha) * a * a
    m_t = 2.0 / (alpha_t * alpha_t) - 2.0
    positive = m_t > 0
    rate = -4.0 / alpha_t**3
    dm_t_dm = np.where(positive, rate * (1.0 - a * a) * (-alpha / (2.0 * (m + 2.0))), 0.0)
    dm_t_da = np.where(positive, rate * (1.0 - alpha) * 2.0 * a, 0.0)
    return np.maximum(m_t, 0.0), dm_t_dm, dm_t_da


def evaluate(lobes: Lobes, n: np.ndarray, lights: np.ndarray, half: np.ndarray, *, normal: bool = False,
             shape: bool = False, fast: bool = True) -> Terms:
    """The lobes' terms at unit normals n (P, 3), optionally with derivatives (see :class:`Terms`).

    ``lights`` and ``half`` are unit light and half vectors, (K, 3) or (K, P, 3), in the normals' dtype.
    ``fast``: the powers in float32 (see the module); False computes them in the normals' dtype.

    Each derivative along a tangent direction e is a few (K, P) products: the factors that do not
    depend on e are formed once, and masks multiply rather than select (``np.where`` on large arrays
    costs several products).
    """
    dtype = n.dtype
    nl = dots(lights, n)
    nh = dots(half, n)
    lit = nl > 0
    shade = np.maximum(nl, 0.0)
    zeros = np.zeros_like(nl)
    terms = Terms(nl=nl, shade=shade, spec=zeros, sheen=zeros)
    K, P = nl.shape
    if normal:
        e1, e2 = tangent_basis(n)
        basis = (e1, e2)
        he = [dots(half, e) for e in basis]
        terms.e1, terms.e2 = e1, e2
        terms.dshade = np.empty((2, K, P), dtype)
        for j, e in enumerate(basis):
            np.multiply(dots(lights, e), lit, out=terms.dshade[j])
        terms.dspec = np.zeros((2, K, P), dtype)
        terms.dsheen = np.zeros((2, K, P), dtype)
    if shape:
        terms.lobe = terms.dspec_log_m = terms.dspec_strength = terms.dspec_angle = zeros
        terms.dsheen_roughness = zeros
    if lobes.specular:
        m = np.asarray(lobes.shininess, dtype)
        s = np.asarray(lobes.weight, dtype)
        floor = np.power(_SPEC_FLOOR, 1.0 / np.maximum(m, 1e-6)).astype(dtype)
        base = np.maximum(nh, floor)
        log_base = _log(base, fast)
        if lobes.anisotropic:
            a = np.asarray(lobes.strength, dtype)
            m_t, dm_t_dm, dm_t_da = _exponent_rates(m, a)
            theta = np.radians(np.asarray(lobes.angle, dtype))
            t = np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], axis=-1)  # (3,) or (P, 3)
            nt = _pdot(n, t)  # (P,)
            projected = t - nt[:, None] * n  # t projected onto the tangent plane
            length = np.maximum(np.sqrt(_pdot(projected, projected)), 1e-12)
            tangent = projected / length[:, None]
            u = dots(half, tangent)
            across = np.maximum(1.0 - nh * nh, 1e-12)  # (h·t)² + (h·b)²
            inside = across > 1e-12
            ratio = u * u / across
            free = inside & (ratio < 1.0)  # where the share moves with the normal (not clipped at 1)
            share = np.minimum(ratio, 1.0)
            if not inside.all():  # h along n: no direction in the tangent plane, the mean power
                share[~inside] = 0.5
            spread = m_t - m
            exponent = m + spread * share
        else:
            exponent = m
        lobe = _power(log_base, exponent, fast) * ((nh > floor) & lit)
        spec = s * lobe
        terms.spec = spec
        if normal:
            assert terms.dspec is not None
            # d log B = e d(n·h) / (n·h) + (m_t − m) log(n·h) d(share), share = u² / (1 − (n·h)²) with
            # u = h·t̂, t̂ the normalised projection of t: du = (−(e·t)(n·h) − (n·t) d(n·h) + u (n·t)(t̂·e)) / |t̃|.
            along = spec * exponent / base  # the factor of d(n·h)
            if lobes.anisotropic:
                q = spec * spread * log_base * free
                p1 = q * 2.0 * u / (across * length)
                along = along + q * 2.0 * u * u * nh / (across * across) - p1 * nt
                by_et = -p1 * nh
                by_te = p1 * u * nt
            for j, e in enumerate(basis):
                rate = np.multiply(along, he[j], out=terms.dspec[j])
                if lobes.anisotropic:
                    rate += by_et * _pdot(e, t)
                    rate += by_te * _pdot(tangent, e)
        if shape:
            terms.lobe = lobe
            if lobes.anisotropic:
                terms.dspec_log_m = spec * log_base * m * ((1.0 - share) + share * dm_t_dm)
                terms.dspec_strength = spec * log_base * share * dm_t_da
                scale = math.pi / 180.0
                dt = np.stack([-np.sin(theta), np.cos(theta), np.zeros_like(theta)], axis=-1) * scale
                moved = dt - _pdot(n, dt)[:, None] * n
                du = (dots(half, moved) - u * _pdot(tangent, moved)) / length
                terms.dspec_angle = spec * log_base * spread * (2.0 * u * du / across * free)
            else:
                terms.dspec_log_m = spec * log_base * m
    if lobes.sheen:
        r = np.asarray(lobes.roughness, dtype)
        inv = 1.0 / (r * r)
        raw = 1.0 - nh * nh
        sin2 = np.maximum(raw, _SIN2_FLOOR)
        log_sin2 = _log(sin2, fast)
        distribution = (2.0 + inv) * _power(log_sin2, 0.5 * inv, fast) * (0.5 / math.pi)
        nv = np.minimum(np.maximum(n[:, 2], 1e-4), 1.0)
        visibility = 1.0 / (4.0 * (shade + nv - shade * nv))
        sheen = math.pi * distribution * visibility * shade
        terms.sheen = sheen
        if normal:
            assert terms.dsheen is not None and terms.dshade is not None
            # dS = π (dD V nl + D dV nl + D V dnl), dD = D (1/r²) (−(n·h) d(n·h)) / sin²θh above the floor,
            # dV = −4 V² (dnl (1 − nv) + dnv (1 − nl)).
            by_nh = sheen * inv * (-nh) / sin2 * (raw > _SIN2_FLOOR)
            pull = -4.0 * math.pi * distribution * visibility * visibility * shade
            by_nl = pull * (1.0 - nv) + math.pi * distribution * visibility
            by_nv = pull * (1.0 - shade)
            moving_v = (n[:, 2] > 1e-4) & (n[:, 2] < 1.0)
            for j, e in enumerate(basis):
                rate = np.multiply(by_nh, he[j], out=terms.dsheen[j])
                rate += by_nl * terms.dshade[j]
                rate += by_nv * (e[:, 2] * moving_v)
        if shape:
            terms.dsheen_roughness = sheen * (1.0 / (2.0 + inv) + 0.5 * log_sin2) * (-2.0 / (r * r * r))
    return terms
