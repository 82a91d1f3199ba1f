"""Batch ingest throughput on Dask: 40 synthetic captures (512², 8 lights) with 1 and 2 local workers.

Not part of ``make test``.  Each configuration gets a fresh catalogue (SQLite, created and migrated
before the clock starts) and a fresh ``LocalCluster`` of N single-threaded worker processes (OpenCV
and the BLAS pinned to one thread per worker by the task itself, and ``OMP_NUM_THREADS=1`` by Dask's
nanny), warmed by importing the capture engine on every worker; the clock covers planning (the
fingerprints) and the whole batch, as ``selvedge ingest --scheduler local`` runs it.  The cluster's
start-up is shown apart.

The machine may be shared: the load average, and the CPU time the workers got against what N cores
would have given them over the same wall time, are reported with every run, so a ratio below the
target on a busy machine can be told from a slow batch.  Target: 2 workers ≥ 1.6× the throughput
of 1 (exit status 1 when missed).

    .venv/bin/python bench/ingest/run.py [--captures 40] [--size 512] [--order 1,2,2,1]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parents[1]
sys.path.insert(0, str(REPO / "bench"))

from machine import busy_seconds, host_info, package_versions, source_hash, write_results  # noqa: E402

TARGET = 1.6
OUT = REPO / "bench" / "out" / "batch-ingest"
KINDS = ("jersey", "rib", "plain", "twill", "satin", "basket")


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _synth(folder: str, size: int, index: int) -> str:
    from selvedge.synth import synthesize

    if not (Path(folder) / "capture.toml").is_file():
        synthesize(Path(folder), kind=KINDS[index % len(KINDS)], size=(size, size), lights=8, noise=0.002,
                   seed=7000 + index, overwrite=True)
    return folder


def make_captures(count: int, size: int) -> list[Path]:
    """The captures (cached under bench/out/), synthesised on a local cluster of two workers."""
    from selvedge.catalogue import batch

    base = OUT / f"captures-{size}"
    folders = [str(base / f"c{size}-{k:02d}") for k in range(count)]
    missing = [k for k, folder in enumerate(folders) if not (Path(folder) / "capture.toml").is_file()]
    if missing:
        log(f"synthesising {len(missing)} capture(s) of {size}² under {base}")
        base.mkdir(parents=True, exist_ok=True)
        client = batch.connect(batch.LOCAL, workers=2)
        try:
            client.gather(client.map(_synth, [folders[k] for k in missing], [size] * len(missing), missing,
                                     pure=False))
        finally:
            batch.close_client(client)
    return [Path(folder) for folder in folders]


def _warm() -> int:
    import selvedge.capture.material  # noqa: F401
    import selvedge.capture.pipeline  # noqa: F401
    import selvedge.catalogue.ingest  # noqa: F401
    from selvedge.catalogue.batch import pin_threads

    pin_threads()
    return os.getpid()


def _cpu_and_peak() -> tuple[float, int]:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime, usage.ru_maxrss  # ru_maxrss in KiB on Linux


def run_once(workers: int, folders: list[Path], label: str) -> dict:
    from selvedge.catalogue import batch
    from selvedge.catalogue.store import open_catalogue

    root = OUT / f"catalogue-{label}"
    shutil.rmtree(root, ignore_errors=True)
    catalogue = open_catalogue(root)
    started = time.perf_counter()
    client = batch.connect(batch.LOCAL, workers=workers)
    try:
        client.wait_for_workers(workers)
        client.run(_warm)
        startup_s = time.perf_counter() - started
        cpu_before = client.run(_cpu_and_peak)
        load_before = os.getloadavg()
        busy_before = busy_seconds()
        begin = time.perf_counter()
        plan = batch.plan_batch(catalogue, folders)
        outcomes = batch.run_batch(client, plan)
        wall_s = time.perf_counter() - begin
        busy_s = busy_seconds() - busy_before
        load_after = os.getloadavg()
        cpu_after = client.run(_cpu_and_peak)
    finally:
        batch.close_client(client)
        catalogue.close()
    tally = batch.counts(outcomes)
    if tally["added"] != len(folders):
        raise SystemExit(f"{label}: not every capture was added: {tally}; "
                         f"{[o.reason for o in outcomes if o.status == 'failed'][:3]}")
    worker_cpu_s = sum(cpu_after[a][0] - cpu_before[a][0] for a in cpu_after if a in cpu_before)
    peak_mib = max(peak for _, peak in cpu_after.values()) / 1024
    result = {
        "label": label, "workers": workers, "captures": len(folders), "wall_s": wall_s,
        "captures_per_min": len(folders) / wall_s * 60, "startup_s": startup_s,
        "worker_cpu_s": worker_cpu_s,
        # The share of N cores the workers got over the batch (1.0: each worker had a core throughout).
        "cpu_share": worker_cpu_s / (workers * wall_s),
        "machine_busy_cores": busy_s / wall_s, "others_busy_cores": max(0.0, (busy_s - worker_cpu_s) / wall_s),
        "load_before": load_before, "load_after": load_after, "worker_peak_rss_mib": peak_mib,
    }
    log(f"{label}: {workers} worker(s), {len(folders)} captures in {wall_s:.1f} s = "
        f"{result['captures_per_min']:.1f}/min; workers got {result['cpu_share']:.2f} of {workers} core(s), "
        f"others used {result['others_busy_cores']:.2f} core(s); load {load_before[0]:.2f} -> {load_after[0]:.2f}")
    shutil.rmtree(root, ignore_errors=True)
    return result


def markdown(results: dict) -> str:
    runs = results["runs"]
    host = results["host"]
    lines = [
        "# Batch ingest on Dask: throughput with 1 and 2 workers",
        "",
        f"Run {results['date']} on {host.get('cpu')} ({host.get('cores')} cores, "
        f"{host.get('ram_bytes', 0) / 2**30:.1f} GiB), Python {host.get('python')}, "
        f"dask/distributed {results['versions'].get('distributed')}, sources {results['sources']} "
        f"(git {host.get('git')}).",
        "",
        f"{results['captures']} synthetic captures, {results['size']}² 16-bit RGB PNG, 8 lights "
        "(`selvedge.synth`, kinds cycling jersey/rib/plain/twill/satin/basket), into a fresh SQLite catalogue; "
        "`LocalCluster` of N worker processes, one thread each, OpenCV and BLAS pinned to one thread; the clock "
        "covers fingerprinting and the whole batch (cluster start-up and warm-up apart).",
        "",
        "| run | workers | wall (s) | captures/min | cluster start (s) | workers' CPU share | others' cores "
        "| load avg (1 min) before → after | worker peak RSS (MiB) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
    ]
    for run in runs:
        lines.append(
            f"| {run['label']} | {run['workers']} | {run['wall_s']:.1f} | {run['captures_per_min']:.1f} "
            f"| {run['startup_s']:.1f} | {run['cpu_share']:.2f} | {run['others_busy_cores']:.2f} "
            f"| {run['load_before'][0]:.2f} → {run['load_after'][0]:.2f} | {run['worker_peak_rss_mib']:.0f} |")
    lines += [
        "",
        f"**Throughput ratio, 2 workers / 1 (best of each): {results['ratio']:.2f}×** (target ≥ {TARGET}×: "
        f"{'met' if results['ratio'] >= TARGET else 'missed'}).",
        "",
        f"CPU-normalised ratio (captures per worker-CPU-second, 2 workers / 1): {results['cpu_ratio']:.2f} — "
        "below 1 is the cost of two workers sharing the memory bus, caches and the SQLite writer; the wall-clock "
        "ratio is this times the cores the workers actually got.",
        "",
        "\"Workers' CPU share\": the CPU time the workers used over N × the wall time (1.00: each worker had a core "
        "throughout). \"Others' cores\": what every other process on the machine used meanwhile (from /proc/stat). "
        "On a shared machine a low share of the 2-worker run explains a ratio under the target.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--captures", type=int, default=40)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--order", default="1,2", help="worker counts in the order they run, e.g. 1,2,2,1")
    args = parser.parse_args()
    folders = make_captures(args.captures, args.size)
    runs = []
    for k, workers in enumerate(int(v) for v in args.order.split(",")):
        runs.append(run_once(workers, folders, f"run{k + 1}-{workers}w"))
    best = {n: max(r["captures_per_min"] for r in runs if r["workers"] == n) for n in (1, 2)}
    per_cpu = {n: max(r["captures"] / r["worker_cpu_s"] for r in runs if r["workers"] == n) for n in (1, 2)}
    results = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "host": host_info(),
        "versions": package_versions(["dask", "distributed", "numpy", "opencv-python-headless"]),
        "sources": source_hash(), "captures": args.captures, "size": args.size, "runs": runs,
        "ratio": best[2] / best[1], "cpu_ratio": per_cpu[2] / per_cpu[1],
        "median_share": statistics.median(r["cpu_share"] for r in runs),
    }
    write_results(BENCH, markdown(results), results, log=log)
    log(f"ratio {results['ratio']:.2f}x (target {TARGET}x)")
    raise SystemExit(0 if results["ratio"] >= TARGET else 1)


if __name__ == "__main__":
    main()
