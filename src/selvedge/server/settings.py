"""Server settings: one :class:`Settings`, read from ``SELVEDGE_*`` environment variables.

Every field can be given as an environment variable named ``SELVEDGE_`` +
the field in upper case (``SELVEDGE_CATALOGUE=/data/catalogue``,
``SELVEDGE_MAX_UPLOAD_IMAGES=32``, ``SELVEDGE_CORS_ORIGINS=https://a.example,https://b.example``)
or passed to the constructor (the command line does that).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from selvedge.catalogue.blobs import blob_url_help
from selvedge.catalogue.uploads import UploadLimits

_DEFAULTS = UploadLimits()

#: Where `make install` builds the web front end (`npm run build` in web/).
BUILT_FRONT_END = Path(__file__).resolve().parent / "frontend"


class Settings(BaseSettings):
    """Where the catalogue is, where to listen, and what an upload may hold."""

    model_config = SettingsConfigDict(env_prefix="SELVEDGE_", extra="ignore", validate_default=True)

    catalogue: Path = Field(Path("catalogue"), description="Catalogue folder (database, blobs, staging).")
    database_url: str | None = Field(
        None, description="SQLAlchemy database URL; default the SQLite database inside the catalogue folder."
    )
    blob_url: str | None = Field(None, description=blob_url_help())
    blob_redirect: bool = Field(
        False, description="Answer /files of a remote blob store with a 307 to a presigned URL of the object (valid "
                           "an hour) instead of streaming it through the server.",
    )
    host: str = Field("127.0.0.1", description="Interface to listen on.")
    port: int = Field(8000, ge=0, le=65535, description="TCP port (0: any free port).")
    workers: int = Field(1, ge=1, le=64, description="Server processes sharing the socket (each holds its own "
                                                     "search index; writes are seen by all).")
    max_upload_bytes: int = Field(_DEFAULTS.max_bytes, ge=1, description="Largest capture zip accepted, bytes.")
    max_upload_entries: int = Field(_DEFAULTS.max_entries, ge=1, description="Most entries in a capture zip.")
    max_upload_images: int = Field(_DEFAULTS.max_images, ge=1, description="Most images in a capture zip.")
    max_upload_pixels: int = Field(_DEFAULTS.max_pixels, ge=1, description="Most pixels per uploaded image.")
    max_upload_expanded_bytes: int = Field(
        _DEFAULTS.max_expanded_bytes, ge=1, description="Most bytes a capture zip may expand to."
    )
    max_upload_ratio: float = Field(
        _DEFAULTS.max_ratio, gt=1, description="Highest compression ratio of one zip entry (zip-bomb guard)."
    )
    index_fresh_wait_s: float | None = Field(
        None, ge=0, le=60,
        description="How long a search that finds the index behind the catalogue waits for its rebuild before "
                    "answering from the previous one, seconds (default 0.25: a search is never slow for long, and a "
                    "small catalogue rebuilds within it). Tests raise it to read their own writes on a busy machine.",
    )
    web_dist: Path | None = Field(
        None,
        description="Built front end to serve at / (paths outside /api, /files, /docs); default the one built "
                    "into the package by `make install` (web/ → selvedge/server/frontend), else a small page.",
    )
    cors_origins: Annotated[list[str], NoDecode] = Field(
        default_factory=list, description="Origins allowed to call the API from a browser (comma-separated)."
    )

    @field_validator("web_dist", mode="after")
    @classmethod
    def _default_front_end(cls, value: Path | None) -> Path | None:
        if value is None and (BUILT_FRONT_END / "index.html").is_file():
            return BUILT_FRONT_END
        return value

    @field_validator("cors_origins", mode="before")
    @classmethod
    def _split_origins(cls, value: Any) -> Any:
        if isinstance(value, str):
            text = value.strip()
            if text.startswith("["):
                return json.loads(text)
            return [part.strip() for part in text.split(",") if part.strip()]
        return value

    def as_environment(self) -> dict[str, str]:
        """These settings as ``SELVEDGE_*`` variables, to hand to worker processes."""
        values = self.model_dump(mode="json", exclude_none=True)
        return {
            f"SELVEDGE_{name.upper()}": ",".join(value) if isinstance(value, list) else str(value)
            for name, value in values.items()
        }

    def upload_limits(self) -> UploadLimits:
        return UploadLimits(
            max_bytes=self.max_upload_bytes,
            max_entries=self.max_upload_entries,
            max_images=self.max_upload_images,
            max_pixels=self.max_upload_pixels,
            max_expanded_bytes=self.max_upload_expanded_bytes,
            max_ratio=self.max_upload_ratio,
        )
