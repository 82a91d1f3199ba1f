"""Real-rig benchmark: near LEDs, calibration, flat fields and camera encodings, against ground truth.

    .venv/bin/python bench/rigs/run.py             # everything, writes bench/rigs/results.md
    .venv/bin/python bench/rigs/run.py --no-write  # print only

Every figure comes from a synthetic capture with exact ground truth (``selvedge.synth``), run through
the same commands a person runs at a rig (``synthesize`` as ``selvedge synth``, ``run_calibration``
as ``selvedge calibrate``, ``run_capture`` as ``selvedge capture``):

* **near LEDs**: a flat plain weave 150 mm across (512 px) under 8 LEDs on a ring 300 mm from its
  centre, captured with the LEDs' positions (near-light solve), with the same lights treated as
  distant, and treated as distant with ``--flatten 2``: the depth of the best-fit bowl of the height
  and the normals' mean angular error;
* **calibrated rig**: the same rig with lens vignetting (30 % in the corners) and LEDs with a cos²
  beam, lights and flat fields from calibration shots (two chrome spheres and a white card, 8-bit),
  against the true lights;
* **camera encodings**: a twill (512 px, 8 distant lights) as 16-bit linear PNG, 8-bit sRGB PNG,
  JPEG at quality 92 and 98, each also decoded as if it were linear; and with ambient light, with
  and without its dark frame;
* **speed**: ``selvedge capture`` of 8 × 2048² 16-bit images with distant lights and with near
  lights (per-pixel directions and falloff), ``ls`` and ``robust``; best of 3.
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from machine import host_info  # noqa: E402

from selvedge.capture.flatness import fit_low_order_surface  # noqa: E402
from selvedge.capture.lights import NearLights  # noqa: E402
from selvedge.capture.pipeline import run_capture  # noqa: E402
from selvedge.maps.encoding import decode_normals  # noqa: E402
from selvedge.maps.io import read_image, read_tiff  # noqa: E402
from selvedge.synth import default_lights, synthesize  # noqa: E402

SWATCH_PX = 512
SWATCH_MM = 150.0
LED_MM = 300.0


def normal_error(maps: Path, capture: Path) -> float:
    estimate = decode_normals(read_image(maps / "normal.png"))
    truth = read_tiff(capture / "truth" / "normal.tif")
    return float(np.degrees(np.arccos(np.clip((estimate * truth).sum(axis=-1), -1.0, 1.0))).mean())


def bowl(maps: Path) -> float:
    height = read_tiff(maps / "height.tif")
    return fit_low_order_surface(height, degree=2).peak_to_valley(height.shape)


def as_distant(folder: Path) -> Path:
    toml = folder / "capture.toml"
    toml.write_text(re.sub(r"^position = (\[.*?\]).*$", r"direction = \1", toml.read_text(), flags=re.M))
    return folder


#: Figures the issue sets targets on, filled as the sections run.
FIGURES: dict[str, float] = {}


def near_rows(root: Path) -> list[str]:
    lights = NearLights(default_lights(8, 45.0) * LED_MM)
    options = dict(kind="plain", size=(SWATCH_PX, SWATCH_PX), lights=lights, pixel_size_mm=SWATCH_MM / SWATCH_PX,
                   noise=0.0005, seed=3)
    near = synthesize(root / "near", **options)
    distant = as_distant(synthesize(root / "distant", **options))
    rows = []
    for label, folder, extra in (
        ("LED positions (near-light solve)", near, {}),
        ("treated as distant", distant, {}),
        ("treated as distant, `--flatten 2`", distant, {"flatten": 2}),
    ):
        out = root / f"maps-{len(rows)}"
        run_capture(folder, out, method="robust", **extra)
        FIGURES.setdefault("bowl " + ("near" if folder is near else "distant"), bowl(out))
        FIGURES.setdefault("error " + ("near" if folder is near else "distant"), normal_error(out, folder))
        rows.append(f"| {label} | {bowl(out):.2f} px | {normal_error(out, folder):.3f}° |")
        print(rows[-1], flush=True)
    return rows


def calibrated_rows(root: Path) -> list[str]:
    from selvedge.capture.calibrate import run_calibration

    lights = NearLights(default_lights(8, 45.0) * LED_MM, anisotropy=2.0)
    folder = synthesize(
        root / "rig", kind="plain", size=(SWATCH_PX, SWATCH_PX), lights=lights,
        pixel_size_mm=SWATCH_MM / SWATCH_PX, noise=0.0005, seed=3, vignetting=0.3, calibration_shots=True,
    )
    shots = folder / "calibration"
    started = time.perf_counter()
    result = run_calibration(shots / "chrome", folder / "calib.toml", card=shots / "card",
                             pixel_size_mm=SWATCH_MM / SWATCH_PX, overwrite=True)
    elapsed = time.perf_counter() - started
    calibration = result.calibration
    truth = lights.positions
    position_error = np.linalg.norm(calibration.near.positions - truth, axis=1) / np.linalg.norm(truth, axis=1)
    direction_error = np.degrees(np.arccos(np.clip((calibration.directions * lights.central_directions()).sum(1), -1, 1)))
    FIGURES["position error"] = float(position_error.max())
    rows = [f"| calibration ({elapsed:.2f} s) | directions: max {direction_error.max():.3f}° | "
            f"positions: max {position_error.max():.2%} of the distance |"]
    out = root / "rig-maps"
    run_capture(folder, out, method="robust")
    rows.append(f"| capture with calib.toml (near lights + flat fields) | bowl {bowl(out):.2f} px | "
                f"normals {normal_error(out, folder):.3f}° |")
    # The same photographs without the flat fields: the calibration's lights alone.
    no_flat = root / "rig-no-flat"
    shutil.copytree(folder, no_flat)
    calib = no_flat / "calib.toml"
    calib.write_text(re.sub(r"^flat_field = .*$", "", calib.read_text(), flags=re.M))
    out = root / "rig-no-flat-maps"
    run_capture(no_flat, out, method="robust")
    rows.append(f"| the same without its flat fields | bowl {bowl(out):.2f} px | normals {normal_error(out, folder):.3f}° |")
    for row in rows:
        print(row, flush=True)
    return rows


def encoding_rows(root: Path) -> list[str]:
    common = dict(kind="twill", size=(SWATCH_PX, SWATCH_PX), lights=default_lights(8, 45.0), seed=5, noise=0.001)
    cases = (
        ("16-bit linear PNG", dict(bit_depth=16)),
        ("8-bit sRGB PNG", dict(bit_depth=8, color_space="srgb")),
        ("JPEG quality 98, sRGB", dict(bit_depth=8, color_space="srgb", image_format="jpeg:98")),
        ("JPEG quality 92, sRGB", dict(bit_depth=8, color_space="srgb", image_format="jpeg:92")),
    )
    rows = []
    for k, (label, options) in enumerate(cases):
        folder = synthesize(root / f"enc-{k}", **common, **options)
        out = root / f"enc-{k}-maps"
        run_capture(folder, out, method="robust")
        right = normal_error(out, folder)
        wrong = ""
        if "sRGB" in label:
            run_capture(folder, root / f"enc-{k}-lin", method="robust", color_space="linear")
            wrong = f"{normal_error(root / f'enc-{k}-lin', folder):.2f}°"
        rows.append(f"| {label} | {right:.3f}° | {wrong or '—'} |")
        print(rows[-1], flush=True)
    folder = synthesize(root / "ambient", **common, ambient=0.15, dark_frame=True)
    run_capture(folder, root / "ambient-maps", method="robust")
    with_dark = normal_error(root / "ambient-maps", folder)
    toml = folder / "capture.toml"
    toml.write_text(re.sub(r"^dark = .*$", "", toml.read_text(), flags=re.M))
    run_capture(folder, root / "ambient-no-dark", method="robust")
    rows.append(f"| 16-bit, ambient light 15 %, dark frame subtracted | {with_dark:.3f}° | "
                f"without the dark frame: {normal_error(root / 'ambient-no-dark', folder):.2f}° |")
    print(rows[-1], flush=True)
    return rows


def best_of(runs: int, function) -> float:
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def speed_rows(root: Path, runs: int) -> list[str]:
    size = (2048, 2048)
    directions = default_lights(8, 45.0)
    common = dict(kind="jersey", size=size, pixel_size_mm=0.05, noise=0.002, seed=0)
    distant = synthesize(root / "speed-distant", lights=directions, **common)
    near = synthesize(root / "speed-near", lights=NearLights(directions * 300.0), **common)
    figures = {}
    for label, folder in (("distant", distant), ("near", near)):
        for method in ("ls", "robust"):
            out = root / f"speed-{label}-{method}"
            figures[label, method] = best_of(
                runs, lambda folder=folder, out=out, method=method: run_capture(folder, out, method=method, overwrite=True)
            )
    rows = []
    for method in ("ls", "robust"):
        d, n = figures["distant", method], figures["near", method]
        rows.append(f"| `{method}` | {d:.2f} s | {n:.2f} s | {n / d:.2f}× |")
        print(rows[-1], flush=True)
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--no-write", action="store_true", help="print only")
    parser.add_argument("--runs", type=int, default=3, help="repetitions of the timed runs")
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="selvedge-rigs-"))
    try:
        sections = [
            ("Near LEDs: a flat plain weave 150 mm across, 8 LEDs 300 mm from its centre",
             "| lights given as | best-fit bowl of the height | normals, mean error |\n|---|---:|---:|",
             near_rows(root)),
            ("Calibrated rig: the same LEDs with a cos² beam, 30 % lens vignetting, calibrated from 8-bit shots of two chrome spheres and a white card",
             "| step | | |\n|---|---|---|", calibrated_rows(root)),
            ("Camera encodings: a twill, 512 px, 8 distant lights (mean normal error)",
             "| photographs | decoded as declared | decoded as if linear |\n|---|---:|---:|", encoding_rows(root)),
            (f"Speed: `selvedge capture`, 8 × 2048² 16-bit PNG, best of {args.runs}",
             "| method | distant lights | near lights | ratio |\n|---|---:|---:|---:|",
             speed_rows(root, args.runs)),
        ]
    finally:
        shutil.rmtree(root, ignore_errors=True)
    host = host_info()
    lines = [
        "# Real-rig benchmark",
        "",
        f"Run {datetime.now(timezone.utc).isoformat(timespec='seconds')} by `bench/rigs/run.py` on {host['cpu']} "
        f"({host['cores_usable']} usable cores), Python {host['python']}, git {host.get('git', '?')}.",
        "",
    ]
    for title, header, rows in sections:
        lines += [f"## {title}", "", header, *rows, ""]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        (HERE / "results.md").write_text(text, encoding="utf-8")
    targets = {
        "near-light bowl under 1 % of the distant one": FIGURES["bowl near"] < 0.01 * FIGURES["bowl distant"],
        "near-light normals under 1°": FIGURES["error near"] < 1.0,
        "calibrated positions within 2 %": FIGURES["position error"] < 0.02,
    }
    for name, ok in targets.items():
        print(f"{'PASS' if ok else 'FAIL'}: {name}")
    return 0 if all(targets.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
