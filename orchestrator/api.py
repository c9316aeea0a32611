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

import csv
import json
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from orchestrator.errors import InputError
from orchestrator.scenario import DEFAULT_RESULTS, Scenario, find_scenario, load
from orchestrator.storage import manifest

if TYPE_CHECKING:
    import pandas

    from orchestrator.pipeline.phases import Outcome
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
    from orchestrator.scenario import SimulatePhase, steps_between

    return sum(
        len(p.runs) * steps_between(scenario.start, scenario.stop_of(p), scenario.step)
        for p in scenario.phases
        if isinstance(p, SimulatePhase)
    )


def read_json(path: Path, data: bytes | None = None) -> dict[str, Any]:
    """A JSON object the orchestrator wrote (``data``: its bytes, already read); InputError for anything else."""
    try:
        content = json.loads(path.read_bytes() if data is None else data)
    except (OSError, ValueError) as error:
        raise InputError(f"{path}: not a file phri-cosim wrote ({getattr(error, 'strerror', None) or error})") from None
    if not isinstance(content, dict):
        raise InputError(f"{path}: not a file phri-cosim wrote (a JSON {type(content).__name__}, not an object)")
    return content


def listing(folder: Path) -> manifest.Manifest:
    """The marker of a run's results folder, which lists every file its run wrote with its size and SHA-256;
    InputError for a folder that has none (not phri-cosim's, a run still going, a copy without it), a sweep's
    folder, or an older version's marker that lists nothing to check the files against."""
    found = manifest.read(folder)
    if found is None:
        what = (
            "a results folder of phri-cosim" if not (folder / "metrics.json").is_file() else "a finished run's folder"
        )
        raise InputError(
            f"{folder}: not {what} (no {manifest.RUN_MARKER}, which a run writes last, listing its "
            "files; a run still going, or a copy made without it)"
        )
    if found.kind != "run":
        raise InputError(
            f"{folder}: a sweep's results; open_result() opens one run's, e.g. {folder / 'variants'}/NAME "
            "(SweepResult.variant)"
        )
    if found.legacy:
        raise InputError(
            f"{folder}: written by an older phri-cosim, whose marker lists no files to check them "
            "against; run the scenario again"
        )
    return found


def open_result(folder: str | Path) -> Result:
    """The :class:`Result` of a run written before (a folder with ``metrics.json``, e.g. ``results/case1``),
    checked against its marker: every file it lists there with its size, ``metrics.json`` with its SHA-256 (each
    trace is checked when it is read). InputError naming the file for any file changed, cut or removed since."""
    folder = Path(folder)
    found = listing(folder)
    manifest.verify_sizes(folder, found)
    return Result(folder, listing=found)


def _read_verified(folder: Path, found: manifest.Manifest, name: str) -> bytes:
    """The bytes of the entry ``name``, checked against the marker ``found`` (InputError naming the file)."""
    try:
        data = (folder / name).read_bytes()
    except OSError:
        data = None
    manifest.verify(folder, found, name, data)
    return data if data is not None else b""


class Traces(Mapping):
    """The recorded runs of a results folder by name (``"predict"``, ``"train-mix_a"``: the CSV file's stem), each
    read on first use into a :class:`pandas.DataFrame` indexed by ``time`` (s), with ``attrs["units"]`` (column →
    unit, from the FMUs' model descriptions), ``attrs["phase"]``, ``attrs["run"]``, ``attrs["complete"]`` and
    ``attrs["fault"]``.

    Each file is checked against the listing the result was made with (its marker): a trace changed since, or one
    that another run wrote into the same folder meanwhile, raises InputError instead of giving other numbers."""

    def __init__(
        self, folder: Path, keep: tempfile.TemporaryDirectory | None = None, found: manifest.Manifest | None = None
    ) -> None:
        self._folder = folder
        self._keep = keep  # a temporary results folder lives as long as its traces too
        self._listing = found if found is not None else listing(folder)
        self._names = sorted(
            name.removesuffix(".meta.json")
            for name in self._listing.entries
            if name.endswith(".meta.json") and "/" not in name
        )
        self._read: dict[str, pandas.DataFrame] = {}

    def __getitem__(self, name: str) -> pandas.DataFrame:
        if name not in self._names:
            from orchestrator.scenario import suggest

            raise KeyError(
                f"{self._folder}: no run {name!r}{suggest(name, self._names)}; runs: {', '.join(self._names)}"
            )
        if name not in self._read:
            if not self._folder.is_dir():
                raise InputError(
                    f"{self._folder}: the results folder is gone (a temporary one is removed by "
                    "Result.close(); run with out=FOLDER to keep it)"
                )
            self._check_same_run()
            meta = _read_verified(self._folder, self._listing, f"{name}.meta.json")
            data = _read_verified(self._folder, self._listing, f"{name}.csv")
            self._read[name] = read_trace(self._folder / f"{name}.csv", data, meta)
        return self._read[name]

    def _check_same_run(self) -> None:
        """InputError once the folder holds another run's results than those this result was read from."""
        now = manifest.read(self._folder)
        if now is None or now.run != self._listing.run:
            other = "no results now" if now is None or now.run is None else f"run {now.run[:8]} now"
            raise InputError(
                f"{self._folder}: replaced by another run since this result was read (run "
                f"{(self._listing.run or '?')[:8]} then, {other}); its traces are gone: open_result() "
                "the folder again for the new run's"
            )

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return f"Traces({', '.join(self._names)})"


def read_trace(csv_path: Path, data: bytes | None = None, meta_data: bytes | None = None) -> pandas.DataFrame:
    """One run's CSV and its ``.meta.json`` as a DataFrame indexed by time, units in ``attrs``: Real columns as
    floats, Integer and Enumeration ones as whole numbers, Boolean ones as booleans, String ones as text (never
    read as a number or a missing value). ``data``, ``meta_data``: their bytes, already read (and checked)."""
    import io

    import pandas

    meta = read_json(csv_path.with_suffix(".meta.json"), meta_data)
    types = meta.get("types", {}) if isinstance(meta.get("types"), dict) else {}
    texts = [name for name, kind in types.items() if kind == "String"]
    try:
        if data is None:
            data = csv_path.read_bytes()
        columns = next(csv.reader([data.split(b"\n", 1)[0].decode()]), [])
        frame = pandas.read_csv(
            io.BytesIO(data),
            index_col="time",
            dtype={name: str for name in texts},
            keep_default_na=False,
            na_values={name: ["nan", "-nan"] for name in columns if name not in texts},
        )
    except (OSError, ValueError, UnicodeDecodeError) as error:
        raise InputError(f"{csv_path}: not a trace of phri-cosim ({str(error)[:120]})") from None
    for name, kind in types.items():
        if name in frame.columns and kind in ("Integer", "Enumeration", "Boolean") and not frame[name].isna().any():
            frame[name] = frame[name].astype("int64" if kind != "Boolean" else "bool")
    units = meta.get("units", {})
    frame.attrs.update(
        units={name: units.get(name, "1") for name in frame.columns},
        time_unit=units.get("time", "s"),
        phase=meta.get("phase"),
        run=meta.get("run"),
        complete=meta.get("complete"),
        fault=meta.get("fault"),
        types=meta.get("types", {}),
    )
    return frame


@dataclass
class Result:
    """What one run of a scenario wrote, read from its folder ``out``.

    ``metrics``: ``metrics.json`` as a dict (its ``units`` entry gives each metric's unit, also as :attr:`units`);
    ``traces``: each run as a DataFrame (:class:`Traces`); ``figures``: the PNG files; ``complete``: whether every
    run reached its stop; ``fault``: else what stopped it (the FMU, the time, the variable). Every file is read
    checked against the folder's marker as it was when the result was made (:func:`listing`).
    """

    out: Path
    outcome: Outcome | None = field(default=None, repr=False)  # the in-memory account, when this process ran it
    _temporary: tempfile.TemporaryDirectory | None = field(default=None, repr=False)
    listing: manifest.Manifest | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.out = Path(self.out)
        if self.listing is None:
            self.listing = listing(self.out)
        ran = self.outcome.run_id if self.outcome is not None else None
        if ran is not None and self.listing.run != ran:
            raise InputError(
                f"{self.out}: replaced by another run as soon as this one had written it (run "
                f"{(self.listing.run or '?')[:8]}, not {ran[:8]}); run with an out folder of its own"
            )
        self.metrics: dict[str, Any] = read_json(
            self.out / "metrics.json", _read_verified(self.out, self.listing, "metrics.json")
        )
        self.traces = Traces(self.out, self._temporary, self.listing)

    @property
    def run_id(self) -> str | None:
        """The id of the run that wrote the folder (its marker's ``run``): another run there has another."""
        return self.listing.run

    @property
    def complete(self) -> bool:
        """Whether every run reached its stop (``metrics.json``'s ``complete``)."""
        return bool(self.metrics.get("complete"))

    @property
    def fault(self) -> str | None:
        """What ended the run, if it did not complete: the first cause (the FMU, the time, the variable, or the
        fit's message), as the command line, ``index.html`` and a sweep's table say it (``metrics.json``'s
        ``fault``)."""
        if self.complete:
            return None
        fault = self.metrics.get("fault")
        return fault if isinstance(fault, str) else "incomplete (metrics.json names no fault)"

    @property
    def units(self) -> dict[str, str]:
        """Each metric's unit (``rms_force``: N, ``tracking_rmse``: mm, ...)."""
        return dict(self.metrics.get("units", {}))

    @property
    def figures(self) -> list[Path]:
        """The PNG figures the run drew (in a temporary folder: there until the result is closed or collected)."""
        self.traces._check_same_run()  # another run's figures are not this result's
        found = (
            list(self.outcome.figures)
            if self.outcome is not None
            else sorted(self.out / name for name in self.listing.entries if name.endswith(".png") and "/" not in name)
        )
        for figure in found:  # each as its run drew it
            _read_verified(self.out, self.listing, figure.relative_to(self.out).as_posix())
        return found

    def metrics_table(self) -> pandas.DataFrame:
        """The metrics of each compared phase (columns ``impedance``, ``proposed``, ...; a further case's as
        ``CASE: impedance``) by metric (rows), with a ``unit`` column: the table the command line prints."""
        import pandas

        from orchestrator.report.metrics import TABLE_ROWS, table_columns

        columns = table_columns(self.metrics)
        rows = [name for name in TABLE_ROWS if any(name in values for _, values in columns)]
        table = pandas.DataFrame({title: [values.get(name) for name in rows] for title, values in columns}, index=rows)
        table.insert(0, "unit", [self.units.get(name, "1") for name in rows])
        table.index.name = "metric"
        return table

    def summary(self) -> str:
        """The table the command line prints at the end of a run (needs the run's own :attr:`outcome`)."""
        from orchestrator.report.summary import summary

        if self.outcome is None:
            raise ValueError(
                f"{self.out}: the summary's timings are those of a run in this process; see metrics_table()"
            )
        return summary(self.outcome)

    def close(self) -> None:
        """Remove the temporary results folder of ``run(scenario)`` without ``out`` (nothing for a kept one)."""
        if self._temporary is not None:
            self._temporary.cleanup()

    def __enter__(self) -> Result:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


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
