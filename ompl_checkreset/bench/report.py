"""What a sweep writes at the end: ``summary.md``, ``plots/*.png`` and OMPL benchmark logs.

All three are pure functions of the rows, so they can be rebuilt from a
``results.csv`` at any time (:func:`write_reports`).
"""

from __future__ import annotations

import math
import platform
import re
import socket
import time
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ompl_checkreset.bench.table import STATUSES, Row

# (column, label, unit) of the metrics the summary and the plots show.
SUMMARY_METRICS = (
    ("collisions", "collisions", ""),
    ("checks", "checks", ""),
    ("path_length", "path length", "cells"),
    ("planning_time_s", "planning time", "s"),
    ("wall_time_s", "episode time", "s"),
)
PLOT_METRICS = (("checks", "checks per run"), ("path_length", "path length, cells"),
                ("planning_time_s", "planning time per episode, s (log)"))


def write_rows(rows: Sequence[dict], path: str) -> None:
    """Rows (dicts, keys may differ: a crashed episode has ``error`` and few others) as one CSV file."""
    import csv

    keys = sorted({k for r in rows for k in r})
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def mean_ci(values: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """Mean and the half-width of its ``level`` confidence interval (Student's t; nan below 2 values)."""
    from scipy import stats

    x = np.asarray([v for v in values if v is not None], dtype=float)
    if len(x) == 0:
        return math.nan, math.nan
    if len(x) < 2:
        return float(x.mean()), math.nan
    half = stats.t.ppf(0.5 + level / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return float(x.mean()), float(half)


def wilson(successes: int, n: int, level: float = 0.95) -> tuple[float, float, float]:
    """Proportion and its Wilson score interval (sound near 0 and 1, unlike mean +- t)."""
    from scipy import stats

    if n == 0:
        return math.nan, math.nan, math.nan
    z = stats.norm.ppf(0.5 + level / 2)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    lo = 0.0 if successes == 0 else max(0.0, float(centre - half))
    hi = 1.0 if successes == n else min(1.0, float(centre + half))
    return p, lo, hi


def _groups(rows: Sequence[Row]) -> dict[tuple[str, str, str], list[Row]]:
    out: dict[tuple[str, str, str], list[Row]] = defaultdict(list)
    for r in rows:
        out[(r["scenario"], r["policy"], r["planner"])].append(r)
    return dict(sorted(out.items()))


def _fmt(mean: float, half: float) -> str:
    if math.isnan(mean):
        return "-"
    digits = 3 if abs(mean) < 10 else 1
    return f"{mean:.{digits}f}" if math.isnan(half) else f"{mean:.{digits}f} ± {half:.{digits}f}"


def bucket_markdown(rows: Sequence[Row]) -> str:
    """Per Moving AI bucket, policy and planner (rows of ``.scen`` problems, ``bucket`` set): problems,
    accepted (not refused as bad input), reached with no collision, collisions, path over the ``.scen``
    optimum (median and 90th percentile over the arrivals), checks (mean). Empty without such rows."""
    groups: dict[tuple[int, str, str], list[Row]] = defaultdict(list)
    for r in rows:
        b = r.get("bucket")
        if b is None and r["status"] == "error":
            b = _bucket_of(r["scenario"])
        if b is not None:
            groups[(int(b), r["policy"], r["planner"])].append(r)
    if not groups:
        return ""
    lines = ["", "## Per bucket (Moving AI .scen problems)", "",
             "| bucket | policy | planner | problems | accepted | reached | collisions | path / optimal, median "
             "| p90 | checks |", "|---|---|---|---|---|---|---|---|---|---|"]
    for (bucket, policy, planner), group in sorted(groups.items()):
        ok = [r for r in group if r["status"] == "ok"]
        accepted = sum(r["status"] != "error" for r in group)
        good = sum(bool(r["reached_goal"]) and r["collisions"] == 0 for r in ok)
        ratios = [r["path_over_optimal"] for r in ok if r.get("path_over_optimal") is not None]
        med = f"{np.median(ratios):.3f}" if ratios else "-"
        p90 = f"{np.percentile(ratios, 90):.3f}" if ratios else "-"
        checks = f"{np.mean([r['checks'] for r in ok]):.1f}" if ok else "-"
        lines.append(f"| {bucket} | {policy} | {planner} | {len(group)} | {accepted} | {good} | "
                     f"{sum(r['collisions'] for r in ok)} | {med} | {p90} | {checks} |")
    return "\n".join(lines) + "\n"


def _bucket_of(scenario_key: str) -> int | None:
    """The bucket in a ``.scen`` problem's key (``NAME.scen:LINE:bBUCKET``), for rows without a summary."""
    m = re.search(r":b(\d+)$", scenario_key)
    return int(m.group(1)) if m else None


def summary_markdown(rows: Sequence[Row]) -> str:
    """Per scenario, policy and planner: runs by status, success rate and metrics, mean ± 95 % CI."""
    lines = [
        "# Benchmark summary",
        "",
        "Success: reached the goal with no collision, over all runs (crashes and timeouts count as failures),",
        "with its 95 % Wilson interval. Other columns: mean ± half-width of the 95 % confidence interval",
        "(Student's t) over the runs that finished (`ok`).",
        "",
        "| scenario | policy | planner | runs | " + " | ".join(STATUSES) + " | success | "
        + " | ".join(f"{label}" + (f" ({unit})" if unit else "") for _, label, unit in SUMMARY_METRICS) + " |",
        "|" + "---|" * (4 + len(STATUSES) + 1 + len(SUMMARY_METRICS)),
    ]
    for (scenario, policy, planner), group in _groups(rows).items():
        ok = [r for r in group if r["status"] == "ok"]
        counts = [sum(r["status"] == s for r in group) for s in STATUSES]
        good = sum(bool(r["reached_goal"]) and r["collisions"] == 0 for r in ok)
        p, lo, hi = wilson(good, len(group))
        success = f"{p:.0%} [{lo:.0%}, {hi:.0%}]"
        metrics = [_fmt(*mean_ci([r[m] for r in ok])) for m, _, _ in SUMMARY_METRICS]
        lines.append(f"| {scenario} | {policy} | {planner} | {len(group)} | " + " | ".join(map(str, counts))
                     + f" | {success} | " + " | ".join(metrics) + " |")
    errors = sorted({(r["planner"], r["status"], r["error"]) for r in rows if r["status"] != "ok"})
    if errors:
        lines += ["", "## Runs that did not finish", ""]
        lines += [f"- {planner}, {status}: {error}" for planner, status, error in errors[:50]]
    return "\n".join(lines) + "\n" + bucket_markdown(rows)


def _label(policy: str, planner: str, policies: set[str]) -> str:
    if planner == "none":
        return policy
    return planner if len(policies) == 1 else f"{planner}\n{policy}"


def write_plots(rows: Sequence[Row], folder: str | Path) -> list[Path]:
    """Box plots per planner of checks, path length and planning time; a success-rate bar chart."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    scenarios = sorted({r["scenario"] for r in rows})
    policies = {r["policy"] for r in rows}
    groups = _groups(rows)
    written = []
    for metric, label in PLOT_METRICS:
        fig, axes = plt.subplots(1, len(scenarios), figsize=(max(5.0, 1.1 * len(groups)), 4.2), squeeze=False)
        for ax, sc in zip(axes[0], scenarios, strict=True):
            keys = [k for k in groups if k[0] == sc]
            data = [[r[metric] for r in groups[k] if r["status"] == "ok"] for k in keys]
            labels = [_label(k[1], k[2], policies) for k in keys]
            ax.boxplot([d if d else [math.nan] for d in data], tick_labels=labels)
            ax.set_title(sc)
            ax.set_ylabel(label)
            if metric == "planning_time_s" and any(d for d in data):
                ax.set_yscale("log")  # planners differ by orders of magnitude
            ax.tick_params(axis="x", rotation=45, labelsize=8)
            ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        path = folder / f"{metric}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    fig, axes = plt.subplots(1, len(scenarios), figsize=(max(5.0, 1.1 * len(groups)), 4.2), squeeze=False)
    for ax, sc in zip(axes[0], scenarios, strict=True):
        keys = [k for k in groups if k[0] == sc]
        stats = [wilson(sum(r["status"] == "ok" and bool(r["reached_goal"]) and r["collisions"] == 0
                            for r in groups[k]), len(groups[k])) for k in keys]
        p = np.array([s[0] for s in stats])
        err = np.clip(np.array([[s[0] - s[1] for s in stats], [s[2] - s[0] for s in stats]]), 0, None)
        x = np.arange(len(keys))
        ax.bar(x, 100 * p, yerr=100 * err, capsize=3, color="tab:green")
        ax.set_xticks(x, [_label(k[1], k[2], policies) for k in keys], rotation=45, fontsize=8)
        ax.set_ylim(0, 105)
        ax.set_title(sc)
        ax.set_ylabel("success rate, % (95 % Wilson)")
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    path = folder / "success_rate.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    return written


# Run properties of the OMPL log: (name with type, function of a row). `status` is an enum.
_RUN_PROPERTIES = (
    ("time REAL", lambda r: r["elapsed_s"]),
    ("solved BOOLEAN", lambda r: int(r["status"] == "ok" and bool(r["reached_goal"]))),
    ("solution length REAL", lambda r: r["path_length"]),
    ("checks INTEGER", lambda r: r["checks"]),
    ("replans INTEGER", lambda r: r["replans"]),
    ("collisions INTEGER", lambda r: r["collisions"]),
    ("status ENUM", lambda r: STATUSES.index(r["status"])),
    ("planning time REAL", lambda r: r["planning_time_s"]),
    ("failed plans INTEGER", lambda r: r["failed_plans"]),
    ("steps INTEGER", lambda r: r["steps"]),
    ("seed INTEGER", lambda r: r["seed"]),
)


def _log_value(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "nan"  # read back as NULL by ompl_benchmark_statistics
    return repr(v) if isinstance(v, float) else str(v)


def ompl_log(scenario: str, rows: Sequence[Row], *, timeout_s: float, setup: str = "") -> str:
    """One scenario's rows in OMPL's benchmark log format (one planner block per planner and policy)."""
    from importlib.metadata import version

    ompl_version = version("ompl")

    policies = sorted({r["policy"] for r in rows})
    blocks: dict[str, list[Row]] = defaultdict(list)
    for r in sorted(rows, key=lambda r: (r["policy"], r["planner"], r["seed"])):
        name = r["planner"] if len(policies) == 1 else f"{r['planner']} [{r['policy']}]"
        if r["planner"] == "none":
            name = r["policy"]
        blocks[name].append(r)
    total = sum((r["elapsed_s"] or 0.0) for r in rows if r["elapsed_s"] is not None and math.isfinite(r["elapsed_s"]))
    seeds = sorted({r["seed"] for r in rows})
    experiment = re.sub(r"\s+", "_", scenario)  # the last token of its line: no spaces
    out = [
        f"OMPL version {ompl_version}",
        f"Experiment {experiment}",
        f"Running on {socket.gethostname() or 'localhost'}",
        f"Starting at {time.strftime('%Y-%m-%d %H:%M:%S')}",
        "<<<|",
        setup.rstrip("\n") or f"ompl-checkreset sweep, scenario {scenario}",
        "|>>>",
        "<<<|",
        platform.processor() or platform.machine(),
        "|>>>",
        f"{seeds[0] if seeds else 0} is the random seed",
        f"{timeout_s:g} seconds per run",
        "0 MB per run",
        f"{max((len(b) for b in blocks.values()), default=0)} runs per planner",
        f"{total:g} seconds spent to collect the data",
        "1 enum type",
        "status|" + "|".join(STATUSES),
        f"{len(blocks)} planners",
    ]
    for name, block in blocks.items():
        out.append(name)
        out.append("0 common properties")
        out.append(f"{len(_RUN_PROPERTIES)} properties for each run")
        out += [p for p, _ in _RUN_PROPERTIES]
        out.append(f"{len(block)} runs")
        out += ["".join(_log_value(f(r)) + "; " for _, f in _RUN_PROPERTIES) for r in block]
        out.append(".")
    return "\n".join(out) + "\n"


def safe_name(text: str) -> str:
    """A file name for ``text`` (a preset name or a path)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(text).stem if "/" in text or "." in text else text) or "scenario"


def write_ompl_logs(rows: Sequence[Row], folder: str | Path, *, timeout_s: float,
                    setups: dict[str, str] | None = None) -> list[Path]:
    """``folder/<scenario>.log`` per scenario (see :func:`ompl_log`)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    by_scenario: dict[str, list[Row]] = defaultdict(list)
    for r in rows:
        by_scenario[r["scenario"]].append(r)
    written = []
    for sc, group in sorted(by_scenario.items()):
        path = folder / f"{safe_name(sc)}.log"
        path.write_text(ompl_log(sc, group, timeout_s=timeout_s, setup=(setups or {}).get(sc, "")))
        written.append(path)
    return written
