"""Hostile input: every case of tests/data/hostile/ (written by its make_corpus.py) is refused with exit
code 2 and one short line on stderr, quickly and in little memory, by the CLI in a fresh process under
an address-space limit (issue 17). And Ctrl-C during a recorded run: exit 130, one line, a readable file.
"""

from __future__ import annotations

import json
import os
import re
import resource
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

from ompl_checkreset.limits import MAX_ERROR_LINE

# ~180 fresh interpreters (two at a time) and five interrupted episodes: about two minutes.
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parent.parent
CORPUS = REPO / "tests" / "data" / "hostile"
CASES = json.loads((CORPUS / "cases.json").read_text())

# Address space of each run (1 GiB). Importing rerun reserves a 1 GiB arena when it can and less when it
# cannot: at 1 GiB the reservation falls back and ~200 MB are left once numpy, OMPL and rerun are all
# imported (a refusal mostly needs none of them); at 1.5 to 1.75 GiB it succeeds and then shared
# libraries fail to load; at 2 GiB it succeeds with ~150 MB left, at 3 GiB with ~1.1 GB.
ADDRESS_SPACE = 2**30
MAX_RSS = 2**30  # bytes, peak resident memory of each run (measured: at most ~115 MB)
TIME_LIMIT_S = 15.0  # measured: at most ~2 s a case, two at a time on a loaded 2-core machine
HANG_S = 60.0  # past this the run is killed (a case that loops)
WORKERS = 2  # cases run two at a time (the file takes half as long)


@dataclass(frozen=True)
class Run:
    code: int
    stdout: str
    stderr: str
    seconds: float
    max_rss: int  # bytes


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTHONWARNINGS", None)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def run_cli(argv: list[str], cwd: Path, hang_s: float = HANG_S, limit: bool = True) -> Run:
    """The CLI in a fresh interpreter; its exit code, output, wall time and peak RSS (``wait4``)."""
    out_path, err_path = cwd / ".stdout", cwd / ".stderr"
    with out_path.open("wb") as out, err_path.open("wb") as err:
        t0 = time.monotonic()
        p = subprocess.Popen([sys.executable, "-m", "ompl_checkreset.cli", *argv], stdout=out, stderr=err,
                             stdin=subprocess.DEVNULL, cwd=cwd, env=_env(),
                             preexec_fn=_limit_memory if limit else None)
        while True:
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() - t0 > hang_s:
                p.kill()
                pid, status, usage = os.wait4(p.pid, 0)
                break
            time.sleep(0.02)
        seconds = time.monotonic() - t0
    p.returncode = os.waitstatus_to_exitcode(status)  # reaped here; Popen must not wait again
    return Run(p.returncode, out_path.read_text(errors="replace"), err_path.read_text(errors="replace"),
               seconds, usage.ru_maxrss * 1024)


def _expand(arg: str, tmp: Path) -> str:
    arg = arg.replace("{here}", str(CORPUS)).replace("{tmp}", str(tmp))
    return re.sub(r"\{repeat:(\d+):([^}]*)\}", lambda m: m.group(2) * int(m.group(1)), arg)


def run_case(case: dict, tmp: Path) -> Run:
    tmp.mkdir(parents=True, exist_ok=True)
    for name, size in case.get("sparse", {}).items():
        with (tmp / name).open("wb") as f:
            f.truncate(size)
    for name, target in case.get("links", {}).items():
        (tmp / name).symlink_to(target)
    for name, text in case.get("files", {}).items():
        (tmp / name).write_text(text)
    return run_cli([_expand(a, tmp) for a in case["argv"]], tmp)


@pytest.fixture(scope="module")
def corpus_runs(tmp_path_factory) -> dict[str, Run]:
    """Every case, run ``WORKERS`` at a time (the parametrized test reads its own)."""
    base = tmp_path_factory.mktemp("hostile")
    with ThreadPoolExecutor(WORKERS) as pool:
        futures = {c["name"]: pool.submit(run_case, c, base / f"case{i}") for i, c in enumerate(CASES)}
        return {name: f.result() for name, f in futures.items()}


def test_the_corpus_is_big_enough():
    assert len(CASES) >= 60
    assert len({c["name"] for c in CASES}) == len(CASES)


def refusal_problem(case: dict, run: Run) -> str | None:
    """What is wrong with ``run`` as the refusal of ``case`` (``None``: nothing)."""
    lines = run.stderr.splitlines()
    if "Traceback" in run.stderr:
        return f"a traceback: {run.stderr[-1500:]!r}"
    if run.code != 2:
        return f"exit code {run.code}; stderr: {run.stderr[-1000:]!r}"
    if len(lines) != 1:
        return f"{len(lines)} stderr lines: {run.stderr[:1000]!r}"
    if len(lines[0]) > MAX_ERROR_LINE:
        return f"a line of {len(lines[0])} characters: {lines[0][:400]!r}"
    if not re.match(r"ompl-checkreset( \w+)?: error: ", lines[0]) or case["word"] not in lines[0]:
        return f"no {case['word']!r} in {lines[0]!r}"
    if run.stdout:
        return f"stdout: {run.stdout[:300]!r}"
    if run.seconds >= TIME_LIMIT_S:
        return f"took {run.seconds:.1f} s"
    if run.max_rss >= MAX_RSS:
        return f"peak RSS {run.max_rss / 2**20:.0f} MB"
    return None


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_hostile_input_is_one_line_and_exit_2(case, corpus_runs):
    problem = refusal_problem(case, corpus_runs[case["name"]])
    assert problem is None, problem


def test_every_limit_is_in_the_docs():
    import ompl_checkreset.limits as limits

    text = (REPO / "docs" / "cli.md").read_text().split("## Limits", 1)[1]
    missing = [name for name in vars(limits) if name.isupper() and f"`{name}`" not in text]
    assert not missing, f"docs/cli.md's Limits section does not name {missing}"


def test_the_valid_trace_of_the_corpus_replays(tmp_path):
    # The trace files are this one with one thing wrong each: it must itself be good.
    run = run_cli(["replay", str(CORPUS / "trace_ok.npz"), "--rrd", str(tmp_path / "ok.rrd")], tmp_path)
    assert run.code == 0, run.stderr
    assert (tmp_path / "ok.rrd").stat().st_size > 0


# -- Ctrl-C during a recorded run ----------------------------------------------------------------


def rerun_verify(path: Path) -> subprocess.CompletedProcess | None:
    """``rerun rrd verify path`` with the venv's rerun CLI (``None`` when there is none)."""
    exe = Path(sys.executable).with_name("rerun")
    if not exe.exists():
        return None
    return subprocess.run([str(exe), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)


def interrupted_run(tmp: Path, after_s: float, argv: list[str] | None = None) -> tuple[Run, Path]:
    """``run --preset maze --seed 5 --rrd x.rrd`` sent SIGINT ``after_s`` seconds in, and at least 0.5 s after
    the recording was opened (on a loaded machine the imports alone can take 2 s), then a second one 0.1 s
    later (a second Ctrl-C while the recording is written must not matter)."""
    rrd = tmp / "x.rrd"
    # A 241 x 241 maze: its episode lasts far longer than the few seconds before the signal on any machine.
    argv = argv or ["run", "--preset", "maze", "--width", "241", "--height", "241", "--seed", "5", "--rrd", str(rrd)]
    out_path, err_path = tmp / ".stdout", tmp / ".stderr"
    with out_path.open("wb") as out, err_path.open("wb") as err:
        t0 = time.monotonic()
        p = subprocess.Popen([sys.executable, "-m", "ompl_checkreset.cli", *argv], stdout=out, stderr=err,
                             stdin=subprocess.DEVNULL, cwd=tmp, env=_env())
        # Opened: Rerun writes the blueprint at once (the CLI's own check that the file can be written
        # leaves an empty file for a moment).
        while not (rrd.exists() and rrd.stat().st_size) and p.poll() is None and time.monotonic() - t0 < HANG_S:
            time.sleep(0.02)
        time.sleep(max(after_s - (time.monotonic() - t0), 0.5))
        p.send_signal(signal.SIGINT)
        time.sleep(0.1)
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
        try:
            code = p.wait(timeout=120)
        except subprocess.TimeoutExpired:
            p.kill()
            code = p.wait()
        seconds = time.monotonic() - t0
    return Run(code, out_path.read_text(), err_path.read_text(), seconds, 0), rrd


@pytest.mark.parametrize("after_s", [2.0, 2.5, 3.0, 3.5, 4.0])
def test_ctrl_c_during_a_recorded_run(after_s, tmp_path):
    run, rrd = interrupted_run(tmp_path, after_s)
    lines = run.stderr.splitlines()
    assert run.code != 0, f"the episode ended before the signal ({after_s} s): make it longer"
    assert run.code == 130, run.stderr[-2000:]
    assert len(lines) == 1 and "Traceback" not in run.stderr, run.stderr[-2000:]
    assert lines[0].startswith("ompl-checkreset: interrupted"), lines[0]
    assert str(rrd) in lines[0] and "partial" in lines[0], lines[0]
    assert rrd.stat().st_size > 0
    verified = rerun_verify(rrd)
    if verified is not None:
        assert verified.returncode == 0, verified.stderr[-2000:]
    else:
        from rerun.chunk import RrdReader

        assert sum(c.num_rows for c in RrdReader(str(rrd)).stream() if c.entity_path == "/world/robot") > 0


# -- the interrupt line, in process ----------------------------------------------------------------


def _interrupting(error_after: type[Exception] | None):
    """A run_episode that is sent SIGINT, twice, the second while it unwinds (and, with ``error_after``,
    fails while unwinding, as a recording's write could)."""
    def run_episode(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)  # the CLI's handler raises KeyboardInterrupt in here
            raise AssertionError("no KeyboardInterrupt")
        finally:
            os.kill(os.getpid(), signal.SIGINT)  # ignored
            time.sleep(0.05)
            if error_after is not None:
                raise error_after("broken while unwinding")
    return run_episode


@pytest.mark.parametrize("error_after", [None, ValueError])
def test_an_interrupted_run_is_one_line_and_130(error_after, tmp_path, capsys, monkeypatch):
    import ompl_checkreset.episode as episode
    from ompl_checkreset.cli import main

    monkeypatch.setattr(episode, "run_episode", _interrupting(error_after))
    before = signal.getsignal(signal.SIGINT)
    code = main(["run", "--preset", "dense", "--width", "30", "--height", "30", "--obstacles", "5",
                 "--rrd", str(tmp_path / "x.rrd"), "--trace", str(tmp_path / "t.npz")])
    out, err = capsys.readouterr()
    assert code == 130 and out == ""
    assert err.splitlines() == [f"ompl-checkreset: interrupted; partial recording written to {tmp_path / 'x.rrd'}; "
                                "no trace written"]
    assert not (tmp_path / "t.npz").exists()
    assert (tmp_path / "x.rrd").stat().st_size > 0
    # Interrupted, main leaves later Ctrl-Cs ignored (the process is about to exit); put it back here.
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    signal.signal(signal.SIGINT, before)


def test_a_run_that_ends_puts_the_sigint_handler_back(tmp_path, capsys):
    from ompl_checkreset.cli import main

    before = signal.getsignal(signal.SIGINT)
    assert main(["run", "--preset", "dense", "--width", "30", "--height", "30", "--obstacles", "5", "--json"]) == 0
    assert signal.getsignal(signal.SIGINT) is before
