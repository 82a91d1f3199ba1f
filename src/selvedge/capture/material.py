"""Shading parameters beyond Lambert, fitted per sample: specular, anisotropy and sheen.

Photometric stereo explains each pixel as Lambertian, ``ρ max(0, l·n)``; a
fabric also has a specular highlight (fibres are glossy), a stretched highlight
along the floats of satins and twills, and a sheen at grazing angles (the
fuzz of fibre ends).  The viewer draws them with three.js's
``MeshPhysicalMaterial``; this module gives the lobes (the same functions the
synthetic renderer, :func:`selvedge.synth.render.render`, draws with) and
:func:`fit_shading`, which fits one set of their parameters per sample from
what the Lambertian model leaves in the photographs.

The model
---------
In the capture frame (x right, y up, z toward the camera), for a pixel with
unit normal n, albedo ρ, a light with unit direction l (toward it) and an
orthographic camera on v = (0, 0, 1), with h = normalise(l + v)::

    i = ρ max(0, l·n) + [l·n > 0] · (s · B(n, h) + c · S(n, l, h))

* **Specular** ``B = max(0, n·h)^e(h)`` — Blinn-Phong (white, weight s, power
  m, ``e = m``) when isotropic; with anisotropy the Ashikhmin–Shirley
  exponent ``e(h) = (m_t (h·t)² + m (h·b)²) / (1 − (n·h)²)``, t the
  anisotropy direction (angle θ in the image plane, counter-clockwise from
  +x, projected onto the tangent plane) and b = n × t.  The strength a is
  that of ``KHR_materials_anisotropy``: with the GGX roughness of the power,
  ``α = √(2 / (m + 2))`` (Walter et al. 2007), the roughness along t is
  ``α_t = α + (1 − α) a²`` and ``m_t = 2 / α_t² − 2``; a = 0 is exactly
  Blinn-Phong, larger a stretches the highlight along t.
* **Sheen** ``S = π D(n·h) V(n·l, n·v) max(0, n·l)`` with sheen colour c (RGB)
  and roughness r: the Charlie distribution of Estevez & Kulla,
  ``D = (2 + 1/r²) sin(θ_h)^(1/r²) / 2π`` (sin²θ_h floored at 2⁻⁷), and
  Neubelt & Pettineo's visibility ``V = 1 / (4 (n·l + n·v − (n·l)(n·v)))`` —
  three.js's ``BRDF_Sheen`` and ``KHR_materials_sheen``.  The factor π puts
  it on the scale of ``ρ max(0, l·n)`` (the Lambertian BRDF is ρ/π), so c
  and r are the extension's ``sheenColorFactor`` and ``sheenRoughnessFactor``.

References
----------
M. Ashikhmin and P. Shirley, "An anisotropic Phong BRDF model", Journal of
Graphics Tools 5(2), 2000.
A. C. Estevez and C. Kulla, "Production friendly microfacet sheen BRDF",
SIGGRAPH 2017 course "Physically based shading in theory and practice".
D. Neubelt and M. Pettineo, "Crafting a next-gen material pipeline for The
Order: 1886", SIGGRAPH 2013 course.
B. Walter, S. Marschner, H. Li and K. Torrance, "Microfacet models for
refraction through rough surfaces", EGSR 2007.
G. H. Golub and V. Pereyra, "Separable nonlinear least squares: the variable
projection method and its applications", Inverse Problems 19(2), 2003.
B. Triggs, P. McLauchlan, R. Hartley and A. Fitzgibbon, "Bundle adjustment — a modern synthesis",
Vision Algorithms: Theory and Practice, 2000.
Khronos, ``KHR_materials_sheen``, ``KHR_materials_anisotropy`` and
``KHR_materials_specular`` glTF extensions.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy import optimize, stats

__all__ = [
    "MODEL",
    "PhotoCheck",
    "ShadingFit",
    "anisotropic_exponent",
    "charlie_sheen",
    "fit_shading",
    "fit_shading_pixels",
    "photo_check",
    "refine_capture_normals",
    "refine_normals",
    "shininess_roughness",
    "specular_lobe",
]

#: The name and version of the model the parameters belong to (stored with them).
MODEL = "selvedge-shading-1"

#: sin²θ_h floor of three.js's Charlie distribution (keeps the power finite at n·h = 1).
_SIN2_FLOOR = 0.0078125
#: Least sheen roughness fitted: sharper sheens are confused with the albedo on flat weaves (a tiny lobe
#: times a large colour), and fabrics' sheens are broad (0.3 to 1).
_SHEEN_MIN = 0.3
#: Below this n·h the highlight is negligible (as in the renderer): zero, not a denormal power.
_SPEC_FLOOR = 1e-30


def shininess_roughness(shininess: float) -> float:
    """Perceptual (glTF) roughness √α of a Blinn-Phong power, ``α = √(2 / (m + 2))`` (Walter et al. 2007)."""
    return float(math.sqrt(math.sqrt(2.0 / (float(shininess) + 2.0))))


def anisotropic_exponent(shininess: float, strength: float) -> float:
    """The power m_t along the anisotropy direction for power m across it and strength a (see the module)."""
    alpha = math.sqrt(2.0 / (float(shininess) + 2.0))
    alpha_t = alpha + (1.0 - alpha) * float(strength) ** 2
    return max(2.0 / (alpha_t * alpha_t) - 2.0, 0.0)


def specular_lobe(
    normals: np.ndarray,
    half: np.ndarray,
    *,
    shininess: float,
    anisotropy: float = 0.0,
    anisotropy_angle: float = 0.0,
) -> np.ndarray:
    """The specular term ``max(0, n·h)^e(h)`` (weight 1) for normals (..., 3) and half vectors (..., 3).

    Parameters
    ----------
    normals, half : ndarray, shape (..., 3)
        Unit normals and unit half vectors, broadcast against each other.
    shininess : float
        Blinn-Phong power m (across the anisotropy direction).
    anisotropy : float
        Strength a in [0, 1); 0 is plain Blinn-Phong (computed as ``(n·h)^m``).
    anisotropy_angle : float
        Direction t in the image plane, degrees counter-clockwise from +x.

    Returns
    -------
    ndarray, shape of the broadcast (...,)
        float32 when the inputs are float32; 0 where n·h <= 0.
    """
    n = np.asarray(normals)
    h = np.asarray(half)
    dtype = np.result_type(n.dtype, h.dtype, np.float32)
    ndoth = np.einsum("...c,...c->...", n, h).astype(dtype, copy=False)
    floor = dtype.type(_SPEC_FLOOR ** (1.0 / max(float(shininess), 1e-6)))
    dark = ndoth <= floor
    base = np.maximum(ndoth, floor)
    if anisotropy <= 0:
        value = np.power(base, dtype.type(shininess))
    else:
        m_t = anisotropic_exponent(shininess, anisotropy)
        theta = math.radians(float(anisotropy_angle))
        t = np.array([math.cos(theta), math.sin(theta), 0.0], dtype)
        tangent = t - np.einsum("...c,c->...", n, t)[..., None] * n  # t projected onto the tangent plane
        tangent = tangent / np.maximum(np.linalg.norm(tangent, axis=-1, keepdims=True), dtype.type(1e-12))
        ht = np.einsum("...c,...c->...", h, tangent)
        across = np.maximum(1.0 - ndoth * ndoth, 0.0)  # (h·t)² + (h·b)²
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.where(across > 1e-12, np.minimum(ht * ht / np.maximum(across, 1e-30), 1.0), 0.5)
        exponent = (m_t * share + float(shininess) * (1.0 - share)).astype(dtype)
        value = np.power(base, exponent)
    value = np.asarray(value, dtype)
    value[dark] = 0.0
    return value


def charlie_sheen(ndoth: np.ndarray, ndotl: np.ndarray, ndotv: np.ndarray, *, roughness: float) -> np.ndarray:
    """The sheen term ``π D(n·h) V(n·l, n·v) max(0, n·l)`` (colour 1), three.js's ``BRDF_Sheen`` × π n·l.

    Parameters
    ----------
    ndoth, ndotl, ndotv : ndarray
        Cosines (broadcast); ``ndotl`` <= 0 gives 0.
    roughness : float
        Sheen roughness r in (0, 1]; the distribution's α = r².

    Returns
    -------
    ndarray
        Same dtype as ``ndoth`` (float32 or float64).
    """
    if not 0.0 < roughness <= 1.0:
        raise ValueError(f"sheen roughness must be in (0, 1], got {roughness}; 0.3 to 0.8 suits most fabrics")
    h = np.asarray(ndoth)
    dtype = np.result_type(h.dtype, np.float32)
    inv_alpha = 1.0 / (float(roughness) ** 2)
    sin2 = np.maximum(1.0 - h * h, _SIN2_FLOOR)
    distribution = (2.0 + inv_alpha) * np.power(sin2, 0.5 * inv_alpha) / (2.0 * math.pi)
    nl = np.maximum(np.asarray(ndotl), 0.0)
    nv = np.clip(np.asarray(ndotv), 1e-4, 1.0)
    visibility = 1.0 / (4.0 * (nl + nv - nl * nv))
    return np.asarray(math.pi * distribution * visibility * nl, dtype)


@dataclass(frozen=True)
class ShadingFit:
    """One sample's shading parameters beyond Lambert (see :mod:`selvedge.capture.material`).

    Attributes
    ----------
    specular : float
        Weight s of the white specular lobe (linear units of the albedo); 0 when none was found.
    shininess : float or None
        Blinn-Phong power m (across the anisotropy direction); None without a specular lobe.
    roughness : float or None
        The same as a perceptual (glTF) roughness, :func:`shininess_roughness`.
    anisotropy : float
        Strength a in [0, 1) (``KHR_materials_anisotropy``'s); 0: isotropic.
    anisotropy_angle : float or None
        Direction of the stretched highlight in the image plane, degrees in [0, 180) counter-clockwise
        from +x; None when isotropic.
    sheen_colour : (float, float, float)
        Linear RGB sheen colour c (``sheenColorFactor``); zeros when none was found.
    sheen_roughness : float or None
        Sheen roughness r (``sheenRoughnessFactor``); None without sheen.
    pixels, observations : int
        Pixels and (pixel, light) observations the fit pooled.
    rms_lambert, rms : float
        RMS of the residual photo − ρ max(0, l·n) over those observations, and what remains after the fit.
    """

    specular: float
    shininess: float | None
    roughness: float | None
    anisotropy: float
    anisotropy_angle: float | None
    sheen_colour: tuple[float, float, float]
    sheen_roughness: float | None
    pixels: int
    observations: int
    rms_lambert: float
    rms: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the fields rounded to 6 significant digits, the model's name under ``model``."""

        def tidy(value: Any) -> Any:
            if isinstance(value, float):
                return float(f"{value:.6g}")
            if isinstance(value, (tuple, list)):
                return [tidy(v) for v in value]
            return value

        return {"model": MODEL, **{key: tidy(value) for key, value in asdict(self).items()}}


# --------------------------------------------------------------------------------------------- fitting


class _Problem:
    """Pooled observations with the Lambertian part removed, and the variable projection over the albedo."""

    def __init__(self, residual, shade, weight, ndoth, ndotl, ndotv, normals, half, *, eliminate_albedo=True):
        self.eliminate_albedo = eliminate_albedo
        self.residual = residual  # (C, K, P)
        self.shade = shade  # (K, P) max(0, l·n)
        self.weight = weight  # (K, P) 0/1 validity × robust weight
        self.ndoth, self.ndotl, self.ndotv = ndoth, ndotl, ndotv
        self.normals = normals  # (P, 3)
        self.half = half  # (K, 1, 3) or (K, P, 3)
        self._target: np.ndarray | None = None
        self._project_setup()

    def _project_setup(self) -> None:
        ws = self.weight * self.shade
        den = (ws * self.shade).sum(axis=0)
        self._ws = ws
        self._inv = np.where(den > 1e-12, 1.0 / np.maximum(den, 1e-12), 0.0)

    def set_weight(self, weight: np.ndarray) -> None:
        self.weight = weight
        self._project_setup()
        self._target = None

    def project(self, x: np.ndarray) -> np.ndarray:
        """x (..., K, P) minus its weighted fit by δ·max(0, l·n) per pixel (the albedo correction eliminated)."""
        if not self.eliminate_albedo:
            return x
        coefficient = (self._ws * x).sum(axis=-2) * self._inv
        return x - coefficient[..., None, :] * self.shade

    def bases(self, log_m: float, strength: float, angle: float, sheen_r: float) -> tuple[np.ndarray, np.ndarray]:
        lobe = specular_lobe(self.normals[None], self.half, shininess=math.exp(log_m), anisotropy=strength,
                             anisotropy_angle=angle)
        lobe = np.where(self.ndotl > 0, lobe, 0.0)
        sheen = charlie_sheen(self.ndoth, self.ndotl, self.ndotv, roughness=sheen_r)
        return lobe, sheen

    def solve_linear(self, lobe, sheen, *, use_specular=True, use_sheen=True):
        """Non-negative (s, c_1 … c_C) for these bases, and the weighted residual (C, K, P).

        The normal equations are summed directly (s is shared by the channels, each c_c has its own): a
        (1 + C)² system, never a design matrix.
        """
        C = self.residual.shape[0]
        if self._target is None:
            self._target = self.project(self.residual)
        rt = self._target
        w = self.weight
        columns: list[tuple[str, int]] = []
        bt = self.project(lobe) if use_specular else None
        qt = self.project(sheen) if use_sheen else None
        if bt is not None:
            columns.append(("b", -1))
        if qt is not None:
            columns += [("q", c) for c in range(C)]
        if not columns:
            return np.zeros(0), (rt * np.sqrt(w)).ravel()
        size = len(columns)
        gram = np.zeros((size, size))
        rhs = np.zeros(size)
        wb = None if bt is None else w * bt
        wq = None if qt is None else w * qt
        for i, (kind, c) in enumerate(columns):
            if kind == "b":
                assert wb is not None and bt is not None
                gram[i, i] = C * float(np.sum(wb * bt))
                rhs[i] = float(np.sum(wb[None] * rt))
            else:
                assert wq is not None and qt is not None
                gram[i, i] = float(np.sum(wq * qt))
                rhs[i] = float(np.sum(wq * rt[c]))
                if bt is not None:
                    gram[0, i] = gram[i, 0] = float(np.sum(wq * bt))
        gram += np.eye(size) * (1e-12 * max(float(np.trace(gram)), 1e-30))
        try:
            upper = np.linalg.cholesky(gram).T
            coefficients, _ = optimize.nnls(upper, np.linalg.solve(upper.T, rhs))
        except np.linalg.LinAlgError:
            coefficients = np.zeros(size)
        fitted = rt.copy()
        k = 0
        if bt is not None:
            fitted -= coefficients[0] * bt[None]
            k = 1
        if qt is not None:
            for c in range(C):
                fitted[c] -= coefficients[k + c] * qt
        fitted *= np.sqrt(w)[None]
        return coefficients, fitted.ravel()


def _unit(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.maximum(np.linalg.norm(vectors, axis=-1, keepdims=True), 1e-12)


# ------------------------------------------------------------------------------------ joint refinement


def _tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (P, 3) orthogonal to unit normals n (P, 3) and to each other."""
    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    e1 = _unit(np.cross(n, helper))
    return e1, np.cross(n, e1)


def _lobe_terms(fit: ShadingFit, n: np.ndarray, Lp: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The fit's specular term s·B (K, P) and unit-colour sheen term S (K, P) at normals n (P, 3)."""
    ndotl = np.einsum("kpc,pc->kp", Lp, n)
    K, P = ndotl.shape
    spec = np.zeros((K, P))
    if fit.specular > 0 and fit.shininess is not None:
        spec = fit.specular * specular_lobe(n[None], half, shininess=fit.shininess, anisotropy=fit.anisotropy,
                                            anisotropy_angle=fit.anisotropy_angle or 0.0)
        spec = np.where(ndotl > 0, spec, 0.0)
    sheen = np.zeros((K, P))
    if fit.sheen_roughness is not None and max(fit.sheen_colour) > 0:
        ndoth = np.einsum("kpc,pc->kp", half, n)
        sheen = charlie_sheen(ndoth, ndotl, n[:, 2][None, :], roughness=fit.sheen_roughness)
    return spec, sheen


def _refine_pixels(obs, Lp, n, rho, fit, *, saturation, min_shading, iterations, search=32.0, step=1e-3):
    """Per-pixel Gauss–Newton on the normal (two tangent angles) and the albedo (C) with the lobes fixed.

    obs (K, P, C), Lp (K, P, 3) unit lights, n (P, 3), rho (P, C). Returns refined copies of n and rho;
    pixels with fewer than three usable observations are left as they were.
    """
    K, P, C = obs.shape
    planes = np.moveaxis(obs, 2, 0)  # (C, K, P)
    colour = np.broadcast_to(np.asarray(fit.sheen_colour, np.float64)[:C] if C == 3 else
                             np.full(C, float(np.mean(fit.sheen_colour))), (C,))
    half = _unit(Lp + np.array([0.0, 0.0, 1.0]))
    finite = np.isfinite(planes).all(axis=0)
    clipped = np.zeros((K, P), bool)
    if saturation is not None:
        clipped = (planes >= saturation * (1.0 - 1e-6)).any(axis=0)
    data = np.nan_to_num(planes)
    n = n.copy()
    rho = rho.copy()
    good = np.isfinite(n).all(axis=1) & np.isfinite(rho).all(axis=1)
    n[~good] = (0.0, 0.0, 1.0)
    rho[~good] = 0.0

    def model(normals, albedo):
        shade = np.maximum(np.einsum("kpc,pc->kp", Lp, normals), 0.0)
        spec, sheen = _lobe_terms(fit, normals, Lp, half)
        return albedo.T[:, None, :] * shade[None] + spec[None] + colour[:, None, None] * sheen[None], shade, spec, sheen

    # The per-pixel cost has several minima where a highlight is strong (a normal that puts the highlight
    # under another light explains the data nearly as well): start from the best of a cap of normals
    # around the one given, each with its least-squares albedo for the lobes' prediction at it.
    if search > 0:
        e1, e2 = _tangent_basis(n)
        lit_ok = finite & ~clipped
        best_cost = np.full(P, np.inf)
        best_n, best_rho = n.copy(), rho.copy()
        rings = [0.0] + [search * (i + 1) / 4 for i in range(4)]
        for ring in rings:
            for phi in (np.arange(12) * (2 * math.pi / 12) if ring > 0 else [0.0]):
                t = math.radians(ring)
                cand = _unit(math.cos(t) * n + math.sin(t) * (math.cos(phi) * e1 + math.sin(phi) * e2))
                shade = np.maximum(np.einsum("kpc,pc->kp", Lp, cand), 0.0)
                spec, sheen = _lobe_terms(fit, cand, Lp, half)
                lobes = spec[None] + colour[:, None, None] * sheen[None]
                w = (lit_ok & (shade > min_shading)).astype(np.float64)
                den = (w * shade * shade).sum(axis=0)
                albedo = np.maximum(((data - lobes) * (w * shade)[None]).sum(axis=1) / np.maximum(den, 1e-12), 0.0)
                # observations cast into shadow are left out, as in the refinement below
                diffuse = albedo[:, None, :] * shade[None]
                w = w * (data.sum(axis=0) >= 0.5 * diffuse.sum(axis=0))
                res = (data - diffuse - lobes) * w[None]
                total = (res**2).sum(axis=(0, 1)) / np.maximum(w.sum(axis=0), 1.0)
                better = (total < best_cost) & (w.sum(axis=0) >= 3) & (cand[:, 2] > 0.05)
                best_cost = np.where(better, total, best_cost)
                best_n[better], best_rho[better] = cand[better], albedo.T[better]
        n, rho = best_n, best_rho

    eye = np.eye(2 + C)
    for _ in range(int(iterations)):
        predicted, shade, spec, sheen = model(n, rho)
        ndotl = np.einsum("kpc,pc->kp", Lp, n)
        diffuse = rho.T[:, None, :] * shade[None]
        # Lit, finite, unclipped, and not cast into shadow (far darker than the diffuse part alone).
        w = (finite & ~clipped & (ndotl > min_shading)
             & (data.sum(axis=0) >= 0.5 * diffuse.sum(axis=0))).astype(np.float64)
        enough = (w.sum(axis=0) >= 3) & good
        residual = (data - predicted) * w[None]
        cost = (residual**2).sum(axis=(0, 1))
        e1, e2 = _tangent_basis(n)
        jn = np.empty((C, K, P, 2))
        for j, e in enumerate((e1, e2)):
            moved = _unit(n + step * e)
            spec_j, sheen_j = _lobe_terms(fit, moved, Lp, half)
            lobe_rate = (spec_j - spec) / step
            sheen_rate = (sheen_j - sheen) / step
            ldote = np.einsum("kpc,pc->kp", Lp, e) * (ndotl > 0)
            jn[..., j] = rho.T[:, None, :] * ldote[None] + lobe_rate[None] + colour[:, None, None] * sheen_rate[None]
        jw = jn * w[None, :, :, None]
        A = np.zeros((P, 2 + C, 2 + C))
        b = np.zeros((P, 2 + C))
        A[:, :2, :2] = np.einsum("ckpi,ckpj->pij", jw, jn)
        b[:, :2] = np.einsum("ckpi,ckp->pi", jw, residual)
        for c in range(C):
            A[:, :2, 2 + c] = A[:, 2 + c, :2] = np.einsum("kpi,kp->pi", jw[c], shade)
            A[:, 2 + c, 2 + c] = (w * shade * shade).sum(axis=0)
            b[:, 2 + c] = (w * shade * residual[c]).sum(axis=0)
        damping = 1e-6 * np.maximum(np.trace(A, axis1=1, axis2=2), 1e-12)[:, None, None] * eye
        try:
            delta = np.linalg.solve(A + damping, b[..., None])[..., 0]
        except np.linalg.LinAlgError:
            break
        turn = np.hypot(delta[:, 0], delta[:, 1])
        delta[:, :2] *= np.minimum(1.0, 0.2 / np.maximum(turn, 1e-12))[:, None]  # at most ~11° a step
        delta[~enough] = 0.0
        for scale in (1.0, 0.5, 0.25):
            trial_n = _unit(n + scale * (delta[:, :1] * e1 + delta[:, 1:2] * e2))
            trial_rho = np.maximum(rho + scale * delta[:, 2:], 0.0)
            trial_cost = (((data - model(trial_n, trial_rho)[0]) * w[None]) ** 2).sum(axis=(0, 1))
            better = enough & (trial_cost < cost)
            n[better], rho[better] = trial_n[better], trial_rho[better]
            cost = np.where(better, trial_cost, cost)
            delta[better] = 0.0
            if not delta.any():
                break
    n[~good] = np.nan
    rho[~good] = np.nan
    return n, rho


def fit_shading_pixels(
    observations: np.ndarray,
    lights: np.ndarray,
    normals: np.ndarray,
    albedo: np.ndarray,
    *,
    saturation: float | None = None,
    min_shading: float = 0.05,
    significance: float = 1e-3,
    anisotropy_floor: float = 0.15,
    joint: bool = False,
) -> ShadingFit:
    """:func:`fit_shading` on pixels already flattened and chosen: observations (K, P[, C]).

    Parameters
    ----------
    observations : ndarray, shape (K, P) or (K, P, C)
        Linear intensities divided by each light's intensity.
    lights : ndarray, shape (K, 3) or (K, P, 3)
        Unit vectors toward the lights, shared or per pixel (near lights).
    normals : ndarray, shape (P, 3)
    albedo : ndarray, shape (P,) or (P, C)
    saturation, min_shading, significance, anisotropy_floor, joint
        As in :func:`fit_shading`.
    """
    obs, L, n, rho = _pixel_inputs(observations, lights, normals, albedo)
    if obs.shape[0] < 4:
        raise ValueError(f"the shading fit needs at least 4 photographs under different lights, got {obs.shape[0]}; "
                         "add lights (8 around the swatch is typical)")
    L = _unit(L)
    fit, _, _ = _joint_fit(obs, L, n, rho, rounds=3 if joint else 0, saturation=saturation, min_shading=min_shading,
                           significance=significance, anisotropy_floor=anisotropy_floor)
    return fit


def _lm_terms(obs_planes, Lp, half, n, rho, g, layout, *, clipped, finite, min_shading):
    """Prediction pieces for the joint Levenberg–Marquardt step (see :func:`_joint_lm`)."""
    ndotl = np.einsum("kpc,pc->kp", Lp, n)
    shade = np.maximum(ndotl, 0.0)
    fit = _fit_of(g, layout)
    spec, sheen = _lobe_terms(fit, n, Lp, half)
    colour = _colour_of(g, layout, rho.shape[1])
    diffuse = rho.T[:, None, :] * shade[None]
    predicted = diffuse + spec[None] + colour[:, None, None] * sheen[None]
    w = (finite & ~clipped & (ndotl > min_shading) & (obs_planes.sum(axis=0) >= 0.5 * diffuse.sum(axis=0)))
    return predicted, w.astype(np.float64), ndotl, shade, spec, sheen, fit


def _fit_of(g, layout) -> ShadingFit:
    """A ShadingFit (shape and weights only) from the joint step's global vector g."""
    spec = layout["spec"]
    sheen = layout["sheen"]
    C = layout["C"]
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


def _colour_of(g, layout, C) -> np.ndarray:
    sheen = layout["sheen"]
    return np.zeros(C) if sheen is None else np.asarray(g[sheen:sheen + C], np.float64)


def _joint_lm(obs, Lp, n, rho, fit, *, saturation, min_shading, iterations=12):
    """Levenberg–Marquardt over every unknown at once: each pixel's normal (two tangent angles) and albedo,
    and the lobes' weights and shapes, the per-pixel blocks eliminated by their Schur complement (as in
    bundle adjustment, Triggs et al. 2000), so a step costs a batch of (2 + C)² solves and one small
    dense solve.  Returns (fit, normals, albedo); weights and shapes stay in their bounds.
    """
    K, P, C = obs.shape
    planes = np.moveaxis(obs, 2, 0)
    finite = np.isfinite(planes).all(axis=0)
    clipped = np.zeros((K, P), bool) if saturation is None else (planes >= saturation * (1.0 - 1e-6)).any(axis=0)
    data = np.nan_to_num(planes)
    good = np.isfinite(n).all(axis=1) & np.isfinite(rho).all(axis=1)
    n = np.where(good[:, None], n, (0.0, 0.0, 1.0))
    rho = np.where(good[:, None], rho, 0.0)
    finite &= good[None]
    half = _unit(Lp + np.array([0.0, 0.0, 1.0]))
    has_spec = fit.specular > 0 and fit.shininess is not None
    has_sheen = fit.sheen_roughness is not None and max(fit.sheen_colour) > 0
    if not has_spec and not has_sheen:
        return fit, n, rho
    aniso = has_spec and fit.anisotropy > 0
    g_list: list[float] = []
    lower: list[float] = []
    upper: list[float] = []
    layout: dict[str, Any] = {"C": C, "aniso": aniso, "spec": None, "sheen": None}
    if has_spec:
        layout["spec"] = len(g_list)
        g_list += [fit.specular, math.log(float(fit.shininess)), fit.anisotropy, float(fit.anisotropy_angle or 0.0)]
        lower += [0.0, math.log(2.0), 0.0, -np.inf]
        upper += [np.inf, math.log(5000.0), 0.98 if aniso else 0.0, np.inf]
    if has_sheen:
        layout["sheen"] = len(g_list)
        colour = np.asarray(fit.sheen_colour, np.float64)
        g_list += list(colour[:C] if C == 3 else [float(colour.mean())]) + [float(fit.sheen_roughness or 0.5)]
        lower += [0.0] * C + [_SHEEN_MIN]
        upper += [np.inf] * C + [1.0]
    g = np.array(g_list)
    lo, hi = np.array(lower), np.array(upper)
    free = np.ones(g.size, bool)
    if has_spec and not aniso:
        free[layout["spec"] + 2:layout["spec"] + 4] = False  # isotropic: no strength, no direction
    G = g.size
    steps = np.full(G, 1e-4)
    if has_spec:
        steps[layout["spec"] + 1] = 1e-3
        steps[layout["spec"] + 2] = 1e-3
        steps[layout["spec"] + 3] = 0.05
    if has_sheen:
        steps[layout["sheen"] + C] = 1e-3
    eye_p = np.eye(2 + C)
    lam = 1e-3
    predicted, w, ndotl, shade, spec, sheen, current = _lm_terms(data, Lp, half, n, rho, g, layout, clipped=clipped,
                                                                 finite=finite, min_shading=min_shading)
    residual = (data - predicted) * w[None]
    cost = float((residual**2).sum())
    def pixel_weights(w, residual):
        # A pixel the model cannot explain (a normal caught in a wrong minimum, a defect) must not bend the
        # lobes: pixels whose RMS residual is beyond three robust scales count less (Cauchy-like).
        used = w.sum(axis=0) * C
        rms = np.sqrt((residual**2).sum(axis=(0, 1)) / np.maximum(used, 1.0))
        scale = 1.4826 * float(np.median(rms[used > 0])) if (used > 0).any() else 0.0
        if scale <= 0:
            return w
        return w * np.minimum(1.0, (3.0 * scale / np.maximum(rms, 1e-30)) ** 2)[None]

    for _ in range(int(iterations)):
        w = pixel_weights(w, residual)
        residual = (data - predicted) * (w > 0)[None]
        cost = float((w[None] * residual**2).sum())
        colour = _colour_of(g, layout, C)
        e1, e2 = _tangent_basis(n)
        jp = np.zeros((C, K, P, 2 + C))
        for j, e in enumerate((e1, e2)):
            moved = _unit(n + 1e-3 * e)
            spec_j, sheen_j = _lobe_terms(current, moved, Lp, half)
            ldote = np.einsum("kpc,pc->kp", Lp, e) * (ndotl > 0)
            jp[..., j] = (rho.T[:, None, :] * ldote[None] + ((spec_j - spec) / 1e-3)[None]
                          + colour[:, None, None] * ((sheen_j - sheen) / 1e-3)[None])
        for c in range(C):
            jp[c, :, :, 2 + c] = shade
        jg = np.zeros((C, K, P, G))
        for i in np.flatnonzero(free):
            if has_spec and i == layout["spec"]:
                jg[..., i] = (spec / max(g[i], 1e-12))[None] if g[i] > 1e-12 else \
                    _lobe_terms(_fit_of(np.where(np.arange(G) == i, 1.0, g), layout), n, Lp, half)[0][None]
                continue
            if has_sheen and layout["sheen"] <= i < layout["sheen"] + C:
                jg[i - layout["sheen"], :, :, i] = sheen
                continue
            step = steps[i] if g[i] + steps[i] <= hi[i] else -steps[i]  # (backward at an upper bound)
            moved_g = g.copy()
            moved_g[i] += step
            spec_i, sheen_i = _lobe_terms(_fit_of(moved_g, layout), n, Lp, half)
            jg[..., i] = ((spec_i - spec) / step)[None] + colour[:, None, None] * ((sheen_i - sheen) / step)[None]
        jpw = jp * w[None, :, :, None]
        jgw = jg * w[None, :, :, None]
        U = np.einsum("ckpi,ckpj->pij", jpw, jp)
        W = np.einsum("ckpi,ckpj->pij", jpw, jg)
        V = np.einsum("ckpi,ckpj->ij", jgw, jg)
        ep = np.einsum("ckpi,ckp->pi", jpw, residual)
        eg = np.einsum("ckpi,ckp->i", jgw, residual)
        enough = (w.sum(axis=0) >= 3)
        while True:
            Ud = U + (lam * np.einsum("pii->pi", U)[:, :, None] + 1e-9 * (1.0 + np.trace(U, axis1=1, axis2=2))[:, None, None]) * eye_p
            Ud[~enough] = eye_p
            Uinv = np.linalg.inv(Ud)
            Y = np.einsum("pij,pjk->pik", np.transpose(W, (0, 2, 1)), Uinv)  # (P, G, 2 + C)
            Yw = Y * enough[:, None, None]
            S = V + lam * np.diag(np.diag(V)) - np.einsum("pij,pjk->ik", Yw, W)
            rhs = eg - np.einsum("pij,pj->i", Yw, ep)
            S[~free] = 0.0
            S[:, ~free] = 0.0
            S[~free, ~free] = 1.0
            rhs[~free] = 0.0
            S += 1e-12 * max(float(np.trace(S)), 1e-30) * np.eye(G)
            try:
                dg = np.linalg.solve(S, rhs)
            except np.linalg.LinAlgError:
                return current, n, rho
            dp = np.einsum("pij,pj->pi", Uinv, ep - np.einsum("pij,j->pi", W, dg))
            dp[~enough] = 0.0
            turn = np.hypot(dp[:, 0], dp[:, 1])
            dp[:, :2] *= np.minimum(1.0, 0.2 / np.maximum(turn, 1e-12))[:, None]
            trial_g = np.clip(g + dg, lo, hi)
            trial_n = _unit(n + dp[:, :1] * e1 + dp[:, 1:2] * e2)
            trial_rho = np.maximum(rho + dp[:, 2:], 0.0)
            parts = _lm_terms(data, Lp, half, trial_n, trial_rho, trial_g, layout, clipped=clipped, finite=finite,
                              min_shading=min_shading)
            # Judged on the observations used now, so a step cannot win by dropping some.
            trial_cost = float((w[None] * (data - parts[0]) ** 2).sum())
            if trial_cost < cost:
                lam = max(lam / 3.0, 1e-7)
                g = trial_g
                # The pixels' own Gauss–Newton steps, each accepted on its own, under the new lobes.
                n, rho = _refine_pixels(obs, Lp, trial_n, trial_rho, _fit_of(g, layout), saturation=saturation,
                                        min_shading=min_shading, iterations=2, search=0.0)
                predicted, w, ndotl, shade, spec, sheen, current = _lm_terms(
                    data, Lp, half, n, rho, g, layout, clipped=clipped, finite=finite, min_shading=min_shading)
                residual = (data - predicted) * w[None]
                cost = float((residual**2).sum())
                break
            lam *= 4.0
            if lam > 1e6:
                return current, n, rho
    return current, n, rho


#: Lobe shapes the joint fit tries first: (Blinn-Phong power, anisotropy strength, angle, sheen roughness).
_SHAPES = [(m, a, angle, r) for m in (10.0, 30.0, 100.0)
           for a, angle in ((0.0, 0.0), (0.6, 0.0), (0.6, 45.0), (0.6, 90.0), (0.6, 135.0)) for r in (0.35, 0.8)]


def _earns_place(obs, Lp, full, reduced, *, q, significance, saturation, min_shading) -> bool:
    """F test of the joint model with a lobe against the joint model without it (normals re-solved in both).

    Pixels the full model leaves beyond three robust scales (RMS per pixel) are left out of both sums,
    as in the joint fit's own weights.
    """
    K, P, C = obs.shape
    per_pixel, used = _joint_residuals(obs, Lp, *full, saturation=saturation, min_shading=min_shading)
    per_pixel_without, _ = _joint_residuals(obs, Lp, *reduced, saturation=saturation, min_shading=min_shading)
    rms = np.sqrt(per_pixel / np.maximum(used, 1))
    scale = 1.4826 * float(np.median(rms[used > 0])) if (used > 0).any() else 0.0
    keep = (used > 0) & (rms <= 3.0 * scale)
    rss, rss_without = float(per_pixel[keep].sum()), float(per_pixel_without[keep].sum())
    dof = max(int(used[keep].sum()) - int(keep.sum()) * (2 + C) - (5 + C), 1)
    if rss <= 0:
        return rss_without > 0
    return bool(((rss_without - rss) / q) / (rss / dof) > stats.f.ppf(1.0 - significance, q, dof))


def _joint_residuals(obs, Lp, n, rho, fit, *, saturation, min_shading) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel: the whole model's squared residual summed over lights and channels, and the values used."""
    planes = np.nan_to_num(np.moveaxis(obs, 2, 0))
    C = obs.shape[2]
    half = _unit(Lp + np.array([0.0, 0.0, 1.0]))
    normals = np.nan_to_num(n)
    ndotl = np.einsum("kpc,pc->kp", Lp, normals)
    spec, sheen = _lobe_terms(fit, normals, Lp, half)
    colour = np.asarray(fit.sheen_colour, np.float64)[:C] if C == 3 else np.full(C, float(np.mean(fit.sheen_colour)))
    diffuse = np.nan_to_num(rho).T[:, None, :] * np.maximum(ndotl, 0.0)[None]
    w = np.isfinite(obs).all(axis=2) & (ndotl > min_shading) & (planes.sum(axis=0) >= 0.5 * diffuse.sum(axis=0))
    if saturation is not None:
        w &= ~(planes >= saturation * (1.0 - 1e-6)).any(axis=0)
    residual = (planes - diffuse - spec[None] - colour[:, None, None] * sheen[None]) * w[None]
    return (residual**2).sum(axis=(0, 1)), w.sum(axis=0) * C


def _joint_cost(obs, Lp, n, rho, fit, *, saturation, min_shading) -> float:
    """Mean squared residual of the whole model (albedo, normal, lobes) over the usable observations."""
    per_pixel, used = _joint_residuals(obs, Lp, n, rho, fit, saturation=saturation, min_shading=min_shading)
    return float(per_pixel.sum() / max(int(used.sum()), 1))


def _joint_fit(obs, L, n, rho, *, rounds, saturation, min_shading, significance, anisotropy_floor,
               search_pixels=400):
    """Lobes and per-pixel normals and albedo together: (fit, normals, albedo).

    Lobes fitted on normals a highlight has bent are far off (a broad lobe fits highlights seen in the
    wrong place), and refining normals under such lobes keeps them bent.  So the lobe shapes of a
    coarse grid are each judged by what the whole model leaves once a subset of pixels has had its
    normals and albedo re-solved under them (weights by least squares, twice); the best shape then
    alternates with the per-pixel refinement over all the pixels, its shape refined each round.
    """
    K, P, _ = obs.shape
    options = dict(saturation=saturation, min_shading=min_shading, significance=significance,
                   anisotropy_floor=anisotropy_floor)
    refine = dict(saturation=saturation, min_shading=min_shading)
    Lp = np.broadcast_to(L[:, None, :] if L.ndim == 2 else L, (K, P, 3))
    if rounds == 0:
        fit, x = _fit_lobes(obs, L, n, rho, start=None, **options)
        return fit, n, rho
    # Whether there is anything beyond Lambert at all (the F test on the grid's best shape).
    fit, x = _fit_lobes(obs, L, n, rho, start=None, refine_shape=False, **options)
    if x is None:  # matte: nothing to discount from the normals
        return fit, n, rho
    # 1. The lobe shape: a grid, each judged on a subset after re-solving its normals.
    sub = np.linspace(0, P - 1, min(int(search_pixels), P)).round().astype(np.int64)
    obs_s, n_s, rho_s = obs[:, sub], n[sub], rho[sub]
    L_s = L if L.ndim == 2 else L[:, sub]
    Lp_s = Lp[:, sub]
    best: tuple[float, tuple[float, ...] | None] = (np.inf, None)
    shapes = [(math.log(m), a, angle, r) for m, a, angle, r in _SHAPES] + [tuple(float(v) for v in x)]
    for shape in shapes:
        try:
            trial, xs = _fit_lobes(obs_s, L_s, n_s, rho_s, start=shape, refine_shape=False, **options)
            if xs is None:
                continue
            n1, rho1 = _refine_pixels(obs_s, Lp_s, n_s, rho_s, trial, iterations=2, **refine)
            trial, xs = _fit_lobes(obs_s, L_s, n1, rho1, start=shape, refine_shape=False, eliminate_albedo=False,
                                   **options)
            if xs is None:
                continue
            n2, rho2 = _refine_pixels(obs_s, Lp_s, n1, rho1, trial, iterations=2, search=12.0, **refine)
        except ValueError:
            continue
        cost = _joint_cost(obs_s, Lp_s, n2, rho2, trial, **refine)
        if cost < best[0]:
            best = (cost, shape)
    if best[1] is None:
        return fit, n, rho
    # 2. Alternate over all the pixels from the best shape, refining it.
    x = np.array(best[1], float)
    fit, x = _fit_lobes(obs, L, n, rho, start=x, refine_shape=False, **options)
    if x is None:
        return fit, n, rho
    n, rho = _refine_pixels(obs, Lp, n, rho, fit, iterations=2, **refine)
    start_n, start_rho = n, rho
    joint, n, rho = _joint_lm(obs, Lp, start_n, start_rho, fit, iterations=4 * int(rounds), **refine)
    # Pixels still caught in a wrong minimum look again under the joint lobes, which then move once more.
    n, rho = _refine_pixels(obs, Lp, n, rho, joint, iterations=2, **refine)
    joint, n, rho = _joint_lm(obs, Lp, n, rho, joint, iterations=int(rounds), **refine)
    start_n, start_rho = n, rho
    # Each lobe must earn its place in the joint model too: normals refined under a lobe have adapted to
    # it, so the lobe's F test is made against the joint fit without it (its normals re-solved as well).
    for lobe in ("sheen", "specular"):
        present = joint.sheen_roughness is not None if lobe == "sheen" else joint.shininess is not None
        if not present:
            continue
        other = joint.sheen_roughness is not None if lobe == "specular" else joint.shininess is not None
        if not other:
            continue  # the only lobe: the F test at the end decides
        without = replace(joint, sheen_colour=(0.0, 0.0, 0.0), sheen_roughness=None) if lobe == "sheen" else \
            replace(joint, specular=0.0, shininess=None, anisotropy=0.0, anisotropy_angle=None)
        alt, alt_n, alt_rho = _joint_lm(obs, Lp, start_n, start_rho, without, iterations=4 * int(rounds), **refine)
        if not _earns_place(obs, Lp, (n, rho, joint), (alt_n, alt_rho, alt), q=obs.shape[2] + 1 if lobe == "sheen"
                            else 4, significance=significance, **refine):
            joint, n, rho = alt, alt_n, alt_rho
    # The weights once more by linear least squares at the refined normals, with the F tests for each lobe.
    x = np.array([math.log(joint.shininess) if joint.shininess else x[0], joint.anisotropy,
                  joint.anisotropy_angle if joint.anisotropy_angle is not None else 0.0,
                  joint.sheen_roughness if joint.sheen_roughness is not None else x[3]])
    fit, _ = _fit_lobes(obs, L, n, rho, start=x, refine_shape=False, **options)
    return fit, n, rho


def _fit_lobes(obs, L, n, rho, *, start, saturation, min_shading, significance, anisotropy_floor,
               eliminate_albedo=True, refine_shape=True):
    """One fit of the lobes for fixed normals and albedo: (ShadingFit, nonlinear parameters or None if matte)."""
    K, P, C = obs.shape
    Lp = L[:, None, :] if L.ndim == 2 else L
    ndotl = np.einsum("kpc,pc->kp", np.broadcast_to(Lp, (K, P, 3)), n)
    half = _unit(Lp + np.array([0.0, 0.0, 1.0]))
    ndoth = np.einsum("kpc,pc->kp", np.broadcast_to(half, (K, P, 3)), n)
    ndotv = n[:, 2][None, :]
    shade = np.maximum(ndotl, 0.0)
    predicted = rho.T[:, None, :] * shade[None]  # (C, K, P)
    planes = np.moveaxis(obs, 2, 0)  # (C, K, P)
    good_pixel = np.asarray(np.isfinite(n).all(axis=1) & np.isfinite(rho).all(axis=1))
    finite = np.isfinite(planes).all(axis=0) & good_pixel[None, :]
    valid = finite & (ndotl > min_shading)
    if saturation is not None:  # (a relative 1e-6 below it: a float32 image clipped at 0.9 holds 0.8999999762)
        valid &= ~(planes >= saturation * (1.0 - 1e-6)).any(axis=0)
    # Lobes only add light: an observation far darker than the Lambertian prediction is cast into shadow.
    valid &= np.nan_to_num(planes.sum(axis=0)) >= 0.5 * predicted.sum(axis=0)
    residual = np.where(valid[None], np.nan_to_num(planes - predicted), 0.0)
    used = int(valid.sum())
    pixels = int((valid.sum(axis=0) >= 3).sum())
    if used < 50 or pixels < 10:
        raise ValueError(f"only {used} usable observations over {pixels} pixels (lit, unsaturated, unshadowed); "
                         "give more pixels or check the lights and the normals")
    valid &= (valid.sum(axis=0) >= 3)[None]  # the albedo correction needs a few lights per pixel
    rms_lambert = float(np.sqrt((residual**2).sum(axis=0)[valid].sum() / max(valid.sum() * C, 1)))

    problem = _Problem(residual, shade, valid.astype(np.float64), ndoth, ndotl, ndotv, np.nan_to_num(n), half,
                       eliminate_albedo=eliminate_albedo)

    def evaluate(x, **flags):
        lobe, sheen = problem.bases(x[0], x[1], x[2], x[3])
        return problem.solve_linear(lobe, sheen, **flags)

    def cost(x, **flags) -> float:
        return float(np.sum(evaluate(x, **flags)[1] ** 2))

    # Start from a coarse grid (the cost has local minima in the power and the direction), then refine.
    if start is None:
        grid = [(math.log(m), 0.0, 0.0, r) for m in (8.0, 25.0, 80.0, 250.0) for r in (0.3, 0.55, 0.9)]
        start = min(grid, key=cost)
        turned = [(start[0], 0.6, angle, start[3]) for angle in (0.0, 45.0, 90.0, 135.0)]
        start = min([start, *turned], key=cost)
    start = tuple(float(v) for v in start)
    lower = [math.log(2.0), 0.0, -np.inf, _SHEEN_MIN]
    upper = [math.log(5000.0), 0.98, np.inf, 1.0]

    def refine(x0, weights_round: int):
        del weights_round
        if not refine_shape:
            return np.asarray(x0, float)
        result = optimize.least_squares(lambda x: evaluate(x)[1], np.clip(x0, lower, upper), bounds=(lower, upper),
                                        x_scale=[0.5, 0.2, 20.0, 0.1], diff_step=1e-4, xtol=1e-7, ftol=1e-9,
                                        max_nfev=40)
        return result.x

    count = int(valid.sum()) * C
    dof = max(count - (int(valid.any(axis=0).sum()) * C + 4 + C), 1)
    plain = float(np.sum(evaluate(start, use_specular=False, use_sheen=False)[1] ** 2))
    best = cost(start)
    if best <= 0 or ((plain - best) / (4 + C)) / (best / dof) <= stats.f.ppf(1.0 - significance, 4 + C, dof):
        # Nothing beyond Lambert (within the noise): a matte sample; no shape to refine.
        rms = float(np.sqrt(plain / max(count, 1)))
        return ShadingFit(specular=0.0, shininess=None, roughness=None, anisotropy=0.0, anisotropy_angle=None,
                          sheen_colour=(0.0, 0.0, 0.0), sheen_roughness=None, pixels=pixels, observations=used,
                          rms_lambert=rms_lambert, rms=rms), None
    x = refine(np.array(start, float), 0)
    # One round of Huber weights (observation by observation, channels together), then refine again.
    _, weighted = evaluate(x)
    r = np.abs(weighted.reshape(C, K, P)).max(axis=0)
    kept = problem.weight > 0
    sigma = 1.4826 * float(np.median(r[kept])) if kept.any() else 0.0
    if sigma > 0:
        problem.set_weight(np.where(kept, np.minimum(1.0, 1.345 * sigma / np.maximum(r, 1e-30)), 0.0))
        x = refine(x, 1)

    coefficients, weighted = evaluate(x)
    rss = float(np.sum(weighted**2))
    count = int((problem.weight > 0).sum()) * C
    dof = max(count - (int(valid.any(axis=0).sum()) * C + 4 + C), 1)

    def significant(rss_without: float, q: int) -> bool:
        if rss <= 0:
            return rss_without > 0
        f_value = ((rss_without - rss) / q) / (rss / dof)
        return bool(f_value > stats.f.ppf(1.0 - significance, q, dof))

    specular = float(coefficients[0])
    sheen = tuple(float(v) for v in coefficients[1:1 + C])
    has_specular = specular > 0 and significant(float(np.sum(evaluate(x, use_specular=False)[1] ** 2)), 4)
    has_sheen = max(sheen) > 0 and significant(float(np.sum(evaluate(x, use_sheen=False)[1] ** 2)), C + 1)
    if has_specular != (specular > 0) or has_sheen != (max(sheen) > 0):
        coefficients, weighted = evaluate(x, use_specular=has_specular, use_sheen=has_sheen)
        specular = float(coefficients[0]) if has_specular else 0.0
        sheen = tuple(float(v) for v in coefficients[int(has_specular):int(has_specular) + C]) if has_sheen \
            else (0.0,) * C
    strength = float(x[1]) if has_specular and x[1] >= anisotropy_floor else 0.0
    shininess = float(math.exp(x[0])) if has_specular else None
    colour = tuple(sheen) if C == 3 else (sheen[0],) * 3
    rms = float(np.sqrt(np.sum(evaluate(x, use_specular=has_specular, use_sheen=has_sheen)[1] ** 2)
                        / max(np.sum(problem.weight) * C, 1)))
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


def fit_shading(
    photos: np.ndarray,
    lights: np.ndarray,
    normals: np.ndarray,
    albedo: np.ndarray,
    *,
    mask: np.ndarray | None = None,
    saturation: float | None = None,
    max_pixels: int = 4000,
    min_shading: float = 0.05,
    significance: float = 1e-3,
    anisotropy_floor: float = 0.15,
    joint: bool = False,
) -> ShadingFit:
    """Fit one sample's specular, anisotropy and sheen parameters from its photographs.

    What the Lambertian model leaves, ``photo − ρ max(0, l·n)``, is fitted by
    the lobes of the module's model, pooled over the pixels (one set of
    parameters for the sample, not one per pixel).  The photometric-stereo
    albedo absorbs whatever part of a lobe varies like ``max(0, l·n)`` over a
    pixel's lights, so each pixel also gets an albedo correction δρ (per
    channel), eliminated in closed form (variable projection, Golub & Pereyra
    2003): the lobes are found from what no albedo can explain.  Given the
    nonlinear parameters (power, anisotropy strength and angle, sheen
    roughness) the weights s and c are a non-negative linear least squares;
    those are searched on a coarse grid, then refined
    (:func:`scipy.optimize.least_squares`), once more after Huber weights
    from a robust (MAD) scale of the residuals.  A lobe is kept only where it
    reduces the residual significantly (an F test at ``significance``);
    otherwise its weight is 0 and its shape parameters None.

    Parameters
    ----------
    photos : ndarray, shape (N, H, W) or (N, H, W, 3)
        Linear photographs (camera encoding undone), each divided by its light's intensity.
    lights : ndarray, shape (N, 3)
        Unit vectors toward the lights (x right, y up, z toward the camera).
    normals : ndarray, shape (H, W, 3)
        Recovered unit normals (NaN where unsolved).
    albedo : ndarray, shape (H, W) or (H, W, 3)
        Recovered linear albedo, in the photographs' units.
    mask : ndarray of bool, shape (H, W), optional
        The pixels of the swatch.
    saturation : float, optional
        Observations at or above this value in any channel are left out (clipped by the camera).
    max_pixels : int
        The fit uses at most this many pixels, on a regular grid over the swatch.
    min_shading : float
        Observations with ``l·n`` at or below this are left out (attached shadow, grazing).
        Observations darker than half the Lambertian prediction (cast shadows) are left out too.
    significance : float
        Level of the F test that keeps a lobe.
    anisotropy_floor : float
        Strengths below this are reported as 0 (isotropic): the highlight's roughness along the direction
        then differs from across it by under (floor)² of the way to 1 (2 % at 0.15).
    joint : bool
        Solve the pixels' normals and albedo together with the lobes (for normals photometric stereo
        solved from the same photographs, which the highlights have bent; ingest does).  False: the
        normals given are taken as they are.

    Returns
    -------
    ShadingFit

    Notes
    -----
    With ``joint=False`` the lobes are evaluated at the normals given: with the true normals the fit
    recovers the rendered parameters to well under 10 %, but normals solved by photometric stereo carry
    the lobes' own bias (a highlight or a sheen the solver does not discount tilts them by up to 15°),
    and lobes fitted on them are far off (a broad lobe explains highlights seen in the wrong place).
    With ``joint=True``: (1) the lobes of the grid-best shape must pass the F test at all (else the
    sample is matte, done); (2) each lobe shape of a coarse grid (power 10, 30, 100; isotropic or
    strength 0.6 at four directions; sheen roughness 0.35, 0.8) is judged on 400 of the pixels by what
    the whole model leaves once their normals and albedo are re-solved under it (:func:`refine_normals`:
    a search over a cap of normals, then Gauss–Newton), weights by least squares; (3) from the best
    shape, Levenberg–Marquardt over every unknown — each pixel's normal and albedo and the lobes'
    weights and shapes — with the per-pixel blocks eliminated by their Schur complement (as in bundle
    adjustment, Triggs et al. 2000) and pixels beyond three robust scales down-weighted; the pixels
    then search again under the joint lobes, and the joint step runs once more; (4) each lobe is kept
    only if the joint model with it beats the joint model without it (normals re-solved in both) in an
    F test; (5) the weights are re-fitted by variable projection at the refined normals, with the
    per-lobe F tests above.  On synthetic captures the lobes come back within 1 % and the normals within
    a fraction of a degree (tests/capture/test_photo_check.py, bench/material/results.md).  Sheen
    roughness is kept at 0.3 or more (sharper sheens trade with the albedo on flat weaves).

    Known limit: a dark fabric whose highlight outshines its diffuse light under most lights (a navy
    satin of specular weight 0.4) bends the photometric-stereo normals by 15° or more, and the shape
    search then finds no consistent lobe; the fit reports what it finds (possibly no highlight).

    Raises
    ------
    ValueError
        Shapes that disagree, fewer than 4 photographs, or too few usable observations; the message
        states the shapes given and what to pass.

    References
    ----------
    See the module's references (Ashikhmin & Shirley 2000, Estevez & Kulla 2017, Walter et al. 2007,
    Golub & Pereyra 2003).

    Examples
    --------
    >>> from selvedge.synth import default_lights, make_surface, render
    >>> surface = make_surface("satin", shape=(96, 96))
    >>> lights = default_lights()
    >>> photos = render(surface, lights, specular=0.3, shininess=60.0)
    >>> fit = fit_shading(photos, lights, surface.normal, surface.albedo)
    >>> round(fit.specular, 2), round(fit.shininess)
    (0.3, 60)
    """
    images = np.asarray(photos)
    if images.ndim == 3:
        images = images[..., None]
    if images.ndim != 4 or images.shape[3] not in (1, 3):
        raise ValueError(f"photos must have shape (N, H, W) or (N, H, W, 3), got {np.asarray(photos).shape}; "
                         "stack one linear image per light")
    count, rows, cols, channels = images.shape
    L = np.asarray(lights)
    if L.shape != (count, 3):
        raise ValueError(f"lights must have shape (N, 3) = ({count}, 3) for {count} photographs, got {L.shape}; "
                         "give one unit direction per photograph")
    if count < 4:
        raise ValueError(f"the shading fit needs at least 4 photographs under different lights, got {count}; "
                         "add lights (8 around the swatch is typical)")
    n = np.asarray(normals)
    if n.shape != (rows, cols, 3):
        raise ValueError(f"normals must have shape (H, W, 3) = ({rows}, {cols}, 3) like the photos, got {n.shape}")
    rho = np.asarray(albedo)
    if rho.shape not in ((rows, cols), (rows, cols, channels), (rows, cols, 3)):
        raise ValueError(f"albedo must have shape (H, W) or (H, W, {channels}) = ({rows}, {cols}[, {channels}]), "
                         f"got {rho.shape}")
    if rho.ndim == 3 and rho.shape[-1] != channels:  # colour albedo, grey photographs: their mean
        rho = rho.mean(axis=2)
    region = np.ones((rows, cols), bool) if mask is None else np.asarray(mask, bool)
    if region.shape != (rows, cols):
        raise ValueError(f"mask must have shape (H, W) = ({rows}, {cols}), got {region.shape}")
    index = np.flatnonzero(region.ravel() & np.isfinite(n.reshape(-1, 3)).all(axis=1))
    if index.size > max_pixels:
        index = index[np.linspace(0, index.size - 1, int(max_pixels)).round().astype(np.int64)]
    flat = images.reshape(count, rows * cols, channels)[:, index]
    albedo_flat = rho.reshape(rows * cols, -1)[index]
    return fit_shading_pixels(flat, L, n.reshape(-1, 3)[index], albedo_flat, saturation=saturation,
                              min_shading=min_shading, significance=significance, anisotropy_floor=anisotropy_floor,
                              joint=joint)


def fit_capture(spec, maps_dir, *, srgb: bool, max_pixels: int = 4000, joint: bool = True) -> ShadingFit:
    """:func:`fit_shading` for a capture folder and the maps :func:`~selvedge.capture.pipeline.run_capture` made.

    The photographs are decoded and linearised as the capture did (its colour space, the dark frame
    subtracted, each observation divided by its light's intensity, flat field and near-light falloff,
    near lights giving each pixel its own directions); the normals are ``normal.png``'s and the albedo
    ``albedo.png``'s, its display scale undone.  Only the pixels of the fit's grid are linearised.

    Parameters
    ----------
    spec : CaptureSpec
        :func:`~selvedge.capture.formats.read_capture_folder`'s description of the capture.
    maps_dir : Path
        The capture's maps (``normal.png``, ``albedo.png``, ``capture.json``).
    srgb : bool
        Whether the photographs are sRGB-encoded (the capture record's ``input.color_space``).
    max_pixels : int
        Pixels the fit uses, on a regular grid over the swatch.
    """
    observations, directions, normals, rho, _, _ = _capture_pixels(spec, maps_dir, srgb=srgb, max_pixels=max_pixels)
    return fit_shading_pixels(observations, directions, normals, rho, joint=joint)


def refine_capture_normals(spec, maps_dir, fit: ShadingFit, *, srgb: bool, chunk: int = 16384) -> np.ndarray:
    """Every pixel's normal re-solved under the capture's fitted lobes (:func:`refine_normals` on a capture folder).

    The photographs are linearised as :func:`fit_capture` does; returns (H, W, 3) unit normals, NaN where
    ``normal.png`` has none (and the stored normals wherever a pixel has too few usable observations).
    """
    observations, directions, normals, rho, index, (rows, cols) = _capture_pixels(spec, maps_dir, srgb=srgb,
                                                                                  max_pixels=None)
    refined = np.full((rows * cols, 3), np.nan)
    for start in range(0, index.size, int(chunk)):
        part = slice(start, start + int(chunk))
        L = directions if directions.ndim == 2 else directions[:, part]
        obs, n0, rho0 = observations[:, part], normals[part], rho[part]
        # Most pixels converge from where they are; only those the model then still leaves far off (a
        # normal caught in another minimum) search the cap of starting normals.
        n, albedo = refine_normals(obs, L, n0, rho0, fit, search=0.0)
        K, P = obs.shape[:2]
        Lp = np.broadcast_to(_unit(L)[:, None, :] if L.ndim == 2 else _unit(L), (K, P, 3))
        per_pixel, used = _joint_residuals(obs, Lp, n, albedo, fit, saturation=None, min_shading=0.05)
        rms = np.sqrt(per_pixel / np.maximum(used, 1))
        scale = 1.4826 * float(np.median(rms[used > 0])) if (used > 0).any() else 0.0
        stuck = np.flatnonzero((used > 0) & (rms > 2.0 * scale))
        if stuck.size:
            again = refine_normals(obs[:, stuck], L if L.ndim == 2 else L[:, stuck], n0[stuck], rho0[stuck], fit)[0]
            n[stuck] = again
        refined[index[part]] = n
    return refined.reshape(rows, cols, 3)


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
    fitted to ``ρ max(0, l·n) + [l·n > 0] (s B + c S)`` (the module's model) by Gauss–Newton, each pixel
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
        The lobes (e.g. :func:`fit_shading`'s with ``joint=True``).
    saturation, min_shading
        As in :func:`fit_shading`.
    search : float
        Half-angle in degrees of the cap of starting normals (0: start from the normals given).
    iterations : int
        Gauss–Newton iterations.

    Returns
    -------
    normals : ndarray, shape (P, 3)
    albedo : ndarray, shape (P, C)

    Raises
    ------
    ValueError
        Shapes that disagree (the message names them).
    """
    obs, L, n, rho = _pixel_inputs(observations, lights, normals, albedo)
    K, P, _ = obs.shape
    Lp = np.broadcast_to(_unit(L)[:, None, :] if L.ndim == 2 else _unit(L), (K, P, 3))
    return _refine_pixels(obs, Lp, n, rho, fit, saturation=saturation, min_shading=min_shading,
                          iterations=iterations, search=search)

def _pixel_inputs(observations, lights, normals, albedo):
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


def _capture_pixels(spec, maps_dir, *, srgb: bool, max_pixels: int | None):
    """A capture's linear observations at the fit's pixels (all of the swatch's with ``max_pixels`` None):
    (observations (K, P, C), lights (K, 3) or (K, P, 3), normals (P, 3), albedo (P, C), index, (H, W))."""
    import json
    from pathlib import Path

    from selvedge.capture.lights import validate_lights
    from selvedge.capture.pipeline import DEFAULT_SATURATION, _illumination, _linear, _load_mask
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
    raw = []
    for path in spec.images:
        image = read_image(path, max_pixels=None)
        raw.append((image if image.ndim == 3 else image[..., None]).reshape(rows * cols, -1)[index])
    stack = np.stack(raw)  # (K, P, C), the images' sample type
    planes = np.moveaxis(stack, 2, 0)
    lut = encoding.decode_lut(stack.dtype, srgb=srgb)
    top = full_scale(stack.dtype)
    values = _linear(planes, lut, top, srgb).astype(np.float64)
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


# ------------------------------------------------------------------------------------- the photo check


@dataclass(frozen=True)
class PhotoCheck:
    """The sample page's photo check of one photograph, as :func:`photo_check` computes it.

    Attributes
    ----------
    fitted_mean, fitted_rms : float or None
        Mean and RMS of |photo − re-render| with the fitted material, % of the photo's mean luminance;
        None without a fit.
    fitted_gain : float or None
        The exposure fitted to the photo for that re-render.
    fixed_mean, fixed_rms : float
        The same with the fixed parameters (Blinn-Phong power 40 × the gloss map).
    fixed_gain, fixed_level : float
        Their exposure and highlight level, both fitted to the photo.
    """

    fitted_mean: float | None
    fitted_rms: float | None
    fitted_gain: float | None
    fixed_mean: float
    fixed_rms: float
    fixed_gain: float
    fixed_level: float


def _srgb_decode8(values: np.ndarray) -> np.ndarray:
    c = np.arange(256) / 255.0
    table = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return table[values]


def _gpu_output8(linear: np.ndarray) -> np.ndarray:
    """three.js's sRGB output (``sRGBTransferOETF``, clamped) written to an 8-bit canvas, then read back."""
    v = np.clip(linear.astype(np.float32), 0.0, None)
    encoded = np.where(v <= 0.0031308, v * 12.92, np.power(v, np.float32(0.41666)) * 1.055 - 0.055)
    return np.round(np.clip(encoded, 0.0, 1.0) * 255.0).astype(np.uint8)


def _photo_compare(photo_linear, render8, highlight8):
    """photoCheck.ts's compare(): gain (and highlight level), mean and RMS % of the photo's mean."""
    weights = np.array([0.2126, 0.7152, 0.0722])
    yp = photo_linear @ weights
    render = _srgb_decode8(render8)
    yd = render @ weights
    yh = _srgb_decode8(highlight8[..., 0]) if highlight8 is not None else np.zeros_like(yd)
    pd, dd, ph, hh, dh = (float(np.sum(a * b)) for a, b in ((yp, yd), (yd, yd), (yp, yh), (yh, yh), (yd, yh)))
    gain, level = (pd / dd if dd > 0 else 1.0), 0.0
    determinant = dd * hh - dh * dh
    if highlight8 is not None and determinant > 1e-12 * dd * hh:
        g, lv = (pd * hh - ph * dh) / determinant, (ph * dd - pd * dh) / determinant
        if lv > 0 and g > 0:
            gain, level = g, lv
    scaled = gain * render + level * yh[..., None]
    error = np.abs(photo_linear - scaled)
    photo_mean = float(yp.mean())
    if photo_mean <= 0:
        return gain, level, 0.0, 0.0
    return gain, level, 100.0 * float(error.mean()) / photo_mean, 100.0 * float(np.sqrt((error**2).mean())) / photo_mean


def photo_check(
    photo: np.ndarray,
    albedo: np.ndarray,
    normal: np.ndarray,
    light,
    fit: ShadingFit | dict | None = None,
    *,
    power: float = 40.0,
) -> PhotoCheck:
    """The sample page's check of one photograph, computed as its shader and script compute it.

    The flat swatch is re-rendered head-on under the photograph's light (directional, no ambient) from
    the web maps, in linear light, written as 8-bit sRGB and read back, as the browser does, two ways:
    with the fitted material (Lambert + the fit's specular lobe and sheen, :func:`specular_lobe` and
    :func:`charlie_sheen`; one exposure gain fitted by least squares on linear luminance) and with the
    fixed parameters (Lambert + ``gloss · max(0, n·h)^power``, gain and highlight level fitted).  The
    difference is the per-channel mean (and RMS) of |photo − scaled render| in linear light, in % of the
    photo's mean luminance (``web/src/sample/photoCheck.ts``).

    Parameters
    ----------
    photo : ndarray, shape (H, W, 3), uint8
        The photograph's web copy (sRGB), decoded.
    albedo : ndarray, shape (H, W, 3) or (H, W, 4), uint8
        The web albedo (sRGB reflectance; alpha ignored).
    normal : ndarray, shape (H, W, 4), uint8
        The web normal map: RGB = (n + 1) / 2, alpha = gloss.
    light : array_like, shape (3,)
        Direction toward the photograph's light (capture frame).
    fit : ShadingFit or its ``to_dict()``, optional
        The sample's fitted material; None (or a fit without lobes): no fitted figures.
    power : float
        The fixed Blinn-Phong power.

    Returns
    -------
    PhotoCheck

    Raises
    ------
    ValueError
        Images of other shapes or sizes than each other (resize the maps to the photograph first).
    """
    photo = np.asarray(photo)
    albedo = np.asarray(albedo)
    normal = np.asarray(normal)
    if photo.ndim != 3 or photo.shape[2] != 3 or photo.dtype != np.uint8:
        raise ValueError(f"photo must be an (H, W, 3) uint8 sRGB image, got {photo.shape} {photo.dtype}")
    if albedo.shape[:2] != photo.shape[:2] or albedo.ndim != 3 or albedo.shape[2] not in (3, 4):
        raise ValueError(f"albedo must be (H, W, 3 or 4) = {photo.shape[:2]} like the photo, got {albedo.shape}; "
                         "resize the web maps to the photograph")
    if normal.shape != (*photo.shape[:2], 4):
        raise ValueError(f"normal must be (H, W, 4) = ({photo.shape[0]}, {photo.shape[1]}, 4), got {normal.shape}")
    direction = np.asarray(light, np.float64).reshape(3)
    direction = (direction / np.linalg.norm(direction)).astype(np.float32)
    texel = normal.astype(np.float32) / 255.0
    n = texel[..., :3] * 2.0 - 1.0
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    gloss = texel[..., 3]
    rho = _srgb_decode8(albedo[..., :3]).astype(np.float32)
    ndotl = n @ direction
    diffuse = np.maximum(ndotl, 0.0)
    half = direction + np.array([0.0, 0.0, 1.0], np.float32)
    half = half / np.linalg.norm(half)
    ndoth = n @ half
    highlight = np.where(diffuse > 0, gloss * np.power(np.maximum(ndoth, 0.0), np.float32(power)), 0.0)
    photo_linear = _srgb_decode8(photo)
    base = rho * diffuse[..., None]
    fixed = _photo_compare(photo_linear, _gpu_output8(base), _gpu_output8(np.repeat(highlight[..., None], 3, -1)))

    if isinstance(fit, ShadingFit):
        fit = fit.to_dict()
    specular = float(fit.get("specular") or 0.0) if fit else 0.0
    shininess = fit.get("shininess") if fit else None
    sheen_roughness = fit.get("sheen_roughness") if fit else None
    colour = np.asarray(fit.get("sheen_colour") or (0.0, 0.0, 0.0), np.float32) if fit else np.zeros(3, np.float32)
    has_specular = specular > 0 and shininess is not None
    has_sheen = sheen_roughness is not None and float(colour.max()) > 0
    fitted = None
    if has_specular or has_sheen:
        render = base.copy()
        lit = diffuse > 0
        if has_specular:
            assert fit is not None
            strength = float(fit.get("anisotropy") or 0.0)
            angle = fit.get("anisotropy_angle")
            lobe = specular_lobe(n, half, shininess=float(shininess or 0.0),
                                 anisotropy=strength if angle is not None else 0.0,
                                 anisotropy_angle=float(angle or 0.0))
            render += np.where(lit, np.float32(specular) * lobe, 0.0)[..., None]
        if has_sheen:
            sheen = charlie_sheen(ndoth, ndotl, n[..., 2], roughness=float(sheen_roughness or 1.0))
            render += np.where(lit, sheen, 0.0)[..., None] * colour
        fitted = _photo_compare(photo_linear, _gpu_output8(render), None)
    return PhotoCheck(
        fitted_mean=None if fitted is None else fitted[2], fitted_rms=None if fitted is None else fitted[3],
        fitted_gain=None if fitted is None else fitted[0],
        fixed_mean=fixed[2], fixed_rms=fixed[3], fixed_gain=fixed[0], fixed_level=fixed[1],
    )
