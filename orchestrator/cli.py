"""Command line of the orchestrator.

    python -m orchestrator SCENARIO.yaml [--out DIR]     run every phase of a scenario (short for 'run')
    python -m orchestrator check SCENARIO.yaml           validate without running (a sweep file too)
    python -m orchestrator export-ssp SCENARIO.yaml --out DIR    the predicting wiring as DIR/system.ssp
    python -m orchestrator run-ssp FILE.ssp [--out DIR]  run an SSP package with this master
    python -m orchestrator compare-engines DIR           run DIR/system.ssp in libcosim and Ecos, compare
    python -m orchestrator container DIR [--out FILE]    DIR/system.ssp as one container FMU (DIR/container.fmu)
    python -m orchestrator bench --out DIR               speed: this master, a bare fmpy loop, libcosim, Ecos
    python -m orchestrator sweep FILE --out DIR [--scheduler ADDRESS] [--workers N]   a study on dask.distributed
    python -m orchestrator schema [--out DIR]           the JSON Schema of scenario and sweep files, for editors

Exit codes: 0 done; 1 a fault during the run (results so far kept, marked incomplete), or a sweep with failed
variants; 2 bad input (one line per problem, nothing written); 3 an internal error (one line, and the path of a log
file with the traceback); 130 and 143 stopped by SIGINT (Ctrl-C) and SIGTERM (results so far kept, marked
incomplete).
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import tempfile
import threading
import traceback
from pathlib import Path

from orchestrator.core.master import RunFault
from orchestrator.errors import InputError, one_line
from orchestrator.process import signals
from orchestrator.storage.outputs import CommitError

COMMANDS = (
    "run",
    "check",
    "export-ssp",
    "run-ssp",
    "compare-engines",
    "container",
    "bench",
    "sweep",
    "init",
    "schema",
    "docs",
)
EXIT_DONE, EXIT_FAULT, EXIT_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error as one line (exit 2) like every other bad input."""

    def error(self, message: str):  # noqa: D401
        self.exit(EXIT_INPUT, f"error: {self.prog}: {one_line(message)} (see {self.prog} --help)\n")


def _count(text: str) -> int:
    """A whole number of at least 1, for --workers, --steps, --repeat."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of at least 1, not {text[:40]!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number of at least 1, not {value}")
    return value


def _version() -> str:
    from importlib import metadata

    found = []
    for package in ("phri-cosim", "fmpy", "pythonfmu"):
        try:
            found.append(f"{package} {metadata.version(package)}")
        except metadata.PackageNotFoundError:
            found.append(f"{package} (not installed)")
    return f"{found[0]} (Python {sys.version.split()[0]}, {', '.join(found[1:])})"


def _prog() -> str:
    return "phri-cosim" if Path(sys.argv[0]).name == "phri-cosim" else "python -m orchestrator"


def parser() -> argparse.ArgumentParser:
    top = _Parser(
        prog=_prog(),
        description="phri-cosim: the co-simulation master over the FMUs. "
        f"'{_prog()} FILE.yaml' is short for '{_prog()} run "
        "FILE.yaml'; a bare name (case1) is a shipped scenario.",
        epilog="exit codes: 0 done, 1 a fault during a run, 2 bad input, 3 an internal error",
    )
    top.add_argument("--version", action="version", version=_version())
    commands = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    init = commands.add_parser("init", help="write the shipped scenarios into a folder, to run and edit them")
    init.add_argument(
        "folder", type=Path, nargs="?", default=Path("."), help="where the scenarios/ folder goes (default: here)"
    )
    run = commands.add_parser("run", help="run every phase of a scenario (the default command)")
    run.add_argument("scenario", type=Path, help="the scenario file (YAML, see scenarios/README.md)")
    run.add_argument("--out", type=Path, help="results folder (default RESULTS/<scenario name>)")
    run.add_argument(
        "--results",
        type=Path,
        default=Path("results"),
        metavar="RESULTS",
        help="the results root: the default output folder, and where SCENARIO/FIT networks are found "
        "(default ./results)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("-v", "--verbose", action="store_true", help="a line per phase as it ends, and the FMUs' log")
    run.add_argument("--workers", type=_count, help="processes for the runs of a phase (default: one per core)")
    run.add_argument(
        "--realtime",
        type=_factor,
        metavar="F",
        help="pace every run to the wall clock at F times real time (the scenario's realtime.factor)",
    )
    check = commands.add_parser("check", help="validate a scenario or a sweep file without running or writing anything")
    check.add_argument(
        "scenario",
        type=Path,
        help="the scenario file, or a sweep file (its base, every variant's values, the runs of a sample of variants)",
    )
    check.add_argument(
        "--results",
        type=Path,
        default=Path("results"),
        metavar="RESULTS",
        help="the results root, where SCENARIO/FIT networks are found (default ./results)",
    )
    check.add_argument(
        "--recordable",
        action="store_true",
        help="list every variable a run can record (record: takes any), with its causality and unit",
    )
    export = commands.add_parser("export-ssp", help="write a scenario's predicting wiring as an SSP 1.0 package")
    export.add_argument("scenario", type=Path, help="the scenario file")
    export.add_argument("--out", type=Path, required=True, help="folder for system.ssp and the reference traces")
    export.add_argument("--quiet", action="store_true", help="no progress output")
    export.add_argument("-v", "--verbose", action="store_true", help="a line per phase as it ends, and the FMUs' log")
    export.add_argument(
        "--results",
        type=Path,
        default=Path("results"),
        metavar="RESULTS",
        help="the results root, where SCENARIO/FIT networks are found (default ./results)",
    )
    run_ssp = commands.add_parser("run-ssp", help="run an SSP package with this master")
    run_ssp.add_argument("ssp", type=Path, help="the .ssp file")
    run_ssp.add_argument("--out", type=Path, help="results folder (default results/<package name>)")
    run_ssp.add_argument(
        "--algorithm",
        choices=("jacobi", "gauss-seidel"),
        default="jacobi",
        help="the master's algorithm (default jacobi, as libcosim and Ecos)",
    )
    run_ssp.add_argument("--quiet", action="store_true", help="no progress output")
    run_ssp.add_argument("-v", "--verbose", action="store_true", help="the FMUs' log on stderr")
    compare = commands.add_parser("compare-engines", help="run an exported package in libcosim and Ecos, compare")
    compare.add_argument("directory", type=Path, help="a folder written by export-ssp")
    compare.add_argument("--quiet", action="store_true", help="no progress output")
    container = commands.add_parser(
        "container", help="combine an exported package's FMUs into one container FMU (fmu-manipulation-toolbox)"
    )
    container.add_argument("directory", type=Path, help="a folder written by export-ssp")
    container.add_argument("--out", type=Path, help="the container FMU (default DIRECTORY/container.fmu)")
    bench = commands.add_parser("bench", help="the speed benchmark (prints a table, writes DIR/bench.json)")
    bench.add_argument("--out", type=Path, required=True, help="folder for bench.json and what the bench runs")
    bench.add_argument("--steps", type=_count, default=20_000, help="macro steps per timed run (default 20000)")
    bench.add_argument("--repeat", type=_count, default=3, help="timed runs per contender (default 3)")
    bench.add_argument("--quiet", action="store_true", help="no progress output")
    bench.add_argument(
        "--baseline",
        type=Path,
        help="an older phri-cosim checkout with its own .venv, measured "
        "side by side (e.g. git worktree add ../old 9b1ba0b)",
    )
    bench.add_argument("--sweep", action="store_true", help="also the stiffness sweep with 1 and 2 workers")
    sweep = commands.add_parser("sweep", help="run every variant of a sweep file on dask.distributed")
    sweep.add_argument("sweep", type=Path, help="the sweep file (YAML)")
    sweep.add_argument("--out", type=Path, required=True, help="folder for sweep.csv, the plots and the variants")
    sweep.add_argument("--scheduler", help="address of a running dask scheduler (default: a local cluster)")
    sweep.add_argument("--workers", type=_count, help="local cluster: worker processes (default: one per core)")
    sweep.add_argument("--quiet", action="store_true", help="no progress output")
    sweep.add_argument("-v", "--verbose", action="store_true", help="each variant's line as it ends")
    sweep.add_argument(
        "--results",
        type=Path,
        default=Path("results"),
        metavar="RESULTS",
        help="the results root, where SCENARIO/FIT networks are found (default ./results)",
    )
    schema = commands.add_parser("schema", help="write the JSON Schema of scenario and sweep files (for editors)")
    schema.add_argument(
        "--out",
        type=Path,
        default=Path("."),
        help="folder for scenario.schema.json and sweep.schema.json (default: here)",
    )
    schema.add_argument(
        "--readme",
        type=Path,
        help="also render the tables of keys into this Markdown file, "
        "between its '<!-- keys: scenario -->' and '<!-- keys: sweep -->' markers and '<!-- end -->'",
    )
    docs = commands.add_parser(
        "docs",
        help="make the numbers of the README and docs/ again from fresh runs (a developer's command, in a checkout)",
    )
    docs.add_argument("blocks", nargs="*", metavar="BLOCK", help="only these blocks (default: all)")
    docs.add_argument("--check", action="store_true", help="write nothing; exit 1 if a block's text has changed")
    docs.add_argument("--quick", action="store_true", help="only the blocks whose runs take under a minute each")
    docs.add_argument(
        "--root",
        type=Path,
        default=Path(__file__).resolve().parents[1],
        help="the checkout whose pages to make (default: this one)",
    )
    return top


def main(argv: list[str] | None = None) -> int:
    """Run one command; every outcome is an exit code and at most a line per problem, never a traceback."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, "run")
    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    previous = signal.getsignal(signal.SIGTERM)
    signals.terminate_raises()
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv: list[str]) -> int:
    try:
        args = parser().parse_args(argv)
        with signals.deferred():  # a signal during the imports is raised after them, never inside one
            _preload(args.command)
        from orchestrator.process.owners import clean_temporary

        clean_temporary()  # what commands killed before left in the temporary directory
        return HANDLERS[args.command](args)
    except InputError as error:
        for problem in error.problems:
            print(f"error: {one_line(problem)}", file=sys.stderr)
        return EXIT_INPUT
    except Stopped as stop:  # a command without results of its own to mark (export): nothing written
        print(
            f"error: {one_line(str(stop))}; nothing was written, an existing results folder is as it was",
            file=sys.stderr,
        )
        return signals.exit_code(stop.number)
    except RunFault as fault:  # a command without results of its own to mark (export, bench): nothing written
        print(f"error: {one_line(str(fault))}; nothing was written", file=sys.stderr)
        return EXIT_FAULT
    except (KeyboardInterrupt, signals.Terminated) as stop:
        number = signal.SIGINT if isinstance(stop, KeyboardInterrupt) else signal.SIGTERM
        print(
            f"error: stopped by {number.name}; nothing was written, an existing results folder is as it was",
            file=sys.stderr,
        )
        return signals.exit_code(number)
    except CommitError as error:  # the swap at the end: the message says where the old and new results are
        print(f"error: {one_line(str(error))}", file=sys.stderr)
        return EXIT_FAULT
    except OSError as error:  # the machine, not the input: a full disk, a folder removed under us
        where = f": {error.filename}" if error.filename else ""
        print(
            f"error: {one_line(f'{error.strerror or error}{where}')}; an existing results folder is as it was",
            file=sys.stderr,
        )
        return EXIT_FAULT
    except Exception as error:  # a bug: one line here, the whole story in a file; or a signal in disguise
        number = signals.interrupted_by(error)
        if number is not None:
            print(
                f"error: stopped by {signal.Signals(number).name}; nothing was written, an existing results "
                "folder is as it was",
                file=sys.stderr,
            )
            return signals.exit_code(number)
        return _internal_error()


#: the modules a command loads before its work begins (numpy, scipy, fmpy, dask; the engines where installed)
_PRELOADS = {
    "run": ("orchestrator.pipeline.phases",),
    "check": ("orchestrator.pipeline.phases",),
    "export-ssp": ("orchestrator.interop.ssp", "orchestrator.pipeline.phases"),
    "run-ssp": ("orchestrator.interop.ssp",),
    "compare-engines": ("orchestrator.interop.engines", "libcosimpy.CosimExecution", "ecospy.EcosSimulation"),
    "container": ("orchestrator.interop.container", "fmu_manipulation_toolbox.assembly"),
    "bench": ("orchestrator.devtools.bench", "orchestrator.interop.engines"),
    "sweep": ("orchestrator.sweep.study", "orchestrator.pipeline.phases", "dask.distributed"),
}


def _preload(command: str) -> None:
    """Import what ``command`` needs now, under :func:`signals.deferred`; an optional one that is missing is left
    to the command to report."""
    import importlib

    for name in _PRELOADS.get(command, ()):
        try:
            importlib.import_module(name)
        except Exception:  # an optional engine that cannot load: the command says so itself
            if name.startswith("orchestrator."):
                raise


class Stopped(Exception):
    """A command that keeps nothing unless it completes (an export) was stopped by a signal."""

    def __init__(self, number: int, what: str) -> None:
        self.number = number
        super().__init__(f"stopped by {signal.Signals(number).name} {what}")


def _internal_error() -> int:
    kind, value, _ = sys.exc_info()
    fd, log = tempfile.mkstemp(prefix="phri-cosim-error-", suffix=".log")
    with os.fdopen(fd, "w", errors="backslashreplace") as stream:
        stream.write(f"phri-cosim {' '.join(sys.argv)}\n\n{traceback.format_exc()}")
    print(
        f"error: internal error ({kind.__name__}: {one_line(str(value), 120)}); please report it with {log}",
        file=sys.stderr,
    )
    return EXIT_INTERNAL


# -- commands ---------------------------------------------------------------------------------------------------


def _load(path: Path, results: Path, overrides: dict | None = None):
    from orchestrator.api import load_scenario

    return load_scenario(path, overrides, results=results)


def _factor(text: str) -> float:
    """--realtime's factor: a positive number."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value <= 1e6:
        raise argparse.ArgumentTypeError(f"must be a number above 0 and at most 1e6, not {text!r}")
    return value


def _behind(outcome) -> list[str]:
    """One line per paced run that could not keep up (orchestrator.core.pacing.behind), named by its file stem."""
    from orchestrator.core.pacing import behind
    from orchestrator.scenario.types import run_file_stem

    lines = []
    for phase in getattr(outcome, "phases", ()):
        for name, run in phase.runs.items():
            said = behind(run.realtime) if run.realtime is not None else None
            if said:
                lines.append(f"{run_file_stem(phase.name, name)}: {said}")
    return lines


def _results_folder(scenario, out: Path | None) -> Path:
    return out if out is not None else scenario.results / scenario.name


def _check_command(args) -> int:
    from orchestrator.api import check
    from orchestrator.sweep.study import is_sweep_file

    if is_sweep_file(args.scenario):
        return _check_sweep(args)
    report = check(_load(args.scenario, args.results))
    print(f"{args.scenario}: ok ({report.simulations} simulation(s), {report.phases} phase(s))")
    for line in report.unconnected_inputs:
        print(f"  unconnected input (kept at its start value): {line}")
    for line in report.recordable if args.recordable else ():
        print(f"  recordable: {line}")
    return EXIT_DONE


def _check_sweep(args) -> int:
    from orchestrator.sweep.study import check_before_running, load_sweep

    sweep = load_sweep(args.scenario, args.results)
    simulations, checked = check_before_running(sweep)
    print(
        f"{args.scenario}: ok (base {sweep.base.name}: {simulations} simulation(s); {len(sweep.variants)} "
        f"variant(s), every value at every target; the runs of {', '.join(checked)} checked)"
    )
    return EXIT_DONE


def _run_command(args) -> int:
    from orchestrator import api
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.progress import Progress

    scenario = _load(args.scenario, args.results, None if args.realtime is None else {"realtime.factor": args.realtime})
    out = _results_folder(scenario, args.out)
    progress = Progress(
        api.total_steps(scenario),
        scenario.name,
        args.quiet,
        step=scenario.step if scenario.realtime is not None else None,
    )  # the bar shows the factor
    with signals.stop_on_signals() as stop:
        try:
            result = api.run(
                scenario,
                out,
                progress=progress,
                workers=args.workers,
                verbose=_say if args.verbose else None,
                should_stop=stop,
                handle_signals=False,
            )
        except pipeline.StoppedBeforeStart:
            raise Stopped(stop.number, "before the first step") from None
        finally:
            progress.close()
        print(result.summary())
        for line in _behind(result.outcome):
            print(f"note: {line}", file=sys.stderr)
        if not result.complete:
            print(
                f"error: {one_line(str(result.fault))} (results up to that point kept in {result.out}, marked "
                "incomplete)",
                file=sys.stderr,
            )
            return signals.exit_code(stop.number) if stop.number else EXIT_FAULT
        if stop.number:  # the signal came after the last step: the results are whole
            print(
                f"error: {stop.reason} after the run's last step; its results are complete in {result.out}",
                file=sys.stderr,
            )
            return signals.exit_code(stop.number)
        return EXIT_DONE


def _say(text: str) -> None:
    """A -v line, on stderr beside the progress."""
    print(text, file=sys.stderr, flush=True)


def _export_command(args) -> int:
    from orchestrator.interop.ssp import export, predicting_phase, refuse_events
    from orchestrator.progress import Progress
    from orchestrator.scenario import FitPhase, SimulatePhase, steps_between

    scenario = _load(args.scenario, args.results)
    refuse_events(scenario)  # before any training
    phase = predicting_phase(scenario)
    fit = next((p for p in scenario.phases if isinstance(p, FitPhase) and p.name == phase.network_from), None)
    training = [p for p in scenario.phases if isinstance(p, SimulatePhase) and fit is not None and p.name in fit.data]
    total = sum(len(p.runs) * steps_between(scenario.start, scenario.stop_of(p), scenario.step) for p in training)
    predict = steps_between(scenario.start, scenario.stop_of(phase), scenario.step)
    progress = Progress(total + 2 * predict, f"export {scenario.name}", args.quiet)
    with signals.stop_on_signals() as stop:
        try:
            # the package's algorithm said before the training, which takes a while (case 1: 38 s)
            ssp_path, reference = export(
                scenario,
                args.out,
                progress,
                stop,
                _say if args.verbose else None,
                note=(lambda text: print(f"note: {text}", file=sys.stderr)) if fit is not None else None,
            )
        except RunFault as fault:
            if stop.number:
                raise Stopped(stop.number, f"during the export ({fault})") from None
            raise
        finally:
            progress.close()
        print(f"wrote {ssp_path} and {reference}")
        if stop.number:
            print(f"error: {stop.reason} after the export's last step; {ssp_path.parent} is complete", file=sys.stderr)
            return signals.exit_code(stop.number)
        return EXIT_DONE


def _run_ssp_command(args) -> int:
    from orchestrator.interop.ssp import run_ssp
    from orchestrator.progress import Progress

    progress = Progress(0, f"run-ssp {args.ssp.name}", args.quiet)  # its total is known once the package is read
    with signals.stop_on_signals() as stop:
        try:
            csv, complete, fault = run_ssp(args.ssp, args.out, args.algorithm, None, progress, stop, args.verbose)
        except signals.StopRequested:
            raise Stopped(stop.number, "before the first step") from None
        finally:
            progress.close()
        print(f"wrote {csv}")
        if not complete:
            print(f"error: {one_line(fault)} (results up to that point kept, marked incomplete)", file=sys.stderr)
            return signals.exit_code(stop.number) if stop.number else EXIT_FAULT
        if stop.number:
            print(f"error: {stop.reason} after the run's last step; its results are complete", file=sys.stderr)
            return signals.exit_code(stop.number)
        return EXIT_DONE


def _compare_command(args) -> int:
    from orchestrator.interop.engines import compare
    from orchestrator.progress import Progress

    progress = Progress(0, "compare-engines", args.quiet)
    with signals.stop_on_signals() as stop:  # never inside the FMUs' code: the engines end between two steps
        try:
            rows = compare(args.directory, progress, stop)
        except signals.StopRequested as stopped:
            raise Stopped(stop.number, str(stopped).removeprefix(f"{stop.reason} ")) from None
        finally:
            progress.close()
        print(f"{'engine':<10} {'worst deviation / range':>24} {'steps':>7} {'wall s':>8} {'unequal':>8}")
        worst, unequal = 0.0, 0
        for engine, deviation, wall, steps, differing in rows:
            print(f"{engine:<10} {deviation:>24.3g} {steps:>7} {wall:>8.2f} {differing:>8}")
            worst = float("inf") if math.isnan(deviation) else max(worst, deviation)  # NaN: no agreement
            unequal += differing
        if stop.number:
            print(f"error: {stop.reason} after the engines' last step; the comparison above is whole", file=sys.stderr)
            return signals.exit_code(stop.number)
        if worst >= 1e-9:
            print(f"error: the engines deviate by {worst:.3g} of a signal's range (more than 1e-9)", file=sys.stderr)
            return EXIT_FAULT
        if unequal:
            print(
                f"error: {unequal} Integer or Boolean signal(s) differ from the reference (they must be equal)",
                file=sys.stderr,
            )
            return EXIT_FAULT
        return EXIT_DONE


def _container_command(args) -> int:
    from orchestrator.interop.container import build_container

    print(f"wrote {build_container(args.directory, args.out)}")
    return EXIT_DONE


def _bench_command(args) -> int:
    from orchestrator.devtools import bench

    with signals.stop_on_signals() as stop:  # the bench ends between two measurements, never inside one
        try:
            figures = bench.run(
                args.out,
                args.steps,
                args.repeat,
                quiet=args.quiet,
                baseline=args.baseline,
                sweep=args.sweep,
                should_stop=stop,
            )
        except signals.StopRequested:
            raise Stopped(stop.number, "during the bench") from None
        print(bench.table(figures))
        if stop.number:
            print(f"error: {stop.reason} after the bench's last measurement; {args.out} is complete", file=sys.stderr)
            return signals.exit_code(stop.number)
        return EXIT_DONE


def _sweep_command(args) -> int:
    from orchestrator import api
    from orchestrator.sweep import study as sweep

    study = api.load_sweep(args.sweep, args.results)
    with signals.stop_on_signals() as stop:
        rows = api.run_sweep(
            study,
            args.out,
            scheduler=args.scheduler,
            workers=args.workers,
            progress=not args.quiet,
            verbose=_say if args.verbose else None,
            should_stop=stop,
            handle_signals=False,
        ).rows
        table = args.out / "sweep.csv"
        unfinished = [r for r in rows if r["status"] in (sweep.STOPPED, sweep.NOT_RUN)]
        lost = [r for r in rows if r["status"] == sweep.LOST]
        failed = [r for r in rows if r["status"] != "complete" and r not in unfinished and r not in lost]
        print(
            f"{len(rows)} variants, {len(rows) - len(failed) - len(unfinished) - len(lost)} complete, "
            f"{len(failed)} failed"
            + (f", {len(unfinished)} stopped or not run" if unfinished else "")
            + (f", {len(lost)} lost with the cluster" if lost else "")
            + f": {table}"
        )
        for row in failed:
            print(f"  {row['variant']}: {one_line(row['error'], 200)}")
        if lost:  # a fault of the cluster, not of the variants: one line, the rows back kept, the rest to resume
            print(
                f"error: {len(lost)} variant(s) {one_line(lost[0]['error'], 200)}; the rows finished are in "
                f"{table}, and the same command resumes the sweep",
                file=sys.stderr,
            )
            return signals.exit_code(stop.number) if stop.number else EXIT_FAULT
        if stop.number and unfinished:
            print(
                f"error: {stop.reason}: {len(unfinished)} variant(s) stopped or not run, kept as such in {table}; "
                "the same command resumes the sweep",
                file=sys.stderr,
            )
            return signals.exit_code(stop.number)
        if stop.number:  # after every variant had ended: the sweep is whole
            print(f"error: {stop.reason} after the sweep's last variant; {table} is complete", file=sys.stderr)
            return signals.exit_code(stop.number)
        if failed:
            names = ", ".join(r["variant"] for r in failed[:5]) + (", ..." if len(failed) > 5 else "")
            print(
                f"error: {len(failed)} of {len(rows)} variants failed ({names}); their errors are in {table} and "
                f"their results under {args.out / 'variants'}",
                file=sys.stderr,
            )
            return EXIT_FAULT
        return EXIT_DONE


def _init_command(args) -> int:
    from orchestrator.scenario import shipped_scenarios

    source = shipped_scenarios()
    target = args.folder / "scenarios"
    files = sorted(p for p in source.rglob("*") if p.is_file() and p.suffix in (".yaml", ".md", ".json"))
    existing = [target / p.relative_to(source) for p in files if os.path.lexists(target / p.relative_to(source))]
    if existing:
        raise InputError(
            f"{target}: already holds {len(existing)} of the shipped files (e.g. {existing[0]}); nothing was written"
        )
    written: list[Path] = []  # what this command made, removed again if it is stopped on the way (all or nothing)
    try:
        for path in files:
            copy = target / path.relative_to(source)
            for folder in reversed([copy.parent, *copy.parent.parents]):
                if not folder.exists():
                    folder.mkdir()
                    written.append(folder)
            with open(copy, "xb") as stream:  # never through a link, never over a file: all new, or refused
                written.append(copy)
                stream.write(path.read_bytes())
    except BaseException as error:
        for made in reversed(written):
            try:
                made.rmdir() if made.is_dir() and not made.is_symlink() else made.unlink(missing_ok=True)
            except OSError:  # a folder someone else wrote into meanwhile stays
                pass
        if isinstance(error, OSError):
            raise InputError(
                f"{target}: cannot write {error.filename or ''} ({error.strerror or error}); nothing was written"
            ) from None
        raise
    print(f"wrote {len(files)} files into {target}; run, e.g.: {_prog()} {target / 'case1.yaml'}")
    return EXIT_DONE


def _schema_command(args) -> int:
    from orchestrator.scenario import json_schema as schema

    if args.out.exists() and not args.out.is_dir():
        raise InputError(f"{args.out}: exists and is not a folder (choose another --out)")
    for path in schema.write(args.out):
        print(f"wrote {path}")
    if args.readme is not None:
        print(f"wrote {schema.render_readme(args.readme)}")
    return EXIT_DONE


def _docs_command(args) -> int:
    from orchestrator.docs.tables import make

    if not (args.root / "docs").is_dir():
        raise InputError(f"{args.root}: not a checkout of phri-cosim (no docs/); give --root")
    changed = make(args.root, args.blocks or None, args.quick, args.check, say=_say)
    for line in changed:
        print(f"{'differs' if args.check else 'made'}: {line}")
    if args.check and changed:
        print(
            f"error: {len(changed)} block(s) of the pages differ from what fresh runs give; "
            f"`python -m orchestrator docs` writes them",
            file=sys.stderr,
        )
        return EXIT_FAULT
    print(
        f"{'checked' if args.check else 'made'}: every block{' (the quick ones)' if args.quick else ''}"
        + (" is what the runs give" if args.check else "")
    )
    return EXIT_DONE


HANDLERS = {
    "docs": _docs_command,
    "init": _init_command,
    "schema": _schema_command,
    "run": _run_command,
    "check": _check_command,
    "export-ssp": _export_command,
    "run-ssp": _run_ssp_command,
    "compare-engines": _compare_command,
    "container": _container_command,
    "bench": _bench_command,
    "sweep": _sweep_command,
}
