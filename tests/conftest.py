"""Shared fixtures for the episode, CLI and scenario tests."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

TESTS_DIR = Path(__file__).resolve().parent
DATA_DIR = TESTS_DIR / "data"
REPO_DIR = TESTS_DIR.parent

# `import independent_audit` from any test module, whatever pytest's import mode.
if str(TESTS_DIR) not in sys.path:
    sys.path.insert(0, str(TESTS_DIR))


def walls_map() -> np.ndarray:
    """A 60 x 60 map with two long walls (gaps at opposite ends), stubs, blocks and single cells."""
    m = np.zeros((60, 60), dtype=bool)
    m[20, 0:42] = True  # horizontal wall y in [20, 21), gap for x >= 42
    m[40, 18:60] = True  # horizontal wall y in [40, 41), gap for x < 18
    m[25:36, 30] = True  # vertical stub
    m[8:12, 10:13] = True  # a block
    m[48:52, 45:47] = True  # another block
    m[30, 10] = m[33, 14] = m[10, 40] = True  # single cells: corners to cut
    return m


@pytest.fixture
def data_dir() -> Path:
    return DATA_DIR


@pytest.fixture
def run_cli():
    """Run the CLI in a fresh interpreter: ``run_cli(*args) -> CompletedProcess`` (text, no check)."""

    def _run(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
        env = dict(os.environ)
        env.pop("PYTHONWARNINGS", None)
        return subprocess.run(
            [sys.executable, "-m", "ompl_checkreset.cli", *map(str, args)],
            capture_output=True,
            text=True,
            timeout=timeout,
            cwd=str(REPO_DIR),
            env=env,
        )

    return _run


@pytest.fixture
def walls() -> np.ndarray:
    return walls_map()
