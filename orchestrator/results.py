"""Result files: CSV traces and JSON metadata, each written to a temporary file and renamed into place, so that a
crash never leaves a file that looks complete but is not."""

from __future__ import annotations

import functools
import json
import os
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from .master import RunResult


def atomic_write(path: Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through ``path.tmp`` (fsynced, removed if the write is stopped) and an atomic
    rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as stream:
            stream.write(data.encode() if isinstance(data, str) else data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:  # a full disk, a signal: no half-written file left beside the results
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_csv(path: Path, result: RunResult) -> Path:
    """First column ``time``, then one column per recorded ``instance.variable``; repr-exact numbers. Written a
    chunk of rows at a time from the run's trace, through ``path.tmp`` and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as stream:
        stream.write(",".join(["time"] + result.names) + "\n")
        for rows in result.trace.chunks():
            stream.write("".join(",".join(map(repr, row)) + "\n" for row in rows.tolist()))
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, path)
    return path


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Column names and values of a CSV written by :func:`write_csv`; InputError for anything else."""
    from .errors import InputError

    try:
        with open(path) as stream:
            names = stream.readline().strip().split(",")
        values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: not a CSV trace written by the orchestrator ({str(error)[:120]})") from None
    if values.size and values.shape[1] != len(names):
        raise InputError(f"{path}: {len(names)} columns named, {values.shape[1]} in the rows")
    return names, values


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

