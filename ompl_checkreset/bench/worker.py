"""Episodes in worker processes: a segfault or a hang costs only the episode that caused it.

A worker is a Python process running :func:`serve`: it reads one job per
line (JSON) on stdin and answers one row per line on its own copy of stdout;
fd 1 itself is pointed at stderr, so what OMPL's C++ code prints cannot
corrupt the protocol. The parent (:class:`Worker`) reads each answer with a
deadline: no answer in time means ``timeout`` (the worker is killed), end of
file means ``crashed`` (the worker died; its signal is named). A worker that
died is replaced before the next job.

A worker stopped from outside (SIGTERM, SIGHUP or SIGINT: the sweep was being
killed, not the episode failing) raises :class:`WorkerInterrupted` instead of
giving a ``crashed`` row, so a resumed sweep runs that episode again. A worker
whose supervisor died (killed with SIGKILL, say) exits on its own within
:data:`ORPHAN_POLL_S`.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, dataclass
from typing import Any

from ompl_checkreset.bench.table import Row, make_row

READY = "ready"
STARTUP_TIMEOUT_S = 120.0
ORPHAN_POLL_S = 0.5
# Signals that stop a worker from outside; no episode raises them itself.
OUTSIDE_SIGNALS = frozenset({signal.SIGTERM, signal.SIGHUP, signal.SIGINT})


class WorkerInterrupted(KeyboardInterrupt):
    """A worker was stopped by a signal from outside: the sweep is interrupted (as by Ctrl-C);
    the episode it was running has no row and runs again when the sweep resumes."""


@dataclass(frozen=True)
class Job:
    """One episode of a sweep. ``scenario`` is the scenario as plain values
    (``Scenario.to_dict()``), so a worker on another machine needs no files."""

    scenario_spec: str
    planner: str
    policy: str
    seed: int
    scenario: dict[str, Any]

    @property
    def key(self) -> tuple[str, str, str, int]:
        return (self.scenario_spec, self.planner, self.policy, self.seed)


def run_job(job: Job) -> Row:
    """Run ``job`` in this process (what a worker does for each line)."""
    from ompl_checkreset.episode import run_episode
    from ompl_checkreset.errors import ConfigError
    from ompl_checkreset.scenario import scenario_from_dict

    t0 = time.perf_counter()
    try:
        values = {k: v for k, v in job.scenario.items() if v is not None}
        sc = scenario_from_dict(values).replace(seed=job.seed)
        planner = None if job.planner == "none" else job.planner  # "none": a policy without OMPL
        # Isolated here, so planners known to crash are allowed: their rows say `crashed`.
        result = run_episode(sc, planner, job.policy, refuse_known_crashes=False)
    except ConfigError as e:
        return make_row(job.key, "error", error=str(e), elapsed_s=time.perf_counter() - t0)
    except Exception as e:  # any other failure of one episode is that episode's row, not the sweep's end
        return make_row(job.key, "error", error=f"{type(e).__name__}: {e}", elapsed_s=time.perf_counter() - t0)
    return make_row(job.key, "ok", summary=result.summary(), elapsed_s=time.perf_counter() - t0)


def _exit_when_orphaned(parent: int) -> None:
    """Exit this process once its supervisor is gone (re-parented), even mid-episode: an episode
    no one will read must not keep a core busy."""
    while os.getppid() == parent:
        time.sleep(ORPHAN_POLL_S)
    os._exit(0)


def serve() -> None:
    """The worker's main loop (stdin jobs, private-stdout rows)."""
    # Ctrl-C reaches the whole process group; the parent decides, workers carry on until killed.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_when_orphaned, args=(os.getppid(),), daemon=True).start()
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    import ompl_checkreset.episode  # noqa: F401  (import once, before saying ready)

    proto.write(READY + "\n")
    for line in sys.stdin:
        if not line.strip():
            continue
        job = Job(**json.loads(line))
        proto.write(json.dumps(run_job(job)) + "\n")


def _signal_text(returncode: int | None) -> str:
    if returncode is None:
        return "worker closed its output"
    if returncode < 0:
        try:
            return f"worker killed by {signal.Signals(-returncode).name}"
        except ValueError:
            return f"worker killed by signal {-returncode}"
    return f"worker exited with code {returncode}"


class Worker:
    """One worker process, restarted after a crash or a timeout."""

    def __init__(self) -> None:
        self._proc: subprocess.Popen | None = None
        self._buf = b""
        self._err = None

    def _start(self) -> None:
        # The worker's stderr goes to a file: its last line explains a crash.
        self._err = tempfile.TemporaryFile()  # noqa: SIM115  (closed in close())
        self._proc = subprocess.Popen(
            [sys.executable, "-c", "from ompl_checkreset.bench.worker import serve; serve()"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._err, bufsize=0,
        )
        self._buf = b""
        try:
            line = self._readline(time.monotonic() + STARTUP_TIMEOUT_S)
        except TimeoutError:
            line = f"nothing within {STARTUP_TIMEOUT_S:g} s"
        if line != READY:
            why = _signal_text(self._proc.poll()) if line is None else f"said {line!r}"
            self.close()
            raise RuntimeError(f"bench worker did not start ({why}): {self._stderr_tail()}")

    def _readline(self, deadline: float) -> str | None:
        """One line from the worker, ``None`` at end of file; raises TimeoutError past ``deadline``."""
        fd = self._proc.stdout.fileno()
        while b"\n" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            ready, _, _ = select.select([fd], [], [], left)
            if not ready:
                raise TimeoutError
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                return None
            self._buf += chunk
        line, self._buf = self._buf.split(b"\n", 1)
        return line.decode()

    def _stderr_tail(self) -> str:
        if self._err is None:
            return ""
        self._err.seek(0)
        lines = [ln for ln in self._err.read().decode(errors="replace").splitlines() if ln.strip()]
        return lines[-1][:300] if lines else ""

    def run(self, job: Job, timeout_s: float) -> Row:
        """The row of ``job``: the worker's answer, or a ``crashed``/``timeout`` row."""
        if self._proc is None or self._proc.poll() is not None:
            self._start()
        t0 = time.monotonic()
        try:
            self._proc.stdin.write((json.dumps(asdict(job)) + "\n").encode())
            line = self._readline(t0 + timeout_s)
        except TimeoutError:
            self.close()
            return make_row(job.key, "timeout", error=f"no result within {timeout_s:g} s",
                            elapsed_s=time.monotonic() - t0)
        except BrokenPipeError:
            line = None
        if line is None:
            self._proc.wait()
            why = _signal_text(self._proc.returncode)
            if self._proc.returncode is not None and -self._proc.returncode in OUTSIDE_SIGNALS:
                self.close()
                raise WorkerInterrupted(why)
            tail = self._stderr_tail()
            self.close()
            return make_row(job.key, "crashed", error=why + (f"; last output: {tail}" if tail else ""),
                            elapsed_s=time.monotonic() - t0)
        return json.loads(line)

    def close(self) -> None:
        if self._proc is not None:
            if self._proc.poll() is None:
                self._proc.kill()
            self._proc.wait()
            for pipe in (self._proc.stdin, self._proc.stdout):
                if pipe is not None:
                    pipe.close()
            self._proc = None
        if self._err is not None:
            self._err.close()
            self._err = None


def run_isolated(job: Job, timeout_s: float) -> Row:
    """Run one job in a fresh worker process (what a Dask task does)."""
    worker = Worker()
    try:
        return worker.run(job, timeout_s)
    finally:
        worker.close()

