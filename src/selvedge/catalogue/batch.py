"""Batch ingest on Dask: many capture folders, one task each, on a ``dask.distributed`` cluster.

::

    catalogue = open_catalogue(root, url=url)          # created and migrated once, by the client
    plan = plan_batch(catalogue, folders)              # fingerprints; what is in already is not submitted
    with connect("local", workers=2) as client:
        outcomes = run_batch(client, plan, on_outcome=print)

A capture is identified by the fingerprint :func:`~selvedge.catalogue.ingest.ingest_capture` stores
as the sample's ``source_digest`` (the SHA-256 of the folder's files, and of the calibration files
it names), so a rerun submits only what is not in the catalogue and reports the rest as already
there.  A task carries paths and URLs only — the catalogue folder, the database URL, the capture
folder — and opens the catalogue itself on the worker: the pixels are read, captured and stored
by the worker, never sent through the client or the scheduler.

What can go wrong, and what the batch does:

* A capture that cannot be ingested (a bad ``capture.toml``, an unreadable image, a solve that
  fails) is a *failed* outcome with the reason; the task returns it, so the batch goes on and
  Dask does not retry what would fail again.
* A worker that dies mid-task (``kill -9``, the nanny's memory limit, a lost host): the scheduler
  runs the task again on another worker, up to ``distributed.scheduler.allowed-failures`` (3)
  deaths, after which it is a failed outcome.  An ingest is idempotent and crash-safe (the
  catalogue's journals, :mod:`selvedge.catalogue.store`): the dead attempt committed nothing or
  everything; its blobs and staging folder are collected by the next open of the catalogue on any
  process, and the second attempt finds the sample if the first had committed it.
* Any other error in a task (the database unreachable for a moment) is raised to Dask, which
  retries the task :data:`RETRIES` times before it is a failed outcome.
"""

from __future__ import annotations

import ipaddress
import os
import socket
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from selvedge.errors import InputError

if TYPE_CHECKING:
    from distributed import Client

    from selvedge.catalogue.store import Catalogue

Status = Literal["added", "exists", "failed"]
OnOutcome = Callable[["CaptureOutcome"], None]

#: ``--scheduler`` value that starts a cluster of worker processes on this machine.
LOCAL = "local"
#: Where a scheduler's address is taken from when none is given (as Dask's own clients do).
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
#: Retries of a task that raised (not a capture's own failure, which is an outcome).
RETRIES = 2
#: Peak resident memory (MiB) of one ``selvedge ingest`` process by image side (8 lights, 16-bit RGB PNG),
#: measured with ``/usr/bin/time -v`` (bench/ingest/results.md).  A worker needs this plus its own ~150 MiB,
#: under the 80% of ``memory_limit`` at which Dask pauses a worker: 0.6 GB for 512² (a worker's peak over
#: 40 captures was 371–414 MiB), 2 GB for 2048².
INGEST_PEAK_MIB = {512: 250, 2048: 1034}
#: The Dask setting that would start workers with a malloc trim threshold (see :func:`connect`).
TRIM_CONFIG = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"
#: File systems that another host can mount: a catalogue folder on one is reachable from remote workers.
NETWORK_FILESYSTEMS = frozenset({"nfs", "nfs4", "cifs", "smb3", "smbfs", "ceph", "glusterfs", "lustre", "gpfs",
                                 "beegfs", "fuse.sshfs", "fuse.s3fs", "fuse.juicefs", "fuse.cephfs", "9p"})


@dataclass(frozen=True)
class IngestOptions:
    """What every capture of a batch is ingested with (as ``selvedge ingest``'s options)."""

    name: str | None = None
    metadata: Mapping[str, Any] = field(default_factory=dict)
    pixel_size_mm: float | None = None
    method: str | None = None


@dataclass(frozen=True)
class CaptureTask:
    """One capture to ingest, as it goes over the wire: paths and URLs, never pixels."""

    folder: str
    digest: str
    root: str
    url: str
    options: IngestOptions = field(default_factory=IngestOptions)
    #: The blob store's URL (None: the catalogue folder's own); its credentials come from the worker's
    #: environment (``AWS_*``), never over the wire.
    blob_url: str | None = None


@dataclass(frozen=True)
class CaptureOutcome:
    """What became of one folder: ``added``, ``exists`` (already there) or ``failed`` with the reason."""

    folder: str
    status: Status
    sample_id: str | None = None
    name: str | None = None
    reason: str | None = None
    warnings: tuple[str, ...] = ()
    #: Where the task ran (``host:pid``); None when the plan decided without a task.
    worker: str | None = None


@dataclass
class BatchPlan:
    """The tasks to submit, and the folders decided without one (already there, or failing to read)."""

    tasks: list[CaptureTask]
    decided: list[CaptureOutcome]
    #: Folders with the same fingerprint as a task's folder: (folder, the task's folder).
    duplicates: list[tuple[str, str]] = field(default_factory=list)

    @property
    def total(self) -> int:
        return len(self.tasks) + len(self.decided) + len(self.duplicates)


def fingerprint(folder: Path) -> str:
    """The capture's content fingerprint, as its sample's ``source_digest`` (raises for a bad folder)."""
    from selvedge.capture.formats import read_capture_folder
    from selvedge.catalogue.ingest import capture_digest

    return capture_digest(read_capture_folder(folder, outside_files=True), folder)


def plan_batch(catalogue: Catalogue, folders: Iterable[Path], *, options: IngestOptions | None = None,
               blob_url: str | None = None, progress: Callable[[int, int], None] | None = None) -> BatchPlan:
    """One task per capture not yet in ``catalogue``; the others decided now.

    A folder whose capture is in already is ``exists``; one that cannot be read (no capture there,
    a bad ``capture.toml``) is ``failed``; a folder with the same content as an earlier one of the
    batch is not captured twice (its outcome follows the earlier one's).  Paths are made absolute,
    so a worker started elsewhere finds them; the catalogue must be open (created and migrated)
    before workers open it, at ``blob_url`` (as it was opened).  ``progress(done, total)`` is called after
    each folder.
    """
    from selvedge.catalogue.ingest import find_ingested

    options = options or IngestOptions()
    root, url = str(Path(catalogue.root).resolve()), absolute_url(catalogue.url)
    plan = BatchPlan([], [])
    first: dict[str, str] = {}
    folders = list(folders)
    for done, given in enumerate(folders, start=1):
        if progress is not None:
            progress(done - 1, len(folders))
        folder = str(Path(given).resolve())
        try:
            digest = fingerprint(Path(folder))
        except Exception as exc:  # a capture's own failure: reported, the batch goes on
            plan.decided.append(CaptureOutcome(folder, "failed", reason=failure_reason(exc)))
            continue
        if digest in first:
            plan.duplicates.append((folder, first[digest]))
            continue
        first[digest] = folder
        existing = find_ingested(catalogue, digest=digest)
        if existing is not None:
            plan.decided.append(CaptureOutcome(folder, "exists", existing.sample_id, existing.name))
        else:
            plan.tasks.append(CaptureTask(folder, digest, root, url, options, blob_url))
    if progress is not None:
        progress(len(folders), len(folders))
    return plan


def absolute_url(url: str) -> str:
    """``url`` with a relative SQLite path made absolute (a worker's working folder is not ours)."""
    from sqlalchemy.engine import make_url

    parsed = make_url(url)
    database = parsed.database
    if parsed.get_backend_name() != "sqlite" or not database or database == ":memory:" or database.startswith("file:"):
        return url
    if Path(database).is_absolute():
        return url
    return parsed.set(database=str(Path(database).resolve())).render_as_string(hide_password=False)


def ingest_task(task: CaptureTask) -> CaptureOutcome:
    """Ingest one capture on a worker: open the catalogue, ingest, close; a small outcome back.

    A capture's own failure is returned as an outcome; an error of the catalogue itself (its
    database unreachable) is raised, for Dask to retry the task.
    """
    from selvedge.catalogue.ingest import ingest_capture
    from selvedge.catalogue.store import open_catalogue

    pin_threads()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        catalogue = open_catalogue(Path(task.root), url=task.url, blob_url=task.blob_url, create=False)
    except InputError as exc:  # no catalogue folder on this worker's host
        return CaptureOutcome(task.folder, "failed", reason=failure_reason(exc), worker=worker)
    try:
        options = task.options
        result = ingest_capture(
            catalogue, Path(task.folder), name=options.name, metadata=options.metadata,
            pixel_size_mm=options.pixel_size_mm, method=options.method, outside_files=True,
        )
    except CAPTURE_ERRORS as exc:
        return CaptureOutcome(task.folder, "failed", reason=failure_reason(exc), worker=worker)
    finally:
        catalogue.close()
    return CaptureOutcome(task.folder, "added" if result.created else "exists", result.sample_id, result.name,
                          warnings=tuple(result.warnings), worker=worker)


#: A capture's own failures: bad input or a solve that cannot be made (retrying would fail again).
CAPTURE_ERRORS: tuple[type[BaseException], ...] = (ValueError, OSError, ArithmeticError, np.linalg.LinAlgError,
                                                   MemoryError)


def pin_threads() -> None:
    """One thread for OpenCV and the BLAS in this process: a worker's parallelism is its task slots."""
    import cv2
    from threadpoolctl import threadpool_limits

    cv2.setNumThreads(1)
    threadpool_limits(1)


def failure_reason(exc: BaseException) -> str:
    """One line saying why a capture failed (the words a CLI error would use)."""
    from distributed import KilledWorker

    if isinstance(exc, KilledWorker):
        return "every worker that ran it died (out of memory? see the workers' logs)"
    if isinstance(exc, OSError) and not isinstance(exc, InputError):
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return f"{where}{exc.strerror or exc}"
    if isinstance(exc, (ValueError, ArithmeticError)):
        return str(exc) or type(exc).__name__
    if isinstance(exc, MemoryError):
        return "out of memory; give the workers more memory (--memory-limit) or fewer at once"
    return f"{type(exc).__name__}: {exc}"


def run_batch(client: Client, plan: BatchPlan, *, on_outcome: OnOutcome | None = None) -> list[CaptureOutcome]:
    """Run the plan's tasks on ``client``'s cluster; every folder's outcome, in the order they end.

    ``on_outcome`` is called with each outcome as it is known (the plan's own decisions first).
    A task's failure never stops the batch.  Cancelled (an interruption), the tasks not yet
    started are dropped; those running finish or are killed, either way leaving the catalogue whole.
    """
    from distributed import as_completed

    outcomes: list[CaptureOutcome] = []

    def record(outcome: CaptureOutcome) -> None:
        outcomes.append(outcome)
        if on_outcome is not None:
            on_outcome(outcome)

    for outcome in plan.decided:
        record(outcome)
    by_key = {}
    futures = []
    for task in plan.tasks:
        key = f"ingest-{Path(task.folder).name[:40]}-{task.digest[:12]}-{uuid.uuid4().hex[:8]}"
        future = client.submit(ingest_task, task, key=key, retries=RETRIES, pure=False)
        by_key[future.key] = task
        futures.append(future)
    ended: dict[str, CaptureOutcome] = {}
    try:
        for future in as_completed(futures):
            task = by_key[future.key]
            outcome = _outcome(future, task)
            ended[task.folder] = outcome
            record(outcome)
            future.release()
    finally:
        client.cancel([future for future in futures if not future.done()])
    for folder, original in plan.duplicates:
        record(duplicate_outcome(folder, ended.get(original) or decided_outcome(plan, original)))
    return outcomes


def _outcome(future, task: CaptureTask) -> CaptureOutcome:
    if future.status == "finished":
        return future.result()
    if future.status == "cancelled":
        return CaptureOutcome(task.folder, "failed", reason="cancelled")
    return CaptureOutcome(task.folder, "failed", reason=failure_reason(future.exception()))


def decided_outcome(plan: BatchPlan, folder: str) -> CaptureOutcome | None:
    return next((outcome for outcome in plan.decided if outcome.folder == folder), None)


def duplicate_outcome(folder: str, original: CaptureOutcome | None) -> CaptureOutcome:
    """A folder with the same content as ``original``'s: the same sample, already there once it is added."""
    if original is None or original.status == "failed":
        reason = original.reason if original is not None else "not ingested"
        return CaptureOutcome(folder, "failed", reason=f"same capture as {original.folder if original else '?'}: "
                                                           f"{reason}")
    return CaptureOutcome(folder, "exists", original.sample_id, original.name,
                          reason=f"same capture as {Path(original.folder).name}")


def counts(outcomes: Sequence[CaptureOutcome]) -> dict[Status, int]:
    """How many folders were added, already there, failed."""
    tally: dict[Status, int] = {"added": 0, "exists": 0, "failed": 0}
    for outcome in outcomes:
        tally[outcome.status] += 1
    return tally


def scheduler_address(given: str | None) -> str | None:
    """The scheduler to use: ``given``, else :data:`SCHEDULER_ENV`, else None (no cluster)."""
    return given or os.environ.get(SCHEDULER_ENV) or None


def connect(scheduler: str, *, workers: int | None = None, memory_limit: str | int = "auto",
            quiet: bool = True) -> Client:
    """A client on ``scheduler``: :data:`LOCAL` starts a cluster here, otherwise an address to connect to.

    A local cluster has ``workers`` worker processes (default the cores), one thread each, each
    under ``memory_limit`` (Dask's ``auto``: the machine's memory shared equally; see
    :data:`INGEST_PEAK_MIB` for what one ingest needs).  Closing the client closes a cluster it started.
    """
    import logging

    import dask
    from distributed import Client, LocalCluster

    if scheduler != LOCAL:
        if workers is not None:
            raise InputError("--workers sizes a local cluster; a remote scheduler has its own workers")
        try:
            return Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    count = workers if workers is not None else (os.cpu_count() or 1)
    if count < 1:
        raise InputError(f"--workers {count}: give at least one worker")
    # Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536 (to hand freed memory back at once); for
    # an ingest, whose arrays are many and large, that makes every allocation a fresh mmap and triples the
    # CPU a capture costs (6.2 s against 2.2 s at 512²).  Unset, glibc's own adaptive threshold applies.
    with dask.config.set({TRIM_CONFIG: None}):
        cluster = LocalCluster(
            n_workers=count, threads_per_worker=1, processes=True, memory_limit=memory_limit,
            dashboard_address=":0", silence_logs=logging.CRITICAL if quiet else logging.WARNING,
        )
    client = Client(cluster)
    client._selvedge_cluster = cluster  # type: ignore[attr-defined]  # closed with the client (close_client)
    return client


def close_client(client: Client) -> None:
    """Close ``client`` and the local cluster :func:`connect` started for it, if any."""
    cluster = getattr(client, "_selvedge_cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def reach_warnings(catalogue: Catalogue, client: Client, folders: Sequence[str]) -> list[str]:
    """Why workers on other hosts may not reach the catalogue or the captures (empty when they can).

    Workers on this machine reach everything; workers elsewhere need a database server (not
    SQLite in a local folder) and a catalogue folder and captures on a file system they mount too.
    """
    remote = sorted({host for host in _worker_hosts(client) if not _is_this_host(host)})
    if not remote:
        return []
    where = f"workers on {', '.join(remote[:3])}{' …' if len(remote) > 3 else ''}"
    found = []
    url = catalogue.engine.url
    if url.get_backend_name() == "sqlite":
        found.append(f"the catalogue's database is SQLite in a file: {where} cannot share it (not safely even on a "
                     "network file system); use --database-url postgresql+psycopg://HOST/DB")
    elif not url.host or _is_this_host(url.host):
        found.append(f"the database URL names this machine ({url.host or 'a local socket'}): {where} would "
                     "connect to their own; give a host name they reach")
    if catalogue.blobs.kind == "folder" and not on_network_filesystem(Path(catalogue.blobs.location)):
        found.append(f"the catalogue's blobs ({catalogue.blobs.location}) are on this machine's local disk: {where} cannot "
                     "reach them (use a shared file system mounted at the same path, or an object store)")
    local = [folder for folder in folders if not on_network_filesystem(Path(folder))]
    if local:
        found.append(f"{len(local)} capture folder(s) are on this machine's local disk: {where} cannot read them")
    return found


def _worker_hosts(client: Client) -> set[str]:
    from distributed.comm import get_address_host

    return {get_address_host(address) for address in client.scheduler_info(n_workers=-1)["workers"]}


def _is_this_host(host: str) -> bool:
    try:
        if ipaddress.ip_address(host).is_loopback:
            return True
    except ValueError:
        pass
    names = {socket.gethostname(), socket.getfqdn(), "localhost"}
    if host in names:
        return True
    try:
        addresses = {info[4][0] for info in socket.getaddrinfo(socket.gethostname(), None)}
    except OSError:
        addresses = set()
    return host in addresses or host == _outbound_address()


def _outbound_address() -> str | None:
    """The address this machine's other hosts see (of the default route's interface)."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            probe.connect(("192.0.2.1", 9))  # TEST-NET-1: no packet is sent by a UDP connect
            return str(probe.getsockname()[0])
    except OSError:
        return None


def on_network_filesystem(path: Path) -> bool:
    """Whether ``path`` lies on a file system other hosts can mount (NFS, SMB, Ceph, ...), from /proc/mounts."""
    try:
        mounts = Path("/proc/mounts").read_text().splitlines()
    except OSError:
        return False
    target = str(Path(path).resolve())
    best, kind = "", ""
    for line in mounts:
        parts = line.split()
        if len(parts) < 3:
            continue
        point = parts[1].replace("\\040", " ")
        inside = target == point or target.startswith(point.rstrip("/") + "/")
        if inside and len(point) > len(best):
            best, kind = point, parts[2]
    return kind in NETWORK_FILESYSTEMS
