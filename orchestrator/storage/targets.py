"""What a results folder's target must be before anything is written: not inside the inputs, names the
filesystem takes, a parent that lets its owner move it, contents that are ours to replace, a tree that can move as
a whole."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from orchestrator.errors import InputError
from orchestrator.process import owners
from orchestrator.storage import manifest
from orchestrator.storage.locks import held, lock_path
from orchestrator.storage.mounts import UNION_FILESYSTEMS, filesystem_of, is_mount_point
from orchestrator.storage.names import resolved
from orchestrator.storage.side_folders import NAME_MAX, SIDE_FOLDER, SIDE_NAME_EXTRA


def _inputs_inside(target: Path, inputs: list[Path]) -> Path | None:
    for path in inputs:
        path = resolved(path)
        if path == target or target in path.parents:
            return path
    return None


def check_target(target: Path, kind: str = "run", inputs: list[Path] | tuple = (), contents: bool = True) -> None:
    """Refuse (InputError) a target that cannot become a results folder of ``kind`` ('run': replaced whole at the
    end; 'sweep': written in place), before anything runs: the root, a file, a system folder, a folder that cannot
    be written, a mount point, the working directory or a folder that holds it, a folder that holds one of
    ``inputs`` (the files the command reads), and (``contents``) a folder that holds anything but results of this
    program."""
    target = resolved(target)
    if target == Path(target.anchor):
        raise InputError(f"{target}: the root folder cannot hold results (choose another --out)")
    if str(target).startswith(("/proc/", "/sys/", "/dev/")):
        raise InputError(f"{target}: results cannot go under /{target.parts[1]} (a system folder)")
    try:
        str(target).encode("utf-8")
    except UnicodeEncodeError:
        raise InputError(
            f"{target}: a path that is not UTF-8 text; the FMUs are given paths inside it (the network "
            "file) as FMI strings, which are UTF-8, so choose another --out"
        ) from None
    _check_name_lengths(target)
    if target.is_symlink():  # what a link resolves to is the target: one left is a loop
        raise InputError(f"{target}: a loop of symbolic links (choose another --out)")
    if target.exists() and not target.is_dir():
        raise InputError(f"{target}: exists and is not a folder (choose another --out)")
    side = SIDE_FOLDER.fullmatch(target.name)
    if side:
        raise InputError(
            f"{target}: a name phri-cosim keeps for the {side['kind']} folder of "
            f"{target.parent / side['target']}; choose another --out"
        )
    cwd = resolved(Path.cwd())
    if cwd == target or target in cwd.parents:
        raise InputError(
            f"{target}: holds the working directory {cwd}; results replace their folder whole, so "
            "choose a folder outside it (e.g. --out results/NAME)"
        )
    found = _inputs_inside(target, list(inputs))
    if found is not None:
        raise InputError(
            f"{target}: holds {found}, an input of this command; results replace their folder whole, "
            "so keep inputs outside it or choose another --out"
        )
    if target.is_dir():
        if contents:
            _check_contents(target, kind)
            if kind == "run":
                _check_owner_may_move(target)
        if is_mount_point(target):
            raise InputError(
                f"{target}: is a mount point (a filesystem or a bind mount of its own), which no rename can replace; write "
                f"into a folder inside it instead (e.g. --out {target / 'results'})"
            )
    parent = target.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{target}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{target}: cannot write in {parent} (permission denied or a read-only file system)")


def _check_name_lengths(target: Path) -> None:
    longest = max(target.parts[1:], key=lambda part: len(os.fsencode(part)), default="")
    if len(os.fsencode(longest)) > NAME_MAX or len(os.fsencode(target.name)) > NAME_MAX - SIDE_NAME_EXTRA:
        limit = NAME_MAX if longest != target.name else NAME_MAX - SIDE_NAME_EXTRA
        raise InputError(
            f"{str(target)[:80]}...: the name {longest[:24]}... is longer than {limit} bytes (the "
            "filesystem's limit, less what the staging folder's name adds); choose a shorter --out"
        )
    if len(os.fsencode(str(target))) > 4000:
        raise InputError(f"{str(target)[:60]}...: a path longer than 4000 bytes; choose a shorter --out")


def _check_owner_may_move(target: Path) -> None:
    """In a sticky folder (/tmp) only a folder's owner, the sticky folder's owner or root may move it: the swap of
    another user's results there would fail after the whole run."""
    parent = target.parent.stat()
    if parent.st_mode & stat.S_ISVTX and os.geteuid() not in (0, parent.st_uid, target.stat().st_uid):
        raise InputError(
            f"{target}: belongs to another user and lies in a sticky folder ({target.parent}), where "
            "only its owner can move it, and results replace their folder; choose another --out"
        )


def _check_contents(target: Path, kind: str) -> None:
    found = manifest.read(target)
    if found is None:
        if any(target.iterdir()):
            raise InputError(
                f"{target}: exists, is not empty and holds no results of phri-cosim (no "
                f"{manifest.MARKERS[kind]}); results replace their folder whole, so choose a new or "
                "empty folder"
            )
        return
    if found.kind != kind:
        held_by, wanted = ("a sweep", "a run") if found.kind == "sweep" else ("a run", "a sweep")
        raise InputError(
            f"{target}: holds {held_by}'s results ({manifest.MARKERS[found.kind]}), which {wanted} "
            f"never replaces or writes into; choose another --out"
        )
    if kind == "run":
        strangers = manifest.foreign(target, found)
        if strangers:
            more = f" (and {len(strangers) - 1} more)" if len(strangers) > 1 else ""
            raise InputError(
                f"{target}: holds {strangers[0]}{more}, which phri-cosim did not write there; results "
                "replace their folder whole, so move it out or choose another --out"
            )


def check_tree(target: Path, owner: Path | None = None) -> None:
    """Refuse a target that lies in a folder a live command writes (its results or its staging folder), or that
    holds a live command's target (its lock file): called with the target's own lock held, so that of two commands
    that start at once on nested targets, at least one sees the other. ``owner``: an ancestor whose lock the caller
    holds on its behalf (a sweep, for its variants)."""
    target = resolved(target)
    owner = resolved(owner) if owner is not None else None
    for folder in target.parents:
        if folder == folder.parent:
            break
        side = SIDE_FOLDER.fullmatch(folder.name)
        if side:
            raise InputError(
                f"{target}: lies in {folder}, a folder where phri-cosim stages the results of "
                f"{folder.parent / side['target']}; choose another --out"
            )
        if folder == owner:
            continue
        holder = held(lock_path(folder))
        if holder is not None:
            raise InputError(
                f"{target}: lies in {folder}, the results folder of a command that writes it now "
                f"({holder}); wait for it to end or choose another --out"
            )
    if not target.is_dir():
        return
    # a folder of results (or an empty one) is walked whole; any other is refused by its contents anyway, and only
    # its top level is looked at, for a better message than that (a live run's target staged there)
    walk = os.walk(target) if manifest.read(target) is not None else [(str(target), [], os.listdir(target))]
    for root, folders, files in walk:
        for name in files:
            if name.startswith(".") and name.endswith(".lock"):
                holder = held(Path(root) / name)
                if holder is not None:
                    inner = Path(root) / name[1 : -len(".lock")]
                    raise InputError(
                        f"{target}: holds {inner}, the results folder of a command that writes it now "
                        f"({holder}); wait for it to end or choose another --out"
                    )


def check_movable(target: Path) -> None:
    """Under the target's lock, before the run: move an existing target aside and back, as the swap will. Some
    folders pass every other check and still cannot be renamed: a folder of an overlay filesystem's lower layer (a
    container image's) fails with EXDEV. Moved aside under the name of the two-rename swap's old folder, so that a
    crash in between leaves it where the next command puts it back. Only on the filesystems where a rename in
    one folder can fail so: elsewhere the target stays in place for its readers (a scenario reading its network)."""
    if not target.is_dir() or filesystem_of(target) not in UNION_FILESYSTEMS:
        return
    aside = target.parent / f".{target.name}.old-{os.getpid()}"
    owners.mark(target, target.name)  # a crash while it is aside: the next command knows it for this one's
    try:
        os.rename(target, aside)
    except OSError as error:
        owners.remove_record(target)
        if error.errno == errno.EXDEV:
            raise InputError(
                f"{target}: cannot be renamed (a folder of an overlay filesystem's lower layer, as in "
                "a container image), and results replace their folder by a rename; write them into a "
                "new folder"
            ) from None
        raise
    try:
        os.rename(aside, target)
        owners.remove_record(target)
    except OSError as error:
        raise InputError(
            f"{target}: a trial move could not be undone ({error.strerror}); the folder is in {aside}, "
            f"which the next command on {target} puts back"
        ) from None
