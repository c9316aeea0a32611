"""The engine's vocabulary: what a system is wired from (signals and connections), how a Model Exchange FMU is
integrated, how an algebraic loop is solved, what an event changes, and the whole steps of a run. The scenario
layer makes these from a file (:mod:`orchestrator.scenario.types` re-exports them); code and tests that build a
system themselves make them directly."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Signal:
    """``instance.variable``."""

    instance: str
    variable: str

    def __str__(self) -> str:
        return f"{self.instance}.{self.variable}"


@dataclass(frozen=True)
class Connection:
    source: Signal
    target: Signal
    text: str  # as written, for messages
    #: its place in the scenario's list (1-based), kept by each element of a whole array's connection; 0: unknown
    index: int = field(default=0, compare=False)

    @classmethod
    def from_text(cls, text: str) -> Connection:
        """``source.output -> target.input`` as written, unchecked (the scenario loader checks what a user writes;
        this is for the code and the tests that build a system themselves)."""
        source, target = (part.strip() for part in text.split("->"))
        return cls(Signal(*source.split(".", 1)), Signal(*target.split(".", 1)), text)


#: the FMI interfaces an FMU may run through (``run_as``), and the integrators of a Model Exchange FMU
RUN_AS = ("co-simulation", "model-exchange")
INTEGRATORS = ("cvode", "euler")


@dataclass(frozen=True)
class Integration:
    """How the master integrates a Model Exchange FMU between communication points: fmpy's CVode (SUNDIALS, BDF,
    variable step, roots for state events) or its fixed-step forward Euler. None fields take fmpy's defaults, as
    ``simulate_fmu`` does: a relative tolerance of 1e-5, a largest step of a fiftieth of the run, an Euler step of
    one communication step."""

    method: str = "cvode"
    step: float | None = None  # euler: the integration step (the communication step a whole multiple of it)
    tolerance: float | None = None  # cvode: relative tolerance
    max_step: float | None = None  # cvode: the largest internal step


@dataclass(frozen=True)
class AlgebraicLoops:
    """How an algebraic loop of direct-feedthrough outputs is solved at each communication point, when a scenario
    asks for it (``algebraic_loops``): fixed-point iteration (orchestrator.core.algorithms.FixedPoint) until every input of
    the loop moves by at most ``tolerance`` (relative to its value, absolute below 1), at most ``max_iterations``."""

    tolerance: float = 1e-10
    max_iterations: int = 100


#: the kinds of events the master applies (:mod:`orchestrator.core.events`)
EVENT_KINDS = ("set", "override", "ramp")


@dataclass(frozen=True)
class Event:
    """One change the master makes during every run: ``set`` a value at ``start``; ``override`` what a connected
    input receives over [start, end) (``value`` a value, or ``HOLD``: the last value before ``start``), then give it
    its connection back; ``ramp`` a value linearly from ``value[0]`` at ``start`` to ``value[1]`` at ``end``, then
    keep it there. ``field`` names it in messages (``events[2].override.human.f``)."""

    kind: str
    target: Signal
    start: float
    end: float | None
    value: Any
    field: str

    def record(self) -> dict[str, Any]:
        """As meta.json says it: the scenario's own form, one variable per event."""
        if self.kind == "set":
            return {"at": self.start, "set": {str(self.target): self.value}}
        return {"from": self.start, "to": self.end, self.kind: {str(self.target): self.value}}


#: an override's value that holds the input at what it last received
HOLD = "hold"


def steps_between(start: float, stop: float, step: float, limit: int | None = None) -> int:
    """The whole number of steps from start to stop; refuses a step that does not divide the interval, and more
    than ``limit`` steps (checked before anything is rounded, so that 1e308 steps is a message, not an overflow)."""
    ratio = (stop - start) / step
    if not math.isfinite(ratio) or (limit is not None and ratio > limit + 0.5):
        raise ValueError(
            f"{ratio:.3g} steps of {step:g} s from {start:g} to {stop:g} s are more than the limit of "
            f"{limit or 0:.3g} steps per run (limits.max_steps)"
        )
    n = round(ratio)
    if n < 1 or abs(n * step - (stop - start)) > 1e-9 * max(1.0, abs(stop - start)):
        raise ValueError(f"step {step} does not divide the interval [{start}, {stop}] into whole steps")
    return n
