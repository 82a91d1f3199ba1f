"""Write tokens that expire: `selvedge token create --expires-days`, the catalogue's check, and the API's
answers (expired → 401 `token_expired`, not a token → 401 `invalid_token`, missing → 401 `unauthorized`)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import datetime, timedelta, timezone
from pathlib import Path

import pytest
from alembic import command
from alembic.config import Config
from sqlalchemy import create_engine, select, text
from sqlalchemy.orm import Session

from selvedge.catalogue import tokens
from selvedge.catalogue.models import ApiToken
from selvedge.catalogue.store import HEAD_REVISION, MIGRATIONS, schema_revision
from selvedge.catalogue.tokens import TokenCheck, check_token, create_token

from .conftest import assert_error

SELVEDGE = Path(sys.executable).with_name("selvedge")
NOW = datetime(2026, 12, 17, 12, 0, tzinfo=timezone.utc)


@contextmanager
def session_on(url: str) -> Iterator[Session]:
    """A plain session on a catalogue's database (no open_catalogue: a server may be using the folder)."""
    engine = create_engine(url)
    try:
        with Session(engine) as session:
            yield session
    finally:
        engine.dispose()


def test_a_token_works_until_its_expiry_and_not_from_then_on(backend, tmp_path):
    catalogue = backend.open(tmp_path / "catalogue")
    try:
        with catalogue.session() as session:
            forever = create_token(session, name="forever", now=NOW)
            month = create_token(session, name="month", expires_days=30, now=NOW)
            hour = create_token(session, name="hour", expires_days=1 / 24, now=NOW)
        with catalogue.session() as session:  # read back from SQLite: naive datetimes, taken as UTC
            rows = {row.name: row for row in tokens.list_tokens(session)}
            assert rows["forever"].expires_at is None
            assert tokens.as_utc(rows["month"].expires_at) == NOW + timedelta(days=30)
            assert tokens.as_utc(rows["hour"].expires_at) == NOW + timedelta(hours=1)
            later = NOW + timedelta(minutes=59)
            assert [check_token(session, token=t, now=later) for t in (forever, month, hour)] == [TokenCheck.VALID] * 3
            at_expiry = NOW + timedelta(hours=1)
            assert check_token(session, token=hour, now=at_expiry) is TokenCheck.EXPIRED
            assert check_token(session, token=month, now=NOW + timedelta(days=30, seconds=1)) is TokenCheck.EXPIRED
            assert check_token(session, token=forever, now=NOW + timedelta(days=3650)) is TokenCheck.VALID
            assert check_token(session, token=hour + "x", now=later) is TokenCheck.INVALID
            assert check_token(session, token="nonsense") is TokenCheck.INVALID
            # An expired token's use is not recorded; a live one's is.
            assert tokens.as_utc(session.get(ApiToken, rows["hour"].id).last_used_at) == later
            for days in (0, -1, float("nan"), float("inf"), tokens.MAX_EXPIRES_DAYS + 1):
                with pytest.raises(ValueError, match="expiry"):
                    create_token(session, name="bad", expires_days=days)
    finally:
        catalogue.close()


def test_tokens_made_before_expiry_existed_never_expire(backend, tmp_path):
    """A catalogue at revision 0002 (no expires_at column) migrates, and its tokens keep working."""
    root = tmp_path / "catalogue"
    root.mkdir()
    url = backend.empty_url(root)
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS))
    config.set_main_option("sqlalchemy.url", url)
    engine = create_engine(url)
    with engine.begin() as connection:
        config.attributes["connection"] = connection
        command.upgrade(config, "0002")
        connection.execute(text("INSERT INTO api_tokens (name, digest, created_at) VALUES ('old', :digest, :at)"),
                           {"digest": tokens._digest("slv_an-old-token"), "at": NOW})
    engine.dispose()
    catalogue = backend.open(root)
    try:
        assert schema_revision(catalogue.engine) == HEAD_REVISION
        with catalogue.session() as session:
            assert check_token(session, token="slv_an-old-token") is TokenCheck.VALID
            assert session.scalars(select(ApiToken.expires_at)).one() is None
    finally:
        catalogue.close()


def test_token_create_takes_expires_days(backend, tmp_path):
    root = tmp_path / "catalogue"
    database = backend.cli(root)
    before = datetime.now(timezone.utc)
    made = subprocess.run([str(SELVEDGE), "token", "create", "--name", "me", "--expires-days", "30",
                           "--catalogue", str(root), *database], capture_output=True, text=True, timeout=120)
    assert made.returncode == 0, made.stderr
    token = made.stdout.strip()
    assert token.startswith("slv_")
    plain = subprocess.run([str(SELVEDGE), "token", "create", "--name", "ci", "--catalogue", str(root), *database],
                           capture_output=True, text=True, timeout=120)
    assert plain.returncode == 0, plain.stderr
    with session_on(backend.url(root)) as session:
        rows = {row.name: row for row in session.scalars(select(ApiToken))}
        expires = tokens.as_utc(rows["me"].expires_at)
        assert before + timedelta(days=30) <= expires <= datetime.now(timezone.utc) + timedelta(days=30)
        assert rows["ci"].expires_at is None
        assert check_token(session, token=token) is TokenCheck.VALID
    for bad in ("0", "-3", "nan", "100000"):
        refused = subprocess.run([str(SELVEDGE), "token", "create", "--name", "x", "--expires-days", bad,
                                  "--catalogue", str(root), *database], capture_output=True, text=True,
                                 timeout=120)
        assert refused.returncode == 2, (bad, refused.stdout, refused.stderr)
        assert "--expires-days" in refused.stderr and "Traceback" not in refused.stderr
    with session_on(backend.url(root)) as session:
        assert len(session.scalars(select(ApiToken)).all()) == 2  # nothing made by the refused ones


def test_the_api_refuses_expired_and_wrong_tokens_with_their_codes(server):
    sample = f"/api/samples/{server.ids['forest_rib']}"
    with session_on(server.database_url) as session:
        expired = create_token(session, name="expired", expires_days=1, now=datetime.now(timezone.utc) - timedelta(days=2))
        live = create_token(session, name="live", expires_days=30)

    for request in (
        lambda token: server.client.patch(sample, json={"name": "Nope"}, headers=server.auth(token)),
        lambda token: server.client.delete(sample, headers=server.auth(token)),
        lambda token: server.client.post("/api/samples", files={"file": ("a.zip", b"PK", "application/zip")},
                                         headers=server.auth(token)),
    ):
        error = assert_error(request(expired), 401, "token_expired", "expired", "selvedge token create")
        assert request(expired).headers["www-authenticate"].startswith('Bearer error="invalid_token"')
        for wrong in ("slv_not-a-real-token", "nonsense", expired + "x"):
            response = request(wrong)
            assert_error(response, 401, "invalid_token", "not valid")
            assert response.headers["www-authenticate"].startswith('Bearer error="invalid_token"')
        missing = server.client.patch(sample, json={"name": "Nope"})
        assert_error(missing, 401, "unauthorized", "token")
        assert missing.headers["www-authenticate"] == "Bearer"
        assert error["message"].endswith(".")
    assert server.client.get(sample).json()["data"]["name"] == "Forest rib"  # nothing changed

    changed = server.client.patch(sample, json={"tags": ["knitwear", "winter", "expiring"]}, headers=server.auth(live))
    assert changed.status_code == 200, changed.text
    assert "expiring" in changed.json()["data"]["tags"]
    restored = server.client.patch(sample, json={"tags": ["knitwear", "winter"]}, headers=server.auth(live))
    assert restored.status_code == 200
    with session_on(server.database_url) as session:
        used = {row.name: row.last_used_at for row in session.scalars(select(ApiToken))}
    assert used["live"] is not None and used["expired"] is None


def test_the_schema_documents_the_token_codes(server):
    spec = server.client.get("/openapi.json").json()
    for path, method in (("/api/samples", "post"), ("/api/samples/{sample_id}", "patch"),
                         ("/api/samples/{sample_id}", "delete"), ("/api/samples/import", "post")):
        responses = spec["paths"][path][method]["responses"]
        assert "401" in responses and "403" not in responses, (path, method)
        assert "invalid_token" in responses["401"]["description"]
        assert "token_expired" in responses["401"]["description"]
