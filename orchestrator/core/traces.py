"""A run's recorded rows, kept so that its memory does not grow with its length: chunks of rows written to a file as
the run goes (column by column within a chunk, so that reading one signal back reads only its share of the file),
or kept in memory for the short runs of tests, exports and benchmarks."""

from __future__ import annotations

import array
import os
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

#: rows per chunk: 4,096 rows of a dozen signals are 400 kB in memory before they go to the file
CHUNK_ROWS = 4096


class TraceStore:
    """Rows of (time, signal 1, …, signal n) in the order they were added.

    ``add`` is the master's per-step call; ``close`` flushes the last chunk. ``column(j)`` gives column j (0 is the
    time) as one array; ``chunks()`` yields the rows chunk by chunk (for writing the CSV without the whole trace in
    memory). A store with a ``path`` pickles as the path (a worker process hands it back that way).
    """

    def __init__(self, columns: int, path: Path | None = None) -> None:
        self.columns = columns
        self.path = None if path is None else Path(path)
        self.rows = 0
        self._chunk_rows: list[int] = []  # rows of each flushed chunk
        self._memory: list[np.ndarray] = []  # flushed chunks (columns, rows), without a path
        # the rows not yet flushed, one after the other: an array of doubles, not a list of lists, so that a chunk
        # becomes a numpy block without converting each number (a list of lists cost a microsecond a row)
        self._pending = array.array("d")
        self._pending_rows = 0
        self._stream = open(self.path, "wb") if self.path is not None else None

    def add(self, row: Sequence[float]) -> None:
        """One row of ``columns`` numbers (time first)."""
        if len(row) != self.columns:
            raise ValueError(f"a row of {len(row)} numbers in a trace of {self.columns} columns")
        self._pending.extend(row)
        self._pending_rows += 1
        if self._pending_rows == CHUNK_ROWS:
            self._flush()

    def close(self) -> "TraceStore":
        self._flush()
        if self._stream is not None:
            self._stream.close()
            self._stream = None
        return self

    def _flush(self) -> None:
        if not self._pending_rows:
            return
        block = np.frombuffer(self._pending, dtype=np.float64).reshape(self._pending_rows, self.columns).T.copy()
        self._pending, self._pending_rows = array.array("d"), 0
        if self._stream is not None:
            # through the file object, not numpy's tofile: a full disk then raises OSError(ENOSPC), where tofile
            # says only "N requested and 0 written"
            self._stream.write(block.tobytes())
        else:
            self._memory.append(block)
        self._chunk_rows.append(block.shape[1])
        self.rows += block.shape[1]

    def column(self, j: int) -> np.ndarray:
        """Column j over every row (0: the time)."""
        if not 0 <= j < self.columns:
            raise IndexError(f"column {j} of a trace of {self.columns}")
        if self.path is None:
            parts = [block[j] for block in self._memory]
            return np.concatenate(parts) if parts else np.empty(0)
        column, done, offset = np.empty(self.rows), 0, 0
        with open(self.path, "rb") as stream:  # read, not mapped: only what is read stays in memory
            for rows in self._chunk_rows:
                stream.seek(8 * (offset + j * rows))
                column[done : done + rows] = np.fromfile(stream, dtype=np.float64, count=rows)
                done += rows
                offset += rows * self.columns
        return column

    def chunks(self) -> Iterator[np.ndarray]:
        """The rows, a chunk (rows, columns) at a time."""
        if self.path is None:
            for block in self._memory:
                yield block.T
            return
        with open(self.path, "rb") as stream:
            for rows in self._chunk_rows:
                yield np.fromfile(stream, dtype=np.float64, count=rows * self.columns).reshape(self.columns, rows).T

    def remove(self) -> None:
        """Delete the file (the trace is then empty)."""
        self.close()
        if self.path is not None:
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass
        self.rows, self._chunk_rows, self._memory = 0, [], []

    def __getstate__(self) -> dict:
        if self._pending_rows or self._stream is not None:
            raise ValueError("close the trace before handing it to another process")
        return {
            "columns": self.columns,
            "path": self.path,
            "rows": self.rows,
            "chunk_rows": self._chunk_rows,
            "memory": self._memory,
        }

    def __setstate__(self, state: dict) -> None:
        self.columns, self.path, self.rows = state["columns"], state["path"], state["rows"]
        self._chunk_rows, self._memory = state["chunk_rows"], state["memory"]
        self._pending, self._pending_rows, self._stream = array.array("d"), 0, None
