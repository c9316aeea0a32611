"""The trace store: rows in, the same rows out, by column and by chunk, in memory or through its file."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from orchestrator.core import traces
from orchestrator.core.traces import TraceStore


@pytest.mark.parametrize("on_disk", [False, True], ids=["memory", "file"])
def test_rows_come_back_whole_across_chunks(tmp_path, monkeypatch, on_disk):
    monkeypatch.setattr(traces, "CHUNK_ROWS", 7)  # several chunks and a last, partial one
    rows = np.random.default_rng(3).standard_normal((30, 4))
    store = TraceStore(4, tmp_path / "trace.bin" if on_disk else None)
    for row in rows:
        store.add([float(v) for v in row])
    store.close()
    assert store.rows == 30
    for j in range(4):
        np.testing.assert_array_equal(store.column(j), rows[:, j])
    np.testing.assert_array_equal(np.concatenate(list(store.chunks())), rows)
    if on_disk:
        again = pickle.loads(pickle.dumps(store))  # a worker hands it back as its path
        np.testing.assert_array_equal(again.column(2), rows[:, 2])


def test_a_row_of_the_wrong_length_is_refused():
    store = TraceStore(3)
    with pytest.raises(ValueError, match="a row of 2 numbers in a trace of 3 columns"):
        store.add([0.0, 1.0])


def test_an_open_trace_with_pending_rows_does_not_pickle():
    store = TraceStore(2)
    store.add([0.0, 1.0])
    with pytest.raises(ValueError, match="close the trace"):
        pickle.dumps(store)
