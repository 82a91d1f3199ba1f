"""Ingest throughput: synthetic captures through the real ``selvedge ingest``, and a per-stage split.

* Inputs: captures made by :func:`selvedge.synth.synthesize` (8 lights in a
  ring at 45°, 16-bit PNG, noise 0.002, kinds cycling through
  jersey/rib/plain/twill/satin/basket, a different seed and metadata each),
  cached under ``bench/out/ingest-captures/`` while their manifest matches.
* Headline: each capture ingested by its own ``selvedge ingest FOLDER
  --catalogue DIR`` subprocess into a fresh catalogue; wall and CPU per
  sample, samples per minute (CLI start-up included, also shown apart).
* Stages (``stages`` sub-command, run in a fresh interpreter): the same
  ingest through :func:`selvedge.catalogue.ingest.ingest_capture` with
  ``perf_counter`` probes on its steps — source digest, the capture (split
  by its progress stages: decode, solve, integrate, write), derivatives
  (web maps, levels, thumbnail, repeat tile, colours, descriptor), photos
  for the web, and storing (blobs, then the database transaction with the
  full-text index).
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import inspect
import json
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
KINDS = ("jersey", "rib", "plain", "twill", "satin", "basket")
STRUCTURE = {"jersey": "Single jersey", "rib": "1 x 1 rib", "plain": "Plain weave", "twill": "Twill",
             "satin": "Satin", "basket": "other"}
FIBRES = ("cotton 95%, elastane 5%", "cotton 100%", "wool 70%, polyamide 30%", "polyester 100%",
          "linen 55%, cotton 45%", "silk 100%")
CAPTURES_REVISION = 1


def capture_plan(quick: bool) -> list[tuple[str, int, int]]:
    """(folder name, size, index) of the captures to ingest."""
    small, large = (3, 1) if quick else (10, 2)
    return [(f"c512-{k:02d}", 512, k) for k in range(small)] + [(f"c2048-{k:02d}", 2048, k) for k in range(large)]


def _params(size: int, index: int) -> dict:
    kind = KINDS[index % len(KINDS)]
    return {"size": size, "index": index, "kind": kind, "lights": 8, "slant": 45.0, "noise": 0.002,
            "seed": 1000 * size + index, "revision": CAPTURES_REVISION}


def _synth_sha1() -> str:
    import selvedge.synth as synth

    digest = hashlib.sha1()
    for path in sorted(Path(synth.__file__).parent.glob("*.py")):
        digest.update(path.read_bytes())
    digest.update(inspect.getsource(_params).encode())
    return digest.hexdigest()


def ensure_captures(root: Path, plan: list[tuple[str, int, int]], *, log=print) -> list[Path]:
    from selvedge.synth import CONSTRUCTION, default_lights, synthesize

    root.mkdir(parents=True, exist_ok=True)
    source = _synth_sha1()
    folders = []
    for name, size, index in plan:
        folder = root / name
        manifest_path = folder / "bench-manifest.json"
        params = {**_params(size, index), "synth_sha1": source}
        if manifest_path.is_file():
            try:
                if json.loads(manifest_path.read_text()) == params:
                    folders.append(folder)
                    continue
            except ValueError:
                pass
        kind = params["kind"]
        started = time.perf_counter()
        metadata = {"name": f"Bench {kind} {size} #{index}", "construction": CONSTRUCTION[kind],
                    "structure": STRUCTURE[kind], "fibre": FIBRES[index % len(FIBRES)],
                    "weight_gsm": 120 + 20 * index, "supplier": "Bench Mills", "tags": "bench,synthetic",
                    "width_cm": 150}
        synthesize(folder, kind=kind, size=(size, size), lights=default_lights(8, slant=45.0), noise=0.002,
                   seed=params["seed"], metadata=metadata, overwrite=True)
        manifest_path.write_text(json.dumps(params))
        log(f"  synthesised {folder.name} ({size}², {kind}) in {time.perf_counter() - started:.1f} s")
        folders.append(folder)
    return folders


def _children_cpu() -> tuple[float, float]:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime, usage.ru_stime


def _timed_run(command: list[str]) -> tuple[subprocess.CompletedProcess, float, float, float]:
    """Run ``command`` to completion: (result, wall s, user CPU s, system CPU s); an error if it fails."""
    before = _children_cpu()
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = _children_cpu()
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return done, wall, after[0] - before[0], after[1] - before[1]


def ingest_cli(selvedge: Path, folders: list[Path], catalogue: Path, *, log=print) -> list[dict]:
    """One ``selvedge ingest`` per folder into a fresh ``catalogue``; wall and CPU of each."""
    shutil.rmtree(catalogue, ignore_errors=True)
    runs = []
    for folder in folders:
        command = [str(selvedge), "ingest", str(folder), "--catalogue", str(catalogue)]
        done, wall, user, system = _timed_run(command)
        size = json.loads((folder / "bench-manifest.json").read_text())["size"]
        runs.append({"folder": folder.name, "size": size, "wall_s": wall, "user_s": user, "sys_s": system,
                     "stdout": done.stdout.strip()[-300:]})
        log(f"  selvedge ingest {folder.name}: {wall:.2f} s")
    return runs


def ingest_cli_batch(selvedge: Path, folders: list[Path], catalogue: Path) -> dict:
    """All ``folders`` in one ``selvedge ingest F1 F2 ...`` (start-up paid once) into a fresh ``catalogue``."""
    shutil.rmtree(catalogue, ignore_errors=True)
    command = [str(selvedge), "ingest", *map(str, folders), "--catalogue", str(catalogue)]
    _, wall, user, system = _timed_run(command)
    return {"samples": len(folders), "wall_s": wall, "s_per_sample": wall / len(folders),
            "samples_per_minute": 60.0 * len(folders) / wall, "user_s": user, "sys_s": system}


def import_time(python: Path) -> float:
    """Seconds to start Python and import what an ingest needs (best of 3)."""
    code = "import selvedge.cli, selvedge.catalogue.ingest, selvedge.catalogue.store, selvedge.capture.pipeline"
    walls = []
    for _ in range(3):
        started = time.perf_counter()
        subprocess.run([str(python), "-c", code], check=True, capture_output=True)
        walls.append(time.perf_counter() - started)
    return min(walls)


def summarise_cli(runs: list[dict]) -> dict:
    by_size: dict[int, list[dict]] = {}
    for run in runs:
        by_size.setdefault(run["size"], []).append(run)
    out = {}
    for size, items in sorted(by_size.items()):
        walls = [r["wall_s"] for r in items]
        total = sum(walls)
        out[str(size)] = {
            "samples": len(items), "total_s": total, "median_s": statistics.median(walls),
            "min_s": min(walls), "max_s": max(walls), "samples_per_minute": 60.0 * len(items) / total,
            "user_s_median": statistics.median(r["user_s"] for r in items),
            "sys_s_median": statistics.median(r["sys_s"] for r in items),
        }
    return out


# --------------------------------------------------------------------------- stages (run in a child)


def _stages(folders: list[Path], catalogue_dir: Path) -> list[dict]:
    import selvedge.catalogue.ingest as ingest
    from selvedge.catalogue import fts
    from selvedge.catalogue.store import BlobStore, open_catalogue

    current: dict[str, float] = {}
    capture_span: list[float] = []

    def probe(owner, name: str, label: str) -> None:
        original = getattr(owner, name)

        @functools.wraps(original)
        def wrapper(*args, **kwargs):
            started = time.perf_counter()
            if label == "capture":
                capture_span[:] = [started]
            try:
                return original(*args, **kwargs)
            finally:
                ended = time.perf_counter()
                current[label] = current.get(label, 0.0) + ended - started
                if label == "capture":
                    capture_span.append(ended)

        setattr(owner, name, wrapper)

    probe(ingest, "source_digest", "source digest")
    probe(ingest, "read_capture_folder", "read capture folder")
    probe(ingest, "run_capture", "capture")
    probe(ingest, "build_derivatives", "derivatives")
    probe(ingest, "_photo_files", "photos for the web")
    probe(ingest, "_store", "store")
    probe(BlobStore, "put_file", "store: blobs (files)")
    probe(BlobStore, "put_bytes", "store: blobs (encoded)")
    probe(fts, "index_sample", "store: full-text index")

    shutil.rmtree(catalogue_dir, ignore_errors=True)
    t0 = time.perf_counter()
    catalogue = open_catalogue(catalogue_dir)
    open_s = time.perf_counter() - t0
    results = []
    try:
        for folder in folders:
            current.clear()
            reports: dict[str, list[float]] = {}

            def progress(stage: str, done: int, total: int, reports=reports) -> None:
                reports.setdefault(stage, []).append(time.perf_counter())

            started = time.perf_counter()
            result = ingest.ingest_capture(catalogue, folder, progress=progress)
            total = time.perf_counter() - started
            stages = dict(current)
            split = {}
            if len(capture_span) == 2 and {"decode", "solve", "integrate", "write"} <= set(reports):
                # decode / solve report after each image / tile; integrate and write report 0 then 1.
                begin, end = capture_span
                points = [("read + decode", begin, reports["decode"][-1]),
                          ("solve", reports["decode"][-1], reports["solve"][-1]),
                          ("albedo, gloss, confidence maps", reports["solve"][-1], reports["integrate"][0]),
                          ("integrate", reports["integrate"][0], reports["integrate"][-1]),
                          ("height maps, record, report, writes", reports["integrate"][-1], end)]
                split = {f"capture: {label}": max(0.0, b - a) for label, a, b in points}
            store = stages.get("store", 0.0)
            blobs = stages.get("store: blobs (files)", 0.0) + stages.get("store: blobs (encoded)", 0.0)
            stages["store: database (rows, FTS, commit)"] = max(0.0, store - blobs)
            size = json.loads((folder / "bench-manifest.json").read_text())["size"]
            results.append({"folder": folder.name, "size": size, "total_s": total, "stages": stages,
                            "capture_split": split, "created": result.created})
    finally:
        catalogue.close()
    return [{"open_catalogue_s": open_s}, *results]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="ingest benchmark helpers")
    sub = parser.add_subparsers(dest="command", required=True)
    stages = sub.add_parser("stages", help="in-process ingest with stage probes; prints JSON")
    stages.add_argument("--catalogue", type=Path, required=True)
    stages.add_argument("folders", type=Path, nargs="+")
    args = parser.parse_args(argv)
    if args.command == "stages":
        print(json.dumps(_stages(args.folders, args.catalogue)))
    return 0


def run_stages(folders: list[Path], catalogue: Path) -> dict:
    """The stage split, measured in a fresh interpreter (so imports and caches start cold, as in the CLI)."""
    done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "stages", "--catalogue", str(catalogue),
                           *map(str, folders)], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"stage split failed: {done.stderr.strip()[-2000:]}")
    head, *runs = json.loads(done.stdout.strip().splitlines()[-1])
    by_size: dict[int, list[dict]] = {}
    for run in runs:
        by_size.setdefault(run["size"], []).append(run)
    out = {"open_catalogue_s": head["open_catalogue_s"], "runs": runs, "by_size": {}}
    for size, items in sorted(by_size.items()):
        # The first run of the child also pays the imports; drop it when there are more of that size.
        use = items[1:] if len(items) > 1 else items
        labels: list[str] = []
        for item in use:
            for label in [*item["stages"], *item["capture_split"]]:
                if label not in labels:
                    labels.append(label)
        medians = {}
        for label in labels:
            values = [item["stages"].get(label, item["capture_split"].get(label, 0.0)) for item in use]
            medians[label] = statistics.median(values)
        out["by_size"][str(size)] = {"runs_used": len(use), "total_s": statistics.median(i["total_s"] for i in use),
                                     "stages_s": medians}
    return out


if __name__ == "__main__":
    sys.exit(main())
