"""Bearer tokens for writes: created once, stored only as SHA-256 digests, optionally expiring."""

from __future__ import annotations

import enum
import hashlib
import hmac
import math
import secrets
from datetime import datetime, timedelta, timezone

from sqlalchemy import select
from sqlalchemy.orm import Session

from selvedge.catalogue.models import ApiToken, utc_now
from selvedge.errors import InputError

PREFIX = "slv_"
#: The longest lifetime ``expires_days`` may ask for (100 years: "never" is None, not a big number).
MAX_EXPIRES_DAYS = 36_500


class TokenCheck(enum.Enum):
    """What :func:`check_token` found."""

    VALID = "valid"
    INVALID = "invalid"  # not a token of this catalogue (mistyped, revoked, made up)
    EXPIRED = "expired"  # a token of this catalogue past its expiry


def _digest(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def as_utc(moment: datetime) -> datetime:
    """``moment`` as an aware UTC datetime (SQLite hands back naive datetimes: they were stored in UTC)."""
    return moment.replace(tzinfo=timezone.utc) if moment.tzinfo is None else moment.astimezone(timezone.utc)


def create_token(session: Session, *, name: str, expires_days: float | None = None,
                 now: datetime | None = None) -> str:
    """Create a token named ``name`` and return it (the only time it is shown).

    With ``expires_days``, the token stops working that many days from now (fractions allowed);
    without, it works until revoked.
    """
    name = " ".join(name.split())
    if not name or len(name) > 100:
        raise InputError("a token needs a name of 1 to 100 characters (who or what uses it)")
    expires_at = None
    if expires_days is not None:
        if not math.isfinite(expires_days) or not 0 < expires_days <= MAX_EXPIRES_DAYS:
            raise InputError(f"a token's expiry must be from a moment to {MAX_EXPIRES_DAYS} days away, "
                             f"got {expires_days:g} days; leave it out for a token that does not expire")
        expires_at = as_utc(now or utc_now()) + timedelta(days=expires_days)
    token = PREFIX + secrets.token_urlsafe(32)
    session.add(ApiToken(name=name, digest=_digest(token), expires_at=expires_at))
    session.commit()
    return token


def check_token(session: Session, *, token: str, now: datetime | None = None) -> TokenCheck:
    """Whether ``token`` is a live token of this catalogue, an expired one, or none; records a live one's use."""
    if not token.startswith(PREFIX) or len(token) > 200:
        return TokenCheck.INVALID
    digest = _digest(token)
    row = session.scalars(select(ApiToken).where(ApiToken.digest == digest)).first()
    if row is None or not hmac.compare_digest(row.digest, digest):
        return TokenCheck.INVALID
    now = as_utc(now or utc_now())
    if row.expires_at is not None and as_utc(row.expires_at) <= now:
        return TokenCheck.EXPIRED
    row.last_used_at = now
    session.commit()
    return TokenCheck.VALID


def verify_token(session: Session, *, token: str) -> bool:
    """Whether ``token`` is a live token (not expired); records its use."""
    return check_token(session, token=token) is TokenCheck.VALID


def list_tokens(session: Session) -> list[ApiToken]:
    return list(session.scalars(select(ApiToken).order_by(ApiToken.created_at)).all())


def revoke_token(session: Session, *, name: str) -> int:
    """Delete the tokens named ``name``; returns how many."""
    rows = session.scalars(select(ApiToken).where(ApiToken.name == name)).all()
    for row in rows:
        session.delete(row)
    session.commit()
    return len(rows)
