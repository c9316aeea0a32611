"""Who this process is, as a lock file or a folder's owner record writes it: PID, start time, host and boot id,
so that a live process is told from one that took its PID later, and a record left before a reboot is known."""

from __future__ import annotations

import os
import socket
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Holder:
    """The command that holds (or held) a lock."""

    pid: int
    started: int | None  # clock ticks after boot; None where /proc cannot say
    host: str
    boot: str

    def line(self) -> str:
        return f"{self.pid} {self.started if self.started is not None else '-'} {self.host} {self.boot or '-'}\n"

    def alive(self) -> bool | None:
        """True if that process runs now, False if it is gone, None if it ran on another host (cannot tell)."""
        me = this_process()
        if self.host != me.host:
            return None
        if self.boot and me.boot and self.boot != me.boot:
            return False  # a lock from before a reboot
        if not _pid_exists(self.pid):
            return False
        return self.started is None or process_start(self.pid) in (None, self.started)

    def __str__(self) -> str:
        return f"PID {self.pid}" + ("" if self.host == this_process().host else f" on {self.host}")


def process_start(pid: int) -> int | None:
    """When the process ``pid`` started (field 22 of /proc/PID/stat, clock ticks after boot), or None."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    try:
        return int(text.rsplit(")", 1)[1].split()[19])
    except (IndexError, ValueError):
        return None


def _boot_id() -> str:
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip()
    except OSError:
        return ""


_ME: Holder | None = None


def this_process() -> Holder:
    global _ME
    if _ME is None or _ME.pid != os.getpid():  # a forked child is another holder
        _ME = Holder(os.getpid(), process_start(os.getpid()), socket.gethostname(), _boot_id())
    return _ME


def _pid_exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def parse_holder(text: str) -> Holder | None:
    """The owner written in a lock file; a bare PID (an older version's lock file) counts, without a start time."""
    fields = text.split()
    if not fields or not fields[0].isdigit():
        return None
    started = int(fields[1]) if len(fields) > 1 and fields[1].isdigit() else None
    host = fields[2] if len(fields) > 2 else this_process().host
    boot = fields[3] if len(fields) > 3 and fields[3] != "-" else ""
    return Holder(int(fields[0]), started, host, boot)
