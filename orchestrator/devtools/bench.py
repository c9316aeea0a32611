"""The speed benchmark: one sitting, every figure a ratio measured in it. Prints a table and writes ``bench.json``.

What it compares, on case 1's predicting system (``scenarios/case1_jacobi.yaml``'s, exported to SSP, which is what
libcosim and Ecos run), each contender with its setup (extraction, instantiation, initialisation) outside the timed
loop, reading the same outputs and recording the same signals:

- this master, Gauss-Seidel and Jacobi; and Gauss-Seidel on the same system with every component its FMI 3.0 FMU
  (``python -m fmus build --fmi 3``; the estimator's network baked in the same way);
- a bare loop on fmpy's ``FMU2Slave`` (its Python wrapper per FMI call), the same exchange and recording;
- the same loop on the FMUs' own functions through ctypes (no wrapper): the floor for any master in Python;
- libcosim and Ecos (Jacobi masters), pinned to one core, recording the same signals;
- per FMU, the time of its calls (set, get, doStep) in the floor loop, so that outputs computed when read count;
- the models alone: the FMUs' own Python classes called in one Python loop with the same calls and no FMI layer
  (:mod:`orchestrator.devtools.floor`), the floor of this design (Python models behind a C FMI interface); and their
  arithmetic alone (``compute_outputs`` and ``advance`` called directly, the values moved straight into and out of
  the models' variables), the floor of any interface to these models;
- a pure-Python calibration loop, so that a CPU time per step can be compared across machines and commits;
- with ``baseline`` (an older checkout with its own ``.venv``): that code's CPU per step and case 1 end to end,
  side by side;
- case 1 end to end, and with ``sweep`` the shipped stiffness sweep with one and two workers.

It is a script that prints figures, not a test: nothing here asserts a speed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time as clock
from pathlib import Path
from typing import Any, Callable

from orchestrator.core import algorithms
from orchestrator.core.algorithm_kinds import NAMES as ALGORITHMS
from orchestrator.core.master import Master, communication_time
from orchestrator.core.recording import Recorder
from orchestrator.core.traces import TraceStore
from orchestrator.devtools.baseline_child import CALIBRATION_ITERATIONS, calibration  # one loop in both processes
from orchestrator.devtools.floor import models_alone
from orchestrator.interop.engines import ENGINES
from orchestrator.interop.ssp import export, read_ssp
from orchestrator.process.owners import make_temporary
from orchestrator.process.signals import StopRequested
from orchestrator.scenario import load
from orchestrator.storage.results import atomic_write

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "case1_jacobi.yaml"

#: each sweep (1 and 2 workers) runs this many times, alternating; a sweep takes 15 to 30 s
SWEEP_REPEAT = 3
#: the CPU per step of this code and of a --baseline checkout, alternating, this many times each (a few seconds
#: each; a shared machine's speed wanders by a quarter between runs, and the best of five is steadier than of three)
BASELINE_REPEAT = 5


# ---------------------------------------------------------------------------------------------------------------
# the contenders
# ---------------------------------------------------------------------------------------------------------------


def paced_at_1khz(system, steps: int) -> dict[str, Any]:
    """The pacing's statistics (orchestrator.core.pacing) of ``steps`` steps of ``system`` released at 1 kHz of wall
    clock (a real-time factor of step / 1 ms): the lateness a controller FMU would see beside hardware here."""
    from orchestrator.core.pacing import RealTime

    system.stop = system.start + steps * system.step
    system.realtime = RealTime(system.step / 1e-3)
    return Master(system).run().realtime


def _orchestrator(system) -> tuple[float, float]:
    """Wall and CPU seconds per step of this master's step loop."""
    result = Master(system).run()
    if not result.complete:
        raise RuntimeError(f"the orchestrator's run failed: {result.fault}")
    return result.stepping_time / result.steps, result.stepping_cpu / result.steps


def _as_fmi3(system, folder: Path):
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


def _bare(system, raw: bool, per_fmu: dict[str, float] | None = None) -> tuple[float, float]:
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


def _engine(engine: str, ssp: Path, signals: list[str], step: float, steps: int) -> float:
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


def _baseline_step(checkout: Path, python: Path, network_folder: Path, steps: int, algorithm: str) -> dict:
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


def _marginal_cpu(system, steps: int) -> float:
    """CPU seconds per step of this master, whole runs (setup included) of two lengths differenced: the same
    measure the baseline child takes of the older code."""

    def cpu(stop: float) -> tuple[float, int]:
        system.stop = stop
        started = clock.process_time()
        result = Master(system).run()
        return clock.process_time() - started, result.steps

    (short, n_short), (long, n_long) = cpu(system.start + 1.0), cpu(system.start + 1.0 + steps * system.step)
    return (long - short) / (n_long - n_short)


def _end_to_end(python: Path, checkout: Path, out: Path) -> float:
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
        command + ["--quiet"] if _has_quiet(python, checkout) else command,
        capture_output=True,
        text=True,
        cwd=str(checkout),
        timeout=3600,
    )
    elapsed = clock.perf_counter() - started
    if completed.returncode != 0:
        raise RuntimeError(f"case 1 failed in {checkout}: {completed.stderr.strip().splitlines()[-1:]}")
    return elapsed


def _has_quiet(python: Path, checkout: Path) -> bool:
    done = subprocess.run(
        [str(python), "-m", "orchestrator", "run", "--help"],
        capture_output=True,
        text=True,
        cwd=str(checkout),
        timeout=120,
    )
    return "--quiet" in done.stdout


def _sweep(out: Path, workers: int) -> dict:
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


# ---------------------------------------------------------------------------------------------------------------
# the bench
# ---------------------------------------------------------------------------------------------------------------


class _StopBetweenMeasurements:
    """The bench's progress, which also ends the bench between two measurements once a stop is asked for (never
    inside one: a signal raised in the FMUs' code made their step fail)."""

    def __init__(self, progress, should_stop) -> None:
        self.progress, self.should_stop = progress, should_stop

    @property
    def done(self) -> int:
        return self.progress.done

    def __call__(self, done: int) -> None:
        self.progress(done)
        reason = self.should_stop() if self.should_stop is not None else None
        if reason:
            raise StopRequested(reason)

    def close(self) -> None:
        self.progress.close()


def run(
    out: Path,
    steps: int = 20_000,
    repeat: int = 3,
    scenario: Path = SCENARIO,
    quiet: bool = False,
    baseline: Path | None = None,
    sweep: bool = False,
    should_stop=None,
) -> dict[str, Any]:
    """Run every contender ``repeat`` times (alternating, the best kept: the least disturbed by the machine's other
    work); return (and write) the figures and their ratios. ``should_stop`` (a signal's reason) ends the bench
    between two measurements (:class:`StopRequested`), with nothing written."""
    from orchestrator.interop.engines import require_engines
    from orchestrator.progress import Progress
    from orchestrator.storage.outputs import OutputFolder

    loaded = load(scenario)
    OutputFolder.check(out)
    require_engines()
    if baseline is not None:
        baseline = Path(baseline).resolve()
        if not (baseline / ".venv" / "bin" / "python").is_file() or not (baseline / "orchestrator").is_dir():
            from orchestrator.errors import InputError

            raise InputError(
                f"{baseline}: --baseline must be a phri-cosim checkout with its own .venv "
                "(git worktree add DIR COMMIT; cd DIR; python3 -m venv .venv; .venv/bin/pip install -e .)"
            )
    total = 1 + repeat * 11 + 1 + (2 * BASELINE_REPEAT + 1 if baseline else 0) + (2 * SWEEP_REPEAT if sweep else 0)
    progress = _StopBetweenMeasurements(Progress(total, "bench", quiet, unit="run"), should_stop)
    with OutputFolder(out, [scenario], about={"command": "bench"}) as folder:
        # the commands the bench runs in a process of their own write their results folders in a scratch folder
        # (a results folder is never inside another command's staging folder); case 1's go into the bench's
        scratch = make_temporary("phri-bench-")  # named and recorded as this process's
        try:
            result = _measure(folder, loaded, scenario, steps, repeat, progress, baseline, sweep, scratch)
            for name in ("case1", "case1_baseline"):
                if (scratch / name).is_dir():
                    shutil.move(scratch / name, folder.path(name))
        finally:
            progress.close()
            shutil.rmtree(scratch, ignore_errors=True)
        folder.commit()
    return result


def _measure(
    folder, loaded, scenario: Path, steps: int, repeat: int, progress, baseline: Path | None, sweep: bool, scratch: Path
) -> dict[str, Any]:
    exported = folder.sub("ssp")
    export(loaded, exported)
    ssp_dir = exported.staging
    progress(progress.done + 1)
    package = read_ssp(ssp_dir / "system.ssp")
    record = loaded.record
    signals = [str(s) for s in record]

    def system(algorithm: str):
        made = package.system(algorithm, record)
        made.stop = made.start + steps * made.step
        return made

    fmi3_system = _as_fmi3(system("gauss-seidel"), scratch)

    wall: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    per_fmu: list[dict[str, float]] = []
    calibrations, marginal, alone, arithmetic = [], [], [], []

    def keep(name: str, figures: tuple[float, float]) -> None:
        wall.setdefault(name, []).append(figures[0])
        cpu.setdefault(name, []).append(figures[1])
        progress(progress.done + 1)

    try:
        for _ in range(repeat):
            for algorithm in ALGORITHMS:
                tag = "gs" if algorithm == "gauss-seidel" else "jacobi"
                keep(f"orchestrator_{tag}", _orchestrator(system(algorithm)))
                keep(f"bare_fmpy_{tag}", _bare(system(algorithm), raw=False))
                keep(f"raw_ctypes_{tag}", _bare(system(algorithm), raw=True))
            keep("orchestrator_gs_fmi3", _orchestrator(fmi3_system))
            fmus: dict[str, float] = {}
            _bare(system("gauss-seidel"), raw=True, per_fmu=fmus)
            per_fmu.append(fmus)
            progress(progress.done + 1)
            for engine in ENGINES:
                wall.setdefault(engine, []).append(
                    _engine(engine, ssp_dir / "system.ssp", signals, package.step, steps)
                )
                progress(progress.done + 1)
            calibrations.append(calibration())
            marginal.append(_marginal_cpu(system("gauss-seidel"), steps // 2))
            floors = models_alone(system("gauss-seidel"), steps // 2)
            alone.append(floors["us_per_step"])
            arithmetic.append(floors["arithmetic_us_per_step"])
            progress(progress.done + 1)
        best_wall = {k: min(v) for k, v in wall.items()}
        best_cpu = {k: min(v) for k, v in cpu.items()}
        calibration_s = min(calibrations)
        result: dict[str, Any] = {
            "steps": steps,
            "repeat": repeat,
            "step_size": package.step,
            "scenario": str(scenario),
            "us_per_step_wall": {k: 1e6 * v for k, v in best_wall.items()},
            "us_per_step_cpu": {k: 1e6 * v for k, v in best_cpu.items()},
            "all_runs_wall_us": {k: [1e6 * x for x in v] for k, v in wall.items()},
            "fmu_calls_us_per_step": {n: min(d[n] for d in per_fmu) for n in per_fmu[0]},
            "calibration_s": calibration_s,
            "marginal_cpu_us_per_step": 1e6 * min(marginal),
            "cpu_per_step_in_calibration_iterations": min(marginal) / (calibration_s / CALIBRATION_ITERATIONS),
            "models_alone_us_per_step_cpu": min(alone),
            "arithmetic_alone_us_per_step_cpu": min(arithmetic),
            # 5 s of wall clock at most: the lateness's distribution, not a speed
            "realtime_1khz": paced_at_1khz(system("gauss-seidel"), min(steps, 5000)),
        }
        ratios = {
            "orchestrator_over_bare_fmpy_gs": best_wall["orchestrator_gs"] / best_wall["bare_fmpy_gs"],
            "fmi3_over_fmi2_orchestrator_gs": best_cpu["orchestrator_gs_fmi3"] / best_cpu["orchestrator_gs"],
            "orchestrator_over_bare_fmpy_jacobi": best_wall["orchestrator_jacobi"] / best_wall["bare_fmpy_jacobi"],
            "orchestrator_over_raw_ctypes_gs": best_wall["orchestrator_gs"] / best_wall["raw_ctypes_gs"],
            "orchestrator_over_raw_ctypes_jacobi": best_wall["orchestrator_jacobi"] / best_wall["raw_ctypes_jacobi"],
            "libcosim_over_orchestrator_jacobi": best_wall["libcosim"] / best_wall["orchestrator_jacobi"],
            "ecos_over_orchestrator_jacobi": best_wall["ecos"] / best_wall["orchestrator_jacobi"],
            "orchestrator_over_models_alone_gs": 1e6 * best_cpu["orchestrator_gs"] / min(alone),
            "raw_ctypes_over_models_alone_gs": 1e6 * best_cpu["raw_ctypes_gs"] / min(alone),
            "orchestrator_over_arithmetic_alone_gs": 1e6 * best_cpu["orchestrator_gs"] / min(arithmetic),
            "raw_ctypes_over_arithmetic_alone_gs": 1e6 * best_cpu["raw_ctypes_gs"] / min(arithmetic),
            "models_alone_over_arithmetic_alone": min(alone) / min(arithmetic),
        }
        result["ratios"] = ratios
        result["case1_end_to_end_s"] = _end_to_end(Path(sys.executable), REPO, scratch / "case1")
        progress(progress.done + 1)
        if baseline is not None:
            python = baseline / ".venv" / "bin" / "python"
            network_folder = scratch / "case1"  # a network file both codes read
            old, new = [], []
            for _ in range(
                BASELINE_REPEAT
            ):  # alternating, the best of each; each code in a fresh process, by one script
                old.append(_baseline_step(baseline, python, network_folder, steps // 2, "gauss-seidel"))
                progress(progress.done + 1)
                new.append(_baseline_step(REPO, Path(sys.executable), network_folder, steps // 2, "gauss-seidel"))
                progress(progress.done + 1)
            old_cpu, new_cpu = min(o["cpu_per_step"] for o in old), min(n["cpu_per_step"] for n in new)
            old_e2e = _end_to_end(python, baseline, scratch / "case1_baseline")
            progress(progress.done + 1)
            result["baseline"] = {
                "checkout": str(baseline),
                "marginal_cpu_us_per_step": 1e6 * old_cpu,
                "cpu_per_step_in_calibration_iterations": old_cpu
                / (min(o["calibration"] for o in old) / CALIBRATION_ITERATIONS),
                "this_marginal_cpu_us_per_step": 1e6 * new_cpu,
                "this_cpu_per_step_in_calibration_iterations": new_cpu
                / (min(n["calibration"] for n in new) / CALIBRATION_ITERATIONS),
                "cpu_per_step_ratio": new_cpu / old_cpu,
                "case1_end_to_end_s": old_e2e,
                "case1_end_to_end_ratio": result["case1_end_to_end_s"] / old_e2e,
            }
        if sweep:
            ones, twos = [], []
            for _ in range(SWEEP_REPEAT):  # alternating, the fastest of each kept, as for the step loops
                ones.append(_sweep(scratch / "sweep_1", 1))
                progress(progress.done + 1)
                twos.append(_sweep(scratch / "sweep_2", 2))
                progress(progress.done + 1)
            one, two = (min(runs, key=lambda r: r["seconds"]) for runs in (ones, twos))
            result["sweep"] = {
                "one_worker": one,
                "two_workers": two,
                "speedup": one["seconds"] / two["seconds"],
                "all_runs_s": {"one_worker": [r["seconds"] for r in ones], "two_workers": [r["seconds"] for r in twos]},
            }
        result["settings"] = {
            "libcosim": "pinned to one core",
            "ecos": "pinned to one core",
            "timing": "step loops only; setup outside; the best of the repeats",
            "cpu_count": os.cpu_count(),
        }
        atomic_write(folder.path("bench.json"), json.dumps(result, indent=2) + "\n")
        return result
    finally:
        package.cleanup()


def table(result: dict[str, Any]) -> str:
    wall, cpu = result["us_per_step_wall"], result["us_per_step_cpu"]
    lines = [
        f"{result['steps']} steps of {result['step_size'] * 1e3:g} ms, the best of {result['repeat']}, step loops "
        "only (setup outside)",
        f"{'contender':<22} {'µs/step wall':>13} {'µs/step CPU':>12}",
    ]
    for name in wall:
        lines.append(f"{name:<22} {wall[name]:>13.1f} {cpu[name] if name in cpu else float('nan'):>12.1f}")
    lines += [
        "",
        "per FMU, its calls in the floor loop (set + get + doStep, µs/step): "
        + ", ".join(f"{k} {v:.1f}" for k, v in result["fmu_calls_us_per_step"].items()),
        "",
    ]
    if "models_alone_us_per_step_cpu" in result:  # the floors: the models' Python in one loop, no FMI layer
        lines += [
            f"the models alone (their Python in one loop, the same calls, no FMI): "
            f"{result['models_alone_us_per_step_cpu']:.1f} µs/step CPU"
        ]
    if "arithmetic_alone_us_per_step_cpu" in result:
        lines += [
            f"their arithmetic alone (compute_outputs and advance, the values moved directly): "
            f"{result['arithmetic_alone_us_per_step_cpu']:.1f} µs/step CPU"
        ]
    lines.append("")
    lines += [f"{k}: {v:.3f}" for k, v in result["ratios"].items()]
    lines.append(
        f"CPU per step (marginal to setup): {result['marginal_cpu_us_per_step']:.1f} µs, the time of "
        f"{result['cpu_per_step_in_calibration_iterations']:.0f} iterations of the calibration loop"
    )
    if "baseline" in result:
        b = result["baseline"]
        lines.append(
            f"baseline {b['checkout']}: {b['marginal_cpu_us_per_step']:.1f} µs/step CPU against "
            f"{b['this_marginal_cpu_us_per_step']:.1f} here: ratio {b['cpu_per_step_ratio']:.3f}; case 1 "
            f"end to end {b['case1_end_to_end_s']:.1f} s against {result['case1_end_to_end_s']:.1f} s: ratio "
            f"{b['case1_end_to_end_ratio']:.3f}"
        )
    lines.append(f"case 1 end to end (FMUs built): {result['case1_end_to_end_s']:.1f} s")
    if (
        "realtime_1khz" in result
    ):  # the lateness of case 1's predicting system paced at 1 kHz (orchestrator.core.pacing)
        paced, late = result["realtime_1khz"], result["realtime_1khz"]["lateness_ms"]
        lines.append(
            f"paced at 1 kHz: achieved x{paced['achieved_factor']:.4f}, {paced['deadline_misses']} of "
            f"{paced['deadlines']} deadlines missed, lateness median {late['median']:.3g} ms, p99 "
            f"{late['p99']:.3g} ms, max {late['max']:.3g} ms"
        )
    if "sweep" in result:
        s = result["sweep"]
        lines.append(
            f"stiffness sweep (the fastest of {len(s['all_runs_s']['one_worker'])}): "
            f"{s['one_worker']['seconds']:.1f} s with 1 worker, {s['two_workers']['seconds']:.1f} s "
            f"with 2: {s['speedup']:.2f} x; overhead per variant beyond its stepping "
            f"{s['one_worker']['overhead_s']['mean']:.2f} s (1 worker), "
            f"{s['two_workers']['overhead_s']['mean']:.2f} s (2); in CPU seconds "
            f"{s['one_worker']['overhead_cpu_s']['mean']:.2f} s and {s['two_workers']['overhead_cpu_s']['mean']:.2f} s"
        )
    return "\n".join(lines)
