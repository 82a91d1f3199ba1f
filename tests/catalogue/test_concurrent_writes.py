"""Writes that really overlap: two ``selvedge ingest`` processes into one catalogue at once, and ingests while a
two-worker server answers searches.

SQLite serialises writers on its file lock; PostgreSQL lets the two transactions run side by side until the
catalogue's write lock (:func:`selvedge.catalogue.store.lock_writes`, a row lock there) orders their commits.
Either way nothing may be lost or stored twice: every capture is in the catalogue once, with all its files.
"""

from __future__ import annotations

import subprocess
import threading
import time
from pathlib import Path

import httpx
from sqlalchemy import select

from selvedge.catalogue.models import Sample
from selvedge.synth import default_lights, synthesize

from ..server.conftest import start_server, stop_server
from .test_crash_safety import SIZE, assert_whole, fault_env, ingest_command

#: Captures per ingest process; the last one of each is also the other's first (the same capture twice).
PER_PROCESS = 3


def _captures(base: Path, count: int) -> list[Path]:
    return [synthesize(base / f"capture-{k}", kind=("jersey", "twill", "rib", "plain")[k % 4], size=SIZE, seed=10 + k,
                       colours=[("1f2a44", "b3262e", "3d5a40", "d8c08f", "555555", "e8e2d0")[k % 6]],
                       lights=default_lights(6, slant=45.0, tilt_offset=7.0 * k))
            for k in range(count)]


def _ingest(backend, root: Path, folders: list[Path]) -> subprocess.Popen:
    return subprocess.Popen(ingest_command(backend, root, *folders), env=fault_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _finish(process: subprocess.Popen) -> str:
    stdout, stderr = process.communicate(timeout=600)
    assert process.returncode == 0, stderr
    assert "Traceback" not in stderr and "error" not in stderr, stderr
    return stdout


def test_two_ingests_at_once_lose_and_duplicate_nothing(backend, tmp_path):
    captures = _captures(tmp_path, 2 * PER_PROCESS - 1)
    first, second = captures[:PER_PROCESS], captures[PER_PROCESS - 1:][::-1]  # both hold captures[PER_PROCESS - 1]
    root = tmp_path / "catalogue"
    backend.open(root).close()  # created (and migrated) before the two start, as a user's catalogue would be
    processes = [_ingest(backend, root, first), _ingest(backend, root, second)]
    outputs = [_finish(process) for process in processes]
    added = sum(line.startswith("added ") for out in outputs for line in out.splitlines())
    existing = sum(line.startswith("exists ") for out in outputs for line in out.splitlines())
    assert added == len(captures) and existing == 1, outputs  # the shared capture: added by one, found by the other
    files = assert_whole(backend, root)  # every file of every sample in place, no orphan, nothing left in tmp/
    assert len(files) == len(captures)
    catalogue = backend.open(root)
    try:
        with catalogue.session() as session:
            digests = session.scalars(select(Sample.source_digest)).all()
            assert len(digests) == len(set(digests)) == len(captures)
    finally:
        catalogue.close()


def test_searches_answer_throughout_two_ingests(backend, tmp_path):
    """A two-worker server answers every search while two ingest processes write; at the end, both workers see
    every sample."""
    captures = _captures(tmp_path, 4)
    root = tmp_path / "catalogue"
    backend.open(root).close()
    log = tmp_path / "server.log"
    process, url = start_server(root, log, workers=2, database_url=backend.url(root))
    answers: list[tuple[int, int]] = []
    stop = threading.Event()

    def search() -> None:
        # Bounded: at most 2000 requests, and never past the ingests' end.
        with httpx.Client(base_url=url, timeout=30.0) as client:
            for _ in range(2000):
                if stop.is_set():
                    return
                response = client.get("/api/samples", params={"q": "jersey twill rib", "per_page": "5"})
                total = response.json()["meta"]["total"] if response.status_code == 200 else -1
                answers.append((response.status_code, total))
                time.sleep(0.02)

    searcher = threading.Thread(target=search)
    try:
        searcher.start()
        ingests = [_ingest(backend, root, captures[:2]), _ingest(backend, root, captures[2:])]
        for ingest in ingests:
            _finish(ingest)
        stop.set()
        searcher.join(timeout=60)
        assert answers and all(status == 200 for status, _ in answers), answers[-5:]
        assert all(0 <= total <= len(captures) for _, total in answers)
        # Fresh connections, so both workers answer: each sees all four samples.
        for _ in range(8):
            health = httpx.get(f"{url}/api/health", timeout=30.0).json()["data"]
            assert health["samples"] == len(captures)
    finally:
        stop.set()
        searcher.join(timeout=60)
        stop_server(process, log)
    assert len(assert_whole(backend, root)) == len(captures)
