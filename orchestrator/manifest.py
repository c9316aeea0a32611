"""The marker of a folder this program wrote: which kind it is (a run's results, or a sweep's) and every entry it
wrote, so that a rerun replaces a folder only when nothing in it is anyone else's.

A run's folder holds ``.phri-cosim-results``, a sweep's ``.phri-cosim-sweep``: JSON, written last (after every
other file is on disk), listing each entry (relative path, size in bytes, ``null`` for a folder). A folder whose
marker lists its entries is complete by its own account; one without a marker is not this program's. Markers of
older versions are one line of text: their folders are recognised by what this program writes (its file types).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

RUN_MARKER = ".phri-cosim-results"
SWEEP_MARKER = ".phri-cosim-sweep"
MARKERS = {"run": RUN_MARKER, "sweep": SWEEP_MARKER}
FORMAT = 2
#: older versions marked a sweep's folder with the run marker's name and this text in it
LEGACY_SWEEP = "(a sweep, resumed in place)"
#: what older versions wrote in a run folder: files of these types, in the folder or in its subfolders
_RECOGNISED_SUFFIXES = (".csv", ".json", ".npz", ".png", ".html", ".ssp", ".fmu", ".trace", ".tmp")


@dataclass
class Manifest:
    """What a marker says."""

    kind: str  # 'run' or 'sweep'
    entries: dict[str, int | None] = field(default_factory=dict)  # relative path → size (None: a folder)
    legacy: bool = False  # an older version's one-line marker: no entries listed
    about: dict = field(default_factory=dict)  # the command and what it ran (shown to nobody, kept for the user)


def kind_of(folder: Path) -> str | None:
    """'run' or 'sweep' if ``folder`` holds that marker; None if it holds neither."""
    for kind, name in MARKERS.items():
        if (folder / name).is_file():
            return kind
    return None


def read(folder: Path) -> Manifest | None:
    """The marker of ``folder``, or None if it has none; an unreadable or older one is a legacy marker."""
    kind = kind_of(folder)
    if kind is None:
        return None
    try:
        text = (folder / MARKERS[kind]).read_text()
    except (OSError, UnicodeDecodeError):
        return Manifest(kind, legacy=True)
    try:
        content = json.loads(text)
    except ValueError:
        return Manifest("sweep" if kind == "run" and LEGACY_SWEEP in text else kind, legacy=True)
    if not isinstance(content, dict) or not isinstance(content.get("entries"), dict):
        return Manifest(kind, legacy=True)
    entries = {str(k): (v if isinstance(v, int) else None) for k, v in content["entries"].items()}
    return Manifest(kind, entries, False, {k: v for k, v in content.items() if k != "entries"})


def entries(folder: Path) -> dict[str, int | None]:
    """Every entry under ``folder`` but its markers, by relative path: a file's size, None for a folder (a symbolic
    link is an entry of its own, never followed)."""
    found: dict[str, int | None] = {}
    for root, folders, files in os.walk(folder):
        base = Path(root)
        for name in folders:
            path = base / name
            found[path.relative_to(folder).as_posix()] = None if not path.is_symlink() else -1
        for name in files:
            path = base / name
            relative = path.relative_to(folder).as_posix()
            if relative in MARKERS.values():
                continue
            found[relative] = path.lstat().st_size if not path.is_symlink() else -1
    return found


def foreign(folder: Path, manifest: Manifest) -> list[str]:
    """The entries of ``folder`` (a run's results) that this program did not write there: not in the marker's list,
    or, for an older marker, not of a type it writes. Sorted, shallowest first."""
    present = entries(folder)
    if manifest.legacy:
        unknown = [p for p, size in present.items()
                   if size == -1 or (size is not None and not p.endswith(_RECOGNISED_SUFFIXES))]  # fmt: skip
    else:
        unknown = [p for p, size in present.items() if p not in manifest.entries or size == -1]
    # an entry under a foreign folder is said by that folder
    unknown = [p for p in unknown if not any(p.startswith(other + "/") for other in unknown)]
    return sorted(unknown, key=lambda p: (p.count("/"), p))


def write(folder: Path, kind: str, about: dict) -> Path:
    """List ``folder``'s entries in its marker, after putting every file and folder in it on disk (fsync), and put
    the marker on disk too: once the marker is found, everything it lists is there."""
    listed = entries(folder)
    sync_tree(folder)
    return _write_marker(folder, kind, about, listed)


def write_sweep(folder: Path, about: dict, files: list[str]) -> Path:
    """A sweep's marker: the files the sweep wrote at its top (its table, its timing, its plots), each put on disk
    first. The variants' folders under ``variants/`` carry run markers of their own."""
    return _write_marker(folder, "sweep", about, {name: _sync_file(folder / name) for name in files})


def add(folder: Path, names: list[str]) -> Path:
    """Add files written into a finished results folder later (a container FMU beside its package) to its marker,
    each put on disk first; the caller holds the folder's lock."""
    found = read(folder)
    if found is None or found.legacy:
        raise ValueError(f"{folder}: no marker of this version to add to")
    listed = {**found.entries, **{name: _sync_file(folder / name) for name in names}}
    return _write_marker(folder, found.kind, found.about, listed)


def _write_marker(folder: Path, kind: str, about: dict, listed: dict[str, int | None]) -> Path:
    from .results import atomic_write

    content = {"phri-cosim": kind, "format": FORMAT, **about, "entries": dict(sorted(listed.items()))}
    path = atomic_write(folder / MARKERS[kind], json.dumps(content, indent=1) + "\n")
    sync_folder(folder)
    return path


def complete(folder: Path) -> bool:
    """Whether ``folder`` holds every entry its marker lists, each of the size listed (tests, and the recovery of
    an interrupted swap)."""
    manifest = read(folder)
    if manifest is None or manifest.legacy:
        return False
    for relative, size in manifest.entries.items():
        path = folder / relative
        try:
            stat = path.lstat()
        except OSError:
            return False
        if size is None and not path.is_dir() or size is not None and stat.st_size != size:
            return False
    return True


def sync_folder(folder: Path) -> None:
    """fsync a folder: the names in it (a rename, a new file) survive a power loss."""
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def sync_tree(folder: Path) -> None:
    """fsync every file and folder under ``folder`` (and itself), deepest first."""
    for root, folders, files in os.walk(folder, topdown=False):
        base = Path(root)
        for name in files:
            if not (base / name).is_symlink():
                _sync_file(base / name)
        sync_folder(base)


def _sync_file(path: Path) -> int:
    """fsync a file (never through a symbolic link); its size."""
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    try:
        os.fsync(fd)
        return os.fstat(fd).st_size
    finally:
        os.close(fd)
