"""The blob store interface on each store: the content-addressed folder and a real S3 server (versitygw)."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
from pathlib import Path

import httpx
import pytest

from selvedge.catalogue.blobs import KINDS, BlobMissing, blob_url_help, check_blob_url, open_blob_store
from selvedge.catalogue.blobs.s3 import SINGLE_PUT_BYTES
from selvedge.catalogue.store import Journal, open_catalogue
from selvedge.errors import InputError
from tests.s3server import REPO, SECRET

SELVEDGE = Path(sys.executable).with_name("selvedge")
#: A blob that goes up as a multipart upload (more than one part) and streams in several pieces.
LARGE = SINGLE_PUT_BYTES + (3 << 20)


@pytest.fixture
def catalogue(tmp_path, blob_url):
    catalogue = open_catalogue(tmp_path / "catalogue", blob_url=blob_url)
    yield catalogue
    catalogue.close()


def large_file(path: Path, seed: int = 1) -> Path:
    path.write_bytes(hashlib.sha256(str(seed).encode()).digest() * (LARGE // 32))
    return path


def test_put_read_remove(catalogue):
    blobs = catalogue.blobs
    data = b"a swatch's bytes " * 100
    digest, new = blobs.put_bytes(data, media_type="image/png")
    assert new and digest == hashlib.sha256(data).hexdigest()
    assert blobs.put_bytes(data) == (digest, False)  # stored once
    assert blobs.exists(digest) and blobs.size(digest) == len(data)
    assert blobs.read_bytes(digest) == data
    assert b"".join(blobs.chunks(digest, start=5, end=40)) == data[5:40]
    assert b"".join(blobs.chunks(digest, start=len(data) - 7)) == data[-7:]
    assert blobs.local_path(digest).read_bytes() == data
    assert list(blobs.digests()) == [digest]
    assert blobs.remove(digest) and not blobs.exists(digest) and not blobs.remove(digest)
    assert list(blobs.digests()) == []
    with pytest.raises(BlobMissing):
        blobs.size(digest)
    with pytest.raises(BlobMissing):
        b"".join(blobs.chunks(digest))


def test_a_file_is_stored_by_its_content(catalogue, tmp_path):
    source = tmp_path / "map.png"
    source.write_bytes(b"\x89PNG not really" * 50)
    digest, new = catalogue.blobs.put_file(source)
    assert new and catalogue.blobs.read_bytes(digest) == source.read_bytes()


@pytest.mark.parametrize("size", [100, LARGE], ids=["small", "large"])
def test_content_that_does_not_hash_to_its_digest_is_refused_and_leaves_nothing(catalogue, tmp_path, size):
    source = tmp_path / "changed.bin"
    source.write_bytes(b"x" * size)
    wrong = hashlib.sha256(b"what it held when it was hashed").hexdigest()
    with pytest.raises(InputError, match="changed while it was being stored"):
        catalogue.blobs.place(wrong, source=source)
    assert not catalogue.blobs.exists(wrong) and list(catalogue.blobs.digests()) == []
    assert list(catalogue.tmp.iterdir()) == []


def test_streaming_a_large_blob(catalogue, tmp_path):
    source = large_file(tmp_path / "large.bin")
    digest, new = catalogue.blobs.put_file(source)
    assert new and catalogue.blobs.size(digest) == LARGE
    hasher, pieces = hashlib.sha256(), 0
    for chunk in catalogue.blobs.chunks(digest):
        hasher.update(chunk)
        pieces += 1
    assert hasher.hexdigest() == digest and pieces > 1  # streamed, not read whole
    tail = b"".join(catalogue.blobs.chunks(digest, start=LARGE - 1000, end=LARGE - 10))
    assert tail == source.read_bytes()[LARGE - 1000:LARGE - 10]


PLACE = """
import sys
from pathlib import Path
from selvedge.catalogue.store import open_catalogue
catalogue = open_catalogue(Path(sys.argv[1]), blob_url=sys.argv[2] or None)
with catalogue.journal() as journal:
    digest = sys.argv[4]
    journal.record([digest])
    catalogue.blobs.place(digest, source=Path(sys.argv[3]))
"""


def test_a_blob_whose_upload_was_interrupted_is_absent(tmp_path, blob_url):
    """Killed with every byte sent but the upload not completed (a multipart upload on S3): no blob, and
    the next open sweeps the dead write's journal and temporary file."""
    source = large_file(tmp_path / "large.bin", seed=2)
    digest = hashlib.sha256(source.read_bytes()).hexdigest()
    root, pause = tmp_path / "catalogue", tmp_path / "pause"
    pause.mkdir()
    env = {**os.environ, "SELVEDGE_FAULT": "blob-temp-written"}
    run = subprocess.run([sys.executable, "-c", PLACE, str(root), blob_url or "", str(source), digest],
                         env=env, capture_output=True, text=True)
    assert run.returncode == -signal.SIGKILL, run.stderr  # the kill landed at the last moment of the upload
    catalogue = open_catalogue(root, blob_url=blob_url)
    try:
        assert not catalogue.blobs.exists(digest)
        assert list(catalogue.blobs.digests()) == []
        assert list(catalogue.tmp.iterdir()) == []  # the journal and any temporary file went with the sweep
        assert catalogue.blobs.put_file(source) == (digest, True)  # and it can be stored now
    finally:
        catalogue.close()


def test_orphans_are_swept_and_collected(catalogue):
    """An orphan a dead write's journal names goes at the next sweep; one no journal names (an older version's
    crash), at gc; a live write's intent and a referenced blob stay."""
    named, _ = catalogue.blobs.put_bytes(b"placed by a writer that died before its commit")
    unnamed, _ = catalogue.blobs.put_bytes(b"left by a crash of an older version")
    live, _ = catalogue.blobs.put_bytes(b"intended by a write in progress")
    dead = Journal(catalogue.tmp / "journal-999999-dead")
    dead.folder.mkdir()
    dead.record([named])
    with catalogue.journal() as journal:
        journal.record([live])
        assert catalogue.sweep() == 1
        assert not catalogue.blobs.exists(named) and catalogue.blobs.exists(unnamed)
        assert catalogue.collect_garbage() == 1
        assert set(catalogue.blobs.digests()) == {live}
    assert catalogue.collect_garbage() == 1 and list(catalogue.blobs.digests()) == []


def test_a_presigned_url_serves_the_object(s3_server, tmp_path):
    store = open_blob_store(f"s3://{s3_server.create_bucket()}/p", _folders(tmp_path))
    data = b'{"a": "manifest"}'
    digest, _ = store.put_bytes(data, media_type="application/json")
    url = store.presigned_url(digest, expires_s=60)
    assert url is not None and "X-Amz-Signature" in url
    response = httpx.get(url)  # no credentials: the signature is the permission
    assert response.status_code == 200 and response.content == data
    assert response.headers["content-type"] == "application/json"
    assert open_blob_store(None, _folders(tmp_path)).presigned_url(digest) is None  # a folder has none


def _folders(tmp_path: Path) -> Path:
    for name in ("tmp", "cache"):
        (tmp_path / name).mkdir(exist_ok=True)
    return tmp_path


@pytest.mark.parametrize(("url", "words"), [
    ("ftp://somewhere/blobs", "blob URLs start with file://, s3://"),
    ("s3://", "not an S3 blob URL"),
    ("s3://bucket?versionId=1", "not an S3 blob URL"),
])
def test_a_bad_blob_url_is_one_sentence(url, words, tmp_path):
    with pytest.raises(InputError, match=words.replace("?", r"\?")):
        open_blob_store(url, _folders(tmp_path))


def test_a_missing_bucket_or_refused_credentials_are_one_sentence(s3_server, monkeypatch, tmp_path):
    with pytest.raises(InputError, match="no such bucket; create it first"):
        check_blob_url("s3://no-such-bucket/blobs")
    bucket = s3_server.create_bucket()
    check_blob_url(f"s3://{bucket}/blobs")
    monkeypatch.setenv("AWS_SECRET_ACCESS_KEY", SECRET + "-wrong")
    with pytest.raises(InputError, match="the credentials were refused"):
        check_blob_url(f"s3://{bucket}/blobs")


@pytest.mark.parametrize("command", [["gc"], ["ingest", "nowhere"], ["token", "list"]])
def test_the_cli_says_what_is_wrong_with_a_blob_url(s3_server, tmp_path, command):
    run = subprocess.run([str(SELVEDGE), *command, "--catalogue", str(tmp_path), "--blob-url",
                          "s3://no-such-bucket/blobs"], capture_output=True, text=True)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "no such bucket" in lines[0] and "Traceback" not in run.stderr


def test_the_server_refuses_to_start_on_a_missing_bucket(s3_server, tmp_path):
    run = subprocess.run([str(SELVEDGE), "serve", "--catalogue", str(tmp_path), "--port", "1",
                          "--blob-url", "s3://no-such-bucket/blobs"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "no such bucket" in run.stderr and "Traceback" not in run.stderr


def test_the_kinds_are_declared_once():
    """The README's table and the --blob-url help name every kind the registry declares, as it words them."""
    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("## Object storage"):readme.index("## HTTP API")]
    rows = [line for line in section.splitlines() if line.startswith("| ") and "`" in line]
    assert rows == [f"| {kind.name} | `{kind.example}` | {kind.summary} |" for kind in KINDS]
    assert all(kind.example in blob_url_help() for kind in KINDS)
    run = subprocess.run([str(SELVEDGE), "gc", "--help"], capture_output=True, text=True,
                         env={**os.environ, "COLUMNS": "400"})
    assert "--blob-url" in run.stdout and "s3://bucket/prefix" in run.stdout
