"""A capture report: one self-contained HTML page to read after a capture.

Everything is inline: CSS in a ``<style>`` element, maps as
``data:image/png;base64`` URIs, the light layout and the residual histogram
as inline SVG drawn here.  The page references nothing outside itself, so it
can be mailed, archived or printed as is.  Every string that comes from the
user (metadata, file names, statistic names) is HTML-escaped.
"""

from __future__ import annotations

import base64
import html
import math
import numbers
import struct
from datetime import datetime, timezone
from typing import Any

import numpy as np

import selvedge
from selvedge.capture.lights import tilt_slant_from_direction
from selvedge.maps.io import PNG_SIGNATURE, encode_png

#: Maps shown first, in this order; other keys follow in the order given.
MAP_ORDER = ("albedo", "normal", "height", "gloss", "confidence")
MAP_CAPTIONS = {
    "albedo": "diffuse reflectance",
    "normal": "surface normals, x→red, y→green, z→blue",
    "height": "height from integrating the normals",
    "gloss": "specular strength",
    "confidence": "per-pixel reliability of the fit",
    "robust": "white: the robust fit discounted observations; black: least squares kept",
}
#: Light-layout figures shown from ``summary["lights_assessment"]``, with their labels.
ASSESSMENT_ROWS = (
    ("count", "Lights", ""),
    ("condition_number", "Condition number (1 is ideal)", ""),
    ("noise_amplification", "Noise amplification", "×"),
    ("ideal_amplification", "Least possible, 3/√K", "×"),
    ("efficiency", "Efficiency (least possible / actual)", "%"),
    ("axis_noise", "Noise amplification in x / y / z", "×"),
    ("min_separation", "Closest two lights", "°"),
    ("largest_tilt_gap", "Largest gap in tilt", "°"),
    ("tilt_imbalance", "Tilt imbalance (0 for an even ring)", "3dp"),
)
_ASSESSMENT_SKIP = {"names", "tilts", "slants", "warnings"}
#: Above this many lights the polar plot labels dots by number only.
MAX_NAMED_LABELS = 16

CSS = """
:root { --fg:#1f2328; --muted:#59636e; --line:#d1d9e0; --panel:#f6f8fa; --accent:#0969da;
        --warn-fg:#7d4e00; --warn-bg:#fff8c5; --warn-line:#d4a72c; --ok-fg:#1a7f37; --ok-bg:#dafbe1; }
* { box-sizing: border-box; }
html { -webkit-text-size-adjust: 100%; }
body { margin: 0; color: var(--fg); background: #fff;
       font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif; }
main { max-width: 1120px; margin: 0 auto; padding: 24px 20px 48px; }
h1 { font-size: 1.6rem; margin: 0 0 2px; line-height: 1.25; overflow-wrap: anywhere; }
h2 { font-size: 1.15rem; margin: 32px 0 12px; padding-bottom: 6px; border-bottom: 1px solid var(--line); }
h3 { font-size: 0.95rem; margin: 0 0 8px; color: var(--muted); font-weight: 600; }
.sub { color: var(--muted); margin: 0 0 16px; }
.notice { border: 1px solid; border-left-width: 5px; border-radius: 6px; padding: 10px 14px; margin: 16px 0; }
.notice.warn { color: var(--warn-fg); background: var(--warn-bg); border-color: var(--warn-line); }
.notice.ok { color: var(--ok-fg); background: var(--ok-bg); border-color: #4ac26b; }
.notice strong { display: block; margin-bottom: 4px; }
.notice ul { margin: 0; padding-left: 20px; }
.notice li { margin: 2px 0; overflow-wrap: anywhere; }
.facts { display: grid; grid-template-columns: repeat(auto-fill, minmax(200px, 1fr)); gap: 8px 20px;
         margin: 0; padding: 14px 16px; background: var(--panel); border: 1px solid var(--line); border-radius: 6px; }
.facts div { min-width: 0; }
.facts dt { color: var(--muted); font-size: 0.8rem; text-transform: uppercase; letter-spacing: .04em; }
.facts dd { margin: 0; font-weight: 600; overflow-wrap: anywhere; }
.two { display: grid; grid-template-columns: minmax(280px, 420px) 1fr; gap: 24px; align-items: start; }
@media (max-width: 760px) { .two { grid-template-columns: 1fr; } }
.card { border: 1px solid var(--line); border-radius: 6px; padding: 12px; background: #fff; }
svg { display: block; width: 100%; height: auto; }
svg text { font-family: inherit; fill: var(--fg); }
svg .muted { fill: var(--muted); font-size: 11px; }
svg .axis { stroke: var(--muted); stroke-width: 1; fill: none; }
svg .grid { stroke: var(--line); stroke-width: 1; fill: none; }
svg .ring { stroke: var(--line); stroke-width: 1; fill: none; stroke-dasharray: 4 3; }
svg .horizon { stroke: var(--muted); stroke-width: 1.5; fill: var(--panel); }
svg .light { fill: var(--accent); stroke: #fff; stroke-width: 1.5; }
svg .label { font-size: 11px; paint-order: stroke; stroke: #fff; stroke-width: 3px; stroke-linejoin: round; }
svg .bar { fill: var(--accent); }
svg .title { font-size: 12px; font-weight: 600; }
.maps { display: grid; grid-template-columns: repeat(auto-fill, minmax(240px, 1fr)); gap: 16px; }
figure { margin: 0; border: 1px solid var(--line); border-radius: 6px; overflow: hidden; background: var(--panel);
         break-inside: avoid; }
figure img { display: block; width: 100%; height: auto; background: #fff; }
figcaption { padding: 8px 10px; font-size: 0.85rem; border-top: 1px solid var(--line); overflow-wrap: anywhere; }
figcaption span { color: var(--muted); }
table { border-collapse: collapse; width: 100%; font-size: 0.9rem; }
th, td { text-align: left; padding: 5px 10px; border-bottom: 1px solid var(--line); vertical-align: top; }
th { color: var(--muted); font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tbody th { color: var(--fg); font-weight: 500; overflow-wrap: anywhere; }
.scroll { max-height: 320px; overflow: auto; }
.note { color: var(--muted); font-size: 0.85rem; margin: 8px 0 0; }
.empty { color: var(--muted); font-style: italic; }
footer { margin-top: 40px; color: var(--muted); font-size: 0.8rem; }
@page { margin: 14mm; }
@media print {
  body { font-size: 10pt; }
  main { max-width: none; padding: 0; }
  h2 { break-after: avoid; }
  .card, figure, table, .notice, .facts { break-inside: avoid; }
  .scroll { max-height: none; overflow: visible; }
  .maps { grid-template-columns: repeat(3, 1fr); }
  .two { grid-template-columns: 1fr 1fr; }
  .notice, .facts, figure, .horizon { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
}
"""


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _fmt(value: Any, unit: str = "") -> str:
    """A number or string for display (not yet escaped)."""
    if value is None:
        return "—"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (list, tuple, np.ndarray)):
        return " / ".join(_fmt(v) for v in value) + (f" {unit}" if unit and unit != "%" else "")
    if isinstance(value, numbers.Integral):
        text = f"{int(value):,}"
    elif isinstance(value, numbers.Real):
        v = float(value)
        if unit == "%":
            return "—" if not math.isfinite(v) else f"{100 * v:.1f} %"
        if unit == "°" and math.isfinite(v):
            return f"{v:.1f}°"
        if unit == "3dp" and math.isfinite(v):
            return f"{v:.3f}"
        if math.isnan(v):
            text = "NaN"
        elif math.isinf(v):
            text = "∞" if v > 0 else "−∞"
        elif v == 0:
            text = "0"
        elif abs(v) >= 1e6 or abs(v) < 1e-3:
            text = f"{v:.3e}"
        elif abs(v) >= 100:
            text = f"{v:,.1f}"
        else:
            text = f"{v:.4g}"
    else:
        return str(value)
    if unit in ("°", "×"):
        return text + unit
    return f"{text} {unit}" if unit else text


def _nice_step(span: float, target: int = 5) -> float:
    if not math.isfinite(span) or span <= 0:
        return 1.0
    raw = span / target
    power = 10.0 ** math.floor(math.log10(raw))
    for m in (1.0, 2.0, 2.5, 5.0, 10.0):
        if raw <= m * power:
            return m * power
    return 10.0 * power


def _ticks(lo: float, hi: float, target: int = 5) -> list[float]:
    step = _nice_step(hi - lo, target)
    start = math.ceil(lo / step - 1e-9) * step
    ticks: list[float] = []
    t = start
    while t <= hi + 1e-9 * step and len(ticks) < 50:
        ticks.append(0.0 if abs(t) < step * 1e-9 else t)
        t += step
    return ticks


def _tick_label(v: float, step: float) -> str:
    if v == 0:
        return "0"
    if abs(v) >= 1e5 or abs(v) < 1e-3:
        return f"{v:.1e}"
    decimals = max(0, -math.floor(math.log10(step)) + (1 if step / 10 ** math.floor(math.log10(step)) == 2.5 else 0))
    return f"{v:,.{decimals}f}"


# --- charts ---------------------------------------------------------------------------------


def polar_plot_svg(lights: np.ndarray, names: list[str] | None = None) -> str:
    """The light layout seen from above as inline SVG.

    Radius is proportional to slant (rings at 30°, 60° and 90°, the outer
    one the horizon); angle is the tilt, counter-clockwise from +x (the
    image's right), so +y (the image's top) points up.  Each light is a
    ``<circle class="light" data-index=k>``; the horizon is
    ``<circle class="horizon">``, whose centre is the camera axis.
    """
    width, height, c, cy, R = 440.0, 400.0, 220.0, 188.0, 150.0
    L = np.asarray(lights, dtype=np.float64).reshape(-1, 3) if np.size(lights) else np.zeros((0, 3))
    parts = [
        f'<svg viewBox="0 0 {width:g} {height:g}" role="img" aria-labelledby="polar-title">',
        '<title id="polar-title">Light layout seen from above: radius proportional to slant, '
        "angle = tilt counter-clockwise from +x</title>",
        f'<circle class="horizon" cx="{c:g}" cy="{cy:g}" r="{R:g}"/>',
    ]
    for ring in (30, 60):
        parts.append(f'<circle class="ring" cx="{c:g}" cy="{cy:g}" r="{R * ring / 90:g}"/>')
    for deg in range(0, 360, 45):
        a = math.radians(deg)
        parts.append(
            f'<line class="{"axis" if deg % 90 == 0 else "grid"}" x1="{c:g}" y1="{cy:g}" '
            f'x2="{c + R * math.cos(a):.2f}" y2="{cy - R * math.sin(a):.2f}"/>'
        )
    for ring in (30, 60, 90):
        r = R * ring / 90
        a = math.radians(-22.5)  # slant labels below the +x axis, between two spokes
        parts.append(
            f'<text class="muted" x="{c + r * math.cos(a) + 3:.2f}" y="{cy - r * math.sin(a) + 4:.2f}">'
            f"{ring}°</text>"
        )
    # Tilt labels just outside the rim, with the axis names.
    rim = [
        ("start", c + R + 6, cy + 4, "0°", "(+x, right)"),
        ("middle", c, cy - R - 8, "90° (+y, top)", None),
        ("end", c - R - 6, cy + 4, "180°", None),
        ("middle", c, cy + R + 16, "270°", None),
    ]
    for anchor, x, y, text, second in rim:
        parts.append(f'<text class="muted" text-anchor="{anchor}" x="{x:g}" y="{y:g}">{text}</text>')
        if second:
            parts.append(f'<text class="muted" text-anchor="{anchor}" x="{x:g}" y="{y + 14:g}">{second}</text>')
    parts.append(
        f'<text class="muted" text-anchor="middle" x="{c:g}" y="{height - 8:g}">'
        "radius ∝ slant (rings at 30°, 60°, 90°) · tilt counter-clockwise from +x</text>"
    )

    if L.shape[0]:
        with np.errstate(invalid="ignore", divide="ignore"):
            tilts, slants = tilt_slant_from_direction(L)
        label_names = len(L) <= MAX_NAMED_LABELS and names is not None
        for k in range(L.shape[0]):
            tilt, slant = float(tilts[k]), float(slants[k])
            if not (math.isfinite(tilt) and math.isfinite(slant)):
                continue
            r = R * min(slant, 95.0) / 90.0
            a = math.radians(tilt)
            x, y = c + r * math.cos(a), cy - r * math.sin(a)  # SVG y grows downward
            full = names[k] if names is not None and k < len(names) else f"light {k + 1}"
            text = full if label_names else str(k + 1)
            if len(text) > 16:
                text = text[:15] + "…"
            ca, sa = (math.cos(a), math.sin(a)) if r > 1e-6 else (1.0, 0.0)
            anchor = "start" if ca > 0.35 else "end" if ca < -0.35 else "middle"
            lx, ly = x + 9 * ca, y - 9 * sa + 4 - 4 * sa
            parts.append(
                f'<circle class="light" data-index="{k}" cx="{x:.2f}" cy="{y:.2f}" r="5">'
                f"<title>{_e(full)}: tilt {tilt:.1f}°, slant {slant:.1f}°</title></circle>"
            )
            parts.append(f'<text class="label" text-anchor="{anchor}" x="{lx:.2f}" y="{ly:.2f}">{_e(text)}</text>')
    parts.append("</svg>")
    return "".join(parts)


def histogram_svg(edges: np.ndarray, counts: np.ndarray, *, x_label: str = "Residual", y_label: str = "Count") -> str:
    """A bar chart of a histogram (bin ``edges`` of length B+1, ``counts`` of length B) as inline SVG."""
    edges = np.asarray(edges, dtype=np.float64).ravel()
    counts = np.asarray(counts, dtype=np.float64).ravel()
    if edges.size != counts.size + 1:
        raise ValueError(
            f"residual_histogram needs B+1 edges for B counts, got {edges.size} edges and {counts.size} counts; "
            "pass np.histogram's (counts, edges)"
        )
    if counts.size and (not np.all(np.isfinite(edges)) or np.any(np.diff(edges) <= 0)):
        raise ValueError("residual_histogram edges must be finite and strictly increasing")
    if np.any(~np.isfinite(counts)) or np.any(counts < 0):
        raise ValueError("residual_histogram counts must be finite and non-negative")
    W, H, left, right, top, bottom = 640.0, 280.0, 64.0, 16.0, 14.0, 50.0
    pw, ph = W - left - right, H - top - bottom
    parts = [
        f'<svg viewBox="0 0 {W:g} {H:g}" role="img" aria-labelledby="hist-title">',
        f"<title id=\"hist-title\">Histogram: {_e(y_label)} per {_e(x_label.lower())} bin</title>",
    ]
    if counts.size == 0:
        parts.append(f'<text class="muted" x="{W / 2:g}" y="{H / 2:g}" text-anchor="middle">no residuals</text></svg>')
        return "".join(parts)
    lo, hi = float(edges[0]), float(edges[-1])
    top_count = float(counts.max()) if counts.max() > 0 else 1.0
    y_step = _nice_step(top_count)
    y_max = math.ceil(top_count / y_step - 1e-9) * y_step  # the top gridline is at or above the tallest bar
    y_ticks = _ticks(0.0, y_max)

    def sx(v: float) -> float:
        return left + (v - lo) / (hi - lo) * pw

    def sy(v: float) -> float:
        return top + ph - v / y_max * ph

    for t in y_ticks:
        parts.append(f'<line class="grid" x1="{left:g}" x2="{W - right:g}" y1="{sy(t):.2f}" y2="{sy(t):.2f}"/>')
        parts.append(
            f'<text class="muted" text-anchor="end" x="{left - 6:g}" y="{sy(t) + 4:.2f}">{_tick_label(t, y_step)}</text>'
        )
    for a, b, n in zip(edges[:-1], edges[1:], counts, strict=True):
        if n <= 0:
            continue
        x0, x1 = sx(float(a)), sx(float(b))
        width = max(x1 - x0 - (0.6 if x1 - x0 > 3 else 0.0), 0.5)
        parts.append(
            f'<rect class="bar" x="{x0:.2f}" y="{sy(float(n)):.2f}" width="{width:.2f}" '
            f'height="{top + ph - sy(float(n)):.2f}"><title>{_fmt(float(a))} to {_fmt(float(b))}: '
            f"{_fmt(int(n) if float(n).is_integer() else float(n))}</title></rect>"
        )
    parts.append(f'<line class="axis" x1="{left:g}" x2="{W - right:g}" y1="{top + ph:g}" y2="{top + ph:g}"/>')
    parts.append(f'<line class="axis" x1="{left:g}" x2="{left:g}" y1="{top:g}" y2="{top + ph:g}"/>')
    x_step = _nice_step(hi - lo, 6)
    for t in _ticks(lo, hi, 6):
        parts.append(f'<line class="axis" x1="{sx(t):.2f}" x2="{sx(t):.2f}" y1="{top + ph:g}" y2="{top + ph + 4:g}"/>')
        parts.append(
            f'<text class="muted" text-anchor="middle" x="{sx(t):.2f}" y="{top + ph + 17:g}">{_tick_label(t, x_step)}</text>'
        )
    parts.append(f'<text class="title" text-anchor="middle" x="{left + pw / 2:g}" y="{H - 8:g}">{_e(x_label)}</text>')
    parts.append(
        f'<text class="title" text-anchor="middle" transform="translate(14 {top + ph / 2:g}) rotate(-90)">'
        f"{_e(y_label)}</text>"
    )
    parts.append("</svg>")
    return "".join(parts)


# --- page parts -----------------------------------------------------------------------------


def _png(key: str, data: Any) -> bytes:
    if isinstance(data, np.ndarray):
        return encode_png(data)
    if isinstance(data, (bytes, bytearray, memoryview)):
        data = bytes(data)
        if data.startswith(PNG_SIGNATURE):
            return data
    raise ValueError(
        f"images[{key!r}] is not PNG data; pass PNG bytes (selvedge.maps.io.encode_png) or a uint8/uint16 array"
    )


def _png_size(data: bytes) -> tuple[int, int] | None:
    if len(data) >= 24 and data[12:16] == b"IHDR":
        return struct.unpack(">II", data[16:24])
    return None


def _figure(key: str, data: Any) -> str:
    png = _png(key, data)
    size = _png_size(png)
    dims = f' width="{size[0]}" height="{size[1]}"' if size else ""
    uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    caption = f"<strong>{_e(key)}</strong>"
    if str(key) in MAP_CAPTIONS:
        caption += f" <span>— {_e(MAP_CAPTIONS[str(key)])}</span>"
    if size:
        caption += f" <span>· {size[0]} × {size[1]}</span>"
    return f'<figure><img src="{uri}" alt="{_e(key)} map"{dims}><figcaption>{caption}</figcaption></figure>'


def _assessment_dict(value: Any) -> dict[str, Any]:
    if value is None:
        return {}
    if hasattr(value, "to_dict"):
        value = value.to_dict()
    return dict(value) if isinstance(value, dict) else {}


def _assessment_table(assessment: dict[str, Any]) -> str:
    rows = []
    shown = set()
    for key, label, unit in ASSESSMENT_ROWS:
        if key in assessment:
            shown.add(key)
            rows.append(f'<tr><th scope="row">{_e(label)}</th><td class="num">{_e(_fmt(assessment[key], unit))}</td></tr>')
    for key, value in assessment.items():
        if key in shown or key in _ASSESSMENT_SKIP:
            continue
        if isinstance(value, (dict, list, tuple)) and not (
            isinstance(value, (list, tuple)) and len(value) <= 4 and all(isinstance(v, numbers.Number) for v in value)
        ):
            continue
        rows.append(
            f'<tr><th scope="row">{_e(str(key).replace("_", " "))}</th><td class="num">{_e(_fmt(value))}</td></tr>'
        )
    if not rows:
        return ""
    return f"<table><tbody>{''.join(rows)}</tbody></table>"


def _lights_table(lights: np.ndarray, names: list[str] | None) -> str:
    L = np.asarray(lights, dtype=np.float64).reshape(-1, 3) if np.size(lights) else np.zeros((0, 3))
    if not L.shape[0]:
        return '<p class="empty">No lights given.</p>'
    with np.errstate(invalid="ignore", divide="ignore"):
        tilts, slants = tilt_slant_from_direction(L)
        unit = L / np.linalg.norm(L, axis=1, keepdims=True)
    rows = []
    for k in range(L.shape[0]):
        name = names[k] if names is not None and k < len(names) else f"light {k + 1}"
        rows.append(
            f'<tr><td class="num">{k + 1}</td><th scope="row">{_e(name)}</th>'
            f'<td class="num">{_e(_fmt(float(tilts[k]), "°"))}</td><td class="num">{_e(_fmt(float(slants[k]), "°"))}</td>'
            f'<td class="num">{" ".join(f"{v if abs(v) >= 5e-4 else 0.0:+.3f}" for v in unit[k])}</td></tr>'
        )
    return (
        '<div class="scroll"><table><thead><tr><th>#</th><th>Image</th><th>Tilt</th><th>Slant</th>'
        f"<th>Direction x y z</th></tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
    )


def _num_class(value: Any) -> str:
    numeric = isinstance(value, numbers.Number) and not isinstance(value, (bool, np.bool_))
    return ' class="num"' if numeric or isinstance(value, (list, tuple)) else ""


def _stats_table(statistics: Any) -> str:
    if not isinstance(statistics, dict) or not statistics:
        return '<p class="empty">No statistics recorded.</p>'
    rows = "".join(
        f'<tr><th scope="row">{_e(str(key).replace("_", " "))}</th>'
        f'<td{_num_class(value)}>{_e(_fmt(value))}</td></tr>'
        for key, value in statistics.items()
    )
    return f"<table><thead><tr><th>Statistic</th><th>Value</th></tr></thead><tbody>{rows}</tbody></table>"


def _image_size(value: Any) -> str:
    if isinstance(value, (list, tuple)) and len(value) == 2:
        return f"{_fmt(value[0])} × {_fmt(value[1])} px"
    return _fmt(value)


def render_report(
    summary: dict,
    *,
    images: dict[str, bytes],
    lights: np.ndarray,
    residual_histogram: tuple[np.ndarray, np.ndarray],
    warnings: list[str],
    light_names: list[str] | None = None,
) -> str:
    """One self-contained HTML page describing a capture and its results.

    Parameters
    ----------
    summary : dict
        What the run recorded.  Keys read (all optional): ``metadata``
        (dict; its ``name`` titles the page, other entries are listed),
        ``input`` (the capture folder, the title when there is no name),
        ``date``, ``format`` (input format), ``method`` (solver),
        ``image_size`` ([width, height]), ``pixel_size_mm``, ``integration``,
        ``statistics`` (flat dict of name → number or string),
        ``light_model``, ``color_space`` and ``flatten`` (short texts),
        ``lights_assessment`` (a dict such as
        :meth:`~selvedge.capture.planning.LayoutAssessment.to_dict`, or the
        assessment itself), ``light_names`` (image name per light).
    images : dict of str to bytes
        PNG bytes per map (``albedo``, ``normal``, ``height``, ``gloss``,
        ``confidence`` first, then any others); uint8/uint16 arrays are
        encoded with :func:`selvedge.maps.io.encode_png`.
    lights : ndarray, shape (K, 3)
        Vectors toward the lights, drawn as a polar plot (radius ∝ slant).
    residual_histogram : (counts, edges)
        Counts (B) and bin edges (B+1), in the order ``np.histogram`` returns them.
    warnings : list of str
        Shown at the top; the assessment's own warnings are added if missing.
    light_names : list of str, optional
        Labels for the lights; default ``summary["light_names"]``, then the
        assessment's names, then numbers.

    Returns
    -------
    str
        The HTML document.

    Raises
    ------
    ValueError
        An image that is not PNG data, or a malformed histogram.
    """
    summary = dict(summary or {})
    metadata_entry = summary.get("metadata")
    metadata = metadata_entry if isinstance(metadata_entry, dict) else {}
    assessment = _assessment_dict(summary.get("lights_assessment"))
    names = light_names if light_names is not None else summary.get("light_names") or assessment.get("names")
    names = [str(n) for n in names] if names else None
    input_folder = summary.get("input")
    title = metadata.get("name") or input_folder or "Untitled capture"
    date = summary.get("date") or datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")

    all_warnings: list[str] = []
    for w in list(warnings or []) + list(assessment.get("warnings") or []):
        if str(w) not in all_warnings:
            all_warnings.append(str(w))
    if all_warnings:
        items = "".join(f"<li>{_e(w)}</li>" for w in all_warnings)
        count = len(all_warnings)
        notice = (
            f'<section class="notice warn" aria-label="Warnings"><strong>{count} '
            f'warning{"s" if count != 1 else ""}</strong><ul>{items}</ul></section>'
        )
    else:
        notice = '<section class="notice ok" aria-label="Warnings"><strong>No warnings</strong></section>'

    pixel = summary.get("pixel_size_mm")
    facts = [
        ("Input folder", _fmt(input_folder)),
        ("Input format", _fmt(summary.get("format"))),
        ("Method", _fmt(summary.get("method"))),
        ("Image size", _image_size(summary.get("image_size"))),
        ("Pixel size", _fmt(pixel, "mm") if pixel is not None else "—"),
        ("Integration", _fmt(summary.get("integration"))),
        ("Lights", _fmt(int(np.asarray(lights).reshape(-1, 3).shape[0]) if np.size(lights) else 0)),
    ]
    facts += [(label, _fmt(summary[key])) for key, label in
              (("light_model", "Light model"), ("color_space", "Colour space"), ("flatten", "Flattened"))
              if summary.get(key)]
    facts += [(str(k).replace("_", " ").capitalize(), _fmt(v)) for k, v in metadata.items() if k != "name"]
    facts_html = "".join(f"<div><dt>{_e(k)}</dt><dd>{_e(v)}</dd></div>" for k, v in facts)

    keys = [k for k in MAP_ORDER if k in images] + [k for k in images if k not in MAP_ORDER]
    maps_html = (
        f'<div class="maps">{"".join(_figure(k, images[k]) for k in keys)}</div>'
        if keys
        else '<p class="empty">No maps were produced.</p>'
    )

    counts, edges = residual_histogram
    assessment_html = _assessment_table(assessment)
    layout_side = (
        f'<div><h3>Layout figures</h3>{assessment_html}<h3 style="margin-top:16px">Lights</h3>'
        if assessment_html
        else "<div><h3>Lights</h3>"
    ) + _lights_table(lights, names) + "</div>"

    body = f"""<main>
<header>
<h1>{_e(title)}</h1>
<p class="sub">Selvedge capture report · {_e(date)}</p>
</header>
{notice}
<dl class="facts">{facts_html}</dl>
<section aria-labelledby="h-lights">
<h2 id="h-lights">Light layout</h2>
<div class="two">
<div class="card">{polar_plot_svg(lights, names)}
<p class="note">Seen from the camera: radius proportional to slant (centre overhead, rim at the horizon),
angle is the tilt counter-clockwise from +x (the image's right).</p></div>
{layout_side}
</div>
</section>
<section aria-labelledby="h-maps">
<h2 id="h-maps">Maps</h2>
{maps_html}
</section>
<section aria-labelledby="h-residuals">
<h2 id="h-residuals">Residuals</h2>
<div class="card">{histogram_svg(edges, counts)}</div>
<p class="note">Fit residuals: observed against re-rendered intensity, over all pixels and images.</p>
</section>
<section aria-labelledby="h-stats">
<h2 id="h-stats">Statistics</h2>
{_stats_table(summary.get("statistics"))}
</section>
{FOOTER}
</main>"""
    return html_document(f"{title} · Selvedge capture report", body)


#: The last line of every report page.
FOOTER = (f"<footer>Generated by Selvedge {_e(selvedge.__version__)}. This page is self-contained: it loads "
          "nothing from elsewhere.</footer>")


def html_document(title: str, body: str, *, extra_css: str = "") -> str:
    """A whole self-contained report page: the shared head and CSS around ``body`` (``title`` is escaped)."""
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        '<meta name="generator" content="Selvedge">\n'
        f"<title>{_e(title)}</title>\n"
        f"<style>{CSS}{extra_css}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n"
    )
