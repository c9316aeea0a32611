"""Progress of a long command, in simulated steps across all its runs: a tqdm bar with an ETA on a terminal, a
tqdm widget in a Jupyter kernel (tqdm's auto mode; a text bar where ipywidgets is missing), and without either (a
log, CI, a pipe) a line every 10 % or every 10 s; nothing with ``--quiet``.

The Python API shows it by default only where a person is watching (:func:`watched`)."""

from __future__ import annotations

import sys
import time
import warnings
from typing import TextIO

#: without a terminal: a line at every tenth of the work, or when this many seconds passed since the last line
LINE_EVERY_SECONDS = 10.0


class Progress:
    """``progress = Progress(total, "case1"); progress(done); ...; progress.close()`` (``done`` only grows)."""

    def __init__(
        self,
        total: int,
        label: str,
        quiet: bool = False,
        unit: str = "step",
        stream: TextIO | None = None,
        step: float | None = None,
    ) -> None:
        self.total, self.label, self.unit = max(int(total), 1), label, unit
        #: a paced run's communication step: the bar then shows the achieved factor, simulated seconds per second of
        #: wall clock (of the runs side by side together: each run's own is in its meta.json)
        self.step = step
        self.stream = stream or sys.stderr
        self.quiet = quiet
        self.done = 0
        self.bar = None
        self.started = self.last_line = time.monotonic()
        self.next_tenth = 1
        if not quiet and watched(self.stream):
            with warnings.catch_warnings():  # tqdm.auto warns where it picks the widget, or where ipywidgets is missing
                warnings.simplefilter("ignore")
                from tqdm.auto import tqdm

                self.bar = tqdm(total=self.total, unit=unit, unit_scale=True, desc=label, leave=False, file=self.stream)

    def start(self, total: int) -> None:
        """Set the total once it is known (a package's steps, say)."""
        self.total = max(int(total), 1)
        if self.bar is not None:
            self.bar.total = self.total
            self.bar.refresh()

    def __call__(self, done: int) -> None:
        done = min(int(done), self.total)
        if done <= self.done or self.quiet:
            return
        if self.bar is not None:
            if self.step is not None:
                self.bar.set_postfix_str(self._factor(time.monotonic()), refresh=False)
            self.bar.update(done - self.done)
        self.done = done
        if self.bar is None:
            now = time.monotonic()
            if done * 10 >= self.next_tenth * self.total or now - self.last_line >= LINE_EVERY_SECONDS:
                self._line(now)
                self.next_tenth = done * 10 // self.total + 1

    def _line(self, now: float) -> None:
        elapsed = now - self.started
        share = self.done / self.total
        left = f", about {elapsed / share - elapsed:.0f} s left" if 0 < share < 1 else ""
        factor = f", {self._factor(now)}" if self.step is not None else ""
        print(
            f"{self.label}: {100 * share:.0f}% ({self.done:,} of {self.total:,} {self.unit}s), "
            f"{elapsed:.0f} s{left}{factor}",
            file=self.stream,
            flush=True,
        )
        self.last_line = now

    def _factor(self, now: float) -> str:
        elapsed = now - self.started
        return f"x{self.done * self.step / elapsed:.3g} of real time" if elapsed > 0 else "x? of real time"

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def in_jupyter_kernel() -> bool:
    """Whether this process is a Jupyter kernel (ipykernel's IPython shell), where stderr is no terminal but a
    notebook's cell shows what is drawn."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
    return shell is not None and hasattr(shell, "kernel")


def watched(stream: TextIO | None = None) -> bool:
    """Whether a person is likely watching: ``stream`` (stderr) is a terminal, or this is a Jupyter kernel. The
    API's default for ``progress``: a bar there, nothing in a script whose output goes to a log."""
    stream = stream or sys.stderr
    try:
        terminal = stream.isatty()
    except (AttributeError, ValueError):  # a stream replaced by one without isatty, or closed
        terminal = False
    return terminal or in_jupyter_kernel()
