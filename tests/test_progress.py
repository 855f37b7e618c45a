"""The progress bar of long runs: on stderr through an observer, only for a terminal, never with --json."""

from __future__ import annotations

import argparse

import ompl_checkreset as ocr
from ompl_checkreset.cli import _progress_bar
from ompl_checkreset.simulation import Progress


class _Counting(Progress):
    def __init__(self):
        super().__init__("test")
        self.steps_seen: list[int] = []
        self.ended = False

    def on_step(self, sim):
        self.steps_seen.append(sim.steps)
        super().on_step(sim)

    def on_end(self, sim, error):
        self.ended = error is None
        super().on_end(sim, error)


def test_the_bar_sees_every_step_and_closes(capsys):
    bar = _Counting()
    result = ocr.run_episode(ocr.preset("dense", seed=1, max_steps=60), "RRTConnect", observers=[bar])
    assert bar.steps_seen == list(range(1, result.steps + 1))
    assert bar.ended
    assert "test" in capsys.readouterr().err  # tqdm drew on stderr, nothing on stdout


def test_no_bar_without_a_terminal_or_with_json(monkeypatch):
    monkeypatch.setattr("sys.stderr.isatty", lambda: True, raising=False)
    assert len(_progress_bar(argparse.Namespace(json=False), "x")) == 1
    assert _progress_bar(argparse.Namespace(json=True), "x") == []
    monkeypatch.setattr("sys.stderr.isatty", lambda: False, raising=False)
    assert _progress_bar(argparse.Namespace(json=False), "x") == []
