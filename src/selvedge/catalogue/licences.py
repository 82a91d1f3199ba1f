"""Licences of samples: SPDX identifiers, a catalogue default, and what a page or an export shows.

Each sample may carry its own licence (the ``licence`` field); one without takes the catalogue's
default (``catalogue_state.default_licence``, set with ``selvedge licence --default ID``).  Identifiers
are SPDX license identifiers (https://spdx.org/licenses/); a licence that is not an open one is
``LicenseRef-Proprietary`` (SPDX's form for a licence outside its list), shown as "All rights reserved".
"""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from selvedge.errors import InputError


@dataclass(frozen=True)
class Licence:
    """One licence: its SPDX identifier, the name people read and where its text is."""

    id: str
    name: str
    url: str | None

    def as_dict(self, *, inherited: bool | None = None) -> dict[str, object]:
        body: dict[str, object] = {"id": self.id, "name": self.name, "url": self.url}
        if inherited is not None:
            body["inherited"] = inherited
        return body


PROPRIETARY = "LicenseRef-Proprietary"

#: The licences a sample may carry, in the order a form lists them.
LICENCES: tuple[Licence, ...] = (
    Licence("CC0-1.0", "CC0 1.0 (public domain dedication)", "https://creativecommons.org/publicdomain/zero/1.0/"),
    Licence("CC-BY-4.0", "Creative Commons Attribution 4.0", "https://creativecommons.org/licenses/by/4.0/"),
    Licence("CC-BY-SA-4.0", "Creative Commons Attribution-ShareAlike 4.0",
            "https://creativecommons.org/licenses/by-sa/4.0/"),
    Licence("CC-BY-NC-4.0", "Creative Commons Attribution-NonCommercial 4.0",
            "https://creativecommons.org/licenses/by-nc/4.0/"),
    Licence("CC-BY-NC-SA-4.0", "Creative Commons Attribution-NonCommercial-ShareAlike 4.0",
            "https://creativecommons.org/licenses/by-nc-sa/4.0/"),
    Licence("CC-BY-ND-4.0", "Creative Commons Attribution-NoDerivatives 4.0",
            "https://creativecommons.org/licenses/by-nd/4.0/"),
    Licence("CC-BY-NC-ND-4.0", "Creative Commons Attribution-NonCommercial-NoDerivatives 4.0",
            "https://creativecommons.org/licenses/by-nc-nd/4.0/"),
    Licence(PROPRIETARY, "All rights reserved (proprietary)", None),
)
BY_ID = {licence.id: licence for licence in LICENCES}
#: Other spellings accepted on input (matched case-insensitively, as the identifiers are).
ALIASES = {"proprietary": PROPRIETARY, "all rights reserved": PROPRIETARY, "cc0": "CC0-1.0",
           "public domain": "CC0-1.0", "cc-by": "CC-BY-4.0", "cc by 4.0": "CC-BY-4.0", "cc-by-sa": "CC-BY-SA-4.0"}
_LOOKUP = {licence.id.lower(): licence.id for licence in LICENCES} | ALIASES
#: What a new catalogue starts with: nothing is given away unless the curator says so.
DEFAULT = PROPRIETARY


def canonical_licence(value: str) -> str:
    """The SPDX identifier of ``value`` (``cc-by-4.0`` → ``CC-BY-4.0``), refusing one not listed."""
    key = " ".join(str(value).strip().lower().split())
    if key in _LOOKUP:
        return _LOOKUP[key]
    raise InputError(f"licence {value!r} is not known; use an SPDX identifier: "
                     f"{', '.join(licence.id for licence in LICENCES)} (or 'proprietary')")


def licence(identifier: str) -> Licence:
    """The :class:`Licence` of a canonical identifier (an unknown stored one is shown as it is)."""
    return BY_ID.get(identifier) or Licence(identifier, identifier, None)


def default_licence(session: Session) -> str:
    """The catalogue's default licence identifier."""
    from selvedge.catalogue.models import CatalogueState

    value = session.scalar(select(CatalogueState.default_licence).where(CatalogueState.id == 1))
    return value or DEFAULT


def set_default_licence(session: Session, value: str) -> str:
    """Set the catalogue's default licence (commits); returns the canonical identifier."""
    from selvedge.catalogue.models import CatalogueState, bump_generation

    identifier = canonical_licence(value)
    session.execute(update(CatalogueState).where(CatalogueState.id == 1).values(default_licence=identifier))
    bump_generation(session, None)  # every sample without a licence of its own
    session.commit()
    return identifier


def effective_licence(own: str | None, default: str) -> tuple[Licence, bool]:
    """The licence a sample is under and whether it comes from the catalogue default."""
    return (licence(own), False) if own else (licence(default), True)
