"""A real S3 server for the blob tests: versitygw (posix backend) on loopback, one per test process.

``make install`` builds it into ``.tools/bin`` (``go install``, pinned version).  The session fixture
:func:`s3_server` starts it over a temporary folder, waits until it answers and stops it at the end;
:func:`blob_url` parametrises a test over the ``folder`` and ``s3`` stores (a fresh bucket for each
``s3`` case), with the server's endpoint and credentials in the environment the way a user sets them.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import hmac
import os
import shutil
import socket
import subprocess
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

import httpx
import pytest

REPO = Path(__file__).resolve().parents[1]
VERSITYGW = REPO / ".tools" / "bin" / "versitygw"
ACCESS, SECRET, REGION = "selvedge-test", "selvedge-test-secret", "us-east-1"
STORES = ("folder", "s3")


@dataclass
class S3Server:
    """A running versitygw: its endpoint, and the environment that points a client at it."""

    endpoint: str
    root: Path
    process: subprocess.Popen

    @property
    def env(self) -> dict[str, str]:
        return {"AWS_ENDPOINT_URL": self.endpoint, "AWS_ACCESS_KEY_ID": ACCESS, "AWS_SECRET_ACCESS_KEY": SECRET,
                "AWS_REGION": REGION}

    def request(self, method: str, path: str, *, secret: str = SECRET) -> httpx.Response:
        """One signed request (AWS Signature V4, no body): for what obstore has no call for (buckets)."""
        now = dt.datetime.now(dt.timezone.utc)
        stamp, day = now.strftime("%Y%m%dT%H%M%SZ"), now.strftime("%Y%m%d")
        host = self.endpoint.split("://", 1)[1]
        payload = hashlib.sha256(b"").hexdigest()
        headers = {"host": host, "x-amz-content-sha256": payload, "x-amz-date": stamp}
        signed = ";".join(sorted(headers))
        canonical = "\n".join([method, quote(path), "", *(f"{k}:{headers[k]}" for k in sorted(headers)), "",
                               signed, payload])
        scope = f"{day}/{REGION}/s3/aws4_request"
        to_sign = "\n".join(["AWS4-HMAC-SHA256", stamp, scope, hashlib.sha256(canonical.encode()).hexdigest()])
        key = f"AWS4{secret}".encode()
        for part in (day, REGION, "s3", "aws4_request"):
            key = hmac.new(key, part.encode(), hashlib.sha256).digest()
        signature = hmac.new(key, to_sign.encode(), hashlib.sha256).hexdigest()
        headers["Authorization"] = (f"AWS4-HMAC-SHA256 Credential={ACCESS}/{scope}, SignedHeaders={signed}, "
                                    f"Signature={signature}")
        return httpx.request(method, f"{self.endpoint}{path}", headers=headers, timeout=30.0)

    def create_bucket(self, name: str | None = None) -> str:
        name = name or f"b-{uuid.uuid4().hex[:20]}"
        response = self.request("PUT", f"/{name}")
        assert response.status_code == 200, response.text
        return name


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _start(root: Path, log: Path) -> S3Server:
    if not VERSITYGW.is_file():
        raise RuntimeError(f"{VERSITYGW} is missing: `make install` builds it (go install)")
    for _ in range(3):  # a free port can be taken between the probe and the bind
        port = _free_port()
        with open(log, "ab") as handle:
            process = subprocess.Popen(
                [str(VERSITYGW), "--access", ACCESS, "--secret", SECRET, "--region", REGION,
                 "--port", f"127.0.0.1:{port}", "posix", str(root)],
                stdout=handle, stderr=subprocess.STDOUT)
        server = S3Server(f"http://127.0.0.1:{port}", root, process)
        deadline = time.monotonic() + 60.0  # a bound on the wait on a loaded machine, not a speed test
        while time.monotonic() < deadline and process.poll() is None:
            try:
                if server.request("GET", "/").status_code == 200:  # ListBuckets, signed
                    return server
            except httpx.TransportError:
                pass
            time.sleep(0.05)
        process.kill()
        process.wait()
    raise RuntimeError(f"versitygw did not start:\n{log.read_text(errors='replace')}")


@pytest.fixture(scope="session")
def s3_server(tmp_path_factory) -> Iterator[S3Server]:
    """versitygw on a free loopback port over a temporary folder, for this test process."""
    base = tmp_path_factory.mktemp("s3")
    (base / "data").mkdir()
    server = _start(base / "data", base / "versitygw.log")
    # The way a user points the catalogue at it: the usual AWS variables (seen by subprocesses too).
    saved = {name: os.environ.get(name) for name in server.env}
    os.environ.update(server.env)
    try:
        yield server
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
        server.process.terminate()
        try:
            server.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.process.kill()
            server.process.wait()
        shutil.rmtree(base / "data", ignore_errors=True)


def store_url(request, kind: str) -> str | None:
    """None (the default folder) for ``folder``; a fresh bucket's URL for ``s3`` (the server started)."""
    if kind == "folder":
        return None
    server = request.getfixturevalue("s3_server")
    return f"s3://{server.create_bucket()}/blobs"


@pytest.fixture(params=STORES)
def blob_url(request) -> str | None:
    """Each blob store in turn (ids ``[folder]``, ``[s3]``): None, or ``s3://<fresh bucket>/blobs``."""
    return store_url(request, request.param)


def copy_objects(url: str | None, prefix: str) -> str | None:
    """A copy of every object under ``url`` (``s3://bucket/prefix``) under ``prefix`` of the same bucket,
    server-side; returns its URL (None for None: a folder store's blobs are copied with its catalogue)."""
    if url is None:
        return None
    import obstore
    from obstore.store import S3Store

    bucket, _, source = url.removeprefix("s3://").partition("/")
    store = S3Store(bucket, config={"endpoint": os.environ["AWS_ENDPOINT_URL"], "region": REGION},
                    client_options={"allow_http": True})
    for batch in obstore.list(store, source.strip("/") + "/"):
        for meta in batch:
            path = str(meta["path"])
            obstore.copy(store, path, prefix + path[len(source.strip("/")):])
    return f"s3://{bucket}/{prefix}"
