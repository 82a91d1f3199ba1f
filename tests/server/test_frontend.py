"""A server with a built front end (SELVEDGE_WEB_DIST) and CORS origins, over real HTTP."""

from __future__ import annotations

import httpx
import pytest

from selvedge.server.app import create_app
from selvedge.server.settings import Settings

from .conftest import assert_error, start_server, stop_server


@pytest.fixture(scope="module")
def site(backend, tmp_path_factory):
    base = tmp_path_factory.mktemp("site")
    dist = base / "dist"
    (dist / "assets").mkdir(parents=True)
    (dist / "index.html").write_text("<!doctype html><title>viewer</title><div id=app></div>")
    (dist / "assets" / "app.js").write_text("console.log('viewer')")
    log = base / "server.log"
    process, url = start_server(base / "catalogue", log, {
        "SELVEDGE_WEB_DIST": str(dist), "SELVEDGE_CORS_ORIGINS": "https://viewer.example, https://other.example"},
        database_url=backend.url(base / "catalogue"))
    try:
        with httpx.Client(base_url=url, timeout=10) as client:
            yield client
    finally:
        stop_server(process, log)


def test_front_end_is_served_for_other_paths(site):
    index = site.get("/", headers={"Accept": "text/html"})
    assert index.status_code == 200 and "viewer" in index.text
    assert site.get("/assets/app.js").text == "console.log('viewer')"
    # Client-side routes get the page.
    assert "id=app" in site.get("/samples/123", headers={"Accept": "text/html"}).text


def test_api_paths_never_fall_through_to_the_front_end(site):
    for path in ("/api/nothing", "/api/samples/x/y/z", "/files/nothing", "/files/x.png"):
        assert_error(site.get(path, headers={"Accept": "text/html"}), 404, "not_found")
    response = site.put("/api/samples")
    assert_error(response, 405, "method_not_allowed", "GET, POST")
    assert response.headers["allow"] == "GET, POST"
    assert site.get("/api/health").json()["data"]["samples"] == 0
    assert site.get("/docs").status_code == 200


def test_cors(site):
    preflight = site.options("/api/samples", headers={
        "Origin": "https://viewer.example", "Access-Control-Request-Method": "POST",
        "Access-Control-Request-Headers": "authorization"})
    assert preflight.status_code == 200
    assert preflight.headers["access-control-allow-origin"] == "https://viewer.example"
    simple = site.get("/api/samples", headers={"Origin": "https://other.example"})
    assert simple.headers["access-control-allow-origin"] == "https://other.example"
    assert "access-control-allow-origin" not in site.get("/api/samples", headers={"Origin": "https://evil.example"}).headers


def test_missing_front_end_folder_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="no built front end"):
        create_app(Settings(catalogue=tmp_path / "c", web_dist=tmp_path / "nothing"))


def test_settings_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("SELVEDGE_CATALOGUE", str(tmp_path))
    monkeypatch.setenv("SELVEDGE_MAX_UPLOAD_IMAGES", "7")
    monkeypatch.setenv("SELVEDGE_CORS_ORIGINS", '["https://a.example"]')
    settings = Settings()
    assert settings.catalogue == tmp_path and settings.cors_origins == ["https://a.example"]
    assert settings.upload_limits().max_images == 7
    monkeypatch.setenv("SELVEDGE_PORT", "70000")
    with pytest.raises(ValueError):
        Settings()
