"""Dependencies the routes declare: settings, the open catalogue, a database session, the write token."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from selvedge.catalogue import tokens
from selvedge.catalogue.store import Catalogue
from selvedge.server.errors import ApiError
from selvedge.server.settings import Settings


async def get_settings(request: Request) -> Settings:
    return request.app.state.settings


async def get_catalogue(request: Request) -> Catalogue:
    """The catalogue the app opened at start-up (closed at shutdown)."""
    return request.app.state.catalogue


SettingsDep = Annotated[Settings, Depends(get_settings)]
CatalogueDep = Annotated[Catalogue, Depends(get_catalogue)]


async def get_session(catalogue: CatalogueDep) -> AsyncIterator[Session]:
    """One database session per request.

    The dependencies are ``async`` so reads run on the event loop without a
    thread hop: a search takes a few milliseconds, less than the hand-off to a
    worker thread and the GIL contention it brings under load.
    """
    with catalogue.session() as session:
        yield session


SessionDep = Annotated[Session, Depends(get_session)]

bearer = HTTPBearer(
    auto_error=False,
    scheme_name="token",
    description="A write token from `selvedge token create --name NAME [--expires-days DAYS]`, sent as "
                "`Authorization: Bearer <token>`.",
)


def require_token(
    session: SessionDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)],
) -> str:
    """The bearer token of a write, checked (RFC 6750): missing → 401 ``unauthorized``; not a token of this
    catalogue → 401 ``invalid_token``; past its expiry → 401 ``token_expired``."""
    if credentials is None or not credentials.credentials:
        raise ApiError(
            401,
            "unauthorized",
            "This needs a write token; send 'Authorization: Bearer <token>' (create one with 'selvedge token create').",
            headers={"WWW-Authenticate": "Bearer"},
        )
    found = tokens.check_token(session, token=credentials.credentials)
    if found is tokens.TokenCheck.EXPIRED:
        raise ApiError(
            401,
            "token_expired",
            "That write token has expired; create a new one with 'selvedge token create'.",
            headers={"WWW-Authenticate": 'Bearer error="invalid_token", error_description="The token has expired"'},
        )
    if found is not tokens.TokenCheck.VALID:
        raise ApiError(
            401,
            "invalid_token",
            "That token is not valid (revoked or mistyped); send a live write token.",
            headers={"WWW-Authenticate": 'Bearer error="invalid_token", error_description="The token is not valid"'},
        )
    return credentials.credentials


TokenDep = Annotated[str, Depends(require_token)]
