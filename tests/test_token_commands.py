"""`selvedge token list` and `selvedge token revoke`, run as a user runs them, and a revoked token at a real server."""

from __future__ import annotations

import json
import subprocess
import sys
import uuid
from contextlib import closing
from datetime import datetime, timedelta, timezone
from pathlib import Path

import httpx
import pytest

from selvedge.catalogue import tokens
from selvedge.catalogue.tokens import TokenCheck, check_token

from tests.server.conftest import assert_error, start_server, stop_server

SELVEDGE = Path(sys.executable).with_name("selvedge")


def run(backend, root: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(SELVEDGE), "token", *args, "--catalogue", str(root), *backend.cli(root)],
                          capture_output=True, text=True, timeout=120, env=None)


def create(backend, root: Path, name: str, *extra: str) -> str:
    made = run(backend, root, "create", "--name", name, *extra)
    assert made.returncode == 0, made.stderr
    token = made.stdout.strip()
    assert token.startswith(tokens.PREFIX)
    return token


def listed(backend, root: Path) -> list[dict]:
    shown = run(backend, root, "list", "--json")
    assert shown.returncode == 0, shown.stderr
    return json.loads(shown.stdout)


def assert_one_line_error(result: subprocess.CompletedProcess, *fragments: str) -> None:
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1, result.stderr
    for fragment in fragments:
        assert fragment in result.stderr, result.stderr
    assert result.stdout == ""


def test_list_shows_every_token_but_never_a_secret(backend, tmp_path):
    root = tmp_path / "catalogue"
    ci = create(backend, root, "ci")
    me = create(backend, root, "me [bold]", "--expires-days", "30")
    table = run(backend, root, "list")
    assert table.returncode == 0, table.stderr
    for secret in (ci, me, ci[len(tokens.PREFIX):], me[len(tokens.PREFIX):]):
        assert secret not in table.stdout
    lines = table.stdout.splitlines()
    assert "2 token(s)" in lines[0]
    assert all(column in table.stdout for column in ("id", "name", "created", "expires", "last used", "revoked"))
    ci_line = next(line for line in lines if " ci " in line)
    me_line = next(line for line in lines if "me [bold]" in line)  # a name is printed, never read as markup
    assert "never" in ci_line and "live" in ci_line
    assert "never" in me_line and "live" in me_line  # never used yet

    rows = listed(backend, root)
    assert [row["name"] for row in rows] == ["ci", "me [bold]"]
    assert set(rows[0]) == {"id", "name", "created_at", "expires_at", "last_used_at", "revoked_at", "state"}
    assert rows[0]["expires_at"] is None and rows[0]["revoked_at"] is None and rows[0]["state"] == "live"
    expires = datetime.fromisoformat(rows[1]["expires_at"].replace("Z", "+00:00"))
    assert abs(expires - (datetime.now(timezone.utc) + timedelta(days=30))) < timedelta(minutes=5)
    raw = json.dumps(rows)
    assert ci not in raw and me not in raw
    with closing(backend.open(root, create=False)) as store, store.session() as session:  # digests are not shown either
        for row in tokens.list_tokens(session):
            assert row.digest not in table.stdout and row.digest not in raw


def test_revoke_by_name_and_by_id_and_twice(backend, tmp_path):
    root = tmp_path / "catalogue"
    ci = create(backend, root, "ci")
    me = create(backend, root, "me")
    keep = create(backend, root, "keep")
    ids = {row["name"]: row["id"] for row in listed(backend, root)}

    by_name = run(backend, root, "revoke", "ci")
    assert by_name.returncode == 0, by_name.stderr
    assert f"revoked token {ids['ci']} (ci)" in by_name.stdout
    by_id = run(backend, root, "revoke", str(ids["me"]))
    assert by_id.returncode == 0, by_id.stderr
    assert f"revoked token {ids['me']} (me)" in by_id.stdout

    twice = run(backend, root, "revoke", "ci")
    assert twice.returncode == 0, twice.stderr
    assert "already revoked" in twice.stdout and "nothing changed" in twice.stdout

    rows = {row["name"]: row for row in listed(backend, root)}
    assert rows["ci"]["state"] == rows["me"]["state"] == "revoked"
    assert rows["ci"]["revoked_at"] is not None and rows["keep"]["revoked_at"] is None
    table = run(backend, root, "list").stdout
    assert next(line for line in table.splitlines() if " me " in line).rstrip(" │").endswith("revoked")
    with closing(backend.open(root, create=False)) as store, store.session() as session:
        assert check_token(session, token=ci) is TokenCheck.INVALID  # as for a mistyped token
        assert check_token(session, token=me) is TokenCheck.INVALID
        assert check_token(session, token=keep) is TokenCheck.VALID


def test_a_name_shared_by_live_tokens_needs_the_id(backend, tmp_path):
    root = tmp_path / "catalogue"
    create(backend, root, "ci")
    create(backend, root, "ci")
    first, second = (row["id"] for row in listed(backend, root))
    assert_one_line_error(run(backend, root, "revoke", "ci"), "2 tokens are named 'ci'", f"ids {first}, {second}")
    assert run(backend, root, "revoke", str(first)).returncode == 0
    # One of them revoked: the name means the live one now, then the last is already revoked.
    assert f"revoked token {second} (ci)" in run(backend, root, "revoke", "ci").stdout
    assert "already revoked" in run(backend, root, "revoke", "ci").stdout


def test_errors_are_one_line_with_status_2(backend, tmp_path):
    root = tmp_path / "catalogue"
    assert_one_line_error(run(backend, root, "list"), "no catalogue")  # no catalogue is made by listing
    assert not root.exists()
    assert_one_line_error(run(backend, root, "revoke", "ci"), "no catalogue")
    create(backend, root, "ci")
    assert_one_line_error(run(backend, root, "revoke", "nope"), "no token has the id or name 'nope'")
    assert_one_line_error(run(backend, root, "revoke", "99"), "'99'")
    assert_one_line_error(run(backend, root, "revoke", "  "), "id or name")
    assert [row["state"] for row in listed(backend, root)] == ["live"]  # nothing changed
    empty = tmp_path / "empty"
    empty.mkdir()
    backend.open(empty).close()
    none = run(backend, empty, "list")
    assert none.returncode == 0 and "no tokens" in none.stdout
    assert listed(backend, empty) == []


def test_the_server_refuses_a_revoked_token_as_invalid(backend, tmp_path):
    root = tmp_path / "catalogue"
    revoked = create(backend, root, "revoked")
    live = create(backend, root, "live")
    log = tmp_path / "server.log"
    process, url = start_server(root, log, database_url=backend.url(root))
    try:
        with httpx.Client(base_url=url, timeout=30.0) as client:
            def patch(token: str | None) -> httpx.Response:
                headers = {} if token is None else {"Authorization": f"Bearer {token}"}
                return client.patch(f"/api/samples/{uuid.uuid4()}", json={"name": "x"}, headers=headers)

            assert_error(patch(None), 401, "unauthorized")  # the route checks the token first
            # Both pass the token check before revoking (the sample then is not found).
            assert patch(revoked).status_code == 404 and patch(live).status_code == 404
            done = run(backend, root, "revoke", "revoked")  # while the server runs
            assert done.returncode == 0, done.stderr
            response = patch(revoked)
            assert_error(response, 401, "invalid_token", "not valid")
            assert response.headers["www-authenticate"].startswith('Bearer error="invalid_token"')
            assert patch(live).status_code == 404
    finally:
        stop_server(process, log)
    rows = {row["name"]: row for row in listed(backend, root)}
    assert rows["live"]["last_used_at"] is not None and rows["revoked"]["state"] == "revoked"


@pytest.mark.parametrize("ref", ["revoked", "1"])
def test_library_revoke_token(backend, tmp_path, ref):
    now = datetime(2026, 12, 17, 12, 0, tzinfo=timezone.utc)
    with closing(backend.open(tmp_path / "catalogue")) as store, store.session() as session:
        token = tokens.create_token(session, name="revoked", now=now)
        done = tokens.revoke_token(session, ref, now=now)
        assert (done.id, done.name, done.revoked_at, done.already) == (1, "revoked", now, False)
        row = tokens.find_token(session, "revoked")
        assert tokens.is_revoked(row) and tokens.revoked_at(row) == now and tokens.token_state(row) == "revoked"
        assert check_token(session, token=token) is TokenCheck.INVALID
        again = tokens.revoke_token(session, ref, now=now + timedelta(days=1))
        assert again.already and again.revoked_at == now
        with pytest.raises(ValueError, match="no token"):
            tokens.revoke_token(session, "other")
