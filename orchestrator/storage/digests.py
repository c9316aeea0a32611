"""The SHA-256 of each file this process writes, computed from the bytes as they go out, not by reading the file
again: a results folder's marker lists them (:mod:`orchestrator.storage.manifest`), and a reader checks a file against it.

A digest is kept by the file's path together with what ``stat`` says of the file just after it was written (its
inode, size and modification time): a file changed or replaced since then is not the one that was hashed, and
:func:`known` says nothing of it. A file written by another process (a run's CSV, written by a worker) is recorded
here from the digest that process handed back (:func:`record`).
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO


@dataclass(frozen=True)
class Digest:
    """A file's size in bytes and its SHA-256 (hexadecimal)."""

    size: int
    sha256: str


#: path → (inode, size, mtime_ns, digest) of the files this process wrote and hashed
_WRITTEN: dict[str, tuple[int, int, int, Digest]] = {}
#: files hashed by reading them (nobody recorded them while writing): how many, for the tests
read_back = 0


class HashingWriter:
    """A binary stream's ``write``, hashing what it writes: ``with open(p, 'wb') as f: w = HashingWriter(f)``."""

    def __init__(self, stream: BinaryIO) -> None:
        self.stream = stream
        self.hash = hashlib.sha256()
        self.size = 0

    def write(self, data: bytes) -> int:
        self.hash.update(data)
        self.size += len(data)
        return self.stream.write(data)

    def digest(self) -> Digest:
        return Digest(self.size, self.hash.hexdigest())


def of_bytes(data: bytes) -> Digest:
    """The digest of ``data``."""
    return Digest(len(data), hashlib.sha256(data).hexdigest())


def record(path: Path, digest: Digest) -> None:
    """Remember ``digest`` for the file at ``path``, just written (by this process or by a worker that hashed it)."""
    try:
        status = os.lstat(path)
    except OSError:
        return
    if status.st_size == digest.size:
        _WRITTEN[os.path.abspath(path)] = (status.st_ino, status.st_size, status.st_mtime_ns, digest)


def known(path: Path) -> Digest | None:
    """The digest recorded when ``path`` was written, if the file there is still that file."""
    entry = _WRITTEN.get(os.path.abspath(path))
    if entry is None:
        return None
    try:
        status = os.lstat(path)
    except OSError:
        return None
    inode, size, mtime, digest = entry
    return digest if (status.st_ino, status.st_size, status.st_mtime_ns) == (inode, size, mtime) else None


def of_file(path: Path) -> Digest:
    """The digest of the file at ``path``, read whole (never through a symbolic link)."""
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    with os.fdopen(fd, "rb") as stream:
        digest = hashlib.file_digest(stream, "sha256")
        return Digest(os.fstat(stream.fileno()).st_size, digest.hexdigest())


def of_written(path: Path) -> Digest:
    """The digest recorded while ``path`` was written, or, for a file nobody recorded (an SSP package a library
    wrote, a network file), read now."""
    global read_back
    found = known(path)
    if found is not None:
        return found
    read_back += 1
    return of_file(path)


def forget(folder: Path) -> None:
    """Drop what is recorded of the files under ``folder`` (removed, or swapped out)."""
    prefix = os.path.abspath(folder) + os.sep
    for path in [p for p in _WRITTEN if p.startswith(prefix)]:
        del _WRITTEN[path]
