"""Where a search's time goes, in process, against the seeded catalogue (no HTTP).

For each query kind of the mix (bench/catalogue/queries.py) it runs
:func:`selvedge.catalogue.search.search` (or :func:`search.similar`) the way
the route does, and reports:

* wall time per call (median, p95) split into parse / SQL (time inside the
  DB-API cursor, from SQLAlchemy ``before/after_cursor_execute`` events) /
  the rest (ORM, Python);
* every SQL statement of one call, with its time: which of the facet counts,
  the total, the page of ids, the row loads dominates;
* optionally (``--cprofile KIND``) a cProfile of that kind's calls, top functions;
* optionally (``--explain``) SQLite's query plan for each statement.

Usage::

    .venv/bin/python bench/catalogue/profile_search.py                  # every kind, 30 calls each
    .venv/bin/python bench/catalogue/profile_search.py --kinds list,q_common --calls 50 --statements
    .venv/bin/python bench/catalogue/profile_search.py --cprofile list
"""

from __future__ import annotations

import argparse
import cProfile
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


class SqlTimer:
    """Times every statement SQLAlchemy sends to the database."""

    def __init__(self, engine) -> None:
        from sqlalchemy import event

        self.records: list[tuple[str, float, dict | tuple]] = []
        self.enabled = True
        event.listen(engine, "before_cursor_execute", self._before)
        event.listen(engine, "after_cursor_execute", self._after)

    def _before(self, conn, cursor, statement, parameters, context, executemany):
        conn.info["bench_t0"] = time.perf_counter()

    def _after(self, conn, cursor, statement, parameters, context, executemany):
        if self.enabled:
            self.records.append((statement, time.perf_counter() - conn.info.pop("bench_t0"), parameters))

    def take(self) -> list[tuple[str, float, dict | tuple]]:
        records, self.records = self.records, []
        return records


def _label(statement: str) -> str:
    """A short name for a statement of search(): what it computes."""
    s = " ".join(statement.split())
    head = s[:300]
    if "bm25" in s and "count(*)" in head.lower() and "GROUP BY" not in s:
        return "total (count)"
    for facet in ("construction", "structure", "colour_family", "supplier", "source"):
        if f"GROUP BY samples.{facet}" in s:
            return f"facet {facet}"
    if "GROUP BY sample_fibres.fibre" in s:
        return "facet fibre"
    if "GROUP BY sample_tags.tag" in s:
        return "facet tag"
    if "CASE WHEN" in s and "GROUP BY" in s:
        return "facet weight"
    if head.startswith("SELECT count(*)"):
        return "total (count)"
    if head.startswith("SELECT samples.id") and "LIMIT" in s:
        return "page of ids"
    if head.startswith("SELECT samples.id, samples.surface_descriptor"):
        return "descriptor matrix load"
    if head.startswith("SELECT count(samples.id), max(samples.created_at)"):
        return "descriptor index key"
    if head.startswith("SELECT sample_fibres."):
        return "load fibres"
    if head.startswith("SELECT sample_tags."):
        return "load tags"
    if head.startswith("SELECT sample_files."):
        return "load files"
    if head.startswith("SELECT samples.id, samples.name") or head.startswith("SELECT samples.id AS"):
        return "load samples"
    return s[:60]


def run_kind(catalogue, kind: str, paths: list[str], timer: SqlTimer, *, profile: cProfile.Profile | None = None):
    from selvedge.catalogue import search

    walls, sql, parse_s = [], [], []
    per_statement: dict[str, list[float]] = defaultdict(list)
    counts: dict[str, int] = defaultdict(int)
    example: list = []
    for index, path in enumerate(paths):
        route, pairs = queries.params_of(path)
        timer.take()
        if profile:
            profile.enable()
        t0 = time.perf_counter()
        with catalogue.session() as session:
            if route.endswith("/similar"):
                sample_id = route.split("/")[3]
                p0 = time.perf_counter()
                search.similar(session, sample_id=sample_id, by=dict(pairs).get("by", "surface"))
                parse_s.append(0.0)
            else:
                p0 = time.perf_counter()
                query = search.parse_query(pairs)
                parse_s.append(time.perf_counter() - p0)
                search.search(session, query)
        walls.append(time.perf_counter() - t0)
        if profile:
            profile.disable()
        records = timer.take()
        sql.append(sum(d for _, d, _ in records))
        for statement, duration, _ in records:
            per_statement[_label(statement)].append(duration)
        if index == len(paths) - 1:
            example = records
        counts["statements"] += len(records)
    n = len(paths)
    q = lambda v, p: sorted(v)[min(len(v) - 1, int(round(p * (len(v) - 1))))]  # noqa: E731
    return {
        "kind": kind, "calls": n,
        "wall_median_ms": statistics.median(walls) * 1e3, "wall_p95_ms": q(walls, 0.95) * 1e3,
        "sql_median_ms": statistics.median(sql) * 1e3, "python_median_ms": statistics.median(
            [w - s for w, s in zip(walls, sql, strict=True)]) * 1e3,
        "statements_per_call": counts["statements"] / n,
        "per_statement_ms": {k: {"calls_per_request": len(v) / n, "median_ms": statistics.median(v) * 1e3,
                                 "total_per_request_ms": sum(v) / n * 1e3}
                             for k, v in sorted(per_statement.items(), key=lambda kv: -sum(kv[1]))},
        "example": [(" ".join(s.split()), d * 1e3, p) for s, d, p in example],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--catalogue", type=Path, default=HERE.parent / "out" / "catalogue-10k")
    parser.add_argument("--kinds", default=",".join(queries.MIX), help="comma-separated query kinds")
    parser.add_argument("--calls", type=int, default=30, help="calls per kind (after 3 warm-up calls)")
    parser.add_argument("--statements", action="store_true", help="print every statement of one call per kind")
    parser.add_argument("--explain", action="store_true", help="with --statements: SQLite's query plan of each")
    parser.add_argument("--cprofile", metavar="KIND", help="cProfile the calls of this kind (top 30 by cumtime)")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)

    from selvedge.catalogue.store import open_catalogue

    catalogue = open_catalogue(args.catalogue, create=False)
    timer = SqlTimer(catalogue.engine)
    pools = queries.load_pools(args.catalogue / "catalogue.db")
    results = []
    for kind in args.kinds.split(","):
        import numpy as np

        rng = np.random.default_rng(7)
        paths = [queries.make_request(kind, pools, rng) for _ in range(args.calls + 3)]
        run_kind(catalogue, kind, paths[:3], timer)  # warm-up (caches, the descriptor index)
        profile = cProfile.Profile() if args.cprofile == kind else None
        result = run_kind(catalogue, kind, paths[3:], timer, profile=profile)
        results.append(result)
        print(f"{kind:13s} median {result['wall_median_ms']:7.2f} ms  p95 {result['wall_p95_ms']:7.2f} ms  "
              f"SQL {result['sql_median_ms']:7.2f} ms  other {result['python_median_ms']:6.2f} ms  "
              f"({result['statements_per_call']:.0f} statements)")
        for label, figures in result["per_statement_ms"].items():
            print(f"    {label:24s} {figures['total_per_request_ms']:7.2f} ms/request "
                  f"(x{figures['calls_per_request']:.0f}, median {figures['median_ms']:.2f} ms)")
        if args.statements:
            for statement, ms, params in result["example"]:
                print(f"      {ms:7.2f} ms  {statement[:400]}")
                if args.explain and statement.upper().startswith("SELECT"):
                    with catalogue.engine.connect() as connection:
                        raw = connection.connection.dbapi_connection
                        plan = raw.execute("EXPLAIN QUERY PLAN " + statement, params or ()).fetchall()
                        for row in plan:
                            print(f"                 plan: {row[3]}")
        if profile:
            out = io.StringIO()
            pstats.Stats(profile, stream=out).sort_stats("cumulative").print_stats(30)
            print(out.getvalue())
    catalogue.close()
    if args.json:
        args.json.write_text(json.dumps(results, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
