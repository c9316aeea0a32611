"""The command's entry point, which imports nothing heavy itself: a SIGINT or SIGTERM that comes while the program
loads (numpy, fmpy, matplotlib: a second or more) ends it as one that comes later does, with one line and 128 + the
signal's number, nothing written."""

from __future__ import annotations

import signal
import sys


class _Stopped(BaseException):
    """SIGTERM before the command's own handling is in place."""


def _on_sigterm(number: int, frame) -> None:
    raise _Stopped()


def main() -> int:
    """Load the command line (:mod:`orchestrator.cli`) and run it."""
    signal.signal(signal.SIGTERM, _on_sigterm)  # until cli.main puts its own
    try:
        from .cli import main as run

        return run()
    except (KeyboardInterrupt, _Stopped) as stop:  # only before the command's handlers: they catch both after
        number = signal.SIGINT if isinstance(stop, KeyboardInterrupt) else signal.SIGTERM
        print(f"error: stopped by {number.name} while the program was loading; nothing was written",
              file=sys.stderr)  # fmt: skip
        return 128 + number
