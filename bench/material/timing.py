"""The measured material's cost at ingest: the joint shading fit and the normals' re-solve, against a floor.

Each capture is synthesised with ground truth (8 lights at 45°, noise 0.001), captured (``robust``), then
fitted and re-solved as ingest does (``fit_capture(..., full_output=True)``, then
``refine_capture_normals(..., solved=...)``): an anisotropic twill, whose highlight bends photometric
stereo's normals by 12°, and a glossy satin with every lobe (anisotropic highlight and sheen), at 256² and
512².  The floor, measured in the same run on the same pixels, is one Lambertian least-squares solve of
every pixel (:func:`selvedge.capture.solvers.solve_least_squares`), so a busy machine slows both alike:
the ratios are the figures to compare between machines.  Times are the best of ``--runs`` (wall clock, the
CPU time of that run beside it), the runs interleaved (floor, fit, re-solve, floor, ...).  Accuracy is
measured as well: the fitted parameters against the rendered ones, the normals against the surface's.

    .venv/bin/python bench/material/timing.py [--runs 3] [--sizes 256 512] [--no-write]

Writes bench/material/timing.md and timing.json.  Exit status 1 when a target is missed: the fit at most
1 s per sample and the re-solve at most 3 s at 512² (best wall-clock time).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO / "bench"))

from machine import busy_seconds, host_info, source_hash  # noqa: E402

from selvedge.capture.formats import read_capture_folder  # noqa: E402
from selvedge.capture.material import fit_capture, refine_capture_normals  # noqa: E402
from selvedge.capture.material.pixels import capture_pixels  # noqa: E402
from selvedge.capture.pipeline import run_capture  # noqa: E402
from selvedge.capture.solvers import solve_least_squares  # noqa: E402
from selvedge.maps.encoding import decode_normals  # noqa: E402
from selvedge.maps.io import read_image, read_tiff  # noqa: E402
from selvedge.synth import default_lights, synthesize  # noqa: E402

#: Targets (seconds, best wall clock): the fit per sample, the re-solve at 512².
FIT_TARGET = 1.0
REFINE_TARGET_512 = 3.0

#: (name, kind, render options, colours, seed)
SWATCHES = [
    ("anisotropic twill", "twill", dict(specular=0.25, shininess=50.0, anisotropy=0.7, anisotropy_angle=30.0), None, 5),
    ("glossy satin, every lobe", "satin", dict(specular=0.3, shininess=80.0, anisotropy=0.8, anisotropy_angle=120.0,
                                               sheen_colour=(0.5, 0.5, 0.6), sheen_roughness=0.5), ["d8c08f"], 3),
]


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    cosine = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    return float(np.nanmean(np.degrees(np.arccos(cosine))))


def _parameter_errors(fit, truth: dict) -> dict:
    """Relative errors (%) of the fitted weights and shapes, the direction's in degrees."""
    errors = {"specular_pct": 100 * abs(fit.specular - truth["specular"]) / truth["specular"],
              "shininess_pct": 100 * abs((fit.shininess or 0.0) - truth["shininess"]) / truth["shininess"]}
    if truth.get("anisotropy"):
        errors["anisotropy_pct"] = 100 * abs(fit.anisotropy - truth["anisotropy"]) / truth["anisotropy"]
        d = ((fit.anisotropy_angle or 0.0) - truth["anisotropy_angle"]) % 180.0
        errors["angle_deg"] = min(d, 180.0 - d)
    if truth.get("sheen_colour"):
        colour = np.asarray(fit.sheen_colour)
        errors["sheen_colour_pct"] = float(100 * np.max(np.abs(colour - truth["sheen_colour"]) / truth["sheen_colour"]))
        errors["sheen_roughness_pct"] = 100 * abs((fit.sheen_roughness or 0.0) - truth["sheen_roughness"]) / \
            truth["sheen_roughness"]
    else:
        errors["spurious_sheen"] = float(max(fit.sheen_colour))
    return {key: round(float(value), 4) for key, value in errors.items()}


def _best_of(count: int, work) -> tuple[float, float]:
    """The shortest (wall, CPU) seconds of ``count`` calls of ``work``."""
    times = []
    for _ in range(count):
        wall, cpu = time.perf_counter(), time.process_time()
        work()
        times.append((time.perf_counter() - wall, time.process_time() - cpu))
    return min(times)


#: How the parameters' errors read in the table.
_LABELS = {"specular_pct": ("s", " %"), "shininess_pct": ("m", " %"), "anisotropy_pct": ("a", " %"),
           "angle_deg": ("direction", "°"), "sheen_colour_pct": ("sheen colour", " %"),
           "sheen_roughness_pct": ("sheen r", " %"), "spurious_sheen": ("sheen found", "")}


def measure(base: Path, name: str, kind: str, options: dict, colours, seed: int, size: int, runs: int) -> dict:
    folder = synthesize(base / f"{kind}-{size}", kind=kind, size=(size, size), lights=default_lights(8, slant=45.0),
                        colours=colours, seed=seed, noise=0.001, overwrite=True, **options)
    maps = base / f"{kind}-{size}-maps"
    run_capture(folder, maps, overwrite=True)
    spec = read_capture_folder(folder)
    truth = read_tiff(folder / "truth" / "normal.tif")
    stored = decode_normals(read_image(maps / "normal.png"))
    observations, directions, _, _, _, _ = capture_pixels(spec, maps, srgb=False, max_pixels=None, dtype=np.float32)
    figures: dict[str, list] = {"floor": [], "read": [], "fit": [], "refine": []}
    fit = refined = None
    with np.errstate(all="ignore"):
        for _ in range(runs):
            for key in figures:
                wall, cpu = time.perf_counter(), time.process_time()
                if key == "floor":  # cheap, and the shortest of several is the machine's, not its neighbours'
                    wall, cpu = _best_of(5, lambda: solve_least_squares(observations, directions))
                elif key == "read":
                    capture_pixels(spec, maps, srgb=False, max_pixels=None, dtype=np.float32)
                elif key == "fit":
                    fit, solved = fit_capture(spec, maps, srgb=False, full_output=True)
                else:
                    refined = refine_capture_normals(spec, maps, fit, srgb=False, solved=solved)
                if key != "floor":
                    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
                figures[key].append((wall, cpu))
    assert fit is not None and refined is not None

    def best(key):
        wall, cpu = min(figures[key])
        return {"wall_s": round(wall, 4), "cpu_s": round(cpu, 4), "all_wall_s": [round(w, 4) for w, _ in figures[key]]}

    result = {"swatch": name, "size": size, "pixels": int(observations.shape[1]), "lights": int(observations.shape[0]),
              **{key: best(key) for key in figures},
              "fit_per_floor": round(min(figures["fit"])[0] / min(figures["floor"])[0], 1),
              "refine_per_floor": round(min(figures["refine"])[0] / min(figures["floor"])[0], 1),
              "parameters": _parameter_errors(fit, options),
              "normals_ps_deg": round(_angle(stored, truth), 3), "normals_refined_deg": round(_angle(refined, truth), 3)}
    print(json.dumps(result), file=sys.stderr, flush=True)
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[256, 512])
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    busy, own, start = busy_seconds(), time.process_time(), time.perf_counter()
    load = os.getloadavg()[0]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        # One untimed pass first: imports, caches and first-touch memory are not the fit's cost.
        name, kind, options, colours, seed = SWATCHES[0]
        measure(Path(tmp), name, kind, options, colours, seed, min(args.sizes), 1)
        for size in args.sizes:
            for name, kind, options, colours, seed in SWATCHES:
                rows.append(measure(Path(tmp), name, kind, options, colours, seed, size, args.runs))
    elapsed = time.perf_counter() - start
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    background = max(busy_seconds() - busy - (time.process_time() - own), 0.0) / max(elapsed * cores, 1e-9)
    missed = [f"fit {r['fit']['wall_s']:.2f} s > {FIT_TARGET:g} s ({r['swatch']}, {r['size']}²)" for r in rows
              if r["fit"]["wall_s"] > FIT_TARGET]
    missed += [f"re-solve {r['refine']['wall_s']:.2f} s > {REFINE_TARGET_512:g} s ({r['swatch']}, 512²)" for r in rows
               if r["size"] == 512 and r["refine"]["wall_s"] > REFINE_TARGET_512]
    machine = host_info()
    lines = [
        "# Measured material: the cost of the fit and of the normals' re-solve at ingest", "",
        f"{datetime.now(timezone.utc).isoformat(timespec='seconds')}, `bench/material/timing.py --runs {args.runs}`; "
        f"{machine.get('cpu')}, {machine.get('cores')} cores ({machine.get('cores_usable')} usable), Python "
        f"{machine.get('python')}, git {machine.get('git')}. Load average {load:.1f} at the start; other processes "
        f"used {100 * background:.0f} % of the cores meanwhile (the machine is shared: the floor rises and falls "
        "with it, the ratios less).", "",
        "Each capture: 8 lights at 45°, noise 0.001, captured (`robust`), then fitted and re-solved as ingest does "
        "(`fit_capture(..., full_output=True)`, `refine_capture_normals(..., solved=...)`), after one untimed "
        "pass. Best of the runs, wall clock (CPU of that run). *Floor*: one Lambertian least-squares solve of "
        "every pixel (`solve_least_squares`, the shortest of 5 per run), same run, same pixels. *Read*: decoding "
        "and linearising every pixel's photographs, which the re-solve includes (the fit reads every photograph "
        "too, but linearises 4,000 pixels). Parameters: relative error of the fitted weights and shapes against "
        "the rendered ones (direction in degrees; *sheen found* on a swatch rendered without one).", "",
        "| swatch | size | floor | read | fit | fit / floor | re-solve | re-solve / floor | parameters (error) "
        "| normals: PS → re-solved (mean °) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
    ]
    for r in rows:
        params = ", ".join(f"{_LABELS[key][0]} {value:.3g}{_LABELS[key][1]}" for key, value in r["parameters"].items())
        lines.append(
            f"| {r['swatch']} | {r['size']}² | {1e3 * r['floor']['wall_s']:.0f} ms | {1e3 * r['read']['wall_s']:.0f} ms "
            f"| **{r['fit']['wall_s']:.2f} s** ({r['fit']['cpu_s']:.2f}) | {r['fit_per_floor']:g}× "
            f"| **{r['refine']['wall_s']:.2f} s** ({r['refine']['cpu_s']:.2f}) | {r['refine_per_floor']:g}× "
            f"| {params} | {r['normals_ps_deg']:.2f} → {r['normals_refined_deg']:.3f} |")
    lines += ["", f"Targets: the fit ≤ {FIT_TARGET:g} s per sample, the re-solve ≤ {REFINE_TARGET_512:g} s at 512². "
              + ("All met." if not missed else "Missed: " + "; ".join(missed) + "."), ""]
    print("\n".join(lines))
    if not args.no_write:
        results = {"rows": rows, "machine": machine, "sources": source_hash(), "load_average": load,
                   "background_share": round(background, 3), "runs": args.runs,
                   "targets": {"fit_s": FIT_TARGET, "refine_512_s": REFINE_TARGET_512}, "missed": missed}
        (HERE / "timing.md").write_text("\n".join(lines))
        (HERE / "timing.json").write_text(json.dumps(results, indent=2) + "\n")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
