"""The Python API: load a scenario (with overrides), check it, run it, and read what it wrote as pandas tables.

    import orchestrator as phri
    scenario = phri.load_scenario("case1", overrides={"stop": 12.0})
    result = phri.run(scenario)                      # a temporary folder; out="results/case1" keeps it
    result.metrics["force_reduction"], result.units["force_reduction"]
    result.traces["predict"]["human.f_axis"]         # a DataFrame indexed by time; units in .attrs["units"]

The command line (:mod:`orchestrator.cli`) is built on these functions. Bad input raises the same one-line errors
the command line prints, as :class:`~orchestrator.errors.InputError` (a scenario's problem: its subclass
:class:`~orchestrator.scenario.ScenarioError`, with ``path`` and ``field``); a fault during a run does not raise: the
result says ``complete`` is False and ``fault`` names the FMU, the time and the variable.
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from orchestrator.errors import InputError
from orchestrator.results import Result, Traces, listing, open_result, read_json, read_trace  # noqa: F401 - the API's names
from orchestrator.scenario import DEFAULT_RESULTS, find_scenario, load
from orchestrator.scenario.types import Scenario

if TYPE_CHECKING:
    import pandas

    from orchestrator.sweep.study import Sweep

__all__ = [
    "load_scenario",
    "check",
    "run",
    "open_result",
    "Result",
    "Traces",
    "CheckReport",
    "load_sweep",
    "run_sweep",
    "SweepResult",
]


def load_scenario(
    path: str | Path, overrides: Mapping[str, Any] | None = None, results: str | Path = DEFAULT_RESULTS
) -> Scenario:
    """Read, merge and validate a scenario file into a :class:`~orchestrator.scenario.Scenario`.

    ``path``: a scenario file, or the bare name of a shipped one (``"case1"``). ``overrides``: values to set before
    validation, by dotted path (``{"fmus.human.parameters.stiffness_scale": 2.0}``; a phase by its name,
    ``phases.predict.stop``; ``x_0[2]`` the second element of a list) or as nested mappings, each value they hold
    set in turn (``{"fmus": {"human": {"parameters": {"stiffness_scale": 2.0}}}}``; an FMU's ``path`` given
    replaces its ``component``, and the other way round, as ``extends`` does). ``results``: the results root, where another
    scenario's ``SCENARIO/FIT`` network is found. Raises :class:`~orchestrator.scenario.ScenarioError` (file, field,
    what is wrong) on the first problem.
    """
    return load(find_scenario(Path(path)), dotted(overrides or {}), Path(results))


def dotted(overrides: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings of overrides flattened to dotted paths (a parameter's value is never a mapping), each value
    as YAML would give it (:func:`plain`)."""
    flat: dict[str, Any] = {}
    for key, value in overrides.items():
        target = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping) and value:
            flat.update(dotted(value, target))
        else:  # a value, or an empty mapping: set as it is
            flat[target] = plain(dict(value) if isinstance(value, Mapping) else value)
    return flat


def plain(value: Any) -> Any:
    """A notebook's value as YAML would give it: a numpy scalar as its Python number or bool, a path as its text,
    a tuple or numpy array as a list (the declaration is strict: ``np.int64(2)`` is not a whole number to it)."""
    import os

    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, np.ndarray):
        return value.tolist()  # Python numbers, nested lists; a 0-d array its one number
    if isinstance(value, (tuple, list)):
        return [plain(item) for item in value]
    if isinstance(value, Mapping):
        return {key: plain(item) for key, item in value.items()}
    return value


@dataclass(frozen=True)
class CheckReport:
    """What :func:`check` found: the simulations the scenario runs and the inputs no connection feeds."""

    simulations: int
    phases: int
    unconnected_inputs: tuple[str, ...]
    #: every variable a run can record: 'instance.variable (causality, unit)' (record takes any of them)
    recordable: tuple[str, ...] = field(default=(), repr=False)


def check(scenario: Scenario) -> CheckReport:
    """Check everything a run would check (the FMUs are built if needed, opened, their ports and parameters
    matched) without running or writing anything; raises :class:`~orchestrator.errors.InputError`."""
    from orchestrator.core import structure
    from orchestrator.pipeline import phases as pipeline

    _scenario(scenario)
    masters = [master for _, master in pipeline.check(scenario, scenario.results / scenario.name)]
    unconnected = sorted({line for master in masters for line in master.unconnected_inputs})
    recordable = dict.fromkeys(line for master in masters for line in structure.recordable(master.instances))
    return CheckReport(len(masters), len(scenario.phases), tuple(unconnected), tuple(recordable))


def run(
    scenario: Scenario,
    out: str | Path | None = None,
    *,
    progress: bool | Callable[[int], None] | None = None,
    workers: int | None = None,
    verbose: Callable[[str], None] | None = None,
    should_stop: Callable[[], str | bool | None] | None = None,
    handle_signals: bool = True,
) -> Result:
    """Run every phase of ``scenario`` and return its :class:`Result`.

    ``out``: the results folder (replaced whole at the end, as the command line's ``--out``); None: a temporary
    folder that lives as long as the result (``result.close()``, or ``with run(...) as result:``, removes it).
    ``progress``: None (the default) for a progress bar where a person is watching (stderr is a terminal, or this is
    a Jupyter kernel: a notebook widget) and none elsewhere; True for one always (lines where there is no terminal);
    False for none; or a callable given the steps done. ``workers``: processes for
    the runs of a phase (default one per core). ``verbose``: gets a line per phase as it ends. ``should_stop``:
    asked between steps; a reason it returns (a text, or True) ends the run, keeping what was recorded, marked
    incomplete; a stop before any run took a step raises :class:`~orchestrator.process.signals.StopRequested` (its
    subclass ``StoppedBeforeStart``), and ``out`` is left as it was. A ``workers`` that is not a whole number of at
    least 1 raises :class:`InputError`.

    ``handle_signals`` (in the main thread): SIGINT (Ctrl-C, a notebook's interrupt) or SIGTERM stops every run at
    its next step, its workers included; the results so far are kept, marked incomplete with the signal as the
    fault, and :class:`~orchestrator.process.signals.Interrupted` (a KeyboardInterrupt) or
    :class:`~orchestrator.process.signals.TerminatedRun` is raised with the :class:`Result` as its ``result``. A second
    signal ends the run at once, keeping nothing.
    """
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.process.owners import clean_temporary
    from orchestrator.process.signals import watching
    from orchestrator.progress import Progress, watched

    _scenario(scenario)
    workers, should_stop = _workers(workers), _reasons(should_stop)
    clean_temporary()  # what commands killed before left in the temporary directory
    temporary = _temporary_folder() if out is None else None
    target = Path(temporary.name) / scenario.name if temporary is not None else Path(out)
    shown = progress is True or (progress is None and watched())
    bar = (
        Progress(
            total_steps(scenario),
            scenario.name,
            quiet=False,
            step=scenario.step if scenario.realtime is not None else None,
        )
        if shown
        else None
    )
    report = bar if bar is not None else progress if callable(progress) else None
    signals = watching(should_stop, handle_signals)
    try:
        with signals as ask:
            outcome = pipeline.run(scenario, target, report, ask, workers, verbose)
    except BaseException as error:
        if temporary is not None:
            temporary.cleanup()
        if isinstance(error, pipeline.StoppedBeforeStart):
            signals.raise_for(None)
        raise
    finally:
        if bar is not None:
            bar.close()
    result = Result(outcome.out, outcome=outcome, _temporary=temporary)
    signals.raise_for(result, str(result.out) if temporary is None else "the exception's result", result.complete)
    return result


def _temporary_folder() -> tempfile.TemporaryDirectory:
    """A temporary results folder named and recorded as this process's (:mod:`orchestrator.process.owners`), so that the
    next command removes it if this process is killed before it does."""
    from orchestrator.process.owners import temporary_prefix, write

    folder = tempfile.TemporaryDirectory(prefix=temporary_prefix("phri-cosim-"))
    write(Path(folder.name))
    return folder


def _scenario(scenario: Any) -> None:
    """A TypeError for what is not a loaded scenario (a path is read with :func:`load_scenario` first)."""
    if not isinstance(scenario, Scenario):
        raise TypeError(f"expected a Scenario from load_scenario(), not {type(scenario).__name__}")


def _workers(workers: Any) -> int | None:
    """None, or a whole number of at least 1 (as the command line's ``--workers``)."""
    import numbers

    if workers is None or (isinstance(workers, numbers.Integral) and not isinstance(workers, bool) and workers >= 1):
        return None if workers is None else int(workers)
    raise InputError(f"workers: must be a whole number of at least 1, not {workers!r}")


def _reasons(should_stop: Callable[[], Any] | None) -> Callable[[], str | None] | None:
    """``should_stop`` as the master asks it: a reason, or None. True is "stopped by should_stop", anything else
    true its text."""
    if should_stop is None:
        return None

    def reason() -> str | None:
        answer = should_stop()
        return None if not answer else "stopped by should_stop" if answer is True else str(answer)

    return reason


def total_steps(scenario: Scenario) -> int:
    """The macro steps of every run of every simulate phase (what a progress bar counts)."""
    from orchestrator.scenario.types import SimulatePhase, steps_between

    return sum(
        len(p.runs) * steps_between(scenario.start, scenario.stop_of(p), scenario.step)
        for p in scenario.phases
        if isinstance(p, SimulatePhase)
    )


def load_sweep(path: str | Path, results: str | Path = DEFAULT_RESULTS) -> Sweep:
    """Read and validate a sweep file (every variant's scenario is validated too); raises
    :class:`~orchestrator.scenario.ScenarioError`."""
    from orchestrator.sweep.study import load_sweep as load_sweep_file

    return load_sweep_file(find_scenario(Path(path)), Path(results))


@dataclass
class SweepResult:
    """What a sweep wrote into ``out``: ``rows`` (one dict per variant, as in ``sweep.csv``), :attr:`table` (the
    same as a DataFrame, units of the metric columns in ``attrs["units"]``), :attr:`figures`, :attr:`complete`."""

    out: Path
    rows: list[dict[str, Any]]
    figures: list[Path]

    @property
    def table(self) -> pandas.DataFrame:
        """``sweep.csv`` as a DataFrame: a row per variant, its values, status, error and flattened metrics."""
        import pandas

        from orchestrator.report.metrics import column_unit

        frame = pandas.DataFrame([{k: v for k, v in row.items() if not k.startswith("_")} for row in self.rows])
        frame.attrs["units"] = {name: column_unit(name) for name in frame.columns if column_unit(name) is not None}
        return frame

    @property
    def complete(self) -> bool:
        """Whether every variant completed."""
        return all(row.get("status") == "complete" for row in self.rows)

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The rows of the variants that did not complete (their ``error`` says why)."""
        return [row for row in self.rows if row.get("status") != "complete"]

    def variant(self, variant: str) -> Result:
        """One variant's own results (``variant`` as in the table's first column)."""
        return open_result(self.out / "variants" / variant)


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool | None = None,
    verbose: Callable[[str], None] | None = None,
    should_stop: Callable[[], str | bool | None] | None = None,
    handle_signals: bool = True,
) -> SweepResult:
    """Run every variant of ``sweep`` not yet done on dask.distributed (``scheduler``: a running scheduler's
    address; else a local cluster of ``workers`` processes) into ``out``, resumable; failed variants do not raise:
    their rows say so; ``progress`` (variants done) as :func:`run` has it, without the callable. A signal
    (``handle_signals``, as :func:`run` says) stops the running variants at their next step, writes the table and
    raises :class:`~orchestrator.process.signals.Interrupted` with the :class:`SweepResult`."""
    from orchestrator.process.owners import clean_temporary
    from orchestrator.process.signals import watching
    from orchestrator.progress import watched
    from orchestrator.sweep import study as sweeps

    clean_temporary()  # what commands killed before left in the temporary directory
    out = Path(out)
    progress = watched() if progress is None else bool(progress)
    signals = watching(_reasons(should_stop), handle_signals)
    with signals as ask:
        rows = sweeps.run(sweep, out, scheduler, _workers(workers), progress=progress, verbose=verbose, should_stop=ask)
    figures = sorted(
        path for path in (out / sweeps.figure_name(sweep, p.name) for p in sweep.parameters) if path.is_file()
    )
    result = SweepResult(out, rows, figures)
    signals.raise_for(result, str(out / "sweep.csv"), result.complete)
    return result
