"""Import time: `import ompl_checkreset` and the light CLI commands load neither OMPL, Rerun nor SciPy's
special functions; the package's lazy names (PEP 562) all resolve and agree with its TYPE_CHECKING block."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import ompl_checkreset as ocr

PACKAGE_INIT = Path(ocr.__file__)
HEAVY = ("ompl", "rerun", "scipy.special")


def loaded_after(code: str) -> set[str]:
    """The modules of ``HEAVY`` (and the package's own) in ``sys.modules`` after ``code``, in a fresh interpreter."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    return set(json.loads(proc.stdout.splitlines()[-1]))


def heavy(modules: set[str]) -> list[str]:
    return sorted(m for m in modules if any(m == h or m.startswith(h + ".") for h in HEAVY))


def test_import_ompl_checkreset_loads_no_heavy_module():
    modules = loaded_after("import ompl_checkreset")
    assert heavy(modules) == []
    assert not {"ompl_checkreset.episode", "ompl_checkreset.fleet", "ompl_checkreset.planning"} & modules


def test_building_a_scenario_loads_no_planner():
    modules = loaded_after("import ompl_checkreset as ocr\nocr.preset('dense', seed=3)")
    assert heavy(modules) == []
    assert "ompl_checkreset.planning" not in modules


def test_import_maps_loads_no_planner():
    # maps reads the planner's defaults (maps.planner_defaults) on first use, not on import.
    modules = loaded_after("import ompl_checkreset.maps")
    assert not {"ompl", "rerun", "ompl_checkreset.planning", "ompl_checkreset.policies"} & modules


def test_using_a_name_imports_its_module():
    modules = loaded_after("from ompl_checkreset import run_episode")
    assert "ompl" in modules and "ompl_checkreset.episode" in modules


@pytest.mark.parametrize("argv", [["--help"], ["presets"]])
def test_light_cli_commands_load_no_heavy_module(argv):
    modules = loaded_after(
        "import contextlib, io, sys\n"
        "from ompl_checkreset.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        f"        main({argv!r})\n"
        "    except SystemExit:\n"
        "        pass"
    )
    assert heavy(modules) == []


def test_every_public_name_resolves():
    for name in ocr.__all__:
        assert getattr(ocr, name) is not None, name
    assert set(ocr.__all__) <= set(dir(ocr))
    assert ocr.run_episode.__module__ == "ompl_checkreset.episode"


def test_unknown_names_raise_attribute_error():
    with pytest.raises(AttributeError, match="no_such_name"):
        ocr.no_such_name  # noqa: B018
    assert not hasattr(ocr, "presets")  # the module alias is gone; ocr.preset and ocr.PRESETS stay


def test_lazy_table_matches_the_type_checking_block():
    """Every lazy name is imported under TYPE_CHECKING from the module the table names, and vice versa."""
    tree = ast.parse(PACKAGE_INIT.read_text())
    block = next(node for node in tree.body if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING")
    seen = {}
    for node in block.body:
        if isinstance(node, ast.ImportFrom) and node.module.startswith("ompl_checkreset"):
            for alias in node.names:
                assert alias.asname == alias.name, f"import {alias.name} as {alias.name} (an explicit re-export)"
                seen[alias.name] = node.module
    assert seen == ocr._LAZY
    assert sorted(ocr.__all__) == sorted([*ocr._LAZY, "write_rrd"])
