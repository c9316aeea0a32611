"""The marker of a folder this program wrote: which kind it is (a run's results, or a sweep's) and every entry it
wrote, so that a rerun replaces a folder only when nothing in it is anyone else's.

A run's folder holds ``.phri-cosim-results``, a sweep's ``.phri-cosim-sweep``: JSON, written last (after every
other file is on disk), listing each entry (relative path → ``{"size": bytes, "sha256": hex}``, ``null`` for a
folder; the digests computed as the files were written, :mod:`orchestrator.storage.digests`) and the ``run`` id of the
command that wrote it. A folder whose marker lists its entries is complete by its own account; one without a marker
is not this program's. A reader checks the files it uses against the list (:func:`verify`): a file changed after
the run is an error, never a silent number. Format 2 listed sizes only; markers of older versions are one line of
text: their folders are recognised by what this program writes (its file types).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from orchestrator.errors import InputError

#: the record of the command that made a side folder: never an entry of the listing
from orchestrator.process.owners import OWNER_RECORD
from orchestrator.storage import digests

RUN_MARKER = ".phri-cosim-results"
SWEEP_MARKER = ".phri-cosim-sweep"
MARKERS = {"run": RUN_MARKER, "sweep": SWEEP_MARKER}
FORMAT = 3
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
    hashes: dict[str, str] = field(default_factory=dict)  # relative path → SHA-256 (format 3; none in format 2)

    @property
    def run(self) -> str | None:
        """The id of the command that wrote the folder (a new one for every run), or None (an older marker)."""
        value = self.about.get("run")
        return value if isinstance(value, str) else None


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
    entries: dict[str, int | None] = {}
    hashes: dict[str, str] = {}
    for name, value in content["entries"].items():
        if isinstance(value, dict):  # format 3: size and SHA-256
            size, sha = value.get("size"), value.get("sha256")
            entries[str(name)] = size if isinstance(size, int) and not isinstance(size, bool) else -2
            if isinstance(sha, str):
                hashes[str(name)] = sha
        else:  # format 2: the size; a folder's null
            entries[str(name)] = value if isinstance(value, int) and not isinstance(value, bool) else None
    return Manifest(kind, entries, False, {k: v for k, v in content.items() if k != "entries"}, hashes)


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
            if relative in MARKERS.values() or relative == OWNER_RECORD:
                continue
            found[relative] = path.lstat().st_size if not path.is_symlink() else -1
    return found


def foreign(folder: Path, manifest: Manifest) -> list[str]:
    """The entries of ``folder`` (a run's results) that this program did not write there: not in the marker's list,
    or, for an older marker, not of a type it writes. Sorted, shallowest first."""
    present = entries(folder)
    if manifest.legacy:
        unknown = [
            p
            for p, size in present.items()
            if size == -1 or (size is not None and not p.endswith(_RECOGNISED_SUFFIXES))
        ]
    else:
        unknown = [p for p, size in present.items() if p not in manifest.entries or size == -1]
    # an entry under a foreign folder is said by that folder
    unknown = [p for p in unknown if not any(p.startswith(other + "/") for other in unknown)]
    return sorted(unknown, key=lambda p: (p.count("/"), p))


def write(folder: Path, kind: str, about: dict) -> Path:
    """List ``folder``'s entries in its marker, with each file's digest as it was written, after putting every file
    and folder in it on disk (fsync), and put the marker on disk too: once the marker is found, everything it lists
    is there."""
    listed = entries(folder)
    sync_tree(folder)
    return _write_marker(folder, kind, about, _listing(folder, listed))


def _listing(folder: Path, listed: dict[str, int | None]) -> dict[str, dict | None]:
    """Each file's size and SHA-256 (a folder's None, a symbolic link's size -1 without a digest)."""
    out: dict[str, dict | None] = {}
    for name, size in listed.items():
        if size is None:
            out[name] = None
        elif size == -1:
            out[name] = {"size": -1}
        else:
            digest = digests.of_written(folder / name)
            out[name] = {"size": digest.size, "sha256": digest.sha256}
    return out


def write_sweep(folder: Path, about: dict, files: list[str]) -> Path:
    """A sweep's marker: the files the sweep wrote at its top (its table, its timing, its plots), each put on disk
    first. The variants' folders under ``variants/`` carry run markers of their own."""
    for name in files:
        _sync_file(folder / name)
    return _write_marker(folder, "sweep", about, _listing(folder, {name: 0 for name in files}))


def add(folder: Path, names: list[str]) -> Path:
    """Add files written into a finished results folder later (a container FMU beside its package) to its marker,
    each put on disk first; the caller holds the folder's lock."""
    found = read(folder)
    if found is None or found.legacy:
        raise ValueError(f"{folder}: no marker of this version to add to")
    for name in names:
        _sync_file(folder / name)
    listed = {
        name: (
            None if size is None else {"size": size, **({"sha256": found.hashes[name]} if name in found.hashes else {})}
        )
        for name, size in found.entries.items()
    }
    listed.update(_listing(folder, {name: 0 for name in names}))
    return _write_marker(folder, found.kind, found.about, listed)


def _write_marker(folder: Path, kind: str, about: dict, listed: dict[str, dict | None]) -> Path:
    from orchestrator.storage.results import atomic_write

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


def problem(folder: Path, manifest: Manifest, name: str, data: bytes | None = None) -> str | None:
    """What differs between the entry ``name`` of ``folder`` and what its marker lists (None: nothing); ``data``:
    the file's bytes, already read by the caller (hashed instead of reading the file again)."""
    if name not in manifest.entries:
        return f"{name} is not among the files its run wrote"
    size = manifest.entries[name]
    path = folder / name
    try:
        found = path.lstat().st_size if data is None else len(data)
    except OSError:
        return f"{name} is missing (its run wrote it)"
    if size is not None and found != size:
        return f"{name} changed after the run ({found:,} bytes where its run wrote {size:,})"
    expected = manifest.hashes.get(name)
    if expected is None:
        return None  # a format-2 marker: sizes only
    try:
        sha = digests.of_bytes(data).sha256 if data is not None else digests.of_file(path).sha256
    except OSError as error:
        return f"{name} cannot be read ({error.strerror or error})"
    if sha != expected:
        return f"{name} changed after the run (its content is not what its run wrote: SHA-256 {sha[:12]}…, not {expected[:12]}…)"
    return None


def verify(folder: Path, manifest: Manifest, name: str, data: bytes | None = None) -> None:
    """:class:`InputError` if the entry ``name`` of ``folder`` is not what its marker lists."""
    found = problem(folder, manifest, name, data)
    if found is not None:
        raise InputError(f"{folder}: {found}; run it again, or open a copy that was not changed")


def verify_sizes(folder: Path, manifest: Manifest) -> None:
    """:class:`InputError` if an entry the marker lists is missing or of another size (a file cut short, a file
    removed): a check of every entry by ``stat`` alone, before the files a reader uses are hashed."""
    for name, size in manifest.entries.items():
        path = folder / name
        try:
            status = path.lstat()
        except OSError:
            raise InputError(f"{folder}: {name} is missing (its run wrote it); run it again") from None
        if size is None and not path.is_dir() or size is not None and size >= 0 and status.st_size != size:
            raise InputError(
                f"{folder}: {name} changed after the run ({status.st_size:,} bytes where its run wrote "
                f"{size:,}); run it again, or open a copy that was not changed"
            )


def changed_files(folder: Path, manifest: Manifest) -> list[str]:
    """The files of ``folder`` whose content differs from what its marker lists (each hashed), sorted."""
    return sorted(
        name
        for name, size in manifest.entries.items()
        if size is not None and size >= 0 and problem(folder, manifest, name) is not None
    )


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
