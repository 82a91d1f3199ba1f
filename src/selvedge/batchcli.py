"""``selvedge ingest --scheduler ...``: the batch on Dask, its progress bar and its summary.

The work is :mod:`selvedge.catalogue.batch`'s; this module only shows it.  The exit status is 0
when at least one folder was added or was already there (the summary lists the failed ones and
why), 1 when every folder failed, 2 for a usage error (one line on stderr, as every command).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from selvedge.catalogue import batch
from selvedge.cli import _Activity, console, out
from selvedge.errors import InputError

STATUS_WORDS = {"added": "added", "exists": "already there", "failed": "failed"}


def ingest_batch(folders: list[Path], *, catalogue: Path, database_url: str | None, blob_url: str | None,
                 scheduler: str, workers: int | None, memory_limit: str, name: str | None, metadata: Mapping[str, Any],
                 pixel_size: float | None, method: str | None) -> None:
    from selvedge.catalogue.store import open_catalogue

    if workers is not None and scheduler != batch.LOCAL:
        raise InputError("--workers sizes a local cluster (--scheduler local); a remote scheduler has its own")
    if workers is not None and not 1 <= workers <= 256:
        raise InputError(f"--workers {workers} is out of range; give 1 to 256 processes")
    memory = _memory(memory_limit)
    outcomes: list[batch.CaptureOutcome] = []
    total = [len(folders)]

    def outcome() -> str:
        tally = batch.counts(outcomes)
        rest = total[0] - len(outcomes)
        return (f"{tally['added']} added, {tally['exists']} already there, {tally['failed']} failed, {rest} not "
                "finished (a capture cut short leaves nothing)")

    _Activity.set(f"opening the catalogue {catalogue}", outcome)
    store = open_catalogue(catalogue, url=database_url, blob_url=blob_url)
    client = None
    try:
        options = batch.IngestOptions(name=name, metadata=dict(metadata), pixel_size_mm=pixel_size, method=method)
        with _bar() as bar:
            step = bar.add_task("Fingerprinting", total=len(folders), failed="")
            plan = batch.plan_batch(store, folders, options=options, blob_url=blob_url,
                                    progress=lambda done, _total: bar.update(step, completed=done))
        total[0] = plan.total
        if plan.tasks:
            _Activity.set(f"starting the Dask cluster ({scheduler})", outcome)
            client = batch.connect(scheduler, workers=workers, memory_limit=memory)
            remote = scheduler != batch.LOCAL
            for warning in batch.reach_warnings(store, client, [t.folder for t in plan.tasks]) if remote else []:
                console.print(f"[yellow]warning:[/] {warning}", markup=True, highlight=False)
            _Activity.set(f"ingesting {len(plan.tasks)} capture(s) on {_where(client, scheduler)}", outcome)
        with _bar() as bar:
            step = bar.add_task("Ingesting", total=plan.total, failed="")

            def shown(item: batch.CaptureOutcome) -> None:
                outcomes.append(item)
                failed = batch.counts(outcomes)["failed"]
                bar.update(step, advance=1, failed=f"{failed} failed" if failed else "")
                for warning in item.warnings:
                    console.print(f"[yellow]warning:[/] {Path(item.folder).name}: {warning}", markup=True,
                                  highlight=False)

            if client is not None:
                batch.run_batch(client, plan, on_outcome=shown)
            else:  # nothing to run: every folder was decided by the plan
                for item in [*plan.decided, *(batch.duplicate_outcome(folder, batch.decided_outcome(plan, first))
                                              for folder, first in plan.duplicates)]:
                    shown(item)
        _Activity.set(f"closing the catalogue {catalogue}", outcome)
    finally:
        if client is not None:
            batch.close_client(client)
        store.close()
    _Activity.set("")
    # Not wrapped to 80 columns when written to a file or a pipe: each folder's reason stays on its line.
    table_out = out if out.is_terminal else Console(file=out.file, highlight=False, width=2000)
    table_out.print(summary_table(outcomes))
    tally = batch.counts(outcomes)
    out.print(f"{tally['added']} added, {tally['exists']} already in {catalogue}, {tally['failed']} failed")
    if outcomes and tally["failed"] == len(outcomes):
        raise SystemExit(1)


def summary_table(outcomes: list[batch.CaptureOutcome]) -> Table:
    """One row per folder: what became of it, its sample, and why it failed."""
    table = Table(title=None, show_edge=False, pad_edge=False)
    for column in ("folder", "outcome", "sample"):
        table.add_column(column, no_wrap=True)
    table.add_column("detail", overflow="fold")
    order = {"failed": 0, "added": 1, "exists": 2}
    for item in sorted(outcomes, key=lambda o: (order[o.status], o.folder)):
        detail = (item.reason or "").replace(item.folder + os.sep, "")  # the folder is in the first column
        if item.warnings:
            detail = "; ".join(filter(None, [detail, f"{len(item.warnings)} warning(s)"]))
        table.add_row(Path(item.folder).name, STATUS_WORDS[item.status], item.sample_id or "",
                      f"{item.name}{' — ' + detail if detail else ''}" if item.name else detail)
    return table


def _bar() -> Progress:
    return Progress(
        TextColumn("{task.description:<20}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[failed]}"),
        TimeElapsedColumn(), console=console, transient=False, disable=not console.is_terminal,
    )


def _memory(value: str) -> str | int:
    if value == "auto":
        return value
    from dask.utils import parse_bytes

    try:
        return int(parse_bytes(value))
    except (ValueError, TypeError):
        raise InputError(f"--memory-limit {value!r} is not a size (e.g. 2GB, 1500MiB)") from None


def _where(client, scheduler: str) -> str:
    count = len(client.scheduler_info(n_workers=-1)["workers"])
    return f"{count} local worker(s)" if scheduler == batch.LOCAL else f"{scheduler} ({count} worker(s))"
