"""SIGINT and SIGTERM: a command stops where it is asked to, keeps what it wrote (marked incomplete) and exits with
128 + the signal's number (130, 143), as a shell reports a process the signal ended.

Where a command can stop at a step (a run, an export, a sweep) the signal only records the request
(:class:`stop_on_signals`) and the work asks for it; elsewhere SIGTERM raises :class:`Terminated`, as SIGINT raises
``KeyboardInterrupt``, so that every ``with`` block (a results folder's staging folder and lock) is left cleanly.
Worker processes are started with both signals blocked (:func:`blocked`): a Ctrl-C at the terminal, which reaches
every process of the group, never interrupts a worker's start; the parent tells them to stop.
"""

from __future__ import annotations

import contextlib
import signal
from typing import Callable, Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequested(Exception):
    """A command's work ended early because a stop was asked for (a signal, its reason in the message), with
    nothing of it kept: the command says so and exits with 128 + the signal's number."""


class Terminated(BaseException):
    """SIGTERM outside a run that stops at a step (like KeyboardInterrupt for SIGINT)."""


def interrupted_by(error: BaseException) -> int | None:
    """The signal behind an error, if one is: SIGINT for a KeyboardInterrupt, SIGTERM for :class:`Terminated`, in
    the error or in what caused it (an extension module's import that a Ctrl-C interrupted raises ImportError
    'initialization failed' from the KeyboardInterrupt)."""
    seen = set()
    while error is not None and id(error) not in seen:
        seen.add(id(error))
        if isinstance(error, KeyboardInterrupt):
            return signal.SIGINT
        if isinstance(error, Terminated):
            return signal.SIGTERM
        error = error.__cause__ or error.__context__
    return None


def exit_code(number: int) -> int:
    return 128 + number


def _raise_terminated(number: int, frame) -> None:
    raise Terminated()


def terminate_raises() -> None:
    """From now on SIGTERM raises :class:`Terminated` in the main thread (unless it was ignored from the start)."""
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_IGN:
        signal.signal(signal.SIGTERM, _raise_terminated)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """SIGINT and SIGTERM recorded while the block runs and raised at its end (KeyboardInterrupt, Terminated): for
    imports, where one raised inside an extension module's initialisation comes out as an ImportError, which
    libraries catch as 'not installed' and go on, the signal lost (measured: 1 of 30 SIGTERMs at 0.3 s). A signal
    ignored when the command started stays ignored; outside the main thread, nothing changes."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def record(number: int, frame) -> None:
        if pending:  # a second one: an import that hangs (a network filesystem) is given up now
            raise KeyboardInterrupt if number == signal.SIGINT else Terminated()
        pending.append(number)

    previous = {number: signal.getsignal(number) for number in STOP_SIGNALS}
    held = [number for number, handler in previous.items() if handler is not signal.SIG_IGN]
    for number in held:
        signal.signal(number, record)
    try:
        yield
    finally:
        for number in held:
            signal.signal(number, previous[number])
    if pending:
        raise KeyboardInterrupt if pending[0] == signal.SIGINT else Terminated()


@contextlib.contextmanager
def blocked() -> Iterator[None]:
    """SIGINT and SIGTERM held back in this thread (and inherited by the processes and threads it starts); those
    that arrive meanwhile are delivered at the end.

    multiprocessing's resource tracker, started with the first spawned process, unblocks both signals in the
    thread that starts it: it is started first, outside."""
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def ignore_in_worker() -> None:
    """In a worker started under :func:`blocked`: ignore both signals from now on (the parent stops the work),
    and drop those that came while it started."""
    for number in STOP_SIGNALS:
        signal.signal(number, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


class stop_on_signals:
    """``with stop_on_signals() as stop: ... stop.reason ...``: SIGINT and SIGTERM end the work after the current
    step (the work asks ``stop.reason``) instead of killing it; a second one ends the command at once, keeping
    nothing. ``stop.number``: the first signal's number."""

    def __init__(self) -> None:
        self.number: int | None = None
        self.reason: str | None = None

    def __call__(self) -> str | None:
        return self.reason

    def __enter__(self) -> "stop_on_signals":
        def on_signal(number: int, frame) -> None:
            if self.number is None:
                self.number = number
                self.reason = f"stopped by {signal.Signals(number).name}"
                return
            # a second signal: the user will not wait for the step to end (a hung model); the command ends now,
            # its staging folder removed, nothing kept
            raise KeyboardInterrupt if number == signal.SIGINT else Terminated()

        # a signal ignored when the command started stays ignored (a shell's background job ignores SIGINT, so
        # that a Ctrl-C at the terminal does not reach it)
        self.previous = {
            number: signal.signal(number, on_signal)
            for number in STOP_SIGNALS
            if signal.getsignal(number) is not signal.SIG_IGN
        }
        return self

    def __exit__(self, *exc) -> None:
        for number, handler in self.previous.items():
            signal.signal(number, handler)


class Interrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C, a notebook's interrupt) ended a run or sweep of the Python API after the current step of
    every run: what it computed is kept, marked incomplete, in ``result`` (None if it stopped before the first
    step)."""

    def __init__(self, message: str, result: object = None) -> None:
        super().__init__(message)
        self.result = result


class TerminatedRun(Terminated):
    """SIGTERM ended a run or sweep of the Python API, as :class:`Interrupted` says for SIGINT."""

    def __init__(self, message: str, result: object = None) -> None:
        super().__init__(message)
        self.result = result


class watching:
    """``with watching(should_stop) as ask: ... work(should_stop=ask) ...; then.raise_for(result)``: in the main
    thread (and with ``handle`` true), SIGINT and SIGTERM stop the work at the next step of every run, as on the
    command line (:class:`stop_on_signals`); ``ask`` answers the signal's reason, else what the caller's
    ``should_stop`` says. A second signal ends the work at once."""

    def __init__(self, should_stop: "Callable[[], str | None] | None", handle: bool = True) -> None:
        import threading

        self.should_stop = should_stop
        self.stop = stop_on_signals() if handle and threading.current_thread() is threading.main_thread() else None

    def __enter__(self) -> "Callable[[], str | None] | None":
        if self.stop is None:
            return self.should_stop
        self.stop.__enter__()
        stop, should_stop = self.stop, self.should_stop

        def ask() -> str | None:
            return stop.reason or (should_stop() if should_stop is not None else None)

        return ask

    def __exit__(self, *exc) -> None:
        if self.stop is not None:
            self.stop.__exit__(*exc)

    def raise_for(self, result: object, where: str = "", complete: bool = False) -> None:
        """Raise :class:`Interrupted` or :class:`TerminatedRun`, with ``result``, if a signal came during the work
        (``complete``: it came after the work's last step, and its results are whole)."""
        if self.stop is None or self.stop.number is None:
            return
        kind = Interrupted if self.stop.number == signal.SIGINT else TerminatedRun
        if complete:
            kept = f" after the last step; the results are complete, in {where}" if where else " after the last step"
        else:
            kept = f"; what was computed is kept, marked incomplete, in {where}" if where else ""
        raise kind(f"{self.stop.reason}{kept}", result)
