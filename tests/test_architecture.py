"""docs/architecture.md stays the map: every module of the package is in its table, and it names no other."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("ompl_checkreset", "validity")


def table_modules() -> set[str]:
    text = (ROOT / "docs" / "architecture.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    names: set[str] = set()
    for row in rows:
        first_cell = row.split("|")[1]
        names.update(re.findall(r"`([\w/]+\.py)`", first_cell))
    return names


def package_modules() -> set[str]:
    return {p.relative_to(ROOT).as_posix() for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def test_every_module_of_the_package_is_in_the_table():
    missing = package_modules() - table_modules()
    assert not missing, f"docs/architecture.md does not name {sorted(missing)}"


def test_the_table_names_only_modules_that_exist():
    stale = table_modules() - package_modules()
    assert not stale, f"docs/architecture.md names modules that do not exist: {sorted(stale)}"


def test_the_table_is_not_empty():
    assert len(table_modules()) >= 30
