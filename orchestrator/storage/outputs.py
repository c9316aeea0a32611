"""The results folder of a command: written in a staging folder beside it and swapped in at the end, under a lock.

A run never leaves a mix of two runs' files, and never deletes what it did not write:

- Everything goes into ``.<name>.staging-<pid>`` next to the target. When the command is done (complete, or
  stopped by a fault and marked incomplete) every file is put on disk, the marker listing them is written last
  (:mod:`orchestrator.storage.manifest`), and the staging folder is swapped with the target in one atomic exchange
  (Linux ``renameat2(RENAME_EXCHANGE)``). Where the system has no exchange, two renames: the old results go to
  ``.<name>.old-<pid>`` first, and a command that dies between the two leaves them there, for the next command on
  the target to put back. A command that dies before (SIGKILL, a full disk) leaves the target as it was.
- A folder is replaced only if it is new, empty, or a run's results whose every entry its marker lists; it is
  refused (before anything runs) if it holds an input of the command, the working directory, or a sweep's
  results, or if it is a mount point (no rename can replace one).
- ``.<name>.lock`` beside the target is held for the command's life (:mod:`orchestrator.storage.locks`). After taking
  it, a command refuses a target inside a folder another live command writes (its results folder or its staging
  folder), and one that holds a live command's target: the lock covers the tree, so an outer swap never takes an
  inner run's files. Under the lock, staging folders of the target left by others are stale whatever their PID.
Every file written goes through :meth:`OutputFolder.path`, which keeps it inside the folder.
"""

from __future__ import annotations

import ctypes
import errno
import os
import re
import shutil
import stat
import sys
import uuid
from pathlib import Path

from orchestrator.errors import InputError
from orchestrator.process import owners
from orchestrator.storage import digests, manifest
from orchestrator.storage.locks import FolderLock, held, lock_path
from orchestrator.storage.mounts import UNION_FILESYSTEMS, filesystem_of, is_mount_point
from orchestrator.storage.names import inside, resolved

#: every results folder holds this file: only such a folder (or an empty one) is ever replaced
MARKER = manifest.RUN_MARKER
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2
#: the folders a command keeps beside its target while it writes: .<target>.staging-<pid>, .<target>.old-<pid>
_SIDE_FOLDER = re.compile(r"\.(?P<target>.+)\.(?P<kind>staging|old)-(?P<pid>\d+)(?P<probe>\.new)?")


class CommitError(Exception):
    """The swap at the end failed; the message says where the old and the new results are."""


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
    side = _SIDE_FOLDER.fullmatch(target.name)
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


#: what a write can meet that says nothing of the input: a full disk, a quota reached, an I/O error
_MACHINE_ERRORS = (errno.ENOSPC, errno.EDQUOT, errno.EIO)
#: the longest name a filesystem takes, and what the side folders add to the target's (".NAME.staging-PID.new")
_NAME_MAX, _SIDE_NAME_EXTRA = 255, 24


def _check_name_lengths(target: Path) -> None:
    longest = max(target.parts[1:], key=lambda part: len(os.fsencode(part)), default="")
    if len(os.fsencode(longest)) > _NAME_MAX or len(os.fsencode(target.name)) > _NAME_MAX - _SIDE_NAME_EXTRA:
        limit = _NAME_MAX if longest != target.name else _NAME_MAX - _SIDE_NAME_EXTRA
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
        side = _SIDE_FOLDER.fullmatch(folder.name)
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


def _free_name(path: Path) -> Path:
    """``path``, or ``path.1``, ``path.2``, ...: the first that names nothing yet."""
    candidate, n = path, 0
    while os.path.lexists(candidate):
        n += 1
        candidate = path.with_name(f"{path.name}.{n}")
    return candidate


def _make_movable_folder(staging: Path, target: Path) -> None:
    """Make the staging folder under a name of its own, with this command's record in it, and rename it to
    ``staging``: where folders cannot be renamed at all (an overlay filesystem in a user namespace, as a rootless
    container's), the run is refused now, not after it (the swap is a rename)."""
    new = staging.with_name(staging.name + ".new")
    _remove_own(new, target)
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


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and those of its parents that do not exist yet, deepest first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing


def _remove_empty(folders: list[Path]) -> None:
    """Remove the folders a refused command made on its way (deepest first), if they are still empty."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return


def _side_folders(target: Path, kind: str) -> list[Path]:
    def ours(name: str) -> bool:  # '.run.old-1.old-7' is of the target 'run.old-1', not of 'run'
        side = _SIDE_FOLDER.fullmatch(name)
        return side is not None and side["target"] == target.name and side["kind"] == kind

    return sorted(
        p
        for p in target.parent.glob(f".{glob_escape(target.name)}.{kind}-*")
        if ours(p.name) and p.is_dir() and not p.is_symlink()
    )


def glob_escape(name: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", name)


def _left_behind(folder: Path, target: Path) -> bool:
    """A side folder of ``target`` whose record names the command its name gives, and that command is gone (or is
    this process, which holds the target's lock now)."""
    side = _SIDE_FOLDER.fullmatch(folder.name)
    return side is not None and owners.left_behind(folder, target.name, int(side["pid"]))


def _remove_own(folder: Path, target: Path) -> None:
    """Remove a side folder of this process's name before making it anew: only if this process or a command now
    gone made it; anyone else's (no record: a user's) is refused."""
    if not os.path.lexists(folder):
        return
    if folder.is_dir() and not folder.is_symlink() and _left_behind(folder, target):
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
    olds = [p for p in _side_folders(target, "old") if _left_behind(p, target)]
    if olds and not target.exists():
        complete = [p for p in olds if manifest.complete(p)] or olds
        newest = max(complete, key=lambda p: p.stat().st_mtime_ns)
        os.rename(newest, target)
        manifest.sync_folder(target.parent)
        owners.remove_record(target)
        restored = f"put back the results a stopped command had moved aside ({newest.name})"
    for folder in _side_folders(target, "old") + _side_folders(target, "staging"):
        if _left_behind(folder, target):
            shutil.rmtree(folder, ignore_errors=True)
    return restored


def check_place(target: Path, kind: str, inputs: list[Path] | tuple = (), owner: Path | None = None) -> None:
    """:func:`check_target` with :func:`check_tree` before the contents are judged: a live command's folder inside
    the target is said as such, not as an entry phri-cosim did not write."""
    check_target(target, kind, inputs, contents=False)
    check_tree(target, owner)
    check_target(target, kind, inputs)


def _lock_making_parents(lock: FolderLock, target: Path) -> list[Path]:
    """Take ``lock``, making the target's missing parent folders for its file; the folders made (removed again
    if the lock cannot be taken)."""
    made = _missing_folders(target.parent)
    try:
        lock.__enter__()
    except OSError as error:
        _remove_empty(made)
        if error.errno in _MACHINE_ERRORS:  # the machine's state, not the input: a fault (exit 1), never bad input
            raise
        raise InputError(f"{target}: cannot take its lock ({error.strerror or error})") from None
    except BaseException:
        _remove_empty(made)
        raise
    return made


class SubFolder:
    """A folder inside an open :class:`OutputFolder` that a nested pipeline writes into (an export's training):
    part of the outer folder's results, swapped in with them; it has no lock or staging folder of its own."""

    def __init__(self, outer: OutputFolder | SubFolder, name: str) -> None:
        self.outer, self.name = outer, name
        self.target = outer.target / name
        self.staging = outer.path(name)
        self.staging.mkdir(parents=True, exist_ok=True)

    def path(self, name: str | Path) -> Path:
        return self.outer.path(Path(self.name) / name)

    def final(self, path: Path | str) -> str:
        return self.outer.final(path)

    def sub(self, name: str) -> SubFolder:
        return SubFolder(self, name)

    def commit(self) -> Path:
        return self.target  # the outer folder's commit swaps it in


class OutputFolder:
    """``with OutputFolder(target) as out: ... out.path("metrics.json") ... out.commit()``.

    ``inputs``: the files the command reads (refused inside the target); ``owner``: an ancestor whose lock the
    caller holds for this folder (a sweep, for its variants); ``about``: what the marker records of the command."""

    def __init__(
        self, target: Path, inputs: list[Path] | tuple = (), owner: Path | None = None, about: dict | None = None
    ) -> None:
        self.target = resolved(target)
        self.inputs = list(inputs)
        self.owner = owner
        # a new id for every command: a reader that kept the folder's listing knows when another run replaced it
        self.about = {**(about or {}), "run": uuid.uuid4().hex}
        self.staging: Path | None = None
        self._staged: Path | None = None  # the staging folder, remembered after it is swapped in
        self._lock = FolderLock(self.target)
        self.committed = False
        self._keep_staging = False

    @staticmethod
    def check(target: Path, inputs: list[Path] | tuple = ()) -> None:
        """Refuse (InputError) a target that cannot become a results folder, before anything runs
        (:func:`check_place`)."""
        check_place(target, "run", inputs)

    def __enter__(self) -> OutputFolder:
        check_place(self.target, "run", self.inputs, self.owner)  # before anything is made; again under the lock
        parent = self.target.parent
        made = _lock_making_parents(self._lock, self.target)
        try:
            check_tree(self.target, self.owner)
            restored = recover(self.target)
            if restored:
                print(f"note: {self.target}: {restored}", file=sys.stderr)
                check_target(self.target, "run", self.inputs)
            check_movable(self.target)
            self.staging = self._staged = parent / f".{self.target.name}.staging-{os.getpid()}"
            _remove_own(self.staging, self.target)
            _make_movable_folder(self.staging, self.target)
        except OSError as error:
            self._lock.__exit__()
            _remove_empty(made)
            if error.errno in _MACHINE_ERRORS:
                raise
            raise InputError(f"{self.target}: cannot prepare the results folder ({error.strerror or error})") from None
        except BaseException:
            self._lock.__exit__()
            _remove_empty(made)
            raise
        return self

    # -- writing ------------------------------------------------------------------------------------------------

    def path(self, name: str | Path) -> Path:
        """Where the file ``name`` (relative, inside the folder) is written now; its folder is created."""
        if self.staging is None:
            raise RuntimeError("the results folder is not open")
        try:
            target = inside(self.staging, name)
        except ValueError as error:
            raise InputError(f"{self.target}: refused to write {error}") from None
        target.parent.mkdir(parents=True, exist_ok=True)
        return target

    def final(self, path: Path | str) -> str:
        """A path under the staging folder, as it reads once the folder is swapped in."""
        text, staging = str(path), str(self._staged)
        return str(self.target) + text[len(staging) :] if self._staged and text.startswith(staging + "/") else text

    def sub(self, name: str) -> SubFolder:
        return SubFolder(self, name)

    def commit(self) -> Path:
        """Put the staging folder on disk with its marker, and swap it in as the target (the previous results go,
        whole); :class:`CommitError` says where everything is if the swap fails."""
        staging, target = self.staging, self.target
        manifest.write(staging, "run", self.about)  # every file on disk first: it may take a while
        try:
            check_target(target, "run", self.inputs)  # again at the last moment: only results (or nothing) go
        except InputError as problem:  # the target changed during the run: it stays, the new results go beside it
            raise CommitError(f"{problem}; the new results were kept in {self._keep_new()} instead") from None
        parent = target.parent
        previous = None  # where the previous results are once the new ones are in
        changed = self._previous_changed()  # before the swap: a crash after it must not lose them
        try:
            if changed is not None:
                self._set_aside(changed)
            if not target.exists():
                os.rename(staging, target)
                manifest.sync_folder(parent)
            else:
                owners.mark(target, target.name)  # the previous results, about to be a side folder of this command
                if _exchange(staging, target):
                    manifest.sync_folder(parent)
                    previous = staging
                else:
                    previous = self._swap_by_renames(staging, target)
        except OSError as error:  # the new results are kept, whole, beside the target
            owners.remove_record(target)  # the previous results stay where they are
            raise CommitError(
                f"{target}: the new results could not be moved in ({error.strerror or error}); "
                f"the previous results are as they were, the new ones in {self._keep_new()}"
            ) from None
        self.committed = True
        self.staging = None
        owners.remove_record(target)  # the staging folder's record: these are results now
        digests.forget(staging)
        if previous is not None:  # the swap is done: what follows only tidies up
            self._remove_previous(previous)
        return target

    def _previous_changed(self) -> str | None:
        """What of the previous results changed since their run (their marker's digests), or None."""
        found = manifest.read(self.target) if self.target.is_dir() else None
        if found is None or found.legacy or found.kind != "run":
            return None
        changed = manifest.changed_files(self.target, found)
        return None if not changed else changed[0] + (f" (and {len(changed) - 1} more)" if len(changed) > 1 else "")

    def _set_aside(self, changed: str) -> None:
        """Move previous results whose files changed since their run beside the target, under a name of the user's
        (never removed by a later command), before the new ones go in."""
        target = self.target
        kept = _free_name(target.with_name(f"{target.name}.previous-{os.getpid()}"))
        os.rename(target, kept)
        manifest.sync_folder(target.parent)
        print(
            f"note: {target}: {changed} of the previous results changed after their run; the previous results, "
            f"with it, are kept in {kept}",
            file=sys.stderr,
        )

    def _keep_new(self) -> Path:
        """Keep the staging folder (the new results, whole, with their marker) beside the target, under a name no
        folder has; where even that rename fails, in the staging folder. Where they are."""
        kept = _free_name(self.target.with_name(f"{self.target.name}.kept-{os.getpid()}"))
        try:
            owners.remove_record(self.staging)  # the user's now, kept under a name of theirs
            os.rename(self.staging, kept)
            manifest.sync_folder(self.target.parent)
        except OSError:
            self._keep_staging = True
            return self.staging
        self.staging = None
        return kept

    def _swap_by_renames(self, staging: Path, target: Path) -> Path:
        """The swap without an exchange: at every instant the old or the new folder is at the target's name, or
        the old one is at ``.<name>.old-<pid>``, where the next command on the target finds and restores it."""
        parent = target.parent
        old = parent / f".{target.name}.old-{os.getpid()}"
        os.rename(target, old)
        manifest.sync_folder(parent)
        try:
            os.rename(staging, target)
        except OSError as error:
            self._keep_staging = True  # the new results, whole: said where they are
            try:
                os.rename(old, target)
                manifest.sync_folder(parent)
                owners.remove_record(target)
            except OSError:
                raise CommitError(
                    f"{target}: the new results could not be moved in ({error.strerror}); they are in "
                    f"{staging}, and the previous ones in {old}, which the next run on {target} puts "
                    "back"
                ) from None
            raise CommitError(
                f"{target}: the new results could not be moved in ({error.strerror}); the previous "
                f"results are back in place, the new ones in {staging} (removed by the next run "
                "there)"
            ) from None
        manifest.sync_folder(parent)
        return old

    def _remove_previous(self, previous: Path) -> None:
        """Remove the previous results, swapped out: all of them, or none, kept beside the target instead, if
        something in them is not what their run wrote: a file not theirs that appeared after the last check (a
        file dropped in during the commit), or one whose content changed since (a note a user added)."""
        target = self.target
        found = manifest.read(previous)
        strangers = manifest.foreign(previous, found) if found is not None else sorted(manifest.entries(previous))
        changed = manifest.changed_files(previous, found) if found is not None and not found.legacy else []
        if strangers or changed:
            kept = _free_name(target.with_name(f"{target.name}.previous-{os.getpid()}"))
            owners.remove_record(previous)
            try:
                os.rename(previous, kept)
                manifest.sync_folder(target.parent)
            except OSError as error:
                kept = previous
                print(
                    f"note: {target}: the previous results could not be moved beside it ({error.strerror})",
                    file=sys.stderr,
                )
            what = (
                f"{strangers[0]} appeared in the previous results while the new ones went in"
                if strangers
                else f"{changed[0]}"
                + (f" (and {len(changed) - 1} more)" if len(changed) > 1 else "")
                + " of the previous results changed after their run"
            )
            print(f"note: {target}: {what}; the previous results, with it, are kept in {kept}", file=sys.stderr)
            return
        failed: list[str] = []
        shutil.rmtree(
            previous,
            onerror=lambda function, path, info: failed.append(
                f"{path}: {getattr(info[1], 'strerror', None) or info[1]}"
            ),
        )
        if failed:
            print(
                f"note: {target}: the previous results could not all be removed ({failed[0]}); what is left of "
                f"them is in {previous}",
                file=sys.stderr,
            )

    def __exit__(self, *exc) -> None:
        try:
            if self.staging is not None and not self._keep_staging:
                shutil.rmtree(self.staging, ignore_errors=True)  # not committed: the target stays as it was
            self.staging = None
        finally:
            self._lock.__exit__()


class SweepFolder:
    """The lock and the checks of a sweep's folder, which the sweep writes in place (it resumes): each variant
    through an :class:`OutputFolder` of its own, the sweep's table and plots by atomic renames."""

    def __init__(self, target: Path, inputs: list[Path] | tuple = ()) -> None:
        self.target = resolved(target)
        self.inputs = list(inputs)
        self._lock = FolderLock(self.target)

    def __enter__(self) -> SweepFolder:
        check_place(self.target, "sweep", self.inputs)
        made = _lock_making_parents(self._lock, self.target)
        try:
            check_tree(self.target)
            check_target(self.target, "sweep", self.inputs)
        except BaseException:
            self._lock.__exit__()
            _remove_empty(made)
            raise
        self._made = made
        return self

    def __exit__(self, *exc) -> None:
        self._lock.__exit__()
        _remove_empty(self._made)  # the folders made for a sweep that made nothing (no cluster reached)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two folders (renameat2 RENAME_EXCHANGE); False where the system cannot."""
    function = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if function is None:
        return False
    if function(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(a))
