"""Assertions shared by the test modules."""

from __future__ import annotations

import pytest

from ompl_checkreset.errors import ConfigError


def config_error(field: str, fn, *args, **kwargs) -> ConfigError:
    """The one-line ConfigError ``fn(*args, **kwargs)`` raises, checked to name ``field``."""
    with pytest.raises(ConfigError) as err:
        fn(*args, **kwargs)
    assert err.value.field == field, f"expected field {field!r}, got {err.value.field!r}: {err.value}"
    assert str(err.value).startswith(f"{field}: ")
    assert "\n" not in str(err.value)
    return err.value
