"""The HTTP API over a catalogue (FastAPI): ``selvedge serve`` runs it.

::

    from selvedge.server import run
    from selvedge.server.settings import Settings
    run(Settings(catalogue=Path("catalogue"), port=8000))

:func:`selvedge.server.app.create_app` builds the ASGI app for any server.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from selvedge.server.settings import Settings


def run(settings: Settings | None = None) -> None:
    """Serve the API with uvicorn on ``settings.host:settings.port`` until interrupted.

    With ``settings.workers`` above 1, uvicorn starts that many processes on
    one socket; each builds the app from the same settings, handed over as
    ``SELVEDGE_*`` environment variables (the workers are fresh interpreters).
    """
    import os

    import uvicorn

    from selvedge.server import errors
    from selvedge.server.app import create_app
    from selvedge.server.settings import Settings

    settings = settings or Settings()
    if settings.workers <= 1:
        uvicorn.run(create_app(settings), host=settings.host, port=settings.port, log_level="warning",
                    http=errors.HTTP_PROTOCOL)
        return
    os.environ.update(settings.as_environment())
    uvicorn.run("selvedge.server.app:create_app", factory=True, workers=settings.workers, host=settings.host,
                port=settings.port, log_level="warning", http=errors.HTTP_PROTOCOL)
