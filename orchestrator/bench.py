"""The speed benchmark: the case-1 predicting wiring stepped by this master, by a bare fmpy loop, by libcosim and
by Ecos, in one sitting, and the FMUs' own time per doStep. Prints a table and writes ``bench.json``.

It is a script that prints figures, not a test: nothing here asserts a speed.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import time as clock
from pathlib import Path
from typing import Any

from fmpy import extract
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

from .master import Master, read_fmu
from .scenario import Signal, load
from .results import atomic_write
from .ssp import export, read_ssp

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "case1_jacobi.yaml"


def _orchestrator(package, record: tuple[Signal, ...], steps: int, algorithm: str) -> float:
    system = package.system(algorithm, record)
    system.stop = system.start + steps * system.step
    result = Master(system).run()
    if not result.complete:
        raise RuntimeError(f"the orchestrator's run failed: {result.fault}")
    return result.steps / result.wall_time


def _bare_loop(package, steps: int) -> tuple[float, dict[str, float]]:
    """The floor for any master on fmpy: set inputs, step, get outputs, preallocated buffers, nothing else.

    Gauss-Seidel order as the orchestrator's (arm, human, estimator, controller); returns steps/s and each FMU's
    doStep time in µs.
    """
    order = ["arm", "human", "estimator", "controller"]
    slaves, directories, buffers = {}, [], {}
    try:
        for name in order:
            md = read_fmu(package.fmus[name], name)
            directory = extract(str(package.fmus[name]))
            directories.append(directory)
            slave = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)  # fmt: skip
            slave.instantiate()
            slave.setupExperiment(startTime=package.start)
            slave.enterInitializationMode()
            vr = {v.name: v.valueReference for v in md.modelVariables}
            for parameter, value in package.parameters.get(name, {}).items():
                setter = {float: slave.setReal, int: slave.setInteger, bool: slave.setBoolean, str: slave.setString}
                setter[type(value)]([vr[parameter]], [value])
            slave.exitInitializationMode()
            slaves[name] = (slave, vr)
        outputs: dict[str, list[str]] = {n: [] for n in order}
        inputs: dict[str, list[tuple[str, str, str]]] = {n: [] for n in order}
        for c in package.connections:
            if c.source.variable not in outputs[c.source.instance]:
                outputs[c.source.instance].append(c.source.variable)
            inputs[c.target.instance].append((c.target.variable, c.source.instance, c.source.variable))
        for name in order:
            slave, vr = slaves[name]
            out_names, in_list = outputs[name], inputs[name]
            buffers[name] = (
                (fmi2ValueReference * len(in_list))(*[vr[v] for v, _, _ in in_list]),
                (fmi2Real * len(in_list))(),
                (fmi2ValueReference * len(out_names))(*[vr[v] for v in out_names]),
                (fmi2Real * len(out_names))(),
            )
        routes = {name: [(i, buffers[src][3], outputs[src].index(var)) for i, (_, src, var) in enumerate(inputs[name])]
                  for name in order}  # fmt: skip
        step_time = {n: 0.0 for n in order}
        h, t = package.step, package.start
        started = clock.perf_counter()
        for n in range(steps):
            now = t + n * h
            for name in order:
                slave, _ = slaves[name]
                in_vr, in_values, out_vr, out_values = buffers[name]
                for i, source, k in routes[name]:
                    in_values[i] = source[k]
                if len(in_values):
                    slave.fmi2SetReal(slave.component, in_vr, len(in_values), in_values)
                slave.fmi2GetReal(slave.component, out_vr, len(out_values), out_values)
            arm_in_vr, arm_in, _, _ = buffers["arm"]  # the loop back to the arm, as the orchestrator does
            for i, source, k in routes["arm"]:
                arm_in[i] = source[k]
            slaves["arm"][0].fmi2SetReal(slaves["arm"][0].component, arm_in_vr, len(arm_in), arm_in)
            for name in order:
                slave = slaves[name][0]
                before = clock.perf_counter()
                slave.fmi2DoStep(slave.component, now, h, 1)
                step_time[name] += clock.perf_counter() - before
        wall = clock.perf_counter() - started
        return steps / wall, {n: 1e6 * v / steps for n, v in step_time.items()}
    finally:
        for slave, _ in slaves.values():
            slave.terminate()
            slave.freeInstance()
        for directory in directories:
            shutil.rmtree(directory, ignore_errors=True)


_ENGINE_CHILD = """
import json, os, sys
sys.path.insert(0, {repo!r})
os.sched_setaffinity(0, {{min(os.sched_getaffinity(0))}})  # pinned to one core: the engines' best setting here
from orchestrator import engines
run = engines.run_libcosim if {engine!r} == "libcosim" else engines.run_ecos
trace = run({ssp!r}, [], {step!r}, {stop!r}, record=False)
print(json.dumps(trace.steps / trace.wall_time))
"""


def _engine(engine: str, ssp: Path, step: float, steps: int) -> float:
    code = _ENGINE_CHILD.format(repo=str(Path(__file__).resolve().parent.parent), engine=engine, ssp=str(ssp),
                                step=step, stop=steps * step)  # fmt: skip
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=3600)
    if completed.returncode != 0:
        raise RuntimeError(f"{engine} failed: {completed.stderr.strip().splitlines()[-1:]}")
    return float(completed.stdout.strip().splitlines()[-1])


def run(out: Path, steps: int = 20_000, repeat: int = 3, scenario: Path = SCENARIO, quiet: bool = False
        ) -> dict[str, Any]:  # fmt: skip
    """Run every contender ``repeat`` times; return (and write) the medians and ratios."""
    from .engines import require_engines
    from .outputs import OutputFolder

    loaded = load(scenario)
    OutputFolder.check(out)
    require_engines()
    from .progress import Progress

    progress = Progress(5 * repeat + 2, "bench", quiet, unit="run")  # the export, 5 contenders per repeat, case 1
    with OutputFolder(out) as folder:
        try:
            result = _measure(folder, loaded, scenario, steps, repeat, progress)
        finally:
            progress.close()
        folder.commit()
    return result


def _measure(folder, loaded, scenario: Path, steps: int, repeat: int, progress) -> dict[str, Any]:
    ssp_dir = folder.path("ssp")
    export(loaded, ssp_dir)
    progress(1)
    package = read_ssp(ssp_dir / "system.ssp")
    figures: dict[str, list[float]] = {"orchestrator": [], "orchestrator_jacobi": [], "bare_loop": [],
                                       "libcosim": [], "ecos": []}  # fmt: skip
    do_step_us: list[dict[str, float]] = []
    try:
        for _ in range(repeat):
            figures["orchestrator"].append(_orchestrator(package, loaded.record, steps, "gauss-seidel"))
            figures["orchestrator_jacobi"].append(_orchestrator(package, loaded.record, steps, "jacobi"))
            rate, per_fmu = _bare_loop(package, steps)
            figures["bare_loop"].append(rate)
            do_step_us.append(per_fmu)
            figures["libcosim"].append(_engine("libcosim", ssp_dir / "system.ssp", package.step, steps))
            figures["ecos"].append(_engine("ecos", ssp_dir / "system.ssp", package.step, steps))
            progress(progress.done + 5)
    finally:
        package.cleanup()
    medians = {k: statistics.median(v) for k, v in figures.items()}
    started = clock.perf_counter()
    case1 = subprocess.run([sys.executable, "-m", "orchestrator", str(scenario.parent / "case1.yaml"), "--out",
                            str(folder.path("case1")), "--quiet"], capture_output=True, text=True)  # fmt: skip
    end_to_end = clock.perf_counter() - started
    result = {
        "steps": steps, "repeat": repeat, "step_size": package.step, "scenario": str(scenario),
        "steps_per_second": medians, "all_runs": figures,
        "do_step_us": {n: statistics.median(d[n] for d in do_step_us) for n in do_step_us[0]},
        "ratios": {
            "orchestrator_cost_per_step_over_bare": medians["bare_loop"] / medians["orchestrator"],
            "orchestrator_over_libcosim": medians["orchestrator"] / medians["libcosim"],
            "orchestrator_over_ecos": medians["orchestrator"] / medians["ecos"],
        },
        "case1_end_to_end_s": end_to_end, "case1_exit_code": case1.returncode,
        "settings": {"libcosim": "pinned to one core", "ecos": "pinned to one core",
                     "orchestrator": "as users run it, recording the scenario's signals", "cpu_count": os.cpu_count()},
    }  # fmt: skip
    atomic_write(folder.path("bench.json"), json.dumps(result, indent=2) + "\n")
    return result


def table(result: dict[str, Any]) -> str:
    rates = result["steps_per_second"]
    lines = [f"{result['steps']} macro steps of {result['step_size'] * 1e3:g} ms, median of {result['repeat']}",
             f"{'contender':<22} {'steps/s':>10}", *[f"{k:<22} {v:>10.0f}" for k, v in rates.items()], "",
             "FMU doStep alone (µs): " + ", ".join(f"{k} {v:.1f}" for k, v in result["do_step_us"].items()), ""]
    lines += [f"{k}: {v:.3f}" for k, v in result["ratios"].items()]
    lines.append(f"case 1 end to end (FMUs built): {result['case1_end_to_end_s']:.1f} s")
    return "\n".join(lines)
