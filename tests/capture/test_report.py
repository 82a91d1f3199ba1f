"""The HTML capture report: self-contained, escaped, and the polar plot the right way up."""

from __future__ import annotations

import base64
import re
from html.parser import HTMLParser

import cv2
import numpy as np
import pytest

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.capture.planning import assess_layout, plan_lights
from selvedge.capture.report import histogram_svg, polar_plot_svg, render_report
from selvedge.maps.io import PNG_SIGNATURE, encode_png

EVIL = '<script>alert("x")</script>'


def sample_images() -> dict[str, bytes]:
    rng = np.random.default_rng(1)
    grey = (rng.random((24, 32)) * 255).astype(np.uint8)
    rgb = (rng.random((24, 32, 3)) * 255).astype(np.uint8)
    return {
        "normal": encode_png(rgb),
        "albedo": encode_png(rgb),
        "height": encode_png((rng.random((24, 32)) * 65535).astype(np.uint16)),
        "confidence": encode_png(grey),
        "weird <name>": encode_png(grey),
    }


def sample_summary(**overrides) -> dict:
    lights = plan_lights(6, slant=45.0)
    summary = {
        "metadata": {"name": "Harris tweed, herringbone", "supplier": "Mill & Co"},
        "input": "/captures/tweed-01",
        "date": "2025-03-04 10:20 UTC",
        "format": "capture.toml",
        "method": "robust least squares",
        "image_size": [32, 24],
        "pixel_size_mm": 0.05,
        "integration": "Frankot-Chellappa",
        "statistics": {"median_residual": 0.0123, "pixels_masked": 1234567, "solver": "irls", "rms_angle_deg": 1.5e-5},
        "lights_assessment": assess_layout(lights).to_dict(),
    }
    summary.update(overrides)
    return summary


def render(summary=None, **kw) -> str:
    lights = kw.pop("lights", plan_lights(6, slant=45.0))
    counts, edges = np.histogram(np.random.default_rng(0).normal(0, 0.02, 5000), bins=40)
    args = dict(images=sample_images(), lights=lights, residual_histogram=(counts, edges), warnings=["3 pixels saturated"])
    args.update(kw)
    return render_report(summary if summary is not None else sample_summary(), **args)


class Collector(HTMLParser):
    """Collect tags and check that non-void elements nest properly."""

    VOID = {"meta", "img", "br", "hr", "link", "input", "circle", "line", "rect", "path"}

    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.stack: list[str] = []
        self.errors: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_endtag(self, tag):
        if tag in self.VOID and (not self.stack or self.stack[-1] != tag):
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"unexpected </{tag}>, open: {self.stack[-3:]}")
        else:
            self.stack.pop()


def parse(page: str) -> Collector:
    c = Collector()
    c.feed(page)
    c.close()
    return c


def test_complete_document():
    page = render()
    assert page.startswith("<!DOCTYPE html>")
    assert '<html lang="en">' in page and '<meta charset="utf-8">' in page
    assert re.search(r"<title>[^<]+</title>", page)
    assert page.rstrip().endswith("</html>")
    parsed = parse(page)
    assert parsed.errors == [] and parsed.stack == []
    imgs = [a for t, a in parsed.tags if t == "img"]
    assert imgs and all(a.get("alt") for a in imgs)


def test_self_contained():
    page = render()
    assert "http://" not in page and "https://" not in page
    assert 'src="/' not in page and "src='/" not in page
    assert "url(" not in page and "@import" not in page
    assert "<script" not in page.lower()
    assert "<link" not in page.lower()


def test_one_svg_per_chart():
    page = render()
    assert page.count("<svg") == 2  # polar plot and histogram
    assert page.count("</svg>") == 2


def test_every_image_is_an_embedded_png():
    images = sample_images()
    page = render(images=images)
    uris = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(uris) == len(images)
    decoded = [base64.b64decode(u, validate=True) for u in uris]
    for data in decoded:
        assert data.startswith(PNG_SIGNATURE)
        assert cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED) is not None
    assert sorted(decoded) == sorted(images.values())
    # Known maps first, in their order, then the others; each captioned with its key.
    order = [m.group(1) for m in re.finditer(r"<figcaption><strong>([^<]*)</strong>", page)]
    assert order == ["albedo", "normal", "height", "confidence", "weird &lt;name&gt;"]


def test_arrays_are_encoded_and_non_png_refused():
    page = render(images={"gloss": np.zeros((4, 5), np.uint8)})
    assert page.count("data:image/png;base64,") == 1
    with pytest.raises(ValueError, match="not PNG"):
        render(images={"albedo": b"GIF89a..."})


def test_malicious_strings_are_escaped():
    summary = sample_summary(
        metadata={"name": EVIL, "notes": '"><img src=x onerror=alert(1)>'},
        statistics={EVIL: EVIL},
        method=EVIL,
    )
    page = render(summary, warnings=[EVIL], images={EVIL: encode_png(np.zeros((2, 2), np.uint8))},
                  light_names=[EVIL] * 6)
    assert "<script" not in page.lower()
    assert "<img src=x" not in page
    assert "&lt;script&gt;" in page
    assert f"<title>{EVIL}" not in page
    assert parse(page).errors == []


def test_name_falls_back_to_input_folder():
    page = render(sample_summary(metadata={}))
    assert "<h1>/captures/tweed-01</h1>" in page


def test_header_facts_and_tables():
    page = render()
    for text in ("Harris tweed, herringbone", "2025-03-04 10:20 UTC", "capture.toml", "robust least squares",
                 "32 × 24 px", "0.05 mm", "Frankot-Chellappa", "Mill &amp; Co"):
        assert text in page
    # Statistics: numbers formatted, strings kept.
    assert "1,234,567" in page and "0.0123" in page and "1.500e-05" in page and "irls" in page
    assert "median residual" in page
    # Light-layout figures from the assessment.
    assert "Condition number" in page and "Noise amplification" in page and "Efficiency" in page


def test_warnings_on_top_or_none():
    page = render()
    assert "3 pixels saturated" in page
    assert page.index("3 pixels saturated") < page.index('id="h-lights"')
    bad = assess_layout(plan_lights(3, slant=45.0))
    page = render(sample_summary(lights_assessment=bad), lights=plan_lights(3, slant=45.0), warnings=[])
    assert "only 3 lights" in page and "1 warning<" in page
    clean = render(sample_summary(), warnings=[])
    assert "No warnings" in clean


def circles(svg: str) -> tuple[tuple[float, float], dict[int, tuple[float, float]]]:
    horizon = re.search(r'<circle class="horizon" cx="([-\d.]+)" cy="([-\d.]+)"', svg)
    centre = (float(horizon.group(1)), float(horizon.group(2)))
    dots = {
        int(m.group(1)): (float(m.group(2)), float(m.group(3)))
        for m in re.finditer(r'<circle class="light" data-index="(\d+)" cx="([-\d.]+)" cy="([-\d.]+)"', svg)
    }
    return centre, dots


def test_polar_plot_orientation():
    L = direction_from_tilt_slant(np.array([0.0, 90.0, 180.0, 270.0, 0.0]), np.array([60.0, 60.0, 60.0, 60.0, 0.0]))
    (cx, cy), dots = circles(polar_plot_svg(L, ["right", "up", "left", "down", "overhead"]))
    assert dots[0][0] > cx + 50 and dots[0][1] == pytest.approx(cy, abs=1e-6)  # tilt 0: right of centre
    assert dots[1][1] < cy - 50 and dots[1][0] == pytest.approx(cx, abs=1e-6)  # tilt 90: above (SVG y down)
    assert dots[2][0] < cx - 50  # tilt 180: left
    assert dots[3][1] > cy + 50  # tilt 270: below
    assert dots[4] == pytest.approx((cx, cy), abs=1e-6)  # overhead at the centre


def test_polar_radius_proportional_to_slant():
    L = direction_from_tilt_slant(np.array([0.0, 0.0, 45.0]), np.array([30.0, 60.0, 90.0 - 1e-9]))
    svg = polar_plot_svg(L)
    (cx, cy), dots = circles(svg)
    r = [np.hypot(x - cx, y - cy) for x, y in (dots[0], dots[1], dots[2])]
    assert r[1] == pytest.approx(2 * r[0], rel=1e-3) and r[2] == pytest.approx(3 * r[0], rel=1e-3)
    R = float(re.search(r'<circle class="horizon"[^>]* r="([\d.]+)"', svg).group(1))
    assert r[2] == pytest.approx(R, rel=1e-3)


def test_polar_labels_use_names_and_numbers():
    page = render(light_names=[f"IMG_{k:04d}.JPG" for k in range(6)])
    assert ">IMG_0003.JPG</text>" in page
    many = plan_lights(40, slant=45.0)
    svg = polar_plot_svg(many, [f"image-{k}" for k in range(40)])
    assert ">40</text>" in svg and ">image-3</text>" not in svg
    assert "image-3: tilt" in svg  # the full name stays in the tooltip


def test_histogram_svg():
    edges = np.linspace(-1, 1, 11)
    counts = np.array([0, 1, 5, 20, 50, 40, 15, 4, 1, 0])
    svg = histogram_svg(edges, counts)
    assert svg.count('<rect class="bar"') == 8  # empty bins draw nothing
    heights = [float(h) for h in re.findall(r'<rect class="bar"[^>]* height="([\d.]+)"', svg)]
    assert heights[3] == max(heights)
    assert "Residual" in svg and "Count" in svg
    with pytest.raises(ValueError, match="edges"):
        histogram_svg(edges[:-1], counts)
    with pytest.raises(ValueError, match="increasing"):
        histogram_svg(edges[::-1], counts)
    assert "no residuals" in histogram_svg(np.array([0.0]), np.array([]))


def test_write_preview(tmp_path):
    page = render()
    path = tmp_path / "report.html"
    path.write_text(page, encoding="utf-8")
    assert path.stat().st_size > 1000
