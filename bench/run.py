"""Benchmark of the capture engine (``make bench``; not part of ``make test``).

Measures, in one run on this machine:

* the floor: decoding the 8 input images sequentially with OpenCV and encoding
  the three main maps (albedo 8-bit RGB, normal 16-bit RGB, height 16-bit grey
  PNG) with OpenCV's default settings;
* ``selvedge capture --method ls`` and ``--method robust`` end to end, run as
  subprocesses of the real CLI (Python start-up included, reported apart too);
* the peak resident memory of the CLI on a 24-megapixel (6000x4000) capture.

and checks them against the targets of the issue:

1. ls end to end <= 2x the decode+encode floor (8 x 2048², 16-bit RGB);
2. robust <= 3x ls;
3. peak RSS on 8 x 24 MP < 4 GB.

Inputs are generated once into ``bench/out/`` and reused while their
manifest (generator, parameters, file sizes) matches.  Results go to stdout,
``bench/results.md`` and ``bench/results.json``.  See bench/README.md.

Usage::

    .venv/bin/python bench/run.py              # full run
    .venv/bin/python bench/run.py --quick      # 2048² only, 1 run
    .venv/bin/python bench/run.py --skip-large # no 24-MP memory run
"""

from __future__ import annotations

import argparse
import hashlib
import inspect
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from datetime import datetime, timezone
from pathlib import Path

import cv2
import numpy as np

from machine import busy_seconds, host_info, run_json_probe, source_hash

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
VENV_BIN = Path(sys.executable).parent
SELVEDGE = VENV_BIN / "selvedge"

#: Targets of the issue.
TARGET_LS_OVER_BASELINE = 2.0
TARGET_ROBUST_OVER_LS = 3.0
TARGET_PEAK_BYTES = 4 * 1024**3  # "4 GB", read as 4 GiB; also shown in 10^9 bytes

LIGHTS = 8
SLANT = 45.0
MEDIUM = (2048, 2048)  # (H, W)
LARGE = (4000, 6000)  # (H, W): 6000 x 4000, 24 MP
#: Generator revision: bump when the texture/render code below changes meaning.
GENERATOR_REVISION = 3


# --------------------------------------------------------------------------
# input generation
# --------------------------------------------------------------------------


def _ring(count: int = LIGHTS, slant: float = SLANT) -> tuple[np.ndarray, np.ndarray]:
    """Tilts (degrees) and unit directions of an evenly spaced ring of lights."""
    from selvedge.capture.lights import direction_from_tilt_slant

    tilts = np.arange(count) * (360.0 / count)
    return tilts, direction_from_tilt_slant(tilts, np.full(count, slant))


def _fibre_tile(seed: int, size: int = 512) -> np.ndarray:
    """A periodic band-passed noise tile in [-1, 1] (fibre fuzz, slubs)."""
    rng = np.random.default_rng(seed)
    white = rng.standard_normal((size, size))
    f = np.fft.fftfreq(size)
    radius = np.hypot(f[:, None], f[None, :])
    # anisotropic band: short along x (fibres), longer along y (slubs)
    shaped = np.fft.fft2(white) * np.exp(-((radius - 0.08) ** 2) / (2 * 0.05**2))
    tile = np.real(np.fft.ifft2(shaped))
    tile /= np.abs(tile).max()
    return tile.astype(np.float32)


def _yarn_hash(index: np.ndarray, salt: int) -> np.ndarray:
    """A reproducible pseudo-random value in [0, 1) per integer yarn index."""
    h = (index.astype(np.int64) * 2654435761 + salt * 40503) & 0xFFFFFFFF
    h ^= h >> 15
    h = (h * 2246822519) & 0xFFFFFFFF
    h ^= h >> 13
    return (h & 0xFFFF).astype(np.float32) / 65536.0


class Weave:
    """A procedural plain-weave swatch: height (pixels) and linear albedo as functions of (row, col).

    Yarns are tubes of ``period`` pixels with over/under interlacing, a twist
    striation, a periodic fibre-noise texture and per-yarn colour variation;
    two yarn colours (warp indigo, weft ecru).  Everything is a function of
    global pixel coordinates, so the image can be rendered in row bands.
    """

    def __init__(self, seed: int = 0, period: float = 18.0) -> None:
        self.period = period
        self.tile = _fibre_tile(seed)
        self.seed = seed
        self.warp = np.array([0.10, 0.16, 0.42], np.float32)  # linear RGB
        self.weft = np.array([0.62, 0.55, 0.40], np.float32)

    def height_and_top(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, ...]:
        P = self.period
        v = (rows.astype(np.float32) / P)[:, None]
        u = (cols.astype(np.float32) / P)[None, :]
        i = np.floor(u)
        j = np.floor(v)
        fu = u - i - 0.5
        fv = v - j - 0.5
        amp = 0.22 * P  # interlacing amplitude, pixels
        radius = 0.30 * P
        warp = radius * np.maximum(np.cos(np.pi * fu), 0.0) ** 0.7 + amp * np.sin(np.pi * (v + i))
        weft = radius * np.maximum(np.cos(np.pi * fv), 0.0) ** 0.7 - amp * np.sin(np.pi * (u + j))
        # twist striations along each yarn
        warp += 0.25 * np.cos(2 * np.pi * (3.0 * fu + 1.3 * v))
        weft += 0.25 * np.cos(2 * np.pi * (3.0 * fv + 1.3 * u))
        diff = warp - weft
        top = 1.0 / (1.0 + np.exp(-diff / 0.6))  # 1 = warp on top
        height = np.maximum(warp, weft) + 0.6 * np.log1p(np.exp(-np.abs(diff) / 0.6))
        n = self.tile.shape[0]
        fuzz = self.tile[np.ix_(rows % n, cols % n)]
        height += 0.8 * fuzz
        return height.astype(np.float32), top.astype(np.float32), i[0], j[:, 0], fuzz

    def band(self, r0: int, r1: int, width: int) -> tuple[np.ndarray, np.ndarray]:
        """Unit normals (h, W, 3) and linear albedo (h, W, 3) of rows r0..r1."""
        rows = np.arange(r0 - 1, r1 + 1)
        cols = np.arange(-1, width + 1)
        height, top, i, j, fuzz = self.height_and_top(rows, cols)
        dzdx = 0.5 * (height[1:-1, 2:] - height[1:-1, :-2])
        dzdy = -0.5 * (height[2:, 1:-1] - height[:-2, 1:-1])  # y up = row decreasing
        normals = np.empty((r1 - r0, width, 3), np.float32)
        inv = 1.0 / np.sqrt(dzdx * dzdx + dzdy * dzdy + 1.0)
        normals[..., 0] = -dzdx * inv
        normals[..., 1] = -dzdy * inv
        normals[..., 2] = inv
        t = top[1:-1, 1:-1, None]
        warp_var = 0.85 + 0.3 * _yarn_hash(i[1:-1], self.seed)[None, :, None]
        weft_var = 0.85 + 0.3 * _yarn_hash(j[1:-1], self.seed + 7)[:, None, None]
        albedo = t * (self.warp * warp_var) + (1 - t) * (self.weft * weft_var)
        albedo *= 1.0 + 0.12 * fuzz[1:-1, 1:-1, None]
        return normals, albedo.astype(np.float32)


def _write_toml(folder: Path, names: list[str], tilts: np.ndarray, pixel_size_mm: float) -> None:
    lines = ["version = 1", f"pixel_size_mm = {pixel_size_mm}", 'color_space = "linear"', ""]
    lines += ["[metadata]", 'generator = "bench/run.py"', ""]
    for name, tilt in zip(names, tilts, strict=True):
        lines += ["[[image]]", f'file = "{name}"', f"tilt = {float(tilt):.6f}", f"slant = {SLANT}", ""]
    (folder / "capture.toml").write_text("\n".join(lines), encoding="utf-8")


def generate_own(folder: Path, size: tuple[int, int], *, seed: int = 0, noise: float = 0.002) -> None:
    """Render a capture folder in row bands; memory ~ K x H x W x 3 x 2 bytes plus a band."""
    H, W = size
    folder.mkdir(parents=True, exist_ok=True)
    tilts, lights = _ring()
    weave = Weave(seed=seed)
    K = len(lights)
    images = [np.empty((H, W, 3), np.uint16) for _ in range(K)]  # BGR, for cv2.imwrite
    exposure = 1.1
    band_rows = max(16, (1 << 20) // W)
    starts = list(range(0, H, band_rows))
    lights32 = lights.astype(np.float32)

    def render(index: int) -> None:
        r0 = starts[index]
        r1 = min(H, r0 + band_rows)
        normals, albedo = weave.band(r0, r1, W)
        rng = np.random.default_rng([seed, index])
        for k in range(K):
            shading = np.maximum(normals @ lights32[k], 0.0)
            value = albedo * (exposure * shading)[..., None]
            value += rng.standard_normal(value.shape, dtype=np.float32) * noise
            np.clip(value, 0.0, 1.0, out=value)
            value *= 65535.0
            np.rint(value, out=value)
            images[k][r0:r1] = value[..., ::-1].astype(np.uint16)

    with ThreadPoolExecutor(os.cpu_count() or 1) as pool:
        list(pool.map(render, range(len(starts))))
    names = [f"light_{k + 1:02d}.png" for k in range(K)]

    def write(k: int) -> None:
        if not cv2.imwrite(str(folder / names[k]), images[k]):
            raise OSError(f"cannot write {folder / names[k]}")

    with ThreadPoolExecutor(os.cpu_count() or 1) as pool:
        list(pool.map(write, range(K)))
    _write_toml(folder, names, tilts, 0.05)


def generate_synth(folder: Path, size: tuple[int, int], *, seed: int = 0, noise: float = 0.002) -> None:
    """Use the project's own generator, selvedge.synth.synthesize."""
    from selvedge.synth import default_lights, synthesize

    synthesize(
        folder,
        kind="jersey",
        size=size,
        lights=default_lights(LIGHTS, slant=SLANT),
        noise=noise,
        bit_depth=16,
        pixel_size_mm=0.05,
        seed=seed,
        overwrite=True,
    )


def _synth_available() -> tuple[bool, str]:
    try:
        from selvedge.synth import default_lights, synthesize  # noqa: F401
    except Exception as exc:  # being written by someone else: any failure means "not yet"
        return False, f"{type(exc).__name__}: {exc}"
    return True, ""


def _check_capture(folder: Path, size: tuple[int, int]) -> list[Path]:
    """The capture's images, after checking they are K 16-bit RGB PNGs of ``size``."""
    from selvedge.capture.formats import read_capture_toml
    from selvedge.maps.io import probe_image

    spec = read_capture_toml(folder)
    if len(spec.images) != LIGHTS:
        raise ValueError(f"{folder}: {len(spec.images)} images, expected {LIGHTS}")
    for path in spec.images:
        info = probe_image(path)
        if (info.height, info.width) != size or info.channels != 3 or info.bit_depth != 16 or info.format != "png":
            raise ValueError(f"{path}: {info} is not a {size[1]}x{size[0]} 16-bit RGB PNG")
    return list(spec.images)


def _synth_source() -> bytes:
    """The source of selvedge.synth, so a change to the generator regenerates the cache."""
    try:
        import selvedge.synth as synth

        files = sorted(Path(synth.__file__).parent.glob("*.py"))
    except Exception:
        return b""
    return b"".join(f.name.encode() + f.read_bytes() for f in files)


def _manifest_params(name: str, size: tuple[int, int], generator: str) -> dict:
    own_source = inspect.getsource(Weave) + inspect.getsource(generate_own) + inspect.getsource(_fibre_tile)
    return {
        "name": name,
        "size_hw": list(size),
        "lights": LIGHTS,
        "slant": SLANT,
        "bit_depth": 16,
        "noise": 0.002,
        "seed": 0,
        "generator": generator,
        "generator_revision": GENERATOR_REVISION,
        "generator_source_sha1": hashlib.sha1(own_source.encode() if generator == "bench" else _synth_source()).hexdigest(),
        "opencv": cv2.__version__,
    }


def ensure_capture(out: Path, name: str, size: tuple[int, int], *, prefer: str, regenerate: bool, log) -> dict:
    """Generate (or reuse) the capture folder ``out/name``; returns its manifest."""
    folder = out / name
    manifest_path = folder / "bench-manifest.json"
    synth_ok, synth_reason = _synth_available()
    generator = "synth" if prefer == "synth" or (prefer == "auto" and synth_ok) else "bench"
    params = _manifest_params(name, size, generator)
    if manifest_path.is_file() and not regenerate:
        try:
            manifest = json.loads(manifest_path.read_text())
            files_ok = all((folder / f).is_file() and (folder / f).stat().st_size == s for f, s in manifest["files"].items())
            if manifest["params"] == params and files_ok:
                _check_capture(folder, size)
                log(f"  reusing {folder} ({manifest['params']['generator']} generator, cached)")
                return manifest
        except Exception as exc:
            log(f"  cache at {folder} unusable ({exc}); regenerating")
    if folder.exists():
        shutil.rmtree(folder)
    started = time.perf_counter()
    note = ""
    if generator == "synth":
        try:
            generate_synth(folder, size)
            _check_capture(folder, size)
        except Exception as exc:
            if prefer == "synth":
                raise
            note = f"selvedge.synth failed ({type(exc).__name__}: {exc}); used the bench generator"
            log(f"  {note}")
            generator = "bench"
            params = _manifest_params(name, size, generator)
            shutil.rmtree(folder, ignore_errors=True)
    elif prefer == "auto" and not synth_ok:
        note = f"selvedge.synth not importable ({synth_reason}); used the bench generator"
        log(f"  {note}")
    if generator == "bench":
        generate_own(folder, size)
    images = _check_capture(folder, size)
    elapsed = time.perf_counter() - started
    files = {p.name: p.stat().st_size for p in sorted(folder.iterdir()) if p.is_file() and p.name != manifest_path.name}
    manifest = {
        "params": params,
        "files": files,
        "generated": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "generation_s": round(elapsed, 2),
        "image_bytes": sum(p.stat().st_size for p in images),
        "note": note,
    }
    manifest_path.write_text(json.dumps(manifest, indent=2))
    log(f"  generated {folder} with the {generator} generator in {elapsed:.1f} s "
        f"({manifest['image_bytes'] / 1e6:.0f} MB of PNG)")
    return manifest


# --------------------------------------------------------------------------
# measurements
# --------------------------------------------------------------------------


def _stats(values: list[float], cpu: list[tuple[float, float]] | None = None) -> dict:
    result = {"best": min(values), "median": statistics.median(values), "runs": values}
    if cpu:
        result["user_s"] = statistics.median(u for u, _ in cpu)
        result["sys_s"] = statistics.median(s for _, s in cpu)
    return result


def _cpu(who: int) -> tuple[float, float]:
    usage = resource.getrusage(who)
    return usage.ru_utime, usage.ru_stime


class LoadWindow:
    """How much CPU other processes took while we measured (they disturb the figures)."""

    def __init__(self) -> None:
        self.start = time.perf_counter()
        self.busy = busy_seconds()
        self.own = sum(_cpu(resource.RUSAGE_SELF)) + sum(_cpu(resource.RUSAGE_CHILDREN))

    def stop(self) -> dict:
        wall = time.perf_counter() - self.start
        busy = busy_seconds() - self.busy
        own = sum(_cpu(resource.RUSAGE_SELF)) + sum(_cpu(resource.RUSAGE_CHILDREN)) - self.own
        cores = os.cpu_count() or 1
        other = max(0.0, busy - own)
        return {"wall_s": wall, "own_cpu_s": own, "other_cpu_s": other, "other_share": other / (wall * cores)}


def _capture_command(folder: Path, output: Path, method: str) -> list[str]:
    return [str(SELVEDGE), "capture", str(folder), "-o", str(output), "--method", method, "--overwrite"]


#: Extra environment for the CLI runs (--env KEY=VALUE), for experiments.
CLI_ENV: dict[str, str] = {}


def _cli_env() -> dict[str, str]:
    return {**os.environ, **CLI_ENV}


def run_cli(command: list[str]) -> tuple[float, tuple[float, float]]:
    """Wall time and (user, sys) CPU of one CLI run (raises with its stderr on failure)."""
    before = _cpu(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=_cli_env())
    elapsed = time.perf_counter() - started
    after = _cpu(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return elapsed, (after[0] - before[0], after[1] - before[1])


#: Run in a fresh interpreter so its RUSAGE_CHILDREN holds only the one CLI run.
_PEAK_HELPER = r"""
import json, resource, subprocess, sys, time
started = time.perf_counter()
done = subprocess.run(sys.argv[1:], capture_output=True, text=True)
elapsed = time.perf_counter() - started
usage = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"rc": done.returncode, "wall_s": elapsed, "maxrss_kib": usage.ru_maxrss,
                  "user_s": usage.ru_utime, "sys_s": usage.ru_stime, "stderr": done.stderr[-2000:]}))
"""


def run_cli_peak(command: list[str]) -> dict:
    """Wall time, CPU time and peak RSS (bytes) of one CLI run, measured by a fresh helper."""
    done = subprocess.run([sys.executable, "-c", _PEAK_HELPER, *command], capture_output=True, text=True, check=True,
                          env=_cli_env())
    result = json.loads(done.stdout)
    if result["rc"] != 0:
        raise RuntimeError(f"{' '.join(command)} failed ({result['rc']}): {result['stderr'].strip()}")
    result["peak_bytes"] = result.pop("maxrss_kib") * 1024  # Linux reports KiB
    result.pop("stderr")
    return result


def baseline_once(images: list[Path], maps: dict[str, np.ndarray], scratch: Path) -> tuple[float, float, tuple]:
    """Sequential single-thread cv2 decode of the images, then cv2.imwrite of the maps (default params).

    Returns the decode and encode wall times and the (user, sys) CPU of both.
    """
    cpu0 = _cpu(resource.RUSAGE_SELF)
    started = time.perf_counter()
    for path in images:
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise OSError(f"cv2 cannot decode {path}")
        del image
    decoded = time.perf_counter()
    for name, array in maps.items():
        if not cv2.imwrite(str(scratch / f"{name}.png"), array):
            raise OSError(f"cv2 cannot write {name}")
    encoded = time.perf_counter()
    cpu1 = _cpu(resource.RUSAGE_SELF)
    return decoded - started, encoded - decoded, (cpu1[0] - cpu0[0], cpu1[1] - cpu0[1])


def load_maps(folder: Path, size: tuple[int, int]) -> dict[str, np.ndarray]:
    """The albedo, normal and height maps of a capture run, as cv2 arrays to re-encode."""
    H, W = size
    expected = {"albedo": ((H, W, 3), np.uint8), "normal": ((H, W, 3), np.uint16), "height": ((H, W), np.uint16)}
    maps = {}
    for name, (shape, dtype) in expected.items():
        array = cv2.imread(str(folder / f"{name}.png"), cv2.IMREAD_UNCHANGED)
        if array is None or array.shape != shape or array.dtype != dtype:
            got = None if array is None else (array.shape, array.dtype)
            raise ValueError(f"{folder / name}.png: expected {shape} {np.dtype(dtype)}, got {got}")
        maps[name] = array
    return maps


# --------------------------------------------------------------------------
# machine
# --------------------------------------------------------------------------


def machine_info() -> dict:
    info = host_info()
    info.update(numpy=np.__version__, opencv=cv2.__version__, cv2_threads=cv2.getNumThreads())
    try:
        import scipy

        info["scipy"] = scipy.__version__
    except ImportError:
        pass
    try:
        from threadpoolctl import threadpool_info

        pools = threadpool_info()
        info["blas"] = "; ".join(
            f"{p.get('internal_api')} {p.get('version')} ({p.get('threading_layer', '?')}, {p.get('num_threads')} threads)"
            for p in pools
        ) or "none found"
        info["blas_source"] = "threadpoolctl"
    except ImportError:
        try:
            deps = np.show_config(mode="dicts")["Build Dependencies"]
            blas = deps.get("blas", {})
            lapack = deps.get("lapack", {})
            info["blas"] = f"{blas.get('name')} {blas.get('version')}; lapack {lapack.get('name')} {lapack.get('version')}"
        except Exception as exc:  # older numpy: no dicts mode
            info["blas"] = f"unknown ({exc})"
        info["blas_source"] = "numpy.show_config (threadpoolctl not installed)"
    info["thread_env"] = {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                                     "PYTHONDONTWRITEBYTECODE") if k in os.environ}
    return info


# --------------------------------------------------------------------------
# report
# --------------------------------------------------------------------------


def _s(seconds: float) -> str:
    return f"{seconds:.2f} s"


def _cpu_cell(stats: dict) -> str:
    return f"{stats['user_s']:.2f} / {stats['sys_s']:.2f} s" if "user_s" in stats else ""


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def _load_note(window: dict | None) -> str:
    if not window:
        return ""
    share = window["other_share"]
    text = f"other processes used {share:.0%} of the machine's CPU during these measurements"
    return text + (" — figures are disturbed, rerun on a quiet machine" if share > 0.10 else "")


def render_markdown(results: dict) -> str:
    m = results["machine"]
    lines = ["# Capture engine benchmark", ""]
    lines.append(f"Run {results['date']} ({'quick' if results['quick'] else 'full'}; "
                 f"best and median of {results['runs']} run(s); wall clock).")
    if results.get("cli_env"):
        lines.append(f"CLI runs with extra environment {results['cli_env']}.")
    lines.append("")
    med = results.get("medium")
    if med:
        b = med["baseline"]
        st = results["startup"]
        lines += [f"## 8 x {med['size'][1]}x{med['size'][0]} 16-bit RGB ({med['generator']} generator, "
                  f"{med['input_png_bytes'] / 1e6:.0f} MB of PNG)", ""]
        lines += ["| figure | best | median | CPU user / sys (median) | notes |", "|---|---:|---:|---:|---|"]
        lines.append(f"| start-up: `selvedge --help` | {_s(st['help']['best'])} | {_s(st['help']['median'])} | "
                     f"{_cpu_cell(st['help'])} | interpreter + CLI module |")
        lines.append(f"| start-up: imports of the capture path | {_s(st['imports']['best'])} | "
                     f"{_s(st['imports']['median'])} | {_cpu_cell(st['imports'])} | "
                     "`python -c 'import selvedge.cli, selvedge.capture.pipeline'` |")
        lines.append(f"| baseline: decode 8 images (cv2.imread, 1 thread) | {_s(b['decode']['best'])} | "
                     f"{_s(b['decode']['median'])} | | |")
        lines.append(f"| baseline: encode 3 maps (cv2.imwrite defaults) | {_s(b['encode']['best'])} | "
                     f"{_s(b['encode']['median'])} | | albedo 8-bit RGB, normal 16-bit RGB, height 16-bit grey |")
        lines.append(f"| **baseline: decode + encode** | {_s(b['total']['best'])} | {_s(b['total']['median'])} | "
                     f"{_cpu_cell(b['total'])} | in process, no start-up |")
        for method in ("ls", "robust"):
            c = med["capture"][method]
            lines.append(f"| **`selvedge capture --method {method}`** | {_s(c['best'])} | {_s(c['median'])} | "
                         f"{_cpu_cell(c)} | end to end, subprocess |")
        lines.append("")
        lines += ["| check | ratio (best) | ratio (median) | target | verdict |", "|---|---:|---:|---:|---|"]
        for check in med["checks"]:
            lines.append(f"| {check['name']} | {check['best']:.2f}x | {check['median']:.2f}x | "
                         f"<= {check['target']:.0f}x | **{_verdict(check['pass'])}** |")
        lines.append("")
        if med.get("load"):
            lines += [f"Background: {_load_note(med['load'])}.", ""]
    large = results.get("large")
    if large:
        lines += [f"## 8 x {large['size'][1]}x{large['size'][0]} (24 MP) 16-bit RGB, peak memory "
                  f"({large['generator']} generator, {large['input_png_bytes'] / 1e6:.0f} MB of PNG)", ""]
        lines += ["| method | peak RSS | wall | CPU user / sys | target | verdict |", "|---|---:|---:|---:|---:|---|"]
        for method, r in large["runs"].items():
            peak = r["peak_bytes"]
            lines.append(f"| `{method}` | {peak / 1024**3:.2f} GiB ({peak / 1e9:.2f} GB) | {_s(r['wall_s'])} | "
                         f"{r['user_s']:.1f} / {r['sys_s']:.1f} s | < 4 GiB | **{_verdict(r['pass'])}** |")
        lines.append("")
        lines.append(f"The input stack alone is {large['stack_bytes'] / 1024**3:.2f} GiB "
                     f"(8 x 6000 x 4000 x 3 x 2 bytes).")
        if large.get("load"):
            lines.append(f"Background: {_load_note(large['load'])}.")
        lines.append("")
    lines += ["## Machine", ""]
    ram = m.get("ram_bytes")
    lines += [
        f"- CPU: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable)",
        f"- RAM: {ram / 1024**3:.1f} GiB" if ram else "- RAM: unknown",
        f"- Python {m['python']}, NumPy {m['numpy']}, SciPy {m.get('scipy', '?')}, OpenCV {m['opencv']} "
        f"(cv2 threads {m['cv2_threads']})",
        f"- BLAS: {m['blas']} [{m['blas_source']}]",
        f"- {m['platform']}; selvedge at {m.get('git', '?')} (sources {results.get('source_sha1', '?')})",
    ]
    if m["thread_env"]:
        lines.append(f"- environment: {m['thread_env']}")
    touch = m.get("first_touch")
    if touch:
        lines.append(f"- memory: first touch of fresh memory {touch['fresh_gb_s']:.2f} GB/s, "
                     f"rewrite of touched memory {touch['rewrite_gb_s']:.1f} GB/s"
                     + (" (slow first touch: a VM that hands freed memory back to its host)"
                        if touch["fresh_gb_s"] < 1.0 else ""))
    for note in results.get("notes", []):
        lines.append(f"- note: {note}")
    lines.append("")
    return "\n".join(lines)


_TOUCH_PROBE = r"""
import json, time, numpy as np
a = np.empty(1 << 26, np.float32)  # 256 MiB, not yet touched
t0 = time.perf_counter(); a.fill(1.0); t1 = time.perf_counter(); a.fill(2.0); t2 = time.perf_counter()
print(json.dumps({"fresh_gb_s": a.nbytes / (t1 - t0) / 1e9, "rewrite_gb_s": a.nbytes / (t2 - t1) / 1e9}))
"""


def first_touch_probe() -> dict | None:
    """Cost of memory the process has never touched (page faults), in a fresh interpreter."""
    return run_json_probe(_TOUCH_PROBE)


# --------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="2048² only, 1 run")
    parser.add_argument("--skip-large", action="store_true", help="skip the 24-MP peak-memory runs")
    parser.add_argument("--runs", type=int, default=3, help="repetitions of the 2048² figures (default 3)")
    parser.add_argument("--generator", choices=("auto", "synth", "bench"), default="auto",
                        help="2048² inputs: selvedge.synth if importable (auto), or force one")
    parser.add_argument("--regenerate", action="store_true", help="ignore the cached inputs")
    parser.add_argument("--out", type=Path, default=BENCH / "out", help="cache and scratch folder")
    parser.add_argument("--env", action="append", default=[], metavar="KEY=VALUE",
                        help="extra environment for the CLI runs (experiments, e.g. OPENBLAS_NUM_THREADS=1)")
    parser.add_argument("--no-write", action="store_true", help="do not write bench/results.{md,json}")
    args = parser.parse_args(argv)
    runs = 1 if args.quick else max(1, args.runs)
    skip_large = args.skip_large or args.quick
    for item in args.env:
        key, sep, value = item.partition("=")
        if not sep or not key:
            parser.error(f"--env {item!r}: give KEY=VALUE")
        CLI_ENV[key] = value

    def log(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    if not SELVEDGE.is_file():
        log(f"error: {SELVEDGE} not found; run make install")
        return 2
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    machine = machine_info()
    machine["first_touch"] = first_touch_probe()
    source_at_start = source_hash()
    results: dict = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "quick": args.quick,
                     "runs": runs, "cli_env": dict(CLI_ENV), "source_sha1": source_at_start, "machine": machine,
                     "notes": []}

    log("inputs:")
    med_manifest = ensure_capture(out, "capture-2048", MEDIUM, prefer=args.generator, regenerate=args.regenerate, log=log)
    if med_manifest.get("note"):
        results["notes"].append(med_manifest["note"])
    large_manifest = None
    if not skip_large:
        large_manifest = ensure_capture(out, "capture-6000x4000", LARGE, prefer="bench", regenerate=args.regenerate,
                                        log=log)
    med_folder = out / "capture-2048"
    images = _check_capture(med_folder, MEDIUM)

    # Warm-up: one ls run (page cache, imports) whose maps are the baseline's content.
    log("warm-up capture (ls):")
    warm_out = out / "maps-2048-warmup"
    warm, _ = run_cli(_capture_command(med_folder, warm_out, "ls"))
    log(f"  {warm:.2f} s")
    maps = load_maps(warm_out, MEDIUM)

    window = LoadWindow()
    log("start-up:")
    help_runs = [run_cli([str(SELVEDGE), "--help"]) for _ in range(runs)]
    import_runs = [run_cli([sys.executable, "-c", "import selvedge.cli, selvedge.capture.pipeline"]) for _ in range(runs)]
    results["startup"] = {"help": _stats(*map(list, zip(*help_runs, strict=True))), "imports": _stats(*map(list, zip(*import_runs, strict=True)))}
    log(f"  --help {results['startup']['help']['best']:.2f} s, imports {results['startup']['imports']['best']:.2f} s")

    decode, encode, total, base_cpu = [], [], [], []
    capture: dict[str, list] = {"ls": [], "robust": []}
    with tempfile.TemporaryDirectory(dir=out, prefix="baseline-") as scratch:
        for run in range(runs):
            # Interleaved, so slow drift of the machine affects every figure alike.
            d, e, cpu = baseline_once(images, maps, Path(scratch))
            decode.append(d)
            encode.append(e)
            total.append(d + e)
            base_cpu.append(cpu)
            log(f"run {run + 1}/{runs}: baseline decode {d:.2f} s + encode {e:.2f} s")
            for method in ("ls", "robust"):
                elapsed, cpu = run_cli(_capture_command(med_folder, out / f"maps-2048-{method}", method))
                capture[method].append((elapsed, cpu))
                log(f"run {run + 1}/{runs}: capture {method} {elapsed:.2f} s (user {cpu[0]:.2f} s, sys {cpu[1]:.2f} s)")
    baseline = {"decode": _stats(decode), "encode": _stats(encode), "total": _stats(total, base_cpu)}
    cap = {method: _stats([w for w, _ in values], [c for _, c in values]) for method, values in capture.items()}
    checks = []
    for name, num, den, target in (
        ("ls / baseline", cap["ls"], baseline["total"], TARGET_LS_OVER_BASELINE),
        ("robust / ls", cap["robust"], cap["ls"], TARGET_ROBUST_OVER_LS),
    ):
        best = num["best"] / den["best"]
        median = num["median"] / den["median"]
        checks.append({"name": name, "best": best, "median": median, "target": target, "pass": best <= target})
    results["medium"] = {"size": list(MEDIUM), "generator": med_manifest["params"]["generator"],
                         "input_png_bytes": med_manifest["image_bytes"], "baseline": baseline, "capture": cap,
                         "checks": checks, "load": window.stop()}
    results["notes"].append("verdicts use the best-of-N ratios; the inputs are in the page cache for every run "
                            "(the warm-up run reads them first)")

    if large_manifest is not None:
        large_folder = out / "capture-6000x4000"
        large_runs = {}
        window = LoadWindow()
        for method in ("ls", "robust"):
            log(f"24 MP capture {method} (peak memory):")
            r = run_cli_peak(_capture_command(large_folder, out / f"maps-6000x4000-{method}", method))
            r["pass"] = r["peak_bytes"] < TARGET_PEAK_BYTES
            large_runs[method] = r
            log(f"  {r['wall_s']:.1f} s, peak RSS {r['peak_bytes'] / 1024**3:.2f} GiB")
        H, W = LARGE
        results["large"] = {"size": list(LARGE), "generator": large_manifest["params"]["generator"],
                            "input_png_bytes": large_manifest["image_bytes"], "runs": large_runs,
                            "stack_bytes": LIGHTS * H * W * 3 * 2, "load": window.stop()}

    source_at_end = source_hash()
    if source_at_end != source_at_start:
        results["source_changed"] = source_at_end
        results["notes"].insert(0, f"WARNING: src/selvedge changed during the run ({source_at_start} -> "
                                   f"{source_at_end}); the figures mix versions, run again")
        log("warning: src/selvedge changed during the run; the figures mix versions")
    markdown = render_markdown(results)
    print(markdown)
    if not args.no_write:
        (BENCH / "results.md").write_text(markdown, encoding="utf-8")
        (BENCH / "results.json").write_text(json.dumps(results, indent=2), encoding="utf-8")
        log(f"wrote {BENCH / 'results.md'} and {BENCH / 'results.json'}")
    verdicts = [c["pass"] for c in checks] + [r["pass"] for r in results.get("large", {}).get("runs", {}).values()]
    return 0 if all(verdicts) else 1


if __name__ == "__main__":
    sys.exit(main())
