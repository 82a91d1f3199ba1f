"""A light HTTP/1.1 load generator on asyncio: open loop at a fixed arrival rate, and closed loop.

One asyncio process, plain ``asyncio.open_connection`` streams and a
minimal HTTP/1.1 client (keep-alive, ``Content-Length`` or chunked bodies),
so the generator costs tens of microseconds of CPU per request instead of
the ~0.5–1 ms of a full client library — it shares the machine's cores with
the server under test.  ``--client httpx`` in run.py switches to
``httpx.AsyncClient`` to cross-check.

Open loop: request *i* is scheduled at ``t0 + s_i`` (Poisson arrivals:
exponential gaps at the given rate, or uniform spacing) regardless of how
earlier requests fare; its latency is measured from that *scheduled* time to
the last byte of the response, so a stalled server or a late generator
counts against the figures instead of silently thinning the load
(coordinated omission).  The lag between the scheduled time and the moment
the request was actually written is recorded too, to show the generator kept up.

Closed loop: N workers, each sending its next request when the previous one
has answered; throughput and latency at each N.
"""

from __future__ import annotations

import asyncio
import os
import resource
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Sample:
    kind: str
    scheduled: float  # loop time the request was due
    sent: float  # loop time it was written to the socket (the call time when it failed before that)
    done: float  # loop time the response was complete (or the error happened)
    status: int  # HTTP status, 0 on a transport error / timeout
    size: int = 0
    error: str = ""

    @property
    def latency(self) -> float:
        return self.done - self.scheduled

    @property
    def service(self) -> float:
        return self.done - self.sent


class HttpError(Exception):
    pass


class Connection:
    """One keep-alive HTTP/1.1 connection."""

    def __init__(self, host: str, port: int) -> None:
        self.host, self.port = host, port
        self.reader: asyncio.StreamReader | None = None
        self.writer: asyncio.StreamWriter | None = None
        self.open = False
        self.sent = 0.0  # loop time the last request was written

    async def connect(self) -> None:
        self.reader, self.writer = await asyncio.open_connection(self.host, self.port, limit=1 << 22)
        self.open = True

    async def get(self, path: str) -> tuple[int, bytes]:
        assert self.writer is not None and self.reader is not None
        self.sent = asyncio.get_running_loop().time()
        self.writer.write(f"GET {path} HTTP/1.1\r\nHost: {self.host}:{self.port}\r\n"
                          "Accept: application/json\r\nUser-Agent: selvedge-bench\r\n\r\n".encode())
        head = await self.reader.readuntil(b"\r\n\r\n")
        lines = head.decode("latin-1").split("\r\n")
        parts = lines[0].split(" ", 2)
        if len(parts) < 2 or not parts[0].startswith("HTTP/1."):
            raise HttpError(f"bad status line {lines[0]!r}")
        status = int(parts[1])
        headers = {}
        for line in lines[1:]:
            if ":" in line:
                key, _, value = line.partition(":")
                headers[key.strip().lower()] = value.strip()
        if "content-length" in headers:
            body = await self.reader.readexactly(int(headers["content-length"]))
        elif "chunked" in headers.get("transfer-encoding", "").lower():
            chunks = []
            while True:
                size_line = await self.reader.readuntil(b"\r\n")
                size = int(size_line.split(b";")[0].strip(), 16)
                if size == 0:
                    await self.reader.readuntil(b"\r\n")  # trailer end (no trailers expected)
                    break
                chunks.append(await self.reader.readexactly(size))
                await self.reader.readexactly(2)
            body = b"".join(chunks)
        elif status in (204, 304) or 100 <= status < 200:
            body = b""
        else:  # body until close
            body = await self.reader.read()
            self.open = False
        if headers.get("connection", "").lower() == "close":
            self.close()
        return status, body

    def close(self) -> None:
        self.open = False
        if self.writer is not None:
            self.writer.close()


class RawClient:
    """A pool of keep-alive connections; a request takes an idle one or opens a new one."""

    name = "raw asyncio HTTP/1.1"

    def __init__(self, host: str, port: int, *, timeout: float = 10.0, max_connections: int = 256) -> None:
        self.host, self.port, self.timeout = host, port, timeout
        self.idle: list[Connection] = []
        self.opened = 0
        self.retries = 0
        self.max_connections = max_connections
        self.slots = asyncio.Semaphore(max_connections)

    async def warm(self, count: int) -> None:
        for _ in range(count - len(self.idle)):
            connection = Connection(self.host, self.port)
            await connection.connect()
            self.opened += 1
            self.idle.append(connection)

    async def get(self, path: str) -> tuple[int, bytes, float]:
        """(status, body, loop time the request was written) — after any wait for a free slot or a connect."""
        async with self.slots:
            # Reuse an idle connection unless the server has closed it meanwhile (uvicorn closes keep-alive
            # connections idle for 5 s); a reused one that fails before any answer is retried once on a
            # fresh connection, as browsers and HTTP libraries do for idempotent requests.
            connection = None
            while self.idle:
                candidate = self.idle.pop()
                if candidate.open and candidate.reader is not None and not candidate.reader.at_eof():
                    connection = candidate
                    break
                candidate.close()
            reused = connection is not None
            for attempt in (0, 1):
                if connection is None:
                    connection = Connection(self.host, self.port)
                    await asyncio.wait_for(connection.connect(), self.timeout)
                    self.opened += 1
                try:
                    status, body = await asyncio.wait_for(connection.get(path), self.timeout)
                except (asyncio.IncompleteReadError, ConnectionResetError, BrokenPipeError) as exc:
                    connection.close()
                    if attempt == 0 and reused:
                        self.retries += 1
                        connection = None
                        continue
                    raise exc
                except BaseException:
                    connection.close()
                    raise
                if connection.open:
                    self.idle.append(connection)
                return status, body, connection.sent
            raise AssertionError("unreachable")

    async def close(self) -> None:
        for connection in self.idle:
            connection.close()
        self.idle.clear()


class HttpxClient:
    """The same interface over httpx.AsyncClient (heavier; for cross-checking the raw client)."""

    name = "httpx.AsyncClient"

    def __init__(self, host: str, port: int, *, timeout: float = 10.0, max_connections: int = 256) -> None:
        import httpx

        self.client = httpx.AsyncClient(base_url=f"http://{host}:{port}", timeout=timeout,
                                        limits=httpx.Limits(max_connections=max_connections,
                                                            max_keepalive_connections=max_connections))
        self.opened = 0

    async def warm(self, count: int) -> None:
        await asyncio.gather(*(self.client.get("/api/samples?per_page=1&facets=false") for _ in range(count)))

    async def get(self, path: str) -> tuple[int, bytes, float]:
        sent = asyncio.get_running_loop().time()  # httpx does not say when it wrote: its call time
        response = await self.client.get(path)
        return response.status_code, response.content, sent

    async def close(self) -> None:
        await self.client.aclose()


def make_client(kind: str, host: str, port: int, **kwargs):
    return HttpxClient(host, port, **kwargs) if kind == "httpx" else RawClient(host, port, **kwargs)


async def _one(client, kind: str, path: str, scheduled: float, out: list[Sample]) -> None:
    loop = asyncio.get_running_loop()
    started = loop.time()
    try:
        status, body, sent = await client.get(path)
        out.append(Sample(kind, scheduled, sent, loop.time(), status, len(body),
                          "" if 200 <= status < 300 else body[:200].decode("utf-8", "replace")))
    except Exception as exc:  # timeouts, resets: an error, still with its latency
        out.append(Sample(kind, scheduled, started, loop.time(), 0, 0, f"{type(exc).__name__}: {exc}"[:200]))


@dataclass
class PhaseResult:
    samples: list[Sample]
    wall_s: float
    client_cpu_s: float
    extra: dict = field(default_factory=dict)


def _cpu_self() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


async def open_loop(client, requests: list[tuple[str, str]], rate: float, *, arrivals: str = "poisson",
                    seed: int = 0) -> PhaseResult:
    """Send ``requests`` at ``rate`` per second on a fixed schedule; latency from the scheduled times."""
    rng = np.random.default_rng(seed)
    n = len(requests)
    if arrivals == "poisson":
        offsets = np.cumsum(rng.exponential(1.0 / rate, n))
    else:
        offsets = np.arange(n) / rate
    loop = asyncio.get_running_loop()
    samples: list[Sample] = []
    tasks = []
    cpu0 = _cpu_self()
    t0 = loop.time() + 0.05
    for (kind, path), offset in zip(requests, offsets, strict=True):
        due = t0 + float(offset)
        delay = due - loop.time()
        if delay > 0:
            await asyncio.sleep(delay)
        tasks.append(asyncio.create_task(_one(client, kind, path, due, samples)))
    await asyncio.gather(*tasks)
    wall = loop.time() - t0
    return PhaseResult(samples, wall, _cpu_self() - cpu0, {"scheduled_s": float(offsets[-1]) if n else 0.0})


async def closed_loop(client, mix, workers: int, duration: float, *, warmup: float = 1.0) -> PhaseResult:
    """``workers`` clients back to back for ``warmup + duration`` s; samples started in the warm-up are dropped."""
    loop = asyncio.get_running_loop()
    start = loop.time()
    measure_from = start + warmup
    end = measure_from + duration
    samples: list[Sample] = []
    cpu_marks: dict[str, float] = {}

    async def worker() -> None:
        while loop.time() < end:
            kind, path = mix.next()
            await _one(client, kind, path, loop.time(), samples)

    async def mark() -> None:
        await asyncio.sleep(max(0.0, measure_from - loop.time()))
        cpu_marks["start"] = _cpu_self()

    marker = asyncio.create_task(mark())
    await asyncio.gather(*(worker() for _ in range(workers)))
    await marker
    finished = loop.time()
    kept = [s for s in samples if s.sent >= measure_from]
    # Throughput over the window: requests that both started and finished inside it, over the window.
    window_end = min(end, finished)
    completed = [s for s in kept if s.done <= window_end]
    return PhaseResult(kept, window_end - measure_from, _cpu_self() - cpu_marks.get("start", _cpu_self()),
                       {"completed_in_window": len(completed), "window_s": window_end - measure_from})


def process_cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a process, its live descendants and its reaped children, from /proc."""
    try:
        fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    ticks = os.sysconf("SC_CLK_TCK")
    # fields[11..14] after the ")" are utime, stime, cutime, cstime (stat fields 14-17)
    total = sum(int(v) for v in fields[11:15]) / ticks
    return total + sum(process_cpu_seconds(child) for child in _children(pid))


def _children(pid: int) -> list[int]:
    try:
        tasks = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return []
    found: list[int] = []
    for task in tasks:
        try:
            found += [int(c) for c in open(f"/proc/{pid}/task/{task}/children").read().split()]
        except OSError:
            pass
    return found


def percentile(values, p: float) -> float:
    """Nearest-rank-interpolated percentile (numpy's linear method); NaN for no values."""
    return float(np.percentile(np.asarray(values, float), p)) if len(values) else float("nan")


def summarise(samples: list[Sample], *, measure: str = "latency") -> dict:
    """Median / p95 / p99 / max (ms), errors and counts, for a list of samples."""
    values = [getattr(s, measure) * 1e3 for s in samples]
    errors = [s for s in samples if not 200 <= s.status < 300]
    return {
        "requests": len(samples),
        "errors": len(errors),
        "error_examples": sorted({f"{s.status} {s.error[:120]}" for s in errors})[:3],
        "median_ms": percentile(values, 50),
        "p95_ms": percentile(values, 95),
        "p99_ms": percentile(values, 99),
        "max_ms": max(values) if values else float("nan"),
        "mean_bytes": float(np.mean([s.size for s in samples])) if samples else 0.0,
    }
