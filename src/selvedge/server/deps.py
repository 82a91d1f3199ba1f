"""Dependencies the routes declare: settings, the open catalogue, a database session, the search index,
the write token.

The search index (:mod:`selvedge.catalogue.index`) is refreshed off the event loop
---------------------------------------------------------------------------------

A write bumps the catalogue's generation and records the samples it changed; the next search (or
similar-samples request) in each process reads that generation (one indexed read, as every search does)
and, finding its index older, starts a refresh in a worker thread: the index updated with just the
changed samples (tens of milliseconds), or rebuilt when the change log cannot say (seconds on a large
catalogue).  One refresh per process at a time; one already running is joined, and one asked for during
it (a write that came after it took its snapshot) runs right after it, so no write is left out.  The
finished index is swapped in with one assignment.  Meanwhile:

* a search that finds the index behind waits for the rebuild up to :data:`FRESH_WAIT_S` — awaiting, so
  the event loop serves everything else — and past that answers from the previous index: it is stale by
  at most the writes the rebuild in flight (and the one queued after it) will bring in;
* reads of one sample (``GET /api/samples/{id}``), health and files read the database and are always
  current; so is a write's own response, which is where a client that needs read-your-writes gets them;
* any search that starts after the swap sees the new data; every search response says which generation
  of the catalogue it was answered from, in :data:`INDEX_GENERATION_HEADER`;
* a rebuild that fails is logged and changes nothing: searches keep the previous index, and the next
  search after :data:`RETRY_AFTER_S` tries again.

With ``selvedge serve --workers N`` each process does this for itself: each sees the others' writes
through the generation in the shared database.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator
from typing import Annotated

import anyio.to_thread
from fastapi import Depends, Request, Response
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from selvedge.catalogue import tokens
from selvedge.catalogue.index import CatalogueIndex, IndexCache, index_cache, read_generation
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

logger = logging.getLogger("selvedge.server")

#: How long a search that finds the index behind the catalogue waits for the rebuild before answering
#: from the previous index, seconds (a small catalogue rebuilds well within it, so its searches are current).
FRESH_WAIT_S = 0.25
#: After a failed rebuild, the next one starts no sooner than this, seconds.
RETRY_AFTER_S = 5.0
#: The response header that gives the catalogue generation a search was answered from.
INDEX_GENERATION_HEADER = "Selvedge-Index-Generation"


class IndexRefresher:
    """Keeps one process's search index current from its event loop: rebuilds run in a worker thread,
    one at a time, and requests wait for them only up to :data:`FRESH_WAIT_S` (see the module's notes)."""

    def __init__(self, catalogue: Catalogue, cache: IndexCache, *, fresh_wait_s: float | None = None) -> None:
        self.loop = asyncio.get_running_loop()
        self._fresh_wait_s = fresh_wait_s  # None: FRESH_WAIT_S
        self._catalogue = catalogue
        self.cache = cache
        self._wanted = 0  # the newest generation a request has seen
        self._task: asyncio.Task[None] | None = None
        self._swapped = asyncio.Event()  # set (and replaced) whenever a rebuild ends
        self._failed_at: float | None = None

    def _fresh(self, generation: int) -> bool:
        index = self.cache.index
        return index is not None and index.generation >= generation

    async def index(self, generation: int) -> CatalogueIndex:
        """The index to answer a request that read ``generation`` from the database."""
        if not self._fresh(generation):
            self._wanted = max(self._wanted, generation)
            self._start()
            deadline = self.loop.time() + (FRESH_WAIT_S if self._fresh_wait_s is None else self._fresh_wait_s)
            while not self._fresh(generation) and self._task is not None:
                # With no index at all yet (never, once the app has started), wait for the first.
                timeout = None if self.cache.index is None else deadline - self.loop.time()
                if timeout is not None and timeout <= 0:
                    break  # answer from the previous index
                try:
                    await asyncio.wait_for(self._swapped.wait(), timeout)
                except TimeoutError:
                    break
        index = self.cache.index
        if index is None:
            raise ApiError(503, "unavailable", "The search index could not be built; try again shortly.")
        return index

    def _start(self) -> None:
        if self._task is not None:
            return  # the running rebuild looks at self._wanted when it ends
        if self._failed_at is not None and self.loop.time() - self._failed_at < RETRY_AFTER_S:
            return
        self._task = self.loop.create_task(self._rebuild())

    async def _rebuild(self) -> None:
        try:
            while True:
                try:
                    built = await anyio.to_thread.run_sync(self.cache.rebuild, self._catalogue.session)
                except Exception:
                    self._failed_at = self.loop.time()
                    logger.exception("Rebuilding the search index failed; searches keep the previous index.")
                    return
                self._failed_at = None
                self._notify()
                if built.generation >= self._wanted:
                    return
        finally:
            self._task = None
            self._notify()

    def _notify(self) -> None:
        self._swapped.set()
        self._swapped = asyncio.Event()


def _refresher(request: Request, catalogue: Catalogue, url: str) -> IndexRefresher:
    """The app's refresher for this event loop (a new loop, as in a second test client, gets its own)."""
    refresher: IndexRefresher | None = getattr(request.app.state, "index_refresher", None)
    if refresher is None or refresher.loop is not asyncio.get_running_loop() or refresher.cache is not index_cache(url, catalogue.fields):
        settings = getattr(request.app.state, "settings", None)
        refresher = IndexRefresher(catalogue, index_cache(url, catalogue.fields),
                                   fresh_wait_s=getattr(settings, "index_fresh_wait_s", None))
        request.app.state.index_refresher = refresher
    return refresher


async def get_index(request: Request, response: Response, catalogue: CatalogueDep) -> CatalogueIndex:
    """The search index to answer from: current, or the previous one while a rebuild runs.

    The catalogue's generation is read on a connection of its own, returned to the pool at once: a
    search waiting for a rebuild holds no connection (waiting searches once held them all, and the
    next request then blocked the event loop waiting for the pool).
    """
    url, generation = read_generation(catalogue.engine)
    index = await _refresher(request, catalogue, url).index(int(generation or 0))
    response.headers[INDEX_GENERATION_HEADER] = str(index.generation)
    return index


IndexDep = Annotated[CatalogueIndex, Depends(get_index)]

bearer = HTTPBearer(
    auto_error=False,
    scheme_name="token",
    description="A write token from `selvedge token create --name me` (run against the server's catalogue), "
                "sent as `Authorization: Bearer <token>`.",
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
