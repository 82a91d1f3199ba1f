#!/usr/bin/env python3
"""The viewer's drape: a small cloth simulation, fitted with bicubic Bézier patches.

    python web/tools/drape_fit.py            # rewrites web/src/viewer/models/drapeNet.generated.ts
    python web/tools/drape_fit.py --check    # exits 1 if the committed module differs from a rerun

A curtain of 420 × 460 mm (rest size) hangs from seven rings on a horizontal rod. The rings sit closer
together than the cloth between them is wide (the top is gathered to two thirds of its width) and at
irregular spacings, and the sheet starts with a small random ripple (seeded), so it buckles into folds of
uneven width and depth, as a real gathered curtain does — not the regular sine pleats a formula gives.

Simulation: position-based dynamics (Müller et al. 2007) on a 33 × 37 particle grid. Distance
constraints along rows and columns (stretch), diagonals (shear) and every second particle (bending,
softer) are projected Gauss–Seidel style, but vectorised: each kind of constraint is split into two
or four sets that share no particle, so every set is one NumPy expression and the result does not
depend on any iteration order NumPy might choose. Gravity, velocity damping, rings pinned
(inverse mass 0). Everything is float64 and seeded: a rerun with the same NumPy gives the same bits.

Fit: a uniform bicubic B-spline surface over the particle grid's parameters (u along the rod, v up the
drop), least squares per direction (the tensor-product problem separates: C = pinv(Bv) X pinv(Bu)ᵀ),
each span of which is one bicubic Bézier patch. The module ships the (rows + 3) × (cols + 3) B-spline
control points (mm, rounded to 0.01 mm, the front facing +z with u → +x, v → +y, centred on the origin);
drape.ts turns them into the (3·rows + 1) × (3·cols + 1) Bézier net `PatchSurface.fromControlNet` takes
with the same fixed linear map as `_bezier_from_bspline` here. Shipping the B-spline points rather than
the Bézier net keeps the patches exactly C² (shared edges, collinear equal handles) whatever the
rounding. The fit's RMS and maximum distance to the simulated particles (of the rounded points) are
written with them.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SEED = 13
OUTPUT = Path(__file__).resolve().parent.parent / "src" / "viewer" / "models" / "drapeNet.generated.ts"

#: Particles across (u) and down (v), and the cloth's rest size in mm.
NX, NY = 33, 37
WIDTH_MM, HEIGHT_MM = 420.0, 460.0
#: Rings on the rod: how many, and the rod length they span (the gather).
RINGS, ROD_MM = 7, 280.0
GRAVITY_MM_S2 = 9810.0
DT_S = 1.0 / 200.0
STEPS = 500
ITERATIONS = 12
DAMPING = 0.985
#: Stiffness (0–1 per iteration) of stretch, shear and bending constraints.
K_STRETCH, K_SHEAR, K_BEND = 1.0, 0.6, 0.35

#: Bézier patches of the fit: across (u) and down (v).
FIT_COLS, FIT_ROWS = 16, 6


@dataclass
class Drape:
    particles: np.ndarray  # (NY, NX, 3) mm, row 0 the hem
    control: np.ndarray  # (rows + 3, cols + 3, 3) B-spline control points, mm
    net: np.ndarray  # (3 * rows + 1, 3 * cols + 1, 3) the Bézier control net they make, mm
    rows: int
    cols: int
    rms_mm: float
    max_mm: float


def simulate(seed: int = SEED) -> np.ndarray:
    """The settled cloth, (NY, NX, 3) in mm, row 0 the hem, row NY − 1 on the rod."""
    rng = np.random.default_rng(seed)
    dx, dy = WIDTH_MM / (NX - 1), HEIGHT_MM / (NY - 1)

    # Ring columns: evenly along the top edge; ring positions on the rod: irregular spacing.
    ring_cols = np.round(np.linspace(0, NX - 1, RINGS)).astype(int)
    gaps = rng.uniform(0.6, 1.4, RINGS - 1)
    ring_x = np.concatenate([[0.0], np.cumsum(gaps)])
    ring_x = ROD_MM * (ring_x / ring_x[-1] - 0.5)

    # Start: the sheet squeezed to the gather in x (each column placed by interpolating the rings), hanging
    # straight down, with a random ripple in z so it buckles one way or the other at each fold.
    cols = np.arange(NX)
    x_top = np.interp(cols, ring_cols, ring_x)
    modes = rng.normal(0.0, 1.0, (4, 2))
    s = cols / (NX - 1)
    ripple = sum(modes[k, 0] * np.sin((k + 2) * np.pi * s + modes[k, 1]) for k in range(4))
    y = -dy * np.arange(NY)[::-1]  # the top row at y = 0
    x = np.zeros((NY, NX, 3))
    x[..., 0] = x_top[None, :]
    x[..., 1] = y[:, None]
    x[..., 2] = 6.0 * ripple[None, :] * (0.3 + 0.7 * np.linspace(1, 0, NY))[:, None]
    x += rng.normal(0.0, 0.3, x.shape)
    x[NY - 1, ring_cols] = np.stack([ring_x, np.zeros(RINGS), np.zeros(RINGS)], axis=1)

    w = np.ones((NY, NX))
    w[NY - 1, ring_cols] = 0.0
    pinned = x[NY - 1, ring_cols].copy()
    v = np.zeros_like(x)

    diag = float(np.hypot(dx, dy))
    # (first end, second end, rest length, stiffness): slices of the grid that share no particle.
    sets = []
    for a in (0, 1):
        sets.append(((slice(None), slice(a, NX - 1, 2)), (slice(None), slice(a + 1, NX, 2)), dx, K_STRETCH))
        sets.append(((slice(a, NY - 1, 2), slice(None)), (slice(a + 1, NY, 2), slice(None)), dy, K_STRETCH))
        sets.append(((slice(a, NY - 1, 2), slice(0, NX - 1)), (slice(a + 1, NY, 2), slice(1, NX)), diag, K_SHEAR))
        sets.append(((slice(a, NY - 1, 2), slice(1, NX)), (slice(a + 1, NY, 2), slice(0, NX - 1)), diag, K_SHEAR))
    for a in (0, 1, 2, 3):
        sets.append(((slice(None), slice(a, NX - 2, 4)), (slice(None), slice(a + 2, NX, 4)), 2 * dx, K_BEND))
        sets.append(((slice(a, NY - 2, 4), slice(None)), (slice(a + 2, NY, 4), slice(None)), 2 * dy, K_BEND))
    # Bending pairs (i, i + 2) with i ≡ a (mod 4) share no particle; a and a + 2 would, hence four sets.

    gravity = np.array([0.0, -GRAVITY_MM_S2, 0.0])
    for _ in range(STEPS):
        v = DAMPING * v + DT_S * gravity * (w[..., None] > 0)
        p = x + DT_S * v
        for _ in range(ITERATIONS):
            for first, second, rest, k in sets:
                pa, pb = p[first], p[second]
                wa, wb = w[first][..., None], w[second][..., None]
                d = pb - pa
                length = np.sqrt((d * d).sum(axis=-1, keepdims=True))
                total = wa + wb
                scale = np.where(total > 0, k * (length - rest) / (np.maximum(length, 1e-9) * np.maximum(total, 1e-12)), 0.0)
                p[first] = pa + wa * scale * d
                p[second] = pb - wb * scale * d
            p[NY - 1, ring_cols] = pinned
        v = (p - x) / DT_S
        x = p
    return x


def _bspline_basis(samples: int, spans: int) -> np.ndarray:
    """(samples × (spans + 3)) uniform cubic B-spline basis at samples evenly spaced over [0, spans]."""
    t = np.linspace(0.0, spans, samples)
    span = np.minimum(np.floor(t).astype(int), spans - 1)
    s = t - span
    b = np.zeros((samples, spans + 3))
    weights = np.stack([(1 - s) ** 3, 3 * s**3 - 6 * s**2 + 4, -3 * s**3 + 3 * s**2 + 3 * s + 1, s**3], axis=1) / 6
    for k in range(4):
        b[np.arange(samples), span + k] = weights[:, k]
    return b


def _bezier_from_bspline(spans: int) -> np.ndarray:
    """((3 · spans + 1) × (spans + 3)): B-spline control points → the piecewise Bézier control polygon."""
    m = np.zeros((3 * spans + 1, spans + 3))
    for i in range(spans):
        m[3 * i, i:i + 3] = [1 / 6, 4 / 6, 1 / 6]
        m[3 * i + 1, i + 1:i + 3] = [2 / 3, 1 / 3]
        m[3 * i + 2, i + 1:i + 3] = [1 / 3, 2 / 3]
    m[3 * spans, spans:spans + 3] = [1 / 6, 4 / 6, 1 / 6]
    return m


def _evaluate_net(net: np.ndarray, rows: int, cols: int, ny: int, nx: int) -> np.ndarray:
    """The Bézier surface at the particle grid's parameters, (ny, nx, 3)."""
    def basis(samples: int, spans: int) -> np.ndarray:
        t = np.linspace(0.0, spans, samples)
        span = np.minimum(np.floor(t).astype(int), spans - 1)
        s = t - span
        b = np.zeros((samples, 3 * spans + 1))
        bern = np.stack([(1 - s) ** 3, 3 * s * (1 - s) ** 2, 3 * s**2 * (1 - s), s**3], axis=1)
        for k in range(4):
            b[np.arange(samples), 3 * span + k] = bern[:, k]
        return b
    bu, bv = basis(nx, cols), basis(ny, rows)
    return np.einsum("ja,abc,ib->jic", bv, net, bu)


def fit(particles: np.ndarray, rows: int = FIT_ROWS, cols: int = FIT_COLS) -> np.ndarray:
    """Least-squares C² bicubic fit: the B-spline control points, (rows + 3, cols + 3, 3)."""
    ny, nx, _ = particles.shape
    bu, bv = _bspline_basis(nx, cols), _bspline_basis(ny, rows)
    return np.einsum("aj,jic,bi->abc", np.linalg.pinv(bv), particles, np.linalg.pinv(bu))


def bezier_net(control: np.ndarray) -> np.ndarray:
    """The Bézier net (3 rows + 1, 3 cols + 1, 3) of B-spline control points (rows + 3, cols + 3, 3)."""
    rows, cols = control.shape[0] - 3, control.shape[1] - 3
    return np.einsum("ra,abc,sb->rsc", _bezier_from_bspline(rows), control, _bezier_from_bspline(cols))


def fit_error(control: np.ndarray, particles: np.ndarray) -> tuple[float, float]:
    """RMS and largest distance (mm) from the particles to the surface at their grid parameters."""
    rows, cols = control.shape[0] - 3, control.shape[1] - 3
    ny, nx, _ = particles.shape
    error = np.linalg.norm(_evaluate_net(bezier_net(control), rows, cols, ny, nx) - particles, axis=-1)
    return float(np.sqrt((error**2).mean())), float(error.max())


def drape(seed: int = SEED) -> Drape:
    particles = simulate(seed)
    # Centre the cloth's box on the origin (the viewer frames models about it).
    centre = 0.5 * (particles.reshape(-1, 3).min(axis=0) + particles.reshape(-1, 3).max(axis=0))
    particles = particles - centre
    # Rounded as written, so a rerun compares with the file exactly, and the error is the shipped one's.
    control = np.round(fit(particles), 2)
    rms, worst = fit_error(control, particles)
    return Drape(particles, control, bezier_net(control), FIT_ROWS, FIT_COLS, rms, worst)


def module_text(result: Drape, seed: int = SEED) -> str:
    rows = []
    for row in result.control:
        rows.append("\t\t" + ", ".join(f"{c:.2f}" for point in row for c in point) + ",")
    return "\n".join([
        f"// GENERATED by web/tools/drape_fit.py (seed {seed}) — do not edit; rerun the script instead.",
        "// A gathered curtain simulated as cloth (position-based dynamics), fitted by least squares with a",
        "// uniform bicubic B-spline surface: rows × cols bicubic Bézier patches, C². `points` are its",
        "// (rows + 3) × (cols + 3) B-spline control points, row-major along u, rows from the hem up, in mm;",
        "// drape.ts converts them to the Bézier net.",
        "",
        "export const DRAPE_NET = {",
        f"\tseed: {seed},",
        f"\trows: {result.rows},",
        f"\tcols: {result.cols},",
        "\t/** Fit to the simulated particles: RMS and largest distance, mm. */",
        f"\tfitRmsMm: {result.rms_mm:.3f},",
        f"\tfitMaxMm: {result.max_mm:.3f},",
        "\tpoints: [",
        *rows,
        "\t],",
        "} as const;",
        "",
    ])


def read_module(path: Path = OUTPUT) -> tuple[dict[str, float], np.ndarray]:
    """The committed module's header numbers and its B-spline control points (rows + 3, cols + 3, 3)."""
    text = path.read_text(encoding="utf-8")
    head, _, body = text.partition("points: [")
    numbers = {}
    for line in head.splitlines():
        line = line.strip().rstrip(",")
        if ":" in line and not line.startswith(("/", "*", "export")):
            key, _, value = line.partition(":")
            numbers[key.strip()] = float(value)
    values = np.array([float(v) for v in body.partition("]")[0].replace("\n", " ").split(",") if v.strip()])
    rows, cols = int(numbers["rows"]), int(numbers["cols"])
    return numbers, values.reshape(rows + 3, cols + 3, 3)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--check", action="store_true", help="compare with the committed module, write nothing")
    args = parser.parse_args(argv)
    result = drape(args.seed)
    text = module_text(result, args.seed)
    print(f"fit: {result.rows} × {result.cols} patches, RMS {result.rms_mm:.2f} mm, max {result.max_mm:.2f} mm")
    if args.check:
        same = OUTPUT.is_file() and OUTPUT.read_text(encoding="utf-8") == text
        print("matches" if same else f"{OUTPUT} differs from a rerun")
        return 0 if same else 1
    OUTPUT.write_text(text, encoding="utf-8")
    print(f"wrote {OUTPUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
