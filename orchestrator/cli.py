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

import os
import signal
import sys
import tempfile
import threading
import traceback

from orchestrator.commands.arguments import COMMANDS, EXIT_FAULT, EXIT_INPUT, EXIT_INTERNAL, Stopped, parser
from orchestrator.commands.runs import check_command, run_command, sweep_command
from orchestrator.commands.tools import (
    bench_command,
    compare_command,
    container_command,
    docs_command,
    export_command,
    init_command,
    run_ssp_command,
    schema_command,
)
from orchestrator.core.master import RunFault
from orchestrator.errors import InputError, one_line
from orchestrator.process import signals
from orchestrator.storage.outputs import CommitError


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


HANDLERS = {
    "docs": docs_command,
    "init": init_command,
    "schema": schema_command,
    "run": run_command,
    "check": check_command,
    "export-ssp": export_command,
    "run-ssp": run_ssp_command,
    "compare-engines": compare_command,
    "container": container_command,
    "bench": bench_command,
    "sweep": sweep_command,
}
