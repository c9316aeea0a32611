"""The command line's arguments: every command, its flags and their help (``python -m orchestrator --help``), and
the exit codes."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from orchestrator.errors import one_line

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


def factor(text: str) -> float:
    """--realtime's factor: a positive number."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value <= 1e6:
        raise argparse.ArgumentTypeError(f"must be a number above 0 and at most 1e6, not {text!r}")
    return value


def count(text: str) -> int:
    """A whole number of at least 1, for --workers, --steps, --repeat."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of at least 1, not {text[:40]!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number of at least 1, not {value}")
    return value


def version() -> str:
    from importlib import metadata

    found = []
    for package in ("phri-cosim", "fmpy", "pythonfmu"):
        try:
            found.append(f"{package} {metadata.version(package)}")
        except metadata.PackageNotFoundError:
            found.append(f"{package} (not installed)")
    return f"{found[0]} (Python {sys.version.split()[0]}, {', '.join(found[1:])})"


def prog() -> str:
    return "phri-cosim" if Path(sys.argv[0]).name == "phri-cosim" else "python -m orchestrator"


def _results_root(
    command: argparse.ArgumentParser, what: str = "the results root, where SCENARIO/FIT networks are found"
) -> None:
    """A command's ``--results`` option: the folder other scenarios' results (and their fits) are under."""
    command.add_argument(
        "--results", type=Path, default=Path("results"), metavar="RESULTS", help=f"{what} (default ./results)"
    )


def parser() -> argparse.ArgumentParser:
    top = _Parser(
        prog=prog(),
        description="phri-cosim: the co-simulation master over the FMUs. "
        f"'{prog()} FILE.yaml' is short for '{prog()} run "
        "FILE.yaml'; a bare name (case1) is a shipped scenario.",
        epilog="exit codes: 0 done, 1 a fault during a run, 2 bad input, 3 an internal error",
    )
    top.add_argument("--version", action="version", version=version())
    commands = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    init = commands.add_parser("init", help="write the shipped scenarios into a folder, to run and edit them")
    init.add_argument(
        "folder", type=Path, nargs="?", default=Path("."), help="where the scenarios/ folder goes (default: here)"
    )
    run = commands.add_parser("run", help="run every phase of a scenario (the default command)")
    run.add_argument("scenario", type=Path, help="the scenario file (YAML, see scenarios/README.md)")
    run.add_argument("--out", type=Path, help="results folder (default RESULTS/<scenario name>)")
    _results_root(run, "the results root: the default output folder, and where SCENARIO/FIT networks are found")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("-v", "--verbose", action="store_true", help="a line per phase as it ends, and the FMUs' log")
    run.add_argument("--workers", type=count, help="processes for the runs of a phase (default: one per core)")
    run.add_argument(
        "--realtime",
        type=factor,
        metavar="F",
        help="pace every run to the wall clock at F times real time (the scenario's realtime.factor)",
    )
    check = commands.add_parser("check", help="validate a scenario or a sweep file without running or writing anything")
    check.add_argument(
        "scenario",
        type=Path,
        help="the scenario file, or a sweep file (its base, every variant's values, the runs of a sample of variants)",
    )
    _results_root(check)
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
    _results_root(export)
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
    bench.add_argument("--steps", type=count, default=20_000, help="macro steps per timed run (default 20000)")
    bench.add_argument("--repeat", type=count, default=3, help="timed runs per contender (default 3)")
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
    sweep.add_argument("--workers", type=count, help="local cluster: worker processes (default: one per core)")
    sweep.add_argument("--quiet", action="store_true", help="no progress output")
    sweep.add_argument("-v", "--verbose", action="store_true", help="each variant's line as it ends")
    _results_root(sweep)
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


class Stopped(Exception):
    """A command that keeps nothing unless it completes (an export) was stopped by a signal."""

    def __init__(self, number: int, what: str) -> None:
        self.number = number
        super().__init__(f"stopped by {signal.Signals(number).name} {what}")


def say(text: str) -> None:
    """A -v line, on stderr beside the progress."""
    print(text, file=sys.stderr, flush=True)
