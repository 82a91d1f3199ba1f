"""Benchmark of the catalogue service: search latency under load, saturation throughput, ingest throughput.

What the issue asks, on a catalogue of 10,000 samples seeded directly as rows
(bench/catalogue/seed.py):

* search latency (median, p95, p99, max) at an offered load of 100 requests/s
  from an open-loop generator on loopback, over a representative query mix
  (bench/catalogue/queries.py), overall and per query kind — target p95 < 20 ms;
* the saturation throughput: closed loop with N = 1, 2, 4, 8, 16 concurrent
  clients, requests/s and p95 at each;
* ingest throughput of the real ``selvedge ingest`` on synthetic captures
  (10 x 512² and 2 x 2048², 8 lights), with a per-stage split.

The server is the real CLI (``selvedge serve --catalogue DIR --port N``) in a
subprocess on 127.0.0.1.  The generator is one asyncio process with a
minimal HTTP/1.1 client (bench/catalogue/loadgen.py); it shares the
machine's cores with the server, and the report gives both processes' CPU.

Results go to stdout, ``bench/catalogue/results.md`` and
``bench/catalogue/results.json``.  See bench/README.md.

Usage::

    .venv/bin/python bench/catalogue/run.py              # full (~4 min, plus seeding once)
    .venv/bin/python bench/catalogue/run.py --quick      # 10 s open loop, short levels, 3 + 1 ingests
    .venv/bin/python bench/catalogue/run.py --skip-ingest
    .venv/bin/python bench/catalogue/run.py --reseed     # rebuild the 10k catalogue
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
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
sys.path.insert(1, str(HERE.parent))

import ingest_bench  # noqa: E402
from machine import (  # noqa: E402
    busy_seconds,
    free_port,
    host_info,
    own_cpu_seconds,
    package_versions,
    source_hash,
    wakeup_jitter,
    write_results,
)
import loadgen  # noqa: E402
import queries  # noqa: E402
import seed  # noqa: E402

VENV_BIN = Path(sys.executable).parent
SELVEDGE = VENV_BIN / "selvedge"

TARGET_RATE = 100.0  # requests/s offered
TARGET_P95_MS = 20.0
LEVELS = (1, 2, 4, 8, 16)


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- machine


def machine_info() -> dict:
    info = host_info()
    info["sqlite"] = sqlite3.sqlite_version
    info["versions"] = package_versions(("numpy", "sqlalchemy", "alembic", "fastapi", "starlette", "uvicorn",
                                         "pydantic", "anyio", "h11", "httptools", "uvloop", "orjson", "httpx",
                                         "opencv-python-headless", "opencv-python", "scipy"))
    return info




class CpuWindow:
    """CPU used by the server, by this generator and by everything else during one phase."""

    def __init__(self, server_pid: int) -> None:
        self.pid = server_pid
        self.wall = time.perf_counter()
        self.busy = busy_seconds()
        self.server = loadgen.process_cpu_seconds(server_pid)
        self.own = own_cpu_seconds()

    def stop(self) -> dict:
        wall = time.perf_counter() - self.wall
        busy = busy_seconds() - self.busy
        server = loadgen.process_cpu_seconds(self.pid) - self.server
        own = own_cpu_seconds() - self.own
        cores = os.cpu_count() or 1
        return {"wall_s": wall, "server_cpu_s": server, "generator_cpu_s": own,
                "other_cpu_s": max(0.0, busy - server - own), "server_cores": server / wall,
                "generator_cores": own / wall, "other_cores": max(0.0, busy - server - own) / wall,
                "machine_cores": cores}


# --------------------------------------------------------------------------- server




def serve_command(catalogue: Path, port: int, how: str = "cli", workers: int = 1) -> list[str]:
    if how == "library":  # the same app and settings without the CLI (for when the CLI is broken)
        code = ("import sys; from pathlib import Path; from selvedge.server import run; "
                "from selvedge.server.settings import Settings; "
                "run(Settings(catalogue=Path(sys.argv[1]), port=int(sys.argv[2]), workers=int(sys.argv[3])))")
        return [sys.executable, "-c", code, str(catalogue), str(port), str(workers)]
    command = [str(SELVEDGE), "serve", "--catalogue", str(catalogue), "--port", str(port)]
    return command + (["--workers", str(workers)] if workers > 1 else [])


def serve_available() -> tuple[bool, str]:
    done = subprocess.run([str(SELVEDGE), "serve", "--help"], capture_output=True, text=True)
    return done.returncode == 0, (done.stderr or done.stdout).strip()[-300:]


class Server:
    """``selvedge serve`` in a subprocess; stopped with SIGINT (then SIGKILL) by its own pid."""

    def __init__(self, command: list[str], port: int, log_path: Path) -> None:
        self.command, self.port = command, port
        self.log_path = log_path
        self.handle = open(log_path, "w")
        self.started = time.perf_counter()
        self.process = subprocess.Popen(command, stdout=self.handle, stderr=subprocess.STDOUT, cwd=REPO)

    def wait_ready(self, timeout: float = 90.0) -> float:
        """Seconds from start to the first answer of /api/samples."""
        import urllib.error
        import urllib.request

        deadline = self.started + timeout
        url = f"http://127.0.0.1:{self.port}/api/health"
        while time.perf_counter() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"server exited with {self.process.returncode}: "
                                   f"{self.log_path.read_text()[-2000:]}")
            try:
                with urllib.request.urlopen(url, timeout=2) as response:
                    if response.status == 200:
                        return time.perf_counter() - self.started
            except (urllib.error.URLError, ConnectionError, OSError):
                time.sleep(0.1)
        raise RuntimeError(f"server not ready after {timeout:.0f} s: {self.log_path.read_text()[-2000:]}")

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(5)
        self.handle.close()


# --------------------------------------------------------------------------- measurements


def _summaries(samples: list[loadgen.Sample], *, measure: str = "latency") -> dict:
    kinds = [k for k in queries.MIX if any(s.kind == k for s in samples)]
    return {"all": loadgen.summarise(samples, measure=measure),
            "by_kind": {k: loadgen.summarise([s for s in samples if s.kind == k], measure=measure) for k in kinds}}


async def check_responses(client, pools: queries.Pools) -> dict:
    """One request of each kind: status 200, a JSON envelope; plus one /files blob. Returns facts per kind."""
    import numpy as np

    rng = np.random.default_rng(99)
    facts = {}
    thumbnail = None
    for kind in queries.MIX:
        path = queries.make_request(kind, pools, rng)
        status, body, _ = await client.get(path)
        if status != 200:
            raise RuntimeError(f"{path}: HTTP {status}: {body[:300]!r}")
        payload = json.loads(body)
        if "data" not in payload or "meta" not in payload:
            raise RuntimeError(f"{path}: not a {{data, meta}} envelope: {body[:300]!r}")
        meta = payload["meta"]
        facts[kind] = {"path": path, "bytes": len(body), "items": len(payload["data"]),
                       "total": meta.get("total"), "facets": sorted((meta.get("facets") or {}).keys())}
        for item in payload["data"]:
            thumbnail = thumbnail or item.get("thumbnail")
    if thumbnail:
        status, body, _ = await client.get(thumbnail)
        facts["files"] = {"path": thumbnail, "status": status, "bytes": len(body)}
        if status != 200:
            raise RuntimeError(f"{thumbnail}: HTTP {status}")
    return facts


async def _warm(client, pools, seconds: float) -> dict:
    await client.warm(8)
    warm = await loadgen.closed_loop(client, queries.QueryMix(pools, seed=2), 2, seconds, warmup=0.0)
    return {"requests": len(warm.samples), "errors": sum(1 for s in warm.samples if not 200 <= s.status < 300)}


async def _floor(client, path: str, n: int = 100) -> dict:
    """Unloaded service time of a request that does (almost) nothing: the framework's and HTTP layer's floor."""
    samples = []
    loop = asyncio.get_running_loop()
    for _ in range(n):
        t0 = loop.time()
        status, body, sent = await client.get(path)
        samples.append(loadgen.Sample("floor", t0, sent, loop.time(), status, len(body)))
    return {"path": path, **loadgen.summarise(samples)}


async def phase_open_loop(args, port: int, server_pid: int, pools: queries.Pools, rate: float, duration: float,
                          *, first: bool) -> dict:
    client = loadgen.make_client(args.client, "127.0.0.1", port, timeout=args.timeout)
    result: dict = {"client": client.name}
    try:
        if first:
            # The first search builds the server's in-memory index: the cost a request pays after a write.
            t0 = time.perf_counter()
            await client.get("/api/samples")
            result["first_search_ms"] = (time.perf_counter() - t0) * 1e3
            t0 = time.perf_counter()
            await client.get(f"/api/samples/{pools.ids[0]}/similar?by=surface")
            result["first_similar_ms"] = (time.perf_counter() - t0) * 1e3
            result["responses"] = await check_responses(client, pools)
        log(f"  warm-up: {args.warmup:.0f} s closed loop, 2 clients")
        result["warmup"] = await _warm(client, pools, args.warmup)
        if first:
            result["floor"] = [await _floor(client, "/api/vocabulary"), await _floor(client, "/api/health")]
        n = int(round(rate * duration))
        log(f"  open loop: {rate:g} requests/s ({args.arrivals}) for {duration:g} s = {n} requests")
        requests = queries.QueryMix(pools, seed=3).take(n)
        window = CpuWindow(server_pid)
        phase = await loadgen.open_loop(client, requests, rate, arrivals=args.arrivals, seed=4)
        cpu = window.stop()
        lag = [(s.sent - s.scheduled) * 1e3 for s in phase.samples]
        summary = _summaries(phase.samples)
        result.update({
            "rate": rate, "duration_s": duration, "arrivals": args.arrivals, "requests": n,
            "achieved_rate": n / phase.wall_s if phase.wall_s else 0.0, "wall_s": phase.wall_s,
            "send_lag_ms": {"median": loadgen.percentile(lag, 50), "p99": loadgen.percentile(lag, 99),
                            "max": max(lag) if lag else 0.0},
            "service": _summaries(phase.samples, measure="service")["all"],
            "connections_opened": getattr(client, "opened", None), "stale_retries": getattr(client, "retries", None),
            "service_by_kind": _summaries(phase.samples, measure="service")["by_kind"], "cpu": cpu, **summary,
        })
        overall = summary["all"]
        result["pass"] = overall["p95_ms"] < TARGET_P95_MS and overall["errors"] == 0
        log(f"    median {overall['median_ms']:.1f} ms, p95 {overall['p95_ms']:.1f} ms, p99 {overall['p99_ms']:.1f} ms, "
            f"max {overall['max_ms']:.1f} ms, errors {overall['errors']}; server {cpu['server_cores']:.2f} cores, "
            f"generator {cpu['generator_cores']:.2f}, other {cpu['other_cores']:.2f}")
    finally:
        await client.close()
    return result


async def phase_closed_loop(args, port: int, server_pid: int, pools: queries.Pools) -> dict:
    client = loadgen.make_client(args.client, "127.0.0.1", port, timeout=args.timeout)
    try:
        log(f"  warm-up: {args.warmup:.0f} s closed loop, 2 clients")
        warm = await _warm(client, pools, args.warmup)
        levels = []
        for workers in args.levels:
            window = CpuWindow(server_pid)
            phase = await loadgen.closed_loop(client, queries.QueryMix(pools, seed=10 + workers), workers,
                                              args.level_duration, warmup=args.level_warmup)
            cpu = window.stop()
            summary = _summaries(phase.samples, measure="service")
            completed = phase.extra["completed_in_window"]
            rps = completed / phase.extra["window_s"] if phase.extra["window_s"] else 0.0
            levels.append({"clients": workers, "requests_per_s": rps, "window_s": phase.extra["window_s"],
                           "cpu": cpu, **summary})
            log(f"  closed loop, {workers:2d} clients: {rps:6.1f} requests/s, median {summary['all']['median_ms']:.1f} ms, "
                f"p95 {summary['all']['p95_ms']:.1f} ms; server {cpu['server_cores']:.2f} cores, "
                f"generator {cpu['generator_cores']:.2f}, other {cpu['other_cores']:.2f}")
    finally:
        await client.close()
    good = [lv for lv in levels if lv["all"]["errors"] == 0] or levels
    best = max(good, key=lambda level: level["requests_per_s"])
    return {"levels": levels, "duration_s": args.level_duration, "warmup": warm,
            "saturation_rps": best["requests_per_s"], "saturation_clients": best["clients"]}


def with_server(args, folder: Path, out: Path, name: str, results: dict, work):
    """Start a fresh ``selvedge serve``, run ``work(port, pid)`` (a coroutine factory), stop the server."""
    port = free_port()
    command = serve_command(folder, port, args.server, args.workers)
    results.setdefault("server_command", [Path(command[0]).name, *command[1:]] if args.server == "cli" else
                       ["python", "-c", "selvedge.server.run(Settings(...))", *command[3:]])
    log(f"server ({name}): {' '.join(command[:2])} ... --port {port}")
    log_path = out / f"catalogue-serve-{name}.log"
    server = Server(command, port, log_path)
    try:
        ready = server.wait_ready()
        results.setdefault("server_ready_s", ready)
        log(f"  ready in {ready:.1f} s")
        return asyncio.run(work(port, server.process.pid))
    finally:
        server.stop()
        text = log_path.read_text(errors="replace")
        if "Traceback" in text:
            kinds = sorted({line.strip() for line in text.splitlines()
                            if line[:1].isalpha() and ("Error" in line.split(":", 1)[0])})[:3]
            results["notes"].append(f"the server logged {text.count('Traceback')} traceback(s) in the {name} phase "
                                    f"({log_path.name}): {'; '.join(kinds)[:300]}")


def measure_service(args, folder: Path, out: Path, pools: queries.Pools, results: dict) -> dict:
    service: dict = {}
    service["open_loop"] = with_server(
        args, folder, out, "open-loop", results,
        lambda port, pid: phase_open_loop(args, port, pid, pools, args.rate, args.duration, first=True))
    service["client"] = service["open_loop"].pop("client")
    for key in ("first_search_ms", "first_similar_ms", "responses", "floor"):
        service[key] = service["open_loop"].pop(key, None)
    sweep = []
    for rate in args.sweep:
        sweep.append(with_server(
            args, folder, out, f"open-loop-{rate:g}", results,
            lambda port, pid, rate=rate: phase_open_loop(args, port, pid, pools, rate, args.sweep_duration,
                                                         first=False)))
    service["sweep"] = sweep
    service["closed_loop"] = with_server(args, folder, out, "closed-loop", results,
                                         lambda port, pid: phase_closed_loop(args, port, pid, pools))
    return service


def run_ingest(args, out: Path) -> dict:
    plan = ingest_bench.capture_plan(args.quick)
    log(f"ingest: {len(plan)} synthetic captures")
    folders = ingest_bench.ensure_captures(out / "ingest-captures", plan, log=log)
    started = time.perf_counter()
    help_walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([str(SELVEDGE), "--help"], capture_output=True, check=True)
        help_walls.append(time.perf_counter() - t0)
    runs = ingest_bench.ingest_cli(SELVEDGE, folders, out / "catalogue-ingest", log=log)
    small = [f for f in folders if f.name.startswith("c512")]
    log(f"  one `selvedge ingest` of the {len(small)} 512² folders")
    batch = ingest_bench.ingest_cli_batch(SELVEDGE, small, out / "catalogue-ingest-batch")
    log(f"    {batch['wall_s']:.2f} s ({batch['s_per_sample']:.2f} s per sample)")
    imports = ingest_bench.import_time(Path(sys.executable))
    log("ingest stages (in process, fresh interpreter):")
    stage_folders = [f for f in folders if f.name.startswith("c512")][:3] + \
        [f for f in folders if f.name.startswith("c2048")][:1]
    stages = ingest_bench.run_stages(stage_folders, out / "catalogue-ingest-stages")
    return {"plan": [{"folder": name, "size": size} for name, size, _ in plan], "cli_runs": runs,
            "cli": ingest_bench.summarise_cli(runs), "cli_startup_s": min(help_walls), "stages": stages,
            "batch_512": batch, "imports_s": imports,
            "wall_s": time.perf_counter() - started}


# --------------------------------------------------------------------------- report


def _ms(value: float) -> str:
    return f"{value:.1f}" if value == value else "–"


def _row(name: str, s: dict, bold: bool = False) -> str:
    b = "**" if bold else ""
    return (f"| {b}{name}{b} | {s['requests']} | {s['errors']} | {b}{_ms(s['median_ms'])}{b} | {b}{_ms(s['p95_ms'])}{b} "
            f"| {_ms(s['p99_ms'])} | {_ms(s['max_ms'])} |")


def render_markdown(results: dict) -> str:
    m = results["machine"]
    lines = ["# Catalogue service benchmark", ""]
    lines.append(f"Run {results['date']} ({'quick' if results['quick'] else 'full'}); selvedge sources "
                 f"{results['source_sha1']}.")
    cat = results["catalogue"]
    counts = cat["counts"]
    lines.append(f"Catalogue: {counts['samples']:,} samples seeded as rows ({counts['fibres']:,} fibre, "
                 f"{counts['tags']:,} tag, {counts['files']:,} file rows; {cat['database_bytes'] / 1e6:.0f} MB "
                 f"SQLite) — {'reused from cache' if cat.get('reused') else 'seeded in ' + format(cat['timings']['total_s'], '.1f') + ' s'}.")
    svc = results.get("service")
    if svc:
        lines.append(f"Server: `{' '.join(results['server_command'])}` on 127.0.0.1, ready in "
                     f"{results['server_ready_s']:.1f} s; generator: one asyncio process ({svc['client']}) on "
                     f"the same {m['cores']}-core machine.")
        lines.append("")
        ol = svc["open_loop"]
        a = ol["all"]
        verdict = "PASS" if ol["pass"] else "FAIL"
        lines += [f"## Search at {ol['rate']:g} requests/s (open loop, {ol['arrivals']} arrivals, "
                  f"{ol['duration_s']:g} s): p95 {a['p95_ms']:.1f} ms — target < {TARGET_P95_MS:g} ms: **{verdict}**", ""]
        lines.append("Latency from each request's scheduled send time to the last byte of its response (ms); "
                     "service = from the moment it was written to the socket (excludes the generator's own lag). "
                     "Errors are timeouts (10 s), resets and non-2xx answers.")
        lines.append("")
        lines += ["| query | requests | errors | median | p95 | p99 | max | service median / p95 |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|"]
        lines.append(_row("all", a, bold=True) + f" {_ms(ol['service']['median_ms'])} / {_ms(ol['service']['p95_ms'])} |")
        for kind, s in ol["by_kind"].items():
            sv = ol.get("service_by_kind", {}).get(kind)
            lines.append(_row(kind, s) + (f" {_ms(sv['median_ms'])} / {_ms(sv['p95_ms'])} |" if sv else " |"))
        cpu = ol["cpu"]
        lines.append("")
        lines.append(f"Offered {ol['rate']:g}/s, achieved {ol['achieved_rate']:.1f}/s; generator send lag median "
                     f"{ol['send_lag_ms']['median']:.2f} ms, p99 {ol['send_lag_ms']['p99']:.2f} ms; service time "
                     f"(sent → answered) median {ol['service']['median_ms']:.1f} ms, p95 {ol['service']['p95_ms']:.1f} ms. "
                     f"CPU: server {cpu['server_cores']:.2f} cores, generator {cpu['generator_cores']:.2f}, other "
                     f"processes {cpu['other_cores']:.2f} (of {cpu['machine_cores']}). Connections opened "
                     f"{ol.get('connections_opened')}, stale keep-alive retries {ol.get('stale_retries')}.")
        lines.append(f"First search after start (builds the in-memory index): {svc['first_search_ms']:.0f} ms; "
                     f"first similar: {svc['first_similar_ms']:.0f} ms.")
        if svc.get("floor"):
            lines.append("Floor (unloaded, 1 client, median / p95): " + "; ".join(
                f"`GET {f['path']}` {f['median_ms']:.1f} / {f['p95_ms']:.1f} ms" for f in svc["floor"])
                + " — the framework, uvicorn/h11 and loopback alone.")
        lines.append("")
        if svc.get("sweep"):
            lines += ["### Other offered rates (open loop, fresh server each)", "",
                      "| offered /s | achieved /s | requests | errors | median ms | p95 ms | p99 ms | max ms | server cores | < 20 ms |",
                      "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
            for run in [*svc["sweep"], ol]:
                s_ = run["all"]
                lines.append(f"| {run['rate']:g} | {run['achieved_rate']:.1f} | {s_['requests']} | {s_['errors']} | "
                             f"{_ms(s_['median_ms'])} | {_ms(s_['p95_ms'])} | {_ms(s_['p99_ms'])} | {_ms(s_['max_ms'])} | "
                             f"{run['cpu']['server_cores']:.2f} | {'PASS' if run['pass'] else 'FAIL'} |")
            lines.append("")
        cl = svc["closed_loop"]
        lines += [f"## Saturation (closed loop, {cl['duration_s']:g} s per level): "
                  f"**{cl['saturation_rps']:.0f} requests/s** (at {cl['saturation_clients']} "
                  f"client{'s' if cl['saturation_clients'] != 1 else ''})", ""]
        rates = [lv["requests_per_s"] for lv in cl["levels"]]
        if len(rates) > 1 and rates[-1] < 0.8 * max(rates):
            lines += [f"Throughput falls as clients are added ({max(rates):.0f} → {rates[-1]:.0f} requests/s): "
                      "more concurrent requests make the server slower, not busier (it stays on ~one core).", ""]
        lines += ["| clients | requests/s | median ms | p95 ms | p99 ms | errors | server cores | generator cores | other cores |",
                  "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for level in cl["levels"]:
            s, c = level["all"], level["cpu"]
            lines.append(f"| {level['clients']} | {level['requests_per_s']:.1f} | {_ms(s['median_ms'])} | "
                         f"{_ms(s['p95_ms'])} | {_ms(s['p99_ms'])} | {s['errors']} | {c['server_cores']:.2f} | "
                         f"{c['generator_cores']:.2f} | {c['other_cores']:.2f} |")
        one = next((lv for lv in cl["levels"] if lv["clients"] == 1), None)
        if one:
            lines += ["", "Unloaded service time per query kind (1 client, ms):", "",
                      "| query | requests | median | p95 | max | response bytes |", "|---|---:|---:|---:|---:|---:|"]
            for kind, s in one["by_kind"].items():
                lines.append(f"| {kind} | {s['requests']} | {_ms(s['median_ms'])} | {_ms(s['p95_ms'])} | "
                             f"{_ms(s['max_ms'])} | {s['mean_bytes']:,.0f} |")
        lines.append("")
    ing = results.get("ingest")
    if ing:
        lines += ["## Ingest (`selvedge ingest FOLDER --catalogue DIR`, one process per capture, fresh catalogue)", ""]
        lines += ["| capture | samples | s / sample (median) | min – max | samples / min | CPU user / sys per sample |",
                  "|---|---:|---:|---:|---:|---:|"]
        for size, s in ing["cli"].items():
            lines.append(f"| {size}² x 8 lights, 16-bit | {s['samples']} | {s['median_s']:.2f} | "
                         f"{s['min_s']:.2f} – {s['max_s']:.2f} | {s['samples_per_minute']:.1f} | "
                         f"{s['user_s_median']:.1f} / {s['sys_s_median']:.1f} s |")
        lines.append("")
        batch = ing.get("batch_512")
        if batch:
            lines.append(f"All {batch['samples']} 512² captures in one `selvedge ingest F1 F2 …`: {batch['wall_s']:.1f} s, "
                         f"{batch['s_per_sample']:.2f} s per sample, **{batch['samples_per_minute']:.1f} samples/min**.")
        lines.append(f"Fixed cost per CLI process: start-up (`selvedge --help`) {ing['cli_startup_s']:.2f} s; start-up "
                     f"and the imports an ingest needs {ing.get('imports_s', float('nan')):.2f} s; the rest of the gap "
                     "between the CLI figure and the in-process total below is opening (migrating) the catalogue "
                     "and first-call warm-up.")
        lines.append("")
        by_size = ing["stages"]["by_size"]
        sizes = list(by_size)
        lines += ["Where an ingest's time goes (in process, median of the runs; first run of the interpreter "
                  "dropped when there are more):", ""]
        lines += ["| stage | " + " | ".join(f"{s}² (s)" for s in sizes) + " |", "|---|" + "---:|" * len(sizes)]
        labels: list[str] = []
        for s in sizes:
            for label in by_size[s]["stages_s"]:
                if label not in labels:
                    labels.append(label)
        order = ["source digest", "read capture folder", "capture", "capture: read + decode", "capture: solve",
                 "capture: albedo, gloss, confidence maps", "capture: integrate",
                 "capture: height maps, record, report, writes", "derivatives", "photos for the web", "store",
                 "store: blobs (files)", "store: blobs (encoded)", "store: database (rows, FTS, commit)",
                 "store: full-text index"]
        labels = [l for l in order if l in labels] + [l for l in labels if l not in order]
        for label in labels:
            name = f"&nbsp;&nbsp;{label.split(': ', 1)[1]}" if ": " in label else f"**{label}**"
            cells = " | ".join(f"{by_size[s]['stages_s'].get(label, float('nan')):.3f}" for s in sizes)
            lines.append(f"| {name} | {cells} |")
        lines.append("| **total (ingest_capture)** | " + " | ".join(f"{by_size[s]['total_s']:.3f}" for s in sizes) + " |")
        lines.append("")
    lines += ["## Machine", ""]
    ram = m.get("ram_bytes")
    lines += [f"- CPU: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable) — the server, the generator "
              "and anything else running share them",
              f"- RAM: {ram / 1024**3:.1f} GiB" if ram else "- RAM: unknown",
              f"- Python {m['python']}, SQLite {m['sqlite']}",
              "- " + ", ".join(f"{k} {v}" for k, v in m["versions"].items()),
              f"- {m['platform']}; selvedge at {m.get('git', '?')}"]
    jitter = m.get("wakeup_jitter")
    if jitter:
        lines.append(f"- wake-up jitter: a 10 ms sleep wakes {jitter['p50_ms']:.2f} ms late (median), "
                     f"{jitter['p95_ms']:.1f} ms (p95), {jitter['p99_ms']:.1f} ms (p99), {jitter['max_ms']:.1f} ms (max)"
                     + (" — this VM schedules idle processes late, which adds to every latency figure here"
                        if jitter["p99_ms"] > 5 else ""))
    missing = [name for name in ("uvloop", "httptools") if name not in m["versions"]]
    if missing:
        lines.append(f"- not installed: {', '.join(missing)} (uvicorn runs on the asyncio loop and the pure-Python h11 parser)")
    for note in results.get("notes", []):
        lines.append(f"- note: {note}")
    lines.append("")
    return "\n".join(lines)


# --------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="10 s open loop, 3 s levels, 3 + 1 ingests")
    parser.add_argument("--skip-ingest", action="store_true", help="no ingest throughput")
    parser.add_argument("--skip-search", action="store_true", help="no search load (ingest only)")
    parser.add_argument("--reseed", action="store_true", help="rebuild the seeded catalogue")
    parser.add_argument("--count", type=int, default=10_000, help="samples in the seeded catalogue")
    parser.add_argument("--rate", type=float, default=TARGET_RATE, help="open-loop arrival rate, requests/s")
    parser.add_argument("--duration", type=float, help="open-loop seconds (default 30, quick 10)")
    parser.add_argument("--sweep", type=lambda s: tuple(float(v) for v in s.split(",") if v), default=None,
                        help="extra open-loop rates, each on a fresh server (default 25,50,75; quick none)")
    parser.add_argument("--sweep-duration", type=float, help="seconds per sweep rate (default 15)")
    parser.add_argument("--arrivals", choices=("poisson", "uniform"), default="poisson")
    parser.add_argument("--levels", type=lambda s: tuple(int(v) for v in s.split(",")), default=LEVELS,
                        help="closed-loop client counts (default 1,2,4,8,16)")
    parser.add_argument("--level-duration", type=float, help="seconds per closed-loop level (default 10, quick 3)")
    parser.add_argument("--warmup", type=float, help="warm-up seconds (default 5, quick 2)")
    parser.add_argument("--client", choices=("raw", "httpx"), default="raw", help="HTTP client of the generator")
    parser.add_argument("--workers", type=int, default=1, help="server processes (`selvedge serve --workers`)")
    parser.add_argument("--server", choices=("cli", "library"), default="cli",
                        help="start the server with `selvedge serve` (default) or selvedge.server.run directly")
    parser.add_argument("--timeout", type=float, default=10.0, help="per-request timeout, s (an error after it)")
    parser.add_argument("--out", type=Path, default=BENCH / "out", help="cache and scratch folder")
    parser.add_argument("--no-write", action="store_true", help="do not write results.md / results.json")
    args = parser.parse_args(argv)
    args.duration = args.duration or (10.0 if args.quick else 30.0)
    args.level_duration = args.level_duration or (3.0 if args.quick else 10.0)
    args.level_warmup = 0.5 if args.quick else 1.0
    args.sweep = args.sweep if args.sweep is not None else (() if args.quick else (25.0, 50.0, 75.0))
    args.sweep_duration = args.sweep_duration or 15.0
    args.warmup = args.warmup if args.warmup is not None else (2.0 if args.quick else 5.0)

    if not SELVEDGE.is_file():
        log(f"error: {SELVEDGE} not found; run make install")
        return 2
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    source_at_start = source_hash()
    log("machine: probing wake-up jitter (2 s)")
    machine = machine_info()
    machine["wakeup_jitter"] = wakeup_jitter()
    results: dict = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "quick": args.quick,
                     "source_sha1": source_at_start, "machine": machine, "notes": [],
                     "options": {k: (list(v) if isinstance(v, tuple) else str(v) if isinstance(v, Path) else v)
                                 for k, v in vars(args).items()}}

    folder = out / f"catalogue-{args.count // 1000}k" if args.count % 1000 == 0 else out / f"catalogue-{args.count}"
    log(f"catalogue: {folder}")
    manifest = seed.ensure_catalogue(folder, args.count, reseed=args.reseed, log=log)
    results["catalogue"] = {"folder": str(folder.relative_to(REPO)) if folder.is_relative_to(REPO) else str(folder),
                            **{k: manifest[k] for k in ("counts", "timings", "database_bytes", "reused")}}

    status = 0
    if not args.skip_search:
        ok, why = serve_available() if args.server == "cli" else (True, "")
        if not ok:
            log(f"error: `selvedge serve` is not available: {why}")
            return 2
        pools = queries.load_pools(folder / "catalogue.db")
        results["mix"] = {k: {"share_percent": v[0], "what": v[1]} for k, v in queries.MIX.items()}
        results["service"] = measure_service(args, folder, out, pools, results)
        if not results["service"]["open_loop"]["pass"]:
            status = 1

    if not args.skip_ingest:
        results["ingest"] = run_ingest(args, out)

    source_at_end = source_hash()
    if source_at_end != source_at_start:
        results["source_changed"] = source_at_end
        results["notes"].insert(0, f"WARNING: src/selvedge changed during the run ({source_at_start} -> "
                                   f"{source_at_end}); the figures mix versions, run again")
    other = results.get("service", {}).get("open_loop", {}).get("cpu", {}).get("other_cores", 0.0)
    if other > 0.2:
        results["notes"].append(f"other processes used {other:.2f} cores during the open-loop phase: "
                                "the figures are disturbed, rerun on a quiet machine")
    markdown = render_markdown(results)
    print(markdown)
    if not args.no_write:
        write_results(HERE, markdown, results, log=log)
    return status


if __name__ == "__main__":
    sys.exit(main())
