"""TOML text for the files Selvedge writes (capture.toml, calib.toml).

The standard library reads TOML (``tomllib``) but does not write it; these
few literals are all the writers need, with comments kept beside the values.
"""

from __future__ import annotations

import math
import re

import numpy as np

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}


def toml_string(text: str) -> str:
    """A basic TOML string: quotes, backslashes and control characters escaped."""
    out = []
    for ch in str(text):
        code = ord(ch)
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_float(value: float | np.floating, digits: int | None = None) -> str:
    """A TOML float (rounded to ``digits`` decimals if given); non-finite numbers are refused."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"cannot write the non-finite number {value} to a TOML file")
    if digits is not None:
        value = round(value, digits) + 0.0  # no "-0.0"
    text = repr(value)
    if "e" not in text and "." not in text and "inf" not in text:
        text += ".0"
    return text


def toml_value(value) -> str:
    """A TOML literal for a bool, int, float, str or a (nested) list of them."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return toml_float(value)
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise ValueError(f"cannot write {type(value).__name__} value {value!r} to a TOML file")


def toml_key(key: str) -> str:
    """A bare key where TOML allows one, else a quoted key."""
    key = str(key)
    return key if _BARE_KEY.match(key) else toml_string(key)
