"""Parameter sweeps and Monte Carlo studies: variants of a base scenario, each run as a task on dask.distributed.

A sweep file names a base scenario, the parameters to vary (a grid, or random samples from stated distributions
with a seed), the metric to plot, and optionally the phases to run. Each variant is the base scenario with the
values set at the parameter's targets (dotted paths, see :func:`orchestrator.scenario.load`). Results go to
``DIR/variants/<id>/`` (the variant's own results and ``row.json``) and ``DIR/sweep.csv``; a variant whose
``row.json`` exists is not run again, so an interrupted sweep restarted with the same ``--out`` resumes.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .scenario import ScenarioError, _read_yaml, suggest

SWEEP_KEYS = ("name", "base", "description", "metric", "grid", "random", "phases")
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice")


@dataclass(frozen=True)
class Swept:
    name: str
    targets: tuple[str, ...]


@dataclass(frozen=True)
class Sweep:
    path: Path
    name: str
    base: Path
    metric: str
    parameters: tuple[Swept, ...]
    variants: tuple[dict[str, Any], ...]  # parameter name → value
    phases: tuple[str, ...] | None


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; :class:`ScenarioError` names the field of a problem."""
    path = Path(path)
    raw = _read_yaml(path)

    def fail(field: str, message: str) -> ScenarioError:
        return ScenarioError(path, field, message)

    for key in raw:
        if key not in SWEEP_KEYS:
            raise fail(str(key), f"unknown key{suggest(str(key), SWEEP_KEYS)}")
    for key in ("name", "base", "metric"):
        if not isinstance(raw.get(key), str) or not raw[key]:
            raise fail(key, "missing (required), a string")
    base = (path.parent / raw["base"]).resolve()
    if not base.is_file():
        raise fail("base", f"{base}: scenario file not found")
    if ("grid" in raw) == ("random" in raw):
        raise fail("grid", "give exactly one of 'grid' (every combination) or 'random' (samples)")
    phases = raw.get("phases")
    if phases is not None and (not isinstance(phases, list) or not all(isinstance(p, str) for p in phases)):
        raise fail("phases", "must be a list of phase names of the base scenario")

    def targets(where: str, spec: dict) -> tuple[str, ...]:
        value = spec.get("targets")
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not value or not all(isinstance(t, str) for t in value):
            raise fail(f"{where}.targets", "must list the dotted paths the value is set at")
        return tuple(value)

    parameters, variants = [], []
    if "grid" in raw:
        grid = raw["grid"]
        if not isinstance(grid, dict) or not grid:
            raise fail("grid", "must map parameter names to {targets, values}")
        axes = []
        for name, spec in grid.items():
            where = f"grid.{name}"
            if not isinstance(spec, dict) or set(spec) - {"targets", "values"}:
                raise fail(where, "must be {targets: [...], values: [...]}")
            values = spec.get("values")
            if not isinstance(values, list) or not values:
                raise fail(f"{where}.values", "must be a non-empty list")
            for i, v in enumerate(values):
                if isinstance(v, float) and not math.isfinite(v):
                    raise fail(f"{where}.values[{i + 1}]", f"must be finite, not {v}")
            parameters.append(Swept(name, targets(where, spec)))
            axes.append(values)
        variants = [dict(zip([p.name for p in parameters], combo)) for combo in itertools.product(*axes)]
    else:
        spec = raw["random"]
        if not isinstance(spec, dict) or set(spec) - {"samples", "seed", "parameters"}:
            raise fail("random", "must be {samples: N, seed: S, parameters: {...}}")
        samples, seed = spec.get("samples"), spec.get("seed")
        if not isinstance(samples, int) or samples < 1:
            raise fail("random.samples", "must be a whole number of at least 1")
        if not isinstance(seed, int):
            raise fail("random.seed", "must be a whole number (the studies are reproducible)")
        rng = np.random.default_rng(seed)
        columns = {}
        for name, dist in (spec.get("parameters") or {}).items():
            where = f"random.parameters.{name}"
            kinds = [k for k in dist if k in DISTRIBUTIONS] if isinstance(dist, dict) else []
            if len(kinds) != 1:
                raise fail(where, f"must give targets and one distribution of {', '.join(DISTRIBUTIONS)}")
            kind, args = kinds[0], dist[kinds[0]]
            parameters.append(Swept(name, targets(where, dist)))
            if kind == "choice":
                columns[name] = [args[int(i)] for i in rng.integers(0, len(args), samples)]
                continue
            if not (isinstance(args, list) and len(args) == 2 and all(isinstance(a, (int, float)) for a in args)):
                raise fail(f"{where}.{kind}", "must be [a, b] (bounds, or mean and standard deviation)")
            a, b = float(args[0]), float(args[1])
            drawn = {"uniform": lambda: rng.uniform(a, b, samples),
                     "loguniform": lambda: np.exp(rng.uniform(math.log(a), math.log(b), samples)),
                     "normal": lambda: rng.normal(a, b, samples)}[kind]()  # fmt: skip
            columns[name] = [float(v) for v in drawn]
        if not columns:
            raise fail("random.parameters", "must name at least one parameter")
        variants = [{name: columns[name][i] for name in columns} for i in range(samples)]
    return Sweep(path, raw["name"], base, raw["metric"], tuple(parameters), tuple(variants),
                 tuple(phases) if phases else None)  # fmt: skip


def variant_overrides(sweep: Sweep, values: dict[str, Any]) -> dict[str, Any]:
    return {target: values[p.name] for p in sweep.parameters for target in p.targets}


def variant_id(index: int) -> str:
    return f"v{index:04d}"


def check(sweep: Sweep) -> None:
    """Every variant must be a valid scenario: found before any task is submitted."""
    from .scenario import load

    for values in sweep.variants:
        scenario = load(sweep.base, variant_overrides(sweep, values))
        _select_phases(scenario, sweep.phases)


def _select_phases(scenario, names):
    from dataclasses import replace

    if names is None:
        return scenario
    known = [p.name for p in scenario.phases]
    for name in names:
        if name not in known:
            raise ScenarioError(scenario.path, "phases", f"the base scenario has no phase '{name}'{suggest(name, known)}")
    return replace(scenario, phases=tuple(p for p in scenario.phases if p.name in names))


def run_variant(base: str, overrides: dict[str, Any], phases: list[str] | None, out: str, values: dict[str, Any],
                index: int) -> dict[str, Any]:  # fmt: skip
    """One task: the variant's pipeline, in this worker process, with the FMUs extracted once per worker."""
    from . import pipeline
    from .master import keep_extractions
    from .results import write_json
    from .scenario import load

    keep_extractions()
    row: dict[str, Any] = {"variant": variant_id(index), **values}
    try:
        scenario = _select_phases(load(base, overrides), phases)
        outcome = pipeline.run(scenario, Path(out), workers=1)
        row["status"] = "complete" if outcome.complete else "failed"
        row["error"] = "" if outcome.complete else str(outcome.fault)
        row.update(_flat(outcome.metrics))
    except Exception as error:  # a broken variant is a row of the table, not the end of the sweep
        row["status"], row["error"] = "error", f"{type(error).__name__}: {error}"
    write_json(Path(out) / "row.json", row)
    return row


def _flat(metrics: dict[str, Any]) -> dict[str, Any]:
    flat = {}
    for key, value in metrics.items():
        if isinstance(value, dict) and key in ("impedance", "proposed", "proposed_adaptive"):
            flat.update({f"{key}.{k}": v for k, v in value.items() if isinstance(v, (int, float))})
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            flat[key] = value
    return flat


def run(sweep: Sweep, out: Path, scheduler: str | None = None, workers: int | None = None,
        progress: bool = True) -> list[dict[str, Any]]:  # fmt: skip
    """Run every variant not yet done on a dask.distributed cluster; write sweep.csv and the plots."""
    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    from . import pipeline
    from .parallel import default_workers
    from .scenario import load

    out = Path(out)
    check(sweep)
    pipeline.fmu_files(load(sweep.base))  # built once, here, before any worker needs them
    out.mkdir(parents=True, exist_ok=True)
    rows: dict[int, dict[str, Any]] = {}
    todo = []
    for index, values in enumerate(sweep.variants):
        done = out / "variants" / variant_id(index) / "row.json"
        if done.is_file():
            rows[index] = json.loads(done.read_text())
        else:
            todo.append(index)
    timing: dict[str, Any] = {"variants_run": len(todo), "variants_skipped": len(rows)}
    if todo:
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1, processes=True,
                                   dashboard_address=None, host="127.0.0.1")  # fmt: skip
        client = Client(cluster if cluster is not None else scheduler)
        timing["workers"] = len(client.scheduler_info()["workers"])
        started = time.perf_counter()
        try:
            futures = {client.submit(run_variant, str(sweep.base), variant_overrides(sweep, sweep.variants[i]),
                                     list(sweep.phases) if sweep.phases else None,
                                     str(out / "variants" / variant_id(i)), sweep.variants[i], i,
                                     key=f"{sweep.name}-{variant_id(i)}", pure=False): i for i in todo}  # fmt: skip
            bar = tqdm(total=len(sweep.variants), initial=len(rows), unit="variant", disable=not progress or None,
                       desc=sweep.name, leave=False)  # fmt: skip
            for future in as_completed(futures):
                rows[futures[future]] = future.result()
                bar.update(1)
            bar.close()
            timing["seconds"] = time.perf_counter() - started
            timing["variants_per_second"] = len(todo) / timing["seconds"]
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    ordered = [rows[i] for i in sorted(rows)]
    write_table(out / "sweep.csv", sweep, ordered)
    (out / "sweep.json").write_text(json.dumps({"sweep": str(sweep.path), **timing}, indent=2) + "\n")
    plot(out, sweep, ordered)
    return ordered


def write_table(path: Path, sweep: Sweep, rows: list[dict[str, Any]]) -> Path:
    from .results import atomic_write

    fixed = ["variant", *[p.name for p in sweep.parameters], "status", "error"]
    metrics = sorted({k for row in rows for k in row} - set(fixed))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fixed + metrics, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    return atomic_write(path, buffer.getvalue())


def plot(out: Path, sweep: Sweep, rows: list[dict[str, Any]]) -> list[Path]:
    """For each swept parameter: the rms force of both controllers and the chosen metric against it."""
    from . import plots

    drawn = []
    for parameter in sweep.parameters:
        done = [r for r in rows if r.get("status") == "complete" and isinstance(r.get(parameter.name), (int, float))]
        if not done:
            continue
        drawn.append(plots.sweep(out / f"{sweep.name}_{parameter.name}.png", f"{sweep.name}: {sweep.metric}",
                                 parameter.name, done, sweep.metric))  # fmt: skip
    return drawn
