"""Names that become files or folders (scenario, phase, run, figure, sweep and sweep parameter, package): one
pattern for all of them, and the check that a path written lies inside its output folder."""

from __future__ import annotations

import os
import re
from pathlib import Path

#: ASCII letters, digits, '-', '_', '.'; not starting with '.' (no '.', '..', hidden files); at most 64 characters
NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")
RULE = "letters, digits, '-', '_' and '.' only, not starting with '.', at most 64 characters"


def name_problem(value: object) -> str | None:
    """Why ``value`` cannot name a file or folder, or None when it can."""
    if not isinstance(value, str) or not NAME.fullmatch(value):
        return f"must be a name of {RULE}"
    return None


def resolved(path: str | Path) -> Path:
    """The absolute path with symbolic links followed; a link loop stays as it is (pathlib raises RuntimeError),
    so that opening it later fails with the system's own 'Too many levels of symbolic links'."""
    return Path(os.path.realpath(path))


def inside(folder: Path, relative: str | Path) -> Path:
    """``folder / relative``, refused (ValueError) unless it resolves to a path inside the resolved ``folder``.

    Every file the orchestrator writes into a results folder goes through here: a name that escaped the checks
    above (an absolute path, '..', a symbolic link out of the folder) still cannot write outside it.
    """
    base = resolved(folder)
    relative = Path(relative)
    if relative.is_absolute() or not relative.parts or any(part in ("", ".", "..") for part in relative.parts):
        raise ValueError(f"{relative}: not a relative path inside {base}")
    target = resolved(base / relative)
    if target == base or base not in target.parents:
        raise ValueError(f"{relative}: resolves to {target}, outside {base}")
    return target
