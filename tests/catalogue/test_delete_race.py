"""Writes that race: a delete against an ingest sharing its blobs, and one capture ingested twice at once.

The ingest is a real ``selvedge ingest`` held at a named step of its write through the test-only
hook ``SELVEDGE_PAUSE`` (:mod:`selvedge.catalogue.faults`), so each race is run at exactly the
moment that used to lose: never left to timing.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import httpx
import pytest
from sqlalchemy import select

from selvedge.catalogue import tokens
from selvedge.catalogue.models import SampleFile
from selvedge.catalogue.samples import delete_sample, get_sample
from selvedge.synth import synthesize

from ..server.conftest import start_server, stop_server
from .test_crash_safety import SIZE, Seeded, assert_whole, build_seeded, fault_env, ingest_command, wait_for


@pytest.fixture
def seeded(backend, tmp_path) -> Seeded:
    return build_seeded(backend, tmp_path)


def start_paused(backend, root: Path, step: str, pause: Path, *folders: Path) -> subprocess.Popen:
    """``selvedge ingest`` of ``folders``, held the first time it reaches ``step``."""
    pause.mkdir(exist_ok=True)
    process = subprocess.Popen(ingest_command(backend, root, *folders), env=fault_env(SELVEDGE_PAUSE=f"{step}:{pause}"),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(pause / f"{step}.paused", process)
    return process


def resume(process: subprocess.Popen, step: str, pause: Path) -> tuple[str, str]:
    """Let the held ingest go on; its output once it succeeded."""
    (pause / f"{step}.resume").touch()
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    assert "error" not in stderr, stderr
    return stdout, stderr


def added_ids(stdout: str, word: str = "added") -> list[str]:
    return [line.split()[1] for line in stdout.splitlines() if line.startswith(f"{word} ")]


def files_of(backend, root: Path, sample_id: str) -> list[SampleFile]:
    catalogue = backend.open(root)
    try:
        with catalogue.session() as session:
            sample = get_sample(session, sample_id=sample_id)
            assert sample is not None
            return list(sample.files)
    finally:
        catalogue.close()


def test_delete_while_an_ingest_shares_its_blobs(backend, seeded, tmp_path):
    """A is deleted (through the server) while B, sharing A's photographs, waits before its commit.

    B holds the shared blobs through its journal; once B is committed, every file of B answers
    200, and A's own blobs are gone.
    """
    catalogue = backend.open(seeded.root)
    try:
        with catalogue.session() as session:
            token = tokens.create_token(session, name="race")
            a_digests = set(session.scalars(select(SampleFile.digest)))
    finally:
        catalogue.close()
    server, url = start_server(seeded.root, tmp_path / "server.log", database_url=backend.url(seeded.root))
    try:
        ingest = start_paused(backend, seeded.root, "blob-shared", tmp_path / "pause", seeded.capture_b)
        with httpx.Client(base_url=url, timeout=30.0) as client:
            deleted = client.delete(f"/api/samples/{seeded.sample_a}", headers={"Authorization": f"Bearer {token}"})
            assert deleted.status_code == 204, deleted.text
            stdout, _ = resume(ingest, "blob-shared", tmp_path / "pause")
            [sample_b] = added_ids(stdout)
            files = client.get(f"/api/samples/{sample_b}").json()["data"]["files"]
            b_digests = {item.digest for item in files_of(backend, seeded.root, sample_b)}
            assert a_digests & b_digests, "B shares blobs with A"
            for role, item in files.items():
                assert client.get(item["url"]).status_code == 200, role
    finally:
        stop_server(server, tmp_path / "server.log")
    assert set(assert_whole(backend, seeded.root)) == {sample_b}  # A's own blobs were collected, B's all stayed


def test_a_blob_removed_before_the_commit_is_put_back(backend, seeded, tmp_path):
    """Blobs that vanish after B placed them (A deleted, then a collection that missed B's intents)
    are put back by B's commit, which checks its blobs under the write lock."""
    pause = tmp_path / "pause"
    ingest = start_paused(backend, seeded.root, "blobs-placed", pause, seeded.capture_b)
    catalogue = backend.open(seeded.root)
    try:
        assert delete_sample(catalogue, sample_id=seeded.sample_a)
        intended = set().union(*(journal.digests for journal in catalogue.journals()))
        assert intended and all(catalogue.blobs.exists(d) for d in intended)  # B's journal kept them
        for digest in intended:
            catalogue.blobs.remove(digest)
    finally:
        catalogue.close()
    stdout, _ = resume(ingest, "blobs-placed", pause)
    [sample_b] = added_ids(stdout)
    assert set(assert_whole(backend, seeded.root)) == {sample_b}


def test_same_capture_ingested_twice_at_once(backend, seeded, tmp_path):
    """Two ingests of one capture, both past the check for it: one adds it, the other finds it.

    The first is held with its blobs placed while the second runs to the end; resumed, it meets the
    unique source digest at its commit, reports "exists" and goes on to the next folder.
    """
    other = synthesize(tmp_path / "other", kind="twill", size=SIZE, seed=5)
    pause = tmp_path / "pause"
    first = start_paused(backend, seeded.root, "blobs-placed", pause, seeded.capture_b, other)
    second = subprocess.run(ingest_command(backend, seeded.root, seeded.capture_b), env=fault_env(), capture_output=True,
                            text=True, timeout=120)
    assert second.returncode == 0 and "error" not in second.stderr, second.stderr
    [winner] = added_ids(second.stdout)
    stdout, _ = resume(first, "blobs-placed", pause)
    assert added_ids(stdout, "exists") == [winner]
    [other_id] = added_ids(stdout)
    assert "1 added, 1 already in" in stdout
    assert set(assert_whole(backend, seeded.root)) == {seeded.sample_a, winner, other_id}
