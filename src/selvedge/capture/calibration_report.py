"""The calibration report: one self-contained HTML page written beside the calibration file.

Per light: the crops of every chrome sphere with the detected outline (a
circle) and highlight (a cross) drawn in, and a magnified view of the
highlight; the lights as a polar plot; a table of directions, tilt/slant,
confidence, positions, ray misses, intensities and warnings; the flat fields
in false colour.  Styles, the polar plot and escaping come from
:mod:`selvedge.capture.report`, so both reports look alike.  Images are PNG
data URIs; the page loads nothing from elsewhere.
"""

from __future__ import annotations

import base64
import math
from datetime import datetime, timezone
from pathlib import Path

import cv2
import numpy as np

from selvedge.capture.lights import tilt_slant_from_direction
from selvedge.capture.report import FOOTER, _e, _fmt, html_document, polar_plot_svg
from selvedge.files import atomic_file
from selvedge.maps.encoding import linear_to_srgb8
from selvedge.maps.io import encode_png

#: Width of a sphere crop, pixels.
CROP_SIZE = 160
#: Side of the magnified highlight view (pixels shown) and of its image.
ZOOM_SOURCE = 24
ZOOM_SIZE = 96
OUTLINE = (0, 200, 255)
CROSS = (255, 0, 200)

EXTRA_CSS = """
.shots { display: grid; grid-template-columns: repeat(auto-fill, minmax(260px, 1fr)); gap: 12px; }
.shots figure img { image-rendering: auto; }
.pair { display: flex; gap: 4px; background: #000; align-items: center; justify-content: center; }
.pair img { width: auto; max-width: 62%; }
.pair img.zoom { max-width: 36%; image-rendering: pixelated; }
td.warn { color: var(--warn-fg); font-size: 0.82rem; overflow-wrap: anywhere; min-width: 12em; }
.legend { display: flex; align-items: center; gap: 8px; font-size: 0.85rem; color: var(--muted); margin: 8px 0; }
.legend img { height: 12px; width: 200px; }
"""


def _uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _point(x: float, y: float) -> tuple[int, int]:
    return int(round(x * 16)), int(round(y * 16))


def sphere_crop_png(
    thumbnail: np.ndarray, scale: float, circle, highlight, *, patch: np.ndarray | None = None,
    patch_origin: tuple[int, int] = (0, 0),
) -> tuple[bytes, bytes | None]:
    """The sphere's crop with its outline and highlight marked, and a magnified view of the highlight.

    Parameters
    ----------
    thumbnail : ndarray, shape (h, w, 3)
        Linear RGB of the crop around the sphere, downsampled by ``scale``.
    scale : float
        Thumbnail pixels per crop pixel.
    circle : (cx, cy, r)
        In the crop's pixels.
    highlight : (x, y) or None
        In the crop's pixels.
    patch : ndarray, shape (n, n, 3), optional
        Full-resolution linear RGB around the highlight, for the magnified view.
    patch_origin : (x0, y0)
        The patch's top-left pixel in the crop's pixels.

    Returns
    -------
    crop, zoom : PNG bytes (zoom None without a patch)
    """
    image = np.ascontiguousarray(linear_to_srgb8(thumbnail))
    cx, cy, r = circle
    # Crop pixel centres in the thumbnail (OpenCV's resize convention).
    to_small = lambda x, y: ((x + 0.5) * scale - 0.5, (y + 0.5) * scale - 0.5)  # noqa: E731
    cv2.circle(image, _point(*to_small(cx, cy)), int(round(r * scale * 16)), OUTLINE, 1, cv2.LINE_AA, shift=4)
    zoom = None
    if highlight is not None and all(math.isfinite(v) for v in highlight):
        _cross(image, *to_small(*highlight), 7, 2.5)
        if patch is not None and patch.size:
            n = patch.shape[0]
            top = float(patch.max()) or 1.0
            big = cv2.resize(linear_to_srgb8(patch / top), (ZOOM_SIZE, ZOOM_SIZE), interpolation=cv2.INTER_NEAREST)
            big = np.ascontiguousarray(big)
            f = ZOOM_SIZE / n
            zx = (highlight[0] - patch_origin[0] + 0.5) * f - 0.5
            zy = (highlight[1] - patch_origin[1] + 0.5) * f - 0.5
            _cross(big, zx, zy, 5.0 * f, 2.0 * f)
            zoom = encode_png(big)
    return encode_png(image), zoom


def flat_field_png(gain: np.ndarray, low: float, high: float) -> bytes:
    """A flat field (h, w, 3) as a false-colour PNG (viridis from ``low`` to ``high``, of its channel mean)."""
    grey = np.asarray(gain, np.float32).mean(axis=2)
    t = np.clip((grey - low) / max(high - low, 1e-6), 0.0, 1.0)
    coloured = cv2.applyColorMap((t * 255 + 0.5).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
    return encode_png(cv2.cvtColor(coloured, cv2.COLOR_BGR2RGB))


def _legend_png() -> bytes:
    ramp = np.linspace(0, 255, 200).astype(np.uint8)[None, :].repeat(12, axis=0)
    return encode_png(cv2.cvtColor(cv2.applyColorMap(ramp, cv2.COLORMAP_VIRIDIS), cv2.COLOR_BGR2RGB))


def _vec(v, digits: int = 3) -> str:
    return " ".join(f"{x if abs(x) >= 0.5 * 10 ** -digits else 0.0:+.{digits}f}" for x in v)


def _tilts_slants(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    tilts, slants = tilt_slant_from_direction(directions)
    return np.round(tilts, 1) % 360.0, slants


def _cross(image: np.ndarray, x: float, y: float, arm: float, gap: float) -> None:
    """A cross with an open centre, so the marked point stays visible."""
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        cv2.line(image, _point(x + dx * gap, y + dy * gap), _point(x + dx * arm, y + dy * arm), CROSS, 1,
                 cv2.LINE_AA, shift=4)


def _lights_table(lights, *, near: bool, intensities: bool, matte: bool) -> str:
    directions = np.array([l.direction for l in lights])
    tilts, slants = _tilts_slants(directions)
    head = ["#", "Photograph", "Direction x y z", "Tilt", "Slant", "Confidence"]
    if near:
        head += ["Position x y z (mm)", "Distance", "Miss"]
    if intensities:
        head += ["Intensity r g b"]
    if matte:
        head += ["Matte sphere r g b"]
    head += ["Warnings"]
    rows = []
    for k, light in enumerate(lights):
        cells = [
            f'<td class="num">{k + 1}</td>',
            f'<th scope="row">{_e(light.name)}</th>',
            f'<td class="num">{_e(_vec(light.direction))}</td>',
            f'<td class="num">{_e(_fmt(float(tilts[k]), "°"))}</td>',
            f'<td class="num">{_e(_fmt(float(slants[k]), "°"))}</td>',
            f'<td class="num">{light.confidence:.2f}</td>',
        ]
        if near:
            if light.position_mm is not None:
                cells += [f'<td class="num">{_e(_vec(light.position_mm, 1))}</td>',
                          f'<td class="num">{np.linalg.norm(light.position_mm):.1f} mm</td>',
                          f'<td class="num">{light.miss_mm:.3f} mm</td>']
            else:
                cells += ['<td class="num">—</td>'] * 3
        if intensities:
            cells.append(f'<td class="num">{_e(_vec(light.intensity, 3)) if light.intensity is not None else "—"}</td>')
        if matte:
            cells.append(
                f'<td class="num">{_e(_vec(light.matte_intensity, 3)) if light.matte_intensity is not None else "—"}</td>'
            )
        warn = "<br>".join(_e(w) for w in light.warnings) or "—"
        cells.append(f'<td class="warn">{warn}</td>')
        rows.append("<tr>" + "".join(cells) + "</tr>")
    header = "".join(f"<th>{_e(h)}</th>" for h in head)
    return f'<div class="scroll"><table><thead><tr>{header}</tr></thead><tbody>{"".join(rows)}</tbody></table></div>'


def render_calibration_report(
    *,
    calibration,
    lights,
    crops: list[list[tuple[str, bytes, bytes | None]]],
    flat_pngs: list[bytes] | None,
    flat_range: tuple[float, float] | None,
    warnings: list[str],
    inputs: dict,
    created: datetime | None = None,
    extras: dict | None = None,
) -> str:
    """The report page as HTML.

    Parameters
    ----------
    calibration : Calibration
        As read back from the file written.
    lights : sequence of LightReport
    crops : per light, a list of (label, crop PNG, zoom PNG or None) per sphere
    flat_pngs : per light a false-colour PNG of its flat field, or None
    flat_range : (low, high) of the false colour
    warnings : list of str
        Calibration-wide warnings; each light's own are added, prefixed by its name.
    inputs : dict
        Folder per kind of photograph (chrome, second, matte, card), None when not given.
    """
    created = created or datetime.now(timezone.utc)
    extras = extras or {}
    all_warnings = list(warnings) + [f"{l.name}: {w}" for l in lights for w in l.warnings]
    if all_warnings:
        items = "".join(f"<li>{_e(w)}</li>" for w in all_warnings)
        n = len(all_warnings)
        notice = (f'<section class="notice warn" aria-label="Warnings"><strong>{n} warning{"s" if n != 1 else ""}'
                  f"</strong><ul>{items}</ul></section>")
    else:
        notice = '<section class="notice ok" aria-label="Warnings"><strong>No warnings</strong></section>'
    W, H = calibration.image_size
    near = calibration.near is not None
    misses = [l.miss_mm for l in lights if l.miss_mm is not None]
    facts = [
        ("Calibration file", calibration.path.name),
        ("Chrome photographs", inputs.get("chrome")),
        ("Second chrome folder", inputs.get("second")),
        ("Matte sphere", inputs.get("matte")),
        ("White card", inputs.get("card")),
        ("Image size", f"{W} × {H} px"),
        ("Pixel size", _fmt(calibration.pixel_size_mm, "mm") if calibration.pixel_size_mm else "—"),
        ("Camera", f"pinhole {calibration.camera_distance_mm:g} mm above the swatch"
         if calibration.camera_distance_mm else "orthographic"),
        ("Colour space", calibration.color_space),
        ("Spheres", len(calibration.spheres)),
        ("Lights", f"{len(lights)} {'near (positions)' if near else 'distant (directions)'}"),
        ("Lowest confidence", f"{min(l.confidence for l in lights):.2f}"),
    ]
    if misses:
        facts.append(("Largest ray miss", f"{max(misses):.3f} mm"))
    if "matte_card_difference" in extras:
        facts.append(("Matte vs card intensities", f"{extras['matte_card_difference']:.1%} at most"))
    facts_html = "".join(f"<div><dt>{_e(k)}</dt><dd>{_e(_fmt(v) if not isinstance(v, str) else v)}</dd></div>"
                         for k, v in facts if v is not None)
    spheres_html = "".join(
        f"<li>sphere {i + 1}: centre ({c[0]:.2f}, {c[1]:.2f}) px, radius {c[2]:.2f} px</li>"
        for i, c in enumerate(calibration.spheres)
    )
    names = [l.name for l in lights]
    shots = []
    tilts, slants = _tilts_slants(np.array([l.direction for l in lights]))
    for k, light in enumerate(lights):
        pairs = "".join(
            f'<div class="pair" title="{_e(label)}"><img src="{_uri(crop)}" alt="{_e(light.name)}, {_e(label)}">'
            + (f'<img class="zoom" src="{_uri(zoom)}" alt="highlight magnified">' if zoom else "")
            + "</div>"
            for label, crop, zoom in crops[k]
        )
        shots.append(
            f"<figure>{pairs}<figcaption><strong>{k + 1}. {_e(light.name)}</strong> "
            f"<span>· tilt {float(tilts[k]):.1f}°, slant {float(slants[k]):.1f}°, confidence "
            f"{light.confidence:.2f}</span></figcaption></figure>"
        )
    flats_html = ""
    if flat_pngs:
        assert flat_range is not None  # given with flat_pngs
        low, high = flat_range
        figs = "".join(
            f'<figure><img src="{_uri(png)}" alt="flat field of {_e(lights[k].name)}"><figcaption><strong>'
            f"{k + 1}. {_e(lights[k].name)}</strong></figcaption></figure>"
            for k, png in enumerate(flat_pngs)
        )
        flats_html = f"""<section aria-labelledby="h-flat">
<h2 id="h-flat">Flat fields</h2>
<p class="note">Gain per light (mean of r, g, b) that the capture divides out, median 1 over the frame;
it holds what the light model does not: the lens's vignetting and the LED's beam shape.</p>
<div class="legend"><span>{low:.2f}</span><img src="{_uri(_legend_png())}" alt="colour scale"><span>{high:.2f}</span></div>
<div class="maps">{figs}</div>
</section>"""
    body = f"""<main>
<header>
<h1>Light calibration</h1>
<p class="sub">Selvedge calibration report · {_e(created.strftime("%Y-%m-%d %H:%M UTC"))}</p>
</header>
{notice}
<dl class="facts">{facts_html}</dl>
<section aria-labelledby="h-lights">
<h2 id="h-lights">Lights</h2>
<div class="two">
<div class="card">{polar_plot_svg(np.array([l.direction for l in lights]), names)}
<p class="note">Seen from the camera: radius proportional to slant, angle the tilt counter-clockwise from +x.</p></div>
<div><h3>Spheres (image pixels: column, row from the top-left pixel)</h3><ul>{spheres_html}</ul>
<p class="note">Directions point from the frame centre toward the light. Confidence combines the highlight's
roundness, contrast and isolation and, with several spheres, how well they agree.</p></div>
</div>
{_lights_table(lights, near=near, intensities=calibration.intensities is not None,
               matte=any(l.matte_intensity is not None for l in lights) and "card" in inputs and inputs["card"] is not None)}
</section>
<section aria-labelledby="h-shots">
<h2 id="h-shots">Highlights</h2>
<p class="note">Each chrome sphere under each light: the fitted outline (blue circle) and the highlight's
centroid (magenta cross); beside it the highlight magnified {ZOOM_SIZE // ZOOM_SOURCE}×, scaled to its own peak.</p>
<div class="shots">{"".join(shots)}</div>
</section>
{flats_html}
{FOOTER}
</main>"""
    return html_document(f"{calibration.path.name} · Selvedge calibration report", body, extra_css=EXTRA_CSS)


def write_calibration_report(
    path: Path,
    *,
    calibration,
    lights,
    sets,
    flat_fields: np.ndarray | None,
    warnings: list[str],
    inputs: dict,
    created: datetime | None = None,
    extras: dict | None = None,
) -> Path:
    """Draw the crops and flat fields and write the report page atomically.

    ``sets`` are (photographs, sphere fits) per chrome folder, in the order
    the lights' highlights list their spheres.
    """
    crops: list[list[tuple[str, bytes, bytes | None]]] = [[] for _ in lights]
    from selvedge.capture.calibrate import _crop_box  # the report draws the job's own crops

    index = 0
    for set_index, (photos, fits) in enumerate(sets):
        H, W = photos.shape
        for fit in fits:
            rows, cols = _crop_box(fit.circle, photos.shape, 1.08)
            h, w = rows.stop - rows.start, cols.stop - cols.start
            scale = CROP_SIZE / max(w, h)
            size = (max(1, round(w * scale)), max(1, round(h * scale)))
            circle = (fit.circle[0] - cols.start, fit.circle[1] - rows.start, fit.circle[2])
            label = f"sphere {index + 1}" + (" (second folder)" if set_index else "")
            for k, light in enumerate(lights):
                hx, hy = light.highlights[index]
                thumb = photos.thumbnail(k, rows, cols, size)
                x0, y0 = int(round(hx)) - ZOOM_SOURCE // 2, int(round(hy)) - ZOOM_SOURCE // 2
                patch = None
                if 0 <= x0 and 0 <= y0 and x0 + ZOOM_SOURCE <= W and y0 + ZOOM_SOURCE <= H:
                    patch = photos.linear(k, slice(y0, y0 + ZOOM_SOURCE), slice(x0, x0 + ZOOM_SOURCE))
                crop, zoom = sphere_crop_png(
                    thumb, size[0] / w, circle, (hx - cols.start, hy - rows.start), patch=patch,
                    patch_origin=(x0 - cols.start, y0 - rows.start),
                )
                crops[k].append((label, crop, zoom))
            index += 1
    flat_pngs = None
    flat_range = None
    if flat_fields is not None:
        grey = np.asarray(flat_fields).mean(axis=3)
        low, high = float(np.percentile(grey, 0.5)), float(np.percentile(grey, 99.5))
        if high - low < 0.02:
            low, high = low - 0.01, high + 0.01
        flat_range = (low, high)
        flat_pngs = [flat_field_png(g, low, high) for g in flat_fields]
    html = render_calibration_report(
        calibration=calibration, lights=lights, crops=crops, flat_pngs=flat_pngs, flat_range=flat_range,
        warnings=warnings, inputs=inputs, created=created, extras=extras,
    )
    with atomic_file(Path(path)) as staging:
        staging.write_text(html, encoding="utf-8")
    return Path(path)
