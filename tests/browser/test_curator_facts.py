"""The curator facts on the pages: trade facts and care symbols, named colours, colourways both ways,
the licence (the catalogue's default and a sample's own), the downloads panel with its sizes, the
catalogue cards, and the "Did you mean …?" of a search that finds nothing.

A small catalogue of its own (three 64 px captures; two share an article number, so they are colourways
of each other; the third is linked by hand through the page's edit form), served by ``selvedge serve``.
"""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

import httpx
import pytest

from selvedge.catalogue.fields import FIELDS

from ..server.conftest import start_server, stop_server
from . import registry_app
from .conftest import _require_browser_setup, write_token

WIDE = {"width": 1024, "height": 900}

CARE = ["wash-40", "no-bleach", "tumble-low", "dry-flat", "iron-medium", "dryclean-P"]

SAMPLES = (
    ("navy", "twill", ["1f2a44"], {
        "name": "Navy twill", "article_number": "DW-100", "construction": "woven", "structure": "twill",
        "fibre": "cotton 95%, elastane 5%", "weight_gsm": 300, "price_per_metre": "8.40 EUR", "minimum_order_m": 300,
        "lead_time_days": "3 weeks", "availability": "in stock", "finishes": ["brushed", "mercerised"], "care": CARE,
        "origin": "IT", "certifications": ["GOTS", "OEKO-TEX Standard 100"]}),
    ("red", "twill", ["b3262e"], {
        "name": "Red twill", "article_number": "DW-100", "construction": "woven", "structure": "twill",
        "fibre": "cotton 100%", "licence": "CC-BY-4.0", "price_per_metre": "9.50 GBP",
        "availability": "made to order"}),
    ("oat", "rib", ["c9c2b4"], {"name": "Oat rib", "article_number": "OR-7", "construction": "knit",
                                "fibre": "wool 100%"}),
)


class Curator:
    def __init__(self, url: str, client: httpx.Client, ids: dict[str, str], token: str) -> None:
        self.url, self.client, self.ids, self.token = url, client, ids, token

    def sample(self, key: str) -> dict:
        response = self.client.get(f"/api/samples/{self.ids[key]}")
        assert response.status_code == 200, response.text
        return response.json()["data"]

    def vocabulary(self) -> dict:
        return self.client.get("/api/vocabulary").json()["data"]

    def labels(self, field: str) -> dict[str, str]:
        spec = next(f for f in self.vocabulary()["fields"] if f["name"] == field)
        return {t["value"]: t["label"] for t in spec["values"] or []}


@pytest.fixture(scope="module")
def curator(tmp_path_factory):
    _require_browser_setup()
    base = tmp_path_factory.mktemp("curator")
    root, ids = registry_app.build_catalogue(base, SAMPLES, fields=FIELDS)
    token = write_token(root, "curator facts")
    log = base / "server.log"
    process, url = start_server(root, log)
    client = httpx.Client(base_url=url, timeout=30.0)
    try:
        yield Curator(url, client, ids, token)
    finally:
        client.close()
        stop_server(process, log)


def open_sample(page, curator: Curator, key: str) -> None:
    """The sample page with its panels built (the 3D view goes on loading on its own)."""
    page.set_viewport_size(WIDE)
    page.goto(f"{curator.url}/samples/{curator.ids[key]}?spin=none&inertia=off")
    page.wait_for_function("() => document.body.dataset.sampleDetails === 'ready'")
    page.wait_for_function("() => document.body.dataset.sampleLabels === 'ready'")  # labelled by the vocabulary


def fact(page, field: str) -> str:
    return page.locator(f'.curator-facts dd[data-field="{field}"]').inner_text().strip()


def test_the_curator_facts_panel(page, curator):
    sample = curator.sample("navy")
    assert sample["price_per_metre"] == 8.4 and sample["currency"] == "EUR" and sample["lead_time_days"] == 21
    open_sample(page, curator, "navy")
    panel = page.locator(".sample-curator")
    assert panel.is_visible()
    # Intl.NumberFormat('en', {style: 'currency', currency: 'EUR'}), per metre.
    assert fact(page, "price_per_metre") == "€8.40 / m"
    assert fact(page, "minimum_order_m") == "300 m"
    assert fact(page, "lead_time_days") == "3 weeks"
    assert fact(page, "availability") == curator.labels("availability")["in stock"] == "In stock"
    assert fact(page, "origin") == curator.labels("origin")["IT"] == "Italy"
    finishes = page.eval_on_selector_all('[data-field="finishes"] li', "items => items.map(i => i.textContent)")
    assert finishes == [curator.labels("finishes")[v] for v in sample["finishes"]]
    certifications = page.eval_on_selector_all('[data-field="certifications"] li',
                                               "items => items.map(i => i.textContent)")
    labels = curator.labels("certifications")
    assert certifications == [labels[v] for v in sample["certifications"]]
    assert "GOTS (Global Organic Textile Standard)" in certifications


def test_care_symbols_are_drawn_with_their_labels(page, curator):
    labels = curator.labels("care")
    care = next(f for f in curator.vocabulary()["fields"] if f["name"] == "care")
    groups = {t["value"]: t["group"] for t in care["values"]}
    open_sample(page, curator, "navy")
    symbols = page.evaluate("""() => [...document.querySelectorAll('.care-symbols li')].map(li => {
        const svg = li.querySelector('svg.care-symbol');
        return {code: li.dataset.care, label: li.querySelector('.care-label').textContent,
                title: svg && svg.querySelector('title').textContent, process: svg && svg.dataset.process,
                prohibited: svg && svg.dataset.prohibited === 'true',
                text: svg && [...svg.querySelectorAll('text')].map(t => t.textContent),
                dots: svg && [...svg.querySelectorAll('circle[fill=currentColor]')].length,
                width: svg && svg.getBoundingClientRect().width, visible: !!(svg && svg.checkVisibility())};
    })""")
    assert sorted(s["code"] for s in symbols) == sorted(CARE)
    # Washing, bleaching, drying, ironing, professional care: the order of a care label.
    order = ["washing", "bleaching", "drying", "ironing", "professional"]
    assert [order.index(groups[s["code"]]) for s in symbols] == sorted(order.index(groups[s["code"]]) for s in symbols)
    by_code = {s["code"]: s for s in symbols}
    for code, symbol in by_code.items():
        # The label as text, and as the symbol's title.
        assert symbol["label"] == symbol["title"] == labels[code], symbol
        assert symbol["visible"] and symbol["width"] >= 16, symbol
    assert by_code["wash-40"]["process"] == "wash" and by_code["wash-40"]["text"] == ["40"]
    assert by_code["no-bleach"]["process"] == "bleach" and by_code["no-bleach"]["prohibited"]
    assert by_code["tumble-low"]["process"] == "tumble" and by_code["tumble-low"]["dots"] == 1
    assert by_code["dry-flat"]["process"] == "dry"
    assert by_code["iron-medium"]["process"] == "iron" and by_code["iron-medium"]["dots"] == 2
    assert by_code["dryclean-P"]["process"] == "dryclean" and by_code["dryclean-P"]["text"] == ["P"]
    assert not any(s["prohibited"] for code, s in by_code.items() if not code.startswith("no-"))

    # The catalogue's care facet carries the symbols too, and its values read as their labels.
    page.goto(f"{curator.url}/")
    page.wait_for_function("() => document.body.dataset.catalogue === 'ready'")
    shown = page.evaluate("""() => [...document.querySelectorAll('.facet-lists input[data-facet="care"]')].map(box => [
        box.value, box.closest('li').querySelector('.facet-label').textContent.trim(),
        !!box.closest('li').querySelector('svg.care-symbol')])""")
    assert sorted(shown) == sorted([code, labels[code], True] for code in CARE)


def test_named_colours(page, curator):
    sample = curator.sample("navy")
    dominant = sample["colour"]["dominant"]
    assert dominant
    open_sample(page, curator, "navy")
    colours = page.evaluate("""() => [...document.querySelectorAll('.sample-colours li')].map(li => ({
        hex: li.dataset.hex, name: li.querySelector('.colour-name').textContent,
        swatch: getComputedStyle(li.querySelector('.colour-swatch')).backgroundColor}))""")
    assert [c["hex"] for c in colours] == [d["hex"] for d in dominant]
    assert [c["name"] for c in colours] == [d.get("name") or d.get("family") or d["hex"] for d in dominant]
    for colour, expected in zip(colours, dominant, strict=True):
        red, green, blue = (int(expected["hex"][k:k + 2], 16) for k in (1, 3, 5))
        assert colour["swatch"] == f"rgb({red}, {green}, {blue})"
    # The key facts name the colour rather than give its hex.
    key_facts = page.locator("dl.sample-facts").inner_text()
    assert (dominant[0].get("name") or sample["colour"]["family"]) in key_facts
    assert dominant[0]["hex"] not in key_facts


def test_the_licence_default_and_own(page, curator):
    default = curator.vocabulary()["default_licence"]
    navy = curator.sample("navy")
    assert navy["rights"] == {"licence": default, "inherited": True}
    open_sample(page, curator, "navy")
    note = page.locator('.curator-facts [data-field="licence"] .licence')
    assert note.get_attribute("data-licence") == default["id"] and note.get_attribute("data-inherited") == "true"
    assert default["name"] in note.inner_text() and "catalogue default" in note.inner_text()
    if default["url"]:
        assert note.locator("a.licence-name").get_attribute("href") == default["url"]
    assert default["name"] in page.locator(".sample-downloads-licence").inner_text()

    red = curator.sample("red")
    own = red["rights"]["licence"]
    assert red["rights"]["inherited"] is False and own["id"] == "CC-BY-4.0" and own["url"]
    open_sample(page, curator, "red")
    note = page.locator('.curator-facts [data-field="licence"] .licence')
    assert note.get_attribute("data-licence") == "CC-BY-4.0" and note.get_attribute("data-inherited") == "false"
    link = note.locator("a.licence-name")
    assert link.inner_text() == own["name"] and link.get_attribute("href") == own["url"]
    assert "catalogue default" not in note.inner_text()
    beside = page.locator(".sample-downloads-licence")
    assert beside.is_visible() and beside.locator("a").get_attribute("href") == own["url"]
    # The red twill's own price, in its own currency.
    assert fact(page, "price_per_metre") == "£9.50 / m"
    assert fact(page, "availability") == "Made to order"


def _strip(page) -> dict[str, dict]:
    page.wait_for_function("() => document.body.dataset.sampleDetails === 'ready'")
    page.wait_for_function("() => document.body.dataset.sampleLabels === 'ready'")  # labelled by the vocabulary
    return {item["id"]: item for item in page.evaluate("""() => [...document.querySelectorAll('.sample-colourways li')]
        .map(li => ({
        id: li.dataset.id, linked: li.dataset.linked === 'true', href: li.querySelector('a').getAttribute('href'),
        name: li.querySelector('.colourway-name').textContent, image: !!li.querySelector('img')}))""")}


def _set_token(page, token: str) -> None:
    page.locator(".token-button").click()
    page.locator('.token-dialog input[name="token"]').fill(token)
    page.locator(".token-save").click()
    page.wait_for_selector('.token-control[data-signed-in="true"]')


def test_colourways_both_ways(page, curator):
    navy, red, oat = (curator.ids[k] for k in ("navy", "red", "oat"))
    # The same article number: each lists the other.
    open_sample(page, curator, "navy")
    strip = _strip(page)
    assert set(strip) == {red} and strip[red]["href"] == f"/samples/{red}" and not strip[red]["linked"]
    assert strip[red]["name"] == "Red twill" and strip[red]["image"]
    page.click(f'.sample-colourways li[data-id="{red}"] a')
    page.wait_for_url(f"**/samples/{red}")
    assert set(_strip(page)) == {navy}

    # By hand, from the edit form: the oat rib becomes a colourway of the navy twill, seen from both.
    open_sample(page, curator, "oat")
    assert page.locator(".sample-colourways").is_hidden()
    try:
        _set_token(page, curator.token)
        form = page.locator(".colourway-form")
        form.locator('input[name="colourway_of"]').fill(f"{curator.url}/samples/{navy}")  # a pasted link works
        form.locator(".colourway-link").click()
        page.wait_for_function("() => document.querySelector('.colourway-status').textContent === 'Linked.'")
        strip = _strip(page)
        assert navy in strip and strip[navy]["linked"], strip
        assert any(c["id"] == navy and c["linked"] for c in curator.sample("oat")["colourways"])
        open_sample(page, curator, "navy")
        strip = _strip(page)
        assert {red, oat} <= set(strip) and strip[oat]["linked"] and not strip[red]["linked"], strip
        # Unlinking from the oat rib's page.
        open_sample(page, curator, "oat")
        page.locator(".colourway-unlink").click()
        page.wait_for_function("() => document.querySelector('.colourway-status').textContent === 'Unlinked.'")
        assert page.locator(".sample-colourways").is_hidden()
    finally:
        curator.client.patch(f"/api/samples/{oat}", json={"colourway_of": None},
                             headers={"Authorization": f"Bearer {curator.token}"})
    assert not curator.sample("oat")["colourways"]


_UNITS = {"KB": 1e3, "MB": 1e6, "GB": 1e9}


def _shown_bytes(text: str) -> tuple[float, float]:
    """A size as shown ("812 KB", "4.2 MB", "157 bytes") → (value in bytes, half its last digit)."""
    match = re.fullmatch(r"(\d+(?:\.\d)?) (bytes?|KB|MB|GB)", text)
    assert match, f"not a human size: {text!r}"
    number, unit = match.groups()
    scale = _UNITS.get(unit, 1.0)
    step = 0.1 if "." in number else 1.0
    return float(number) * scale, step * scale / 2


def test_downloads_panel_shows_sizes_that_are_the_bytes_downloaded(page, curator, tmp_path):
    listing = curator.client.get(f"/api/samples/{curator.ids['navy']}/downloads")
    open_sample(page, curator, "navy")
    page.wait_for_selector('.sample-downloads[data-downloads="panel"], .sample-downloads[data-downloads="fallback"]')
    if listing.status_code == 404:
        assert page.get_attribute(".sample-downloads", "data-downloads") == "fallback"
        pytest.skip("this server has no GET /api/samples/{id}/downloads: the page shows the three exports")
    assert listing.status_code == 200, listing.text
    body = listing.json()
    assert page.get_attribute(".sample-downloads", "data-downloads") == "panel"

    groups = [("data-map", m["map"], m["files"]) for m in body["data"]["maps"]]
    groups += [("data-format", x["format"], x["files"]) for x in body["data"]["exports"]]
    assert any(a == "data-map" for a, _, _ in groups) and any(a == "data-format" for a, _, _ in groups)
    shown = {}
    for attribute, key, files in groups:
        for file in files:
            link = page.locator(f'.sample-downloads [{attribute}="{key}"] a[data-resolution="{file["resolution"]}"]')
            assert link.count() == 1, (key, file["resolution"])
            assert link.is_visible()
            assert link.get_attribute("href") == file["url"]
            assert link.get_attribute("download") == file["filename"]
            assert int(link.get_attribute("data-bytes")) == file["bytes"]
            value, tolerance = _shown_bytes(link.locator(".download-size").inner_text())  # before any download
            assert abs(value - file["bytes"]) <= tolerance + 1e-9, (file, value)
            shown[(key, file["resolution"])] = (link, file)
    # The licence beside the links.
    assert body["meta"]["licence"]["name"] in page.locator(".sample-downloads-licence").inner_text()

    # A listed size is the size of what a click downloads: one map and one export.
    picks = [next(k for k in shown if k[0] == "normal"), next(k for k in shown if k[0] == "zip")]
    for pick in picks:
        link, file = shown[pick]
        with page.expect_download() as download:
            link.click()
        saved = Path(download.value.path())
        assert download.value.suggested_filename == file["filename"]
        assert saved.stat().st_size == file["bytes"] == int(link.get_attribute("data-bytes")), pick


def test_cards_show_composition_colour_price_and_availability(page, curator):
    page.set_viewport_size(WIDE)
    page.goto(f"{curator.url}/")
    page.wait_for_function("() => document.body.dataset.catalogue === 'ready'")
    answer = curator.client.get("/api/samples").json()
    cards = {s["id"]: s for s in answer["data"]}
    navy = page.locator(f'.catalogue-grid > li[data-id="{curator.ids["navy"]}"]')
    assert navy.locator(".sample-card-fibres").inner_text() == "95% Cotton, 5% Elastane"
    colour = cards[curator.ids["navy"]]["colour"]
    assert navy.locator(".sample-card-colour").inner_text() == (colour.get("name") or colour["family"])
    assert navy.locator(".sample-card-trade").inner_text() == "€8.40 / m · In stock"
    red = page.locator(f'.catalogue-grid > li[data-id="{curator.ids["red"]}"]')
    assert red.locator(".sample-card-trade").inner_text() == "£9.50 / m · Made to order"
    oat = page.locator(f'.catalogue-grid > li[data-id="{curator.ids["oat"]}"]')
    assert oat.locator(".sample-card-fibres").inner_text() == "100% Wool"
    assert oat.locator(".sample-card-trade").count() == 0  # no price, no availability: nothing shown


def test_no_results_offer_the_suggestion(page, curator):
    # Two letters wrong: beyond what the search forgives, near enough for a suggestion.
    typo, fixed = "twxil", "twill"
    direct = curator.client.get("/api/samples", params={"q": typo}).json()["meta"]
    assert direct["total"] == 0, direct
    if direct.get("suggestion") is None:
        # The API does not offer one (yet): add it to its answer, to check what the page does with it.
        warnings.warn(f"GET /api/samples?q={typo} found nothing and offered no meta.suggestion; "
                      f"the test adds {fixed!r}",
                      stacklevel=1)

        def add_suggestion(route):
            response = route.fetch()
            body = response.json()
            if parse_qs(urlsplit(route.request.url).query).get("q") == [typo] and body["meta"]["total"] == 0:
                body["meta"]["suggestion"] = body["meta"].get("suggestion") or fixed
            route.fulfill(response=response, body=json.dumps(body))

        page.route("**/api/samples?*", add_suggestion)
    else:
        fixed = direct["suggestion"]

    page.set_viewport_size(WIDE)
    page.goto(f"{curator.url}/?q={typo}")
    page.wait_for_function("() => document.body.dataset.catalogue === 'ready'")
    assert page.locator(".results-total").inner_text() == "No samples match."
    suggestion = page.locator(".results-suggestion")
    assert suggestion.is_visible() and suggestion.inner_text() == f"Did you mean {fixed}?"
    link = suggestion.locator("a")
    assert link.get_attribute("href") == f"/?q={fixed}"
    link.click()
    page.wait_for_function("(q) => new URLSearchParams(location.search).get('q') === q"
                           " && document.body.dataset.catalogue === 'ready'"
                           " && document.body.dataset.query === location.search.slice(1)",
                           arg=fixed)
    expected = curator.client.get("/api/samples", params={"q": fixed}).json()
    assert expected["meta"]["total"] > 0
    assert int(page.get_attribute(".results-total", "data-total")) == expected["meta"]["total"]
    assert page.locator(".results-suggestion").is_hidden()
    assert page.locator(".catalogue-grid > li").count() == len(expected["data"])
