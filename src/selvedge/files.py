"""Atomic output: write into a temporary sibling, rename when complete.

A failure part-way leaves nothing at the destination (and no temporary
left behind), so readers never see a half-written result.

Temporaries are named ``.NAME.HOST-PID.RANDOM.tmp`` (files:
``.STEM.HOST-PID.RANDOM.tmp.SUFFIX``), after the process that owns them.
Errors and the signals the command line catches (SIGINT, SIGTERM, SIGHUP)
remove them as the stack unwinds; a process killed outright (SIGKILL, power
loss) cannot, so the next atomic write into the same folder removes the
temporaries there whose owner is no longer running on this host.  A
live process's temporary, or one made on another host sharing the folder,
is never touched.

:func:`uninterrupted` marks the few steps an interruption must not split
(creating a temporary and recording it, the renames that publish a result,
starting a thread): the command line's signal handlers raise through
:func:`interrupt`, which waits for the step to end.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import socket
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

from selvedge.errors import InputError


class _Shield:
    depth = 0
    pending: BaseException | None = None


@contextlib.contextmanager
def uninterrupted() -> Iterator[None]:
    """Defer an interruption raised through :func:`interrupt` until the block ends.

    For short steps only (a rename, a thread's start): the interruption is
    raised as soon as the outermost such block ends.  Has no effect outside
    the main thread, where signal handlers never run.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _Shield.depth += 1
    try:
        yield
    finally:
        _Shield.depth -= 1
        if _Shield.depth == 0 and _Shield.pending is not None:
            pending, _Shield.pending = _Shield.pending, None
            raise pending


def interrupt(exc: BaseException) -> None:
    """Raise ``exc`` (from a signal handler) now, or when the current :func:`uninterrupted` block ends."""
    if _Shield.depth:
        if _Shield.pending is None:
            _Shield.pending = exc
        return
    raise exc


def _host() -> str:
    """This host's name as it can appear in a file name (no separators, no dots)."""
    name = socket.gethostname().split(".")[0] or "localhost"
    return re.sub(r"[^A-Za-z0-9_]", "_", name)


def _owner_tag() -> str:
    return f"{_host()}-{os.getpid()}"


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` runs on this machine (another user's counts)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    except OSError:
        return True
    return True


#: A temporary made here: ``.NAME.HOST-PID.RANDOM.tmp`` (a folder or file), or ``….tmp.SUFFIX`` (a file).
_TEMPORARY = re.compile(r"^\..+\.(?P<host>[A-Za-z0-9_]+)-(?P<pid>\d+)\.[A-Za-z0-9_]+\.tmp(?:\.[^./]+)?$")


def sweep_stale(folder: Path) -> int:
    """Remove the temporaries in ``folder`` whose owner process has died on this host.

    Returns how many were removed.  Called by :func:`atomic_directory` and
    :func:`atomic_file` on the folder they write into, so a run killed
    outright is cleaned up by the next write beside it.  Replaced copies
    (``.NAME.HOST-PID.old``) are left alone: if their owner died between the
    two renames, such a copy is the only one of the previous result.
    """
    host = _host()
    removed = 0
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return 0
    for entry in entries:
        match = _TEMPORARY.match(entry.name)
        if match is None or match["host"] != host:
            continue
        pid = int(match["pid"])
        if pid == os.getpid() or pid_alive(pid):
            continue
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                os.unlink(entry.path)
            removed += 1
        except OSError:
            continue
    return removed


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
    sweep_stale(destination.parent)
    owner = _owner_tag()
    staging: Path | None = None
    try:
        with uninterrupted():
            staging = Path(
                tempfile.mkdtemp(prefix=f".{destination.name}.{owner}.", suffix=".tmp", dir=destination.parent)
            )
        # mkdtemp makes the folder private; the result should get the usual permissions.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(staging, 0o777 & ~umask)
        yield staging
        trash: Path | None = None
        try:
            with uninterrupted():  # never the old result moved aside and the new one not in place
                if destination.exists():
                    trash = destination.with_name(f".{destination.name}.{owner}.old")
                    os.replace(destination, trash)
                    try:
                        os.replace(staging, destination)
                    except BaseException:
                        os.replace(trash, destination)  # put the old result back
                        trash = None
                        raise
                else:
                    os.replace(staging, destination)
                staging = None
        finally:
            if trash is not None:
                shutil.rmtree(trash, ignore_errors=True)
    except BaseException:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        raise


@contextlib.contextmanager
def atomic_file(destination: Path) -> Iterator[Path]:
    """Yield a temporary path in the same folder that replaces ``destination`` on success."""
    destination = Path(destination)
    destination.parent.mkdir(parents=True, exist_ok=True)
    sweep_stale(destination.parent)
    staging: Path | None = None
    try:
        with uninterrupted():
            fd, name = tempfile.mkstemp(
                prefix=f".{destination.stem}.{_owner_tag()}.", suffix=f".tmp{destination.suffix}",
                dir=destination.parent,
            )
            os.close(fd)
            staging = Path(name)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(staging, 0o666 & ~umask)
        yield staging
        with uninterrupted():
            os.replace(staging, destination)
            staging = None
    except BaseException:
        if staging is not None:
            staging.unlink(missing_ok=True)
        raise
