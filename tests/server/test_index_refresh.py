"""The search index is rebuilt off the event loop: searches keep answering from the previous index meanwhile.

Over real HTTP: a write becomes searchable without any error in between; a rebuild held open (the test
gate of :mod:`selvedge.catalogue.index`) does not hold up searches, which answer from the previous
index and say so (the generation header); two writes in quick succession both end up searchable.
In-process: one rebuild at a time, a write during a rebuild gets a rebuild of its own, a failed
rebuild keeps the old index.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
import uuid
from dataclasses import dataclass

import httpx
import pytest

from selvedge.catalogue.index import TEST_GATE_ENV
from selvedge.server import deps
from selvedge.server.deps import INDEX_GENERATION_HEADER, IndexRefresher

from .conftest import start_server, stop_server

#: Bounded waits of the polls (never asserted on: a slow machine only makes a poll loop longer).
POLL_S = 120.0  # a bound on the wait, not a speed test


def search(client: httpx.Client, **params) -> tuple[list[str], int]:
    """(names found, index generation answered from); any error fails the test."""
    response = client.get("/api/samples", params={"facets": "false", "per_page": 100, **params})
    assert response.status_code == 200, response.text
    return [item["name"] for item in response.json()["data"]], int(response.headers[INDEX_GENERATION_HEADER])


def poll(client: httpx.Client, until, **params) -> tuple[list[str], int]:
    """Search until ``until(names)`` holds (every answer in between a success)."""
    deadline = time.monotonic() + POLL_S
    while True:
        names, generation = search(client, **params)
        if until(names):
            return names, generation
        assert time.monotonic() < deadline, f"still {names} after {POLL_S} s"
        time.sleep(0.02)


def rename(client: httpx.Client, server, sample_id: str, name: str) -> None:
    response = client.patch(f"/api/samples/{sample_id}", json={"name": name}, headers=server.auth())
    assert response.status_code == 200, response.text
    assert response.json()["data"]["name"] == name  # a write's own answer is current


def test_a_write_becomes_searchable_without_errors(server):
    sample_id = server.ids["red_jersey"]
    _, before = search(server.client, q="jersey")
    rename(server.client, server, sample_id, "Scarlet jersey")
    try:
        names, after = poll(server.client, lambda names: names == ["Scarlet jersey"], q="scarlet")
        assert after > before
        names, _ = poll(server.client, lambda names: "Red jersey" not in names, q="jersey")
        assert sorted(names) == ["Navy jersey", "Scarlet jersey"]
    finally:
        rename(server.client, server, sample_id, "Red jersey")
        poll(server.client, lambda names: names == ["Red jersey"], q="red")


def test_searches_answer_from_the_previous_index_while_a_rebuild_runs(server):
    gate = server.work / f"gate-{uuid.uuid4().hex}"
    log = server.work / "gated.log"
    process, url = start_server(server.root, log, extra_env={TEST_GATE_ENV: str(gate)},
                                database_url=server.database_url)
    client = httpx.Client(base_url=url, timeout=30.0)
    rib, twill = server.ids["forest_rib"], server.ids["navy_twill"]
    try:
        names, start = search(client, q="rib")
        assert names == ["Forest rib"]

        # A write; the next search starts a rebuild, which cannot finish before the gate opens…
        rename(client, server, rib, "Moss rib")
        # …yet that search answers, from the previous index, as do the ones after it.
        assert search(client, q="rib") == (["Forest rib"], start)
        assert client.get("/api/health").status_code == 200
        assert client.get(f"/api/samples/{rib}").json()["data"]["name"] == "Moss rib"  # read from the database
        similar = client.get(f"/api/samples/{rib}/similar")
        assert similar.status_code == 200 and int(similar.headers[INDEX_GENERATION_HEADER]) == start

        # A second write while the rebuild is held: it must not be lost.
        rename(client, server, twill, "Slate twill")
        assert search(client, q="twill") == (["Navy twill"], start)

        gate.touch()
        names, end = poll(client, lambda names: {"Moss rib", "Slate twill"} <= set(names))
        assert end >= start + 2 and "Forest rib" not in names and "Navy twill" not in names
        assert search(client, q="moss")[0] == ["Moss rib"] and search(client, q="slate")[0] == ["Slate twill"]
    finally:
        gate.touch()
        rename(client, server, rib, "Forest rib")
        rename(client, server, twill, "Navy twill")
        for each in (client, server.client):  # this server, and the suite's (same catalogue)
            poll(each, lambda names: "Forest rib" in names and "Navy twill" in names)
        client.close()
        stop_server(process, log)
        gate.unlink(missing_ok=True)


def test_two_quick_writes_both_become_searchable(server):
    rib, twill = server.ids["forest_rib"], server.ids["navy_twill"]
    rename(server.client, server, rib, "Heather rib")
    rename(server.client, server, twill, "Charcoal twill")
    try:
        poll(server.client, lambda names: {"Heather rib", "Charcoal twill"} <= set(names))
    finally:
        rename(server.client, server, rib, "Forest rib")
        rename(server.client, server, twill, "Navy twill")
        poll(server.client, lambda names: "Forest rib" in names and "Navy twill" in names)


# In-process: the refresher's bookkeeping, over a stand-in for the index cache.


@dataclass
class FakeIndex:
    generation: int


class FakeCache:
    """Rebuilds that block until released, each to the generation the database is at when it starts."""

    def __init__(self, generation: int) -> None:
        self.index: FakeIndex | None = FakeIndex(generation)
        self.database = generation
        self.release = threading.Semaphore(0)
        self.started: list[int] = []
        self.running = 0
        self.overlapped = False
        self.fail = False

    def rebuild(self, open_session) -> FakeIndex:
        self.running += 1
        self.overlapped |= self.running > 1
        try:
            snapshot = self.database
            self.started.append(snapshot)
            self.release.acquire()
            if self.fail:
                raise RuntimeError("disk on fire")
            self.index = FakeIndex(snapshot)
            return self.index
        finally:
            self.running -= 1


class FakeCatalogue:
    def session(self):
        raise AssertionError("the fake cache opens no session")


def _run(coroutine) -> None:
    """``asyncio.run`` in a thread of its own: a browser test earlier in this worker (Playwright's sync API)
    may have left this thread's event loop marked as running."""
    failure: list[BaseException] = []

    def target() -> None:
        try:
            asyncio.run(coroutine)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the test's thread
            failure.append(exc)

    thread = threading.Thread(target=target)
    thread.start()
    thread.join()
    if failure:
        raise failure[0]


async def _until(condition) -> None:
    deadline = time.monotonic() + POLL_S
    while not condition():
        assert time.monotonic() < deadline
        await asyncio.sleep(0.005)


def test_a_write_during_a_rebuild_gets_a_rebuild_after_it(monkeypatch):
    monkeypatch.setattr(deps, "FRESH_WAIT_S", 0.0)  # answer at once from what there is

    async def scenario() -> None:
        cache = FakeCache(1)
        refresher = IndexRefresher(FakeCatalogue(), cache)  # type: ignore[arg-type]
        cache.database = 2
        assert (await refresher.index(2)).generation == 1  # the previous index, a rebuild started
        await _until(lambda: cache.started == [2])
        cache.database = 3  # a write after the rebuild's snapshot
        assert (await refresher.index(3)).generation == 1  # joins: no second rebuild alongside
        assert cache.started == [2]
        cache.release.release()
        await _until(lambda: cache.started == [2, 3])  # the queued one, after the first ended
        assert (await refresher.index(3)).generation == 2
        cache.release.release()
        await _until(lambda: cache.index is not None and cache.index.generation == 3)
        await _until(lambda: refresher._task is None)
        assert (await refresher.index(3)).generation == 3 and cache.started == [2, 3] and not cache.overlapped

    _run(scenario())


def test_a_failed_rebuild_keeps_the_previous_index(monkeypatch, caplog):
    monkeypatch.setattr(deps, "FRESH_WAIT_S", 0.0)

    async def scenario() -> None:
        cache = FakeCache(1)
        cache.fail = True
        refresher = IndexRefresher(FakeCatalogue(), cache)  # type: ignore[arg-type]
        cache.database = 2
        assert (await refresher.index(2)).generation == 1
        cache.release.release()
        await _until(lambda: refresher._task is None)
        assert (await refresher.index(2)).generation == 1  # still answering; no retry straight away
        assert cache.started == [2]

    with caplog.at_level(logging.ERROR, logger="selvedge.server"):
        _run(scenario())
    assert "Rebuilding the search index failed" in caplog.text and "disk on fire" in caplog.text


@pytest.mark.parametrize("params, sort", [
    ({}, "-created"),
    ({"q": "jersey"}, "relevance"),
    ({"color": "1f2a44"}, "colour"),
    ({"q": "jersey", "color": "1f2a44"}, "colour"),
    ({"sort": "relevance"}, "-created"),
    ({"sort": "relevance", "color": "1f2a44"}, "colour"),
    ({"sort": "relevance", "q": "navy"}, "relevance"),
    ({"sort": "name", "q": "navy"}, "name"),
])
def test_meta_sort_is_the_order_applied(server, params, sort):
    response = server.client.get("/api/samples", params={"facets": "false", **params})
    assert response.status_code == 200, response.text
    assert response.json()["meta"]["sort"] == sort
