"""Every Python example in docs/api.md runs as written (in a scratch folder holding the sample map)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "api.md").read_text(), flags=re.S)


def test_api_docs_have_examples():
    assert len(BLOCKS) >= 6


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_api_example_runs(index, tmp_path, monkeypatch):
    for name in ("arena.map", "arena.scen"):
        shutil.copy(ROOT / "tests" / "data" / "maps" / name, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    code = BLOCKS[index]
    exec(compile(code, f"docs/api.md example {index + 1}", "exec"), {"__name__": f"api_example_{index}"})
