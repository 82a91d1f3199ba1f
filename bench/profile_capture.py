"""Where a capture run spends its time (and memory): per-stage timings and a cProfile.

Runs :func:`selvedge.capture.pipeline.run_capture` in this process with the
pipeline's helpers wrapped by ``time.perf_counter`` probes (wall time per call,
concurrent calls overlap) and, with ``--rss``, a sampler of this process's RSS
every 20 ms so each stage's peak memory is known.  ``--cprofile N`` prints the
top N functions by cumulative time (main thread only: the worker threads of
the decode/solve/write pools are not seen by cProfile, the probes are).

    .venv/bin/python bench/profile_capture.py bench/out/capture-2048 --method ls --rss
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import io
import itertools
import pstats
import resource
import tempfile
import threading
import time
from pathlib import Path

from selvedge.capture import integration, pipeline, quality, report
from selvedge.maps import encoding

PROBES = {
    pipeline: ["_check_sizes", "_load_mask", "_load_stack", "_solve_tiles", "_albedo_scale", "_preview",
               "write_png", "write_tiff", "read_capture_folder", "atomic_directory"],
    integration: ["gradients_from_normals", "integrate_gradients"],
    encoding: ["linear_to_srgb", "quantize", "encode_normals", "encode_height"],
    quality: ["summary_statistics", "confidence_channels", "residual_histogram"],
    report: ["render_report"],
}


class Probe:
    def __init__(self) -> None:
        self.calls: list[tuple[str, float, float, int, float, float]] = []  # name, start, end, peak RSS, user, sys
        self.lock = threading.Lock()
        self.rss_now = 0
        self.rss_peak_since: dict[int, int] = {}
        self.tokens = itertools.count()
        self.peak = 0

    def wrap(self, module, name: str) -> None:
        original = getattr(module, name)
        if name == "atomic_directory":
            return  # a context manager; the write stage is timed by its parts
        label = f"{module.__name__.rsplit('.', 1)[-1]}.{name}"

        @functools.wraps(original)
        def timed(*args, **kwargs):
            token = next(self.tokens)
            with self.lock:
                self.rss_peak_since[token] = self.rss_now
            before = resource.getrusage(resource.RUSAGE_SELF)
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                end = time.perf_counter()
                after = resource.getrusage(resource.RUSAGE_SELF)
                with self.lock:
                    peak = self.rss_peak_since.pop(token)
                    self.calls.append((label, start, end, peak, after.ru_utime - before.ru_utime,
                                       after.ru_stime - before.ru_stime))

        setattr(module, name, timed)

    def sample_rss(self, stop: threading.Event, interval: float = 0.02) -> None:
        page = 4096
        with open("/proc/self/statm") as statm:
            while not stop.is_set():
                statm.seek(0)
                rss = int(statm.read().split()[1]) * page
                with self.lock:
                    self.rss_now = rss
                    for token, peak in self.rss_peak_since.items():
                        if rss > peak:
                            self.rss_peak_since[token] = rss
                    self.peak = max(self.peak, rss)
                stop.wait(interval)


def main() -> None:
    parser = argparse.ArgumentParser(description="Profile one capture run in process.")
    parser.add_argument("folder", type=Path)
    parser.add_argument("--method", default="ls")
    parser.add_argument("--rss", action="store_true", help="sample RSS every 20 ms")
    parser.add_argument("--cprofile", type=int, default=0, help="print the top N functions (cumulative)")
    args = parser.parse_args()

    probe = Probe()
    for module, names in PROBES.items():
        for name in names:
            probe.wrap(module, name)
    stop = threading.Event()
    sampler = None
    if args.rss:
        sampler = threading.Thread(target=probe.sample_rss, args=(stop,), daemon=True)
        sampler.start()
        time.sleep(0.05)
    marks: list[tuple[str, int, int, float]] = []

    def progress(stage: str, done: int, total: int) -> None:
        marks.append((stage, done, total, time.perf_counter()))

    profiler = cProfile.Profile() if args.cprofile else None
    with tempfile.TemporaryDirectory() as scratch:
        start = time.perf_counter()
        if profiler:
            profiler.enable()
        pipeline.run_capture(args.folder, Path(scratch) / "maps", method=args.method, progress=progress)
        if profiler:
            profiler.disable()
        end = time.perf_counter()
    stop.set()
    if sampler:
        sampler.join()

    usage = resource.getrusage(resource.RUSAGE_SELF)
    print(f"process CPU so far: user {usage.ru_utime:.2f} s, sys {usage.ru_stime:.2f} s")
    print(f"run_capture {args.method}: {end - start:.2f} s" + (f", peak RSS {probe.peak / 2**30:.2f} GiB" if args.rss else ""))
    stages: dict[str, list[float]] = {}
    for stage, _done, _total, t in marks:
        stages.setdefault(stage, []).append(t)
    print("\nstages (progress callback, first to last call):")
    for stage, ts in stages.items():
        print(f"  {stage:<10} {ts[0] - start:7.2f} .. {ts[-1] - start:7.2f} s  ({ts[-1] - ts[0]:.2f} s)")
    print("\nprobed calls (wall, start offset, process user/sys CPU while running, peak RSS while running):")
    for label, s, e, peak, user, system in sorted(probe.calls, key=lambda c: c[1]):
        rss = f"  {peak / 2**30:5.2f} GiB" if args.rss else ""
        print(f"  {label:<34} {e - s:7.3f} s  @ {s - start:6.2f}  user {user:6.2f} sys {system:5.2f}{rss}")
    totals: dict[str, float] = {}
    for label, s, e, *_ in probe.calls:
        totals[label] = totals.get(label, 0.0) + (e - s)
    print("\ntotal per function (calls in threads overlap):")
    for label, total in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {label:<34} {total:7.3f} s")
    if profiler:
        buffer = io.StringIO()
        pstats.Stats(profiler, stream=buffer).sort_stats("cumulative").print_stats(args.cprofile)
        print(buffer.getvalue())


if __name__ == "__main__":
    main()
