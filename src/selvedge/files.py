"""Atomic output: write into a temporary sibling, rename when complete.

A failure part-way leaves nothing at the destination (and no temporary
left behind), so readers never see a half-written result.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from selvedge.errors import InputError


@contextlib.contextmanager
def atomic_directory(destination: Path, *, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary directory that becomes ``destination`` on success.

    Parameters
    ----------
    destination : Path
        Final directory.  Its parent is created if missing.
    overwrite : bool
        Replace an existing ``destination``.  Without it an existing,
        non-empty destination is an error (checked before any work starts).
    """
    destination = Path(destination)
    if destination.exists() and not overwrite:
        if not destination.is_dir() or any(destination.iterdir()):
            raise InputError(
                f"{destination} already exists; choose another output or pass --overwrite"
            )
    destination.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(
        tempfile.mkdtemp(prefix=f".{destination.name}.", suffix=".tmp", dir=destination.parent)
    )
    # mkdtemp makes the folder private; the result should get the usual permissions.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(staging, 0o777 & ~umask)
    try:
        yield staging
        if destination.exists():
            trash = destination.with_name(f".{destination.name}.{os.getpid()}.old")
            os.replace(destination, trash)
            os.replace(staging, destination)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(staging, destination)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


@contextlib.contextmanager
def atomic_file(destination: Path) -> Iterator[Path]:
    """Yield a temporary path in the same folder that replaces ``destination`` on success."""
    destination = Path(destination)
    destination.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(
        prefix=f".{destination.stem}.", suffix=f".tmp{destination.suffix}", dir=destination.parent
    )
    os.close(fd)
    staging = Path(name)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(staging, 0o666 & ~umask)
    try:
        yield staging
        os.replace(staging, destination)
    except BaseException:
        staging.unlink(missing_ok=True)
        raise
