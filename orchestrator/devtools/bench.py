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
import sys
from pathlib import Path
from typing import Any

from orchestrator.core.algorithm_kinds import NAMES as ALGORITHMS
from orchestrator.devtools.baseline_child import CALIBRATION_ITERATIONS, calibration  # one loop in both processes
from orchestrator.devtools.contenders import (
    REPO,
    as_fmi3,
    bare_loop,
    baseline_step,
    end_to_end,
    engine_step,
    marginal_cpu,
    orchestrator_step,
    paced_at_1khz,
    sweep_seconds,
)
from orchestrator.devtools.floor import models_alone
from orchestrator.interop.engines import ENGINES
from orchestrator.interop.ssp import export, read_ssp
from orchestrator.process.owners import make_temporary
from orchestrator.process.signals import StopRequested
from orchestrator.scenario import load
from orchestrator.storage.results import atomic_write

SCENARIO = REPO / "scenarios" / "case1_jacobi.yaml"

#: each sweep (1 and 2 workers) runs this many times, alternating; a sweep takes 15 to 30 s
SWEEP_REPEAT = 3
#: the CPU per step of this code and of a --baseline checkout, alternating, this many times each (a few seconds
#: each; a shared machine's speed wanders by a quarter between runs, and the best of five is steadier than of three)
BASELINE_REPEAT = 5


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

    fmi3_system = as_fmi3(system("gauss-seidel"), scratch)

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
                keep(f"orchestrator_{tag}", orchestrator_step(system(algorithm)))
                keep(f"bare_fmpy_{tag}", bare_loop(system(algorithm), raw=False))
                keep(f"raw_ctypes_{tag}", bare_loop(system(algorithm), raw=True))
            keep("orchestrator_gs_fmi3", orchestrator_step(fmi3_system))
            fmus: dict[str, float] = {}
            bare_loop(system("gauss-seidel"), raw=True, per_fmu=fmus)
            per_fmu.append(fmus)
            progress(progress.done + 1)
            for engine in ENGINES:
                wall.setdefault(engine, []).append(
                    engine_step(engine, ssp_dir / "system.ssp", signals, package.step, steps)
                )
                progress(progress.done + 1)
            calibrations.append(calibration())
            marginal.append(marginal_cpu(system("gauss-seidel"), steps // 2))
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
        result["case1_end_to_end_s"] = end_to_end(Path(sys.executable), REPO, scratch / "case1")
        progress(progress.done + 1)
        if baseline is not None:
            python = baseline / ".venv" / "bin" / "python"
            network_folder = scratch / "case1"  # a network file both codes read
            old, new = [], []
            for _ in range(
                BASELINE_REPEAT
            ):  # alternating, the best of each; each code in a fresh process, by one script
                old.append(baseline_step(baseline, python, network_folder, steps // 2, "gauss-seidel"))
                progress(progress.done + 1)
                new.append(baseline_step(REPO, Path(sys.executable), network_folder, steps // 2, "gauss-seidel"))
                progress(progress.done + 1)
            old_cpu, new_cpu = min(o["cpu_per_step"] for o in old), min(n["cpu_per_step"] for n in new)
            old_e2e = end_to_end(python, baseline, scratch / "case1_baseline")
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
                ones.append(sweep_seconds(scratch / "sweep_1", 1))
                progress(progress.done + 1)
                twos.append(sweep_seconds(scratch / "sweep_2", 2))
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
