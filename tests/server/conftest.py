"""A real server on loopback over a small real catalogue, for tests that speak HTTP to it."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest

from selvedge.catalogue import tokens
from selvedge.catalogue.ingest import ingest_capture
from selvedge.catalogue.store import open_catalogue
from selvedge.synth import default_lights, synthesize

SIZE = (96, 96)

#: (key, kind, colours, metadata) of the catalogue the server starts with.
SAMPLES = (
    ("navy_jersey", "jersey", ["1f2a44"], {
        "name": "Navy jersey", "construction": "knit", "structure": "jersey", "fibre": "cotton 95%, elastane 5%",
        "weight_gsm": 180, "supplier": "Aurora", "tags": "basics,t-shirt", "width_cm": 150}),
    ("red_jersey", "jersey", ["b3262e"], {
        "name": "Red jersey", "construction": "knit", "structure": "jersey", "fibre": "cotton 100%",
        "weight_gsm": 170, "supplier": "Aurora", "tags": "basics"}),
    ("navy_twill", "twill", ["1f2a44", "1f2a44"], {
        "name": "Navy twill", "construction": "woven", "structure": "twill", "fibre": "wool 100%",
        "weight_gsm": 320, "supplier": "Denim Works", "tags": "suiting"}),
    ("forest_rib", "rib", ["3d5a40"], {
        "name": "Forest rib", "construction": "knit", "structure": "rib", "fibre": "wool 70%, polyamide 30%",
        "weight_gsm": 260, "supplier": "Sole", "tags": "knitwear,winter"}),
)

#: Upload limits of the test server, set through its environment.
LIMITS_ENV = {
    "SELVEDGE_MAX_UPLOAD_BYTES": str(4 << 20),
    "SELVEDGE_MAX_UPLOAD_IMAGES": "10",
    "SELVEDGE_MAX_UPLOAD_ENTRIES": "40",
    "SELVEDGE_MAX_UPLOAD_PIXELS": str(4_000_000),
    # A search right after a write waits for the rebuild (the default 0.25 s is short on a loaded test machine).
    "SELVEDGE_INDEX_FRESH_WAIT_S": "5",
}


@dataclass
class Server:
    url: str
    client: httpx.Client
    token: str
    root: Path  # catalogue folder
    captures: dict[str, Path]
    ids: dict[str, str]
    work: Path  # scratch space for the tests
    process: subprocess.Popen = field(repr=False)
    database_url: str = ""  # the catalogue's database (SQLite in root, or a PostgreSQL database)

    def auth(self, token: str | None = None) -> dict[str, str]:
        return {"Authorization": f"Bearer {token or self.token}"}

    def blobs(self) -> set[str]:
        return {p.name for p in (self.root / "blobs").glob("??/*")}

    def staging(self) -> set[str]:
        return {p.name for p in (self.root / "tmp").iterdir()}


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _build_catalogue(base: Path, url: str | None = None) -> tuple[Path, dict[str, Path], dict[str, str], str]:
    root = base / "catalogue"
    catalogue = open_catalogue(root, url=url)
    captures, ids = {}, {}
    try:
        for k, (key, kind, colours, metadata) in enumerate(SAMPLES):
            folder = synthesize(base / "captures" / key, kind=kind, size=SIZE, colours=colours, seed=k,
                                lights=default_lights(8, slant=45.0, tilt_offset=10.0 * k))
            captures[key] = folder
            ids[key] = ingest_capture(catalogue, folder, metadata=metadata).sample_id
        with catalogue.session() as session:
            token = tokens.create_token(session, name="tests")
    finally:
        catalogue.close()
    return root, captures, ids, token


def _command(root: Path, port: int, workers: int = 1, database_url: str | None = None) -> list[str]:
    """``selvedge serve`` as a user runs it (over a database server with ``--database-url``)."""
    executable = Path(sys.executable).with_name("selvedge")
    database = ["--database-url", database_url] if database_url else []
    return [str(executable), "serve", "--catalogue", str(root), *database, "--port", str(port),
            "--workers", str(workers)]


def _start(root: Path, port: int, log: Path, extra_env: dict[str, str] | None = None,
           workers: int = 1, database_url: str | None = None) -> subprocess.Popen:
    # The upload limits come from the environment, the rest from the command line.
    env = {**os.environ, **LIMITS_ENV, **(extra_env or {})}
    with open(log, "wb") as handle:
        return subprocess.Popen(_command(root, port, workers, database_url), env=env, stdout=handle,
                                stderr=subprocess.STDOUT)


def _wait_ready(process: subprocess.Popen, url: str, log: Path, timeout: float = 90.0) -> None:
    # A bound on the wait, not a speed test: a start with two workers, each building its index, on a
    # machine busy with other test workers can take most of a minute.
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"server exited with {process.returncode}:\n{log.read_text(errors='replace')}")
        try:
            if httpx.get(f"{url}/api/health", timeout=1.0).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.05)
    raise RuntimeError(f"server did not answer within {timeout} s:\n{log.read_text(errors='replace')}")


def launch(spawn: Callable[[int], subprocess.Popen], log: Path, *, timeout: float = 90.0) -> tuple[subprocess.Popen, str]:
    """``spawn(port)`` on a free loopback port until one answers /api/health; returns it and its base URL."""
    for attempt in range(3):  # a free port can be taken between the probe and the bind
        port = _free_port()
        process = spawn(port)
        url = f"http://127.0.0.1:{port}"
        try:
            _wait_ready(process, url, log, timeout)
            return process, url
        except RuntimeError:
            process.kill()
            process.wait()
            if attempt == 2:
                raise
    raise AssertionError("unreachable")


def start_server(root: Path, log: Path, extra_env: dict[str, str] | None = None,
                 workers: int = 1, database_url: str | None = None) -> tuple[subprocess.Popen, str]:
    """``selvedge serve`` on a free loopback port, answering; returns it and its base URL."""
    return launch(lambda port: _start(root, port, log, extra_env, workers, database_url), log)


def stop_server(process: subprocess.Popen, log: Path) -> None:
    process.terminate()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    text = log.read_text(errors="replace")
    assert "Traceback" not in text, text  # no request ended in an unexpected error


@pytest.fixture(scope="session")
def server(backend, tmp_path_factory) -> Server:
    base = tmp_path_factory.mktemp("server")
    database_url = backend.url(base / "catalogue")
    root, captures, ids, token = _build_catalogue(base, database_url)
    log = base / "server.log"
    process, url = start_server(root, log, database_url=database_url)
    work = base / "work"
    work.mkdir()
    client = httpx.Client(base_url=url, timeout=30.0)
    try:
        yield Server(url=url, client=client, token=token, root=root, captures=captures, ids=ids, work=work,
                     process=process, database_url=database_url)
    finally:
        client.close()
        stop_server(process, log)


def assert_error(response: httpx.Response, status: int, code: str, *fragments: str) -> dict:
    """The response is the error envelope with this status and code, its message naming ``fragments``."""
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith("application/json")
    body = response.json()
    assert set(body) == {"error"}, body
    error = body["error"]
    assert error["status"] == status and error["code"] == code, error
    assert isinstance(error["message"], str) and error["message"], error
    for fragment in fragments:
        assert fragment.lower() in error["message"].lower(), error["message"]
    return error
