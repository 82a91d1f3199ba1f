"""Where a request's time goes in the whole app (FastAPI + search + presentation), in one thread.

The app from :func:`selvedge.server.app.create_app` is driven in process
through ``httpx.ASGITransport`` (no sockets, no uvicorn), with anyio's
worker threads replaced by inline calls so every step runs on the main
thread, where cProfile and ``perf_counter`` probes see it.  For each query
kind of the mix it reports the wall time per request and a split:

* ``search`` / ``similar`` / ``parse_query`` (selvedge.catalogue.search), of
  which ``sql`` is the time inside the DB-API cursor;
* ``present`` (building the response models: summaries, facets, links);
* ``serialize_response`` (FastAPI validating the returned model against the
  response_model and dumping it to JSON);
* the rest: routing, dependencies, middleware, the ASGI transport.

and, with ``--cprofile``, the time by package (own time of the functions of
each top-level package) and the top functions.  What it cannot see is
uvicorn's own HTTP layer (h11 parsing, the socket): compare the ``wall``
here with the unloaded service time of run.py (1 client) for that.

Usage::

    .venv/bin/python bench/catalogue/profile_server.py                      # every kind, 40 requests each
    .venv/bin/python bench/catalogue/profile_server.py --cprofile --kinds list,q_common
"""

from __future__ import annotations

import argparse
import asyncio
import cProfile
import functools
import io
import json
import pstats
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import queries  # noqa: E402
from profile_search import SqlTimer  # noqa: E402

PROBES = (
    ("selvedge.catalogue.search", "parse_query", "parse_query"),
    ("selvedge.catalogue.search", "search", "search"),
    ("selvedge.catalogue.search", "similar", "similar"),
    ("selvedge.catalogue.index", "current_index", "search: index lookup"),
    ("selvedge.server.present", "sample_summary", "present: summaries"),
    ("selvedge.server.present", "similar_sample", "present: summaries"),
    ("selvedge.server.present", "facets", "present: facets"),
    ("selvedge.server.present", "page_links", "present: links"),
    ("fastapi.routing", "serialize_response", "serialize_response"),
)


def _install_probes(totals: dict[str, float]) -> None:
    import importlib
    import inspect

    for module_name, name, label in PROBES:
        module = importlib.import_module(module_name)
        original = getattr(module, name, None)
        if original is None:
            continue
        if inspect.iscoroutinefunction(original):
            @functools.wraps(original)
            async def wrapper(*args, __original=original, __label=label, **kwargs):
                started = time.perf_counter()
                try:
                    return await __original(*args, **kwargs)
                finally:
                    totals[__label] += time.perf_counter() - started
        else:
            @functools.wraps(original)
            def wrapper(*args, __original=original, __label=label, **kwargs):
                started = time.perf_counter()
                try:
                    return __original(*args, **kwargs)
                finally:
                    totals[__label] += time.perf_counter() - started
        setattr(module, name, wrapper)
        # Modules that imported the function by name keep their own reference: patch those too.
        for other in list(sys.modules.values()):
            if other is not None and other is not module and getattr(other, name, None) is original:
                setattr(other, name, wrapper)


def _inline_threads() -> None:
    """Run anyio's worker-thread calls inline (one thread for the profiler)."""
    import anyio.to_thread

    async def run_sync(func, *args, abandon_on_cancel=False, cancellable=None, limiter=None):
        return func(*args)

    anyio.to_thread.run_sync = run_sync


def _package(filename: str) -> str:
    if "site-packages/" in filename:
        return filename.split("site-packages/", 1)[1].split("/", 1)[0].split(".")[0]
    if "/src/selvedge/" in filename:
        parts = filename.split("/src/selvedge/", 1)[1].split("/")
        return "selvedge." + (parts[0].removesuffix(".py") if len(parts) == 1 else parts[0] + "." + parts[1].removesuffix(".py"))
    if filename.startswith("<") or filename == "~":
        return "builtins / C"
    return "stdlib"


def by_package(profile: cProfile.Profile, calls: int) -> list[tuple[str, float]]:
    stats = pstats.Stats(profile)
    totals: dict[str, float] = defaultdict(float)
    for (filename, _, _), (_, _, tottime, _, _) in stats.stats.items():
        totals[_package(filename)] += tottime
    return sorted(((k, v / calls * 1e3) for k, v in totals.items()), key=lambda kv: -kv[1])


async def _run(args) -> list[dict]:
    import httpx
    import numpy as np

    from selvedge.server.app import create_app
    from selvedge.server.settings import Settings

    _inline_threads()
    totals: dict[str, float] = defaultdict(float)
    _install_probes(totals)
    app = create_app(Settings(catalogue=args.catalogue))
    pools = queries.load_pools(args.catalogue / "catalogue.db")
    results = []
    async with app.router.lifespan_context(app):
        timer = SqlTimer(app.state.catalogue.engine)
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://bench") as client:
            for kind in args.kinds.split(","):
                rng = np.random.default_rng(11)
                paths = [queries.make_request(kind, pools, rng) for _ in range(args.calls + 3)]
                for path in paths[:3]:  # warm-up: the in-memory index, caches
                    response = await client.get(path)
                    response.raise_for_status()
                totals.clear()
                timer.take()
                profile = cProfile.Profile() if args.cprofile else None
                walls = []
                for path in paths[3:]:
                    if profile:
                        profile.enable()
                    started = time.perf_counter()
                    response = await client.get(path)
                    walls.append(time.perf_counter() - started)
                    if profile:
                        profile.disable()
                    if response.status_code != 200:
                        raise RuntimeError(f"{path}: {response.status_code} {response.text[:200]}")
                sql = sum(d for _, d, _ in timer.take())
                n = len(walls)
                split = {label: value / n * 1e3 for label, value in totals.items()}
                split["sql (inside search/similar)"] = sql / n * 1e3
                accounted = sum(split.get(k, 0.0) for k in ("parse_query", "search", "similar", "present: summaries",
                                                             "present: facets", "present: links",
                                                             "serialize_response"))
                split["rest (routing, deps, middleware, ASGI)"] = statistics.mean(walls) * 1e3 - accounted
                result = {"kind": kind, "requests": n, "wall_median_ms": statistics.median(walls) * 1e3,
                          "wall_mean_ms": statistics.mean(walls) * 1e3, "split_mean_ms": split,
                          "response_bytes": len(response.content)}
                if profile:
                    result["by_package_ms"] = by_package(profile, n)
                    out = io.StringIO()
                    pstats.Stats(profile, stream=out).sort_stats("tottime").print_stats(args.top)
                    result["top_tottime"] = out.getvalue()
                results.append(result)
                print(f"{kind:13s} wall median {result['wall_median_ms']:6.2f} ms, mean {result['wall_mean_ms']:6.2f} ms"
                      f"  ({result['response_bytes']:,} bytes)")
                for label, value in sorted(split.items(), key=lambda kv: -kv[1]):
                    print(f"    {label:42s} {value:6.2f} ms")
                if profile:
                    print("    own time by package (ms/request): " + ", ".join(
                        f"{k} {v:.2f}" for k, v in result["by_package_ms"][:12]))
                    if args.show_top:
                        print(result["top_tottime"])
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--catalogue", type=Path, default=HERE.parent / "out" / "catalogue-10k")
    parser.add_argument("--kinds", default=",".join(queries.MIX))
    parser.add_argument("--calls", type=int, default=40)
    parser.add_argument("--cprofile", action="store_true", help="profile: time by package and top functions")
    parser.add_argument("--show-top", action="store_true", help="with --cprofile: print the top functions")
    parser.add_argument("--top", type=int, default=25)
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    results = asyncio.run(_run(args))
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
