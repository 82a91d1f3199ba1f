"""A facet the front end has never heard of: a server whose field registry adds ``season``.

The catalogue page builds its facet panel and URL state from GET /api/vocabulary, so a field added to
the registry (here in the test, not in selvedge) shows up as a facet with its counts, and ticking it
narrows the grid, with no front-end code that knows the word "season".
"""

from __future__ import annotations

import time
import warnings
from urllib.parse import parse_qsl, urlsplit

import httpx
import pytest

from selvedge.server.settings import BUILT_FRONT_END

from . import registry_app
from ..server.conftest import stop_server
from .conftest import _require_browser_setup, write_token

WIDE = {"width": 1024, "height": 768}

SAMPLES = (
    ("spring_jersey", "jersey", ["c9a227"], {"name": "Spring jersey", "construction": "knit", "season": ["SS27"]}),
    ("spring_twill", "twill", ["3b5b8c"], {"name": "Spring twill", "construction": "woven", "season": "SS27"}),
    ("autumn_rib", "rib", ["7a4b3c"], {"name": "Autumn rib", "construction": "knit", "season": ["AW27"]}),
    ("no_season", "twill", ["d9d2c3"], {"name": "Timeless twill", "construction": "woven"}),
)


@pytest.fixture(scope="module")
def season_site(tmp_path_factory):
    """uvicorn on loopback over a catalogue built with the season registry; (url, client, ids)."""
    _require_browser_setup()
    base = tmp_path_factory.mktemp("registry")
    root, ids = registry_app.build_catalogue(base, SAMPLES)
    token = write_token(root, "registry facet", fields=registry_app.REGISTRY)
    log = base / "server.log"
    process, url = registry_app.start(root, log)
    client = httpx.Client(base_url=url, timeout=30.0)
    try:
        for key, _kind, _colours, metadata in SAMPLES:
            if "season" not in metadata:
                continue
            wanted = [metadata["season"]] if isinstance(metadata["season"], str) else list(metadata["season"])
            stored = client.get(f"/api/samples/{ids[key]}").json()["data"]
            if stored.get("season") != wanted:
                # The catalogue's own registry did not reach the metadata parsing of ingest_capture (the value
                # went to `extra`); set the field through the API, which parses with the app's registry.
                warnings.warn(f"ingest_capture stored season={stored.get('season')!r} (extra: "
                              f"{stored.get('extra', {}).get('season')!r}) for {key}; set through PATCH instead",
                              stacklevel=1)
                response = client.patch(f"/api/samples/{ids[key]}", json={"season": wanted},
                                        headers={"Authorization": f"Bearer {token}"})
                assert response.status_code == 200, response.text
                assert response.json()["data"]["season"] == wanted
        _wait_for_counts(client, {"SS27": 2, "AW27": 1})
        yield url, client, ids
    finally:
        client.close()
        stop_server(process, log)


def _season_counts_of(client: httpx.Client) -> dict[str, int]:
    answer = client.get("/api/samples", params={"facets": "true"}).json()
    return {v["value"]: v["count"] for v in answer["meta"]["facets"]["season"]["values"]}


def _wait_for_counts(client: httpx.Client, wanted: dict[str, int], timeout: float = 30.0) -> None:
    """Until the search counts ``wanted`` (the index catches up with writes in the background)."""
    deadline = time.monotonic() + timeout
    while (counts := _season_counts_of(client)) != wanted:
        assert time.monotonic() < deadline, f"the search counts {counts}, not {wanted}"
        time.sleep(0.1)


def _ready(page) -> None:
    page.wait_for_function(
        "() => document.body.dataset.catalogue === 'ready' && document.body.dataset.query === location.search.slice(1)")


def _grid(page) -> list[str]:
    return page.eval_on_selector_all(".catalogue-grid > li", "items => items.map(li => li.dataset.id)")


def _season_counts(page) -> dict[str, tuple[str, int, bool]]:
    return page.evaluate("""() => Object.fromEntries([...document.querySelectorAll(
        '.facet-lists input[type=checkbox][data-facet="season"]')].map(box => [box.value, [
            box.closest('li').querySelector('.facet-label').textContent.trim(),
            Number(box.closest('li').querySelector('.facet-count').textContent), box.checked]]))""")


def test_the_front_end_does_not_know_the_field():
    """The premise: the built front end never mentions the word."""
    scripts = list((BUILT_FRONT_END / "assets").glob("*.js"))
    assert scripts
    assert not [path.name for path in scripts if "season" in path.read_text(encoding="utf-8", errors="replace").lower()]


def test_a_registry_field_becomes_a_facet_that_narrows_the_grid(page, season_site):
    url, client, ids = season_site
    vocabulary = client.get("/api/vocabulary").json()["data"]
    assert "season" in vocabulary["facets"]
    assert _season_counts_of(client) == {"SS27": 2, "AW27": 1}

    page.set_viewport_size(WIDE)
    page.goto(f"{url}/")
    _ready(page)
    assert len(_grid(page)) == 4
    facet = page.locator('.facet-lists fieldset[data-facet="season"]')
    assert facet.is_visible()
    assert facet.locator("legend").inner_text() == "Season"
    assert _season_counts(page) == {"SS27": ["SS27", 2, False], "AW27": ["AW27", 1, False]}

    # Ticking a value narrows the grid to its samples, the URL says so, and the counts follow the API.
    facet.locator('input[value="AW27"]').check()
    _ready(page)
    assert dict(parse_qsl(urlsplit(page.url).query)) == {"season": "AW27"}
    assert _grid(page) == [ids["autumn_rib"]]
    assert page.get_attribute(".results-total", "data-total") == "1"
    filtered = client.get("/api/samples", params={"season": "AW27", "facets": "true"}).json()
    expected = {v["value"]: [v["label"], v["count"], v["selected"]]
                for v in filtered["meta"]["facets"]["season"]["values"]}
    assert _season_counts(page) == expected
    assert expected["AW27"][2] is True

    # OR within the facet; another facet narrows further.
    facet.locator('input[value="SS27"]').check()
    _ready(page)
    assert sorted(_grid(page)) == sorted([ids["spring_jersey"], ids["spring_twill"], ids["autumn_rib"]])
    page.locator('.facet-lists input[data-facet="construction"][value="Woven"]').check()
    _ready(page)
    assert _grid(page) == [ids["spring_twill"]]
    assert urlsplit(page.url).query == "construction=Woven&season=AW27&season=SS27"

    # A shared link with the facet reproduces the grid; back goes back.
    page.goto(f"{url}/?season=SS27")
    _ready(page)
    assert sorted(_grid(page)) == sorted([ids["spring_jersey"], ids["spring_twill"]])
    assert _season_counts(page)["SS27"][2] is True
    page.go_back()
    _ready(page)
    assert _grid(page) == [ids["spring_twill"]]
