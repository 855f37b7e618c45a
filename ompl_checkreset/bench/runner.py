"""The sweep behind ``ompl-checkreset bench``: parse its lists, build the jobs, run them
(local worker processes or Dask), keep ``results.csv`` and write the reports.

Re-exported by :mod:`ompl_checkreset.bench`, which documents the whole.
"""

from __future__ import annotations

import itertools
import queue
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from ompl_checkreset.bench.report import summary_markdown, write_ompl_logs, write_plots
from ompl_checkreset.bench.table import ResultsFile, Row, key_of, make_row, write_parquet
from ompl_checkreset.bench.worker import Job, Worker, run_isolated
from ompl_checkreset.errors import ConfigError, quote
from ompl_checkreset.limits import MAX_SEEDS, MAX_TIMEOUT_S
from ompl_checkreset.scenario import PRESETS, Scenario, build_scenario

DEFAULT_TIMEOUT_S = 120.0


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``"0:100"`` (0 to 99), ``"3"``, ``"1,5,9"`` or a mix (``"0:10,42"``); at most
    ``MAX_SEEDS`` of them, each in ``[0, 2**63)`` (counted before the list is built)."""
    seeds: list[int] = []
    shown = quote(text)
    for part in text.split(","):
        part = part.strip()
        try:
            bounds = [int(v) for v in part.split(":")] if part else []
        except ValueError:
            bounds = []
        if part and (len(bounds) not in (1, 2) or (len(bounds) == 2 and bounds[1] <= bounds[0])):
            raise ConfigError("seeds", f"must be N, A:B (A to B-1, B > A) or a comma-separated list, got {shown}")
        if bounds and bounds[0] < 0:
            raise ConfigError("seeds", f"must be non-negative, got {shown}")
        if len(bounds) == 2 and bounds[1] - bounds[0] > MAX_SEEDS - len(seeds) or len(seeds) >= MAX_SEEDS:
            raise ConfigError("seeds", f"must be at most {MAX_SEEDS} seeds, got {shown}")
        seeds.extend(range(bounds[0], bounds[1]) if len(bounds) == 2 else bounds)
    if not seeds:
        raise ConfigError("seeds", f"must name at least one seed, got {shown}")
    if any(s >= 2**63 for s in seeds):
        raise ConfigError("seeds", f"must be below 2**63, got {shown}")
    if len(set(seeds)) != len(seeds):
        raise ConfigError("seeds", f"must not repeat a seed, got {shown}")
    return seeds


def parse_planners(names: str | Sequence[str]) -> list[str]:
    """Planner names; ``"all"`` is every geometric planner the registry knows (crashing ones included; the
    control planners, for a diff-drive robot only, by name)."""
    from ompl_checkreset.planning import PLANNERS

    items = [n.strip() for n in names.split(",")] if isinstance(names, str) else [str(n).strip() for n in names]
    items = [n for n in items if n]
    if items == ["all"]:
        return [n for n, s in PLANNERS.items() if s.kind == "geometric"]
    if not items:
        raise ConfigError("planners", "must name at least one planner, comma-separated, or 'all'")
    for n in items:
        if n not in PLANNERS:
            raise ConfigError("planners", f"must be 'all' or names from {', '.join(PLANNERS)}, got {n!r}")
    if len(set(items)) != len(items):
        raise ConfigError("planners", "must not repeat a planner")
    return items


def _names(field: str, values: str | Sequence[str], allowed: Iterable[str] | None = None) -> list[str]:
    items = [v.strip() for v in values.split(",")] if isinstance(values, str) else [str(v).strip() for v in values]
    items = [v for v in items if v]
    if not items:
        raise ConfigError(field, "must name at least one, comma-separated")
    if allowed is not None:
        allowed = list(allowed)
        for v in items:
            if v not in allowed:
                raise ConfigError(field, f"must be names from {', '.join(allowed)}, got {v!r}")
    if len(set(items)) != len(items):
        raise ConfigError(field, "must not repeat a name")
    return items


def resolve_scenario(spec: str) -> Scenario:
    """A sweep's scenario: a preset name, a TOML scenario file, or a map file
    (``.map``, ``.yaml``: the default preset on that map); built by :func:`build_scenario`."""
    if spec in PRESETS:
        return build_scenario(spec)
    if spec.endswith(".toml"):
        return build_scenario(scenario_file=spec)
    if spec.endswith((".map", ".yaml", ".yml")):
        return build_scenario(map_file=spec)
    raise ConfigError("scenarios", f"must be presets ({', '.join(PRESETS)}), .toml or map files (.map, .yaml), "
                      f"got {spec!r}")


def _scen_map_path(scen_file: str | Path, named: str) -> Path:
    """A ``.scen`` line's map: its map column beside the ``.scen`` file, else that file name there
    (as ``build_scenario`` looks for it)."""
    here = Path(scen_file).parent
    return next((p for p in (here / named, here / Path(named).name) if p.exists()), here / named)


def scen_scenarios(scen_file: str | Path, lines: str | None = None, buckets: str | None = None,
                   overrides: dict | None = None, base: str = "default") -> list[Scenario]:
    """One scenario per selected line of a Moving AI ``.scen`` file, on the map its map column names.

    ``lines``: line indices (0-based, as ``--seeds``: ``"0:20"``, ``"3,7"``); ``buckets``: every line of
    those buckets; neither: every line. Each scenario is the preset ``base`` on that map with the line's
    start, goal, optimal length and bucket, no moving obstacle unless ``overrides`` give
    ``obstacle_count``, then ``overrides``; it is named ``STEM.scen:LINE:bBUCKET``.
    """
    from ompl_checkreset import maps
    from ompl_checkreset.scenario import preset

    if lines is not None and buckets is not None:
        raise ConfigError("scen_lines", "give --scen-lines or --scen-buckets, not both")
    entries = maps.read_movingai_scen(scen_file)
    if not entries:
        raise ConfigError("scen", f"{quote(str(scen_file))} has no problems")
    if lines is not None:
        chosen = parse_seeds(lines)
        bad = [i for i in chosen if i >= len(entries)]
        if bad:
            raise ConfigError("scen_lines", f"must be lines in [0, {len(entries) - 1}], got {bad[0]}")
    elif buckets is not None:
        wanted = set(parse_seeds(buckets))
        chosen = [i for i, e in enumerate(entries) if e.bucket in wanted]
        if not chosen:
            have = sorted({e.bucket for e in entries})
            raise ConfigError("scen_buckets", f"no line of {quote(str(scen_file))} is in those buckets; it has "
                              f"buckets {have[0]} to {have[-1]}")
    else:
        chosen = list(range(len(entries)))
    grids: dict[str, maps.GridMap] = {}
    sc0 = preset(base)
    out = []
    stem = Path(scen_file).name
    for i in chosen:
        e = entries[i]
        if e.map not in grids:
            grids[e.map] = maps.load_map(_scen_map_path(scen_file, e.map))
        grid = grids[e.map]
        maps.select_scen(entries, i, grid.blocked)  # the line's size must be the map's
        start, goal = e.endpoints()
        changes = dict(static_map=grid.blocked, width=grid.width, height=grid.height, start=start, goal=goal,
                       name=f"{stem}:{i}:b{e.bucket}", optimal_length=e.optimal_length, bucket=e.bucket,
                       obstacle_count=0, robots=None)
        changes.update(overrides or {})
        out.append(sc0.replace(**changes))
    return out


def _setup_text(sc: Scenario) -> str:
    d = sc.to_dict()
    grid = d.pop("static_map", None)
    lines = [f"{k} = {v}" for k, v in d.items() if k != "seed"]
    if grid is not None:
        lines.append(f"static_map = {sc.width} x {sc.height}, {int(sc.blocked.sum())} blocked cells")
    return "\n".join(lines)


def _jobs(scenarios: dict[str, Scenario], policies: list[str], planners: list[str], seeds: list[int]) -> list[Job]:
    from ompl_checkreset.policies import PLANNERLESS

    jobs = []
    for spec, sc in scenarios.items():
        plain = {k: v for k, v in sc.to_dict().items() if v is not None}
        for policy in policies:
            for planner in (["none"] if policy in PLANNERLESS else planners):
                jobs.extend(Job(spec, planner, policy, seed, plain) for seed in seeds)
    return jobs


def _run_local(jobs: list[Job], n_jobs: int, timeout_s: float, emit: Callable[[Row], None]) -> None:
    """Run ``jobs`` on ``n_jobs`` worker processes; ``emit`` is called on this thread for each row."""
    todo: queue.Queue[Job] = queue.Queue()
    for j in jobs:
        todo.put(j)
    done: queue.Queue[Row | BaseException] = queue.Queue()
    stop = threading.Event()
    workers = [Worker() for _ in range(min(n_jobs, len(jobs)))]

    def serve(worker: Worker) -> None:
        try:
            while not stop.is_set():
                try:
                    job = todo.get_nowait()
                except queue.Empty:
                    return
                done.put(worker.run(job, timeout_s))
        except BaseException as e:  # handed to the main thread, which decides
            if not stop.is_set():
                done.put(e)

    threads = [threading.Thread(target=serve, args=(w,), daemon=True) for w in workers]
    for t in threads:
        t.start()
    try:
        for _ in range(len(jobs)):
            while True:
                try:
                    item = done.get(timeout=0.5)  # wakes up for Ctrl-C
                    break
                except queue.Empty:
                    continue
            if isinstance(item, BaseException):
                raise item
            emit(item)
    finally:
        stop.set()
        for w in workers:
            w.close()
        for t in threads:
            t.join(timeout=5)


def _run_dask(jobs: list[Job], address: str, timeout_s: float, emit: Callable[[Row], None]) -> None:
    """Run ``jobs`` as tasks on a ``dask.distributed`` cluster, each in a fresh worker process there."""
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise ConfigError("dask", "needs dask.distributed: pip install 'ompl-checkreset[bench]'") from None
    try:
        client = Client(address, timeout="20s")
    except OSError as e:
        raise ConfigError("dask", f"cannot reach a Dask scheduler at {address!r}: {e}") from None
    with client:
        futures = {client.submit(run_isolated, job, timeout_s, pure=False): job for job in jobs}
        try:
            for fut in as_completed(futures):
                job = futures[fut]
                try:
                    row = fut.result()
                except Exception as e:  # the task itself failed (not the episode): that job's row says so
                    row = make_row(job.key, "error", error=f"dask task failed: {type(e).__name__}: {e}")
                emit(row)
        finally:
            client.cancel(list(futures))


def sweep(
    planners: str | Sequence[str] = ("RRTConnect",),
    policies: str | Sequence[str] = ("check-and-reset",),
    scenarios: str | Scenario | Sequence[str | Scenario] = ("paper",),
    seeds: str | Iterable[int] = range(20),
    *,
    out: str | Path | None = None,
    jobs: int = 1,
    dask: str | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    progress: bool = False,
) -> list[Row]:
    """Run every combination, one isolated episode each; return the rows in job order.

    Args:
        planners: names, comma-separated or a list; ``"all"`` for the whole registry.
        policies: policy names (a policy that plans without OMPL runs once per
            scenario and seed, with planner ``none``).
        scenarios: preset names, ``.toml`` or map files (each row's ``scenario``
            is the text given), or ``Scenario`` objects (keyed by their name).
        seeds: a list, or text such as ``"0:100"``.
        out: folder for ``results.csv`` (appended as rows finish; finished
            rows are skipped on a second call), ``results.parquet``,
            ``summary.md``, ``plots/`` and ``ompl/``. ``None``: no files.
        jobs: local worker processes (ignored with ``dask``).
        dask: address of a ``dask.distributed`` scheduler to run on instead.
        timeout_s: wall-clock limit per episode; past it the row is ``timeout``.
        progress: show a progress bar on stderr.

    Returns:
        one row per requested episode (columns :data:`.table.COLUMNS`), finished
        earlier or now. Ctrl-C raises ``KeyboardInterrupt`` after every
        finished row has been written.
    """
    from ompl_checkreset.policies import POLICIES

    planner_names = parse_planners(planners)
    policy_names = _names("policies", policies, POLICIES)
    if isinstance(seeds, str):
        seed_list = parse_seeds(seeds)
    else:
        # At most one seed past the limit is taken, so range(10**12) is refused without being joined.
        taken = list(itertools.islice(seeds, MAX_SEEDS + 1))
        if len(taken) > MAX_SEEDS:
            raise ConfigError("seeds", f"must be at most {MAX_SEEDS} seeds, got more")
        seed_list = parse_seeds(",".join(str(int(s)) for s in taken))
    if isinstance(scenarios, Scenario):
        scenarios = [scenarios]
    if not isinstance(scenarios, str) and any(isinstance(s, Scenario) for s in scenarios):
        # Scenario objects built in Python are keyed by their name.
        resolved = {}
        for s in scenarios:
            sc = s if isinstance(s, Scenario) else resolve_scenario(str(s))
            key = sc.name if isinstance(s, Scenario) else str(s)
            if key in resolved:
                raise ConfigError("scenarios", f"two scenarios are called {key!r}; give them different names")
            resolved[key] = sc
    else:
        resolved = {spec: resolve_scenario(spec) for spec in _names("scenarios", scenarios)}
    if not jobs >= 1:
        raise ConfigError("jobs", f"must be >= 1, got {jobs}")
    if not 0 < timeout_s <= MAX_TIMEOUT_S:
        raise ConfigError("timeout", f"must be > 0 and at most {MAX_TIMEOUT_S:g} seconds, got {timeout_s}")
    all_jobs = _jobs(resolved, policy_names, planner_names, seed_list)

    results = None
    have: dict[tuple, Row] = {}
    if out is not None:
        folder = Path(out)
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise ConfigError("out", f"cannot create {str(folder)!r}: {e.strerror or e}") from None
        results = ResultsFile(folder / "results.csv")
        have = {key_of(r): r for r in results.read()}
    todo = [j for j in all_jobs if j.key not in have]

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(all_jobs), initial=len(all_jobs) - len(todo), unit="ep", file=sys.stderr,
                   dynamic_ncols=True, desc="bench")
    failed = {"crashed": 0, "timeout": 0, "error": 0}

    def emit(row: Row) -> None:
        have[key_of(row)] = row
        if results is not None:
            results.append(row)
        if bar is not None:
            if row["status"] in failed:
                failed[row["status"]] += 1
                bar.set_postfix({k: v for k, v in failed.items() if v}, refresh=False)
            bar.update(1)

    try:
        if todo:
            if dask:
                _run_dask(todo, dask, timeout_s, emit)
            else:
                _run_local(todo, jobs, timeout_s, emit)
    finally:
        if bar is not None:
            bar.close()
    rows = [have[j.key] for j in all_jobs]
    if out is not None:
        write_reports(rows, Path(out), timeout_s=timeout_s,
                      setups={spec: _setup_text(sc) for spec, sc in resolved.items()})
    return rows


def write_reports(rows: list[Row], folder: Path, *, timeout_s: float = DEFAULT_TIMEOUT_S,
                  setups: dict[str, str] | None = None) -> list[Path]:
    """``summary.md``, ``plots/*.png``, ``ompl/*.log`` and ``results.parquet`` from ``rows``."""
    written = [folder / "summary.md"]
    written[0].write_text(summary_markdown(rows))
    written += write_plots(rows, folder / "plots")
    written += write_ompl_logs(rows, folder / "ompl", timeout_s=timeout_s, setups=setups)
    if write_parquet(rows, folder / "results.parquet"):
        written.append(folder / "results.parquet")
    else:
        print("ompl-checkreset: results.parquet not written: pyarrow is not installed "
              "(pip install 'ompl-checkreset[bench]'); results.csv has every row", file=sys.stderr)
    return written
