"""What a scenario's runs are judged by once they ran: the metrics of each phase (orchestrator.report.metrics), the
safety figures, the faults they met, and the figures drawn from them."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.core.recording import RunResult
from orchestrator.errors import RunFault
from orchestrator.pipeline.outcome import PhaseOutcome
from orchestrator.report import metrics as metric_functions
from orchestrator.scenario.types import FIGURES, Scenario, run_file_stem
from orchestrator.storage.outputs import OutputFolder


def _signals(scenario: Scenario, result: RunResult, with_estimate: bool) -> dict[str, np.ndarray]:
    spec = scenario.metrics
    signals = {key: result.column(str(getattr(spec, key))) for key in ("force", "position", "velocity", "intention")}
    for key in ("estimate", "outside"):
        signal = getattr(spec, key)
        if with_estimate and signal is not None and str(signal) in result.names:
            signals[key] = result.column(str(signal))
    return signals


def _phase_metrics(
    scenario: Scenario, outcomes: dict[str, PhaseOutcome], phase_name: str | None, with_estimate: bool
) -> dict[str, Any] | None:
    """The metrics of a phase's (first) run over the window, in the reported units; None if it did not complete."""
    outcome = outcomes.get(phase_name) if phase_name else None
    if outcome is None or not outcome.runs:
        return None
    result = next(iter(outcome.runs.values()))
    if not result.complete:
        return None
    spec = scenario.metrics
    signals = _signals(scenario, result, with_estimate)
    return {
        "phase": phase_name,
        **metric_functions.reported(
            metric_functions.phase_metrics(
                result.time,
                signals["force"],
                signals["position"],
                signals["velocity"],
                signals["intention"],
                spec.window,
                spec.omega,
                signals.get("estimate"),
                signals.get("outside"),
            )
        ),
    }


def _safety(scenario: Scenario, outcomes: dict[str, PhaseOutcome]) -> dict[str, Any]:
    """Peak force and power of every run, from start to its end (or its fault), against the scenario's limits."""
    spec = scenario.metrics
    runs = {}
    for outcome in outcomes.values():
        for run_name, result in outcome.runs.items():
            if str(spec.force) not in result.names or str(spec.velocity) not in result.names:
                continue
            checked = metric_functions.safety(
                result.time,
                result.column(str(spec.force)),
                result.column(str(spec.velocity)),
                spec.max_force,
                spec.max_power,
            )
            runs[run_file_stem(outcome.name, run_name)] = {**checked, "complete": result.complete}
    return {
        "max_force": spec.max_force,
        "max_power": spec.max_power,
        "runs": runs,
        "within_limits": all(r["within_limits"] for r in runs.values()),
    }


def scenario_metrics(scenario: Scenario, outcomes: dict[str, PhaseOutcome], complete: bool) -> dict[str, Any]:
    """metrics.json: the report's phases measured over the window, the force reduction, the report's further cases
    alike, the safety check of every run, and the fits."""
    content: dict[str, Any] = {"scenario": scenario.name, "complete": complete}
    spec = scenario.metrics
    if spec is not None:
        content["window"] = list(spec.window)
    fits = {o.name: o.fit for o in outcomes.values() if o.fit is not None}
    report = scenario.report
    for key, phase_name in (
        ("impedance", report.impedance),
        ("proposed", report.proposed),
        ("proposed_adaptive", report.proposed_adaptive),
    ):
        measured = _phase_metrics(scenario, outcomes, phase_name, with_estimate=key != "impedance")
        if measured is not None:
            content[key] = measured
    if "impedance" in content:
        for key, label in (("proposed", "force_reduction"), ("proposed_adaptive", "force_reduction_adaptive")):
            if key in content:
                content[label] = metric_functions.force_reduction(
                    content["impedance"]["rms_force"], content[key]["rms_force"]
                )
    cases = {}
    for case, (impedance, proposed) in report.cases.items():
        pair = {
            "impedance": _phase_metrics(scenario, outcomes, impedance, with_estimate=False),
            "proposed": _phase_metrics(scenario, outcomes, proposed, with_estimate=True),
        }
        cases[case] = {k: v for k, v in pair.items() if v is not None}
        if len(cases[case]) == 2:
            cases[case]["force_reduction"] = metric_functions.force_reduction(
                pair["impedance"]["rms_force"], pair["proposed"]["rms_force"]
            )
    if cases:
        content["cases"] = cases
    if spec is not None:
        content["safety"] = _safety(scenario, outcomes)
    if fits:
        content["fit"] = copy.deepcopy(fits)
    paced = {
        run_file_stem(o.name, name): r.realtime
        for o in outcomes.values()
        for name, r in o.runs.items()
        if r.realtime is not None
    }
    if paced:
        content["realtime"] = paced
    if any(key in content for key in ("impedance", "proposed", "proposed_adaptive", "cases", "safety")):
        content["units"] = {name: unit for name, (unit, _) in metric_functions.REPORTED_UNITS.items()}
    return content


def with_fault(metrics: dict[str, Any], fault: RunFault | None, failures: dict[str, str]) -> dict[str, Any]:
    """metrics.json with the one record of what ended an incomplete pipeline, after ``complete``: ``fault``, the
    first cause's text (what the command line, index.html, the API and a sweep's table all show), and
    ``failures``, every run or fit that did not complete and why. A complete run's file is as before."""
    if fault is None:
        return metrics
    ordered = {}
    for key, value in metrics.items():
        ordered[key] = value
        if key == "complete":
            ordered["fault"], ordered["failures"] = str(fault), dict(failures)
    return ordered


def draw(scenario: Scenario, outcomes: dict[str, PhaseOutcome], out: OutputFolder) -> list[Path]:
    """The paper's figures for the report's phases."""
    from orchestrator.report import (
        plots,  # matplotlib is a quarter of a second to import: not in runs that draw nothing (sweeps)
    )

    report, spec = scenario.report, scenario.metrics
    if spec is None:
        return []
    names = {kind: report.figures.get(kind, default) for kind, (default, _) in FIGURES.items()}
    paper = {kind: report.paper_figures.get(kind, figure) for kind, (_, figure) in FIGURES.items()}
    drawn = []
    phases = {"impedance": report.impedance, "proposed": report.proposed}
    results = {k: next(iter(outcomes[p].runs.values())) for k, p in phases.items() if p and outcomes.get(p)}
    label = scenario.name
    if "impedance" in results:
        r = results["impedance"]
        s = _signals(scenario, r, False)
        drawn.append(
            plots.trajectory(
                out.path(names["impedance_trajectory"]),
                plots.title_for(
                    label, "desired and actual trajectory, impedance control", paper["impedance_trajectory"]
                ),
                r.time,
                s["intention"],
                s["position"],
            )
        )
        drawn.append(
            plots.force(
                out.path(names["impedance_force"]),
                plots.title_for(label, "interaction force, impedance control", paper["impedance_force"]),
                [("impedance", "impedance control", r.time, s["force"])],
            )
        )
    if "proposed" in results:
        r = results["proposed"]
        s = _signals(scenario, r, True)
        drawn.append(
            plots.trajectory(
                out.path(names["proposed_trajectory"]),
                plots.title_for(
                    label, "desired, estimated and actual trajectory, proposed method", paper["proposed_trajectory"]
                ),
                r.time,
                s["intention"],
                s["position"],
                s.get("estimate"),
            )
        )
        drawn.append(
            plots.force(
                out.path(names["proposed_force"]),
                plots.title_for(label, "interaction force, proposed method", paper["proposed_force"]),
                [("proposed", "estimated intention", r.time, s["force"])],
            )
        )
    if len(results) == 2:
        series = [
            (k, title, results[k].time, _signals(scenario, results[k], False)["force"])
            for k, title in (("impedance", "impedance control"), ("proposed", "estimated intention"))
        ]
        drawn.append(
            plots.force(
                out.path(names["force_comparison"]),
                plots.title_for(label, "interaction force, both controllers", paper["force_comparison"]),
                series,
            )
        )
    return drawn
