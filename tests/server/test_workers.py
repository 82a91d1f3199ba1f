"""`selvedge serve --workers 2`: several processes on one socket see every write at once."""

from __future__ import annotations

import httpx

from .conftest import start_server, stop_server


def _names_found(url: str, word: str) -> list[list[str]]:
    # A fresh connection each time, so the kernel spreads the requests over the workers.
    found = []
    for _ in range(12):
        body = httpx.get(f"{url}/api/samples", params={"q": word, "facets": "false"}, timeout=10).json()
        found.append([item["name"] for item in body["data"]])
    return found


def test_two_workers_see_each_others_writes(server):
    log = server.work / "workers.log"
    process, url = start_server(server.root, log, workers=2, database_url=server.database_url)
    sample_id = server.ids["forest_rib"]
    try:
        assert all(names == ["Forest rib"] for names in _names_found(url, "forest"))
        renamed = httpx.patch(f"{url}/api/samples/{sample_id}", json={"name": "Moss rib"},
                              headers=server.auth(), timeout=10)
        assert renamed.status_code == 200, renamed.text
        assert all(names == ["Moss rib"] for names in _names_found(url, "moss"))
        # The old name is gone everywhere ("forest" may still find the rib by its green: moss is a green).
        assert all("Forest rib" not in names for names in _names_found(url, "forest"))
    finally:
        httpx.patch(f"{url}/api/samples/{sample_id}", json={"name": "Forest rib"}, headers=server.auth(), timeout=10)
        stop_server(process, log)
