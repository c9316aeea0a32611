"""A Model Exchange FMU, FMI 2.0 or 3.0, as a co-simulation slave: the master integrates it between communication
points.

The integrators are fmpy's (``fmpy.sundials.CVodeSolver``, ``fmpy.simulation.ForwardEuler``), driven as fmpy's own
``simulateME`` drives them, so that one FMU alone gives ``simulate_fmu``'s trace. What the co-simulation adds:

- Inputs are held constant over a step (zero-order hold, as a co-simulation FMU sees them). A continuous Real input
  is set in continuous-time mode; when its value changes, CVode restarts at the communication point (its history
  no longer describes the right-hand side). A discrete input (Integer, Boolean, String, or a Real of discrete
  variability) that changes is set in event mode, as FMI 2.0 requires, and the discrete states are updated.
- In an algebraic loop being solved (:class:`orchestrator.core.algorithms.FixedPoint`), a changed discrete input enters
  Event Mode and stays there while the loop iterates; the loop then runs the event iteration, so that only its
  solution reaches the discrete states.
- Time events (``nextEventTime``) end an integration interval exactly there; state events are CVode's roots (Euler:
  a sign change of an event indicator at the end of an Euler step); step events come from
  ``fmi2CompletedIntegratorStep``. Each is handled by the event iteration of FMI 2.0 §3.2.2.
- A failing FMI call inside the integrator (CVode calls the model from C, where an exception would be lost) is kept
  and becomes the run's fault, naming the call.

FMI 3.0 (:class:`Fmi3ModelExchangeSlave`) runs the same loop, as fmpy's ``simulate_fmu`` runs an ``FMU3Model``: its
ports, arrays and calls are the FMI 3.0 co-simulation slave's (:mod:`orchestrator.core.fmi.cosim3`), ``fmi3UpdateDiscreteStates``
is the event iteration and ``fmi3GetContinuousStateDerivatives`` the derivatives; ``fmi3ExitInitializationMode``
enters Event Mode, as 2.0's does.
"""

from __future__ import annotations

import array
import ctypes
import math
from typing import Any, Callable

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model
from fmpy.simulation import ForwardEuler

from orchestrator.core.fmi.cosim2 import Fmi2Slave
from orchestrator.core.fmi.cosim3 import Fmi3CoSimulationSlave
from orchestrator.core.fmi.ports import MAX_EVENT_ITERATIONS, WARNING, Channel
from orchestrator.core.fmi.slave import Slave
from orchestrator.core.system_types import Integration
from orchestrator.errors import RunFault


class _NoInput:
    """fmpy's solvers apply input tables; the master sets the inputs itself."""

    def apply(self, *args: Any, **kwargs: Any) -> None:
        pass


class ModelExchange(Slave):
    """What makes a Model Exchange instance a slave, for either FMI version: ``do_step(component, t, h, flag)``
    integrates from t to the next communication point and returns an FMI status, as a co-simulation FMU's
    fmi2DoStep does."""

    interface = "model-exchange"
    #: fmpy's names of the calls that differ between FMI 2.0 and 3.0, and the prefix of the FMI functions
    discrete_update, derivatives, prefix = "newDiscreteStates", "getDerivatives", "fmi2"

    def __init__(
        self, name: str, path: Any, md: Any, integration: Integration, step: float, start: float, stop: float
    ) -> None:
        super().__init__(name, path, md)
        self.integration, self.step, self.start, self.stop = integration, step, start, stop
        self.substeps = 1 if integration.step is None else max(1, round(step / integration.step))
        self.nx = md.numberOfContinuousStates
        self.nz = md.numberOfEventIndicators
        needs = getattr(md.modelExchange, "needsCompletedIntegratorStep", True)
        self.needs_completed_step = needs is not False and str(needs).lower() != "false"

    @property
    def model_identifier(self) -> str:
        return self.md.modelExchange.modelIdentifier

    def _bind(self) -> None:
        super()._bind()
        self.mode, self.time = "initialization", self.start
        self.pending: RunFault | None = None  # a fault met where it could not be raised
        self.restart = False  # an input changed: CVode's history is stale
        self.next_event = math.inf
        self.solver: Any = None
        # set by an algebraic loop while it is solved (algorithms.FixedPoint): a changed discrete input enters Event
        # Mode and stays there, its event iteration left to the loop; unsettled: the last discrete update asked for
        # another (newDiscreteStatesNeeded)
        self.deferred = self.unsettled = False
        for channel in self.input_channels:
            discrete = channel.kind != "Real" or any(self.ports[n].variability == "discrete" for n in channel.names)
            channel.call = self._held_set(channel, discrete)
        real = next((c for c in self.input_channels if c.kind == "Real"), None)
        if real is not None:
            self.set_inputs = real.call

    def _stepper(self) -> Callable[[Any, float, float, int], int]:
        return self._do_step

    def exit_initialization(self, now: float) -> None:
        self.call(now, "exitInitializationMode")
        self._event_iteration(now)
        self.call(now, "enterContinuousTimeMode")
        self.mode, self.time = "continuous", now
        self.solver = self._solver(now)

    def fault(self, now: float, function: str, status: int) -> RunFault:
        if self.pending is not None:
            fault, self.pending = self.pending, None
            return fault
        return super().fault(now, function, status)

    # -- inputs -------------------------------------------------------------------------------------------------

    def _held_set(self, channel: Channel, discrete: bool) -> Callable[[], int]:
        """The channel's setter, which notes a changed value: a discrete one is set in event mode."""
        call, values = channel.call, channel.values
        last = list(values) if isinstance(values, list) else array.array(values.typecode, values)

        def held_set() -> int:
            changed = values != last
            last[:] = values
            if self.mode == "event":  # an algebraic loop's iterate, in its Event Mode: updated once it is solved
                self.restart = self.restart or changed
                return call()
            if self.mode != "continuous":  # in initialisation mode any input may be set
                return call()
            if not changed:  # the FMU holds the value: a discrete input may not be set in continuous-time mode
                return 0 if discrete else call()
            self.restart = True
            if not discrete:
                return call()
            try:
                self.call(self.time, "enterEventMode")
                if self.deferred:
                    self.mode = "event"
                    return call()
                status = call()
                if status <= WARNING:
                    self._event_iteration(self.time)
                    self.call(self.time, "enterContinuousTimeMode")
                return status
            except RunFault as fault:
                self.pending = fault
                return 3

        return held_set

    # -- integration --------------------------------------------------------------------------------------------

    def _do_step(self, component: Any, now: float, h: float, no_prior_state: int) -> int:
        try:
            self._integrate(now)
        except RunFault as fault:
            self.pending = fault
            return 3
        return 0

    def _integrate(self, now: float) -> None:
        """From the communication point ``now`` to the next, on the master's grid t_n = start + n·h."""
        n = round((now - self.start) / self.step)
        target = self.start + (n + 1) * self.step
        fine = self.step / self.substeps
        if self.restart:
            self.solver.reset(now)
            self.restart = False
        # two times are one when they differ by a billionth of an integration step (or a few ulps): a relative
        # tolerance, as math.isclose's, would merge whole steps once t·1e-9 reaches h
        tolerance = max(1e-9 * fine, 4 * math.ulp(abs(target)))

        def same(a: float, b: float) -> bool:
            return abs(a - b) <= tolerance

        t, j = now, 1  # j: the next point of the Euler grid, start + (n·substeps + j)·h/substeps
        while not (t >= target or same(t, target)):
            grid = (
                target
                if self.integration.method != "euler" or j >= self.substeps
                else self.start + (n * self.substeps + j) * fine
            )
            t_next = grid
            if self.next_event < t_next and not same(self.next_event, t_next):
                t_next = self.next_event
            time_event = same(t_next, self.next_event)
            try:
                state_event, _, t = self.solver.step(t, t_next)
            except RuntimeError as error:  # CVode's failure, or a model call the guard turned into NaN
                raise self._kept() or RunFault(
                    self.name, now, f"{self.integration.method} could not integrate from t = {t:.10g} s: {error}"
                ) from None
            fault = self._kept()
            if fault:
                raise fault
            if t >= grid or same(t, grid):
                j += 1
            self.time = t
            self.call(now, "setTime", t)
            step_event = False
            if self.needs_completed_step:
                step_event, terminate = self.call(now, "completedIntegratorStep")
                if terminate:
                    raise RunFault(
                        self.name,
                        now,
                        f"the model asked to terminate the simulation at t = {t:.10g} s (completedIntegratorStep)",
                    )
            if time_event or state_event or step_event:
                if time_event and self.next_event > t:  # due within the tolerance: at the model's own time
                    t = self.time = self.next_event
                    self.call(now, "setTime", t)
                self.call(now, "enterEventMode")
                self._event_iteration(now)
                self.call(now, "enterContinuousTimeMode")
                self.solver.reset(t)
                if time_event and self.next_event <= t:
                    raise RunFault(
                        self.name,
                        now,
                        f"after its time event at t = {t:.10g} s the model's next event "
                        f"time {self.next_event:.10g} s is not later",
                    )

    def _event_iteration(self, now: float) -> None:
        """FMI 2.0's event iteration: newDiscreteStates until no new discrete states are needed."""
        for _ in range(MAX_EVENT_ITERATIONS):
            self.update_discrete_states(now)
            if not self.unsettled:
                return
        raise RunFault(
            self.name,
            now,
            f"the event iteration did not converge in {MAX_EVENT_ITERATIONS} {self.discrete_update} calls",
        )

    def update_discrete_states(self, now: float) -> None:
        """One step of the event iteration (a new super-dense instant), for an algebraic loop solved in Event Mode."""
        needed, terminate, _, _, defined, next_time = self.call(now, self.discrete_update)
        if terminate:
            raise RunFault(self.name, now, f"the model asked to terminate the simulation ({self.discrete_update})")
        self.unsettled = bool(needed)
        if not needed:
            self.next_event = next_time if defined else math.inf

    def resume(self, now: float) -> None:
        """Back to Continuous-Time Mode once the loop and the event iteration have settled."""
        self.call(now, "enterContinuousTimeMode")
        self.mode = "continuous"

    def _kept(self) -> RunFault | None:
        """The fault kept where it could not be raised (inside the integrator's callbacks), now taken."""
        fault, self.pending = self.pending, None
        return fault

    def _solver(self, now: float) -> Any:
        """fmpy's integrator, with the arguments ``simulate_fmu`` gives it; the model's functions guarded."""
        arguments = {
            "nx": self.nx,
            "nz": self.nz,
            "get_x": self._guarded("getContinuousStates"),
            "set_x": self._guarded("setContinuousStates"),
            "get_dx": self._guarded(self.derivatives),
            "get_z": self._guarded("getEventIndicators"),
            "input": _NoInput(),
        }
        if self.integration.method == "euler":
            return ForwardEuler(**arguments)
        from fmpy.sundials import CVodeSolver

        max_step = self.integration.max_step or (self.stop - self.start) / 50.0
        return CVodeSolver(
            get_nominals=self._guarded("getNominalsOfContinuousStates"),
            set_time=self._guarded("setTime"),
            startTime=now,
            maxStep=max_step,
            relativeTolerance=self.integration.tolerance or 1e-5,
            **arguments,
        )

    def _guarded(self, function: str) -> Callable[..., None]:
        """The model's function for the integrator: a failure is kept (CVode calls it from C, where an exception
        would only be printed) and what it should have written is NaN, so that the integrator stops."""
        method = getattr(self.fmu, function)

        def guarded(*args: Any) -> None:
            try:
                method(*args)
            except FMICallException as error:
                if self.pending is None:
                    self.pending = Slave.fault(
                        self, self.time, f"{self.prefix}{function[0].upper()}{function[1:]}", error.status
                    )
                if len(args) == 2 and isinstance(args[1], int) and function.startswith("get"):
                    buffer = ctypes.cast(args[0], ctypes.POINTER(ctypes.c_double))
                    for i in range(args[1]):
                        buffer[i] = math.nan

        return guarded


class Fmi2ModelExchangeSlave(ModelExchange, Fmi2Slave):
    """An FMI 2.0 Model Exchange instance: the integration over FMI 2.0's calls."""

    def _load(self) -> Any:
        return FMU2Model(
            guid=self.md.guid,
            unzipDirectory=self.directory,
            modelIdentifier=self.model_identifier,
            instanceName=self.name,
        )


class Fmi3ModelExchangeSlave(ModelExchange, Fmi3CoSimulationSlave):
    """An FMI 3.0 Model Exchange instance: the integration over the FMI 3.0 slave's ports and calls."""

    instantiate_function = "fmi3InstantiateModelExchange"
    discrete_update, derivatives, prefix = "updateDiscreteStates", "getContinuousStateDerivatives", "fmi3"

    def _load(self) -> Any:
        return FMU3Model(
            guid=self.md.guid,
            unzipDirectory=self.directory,
            modelIdentifier=self.model_identifier,
            instanceName=self.name,
        )
