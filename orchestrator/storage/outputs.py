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
import shutil
import sys
import uuid
from pathlib import Path

from orchestrator.errors import InputError
from orchestrator.process import owners
from orchestrator.storage import digests, manifest
from orchestrator.storage.locks import FolderLock
from orchestrator.storage.names import inside, resolved
from orchestrator.storage.side_folders import (
    MACHINE_ERRORS,
    free_name,
    lock_making_parents,
    make_movable_folder,
    recover,
    remove_empty,
    remove_own,
)
from orchestrator.storage.targets import check_movable, check_target, check_tree  # noqa: F401 - the results folder's checks, named here too

#: every results folder holds this file: only such a folder (or an empty one) is ever replaced
MARKER = manifest.RUN_MARKER
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


class CommitError(Exception):
    """The swap at the end failed; the message says where the old and the new results are."""


def check_place(target: Path, kind: str, inputs: list[Path] | tuple = (), owner: Path | None = None) -> None:
    """:func:`check_target` with :func:`check_tree` before the contents are judged: a live command's folder inside
    the target is said as such, not as an entry phri-cosim did not write."""
    check_target(target, kind, inputs, contents=False)
    check_tree(target, owner)
    check_target(target, kind, inputs)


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
        made = lock_making_parents(self._lock, self.target)
        try:
            check_tree(self.target, self.owner)
            restored = recover(self.target)
            if restored:
                print(f"note: {self.target}: {restored}", file=sys.stderr)
                check_target(self.target, "run", self.inputs)
            check_movable(self.target)
            self.staging = self._staged = parent / f".{self.target.name}.staging-{os.getpid()}"
            remove_own(self.staging, self.target)
            make_movable_folder(self.staging, self.target)
        except OSError as error:
            self._lock.__exit__()
            remove_empty(made)
            if error.errno in MACHINE_ERRORS:
                raise
            raise InputError(f"{self.target}: cannot prepare the results folder ({error.strerror or error})") from None
        except BaseException:
            self._lock.__exit__()
            remove_empty(made)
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
        kept = free_name(target.with_name(f"{target.name}.previous-{os.getpid()}"))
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
        kept = free_name(self.target.with_name(f"{self.target.name}.kept-{os.getpid()}"))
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
            kept = free_name(target.with_name(f"{target.name}.previous-{os.getpid()}"))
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
        made = lock_making_parents(self._lock, self.target)
        try:
            check_tree(self.target)
            check_target(self.target, "sweep", self.inputs)
        except BaseException:
            self._lock.__exit__()
            remove_empty(made)
            raise
        self._made = made
        return self

    def __exit__(self, *exc) -> None:
        self._lock.__exit__()
        remove_empty(self._made)  # the folders made for a sweep that made nothing (no cluster reached)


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
