"""The project's exceptions, in one place (and the input helpers several modules share: a point, a
quoted value).

Exceptions are for misuse (bad configuration, bad arguments); how a plan or
an episode ended is a typed outcome, not an exception.
"""

from __future__ import annotations

import math
import reprlib
from typing import Any

from ompl_checkreset.limits import QUOTE_CHARS


class ConfigError(ValueError):
    """Bad user input: names the field and what is allowed.

    ``str(err)`` is one line, ``"<field>: <what is allowed>, got <value>"``.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


def quote(value: Any, limit: int = QUOTE_CHARS) -> str:
    """``repr(value)`` for an error message: one line of at most ``limit`` characters, ``...`` where cut.

    Every message that quotes user data quotes it through this. Bounded in time
    too: a nested list of a billion items or a string of megabytes is not walked
    or copied whole (``reprlib``).
    """
    r = reprlib.Repr()
    r.maxlevel, r.maxtuple, r.maxlist, r.maxarray, r.maxdict, r.maxset = 2, 4, 4, 4, 4, 4
    r.maxfrozenset = r.maxdeque = 4
    r.maxstring = r.maxother = r.maxlong = limit
    try:
        text = r.repr(value)
    except Exception:  # a value whose repr fails (an int of 5000 digits) is quoted by its type
        text = f"<{type(value).__name__}>"
    return shorten(text, limit)


def shorten(text: str, limit: int = QUOTE_CHARS) -> str:
    """``text`` (a message from a library, user data in it) on one line of at most ``limit`` characters."""
    text = " ".join(str(text).splitlines())
    return text if len(text) <= limit else text[: max(limit - 3, 1)] + "..."


def as_point(field: str, value: Any) -> tuple[float, float]:
    """``value`` as a finite ``(x, y)``; :class:`ConfigError` naming ``field`` otherwise."""
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(field, f"must be two numbers (x, y) in cells, got {quote(value)}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(field, f"must be finite, got {quote(value)}")
    return (x, y)
