"""A bounded property-based fuzz of the real server over its own OpenAPI schema, with Schemathesis.

Schemathesis (``st run``, as a developer runs it) reads /openapi.json from a server on loopback and runs
its four phases — the schema's examples, coverage (boundary values, unsupported methods, missing headers),
Hypothesis fuzzing of every operation, and stateful sequences along the schema's links — for at most
:data:`MAX_TIME` seconds, with a valid write token on every request (its ``ignored_auth`` check also
sends requests without one). It must find nothing: no 5xx, no response outside its documented status
codes, content types, headers and body schemas, no ``Allow`` that names undocumented methods, no schema-
invalid request accepted.

One check is left out, ``positive_data_acceptance`` (a schema-valid request must get a 2xx): what the
server refuses there it refuses for reasons a schema cannot carry, each a documented 400 with a message —
a capture zip must hold a capture, filter and metadata values must be in the U3M vocabulary, a range
must not be the wrong way round (OpenAPI has no constraint between two parameters).

The server gets its own catalogue: the fuzz deletes and edits samples with its token.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from .conftest import _build_catalogue, start_server, stop_server

ST = Path(sys.executable).with_name("st")
#: The run's time budget, seconds (the phases before fuzzing take ~15 s; fuzzing and stateful share the rest).
MAX_TIME = 35
#: A fixed seed, so a failure can be replayed (`st run … --seed`); the time budget still bounds the run.
SEED = 20261217
CHECKS = ("not_a_server_error", "status_code_conformance", "content_type_conformance",
          "response_headers_conformance", "response_schema_conformance", "negative_data_rejection",
          "missing_required_header", "unsupported_method", "allow_header_conformance", "use_after_free",
          "ensure_resource_availability", "ignored_auth")


def test_fuzz_finds_no_server_error_and_no_schema_violation(backend, tmp_path):
    database_url = backend.url(tmp_path / "catalogue")
    root, _captures, ids, token = _build_catalogue(tmp_path, database_url)
    log = tmp_path / "server.log"
    process, url = start_server(root, log, database_url=database_url)
    report = tmp_path / "report.json"
    try:
        run = subprocess.run(
            [str(ST), "run", f"{url}/openapi.json", "--header", f"Authorization: Bearer {token}",
             "--checks", ",".join(CHECKS), "--max-time", str(MAX_TIME), "--workers", "1", "--seed", str(SEED),
             "--request-timeout", "30", "--report", "json", "--report-json-path", str(report), "--no-color"],
            cwd=tmp_path, capture_output=True, text=True, timeout=MAX_TIME + 120,
            env={**os.environ, "NO_PROXY": "127.0.0.1", "no_proxy": "127.0.0.1"},
        )
    finally:
        stop_server(process, log)  # also fails the test on any traceback in the server's log
    summary = json.loads(report.read_text())
    output = run.stdout[-12_000:] + run.stderr[-4_000:]
    assert summary["failures"] == [] and summary["errors"] == [], output
    assert run.returncode == 0 and summary["exit_code"] == 0, output
    operations = summary["operations"]
    assert operations["tested"] == operations["total"] == 12 and operations["errored"] == 0, operations
    assert all(phase["status"] in ("success", "skipped") for phase in summary["phases"].values()), summary["phases"]
    assert summary["phases"]["fuzzing"]["status"] == "success" and summary["phases"]["stateful"]["status"] == "success"
    assert summary["test_cases"]["generated"] >= 300, summary["test_cases"]  # it did run, not just start
    assert summary["running_time"] <= MAX_TIME + 15, summary["running_time"]
