"""The commands around the runs: ``export-ssp``, ``run-ssp``, ``compare-engines``, ``container``, ``bench``,
``init``, ``schema`` and ``docs``."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from orchestrator.commands.arguments import EXIT_DONE, EXIT_FAULT, Stopped, prog, say
from orchestrator.core.master import RunFault
from orchestrator.errors import InputError, one_line
from orchestrator.process import signals


def export_command(args) -> int:
    from orchestrator.api import load_scenario
    from orchestrator.interop.ssp import export, predicting_phase, refuse_events
    from orchestrator.progress import Progress
    from orchestrator.scenario.types import FitPhase, SimulatePhase, steps_between

    scenario = load_scenario(args.scenario, results=args.results)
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
                say if args.verbose else None,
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


def run_ssp_command(args) -> int:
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


def compare_command(args) -> int:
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


def container_command(args) -> int:
    from orchestrator.interop.container import build_container

    print(f"wrote {build_container(args.directory, args.out)}")
    return EXIT_DONE


def bench_command(args) -> int:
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


def init_command(args) -> int:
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
    print(f"wrote {len(files)} files into {target}; run, e.g.: {prog()} {target / 'case1.yaml'}")
    return EXIT_DONE


def schema_command(args) -> int:
    from orchestrator.scenario import json_schema as schema

    if args.out.exists() and not args.out.is_dir():
        raise InputError(f"{args.out}: exists and is not a folder (choose another --out)")
    for path in schema.write(args.out):
        print(f"wrote {path}")
    if args.readme is not None:
        print(f"wrote {schema.render_readme(args.readme)}")
    return EXIT_DONE


def docs_command(args) -> int:
    from orchestrator.docs import recipes, study_recipes
    from orchestrator.docs.tables import make

    if not (args.root / "docs").is_dir():
        raise InputError(f"{args.root}: not a checkout of phri-cosim (no docs/); give --root")
    changed = make(
        args.root,
        args.blocks or None,
        args.quick,
        args.check,
        say=say,
        recipes={**recipes.RECIPES, **study_recipes.RECIPES},
        figures={**recipes.FIGURES, **study_recipes.FIGURES},
    )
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
