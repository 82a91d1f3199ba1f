"""The interface every blob store keeps: files by the SHA-256 of their content.

A blob is written once under its digest and never changed; it is complete or absent (a store
makes the content visible under its digest only once all of it is there and hashes to it).  Which
blobs may go is the catalogue's business (:mod:`selvedge.catalogue.store`): a store only places,
reads, lists and removes.
"""

from __future__ import annotations

import hashlib
import json
import re
import threading
from collections import OrderedDict
from abc import ABC, abstractmethod
from collections.abc import Iterator
from pathlib import Path
from typing import Any, ClassVar

from selvedge.errors import InputError

DIGEST = re.compile(r"[0-9a-f]{64}")
#: Bytes read or written at a time.
CHUNK = 1 << 20


def check_digest(digest: str) -> str:
    """``digest`` if it is a content digest (64 lower-case hex digits); InputError otherwise."""
    if not DIGEST.fullmatch(digest):
        raise InputError(f"{digest!r} is not a content digest")
    return digest


def blob_key(digest: str) -> str:
    """Where a blob lives relative to a store's root: ``<first two hex digits>/<sha256>``."""
    return f"{digest[:2]}/{check_digest(digest)}"


def hash_file(path: Path, hasher=None):
    """``hasher`` (default a new SHA-256) updated with the file's content, read in 1 MiB chunks."""
    hasher = hasher if hasher is not None else hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(CHUNK), b""):
            hasher.update(chunk)
    return hasher


class BlobMissing(FileNotFoundError):
    """The store has no blob under this digest."""


def changed(source: Path | None) -> InputError:
    """The error for content that does not hash to the digest it is stored under."""
    return InputError(f"{source or 'content'} changed while it was being stored; store it again")


class BlobStore(ABC):
    """Files by content.  Implementations: :class:`~.folder.FolderStore`, :class:`~.s3.S3Store`."""

    #: The kind's name in :data:`selvedge.catalogue.blobs.KINDS`.
    kind: ClassVar[str]

    @property
    @abstractmethod
    def location(self) -> str:
        """Where the blobs are, for messages (a folder, or ``s3://bucket/prefix``)."""

    @abstractmethod
    def exists(self, digest: str) -> bool:
        """Whether the blob is stored."""

    @abstractmethod
    def size(self, digest: str) -> int:
        """The blob's size in bytes; :class:`BlobMissing` if it is not stored."""

    @abstractmethod
    def place(self, digest: str, *, data: bytes | None = None, source: Path | None = None,
              media_type: str | None = None) -> bool:
        """Put the content ``digest`` names in place (from ``data`` or the file ``source``).

        Returns whether it was new (False when it was in place already).  The blob is complete
        or absent, whatever interrupts the write; content that does not hash to ``digest`` (a
        source changed since it was hashed) is refused with an InputError and leaves nothing.
        ``media_type`` is kept with the blob where the store can serve it (an object's
        Content-Type), so a presigned URL gives it.
        """

    def put_bytes(self, data: bytes, *, media_type: str | None = None) -> tuple[str, bool]:
        """Store ``data``; returns (digest, whether it was new)."""
        digest = hashlib.sha256(data).hexdigest()
        return digest, self.place(digest, data=data, media_type=media_type)

    def put_file(self, path: Path, *, media_type: str | None = None) -> tuple[str, bool]:
        """Store a file's content; returns (digest, whether it was new)."""
        digest = hash_file(path).hexdigest()
        return digest, self.place(digest, source=path, media_type=media_type)

    @abstractmethod
    def chunks(self, digest: str, *, start: int = 0, end: int | None = None) -> Iterator[bytes]:
        """The blob's bytes ``start`` to ``end`` (exclusive; default its end), streamed in pieces.

        :class:`BlobMissing` (when iteration begins) if it is not stored.
        """

    def read_bytes(self, digest: str) -> bytes:
        """The whole blob in memory (for the small ones: manifests, records)."""
        return b"".join(self.chunks(digest))

    @abstractmethod
    def remove(self, digest: str) -> bool:
        """Remove a blob; returns whether it was there.  Only the catalogue's collection should."""

    @abstractmethod
    def digests(self) -> Iterator[str]:
        """Every stored blob's digest."""

    def file_path(self, digest: str) -> Path | None:
        """The blob's own file when the store keeps it on this machine's disk, else None."""
        return None

    @abstractmethod
    def local_path(self, digest: str) -> Path:
        """A local file with the blob's content, for the readers that need a path (image decoders).

        The blob's own file for a folder; a verified, cached copy for a remote store.  Use
        :meth:`chunks` or :meth:`read_bytes` wherever bytes will do.
        """

    def presigned_url(self, digest: str, *, expires_s: int = 3600) -> str | None:
        """A URL the blob can be fetched from without credentials for ``expires_s``, or None
        when the store has no such thing (a folder)."""
        return None

    def close(self) -> None:  # noqa: B027 - most stores hold nothing to release
        """Release what the store holds (connections); it is not used after."""


#: Parsed JSON blobs (manifests, capture records) by digest: content-addressed, so valid in any store.
_JSON: OrderedDict[str, Any] = OrderedDict()
_JSON_LIMIT = 1024
_JSON_LOCK = threading.Lock()


def read_json(store: BlobStore, digest: str) -> Any:
    """A JSON blob's document (cached by digest), or None when it is missing or not JSON."""
    with _JSON_LOCK:
        if digest in _JSON:
            _JSON.move_to_end(digest)
            return _JSON[digest]
    try:
        document = json.loads(store.read_bytes(digest))
    except (OSError, ValueError):
        return None
    with _JSON_LOCK:
        _JSON[digest] = document
        while len(_JSON) > _JSON_LIMIT:
            _JSON.popitem(last=False)
    return document
