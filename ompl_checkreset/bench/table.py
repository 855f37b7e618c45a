"""The results table of a sweep: one row per episode, its columns, and ``results.csv`` I/O.

A row is every field of the episode's JSON summary plus what identifies the
episode (``scenario`` as given to the sweep, ``planner``, ``policy``,
``seed``) and how its run went (``status``, ``error``, ``elapsed_s``, the
wall time the supervisor saw, crashes and timeouts included). Rows of
episodes that did not finish (``status`` other than ``ok``) leave the
metric columns empty.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from ompl_checkreset.errors import ConfigError

STATUSES = ("ok", "crashed", "timeout", "error")

KEY = ("scenario", "planner", "policy", "seed")

# Metric columns: the episode summary's fields (tests check they match), with
# the summary's `scenario` (the scenario's name) renamed to `scenario_name`.
METRICS: dict[str, type] = {
    "reached_goal": bool,
    "outcome": str,
    "collisions": int,
    "checks": int,
    "replans": int,
    "failed_plans": int,
    "fallback_steps": int,
    "unsafe_steps": int,
    "early_checks": int,
    "detours": int,
    "waits": int,
    "slowdowns": int,
    "steps": int,
    "sim_time": float,
    "path_length": float,
    "straight_line": float,
    "planning_time_s": float,
    "wall_time_s": float,
    "cost": float,
    "scenario_name": str,
    "optimal_length": float,
    "bucket": int,
    "path_over_optimal": float,
    "units": str,
}

COLUMNS: dict[str, type] = {
    "scenario": str,
    "planner": str,
    "policy": str,
    "seed": int,
    "status": str,
    "error": str,
    "elapsed_s": float,
    **METRICS,
}

# Summary fields already in the key (the row keeps the sweep's own values).
_SUMMARY_KEY_FIELDS = ("planner", "policy", "seed", "scenario")

Row = dict[str, Any]


def key_of(row: Row) -> tuple[str, str, str, int]:
    return (row["scenario"], row["planner"], row["policy"], int(row["seed"]))


def make_row(key: tuple[str, str, str, int], status: str, *, summary: dict | None = None, error: str = "",
             elapsed_s: float = math.nan) -> Row:
    """A row from an episode's key, its status and (when it finished) its summary."""
    if status not in STATUSES:
        raise ValueError(f"status must be one of {STATUSES}, got {status!r}")
    row: Row = dict(zip(KEY, key, strict=True))
    row.update(status=status, error=error, elapsed_s=elapsed_s)
    for name in METRICS:
        row[name] = None
    if summary is not None:
        for name, value in summary.items():
            if name == "scenario":
                row["scenario_name"] = value
            elif name not in _SUMMARY_KEY_FIELDS:
                row[name] = value
    return row


def _format(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    return str(value)


def _parse(name: str, text: str) -> Any:
    kind = COLUMNS[name]
    if text == "" and name not in ("error", "scenario", "planner", "policy", "status"):
        return None
    if kind is bool:
        if text not in ("True", "False"):
            raise ValueError(f"{name}: {text!r} is not True/False")
        return text == "True"
    return kind(text)


class ResultsFile:
    """``results.csv``, appended one row at a time (flushed, so an interrupt keeps every finished row)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def read(self) -> list[Row]:
        """The rows on disk; a torn last line (the process was killed mid-write) is dropped."""
        if not self.path.exists():
            return []
        with self.path.open(newline="") as f:
            text = f.read()
        if text and not text.endswith("\n"):
            # A write cut short: drop the partial line, on disk too, so the next append starts clean.
            text = text[: text.rfind("\n") + 1]
            self.path.write_text(text)
        lines = text.splitlines(keepends=True)
        if not lines:
            return []
        reader = csv.reader(lines)
        header = next(reader)
        if header != list(COLUMNS):
            raise ConfigError("out", f"{str(self.path)!r} was written with other columns; "
                              "use a new --out folder (or move the old results away)")
        rows = []
        for fields in reader:
            if len(fields) != len(COLUMNS):
                continue
            try:
                rows.append({n: _parse(n, t) for n, t in zip(COLUMNS, fields, strict=True)})
            except ValueError:
                continue
        return rows

    def append(self, row: Row) -> None:
        new = not self.path.exists() or self.path.stat().st_size == 0
        with self.path.open("a", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            if new:
                w.writerow(list(COLUMNS))
            w.writerow([_format(row.get(n)) for n in COLUMNS])
            f.flush()


def write_parquet(rows: list[Row], path: str | Path) -> bool:
    """Write ``rows`` as Parquet; ``False`` when pyarrow is not installed."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    types = {str: pa.string(), int: pa.int64(), float: pa.float64(), bool: pa.bool_()}
    schema = pa.schema([(n, types[k]) for n, k in COLUMNS.items()])
    table = pa.Table.from_pydict({n: [r.get(n) for r in rows] for n in COLUMNS}, schema=schema)
    pq.write_table(table, str(path))
    return True
