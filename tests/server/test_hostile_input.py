"""A corpus of hostile input against the real server on loopback: every case is a 4xx in the error envelope
and stores nothing (sample count, blob folder, staging folder and the edited sample unchanged).

The corpus holds the audit's cases (entry names over 255 bytes, metadata nested 30,000 deep or holding a
5000-digit integer or NaN/Infinity, a bundle's material.json nested 200,000 deep, a Content-Length that is
not a number) and the hostile archives tested elsewhere (traversal, absolute paths, links, zip bombs,
encryption, overlaps, duplicates, fake images...), on both upload endpoints.  Below it: the metadata
limits, the unit parse and the strict JSON of exports, and uvicorn's own 400 in the envelope.
"""

from __future__ import annotations

import io
import json
import math
import socket
import subprocess
import sys
import textwrap
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import httpx
import numpy as np
import pytest

from selvedge.catalogue.metadata import (
    MAX_JSON_DEPTH,
    MAX_JSON_INT,
    JSONLimitError,
    finite_json,
    normalise_metadata,
    parse_json_text,
)
from selvedge.errors import InputError
from selvedge.interchange.bundle import bundle_files, write_bundle
from selvedge.interchange.material import Material
from selvedge.interchange.u3m import u3m_document, write_u3ma
from selvedge.synth import synthesize

from .conftest import _free_port, assert_error
from .zips import patch_entry, png_header_only, zeros_bomb, zip_capture, zip_entries

LONG = "a" * 300  # one name component over 255 bytes
WIDE = "é" * 130  # 130 characters, 260 bytes in UTF-8: the limit is in bytes


# --- The corpus ---------------------------------------------------------------------------------------------


@dataclass
class Env:
    server: object
    tmp: Path
    navy: Path  # a good capture folder
    bundle: bytes  # a good map bundle (an export)


@dataclass(frozen=True)
class Case:
    endpoint: str  # "upload", "import", "patch" or "raw"
    status: int
    code: str
    fragment: str
    build: Callable[[Env], object]  # the archive (bytes or Path) and form fields, the PATCH body or raw bytes
    metadata: str | None = None


def _zip(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def _material_json(**fields) -> bytes:
    return json.dumps({"format": "selvedge-map-bundle", "version": 1, "pixel_size_mm": 0.1, **fields}).encode()


def _deep(levels: int) -> str:
    return "[" * levels + "]" * levels


def _bundle_with(env: Env, material_json: bytes) -> bytes:
    """The good bundle with its material.json replaced."""
    source = zipfile.ZipFile(io.BytesIO(env.bundle))
    members = {name: source.read(name) for name in source.namelist()}
    members["material.json"] = material_json
    return _zip(members)


def _nav(env: Env, name: str, **kwargs) -> Path:
    return zip_capture(env.navy, env.tmp / name, **kwargs)


def _encrypted(env: Env) -> Path:
    return patch_entry(_nav(env, "enc.zip"), 0, set_flags=0x1)


def _overlapping(env: Env) -> Path:
    return patch_entry(_nav(env, "overlap.zip"), 2, header_offset_of=1)


def _liar(env: Env) -> Path:
    archive = zeros_bomb(env.tmp / "liar.zip", name="capture/img_00.png", size=64 << 20,
                         others={"capture/capture.toml": b"version = 1\n"})
    return patch_entry(archive, 0, file_size=2 << 20)


def _duplicate(env: Env) -> Path:
    return zip_entries(env.tmp / "dup.zip", {"capture/a.png": b"x", "capture/A.PNG": b"y"})


def _too_many_images(env: Env) -> Path:
    many = synthesize(env.tmp / "many", kind="jersey", size=(32, 32), lights=12)
    return zip_capture(many, env.tmp / "many.zip")


def _u3ma(u3m: bytes) -> bytes:
    return _zip({"material.u3m": u3m})


def _content_length(value: str) -> Callable[[Env], bytes]:
    def build(env: Env) -> bytes:
        return (f"POST /api/samples HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {env.server.token}\r\n"
                f"Content-Type: multipart/form-data; boundary=x\r\nConnection: close\r\nContent-Length: {value}\r\n\r\n"
                ).encode()
    return build


def _metadata_case(endpoint: str, metadata: str, fragment: str) -> Case:
    return Case(endpoint, 400, "invalid_value", fragment, lambda env: None, metadata=metadata)


CORPUS: dict[str, Case] = {
    # Entry names over the file system's 255 bytes (a 500 before), on both endpoints.
    "upload: entry name of 300 bytes": Case("upload", 400, "bad_upload", "255 bytes",
                                            lambda env: _nav(env, "long.zip", extra={f"capture/{LONG}.png": b"x"})),
    "upload: entry name of 260 bytes in 130 characters": Case(
        "upload", 400, "bad_upload", "255 bytes", lambda env: _nav(env, "wide.zip", extra={f"capture/{WIDE}.png": b"x"})),
    "upload: top folder name of 300 bytes": Case(
        "upload", 400, "bad_upload", "255 bytes", lambda env: _nav(env, "top.zip", top=LONG)),
    "upload: entry name of 1,2xx bytes in all": Case(
        "upload", 400, "bad_upload", "at most 1,024 bytes",
        lambda env: _nav(env, "path.zip", extra={"/".join(["d" * 200] * 6) + "/x.png": b"x"})),
    "import: entry name of 300 bytes": Case(
        "import", 400, "bad_import", "255 bytes",
        lambda env: _zip({"material.json": _material_json(), f"{LONG}.png": b"x"})),
    "import: U3MA texture name of 300 bytes": Case(
        "import", 400, "bad_import", "255 bytes",
        lambda env: _zip({"material.u3m": b"{}", f"textures/{LONG}.png": b"x"})),
    # The metadata form field (JSON).
    "upload: metadata nested 30,000 deep": _metadata_case("upload", '{"extra": ' + _deep(30_000) + "}", "nested"),
    "upload: metadata with a 5000-digit integer": _metadata_case("upload", '{"weight_gsm": ' + "7" * 5000 + "}",
                                                                 "5,000 digits"),
    "upload: metadata with a 17-digit integer": _metadata_case("upload", '{"article_number": 12345678901234567}',
                                                               "as text"),
    "upload: metadata with a 300-character float": _metadata_case("upload", '{"k": 1.' + "5" * 300 + "}",
                                                                  "at most 40"),
    "upload: metadata with NaN": _metadata_case("upload", '{"weight_gsm": NaN}', "NaN"),
    "upload: metadata with NaN in an extra list": _metadata_case("upload", '{"extra": {"k": [1, NaN]}}', "NaN"),
    "upload: metadata with Infinity": _metadata_case("upload", '{"width_cm": Infinity}', "Infinity"),
    "upload: metadata with -Infinity": _metadata_case("upload", '{"k": -Infinity}', "-Infinity"),
    "upload: metadata with 1e999": _metadata_case("upload", '{"k": [1e999]}', "too large"),
    "upload: metadata width '5 mm' (0.5 cm)": _metadata_case("upload", '{"width_cm": "5 mm"}', "0.5"),
    "upload: metadata width in feet": _metadata_case("upload", '{"width_cm": "5 ft"}', "unit"),
    "upload: metadata that is not JSON": _metadata_case("upload", "{not json", "JSON"),
    "import: metadata nested 30,000 deep": _metadata_case("import", _deep(30_000), "nested"),
    "import: metadata with a 5000-digit integer": _metadata_case("import", '{"k": -' + "1" * 5000 + "}", "digits"),
    "import: metadata with NaN": _metadata_case("import", '{"extra": {"k": NaN}}', "NaN"),
    # The bundle's material.json and the U3MA's .u3m.
    "import: material.json nested 200,000 deep": Case(
        "import", 400, "bad_import", "nested",
        lambda env: _bundle_with(env, b'{"format": "selvedge-map-bundle", "version": 1, "metadata": '
                                 + _deep(200_000).encode() + b"}")),
    "import: material.json with NaN": Case(
        "import", 400, "bad_import", "NaN",
        lambda env: _bundle_with(env, _material_json().replace(b'"pixel_size_mm": 0.1', b'"pixel_size_mm": NaN'))),
    "import: material.json with NaN metadata": Case(
        "import", 400, "bad_import", "NaN",
        lambda env: _bundle_with(env, _material_json().replace(b'"version": 1', b'"version": 1, "metadata": '
                                                                               b'{"extra": {"k": [NaN]}}'))),
    "import: material.json with a 5000-digit integer": Case(
        "import", 400, "bad_import", "digits", lambda env: _bundle_with(env, _material_json(
            ).replace(b'"version": 1', b'"version": 1, "n": ' + b"9" * 5000))),
    "import: material.json with a bad repeat_mm": Case(
        "import", 400, "bad_import", "repeat_mm", lambda env: _bundle_with(env, _material_json(repeat_mm=[{}, 1]))),
    "import: .u3m nested 200,000 deep": Case(
        "import", 400, "bad_import", "nested", lambda env: _u3ma(_deep(200_000).encode())),
    "import: .u3m with Infinity": Case(
        "import", 400, "bad_import", "Infinity", lambda env: _u3ma(b'{"schema": "1.1", "material": {"x": Infinity}}')),
    # The edit endpoint's JSON body (FastAPI parses it; the values are checked like metadata).
    "patch: NaN in an extra list": Case("patch", 400, "invalid_value", "finite",
                                        lambda env: b'{"extra": {"k": [NaN]}}'),
    "patch: Infinity weight": Case("patch", 400, "invalid_value", "weight_gsm", lambda env: b'{"weight_gsm": Infinity}'),
    "patch: body nested 30,000 deep": Case("patch", 400, "bad_request", "",
                                           lambda env: b'{"extra": ' + _deep(30_000).encode() + b"}"),
    # A Content-Length that is not a number (refused by uvicorn before the app: see the xfail below).
    "raw: Content-Length 'abc'": Case("raw", 400, "bad_request", "Content-Length", _content_length("abc")),
    "raw: Content-Length '-5'": Case("raw", 400, "bad_request", "Content-Length", _content_length("-5")),
    # The hostile archives of tests/server/test_write.py and tests/catalogue/test_uploads.py.
    "upload: not a zip": Case("upload", 400, "bad_upload", "not a zip", lambda env: b"PK\x03\x04 but not a zip" * 10),
    "upload: traversal": Case("upload", 400, "bad_upload", "..",
                              lambda env: _nav(env, "trav.zip", extra={"../../evil.png": b"x"})),
    "upload: absolute path": Case("upload", 400, "bad_upload", "absolute",
                                  lambda env: zip_entries(env.tmp / "abs.zip", {"/tmp/evil.png": b"x"})),
    "upload: drive letter": Case("upload", 400, "bad_upload", "absolute",
                                 lambda env: _nav(env, "drive.zip", extra={"C:/evil.png": b"x"})),
    "upload: backslash": Case("upload", 400, "bad_upload", "backslash",
                              lambda env: _nav(env, "bs.zip", extra={"capture\\..\\evil.png": b"x"})),
    "upload: control character": Case("upload", 400, "bad_upload", "control",
                                      lambda env: _nav(env, "ctl.zip", extra={"capture/ev\x01il.png": b"x"})),
    "upload: symbolic link": Case("upload", 400, "bad_upload", "symbolic link", lambda env: zip_entries(
        env.tmp / "link.zip", {}, symlinks={"capture.toml": "/etc/passwd"})),
    "upload: zip bomb": Case("upload", 400, "bad_upload", "zip bomb", lambda env: zeros_bomb(
        env.tmp / "bomb.zip", others={"capture/capture.toml": b"version = 1\n"})),
    "upload: sizes that lie": Case("upload", 400, "bad_upload", "img_00.png", _liar),
    "upload: encrypted entry": Case("upload", 400, "bad_upload", "encrypted", _encrypted),
    "upload: overlapping entries": Case("upload", 400, "bad_upload", "overlap", _overlapping),
    "upload: duplicate entries": Case("upload", 400, "bad_upload", "twice", _duplicate),
    "upload: executable": Case("upload", 400, "bad_upload", "setup.exe",
                               lambda env: _nav(env, "exe.zip", extra={"capture/setup.exe": b"MZ"})),
    "upload: fake image": Case("upload", 400, "bad_upload", "img_08.png",
                               lambda env: _nav(env, "fake.zip", extra={"capture/img_08.png": b"GIF89a"})),
    "upload: too many images": Case("upload", 400, "bad_upload", "12 images", _too_many_images),
    "upload: image over the pixel limit": Case(
        "upload", 400, "bad_upload", "over the limit",
        lambda env: _nav(env, "huge.zip", extra={"capture/img_08.png": png_header_only(60000, 60000)})),
    "import: not a zip": Case("import", 400, "bad_import", "not a zip", lambda env: b"not a zip at all"),
    "import: neither bundle nor U3MA": Case("import", 400, "bad_import", "neither",
                                            lambda env: _zip({"readme.txt": b"hello"})),
    "import: traversal": Case("import", 400, "bad_import", "outside",
                              lambda env: _zip({"material.json": _material_json(), "../../etc/passwd.png": b"x"})),
    "import: symbolic link": Case("import", 400, "bad_import", "symbolic link", lambda env: zip_entries(
        env.tmp / "ilink.zip", {"material.json": _material_json()}, symlinks={"albedo.png": "/etc/passwd"})
        .read_bytes()),
    "import: zip bomb": Case("import", 400, "bad_import", "zip bomb", lambda env: zeros_bomb(
        env.tmp / "ibomb.zip", name="albedo.png", others={"material.json": _material_json()}).read_bytes()),
}

def _params():
    for name in CORPUS:
        yield pytest.param(name, id=name)


@pytest.fixture(scope="module")
def env(server, tmp_path_factory) -> Env:
    bundle = server.client.get(f"/api/samples/{server.ids['red_jersey']}/export/zip")
    assert bundle.status_code == 200
    return Env(server=server, tmp=tmp_path_factory.mktemp("hostile"), navy=server.captures["navy_jersey"],
               bundle=bundle.content)


def _state(server, sample: str) -> tuple:
    count = server.client.get("/api/health").json()["data"]["samples"]
    return count, server.blobs(), server.staging(), server.client.get(sample).json()


def _raw(server, request: bytes) -> httpx.Response:
    """Send raw bytes; the answer parsed into an httpx.Response (status, headers, body)."""
    host, port = server.url.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=10) as sock:
        sock.sendall(request)
        data = b""
        while chunk := sock.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    status_line, *lines = head.decode("latin-1").split("\r\n")
    headers = [tuple(part.strip() for part in line.split(":", 1)) for line in lines]
    return httpx.Response(int(status_line.split()[1]), headers=headers, content=body)


def _send(env: Env, case: Case, sample: str) -> httpx.Response:
    server = env.server
    if case.endpoint == "raw":
        return _raw(server, case.build(env))
    if case.endpoint == "patch":
        return server.client.patch(sample, content=case.build(env),
                                   headers={**server.auth(), "Content-Type": "application/json"})
    path = "/api/samples" if case.endpoint == "upload" else "/api/samples/import"
    archive = case.build(env)
    if archive is None:  # a metadata case: a good file with the hostile metadata
        archive = zip_capture(env.navy, env.tmp / "good.zip") if case.endpoint == "upload" else env.bundle
    content = archive.read_bytes() if isinstance(archive, Path) else archive
    fields = {"metadata": case.metadata} if case.metadata is not None else {}
    return server.client.post(path, headers=server.auth(), files={"file": ("upload.zip", content, "application/zip")},
                              data=fields)


@pytest.mark.parametrize("name", list(_params()))
def test_hostile_input_is_a_4xx_in_the_envelope_and_stores_nothing(env, name):
    case = CORPUS[name]
    server = env.server
    sample = f"/api/samples/{server.ids['navy_twill']}"
    before = _state(server, sample)
    response = _send(env, case, sample)
    assert 400 <= response.status_code < 500, (name, response.status_code, response.text[:300])
    error = assert_error(response, case.status, case.code, case.fragment)
    assert str(server.root) not in error["message"], error["message"]  # no server paths
    assert len(error["message"]) < 600, error["message"]  # the hostile input is not echoed back whole
    assert _state(server, sample) == before
    assert server.client.get("/api/health").status_code == 200  # the server is still there


def test_metadata_limits_name_the_limit_in_detail(env):
    response = _send(env, CORPUS["upload: metadata nested 30,000 deep"], "")
    detail = assert_error(response, 400, "invalid_value", "32 levels")["detail"]
    assert detail == {"field": "metadata", "limit": "depth", "maximum": MAX_JSON_DEPTH}
    response = _send(env, CORPUS["upload: metadata with NaN"], "")
    assert assert_error(response, 400, "invalid_value")["detail"]["limit"] == "finite_numbers"


def test_content_length_refused_by_the_app_itself_is_in_the_envelope(env):
    """A length that parses for uvicorn but is too large for the app: the app's own 413, in the envelope."""
    request = _content_length(str(10**15))(env)
    assert_error(_raw(env.server, request), 413, "payload_too_large")


# --- Metadata: limits before parsing, finite numbers, units -------------------------------------------------


@pytest.mark.parametrize(("text", "fragment"), [
    (_deep(MAX_JSON_DEPTH + 1), "nested more than 32"),
    ('{"a": ' * 100_000, "nested more than 32"),  # unterminated: refused by depth before the parser
    ("[" + "1" * 17 + "]", "17 digits"),
    ("[9007199254740992]", "at most 9,007,199,254,740,991"),
    ("[-9007199254740992]", "at most"),
    ("[1." + "0" * 40 + "]", "at most 40"),
    ("[NaN]", "NaN"), ("[Infinity]", "Infinity"), ("[-Infinity]", "-Infinity"), ("[1e400]", "too large"),
    ("[-1E+400]", "too large"),
])
def test_untrusted_json_limits(text, fragment):
    with pytest.raises(JSONLimitError) as caught:
        parse_json_text(text)
    assert fragment in str(caught.value)


def test_untrusted_json_that_is_fine():
    assert parse_json_text(_deep(MAX_JSON_DEPTH)) == eval(_deep(MAX_JSON_DEPTH))  # noqa: S307 - nested lists
    assert parse_json_text('{"s": "NaN [[[[ \\" {{ 1e999 Infinity", "n": [9007199254740991, -1.5e-300, 0.1]}') == {
        "s": 'NaN [[[[ " {{ 1e999 Infinity', "n": [MAX_JSON_INT, -1.5e-300, 0.1]}
    with pytest.raises(InputError, match="not valid JSON"):
        parse_json_text("{not json")
    big = '{"k": "' + "x" * (1 << 20) + '"}'  # a megabyte string is no deeper than its object
    assert len(parse_json_text(big)["k"]) == 1 << 20


@pytest.mark.parametrize(("field", "text", "value"), [
    ("width_cm", "150", 150.0), ("width_cm", "150 cm", 150.0), ("width_cm", "150cm", 150.0),
    ("width_cm", "1500 mm", 150.0), ("width_cm", "1.5 m", 150.0), ("width_cm", "59 in", 149.86),
    ("width_cm", '59"', 149.86), ("width_cm", "50 MM", 5.0),
    ("weight_gsm", "180", 180.0), ("weight_gsm", "180gsm", 180.0), ("weight_gsm", "180 g/m²", 180.0),
    ("weight_gsm", "180 g / m2", 180.0), ("weight_gsm", "180 g", 180.0), ("weight_gsm", "5 oz/yd2", 169.528738),
])
def test_number_fields_parse_their_units(field, text, value):
    assert normalise_metadata({field: text})[field] == pytest.approx(value)


@pytest.mark.parametrize(("field", "text", "fragment"), [
    ("width_cm", "5 mm", "0.5 is out of range"),  # was read as 5 cm
    ("width_cm", "5 ft", "unit 'ft'"), ("width_cm", "150 gsm", "unit 'gsm'"), ("weight_gsm", "180 cm", "unit 'cm'"),
    ("weight_gsm", "heavy", "a number with an optional unit"), ("weight_gsm", "", "a number"),
    ("weight_gsm", "1e999", "too large"), ("width_cm", "nan", "a number"), ("width_cm", "inf cm", "a number"),
])
def test_number_fields_refuse_other_units(field, text, fragment):
    with pytest.raises(InputError) as caught:
        normalise_metadata({field: text})
    assert fragment in str(caught.value)


@pytest.mark.parametrize("raw", [
    {"weight_gsm": math.nan}, {"width_cm": math.inf}, {"k": math.nan}, {"k": [1.0, math.nan]},
    {"extra": {"k": [-math.inf]}}, {"k": 10**400}, {"name": 10**400},
    {"tags": [math.nan]}, {"fibres": [{"fibre": "cotton", "percent": math.nan}]},
    {"fibres": [{"fibre": "cotton", "percent": 10**400}]},
])
def test_non_finite_and_huge_numbers_never_pass_the_metadata_check(raw):
    with pytest.raises(InputError):
        normalise_metadata(raw)


# --- Exports: strict JSON even for data stored before NaN was refused ----------------------------------------


def _material(metadata: dict) -> Material:
    rng = np.random.default_rng(0)
    normal = np.zeros((8, 8, 3), np.uint16)
    normal[..., 2] = 65535
    return Material(albedo=rng.integers(0, 255, (8, 8, 3), dtype=np.uint8), normal=normal,
                    height=np.zeros((8, 8), np.float32), gloss=None, pixel_size_mm=0.1, metadata=metadata)


LEGACY = {"name": "Old", "weight_gsm": math.nan, "extra": {"k": [1.0, math.nan, math.inf], "j": -math.inf}}


def test_exports_of_legacy_non_finite_metadata_are_strict_json(tmp_path):
    assert finite_json(LEGACY) == {"name": "Old", "weight_gsm": None, "extra": {"k": [1.0, None, None], "j": None}}
    _, document = bundle_files(_material(LEGACY))
    json.dumps(document, allow_nan=False)
    bundle = write_bundle(_material(LEGACY), tmp_path / "b.zip")
    with zipfile.ZipFile(bundle) as archive:
        text = archive.read("material.json").decode()
    assert ": NaN" not in text and "Infinity" not in text  # no bare constants (the descriptions name NaN)
    assert json.loads(text, parse_constant=lambda c: pytest.fail(c))["metadata"]["extra"]["k"] == [1.0, None, None]
    u3m = u3m_document(_material(LEGACY), texture_paths={"normal": "n.png"})
    json.dumps(u3m, allow_nan=False)
    assert u3m["material"]["physics"]["weight"] is None
    write_u3ma(_material(LEGACY), tmp_path / "m.u3ma")  # was a ValueError (the export route's 500)


# --- uvicorn's own 400, before the app, in the envelope -----------------------------------------------------


_TINY_SERVER = textwrap.dedent("""
    import sys, uvicorn
    async def app(scope, receive, send):
        if scope["type"] != "http":
            return
        await send({"type": "http.response.start", "status": 200, "headers": [(b"content-type", b"text/plain")]})
        await send({"type": "http.response.body", "body": b"ok"})
    uvicorn.run(app, host="127.0.0.1", port=int(sys.argv[1]), http=sys.argv[2], log_level="error")
""")


@pytest.mark.parametrize("protocol", ["selvedge.server.errors:EnvelopeHttpToolsProtocol",
                                      "selvedge.server.errors:EnvelopeH11Protocol"])
def test_uvicorn_400_in_the_envelope(protocol):
    """The protocol classes for ``uvicorn.run(http=...)``: a malformed request gets the envelope."""
    from selvedge.server import errors

    assert errors.HTTP_PROTOCOL.startswith("selvedge.server.errors:Envelope")
    port = _free_port()
    process = subprocess.Popen([sys.executable, "-c", _TINY_SERVER, str(port), protocol])
    try:
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 120  # a start-up wait, not a speed test
        while True:
            try:
                assert httpx.get(url).text == "ok"  # a good request still works
                break
            except httpx.TransportError:
                assert time.monotonic() < deadline and process.poll() is None
                time.sleep(0.05)
        fake = type("S", (), {"url": url})
        for value in ("abc", "-5", "12a", "5\r\nContent-Length: 6"):
            request = f"POST / HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Length: {value}\r\n\r\n".encode()
            error = assert_error(_raw(fake, request), 400, "bad_request", "Content-Length")
            assert "send a well-formed" in error["message"]
    finally:
        process.terminate()
        process.wait(timeout=10)
