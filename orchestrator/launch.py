"""The command's entry point, which imports nothing heavy itself: a SIGINT or SIGTERM that comes while the program
loads (numpy, fmpy, matplotlib: a second or more) ends it as one that comes later does, with one line and 128 + the
signal's number, nothing written."""

from __future__ import annotations

import signal
import sys

from orchestrator.process.signals import deferred, exit_code, interrupted_by, terminate_raises


def main() -> int:
    """Load the command line (:mod:`orchestrator.cli`) and run it."""
    for stream in (sys.stdout, sys.stderr):  # a path that is not UTF-8 (bytes kept as surrogates) prints, escaped
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    terminate_raises()  # SIGTERM as SIGINT is: an exception, from the first import on
    signal.signal(signal.SIGALRM, _deliver_pending)
    sys.unraisablehook = _signal_again
    try:
        with deferred():  # the imports: a signal is raised once they are done, never inside one
            from orchestrator.cli import main as run
    except BaseException as stop:
        number = interrupted_by(stop)
        if number is None:
            raise
        print(
            f"error: stopped by {signal.Signals(number).name} while the program was loading; nothing was written",
            file=sys.stderr,
        )
        return _answered(exit_code(number))
    try:
        code = run()
    except BaseException as stop:  # only at the command's very end: its own handling catches both before
        number = interrupted_by(stop)
        if number is None:
            raise
        print(f"error: stopped by {signal.Signals(number).name}", file=sys.stderr)
        code = exit_code(number)
    return _answered(code)


_PENDING: list[int] = []


def _signal_again(unraisable) -> None:
    """A KeyboardInterrupt (or Terminated) raised where Python cannot pass it on (a weakref callback of the import
    machinery) is lost, the command running on as if no signal had come (measured: 1 of 60 Ctrl-Cs). It is raised
    again a millisecond later, from a timer's signal: raised here, inside the hook, it would be lost again. Other
    unraisable errors are printed as Python does."""
    number = interrupted_by(unraisable.exc_value) if unraisable.exc_value is not None else None
    if number is None:
        sys.__unraisablehook__(unraisable)
        return
    _PENDING.append(number)
    signal.setitimer(signal.ITIMER_REAL, 0.001)


def _deliver_pending(number: int, frame) -> None:
    if _PENDING:
        signal.raise_signal(_PENDING.pop())


def _answered(code: int) -> int:
    _forget_handled_interrupt()
    return code


def _forget_handled_interrupt() -> None:
    """CPython marks a KeyboardInterrupt that leaves code run by PyRun_* (as an extension module's import does)
    as unhandled, for good, and at exit kills its own process with SIGINT: a Ctrl-C this program caught and
    answered (one line, exit 130) then ended as -2 (measured: 6 of 40 Ctrl-Cs at 0.3-0.6 s). The mark is cleared
    here, once the command has answered; where the interpreter does not export it, nothing is done."""
    import ctypes

    try:
        ctypes.c_int.in_dll(ctypes.pythonapi, "_Py_UnhandledKeyboardInterrupt").value = 0
    except (AttributeError, ValueError):
        pass
