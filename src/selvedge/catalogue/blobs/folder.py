"""The default blob store: a content-addressed folder, ``blobs/<first two hex digits>/<sha256>``."""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from selvedge.catalogue import faults
from selvedge.catalogue.blobs.base import CHUNK, DIGEST, BlobMissing, BlobStore, blob_key, changed


def fsync_dir(folder: Path) -> None:
    """Make the names in ``folder`` durable (a new entry survives a power cut once this returns)."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@dataclass
class FolderStore(BlobStore):
    """Blobs as files under ``root``, written to ``staging`` (same file system), fsynced and renamed."""

    root: Path
    staging: Path
    kind = "folder"

    @property
    def location(self) -> str:
        return str(self.root)

    def path(self, digest: str) -> Path:
        return self.root / blob_key(digest)

    def file_path(self, digest: str) -> Path | None:
        return self.path(digest)

    def local_path(self, digest: str) -> Path:
        return self.path(digest)

    def exists(self, digest: str) -> bool:
        return self.path(digest).is_file()

    def size(self, digest: str) -> int:
        try:
            return self.path(digest).stat().st_size
        except FileNotFoundError:
            raise BlobMissing(digest) from None

    def place(self, digest: str, *, data: bytes | None = None, source: Path | None = None,
              media_type: str | None = None) -> bool:
        """The bytes are written to ``staging``, fsynced and renamed into place."""
        target = self.path(digest)
        if target.is_file():
            return False
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=self.staging, prefix=f"blob-{os.getpid()}-")
        try:
            with os.fdopen(fd, "wb") as handle:
                written = _write_content(handle, data, source)
                handle.flush()
                os.fsync(handle.fileno())
            if written != digest:
                raise changed(source)
            faults.reached("blob-temp-written")
            os.chmod(name, 0o644)
            os.replace(name, target)
        except BaseException:
            Path(name).unlink(missing_ok=True)
            raise
        fsync_dir(target.parent)
        faults.reached("blob-placed")
        return True

    def chunks(self, digest: str, *, start: int = 0, end: int | None = None) -> Iterator[bytes]:
        try:
            handle = open(self.path(digest), "rb")
        except FileNotFoundError:
            raise BlobMissing(digest) from None
        with handle:
            handle.seek(start)
            remaining = None if end is None else max(end - start, 0)
            while remaining is None or remaining > 0:
                chunk = handle.read(CHUNK if remaining is None else min(CHUNK, remaining))
                if not chunk:
                    return
                if remaining is not None:
                    remaining -= len(chunk)
                yield chunk

    def remove(self, digest: str) -> bool:
        try:
            self.path(digest).unlink()
        except FileNotFoundError:
            return False
        return True

    def digests(self) -> Iterator[str]:
        for shard in self.root.glob("??"):
            yield from (blob.name for blob in shard.iterdir() if DIGEST.fullmatch(blob.name))


def _write_content(handle, data: bytes | None, source: Path | None) -> str:
    """Write ``data`` or the file ``source`` to ``handle``; returns the SHA-256 of what was written."""
    hasher = hashlib.sha256()
    if data is not None:
        hasher.update(data)
        handle.write(data)
        return hasher.hexdigest()
    assert source is not None, "content comes from data or a source file"
    with open(source, "rb") as reader:
        for chunk in iter(lambda: reader.read(CHUNK), b""):
            hasher.update(chunk)
            handle.write(chunk)
    return hasher.hexdigest()
