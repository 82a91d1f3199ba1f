"""Sample metadata: the fields a catalogue knows, validated and normalised.

Metadata arrives from a capture's ``[metadata]`` table, from ``--meta
key=value`` on the command line and from the API.  :func:`normalise_metadata`
turns any of them into one dict of known fields with checked types, the
controlled vocabularies applied (:mod:`selvedge.catalogue.vocabulary`), and
everything else kept under ``extra``.

Metadata that arrives as JSON text (an upload's ``metadata`` form field, a
bundle's ``material.json``, a ``.u3m`` file) is untrusted: read it with
:func:`parse_json_text`, which refuses before parsing anything nested deeper
than :data:`MAX_JSON_DEPTH` levels or holding oversized numbers, and while
parsing ``NaN``, ``Infinity`` and numbers that overflow.  Numbers stored are
always finite; :func:`finite_json` makes older data safe to export.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from typing import Any

from selvedge.catalogue.fields import FIELDS, Field, FieldRegistry
from selvedge.catalogue.vocabulary import canonical
from selvedge.errors import InputError

#: The editable fields' names (the registry's), and every accepted spelling of a field name.
KNOWN_FIELDS = tuple(f.name for f in FIELDS.editable)
ALIASES = {alias: name for alias, name in FIELDS.aliases.items() if alias != name}
MAX_LIST_ITEMS = 50
MAX_EXTRA_KEYS = 50

#: Nesting of arrays and objects an untrusted JSON document may have (Selvedge writes at most 5).
MAX_JSON_DEPTH = 32
#: Characters in one JSON number (a float's repr is at most 24).
MAX_JSON_NUMBER_CHARS = 40
#: Largest integer taken (JavaScript's largest exact integer, so the web page reads it as sent).
MAX_JSON_INT = 2**53 - 1
#: Digits of :data:`MAX_JSON_INT`: a longer integer is refused before it is converted.
MAX_JSON_INT_DIGITS = len(str(MAX_JSON_INT))

_QUANTITY = re.compile(r"\s*(?P<number>[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*(?P<unit>.*?)\s*")


class JSONLimitError(InputError):
    """Untrusted JSON over one of the limits (depth, number size) or holding a non-finite number.

    ``detail`` says which limit, for the API's error envelope.
    """

    def __init__(self, message: str, *, limit: str, maximum: int | None = None) -> None:
        super().__init__(message)
        self.detail: dict[str, Any] = {"limit": limit, **({"maximum": maximum} if maximum is not None else {})}


# One token of JSON text: a string (possibly unterminated), a bracket, a number-like run, a bare word.
_JSON_TOKEN = re.compile(r'"(?:[^"\\]++|\\.)*+"?|[\[{]|[\]}]|-?[0-9.][0-9.eE+\-]*|[A-Za-z_]\w*')


def _json_number(what: str, token: str, fix: str) -> None:
    """Refuse a number token that is too long to convert safely (before any conversion)."""
    shown = token if len(token) <= 24 else f"{token[:12]}…{token[-6:]}"
    digits = token.lstrip("-")
    if digits.isdigit() and len(digits) > MAX_JSON_INT_DIGITS:
        raise JSONLimitError(
            f"{what} holds an integer of {len(digits):,} digits ({shown}); integers may be at most {MAX_JSON_INT:,} "
            f"({MAX_JSON_INT_DIGITS} digits), send longer numbers (article numbers, codes) as text", limit="integer",
            maximum=MAX_JSON_INT)
    if len(token) > MAX_JSON_NUMBER_CHARS:
        raise JSONLimitError(
            f"{what} holds a number of {len(token):,} characters ({shown}); numbers may have at most "
            f"{MAX_JSON_NUMBER_CHARS}, {fix}", limit="number_chars", maximum=MAX_JSON_NUMBER_CHARS)


def _non_finite(what: str, token: str, fix: str) -> JSONLimitError:
    return JSONLimitError(f"{what} holds {token}, which is not a finite number; JSON has no NaN or Infinity, "
                          f"{fix}", limit="finite_numbers")


def check_json_text(text: str, *, what: str = "metadata", fix: str = "send plain JSON",
                    max_depth: int = MAX_JSON_DEPTH) -> None:
    """Refuse, before parsing, JSON text nested more than ``max_depth`` levels or holding oversized
    numbers, ``NaN`` or ``Infinity``; one pass over the tokens, stopping at the first problem.

    Syntax errors are left to the parser (:func:`parse_json_text`).  ``what`` names the document in
    messages and ``fix`` ends them with what to do.
    """
    depth = 0
    for match in _JSON_TOKEN.finditer(text):
        token = match.group()
        first = token[0]
        if first == '"':
            continue
        if first in "[{":
            depth += 1
            if depth > max_depth:
                raise JSONLimitError(
                    f"{what} is nested more than {max_depth} levels deep (at character {match.start():,}); "
                    f"at most {max_depth} levels of arrays and objects are allowed, {fix}", limit="depth", maximum=max_depth)
        elif first in "]}":
            depth -= 1
        elif first in "-.0123456789":
            _json_number(what, token, fix)
        elif token in ("NaN", "Infinity"):
            raise _non_finite(what, "-Infinity" if text[match.start() - 1 : match.start()] == "-" else token, fix)


def parse_json_text(text: str, *, what: str = "metadata", fix: str = "send plain JSON",
                    max_depth: int = MAX_JSON_DEPTH) -> Any:
    """Untrusted JSON text to Python, refusing with :class:`InputError` (or its
    :class:`JSONLimitError`) what does not belong in a catalogue.

    Before parsing, :func:`check_json_text` (depth, number sizes, NaN and Infinity); while parsing,
    integers outside ±:data:`MAX_JSON_INT` and floats that overflow (``1e999``).  Every number
    returned is finite.
    """

    def constant(token: str) -> Any:
        raise _non_finite(what, token, fix)

    def integer(token: str) -> int:
        _json_number(what, token, fix)
        value = int(token)
        if abs(value) > MAX_JSON_INT:
            raise JSONLimitError(f"{what} holds the integer {token}; integers may be at most {MAX_JSON_INT:,}, send "
                                 "larger numbers as text", limit="integer", maximum=MAX_JSON_INT)
        return value

    def real(token: str) -> float:
        _json_number(what, token, fix)
        value = float(token)
        if not math.isfinite(value):
            raise JSONLimitError(f"{what} holds {token}, which is too large for a number; {fix}",
                                 limit="finite_numbers")
        return value

    check_json_text(text, what=what, fix=fix, max_depth=max_depth)
    try:
        return json.loads(text, parse_constant=constant, parse_int=integer, parse_float=real)
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} is not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}); "
                         f"{fix}") from None
    except RecursionError:  # pragma: no cover - the depth is checked first
        raise JSONLimitError(f"{what} is nested too deeply; {fix}", limit="depth", maximum=max_depth) from None


def finite_json(value: Any) -> Any:
    """``value`` with every non-finite float (NaN, ±inf) replaced by None, for strict JSON exports of
    data stored before non-finite numbers were refused."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {key: finite_json(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(item) for item in value]
    return value


def _finite(value: Any) -> float | None:
    """``value`` as a finite float, or None when it is not a finite number (bools, huge ints included)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if isinstance(value, int) and abs(value) > MAX_JSON_INT:
        return None
    number = float(value)
    return number if math.isfinite(number) else None


def _show(value: Any) -> str:
    """A value for a message, short even when it is a huge number or a long text."""
    text = repr(value) if not isinstance(value, int) or abs(value) <= MAX_JSON_INT else "a huge integer"
    return text if len(text) <= 60 else text[:57] + "..."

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
            item_percent = _finite(item["percent"])
            if item_percent is None:
                raise InputError(f"fibres: percent of {_show(item['fibre'])} must be a finite number, "
                                 f"got {_show(item['percent'])}")
            parts.append((str(item["fibre"]), item_percent))
    else:
        raise InputError("fibres must be text like 'cotton 95%, elastane 5%' or a list of {fibre, percent}")
    if not parts:
        raise InputError("fibres is empty; give at least one fibre")
    result: list[dict[str, Any]] = []
    for name, percent in parts:
        if not (0 < percent <= 100) or not math.isfinite(percent):
            raise InputError(f"fibres: {name.strip()} {percent:g}% is not a percentage in (0, 100]")
        result.append({"fibre": canonical("fibre", name), "percent": round(percent, 2)})
    total = sum(p["percent"] for p in result)
    if abs(total - 100.0) > 0.5:
        raise InputError(f"fibres add up to {total:g}%, not 100%; fix the percentages")
    return result


def _scalar_text(field: str, value: Any) -> str:
    """Text, or a finite number written as text.  A NUL character is refused: PostgreSQL's text cannot hold
    one (SQLite's can), so a catalogue must not depend on which database it is on to accept it."""
    if isinstance(value, str):
        if "\x00" in value:
            raise InputError(f"{field} contains a NUL character (\\u0000); remove it")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{field} must be text, got {type(value).__name__}")
    if _finite(value) is None:
        raise InputError(f"{field} must be text, got {_show(value)}; send it as a string")
    return str(value)


def _text(spec: Field, value: Any) -> str:
    value = _scalar_text(spec.name, value)
    text = value.strip() if (spec.max_length or 0) > 200 else " ".join(value.split())
    limit = spec.max_length or 200
    if len(text) > limit:
        raise InputError(f"{spec.name} is {len(text)} characters long; the limit is {limit}")
    return text


def parse_quantity(field: str, text: str, *, registry: FieldRegistry = FIELDS) -> float:
    """A number with an optional unit (``"150 cm"``, ``"1.5 m"``, ``"5.3 oz/yd2"``) in the field's unit."""
    spec = registry[field]
    units = spec.units or {"": 1.0}
    examples = spec.unit_examples or "'12.5'"
    match = _QUANTITY.fullmatch(text) if len(text) <= 100 else None
    if match is None or len(match.group("number")) > MAX_JSON_NUMBER_CHARS:
        raise InputError(f"{field} must be a number with an optional unit, e.g. {examples}; got {_show(text)}")
    unit = re.sub(r"\s+", "", match.group("unit")).lower()
    if unit not in units:
        known = ", ".join(u for u in units if u)
        raise InputError(f"{field}: unit {match.group('unit')!r} is not known; give one of {known} "
                         f"(or none), e.g. {examples}" if known else f"{field} must be a plain number, got {_show(text)}")
    value = float(match.group("number")) * units[unit]
    if not math.isfinite(value):
        raise InputError(f"{field} {match.group('number')} is too large; give a real value")
    return value


def _number(spec: Field, value: Any) -> float:
    if isinstance(value, str):
        number = parse_quantity(spec.name, value, registry=FieldRegistry((spec,)))
    else:
        finite = _finite(value)
        if finite is None:
            raise InputError(f"{spec.name} must be a finite number, got {_show(value)}")
        number = finite
    if spec.bounds is not None:
        low, high = spec.bounds
        if not low <= number <= high:
            unit = f" {spec.unit}" if spec.unit else ""
            raise InputError(f"{spec.name} {number:g} is out of range; give a value from {low:g} to {high:g}{unit}")
    return number


def _list(spec: Field, value: Any) -> list[str]:
    items = value.split(",") if isinstance(value, str) else value
    if not isinstance(items, list):
        raise InputError(f"{spec.name} must be a list or comma-separated text")
    cleaned: list[str] = []
    for item in items:
        if not isinstance(item, (str, int, float)) or isinstance(item, bool):
            raise InputError(f"{spec.name}: {_show(item)} is not text")
        text = " ".join(_scalar_text(spec.name, item).split())
        if not text:
            continue
        if spec.vocabulary is not None:
            text = spec.vocabulary.canonical(text)
        elif spec.lower_case:
            text = text.lower()
        if len(text) > 60:
            raise InputError(f"{spec.name}: {text[:20]!r}… is longer than 60 characters")
        if text not in cleaned:
            cleaned.append(text)
    if len(cleaned) > MAX_LIST_ITEMS:
        raise InputError(f"{spec.name} has {len(cleaned)} entries; the limit is {MAX_LIST_ITEMS}")
    return cleaned


def normalise_field(field: str, value: Any, *, registry: FieldRegistry = FIELDS) -> Any:
    """Validate one known field (its name, after alias resolution); None clears it."""
    if value is None:
        return None
    if field not in registry:
        raise InputError(f"unknown field {field!r}")
    spec = registry[field]
    if spec.kind == "text":
        return _text(spec, value)
    if spec.kind == "number":
        return _number(spec, value)
    if spec.kind == "list":
        return _list(spec, value)
    if spec.kind == "choice":
        assert spec.vocabulary is not None, f"choice field {field} needs a vocabulary"
        return spec.vocabulary.canonical(_scalar_text(field, value))
    return parse_fibres(value)


_PRICE = re.compile(r"^\s*(?P<pre>[^\d\s.+-]{1,4})?\s*(?P<amount>\d+(?:[.,]\d+)?)\s*(?P<post>[^\d\s/]{1,4})?"
                    r"\s*(?:/\s*(?:m|metre|meter|mtr))?\s*$", re.IGNORECASE)


def _price(value: Any, registry: FieldRegistry) -> dict[str, Any]:
    """A price: a number, or text with a currency ("12.50 EUR", "€12.50", "12,50 €/m") setting both fields."""
    if not isinstance(value, str):
        return {"price_per_metre": normalise_field("price_per_metre", value, registry=registry)}
    match = _PRICE.match(value)
    if match is None:
        raise InputError(f"price_per_metre must be a number with an optional currency, e.g. '12.50', '12.50 EUR' "
                         f"or '€12.50'; got {_show(value)}")
    result: dict[str, Any] = {"price_per_metre": normalise_field(
        "price_per_metre", float(match.group("amount").replace(",", ".")), registry=registry)}
    symbol = match.group("pre") or match.group("post")
    if symbol:
        result["currency"] = normalise_field("currency", symbol, registry=registry)
    return result


def normalise_metadata(raw: Mapping[str, Any], *, allow_extra: bool = True,
                       registry: FieldRegistry = FIELDS) -> dict[str, Any]:
    """Known fields validated and normalised; other keys under ``"extra"``.

    Parameters
    ----------
    raw : mapping
        Field names (aliases accepted, case-insensitive) to values.
    allow_extra : bool
        Keep unknown keys (text, number or boolean values) under ``extra``;
        otherwise they are an error.
    registry : FieldRegistry
        The fields (default :data:`selvedge.catalogue.fields.FIELDS`).
    """
    result: dict[str, Any] = {}
    extra: dict[str, Any] = {}
    aliases = registry.aliases
    for key, value in raw.items():
        name = str(key).strip().lower().replace("-", "_").replace(" ", "_")
        name = aliases.get(name, name)
        if name in registry and registry[name].editable:
            if name == "price_per_metre" and value is not None:
                price = _price(value, registry)
                result["price_per_metre"] = price["price_per_metre"]
                if "currency" in price:  # "12.50 EUR": a currency field given as well wins
                    result.setdefault("currency", price["currency"])
            else:
                result[name] = normalise_field(name, value, registry=registry)
        elif name == "extra" and isinstance(value, Mapping):
            for k, v in value.items():
                extra[str(k)] = _extra_value(str(k), v)
        elif allow_extra:
            extra[name] = _extra_value(name, value)
        else:
            known = ", ".join(f.name for f in registry.editable)
            raise InputError(f"unknown field {key!r}; known fields: {known}")
    if len(extra) > MAX_EXTRA_KEYS:
        raise InputError(f"{len(extra)} extra metadata keys; the limit is {MAX_EXTRA_KEYS}")
    if extra:
        result["extra"] = extra
    return result


def _extra_scalar(key: str, value: Any) -> bool:
    """Whether ``value`` may be stored under ``extra`` (text, bool, finite number); refuses the rest
    that looks like one (non-finite and huge numbers, long text)."""
    if isinstance(value, bool):
        return True
    if isinstance(value, (int, float)):
        if _finite(value) is None:
            raise InputError(f"metadata {_show(key)} is {_show(value)}; numbers must be finite and at most "
                             f"{MAX_JSON_INT:,} (send other values as text)")
        return True
    if isinstance(value, str):
        if len(value) > 2000:
            raise InputError(f"metadata {_show(key)} is longer than 2000 characters")
        return True
    return False


def _extra_value(key: str, value: Any) -> Any:
    if _extra_scalar(key, value):
        return value
    if isinstance(value, list) and len(value) <= 50 and all(_extra_scalar(key, v) for v in value):
        return list(value)
    raise InputError(f"metadata {_show(key)} must be text, a number, a boolean or a short list of them")


def parse_meta_options(options: list[str]) -> dict[str, str]:
    """``key=value`` strings from the command line to a dict (values stay text)."""
    result = {}
    for option in options:
        key, sep, value = option.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--meta {option!r} must look like key=value")
        result[key.strip()] = value.strip()
    return result
