"""Benchmark of the blob stores: the catalogue's folder against an S3 server on loopback (versitygw).

What an object store costs the catalogue, measured in the same run on the same machine:

* 100 blobs of 256 KiB stored (``put_bytes``) and read back (``read_bytes``): MB/s;
* one 64 MiB file stored (``put_file``: a multipart upload on S3) and streamed back (``chunks``): MB/s;
* an ingest of a synthetic 256² capture (8 lights): seconds.

Each figure is the median of three repetitions, each on a fresh catalogue (and bucket); the report gives
S3 against the folder as a ratio.  versitygw (``make install`` builds it into .tools/bin) runs with its
posix backend on the same disk, so the ratio is the protocol's cost (HTTP, signing, the S3 server's own
writes), not a network's.  No target: the figures are for the README's Object storage section.

Results go to stdout, ``bench/blobs/results.md`` and ``bench/blobs/results.json``.

Usage::

    .venv/bin/python bench/blobs/run.py
"""

from __future__ import annotations

import hashlib
import os
import shutil
import statistics
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE.parent))
sys.path.insert(1, str(REPO))

from machine import busy_seconds, host_info, package_versions, write_results  # noqa: E402

from selvedge.catalogue.ingest import ingest_capture  # noqa: E402
from selvedge.catalogue.store import open_catalogue  # noqa: E402
from selvedge.synth import default_lights, synthesize  # noqa: E402
from tests.s3server import _start  # noqa: E402

SMALL, SMALL_COUNT, LARGE = 256 << 10, 100, 64 << 20
REPEATS = 3


def log(message: str) -> None:
    print(message, flush=True)


def _blobs(count: int, size: int, seed: int) -> list[bytes]:
    block = hashlib.sha256(f"seed {seed}".encode()).digest()
    return [(block + k.to_bytes(8, "little")) * (size // 40) for k in range(count)]


def one_run(base: Path, blob_url: str | None, capture: Path, seed: int) -> dict[str, float]:
    catalogue = open_catalogue(base / "catalogue", blob_url=blob_url)
    try:
        blobs = catalogue.blobs
        small = _blobs(SMALL_COUNT, SMALL, seed)
        t0 = time.perf_counter()
        digests = [blobs.put_bytes(data)[0] for data in small]
        t1 = time.perf_counter()
        assert all(blobs.read_bytes(d) == data for d, data in zip(digests, small, strict=True))
        t2 = time.perf_counter()
        large = base / "large.bin"
        large.write_bytes(_blobs(1, LARGE, seed + 1000)[0])
        t3 = time.perf_counter()
        digest, _ = blobs.put_file(large)
        t4 = time.perf_counter()
        hasher = hashlib.sha256()
        for chunk in blobs.chunks(digest):
            hasher.update(chunk)
        t5 = time.perf_counter()
        assert hasher.hexdigest() == digest
        ingest_capture(catalogue, capture)
        t6 = time.perf_counter()
    finally:
        catalogue.close()
    total_small = SMALL_COUNT * len(small[0]) / 1e6
    return {"small_put_MBps": total_small / (t1 - t0), "small_get_MBps": total_small / (t2 - t1),
            "large_put_MBps": large.stat().st_size / 1e6 / (t4 - t3),
            "large_get_MBps": large.stat().st_size / 1e6 / (t5 - t4), "ingest_s": t6 - t5}


def main() -> int:
    work = Path(tempfile.mkdtemp(prefix="selvedge-blobs-bench-"))
    busy_before = busy_seconds()
    started = time.monotonic()
    (work / "s3").mkdir()
    server = _start(work / "s3", work / "versitygw.log")
    os.environ.update(server.env)
    try:
        results: dict[str, list[dict[str, float]]] = {"folder": [], "s3": []}
        for k in range(REPEATS):
            for kind in ("folder", "s3"):
                capture = synthesize(work / f"capture-{kind}-{k}", kind="jersey", size=(256, 256), seed=k,
                                     lights=default_lights(8, slant=45.0))
                url = f"s3://{server.create_bucket()}/blobs" if kind == "s3" else None
                results[kind].append(one_run(work / f"{kind}-{k}", url, capture, seed=k))
                log(f"{kind} run {k + 1}: " + ", ".join(f"{n} {v:.2f}" for n, v in results[kind][-1].items()))
    finally:
        server.process.terminate()
        server.process.wait(timeout=10)
        shutil.rmtree(work, ignore_errors=True)
    medians = {kind: {name: statistics.median(run[name] for run in runs) for name in runs[0]}
               for kind, runs in results.items()}
    wall = time.monotonic() - started
    load = (busy_seconds() - busy_before) / wall / (os.cpu_count() or 1)
    labels = {"small_put_MBps": f"{SMALL_COUNT} x {SMALL >> 10} KiB stored, MB/s",
              "small_get_MBps": f"{SMALL_COUNT} x {SMALL >> 10} KiB read, MB/s",
              "large_put_MBps": f"{LARGE >> 20} MiB file stored, MB/s",
              "large_get_MBps": f"{LARGE >> 20} MiB streamed back, MB/s",
              "ingest_s": "ingest of a 256² capture, s"}
    rows = [f"| {labels[name]} | {medians['folder'][name]:.2f} | {medians['s3'][name]:.2f} | "
            f"{medians['s3'][name] / medians['folder'][name]:.2f} |" for name in labels]
    info = host_info()
    markdown = "\n".join([
        "# Blob stores: folder against S3 (versitygw on loopback)", "",
        f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {info['cpu']}, {info['cores']} cores, git {info.get('git')}; "
        f"machine busy {load:.0%} of its cores during the run (other work included).", "",
        "Medians of three runs, each on a fresh catalogue and bucket.", "",
        "| | folder | s3 | s3 / folder |", "|---|---|---|---|", *rows, ""])
    log(markdown)
    write_results(HERE, markdown, {"host": info, "packages": package_versions(["obstore"]), "runs": results,
                                   "medians": medians, "machine_busy": load}, log=log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
