"""Who writes a results folder now: one lock per target, ``.<name>.lock`` beside it, and the probe that tells
whether a lock found anywhere (an ancestor's, a descendant's) is held by a command that is alive.

The lock file holds its owner: ``<pid> <start time> <host> <boot id>``. The start time (in clock ticks since boot,
from /proc) tells a live owner from a process that took its PID later; the boot id tells a lock left before a
reboot. Where ``flock`` works (local filesystems) it is the lock, and the system releases it however the process
ends. On a network filesystem ``flock`` is missing or holds on one host only; there the lock is the file itself,
created exclusively (``link``, atomic on NFS too), and a stale one (its owner gone on this host) is taken over.
"""

from __future__ import annotations

import errno
import fcntl
import os
import stat
import sys
import time
from pathlib import Path

from orchestrator.errors import InputError
from orchestrator.process.identity import Holder, parse_holder, process_start, this_process  # noqa: F401 - a lock's names too
from orchestrator.storage.mounts import filesystem_of, is_network_filesystem
from orchestrator.storage.names import resolved


def _read_holder(path: Path) -> Holder | None:
    try:
        return parse_holder(path.read_text(errors="replace")[:400])
    except OSError:
        return None


def lock_path(target: Path) -> Path:
    """The lock file of the results folder ``target``."""
    return target.parent / f".{target.name}.lock"


def held(lock: Path) -> Holder | None:
    """The live command that holds the lock file ``lock`` now, or None (no such file, or a stale one).

    The probe takes a shared ``flock`` for an instant: it fails only while an exclusive one is held, and it does not
    itself stop an owner from locking (one who meets it tries again, :class:`FolderLock`). Where ``flock`` does not
    work the file's owner is asked (alive on this host, or on another host: held)."""
    try:
        fd = os.open(lock, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return None
    try:
        if not _flock_mode(lock.parent):
            holder = _read_holder(lock)
            return holder if holder is not None and holder.alive() is not False else None
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _read_holder(lock) or Holder(0, None, "?", "")
        except OSError:  # flock does not work here after all: the owner it names
            holder = _read_holder(lock)
            return holder if holder is not None and holder.alive() is not False else None
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


_NOTED: set[str] = set()


def _flock_mode(folder: Path) -> bool:
    """Whether locks in ``folder`` are ``flock`` locks (a local filesystem), not exclusive files."""
    return not is_network_filesystem(folder) and str(resolved(folder)) not in _NO_FLOCK


_NO_FLOCK: set[str] = set()  # folders where flock failed in this process (ENOLCK, EOPNOTSUPP)


def quiet_notes() -> None:
    """No more notes from this process (a sweep's worker: the sweep has said it for the filesystem)."""
    global _QUIET
    _QUIET = True


_QUIET = False


def _note(folder: Path, text: str) -> None:
    """Say once per folder and process, on stderr, why the lock is an exclusive file there."""
    if not _QUIET and str(folder) not in _NOTED:
        _NOTED.add(str(folder))
        print(f"note: {folder}: {text}; the results folder's lock is an exclusive lock file instead", file=sys.stderr)


def _remove_if_empty(stream, path: Path) -> None:
    try:
        if os.fstat(stream.fileno()).st_size == 0 and os.path.samestat(os.fstat(stream.fileno()), os.stat(path)):
            path.unlink()
    except OSError:
        pass


class FolderLock:
    """The lock of one results folder, held by one command at a time: ``with FolderLock(target): ...``.

    The lock file goes when the lock is released; one left by a killed process is taken over (``flock``: the
    system released it; an exclusive file: its owner is gone on this host)."""

    #: a probe (:func:`held`) holds a shared flock for an instant: an owner meeting it tries this often
    PROBE_RETRIES = 100

    def __init__(self, target: Path) -> None:
        self.target = resolved(target)
        self.path = lock_path(self.target)
        self._stream = None
        self._exclusive_file = False

    def __enter__(self) -> "FolderLock":
        folder = self.target.parent
        folder.mkdir(parents=True, exist_ok=True)
        if not _flock_mode(folder):
            _note(folder, f"a {filesystem_of(folder) or 'network'} filesystem, where flock holds on one host only")
            self._take_exclusive_file()
            return self
        try:
            self._take_flock()
        except OSError as error:
            if error.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                raise
            _NO_FLOCK.add(str(resolved(folder)))
            _note(folder, f"flock does not work here ({error.strerror})")
            self._take_exclusive_file()
        return self

    def _take_flock(self) -> None:
        retries = 0
        while True:
            stream = self._open()
            try:
                fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(self.path)
                stream.close()
                if (holder is None or holder.alive() is False) and retries < self.PROBE_RETRIES:
                    retries += 1  # no live owner named: a probe's instant, or an owner between open and write
                    time.sleep(0.005)
                    continue
                raise InputError(
                    f"{self.target}: another run writes there now ({holder or 'PID unknown'}); wait "
                    "for it to end or choose another --out"
                ) from None
            except OSError:  # flock does not work here: the empty file just made is no lock, and must not look one
                _remove_if_empty(stream, self.path)
                stream.close()
                raise
            except BaseException:
                stream.close()
                raise
            # the holder before us may have removed the file between our open and our lock: then the lock we hold
            # is on a file nobody else can find, and the lock must be taken again on the one at the path
            try:
                same = os.path.samestat(os.fstat(stream.fileno()), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                break
            stream.close()
        try:
            stream.seek(0)
            stream.truncate()
            stream.write(this_process().line())
            stream.flush()
        except BaseException:  # a full disk: no lock, and no empty file that looks like one
            self._stream = stream
            self.__exit__()
            raise
        self._stream = stream

    def _open(self):
        """The lock file, made if missing, never through a symbolic link (whose target it would overwrite)."""
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        except OSError as error:
            if error.errno == errno.ELOOP:
                raise InputError(
                    f"{self.target}: its lock {self.path} is a symbolic link, not a lock file of "
                    "phri-cosim; remove it or choose another --out"
                ) from None
            raise
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise InputError(f"{self.target}: its lock {self.path} is not a file; remove it or choose another --out")
        return os.fdopen(fd, "r+")

    def _take_exclusive_file(self) -> None:
        """The lock as a file created exclusively: written whole under a private name, then linked to the lock's
        name (link fails if the name exists, atomically, on NFS too)."""
        me = this_process()
        private = self.path.with_name(f"{self.path.name}.{me.pid}-{me.started or 0}")
        private.write_text(me.line())
        try:
            for _ in range(3):
                try:
                    os.link(private, self.path)
                    self._exclusive_file = True
                    return
                except FileExistsError:
                    pass
                holder = _read_holder(self.path)
                if holder is not None and holder.alive() is False:
                    self._take_over(holder)
                    continue
                where = "" if holder is None or holder.alive() else (f"; if that run is gone, remove {self.path}")
                raise InputError(
                    f"{self.target}: another run writes there now ({holder or 'owner unknown'}){where}; "
                    "wait for it to end or choose another --out"
                )
            raise InputError(f"{self.target}: could not take the lock {self.path} (others keep taking it)")
        finally:
            private.unlink(missing_ok=True)

    def _take_over(self, stale: Holder) -> None:
        """Move a stale lock file aside, and put it back if it turns out to be another's fresh one."""
        aside = self.path.with_name(f"{self.path.name}.stale-{os.getpid()}")
        try:
            os.rename(self.path, aside)
        except FileNotFoundError:
            return  # another taker moved it first
        if _read_holder(aside) == stale:
            aside.unlink(missing_ok=True)
            return
        try:
            os.link(aside, self.path)  # someone else's, taken in between: theirs again
        except FileExistsError:
            pass
        aside.unlink(missing_ok=True)

    def __exit__(self, *exc) -> None:
        if self._stream is not None:
            try:
                self.path.unlink()  # while still holding the lock: no one else can hold this file now
            except FileNotFoundError:
                pass
            fcntl.flock(self._stream, fcntl.LOCK_UN)
            try:
                self._stream.close()
            except OSError:  # what a full disk kept from being written: there is nothing to keep
                pass
            self._stream = None
        elif self._exclusive_file:
            if _read_holder(self.path) == this_process():
                self.path.unlink(missing_ok=True)
            self._exclusive_file = False
