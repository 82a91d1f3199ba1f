"""A real ``selvedge ingest`` killed with SIGKILL at every step of its write, and at random moments.

Each case copies a catalogue holding one sample (A), then ingests a capture (B) made of A's
photographs under other lights — so B shares A's photo blobs and places new map blobs — and
kills the process: at a named step through the test-only hook ``SELVEDGE_FAULT``
(:mod:`selvedge.catalogue.faults`), or a random (seeded) delay after its write began.  Reopening
the catalogue must then leave it whole: the database intact, every file of every sample in
place, no blob that no row references, nothing left in ``tmp/``.

Every case runs on each blob store (ids ``[folder]``, ``[s3]``): the catalogue's own ``blobs/``
folder, and a bucket of a real S3 server (versitygw on loopback, :mod:`tests.s3server`), each case
on its own copy of the seeded objects.
"""

from __future__ import annotations

import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from sqlalchemy import select, text

from selvedge.catalogue import faults
from selvedge.catalogue.ingest import ingest_capture
from selvedge.catalogue.models import Sample, SampleFile
from selvedge.synth import synthesize
from tests.s3server import STORES, copy_objects, store_url

SIZE = (64, 64)
SELVEDGE = Path(sys.executable).with_name("selvedge")

#: The steps of an ingest's write, in order; a kill at each must be survived.
INGEST_STEPS = faults.STEPS[: faults.STEPS.index("journal-removing") + 1]
#: From here on the kill lands after the commit: B must be in the catalogue.
FIRST_COMMITTED = INGEST_STEPS.index("committed")
#: Random kills, each with its own seed.
RANDOM_KILLS = 10


@dataclass
class Seeded:
    """A closed catalogue with sample A, and the capture B that shares A's photographs."""

    root: Path
    sample_a: str
    capture_a: Path
    capture_b: Path
    blob_url: str | None = None


#: Each case's catalogue folder → its blob store's URL (None: the folder's own blobs/).
BLOB_URLS: dict[Path, str | None] = {}


def open_case(backend, root: Path):
    return backend.open(root, blob_url=BLOB_URLS.get(root))


def relit_copy(capture: Path, target: Path, *, degrees: float = 7.0) -> Path:
    """The same photographs with every light's tilt turned: a new capture sharing the photo blobs."""
    shutil.copytree(capture, target, ignore=shutil.ignore_patterns("truth"))
    toml = target / "capture.toml"
    toml.write_text(re.sub(r"tilt = ([-\d.]+)", lambda m: f"tilt = {float(m.group(1)) + degrees:.1f}",
                           toml.read_text()))
    return target


def build_seeded(backend, base: Path, blob_url: str | None = None) -> Seeded:
    """Catalogue with sample A; capture B (A's photographs relit)."""
    capture_a = synthesize(base / "capture-a", kind="jersey", size=SIZE, seed=3)
    capture_b = relit_copy(capture_a, base / "capture-b")
    catalogue = backend.open(base / "catalogue", blob_url=blob_url)
    try:
        sample_a = ingest_capture(catalogue, capture_a).sample_id
    finally:
        catalogue.close()
    return Seeded(base / "catalogue", sample_a, capture_a, capture_b, blob_url)


@pytest.fixture(scope="module", params=STORES)
def seeded(request, backend, tmp_path_factory) -> Seeded:
    return build_seeded(backend, tmp_path_factory.mktemp("seeded"), store_url(request, request.param))


def copy_case(backend, seeded: Seeded, target: Path) -> Path:
    """A fresh copy of the seeded catalogue: its folder, its database, and its objects under a prefix of their own."""
    root = backend.copy(seeded.root, target)
    BLOB_URLS[root] = copy_objects(seeded.blob_url, target.parent.name + "-" + target.name)
    return root


@pytest.fixture
def root(backend, seeded, tmp_path) -> Path:
    """A fresh copy of the seeded catalogue for one case."""
    return copy_case(backend, seeded, tmp_path / "catalogue")


def ingest_command(backend, root: Path, *folders: Path) -> list[str]:
    blob_url = BLOB_URLS.get(root)
    return [str(SELVEDGE), "ingest", "--catalogue", str(root), *backend.cli(root),
            *(["--blob-url", blob_url] if blob_url else []), *map(str, folders)]


def fault_env(**variables: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in (faults.FAULT_ENV, faults.PAUSE_ENV)}
    return {**env, **variables}


def wait_for(path: Path, process: subprocess.Popen, limit_s: float = 120.0) -> None:
    """Wait until ``path`` exists (the process paused there); fail if the process ends first."""
    deadline = time.monotonic() + limit_s
    while not path.exists():
        if process.poll() is not None:
            raise AssertionError(f"the process ended ({process.returncode}) before {path.name}")
        if time.monotonic() > deadline:
            process.kill()
            raise AssertionError(f"{path.name} did not appear")
        time.sleep(0.005)


def assert_whole(backend, root: Path) -> dict[str, set[str]]:
    """Reopen the catalogue and check it is whole; returns each sample's file digests."""
    catalogue = open_case(backend, root)
    try:
        with catalogue.session() as session:
            if not backend.postgresql:  # the file survived the kill (a server's data never was in the process)
                assert session.execute(text("PRAGMA integrity_check")).scalar() == "ok"
            files: dict[str, set[str]] = {sample_id: set() for sample_id in session.scalars(select(Sample.id))}
            for sample_id, digest in session.execute(select(SampleFile.sample_id, SampleFile.digest)):
                files[sample_id].add(digest)
        referenced = set().union(*files.values())
        stored = set(catalogue.blobs.digests())
        assert referenced - stored == set(), "a sample lacks a blob"
        assert stored - referenced == set(), "an orphan blob (no row references it)"
        assert list(catalogue.tmp.iterdir()) == [], "something was left in tmp/"
        if BLOB_URLS.get(root):
            assert list((root / "blobs").iterdir()) == [], "a blob of an S3 catalogue went to its folder"
    finally:
        catalogue.close()
    return files


def assert_recovers(backend, root: Path, seeded: Seeded, files: dict[str, set[str]], *, b_committed: bool) -> None:
    """A is intact, B is in exactly when the kill came after its commit, and B can be ingested now."""
    assert seeded.sample_a in files and len(files) == (2 if b_committed else 1)
    catalogue = open_case(backend, root)
    try:
        result = ingest_capture(catalogue, seeded.capture_b)
        assert result.created == (len(files) == 1)
    finally:
        catalogue.close()
    assert len(assert_whole(backend, root)) == 2


@pytest.mark.parametrize("step", INGEST_STEPS)
def test_kill_at_each_step_of_an_ingest(backend, seeded, root, step):
    run = subprocess.run(ingest_command(backend, root, seeded.capture_b), env=fault_env(SELVEDGE_FAULT=step),
                         capture_output=True, text=True)
    assert run.returncode == -signal.SIGKILL, run.stderr  # the step was reached, and the kill landed there
    files = assert_whole(backend, root)
    assert_recovers(backend, root, seeded, files, b_committed=INGEST_STEPS.index(step) >= FIRST_COMMITTED)


DELETE = """
import sys
from pathlib import Path
from selvedge.catalogue.samples import delete_sample
from selvedge.catalogue.store import open_catalogue
delete_sample(open_catalogue(Path(sys.argv[1]), url=sys.argv[3], blob_url=sys.argv[4] or None), sample_id=sys.argv[2])
"""


@pytest.mark.parametrize("step", ["delete-journalled", "delete-committed"])
def test_kill_during_a_delete(backend, seeded, root, step):
    """A delete killed before its commit keeps A whole; after it, the next open collects A's blobs."""
    catalogue = open_case(backend, root)
    try:
        sample_b = ingest_capture(catalogue, seeded.capture_b).sample_id
    finally:
        catalogue.close()
    run = subprocess.run([sys.executable, "-c", DELETE, str(root), seeded.sample_a, backend.url(root),
                          BLOB_URLS[root] or ""],
                         env=fault_env(SELVEDGE_FAULT=step), capture_output=True, text=True)
    assert run.returncode == -signal.SIGKILL, run.stderr
    files = assert_whole(backend, root)
    assert sample_b in files and (seeded.sample_a in files) == (step == "delete-journalled")


@pytest.mark.parametrize("seed", range(RANDOM_KILLS))
def test_kill_at_a_random_moment_of_the_write(backend, seeded, tmp_path, seed):
    """Paused as its write begins, resumed, then killed after a random delay.

    When a delay lets the ingest finish first (a fast machine), the case starts again on a fresh
    copy with half the delay range, so each case ends with a real kill inside the write.
    """
    rng = random.Random(seed)
    limit_s = 0.15
    for attempt in range(6):
        root = copy_case(backend, seeded, tmp_path / f"catalogue-{attempt}")
        returncode = kill_after(backend, root, seeded.capture_b, tmp_path / f"pause-{attempt}", rng.uniform(0.0, limit_s))
        files = assert_whole(backend, root)
        if returncode == -signal.SIGKILL:
            assert seeded.sample_a in files  # B may or may not have been committed
            return
        assert returncode == 0 and len(files) == 2
        limit_s /= 2
    raise AssertionError("no kill landed inside the write")


def kill_after(backend, root: Path, capture: Path, pause: Path, delay_s: float) -> int:
    """Run the ingest paused at the start of its write; resume it, SIGKILL it ``delay_s`` later."""
    pause.mkdir()
    env = fault_env(SELVEDGE_PAUSE=f"store-begin:{pause}")
    process = subprocess.Popen(ingest_command(backend, root, capture), env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    try:
        wait_for(pause / "store-begin.paused", process)
        (pause / "store-begin.resume").touch()
        time.sleep(delay_s)
        process.send_signal(signal.SIGKILL)
    finally:
        process.wait()
    return process.returncode
