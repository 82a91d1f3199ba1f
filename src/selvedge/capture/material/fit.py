"""Fitting one sample's shading parameters from its photographs: :func:`fit_shading` and its forms.

The lobes for the given normals are fitted by :mod:`~selvedge.capture.material.project`; with
``joint=True`` (ingest), normals, albedo and lobes together by :mod:`~selvedge.capture.material.joint`.
"""

from __future__ import annotations

import numpy as np

from selvedge.capture.material.joint import joint_fit
from selvedge.capture.material.lobes import ShadingFit
from selvedge.capture.material.pixels import Observations, capture_pixels, pixel_inputs

__all__ = ["fit_capture", "fit_shading", "fit_shading_pixels"]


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
    the lobes of the package's model, pooled over the pixels (one set of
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
    strength 0.6 at four directions; sheen roughness 0.35, 0.8) is judged by what the whole model leaves
    once a subset of pixels has its normals and albedo re-solved under it (a search over a cap of
    normals, then Gauss–Newton; weights by least squares before and after), coarse to fine: every shape
    on 100 pixels in grey (the channels' mean, which the model explains as it explains each channel),
    the 4 best on 400 pixels in colour, all shapes of a step in one batch; (3) from the best shape,
    Levenberg–Marquardt over every unknown — each pixel's normal and albedo and the lobes' weights and
    shapes — with the per-pixel blocks eliminated by their Schur complement (as in bundle adjustment,
    Triggs et al. 2000) and pixels beyond three robust scales down-weighted, first on every 4th pixel,
    then on all, until a step moves no parameter by half its standard error; the pixels the joint lobes
    still leave beyond two robust scales (a normal caught in another minimum) then search the cap around
    photometric stereo's normal, and the joint step runs once more; (4) each lobe is kept only if the
    joint model with it beats the joint model without it, solved the same way, in an F test; (5) the
    weights are re-fitted by variable projection at the refined normals, with the per-lobe F tests
    above.  On synthetic captures the lobes come back within 0.1 % and the normals within a fraction of
    a degree (tests/capture/test_photo_check.py, bench/material/results.md), in about a second per
    sample whatever its size (bench/material/timing.md).  Sheen roughness is kept at 0.3 or more
    (sharper sheens trade with the albedo on flat weaves).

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
    See the package's references (Ashikhmin & Shirley 2000, Estevez & Kulla 2017, Walter et al. 2007,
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
    return _fit_pixels(observations, lights, normals, albedo, saturation=saturation, min_shading=min_shading,
                       significance=significance, anisotropy_floor=anisotropy_floor, joint=joint)[0]


def _fit_pixels(observations, lights, normals, albedo, *, saturation, min_shading, significance,
                anisotropy_floor, joint):
    """:func:`fit_shading_pixels` with the pixels' normals (P, 3) and albedo (P, C) as the fit left them."""
    obs, L, n, rho = pixel_inputs(observations, lights, normals, albedo)
    if obs.shape[0] < 4:
        raise ValueError(f"the shading fit needs at least 4 photographs under different lights, got {obs.shape[0]}; "
                         "add lights (8 around the swatch is typical)")
    # Per pixel in float32 (the solvers sum over pixels in float64): half the memory traffic of float64, and
    # the parameters' accuracy is set by the photographs' noise, orders of magnitude above float32's.
    ob = Observations.build(obs, L, saturation=saturation, min_shading=min_shading, dtype=np.float32)
    return joint_fit(ob, n, rho, rounds=3 if joint else 0, significance=significance,
                     anisotropy_floor=anisotropy_floor)


def fit_capture(spec, maps_dir, *, srgb: bool, max_pixels: int = 4000, joint: bool = True,
                full_output: bool = False):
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
    joint : bool
        As in :func:`fit_shading`.
    full_output : bool
        Also return the fit's pixels as it solved them, for
        :func:`~selvedge.capture.material.refine_capture_normals` (``solved=``), which then starts every
        pixel from them instead of solving a sample of its own.

    Returns
    -------
    fit : ShadingFit
    solved : dict
        With ``full_output``: ``index`` (P,), the pixels in the flattened image, and ``normals`` (P, 3),
        their normals re-solved with the lobes (photometric stereo's for a matte fit, or ``joint=False``).
    """
    observations, directions, normals, rho, index, _ = capture_pixels(spec, maps_dir, srgb=srgb,
                                                                       max_pixels=max_pixels)
    fit, solved_normals, _ = _fit_pixels(observations, directions, normals, rho, saturation=None, min_shading=0.05,
                                         significance=1e-3, anisotropy_floor=0.15, joint=joint)
    if full_output:
        return fit, {"index": index, "normals": np.asarray(solved_normals, np.float64)}
    return fit
