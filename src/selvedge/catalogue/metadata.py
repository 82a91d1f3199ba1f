"""Sample metadata: the fields a catalogue knows, validated and normalised.

Metadata arrives from a capture's ``[metadata]`` table, from ``--meta
key=value`` on the command line and from the API.  :func:`normalise_metadata`
turns any of them into one dict of known fields with checked types, the
controlled vocabularies applied (:mod:`selvedge.catalogue.vocabulary`), and
everything else kept under ``extra``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

from selvedge.catalogue.vocabulary import canonical
from selvedge.errors import InputError

TEXT_FIELDS = {"name": 200, "article_number": 100, "description": 5000, "supplier": 200}
NUMBER_FIELDS = {"weight_gsm": (1.0, 5000.0), "width_cm": (1.0, 1000.0)}
LIST_FIELDS = ("colour_names", "tags")
VOCABULARY_FIELDS = ("construction", "structure")
KNOWN_FIELDS = (*TEXT_FIELDS, *NUMBER_FIELDS, *LIST_FIELDS, *VOCABULARY_FIELDS, "fibres")

#: Other spellings accepted for the known fields.
ALIASES = {
    "fibre": "fibres", "fiber": "fibres", "fibers": "fibres", "composition": "fibres",
    "colour": "colour_names", "color": "colour_names", "colours": "colour_names", "colors": "colour_names",
    "color_names": "colour_names", "weight": "weight_gsm", "width": "width_cm", "article": "article_number",
    "tag": "tags",
}
MAX_LIST_ITEMS = 50
MAX_EXTRA_KEYS = 50

_FIBRE_PART = re.compile(r"^\s*(?:(?P<pre>\d+(?:\.\d+)?)\s*%\s*(?P<name1>.+?)|(?P<name2>.+?)\s*(?P<post>\d+(?:\.\d+)?)\s*%)\s*$")


def parse_fibres(value: Any) -> list[dict[str, Any]]:
    """Fibre composition as ``[{"fibre": U3M name, "percent": float}, ...]``.

    Accepts ``"cotton 95%, elastane 5%"``, ``"95% cotton / 5% elastane"``, a
    single fibre name (100 %), or a list of ``{"fibre", "percent"}`` mappings.
    Percentages must add up to 100 (within 0.5).
    """
    parts: list[tuple[str, float]] = []
    if isinstance(value, str):
        pieces = [p for p in re.split(r"[,;/+]", value) if p.strip()]
        if len(pieces) == 1 and "%" not in pieces[0]:
            parts.append((pieces[0], 100.0))
        else:
            for piece in pieces:
                match = _FIBRE_PART.match(piece)
                if not match:
                    raise InputError(f"fibres: {piece.strip()!r} needs a percentage, e.g. 'cotton 95%'")
                name = match.group("name1") or match.group("name2")
                percent = float(match.group("pre") or match.group("post"))
                parts.append((name, percent))
    elif isinstance(value, list):
        for item in value:
            if not isinstance(item, Mapping) or "fibre" not in item or "percent" not in item:
                raise InputError("fibres: each entry needs 'fibre' and 'percent'")
            percent = item["percent"]
            if isinstance(percent, bool) or not isinstance(percent, (int, float)):
                raise InputError(f"fibres: percent of {item['fibre']!r} must be a number")
            parts.append((str(item["fibre"]), float(percent)))
    else:
        raise InputError("fibres must be text like 'cotton 95%, elastane 5%' or a list of {fibre, percent}")
    if not parts:
        raise InputError("fibres is empty; give at least one fibre")
    result = []
    for name, percent in parts:
        if not (0 < percent <= 100) or not math.isfinite(percent):
            raise InputError(f"fibres: {name.strip()} {percent:g}% is not a percentage in (0, 100]")
        result.append({"fibre": canonical("fibre", name), "percent": round(percent, 2)})
    total = sum(p["percent"] for p in result)
    if abs(total - 100.0) > 0.5:
        raise InputError(f"fibres add up to {total:g}%, not 100%; fix the percentages")
    return result


def _text(field: str, value: Any) -> str:
    if not isinstance(value, (str, int, float)) or isinstance(value, bool):
        raise InputError(f"{field} must be text, got {type(value).__name__}")
    text = " ".join(str(value).split()) if field != "description" else str(value).strip()
    limit = TEXT_FIELDS[field]
    if len(text) > limit:
        raise InputError(f"{field} is {len(text)} characters long; the limit is {limit}")
    return text


def _number(field: str, value: Any) -> float:
    if isinstance(value, str):
        try:
            value = float(value.strip().rstrip("gsmcm ").strip() or "x")
        except ValueError:
            raise InputError(f"{field} must be a number, got {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{field} must be a number, got {value!r}")
    low, high = NUMBER_FIELDS[field]
    if not low <= value <= high:
        raise InputError(f"{field} {value:g} is out of range; give a value from {low:g} to {high:g}")
    return float(value)


def _string_list(field: str, value: Any) -> list[str]:
    items = value.split(",") if isinstance(value, str) else value
    if not isinstance(items, list):
        raise InputError(f"{field} must be a list or comma-separated text")
    cleaned = []
    for item in items:
        if not isinstance(item, (str, int, float)) or isinstance(item, bool):
            raise InputError(f"{field}: {item!r} is not text")
        text = " ".join(str(item).split()).lower() if field == "tags" else " ".join(str(item).split())
        if text and text not in cleaned:
            if len(text) > 60:
                raise InputError(f"{field}: {text[:20]!r}… is longer than 60 characters")
            cleaned.append(text)
    if len(cleaned) > MAX_LIST_ITEMS:
        raise InputError(f"{field} has {len(cleaned)} entries; the limit is {MAX_LIST_ITEMS}")
    return cleaned


def normalise_field(field: str, value: Any) -> Any:
    """Validate one known field (after alias resolution); None clears it."""
    if value is None:
        return None
    if field in TEXT_FIELDS:
        return _text(field, value)
    if field in NUMBER_FIELDS:
        return _number(field, value)
    if field in LIST_FIELDS:
        return _string_list(field, value)
    if field in VOCABULARY_FIELDS:
        return canonical(field, str(value))
    if field == "fibres":
        return parse_fibres(value)
    raise InputError(f"unknown field {field!r}")


def normalise_metadata(raw: Mapping[str, Any], *, allow_extra: bool = True) -> dict[str, Any]:
    """Known fields validated and normalised; other keys under ``"extra"``.

    Parameters
    ----------
    raw : mapping
        Field names (aliases accepted, case-insensitive) to values.
    allow_extra : bool
        Keep unknown keys (text, number or boolean values) under ``extra``;
        otherwise they are an error.
    """
    result: dict[str, Any] = {}
    extra: dict[str, Any] = {}
    for key, value in raw.items():
        name = str(key).strip().lower().replace("-", "_").replace(" ", "_")
        name = ALIASES.get(name, name)
        if name in KNOWN_FIELDS:
            result[name] = normalise_field(name, value)
        elif name == "extra" and isinstance(value, Mapping):
            for k, v in value.items():
                extra[str(k)] = _extra_value(str(k), v)
        elif allow_extra:
            extra[name] = _extra_value(name, value)
        else:
            raise InputError(f"unknown field {key!r}; known fields: {', '.join(KNOWN_FIELDS)}")
    if len(extra) > MAX_EXTRA_KEYS:
        raise InputError(f"{len(extra)} extra metadata keys; the limit is {MAX_EXTRA_KEYS}")
    if extra:
        result["extra"] = extra
    return result


def _extra_value(key: str, value: Any) -> Any:
    if isinstance(value, (bool, int, float)) and not (isinstance(value, float) and not math.isfinite(value)):
        return value
    if isinstance(value, str):
        if len(value) > 2000:
            raise InputError(f"metadata {key!r} is longer than 2000 characters")
        return value
    if isinstance(value, list) and all(isinstance(v, (str, int, float, bool)) for v in value) and len(value) <= 50:
        return list(value)
    raise InputError(f"metadata {key!r} must be text, a number, a boolean or a short list of them")


def parse_meta_options(options: list[str]) -> dict[str, str]:
    """``key=value`` strings from the command line to a dict (values stay text)."""
    result = {}
    for option in options:
        key, sep, value = option.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--meta {option!r} must look like key=value")
        result[key.strip()] = value.strip()
    return result
