"""What a validated scenario is: frozen dataclasses the pipeline, the master and the SSP export read, and the
choices a scenario's fields take. :mod:`orchestrator.scenario` makes them from a file."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestrator.core import limits as limit_values
from orchestrator.core.algorithm_kinds import NAMES as ALGORITHMS  # noqa: F401 - the scenario's names too
from orchestrator.core.algorithm_kinds import loops_unused  # noqa: F401
from orchestrator.core.system_types import (  # noqa: F401
    EVENT_KINDS,
    HOLD,
    INTEGRATORS,
    RUN_AS,
    AlgebraicLoops,
    Connection,
    Event,
    Integration,
    Signal,
    steps_between,
)

PHASE_KINDS = ("simulate", "fit")
COMPONENTS = ("arm", "human", "estimator", "controller", "human_full", "sensor")
#: the FMI versions a component is built for (``fmi``): 2.0, the default, and 3.0
FMI_VERSIONS = (2, 3)
_CONNECTION = re.compile(r"^\s*(?P<src>[A-Za-z_][\w]*)\.(?P<out>\S+)\s*->\s*(?P<dst>[A-Za-z_][\w]*)\.(?P<inp>\S+)\s*$")
_SIGNAL = re.compile(r"^(?P<instance>[A-Za-z_]\w*)\.(?P<variable>\S+)$")


#: figure kind → (default file name, the paper's figure a title cites; none unless the scenario's report says so in
#: ``paper_figures``: only case 1 and case 2 reproduce the paper's figures)
FIGURES: dict[str, tuple[str, str | None]] = {
    "impedance_trajectory": ("fig3_impedance_trajectory.png", None),
    "impedance_force": ("fig4_impedance_force.png", None),
    "proposed_trajectory": ("fig5_proposed_trajectory.png", None),
    "proposed_force": ("fig6_proposed_force.png", None),
    "force_comparison": ("force_comparison.png", None),
}


@dataclass(frozen=True)
class FmuRef:
    """An instance's FMU: a component of this project to build, or an FMU file."""

    component: str | None
    path: Path | None
    parameters: dict[str, Any]
    interface: str | Path | None = None  # a component or FMU file whose inputs and outputs this FMU must offer
    run_as: str | None = None  # the FMI interface: co-simulation, model-exchange; None: co-simulation if it has one
    integration: Integration | None = None  # a Model Exchange FMU's integrator (None: the defaults)
    fmi: int = 2  # a component's FMI version, as it is built (python -m fmus build --fmi 3); a file says its own


@dataclass(frozen=True)
class Run:
    """One simulation of a phase, with its own parameter overrides."""

    name: str
    parameters: dict[str, dict[str, Any]]


def run_file_stem(phase: str, run: str) -> str:
    """The name a run's files have in the results folder (``train-mix_a.csv``; a phase's unnamed run: ``predict``)."""
    return f"{phase}-{run}" if run else phase


@dataclass(frozen=True)
class SimulatePhase:
    name: str
    parameters: dict[str, dict[str, Any]]
    runs: tuple[Run, ...]
    stop: float | None
    network_from: str | None  # name of a fit phase whose network the estimator loads
    network_instance: str
    network_file: Path | None = None  # or a network file trained before (relative to the scenario file)
    events: tuple["Event", ...] | None = None  # its own events, in place of the scenario's; None: the scenario's


@dataclass(frozen=True)
class FitPhase:
    name: str
    data: tuple[str, ...]
    inputs: dict[str, Signal]  # network input name → recorded signal
    target: Signal
    nodes_per_input: int
    width_scale: float
    margin: float
    method: str
    ridge: float
    epochs: int
    target_mse: float
    decimate: int
    skip: float  # seconds at the start of each run left out of the data
    model: str = "network"  # 'network': the paper's RBF network; 'limb': the limb model of eq. (8) and its observer
    target_derivatives: tuple[Signal, Signal] | None = None  # ẋ_Hd and ẍ_Hd (model 'limb')

    @property
    def signals(self) -> list[tuple[str, Signal]]:
        """Every recorded signal the fit reads, with the field that names it."""
        named = [(f"inputs.{k}", v) for k, v in self.inputs.items()] + [("target", self.target)]
        if self.target_derivatives is not None:
            named += [(f"target_derivatives[{i + 1}]", d) for i, d in enumerate(self.target_derivatives)]
        return named

    @property
    def estimator_inputs(self) -> tuple[str, ...]:
        """The inputs the estimator reads with what this fit writes."""
        return ("f", "x") if self.model == "limb" else tuple(self.inputs)


#: the inputs of a limb fit: eq. (8)'s force and motion along the axis
LIMB_FIT_INPUTS = ("f", "x", "x_dot", "x_ddot")


Phase = SimulatePhase | FitPhase


@dataclass(frozen=True)
class MetricsSpec:
    window: tuple[float, float]
    force: Signal
    position: Signal
    velocity: Signal
    intention: Signal
    estimate: Signal | None
    omega: float | None  # frequency of the lag fit; None: the dominant one of the intention
    outside: Signal | None = None  # 1 while the estimator's inputs are outside its trained region
    max_force: float = 140.0  # N, the safety check's force limit (ISO/TS 15066, hand, quasi-static contact)
    max_power: float = 80.0  # W, the safety check's power limit (ISO 10218-1:2011, 5.10.5)


@dataclass(frozen=True)
class Report:
    """Which phases the metrics compare, and the figures to draw."""

    impedance: str | None
    proposed: str | None
    proposed_adaptive: str | None
    figures: dict[str, str]
    paper_figures: dict[str, str | None] = field(default_factory=dict)  # kind → the paper's figure, or None
    cases: dict[str, tuple[str, str]] = field(default_factory=dict)  # further comparisons: name → (impedance, proposed)


@dataclass(frozen=True)
class ScenarioLimits:
    """What one run may ask for (see :mod:`orchestrator.core.limits`); a scenario's ``limits:`` raises them."""

    max_steps: int = limit_values.MAX_STEPS
    max_recorded_values: int = limit_values.MAX_RECORDED_VALUES
    max_fmu_bytes: int = limit_values.MAX_FMU_BYTES
    max_fmu_entries: int = limit_values.MAX_FMU_ENTRIES


@dataclass(frozen=True)
class Scenario:
    path: Path
    name: str
    step: float
    start: float
    stop: float
    algorithm: str
    order: tuple[str, ...] | None
    fmus: dict[str, FmuRef]
    connections: tuple[Connection, ...]
    record: tuple[Signal, ...]
    record_every: int
    metrics: MetricsSpec | None
    phases: tuple[Phase, ...]
    report: Report
    description: str = ""
    sources: tuple[Path, ...] = field(default=())
    limits: ScenarioLimits = field(default_factory=ScenarioLimits)
    results: Path = Path("results")  # the results root: its default output folder is results/<name>
    algebraic_loops: AlgebraicLoops | None = None  # None: an algebraic loop is refused
    events: tuple[Event, ...] = ()  # applied by the master in every run (orchestrator.core.events)
    realtime: Any = (
        None  # an orchestrator.core.pacing.RealTime: every run paced to the wall clock; None: as fast as it can
    )

    @property
    def steps(self) -> int:
        return steps_between(self.start, self.stop, self.step)

    def stop_of(self, phase: "SimulatePhase") -> float:
        """When the runs of a simulate phase stop."""
        return phase.stop if phase.stop is not None else self.stop
