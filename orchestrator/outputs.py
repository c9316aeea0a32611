"""The results folder of a command: written in a staging folder beside it and swapped in at the end, under a lock.

A run never leaves a mix of two runs' files: everything goes into ``.<name>.staging-<pid>`` next to the target, and
only when the command is done (complete, or stopped by a fault and marked incomplete) is the staging folder swapped
with the target in one atomic exchange (Linux ``renameat2(RENAME_EXCHANGE)``; elsewhere two renames). A command that
dies before (SIGKILL, a full disk) leaves the target exactly as it was; its staging folder is removed then, or by the
next command in the same folder once its process is gone. ``.<name>.lock`` (kept, empty of meaning when unlocked)
holds an exclusive ``flock`` for the command's life: a second command on the same target is refused, naming the
first one's PID. Every file written goes through :meth:`OutputFolder.path`, which keeps it inside the folder.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import os
import shutil
from pathlib import Path

from .errors import InputError
from .names import inside, resolved

#: every results folder holds this file: only such a folder (or an empty one) is ever replaced
MARKER = ".phri-cosim-results"
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


class FolderLock:
    """An exclusive, non-blocking ``flock`` on ``.<name>.lock`` beside a folder, held by one command at a time; the
    system releases it when the process ends, however it ends. The lock file is removed when the lock is released
    (a stale one, left by a killed process, is taken over by the next run and removed by it)."""

    def __init__(self, target: Path) -> None:
        self.target = resolved(target)
        self.path = self.target.parent / f".{self.target.name}.lock"
        self._stream = None

    def __enter__(self) -> "FolderLock":
        self.target.parent.mkdir(parents=True, exist_ok=True)
        while True:
            stream = open(self.path, "a+")
            try:
                fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                stream.seek(0)
                holder = stream.read().strip() or "unknown"
                stream.close()
                raise InputError(f"{self.target}: another run writes there now (PID {holder}); wait for it to end "
                                 f"or choose another --out") from None  # fmt: skip
            # the holder before us may have removed the file between our open and our lock: then the lock we hold
            # is on a file nobody else can find, and the lock must be taken again on the one at the path
            try:
                same = os.path.samestat(os.fstat(stream.fileno()), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                break
            stream.close()
        stream.seek(0)
        stream.truncate()
        stream.write(f"{os.getpid()}\n")
        stream.flush()
        self._stream = stream
        return self

    def __exit__(self, *exc) -> None:
        if self._stream is not None:
            try:
                self.path.unlink()  # while still holding the lock: no one else can hold this file now
            except FileNotFoundError:
                pass
            fcntl.flock(self._stream, fcntl.LOCK_UN)
            self._stream.close()
            self._stream = None


class OutputFolder:
    """``with OutputFolder(target) as out: ... out.path("metrics.json") ... out.commit()``."""

    def __init__(self, target: Path) -> None:
        self.target = resolved(target)
        self.staging: Path | None = None
        self._staged: Path | None = None  # the staging folder, remembered after it is swapped in
        self._lock = FolderLock(self.target)
        self.committed = False

    # -- before anything is written ---------------------------------------------------------------------------

    @staticmethod
    def check(target: Path) -> None:
        """Refuse (InputError) a target that cannot become a results folder, before anything runs: a file, a system
        folder, a folder that cannot be written, and a folder that holds anything but results of this program
        (the swap would replace it whole: ``--out ~`` must not cost a home directory)."""
        target = resolved(target)
        if target == Path(target.anchor):
            raise InputError(f"{target}: the root folder cannot hold results (choose another --out)")
        if target.exists() and not target.is_dir():
            raise InputError(f"{target}: exists and is not a folder (choose another --out)")
        if target.is_dir() and not (target / MARKER).is_file() and any(target.iterdir()):
            raise InputError(f"{target}: exists, is not empty and holds no results of phri-cosim (no {MARKER}); "
                             "results replace their folder whole, so choose a new or empty folder")  # fmt: skip
        parent = target.parent
        while not parent.exists():
            parent = parent.parent
        if str(target).startswith(("/proc/", "/sys/", "/dev/")):
            raise InputError(f"{target}: results cannot go under /{target.parts[1]} (a system folder)")
        if not parent.is_dir():
            raise InputError(f"{target}: {parent} is not a folder")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise InputError(f"{target}: cannot write in {parent} (permission denied or a read-only file system)")

    def __enter__(self) -> "OutputFolder":
        self.check(self.target)
        parent = self.target.parent
        try:
            self._lock.__enter__()
            self._remove_stale(parent)
            self.staging = self._staged = parent / f".{self.target.name}.staging-{os.getpid()}"
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging.mkdir()
            (self.staging / MARKER).write_text("results of phri-cosim; this folder may be replaced by a rerun\n")
        except OSError as error:
            self._lock.__exit__()
            raise InputError(f"{self.target}: cannot prepare the results folder ({error.strerror or error})") from None
        return self

    def _remove_stale(self, parent: Path) -> None:
        """Staging folders of commands that died (SIGKILL) before swapping theirs in."""
        for folder in parent.glob(f".{self.target.name}.staging-*"):
            pid = folder.name.rsplit("-", 1)[-1]
            if pid.isdigit() and not _alive(int(pid)):
                shutil.rmtree(folder, ignore_errors=True)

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
        return str(self.target) + text[len(staging):] if self._staged and text.startswith(staging + "/") else text

    def commit(self) -> Path:
        """Swap the staging folder in as the target (the previous results go, whole)."""
        self.check(self.target)  # checked again at the last moment: only results (or nothing) are replaced
        staging, target = self.staging, self.target
        if target.exists():
            if not _exchange(staging, target):
                old = target.with_name(f".{target.name}.old-{os.getpid()}")
                os.replace(target, old)
                os.replace(staging, target)
                staging = old
            shutil.rmtree(staging, ignore_errors=True)
        else:
            os.replace(staging, target)
        self.committed = True
        self.staging = None
        return target

    def __exit__(self, *exc) -> None:
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)  # not committed: the target stays as it was
            self.staging = None
        self._lock.__exit__()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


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
