"""Run an SSP package in other co-simulation engines, libcosim (``libcosimpy``) and Ecos (``ecospy``), and sample
the same signals this orchestrator records, for comparison and benchmarking.

Both engines are fixed-step Jacobi masters. Their samples after a step are the outputs at the new time computed
with the inputs of the previous one, which is what this master's ``jacobi`` records; so the traces compare one to
one from the first step on. The initial sample (t = start) is not compared: libcosim's observer has nothing before
the first step.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import time as clock
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from orchestrator.process.signals import StopRequested


@dataclass
class Trace:
    """Samples at the communication points after each step (t_1 … t_N), and the time the stepping took."""

    names: list[str]
    time: np.ndarray
    values: np.ndarray
    wall_time: float
    steps: int


def require_engines() -> None:
    """Refuse (InputError, one line) when libcosim or Ecos cannot be loaded here, saying what to install."""
    from orchestrator.errors import InputError

    try:
        import libcosimpy.CosimExecution  # noqa: F401
    except ImportError:
        raise InputError("libcosim is not installed: pip install -e '.[interop]' (libcosimpy)") from None
    try:
        import ecospy.EcosSimulation  # noqa: F401
    except ImportError:
        raise InputError("Ecos is not installed: pip install -e '.[interop]' (ecospy)") from None
    except OSError as error:  # ecospy loads libtbb when imported
        raise InputError(f"Ecos cannot load its libraries ({error}): on Debian, apt-get install libtbb12") from None


def _steps(start: float, stop: float, step: float) -> int:
    return int(round((stop - start) / step))


def run_libcosim(
    ssp: Path,
    signals: list[str],
    step: float,
    stop: float,
    start: float = 0.0,
    record: bool = True,
    progress=None,
    should_stop=None,
    types: list[str] | None = None,
) -> Trace:
    """libcosim's fixed-step master on the package; the step size is given in integer nanoseconds. Ends between
    two steps when ``should_stop`` (asked after each) gives a reason (:class:`StopRequested`). ``types`` gives each
    signal's FMI type (Real when not given): Integer and Boolean signals are read as such."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(step * 1e9)))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    indices = {_text(info.name): info.index for info in execution.slave_infos()}
    references = {
        name: {_text(v.name): v.reference for v in execution.slave_variables(index)} for name, index in indices.items()
    }
    by_slave: dict[tuple[int, str], tuple[list[int], list[int]]] = {}
    readers = {
        "Real": observer.last_real_values,
        "Integer": observer.last_integer_values,
        "Enumeration": observer.last_integer_values,
        "Boolean": observer.last_boolean_values,
    }
    for column, signal in enumerate(signals):
        instance, variable = signal.split(".", 1)
        kind = types[column] if types else "Real"
        columns, refs = by_slave.setdefault((indices[instance], kind), ([], []))
        columns.append(column)
        refs.append(references[instance][variable])
    n = _steps(start, stop, step)
    values = np.full((n, len(signals)), np.nan)
    started = clock.perf_counter()
    for k in range(n):
        if should_stop is not None and (reason := should_stop()):  # no call per step where none is asked (bench)
            raise _stopped(reason)
        execution.step(1)
        if record:
            for (slave, kind), (columns, refs) in by_slave.items():
                values[k, columns] = readers[kind](slave, refs)
        if progress is not None and k % 1000 == 0:
            progress(k)
    wall = clock.perf_counter() - started
    return Trace(list(signals), start + step * np.arange(1, n + 1), values, wall, n)


def run_ecos(
    ssp: Path,
    signals: list[str],
    step: float,
    stop: float,
    start: float = 0.0,
    parameter_set: str = "initialValues",
    record: bool = True,
    progress=None,
    should_stop=None,
    types: list[str] | None = None,
) -> Trace:
    """Ecos on the package. Ecos applies an SSP parameter set only when ``init`` names it. Ends between two steps
    when ``should_stop`` gives a reason (:class:`StopRequested`). ``types`` as for :func:`run_libcosim`."""
    from ecospy import lib as ecos_lib

    ecos_lib.EcosLib.set_log_level("warn")
    with _ecos_scratch():
        return _run_ecos(ssp, signals, step, stop, start, parameter_set, record, progress, should_stop, types)


@contextlib.contextmanager
def _ecos_scratch():
    """Ecos unpacks the package into the temporary directory (``ecos_ssp_<uuid>``) and leaves it there: it is
    given a temporary directory of this process's own (TMPDIR, which it reads), removed when it is done."""
    from orchestrator.process.owners import make_temporary

    scratch = make_temporary("phri-ecos-")
    previous = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = str(scratch)
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = previous
        shutil.rmtree(scratch, ignore_errors=True)


def _run_ecos(
    ssp: Path,
    signals: list[str],
    step: float,
    stop: float,
    start: float,
    parameter_set: str,
    record: bool,
    progress,
    should_stop,
    types: list[str] | None,
) -> Trace:
    from ecospy.EcosSimulation import EcosSimulation

    simulation = EcosSimulation(ssp_path=str(ssp), step_size=step)
    try:
        return _step_ecos(simulation, signals, step, stop, start, parameter_set, record, progress, should_stop, types)
    finally:
        simulation.free()


def _step_ecos(
    simulation,
    signals: list[str],
    step: float,
    stop: float,
    start: float,
    parameter_set: str,
    record: bool,
    progress,
    should_stop,
    types: list[str] | None,
) -> Trace:
    simulation.init(parameter_set=parameter_set)
    getters = {
        "Real": simulation.get_real,
        "Integer": simulation.get_integer,
        "Enumeration": simulation.get_integer,
        "Boolean": simulation.get_bool,
    }
    reads = [
        (getters[kind], signal.replace(".", "::", 1)) for signal, kind in zip(signals, types or ["Real"] * len(signals))
    ]
    n = _steps(start, stop, step)
    values = np.full((n, len(signals)), np.nan)
    started = clock.perf_counter()
    for k in range(n):
        if should_stop is not None and (reason := should_stop()):
            simulation.terminate()
            raise _stopped(reason)
        simulation.step(1)
        if record:
            values[k] = [get(identifier) for get, identifier in reads]
        if progress is not None and k % 1000 == 0:
            progress(k)
    wall = clock.perf_counter() - started
    simulation.terminate()
    return Trace(list(signals), start + step * np.arange(1, n + 1), values, wall, n)


def pinned_to_one_core() -> None:
    """Pin this process to one core: Python FMUs stepped from worker threads run many times slower."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _stopped(reason: str) -> StopRequested:
    return StopRequested(f"{reason} during the engines' runs")


@dataclass(frozen=True)
class Engine:
    """Another co-simulation engine this project runs its SSP export in."""

    name: str
    #: runs the package and samples the signals: (ssp, signals, step, stop, start, ...) → :class:`Trace`
    run: Callable[..., Trace]
    #: the reference trace of export-ssp its samples match (what this master's jacobi records: before the inputs
    #: of the step, or after them)
    reference: str


#: the engines, by name: what ``compare`` and the bench run (``require_engines`` says what each needs installed)
ENGINES: dict[str, Engine] = {
    "libcosim": Engine("libcosim", run_libcosim, "reference.csv"),
    "ecos": Engine("ecos", run_ecos, "reference_after_inputs.csv"),
}


def compare(directory: Path, progress=None, should_stop=None) -> list[tuple[str, float, float, int, int]]:
    """Run libcosim and Ecos on ``directory/system.ssp`` and measure each against the matching reference trace:
    (engine, worst deviation of a Real signal in units of its range, wall time of the stepping, steps, Integer and
    Boolean signals that differ in any sample). A recorded String signal is not compared (the reference CSV
    holds its texts, the engines' readers here numbers only). ``should_stop`` (a signal's reason) ends it between two steps: no
    deviation is reported for a run that did not end."""
    from orchestrator.core.fmi.archive import read_fmu
    from orchestrator.errors import InputError
    from orchestrator.interop.ssp_files import read_ssp
    from orchestrator.storage.results import read_csv

    directory = Path(directory)
    if not directory.is_dir():
        raise InputError(f"{directory}: not a folder written by export-ssp (no such folder)")
    for name in ("system.ssp", "reference.csv", "reference_after_inputs.csv"):
        if not (directory / name).is_file():
            raise InputError(f"{directory}: not a folder written by export-ssp ({name} is missing)")
    require_engines()
    package = read_ssp(directory / "system.ssp")
    try:
        kinds = {
            (name, v.name): v.type for name, file in package.fmus.items() for v in read_fmu(file, name).modelVariables
        }
    finally:
        package.cleanup()
    rows = []
    steps = _steps(package.start, package.stop, package.step)
    if progress is not None:
        progress.start(2 * steps)
    for k, (engine, run, reference) in enumerate((e.name, e.run, e.reference) for e in ENGINES.values()):
        names, values = read_csv(directory / reference)
        types = [kinds.get(tuple(name.split(".", 1)), "Real") for name in names[1:]]
        compared = [0] + [j + 1 for j, kind in enumerate(types) if kind != "String"]  # a String is not compared
        names, values = [names[j] for j in compared], values[:, compared]
        types = [kind for kind in types if kind != "String"]
        report = None if progress is None else (lambda n, o=k * steps: progress(o + n))
        trace = run(
            directory / "system.ssp",
            names[1:],
            package.step,
            package.stop,
            package.start,
            progress=report,
            should_stop=should_stop,
            types=types,
        )
        real = np.array([kind == "Real" for kind in types], dtype=bool)
        span = np.ptp(values[:, 1:], axis=0)
        span[span == 0] = 1.0
        deviation = np.abs(trace.values - values[1:, 1:]).max(axis=0, initial=0.0) / span
        unequal = int(np.sum(np.any(trace.values[:, ~real] != values[1:, 1:][:, ~real], axis=0)))
        rows.append((engine, float(deviation[real].max(initial=0.0)), trace.wall_time, trace.steps, unequal))
    return rows
