"""The traces of a fixed corpus of episodes stay identical through refactors (tests/trace_corpus.py)."""

from __future__ import annotations

import json

import pytest
from trace_corpus import HASH_FILE, corpus

_CORPUS = corpus()
_WANT = json.loads(HASH_FILE.read_text())


def test_every_corpus_entry_has_a_recorded_hash():
    assert sorted(_WANT) == sorted(_CORPUS)
    assert len(_CORPUS) >= 60


@pytest.mark.parametrize("name", sorted(_CORPUS))
def test_trace_is_unchanged(name):
    assert _CORPUS[name]() == _WANT[name], (
        f"{name}: the trace changed; if the change is meant, re-record with "
        "`python tests/trace_corpus.py --write` in its own commit and say why"
    )
