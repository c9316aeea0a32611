"""What a block of numbers is made from: the shipped scenarios and sweeps it reads, the steps of its own, the
figures that go with it, and the recipe that joins them (:mod:`.recipes` lists them, :mod:`.tables` runs them)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable


@dataclass(frozen=True)
class Run:
    """A shipped scenario a recipe reads (by its file, under ``scenarios/``), with the overrides it is run with."""

    scenario: str
    overrides: tuple[tuple[str, Any], ...] = ()

    @property
    def key(self) -> str:
        return self.scenario + "".join(f" {k}={v!r}" for k, v in self.overrides)


@dataclass(frozen=True)
class SweepRun:
    """A shipped sweep a recipe reads (by its file, under ``scenarios/``), run into ``sweep_NAME`` under the root:
    a scenario whose network it takes (``network_from: case1/fit``) is a :class:`Run` before it in the recipe."""

    sweep: str

    @property
    def key(self) -> str:
        return f"sweep {self.sweep}"


@dataclass(frozen=True)
class Step:
    """A step of a recipe that is no shipped scenario or sweep: ``make`` (the root, the results so far by key →
    what the recipe reads) writes files that later runs read (edited copies of a model) or runs a command of the
    project's own (an SSP export and its engines). Its ``name`` is its key; the runs it reads come before it."""

    name: str
    make: Callable[[Path, dict[str, Any]], Any] = field(compare=False)

    @property
    def key(self) -> str:
        return f"step {self.name}"


@dataclass(frozen=True)
class Figure:
    """A figure of the manual (``docs/figures/NAME``): the PNG file ``drawn`` of a run's (or a sweep's) results
    folder; ``block``: the block it goes with, which ``docs BLOCK`` makes with it."""

    run: Run | SweepRun
    drawn: str
    quick: bool = False
    block: str | None = None


@dataclass(frozen=True)
class Recipe:
    """One block: its ``name``, the runs it reads, and ``render`` (their results, by :attr:`Run.key` → the
    block's text). ``quick``: every run takes under a minute; ``inline``: a number inside a sentence."""

    name: str
    runs: tuple[Run | SweepRun | Step, ...]
    render: Callable[[dict[str, Any]], str]
    quick: bool = False
    inline: bool = False


#: the paper's two cases, which most blocks read
CASES = (Run("case1.yaml"), Run("case2.yaml"))
