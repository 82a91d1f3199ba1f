"""Signals end `selvedge capture` and `selvedge ingest` cleanly: a real subprocess, signalled mid-run.

Each run must exit 128 + the signal's number (130 SIGINT, 143 SIGTERM, 129
SIGHUP) with exactly one line on stderr naming what was interrupted, and
leave neither an output nor a temporary folder.  A run killed outright
(SIGKILL) cannot clean up: the next capture into the same parent removes
its temporary folder, and never a live process's.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from selvedge.files import _host

SELVEDGE = Path(sys.executable).with_name("selvedge")
STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGHUP: 129}
# The child starts with these signals at their defaults whatever the test runner ignores
# (a command keeps a signal its caller chose to ignore, as under nohup).
RESET = (
    "import os, signal, sys\n"
    "for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP): signal.signal(s, signal.SIG_DFL)\n"
    "os.execv(sys.argv[1], sys.argv[1:])\n"
)


def start(*args) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", RESET, str(SELVEDGE), *map(str, args)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )


def wait_for(pattern: str, where: Path, process: subprocess.Popen, timeout: float = 120.0) -> Path:
    """Poll until a path matching ``pattern`` (recursive glob) exists under ``where``; the run must still be going."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = sorted(where.glob(pattern))
        if found:
            return found[0]
        if process.poll() is not None:
            out, err = process.communicate()
            pytest.fail(f"the run ended (status {process.returncode}) before {pattern} appeared: {err}")
        time.sleep(0.01)
    process.kill()
    pytest.fail(f"{pattern} did not appear under {where}")


def finish(process: subprocess.Popen) -> tuple[int, list[str], str]:
    out, err = process.communicate(timeout=120)
    return process.returncode, err.strip().splitlines(), out


def temporaries(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.name.startswith(".") and ".tmp" in p.name]


@pytest.fixture(scope="module")
def big_capture(tmp_path_factory) -> Path:
    """8 synthetic 1024² images: a capture that takes seconds, long enough to be signalled mid-run."""
    from selvedge.synth import synthesize

    return synthesize(tmp_path_factory.mktemp("big") / "big", size=(1024, 1024), seed=1)


@pytest.fixture(scope="module")
def small_captures(tmp_path_factory) -> list[Path]:
    from selvedge.synth import synthesize

    root = tmp_path_factory.mktemp("small")
    return [synthesize(root / name, kind=kind, size=(64, 64), seed=k) for k, (name, kind) in
            enumerate((("alpha", "jersey"), ("beta", "twill")))]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
def test_signal_mid_capture_exits_with_its_status_and_leaves_nothing(big_capture, tmp_path, signum):
    output = tmp_path / "maps"
    process = start("capture", big_capture, "-o", output)
    wait_for(".maps.*.tmp", tmp_path, process)  # the run is writing: decoding or solving
    process.send_signal(signum)
    status, lines, out_ = finish(process)
    assert status == STATUS[signum], lines
    assert len(lines) == 1, (lines, out_)
    assert lines[0] == f"interrupted ({signum.name}) while capturing {big_capture}; nothing was written"
    assert not output.exists()
    assert temporaries(tmp_path) == []


def test_sigkilled_capture_is_swept_by_the_next_capture(big_capture, small_captures, tmp_path):
    process = start("capture", big_capture, "-o", tmp_path / "maps")
    left = wait_for(".maps.*.tmp", tmp_path, process)
    process.kill()
    process.communicate(timeout=60)
    assert process.returncode == -signal.SIGKILL
    assert left.is_dir()  # nothing can clean up after SIGKILL
    # A live process's temporary (this test's) must survive the sweep.
    live = tmp_path / f".other.{_host()}-{os.getpid()}.abcd1234.tmp"
    live.mkdir()
    result = subprocess.run(
        [str(SELVEDGE), "capture", small_captures[0], "-o", tmp_path / "second"],
        capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert not left.exists()
    assert live.is_dir()
    assert (tmp_path / "second" / "normal.png").is_file()
    assert not (tmp_path / "maps").exists()


def _samples(backend, catalogue: Path) -> list[str]:
    from sqlalchemy import select

    from selvedge.catalogue.models import Sample

    store = backend.open(catalogue, create=False)
    try:
        with store.session() as session:
            return sorted(session.scalars(select(Sample.name)).all())
    finally:
        store.close()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
def test_signal_mid_ingest_reports_what_was_added(backend, big_capture, small_captures, tmp_path, signum):
    catalogue = tmp_path / "catalogue"
    alpha, beta = small_captures
    process = start("ingest", alpha, beta, big_capture, "--catalogue", catalogue, *backend.cli(catalogue))
    printed: list[str] = []
    reader = threading.Thread(target=lambda: printed.extend(process.stdout), daemon=True)
    reader.start()
    deadline = time.monotonic() + 120
    while sum(line.startswith("added ") for line in printed) < 2:  # alpha and beta are in
        assert process.poll() is None and time.monotonic() < deadline, printed
        time.sleep(0.01)
    wait_for("tmp/**/.maps.*.tmp", catalogue, process)  # big is being captured
    process.send_signal(signum)
    process.wait(timeout=120)
    reader.join(timeout=60)
    lines = process.stderr.read().strip().splitlines()
    assert process.returncode == STATUS[signum], lines
    assert len(lines) == 1, lines
    assert lines[0] == (
        f"interrupted ({signum.name}) while ingesting big; added: alpha, beta; big left nothing"
    )
    assert sum(line.startswith("added ") for line in printed) == 2
    # The interrupted ingest left no temporary of its own (before any later command sweeps).
    pid = str(process.pid)
    assert temporaries(catalogue) == []
    assert [p.name for p in (catalogue / "tmp").iterdir() if f"-{pid}-" in p.name] == []
    assert len(_samples(backend, catalogue)) == 2
