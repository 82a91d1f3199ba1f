"""A server whose field registry has a field the front end has never heard of, for the browser tests.

``REGISTRY`` is the catalogue's fields plus ``season`` (a list facet with its own vocabulary). The
catalogue is built with it (``open_catalogue(root, fields=REGISTRY)`` + ``ingest_capture``) and served by
uvicorn in a subprocess on loopback, whose app is ``create_app()`` below: ``selvedge.server.app.create_app``
with ``Settings()`` read from the ``SELVEDGE_*`` environment (the catalogue folder) and ``fields=REGISTRY``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


from selvedge.catalogue.fields import FIELDS, Field
from selvedge.catalogue.ingest import ingest_capture
from selvedge.catalogue.store import open_catalogue
from selvedge.catalogue.vocabulary import Term, Vocabulary
from selvedge.synth import default_lights, synthesize

REPO = Path(__file__).resolve().parents[2]

SEASON = Field("season", "Season", "Collection season.", "list", storage="values",
               vocabulary=Vocabulary("season", (Term("SS27"), Term("AW27"))), facet="season")
REGISTRY = FIELDS.with_fields(SEASON)

#: Small captures: the browser tests need samples, not fine relief.
CAPTURE_PX = (64, 64)


def create_app():
    """The uvicorn factory (``--factory``): the API over the catalogue of ``SELVEDGE_CATALOGUE``, with ``REGISTRY``."""
    from selvedge.server.app import create_app as build
    from selvedge.server.settings import Settings

    return build(Settings(), fields=REGISTRY)


def build_catalogue(base: Path, samples: Sequence[tuple[str, str, Sequence[str], Mapping[str, Any]]],
                    fields=REGISTRY) -> tuple[Path, dict[str, str]]:
    """A catalogue at ``base/catalogue`` of synthetic captures: (key, kind, colours, metadata) each; their ids."""
    root = base / "catalogue"
    catalogue = open_catalogue(root, fields=fields)
    ids: dict[str, str] = {}
    try:
        for k, (key, kind, colours, metadata) in enumerate(samples):
            folder = synthesize(base / "captures" / key, kind=kind, size=CAPTURE_PX, pixel_size_mm=0.5,
                                colours=list(colours), seed=20 + k, lights=default_lights(6, slant=45.0))
            ids[key] = ingest_capture(catalogue, folder, metadata=dict(metadata)).sample_id
    finally:
        catalogue.close()
    return root, ids


def start(root: Path, log: Path, timeout: float = 60.0) -> tuple[subprocess.Popen, str]:
    """uvicorn serving ``create_app()`` over ``root`` on a free loopback port, answering; returns it and its URL.
    Stop it with ``tests.server.conftest.stop_server``."""
    from tests.server.conftest import launch  # here: the app's own import (in uvicorn) needs none of it

    env = {**os.environ, "SELVEDGE_CATALOGUE": str(root), "PYTHONPATH": os.pathsep.join(
        filter(None, [str(REPO), os.environ.get("PYTHONPATH", "")]))}

    def spawn(port: int) -> subprocess.Popen:
        command = [sys.executable, "-m", "uvicorn", "--factory", "tests.browser.registry_app:create_app",
                   "--host", "127.0.0.1", "--port", str(port), "--log-level", "warning"]
        with open(log, "wb") as handle:
            return subprocess.Popen(command, cwd=REPO, env=env, stdout=handle, stderr=subprocess.STDOUT)

    return launch(spawn, log, timeout=timeout)
