"""The tests' throw-away PostgreSQL server (tests/pgserver.py) leaves nothing behind and never runs as root."""

from __future__ import annotations

import os
import subprocess
import time

import psycopg
import pytest

from selvedge.files import pid_alive
from tests import pgserver


def _gone(pid: int, limit_s: float = 60.0) -> bool:
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        if not pid_alive(pid):
            return True
        try:  # a zombie of ours is gone for our purpose; the postmaster is not our child, so this is rare
            os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            pass
        time.sleep(0.05)
    return False


@pytest.fixture
def server():
    started = pgserver.PgServer.start()
    try:
        yield started
    finally:
        started.stop()


def test_a_server_answers_as_an_unprivileged_user_and_stop_removes_everything(server):
    postmaster = pgserver._postmaster_pid(server.data)
    assert postmaster is not None and pid_alive(postmaster)
    owner = os.stat(f"/proc/{postmaster}").st_uid
    assert owner != 0 and (os.geteuid() != 0 or owner == server.user.pw_uid)
    with psycopg.connect(host=str(server.folder), port=pgserver.PORT, user=pgserver.SUPERUSER, dbname="postgres") as db:
        assert db.execute("SHOW fsync").fetchone() == ("off",)
        assert db.execute("SHOW listen_addresses").fetchone() == ("",)  # the socket only: no port to collide on
    server.stop()
    assert _gone(postmaster) and not server.folder.exists()
    server.stop()  # again: nothing to do


def test_a_folder_left_by_a_dead_run_is_swept(server):
    postmaster = pgserver._postmaster_pid(server.data)
    dead = subprocess.Popen(["true"])
    dead.wait()
    left = server.folder.with_name(f"{pgserver._PREFIX}{dead.pid}-left")  # as if that run had been killed
    server.folder.rename(left)
    server.folder = left
    pgserver.sweep_stale(left.parent)
    assert _gone(postmaster) and not left.exists()
