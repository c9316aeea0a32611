"""Parameter sweeps and Monte Carlo studies: variants of a base scenario, each run as a task on dask.distributed.

A sweep file names a base scenario, the parameters to vary (a grid, or random samples from stated distributions
with a seed), the metric to plot, and optionally the phases to run. Each variant is the base scenario with the
values set at the parameter's targets (dotted paths, see :func:`orchestrator.scenario.load`), validated here, and
read once into a snapshot (:mod:`orchestrator.pipeline.provenance`): its task gets the snapshot and the bytes of its files,
never a path to open (:mod:`orchestrator.sweep.variant`; the cluster: :mod:`orchestrator.sweep.cluster`). Results
go to ``DIR/variants/<id>/`` (the variant's own results and ``row.json``) and ``DIR/sweep.csv``. A variant whose
``row.json`` says it completed under the same key (its snapshot's inputs and the code's identity), in a folder
whose files are as its run wrote them, is not run again, so an interrupted sweep restarted with the same ``--out``
resumes; ``sweep.json`` says how many rows were reused and why the others were not.
"""

from __future__ import annotations

import csv
import io
import json
from collections import Counter
from pathlib import Path
from typing import Any

from orchestrator.errors import InputError, quote
from orchestrator.scenario.where import ScenarioError
from orchestrator.storage.names import inside, resolved
from orchestrator.sweep.file import (  # noqa: F401
    CONTROLLERS,
    Sweep,
    Swept,
    blamed,
    load_sweep,
    select_phases,
    variant_id,
    variant_overrides,
)
from orchestrator.sweep.variant import KEY, LOST, NOT_RUN, STOPPED, TIMING, flat, not_run, run_variant  # noqa: F401

#: why a variant's row was not reused (sweep.json's ``not_reused``)
NEW, FAILED, INPUTS_CHANGED, CODE_CHANGED, FILES_CHANGED = (
    "new",
    "failed",
    "inputs changed",
    "code changed",
    "files changed",
)


def check(sweep: Sweep) -> list:
    """Every variant must be a valid scenario: found before any task is submitted (the base is read once); the
    variants' scenarios, in order."""
    from orchestrator.scenario import from_raw, read_raw

    raw, sources = read_raw(sweep.base)
    scenarios = []
    for values in sweep.variants:
        try:
            scenario = from_raw(sweep.base, raw, sources, variant_overrides(sweep, values), sweep.results)
        except InputError as error:
            try:  # the base's own problem, which no value of the sweep changes: said as it is
                from_raw(sweep.base, raw, sources, {}, sweep.results)
            except InputError as own:
                if str(own) == str(error):
                    raise
            raise blamed(sweep, values, error) from None
        scenarios.append(select_phases(scenario, sweep.phases, sweep.path))
    return scenarios


#: how many variants ``check`` builds the masters of (the first, the last and one between): the others differ only in
#: values, which :func:`check` has already validated for every variant
SAMPLE = 3


def check_before_running(sweep: Sweep, sample: int = SAMPLE) -> tuple[int, list[str]]:
    """All that ``python -m orchestrator check`` finds in a sweep file without running it: the base scenario as
    a run checks it (its FMUs opened, their ports and parameters matched), every variant's values at every target
    (:func:`check`), and the masters of ``sample`` variants spread over the sweep. Problems name the sweep file's
    field (``base``, or the parameter that set the value). The base's simulations, and the variants checked."""
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.scenario import from_raw, read_raw

    try:
        raw, sources = read_raw(sweep.base)
        base = select_phases(from_raw(sweep.base, raw, sources, {}, sweep.results), sweep.phases, sweep.path)
        simulations = len(pipeline.check(base, base.results / base.name))
    except InputError as error:
        if getattr(error, "path", None) == str(sweep.path):
            raise  # a problem of the sweep file itself (its phases)
        raise ScenarioError(sweep.path, "base", str(error)) from None
    scenarios = check(sweep)
    count = len(scenarios)
    picked = sorted({round(k * (count - 1) / max(sample - 1, 1)) for k in range(min(sample, count))})
    for index in picked:
        try:
            pipeline.check(scenarios[index], scenarios[index].results / scenarios[index].name)
        except InputError as error:
            raise blamed(sweep, sweep.variants[index], error) from None
    return simulations, [variant_id(index) for index in picked]


def is_sweep_file(path: Path) -> bool:
    """Whether ``path`` reads as a sweep file (a mapping with a ``base`` key, which no scenario has). Not a file (a
    shipped scenario's name, say): False, and the scenario's loader says what it is."""
    from orchestrator.scenario import read_yaml

    if not path.is_file():
        return False
    raw = read_yaml(path)
    return isinstance(raw, dict) and "base" in raw


def snapshots(scenarios: list) -> list:
    """Each variant's :class:`~orchestrator.pipeline.provenance.Snapshot`: the FMUs built, every file read once for all of
    them (a file the variants share is read and hashed once)."""
    from orchestrator.pipeline.provenance import take

    read: dict = {}
    return [take(scenario, read) for scenario in scenarios]


def reuse_problem(folder: Path, index: int, key: dict[str, str]) -> str | None:
    """Why the row in the variant's ``folder`` may not stand for it (None: it may): none there (new), not
    complete (failed), made under another key (inputs or code changed), or its files changed since it was
    written (the marker's sizes, and the digests of row.json and metrics.json)."""
    from orchestrator.storage import manifest

    found = manifest.read(folder) if folder.is_dir() else None
    if found is None or found.legacy or found.kind != "run":
        return NEW
    try:
        data = (folder / "row.json").read_bytes()
        row = json.loads(data)
    except (OSError, ValueError):
        return NEW
    if not isinstance(row, dict) or row.get("variant") != variant_id(index):
        return NEW
    if row.get("status") != "complete":
        return FAILED
    made = row.get(KEY)
    if not isinstance(made, dict) or made.get("code") != key["code"]:  # an older version's row: other code too
        return CODE_CHANGED
    if made.get("inputs") != key["inputs"]:
        return INPUTS_CHANGED
    if manifest.problem(folder, found, "row.json", data) or manifest.problem(folder, found, "metrics.json"):
        return FILES_CHANGED
    try:
        manifest.verify_sizes(folder, found)
    except InputError:
        return FILES_CHANGED
    return None


def run(
    sweep: Sweep,
    out: Path,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    verbose=None,
    should_stop=None,
) -> list[dict[str, Any]]:
    """Run every variant not yet done on a dask.distributed cluster; write sweep.csv and the plots.

    ``should_stop`` (a signal's reason, asked while the variants run): the variants running stop after their
    current step and keep their results, marked stopped; those not begun are not run; the table is written. A
    cluster lost on the way (its scheduler gone) is a fault: the rows finished are written, the others marked
    lost."""
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.storage.outputs import SweepFolder

    out = Path(out)
    if scheduler is not None:
        _check_scheduler(scheduler)
    scenarios = check(sweep)
    taken = snapshots(scenarios)  # the FMUs built once, here, and every file read once, before any worker runs
    inputs = sorted({sweep.path, *(f for scenario in scenarios for f in pipeline.inputs(scenario))})
    with SweepFolder(
        out, inputs
    ):  # the sweep writes in place (it resumes), each variant through its own staging folder
        return _run(sweep, resolved(out), scheduler, workers, progress, verbose, taken, should_stop)


def distinct_fmus(scenarios: list) -> list:
    """One variant per distinct choice of FMUs (a variant may swap a component, or its FMI version)."""
    distinct = {repr(sorted((i, r.component, r.fmi, str(r.path)) for i, r in s.fmus.items())): s for s in scenarios}
    return list(distinct.values())


def _check_scheduler(address: str) -> None:
    """A scheduler's address, as dask reads it (scheme://host:port, tcp by default), refused before anything is
    made; whether one answers there is known only by connecting."""
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import backends

    try:
        scheme, location = parse_address(address)
        if scheme not in backends:
            raise ValueError(f"unknown scheme '{scheme}' (known: {', '.join(sorted(backends))})")
        if scheme in ("tcp", "tls", "ws", "wss"):
            parse_host_port(location)
    except ValueError as error:
        raise InputError(
            f"--scheduler: {quote(address)} is not a scheduler's address ({error}); e.g. tcp://HOST:8786"
        ) from None


def _run(
    sweep: Sweep,
    out: Path,
    scheduler: str | None,
    workers: int | None,
    progress: bool,
    verbose,
    taken: list,
    should_stop=None,
) -> list[dict[str, Any]]:
    from orchestrator.storage import manifest
    from orchestrator.storage.results import atomic_write
    from orchestrator.sweep.cluster import run_on_cluster

    previous = manifest.read(out) if out.is_dir() else None
    about = {"sweep": sweep.name, "file": str(sweep.path)}

    def claim() -> None:
        """Make the folder a sweep's (its marker), once the cluster is there: a sweep that cannot reach one makes
        nothing."""
        out.mkdir(parents=True, exist_ok=True)
        if previous is None or previous.legacy:
            manifest.write_sweep(out, about, [])
            if previous is not None and previous.kind == "sweep":  # an older version's marker, under the run's name
                (out / manifest.RUN_MARKER).unlink(missing_ok=True)

    rows: dict[int, dict[str, Any]] = {}
    todo, why = [], Counter()
    for index in range(len(sweep.variants)):
        folder = out / "variants" / variant_id(index)
        problem = reuse_problem(folder, index, taken[index].key())
        if problem is None:
            row = json.loads((folder / "row.json").read_bytes())
            row.pop(KEY)
            rows[index] = row
        else:
            todo.append(index)
            why[problem] += 1
    timing: dict[str, Any] = {
        "variants_run": len(todo),
        "variants_skipped": len(rows),
        "reused": len(rows),
        "not_reused": dict(sorted(why.items())),
    }
    if todo and not (should_stop and should_stop()):
        timing.update(
            run_on_cluster(sweep, out, scheduler, workers, progress, verbose, taken, todo, rows, claim, should_stop)
        )
    claim()  # (again, for a sweep with nothing to run)
    for index in range(len(sweep.variants)):  # a variant the stop kept from being submitted: a row that says so
        if index not in rows:
            rows[index] = not_run({"variant": variant_id(index), **sweep.variants[index]}, "before it began")
    timing["variants_run"] = sum(1 for i in todo if rows[i]["status"] not in (NOT_RUN, LOST))
    ordered = [rows[i] for i in sorted(rows)]
    written = [
        write_table(inside(out, "sweep.csv"), sweep, ordered),
        atomic_write(inside(out, "sweep.json"), json.dumps({"sweep": str(sweep.path), **timing}, indent=2) + "\n"),
    ]
    written += plot(out, sweep, ordered)
    names = {path.name for path in written}
    for name in (
        previous.entries if previous is not None else {}
    ):  # what an earlier sweep here drew and this one did not
        if name not in names and "/" not in name and name.endswith((".png", ".csv", ".json")):
            (out / name).unlink(missing_ok=True)
    manifest.write_sweep(out, about, sorted(names))
    return ordered


def write_table(path: Path, sweep: Sweep, rows: list[dict[str, Any]]) -> Path:
    from orchestrator.storage.results import atomic_write

    fixed = ["variant", *[p.name for p in sweep.parameters], "status", "error"]
    metrics = sorted({k for row in rows for k in row if not k.startswith("_")} - set(fixed))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fixed + metrics, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items() if not k.startswith("_")})
    return atomic_write(path, buffer.getvalue())


def plot(out: Path, sweep: Sweep, rows: list[dict[str, Any]]) -> list[Path]:
    """The sweep's figures: a random sweep of two or more numeric parameters, one figure of the population over the
    first two; otherwise, for each numeric parameter, the rms force of both controllers and the chosen metric against
    it (a parameter that is a choice of words has no axis: not drawn)."""
    from orchestrator.report import plots
    from orchestrator.report.metrics import column_unit

    def numeric(name: str, done: list[dict[str, Any]]) -> bool:
        return all(isinstance(r.get(name), (int, float)) and not isinstance(r.get(name), bool) for r in done)

    drawn = []
    done = [r for r in rows if r.get("status") == "complete"]
    names = [p.name for p in sweep.parameters if numeric(p.name, done)]
    if sweep.section != "grid" and len(names) >= 2:  # a Monte Carlo population: one figure, over the first two
        return (
            [plots.population(inside(out, figure_name(sweep, names[0])), sweep.name, done, names, sweep.metric)]
            if done
            else []
        )
    for parameter in sweep.parameters:
        done = [r for r in rows if r.get("status") == "complete" and isinstance(r.get(parameter.name), (int, float))]
        if not done:
            continue
        unit, others = column_unit(sweep.metric) or "", [p.name for p in sweep.parameters if p.name != parameter.name]
        drawn.append(
            plots.sweep(
                inside(out, figure_name(sweep, parameter.name)),
                f"{sweep.name}: {sweep.metric}",
                parameter.name,
                done,
                sweep.metric,
                unit,
                others,
            )
        )
    return drawn


def figure_name(sweep: Sweep, parameter: str) -> str:
    """The file of the figure against ``parameter`` in the sweep's folder."""
    return f"{sweep.name}_{parameter}.png"
