"""What the benchmarks share: the machine and sources they measured, the catalogue benchmark's server helpers, writing results."""

from __future__ import annotations

import hashlib
import os
import platform
import socket
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def busy_seconds() -> float:
    """CPU seconds all processes have used since boot, from /proc/stat (0 if unreadable)."""
    try:
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return 0.0
    user, nice, system, idle, iowait, irq, softirq, steal = (fields + [0] * 8)[:8]
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def source_hash() -> str:
    """SHA-1 of the package's Python sources (others may edit them while we measure)."""
    digest = hashlib.sha1()
    for path in sorted((REPO / "src" / "selvedge").rglob("*.py")):
        digest.update(str(path.relative_to(REPO)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def host_info() -> dict:
    """Platform, Python, CPU model, cores, RAM and the git state of src/."""
    info: dict = {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu": "unknown",
        "cores": os.cpu_count(),
        "cores_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
    }
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                info["cpu"] = line.split(":", 1)[1].strip()
                break
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                info["ram_bytes"] = int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--", "src"],
                               capture_output=True, text=True)
        info["git"] = head.stdout.strip() + (" + uncommitted changes in src/" if dirty.stdout.strip() else "")
    except OSError:
        pass
    return info


def catalogue_bench():
    """bench/catalogue/run.py as a module (its Server, free_port, serve_command, seed), not imported as ``run``."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("catalogue_bench_run", REPO / "bench" / "catalogue" / "run.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_results(folder: Path, markdown: str, results: dict, *, log) -> None:
    """results.md and results.json into ``folder`` (the benchmark's own)."""
    import json

    (folder / "results.md").write_text(markdown, encoding="utf-8")
    (folder / "results.json").write_text(json.dumps(results, indent=2, default=str), encoding="utf-8")
    log(f"wrote {folder / 'results.md'} and {folder / 'results.json'}")


def run_json_probe(code: str) -> dict | None:
    """Run ``code`` in a fresh interpreter and parse the JSON it prints; None when it fails."""
    import json
    import sys

    try:
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        return json.loads(done.stdout)
    except (OSError, subprocess.CalledProcessError, ValueError):
        return None


def package_versions(names) -> dict[str, str]:
    """The installed version of each distribution in ``names`` that is installed."""
    from importlib import metadata

    versions = {}
    for name in names:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return versions


_JITTER_PROBE = r"""
import json, time
lags = []
for _ in range(200):
    due = time.perf_counter() + 0.01
    time.sleep(0.01)
    lags.append((time.perf_counter() - due) * 1e3)
lags.sort()
print(json.dumps({"p50_ms": lags[100], "p95_ms": lags[190], "p99_ms": lags[198], "max_ms": lags[-1]}))
"""


def wakeup_jitter() -> dict | None:
    """How late a 10 ms sleep wakes up, in a fresh interpreter on the idle machine (VMs can be very late)."""
    return run_json_probe(_JITTER_PROBE)


def own_cpu_seconds() -> float:
    """User + system CPU seconds of this process."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def free_port() -> int:
    """A TCP port free on loopback now (another process may take it before it is bound again)."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]
