"""The commands that run scenarios and sweeps: ``run``, ``check`` (a scenario or a sweep file) and ``sweep``."""

from __future__ import annotations

import sys
from pathlib import Path

from orchestrator.commands.arguments import EXIT_DONE, EXIT_FAULT, Stopped, say
from orchestrator.errors import one_line
from orchestrator.process import signals


def load(path: Path, results: Path, overrides: dict | None = None):
    from orchestrator.api import load_scenario

    return load_scenario(path, overrides, results=results)


def behind(outcome) -> list[str]:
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


def results_folder(scenario, out: Path | None) -> Path:
    return out if out is not None else scenario.results / scenario.name


def check_command(args) -> int:
    from orchestrator.api import check
    from orchestrator.sweep.study import is_sweep_file

    if is_sweep_file(args.scenario):
        return check_sweep(args)
    report = check(load(args.scenario, args.results))
    print(f"{args.scenario}: ok ({report.simulations} simulation(s), {report.phases} phase(s))")
    for line in report.unconnected_inputs:
        print(f"  unconnected input (kept at its start value): {line}")
    for line in report.recordable if args.recordable else ():
        print(f"  recordable: {line}")
    return EXIT_DONE


def check_sweep(args) -> int:
    from orchestrator.sweep.study import check_before_running, load_sweep

    sweep = load_sweep(args.scenario, args.results)
    simulations, checked = check_before_running(sweep)
    print(
        f"{args.scenario}: ok (base {sweep.base.name}: {simulations} simulation(s); {len(sweep.variants)} "
        f"variant(s), every value at every target; the runs of {', '.join(checked)} checked)"
    )
    return EXIT_DONE


def run_command(args) -> int:
    from orchestrator import api
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.progress import Progress

    scenario = load(args.scenario, args.results, None if args.realtime is None else {"realtime.factor": args.realtime})
    out = results_folder(scenario, args.out)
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
                verbose=say if args.verbose else None,
                should_stop=stop,
                handle_signals=False,
            )
        except pipeline.StoppedBeforeStart:
            raise Stopped(stop.number, "before the first step") from None
        finally:
            progress.close()
        print(result.summary())
        for line in behind(result.outcome):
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


def sweep_command(args) -> int:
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
            verbose=say if args.verbose else None,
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
