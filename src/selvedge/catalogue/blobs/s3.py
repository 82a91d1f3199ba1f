"""Blobs in an S3-compatible object store (AWS S3, MinIO, versitygw, …), over obstore.

``s3://bucket/prefix`` holds a blob at ``<prefix>/<first two hex digits>/<sha256>``, the folder
store's layout.  The endpoint, region and credentials come from the usual AWS variables
(``AWS_ENDPOINT_URL``, ``AWS_REGION``, ``AWS_ACCESS_KEY_ID``, ``AWS_SECRET_ACCESS_KEY``,
``AWS_SESSION_TOKEN``); plain http is allowed for a loopback endpoint (or with ``AWS_ALLOW_HTTP=true``).

A blob appears under its digest only once its content is complete: a small one is one PUT (atomic
per object), a large one a multipart upload whose last part is sent only after the whole file has
hashed to the digest — an interrupted or refused upload is never completed, so never visible.
"""

from __future__ import annotations

import hashlib
import ipaddress
import os
import tempfile
from collections.abc import Iterator
from datetime import timedelta
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import obstore
from obstore.exceptions import BaseError, NotFoundError, PermissionDeniedError, UnauthenticatedError
from obstore.store import S3Store as ObjectStore

from selvedge.catalogue import faults
from selvedge.catalogue.blobs.base import CHUNK, DIGEST, BlobMissing, BlobStore, blob_key, changed, hash_file
from selvedge.errors import InputError

#: What obstore raises for a missing object (its own class, or Python's own for most stores).
_MISSING = (NotFoundError, FileNotFoundError)
_REFUSED = (PermissionDeniedError, UnauthenticatedError, PermissionError)

#: Files up to this size go up in one PUT (read into memory); larger ones as a multipart upload.
SINGLE_PUT_BYTES = 16 << 20
#: A multipart upload's part size (S3's minimum is 5 MiB).
PART_BYTES = 8 << 20


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _endpoint() -> str | None:
    return os.environ.get("AWS_ENDPOINT_URL_S3") or os.environ.get("AWS_ENDPOINT_URL") or None


def parse_url(url: str) -> tuple[str, str]:
    """(bucket, prefix) of ``s3://bucket/prefix``; InputError for anything else."""
    parts = urlsplit(url)
    if parts.scheme != "s3" or not parts.netloc or parts.query or parts.fragment:
        raise InputError(f"{url!r} is not an S3 blob URL; give s3://bucket or s3://bucket/prefix")
    return parts.netloc, parts.path.strip("/")


class S3Store(BlobStore):
    """Blobs as objects under ``s3://bucket/prefix``.

    ``cache`` is a local folder (the catalogue's ``cache/``) for the copies :meth:`local_path`
    hands to readers that need a file, and ``staging`` where those copies are written first.
    """

    kind = "s3"

    def __init__(self, url: str, *, cache: Path, staging: Path) -> None:
        self.bucket, self.prefix = parse_url(url)
        self.cache, self.staging = cache, staging
        self.endpoint = _endpoint()
        config: dict[str, Any] = {}
        client: dict[str, Any] = {"connect_timeout": timedelta(seconds=5), "timeout": timedelta(seconds=300)}
        if self.endpoint:
            scheme = urlsplit(self.endpoint).scheme
            host = urlsplit(self.endpoint).hostname or ""
            if scheme not in ("http", "https"):
                raise InputError(f"AWS_ENDPOINT_URL {self.endpoint!r} is not an http(s) URL")
            if scheme == "http":
                if not (_loopback(host) or os.environ.get("AWS_ALLOW_HTTP", "").lower() == "true"):
                    raise InputError(f"AWS_ENDPOINT_URL {self.endpoint} is plain http to another machine; "
                                     f"use https (or set AWS_ALLOW_HTTP=true)")
                client["allow_http"] = True
            config["endpoint"] = self.endpoint
            config["virtual_hosted_style_request"] = False
        region = os.environ.get("AWS_REGION") or os.environ.get("AWS_DEFAULT_REGION")
        config["region"] = region or "us-east-1"
        retry = {"max_retries": 3, "retry_timeout": timedelta(seconds=20),
                 "backoff": {"init_backoff": timedelta(milliseconds=100), "max_backoff": timedelta(seconds=2)}}
        try:
            self.store = ObjectStore(self.bucket, prefix=self.prefix or None, config=config,  # type: ignore[arg-type]
                                     client_options=client, retry_config=retry)  # type: ignore[arg-type]
        except BaseError as error:
            raise InputError(f"{url}: {_first_line(error)}") from None

    @property
    def location(self) -> str:
        return f"s3://{self.bucket}/{self.prefix}" if self.prefix else f"s3://{self.bucket}"

    def check(self) -> None:
        """Reach the bucket once: InputError (one sentence) for a missing bucket or refused credentials."""
        where = f"{self.location}" + (f" at {self.endpoint}" if self.endpoint else "")
        try:
            obstore.list_with_delimiter(self.store, "00")
        except _MISSING:
            raise InputError(f"{where}: no such bucket; create it first") from None
        except _REFUSED:
            raise InputError(f"{where}: the credentials were refused (check AWS_ACCESS_KEY_ID and "
                             f"AWS_SECRET_ACCESS_KEY)") from None
        except (BaseError, OSError) as error:
            # S3 says which in its XML error code (obstore gives it as a generic error's text).
            text = str(error)
            if "NoSuchBucket" in text or "404 Not Found" in text:
                raise InputError(f"{where}: no such bucket; create it first") from None
            if any(code in text for code in ("InvalidAccessKeyId", "SignatureDoesNotMatch", "AccessDenied",
                                             "403 Forbidden")):
                raise InputError(f"{where}: the credentials were refused (check AWS_ACCESS_KEY_ID and "
                                 f"AWS_SECRET_ACCESS_KEY)") from None
            raise InputError(f"{where}: {_first_line(error)}") from None

    def exists(self, digest: str) -> bool:
        try:
            obstore.head(self.store, blob_key(digest))
        except _MISSING:
            return False
        return True

    def size(self, digest: str) -> int:
        try:
            return int(obstore.head(self.store, blob_key(digest))["size"])
        except _MISSING:
            raise BlobMissing(digest) from None

    def place(self, digest: str, *, data: bytes | None = None, source: Path | None = None,
              media_type: str | None = None) -> bool:
        key = blob_key(digest)
        if self.exists(digest):
            return False
        attributes = {"Content-Type": media_type} if media_type else None
        if data is None:
            assert source is not None, "content comes from data or a source file"
            if source.stat().st_size > SINGLE_PUT_BYTES:
                obstore.put(self.store, key, _verified_parts(source, digest), attributes=attributes,
                            use_multipart=True, chunk_size=PART_BYTES, max_concurrency=4)
                faults.reached("blob-placed")
                return True
            data = source.read_bytes()
        if hashlib.sha256(data).hexdigest() != digest:
            raise changed(source)
        faults.reached("blob-temp-written")
        obstore.put(self.store, key, data, attributes=attributes, use_multipart=False)
        faults.reached("blob-placed")
        return True

    def chunks(self, digest: str, *, start: int = 0, end: int | None = None) -> Iterator[bytes]:
        key = blob_key(digest)
        try:
            if start == 0 and end is None:
                result = obstore.get(self.store, key)
            else:
                if end is None:
                    end = self.size(digest)
                if end <= start:
                    return
                result = obstore.get(self.store, key, options={"range": (start, end)})
        except _MISSING:
            raise BlobMissing(digest) from None
        for piece in result.stream(min_chunk_size=CHUNK):
            yield bytes(piece)

    def read_bytes(self, digest: str) -> bytes:
        try:
            return bytes(obstore.get(self.store, blob_key(digest)).bytes())
        except _MISSING:
            raise BlobMissing(digest) from None

    def remove(self, digest: str) -> bool:
        there = self.exists(digest)
        if there:
            obstore.delete(self.store, blob_key(digest))
        (self.cache / blob_key(digest)).unlink(missing_ok=True)
        return there

    def digests(self) -> Iterator[str]:
        for batch in obstore.list(self.store, chunk_size=1000):
            for meta in batch:
                shard, _, name = str(meta["path"]).rpartition("/")
                if DIGEST.fullmatch(name) and shard.rpartition("/")[2] == name[:2]:
                    yield name

    def local_path(self, digest: str) -> Path:
        """A verified copy in the cache folder (downloaded on first use; content-addressed, so never stale)."""
        target = self.cache / blob_key(digest)
        if target.is_file():
            return target
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=self.staging, prefix=f"blob-{os.getpid()}-")
        try:
            with os.fdopen(fd, "wb") as handle:
                for chunk in self.chunks(digest):
                    handle.write(chunk)
            if hash_file(Path(name)).hexdigest() != digest:
                raise InputError(f"{self.location}: the object {blob_key(digest)} does not hold its content")
            os.replace(name, target)
        except BaseException:
            Path(name).unlink(missing_ok=True)
            raise
        return target

    def presigned_url(self, digest: str, *, expires_s: int = 3600) -> str | None:
        return obstore.sign(self.store, "GET", blob_key(digest), timedelta(seconds=expires_s))


def _verified_parts(source: Path, digest: str) -> Iterator[bytes]:
    """The file's content for a multipart upload, its last piece held back until all of it hashed to
    ``digest``: a file that changed meanwhile raises instead, and the upload is never completed."""
    hasher = hashlib.sha256()
    with open(source, "rb") as reader:
        previous = reader.read(PART_BYTES)
        hasher.update(previous)
        for chunk in iter(lambda: reader.read(PART_BYTES), b""):
            hasher.update(chunk)
            yield previous
            previous = chunk
    if hasher.hexdigest() != digest:
        raise changed(source)
    faults.reached("blob-temp-written")
    yield previous


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return text[0] if text else type(error).__name__
