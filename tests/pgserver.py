"""A throw-away PostgreSQL server for the tests, and the ``backend`` fixture that runs catalogue tests on
SQLite and on it.

One server per pytest process (each xdist worker has its own), started on first use: ``initdb`` into a
temporary folder, ``pg_ctl start`` listening only on a Unix socket in that folder (no TCP port to collide
with another worker or another checkout's tests).  When the tests run as root the server runs as an
unprivileged user (PostgreSQL refuses to run as root): the ``postgres`` system user, else ``nobody``, owning
the folder.  Alembic migrates one template database per server; every catalogue a test opens gets a fresh
database copied from it (``CREATE DATABASE ... TEMPLATE``), so migrations run once per worker, and the test
of migrations from an empty database (tests/catalogue/test_migrations.py) creates an empty one.

The server is stopped (``pg_ctl stop -m immediate``) and its folder removed at the end of the session,
on an interrupt, and at interpreter exit; a folder that a killed test run left behind is swept, and its
server stopped, by the next run.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import pwd
import shutil
import signal
import subprocess
import tempfile
import threading
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from sqlalchemy.engine import make_url

from selvedge.files import pid_alive

#: Where Debian's postgresql-15 puts its binaries (``make install`` installs it when missing).
PG_BIN = Path(os.environ.get("SELVEDGE_PG_BIN", "/usr/lib/postgresql/15/bin"))
#: The superuser initdb creates (the tests connect as it; trust authentication over the socket only).
SUPERUSER = "selvedge"
TEMPLATE = "selvedge_template"
#: The port number only names the socket file (``.s.PGSQL.5432``); nothing listens on TCP.
PORT = 5432
_PREFIX = "selvedge-pg-"

# Durability is switched off: this is a throw-away server whose data nobody needs after a crash, and the
# catalogue tests commit thousands of small transactions, each an fsync otherwise.  Nothing here tests
# PostgreSQL's own crash safety (the catalogue's crash tests kill the catalogue's processes, not the server).
_SETTINGS = {
    "fsync": "off",
    "synchronous_commit": "off",
    "full_page_writes": "off",
    "listen_addresses": "",
    "max_connections": "300",  # servers with two workers, and module-scoped catalogues kept open
    "shared_buffers": "64MB",
}


def _run_as() -> pwd.struct_passwd | None:
    """The unprivileged user to run the server as when we are root (None: run as ourselves)."""
    if os.geteuid() != 0:
        return None
    for name in ("postgres", "nobody"):
        with contextlib.suppress(KeyError):
            return pwd.getpwnam(name)
    raise RuntimeError("running as root and neither a 'postgres' nor a 'nobody' user exists to run PostgreSQL as")


def _demote(user: pwd.struct_passwd | None):
    if user is None:
        return None

    def become() -> None:
        os.setgroups([])
        os.setgid(user.pw_gid)
        os.setuid(user.pw_uid)

    return become


def _postmaster_pid(data: Path) -> int | None:
    try:
        return int((data / "postmaster.pid").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def sweep_stale(base: Path | None = None) -> None:
    """Stop the servers of, and remove, folders that test runs no longer alive left behind."""
    base = base or Path(tempfile.gettempdir())
    for folder in base.glob(f"{_PREFIX}*-*"):
        try:
            owner = int(folder.name[len(_PREFIX):].split("-")[0])
        except ValueError:
            continue
        if pid_alive(owner):
            continue
        postmaster = _postmaster_pid(folder / "data")
        if postmaster is not None and pid_alive(postmaster):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(postmaster, signal.SIGQUIT)  # PostgreSQL's immediate shutdown
        shutil.rmtree(folder, ignore_errors=True)


@dataclass
class PgServer:
    """A running throw-away server: its folder (data directory and socket) and the databases made on it."""

    folder: Path
    user: pwd.struct_passwd | None
    _counter: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _stopped: bool = False

    @property
    def data(self) -> Path:
        return self.folder / "data"

    @property
    def log(self) -> Path:
        return self.folder / "server.log"

    def url(self, database: str) -> str:
        """The SQLAlchemy URL of ``database`` on this server (psycopg 3 over the Unix socket)."""
        return f"postgresql+psycopg://{SUPERUSER}@/{database}?host={self.folder}&port={PORT}"

    def _tool(self, name: str, *args: str) -> None:
        completed = subprocess.run([str(PG_BIN / name), *args], preexec_fn=_demote(self.user), cwd=self.folder,
                                   stdin=subprocess.DEVNULL, capture_output=True, text=True)
        if completed.returncode != 0:
            log = self.log.read_text(errors="replace") if self.log.exists() else ""
            raise RuntimeError(f"{name} {' '.join(args)} failed ({completed.returncode}):\n"
                               f"{completed.stdout}{completed.stderr}\n{log}")

    @classmethod
    def start(cls) -> PgServer:
        if not (PG_BIN / "pg_ctl").is_file():
            raise RuntimeError(f"PostgreSQL 15 is not installed ({PG_BIN}/pg_ctl is missing): run 'make install'")
        sweep_stale()
        user = _run_as()
        folder = Path(tempfile.mkdtemp(prefix=f"{_PREFIX}{os.getpid()}-"))
        if user is not None:
            os.chown(folder, user.pw_uid, user.pw_gid)
        server = cls(folder=folder, user=user)
        try:
            server._tool("initdb", "-D", str(server.data), "-U", SUPERUSER, "--auth=trust", "-E", "UTF8",
                         "--locale=C.UTF-8", "--no-sync")
            options = " ".join(f"-c {key}={value!r}" if value == "" else f"-c {key}={value}"
                               for key, value in _SETTINGS.items())
            server._tool("pg_ctl", "start", "-w", "-t", "120", "-D", str(server.data), "-l", str(server.log),
                         "-o", f"-k {folder} -p {PORT} {options}")
        except BaseException:
            server.stop()
            raise
        atexit.register(server.stop)
        return server

    def stop(self) -> None:
        """Stop the server at once and remove its folder (again is a no-op)."""
        if self._stopped:
            return
        self._stopped = True
        if _postmaster_pid(self.data) is not None:
            with contextlib.suppress(RuntimeError):
                self._tool("pg_ctl", "stop", "-m", "immediate", "-w", "-D", str(self.data))
        shutil.rmtree(self.folder, ignore_errors=True)

    def admin(self, sql: str) -> None:
        """Run one statement outside a transaction (CREATE/DROP DATABASE) as the superuser."""
        import psycopg

        with psycopg.connect(host=str(self.folder), port=PORT, user=SUPERUSER, dbname="postgres",
                             autocommit=True) as connection:
            connection.execute(sql)  # type: ignore[arg-type]

    def new_database(self, *, template: str | None = TEMPLATE) -> str:
        """A fresh database's URL: a copy of the migrated template, or empty with ``template=None``."""
        with self._lock:
            self._counter += 1
            name = f"t{self._counter}"
        source = f"TEMPLATE {template}" if template else "TEMPLATE template0"
        self.admin(f"CREATE DATABASE {name} {source}")
        return self.url(name)

    def make_template(self) -> None:
        """Create the template database and migrate it to the head revision (once per server)."""
        from selvedge.catalogue.store import migrate
        from sqlalchemy import create_engine

        self.admin(f"CREATE DATABASE {TEMPLATE} TEMPLATE template0")
        engine = create_engine(self.url(TEMPLATE))
        try:
            migrate(engine)
        finally:
            engine.dispose()  # a template must have no connection while it is copied
        self.admin(f"ALTER DATABASE {TEMPLATE} IS_TEMPLATE true")


_server: PgServer | None = None


def pg_server() -> PgServer:
    """This process's server, started (and its template migrated) on first use."""
    global _server
    if _server is None:
        server = PgServer.start()
        try:
            server.make_template()
        except BaseException:
            server.stop()
            raise
        _server = server
    return _server


def stop_pg_server() -> None:
    global _server
    if _server is not None:
        _server.stop()
        _server = None


@dataclass
class Backend:
    """The database a catalogue test runs on: ``sqlite`` (a file in the catalogue folder) or ``postgresql``."""

    name: str
    _urls: dict[Path, str] = field(default_factory=dict)

    @property
    def postgresql(self) -> bool:
        return self.name == "postgresql"

    def url(self, root: Path) -> str:
        """The database URL of the catalogue at ``root``: the same database every time for one root."""
        from selvedge.catalogue.store import default_url

        if not self.postgresql:
            return default_url(root)
        key = Path(root).resolve()
        if key not in self._urls:
            self._urls[key] = pg_server().new_database()
        return self._urls[key]

    def empty_url(self, root: Path) -> str:
        """A database with no schema at all for ``root`` (for tests of migrations from nothing)."""
        if not self.postgresql:
            return self.url(root)
        key = Path(root).resolve()
        self._urls[key] = pg_server().new_database(template=None)
        return self._urls[key]

    def copy(self, source: Path, target: Path) -> Path:
        """A copy of the closed catalogue at ``source`` (its folder, and on PostgreSQL its database) at ``target``."""
        shutil.copytree(source, target)
        if self.postgresql:
            original = make_url(self.url(source)).database
            self._urls[Path(target).resolve()] = pg_server().new_database(template=original)
        return Path(target)

    def open(self, root: Path, **options):
        """``open_catalogue(root, url=...)`` on this backend."""
        from selvedge.catalogue.store import open_catalogue

        return open_catalogue(root, url=self.url(root), **options)

    def cli(self, root: Path) -> list[str]:
        """The ``--database-url`` option of a CLI command over the catalogue at ``root``."""
        return ["--database-url", self.url(root)]


BACKENDS = ("sqlite", "postgresql")


@pytest.fixture(scope="session", params=BACKENDS)
def backend(request) -> Backend:
    """Each catalogue test runs twice: on SQLite and on the worker's throw-away PostgreSQL server."""
    return Backend(request.param)


def pytest_sessionfinish(session, exitstatus) -> None:
    stop_pg_server()


def _on_sigterm(signum, frame) -> None:  # pragma: no cover - a killed run
    stop_pg_server()
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def pytest_configure(config) -> None:
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
        signal.signal(signal.SIGTERM, _on_sigterm)
