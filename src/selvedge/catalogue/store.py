"""The catalogue on disk: a database and a content-addressed blob store beside it.

::

    catalogue/
      catalogue.db               SQLite (unless a database URL points elsewhere)
      blobs/ab/abcdef…           files stored once by SHA-256 of their content
      tmp/                       writes in progress, every name carrying its process id:
        journal-<pid>-<hex>/<sha256>   a write's intents, one write-once record per blob
        blob-<pid>-<rand>              a blob being written, renamed into blobs/ when complete
        ingest-<pid>-<rand>/           an ingest's (or upload's) staging folder

Opening a catalogue creates it if needed, migrates its database to the current schema
(Alembic) and sweeps ``tmp/`` of what dead processes left (:meth:`Catalogue.sweep`).

How a write stays consistent through a crash at any point:

1. An ingest records an *intent* for every blob it will reference — an empty file named by the
   digest, created exclusively and fsynced, never rewritten — before it places any blob.
2. It places each blob: written to ``tmp/``, fsynced, renamed into ``blobs/`` — or, in an object
   store (:mod:`selvedge.catalogue.blobs.s3`), uploaded under its digest once complete.
3. It commits the rows in one transaction, which first takes the database's write lock and then
   checks, under it, that every blob is still in place (re-placing any a collection removed).
4. It removes its journal.

Blobs are removed only by :meth:`Catalogue.collect`, under the same write lock, and only those
no row references and no live, unfinished journal intends.  So a committed sample always has
its blobs; a crash before the commit leaves intents for every blob placed, which the next sweep
collects; a crash after it leaves referenced blobs and a journal the sweep simply removes.
Nothing depends on an atomic rename of a journal, so the same protocol holds for an object store
(records as put-if-absent objects), where only a blob's own upload must be all-or-nothing.

With the blobs in an object store, the journals stay here in ``tmp/``: that protects in-flight
blobs from the collections of processes on this machine (it reads their process ids).  Writers on
several machines sharing one bucket need the journal in the bucket too (records as objects, a
lease time instead of a process id); see the README's "Object storage".
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
import time
import uuid
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from sqlalchemy import Connection, Engine, create_engine, event, select, text, update
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session, sessionmaker

from selvedge.catalogue import faults
from selvedge.catalogue.blobs import BlobStore, hash_file, open_blob_store
from selvedge.catalogue.blobs.folder import fsync_dir as _fsync_dir
from selvedge.catalogue.fields import FIELDS, FieldRegistry
from selvedge.catalogue.models import CatalogueState, SampleFile
from selvedge.errors import InputError
from selvedge.files import pid_alive

__all__ = ["BlobStore", "Catalogue", "hash_file", "lock_writes", "open_catalogue"]

DATABASE_FILE = "catalogue.db"
MIGRATIONS = Path(__file__).with_name("migrations")

#: A journal record that ends the journal's protection of its blobs (it names no digest).
DONE_RECORD = "done"
#: Digests checked and removed under one hold of the write lock.
COLLECT_BATCH = 500
#: Temporary blobs named without a process id come from older versions; removed once this old (s).
LEGACY_TEMP_AGE_S = 3600.0

_DIGEST = re.compile(r"[0-9a-f]{64}")
_OWNED = re.compile(r"^(journal|blob|ingest)-(\d+)-")


def _sqlite_pragmas(dbapi_connection, _record) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA foreign_keys = ON")
    cursor.execute("PRAGMA journal_mode = WAL")  # readers never wait for the writer
    cursor.execute("PRAGMA synchronous = NORMAL")
    cursor.execute("PRAGMA busy_timeout = 10000")
    cursor.close()


def lock_writes(session: Session) -> None:
    """Take the database's write lock for the rest of the session's transaction.

    A no-op update of the one state row: SQLite takes its database write lock and PostgreSQL a
    row lock that every write (through :func:`~selvedge.catalogue.models.bump_generation`) also
    needs, so whatever runs after this is ordered with every other write's commit.
    """
    session.execute(update(CatalogueState).where(CatalogueState.id == 1).values(generation=CatalogueState.generation))


def _owner(name: str) -> int | None:
    """The process id in a ``tmp/`` entry's name, or None for a name without one."""
    match = _OWNED.match(name)
    return int(match.group(2)) if match else None


def _write_once(path: Path) -> None:
    """Create an empty record at ``path`` (kept if it exists).

    The record has no content to flush, only its name: it is durable once its folder is fsynced
    (:func:`_fsync_dir`), once for a whole batch of records.
    """
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        return
    os.close(fd)


class Journal:
    """One write's intents: ``tmp/journal-<pid>-<hex>/``, one write-once record per blob.

    A record is an empty file named by the digest of a blob the write will reference, created
    exclusively and made durable before that blob is placed.  Records are never rewritten, so no
    crash can leave a journal half-written: each record is there or not, and its name is all it
    says.  While its process lives and it has no :data:`DONE_RECORD`, a journal protects its
    blobs from collection; once its process is dead, the sweep collects those no row references.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.digests: set[str] = set()

    @classmethod
    def create(cls, tmp: Path) -> Journal:
        """A new, empty journal in ``tmp`` (named with this process's id for the sweep)."""
        folder = tmp / f"journal-{os.getpid()}-{uuid.uuid4().hex}"
        folder.mkdir()
        _fsync_dir(tmp)
        return cls(folder)

    def record(self, digests: Iterable[str]) -> None:
        """Make an intent for each digest durable; call before placing the blobs."""
        new = [digest for digest in dict.fromkeys(digests) if digest not in self.digests]
        for digest in new:
            _write_once(self.folder / digest)
        if new:
            _fsync_dir(self.folder)
        self.digests.update(new)

    def finish(self) -> None:
        """End the journal's protection: its blobs become candidates for collection."""
        _write_once(self.folder / DONE_RECORD)
        _fsync_dir(self.folder)

    def remove(self) -> None:
        """Remove the journal (again is a no-op)."""
        _remove_journal(self.folder)


@dataclass
class JournalEntry:
    """A journal as another process reads it from ``tmp/``."""

    path: Path
    pid: int | None
    digests: set[str]
    done: bool

    @property
    def alive(self) -> bool:
        return self.pid is not None and self.pid > 0 and pid_alive(self.pid)

    @property
    def protects(self) -> set[str]:
        """The blobs this journal keeps from collection: all of a live, unfinished write's."""
        return self.digests if self.alive and not self.done else set()

    def remove(self) -> None:
        if self.path.is_dir():
            _remove_journal(self.path)
        else:
            self.path.unlink(missing_ok=True)


def read_journal(path: Path) -> JournalEntry | None:
    """The journal at ``path`` (a folder, or an older version's JSON file), None if it is gone."""
    pid = _owner(path.name)
    try:
        if path.is_dir():
            names = {entry.name for entry in path.iterdir()}
            return JournalEntry(path, pid, {n for n in names if _DIGEST.fullmatch(n)}, DONE_RECORD in names)
        record = json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        record = {}  # an older version's journal caught mid-rewrite: it names no blob
    blobs = record.get("blobs") if isinstance(record, dict) else None
    digests = {str(d) for d in blobs or [] if _DIGEST.fullmatch(str(d))}
    return JournalEntry(path, pid, digests, done=False)


def _remove_journal(folder: Path) -> None:
    """Remove a journal's records, the done record last (so it never protects again), then it."""
    try:
        names = sorted(entry.name for entry in folder.iterdir())
    except FileNotFoundError:
        return
    names.sort(key=lambda name: name == DONE_RECORD)
    for k, name in enumerate(names):
        (folder / name).unlink(missing_ok=True)
        if k == 0:
            faults.reached("journal-removing")
    with contextlib.suppress(FileNotFoundError):
        folder.rmdir()


@dataclass
class Catalogue:
    """An open catalogue: where it is, its database and its blobs."""

    root: Path
    url: str
    engine: Engine
    sessions: sessionmaker[Session]
    blobs: BlobStore
    fields: FieldRegistry = FIELDS  # the metadata fields (a test may add its own)
    _closed: bool = field(default=False, repr=False)

    @property
    def tmp(self) -> Path:
        return self.root / "tmp"

    def session(self) -> Session:
        return self.sessions()

    def close(self) -> None:
        if not self._closed:
            from selvedge.catalogue.index import release_generation_reader

            release_generation_reader(self.engine)
            self.engine.dispose()
            self.blobs.close()
            self._closed = True

    @contextlib.contextmanager
    def journal(self) -> Iterator[Journal]:
        """A journal for one write, removed when the block ends.

        Record each blob (:meth:`Journal.record`) before placing it.  If the block raises, the
        write is given up (:meth:`release`); if the process dies, the next sweep does that.
        """
        journal = Journal.create(self.tmp)
        try:
            yield journal
        except BaseException:
            # The write's own error is what the caller needs; a failing clean-up leaves the
            # journal, finished or not, to the sweep once this process is gone.
            with contextlib.suppress(Exception):
                self.release(journal)
            raise
        journal.remove()

    def release(self, journal: Journal) -> int:
        """Give up a write: end its journal's protection, collect its blobs, remove it."""
        journal.finish()
        removed = self.collect(journal.digests)
        journal.remove()
        return removed

    def journals(self) -> list[JournalEntry]:
        """The journals in ``tmp/`` (this process's included)."""
        entries = (read_journal(path) for path in sorted(self.tmp.glob("journal-*")))
        return [entry for entry in entries if entry is not None]

    def collect(self, digests: Iterable[str]) -> int:
        """Remove those of ``digests`` no row references and no write in progress intends.

        The check and the removal run holding the database's write lock (:func:`lock_writes`),
        the lock an ingest also holds from before it checks that its blobs are in place until
        its rows are committed.  So a blob goes only if no committed row references it, and an
        ingest that found or placed it earlier puts it back before its commit.  Returns how many
        blobs were removed.
        """
        pending = sorted({digest for digest in digests if _DIGEST.fullmatch(digest)})
        removed = 0
        for start in range(0, len(pending), COLLECT_BATCH):
            removed += self._collect_batch(pending[start : start + COLLECT_BATCH])
        return removed

    def _collect_batch(self, digests: list[str]) -> int:
        with self.session() as session:
            lock_writes(session)
            intended = set().union(*(entry.protects for entry in self.journals()))
            referenced = set(session.scalars(select(SampleFile.digest).where(SampleFile.digest.in_(digests))))
            removed = sum(self.blobs.remove(d) for d in digests if d not in intended and d not in referenced)
            session.rollback()  # the transaction only held the lock; it wrote nothing
        return removed

    def sweep(self) -> int:
        """Finish what dead processes left in ``tmp/``; returns the number of journals cleaned.

        The blobs of dead journals that no row references are collected — this is where
        garbage is collected on open: a dead write's journal names exactly the blobs it may
        have left, so the sweep costs nothing when no write crashed and never scans ``blobs/``
        (a full scan is :meth:`collect_garbage`).  Then dead processes' temporary blobs and
        staging folders are removed.
        """
        dead = [entry for entry in self.journals() if not entry.alive]
        if dead:
            self.collect(set().union(*(entry.digests for entry in dead)))
        for entry in dead:
            entry.remove()
        self._sweep_leftovers()
        return len(dead)

    def _sweep_leftovers(self) -> None:
        for entry in self.tmp.iterdir():
            pid = _owner(entry.name)
            if entry.name.startswith("journal-"):
                continue  # journals are the collection's, above
            dead = pid is not None and not pid_alive(pid)
            if dead or (pid is None and entry.name.startswith("blob.") and _older_than(entry, LEGACY_TEMP_AGE_S)):
                _remove_entry(entry)

    def collect_garbage(self) -> int:
        """Remove every blob no row references and no write in progress intends; returns how many.

        A full scan of ``blobs/`` (for a ``gc`` command, e.g. on a catalogue that crashed under
        an older version); opening a catalogue does not run it, the sweep's targeted collection
        is enough for everything this version writes.
        """
        return self.collect(list(self.blobs.digests()))

    def staging_folder(self) -> Path:
        """A fresh folder under tmp/ for one ingest (named with our pid for the sweep)."""
        return Path(tempfile.mkdtemp(prefix=f"ingest-{os.getpid()}-", dir=self.tmp))


def _remove_entry(path: Path) -> None:
    if path.is_dir():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def _older_than(path: Path, seconds: float) -> bool:
    try:
        return time.time() - path.stat().st_mtime > seconds
    except FileNotFoundError:
        return False


def default_url(root: Path) -> str:
    return f"sqlite:///{(Path(root) / DATABASE_FILE).resolve()}"


def open_catalogue(root: Path, *, url: str | None = None, blob_url: str | None = None, create: bool = True,
                   fields: FieldRegistry = FIELDS) -> Catalogue:
    """Open (creating and migrating if needed) the catalogue at ``root``.

    Parameters
    ----------
    root : Path
        Catalogue folder (blobs and, by default, the SQLite database).
    url : str, optional
        SQLAlchemy database URL; default SQLite in ``root``.
    blob_url : str, optional
        Where the blobs are (:func:`selvedge.catalogue.blobs.open_blob_store`): default ``root/blobs``;
        ``s3://bucket/prefix`` for an object store.  The journals stay in ``root/tmp`` either way.
    create : bool
        Create the folder when missing; otherwise a missing catalogue is an error.
    fields : FieldRegistry
        The metadata fields (default :data:`selvedge.catalogue.fields.FIELDS`); one with more list
        fields needs no migration (they live in ``sample_values``).
    """
    root = Path(root)
    if not root.exists():
        if not create:
            raise InputError(f"{root}: no catalogue here; create one with 'selvedge ingest' or give --catalogue")
        root.mkdir(parents=True)
    elif not root.is_dir():
        raise InputError(f"{root} is a file, not a catalogue folder")
    for sub in ("blobs", "tmp"):
        (root / sub).mkdir(exist_ok=True)
    blobs = open_blob_store(blob_url, root)
    url = url or default_url(root)
    engine = create_engine(url, pool_pre_ping=True)
    if engine.dialect.name == "sqlite":
        event.listen(engine, "connect", _sqlite_pragmas)
    migrate(engine)
    catalogue = Catalogue(
        root=root,
        url=url,
        engine=engine,
        sessions=sessionmaker(engine, expire_on_commit=False),
        blobs=blobs,
        fields=fields,
    )
    catalogue.sweep()
    return catalogue


#: The newest migration's revision (tests check it is Alembic's head).
HEAD_REVISION = "0007"


def schema_revision(engine: Engine) -> str | None:
    """The database's Alembic revision, or None for a new (or foreign) database."""
    try:
        with engine.connect() as connection:
            return connection.execute(text("SELECT version_num FROM alembic_version")).scalar()
    except SQLAlchemyError:
        return None


def migrate(engine: Engine) -> None:
    """Bring the database to the newest schema revision.

    An up-to-date database is recognised with one query, without loading Alembic (a third of a
    second of every command's start-up).
    """
    if schema_revision(engine) == HEAD_REVISION:
        return
    from alembic import command

    with engine.begin() as connection:
        command.upgrade(alembic_config(connection), "head")


def alembic_config(connection: Connection):
    """An Alembic configuration that runs the catalogue's migrations on ``connection``."""
    from alembic.config import Config

    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    # The option goes through configparser interpolation: a URL's percent-escapes (a password, a socket
    # folder as ``?host=%2Frun%2F...``) are doubled to stay as they are.
    url = connection.engine.url.render_as_string(hide_password=False)
    config.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    config.attributes["connection"] = connection
    return config
