"""Files served over real HTTP from each blob store: the catalogue's folder, and a bucket of a real S3 server
(versitygw on loopback) — streamed through the server, or redirected to a presigned URL of the object.

Each case has its own server over a one-sample catalogue whose blobs are in that store.
"""

from __future__ import annotations

import hashlib
import zipfile
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

import httpx
import pytest

from selvedge.catalogue import tokens
from selvedge.catalogue.ingest import ingest_capture
from selvedge.catalogue.store import open_catalogue
from selvedge.synth import default_lights, synthesize
from tests.s3server import store_url

from .conftest import SAMPLES, assert_error, start_server, stop_server
from .zips import zip_capture

CACHE_CONTROL = "public, max-age=31536000, immutable"


@dataclass
class StoreServer:
    client: httpx.Client
    blob_url: str | None
    sample_id: str
    token: str
    work: Path

    def files(self) -> dict:
        return self.client.get(f"/api/samples/{self.sample_id}").json()["data"]["files"]


def _serve(request, tmp_path_factory, kind: str, redirect: bool):
    base = tmp_path_factory.mktemp(f"files-{kind}")
    blob_url = store_url(request, kind)
    key, structure, colours, metadata = SAMPLES[0]
    capture = synthesize(base / "capture", kind=structure, size=(96, 96), colours=colours, seed=0,
                         lights=default_lights(8, slant=45.0))
    catalogue = open_catalogue(base / "catalogue", blob_url=blob_url)
    try:
        sample_id = ingest_capture(catalogue, capture, metadata=metadata).sample_id
        with catalogue.session() as session:
            token = tokens.create_token(session, name="tests")
    finally:
        catalogue.close()
    env = {"SELVEDGE_BLOB_URL": blob_url or "", "SELVEDGE_BLOB_REDIRECT": "1" if redirect else "0"}
    log = base / "server.log"
    process, url = start_server(base / "catalogue", log, extra_env=env)
    client = httpx.Client(base_url=url, timeout=60.0)
    (base / "work").mkdir()
    try:
        yield StoreServer(client, blob_url, sample_id, token, base / "work")
    finally:
        client.close()
        stop_server(process, log)


@pytest.fixture(scope="module", params=["folder", "s3"])
def served(request, tmp_path_factory):
    """A server streaming from each store (ids ``[folder]``, ``[s3]``)."""
    yield from _serve(request, tmp_path_factory, request.param, redirect=False)


@pytest.fixture(scope="module")
def redirecting(request, tmp_path_factory):
    """A server over an S3 store that redirects /files to presigned URLs."""
    yield from _serve(request, tmp_path_factory, "s3", redirect=True)


def digest_of(url: str) -> str:
    return url.rsplit("/", 1)[1].split(".")[0]


def test_every_file_is_served_whole_with_its_headers(served):
    for role, item in served.files().items():
        response = served.client.get(item["url"])
        assert response.status_code == 200, (role, response.text)
        assert hashlib.sha256(response.content).hexdigest() == digest_of(item["url"])
        assert len(response.content) == item["bytes"] == int(response.headers["content-length"])
        assert response.headers["content-type"].split(";")[0] == item["media_type"]
        assert response.headers["etag"] == f'"{digest_of(item["url"])}"'
        assert response.headers["cache-control"] == CACHE_CONTROL
        assert response.headers["x-content-type-options"] == "nosniff"


def test_not_modified_head_and_ranges(served):
    item = served.files()["map/normal"]
    url, size = item["url"], item["bytes"]
    whole = served.client.get(url).content
    etag = f'"{digest_of(url)}"'
    again = served.client.get(url, headers={"If-None-Match": etag})
    assert again.status_code == 304 and again.content == b"" and again.headers["etag"] == etag
    head = served.client.head(url)
    assert head.status_code == 200 and head.content == b"" and int(head.headers["content-length"]) == size
    assert head.headers["etag"] == etag
    for header, start, end in (("bytes=0-9", 0, 10), ("bytes=100-", 100, size), ("bytes=-25", size - 25, size),
                               (f"bytes=10-{size + 100}", 10, size)):
        partial = served.client.get(url, headers={"Range": header})
        assert partial.status_code == 206 and partial.content == whole[start:end], header
        assert partial.headers["content-range"] == f"bytes {start}-{end - 1}/{size}", header
    beyond = served.client.get(url, headers={"Range": f"bytes={size}-"})
    assert beyond.status_code == 416 and beyond.headers["content-range"] == f"bytes */{size}"


def test_an_export_is_made_from_the_store(served):
    response = served.client.get(f"/api/samples/{served.sample_id}/export/u3m")
    assert response.status_code == 200, response.text
    with zipfile.ZipFile(BytesIO(response.content)) as archive:
        assert any(name.endswith(".u3m") for name in archive.namelist())
        assert archive.testzip() is None


def test_an_upload_goes_to_the_store_and_is_served(served):
    capture = synthesize(served.work / "plain", kind="plain", size=(96, 96), colours=["c8a03c", "c8a03c"],
                         seed=7, lights=default_lights(6, slant=40.0), overwrite=True)
    archive = zip_capture(capture, served.work / "plain.zip")
    with open(archive, "rb") as handle:
        created = served.client.post("/api/samples", headers={"Authorization": f"Bearer {served.token}"},
                                     files={"file": ("plain.zip", handle, "application/zip")})
    assert created.status_code == 201, created.text
    sample = created.json()["data"]
    try:
        for item in sample["files"].values():
            assert hashlib.sha256(served.client.get(item["url"]).content).hexdigest() == digest_of(item["url"])
    finally:
        deleted = served.client.delete(f"/api/samples/{sample['id']}",
                                       headers={"Authorization": f"Bearer {served.token}"})
        assert deleted.status_code == 204
    thumbnail = sample["files"]["thumbnail"]["url"]
    assert_error(served.client.get(thumbnail), 404, "not_found")  # the delete took its files


def test_files_redirect_to_presigned_urls_of_the_objects(redirecting):
    for role, item in redirecting.files().items():
        response = redirecting.client.get(item["url"])
        assert response.status_code == 307, (role, response.text)
        location = response.headers["location"]
        assert "X-Amz-Signature" in location and "private" in response.headers["cache-control"]
        fetched = httpx.get(location)  # straight from versitygw, no credentials but the signature
        assert fetched.status_code == 200, (role, fetched.text)
        assert hashlib.sha256(fetched.content).hexdigest() == digest_of(item["url"])
        assert fetched.headers["content-type"].split(";")[0] == item["media_type"]
    followed = redirecting.client.get(redirecting.files()["thumbnail"]["url"], follow_redirects=True)
    assert followed.status_code == 200 and followed.url.host == "127.0.0.1"
    etag = f'"{digest_of(redirecting.files()["thumbnail"]["url"])}"'
    assert redirecting.client.get(redirecting.files()["thumbnail"]["url"],
                                  headers={"If-None-Match": etag}).status_code == 304
