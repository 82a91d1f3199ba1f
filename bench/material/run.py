"""The measured material: what the shading fit recovers from a capture's photographs, and the photo check
with the fitted material against the fixed parameters, on the demo's swatches and a glossy satin.

Each swatch is synthesised as ``selvedge demo`` makes it (the six kinds, the first demo sample of each;
256² unless ``--size``), captured, its material fitted and its normals re-solved as ingest does
(:mod:`selvedge.catalogue.photocheck`), and every photograph checked as the sample page checks it
(:func:`selvedge.capture.material.photo_check`: the page's shader numerics in Python); each swatch's fit
and re-solve time is recorded too (the timing benchmark proper, against a floor, is ``timing.py``).
Writes bench/material/results.md and results.json.

    .venv/bin/python bench/material/run.py [--size 256]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO / "bench"))

from machine import host_info, source_hash  # noqa: E402

from selvedge.catalogue.photocheck import demo_swatches, measure  # noqa: E402


def _truth(options: dict) -> str:
    parts = [f"s {options['specular']:g}", f"m {options.get('shininess', 40.0):g}"]
    if options.get("anisotropy"):
        parts.append(f"a {options['anisotropy']:g} at {options['anisotropy_angle']:g}°")
    if options.get("sheen_colour"):
        colour = "/".join(f"{v:g}" for v in options["sheen_colour"])
        parts.append(f"sheen {colour} r {options['sheen_roughness']:g}")
    return ", ".join(parts)


def _fitted(fit) -> str:
    parts = [f"s {fit.specular:.3f}", f"m {fit.shininess:.1f}" if fit.shininess else "no highlight"]
    if fit.anisotropy:
        parts.append(f"a {fit.anisotropy:.3f} at {fit.anisotropy_angle:.1f}°")
    if fit.sheen_roughness is not None:
        colour = "/".join(f"{v:.3f}" for v in fit.sheen_colour)
        parts.append(f"sheen {colour} r {fit.sheen_roughness:.3f}")
    return ", ".join(parts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=256)
    args = parser.parse_args()
    load = os.getloadavg()[0]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        for swatch in demo_swatches(base, size=args.size):
            m = measure(swatch, base / f"{swatch.folder.name}-maps")
            fitted = [c.fitted_mean for c in m.checks]
            fixed = [c.fixed_mean for c in m.checks]
            rows.append({
                "swatch": swatch.name, "kind": swatch.kind, "truth": _truth(swatch.options), "fit": _fitted(m.fit),
                "fit_s": m.fit_seconds, "refine_s": m.refine_seconds,
                "normal_error_ps_deg": m.normal_error_ps, "normal_error_stored_deg": m.normal_error_refined,
                "fitted_mean": statistics.fmean(fitted), "fixed_mean": statistics.fmean(fixed),
                "fitted_rms": statistics.fmean(c.fitted_rms for c in m.checks),
                "fixed_rms": statistics.fmean(c.fixed_rms for c in m.checks),
                "photos_fitted_lower": sum(f < x for f, x in zip(fitted, fixed, strict=True)), "photos": len(fitted),
            })
            print(rows[-1], file=sys.stderr, flush=True)
    lines = [
        "# Measured material: fit from the photographs, and the photo check", "",
        f"{datetime.now(timezone.utc).isoformat(timespec='seconds')}, `bench/material/run.py --size {args.size}`; "
        "each swatch synthesised as `selvedge demo` makes it (the first demo sample of each kind: its lights, "
        "specular, cast shadows, noise 0.001, colours, seed) plus a glossy satin, captured (`robust`), fitted "
        "and its normals re-solved as ingest does, every photograph checked as the sample page checks it "
        "(`selvedge.capture.material.photo_check`). Photo check: mean |photo − re-render| in % of the "
        "photo's mean, averaged over the swatch's photographs.", "",
        "| swatch | rendered with | fitted from the photographs | normals: PS → stored (mean °) "
        "| photo check, fitted | fixed | photos fitted lower |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(f"| {r['swatch']} | {r['truth']} | {r['fit']} | {r['normal_error_ps_deg']:.2f} → "
                     f"{r['normal_error_stored_deg']:.2f} | **{r['fitted_mean']:.2f} %** | {r['fixed_mean']:.2f} % "
                     f"| {r['photos_fitted_lower']} of {r['photos']} |")
    fit_s = [r["fit_s"] for r in rows]
    refine_s = [r["refine_s"] for r in rows]
    lines += ["", f"Time per swatch ({args.size}², one run each, wall clock, load average {load:.1f} at the start): "
              f"fit {min(fit_s):.2f}–{max(fit_s):.2f} s, "
              f"re-solving every pixel's normal {min(refine_s):.2f}–{max(refine_s):.2f} s; against a floor, at 256² "
              "and 512², in [timing.md](timing.md) (`bench/material/timing.py`).", ""]
    (HERE / "results.md").write_text("\n".join(lines) + "\n")
    (HERE / "results.json").write_text(json.dumps({"rows": rows, "machine": host_info(),
                                                   "sources": source_hash()}, indent=2) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
