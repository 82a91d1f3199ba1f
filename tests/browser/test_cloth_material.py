"""The cloth shading draws three.js's physical material with sheen, where their models agree.

The cloth shading has its own fragment shader (web/src/viewer/shading/clothShader.ts: each map read once,
each term computed once, for the cases the viewer draws), on MeshPhysicalMaterial's parameters and
uniforms. web/tests/pages/clothVsPhysical.ts draws a sphere with it and with three.js's own
MeshPhysicalMaterial copied from it — lights of every kind it handles, a tilted relief in either tangent
frame, anisotropy, no maps, linear output — where the two models agree: a relief that is not filtered
(one texel, so the normals do not spread and the cloth adds no roughness and dims no diffuse) and the gloss
map's effect off. What differs is the interpolated tangent frame, not renormalised by the cloth shader,
and its sRGB encoding by square roots: a level at a few pixels. The page is bundled with the front end's
esbuild (Vite's) and run from a data page, so it needs no server. Measured: mean 0.000-0.008 of an 8-bit
level, max 1.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

WEB = Path(__file__).resolve().parents[2] / "web"
PAGE = WEB / "tests" / "pages" / "clothVsPhysical.ts"
ESBUILD = WEB / "node_modules" / ".bin" / "esbuild"


@pytest.fixture(scope="module")
def bundle(tmp_path_factory) -> str:
    if not ESBUILD.is_file():
        pytest.skip(f"{ESBUILD} is missing: run `make install` (npm ci in web/)")
    out = tmp_path_factory.mktemp("cloth") / "page.js"
    done = subprocess.run([str(ESBUILD), str(PAGE), "--bundle", "--minify", "--format=esm", f"--outfile={out}",
                           "--log-level=warning"], cwd=WEB, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return out.read_text()


def test_cloth_shading_draws_what_the_physical_material_draws(page, bundle):
    page.set_content("<!doctype html><body></body>")
    page.add_script_tag(content=bundle, type="module")
    page.wait_for_function("() => window.clothVsPhysical !== undefined")
    outcomes = page.evaluate("() => window.clothVsPhysical")
    assert len(outcomes) == 7, outcomes
    for name, outcome in outcomes.items():
        print(f"{name}: mean {outcome['meanDiff']:.4f} levels, max {outcome['maxDiff']}, "
              f"mean level {outcome['meanLevel']:.1f}")
        assert outcome["meanLevel"] > 5, (name, outcome)  # the sphere is drawn and lit
        assert outcome["meanDiff"] < 0.05, (name, outcome)
        assert outcome["maxDiff"] <= 2, (name, outcome)
