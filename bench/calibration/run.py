"""Benchmark of the light calibration: 12 chrome-sphere photographs of 24 MP (target: under 5 s end to end).

Inputs: 12 photographs, 6000 x 4000, 8-bit sRGB, of two chrome spheres 800 px across under 12 LEDs about
400 mm away (``selvedge.synth.spheres.write_calibration_shots``, sensor noise 0.2 % of full scale, vignetting 0.2),
once as JPEG (quality 95, what a camera writes) and once as PNG (lossless; the noise makes it ~23 MB a photograph
and zlib's inflate alone ~0.4 s of CPU each).  Generated once into bench/out/calibration-6000x4000/ (gitignored;
reused while its manifest matches) and never timed. Timed: ``run_calibration()`` in process, end to end: probe and decode the photographs (thread pool), find
the spheres on every 6th pixel, refine their outlines and find the highlights on full-resolution crops,
triangulate the LEDs, write calib.toml and calib-report.html. Best and median of N runs (first run warm: the
photographs in the page cache), the stages of the median run, the accuracy against the truth, and one run of the
CLI as a user runs it (a fresh process: start-up included).

Usage::

    .venv/bin/python bench/calibration/run.py [--runs 3] [--regenerate] [--no-write]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import statistics
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO / "bench"))

from machine import host_info, source_hash, write_results  # noqa: E402

SELVEDGE = Path(sys.executable).with_name("selvedge")
TARGET_S = 5.0
SIZE = (6000, 4000)
PIXEL_MM = 0.025
SPHERES = [(1600.0, 2000.0, 400.0), (4400.0, 2050.0, 400.0)]


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def leds():
    from selvedge.capture.lights import NearLights, direction_from_tilt_slant

    directions = direction_from_tilt_slant(np.arange(12) * 30.0 + 5.0, np.tile([30.0, 45.0, 60.0], 4))
    distances = 400.0 + 20.0 * np.sin(np.arange(12))
    return NearLights(directions * distances[:, None])


FORMATS = ("jpeg", "png")


def generate(out: Path, regenerate: bool, file_format: str) -> Path:
    """The 12 photographs (cached while the manifest matches)."""
    from selvedge.synth import spheres

    manifest = {
        "format": file_format,
        "size": SIZE, "pixel_size_mm": PIXEL_MM, "spheres": SPHERES, "lights": leds().positions.round(6).tolist(),
        "noise": 0.002, "vignetting": 0.2, "seed": 11,
        "generator": hashlib.sha1(Path(spheres.__file__).read_bytes()).hexdigest()[:12],
    }
    root = out / "calibration-6000x4000" / file_format
    marker = root / "bench-manifest.json"
    if not regenerate and marker.is_file() and json.loads(marker.read_text()) == manifest:
        return root / "shots"
    shutil.rmtree(root, ignore_errors=True)
    root.mkdir(parents=True)
    log(f"generating 12 {file_format} photographs of 6000 x 4000 (once; not timed)")
    started = time.perf_counter()
    spheres.write_calibration_shots(root / "shots", leds(), image_size=SIZE, pixel_size_mm=PIXEL_MM, spheres=SPHERES,
                                    kinds=("chrome",), noise=0.002, vignetting=0.2, seed=11, bit_depth=8,
                                    color_space="srgb", file_format=file_format)
    log(f"  generated in {time.perf_counter() - started:.0f} s")
    marker.write_text(json.dumps(manifest))
    return root / "shots"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "out")
    parser.add_argument("--regenerate", action="store_true")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()

    from selvedge.capture.calibrate import run_calibration

    rows = []
    scratch = args.out / "calibration-runs"
    cli_s = startup = None
    for file_format in FORMATS:
        shots = generate(args.out, args.regenerate, file_format)
        chrome = shots / "chrome"
        truth = json.loads((shots / "truth.json").read_text())
        photo_bytes = sum(p.stat().st_size for p in chrome.iterdir())
        shutil.rmtree(scratch, ignore_errors=True)
        scratch.mkdir(parents=True)
        for path in chrome.iterdir():  # the page cache, as after copying the photographs off the camera
            path.read_bytes()
        runs = []
        try:
            for k in range(args.runs):
                marks: list[tuple[str, float]] = []
                started = time.perf_counter()

                def progress(stage: str, done: int, total: int, started=started, marks=marks) -> None:
                    if done == total:
                        marks.append((stage, time.perf_counter() - started))

                result = run_calibration(chrome, scratch / f"run{k}" / "calib.toml", pixel_size_mm=PIXEL_MM,
                                         progress=progress)
                elapsed = time.perf_counter() - started
                runs.append({"seconds": elapsed, "stages": marks})
                log(f"  {file_format} run {k + 1}: {elapsed:.2f} s  " + ", ".join(f"{s} by {t:.2f} s" for s, t in marks))
            calib = result.calibration
            true_positions = np.array(truth["lights"]["positions_mm"])
            position_error = np.linalg.norm(calib.near.positions - true_positions, axis=1)
            relative = position_error / np.linalg.norm(true_positions, axis=1)
            t = true_positions / np.linalg.norm(true_positions, axis=1, keepdims=True)
            direction_error = np.degrees(np.arccos(np.clip((calib.directions * t).sum(axis=1), -1, 1)))
            circles = np.array(result.spheres)
            circle_error = float(np.abs(circles - np.array([s["circle"] for s in truth["spheres"]["chrome"]])).max())
            report_bytes = result.report.stat().st_size
            if file_format == "jpeg":
                cli_started = time.perf_counter()
                done = subprocess.run([str(SELVEDGE), "calibrate", str(chrome), "-o", str(scratch / "cli" / "calib.toml"),
                                       "--pixel-size", str(PIXEL_MM)], capture_output=True, text=True)
                cli_s = time.perf_counter() - cli_started
                if done.returncode != 0:
                    log(done.stderr)
                    return 1
                t0 = time.perf_counter()
                subprocess.run([str(SELVEDGE), "--help"], capture_output=True)
                startup = time.perf_counter() - t0
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
        # The floor: OpenCV decoding the same files on the same number of threads, nothing else.
        import cv2
        from concurrent.futures import ThreadPoolExecutor

        from selvedge.capture.calibrate import _workers

        floor_started = time.perf_counter()
        with ThreadPoolExecutor(_workers()) as pool:
            list(pool.map(lambda p: cv2.imread(str(p), cv2.IMREAD_UNCHANGED), sorted(chrome.iterdir())))
        decode_floor = time.perf_counter() - floor_started
        log(f"  {file_format}: cv2.imread of the 12 alone on {_workers()} threads: {decode_floor:.2f} s")
        times = [r["seconds"] for r in runs]
        rows.append({
            "decode_floor_s": decode_floor,
            "format": file_format, "runs": runs, "best_s": min(times), "median_s": statistics.median(times),
            "median_run": sorted(runs, key=lambda r: r["seconds"])[len(runs) // 2],
            "photo_bytes": photo_bytes, "report_bytes": report_bytes, "pass": statistics.median(times) < TARGET_S,
            "accuracy": {"position_error_mm": position_error.tolist(), "position_error_relative": relative.tolist(),
                         "direction_error_deg": direction_error.tolist(), "circle_error_px": circle_error,
                         "miss_mm": calib.miss_mm.tolist()},
        })

    ok = all(r["pass"] for r in rows)
    machine = host_info()
    date = datetime.now(timezone.utc).isoformat(timespec="seconds")
    results = {"date": date, "target_s": TARGET_S, "rows": rows, "cli_s": cli_s, "cli_startup_s": startup,
               "photographs": {"count": 12, "size": SIZE}, "pass": ok, "machine": machine, "sources": source_hash()}
    lines = [
        "# Calibration benchmark", "",
        f"Run {date}: `run_calibration()` on 12 chrome-sphere photographs of 6000 × 4000 (24 MP, 8-bit sRGB; "
        "two chrome spheres 800 px across, 12 LEDs about 400 mm away, noise 0.2 %, vignetting 0.2), end to end: "
        "probe + decode (thread pool) + find the spheres on every 6th pixel + refine outlines and find highlights on "
        "full-resolution crops + triangulate + write calib.toml and the report. Photographs generated once "
        "(`synth.spheres.write_calibration_shots`), not timed; page cache warm; median of "
        f"{args.runs}. Target: under {TARGET_S:g} s.", "",
        "| photographs | end to end, median (s) | best (s) | decoded by (s) | OpenCV decode alone (s) | < 5 s "
        "| largest LED position error | largest direction error | largest outline error |",
        "|---|---:|---:|---:|---:|---|---:|---:|---:|",
    ]
    for r in rows:
        a = r["accuracy"]
        decoded = dict(r["median_run"]["stages"]).get("Decoding chrome", float("nan"))
        lines.append(
            f"| 12 × {r['format'].upper()} ({r['photo_bytes'] / 2**20:.0f} MiB) | **{r['median_s']:.2f}** | "
            f"{r['best_s']:.2f} | {decoded:.2f} | {r['decode_floor_s']:.2f} | {'PASS' if r['pass'] else 'FAIL'} | "
            f"{max(a['position_error_mm']):.2f} mm ({100 * max(a['position_error_relative']):.2f} %) | "
            f"{max(a['direction_error_deg']):.3f}° | {a['circle_error_px']:.3f} px |"
        )
    lines += [
        "",
        f"CLI as a user runs it on the JPEGs, `selvedge calibrate DIR -o calib.toml --pixel-size {PIXEL_MM}`, a fresh "
        f"process: {cli_s:.2f} s (start-up {startup:.2f} s of it).",
        "",
        "Decoding is most of the time: the photographs are decoded on a pool of threads (one per core, at most "
        "4); the spheres are found on every 6th pixel of each and refined, and the highlights found, on "
        "full-resolution crops only. \"OpenCV decode alone\" is `cv2.imread` of the same 12 files on the same "
        "threads and nothing else: the floor. Noisy 8-bit PNGs are decode-bound (zlib inflates ~23 MB each): "
        "OpenCV alone takes most of the budget, so that row rises and falls with the machine's load; a camera's "
        "8-bit output is JPEG.",
        "",
        "## Machine", "",
        f"- {machine.get('cpu')}, {machine.get('cores')} cores, {machine.get('ram_bytes', 0) / 2**30:.1f} GiB; "
        f"Python {machine.get('python')}; {machine.get('platform')}; selvedge at {machine.get('git')}", "",
    ]
    print("\n".join(lines))
    if not args.no_write:
        write_results(HERE, "\n".join(lines), results, log=log)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
