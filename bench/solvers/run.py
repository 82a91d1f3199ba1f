"""Solver benchmark: accuracy on the specular bunny and on Lambertian sets, and solver speed.

    .venv/bin/python bench/solvers/run.py            # everything, writes bench/solvers/results.md
    .venv/bin/python bench/solvers/run.py --no-write # print only

Accuracy: mean angular error over the mask of ../shared/data/bunny-specular
for least squares, the previous robust solver (``old_robust.py``), the
current robust solver and RPCA (``rpca.py``, Wu et al. 2010) on 6, 12 and
50 lights.  Subsets: farthest-point sampling on the light directions
(angular distance) from the light closest to +z (first on a tie).  Lambertian
sets: colour albedo, Gaussian noise, golden-spiral lights, without and with
attached shadows.  Speed: the solver alone on 8 lights × 1M pixels × 3
channels in tiles of 32k pixels (as the capture pipeline calls it), one BLAS
thread, best of 3.
"""

from __future__ import annotations

import argparse
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(REPO / "bench"))

from old_robust import solve_robust_old  # noqa: E402
from rpca import solve_rpca  # noqa: E402

from selvedge.capture.formats import read_capture_folder  # noqa: E402
from selvedge.capture.lights import direction_from_tilt_slant, validate_lights  # noqa: E402
from selvedge.capture.planning import spread_subset  # noqa: E402
from selvedge.capture.solvers import solve_least_squares, solve_robust  # noqa: E402
from selvedge.maps.io import read_image  # noqa: E402

BUNNY = REPO.parent / "shared" / "data" / "bunny-specular"


def angular_error(a: np.ndarray, b: np.ndarray) -> float:
    a = np.nan_to_num(np.asarray(a, np.float64))
    cosine = np.sum(a * b, axis=-1) / np.maximum(np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-12)
    return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))).mean())


def load_bunny() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bunny's lights (K, 3), observations over its mask (K, N, 3) in [0, 1], and true normals (N, 3)."""
    spec = read_capture_folder(BUNNY)
    lights = validate_lights(spec.directions)
    mask = read_image(BUNNY / "mask.png") > 0
    if mask.ndim == 3:
        mask = mask.any(axis=2)
    observations = np.stack([read_image(p) for p in spec.images])[:, mask].astype(np.float32) / 255.0
    return lights, observations, np.load(BUNNY / "normals.npy")[mask]


#: Mean errors of the new robust solver and of RPCA (grey) per light count, for the targets.
FIGURES: dict[int, tuple[float, float]] = {}


def bunny_rows() -> list[str]:
    lights, observations, truth = load_bunny()
    rows = []
    for count in (6, 12, 50):
        pick = spread_subset(lights, count)
        images, subset = observations[pick], lights[pick]
        valid = (images < 0.995).all(axis=2)
        ls = angular_error(solve_least_squares(images, subset).normals, truth)
        old = angular_error(solve_robust_old(images, subset, valid=valid)[0], truth)
        new = solve_robust(images, subset, valid=valid)
        rpca_grey = angular_error(solve_rpca(images, subset), truth)
        rpca_rgb = angular_error(solve_rpca(images, subset, per_channel=True), truth)
        FIGURES[count] = (angular_error(new.normals, truth), rpca_grey)
        picked = "all" if count == 50 else ", ".join(str(i + 1) for i in sorted(pick))
        rows.append(
            f"| {count} | {picked} | {ls:.2f}° | {old:.2f}° | **{angular_error(new.normals, truth):.2f}°** "
            f"| {rpca_grey:.2f}° / {rpca_rgb:.2f}° | {new.fallback.mean():.0%} |"
        )
        print(rows[-1], flush=True)
    return rows


def subset_rule_rows() -> list[str]:
    """The same solvers on other ways of picking the lights: evenly in file order."""
    lights, observations, truth = load_bunny()
    rows = []
    for count in (6, 8, 12, 16):
        pick = np.round(np.linspace(0, len(lights) - 1, count)).astype(int)
        images, subset = observations[pick], lights[pick]
        valid = (images < 0.995).all(axis=2)
        ls = angular_error(solve_least_squares(images, subset).normals, truth)
        old = angular_error(solve_robust_old(images, subset, valid=valid)[0], truth)
        new = angular_error(solve_robust(images, subset, valid=valid).normals, truth)
        rows.append(f"| {count} | {', '.join(str(i + 1) for i in pick)} | {ls:.2f}° | {old:.2f}° | **{new:.2f}°** |")
        print(rows[-1], flush=True)
    return rows


def spiral_lights(count: int, max_slant: float) -> np.ndarray:
    i = np.arange(count) + 0.5
    z = 1 - (1 - np.cos(np.radians(max_slant))) * i / count
    return direction_from_tilt_slant(np.degrees(i * np.pi * (3 - np.sqrt(5))) % 360, np.degrees(np.arccos(z)))


def lambertian_rows() -> list[str]:
    rows = []
    for shadowed in (False, True):
        for count in (6, 8, 12, 25, 50):
            for sigma in (0.002, 0.01, 0.03):
                rng = np.random.default_rng(1000 * count + int(1e4 * sigma) + shadowed)
                lights = spiral_lights(count, 60.0 if shadowed else 50.0)
                z = rng.uniform(np.cos(np.radians(65.0 if shadowed else 30.0)), 1.0, 20000)
                normals = direction_from_tilt_slant(rng.uniform(0, 360, 20000), np.degrees(np.arccos(z)))
                albedo = rng.uniform(0.2, 0.9, (20000, 1)) * np.array([[1.0, 0.67, 0.34]]) * rng.uniform(0.7, 1.3, (20000, 3))
                shading = lights @ normals.T
                images = (np.maximum(shading, 0)[..., None] * albedo[None] + rng.normal(0, sigma, (count, 20000, 3))).astype(np.float32)
                ls = angular_error(solve_least_squares(images, lights).normals, normals)
                old = angular_error(solve_robust_old(images, lights)[0], normals)
                new = solve_robust(images, lights)
                e = angular_error(new.normals, normals)
                rows.append(
                    f"| {'yes' if shadowed else 'no'} ({(shading < 0).any(axis=0).mean():.0%}) | {count} | {sigma:g} "
                    f"| {ls:.3f}° | {old:.3f}° | **{e:.3f}°** | {e - ls:+.3f}° | {new.fallback.mean():.1%} |"
                )
                print(rows[-1], flush=True)
    return rows


def timed(function, runs: int = 3) -> float:
    best = np.inf
    for _ in range(runs):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def speed_rows() -> list[str]:
    rng = np.random.default_rng(0)
    K, N, tile = 8, 1 << 20, 1 << 15
    lights = direction_from_tilt_slant(np.arange(K) * 45.0, 45.0)
    z = rng.uniform(np.cos(np.radians(40.0)), 1.0, N)
    normals = direction_from_tilt_slant(rng.uniform(0, 360, N), np.degrees(np.arccos(z)))
    shading = np.maximum(lights @ normals.T, 0).astype(np.float32)
    albedo = rng.uniform(0.2, 0.8, (3, 1, N)).astype(np.float32)
    planes = shading[None] * albedo + rng.normal(0, 0.002, (3, K, N)).astype(np.float32)  # (C, K, N) as the pipeline
    per_pixel = np.ascontiguousarray(np.broadcast_to(lights[:, None].astype(np.float32), (K, tile, 3)))
    tiles = [np.ascontiguousarray(planes[:, :, i:i + tile]) for i in range(0, N, tile)]
    cases = {
        "ls": lambda: [solve_least_squares(t, lights, channel_axis=0) for t in tiles],
        "robust (new)": lambda: [solve_robust(t, lights, channel_axis=0) for t in tiles],
        "robust (old)": lambda: [solve_robust_old(t, lights, channel_axis=0) for t in tiles],
        "ls, per-pixel lights (K, N, 3)": lambda: [solve_least_squares(t, per_pixel, channel_axis=0) for t in tiles],
        "robust, per-pixel lights (K, N, 3)": lambda: [solve_robust(t, per_pixel, channel_axis=0) for t in tiles],
    }
    with threadpool_limits(limits=1, user_api="blas"):
        times = {name: timed(fn) for name, fn in cases.items()}
    rows = [f"| {name} | {t:.2f} s | {t / times['ls']:.2f}× |" for name, t in times.items()]
    for row in rows:
        print(row, flush=True)
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    from machine import host_info

    info = host_info()
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    bunny = bunny_rows()
    rules = subset_rule_rows()
    lambertian = lambertian_rows()
    speed = speed_rows()
    text = "\n".join(
        [
            "# Solver benchmark",
            "",
            f"Run {started} by `bench/solvers/run.py` on {info.get('cpu', 'unknown')} "
            f"({info.get('cores_usable', '?')} usable cores), Python {info.get('python')}, NumPy {np.__version__}.",
            "",
            "## Specular bunny (../shared/data/bunny-specular), mean angular error over the mask",
            "",
            "Lights picked by farthest-point sampling on their directions from the one closest to +z "
            "(numbers are the image files L(nnn).png). 8-bit values / 255, linear; `valid` = no channel >= 0.995. "
            "RPCA: grey (channel mean) / per channel.",
            "",
            "| lights | images | least squares | robust (old) | robust (new) | RPCA grey / RGB | new: least-squares fit kept |",
            "|---:|---|---:|---:|---:|---:|---:|",
            *bunny,
            "",
            "The same bunny with the lights picked evenly in file order instead (`round(linspace(0, 49, K))`):",
            "",
            "| lights | images | least squares | robust (old) | robust (new) |",
            "|---:|---|---:|---:|---:|",
            *rules,
            "",
            "## Lambertian sets (20,000 pixels, colour albedo, Gaussian noise; no outliers)",
            "",
            "Shadowed: normals up to 65° under lights up to 60° slant, so l·n < 0 for some lights "
            "(fraction of such pixels in brackets); otherwise every observation is lit.",
            "",
            "| attached shadows | lights | noise σ | least squares | robust (old) | robust (new) | new − ls | least-squares fit kept |",
            "|---|---:|---:|---:|---:|---:|---:|---:|",
            *lambertian,
            "",
            "## Solver speed: 8 lights × 1,048,576 pixels × 3 channels, tiles of 32k pixels, 1 BLAS thread, best of 3",
            "",
            "| solver | time | vs ls |",
            "|---|---:|---:|",
            *speed,
            "",
        ]
    )
    print(text)
    if not args.no_write:
        (HERE / "results.md").write_text(text, encoding="utf-8")
    targets = {
        "12 lights under 5°": FIGURES[12][0] < 5.0,
        "6 lights ahead of RPCA": FIGURES[6][0] < FIGURES[6][1],
        "50 lights under 4°": FIGURES[50][0] < 4.0,
    }
    for name, ok in targets.items():
        print(f"{'PASS' if ok else 'FAIL'}: {name}")
    return 0 if all(targets.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
