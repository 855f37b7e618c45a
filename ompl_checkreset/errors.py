"""The project's exceptions, in one place (and the one input parser several modules share).

Exceptions are for misuse (bad configuration, bad arguments); how a plan or
an episode ended is a typed outcome, not an exception.
"""

from __future__ import annotations

import math
from typing import Any


class ConfigError(ValueError):
    """Bad user input: names the field and what is allowed.

    ``str(err)`` is one line, ``"<field>: <what is allowed>, got <value>"``.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


def as_point(field: str, value: Any) -> tuple[float, float]:
    """``value`` as a finite ``(x, y)``; :class:`ConfigError` naming ``field`` otherwise."""
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be two numbers (x, y) in cells, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(field, f"must be finite, got {value!r}")
    return (x, y)
