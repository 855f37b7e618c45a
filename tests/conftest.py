"""Shared fixtures for the episode, CLI and scenario tests, and which tests are slow."""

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


# --- Slow tests ----------------------------------------------------------------------------------------
# The README's test command skips the tests marked `slow` (pyproject.toml: addopts = -m 'not slow'); CI
# runs them after it (.ci/run: pytest -m slow -n 2); `pytest -m ""` runs everything. Marked here by node id
# (test files marked with @pytest.mark.slow themselves need no entry): long statistical tests (many seeds,
# reference comparisons) and long end-to-end runs.
SLOW: dict[str, str] = {
    "tests/test_escape.py::test_a_corridor_entered_from_both_ends_corners_the_old_loop_not_the_new":
        "two corridor episodes per planner, 20 to 30 s",
    "tests/test_escape.py::test_no_cornered_step_when_the_start_holds_a_full_escape":
        "five small maze episodes with escapes, about 2 min",
    "tests/test_space_time.py::test_fifty_seeds_of_paper_and_dense_are_collision_free_in_both_modes":
        "200 episodes (50 seeds x paper, dense x both planning modes), about 2 min of 2 cores",
    "tests/test_sensor_range.py::test_line_of_sight_never_leaves_the_robot_without_a_safe_move":
        "whole maze and rooms episodes with line of sight, 15 to 50 s each",
    # These three share one module fixture, 30 fleet episodes (crossing_runs): the default run skips it.
    "tests/test_fleet.py::test_thirty_seeds_of_four_crossing_robots_never_collide": "30 fleet episodes",
    "tests/test_fleet.py::test_paths_really_cross_at_the_same_time": "the same 30 fleet episodes",
    "tests/test_fleet.py::test_sharing_checks_stay_within_the_margin_of_the_robots_alone":
        "the same 30 fleet episodes",
    "tests/test_validity/test_trajectories.py::test_first_contact_matches_dense_sampling":
        "closed-form contact times against dense sampling, 15 s",
    "tests/test_validity/test_spacetime_fast.py::test_an_accepted_motion_is_clear_at_every_sampled_instant":
        "every accepted motion sampled in time, 10 s",
    "tests/test_validity/test_unseen.py::test_first_conflict_time_and_segments_clear_vs_exact_arrival":
        "property test against exact arrival times, 6 s",
    "tests/test_validity/test_unseen.py::test_first_conflict_unless_cleared_vs_exact_arrival":
        "property test against exact arrival times, 6 s",
    "tests/test_world_geometry_fast.py::test_world_steps_as_the_reference_does":
        "the vectorised world against the reference loop over many steps, 20 s",
    "tests/test_bench.py::test_bad_dask_address_is_a_config_error": "waits out Dask's 20 s connection timeout",
    "tests/test_bench.py::test_dask_gives_the_rows_of_the_local_pool": "starts a local Dask cluster, 10 to 20 s",
    "tests/test_bench.py::test_a_worker_stopped_from_outside_interrupts_the_sweep_and_leaves_no_row":
        "a maze episode stopped from outside, then a dense sweep twice, about 10 s",
    "tests/test_scenario.py::test_loaded_toml_scenario_runs_safely": "a whole episode and its independent audit",
    "tests/test_obstacle_sizes.py::test_cli_ranges": "a whole dense episode in a subprocess, 15 s",
    "tests/test_risk_footprints.py::test_risk_episodes_check_less_and_record_their_model":
        "8 whole default episodes, 10 s",
    "tests/test_route_field.py::test_a_512_maze_arrives_on_the_field_with_its_own_thresholds":
        "a whole 512 x 512 maze episode, 15 to 30 s",
}
# Statistical tests over seeds or cases: their first KEEP parametrizations stay in the default run, the
# others are slow.
SLOW_AFTER: dict[str, tuple[int, str]] = {
    "tests/test_sensor_range.py::test_range_limited_runs_are_collision_free": (5, "50 seeds, 5 s each"),
    "tests/test_sensor_range.py::test_range_limited_runs_with_walls_and_crowds":
        (1, "whole maze, rooms and dense episodes, 5 s each"),
    "tests/test_episode.py::test_paper_episode_is_safe_and_reaches_goal": (10, "50 seeds"),
    "tests/test_space_time.py::test_space_time_mode_episode_is_collision_free": (1, "whole episodes, 5 s each"),
    "tests/test_validity/test_spacetime_fast.py::test_prepared_validator_answers_as_the_exact_one":
        (1, "the prepared validator against the exact one, 5 to 10 s per case"),
}


@pytest.hookimpl(tryfirst=True)  # before -m deselects
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    seen: dict[str, int] = {}
    for item in items:
        base = item.nodeid.split("[", 1)[0]
        reason = SLOW.get(base)
        if reason is None and base in SLOW_AFTER:
            keep, why = SLOW_AFTER[base]
            seen[base] = seen.get(base, 0) + 1
            reason = why if seen[base] > keep else None
        if reason is not None:
            item.add_marker(pytest.mark.slow(reason=reason))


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
