"""Writes over real HTTP: tokens, uploads (good and hostile), edits, deletes — and nothing stored on failure.

Every test leaves the catalogue as it found it (the read tests share the server).
"""

from __future__ import annotations

import contextlib
import json
import os
import zipfile

import httpx
import numpy as np
import pytest

from selvedge.maps.io import read_image, write_png
from selvedge.synth import default_lights, synthesize

from .conftest import assert_error
from .zips import png_header_only, zeros_bomb, zip_capture, zip_entries


def sample_count(server) -> int:
    return server.client.get("/api/health").json()["data"]["samples"]


@contextlib.contextmanager
def nothing_stored(server):
    """The block changes no sample, blob or staging file."""
    before = (sample_count(server), server.blobs(), server.staging())
    yield
    after = (sample_count(server), server.blobs(), server.staging())
    assert after == before


def upload(server, archive, *, token: str | None = "valid", filename: str | None = None, **fields):
    headers = {} if token is None else server.auth(None if token == "valid" else token)
    with open(archive, "rb") as handle:
        return server.client.post(
            "/api/samples", headers=headers,
            files={"file": (filename or archive.name, handle, "application/zip")},
            data={k: v for k, v in fields.items() if v is not None},
        )


@pytest.fixture
def plain_capture(server):
    return synthesize(server.work / "plain", kind="plain", size=(96, 96), colours=["c8a03c", "c8a03c"], seed=7,
                      lights=default_lights(6, slant=40.0), overwrite=True)


def test_writes_need_a_token(server, tmp_path):
    archive = zip_capture(server.captures["navy_jersey"], tmp_path / "a.zip")
    sample = f"/api/samples/{server.ids['red_jersey']}"
    with nothing_stored(server):
        for response in (
            upload(server, archive, token=None),
            server.client.patch(sample, json={"name": "x"}),
            server.client.delete(sample),
            server.client.patch(sample, json={"name": "x"}, headers={"Authorization": "Basic dXNlcjpwdw=="}),
        ):
            assert_error(response, 401, "unauthorized", "token")
            assert response.headers["www-authenticate"] == "Bearer"
        for token in ("slv_not-a-real-token", "nonsense"):
            assert_error(upload(server, archive, token=token), 401, "invalid_token")
            assert_error(server.client.patch(sample, json={"name": "x"}, headers=server.auth(token)), 401, "invalid_token")
            assert_error(server.client.delete(sample, headers=server.auth(token)), 401, "invalid_token")
    assert server.client.get(sample).json()["data"]["name"] == "Red jersey"


def test_upload_edit_search_delete(server, plain_capture, tmp_path):
    blobs_before = server.blobs()
    archive = zip_capture(plain_capture, tmp_path / "ochre.zip", top="ochre plain")
    metadata = {"construction": "Woven", "structure": "Plain weave", "fibre": "linen 100%", "weight_gsm": 140,
                "supplier": "Tessitura", "tags": ["shirting"]}
    response = upload(server, archive, metadata=json.dumps(metadata), name="Ochre plain weave")
    assert response.status_code == 201, response.text
    body = response.json()
    sample_id = body["data"]["id"]
    try:
        assert response.headers["location"] == f"/api/samples/{sample_id}"
        assert body["meta"]["created"] is True and isinstance(body["meta"]["warnings"], list)
        data = server.client.get(response.headers["location"]).json()["data"]
        assert data["name"] == "Ochre plain weave"
        assert (data["construction"], data["structure"], data["weight_gsm"]) == ("Woven", "Plain weave", 140.0)
        assert data["fibres"] == [{"fibre": "Linen", "percent": 100.0}]
        assert data["tags"] == ["shirting"] and len(data["capture"]["lights"]) == 6
        assert server.client.get(data["files"]["thumbnail"]["url"]).status_code == 200
        assert sample_count(server) == 5

        # The same capture again: found, not stored twice.
        with nothing_stored(server):
            again = upload(server, archive)
            assert again.status_code == 200, again.text
            assert again.json()["meta"]["created"] is False and again.json()["data"]["id"] == sample_id
            assert again.headers["location"] == f"/api/samples/{sample_id}"

        # Edit, then read and search it back.
        patch = server.client.patch(f"/api/samples/{sample_id}", headers=server.auth(),
                                    json={"name": "Saffron poplin", "tags": ["Shirting", "summer"],
                                          "fibres": [{"fibre": "cotton", "percent": 100}], "supplier": None})
        assert patch.status_code == 200, patch.text
        edited = patch.json()["data"]
        assert edited["name"] == "Saffron poplin" and edited["tags"] == ["shirting", "summer"]
        assert edited["fibres"] == [{"fibre": "Cotton", "percent": 100.0}] and edited["supplier"] is None
        assert edited["weight_gsm"] == 140.0  # untouched
        assert server.client.get(f"/api/samples/{sample_id}").json()["data"]["name"] == "Saffron poplin"
        found = server.client.get("/api/samples", params={"q": "saffron"}).json()
        assert [i["id"] for i in found["data"]] == [sample_id]
        assert [i["id"] for i in server.client.get("/api/samples", params={"tag": "summer"}).json()["data"]] == [
            sample_id]
        # The old name is gone from the index (ochre may still find it as a colour word: saffron is a yellow).
        assert not [i for i in server.client.get("/api/samples", params={"q": "ochre"}).json()["data"]
                    if "ochre" in i["name"].lower()]

        # Bad edits change nothing.
        sample = f"/api/samples/{sample_id}"
        assert_error(server.client.patch(sample, headers=server.auth(), json={"weight_gsm": -3}), 400,
                     "invalid_value", "weight_gsm")
        assert_error(server.client.patch(sample, headers=server.auth(), json={"construction": "spaceship"}), 400,
                     "invalid_value", "construction", "Knit")
        # A name cannot be cleared: the schema says so (a string, never null), so it is a validation error.
        assert_error(server.client.patch(sample, headers=server.auth(), json={"name": None}), 422,
                     "validation_error", "name")
        error = assert_error(server.client.patch(sample, headers=server.auth(), json={"colour": "red"}), 422,
                             "validation_error", "colour")
        assert error["detail"][0]["loc"] == ["body", "colour"]
        # Numbers may come with a unit; text that is no quantity says what to send.
        assert_error(server.client.patch(sample, headers=server.auth(), json={"weight_gsm": "heavy"}), 400,
                     "invalid_value", "weight_gsm")
        # A NUL character (which PostgreSQL's text refuses) is refused on every database, as bad input.
        for edit in ({"name": "Nul\u0000name"}, {"supplier": "\u0000"}, {"tags": ["ok", "n\u0000l"]}):
            assert_error(server.client.patch(sample, headers=server.auth(), json=edit), 400, "invalid_value", "NUL")
        assert_error(server.client.patch(sample, headers=server.auth(), content=b"{not json",
                                         ), 422, "validation_error")
        assert_error(server.client.patch("/api/samples/nope", headers=server.auth(), json={"name": "x"}), 404,
                     "not_found")
        assert server.client.get(sample).json()["data"]["name"] == "Saffron poplin"
    finally:
        deleted = server.client.delete(f"/api/samples/{sample_id}", headers=server.auth())
    assert deleted.status_code == 204 and deleted.content == b""
    assert_error(server.client.get(f"/api/samples/{sample_id}"), 404, "not_found")
    assert_error(server.client.delete(f"/api/samples/{sample_id}", headers=server.auth()), 404, "not_found")
    assert sample_count(server) == 4
    # Its files are gone from the blob store (the others' are all still there).
    assert server.blobs() == blobs_before
    for url in (data["files"]["thumbnail"]["url"], data["files"]["map/normal"]["url"]):
        assert_error(server.client.get(url), 404, "not_found")


def test_upload_of_a_zip_with_files_at_its_root(server, tmp_path):
    # Re-uploading a catalogued capture finds it; a zip without a top folder is read the same.
    archive = zip_capture(server.captures["navy_twill"], tmp_path / "twill.zip", top=None)
    with nothing_stored(server):
        response = upload(server, archive)
    assert response.status_code == 200, response.text
    assert response.json()["data"]["id"] == server.ids["navy_twill"]


def bad_archives(server, tmp_path):
    """(name, archive, status, code, fragment) of uploads that must be refused."""
    navy = server.captures["navy_jersey"]
    cases = []
    (tmp_path / "not.zip").write_bytes(b"PK\x03\x04 but not really a zip" * 10)
    cases.append(("not a zip", tmp_path / "not.zip", 400, "bad_upload", "not a zip"))
    cases.append(("traversal", zip_capture(navy, tmp_path / "trav.zip", extra={"../../evil.png": b"x"}),
                  400, "bad_upload", ".."))
    cases.append(("absolute", zip_entries(tmp_path / "abs.zip", {"/tmp/evil.png": b"x"}), 400, "bad_upload",
                  "absolute"))
    cases.append(("symlink", zip_entries(tmp_path / "link.zip", {}, symlinks={"capture.toml": "/etc/passwd"}),
                  400, "bad_upload", "symbolic link"))
    cases.append(("bomb", zeros_bomb(tmp_path / "bomb.zip", others={"capture/capture.toml": b"version = 1\n"}),
                  400, "bad_upload", "zip bomb"))
    cases.append(("non-image", zip_capture(navy, tmp_path / "exe.zip", extra={"capture/setup.exe": b"MZ"}),
                  400, "bad_upload", "setup.exe"))
    cases.append(("fake image", zip_capture(navy, tmp_path / "fake.zip", extra={"capture/img_08.png": b"GIF89a"}),
                  400, "bad_upload", "img_08.png"))
    many = synthesize(tmp_path / "many", kind="jersey", size=(32, 32), lights=12)
    cases.append(("too many images", zip_capture(many, tmp_path / "many.zip"), 400, "bad_upload", "12 images"))
    cases.append(("over max pixels", zip_capture(navy, tmp_path / "huge.zip",
                                                 extra={"capture/img_08.png": png_header_only(60000, 60000)}),
                  400, "bad_upload", "over the limit"))
    # The capture engine's own errors: images of different sizes.
    mixed = synthesize(tmp_path / "mixed", kind="jersey", size=(48, 48), lights=6, seed=3)
    image = read_image(mixed / "img_02.png")
    write_png(mixed / "img_02.png", np.ascontiguousarray(image[:40, :40]))
    cases.append(("sizes differ", zip_capture(mixed, tmp_path / "mixed.zip"), 400, "bad_capture", "img_02.png"))
    return cases


def test_bad_uploads_are_refused_and_nothing_is_stored(server, tmp_path):
    for name, archive, status, code, fragment in bad_archives(server, tmp_path):
        with nothing_stored(server):
            error = assert_error(upload(server, archive), status, code, fragment)
        assert str(server.root) not in error["message"], (name, error["message"])  # no server paths


def test_bad_metadata_is_refused_before_the_capture_runs(server, tmp_path, plain_capture):
    archive = zip_capture(plain_capture, tmp_path / "p.zip")
    with nothing_stored(server):
        assert_error(upload(server, archive, metadata="{not json"), 400, "invalid_value", "JSON")
        assert_error(upload(server, archive, metadata="[1, 2]"), 400, "invalid_value", "object")
        assert_error(upload(server, archive, metadata=json.dumps({"weight_gsm": -3})), 400, "invalid_value",
                     "weight_gsm")
        assert_error(upload(server, archive, metadata=json.dumps({"construction": "spaceship"})), 400,
                     "invalid_value", "spaceship")
        assert_error(upload(server, archive, metadata=json.dumps({"fibres": "cotton 50%"})), 400, "invalid_value",
                     "100")
        assert_error(upload(server, archive, name="x" * 300), 400, "invalid_value", "name")


def test_malformed_forms(server, tmp_path, plain_capture):
    archive = zip_capture(plain_capture, tmp_path / "p.zip")
    with nothing_stored(server):
        assert_error(server.client.post("/api/samples", headers=server.auth(), json={"file": "x"}), 415,
                     "unsupported_media_type", "multipart")
        assert_error(server.client.post("/api/samples", headers=server.auth(), data={"name": "x"},
                                        files={"other": ("a.txt", b"x")}), 400, "bad_upload", "'other'")
        assert_error(server.client.post("/api/samples", headers=server.auth(), data={"name": "x"},
                                        files={"metadata": ("m.json", b"{}")}), 400, "bad_upload")
        response = server.client.post("/api/samples", headers={**server.auth(), "Content-Type": "multipart/form-data; boundary=xyz"},
                                      content=b"--xyz\r\nContent-Disposition: form-data; name=\"name\"\r\n\r\nx\r\n--xyz--\r\n")
        assert_error(response, 400, "bad_upload", "no file")
        truncated = b"--xyz\r\nContent-Disposition: form-data; name=\"file\"; filename=\"a.zip\"\r\n\r\n" + archive.read_bytes()[:500]
        response = server.client.post("/api/samples", headers={**server.auth(), "Content-Type": "multipart/form-data; boundary=xyz"},
                                      content=truncated)
        assert_error(response, 400, "bad_upload", "incomplete")


def test_uploads_over_the_size_limit(server, tmp_path):
    big = tmp_path / "big.zip"
    big.write_bytes(os.urandom(5 << 20))  # the server takes 4 MiB
    with nothing_stored(server):
        # Content-Length says it: refused before reading.
        assert_error(upload(server, big), 413, "payload_too_large", "4.0 MiB")

        # No Content-Length (chunked): counted while streaming.
        def chunks():
            boundary = b"bnd"
            yield b"--bnd\r\nContent-Disposition: form-data; name=\"file\"; filename=\"big.zip\"\r\n\r\n"
            data = big.read_bytes()
            for start in range(0, len(data), 1 << 16):
                yield data[start : start + (1 << 16)]
            yield b"\r\n--" + boundary + b"--\r\n"

        response = server.client.post(
            "/api/samples", content=chunks(),
            headers={**server.auth(), "Content-Type": "multipart/form-data; boundary=bnd"},
        )
        assert "content-length" not in {k.lower() for k in response.request.headers}
        assert_error(response, 413, "payload_too_large")
    # The server still answers on new connections.
    assert server.client.get("/api/health").status_code == 200


def test_an_unauthenticated_large_upload_still_gets_its_error(server, tmp_path):
    big = tmp_path / "big.zip"
    big.write_bytes(os.urandom(3 << 20))
    with httpx.Client(base_url=server.url, timeout=30) as client, open(big, "rb") as handle:
        response = client.post("/api/samples", files={"file": ("big.zip", handle, "application/zip")})
    assert_error(response, 401, "unauthorized")


def test_upload_zip_is_a_real_zip_of_the_capture(server, tmp_path):
    # Guard for the helpers: the good archive holds the capture's top-level files only.
    archive = zip_capture(server.captures["navy_jersey"], tmp_path / "a.zip")
    with zipfile.ZipFile(archive) as zf:
        assert sorted(zf.namelist()) == sorted(f"capture/{p.name}" for p in server.captures["navy_jersey"].iterdir()
                                               if p.is_file())
