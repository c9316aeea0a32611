"""Command line of the orchestrator.

    python -m orchestrator SCENARIO.yaml [--out DIR]     run every phase of a scenario
    python -m orchestrator check SCENARIO.yaml           validate without running
    python -m orchestrator export-ssp SCENARIO.yaml --out DIR    the predicting wiring as DIR/system.ssp
    python -m orchestrator run-ssp FILE.ssp [--out DIR]  run an SSP package with this master
    python -m orchestrator compare-engines DIR           run DIR/system.ssp in libcosim and Ecos, compare
    python -m orchestrator container DIR [--out FILE]    DIR/system.ssp as one container FMU (DIR/container.fmu)
    python -m orchestrator bench --out DIR               speed: this master, a bare fmpy loop, libcosim, Ecos
    python -m orchestrator sweep FILE --out DIR [--scheduler ADDRESS] [--workers N]   a study on dask.distributed

Exit codes: 0 done, 1 a fault during the run (results so far kept, marked incomplete), 2 bad input.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from . import pipeline
from .master import SetupError
from .scenario import FitPhase, ScenarioError, load

COMMANDS = ("run", "check", "export-ssp", "run-ssp", "compare-engines", "container", "bench", "sweep")


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, "run")
    parser = argparse.ArgumentParser(prog="python -m orchestrator", description="phri-cosim co-simulation master")
    commands = parser.add_subparsers(dest="command", required=True)
    run_parser = commands.add_parser("run", help="run a scenario (the default command)")
    run_parser.add_argument("scenario", type=Path)
    run_parser.add_argument("--out", type=Path, help="output folder (default results/<scenario name>)")
    run_parser.add_argument("--quiet", action="store_true", help="no progress bar")
    run_parser.add_argument("--workers", type=int, help="processes for the runs of a phase (default: one per core)")
    check_parser = commands.add_parser("check", help="validate a scenario without running it")
    check_parser.add_argument("scenario", type=Path)
    export_parser = commands.add_parser("export-ssp", help="write the predicting wiring as an SSP 1.0 package")
    export_parser.add_argument("scenario", type=Path)
    export_parser.add_argument("--out", type=Path, required=True, help="folder for system.ssp and reference.csv")
    export_parser.add_argument("--quiet", action="store_true")
    run_ssp_parser = commands.add_parser("run-ssp", help="run an SSP package")
    run_ssp_parser.add_argument("ssp", type=Path)
    run_ssp_parser.add_argument("--out", type=Path, help="output folder (default results/<package name>)")
    run_ssp_parser.add_argument("--algorithm", choices=("jacobi", "gauss-seidel"), default="jacobi")
    compare_parser = commands.add_parser("compare-engines", help="run an exported package in libcosim and Ecos")
    compare_parser.add_argument("directory", type=Path, help="a folder written by export-ssp")
    container_parser = commands.add_parser("container", help="combine an exported package's FMUs into one container "
                                                             "FMU (fmu-manipulation-toolbox)")  # fmt: skip
    container_parser.add_argument("directory", type=Path, help="a folder written by export-ssp")
    container_parser.add_argument("--out", type=Path, help="the container FMU (default DIRECTORY/container.fmu)")
    bench_parser = commands.add_parser("bench", help="the speed benchmark (prints a table, writes DIR/bench.json)")
    bench_parser.add_argument("--out", type=Path, required=True)
    bench_parser.add_argument("--steps", type=int, default=20_000)
    bench_parser.add_argument("--repeat", type=int, default=3)
    sweep_parser = commands.add_parser("sweep", help="run every variant of a sweep file on dask.distributed")
    sweep_parser.add_argument("sweep", type=Path)
    sweep_parser.add_argument("--out", type=Path, required=True)
    sweep_parser.add_argument("--scheduler", help="address of a running dask scheduler (default: a local cluster)")
    sweep_parser.add_argument("--workers", type=int, help="local cluster: worker processes (default: one per core)")
    sweep_parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    if args.command == "sweep":
        return _sweep(args)
    if args.command == "bench":
        from . import bench

        print(bench.table(bench.run(args.out, args.steps, args.repeat)))
        return 0
    if args.command == "run-ssp":
        return _run_ssp(args.ssp, args.out, args.algorithm)
    if args.command == "container":
        from .container import ContainerError, SspError, build_container

        try:
            print(f"wrote {build_container(args.directory, args.out)}")
        except (ContainerError, SspError, OSError) as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        return 0
    if args.command == "compare-engines":
        from .engines import compare

        print(f"{'engine':<10} {'worst deviation / range':>24} {'steps':>7} {'wall s':>8}")
        worst = 0.0
        for engine, deviation, wall, steps in compare(args.directory):
            print(f"{engine:<10} {deviation:>24.3g} {steps:>7} {wall:>8.2f}")
            worst = max(worst, deviation)
        return 0 if worst < 1e-9 else 1
    try:
        scenario = load(args.scenario)
        if args.command == "check":
            masters = [master for _, master in pipeline.check(scenario, Path("results") / scenario.name)]
            print(f"{args.scenario}: ok ({len(masters)} simulation(s), {len(scenario.phases)} phase(s))")
            for line in sorted({i for m in masters for i in m.unconnected_inputs}):
                print(f"  unconnected input (kept at its start value): {line}")
            return 0
        if args.command == "export-ssp":
            from .ssp import export

            ssp_path, reference = export(scenario, args.out, None)
            print(f"wrote {ssp_path} and {reference}")
            return 0
        return _run(scenario, args.out or Path("results") / scenario.name, args.quiet, args.workers)
    except (ScenarioError, SetupError) as error:
        problems = getattr(error, "problems", [str(error)])
        for problem in problems:
            print(f"error: {problem if problem.startswith(str(args.scenario)) else f'{args.scenario}: {problem}'}",
                  file=sys.stderr)  # fmt: skip
        return 2


def _sweep(args) -> int:
    from . import sweep

    try:
        study = sweep.load_sweep(args.sweep)
        rows = sweep.run(study, args.out, args.scheduler, args.workers, progress=not args.quiet)
    except (ScenarioError, SetupError) as error:
        for problem in getattr(error, "problems", [str(error)]):
            print(f"error: {problem}", file=sys.stderr)
        return 2
    failed = [r for r in rows if r["status"] != "complete"]
    print(f"{len(rows)} variants, {len(rows) - len(failed)} complete, {len(failed)} failed: {args.out / 'sweep.csv'}")
    for row in failed:
        print(f"  {row['variant']}: {row['error']}")
    return 0


def _run_ssp(path: Path, out: Path | None, algorithm: str) -> int:
    from .ssp import SspError, run_ssp

    try:
        csv, complete, fault = run_ssp(path, out or Path("results") / path.stem, algorithm)
    except (SspError, SetupError) as error:
        for problem in getattr(error, "problems", [str(error)]):
            print(f"error: {problem}", file=sys.stderr)
        return 2
    print(f"wrote {csv}")
    if not complete:
        print(f"error: {fault} (results up to that point kept, marked incomplete)", file=sys.stderr)
        return 1
    return 0


def _run(scenario, out: Path, quiet: bool, workers: int | None = None) -> int:
    from tqdm import tqdm

    total = sum(len(p.runs) * round(((p.stop or scenario.stop) - scenario.start) / scenario.step)
                for p in scenario.phases if not isinstance(p, FitPhase))  # fmt: skip
    bar = tqdm(total=total, unit="step", unit_scale=True, disable=quiet or None, desc=scenario.name, leave=False)
    last = [0]

    def progress(done: int) -> None:
        bar.update(done - last[0])
        last[0] = done

    stopped: list[str] = []

    def on_signal(number: int, frame) -> None:
        stopped.append(f"stopped by {signal.Signals(number).name}")  # the master ends the run after this step

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        outcome = pipeline.run(scenario, out, progress, lambda: stopped[0] if stopped else None, workers)
    finally:
        bar.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    print(summary(outcome))
    if not outcome.complete:
        print(f"error: {outcome.fault} (results up to that point kept in {out}, marked incomplete)", file=sys.stderr)
        return 1
    return 0


def summary(outcome: pipeline.Outcome) -> str:
    """The table printed at the end of a run."""
    lines = [f"results in {outcome.out}", "", f"{'phase':<22} {'run':<16} {'steps':>8} {'wall s':>8} {'steps/s':>9}  status"]
    for phase in outcome.phases:
        if phase.kind == "fit":
            fit = phase.fit
            lines.append(f"{phase.name:<22} {'(fit)':<16} {fit['samples']:>8} {'':>8} {'':>9}  "
                         f"{fit['method']}, {fit['nodes']} nodes, {fit['epochs']} epoch(s), MSE {fit['mse']:.3g}")
            continue
        for run_name, result in phase.runs.items():
            rate = result.steps / result.wall_time if result.wall_time > 0 else float("nan")
            status = "complete" if result.complete else f"INCOMPLETE: {result.fault}"
            lines.append(f"{phase.name:<22} {run_name or '-':<16} {result.steps:>8} {result.wall_time:>8.2f} "
                         f"{rate:>9.0f}  {status}")  # fmt: skip
    metrics = outcome.metrics
    keys = [k for k in ("impedance", "proposed", "proposed_adaptive") if k in metrics]
    if keys:
        lines += ["", f"metrics over t in [{metrics['window'][0]:g}, {metrics['window'][1]:g}] s",
                  f"{'':<18}" + "".join(f"{k:>19}" for k in keys)]  # fmt: skip
        rows = [("rms_force", "N", 1.0), ("peak_force", "N", 1.0), ("lag_deg", "deg", 1.0),
                ("tracking_rmse", "mm", 1e3), ("estimation_rmse", "mm", 1e3), ("human_work", "mJ", 1e3)]
        for name, unit, scale in rows:
            cells = [metrics[k].get(name) for k in keys]
            if all(c is None for c in cells):
                continue
            lines.append(f"{name + ' (' + unit + ')':<18}" + "".join(
                f"{'':>19}" if c is None else f"{c * scale:>19.4g}" for c in cells))
        for label in ("force_reduction", "force_reduction_adaptive"):
            if label in metrics:
                lines.append(f"{label}: {metrics[label]:.4f}")
    return "\n".join(lines)
