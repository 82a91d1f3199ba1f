"""Test-only hooks at the steps of a catalogue write: die there, or wait there.

The crash and race tests reach each step of a write deterministically through two environment
variables, read each time a step is reached (an unset variable costs one dictionary look-up):

``SELVEDGE_FAULT=<step>``
    The process sends itself SIGKILL at ``step`` — a ``kill -9`` landing exactly there.
``SELVEDGE_PAUSE=<step>:<folder>``
    The first time ``step`` is reached, the process creates ``<folder>/<step>.paused`` and waits
    until ``<folder>/<step>.resume`` exists (at most :data:`PAUSE_LIMIT_S`, so a broken test
    cannot hang a process forever), then carries on.

Never set them outside tests.  The steps, in the order a write reaches them, are :data:`STEPS`.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

FAULT_ENV = "SELVEDGE_FAULT"
PAUSE_ENV = "SELVEDGE_PAUSE"

#: An ingest's store, then a delete, in order.
STEPS = (
    "store-begin",  # everything is staged; nothing of the write is in the catalogue yet
    "journal-created",  # the journal's folder exists, with no intent in it
    "journal-written",  # every blob's intent is recorded; no blob placed yet
    "blob-temp-written",  # a new blob's bytes are in tmp/, not yet renamed into blobs/
    "blob-placed",  # the first new blob is in blobs/
    "blob-shared",  # the first blob found already in blobs/ (another sample's)
    "blobs-placed",  # every blob is in blobs/; the transaction has not begun
    "rows-written",  # the rows are written in the open transaction, not committed
    "committed",  # the rows are committed; the journal is still there
    "journal-removing",  # the first intent of the committed write is removed, the others not
    "delete-journalled",  # a delete has recorded its candidates; its rows are still there
    "delete-committed",  # a delete's rows are gone; its blobs are not collected yet
)

#: The longest a paused process waits to be resumed (s).
PAUSE_LIMIT_S = 120.0

_paused: set[str] = set()


def reached(step: str) -> None:
    """Mark that a write reached ``step``: die or pause there if a test asked for it."""
    if os.environ.get(FAULT_ENV) == step:
        os.kill(os.getpid(), signal.SIGKILL)
    pause = os.environ.get(PAUSE_ENV)
    if pause:
        name, _, folder = pause.partition(":")
        if name == step and step not in _paused:
            _paused.add(step)
            _wait(Path(folder), step)


def _wait(folder: Path, step: str) -> None:
    (folder / f"{step}.paused").touch()
    deadline = time.monotonic() + PAUSE_LIMIT_S
    while not (folder / f"{step}.resume").exists() and time.monotonic() < deadline:
        time.sleep(0.01)
