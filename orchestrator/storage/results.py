"""Result files: CSV traces and JSON metadata, each written to a temporary file and renamed into place, so that a
crash never leaves a file that looks complete but is not."""

from __future__ import annotations

import functools
import json
import math
import os
import platform
from importlib import metadata
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from orchestrator.storage import digests


class RunResult(Protocol):
    """What the CSV writer reads of a run (the engine's :class:`orchestrator.core.recording.RunResult`; named here
    by its shape, so that storage imports no engine)."""

    names: list[str]
    types: list[str]
    strings: list[str]
    items: dict[str, dict[int, str]]
    typed: bool
    trace: Any


def atomic_write(path: Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through ``path.tmp`` (fsynced, removed if the write is stopped) and an atomic
    rename; its digest is recorded (:mod:`orchestrator.storage.digests`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    data = data.encode() if isinstance(data, str) else data
    try:
        with open(tmp, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:  # a full disk, a signal: no half-written file left beside the results
        tmp.unlink(missing_ok=True)
        raise
    digests.record(path, digests.of_bytes(data))
    return path


def write_csv(path: Path, result: RunResult) -> digests.Digest:
    """First column ``time``, then one column per recorded ``instance.variable``; repr-exact numbers. A column keeps
    its FMI type: Integer and Enumeration as whole numbers, Boolean as 0 or 1, String quoted (RFC 4180). Written a
    chunk of rows at a time from the run's trace, through ``path.tmp`` and an atomic rename. Its digest, hashed
    as it was written (and recorded in this process)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    formats = [repr] + [_formatter(kind, result.strings) for kind in result.types] if result.typed else None
    try:
        with open(tmp, "wb") as stream:
            out = digests.HashingWriter(stream)
            out.write((",".join(["time"] + result.names) + "\n").encode())
            for rows in result.trace.chunks():
                if formats is None:  # a Real-only trace: every number as repr, without a call per value
                    text = "".join(",".join(map(repr, row)) + "\n" for row in rows.tolist())
                else:
                    text = "".join(",".join([f(v) for f, v in zip(formats, row)]) + "\n" for row in rows.tolist())
                out.write(text.encode())
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    digest = out.digest()
    digests.record(path, digest)
    return digest


def _formatter(kind: str, strings: list[str]):
    if kind == "Real":
        return repr
    if kind == "String":
        return lambda code: '"' + strings[int(code)].replace('"', '""') + '"'
    return lambda value: str(int(value))  # Integer, Enumeration, Boolean (0 or 1)


def column_types(result: RunResult) -> dict[str, Any]:
    """meta.json's account of the columns that are not Real: each one's FMI type, and an Enumeration's items."""
    types = {name: kind for name, kind in zip(result.names, result.types) if kind != "Real"}
    items = {name: {str(value): item for value, item in sorted(named.items())} for name, named in result.items.items()}
    return {"types": types, "enumerations": items} if types else {}


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Column names and values of a CSV written by :func:`write_csv` (a String column's values are NaN);
    InputError for anything else."""
    import csv

    from orchestrator.errors import InputError

    try:
        with open(path, newline="") as stream:
            names = next(csv.reader([stream.readline()]), [])
            # unquoted fields are numbers (float() each), quoted ones a String column's texts
            values = [
                [math.nan if isinstance(field, str) else field for field in row]
                for row in csv.reader(stream, quoting=csv.QUOTE_NONNUMERIC)
            ]
    except (OSError, ValueError, UnicodeDecodeError, csv.Error) as error:
        raise InputError(f"{path}: not a CSV trace written by the orchestrator ({str(error)[:120]})") from None
    if any(len(row) != len(names) for row in values):
        raise InputError(f"{path}: {len(names)} columns named, a row holds another number")
    return names, np.array(values, dtype=float).reshape(len(values), len(names))


def write_json(path: Path, content: Any) -> Path:
    return atomic_write(path, json.dumps(content, indent=2, sort_keys=False) + "\n")


@functools.cache
def _versions() -> tuple[tuple[str, str], ...]:
    found = {"python": platform.python_version()}
    for package in ("phri-cosim", "fmpy", "pythonfmu", "numpy", "scipy"):
        try:
            found[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            found[package] = "not installed"
    return tuple(found.items())


def versions() -> dict[str, str]:
    """Versions of what produced the results (no timestamps: the same run gives byte-identical files); looked up
    once per process (each lookup reads the installed packages' metadata)."""
    return dict(_versions())
