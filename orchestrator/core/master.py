"""A fixed-step co-simulation master for FMI 2.0 FMUs, co-simulation and Model Exchange, on fmpy.

It knows FMUs, ports and time, nothing of the physics. Its parts are split as co-simulation engines split them
(libcosim: slave, algorithm, execution, observer, system structure):

- :mod:`orchestrator.core.fmi.archive` reads and checks FMU archives (untrusted input) and extracts them;
- :mod:`orchestrator.core.fmi.slave` and :mod:`orchestrator.core.fmi.model_exchange`: one instance behind one small interface, its
  own fmi2DoStep or an integration between communication points;
- :mod:`orchestrator.core.structure`: the system (FMUs, connections, parameters, records) and its checks;
- :mod:`orchestrator.core.algorithms`: Gauss-Seidel and Jacobi exchanges;
- :mod:`orchestrator.core.recording`: the recorded rows and the run's result;
- this module: the execution, per communication point t_n = start + n·h (n an integer, so 10⁶ steps do not
  drift): exchange, record, step every FMU from t_n.

Each FMI call is checked; a Discard, Error or Fatal, or a NaN or infinite value on a connection, stops the run with
the FMU's name, the time and the FMU's own logged message, and the records up to that point are kept.
"""

from __future__ import annotations

import time as clock
from typing import Any, Callable

from orchestrator.core import algorithms, events, schedule, structure
from orchestrator.core.algorithm_kinds import ALGORITHMS, loops_unused
from orchestrator.core.fmi.archive import extraction, set_once
from orchestrator.core.fmi.ports import BASE_TYPE, WARNING
from orchestrator.core.fmi.slave import Slave
from orchestrator.core.pacing import Pacer
from orchestrator.core.recording import Recorder, RunResult
from orchestrator.core.structure import System
from orchestrator.core.system_types import steps_between
from orchestrator.core.traces import TraceStore
from orchestrator.errors import RunFault, SetupError, few

#: the master's interface: what a caller builds, runs and gets back
__all__ = ["Master", "RunFault", "RunResult", "SetupError", "System", "communication_time"]


def communication_time(start: float, step: float, n: int) -> float:
    """t_n = start + n·h from the integer tick n: no error accumulates over the steps."""
    return start + n * step


class Master:
    """Builds the system (checks first, then instantiates) and runs it."""

    def __init__(self, system: System) -> None:
        self.system = system
        unused = loops_unused(system.algorithm, system.order, system.algebraic_loops)
        if unused:
            raise SetupError([f"algebraic_loops: {unused}"])
        self.instances: dict[str, Slave] = structure.build(system)
        #: the exchange ordered output by output, where the instances alone cannot be ordered (orchestrator.core.schedule)
        self.schedule: list | None = None
        self.loops: list[algorithms.FixedPoint] = []  # the algebraic loops solved, once the run has begun
        if system.order:
            self.order = list(system.order)
        else:
            self.order = structure.graph_order(system, self.instances) or self._by_outputs()
        self.unconnected_inputs = [
            f"{i.name}.{p.name}"
            for i in self.instances.values()
            for p in i.ports.values()
            if p.causality == "input" and p.name not in i.inputs.get(BASE_TYPE.get(p.type, ""), ())
        ]
        self.steps = steps_between(system.start, system.stop, system.step)
        connected = {
            f"{slave.name}.{name}"
            for slave in self.instances.values()
            for names in slave.inputs.values()
            for name in names
        }
        problems = events.problems(system.events, self.instances, connected)
        if problems:
            raise SetupError(problems)
        #: the run's real-time pacing and its statistics (orchestrator.core.pacing); None: not paced
        self.pacer: Pacer | None = None
        self.clock = None  # the pacer's clock: None, the wall's (a test gives its own)

    def _by_outputs(self) -> list[str]:
        """Order the exchange output by output: a chain of instances that is no loop by their model structure runs
        in its right order; a real algebraic loop is refused unless the scenario solves it (algebraic_loops).
        Jacobi judges loops the same way, but its exchange reads every output first: the plan orders its calls."""
        steps = schedule.plan(self.system.connections, self.instances)
        loops = [step for step in steps if isinstance(step, schedule.Loop)]
        reads_first = ALGORITHMS[self.system.algorithm].reads_first
        if loops and (reads_first or self.system.algebraic_loops is None):
            raise SetupError([_loop_problem(loop, self.system.algorithm) for loop in loops])
        if reads_first:
            return schedule.order_of(steps, self.instances)
        problems = [problem for loop in loops for problem in _set_once_problems(loop, self.instances)]
        if problems:
            raise SetupError(problems)
        for name, (inputs, outputs) in schedule.parts(steps).items():
            self.instances[name].input_parts, self.instances[name].output_parts = inputs, outputs
        self.schedule = steps
        return schedule.order_of(steps, self.instances)

    def start_values(self) -> dict[str, dict[str, Any]]:
        """The checked parameter values per instance, vectors expanded to the FMU's own names."""
        return {
            name: {port.name: value for port, value in slave.start_values} for name, slave in self.instances.items()
        }

    def run(
        self, progress: Callable[[int], None] | None = None, should_stop: Callable[[], str | None] | None = None
    ) -> RunResult:
        """Instantiate, initialise, step to the stop time; always free the instances and their folders.

        ``should_stop`` is asked after every step; a reason it returns ends the run there, the records kept.
        """
        system = self.system
        recorder = Recorder(system.record, self.instances)
        trace = TraceStore(1 + len(recorder.names), system.trace_path)
        add_row = trace.add
        started = clock.perf_counter()
        loop_started: float | None = None
        loop_cpu = 0.0
        stepping = (0.0, 0.0)
        fault: RunFault | None = None
        now = system.start
        taken = 0  # steps done: the planned count only for a run that reaches its stop time
        try:
            exchange = self.instantiate()
            row = recorder.row()
            every, h, start, last = system.record_every, system.step, system.start, self.steps
            resample = (
                algorithms.reads(self.order, self.instances)
                if system.record_after_inputs and ALGORITHMS[system.algorithm].reads_first
                else None
            )
            steppers = [
                (slave, slave.do_step, slave.fmu.component) for slave in (self.instances[n] for n in self.order)
            ]
            # point → the events' actions there, before the exchange; empty (one truth test a step) without events
            acting = (
                events.actions(system.events, self.instances, algorithms.plans(exchange), start, h, last)
                if system.events
                else {}
            )
            pacer = self.pacer = None if system.realtime is None else Pacer(system.realtime, h, last + 1, self.clock)
            strict = pacer is not None and pacer.config.strict
            loop_started, loop_cpu = clock.perf_counter(), clock.thread_time()
            if pacer is not None:
                pacer.start()
            for n in range(last + 1):
                taken = n
                now = communication_time(start, h, n)
                if pacer is not None and n and pacer.wait(n) and strict:
                    raise RunFault(
                        None,
                        now,
                        f"real time: this point was reached {pacer.lateness[n]:.3g} ms "
                        f"after its deadline (x{system.realtime.factor:g}, strict)",
                    )
                if acting and n in acting:
                    for action in acting[n]:
                        action(now)
                exchange(now)
                if resample is not None:
                    resample(now)
                # asked once per step; a stop keeps the point reached, recorded whatever record_every says
                reason = should_stop() if should_stop is not None else None
                if n % every == 0 or n == last or reason:
                    add_row(row(now))
                if reason:
                    raise RunFault(None, now, reason)
                if n == last:
                    break
                for slave, do_step, component in steppers:
                    status = do_step(component, now, h, 1)
                    if status > WARNING:
                        raise slave.fault(now, "fmi2DoStep", status)
                if progress is not None and n % 1000 == 0:
                    progress(n)
        except RunFault as error:
            fault = error
        finally:
            if loop_started is not None:
                stepping = (clock.perf_counter() - loop_started, clock.thread_time() - loop_cpu)
            self.free()
            trace.close()
        result = recorder.result(trace, fault, clock.perf_counter() - started, taken, *stepping)
        if self.pacer is not None:
            result.realtime = self.pacer.report()
        return result

    def instantiate(self) -> Callable[[float], None]:
        """Instantiate and initialise every FMU, the values propagated along the connections before the first step;
        return the exchange of values at a communication point that the run then repeats."""
        system = self.system
        for name in self.order:
            slave = self.instances[name]
            slave.instantiate(system.start, system.stop, system.echo_log, extraction(slave.path))
            for port, value in slave.start_values:
                slave.set_start(port, value, system.start)
        if self.schedule is None:
            exchange = algorithms.exchange(system.algorithm, self.order, self.instances, system.connections)
        else:
            exchange = algorithms.scheduled(self.schedule, self.instances, system.connections, system.algebraic_loops)
            self.loops = [s for s in getattr(exchange, "segments", [exchange]) if isinstance(s, algorithms.FixedPoint)]
        exchange(system.start)  # in initialisation mode, in the master's order
        for name in self.order:
            self.instances[name].exit_initialization(system.start)
        return exchange

    def free(self) -> None:
        """Terminate and free every instance; remove the extractions the run owns."""
        for slave in self.instances.values():
            slave.free()


def _loop_problem(loop: schedule.Loop, algorithm: str) -> str:
    """A real algebraic loop refused: what to do first (a message is cut at errors.LINE characters), then the loop,
    its instances and connections, each list cut short where it is long."""
    fix = ALGORITHMS[algorithm].loop_fix
    return (
        f"connections: algebraic loop through {few(list(loop.instances))}: {fix}; each output depends, by the "
        f"model structure, on the input before it: {few(loop.text.split(', '))}"
    )


def _set_once_problems(loop: schedule.Loop, instances: dict[str, Slave]) -> list[str]:
    """A Model Exchange input in a loop to be solved that may be set only once per super-dense instant: iterating
    the loop in Event Mode sets it again, which FMI forbids (such an input "is not allowed to appear in a (real)
    algebraic loop", FMI 2.0.4 2.2.7)."""
    problems = []
    for visit in loop.visits:
        slave = instances[visit.instance]
        if slave.interface != "model-exchange" or not visit.inputs:
            continue
        once = set_once(slave.path)
        for port in visit.inputs:
            if (slave.ports[port].array or port) in once:
                problems.append(
                    f"algebraic_loops: cannot solve the loop {loop.text}: {slave.name}.{port} may be "
                    f'set only once per instant (canHandleMultipleSetPerTimeInstant="false") and the '
                    f"iteration sets it again; break the loop with 'order' instead (one step of delay)"
                )
    return problems
