"""The docs stay true to the code: every CLI flag is documented under its command."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from ompl_checkreset.cli import _build_parser

DOCS = Path(__file__).parent.parent / "docs"
SHARED = "Scenario options"


def sections(text: str) -> dict[str, str]:
    parts = re.split(r"^## ", text, flags=re.M)
    return {p.splitlines()[0].strip().strip("`"): p for p in parts[1:]}


def subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = _build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


@pytest.mark.parametrize("name", sorted(subcommands()))
def test_every_flag_is_in_docs_cli(name):
    docs = sections((DOCS / "cli.md").read_text())
    own = next((body for title, body in docs.items() if name in re.findall(r"[a-z-]+", title)), None)
    assert own is not None, f"docs/cli.md has no section for `{name}`"
    text = own + (docs[SHARED] if "scenario options" in own else "")
    flags = [o for a in subcommands()[name]._actions for o in a.option_strings if o.startswith("--")]
    missing = [f for f in flags if f != "--help" and not re.search(re.escape(f) + r"(?![\w-])", text)]
    assert not missing, f"docs/cli.md, section `{name}`, does not mention {missing}"


def test_docs_cli_mentions_no_flag_the_parser_lacks():
    known = {o for p in subcommands().values() for a in p._actions for o in a.option_strings}
    documented = set(re.findall(r"`(--[a-z][a-z-]*)", (DOCS / "cli.md").read_text()))
    assert documented <= known, f"docs/cli.md documents flags that do not exist: {sorted(documented - known)}"


def test_readme_links_the_docs():
    readme = (DOCS.parent / "README.md").read_text()
    for page in ("index.md", "concepts.md", "cli.md", "api.md", "maps.md", "recordings.md", "results.md",
                 "architecture.md", "bench.md"):
        assert f"docs/{page}" in readme, page
        assert (DOCS / page).exists(), page
