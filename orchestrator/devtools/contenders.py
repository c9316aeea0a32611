"""The bench's contenders (:mod:`orchestrator.devtools.bench` times them): this master on case 1's predicting system,
its FMI 3.0 twin, a bare loop on fmpy's FMU2Slave and on the FMUs' own functions, libcosim and Ecos, another
checkout's step, case 1 end to end and the shipped stiffness sweep; each returns the wall (and CPU) time it took."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time as clock
from pathlib import Path
from typing import Any, Callable

from orchestrator.core import algorithms
from orchestrator.core.master import Master, communication_time
from orchestrator.core.recording import Recorder
from orchestrator.core.traces import TraceStore

#: the checkout this code runs from
REPO = Path(__file__).resolve().parents[2]


def paced_at_1khz(system, steps: int) -> dict[str, Any]:
    """The pacing's statistics (orchestrator.core.pacing) of ``steps`` steps of ``system`` released at 1 kHz of wall
    clock (a real-time factor of step / 1 ms): the lateness a controller FMU would see beside hardware here."""
    from orchestrator.core.pacing import RealTime

    system.stop = system.start + steps * system.step
    system.realtime = RealTime(system.step / 1e-3)
    return Master(system).run().realtime


def orchestrator_step(system) -> tuple[float, float]:
    """Wall and CPU seconds per step of this master's step loop."""
    result = Master(system).run()
    if not result.complete:
        raise RuntimeError(f"the orchestrator's run failed: {result.fault}")
    return result.stepping_time / result.steps, result.stepping_cpu / result.steps


def as_fmi3(system, folder: Path):
    """The same system with each of this project's FMUs replaced by its FMI 3.0 build: the same connections (an
    array's elements by name), parameters and record; a baked network (the estimator's) baked into the 3.0 estimator
    too."""
    import dataclasses
    import zipfile

    from fmpy import read_model_description

    from fmus import build as fmu_build

    components = {spec.model_identifier: name for name, spec in fmu_build.FMU_SPECS.items()}
    fmus = {}
    for instance, path in system.fmus.items():
        component = components[read_model_description(str(path)).coSimulation.modelIdentifier]
        fmu3 = fmu_build.ensure_built([component], fmi=3)[component]
        with zipfile.ZipFile(path) as archive:
            baked = f"resources/{fmu_build.BAKED_NETWORK}" in archive.namelist()
            if baked:
                network = Path(folder) / f"{instance}-{fmu_build.BAKED_NETWORK}"
                network.write_bytes(archive.read(f"resources/{fmu_build.BAKED_NETWORK}"))
                fmu3 = fmu_build.bake_network(fmu3, network, Path(folder) / f"{instance}-fmi3.fmu")
        fmus[instance] = fmu3
    return dataclasses.replace(system, fmus=fmus)


def bare_loop(system, raw: bool, per_fmu: dict[str, float] | None = None) -> tuple[float, float]:
    """The same exchange as the master (same outputs read, same inputs set, same signals recorded), without its
    checks: fmpy's wrapped calls, or with ``raw`` the FMUs' own functions; wall and CPU seconds per step.

    With ``per_fmu`` (a dict to fill), each FMU's calls are timed (µs per step), at the cost of the timers."""
    master = Master(system)
    master.instantiate()  # setup as the master does it, outside the timed loop
    try:
        row = Recorder(system.record, master.instances).row()
        trace = TraceStore(1 + len(system.record))
        plan, steppers = [], []
        # the master's own operations, in its order: each FMI call on its channel's buffer after the copies into it
        for slave, call, values, copies, function, _ in algorithms.operations(
            system.algorithm, master.order, master.instances, system.connections
        ):
            # raw: the function and its ctypes arguments, made once; else fmpy's wrapped function on the same
            function_called = call.func if raw else _status(getattr(slave.fmu, function))
            plan.append((slave.name, function_called, call.args, values, copies))
        for name in master.order:
            slave = master.instances[name]
            steppers.append((name, slave.fmu.component, slave.do_step if raw else _status(slave.fmu.fmi2DoStep)))
        steps = int(round((system.stop - system.start) / system.step))
        h, start = system.step, system.start
        timer = clock.perf_counter
        spent = {name: 0.0 for name in master.order}
        wall, cpu = timer(), clock.process_time()
        for n in range(steps + 1):
            now = communication_time(start, h, n)
            for name, function_called, args, values, copies in plan:
                began = timer() if per_fmu is not None else 0.0
                for index, buffer, k in copies:
                    values[index] = buffer[k]
                function_called(*args)
                if per_fmu is not None:
                    spent[name] += timer() - began
            trace.add(row(now))
            if n == steps:
                break
            for name, component, do_step in steppers:
                began = timer() if per_fmu is not None else 0.0
                do_step(component, now, h, 1)
                if per_fmu is not None:
                    spent[name] += timer() - began
        wall, cpu = timer() - wall, clock.process_time() - cpu
        trace.close()
        if per_fmu is not None:
            per_fmu.update({name: 1e6 * t / steps for name, t in spent.items()})
        return wall / steps, cpu / steps
    finally:
        master.free()


def _status(wrapped: Callable) -> Callable[..., int]:
    def call(*args: Any) -> int:
        wrapped(*args)
        return 0

    return call


def engine_step(engine: str, ssp: Path, signals: list[str], step: float, steps: int) -> float:
    """Wall seconds per step of libcosim or Ecos on the package, recording ``signals``."""
    arguments = {
        "repo": str(REPO),
        "engine": engine,
        "ssp": str(ssp),
        "signals": signals,
        "step": step,
        "stop": steps * step,
    }
    child = [sys.executable, str(Path(__file__).with_name("engine_child.py")), json.dumps(arguments)]
    completed = subprocess.run(child, capture_output=True, text=True, timeout=3600)
    if completed.returncode != 0:
        raise RuntimeError(f"{engine} failed: {completed.stderr.strip().splitlines()[-1:]}")
    return float(completed.stdout.strip().splitlines()[-1])


def baseline_step(checkout: Path, python: Path, network_folder: Path, steps: int, algorithm: str) -> dict:
    arguments = {
        "checkout": str(checkout),
        "network_folder": str(network_folder),
        "steps": steps,
        "algorithm": algorithm,
    }
    child = [str(python), str(Path(__file__).with_name("baseline_child.py")), json.dumps(arguments)]
    completed = subprocess.run(child, capture_output=True, text=True, timeout=3600, cwd=str(checkout))
    if completed.returncode != 0:
        raise RuntimeError(f"the baseline checkout failed: {completed.stderr.strip().splitlines()[-1:]}")
    return json.loads(completed.stdout.strip().splitlines()[-1])


def marginal_cpu(system, steps: int) -> float:
    """CPU seconds per step of this master, whole runs (setup included) of two lengths differenced: the same
    measure the baseline child takes of the older code."""

    def cpu(stop: float) -> tuple[float, int]:
        system.stop = stop
        started = clock.process_time()
        result = Master(system).run()
        return clock.process_time() - started, result.steps

    (short, n_short), (long, n_long) = cpu(system.start + 1.0), cpu(system.start + 1.0 + steps * system.step)
    return (long - short) / (n_long - n_short)


def end_to_end(python: Path, checkout: Path, out: Path) -> float:
    """Wall seconds of ``python -m orchestrator scenarios/case1.yaml`` in ``checkout`` (its FMUs built before)."""
    command = [str(python), "-m", "orchestrator", "scenarios/case1.yaml", "--out", str(out)]
    warm = subprocess.run(
        [str(python), "-m", "orchestrator", "check", "scenarios/case1.yaml"],
        capture_output=True,
        text=True,
        cwd=str(checkout),
        timeout=3600,
    )  # builds the FMUs that are stale
    if warm.returncode != 0:  # a checkout without the check command: a whole run builds them
        subprocess.run(command, capture_output=True, text=True, cwd=str(checkout), timeout=3600)
    started = clock.perf_counter()
    completed = subprocess.run(
        command + ["--quiet"] if has_quiet(python, checkout) else command,
        capture_output=True,
        text=True,
        cwd=str(checkout),
        timeout=3600,
    )
    elapsed = clock.perf_counter() - started
    if completed.returncode != 0:
        raise RuntimeError(f"case 1 failed in {checkout}: {completed.stderr.strip().splitlines()[-1:]}")
    return elapsed


def has_quiet(python: Path, checkout: Path) -> bool:
    done = subprocess.run(
        [str(python), "-m", "orchestrator", "run", "--help"],
        capture_output=True,
        text=True,
        cwd=str(checkout),
        timeout=120,
    )
    return "--quiet" in done.stdout


def sweep_seconds(out: Path, workers: int) -> dict:
    """The shipped stiffness sweep with ``workers`` workers: its sweep.json timing. The network it uses is case 1's,
    which the bench's case 1 run wrote beside ``out``."""
    shutil.rmtree(out, ignore_errors=True)
    command = [
        sys.executable,
        "-m",
        "orchestrator",
        "sweep",
        str(REPO / "scenarios" / "sweep_stiffness.yaml"),
        "--out",
        str(out),
        "--workers",
        str(workers),
        "--quiet",
        "--results",
        str(out.parent),
    ]
    completed = subprocess.run(command, capture_output=True, text=True, cwd=str(REPO), timeout=3600)
    if completed.returncode != 0:
        raise RuntimeError(f"the sweep failed: {completed.stderr.strip().splitlines()[-1:]}")
    return json.loads((out / "sweep.json").read_text())
