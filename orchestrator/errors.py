"""The orchestrator's error types and the shape of what it tells the user.

Bad input (exit code 2) is an :class:`InputError`: a scenario, sweep, package, FMU or network that cannot be used,
or an output folder that cannot be written; a fault during a run (exit code 1) is a ``RunFault``. Messages quote at
most :data:`QUOTE` characters of any value and are one line of at most :data:`LINE` characters.
"""

from __future__ import annotations

import difflib
from typing import Any

#: longest part of a value quoted in a message
QUOTE = 80
#: longest line printed for one problem
LINE = 300


class InputError(ValueError):
    """Input the orchestrator refuses; ``problems`` lists every one found (one line each)."""

    def __init__(self, problems: list[str] | str) -> None:
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__(self.problems[0] if len(self.problems) == 1 else "; ".join(self.problems))


def quote(value: Any, limit: int = QUOTE) -> str:
    """``repr(value)``, cut to ``limit`` characters (a huge or hostile value never floods a message)."""
    try:
        text = (
            repr(value) if not isinstance(value, int) or abs(value) < 10**60 else f"<a {len(str(value))}-digit number>"
        )
    except (RecursionError, ValueError):  # a deeply nested structure, or an integer too long for str()
        text = f"<a {type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def one_line(message: str, limit: int = LINE) -> str:
    """The message on one line of at most ``limit`` characters."""
    text = " ".join(str(message).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def few(items: list[str], most: int = 3) -> str:
    """The items, comma-separated; past ``most``, the first ones and how many in all (a list of a user's names
    never pushes the rest of a message past :data:`LINE`)."""
    return ", ".join(items) if len(items) <= most else f"{', '.join(items[:most])} … ({len(items)} in all)"


class SetupError(InputError):
    """The system cannot be built: unknown variable, bad connection, bad parameter, unreadable FMU."""


class RunFault(RuntimeError):
    """A fault during the run: names the FMU instance, the simulation time and the cause."""

    def __init__(self, instance: str | None, time: float, cause: str) -> None:
        self.instance, self.time, self.cause = instance, time, cause
        # ten digits: a time of 100000.04 s is not '100000 s'; the communication points print as they are written
        where = f"FMU '{instance}' at t = {time:.10g} s" if instance else f"the run stopped at t = {time:.10g} s"
        super().__init__(f"{where}: {cause}")

    def __reduce__(self):  # results come back from worker processes
        return (RunFault, (self.instance, self.time, self.cause))


def suggest(word: str, choices: list[str] | tuple[str, ...]) -> str:
    """' (did you mean X?)' when a close match exists, else ''."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""
