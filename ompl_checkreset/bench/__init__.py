"""Benchmark sweeps: every planner x policy x scenario x seed, one isolated episode each.

:func:`sweep` (:mod:`.runner`) is the API behind ``ompl-checkreset bench``. Each episode runs
in a worker process with a wall-clock timeout (:mod:`.worker`), so a planner
that segfaults or hangs costs only its own runs, recorded as ``crashed`` or
``timeout``. Rows are appended to ``results.csv`` as episodes finish; a
second call with the same folder skips the rows already there. At the end
the folder gets ``results.parquet``, ``summary.md``, ``plots/*.png`` and
``ompl/*.log`` (OMPL's benchmark log format, for Planner Arena); see
docs/bench.md.
"""

from ompl_checkreset.bench.report import summary_markdown
from ompl_checkreset.bench.runner import (
    DEFAULT_TIMEOUT_S,
    parse_planners,
    parse_seeds,
    resolve_scenario,
    scen_scenarios,
    sweep,
    write_reports,
)
from ompl_checkreset.bench.table import COLUMNS, Row

__all__ = [
    "COLUMNS",
    "DEFAULT_TIMEOUT_S",
    "Row",
    "parse_planners",
    "parse_seeds",
    "resolve_scenario",
    "scen_scenarios",
    "summary_markdown",
    "sweep",
    "write_reports",
]
