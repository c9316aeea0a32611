"""The folders a command keeps beside a target for a while (``.NAME.staging-PID``, ``.NAME.old-PID``): named, made
movable, found again by their owner record, removed or put back after a command that was killed."""

from __future__ import annotations

import errno
import os
import re
import shutil
from pathlib import Path

from orchestrator.errors import InputError
from orchestrator.process import owners
from orchestrator.storage import manifest
from orchestrator.storage.locks import FolderLock

#: the folders a command keeps beside its target while it writes: .<target>.staging-<pid>, .<target>.old-<pid>
#: the longest name a filesystem takes, and what the side folders add to the target's (".NAME.staging-PID.new")
NAME_MAX, SIDE_NAME_EXTRA = 255, 24
#: what a write can meet that says nothing of the input: a full disk, a quota reached, an I/O error
MACHINE_ERRORS = (errno.ENOSPC, errno.EDQUOT, errno.EIO)
SIDE_FOLDER = re.compile(r"\.(?P<target>.+)\.(?P<kind>staging|old)-(?P<pid>\d+)(?P<probe>\.new)?")


def free_name(path: Path) -> Path:
    """``path``, or ``path.1``, ``path.2``, ...: the first that names nothing yet."""
    candidate, n = path, 0
    while os.path.lexists(candidate):
        n += 1
        candidate = path.with_name(f"{path.name}.{n}")
    return candidate


def make_movable_folder(staging: Path, target: Path) -> None:
    """Make the staging folder under a name of its own, with this command's record in it, and rename it to
    ``staging``: where folders cannot be renamed at all (an overlay filesystem in a user namespace, as a rootless
    container's), the run is refused now, not after it (the swap is a rename)."""
    new = staging.with_name(staging.name + ".new")
    remove_own(new, target)
    new.mkdir()
    owners.write(new, target.name)
    try:
        os.rename(new, staging)
    except OSError as error:
        shutil.rmtree(new, ignore_errors=True)
        if error.errno == errno.EXDEV:
            raise InputError(
                f"{target}: folders cannot be renamed there (an overlay filesystem, as in a "
                "container), and results are swapped in by a rename; write them to another filesystem "
                "(a volume)"
            ) from None
        raise


def missing_folders(folder: Path) -> list[Path]:
    """``folder`` and those of its parents that do not exist yet, deepest first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing


def remove_empty(folders: list[Path]) -> None:
    """Remove the folders a refused command made on its way (deepest first), if they are still empty."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return


def side_folders(target: Path, kind: str) -> list[Path]:
    def ours(name: str) -> bool:  # '.run.old-1.old-7' is of the target 'run.old-1', not of 'run'
        side = SIDE_FOLDER.fullmatch(name)
        return side is not None and side["target"] == target.name and side["kind"] == kind

    return sorted(
        p
        for p in target.parent.glob(f".{glob_escape(target.name)}.{kind}-*")
        if ours(p.name) and p.is_dir() and not p.is_symlink()
    )


def glob_escape(name: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", name)


def left_behind(folder: Path, target: Path) -> bool:
    """A side folder of ``target`` whose record names the command its name gives, and that command is gone (or is
    this process, which holds the target's lock now)."""
    side = SIDE_FOLDER.fullmatch(folder.name)
    return side is not None and owners.left_behind(folder, target.name, int(side["pid"]))


def remove_own(folder: Path, target: Path) -> None:
    """Remove a side folder of this process's name before making it anew: only if this process or a command now
    gone made it; anyone else's (no record: a user's) is refused."""
    if not os.path.lexists(folder):
        return
    if folder.is_dir() and not folder.is_symlink() and left_behind(folder, target):
        shutil.rmtree(folder, ignore_errors=True)
        return
    raise InputError(
        f"{target}: {folder} is in the way of its staging folder and phri-cosim did not make it; move "
        "it or choose another --out"
    )


def recover(target: Path) -> str | None:
    """Under the target's lock: put back results a two-rename swap left aside (``.old-*``) when the target is
    missing, and remove the staging and old folders of commands that are gone. Only folders whose record names
    a command that is gone: a folder of such a name without a record (a user's), or a live command's, stays as it
    is. What was put back, or None."""
    restored = None
    olds = [p for p in side_folders(target, "old") if left_behind(p, target)]
    if olds and not target.exists():
        complete = [p for p in olds if manifest.complete(p)] or olds
        newest = max(complete, key=lambda p: p.stat().st_mtime_ns)
        os.rename(newest, target)
        manifest.sync_folder(target.parent)
        owners.remove_record(target)
        restored = f"put back the results a stopped command had moved aside ({newest.name})"
    for folder in side_folders(target, "old") + side_folders(target, "staging"):
        if left_behind(folder, target):
            shutil.rmtree(folder, ignore_errors=True)
    return restored


def lock_making_parents(lock: FolderLock, target: Path) -> list[Path]:
    """Take ``lock``, making the target's missing parent folders for its file; the folders made (removed again
    if the lock cannot be taken)."""
    made = missing_folders(target.parent)
    try:
        lock.__enter__()
    except OSError as error:
        remove_empty(made)
        if error.errno in MACHINE_ERRORS:  # the machine's state, not the input: a fault (exit 1), never bad input
            raise
        raise InputError(f"{target}: cannot take its lock ({error.strerror or error})") from None
    except BaseException:
        remove_empty(made)
        raise
    return made
