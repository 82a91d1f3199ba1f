"""Bearer tokens for writes: created once, stored only as SHA-256 digests, optionally expiring, revocable."""

from __future__ import annotations

import enum
import hashlib
import hmac
import math
import secrets
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone

from sqlalchemy import select
from sqlalchemy.orm import Session

from selvedge.catalogue.models import ApiToken, utc_now
from selvedge.errors import InputError

PREFIX = "slv_"
#: The longest lifetime ``expires_days`` may ask for (100 years: "never" is None, not a big number).
MAX_EXPIRES_DAYS = 36_500
#: How a revoked token's ``digest`` begins: revoking replaces the digest by this, the moment and the id
#: (no migration needed, and the revoked token's hash is forgotten).
REVOKED = "revoked:"
_REVOKED_TIME = "%Y-%m-%dT%H:%M:%SZ"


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


def is_revoked(row: ApiToken) -> bool:
    """Whether ``row`` was revoked (its digest was replaced by a :data:`REVOKED` marker)."""
    return row.digest.startswith(REVOKED)


def revoked_at(row: ApiToken) -> datetime | None:
    """When ``row`` was revoked (aware UTC), or None for a token that was not."""
    if not is_revoked(row):
        return None
    try:
        return datetime.strptime(row.digest[len(REVOKED):].split("/", 1)[0], _REVOKED_TIME).replace(
            tzinfo=timezone.utc)
    except ValueError:  # a marker without a readable time: revoked, moment unknown
        return None


def token_state(row: ApiToken, *, now: datetime | None = None) -> str:
    """``"revoked"``, ``"expired"`` or ``"live"``: what the API makes of ``row``'s token at ``now``."""
    if is_revoked(row):
        return "revoked"
    if row.expires_at is not None and as_utc(row.expires_at) <= as_utc(now or utc_now()):
        return "expired"
    return "live"


def list_tokens(session: Session) -> list[ApiToken]:
    """Every token of the catalogue, revoked and expired ones included, oldest first.

    The rows hold what is stored: id, name, times and the digest (never the token itself); tell a
    revoked one with :func:`is_revoked`.
    """
    return list(session.scalars(select(ApiToken).order_by(ApiToken.created_at, ApiToken.id)).all())


def find_token(session: Session, ref: str) -> ApiToken:
    """The one token ``ref`` names: its id (as :func:`list_tokens` shows it) or its name.

    An id wins over a name that is the same digits. Of several tokens sharing a name, a live
    (unrevoked) one is meant: the revoked ones only when all are. Raises :class:`InputError`
    when nothing matches or several unrevoked tokens share the name (give the id then).
    """
    ref = " ".join(ref.split())  # names are stored with their spaces folded, as create_token does
    if not ref:
        raise InputError("give a token's id or name (see 'selvedge token list')")
    if ref.isdecimal() and len(ref) <= 18:
        row = session.get(ApiToken, int(ref))
        if row is not None:
            return row
    rows = list(session.scalars(select(ApiToken).where(ApiToken.name == ref).order_by(ApiToken.id)).all())
    if not rows:
        raise InputError(f"no token has the id or name {ref!r} (see 'selvedge token list')")
    live = [row for row in rows if not is_revoked(row)]
    if len(live) > 1:
        ids = ", ".join(str(row.id) for row in live)
        raise InputError(f"{len(live)} tokens are named {ref!r} (ids {ids}); give the id of the one to revoke")
    return live[0] if live else rows[-1]


@dataclass(frozen=True)
class Revoked:
    """What :func:`revoke_token` did."""

    id: int
    name: str
    revoked_at: datetime | None
    already: bool  # it had been revoked before (nothing changed)


def revoke_token(session: Session, ref: str, *, now: datetime | None = None) -> Revoked:
    """Revoke the token ``ref`` names (id or name, see :func:`find_token`): from then on it is refused.

    The row stays, for :func:`list_tokens`, but its digest is replaced by a :data:`REVOKED` marker
    with the moment, so no token matches it any more: :func:`check_token` answers
    :attr:`TokenCheck.INVALID`, as for a mistyped token. Revoking a revoked token changes nothing
    and says so (``already``). Raises :class:`InputError` for an unknown or ambiguous ``ref``.
    """
    row = find_token(session, ref)
    if is_revoked(row):
        return Revoked(id=row.id, name=row.name, revoked_at=revoked_at(row), already=True)
    moment = as_utc(now or utc_now()).replace(microsecond=0)
    # Unique like digests are (the id), and never 64 hex digits, so never the digest of a token.
    row.digest = f"{REVOKED}{moment.strftime(_REVOKED_TIME)}/{row.id}"
    session.commit()
    return Revoked(id=row.id, name=row.name, revoked_at=moment, already=False)
