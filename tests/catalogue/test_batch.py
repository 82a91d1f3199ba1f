"""Batch ingest on a real Dask ``LocalCluster`` (worker processes): failures, reruns, a worker killed mid-write.

One cluster of two single-threaded worker processes serves the module (it starts in seconds); the
captures are small (48², 5 lights) so the tasks are quick.  No timing is asserted.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from sqlalchemy import func, select

from selvedge.catalogue import batch, faults
from selvedge.catalogue.models import Sample, SampleFile
from selvedge.catalogue.store import open_catalogue
from selvedge.synth import synthesize

SELVEDGE = Path(sys.executable).with_name("selvedge")
SIZE = (48, 48)
LIGHTS = 5


@pytest.fixture(scope="module")
def client(s3_server):
    # Started after the S3 server, so the workers inherit its AWS_* variables, as a user's would.
    client = batch.connect(batch.LOCAL, workers=2)
    try:
        yield client
    finally:
        batch.close_client(client)


@pytest.fixture(scope="module")
def captures(tmp_path_factory) -> dict[str, Path]:
    """Four good captures (different seeds), one with a bad capture.toml, one with an unreadable photograph."""
    base = tmp_path_factory.mktemp("captures")
    good = {f"good{k}": synthesize(base / f"good{k}", kind="jersey", size=SIZE, lights=LIGHTS, seed=k)
            for k in range(4)}
    bad_toml = Path(shutil.copytree(good["good0"], base / "bad-toml"))
    (bad_toml / "capture.toml").write_text("version = 1\n[[image]\nfile = ")
    bad_image = Path(shutil.copytree(good["good1"], base / "bad-image"))
    first = sorted(bad_image.glob("*.png"))[0]
    first.write_bytes(first.read_bytes()[:200])  # truncated: a header, no pixels
    return {**good, "bad-toml": bad_toml, "bad-image": bad_image}


def outcomes_by_name(outcomes: list[batch.CaptureOutcome]) -> dict[str, batch.CaptureOutcome]:
    return {Path(outcome.folder).name: outcome for outcome in outcomes}


def assert_whole(root: Path, digests: set[str], *, blob_url: str | None = None) -> None:
    """Reopened (and so swept): one sample per capture, no orphan blob, no journal or temporary left."""
    catalogue = open_catalogue(root, blob_url=blob_url)
    try:
        with catalogue.session() as session:
            rows = session.execute(select(Sample.source_digest, func.count()).group_by(Sample.source_digest)).all()
            referenced = set(session.scalars(select(SampleFile.digest)))
        assert {digest: count for digest, count in rows} == dict.fromkeys(digests, 1)
        stored = set(catalogue.blobs.digests())
        assert referenced - stored == set(), "a sample lacks a blob"
        assert stored - referenced == set(), "an orphan blob (no row references it)"
        assert list(catalogue.tmp.iterdir()) == [], "a journal or temporary was left in tmp/"
        assert catalogue.collect_garbage() == 0  # the sweep on open left nothing for a full scan
    finally:
        catalogue.close()


def test_a_failed_capture_does_not_stop_the_batch_and_a_rerun_finds_everything(client, captures, tmp_path):
    root = tmp_path / "catalogue"
    twin = Path(shutil.copytree(captures["good2"], tmp_path / "twin"))  # the same content as good2
    folders = [*captures.values(), twin]
    catalogue = open_catalogue(root)
    try:
        plan = batch.plan_batch(catalogue, folders)
        # The bad capture.toml is found while fingerprinting; the truncated image only by the capture.
        assert len(plan.tasks) == 5 and [Path(o.folder).name for o in plan.decided] == ["bad-toml"]
        seen: list[batch.CaptureOutcome] = []
        outcomes = outcomes_by_name(batch.run_batch(client, plan, on_outcome=seen.append))
        assert len(seen) == len(folders) == len(outcomes)
        good = [name for name in captures if name.startswith("good")]
        assert all(outcomes[name].status == "added" for name in good), outcomes
        assert outcomes["twin"].status == "exists" and outcomes["twin"].sample_id == outcomes["good2"].sample_id
        assert outcomes["bad-toml"].status == "failed" and "TOML" in outcomes["bad-toml"].reason
        failed = outcomes["bad-image"]
        assert failed.status == "failed" and failed.worker is not None  # it ran, and failed on a worker
        assert sorted(captures["bad-image"].glob("*.png"))[0].name in failed.reason, failed.reason
        assert batch.counts(list(outcomes.values())) == {"added": 4, "exists": 1, "failed": 2}
        digests = {batch.fingerprint(captures[name]) for name in good}

        # A rerun plans no task for what is in, and reports it as already there.
        again = batch.plan_batch(catalogue, folders)
        assert [Path(task.folder).name for task in again.tasks] == ["bad-image"]
        rerun = outcomes_by_name(batch.run_batch(client, again))
        assert {name: rerun[name].status for name in good} == dict.fromkeys(good, "exists")
        assert {name: rerun[name].sample_id for name in good} == {name: outcomes[name].sample_id for name in good}
        assert rerun["bad-image"].status == "failed"

        # A task for a capture that is in already (another client's plan was older) finds it on the worker.
        late = batch.CaptureTask(str(captures["good0"].resolve()), batch.fingerprint(captures["good0"]),
                                 str(root.resolve()), catalogue.url)
        found = client.submit(batch.ingest_task, late, pure=False).result()
        assert found.status == "exists" and found.sample_id == outcomes["good0"].sample_id
    finally:
        catalogue.close()
    assert_whole(root, digests)


def test_workers_write_the_blobs_to_the_object_store(client, captures, s3_server, tmp_path):
    root = tmp_path / "catalogue"
    blob_url = f"s3://{s3_server.create_bucket()}/blobs"
    good = [captures["good0"], captures["good3"]]
    catalogue = open_catalogue(root, blob_url=blob_url)
    try:
        plan = batch.plan_batch(catalogue, good, blob_url=blob_url)
        assert {task.blob_url for task in plan.tasks} == {blob_url}
        outcomes = batch.run_batch(client, plan)
        assert [o.status for o in outcomes] == ["added", "added"], outcomes
        assert catalogue.blobs.kind == "s3" and len(list(catalogue.blobs.digests())) > 0
    finally:
        catalogue.close()
    in_folder = [path for path in (root / "blobs").rglob("*") if path.is_file()]
    assert in_folder == [], "a blob went to the catalogue folder, not the bucket"
    assert_whole(root, {batch.fingerprint(folder) for folder in good}, blob_url=blob_url)


def _wait_for(path: Path, running, limit_s: float = 240.0) -> None:
    deadline = time.monotonic() + limit_s
    while not path.exists():
        if running.done():
            raise AssertionError(f"the batch ended before {path.name}: {running.result()}")
        if time.monotonic() > deadline:
            raise AssertionError(f"{path.name} did not appear")
        time.sleep(0.02)


def test_a_worker_killed_mid_write_leaves_every_capture_ingested_once(client, captures, tmp_path):
    """kill -9 of the worker process while its ingest has placed its blobs but not committed its rows."""
    root = tmp_path / "catalogue"
    good = {name: folder for name, folder in captures.items() if name.startswith("good")}
    pause = tmp_path / "pause"
    pause.mkdir()
    pids = client.run(os.getpid)  # each worker process's id, by its address
    victim = sorted(pids)[0]
    pid = pids[victim]
    # Only the victim pauses (its restarted process will not): at its first write, blobs placed, rows not.
    client.run(lambda: os.environ.__setitem__(faults.PAUSE_ENV, f"blobs-placed:{pause}"), workers=[victim])
    catalogue = open_catalogue(root)
    try:
        plan = batch.plan_batch(catalogue, good.values())
        with ThreadPoolExecutor(1) as pool:
            running = pool.submit(batch.run_batch, client, plan)
            _wait_for(pause / "blobs-placed.paused", running)
            half_written = list((root / "tmp").glob(f"journal-{pid}-*"))
            assert half_written and any((root / "blobs").rglob("*")), "the kill must land inside a write"
            with catalogue.session() as session:
                committed_before = session.scalar(select(func.count()).select_from(Sample))
            os.kill(pid, signal.SIGKILL)
            outcomes = outcomes_by_name(running.result(timeout=600))
    finally:
        catalogue.close()
    assert {name: outcomes[name].status for name in good} == dict.fromkeys(good, "added"), outcomes
    assert all(outcome.worker and not outcome.worker.endswith(f":{pid}") for outcome in outcomes.values())
    assert committed_before < len(good)
    assert_whole(root, {batch.fingerprint(folder) for folder in good.values()})


def run(*args, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([str(SELVEDGE), *map(str, args)], capture_output=True, text=True, timeout=600,
                          env={**os.environ, **(env or {})})


def test_the_cli_runs_a_batch_on_the_cluster_from_the_environment(client, captures, tmp_path):
    """``DASK_SCHEDULER_ADDRESS`` (a tcp:// scheduler, its workers on this host: no warning); the summary."""
    folders = [captures["good0"], captures["good3"], captures["bad-toml"]]
    env = {batch.SCHEDULER_ENV: client.scheduler.address}
    result = run("ingest", *folders, "--catalogue", tmp_path / "catalogue", env=env)
    assert result.returncode == 0, result.stderr
    assert "warning" not in result.stderr, result.stderr
    assert "2 added, 0 already in" in result.stdout and "1 failed" in result.stdout, result.stdout
    assert "bad-toml" in result.stdout and "not valid TOML" in result.stdout
    again = run("ingest", *folders, "--catalogue", tmp_path / "catalogue", env=env)
    assert again.returncode == 0 and "0 added, 2 already in" in again.stdout, again.stdout + again.stderr


def test_the_cli_exit_status_when_every_capture_fails_and_for_usage_errors(captures, tmp_path):
    catalogue = tmp_path / "catalogue"
    # Every folder fails while planning: no cluster is started, the summary says why, exit status 1.
    result = run("ingest", captures["bad-toml"], tmp_path / "missing", "--catalogue", catalogue,
                 "--scheduler", "local")
    assert result.returncode == 1, result.stderr
    assert "0 added, 0 already in" in result.stdout and "2 failed" in result.stdout
    assert "missing" in result.stdout and "Traceback" not in result.stderr
    for args, fragment in [(("--workers", "2"), "--scheduler local"),
                           (("--scheduler", "tcp://127.0.0.1:9", "--workers", "2"), "local cluster"),
                           (("--scheduler", "local", "--workers", "0"), "out of range"),
                           (("--scheduler", "local", "--memory-limit", "lots"), "not a size")]:
        usage = run("ingest", captures["good0"], "--catalogue", catalogue, *args)
        assert usage.returncode == 2, usage.stderr
        lines = usage.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], usage.stderr


def test_hosts_and_file_systems_that_remote_workers_cannot_reach(tmp_path):
    assert batch._is_this_host("127.0.0.1") and batch._is_this_host("::1")
    assert not batch._is_this_host("192.0.2.7")  # TEST-NET-1: never this machine
    assert not batch.on_network_filesystem(tmp_path)
