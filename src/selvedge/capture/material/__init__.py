"""Shading parameters beyond Lambert, fitted per sample: specular, anisotropy and sheen.

Photometric stereo explains each pixel as Lambertian, ``ρ max(0, l·n)``; a
fabric also has a specular highlight (fibres are glossy), a stretched highlight
along the floats of satins and twills, and a sheen at grazing angles (the
fuzz of fibre ends).  The viewer draws them with three.js's
``MeshPhysicalMaterial``; this package gives the lobes (the same functions the
synthetic renderer, :func:`selvedge.synth.render.render`, draws with),
:func:`fit_shading`, which fits one set of their parameters per sample from
what the Lambertian model leaves in the photographs, :func:`refine_normals`,
which re-solves the normals with the lobes in the model, and :func:`photo_check`.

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

Modules
-------
``lobes``
    The lobe functions (:func:`specular_lobe`, :func:`charlie_sheen`) and :class:`ShadingFit`.
``terms``
    The lobes as the solvers evaluate them: many normals at once, with analytic derivatives.
``pixels``
    The observations the solvers work on; a capture folder's photographs linearised.
``project``
    The lobes for fixed normals (variable projection over the albedo).
``refine``
    Per-pixel normals and albedo under fixed lobes (:func:`refine_normals`).
``joint``
    Lobes, normals and albedo together (the shape search, Levenberg–Marquardt).
``fit``
    :func:`fit_shading` and its forms for flattened pixels and capture folders.
``photocheck``
    The sample page's photo check (:func:`photo_check`).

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

from selvedge.capture.material.fit import fit_capture, fit_shading, fit_shading_pixels
from selvedge.capture.material.lobes import (
    MODEL,
    ShadingFit,
    anisotropic_exponent,
    charlie_sheen,
    shininess_roughness,
    specular_lobe,
)
from selvedge.capture.material.photocheck import PhotoCheck, photo_check
from selvedge.capture.material.photocheck import _gpu_output8 as _gpu_output8  # the page's render, for tests
from selvedge.capture.material.refine import refine_capture_normals, refine_normals

__all__ = [
    "MODEL",
    "PhotoCheck",
    "ShadingFit",
    "anisotropic_exponent",
    "charlie_sheen",
    "fit_capture",
    "fit_shading",
    "fit_shading_pixels",
    "photo_check",
    "refine_capture_normals",
    "refine_normals",
    "shininess_roughness",
    "specular_lobe",
]
