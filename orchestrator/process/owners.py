"""Who made a folder that a command keeps for a while beside its work: a results folder's staging and moved-aside
folders, the temporary folders of the Python API, the FMUs' extractions. Each carries a record of the command that
made it (its :class:`~orchestrator.process.identity.Holder`: PID, start time, host, boot id); what a killed command left is
recognised by that record and removed by the next command, and a folder without a record, or with a live
command's, is never touched: a user's ``.case.old-1`` is the user's.

A temporary folder's name also says its maker (``phri-fmu-<pid>-<start>-<random>``), for a person to read; only
its record counts. One whose maker was killed in the instant between making it and writing its record stays (it is
never taken for ours on its name alone: a user's ``phri-cosim-2025-01-backup`` is the user's).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from orchestrator.process.identity import Holder, parse_holder, this_process

#: the record, inside the folder it speaks for; never listed as a result (:mod:`orchestrator.storage.manifest`)
OWNER_RECORD = ".phri-cosim-owner"
RECORD = OWNER_RECORD
#: the temporary folders this program makes, by the prefix of their names
TEMPORARY = ("phri-cosim-", "phri-fmu-", "phri-ssp-", "phri-container-", "phri-bench-", "phri-ecos-", "phri-dask-")


def write(folder: Path, target: str = "") -> None:
    """Record this process as the maker of ``folder`` (``target``: the results folder it stages or holds aside)."""
    content = {"holder": this_process().line().strip(), "target": target}
    (folder / RECORD).write_text(json.dumps(content) + "\n")


def mark(folder: Path, target: str) -> None:
    """:func:`write`, where a folder that cannot take the record (another user's results, read-only) goes on
    without it: a crash then leaves that folder aside for the user to see, never removed."""
    try:
        write(folder, target)
    except OSError:
        pass


def read(folder: Path) -> tuple[Holder, str] | None:
    """The maker recorded in ``folder`` and its target, or None (no record, or not one of ours)."""
    try:
        content = json.loads((folder / RECORD).read_text()[:1000])
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not isinstance(content, dict) or not isinstance(content.get("holder"), str):
        return None
    holder = parse_holder(content["holder"])
    return None if holder is None else (holder, str(content.get("target", "")))


def left_behind(folder: Path, target: str, pid: int) -> bool:
    """Whether ``folder`` is a side folder of ``target`` made by the command ``pid`` its name gives, and that
    command is gone, or is this process (asked under the target's lock, which this process holds now: its own
    earlier command on the target has ended): only then may it be removed or put back."""
    found = read(folder)
    if found is None:
        return False
    holder, recorded = found
    return recorded == target and holder.pid == pid and (holder == this_process() or holder.alive() is False)


def made_here(folder: Path) -> bool:
    """Whether ``folder``'s record names this very process."""
    found = read(folder)
    return found is not None and found[0] == this_process()


def remove_record(folder: Path) -> None:
    """The record goes (the folder became results)."""
    try:
        (folder / RECORD).unlink()
    except OSError:
        pass


def temporary_prefix(prefix: str) -> str:
    """The name prefix of a temporary folder this process makes (``phri-fmu-`` → ``phri-fmu-<pid>-<start>-``)."""
    me = this_process()
    return f"{prefix}{me.pid}-{me.started or 0}-"


def make_temporary(prefix: str) -> Path:
    """A new temporary folder named and recorded as this process's (:data:`TEMPORARY`'s ``prefix``)."""
    folder = Path(tempfile.mkdtemp(prefix=temporary_prefix(prefix)))
    write(folder)
    return folder


def _temporary_maker(folder: Path) -> Holder | None:
    """The maker of a temporary folder by its record (None: no record, not one of ours)."""
    found = read(folder)
    return None if found is None else found[0]


def clean_temporary(folder: Path | None = None) -> list[Path]:
    """Remove the temporary folders that commands of this user left in the temporary directory (or ``folder``)
    when they were killed: each named as this program names them, with a maker that is gone. What was removed."""
    where = Path(folder if folder is not None else tempfile.gettempdir())
    removed = []
    try:
        names = os.listdir(where)
    except OSError:
        return removed
    for name in names:
        if not name.startswith(TEMPORARY):
            continue
        path = where / name
        try:
            status = path.lstat()
        except OSError:
            continue
        if not os.path.isdir(path) or path.is_symlink() or status.st_uid != os.geteuid():
            continue
        maker = _temporary_maker(path)
        if maker is not None and maker.alive() is False:
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed
