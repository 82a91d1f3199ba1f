"""Bearer tokens for writes: created once, stored only as SHA-256 digests."""

from __future__ import annotations

import hashlib
import hmac
import secrets

from sqlalchemy import select
from sqlalchemy.orm import Session

from selvedge.catalogue.models import ApiToken, utc_now
from selvedge.errors import InputError

PREFIX = "slv_"


def _digest(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def create_token(session: Session, *, name: str) -> str:
    """Create a token named ``name`` and return it (the only time it is shown)."""
    name = " ".join(name.split())
    if not name or len(name) > 100:
        raise InputError("a token needs a name of 1 to 100 characters (who or what uses it)")
    token = PREFIX + secrets.token_urlsafe(32)
    session.add(ApiToken(name=name, digest=_digest(token)))
    session.commit()
    return token


def verify_token(session: Session, *, token: str) -> bool:
    """Whether ``token`` is a live token; records its use."""
    if not token.startswith(PREFIX) or len(token) > 200:
        return False
    digest = _digest(token)
    row = session.scalars(select(ApiToken).where(ApiToken.digest == digest)).first()
    if row is None or not hmac.compare_digest(row.digest, digest):
        return False
    row.last_used_at = utc_now()
    session.commit()
    return True


def list_tokens(session: Session) -> list[ApiToken]:
    return list(session.scalars(select(ApiToken).order_by(ApiToken.created_at)).all())


def revoke_token(session: Session, *, name: str) -> int:
    """Delete the tokens named ``name``; returns how many."""
    rows = session.scalars(select(ApiToken).where(ApiToken.name == name)).all()
    for row in rows:
        session.delete(row)
    session.commit()
    return len(rows)
