"""The project's exceptions, in one place.

Exceptions are for misuse (bad configuration, bad arguments); how a plan or
an episode ended is a typed outcome, not an exception.
"""

from __future__ import annotations


class ConfigError(ValueError):
    """Bad user input: names the field and what is allowed.

    ``str(err)`` is one line, ``"<field>: <what is allowed>, got <value>"``.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(f"{field}: {message}")
