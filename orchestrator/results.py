"""A finished run as the Python API gives it: :func:`open_result` on a results folder, verified against its
marker when read; :class:`Result` (metrics, units, figures, fault) and its :class:`Traces` as pandas tables with
units. :mod:`orchestrator.api` runs and hands these back."""

from __future__ import annotations

import csv
import json
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from orchestrator.errors import InputError
from orchestrator.storage import manifest

if TYPE_CHECKING:
    import pandas

    from orchestrator.pipeline.phases import Outcome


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
