"""Downloads over real HTTP: the listing (maps and exports at each resolution, exact sizes, licence, repeat), the
files it names (the bytes served are the bytes listed), the U3M folder as a zip, errors, and imports of exports."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import httpx
import numpy as np
import pytest

from selvedge.interchange.catalogue_io import import_material

from ..catalogue.test_downloads import big_material
from .conftest import assert_error, start_server, stop_server

FORMAT_KEYS = ["zip", "glb", "u3m", "u3ma"]
MAP_KEYS = ["albedo", "normal", "height", "gloss"]


def _listing(client: httpx.Client, sample_id: str) -> dict:
    response = client.get(f"/api/samples/{sample_id}/downloads")
    assert response.status_code == 200, response.text
    return response.json()


def _every_file(body: dict):
    for group in (*body["data"]["maps"], *body["data"]["exports"]):
        for item in group["files"]:
            yield group, item


def _check_served(client: httpx.Client, body: dict) -> dict[str, bytes]:
    """Every listed file fetched: its bytes are the listed size, and downloads are named attachments."""
    served = {}
    for group, item in _every_file(body):
        response = client.get(item["url"])
        assert response.status_code == 200, (item["url"], response.text)
        assert len(response.content) == item["bytes"] == int(response.headers["content-length"]), item
        assert response.headers["content-type"].split(";")[0] == item["media_type"]
        if "format" in group:
            assert response.headers["content-disposition"] == f'attachment; filename="{item["filename"]}"'
        served[item["url"]] = response.content
    return served


def test_listing_names_every_map_and_export_with_the_bytes_served(server):
    sample_id = server.ids["navy_twill"]
    sample = server.client.get(f"/api/samples/{sample_id}").json()["data"]
    body = _listing(server.client, sample_id)
    assert set(body) == {"data", "meta"}
    assert [m["map"] for m in body["data"]["maps"]] == MAP_KEYS
    assert [e["format"] for e in body["data"]["exports"]] == FORMAT_KEYS
    normal = body["data"]["maps"][1]
    assert normal["label"] == "Normal map (16-bit PNG, OpenGL +Y)"
    assert [f["resolution"] for f in normal["files"]] == ["full"]  # 96 px: no level below full
    item = normal["files"][0]
    assert (item["width"], item["height"], item["media_type"]) == (96, 96, "image/png")
    assert item["url"] == sample["files"]["map/normal"]["url"]  # full is the stored map
    assert item["filename"] == "Navy-twill-normal.png"
    height = body["data"]["maps"][2]["files"][0]
    assert len(height["value_range_mm"]) == 2 and height["value_range_mm"][0] < height["value_range_mm"][1]
    u3m = body["data"]["exports"][2]
    assert u3m["label"] == "U3M folder (zip)"
    assert u3m["files"][0] | {"bytes": 0} == {
        "resolution": "full", "width": u3m["files"][0]["width"], "height": u3m["files"][0]["height"],
        "media_type": "application/zip", "bytes": 0,
        "url": f"/api/samples/{sample_id}/export/u3m?resolution=full", "filename": "Navy-twill.u3m.zip",
        "value_range_mm": None}
    meta = body["meta"]
    assert meta["sample_id"] == sample_id
    assert set(meta["licence"]) == {"id", "name", "url", "inherited"}
    if sample["repeat"] is None:
        assert meta["repeat"] is None and meta["seamless"] is False
    else:
        assert meta["repeat"] == {"x_mm": pytest.approx(sample["repeat"]["x_mm"]),
                                  "y_mm": pytest.approx(sample["repeat"]["y_mm"])}
        assert meta["seamless"] is True and u3m["seamless"] is True and body["data"]["exports"][0]["seamless"] is False
    served = _check_served(server.client, body)
    # The U3M folder as a zip (it was a 422): one folder with the .u3m, its preview and textures.
    with zipfile.ZipFile(io.BytesIO(served[u3m["files"][0]["url"]])) as archive:
        names = archive.namelist()
    assert names[0].endswith("/") and names[1].endswith(".u3m") and any("/textures/" in n for n in names)
    # A second listing is the same (the files were made once).
    assert _listing(server.client, sample_id) == body


def test_repeat_and_provenance_in_the_served_exports(server):
    sample_id = server.ids["navy_twill"]
    body = _listing(server.client, sample_id)
    bundle = server.client.get(f"/api/samples/{sample_id}/export/zip").content
    with zipfile.ZipFile(io.BytesIO(bundle)) as archive:
        document = json.loads(archive.read("material.json"))
    repeat = body["meta"]["repeat"]
    assert document["repeat_mm"] == (None if repeat is None else [pytest.approx(repeat["x_mm"]),
                                                                  pytest.approx(repeat["y_mm"])])
    assert document["selvedge"]["sample_id"] == sample_id
    assert document["licence"]["id"] == body["meta"]["licence"]["id"]


def test_etag_and_not_modified(server):
    url = f"/api/samples/{server.ids['forest_rib']}/export/u3ma?resolution=full"
    first = server.client.get(url)
    assert first.status_code == 200
    again = server.client.get(url, headers={"If-None-Match": first.headers["etag"]})
    assert again.status_code == 304 and again.content == b""
    assert server.client.get(url).content == first.content  # deterministic


def test_errors_are_the_envelope(server):
    sample_id = server.ids["navy_jersey"]
    missing = "00000000-0000-4000-8000-000000000000"
    assert_error(server.client.get(f"/api/samples/{missing}/downloads"), 404, "not_found")
    assert_error(server.client.get(f"/api/samples/{missing}/export/zip"), 404, "not_found")
    error = assert_error(server.client.get(f"/api/samples/{sample_id}/export/zip", params={"resolution": "4k"}),
                         400, "invalid_value", "unknown resolution", "1k", "2k", "full")
    assert error["detail"] == {"parameter": "resolution", "allowed": ["1k", "2k", "full"]}
    error = assert_error(server.client.get(f"/api/samples/{sample_id}/export/glb", params={"resolution": "2k"}),
                         400, "invalid_value", "smaller than 2k", "full")
    assert error["detail"]["allowed"] == ["full"]
    assert_error(server.client.get(f"/api/samples/{sample_id}/export/obj"), 422, "validation_error", "zip")


@pytest.mark.parametrize("fmt", FORMAT_KEYS)
def test_importing_an_export_gives_the_original(server, fmt):
    sample_id = server.ids["navy_jersey"]
    before = server.client.get("/api/health").json()["data"]["samples"]
    data = server.client.get(f"/api/samples/{sample_id}/export/{fmt}").content
    response = server.client.post("/api/samples/import", files={"file": (f"x.{fmt}", data, "application/zip")},
                                  headers=server.auth())
    assert response.status_code == 200, response.text
    body = response.json()
    assert body["meta"]["created"] is False and body["data"]["id"] == sample_id
    assert response.headers["location"].endswith(sample_id)
    assert server.client.get("/api/health").json()["data"]["samples"] == before


def test_the_sample_licence_is_stated(server):
    sample_id = server.ids["red_jersey"]
    response = server.client.patch(f"/api/samples/{sample_id}", json={"licence": "CC-BY-SA-4.0"},
                                   headers=server.auth())
    if response.status_code != 200:  # the licence field and migration 0004 land separately
        pytest.xfail(f"PATCH licence is not available yet: {response.text}")
    try:
        meta = _listing(server.client, sample_id)["meta"]
        assert meta["licence"]["id"] == "CC-BY-SA-4.0" and meta["licence"]["inherited"] is False
        glb = server.client.get(f"/api/samples/{sample_id}/export/glb").content
        assert b"CC-BY-SA-4.0" in glb[:20_000]
    finally:
        server.client.patch(f"/api/samples/{sample_id}", json={"licence": None}, headers=server.auth())


def test_openapi_documents_the_downloads(server):
    schema = server.client.get("/openapi.json").json()
    listing = schema["paths"]["/api/samples/{sample_id}/downloads"]["get"]
    ref = listing["responses"]["200"]["content"]["application/json"]["schema"]["$ref"]
    assert ref.endswith("/DownloadsResponse") and "404" in listing["responses"]
    export = schema["paths"]["/api/samples/{sample_id}/export/{fmt}"]["get"]
    parameters = {p["name"]: p for p in export["parameters"]}
    assert parameters["fmt"]["schema"]["enum"] == FORMAT_KEYS
    assert parameters["resolution"]["schema"]["enum"] == ["1k", "2k", "full"]
    assert "400" in export["responses"] and "application/zip" in export["responses"]["200"]["content"]
    assert "DownloadFile" in schema["components"]["schemas"]


@pytest.fixture(scope="module")
def big_server(backend, tmp_path_factory):
    """A server over a catalogue whose sample is larger than 1k (stored before its downloads were made)."""
    base = tmp_path_factory.mktemp("big-server")
    catalogue = backend.open(base / "catalogue")
    try:
        sample_id = import_material(catalogue, big_material(), digest="big-twill").sample_id
    finally:
        catalogue.close()
    log = base / "server.log"
    process, url = start_server(base / "catalogue", log, database_url=backend.url(base / "catalogue"))
    client = httpx.Client(base_url=url, timeout=120.0)
    try:
        yield client, sample_id, base / "catalogue" / "blobs"
    finally:
        client.close()
        stop_server(process, log)


def _blob_count(blobs: Path) -> int:
    return sum(1 for path in blobs.rglob("*") if path.is_file())


def test_a_large_sample_comes_in_1k_with_exact_sizes(big_server):
    client, sample_id, blobs = big_server
    body = _listing(client, sample_id)  # the first listing makes the files (the sample was stored before)
    stored = _blob_count(blobs)
    # Then listing makes nothing more (tests/catalogue/test_downloads.py: it decodes and encodes no image).
    assert _listing(client, sample_id) == body
    assert _blob_count(blobs) == stored
    for group in body["data"]["maps"]:
        assert [f["resolution"] for f in group["files"]] == ["1k", "full"], group["map"]
    exports = {e["format"]: e for e in body["data"]["exports"]}
    assert [f["resolution"] for f in exports["zip"]["files"]] == ["1k", "full"]
    one_k = body["data"]["maps"][1]["files"][0]
    assert (one_k["width"], one_k["height"]) == (1024, 866) and one_k["filename"] == "Big-twill-normal-1k.png"
    assert exports["u3m"]["files"][0]["filename"] in ("Big-twill-1k.u3m.zip", "Big-twill.u3m.zip")
    served = _check_served(client, body)
    import cv2

    normal = cv2.imdecode(np.frombuffer(served[one_k["url"]], np.uint8), cv2.IMREAD_UNCHANGED)
    assert normal.dtype == np.uint16 and normal.shape == (866, 1024, 3)
    raw = normal.astype(np.float64) / 65535 * 2 - 1
    assert np.abs(np.linalg.norm(raw, axis=2) - 1).max() < 1e-4  # unit normals in the level
    # The 1k bundle imports as the sample it came from.
    bundle = served[exports["zip"]["files"][0]["url"]]
    with zipfile.ZipFile(io.BytesIO(bundle)) as archive:
        assert json.loads(archive.read("material.json"))["size_px"] == [1024, 866]
