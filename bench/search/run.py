"""Search benchmark: ``GET /api/samples`` under an independent open-loop load, against ``GET /api/health``.

What the issue asks, on the 10,000-sample catalogue of bench/catalogue/seed.py:

* queries drawn from a pool of at least 10,000 distinct search requests made
  from the catalogue's own vocabulary (bench/search/pool.py), so result
  caches do not carry the load;
* **cold start**: a fresh ``selvedge serve``, and as soon as ``/api/health``
  answers, search at 100 requests/s for 20 s — p50/p95/p99/max on their own
  (target p95 < 50 ms), also per time window;
* **steady**: search at 100/s and ``/api/health`` at 100/s for 60 s each, in
  alternating 10 s blocks on the same server (``--steady mixed``: one stream
  of both at 200/s instead) — search p95 < 20 ms and within 2x of health's p95;
* **writes**: search at 100/s while one ``PATCH /api/samples/{id}`` per second
  (tags or name, with a write token) changes the catalogue — search latency
  during the burst, by time since the last write, and how many writes succeeded;
* CPU of the server and of the generator per phase, the machine, and (with
  py-spy) where the server's time goes, on a separately started server.

The load generator is vegeta (``make bench-tools`` builds it into
``.tools/bin``), not our own Python client.  The server is the real CLI,
``selvedge serve --catalogue COPY --port N`` on 127.0.0.1, over a copy of the
seeded catalogue (the writes change it; the cached catalogue is never
touched).  Results go to stdout, ``bench/search/results.md`` and
``bench/search/results.json``; scratch files (targets, vegeta's results,
server logs, profiles) to ``bench/out/search/``.  Exit status 0 when every
target is met, 1 when one is missed, 2 when the benchmark cannot run.

Usage::

    make bench-tools && .venv/bin/python bench/search/run.py          # full (~6 min, plus seeding once)
    .venv/bin/python bench/search/run.py --quick                      # short phases (~1.5 min): a smoke run
    .venv/bin/python bench/search/run.py --no-profile --steady mixed
"""

from __future__ import annotations

import argparse
import http.client
import importlib.util
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCH = HERE.parent
REPO = BENCH.parent
sys.path.insert(0, str(HERE))
sys.path.insert(1, str(BENCH))

import hotspots  # noqa: E402
import pool as request_pool  # noqa: E402
import stats  # noqa: E402
import vegeta  # noqa: E402
from machine import (  # noqa: E402
    free_port,
    host_info,
    own_cpu_seconds,
    package_versions,
    source_hash,
    wakeup_jitter,
    write_results,
)

VENV_BIN = Path(sys.executable).parent
SELVEDGE = VENV_BIN / "selvedge"

RATE = 100.0
COLD_P95_MS = 50.0
STEADY_P95_MS = 20.0
RATIO_MAX = 2.0
BLOCK_S = 10.0
COLD_WINDOWS = [0, 1, 2, 5, 10, 20]
#: Exceptions each stopped server logged (by log name), for the report.
SERVER_ERRORS: dict[str, dict[str, int]] = {}


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def load_seed():
    """bench/catalogue/seed.py as a module (its ensure_catalogue), without putting bench/catalogue on sys.path."""
    spec = importlib.util.spec_from_file_location("catalogue_seed", BENCH / "catalogue" / "seed.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # seed.py hashes its own source through sys.modules
    spec.loader.exec_module(module)
    return module


# --------------------------------------------------------------------------- machine and CPU




def machine_info() -> dict:
    info = host_info()
    info["sqlite"] = sqlite3.sqlite_version
    info["versions"] = package_versions(("fastapi", "starlette", "uvicorn", "uvloop", "httptools", "h11", "pydantic",
                                         "pydantic-core", "sqlalchemy", "numpy", "anyio", "py-spy"))
    info["wakeup_jitter"] = wakeup_jitter()
    return info


def _cpu_stat() -> tuple[float, float]:
    """(busy, steal) CPU seconds of the whole machine since boot, from /proc/stat."""
    try:
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return 0.0, 0.0
    user, nice, system, _idle, _iowait, irq, softirq, steal = (fields + [0] * 8)[:8]
    tick = os.sysconf("SC_CLK_TCK")
    return (user + nice + system + irq + softirq) / tick, steal / tick


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        current = todo.pop()
        try:
            for task in Path(f"/proc/{current}/task").iterdir():
                children = (task / "children").read_text().split()
                out += [int(c) for c in children]
                todo += [int(c) for c in children]
        except OSError:
            continue
    return out


def process_cpu(pid: int) -> float:
    """User + system CPU seconds of ``pid`` and its live descendants."""
    total = 0.0
    tick = os.sysconf("SC_CLK_TCK")
    for p in [pid, *_descendants(pid)]:
        try:
            rest = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(rest[11]) + int(rest[12])) / tick
        except (OSError, IndexError, ValueError):
            continue
    return total


class CpuWindow:
    """CPU of the server, of the generator (vegeta, from its rusage), of this harness and of everything else."""

    def __init__(self, server_pid: int) -> None:
        self.pid = server_pid
        self.wall = time.perf_counter()
        self.busy, self.steal = _cpu_stat()
        self.server = process_cpu(server_pid)
        self.own = own_cpu_seconds()

    def stop(self, generator_cpu_s: float) -> dict:
        wall = time.perf_counter() - self.wall
        busy, steal = _cpu_stat()
        server = process_cpu(self.pid) - self.server
        own = own_cpu_seconds() - self.own
        busy -= self.busy
        other = max(0.0, busy - server - own - generator_cpu_s)
        return {"wall_s": round(wall, 3), "server_cores": server / wall, "generator_cores": generator_cpu_s / wall,
                "harness_cores": own / wall, "other_cores": other / wall,
                "steal_cores": (steal - self.steal) / wall, "server_cpu_s": server,
                "generator_cpu_s": generator_cpu_s}


def wait_quiet(max_s: float, *, threshold_cores: float = 0.25, quiet_s: int = 3, exclude_pid: int | None = None) -> dict:
    """Wait (up to ``max_s``) until the machine's other processes use under ``threshold_cores`` for ``quiet_s``
    consecutive seconds: on a shared VM, someone else's test run should not land in a phase."""
    started = time.perf_counter()
    streak, last = 0, float("nan")
    while True:
        busy0, _ = _cpu_stat()
        own0 = own_cpu_seconds() + (process_cpu(exclude_pid) if exclude_pid else 0.0)
        time.sleep(1.0)
        busy1, _ = _cpu_stat()
        own1 = own_cpu_seconds() + (process_cpu(exclude_pid) if exclude_pid else 0.0)
        last = max(0.0, (busy1 - busy0) - (own1 - own0))
        streak = streak + 1 if last < threshold_cores else 0
        waited = time.perf_counter() - started
        if streak >= quiet_s or waited >= max_s:
            return {"waited_s": round(waited, 1), "quiet": streak >= quiet_s, "other_cores_last_s": round(last, 2)}


# --------------------------------------------------------------------------- server


class Server:
    """``selvedge serve`` (or the gc-probe wrapper around the same CLI) in a subprocess, stopped by its own pid."""

    def __init__(self, catalogue: Path, out: Path, name: str, *, gc_log: Path | None = None) -> None:
        self.port = free_port()
        args = ["serve", "--catalogue", str(catalogue), "--port", str(self.port)]
        if gc_log is None:
            self.command = [str(SELVEDGE), *args]
        else:
            self.command = [sys.executable, "-c", hotspots.GC_PROBE, str(gc_log), *args]
        self.log_path = out / f"serve-{name}.log"
        self.handle = open(self.log_path, "w")
        self.started = time.time()
        self.process = subprocess.Popen(self.command, stdout=self.handle, stderr=subprocess.STDOUT, cwd=REPO)
        self.pid = self.process.pid
        self.ready_at: float | None = None

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def wait_ready(self, timeout: float = 120.0) -> float:
        """Poll ``/api/health`` every 20 ms until it answers 200; returns seconds since the process started."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"server exited with {self.process.returncode}: "
                                   f"{self.log_path.read_text(errors='replace')[-2000:]}")
            try:
                connection = http.client.HTTPConnection("127.0.0.1", self.port, timeout=2)
                connection.request("GET", "/api/health")
                response = connection.getresponse()
                response.read()
                connection.close()
                if response.status == 200:
                    self.ready_at = time.time()
                    return self.ready_at - self.started
            except OSError:
                pass
            time.sleep(0.02)
        raise RuntimeError(f"server not ready after {timeout:.0f} s: {self.log_path.read_text()[-2000:]}")

    def errors(self) -> dict[str, int]:
        """The exceptions the server logged (last line of each traceback), counted."""
        counts: dict[str, int] = {}
        lines = self.log_path.read_text(errors="replace").splitlines() if self.log_path.is_file() else []
        for k, line in enumerate(lines):
            if line.startswith("Traceback"):
                end = next((j for j in range(k + 1, len(lines)) if lines[j] and not lines[j].startswith(" ")), None)
                if end is not None:
                    counts[lines[end][:200]] = counts.get(lines[end][:200], 0) + 1
        return counts

    def stop(self) -> str:
        """Stop the server; returns the tail of its log when it logged a traceback, else ''."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(5)
        self.handle.close()
        text = self.log_path.read_text(errors="replace")
        errors = self.errors()
        if errors:
            SERVER_ERRORS[self.log_path.stem.removeprefix("serve-")] = errors
        return text[-1500:] if "Traceback" in text else ""


def copy_catalogue(source: Path, target: Path) -> None:
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(source, target)


def create_token(catalogue: Path) -> str:
    done = subprocess.run([str(SELVEDGE), "token", "create", "--name", "search-bench", "--catalogue", str(catalogue)],
                          capture_output=True, text=True)
    lines = [line.strip() for line in done.stdout.splitlines() if line.strip()]
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"selvedge token create failed ({done.returncode}): {(done.stderr or done.stdout)[-500:]}")
    return lines[-1]


# --------------------------------------------------------------------------- the run


class Run:
    """Everything one benchmark run shares: options, the pool, the vegeta binary, scratch folder, results."""

    def __init__(self, args, pool: request_pool.Pool, binary: Path, out: Path, results: dict) -> None:
        self.args, self.pool, self.binary, self.out, self.results = args, pool, binary, out, results
        self.kind_by_path = {r.path: r.kind for r in pool.requests}
        self.cursor = 0
        self.wrapped = False
        self.used: list[request_pool.Request] = []
        self.recorded: list[tuple[str, list[vegeta.Hit]]] = []

    def quiet(self, server_pid: int | None = None) -> dict | None:
        """Wait for the machine to be quiet before a phase (``--quiet-wait``), and say how long it took."""
        if self.args.quiet_wait <= 0:
            return None
        found = wait_quiet(self.args.quiet_wait, exclude_pid=server_pid)
        log(f"  waited {found['waited_s']:.0f} s for a quiet machine: "
            + ("quiet" if found["quiet"] else f"still busy ({found['other_cores_last_s']:.2f} cores of others)"))
        if not found["quiet"]:
            self.results["notes"].append(f"the machine was not quiet after waiting {found['waited_s']:.0f} s before a "
                                         f"phase ({found['other_cores_last_s']:.2f} cores used by others)")
        return found

    def kind_of(self, url: str) -> str:
        path = "/" + url.split("://", 1)[-1].split("/", 1)[-1] if "://" in url else url
        if path.startswith("/api/health"):
            return "health"
        return self.kind_by_path.get(path, "write" if "/api/samples/" in path else "other")

    def take(self, count: int) -> list[request_pool.Request]:
        """The next ``count`` requests of the pool (wrapping around, noted, when it runs out)."""
        out = []
        requests = self.pool.requests
        while len(out) < count:
            if self.cursor >= len(requests):
                self.cursor = 0
                self.wrapped = True
            chunk = requests[self.cursor:self.cursor + count - len(out)]
            self.cursor += len(chunk)
            out += chunk
        self.used += out
        return out

    def attack(self, name: str, server: Server, paths: list[str], rate: float, duration: float) -> vegeta.Attack:
        targets = self.out / f"targets-{name}.txt"
        request_pool.write_targets(targets, server.base, paths)
        return vegeta.Attack(self.binary, targets, rate=rate, duration=duration, output=self.out / f"{name}.bin",
                             name=name, timeout=self.args.timeout)

    def hits(self, attack: vegeta.Attack) -> list[vegeta.Hit]:
        hits = vegeta.read_results(self.binary, attack.output, rate=attack.rate, kind_of=self.kind_of)
        self.recorded.append((attack.name, hits))
        return hits

    def write_requests(self, path: Path) -> None:
        """Every request of the run, one CSV line each: the per-request record behind every figure."""
        import csv

        with open(path, "w", newline="") as handle:
            out = csv.writer(handle)
            out.writerow(["attack", "kind", "seq", "scheduled_unix_ns", "sent_unix_ns", "latency_ms", "from_send_ms",
                          "code", "error", "index_generation", "method", "url"])
            for name, hits in self.recorded:
                for h in hits:
                    out.writerow([name, h.kind, h.seq, h.scheduled_ns, h.sent_ns, f"{h.latency_ms:.3f}",
                                  f"{h.vegeta_ms:.3f}", h.code, h.error, h.headers.get("selvedge-index-generation", ""),
                                  h.method, h.url])

    def search_paths(self, rate: float, duration: float) -> list[str]:
        return [r.path for r in self.take(int(rate * duration) + int(rate))]


def preflight(run: Run, catalogue: Path) -> dict:
    """On a server of its own: every kind's first requests and /api/health answer 200 with a {data, meta} envelope.

    Also counts each kind's share of empty results and its unloaded time (one client, sequential,
    Python's http.client: a rough figure, not the benchmark's)."""
    server = Server(catalogue, run.out, "preflight")
    failures: list[dict] = []
    kinds: dict[str, dict] = {}
    try:
        server.wait_ready()
        connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
        chosen: dict[str, list[request_pool.Request]] = {}
        for r in run.pool.requests:
            if len(chosen.setdefault(r.kind, [])) < run.args.preflight_per_kind:
                chosen[r.kind].append(r)
        for kind, requests in sorted(chosen.items()):
            times, empty = [], 0
            for r in requests:
                if len(failures) >= 20:
                    break
                t0 = time.perf_counter()
                try:
                    connection.request("GET", r.path, headers={"Accept": "application/json"})
                    response = connection.getresponse()
                    body = response.read()
                except (OSError, http.client.HTTPException) as exc:  # the server closed or died
                    connection.close()
                    connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
                    failures.append({"kind": kind, "path": r.path, "status": 0, "body": f"{type(exc).__name__}: {exc}"})
                    if server.process.poll() is not None:
                        failures[-1]["body"] += " (the server exited)"
                        break
                    continue
                times.append((time.perf_counter() - t0) * 1e3)
                if response.status != 200:
                    failures.append({"kind": kind, "path": r.path, "status": response.status,
                                     "body": body[:300].decode(errors="replace")})
                    continue
                payload = json.loads(body)
                if "data" not in payload or "meta" not in payload:
                    failures.append({"kind": kind, "path": r.path, "status": 200, "body": "not a {data, meta} envelope"})
                    continue
                empty += payload["meta"].get("total") == 0
            kinds[kind] = {"checked": len(requests), "empty_percent": round(100.0 * empty / max(1, len(requests)), 1),
                           "unloaded_median_ms": round(stats.percentile(times[1:] or times, 50), 2),
                           "unloaded_p90_ms": round(stats.percentile(times[1:] or times, 90), 2)}
        times: list[float] = []
        health = None
        for _ in range(run.args.preflight_per_kind if not failures else 0):
            t0 = time.perf_counter()
            connection.request("GET", "/api/health")
            response = connection.getresponse()
            response.read()
            times.append((time.perf_counter() - t0) * 1e3)
            if response.status != 200:
                failures.append({"kind": "health", "path": "/api/health", "status": response.status})
                break
        if times:
            health = {"checked": len(times), "unloaded_median_ms": round(stats.percentile(times[1:] or times, 50), 2),
                      "unloaded_p90_ms": round(stats.percentile(times[1:] or times, 90), 2)}
        connection.close()
    finally:
        tail = server.stop()
    if tail:
        run.results["notes"].append(f"the preflight server logged a traceback: {tail[-300:]}")
        for f in failures:
            f.setdefault("server_log", tail[-600:])
    return {"kinds": kinds, "health": health, "failures": failures}


def phase_cold(run: Run, catalogue: Path, index: int) -> tuple[dict, Server]:
    """A fresh server; as soon as /api/health answers, search at the rate for the cold duration."""
    server = Server(catalogue, run.out, f"cold-{index}")
    try:
        return _cold(run, server, index)
    except BaseException:
        server.stop()
        raise


def _cold(run: Run, server: Server, index: int) -> tuple[dict, Server]:
    args = run.args
    ready_s = server.wait_ready()
    cpu = CpuWindow(server.pid)
    attack = run.attack(f"cold-{index}", server, run.search_paths(args.rate, args.cold_duration), args.rate,
                        args.cold_duration)
    generator = attack.wait()
    window = cpu.stop(generator)
    hits = run.hits(attack)
    window["server_cpu_ms_per_request"] = window["server_cpu_s"] * 1e3 / max(1, len(hits))
    first_scheduled = min(h.scheduled_ns for h in hits)
    origin = first_scheduled - int(1e9 / args.rate)  # the attack's start
    result = {
        "index": index, "server_ready_s": ready_s,
        "first_request_after_health_ms": (first_scheduled / 1e9 - server.ready_at) * 1e3,
        "duration_s": args.cold_duration, "rate": args.rate, "cpu": window,
        "all": stats.summarise(hits),
        "windows": stats.windows(hits, [w for w in COLD_WINDOWS if w < args.cold_duration] + [args.cold_duration],
                                 origin_ns=origin),
        "by_kind": stats.by_kind(hits), "slowest": stats.slowest(hits, 12, origin_ns=origin),
        "stalls": stats.clusters(hits, COLD_P95_MS), "distinct": _distinct(hits),
    }
    a = result["all"]
    log(f"  cold start {index}: ready in {ready_s:.2f} s; p50 {a['p50_ms']:.1f} ms, p95 {a['p95_ms']:.1f} ms, "
        f"p99 {a['p99_ms']:.1f} ms, max {a['max_ms']:.1f} ms, errors {a['errors']}; server "
        f"{window['server_cores']:.2f} cores, vegeta {window['generator_cores']:.2f}")
    return result, server


def _distinct(hits: list[vegeta.Hit]) -> dict:
    paths = [h.url for h in hits]
    return {"requests": len(paths), "distinct": len(set(paths))}


def phase_steady(run: Run, server: Server) -> dict:
    args = run.args
    if args.steady == "mixed":
        paths = run.search_paths(args.rate, args.steady_duration)
        mixed = [p for search in paths for p in (search, "/api/health")]
        cpu = CpuWindow(server.pid)
        attack = run.attack("steady-mixed", server, mixed, 2 * args.rate, args.steady_duration)
        generator = attack.wait()
        window = cpu.stop(generator)
        hits = run.hits(attack)
        search = [h for h in hits if h.kind != "health"]
        health = [h for h in hits if h.kind == "health"]
        blocks: list[dict] = []
        cpu_by_kind = {"mixed": window}
    else:
        blocks_per_kind = max(1, int(round(args.steady_duration / args.block)))
        search, health, blocks = [], [], []
        generator_s = {"search": 0.0, "health": 0.0}
        server_s = {"search": 0.0, "health": 0.0}
        wall_s = {"search": 0.0, "health": 0.0}
        pending = []
        for block in range(blocks_per_kind):
            for kind in ("search", "health"):
                name = f"steady-{block + 1:02d}-{kind}"
                paths = run.search_paths(args.rate, args.block) if kind == "search" else ["/api/health"]
                cpu = CpuWindow(server.pid)
                attack = run.attack(name, server, paths, args.rate, args.block)
                generator = attack.wait()
                window = cpu.stop(generator)
                generator_s[kind] += generator
                server_s[kind] += window["server_cpu_s"]
                wall_s[kind] += window["wall_s"]
                pending.append((block, kind, attack, window))
        for block, kind, attack, window in pending:  # read the results once the load is over
            hits = run.hits(attack)
            window["server_cpu_ms_per_request"] = window["server_cpu_s"] * 1e3 / max(1, len(hits))
            (search if kind == "search" else health).extend(hits)
            blocks.append({"block": block + 1, "kind": kind, "cpu": window, **stats.summarise(hits)})
        served = {"search": len(search), "health": len(health)}
        cpu_by_kind = {k: {"wall_s": wall_s[k], "server_cores": server_s[k] / wall_s[k],
                           "generator_cores": generator_s[k] / wall_s[k],
                           "server_cpu_ms_per_request": server_s[k] * 1e3 / max(1, served[k])} for k in wall_s}
    origin = min(h.scheduled_ns for h in search + health)
    s, hh = stats.summarise(search), stats.summarise(health)
    result = {
        "mode": args.steady, "rate_per_kind": args.rate, "duration_s_per_kind": args.steady_duration,
        "block_s": args.block if args.steady == "blocks" else None,
        "search": s, "health": hh, "ratio_p95": s["p95_ms"] / hh["p95_ms"] if hh["p95_ms"] else float("inf"),
        "ratio_p50": s["p50_ms"] / hh["p50_ms"] if hh["p50_ms"] else float("inf"),
        "blocks": blocks, "cpu": cpu_by_kind, "by_kind": stats.by_kind(search),
        "slowest": stats.slowest(search, 15, origin_ns=origin),
        "stalls": stats.clusters(search, STEADY_P95_MS), "health_stalls": stats.clusters(health, STEADY_P95_MS),
        "distinct": _distinct(search),
    }
    log(f"  steady ({args.steady}): search p50 {s['p50_ms']:.1f} ms, p95 {s['p95_ms']:.1f} ms, p99 "
        f"{s['p99_ms']:.1f} ms, max {s['max_ms']:.1f} ms; health p50 {hh['p50_ms']:.1f} ms, p95 {hh['p95_ms']:.1f} ms;"
        f" ratio of p95s {result['ratio_p95']:.2f}")
    return result


def write_targets(run: Run, server: Server, catalogue: Path, token: str, count: int) -> Path:
    """PATCH targets (vegeta's JSON format): tags or name of samples drawn from the catalogue, alternately."""
    import numpy as np

    with sqlite3.connect(f"file:{catalogue / 'catalogue.db'}?mode=ro", uri=True) as db:
        ids = [r[0] for r in db.execute("SELECT id FROM samples ORDER BY id")]
    rng = np.random.default_rng(7)
    tags = run.pool.vocabulary.get("tags") or ["basics", "summer", "winter", "denim", "stretch", "new"]
    targets = []
    for k in range(count):
        sample_id = str(ids[int(rng.integers(len(ids)))])
        if k % 2 == 0:
            body = {"tags": sorted({str(t) for t in rng.choice(tags, size=int(rng.integers(1, 4)))} | {f"edit-{k}"})}
        else:
            body = {"name": f"Bench edit {k} {rng.choice(['navy', 'ecru', 'olive', 'rust'])} twill"}
        targets.append({"method": "PATCH", "url": f"{server.base}/api/samples/{sample_id}", "body": body,
                        "header": {"Authorization": [f"Bearer {token}"], "Content-Type": ["application/json"],
                                   "Accept": ["application/json"]}})
    path = run.out / "targets-writes.json"
    vegeta.write_json_targets(path, targets)
    return path


def phase_writes(run: Run, server: Server, catalogue: Path, token: str) -> dict:
    args = run.args
    write_file = write_targets(run, server, catalogue, token, int(args.writes_duration * args.write_rate) + 5)
    cpu = CpuWindow(server.pid)
    searches = run.attack("writes-search", server, run.search_paths(args.rate, args.writes_duration), args.rate,
                          args.writes_duration)
    writes = vegeta.Attack(run.binary, write_file, rate=args.write_rate, duration=args.writes_duration,
                           output=run.out / "writes-patch.bin", name="writes-patch", json_targets=True,
                           timeout=args.timeout)
    generator = searches.wait() + writes.wait()
    window = cpu.stop(generator)
    search_hits = run.hits(searches)
    write_hits = run.hits(writes)
    window["server_cpu_ms_per_request"] = window["server_cpu_s"] * 1e3 / max(1, len(search_hits) + len(write_hits))
    origin = min(h.scheduled_ns for h in search_hits)
    s = stats.summarise(search_hits)
    w = stats.summarise(write_hits)
    result = {
        "duration_s": args.writes_duration, "rate": args.rate, "write_rate": args.write_rate, "cpu": window,
        "search": s, "writes": {**w, "attempted": len(write_hits), "succeeded": sum(1 for h in write_hits if h.ok)},
        "around_writes": stats.around_writes(search_hits, write_hits), "by_kind": stats.by_kind(search_hits),
        "slowest": stats.slowest(search_hits, 10, origin_ns=origin), "stalls": stats.clusters(search_hits, STEADY_P95_MS),
        "distinct": _distinct(search_hits),
    }
    log(f"  writes: search p50 {s['p50_ms']:.1f} ms, p95 {s['p95_ms']:.1f} ms, p99 {s['p99_ms']:.1f} ms, max "
        f"{s['max_ms']:.1f} ms; writes {result['writes']['succeeded']}/{result['writes']['attempted']} ok, "
        f"p50 {w['p50_ms']:.1f} ms, max {w['max_ms']:.1f} ms")
    return result


def phase_profile(run: Run, source: Path, py_spy: Path) -> dict:
    """A server of its own (the same CLI, started through the gc-pause wrapper), py-spy attached: the cold start,
    steady search and the writes, each profiled on its own."""
    args = run.args
    catalogue = run.out / "catalogue-profile"
    copy_catalogue(source, catalogue)
    token = create_token(catalogue)
    gc_log = run.out / "profile-gc.jsonl"
    server = Server(catalogue, run.out, "profile", gc_log=gc_log)
    out: dict = {"rate": args.rate, "sampling_hz": args.profile_rate, "phases": {}}
    try:
        server.wait_ready()
        first = min(3.0, args.cold_duration / 2)
        plan = [("cold", args.cold_duration, [("cold, first %g s" % first, first),
                                               ("cold, %g–%g s" % (first, args.cold_duration),
                                                args.cold_duration - first)]),
                ("steady", args.profile_duration, [("steady", args.profile_duration)]),
                ("writes", args.cold_duration, [("writes", args.cold_duration)])]
        for name, duration, windows in plan:
            spies = []
            raw = run.out / f"profile-{name}-0.txt"
            spy = hotspots.start_record(py_spy, server.pid, windows[0][1], raw, rate=args.profile_rate)
            attack = run.attack(f"profile-{name}", server, run.search_paths(args.rate, duration), args.rate, duration)
            writes = None
            if name == "writes":
                wf = write_targets(run, server, catalogue, token, int(duration * args.write_rate) + 5)
                writes = vegeta.Attack(run.binary, wf, rate=args.write_rate, duration=duration,
                                       output=run.out / "profile-writes-patch.bin", name="profile-writes-patch",
                                       json_targets=True, timeout=args.timeout)
            for k, (label, seconds) in enumerate(windows):
                if k:
                    raw = run.out / f"profile-{name}-{k}.txt"
                    spy = hotspots.start_record(py_spy, server.pid, seconds, raw, rate=args.profile_rate)
                since = time.time()
                try:
                    spy.wait(seconds + 60)
                except subprocess.TimeoutExpired:
                    spy.kill()
                    spy.wait(5)
                spies.append((label, seconds, raw, since, time.time()))
            attack.wait()
            if writes is not None:
                writes.wait()
            hits = run.hits(attack)
            write_summary = None
            if writes is not None:
                write_hits = run.hits(writes)
                write_summary = {**stats.summarise(write_hits), "attempted": len(write_hits),
                                 "succeeded": sum(1 for h in write_hits if h.ok)}
            for label, seconds, raw, since, until in spies:
                inside = [h for h in hits if since * 1e9 <= h.scheduled_ns < until * 1e9]
                out["phases"][label] = {
                    "duration_s": seconds, "latency": stats.summarise(inside or hits), "by_kind": stats.by_kind(inside),
                    "profile": hotspots.summarise(raw), "gc": hotspots.gc_summary(gc_log, since=since, until=until),
                    "py_spy_log": raw.with_suffix(".stderr").read_text(errors="replace")[-300:],
                    "writes": write_summary}
                p = out["phases"][label]
                log(f"  profile {label}: {p['profile'].get('samples', 0)} samples; search p95 "
                    f"{p['latency']['p95_ms']:.1f} ms, max {p['latency']['max_ms']:.1f} ms (py-spy attached); gc: "
                    f"{p['gc']}")
    finally:
        tail = server.stop()
    if tail:
        run.results["notes"].append(f"the profiled server logged a traceback: {tail[-300:]}")
    out["gc_whole_run"] = hotspots.gc_summary(gc_log)
    return out


# --------------------------------------------------------------------------- verdicts and report


def verdicts(results: dict) -> list[dict]:
    out = []
    colds = results.get("cold") or []
    if colds:
        worst = max(c["all"]["p95_ms"] for c in colds)
        out.append({"target": f"cold start (first {colds[0]['duration_s']:g} s): search p95 < {COLD_P95_MS:g} ms"
                              + (f", every start of {len(colds)}" if len(colds) > 1 else ""),
                    "measured": f"{worst:.1f} ms" + (" (worst start)" if len(colds) > 1 else ""),
                    "pass": worst < COLD_P95_MS})
    steady = results.get("steady")
    if steady:
        out.append({"target": f"steady: search p95 < {STEADY_P95_MS:g} ms",
                    "measured": f"{steady['search']['p95_ms']:.1f} ms", "pass": steady["search"]["p95_ms"] < STEADY_P95_MS})
        out.append({"target": f"steady: search p95 ≤ {RATIO_MAX:g}× health p95 (same run, same load)",
                    "measured": f"{steady['ratio_p95']:.2f}× ({steady['search']['p95_ms']:.1f} / "
                                f"{steady['health']['p95_ms']:.1f} ms)", "pass": steady["ratio_p95"] <= RATIO_MAX})
    errors = sum(p["all"]["errors"] for p in colds) + (steady["search"]["errors"] + steady["health"]["errors"]
                                                       if steady else 0)
    writes = results.get("writes")
    if writes:
        errors += writes["search"]["errors"]
        out.append({"target": "writes: every write succeeds (the burst is real)",
                    "measured": f"{writes['writes']['succeeded']} / {writes['writes']['attempted']}",
                    "pass": writes["writes"]["succeeded"] == writes["writes"]["attempted"] > 0})
    out.append({"target": "no search or health errors (non-2xx, timeouts, resets)", "measured": str(errors),
                "pass": errors == 0})
    return out


def _ms(value) -> str:
    return "–" if value is None or value != value else f"{value:.1f}"


def _row(label: str, s: dict, *, bold: bool = False, extra: str = "") -> str:
    b = "**" if bold else ""
    return (f"| {b}{label}{b} | {s['requests']} | {s['errors']} | {_ms(s['p50_ms'])} | {b}{_ms(s['p95_ms'])}{b} | "
            f"{_ms(s['p99_ms'])} | {_ms(s['max_ms'])} | {_ms(s['vegeta_p95_ms'])} |{extra}")


HEAD = ("| | requests | errors | p50 ms | p95 ms | p99 ms | max ms | p95 from send ms |",
        "|---|---:|---:|---:|---:|---:|---:|---:|")


def _kind_table(by_kind: dict) -> list[str]:
    lines = ["| kind | requests | errors | p50 ms | p95 ms | p99 ms | max ms | p95 from send ms |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for kind, s in sorted(by_kind.items(), key=lambda kv: -(kv[1]["p95_ms"] if kv[1]["p95_ms"] == kv[1]["p95_ms"]
                                                              else 0)):
        lines.append(_row(kind, s))
    return lines


def _cpu(c: dict) -> str:
    per = c.get("server_cpu_ms_per_request")
    text = (f"server {c['server_cores']:.2f} cores" + (f" ({per:.1f} ms of CPU per request)" if per else "")
            + f", vegeta {c['generator_cores']:.2f}")
    for key, label in (("harness_cores", "harness"), ("other_cores", "other"), ("steal_cores", "steal")):
        if key in c:
            text += f", {label} {c[key]:.2f}"
    return text


def _slowest(rows: list[dict], n: int = 10) -> list[str]:
    lines = ["| latency ms | from send ms | at s | kind | request |", "|---:|---:|---:|---|---|"]
    for r in rows[:n]:
        lines.append(f"| {r['latency_ms']:.1f} | {r['vegeta_ms']:.1f} | {r['at_s']:.2f} | {r['kind']} | "
                     f"`{r['url'][:110]}` |")
    return lines


def _quiet(phase: dict) -> str:
    q = phase.get("quiet_wait")
    if not q:
        return ""
    return (f" Before it, waited {q['waited_s']:.0f} s for a quiet machine ("
            + ("found" if q["quiet"] else f"not found: others used {q['other_cores_last_s']:.2f} cores") + ").")


def _stalls(c: dict) -> str:
    if not c.get("slow"):
        return f"No request over {c['threshold_ms']:g} ms."
    return (f"{c['slow']} requests over {c['threshold_ms']:g} ms ({c['share_percent']:.1f} %); "
            f"{c['in_stalls_percent']:.0f} % of them were in flight together with another slow one "
            f"({c['stalls']} stalls, the largest holding {c['largest_stall']} requests), {c['alone']} were slow alone; "
            "by kind: " + ", ".join(f"{k} {v}" for k, v in list(c["by_kind"].items())[:6]) + ".")


def summary(results: dict) -> list[str]:
    """The findings, in a few sentences made from the figures below: capacity, where a search's CPU goes, what
    the first seconds and the writes add, and how disturbed the machine was."""
    out = ["## Summary: where the time goes", ""]
    steady = results.get("steady")
    per = None
    if steady and steady.get("cpu", {}).get("search", {}).get("server_cpu_ms_per_request"):
        sc, hc = steady["cpu"]["search"], steady["cpu"].get("health", {})
        per = sc["server_cpu_ms_per_request"]
        blocks = [b for b in steady.get("blocks", []) if b["kind"] == "search"]
        best = min(blocks, key=lambda b: b["p95_ms"]) if blocks else None
        out.append(f"- **Capacity.** A search costs the server {per:.1f} ms of CPU, `/api/health` "
                   f"{hc.get('server_cpu_ms_per_request', float('nan')):.1f} ms; {steady['rate_per_kind']:g} searches/s "
                   f"need {steady['rate_per_kind'] * per / 1e3:.2f} cores of the one event-loop thread that runs them, "
                   f"and the server got {sc['server_cores']:.2f}. Steady search p50 {steady['search']['p50_ms']:.0f} ms, "
                   f"p95 {steady['search']['p95_ms']:.0f} ms against health's {steady['health']['p95_ms']:.1f} ms"
                   + (f"; the best 10 s block (other processes at {best['cpu']['other_cores']:.2f} cores) still had "
                      f"p95 {best['p95_ms']:.0f} ms" if best else "") + ".")
    prof = (results.get("profile") or {}).get("phases", {})
    st = prof.get("steady", {}).get("profile", {})
    if st.get("buckets"):
        parts = []
        for b in st["buckets"][:8]:
            ms = f", ~{b['percent'] / 100 * per:.2f} ms" if per else ""
            parts.append(f"{b['bucket']} {b['percent']:.1f} %{ms}")
        out.append(f"- **A search's CPU** (py-spy, steady, {st['samples']:,} busy samples; ms = share × CPU per "
                   "search): " + "; ".join(parts) + ".")
    cold_first = next((v for k, v in prof.items() if k.startswith("cold, first")), None)
    colds = results.get("cold") or []
    if cold_first and cold_first["profile"].get("buckets"):
        top = cold_first["profile"]["buckets"][:2]
        first = [w for c in colds for w in c["windows"][:2]]
        out.append("- **Cold start.** In the first seconds after `/api/health` answers, "
                   + " and ".join(f"{b['bucket']} takes {b['percent']:.0f} %" for b in top)
                   + " of the server's samples"
                   + ("; the searches of the first two seconds had p50 "
                      + ", ".join(f"{w['p50_ms']:.0f}" for w in first) + " ms (windows 0–1 s, 1–2 s of each start)"
                      if first else "")
                   + (f"; the server answered /api/health {min(c['server_ready_s'] for c in colds):.0f}–"
                      f"{max(c['server_ready_s'] for c in colds):.0f} s after it was started" if colds else "") + ".")
    w = results.get("writes")
    if w:
        gc2 = [ph["gc"].get("gen2", {}).get("max_ms", 0) for ph in prof.values()]
        errors = {line: n for log_errors in (results.get("server_errors") or {}).values()
                  for line, n in log_errors.items()}
        out.append(f"- **Writes.** {w['writes']['succeeded']} of {w['writes']['attempted']} writes succeeded; search "
                   f"p50 {w['search']['p50_ms']:.0f} ms with the server at {w['cpu']['server_cores']:.2f} cores"
                   + (" (blocked rather than busy)" if w["cpu"]["server_cores"] < 0.5 * (
                       (steady or {}).get("cpu", {}).get("search", {}).get("server_cores", 0)) else "")
                   + ("; the servers logged " + "; ".join(f"{n} × `{line[:110]}`" for line, n in errors.items())
                      if errors else "")
                   + (f"; the longest full (gen2) garbage collection in a profiled phase took {max(gc2):.0f} ms"
                      if gc2 and max(gc2) else "") + ".")
    others = [c["cpu"]["other_cores"] for c in colds] + [b["cpu"]["other_cores"] for b in (steady or {}).get("blocks", [])]
    if others:
        out.append(f"- **The machine.** Other processes used {min(others):.2f}–{max(others):.2f} cores of "
                   f"{results['machine']['cores']} during the measured phases"
                   + (": the latencies include waiting for a CPU; CPU per request and the profile shares are the "
                      "figures that carry over to a quiet machine" if max(others) > 0.2 else "") + ".")
    out.append("")
    return out


def render_markdown(results: dict) -> str:
    m = results["machine"]
    lines = ["# Search benchmark", ""]
    lines.append(f"Run {results['date']} ({'quick' if results['quick'] else 'full'}); selvedge sources "
                 f"{results['source_sha1']}; {m.get('git', '')}.")
    cat = results["catalogue"]
    lines.append(f"Catalogue: {cat['counts']['samples']:,} samples seeded by bench/catalogue/seed.py "
                 f"({'reused from cache' if cat.get('reused') else 'seeded now'}), copied to a scratch folder for "
                 "the run (the writes change it).")
    v = results["vegeta"]
    lines.append(f"Server: `selvedge serve --catalogue COPY --port N` on 127.0.0.1 (one process), a fresh one per "
                 f"cold start. Load: **vegeta** {v.get('module') or v.get('version', '?')} (`vegeta attack "
                 f"-rate={results['options']['rate']:g}/1s -max-body=0 -keepalive=true`, constant rate, open loop) on "
                 f"the same {m['cores']}-core machine.")
    lines.append("Latency is from each request's **scheduled** send time (vegeta's start + (seq + 1) / rate) to the "
                 "last byte, so a late generator counts against the server rather than thinning the load; "
                 "*p95 from send* is vegeta's own figure (from when its worker started the request). Every request "
                 f"of the run (phase, kind, times, latency, status, index generation, URL) is in "
                 f"`{results.get('requests_file', 'bench/out/search/requests.csv')}`.")
    lines.append("")
    lines += ["## Verdicts", "", "| target | measured | |", "|---|---|---|"]
    for v_ in results["verdicts"]:
        lines.append(f"| {v_['target']} | {v_['measured']} | {'PASS' if v_['pass'] else '**FAIL**'} |")
    lines.append("")
    lines += summary(results)
    p = results["pool"]
    lines += [f"## Request pool: {p['distinct']['distinct_paths']:,} distinct search requests", ""]
    lines.append(f"Drawn from the catalogue's vocabulary ({p['vocabulary']['words']:,} words of names, descriptions, "
                 f"suppliers, tags and colour names; {p['vocabulary']['codes']:,} article numbers and codes; "
                 + ", ".join(f"{n} {k} values" for k, n in p["vocabulary"]["facet_values"].items())
                 + f"; {p['vocabulary']['colours']:,} dominant colours) by bench/search/pool.py, seed "
                 f"{results['options']['pool_seed']}: {p['distinct']['requests']:,} requests, "
                 f"{p['distinct']['distinct_paths']:,} distinct, {p['distinct']['distinct_texts']:,} distinct "
                 f"full-text strings among the {p['distinct']['with_text']:,} with words. "
                 f"Targets file: `{p['targets_file']}` (vegeta's http format). This run sent "
                 f"{p['used']['requests']:,} search requests, {p['used']['distinct_paths']:,} distinct"
                 + (" (the pool wrapped around)" if p.get("wrapped") else " (none repeated)") + ".")
    lines += ["", "| kind | share % | in pool | empty results % | unloaded median / p90 ms | what |",
              "|---|---:|---:|---:|---:|---|"]
    pre = results.get("preflight", {}).get("kinds", {})
    for kind, (_weight, what) in request_pool.KINDS.items():
        n = p["by_kind"].get(kind, 0)
        k = pre.get(kind, {})
        lines.append(f"| {kind} | {100.0 * n / max(1, p['distinct']['requests']):.1f} | {n:,} | "
                     f"{k.get('empty_percent', '–')} | {k.get('unloaded_median_ms', '–')} / "
                     f"{k.get('unloaded_p90_ms', '–')} | {what} |")
    h = results.get("preflight", {}).get("health")
    if h:
        lines.append(f"| *GET /api/health* | | | | {h['unloaded_median_ms']} / {h['unloaded_p90_ms']} | the floor: "
                     "uvicorn, FastAPI, one SQL count |")
    lines.append("")
    lines.append("*Empty results* and *unloaded median* come from the preflight (the first "
                 f"{results['options']['preflight_per_kind']} requests of each kind, one at a time, Python's "
                 "http.client, on a server of its own): a check that every kind answers 200, not a benchmark figure.")
    lines.append("")
    colds = results.get("cold") or []
    for c in colds:
        a = c["all"]
        lines += [f"## Cold start {c['index']}: search at {c['rate']:g}/s for the first {c['duration_s']:g} s — p95 "
                  f"{a['p95_ms']:.1f} ms, max {a['max_ms']:.1f} ms", ""]
        lines.append(f"Server ready (first 200 from /api/health, polled every 20 ms) {c['server_ready_s']:.2f} s after "
                     f"the process started; first search scheduled {c['first_request_after_health_ms']:.0f} ms "
                     f"after that. CPU: {_cpu(c['cpu'])}." + _quiet(c))
        lines += ["", *HEAD, _row("all", a, bold=True)]
        for w in c["windows"]:
            lines.append(_row(f"{w['from_s']:g}–{w['to_s']:g} s", w))
        lines += ["", _stalls(c["stalls"]), ""]
    steady = results.get("steady")
    if steady:
        s, h = steady["search"], steady["health"]
        how = (f"alternating {steady['block_s']:g} s blocks (search, health, search, …), each its own vegeta attack at "
               f"{steady['rate_per_kind']:g}/s, on the server of the last cold start"
               if steady["mode"] == "blocks" else
               f"one vegeta attack at {2 * steady['rate_per_kind']:g}/s alternating search and health requests "
               f"({steady['rate_per_kind']:g}/s each), on the server of the last cold start")
        lines += [f"## Steady: search p95 {s['p95_ms']:.1f} ms, health p95 {h['p95_ms']:.1f} ms — ratio "
                  f"{steady['ratio_p95']:.2f}×", ""]
        lines.append(f"{steady['duration_s_per_kind']:g} s of each, {how}." + _quiet(steady))
        lines += ["", *HEAD, _row("search", s, bold=True), _row("GET /api/health", h, bold=True), ""]
        if steady["blocks"]:
            lines += ["| block | kind | requests | p50 ms | p95 ms | p99 ms | max ms | server cores | send lag p99 ms |",
                      "|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
            for b in steady["blocks"]:
                lines.append(f"| {b['block']} | {b['kind']} | {b['requests']} | {_ms(b['p50_ms'])} | {_ms(b['p95_ms'])} | "
                             f"{_ms(b['p99_ms'])} | {_ms(b['max_ms'])} | {b['cpu']['server_cores']:.2f} | "
                             f"{_ms(b['send_lag_p99_ms'])} |")
            lines.append("")
        lines.append("CPU: " + "; ".join(f"{k}: {_cpu(c)}" for k, c in steady["cpu"].items()) + ".")
        sc = steady["cpu"].get("search", {})
        per = sc.get("server_cpu_ms_per_request")
        if per:
            need = steady["rate_per_kind"] * per / 1e3
            lines.append(f"At {per:.1f} ms of server CPU per search, {steady['rate_per_kind']:g} searches/s need "
                         f"{need:.2f} cores of the server's one event-loop thread (at most ~{1e3 / per:.0f}/s on a whole "
                         f"core); it got {sc['server_cores']:.2f} cores"
                         + (" — **over capacity: requests queue without bound, which is what the percentiles show**."
                            if need > 0.9 * sc["server_cores"] and steady["search"]["p95_ms"] > 10 * STEADY_P95_MS
                            else "."))
        lines += ["", "Search: " + _stalls(steady["stalls"]), "", "Health: " + _stalls(steady["health_stalls"]), ""]
    w = results.get("writes")
    if w:
        s, wr = w["search"], w["writes"]
        lines += [f"## Writes: search during one write per second — p95 {s['p95_ms']:.1f} ms, max {s['max_ms']:.1f} ms", ""]
        lines.append(f"{w['duration_s']:g} s: search at {w['rate']:g}/s while a second vegeta attack sends "
                     f"`PATCH /api/samples/{{id}}` at {w['write_rate']:g}/s (tags or name, alternately, with a token from "
                     f"`selvedge token create`), same server as the steady phase. Writes: **{wr['succeeded']} of "
                     f"{wr['attempted']} succeeded**, latency p50 {_ms(wr['p50_ms'])} ms, p95 {_ms(wr['p95_ms'])} ms, "
                     f"max {_ms(wr['max_ms'])} ms. CPU: {_cpu(w['cpu'])}." + _quiet(w))
        lines += ["", *HEAD, _row("search during writes", s, bold=True), _row("writes (PATCH)", wr)]
        aw = w["around_writes"]
        for b in aw["bins"]:
            lines.append(_row(f"search, {b['since_write']} after a write", b))
        lines.append("")
        catch = aw.get("catch_up_ms")
        lines.append(f"Index generations seen by the searches: {aw.get('generations_seen')}."
                     + (f" A newer index answered searches {catch['p50']:.0f} ms (median), {catch['max']:.0f} ms (max) "
                        f"after a write returned ({catch['writes']} writes)." if catch else ""))
        lines += ["", "Search: " + _stalls(w["stalls"]), ""]
    # Where the time goes
    lines += ["## Which requests are slow", ""]
    if steady:
        lines += ["Steady phase, search by kind (sorted by p95):", "", *_kind_table(steady["by_kind"]), ""]
        lines += ["Slowest steady searches:", "", *_slowest(steady["slowest"]), ""]
    if colds:
        lines += [f"Cold start {colds[0]['index']}, by kind:", "", *_kind_table(colds[0]["by_kind"]), "",
                  "Slowest cold-start searches:", "", *_slowest(colds[0]["slowest"]), ""]
    if w:
        lines += ["During writes, by kind:", "", *_kind_table(w["by_kind"]), ""]
    prof = results.get("profile")
    if prof:
        lines += ["## Where the server's time goes (py-spy)", ""]
        lines.append(f"A separate server (the same CLI, started through a wrapper that logs the garbage collector's "
                     f"pauses), py-spy {m['versions'].get('py-spy', '')} sampling its threads at "
                     f"{prof['sampling_hz']} Hz (`py-spy record --threads --function`, busy threads only), under the "
                     "same load: the first seconds after start, steady search, and search with one write per "
                     "second. Percentages are of the samples of that phase (its busy time); *own* is the function "
                     "the sample was in, *inclusive* every function on the stack. py-spy pauses the process to "
                     "read it, so the latencies of this server are not the benchmark's.")
        lines.append("")
        for name, ph in prof["phases"].items():
            pr = ph["profile"]
            if not pr.get("samples"):
                lines += [f"### {name}: no samples ({ph.get('py_spy_log', '')[-200:]})", ""]
                continue
            lat = ph["latency"]
            lines += [f"### {name} ({ph['duration_s']:g} s, {pr['samples']:,} samples; search p95 "
                      f"{lat['p95_ms']:.1f} ms, max {lat['max_ms']:.1f} ms under the profiler)", ""]
            wr = ph.get("writes")
            if wr:
                lines += [f"Writes in this window: {wr['succeeded']} of {wr['attempted']} succeeded (p50 "
                          f"{_ms(wr['p50_ms'])} ms, max {_ms(wr['max_ms'])} ms).", ""]
            lines += ["| share of busy samples % | step of a request |", "|---:|---|"]
            for r in pr.get("buckets", [])[:18]:
                lines.append(f"| {r['percent']:.1f} | {r['bucket']} |")
            lines += ["", "| own % | function | file |", "|---:|---|---|"]
            for r in pr["own"][:15]:
                lines.append(f"| {r['percent']:.1f} | `{r['function']}` | {r['file']} |")
            lines += ["", "| inclusive % | selvedge function | file |", "|---:|---|---|"]
            for r in pr["inclusive_selvedge"][:15]:
                lines.append(f"| {r['percent']:.1f} | `{r['function']}` | {r['file']} |")
            lines += ["", "Own time by package: " + ", ".join(f"{r['package']} {r['percent']:.1f} %"
                                                               for r in pr["by_package"][:12]) + "."]
            lines.append("Threads: " + "; ".join(
                f"{t['thread']} {t['percent']:.1f} % (" + ", ".join(f"{d['entry']} {d['percent']:.1f} %"
                                                                    for d in t["doing"][:3]) + ")"
                for t in pr["threads"][:4]) + ".")
            gc = ph["gc"]
            parts = [f"gen{g} {gc[f'gen{g}']['count']}× (total {gc[f'gen{g}']['total_ms']:.0f} ms, max "
                     f"{gc[f'gen{g}']['max_ms']:.1f} ms)" for g in (0, 1, 2) if f"gen{g}" in gc]
            lines.append(f"Garbage collections in the phase: {gc['collections']}" + (": " + ", ".join(parts) if parts
                                                                                     else "") + ".")
            lines.append("")
        gc = prof.get("gc_whole_run", {})
        if gc.get("gen2"):
            lines.append(f"Whole profiled server (start-up included): {gc['collections']} collections, gen2 "
                         f"{gc['gen2']['count']}× with the longest {gc['gen2']['max_ms']:.0f} ms.")
            lines.append("")
    lines += ["## CPU and machine", ""]
    lines += ["| phase | wall s | server cores | server CPU ms / request | vegeta cores | harness cores | other cores "
              "| steal cores |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for c in colds:
        x = c["cpu"]
        lines.append(f"| cold start {c['index']} | {x['wall_s']:.1f} | {x['server_cores']:.2f} | "
                     f"{x.get('server_cpu_ms_per_request', float('nan')):.2f} | {x['generator_cores']:.2f} "
                     f"| {x['harness_cores']:.2f} | {x['other_cores']:.2f} | {x['steal_cores']:.2f} |")
    if steady and steady["blocks"]:
        for kind in ("search", "health"):
            bl = [b["cpu"] for b in steady["blocks"] if b["kind"] == kind]
            wall = sum(b["wall_s"] for b in bl)
            avg = {k: sum(b[k] * b["wall_s"] for b in bl) / wall for k in ("server_cores", "generator_cores",
                                                                            "harness_cores", "other_cores",
                                                                            "steal_cores")}
            per = steady["cpu"][kind].get("server_cpu_ms_per_request", float("nan"))
            lines.append(f"| steady, {kind} blocks | {wall:.1f} | {avg['server_cores']:.2f} | {per:.2f} | "
                         f"{avg['generator_cores']:.2f}"
                         f" | {avg['harness_cores']:.2f} | {avg['other_cores']:.2f} | {avg['steal_cores']:.2f} |")
    elif steady:
        x = steady["cpu"]["mixed"]
        lines.append(f"| steady, mixed | {x['wall_s']:.1f} | {x['server_cores']:.2f} | – | {x['generator_cores']:.2f} | "
                     f"{x['harness_cores']:.2f} | {x['other_cores']:.2f} | {x['steal_cores']:.2f} |")
    if w:
        x = w["cpu"]
        lines.append(f"| writes | {x['wall_s']:.1f} | {x['server_cores']:.2f} | "
                     f"{x.get('server_cpu_ms_per_request', float('nan')):.2f} | {x['generator_cores']:.2f} | "
                     f"{x['harness_cores']:.2f} | {x['other_cores']:.2f} | {x['steal_cores']:.2f} |")
    lines.append("")
    ram = m.get("ram_bytes")
    lines += [f"- CPU: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable), shared by the server, vegeta and "
              "anything else; *steal* is time the hypervisor gave this VM's vCPUs to someone else",
              f"- RAM: {ram / 1024**3:.1f} GiB" if ram else "- RAM: unknown",
              f"- Python {m['python']}, SQLite {m['sqlite']}; " + ", ".join(f"{k} {v}" for k, v in m["versions"].items()),
              f"- vegeta: {json.dumps(results['vegeta'])}",
              f"- {m['platform']}"]
    jitter = m.get("wakeup_jitter")
    if jitter:
        lines.append(f"- wake-up jitter (a 10 ms sleep on the idle machine wakes late by): median {jitter['p50_ms']:.2f} ms, "
                     f"p95 {jitter['p95_ms']:.1f} ms, p99 {jitter['p99_ms']:.1f} ms, max {jitter['max_ms']:.1f} ms")
    for note in results.get("notes", []):
        lines.append(f"- note: {note}")
    lines.append("")
    if results.get("server_errors"):
        lines += ["## Errors the servers logged", "", "| server (log in bench/out/search/) | count | exception |",
                  "|---|---:|---|"]
        for name, errors in results["server_errors"].items():
            for line, count in sorted(errors.items(), key=lambda kv: -kv[1]):
                lines.append(f"| serve-{name}.log | {count} | `{line}` |")
        lines.append("")
    return "\n".join(lines)


# --------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="short phases (a smoke run; the figures are not the target's)")
    parser.add_argument("--rate", type=float, default=RATE, help="search requests/s (and health requests/s)")
    parser.add_argument("--cold-duration", type=float, help="seconds of load after each start (default 20, quick 10)")
    parser.add_argument("--cold-starts", type=int, help="fresh starts measured (default 2, quick 1)")
    parser.add_argument("--steady", choices=("blocks", "mixed"), default="blocks",
                        help="search and health in alternating blocks (default) or as one mixed stream")
    parser.add_argument("--steady-duration", type=float, help="seconds of search and of health (default 60, quick 10)")
    parser.add_argument("--block", type=float, help="block length, s (default 10, quick 5)")
    parser.add_argument("--writes-duration", type=float, help="seconds of the write burst (default 60, quick 10)")
    parser.add_argument("--write-rate", type=float, default=1.0, help="writes/s during the burst")
    parser.add_argument("--pool-size", type=int, default=30_000, help="distinct requests in the pool (>= 10,000)")
    parser.add_argument("--pool-seed", type=int, default=0)
    parser.add_argument("--preflight-per-kind", type=int, default=40, help="requests of each kind checked first")
    parser.add_argument("--no-profile", action="store_true", help="skip the py-spy profile")
    parser.add_argument("--profile-duration", type=float, help="seconds of steady profile (default 30, quick 10)")
    parser.add_argument("--profile-rate", type=int, default=200, help="py-spy samples/s")
    parser.add_argument("--timeout", type=float, default=10.0, help="per-request timeout, s")
    parser.add_argument("--quiet-wait", type=float, help="before each phase, wait up to this many seconds for the "
                        "machine's other processes to use < 0.25 cores for 3 s (default 60, quick 30; 0: never)")
    parser.add_argument("--count", type=int, default=10_000, help="samples in the seeded catalogue")
    parser.add_argument("--reseed", action="store_true", help="rebuild the seeded catalogue")
    parser.add_argument("--vegeta", type=Path, help="the vegeta binary (default .tools/bin/vegeta, then PATH)")
    parser.add_argument("--out", type=Path, default=BENCH / "out", help="cache and scratch folder")
    parser.add_argument("--no-write", action="store_true", help="do not write results.md / results.json")
    args = parser.parse_args(argv)
    q = args.quick
    args.cold_duration = args.cold_duration or (10.0 if q else 20.0)
    args.cold_starts = args.cold_starts or (1 if q else 2)
    args.steady_duration = args.steady_duration or (10.0 if q else 60.0)
    args.block = args.block or (5.0 if q else BLOCK_S)
    args.writes_duration = args.writes_duration or (10.0 if q else 60.0)
    args.profile_duration = args.profile_duration or (10.0 if q else 30.0)
    args.quiet_wait = args.quiet_wait if args.quiet_wait is not None else (30.0 if q else 60.0)

    if not SELVEDGE.is_file():
        log(f"error: {SELVEDGE} not found; run make install")
        return 2
    binary = vegeta.find_binary(args.vegeta)
    if binary is None:
        log("error: vegeta not found (.tools/bin/vegeta or PATH); run `make bench-tools`")
        return 2
    if args.pool_size < 10_000:
        log("note: --pool-size below 10,000: below what the issue asks")
    out = (args.out / "search").resolve()
    out.mkdir(parents=True, exist_ok=True)
    source_at_start = source_hash()
    log("machine: probing wake-up jitter (2 s)")
    results: dict = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "quick": q,
                     "source_sha1": source_at_start, "machine": machine_info(), "vegeta": vegeta.version(binary),
                     "notes": [], "targets": {"cold_p95_ms": COLD_P95_MS, "steady_p95_ms": STEADY_P95_MS,
                                              "ratio_max": RATIO_MAX, "rate": args.rate},
                     "options": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}}

    seed = load_seed()
    folder = args.out.resolve() / (f"catalogue-{args.count // 1000}k" if args.count % 1000 == 0
                                   else f"catalogue-{args.count}")
    log(f"catalogue: {folder}")
    try:
        manifest = seed.ensure_catalogue(folder, args.count, reseed=args.reseed, log=log)
    except Exception as exc:  # the seeder follows the models; mid-refactor it may not run
        log(f"error: seeding the catalogue failed: {type(exc).__name__}: {exc}")
        return 2
    results["catalogue"] = {"folder": str(folder), **{k: manifest.get(k) for k in ("counts", "database_bytes",
                                                                                   "reused")}}

    log(f"pool: {args.pool_size:,} distinct requests from the catalogue's vocabulary")
    t0 = time.perf_counter()
    vocab = request_pool.load_vocabulary(folder / "catalogue.db")
    pool = request_pool.build_pool(vocab, args.pool_size, seed=args.pool_seed)
    pool.vocabulary["tags"] = vocab.facets.get("tag", [])[:60]
    pool_file = out / "pool.tsv"
    targets_file = out / "pool-targets.txt"
    request_pool.write_pool_file(pool_file, pool)
    request_pool.write_targets(targets_file, "http://127.0.0.1:8000", pool.paths())
    distinct = request_pool.distinct_stats(pool.requests)
    log(f"  {distinct['distinct_paths']:,} distinct requests ({distinct['distinct_texts']:,} distinct texts) in "
        f"{time.perf_counter() - t0:.1f} s; {targets_file}")
    if distinct["distinct_paths"] < 10_000 <= args.pool_size:
        results["notes"].append(f"the pool has only {distinct['distinct_paths']} distinct requests (< 10,000)")
    run = Run(args, pool, binary, out, results)
    results["pool"] = {"distinct": distinct, "by_kind": pool.by_kind, "attempts": pool.attempts,
                       "vocabulary": {k: v for k, v in pool.vocabulary.items() if k != "tags"},
                       "targets_file": str(targets_file.relative_to(REPO)) if targets_file.is_relative_to(REPO)
                       else str(targets_file), "examples": {}}
    for r in pool.requests:
        results["pool"]["examples"].setdefault(r.kind, [])
        if len(results["pool"]["examples"][r.kind]) < 3:
            results["pool"]["examples"][r.kind].append(r.path)

    catalogue = out / "catalogue"
    copy_catalogue(folder, catalogue)
    status = 0
    server: Server | None = None
    try:
        token = create_token(catalogue)
        log("preflight: every kind answers 200 (a server of its own)")
        results["preflight"] = preflight(run, catalogue)
        failures = results["preflight"]["failures"]
        if failures:
            for f in failures[:5]:
                log(f"  {f['status']} {f['path']}: {f.get('body', '')[:200]}")
            if failures[0].get("server_log"):
                log("  the server logged: " + failures[0]["server_log"][-400:])
            log(f"error: {len(failures)} preflight requests failed; the pool or the API is broken")
            results["notes"].append(f"preflight: {len(failures)} requests failed, e.g. {failures[0]}")
            status = 2
        else:
            results["cold"] = []
            for k in range(1, args.cold_starts + 1):
                quiet = run.quiet()
                log(f"cold start {k}/{args.cold_starts}: fresh server, search at {args.rate:g}/s for "
                    f"{args.cold_duration:g} s as soon as /api/health answers")
                cold, server = phase_cold(run, catalogue, k)
                cold["quiet_wait"] = quiet
                results["cold"].append(cold)
                if k < args.cold_starts:
                    tail = server.stop()
                    server = None
                    if tail:
                        results["notes"].append(f"server of cold start {k} logged a traceback: {tail[-300:]}")
            log(f"steady: search and /api/health at {args.rate:g}/s each, {args.steady_duration:g} s each ({args.steady})")
            quiet = run.quiet(server.pid)
            results["steady"] = phase_steady(run, server)
            results["steady"]["quiet_wait"] = quiet
            log(f"writes: search at {args.rate:g}/s, one PATCH per {1 / args.write_rate:g} s, {args.writes_duration:g} s")
            quiet = run.quiet(server.pid)
            results["writes"] = phase_writes(run, server, catalogue, token)
            results["writes"]["quiet_wait"] = quiet
    except RuntimeError as exc:
        log(f"error: {exc}")
        results["notes"].append(f"the run stopped: {str(exc)[:500]}")
        status = 2
    finally:
        if server is not None:
            tail = server.stop()
            if tail:
                results["notes"].append(f"the measured server logged a traceback: {tail[-300:]}")

    if status == 0 and not args.no_profile:
        py_spy = VENV_BIN / "py-spy" if (VENV_BIN / "py-spy").is_file() else shutil.which("py-spy")
        if py_spy:
            run.quiet()
            log("profile: a server of its own with py-spy attached (cold, steady, writes)")
            try:
                results["profile"] = phase_profile(run, folder, Path(py_spy))
            except (RuntimeError, OSError) as exc:
                results["notes"].append(f"the profile failed: {exc}")
        else:
            results["notes"].append("py-spy is not installed (`.venv/bin/pip install py-spy`): no profile")

    results["server_errors"] = SERVER_ERRORS
    run.write_requests(out / "requests.csv")
    results["requests_file"] = str((out / "requests.csv").relative_to(REPO)) if out.is_relative_to(REPO) else \
        str(out / "requests.csv")
    used = request_pool.distinct_stats(run.used)
    results["pool"]["used"] = used
    results["pool"]["wrapped"] = run.wrapped
    if status == 0:
        results["verdicts"] = verdicts(results)
        status = 0 if all(v["pass"] for v in results["verdicts"]) else 1
    else:
        results["verdicts"] = verdicts(results) if results.get("cold") else []
    source_at_end = source_hash()
    if source_at_end != source_at_start:
        results["source_changed"] = source_at_end
        results["notes"].insert(0, f"WARNING: src/selvedge changed during the run ({source_at_start} -> "
                                   f"{source_at_end}); the figures may mix versions, run again")
    steals = [c["cpu"]["steal_cores"] for c in results.get("cold") or []]
    if results.get("writes"):
        steals.append(results["writes"]["cpu"]["steal_cores"])
    steal = max(steals, default=0.0)
    others = [c["cpu"]["other_cores"] for c in results.get("cold") or []]
    if results.get("writes"):
        others.append(results["writes"]["cpu"]["other_cores"])
    for block in (results.get("steady") or {}).get("blocks", []):
        others.append(block["cpu"]["other_cores"])
    if max(others, default=0.0) > 0.2:
        results["notes"].append(f"other processes used up to {max(others):.2f} cores during a measured phase (of "
                                f"{os.cpu_count()}): the figures are disturbed; rerun on a quiet machine")
    if steal > 0.05:
        results["notes"].append(f"the hypervisor took up to {steal:.2f} cores (steal) during a phase: the VM was "
                                "descheduled, which adds to the latencies")
    if results.get("cold") or status == 0:
        markdown = render_markdown(results)
        print(markdown)
        if not args.no_write:
            write_results(HERE, markdown, results, log=log)
    return status


if __name__ == "__main__":
    sys.exit(main())
