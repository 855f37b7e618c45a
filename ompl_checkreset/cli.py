"""The command line: parse, build a Scenario, call the library, print. Nothing else lives here."""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import os
import signal
import stat
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ompl_checkreset.errors import ConfigError, quote, shorten
from ompl_checkreset.limits import MAX_ERROR_LINE, QUOTE_PATH_CHARS
from ompl_checkreset.scenario import FOOTPRINTS, MOTIONS, PRESETS, Scenario, build_scenario

_DESCRIPTION = """\
Check-and-reset motion planning among moving obstacles, on OMPL.

A robot crosses a grid world while obstacles move. It knows each obstacle
only from its last check, as a footprint that grows with time; it follows an
OMPL plan, and stops to check and replan before a footprint could reach it.

  ompl-checkreset run                       the default scenario
  ompl-checkreset run --preset paper --rrd paper.rrd   a recording for the Rerun viewer
  ompl-checkreset presets (also: planners, policies)   what there is to choose from

Each command has its own --help. Docs: docs/index.md in the source tree."""


def _policy_names() -> str:
    from ompl_checkreset.policies import POLICIES

    return ", ".join(POLICIES)


def _default_planner(planning: str | None = None, robot_model: str = "disc") -> str:
    from ompl_checkreset.planning import default_planner

    return default_planner(planning or "xy", robot_model)


# Placeholders of help texts, filled in only when that help is shown: the registries
# they come from import OMPL, which `--help` and the listings of presets do not need.
_HELP_VALUES = {"{policies}": _policy_names, "{default_planner}": _default_planner}


class _HelpFormatter(argparse.HelpFormatter):
    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = super()._get_help_string(action)
        for key, value in _HELP_VALUES.items():
            if text and key in text:
                text = text.replace(key, value())
        return text


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump), exit code 2 and lazy help placeholders."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # noqa: D102
        sys.stderr.write(shorten(f"{self.prog}: error: {message}", MAX_ERROR_LINE) + "\n")
        sys.exit(2)


def _positive_float(text: str) -> float:
    v = float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    """The options that build a Scenario and the loop's config (shared by run and compare)."""
    p.add_argument("--preset", default="default", help=f"one of {', '.join(PRESETS)} (default: default)")
    p.add_argument("--scenario", metavar="FILE", help="TOML scenario file (overrides --preset)")
    p.add_argument("--seed", type=int, help="episode seed (non-negative integer)")
    p.add_argument("--width", type=int, help="world width, cells")
    p.add_argument("--height", type=int, help="world height, cells")
    p.add_argument("--start", type=float, nargs="+", metavar="X Y [THETA]",
                   help="robot start, cells, and optionally its heading, radians (as --start-heading)")
    p.add_argument("--goal", type=float, nargs="+", metavar="X Y [THETA]",
                   help="robot goal, cells, and optionally the heading to reach it at, radians (not for a disc)")
    p.add_argument("--goal-heading-tolerance", type=float, metavar="RAD",
                   help="how far from the goal heading the robot may arrive, radians (default 0.3)")
    p.add_argument("--map", metavar="FILE", help="static map: Moving AI .map or ROS map_server .yaml (docs/maps.md)")
    p.add_argument("--scen", metavar="FILE", help="Moving AI .scen file: start and goal from one of its lines")
    p.add_argument("--scen-index", type=int, metavar="K", help="line of --scen to use (0-based, default 0)")
    p.add_argument("--map-seed", type=int, metavar="N", help="seed of a generated map (--preset maze or rooms)")
    p.add_argument("--units", help="unit of every length, speed and point: cells (default) or m (metres in the "
                   "map frame of a ROS .yaml map, as RViz shows them; docs/maps.md)")
    p.add_argument("--obstacles", type=int, help="number of moving obstacles")
    p.add_argument("--obstacle-speed", type=float, help="obstacle speed bound, cells per time unit")
    p.add_argument("--robot-speed", type=float, help="robot speed, cells per time unit")
    p.add_argument("--robot-radius", type=float, metavar="R", help="robot disc radius, cells (default 0.5)")
    p.add_argument("--obstacle-radius", type=float, metavar="R",
                   help="every obstacle's disc radius, cells (default 0.5)")
    p.add_argument("--obstacle-radius-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="each obstacle's radius drawn uniformly from [LO, HI], cells")
    p.add_argument("--obstacle-speed-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="each obstacle's speed bound drawn uniformly from [LO, HI]")
    p.add_argument("--robot", help="robot model: disc (default), car (Dubins, forward only), reeds-shepp "
                   "(forward and reverse) or diff-drive (turns in place); docs/robots.md")
    p.add_argument("--max-turn-rate", type=float, metavar="W", help="diff-drive: the turn-rate bound, radians "
                   "per time unit (default 1)")
    p.add_argument("--turning-radius", type=float, metavar="R", help="car and reeds-shepp: minimum turning "
                   "radius, cells (default 5)")
    p.add_argument("--start-heading", type=float, metavar="THETA", help="the robot's heading at the start, "
                   "radians from +x (default 0)")
    # A rectangular robot (docs/robots.md, "Shape"): both or neither.
    p.add_argument("--robot-length", type=float, metavar="L", help="a rectangular robot: its length along "
                   "its heading, cells (with --robot-width; car, reeds-shepp, diff-drive)")
    p.add_argument("--robot-width", type=float, metavar="W", help="a rectangular robot: its width across "
                   "its heading, cells (with --robot-length)")
    p.add_argument("--sensor-range", type=float, help="check range, cells (default: unlimited)")
    p.add_argument("--line-of-sight", action="store_true",
                   help="a check sees only obstacles in sight through the static map")
    p.add_argument("--footprint", help=f"footprint model: {', '.join(FOOTPRINTS)}")
    p.add_argument("--risk-eps", type=float, metavar="EPS",
                   help="exceedance probability of --footprint risk, in (0, 1) (default 1e-3)")
    p.add_argument("--motion", help=f"obstacle motion: {', '.join(MOTIONS)}")
    p.add_argument("--max-steps", type=int, help="step limit")
    p.add_argument("--policy", default="check-and-reset", help="one of {policies}")
    p.add_argument("--horizon", type=float, help="plan-time footprint look-ahead, time units (0: off)")
    p.add_argument("--planning", help="check-and-reset planning mode: xy (default) or space-time")
    p.add_argument("--space-time-horizon", type=float, metavar="T", help="space-time plans end within T time units")
    p.add_argument("--variable-speed", action="store_true",
                   help="the robot may slow down or wait to avoid a check (and follows space-time timings)")
    p.add_argument("--kalman", action="store_true",
                   help="early warning: check sooner when a Kalman-predicted obstacle course nears the plan")
    p.add_argument("--check-cost", type=float, metavar="C",
                   help="cost of a check in time units, against the time an alternative loses (default 10)")
    p.add_argument("--objective", help="planner objective: length (default) or clearance (needs an optimizing "
                   "planner, e.g. --planner BITstar)")
    p.add_argument("--clearance-weight", type=float, metavar="W",
                   help="weight of the clearance penalty against path length (default 1)")
    p.add_argument("--clearance-scale", type=float, metavar="CELLS",
                   help="clearance beyond which a state costs no penalty, cells (default 20)")
    p.add_argument("--verbose", action="store_true", help="show OMPL's and the loop's log")


def _build_parser() -> argparse.ArgumentParser:
    """The parser; builds without importing OMPL (``--planner`` and ``--planners`` default to ``None``,
    read as the default planner by the commands)."""
    from ompl_checkreset import __version__

    p = _Parser(prog="ompl-checkreset", description=_DESCRIPTION,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run one episode and print its summary")
    _add_scenario_args(run)
    run.add_argument("--planner", help="OMPL planner (see `planners`; default: {default_planner}, "
                     "SafeInterval with --planning space-time)")
    run.add_argument("--trace", metavar="FILE", help="write the trace as .npz")
    run.add_argument("--rrd", metavar="FILE", help="write a Rerun recording (open with `rerun FILE`)")
    run.add_argument("--json", action="store_true", help="print one JSON object")
    run.add_argument("--robots", type=int, metavar="K",
                     help="a fleet of K check-and-reset robots whose paths cross (or the scenario's [[robots]])")
    run.add_argument("--no-share", action="store_true", help="fleet: robots do not share their checks")
    run.add_argument("--comm-range", type=float, metavar="R",
                     help="fleet: a shared check reaches robots within R cells (default: unlimited)")
    run.add_argument("--no-baseline", action="store_true",
                     help="fleet: skip the second run without sharing that measures the checks sharing saved")

    rp = sub.add_parser("replay", help="turn a trace file (.npz) into a Rerun recording")
    rp.add_argument("trace", help="trace file written by `run --trace`")
    rp.add_argument("--rrd", metavar="FILE", required=True, help="recording to write")

    cmp_ = sub.add_parser("compare", help="several planners on the same scenario and seed, one recording")
    cmp_.add_argument("--planners", required=True, help="comma-separated planner names")
    cmp_.add_argument("--rrd", metavar="FILE", required=True, help="recording to write")
    cmp_.add_argument("--json", action="store_true", help="print one JSON object per planner")
    _add_scenario_args(cmp_)

    bench = sub.add_parser("bench", help="sweep planners x policies x scenarios x seeds, crash-proof and parallel")
    bench.add_argument("--planners",
                       help="comma-separated planner names, or 'all' (default: {default_planner})")
    bench.add_argument("--policies", default="check-and-reset", help="comma-separated policy names")
    bench.add_argument("--scenarios", default="paper",
                       help="comma-separated presets, .toml scenario files or map files (default: paper)")
    bench.add_argument("--seeds", default="0:20", help="A:B (A to B-1), or a comma-separated list (default: 0:20)")
    bench.add_argument("--out", default="bench-results", metavar="DIR",
                       help="results folder; finished rows there are skipped (default: bench-results)")
    bench.add_argument("--jobs", type=int, default=1, help="local worker processes (default: 1)")
    bench.add_argument("--dask", metavar="ADDRESS", help="run on a dask.distributed scheduler instead")
    bench.add_argument("--timeout", type=_positive_float, default=120.0, metavar="S",
                       help="wall-clock limit per episode, seconds (default: 120)")
    bench.add_argument("--quiet", action="store_true", help="no progress bar")
    bench.add_argument("--scen", metavar="FILE.scen",
                       help="Moving AI problems: one scenario per line of FILE.scen (its maps beside it), "
                            "instead of --scenarios")
    bench.add_argument("--scen-lines", metavar="A:B", help="the lines of --scen to run (0-based, as --seeds)")
    bench.add_argument("--scen-buckets", metavar="A:B", help="every line of --scen in these buckets")
    bench.add_argument("--robot-radius", type=float, metavar="R", help="with --scen: the robot's radius, cells")
    bench.add_argument("--obstacles", type=int, metavar="N", help="with --scen: moving obstacles (default 0)")
    bench.add_argument("--obstacle-speed", type=float, metavar="V", help="with --scen: their speed bound")
    bench.add_argument("--max-steps", type=int, metavar="N", help="with --scen: the step limit")

    sub.add_parser("planners", help="list the OMPL planners and their known problems")
    sub.add_parser("policies", help="list the policies")
    sub.add_parser("presets", help="list the preset scenarios")
    return p


# --flag (argparse dest) -> Scenario field; the ranges, --start and --goal are pairs.
_FIELDS = {
    "seed": "seed", "width": "width", "height": "height", "obstacles": "obstacle_count",
    "obstacle_speed": "obstacle_speed", "robot_speed": "robot_speed",
    "robot_radius": "robot_radius", "obstacle_radius": "obstacle_radius", "sensor_range": "sensor_range",
    "footprint": "footprint", "risk_eps": "risk_eps", "motion": "obstacle_motion", "max_steps": "max_steps",
    "robot": "robot_model", "turning_radius": "turning_radius", "start_heading": "start_heading",
    "max_turn_rate": "max_turn_rate", "goal_heading_tolerance": "goal_heading_tolerance", "units": "units",
}
_FIELDS.update(robot_length="robot_length", robot_width="robot_width")  # a rectangular robot
_PAIRS = ("obstacle_radius_range", "obstacle_speed_range", "start", "goal")


def _poses_with_headings(changes: dict[str, Any], start_heading: float | None) -> dict[str, Any]:
    """``--start X Y [THETA]`` and ``--goal X Y [THETA]``: the pair, and the heading as ``start_heading`` /
    ``goal_heading`` (``--start-heading`` still works; given both ways it must be given once)."""
    out: dict[str, Any] = {}
    for name, heading in (("start", "start_heading"), ("goal", "goal_heading")):
        v = changes.get(name)
        if v is None:
            continue
        if len(v) not in (2, 3):
            raise ConfigError(name, f"must be X Y or X Y THETA (cells, radians), got {len(v)} numbers")
        out[name] = tuple(v[:2])
        if len(v) == 3:
            if name == "start" and start_heading is not None:
                raise ConfigError("start_heading", "given twice: by --start X Y THETA and --start-heading")
            out[heading] = v[2]
    return out


def _scenario(args: argparse.Namespace) -> Scenario:
    """The scenario the options ask for (the rules are :func:`ompl_checkreset.scenario.build_scenario`'s)."""
    changes: dict[str, Any] = {}
    for arg, fieldname in _FIELDS.items():
        v = getattr(args, arg)
        if v is not None:
            changes[fieldname] = v
    for name in _PAIRS:
        if getattr(args, name) is not None:
            changes[name] = tuple(getattr(args, name))
    changes.update(_poses_with_headings(changes, args.start_heading))
    if args.line_of_sight:
        changes["line_of_sight"] = True
    return build_scenario(args.preset, scenario_file=args.scenario, map_file=args.map, scen_file=args.scen,
                          scen_index=args.scen_index, map_seed=args.map_seed, overrides=changes)


def _print_human(summary: dict) -> None:
    s = summary
    print(f"scenario {s['scenario']}  seed {s['seed']}  policy {s['policy']}  planner {s['planner']}")
    print(f"  outcome        {s['outcome']} after {s['steps']} steps (sim time {s['sim_time']:g})")
    print(f"  collisions     {s['collisions']}")
    print(f"  checks         {s['checks']}  (replans {s['replans']}, failed plans {s['failed_plans']}, "
          f"fallback steps {s['fallback_steps']}, cornered {s['unsafe_steps']})")
    if s["early_checks"]:
        print(f"  early warning  {s['early_checks']} of the checks came from the Kalman prediction")
    if s["detours"] or s["waits"] or s["slowdowns"]:
        print(f"  avoided checks {s['detours']} detours, {s['waits']} waits, {s['slowdowns']} slowdowns")
    ratio = s["path_length"] / s["straight_line"] if s["straight_line"] > 0 else math.nan
    unit, digits = ("m", 3) if s.get("units") == "m" else ("cells", 1)
    print(f"  path length    {s['path_length']:.{digits}f} {unit} ({ratio:.3f} x straight line "
          f"{s['straight_line']:.{digits}f})")
    print(f"  cost           {s['cost']:.1f} (the scenario's cost model: checks, time, path, collisions)")
    print(f"  planning time  {s['planning_time_s']:.3f} s   wall time {s['wall_time_s']:.3f} s")


@contextlib.contextmanager
def _native_stdout_to_stderr() -> Iterator[None]:
    """Send what native code writes to fd 1 (OMPL's log) to stderr, so stdout stays
    clean for --json. ``contextlib.redirect_stdout`` does not reach C++ writes."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _policy_config(args: argparse.Namespace):
    """The loop's config from --horizon (the distance-propagation baseline has its own defaults)."""
    from ompl_checkreset.policies import CheckResetConfig

    if args.policy == "distance-propagation":
        return None
    knobs = {"horizon": args.horizon, "planning": args.planning, "space_time_horizon": args.space_time_horizon,
             "check_cost": args.check_cost, "variable_speed": args.variable_speed or None,
             "kalman": args.kalman or None}
    return CheckResetConfig(**{k: v for k, v in knobs.items() if v is not None})


def _print_fleet(summary: dict) -> None:
    s = summary
    first = s["per_robot"][0]
    print(f"scenario {first['scenario']}  seed {first['seed']}  fleet of {s['robots']}  planner {first['planner']}  "
          f"sharing {'on' if s['share'] else 'off'} (range {s['comm_range']})")
    for i, r in enumerate(s["per_robot"]):
        print(f"  robot {i}: {r['outcome']:10s} after {r['steps']:5d} steps  checks {r['checks']:3d}  "
              f"collisions {r['collisions']} with obstacles, {r['robot_collisions']} with robots  "
              f"path {r['path_length']:.1f}")
    span = "-" if s["makespan"] is None else f"{s['makespan']:g}"
    total = "-" if s["sum_of_arrival_times"] is None else f"{s['sum_of_arrival_times']:g}"
    print(f"  fleet: {'all reached' if s['reached_goal'] else 'NOT all reached'}  checks {s['checks']}  "
          f"collisions {s['collisions']} with obstacles, {s['robot_collisions']} between robots  "
          f"makespan {span}  sum of arrival times {total}  cost {s['cost']:.1f}")
    if "checks_saved_by_sharing" in s:
        print(f"  sharing saved {s['checks_saved_by_sharing']} checks "
              f"({s['checks_without_sharing']} without sharing, same robots and seed)")
    print(f"  wall time {s['wall_time_s']:.3f} s ({1000 * s['wall_time_per_step_s']:.2f} ms per step)")


def _robot_trace_path(base: str, i: int) -> str:
    """Robot ``i``'s trace file of a fleet run with ``--trace base``."""
    b = Path(base)
    return str(b.with_name(f"{b.stem}.robot{i}{b.suffix or '.npz'}"))


def _cmd_fleet(args: argparse.Namespace, sc: Scenario, pconf, cconf) -> int:
    from ompl_checkreset.fleet import fleet_of, run_fleet, with_sharing_baseline

    if args.policy != "check-and-reset":
        raise ConfigError("policy", f"a fleet runs check-and-reset only, got {quote(args.policy)}")
    comm = math.inf if args.comm_range is None else args.comm_range
    quiet_stdout = _native_stdout_to_stderr() if args.verbose else contextlib.nullcontext()
    size = len(fleet_of(sc, args.robots))
    if args.trace:
        _check_output(_robot_trace_path(args.trace, 0), "trace")
    with quiet_stdout, _recording(args.rrd, f"{sc.name}-{sc.seed}-fleet", robots=size,
                                  progress=args.progress) as rec:
        result = run_fleet(sc, pconf, robots=args.robots, share=not args.no_share, comm_range=comm,
                           policy_config=cconf, recording=rec)
        if not args.no_share and not args.no_baseline and len(result.robots) > 1:
            result = with_sharing_baseline(result, sc, pconf, policy_config=cconf)
        args.progress.finished = True
    if args.trace:
        for i, r in enumerate(result.robots):
            _save_trace(r.trace, _robot_trace_path(args.trace, i))
    _emit(result.summary(), args.json, _print_fleet)
    return 0


def _check_output(path: str, field: str) -> None:
    """Refuse, before any work, a file that cannot be written (and leave nothing behind)."""
    name = quote(path, QUOTE_PATH_CHARS)
    if not path:
        raise ConfigError(field, "must name a file, got ''")
    p = Path(path)
    try:
        if p.is_dir():
            raise ConfigError(field, f"{name} is a folder; name a file in it")
        parent = p.absolute().parent
        if not parent.is_dir():
            raise ConfigError(field, f"cannot write {name}: {quote(str(parent), QUOTE_PATH_CHARS)} is not a folder")
        existed = p.exists()
        with p.open("ab"):
            pass
        if not existed:
            p.unlink()
    except OSError as e:  # a name too long, no permission, a read-only file system...
        raise ConfigError(field, f"cannot write {name}: {e.strerror or e}") from None


def _save_trace(trace, path: str) -> None:
    """Write ``trace`` to ``path`` whole or not at all: through a temporary file renamed into place (a
    regular file's place: a device such as /dev/null is written to directly)."""
    p = Path(path)
    tmp = p.with_name(f".{p.name}.partial")
    try:
        special = p.exists() and not stat.S_ISREG(p.stat().st_mode)
        if special:
            trace.save(p)
            return
        try:
            trace.save(tmp)
            os.replace(tmp, p)
        finally:
            if tmp.exists():
                tmp.unlink()  # the write failed or was interrupted
    except OSError as e:
        raise ConfigError("trace", f"cannot write {quote(path, QUOTE_PATH_CHARS)}: {e.strerror or e}") from None


def _emit(summary: dict, as_json: bool, human) -> None:
    """One JSON object, or the human summary."""
    if as_json:
        print(json.dumps(summary))
    else:
        human(summary)


def _planner_config(args: argparse.Namespace, name: str, robot_model: str = "disc"):
    """The bridge's config for planner ``name`` from --objective and its knobs (and, for a car, the
    motion-checking step its curves are checked at: ``episode.resolution_for``)."""
    from ompl_checkreset.episode import resolution_for
    from ompl_checkreset.planning import PlannerConfig

    knobs = {"objective": args.objective, "clearance_weight": args.clearance_weight,
             "clearance_scale": args.clearance_scale,
             "resolution": resolution_for(robot_model)}
    return PlannerConfig(planner=name, **{k: v for k, v in knobs.items() if v is not None})


def _cmd_run(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s: %(message)s", stream=sys.stderr)
    if args.rrd is not None:
        _check_output(args.rrd, "rrd")
    sc = _scenario(args)  # before OMPL is imported: bad input is refused sooner
    from ompl_checkreset.episode import run_episode
    from ompl_checkreset.planning import set_ompl_verbosity

    set_ompl_verbosity(args.verbose)
    fleet = args.robots is not None or sc.robots is not None
    if not fleet:
        for flag, given in (("no_share", args.no_share), ("comm_range", args.comm_range is not None),
                            ("no_baseline", args.no_baseline)):
            if given:
                raise ConfigError(flag, "is a fleet option: give --robots K (or a scenario with [[robots]])")
    _refuse_unused_planner(args)
    pconf = _planner_config(args, _default_planner(args.planning, sc.robot_model) if args.planner is None
                            else args.planner, sc.robot_model)
    cconf = _policy_config(args)
    if fleet:
        return _cmd_fleet(args, sc, pconf, cconf)
    if args.trace:
        _check_output(args.trace, "trace")
    quiet_stdout = _native_stdout_to_stderr() if args.verbose else contextlib.nullcontext()
    with quiet_stdout, _recording(args.rrd, f"{sc.name}-{sc.seed}", progress=args.progress) as rec:
        result = run_episode(sc, pconf, args.policy, policy_config=cconf, recording=rec,
                             observers=_progress_bar(args, f"{sc.name} seed {sc.seed}"))
        args.progress.finished = True
    if args.trace:
        _save_trace(result.trace, args.trace)
    _emit(result.summary(), args.json, _print_human)
    return 0


def _progress_bar(args: argparse.Namespace, label: str) -> list:
    """A progress bar of steps on stderr when it is a terminal (never with --json)."""
    if getattr(args, "json", False) or not sys.stderr.isatty():
        return []
    from ompl_checkreset.simulation import Progress

    return [Progress(label)]


def _refuse_unused_planner(args: argparse.Namespace) -> None:
    """A policy that never calls OMPL (the distance-propagation baseline) with --planner is a mistake."""
    from ompl_checkreset.policies import PLANNERLESS

    if args.policy in PLANNERLESS and args.planner is not None:
        raise ConfigError("planner", f"the {args.policy} policy plans without OMPL; leave out --planner")


@dataclass
class _Progress:
    """How far a command got: what the line of an interrupted one says."""

    recording: str | None = None  # the recording it opened
    finished: bool = False  # every episode ran to its end (the recording is complete)


@contextlib.contextmanager
def _recording(path: str | None, recording_id: str, prefixes: Sequence[str] = ("",),
               robots: int = 0, progress: _Progress | None = None) -> Iterator[object]:
    """A Rerun recording stream writing to ``path`` (``None`` when no path is given)."""
    if path is None:
        yield None
        return
    _check_output(path, "rrd")  # before Rerun, which would print its own warning as well
    from ompl_checkreset.recording import episode_blueprint, open_recording

    try:
        rec = open_recording(path, recording_id, episode_blueprint(prefixes, robots))
    except Exception as e:  # rerun raises its own error types for unwritable paths
        raise ConfigError("rrd", f"cannot write {quote(path, QUOTE_PATH_CHARS)}: {shorten(e)}") from None
    if progress is not None:
        progress.recording = path
    with rec:
        yield rec


def _cmd_replay(args: argparse.Namespace) -> int:
    from ompl_checkreset.trace import Trace

    _check_output(args.rrd, "rrd")
    trace = Trace.load(args.trace)  # checked whole before Rerun is imported
    from ompl_checkreset.recording import record_trace

    with _recording(args.rrd, f"replay-{trace.seed}", progress=args.progress) as rec:
        record_trace(trace, rec, label=f"seed {trace.seed}")
        args.progress.finished = True
    print(f"wrote {args.rrd} ({trace.steps} steps, {len(trace.checks)} checks)")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    _check_output(args.rrd, "rrd")
    from ompl_checkreset.episode import run_episode
    from ompl_checkreset.planning import planner_spec, set_ompl_verbosity

    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s: %(message)s", stream=sys.stderr)
    set_ompl_verbosity(args.verbose)
    names = [p.strip() for p in args.planners.split(",") if p.strip()]
    if not names:
        raise ConfigError("planners", "must name at least one planner, comma-separated")
    for name in names:
        if planner_spec(name).crashes:
            raise ConfigError("planners", f"{name} is known to crash the process in ompl 2.0.1; leave it out")
    if len(set(names)) != len(names):
        raise ConfigError("planners", "must not repeat a planner")
    sc = _scenario(args)
    cconf = _policy_config(args)
    quiet_stdout = _native_stdout_to_stderr() if args.verbose else contextlib.nullcontext()
    # The world's stream does not depend on planning: every planner meets the same obstacle motion.
    with quiet_stdout, _recording(args.rrd, f"compare-{sc.name}-{sc.seed}", names, progress=args.progress) as rec:
        results = [run_episode(sc, _planner_config(args, n, sc.robot_model), args.policy, policy_config=cconf,
                               recording=rec, recording_prefix=n, observers=_progress_bar(args, n))
                   for n in names]
        args.progress.finished = True
    for r in results:
        s = r.summary()
        if args.json:
            print(json.dumps(s))
        else:
            print(f"{r.planner:16s} {s['outcome']:10s} collisions {r.collisions}  checks {r.checks:3d}  "
                  f"path {r.path_length:7.1f}  planning {r.planning_time_s:.3f} s")
    return 0


_SCEN_FIELDS = {"robot_radius": "robot_radius", "obstacles": "obstacle_count", "obstacle_speed": "obstacle_speed",
                "max_steps": "max_steps"}


def _bench_scenarios(args: argparse.Namespace):
    """``--scenarios``, or with ``--scen`` one scenario per selected line of the ``.scen`` file."""
    from ompl_checkreset.bench import scen_scenarios

    given = {f: getattr(args, a) for a, f in _SCEN_FIELDS.items() if getattr(args, a) is not None}
    if not args.scen:
        for flag in ("scen_lines", "scen_buckets", *(a for a in _SCEN_FIELDS if getattr(args, a) is not None)):
            if getattr(args, flag) is not None:
                raise ConfigError(flag, "needs --scen FILE.scen (--scenarios take their values from the scenario)")
        return args.scenarios
    return scen_scenarios(args.scen, args.scen_lines, args.scen_buckets, given)


def _cmd_bench(args: argparse.Namespace) -> int:
    from ompl_checkreset.bench import sweep

    try:
        planners = _default_planner() if args.planners is None else args.planners
        scenarios = _bench_scenarios(args)
        rows = sweep(planners, args.policies, scenarios, args.seeds, out=args.out, jobs=args.jobs,
                     dask=args.dask, timeout_s=args.timeout, progress=not args.quiet)
    except KeyboardInterrupt:
        done = os.path.join(args.out, "results.csv")
        if os.path.exists(done):
            print(f"ompl-checkreset: interrupted; finished episodes are in {done}, "
                  "run the same command to resume", file=sys.stderr)
        else:
            print("ompl-checkreset: interrupted before any episode finished; nothing was written", file=sys.stderr)
        return 130
    bad = sum(r["status"] != "ok" for r in rows)
    with open(os.path.join(args.out, "summary.md")) as f:
        print(f.read(), end="")
    print(f"\n{len(rows)} episodes ({bad} crashed, timed out or failed) in {args.out}: results.csv, "
          "results.parquet, summary.md, plots/, ompl/*.log")
    return 0


def _cmd_planners() -> int:
    from ompl_checkreset.planning import DEFAULT_PLANNER, DEFAULT_SPACE_TIME_PLANNER, PLANNERS, default_planner

    for spec in PLANNERS.values():
        flags = [f for f, on in (("default", spec.name == DEFAULT_PLANNER),
                                 ("space-time default", spec.name == DEFAULT_SPACE_TIME_PLANNER),
                                 ("car default", spec.name == default_planner("xy", "car")),
                                 ("diff-drive default", spec.name == default_planner("xy", "diff-drive")
                                  and spec.name != DEFAULT_PLANNER),
                                 ("anytime", spec.anytime),
                                 ("threaded", spec.threaded), ("KNOWN TO CRASH", spec.crashes)) if on]
        print(f"{spec.name:16s} {spec.kind:9s} {spec.note}" + (f"  [{', '.join(flags)}]" if flags else ""))
    return 0


def _cmd_policies() -> int:
    from ompl_checkreset.policies import POLICIES

    for name, doc in POLICIES.items():
        print(f"{name:20s} {doc}")
    return 0


def _cmd_presets() -> int:
    for name, (_, doc) in PRESETS.items():
        print(f"{name:10s} {doc}")
    return 0


def _stop_at_first_sigint(signum, frame) -> None:
    """SIGINT: stop the command (KeyboardInterrupt), and ignore the ones after it, so that a second
    Ctrl-C cannot cut the recording the interrupted run is writing while it unwinds."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def _interrupted_step(error: BaseException | None) -> int | None:
    """The step the simulation had reached when ``error`` (or the one it happened in) unwound through it."""
    simulation = sys.modules.get("ompl_checkreset.simulation")
    while error is not None and simulation is not None:
        tb = error.__traceback__
        while tb is not None:
            sim = tb.tb_frame.f_locals.get("self")
            if isinstance(sim, simulation.Simulation):
                return int(sim.steps)
            tb = tb.tb_next
        error = error.__context__
    return None


def _was_interrupted(error: BaseException) -> bool:
    """Whether ``error`` happened while a KeyboardInterrupt unwound (e.g. writing the recording of a run
    stopped half-way through a step)."""
    seen = error.__context__
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            return True
        seen = seen.__context__
    return False


def _interrupted_line(args: argparse.Namespace, error: BaseException) -> str:
    step = _interrupted_step(error)
    parts = ["interrupted" + (f" at step {step}" if step is not None else "")]
    progress: _Progress = args.progress
    if progress.recording is not None:
        complete = "recording" if progress.finished and not isinstance(error, Exception) else "partial recording"
        parts.append(f"{complete} written to {shorten(progress.recording, QUOTE_PATH_CHARS)}")
    if getattr(args, "trace", None) and args.command == "run":
        parts.append("no trace written")
    return shorten("ompl-checkreset: " + "; ".join(parts), MAX_ERROR_LINE)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ompl-checkreset``; returns the exit code (2 for bad input, 130 when interrupted)."""
    args = _build_parser().parse_args(argv)
    args.progress = _Progress()
    previous = None
    if args.command in ("run", "replay", "compare"):
        try:
            previous = signal.signal(signal.SIGINT, _stop_at_first_sigint)
        except ValueError:  # not on the main thread: signals are not ours to handle
            previous = None
    try:
        if args.command == "run":
            return _cmd_run(args)
        if args.command == "replay":
            return _cmd_replay(args)
        if args.command == "compare":
            return _cmd_compare(args)
        if args.command == "bench":
            return _cmd_bench(args)
        if args.command == "planners":
            return _cmd_planners()
        if args.command == "policies":
            return _cmd_policies()
        return _cmd_presets()
    except ConfigError as e:
        print(shorten(f"ompl-checkreset: error: {e}", MAX_ERROR_LINE), file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader went away (`ompl-checkreset planners | head -1`): stop quietly, as command-line tools do.
        # Python flushes stdout at exit; point it at /dev/null so that flush cannot raise again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except KeyboardInterrupt as e:
        print(_interrupted_line(args, e), file=sys.stderr)
        return 130
    except Exception as e:
        if not _was_interrupted(e):
            raise
        print(_interrupted_line(args, e), file=sys.stderr)
        return 130
    finally:
        # Once interrupted, later Ctrl-Cs stay ignored until the process exits (one line, no traceback).
        if previous is not None and signal.getsignal(signal.SIGINT) is _stop_at_first_sigint:
            signal.signal(signal.SIGINT, previous)


if __name__ == "__main__":
    sys.exit(main())
