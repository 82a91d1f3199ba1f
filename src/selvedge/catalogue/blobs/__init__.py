"""Where a catalogue's blobs live: one interface (:class:`BlobStore`), the kinds declared once.

:data:`KINDS` is the one list of blob store kinds; the ``--blob-url`` help, the server setting's
description and the README's table derive from it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote, urlsplit

from selvedge.catalogue.blobs.base import BlobMissing, BlobStore, blob_key, check_digest, hash_file, read_json
from selvedge.catalogue.blobs.folder import FolderStore
from selvedge.errors import InputError

__all__ = ["KINDS", "BlobKind", "BlobMissing", "BlobStore", "FolderStore", "blob_key", "blob_url_help",
           "check_blob_url", "check_digest", "hash_file", "open_blob_store", "read_json"]

#: Environment variable naming the blob store (the CLI's ``--blob-url``, the server's ``blob_url``).
BLOB_URL_ENV = "SELVEDGE_BLOB_URL"


@dataclass(frozen=True)
class BlobKind:
    """One kind of blob store: its URL scheme, an example and how to open it in a catalogue folder."""

    name: str
    scheme: str
    example: str
    summary: str
    open: Callable[[str, Path], BlobStore]


def _open_folder(url: str, root: Path) -> BlobStore:
    parts = urlsplit(url)
    if parts.netloc not in ("", "localhost") or parts.query or parts.fragment:
        raise InputError(f"{url!r} is not a folder URL; give file:///absolute/path")
    folder = Path(unquote(parts.path))
    folder.mkdir(parents=True, exist_ok=True)
    staging = root / "tmp"
    if os.stat(folder).st_dev != os.stat(staging).st_dev:
        raise InputError(f"{folder} is on another file system than the catalogue {root}; blobs are renamed "
                         f"into place from its tmp/, so keep them on one")
    return FolderStore(folder, staging)


def _open_s3(url: str, root: Path) -> BlobStore:
    from selvedge.catalogue.blobs.s3 import S3Store  # obstore loads only when it is used

    store = S3Store(url, cache=root / "cache", staging=root / "tmp")
    store.check()
    return store


KINDS: tuple[BlobKind, ...] = (
    BlobKind("folder", "file", "file:///srv/blobs",
             "a content-addressed folder (the default: blobs/ in the catalogue folder)", _open_folder),
    BlobKind("s3", "s3", "s3://bucket/prefix",
             "an S3-compatible object store; endpoint, region and credentials from the AWS_* variables", _open_s3),
)


def blob_url_help() -> str:
    """One sentence naming every kind, for ``--blob-url`` and the setting's description."""
    kinds = "; ".join(f"{kind.example} ({kind.summary})" for kind in KINDS)
    return f"Where the blobs are: {kinds}. Default blobs/ in the catalogue folder."


def open_blob_store(url: str | None, root: Path) -> BlobStore:
    """The blob store ``url`` names for the catalogue folder ``root`` (None: ``root/blobs``).

    Raises InputError (one sentence) for an unknown scheme, a bad URL, a missing bucket or refused
    credentials.
    """
    if not url:
        return FolderStore(root / "blobs", root / "tmp")
    scheme = urlsplit(url).scheme
    for kind in KINDS:
        if kind.scheme == scheme:
            return kind.open(url, root)
    raise _unknown(url)


def _unknown(url: str) -> InputError:
    schemes = ", ".join(f"{kind.scheme}://" for kind in KINDS)
    return InputError(f"{url!r}: blob URLs start with {schemes}")


def check_blob_url(url: str | None) -> None:
    """Refuse (InputError, one sentence) a blob URL that cannot be opened, before a server starts."""
    if not url:
        return
    scheme = urlsplit(url).scheme
    if scheme == "s3":
        from selvedge.catalogue.blobs.s3 import S3Store

        S3Store(url, cache=Path("cache"), staging=Path("tmp")).check()  # neither folder is touched
    elif scheme != "file":
        raise _unknown(url)
