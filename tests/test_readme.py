"""The README's "Use" block runs as written, and its sample output is the first command's real output.

Every line of the block runs in a temporary folder that sees the checkout's
``examples/`` and ``tests/`` (so the files the lines name are the ones a
fresh checkout ships), in order (``replay run.npz`` reads what the line before
wrote). Episodes get a short ``--max-steps`` and sweeps one seed, so the whole
block takes about a minute; that makes it a ``slow`` test. The sample output
is checked in the default run.

``python tests/test_readme.py`` runs every line as written and prints its
wall and CPU time (what the README's "(about N s)" comments say).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
COMMAND = "ompl-checkreset"
# Added to the lines that run episodes, so the block runs in about a minute (the lines themselves say how
# long they take as written).
SHORT = {"run": ["--max-steps", "40"], "compare": ["--max-steps", "40"]}


def readme_block(heading: str, lang: str = "sh", text: str | None = None) -> str:
    """The first ``lang`` code block after the line ``heading``."""
    text = README.read_text() if text is None else text
    after = text.split(f"\n{heading}\n", 1)[1]
    m = re.search(rf"^```{lang}\n(.*?)^```", after, re.M | re.S)
    assert m, f"no ```{lang} block under {heading!r}"
    return m.group(1)


def use_entries(text: str | None = None) -> list[tuple[str, str]]:
    """(command, its comment) of each line of the "Use" block; a line that is only a comment continues
    the comment of the command above it."""
    out: list[tuple[str, str]] = []
    for line in readme_block("## Use", text=text).splitlines():
        code, _, comment = line.partition("#")
        if code.strip():
            out.append((code.strip(), comment.strip()))
        elif out and comment.strip():
            out[-1] = (out[-1][0], f"{out[-1][1]} {comment.strip()}")
    return out


def use_lines(text: str | None = None) -> list[str]:
    """The commands of the "Use" block, comments removed."""
    return [code for code, _ in use_entries(text)]


def argv(line: str) -> list[str]:
    """``line`` as an argument list; only ``ompl-checkreset`` commands, no shell syntax."""
    words = shlex.split(line)
    assert words[0] == COMMAND, f"not an {COMMAND} command: {line!r}"
    assert not set("|&;<>$`") & set(line), f"shell syntax in a README line: {line!r}"
    return words[1:]


def shortened(args: list[str]) -> list[str]:
    """``args`` with a short step limit (and one seed for ``bench``) unless they set one."""
    cmd = args[0]
    if cmd == "bench":
        i = args.index("--seeds") if "--seeds" in args else None
        args = [*args[:i], *args[i + 2 :]] if i is not None else list(args)
        return [*args, "--seeds", "0", "--quiet"]
    if cmd in SHORT and "--max-steps" not in args:
        return [*args, *SHORT[cmd]]
    return list(args)


def cli(args: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    return subprocess.run([sys.executable, "-m", "ompl_checkreset", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def checkout_view(tmp: Path) -> Path:
    """A folder where the files a fresh checkout ships are where the README's lines look for them."""
    for name in ("examples", "tests"):
        (tmp / name).symlink_to(REPO / name, target_is_directory=True)
    return tmp


def test_the_use_block_is_only_commands_of_the_cli():
    lines = use_lines()
    assert len(lines) >= 15
    for line in lines:
        argv(line)


def test_every_file_a_use_line_reads_is_shipped():
    written: set[str] = set()
    for line in use_lines():
        args = argv(line)
        if args[0] == "replay":
            assert args[1] in written, f"{line!r} replays a file no line before it writes"
        for flag, value in zip(args, args[1:], strict=False):
            if flag in ("--trace", "--rrd", "--out"):
                written.add(value)
            elif flag in ("--scenario", "--map", "--scen"):
                assert (REPO / value).is_file(), f"{line!r} reads {value}, which the checkout does not ship"


# Lines that take more than 10 s as written on the 2-core development machine (`python tests/test_readme.py`
# prints each line's time): their comment must say how long, "(about N s)" or "(about N min)".
LONG = ("compare --planners RRTConnect,RRTstar,PRM", "bench ")
SAYS_HOW_LONG = re.compile(r"\(about \d+ (s|min)\)")


def test_lines_that_take_long_say_so():
    entries = use_entries()
    for pattern in LONG:
        matching = [(code, comment) for code, comment in entries if pattern in code]
        assert matching, f"no README line has {pattern!r}: update LONG"
        for code, comment in matching:
            assert SAYS_HOW_LONG.search(comment), f"{code!r} takes over 10 s: its comment should say so"


@pytest.mark.slow
def test_every_use_line_runs(tmp_path):
    where = checkout_view(tmp_path)
    for line in use_lines():
        args = shortened(argv(line))
        done = cli(args, where)
        assert done.returncode == 0, f"{line!r} (run as {args}) failed:\n{done.stderr[-2000:]}"
        assert "Traceback" not in done.stderr, f"{line!r}:\n{done.stderr[-2000:]}"
    assert (where / "run.npz").is_file() and (where / "run.rrd").is_file()


# --- The sample output ----------------------------------------------------------------------------------

TIMED = re.compile(r"^(\s*planning time\s+)[\d.]+ s(\s+wall time\s+)[\d.]+ s$")


def first_command() -> list[str]:
    """The README's first command (the line after "# 1."): install, then ``.venv/bin/ompl-checkreset ...``."""
    lines = README.read_text().splitlines()
    line = lines[next(i for i, x in enumerate(lines) if x.startswith("# 1.")) + 1]
    run = line.split("&&")[-1].strip()
    words = shlex.split(run)
    assert words[0].endswith(COMMAND), run
    return words[1:]


def without_timings(text: str) -> list[str]:
    """Lines of an episode summary, the planning and wall times (the only timing-dependent numbers) masked."""
    return [TIMED.sub(r"\1<t> s\2<t> s", line.rstrip()) for line in text.strip().splitlines()]


def test_the_sample_output_is_what_the_first_command_prints(tmp_path):
    sample = readme_block("What the first command prints (seed 0 of the `default` preset):", lang="")
    done = cli(first_command(), tmp_path)
    assert done.returncode == 0, done.stderr
    assert without_timings(done.stdout) == without_timings(sample)
    # The masked line is there, in both.
    assert sum("<t>" in x for x in without_timings(sample)) == 1


if __name__ == "__main__":  # time every line as written
    import resource
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        where = checkout_view(Path(d))
        for line, comment in use_entries():
            t = time.perf_counter()
            cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
            done = cli(argv(line), where, timeout=3600)
            took = time.perf_counter() - t
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            used = after.ru_utime + after.ru_stime - cpu.ru_utime - cpu.ru_stime  # bench: its workers too
            note = "  <- over 10 s, not said" if took > 10 and not SAYS_HOW_LONG.search(comment) else ""
            print(f"{took:7.1f} s wall {used:7.1f} s cpu  rc {done.returncode}  {line}{note}", flush=True)
