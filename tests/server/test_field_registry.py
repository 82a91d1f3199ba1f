"""The facet scenario: a field added to a registry (a test's) appears in the API — search parameters, facet
counts, filters, bodies, PATCH, OpenAPI — and in /api/vocabulary, with no other code knowing it.

The page's side (the facet panel drawn from /api/vocabulary) is tests/browser/test_registry_facet.py.
"""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from selvedge.catalogue import tokens
from selvedge.catalogue.fields import FIELDS, Field
from selvedge.catalogue.seeding import add_metadata_sample
from selvedge.catalogue.vocabulary import Term, Vocabulary
from selvedge.server.app import create_app
from selvedge.server.settings import Settings

SEASON = Field("season", "Season", "Collection season.", "list", storage="values",
               vocabulary=Vocabulary("season", (Term("SS27", "Spring/summer 2027"), Term("AW27", "Autumn/winter 2027")),
                                     aliases={"summer 27": "SS27"}),
               facet="season", text_boost=1.0, card=True)
REGISTRY = FIELDS.with_fields(SEASON)


@pytest.fixture(scope="module")
def client(backend, tmp_path_factory):
    root = tmp_path_factory.mktemp("registry") / "catalogue"
    catalogue = backend.open(root, fields=REGISTRY)
    try:
        with catalogue.session() as session:
            for name, season, colour in (("Lido poplin", "SS27", "f2efe6"), ("Lido twill", "SS27, AW27", "243a6b"),
                                         ("Brume flannel", "AW27", "555555"), ("Plain calico", None, "e8e2d0")):
                add_metadata_sample(session, {"name": name, **({"season": season} if season else {})},
                                    colours=[colour], registry=REGISTRY)
            session.commit()
            token = tokens.create_token(session, name="registry test")
    finally:
        catalogue.close()
    with TestClient(create_app(Settings(catalogue=root, database_url=backend.url(root)), fields=REGISTRY)) as test_client:
        test_client.headers["Authorization"] = f"Bearer {token}"
        yield test_client


def names(response) -> list[str]:
    assert response.status_code == 200, response.text
    return sorted(item["name"] for item in response.json()["data"])


def test_the_new_facet_is_counted_and_filters(client):
    body = client.get("/api/samples").json()
    facet = body["meta"]["facets"]["season"]
    assert facet["label"] == "Season" and facet["parameter"] == "season"
    assert {v["value"]: (v["count"], v["label"]) for v in facet["values"]} == {
        "SS27": (2, "Spring/summer 2027"), "AW27": (2, "Autumn/winter 2027")}
    assert names(client.get("/api/samples", params={"season": "SS27"})) == ["Lido poplin", "Lido twill"]
    assert names(client.get("/api/samples", params={"season": "summer 27"})) == ["Lido poplin", "Lido twill"]
    assert names(client.get("/api/samples", params=[("season", "SS27"), ("season", "AW27")])) == [
        "Brume flannel", "Lido poplin", "Lido twill"]
    refused = client.get("/api/samples", params={"season": "winter 1850"})
    assert refused.status_code == 400 and "season" in refused.json()["error"]["message"]


def test_the_new_field_is_searched_shown_and_edited(client):
    assert names(client.get("/api/samples", params={"q": "aw27"})) == ["Brume flannel", "Lido twill"]
    card = next(c for c in client.get("/api/samples", params={"q": "brume"}).json()["data"])
    assert card["season"] == ["AW27"]  # a card field
    sample_id = card["id"]
    assert client.get(f"/api/samples/{sample_id}").json()["data"]["season"] == ["AW27"]
    changed = client.patch(f"/api/samples/{sample_id}", json={"season": ["SS27", "AW27"]})
    assert changed.status_code == 200, changed.text
    assert changed.json()["data"]["season"] == ["SS27", "AW27"]
    bad = client.patch(f"/api/samples/{sample_id}", json={"season": ["SS99"]})
    assert bad.status_code == 400 and bad.json()["error"]["code"] == "invalid_value"


def test_the_new_field_is_in_the_vocabulary_and_the_openapi_document(client):
    vocabulary = client.get("/api/vocabulary").json()["data"]
    season = next(f for f in vocabulary["fields"] if f["name"] == "season")
    assert season["facet"] == "season" and season["kind"] == "list" and season["card"]
    assert [v["value"] for v in season["values"]] == ["SS27", "AW27"]
    assert "season" in vocabulary["filters"] and "season" in vocabulary["facets"]
    schema = client.get("/openapi.json").json()
    parameters = {p["name"] for p in schema["paths"]["/api/samples"]["get"]["parameters"]}
    assert "season" in parameters
    components = schema["components"]["schemas"]
    assert "season" in components["SampleUpdate"]["properties"]
    # The sample body the GET documents (followed through its envelope's $refs).
    content = schema["paths"]["/api/samples/{sample_id}"]["get"]["responses"]["200"]["content"]
    envelope = components[content["application/json"]["schema"]["$ref"].rsplit("/", 1)[-1]]
    body = components[envelope["properties"]["data"]["$ref"].rsplit("/", 1)[-1]]
    assert "season" in body["properties"] and "Season" in body["properties"]["season"]["description"]


def test_the_built_in_registry_is_untouched(tmp_path):
    """The test registry is its own: the default app has no season."""
    with TestClient(create_app(Settings(catalogue=tmp_path / "plain"))) as plain:
        assert "season" not in plain.get("/api/vocabulary").json()["data"]["filters"]
        assert plain.get("/api/samples", params={"season": "SS27"}).json()["error"]["code"] == "unknown_filter"
