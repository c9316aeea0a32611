"""A fit phase: the recorded runs it reads, the network (eqs. 10-12, components.rbf_training) or the limb
model (eq. 8, components.limb_identification) fitted to them, and its record in metrics.json."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from components import limb_identification, rbf_training
from orchestrator.core import limits
from orchestrator.core.recording import RunResult
from orchestrator.errors import RunFault
from orchestrator.pipeline.outcome import PhaseOutcome
from orchestrator.scenario.types import FitPhase, Scenario, Signal, run_file_stem


def _column(results: dict[str, RunResult], signal: Signal) -> dict[str, np.ndarray]:
    return {name: result.column(str(signal)) for name, result in results.items()}


def fit(
    phase: FitPhase,
    outcomes: dict[str, PhaseOutcome],
    path: Path,
    scenario: Scenario,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[Path, dict[str, Any]]:
    """Train the network (or identify the limb model) on the records of the data phases and save it; report what
    the training reached (gradient epochs end early when ``should_stop`` says so)."""
    columns: dict[str, list[np.ndarray]] = {key: [] for key, _ in phase.signals}
    runs = []
    for data_phase in phase.data:
        for run_name, result in outcomes[data_phase].runs.items():
            missing = [str(s) for _, s in phase.signals if str(s) not in result.names]
            if missing:
                raise ValueError(
                    f"{scenario.path}: phases.{phase.name}: signal(s) {', '.join(missing)} are not "
                    f"recorded (add them to 'record')"
                )
            keep = np.nonzero(result.time >= scenario.start + phase.skip - 1e-12)[0][:: phase.decimate]
            for key, signal in phase.signals:
                columns[key].append(result.column(str(signal))[keep])
            runs.append(run_file_stem(data_phase, run_name))
    data = {key: np.concatenate(parts) for key, parts in columns.items()}
    if phase.model == "limb":
        return path, _fit_limb(phase, data, path, runs)
    Z, y = np.column_stack([data[f"inputs.{k}"] for k in phase.inputs]), data["target"]
    network = rbf_training.grid_for_data(tuple(phase.inputs), Z, phase.nodes_per_input, phase.width_scale, phase.margin)
    if len(y) * network.nodes > limits.MAX_DESIGN_VALUES:  # before numpy asks for the memory
        raise ValueError(
            f"{len(y):,} samples × {network.nodes:,} Gaussians are more than the "
            f"{limits.MAX_DESIGN_VALUES:,} values a fit's design matrix may have (raise decimate)"
        )
    if phase.method == "least_squares":
        network = rbf_training.fit_least_squares(network, Z, y, phase.ridge)
    else:
        network = rbf_training.train_gradient(network, Z, y, phase.epochs, phase.target_mse, should_stop)
    network.save(path)
    report = network.report
    return path, {
        "model": "network",
        "network": path.name,
        "inputs": list(phase.inputs),
        "target": str(phase.target),
        "runs": runs,
        "samples": report.samples,
        "nodes": network.nodes,
        "method": report.method,
        "epochs": report.epochs,
        "mse": report.mse,
        "rmse": float(np.sqrt(report.mse)),
        "target_mse": report.target_mse,
        "converged": report.converged,
        "ridge": report.ridge,
        "input_range": {
            n: [float(lo), float(hi)] for n, lo, hi in zip(phase.inputs, network.input_low, network.input_high)
        },
        "output_range": list(network.output_range),
    }


def _fit_limb(phase: FitPhase, data: dict[str, np.ndarray], path: Path, runs: list[str]) -> dict[str, Any]:
    """Identify M_H, C_H and K_H(x) of eq. (8) (components.limb_identification) and save the limb model."""
    model = limb_identification.identify_limb(
        data["inputs.f"],
        data["inputs.x"],
        data["inputs.x_dot"],
        data["inputs.x_ddot"],
        data["target"],
        data["target_derivatives[1]"],
        data["target_derivatives[2]"],
        phase.nodes_per_input,
        phase.width_scale,
        phase.margin,
        phase.ridge,
    )
    model.save(path)
    report = model.report
    return {
        "model": "limb",
        "network": path.name,
        "inputs": list(phase.estimator_inputs),
        "target": str(phase.target),
        "runs": runs,
        "samples": report["samples"],
        "nodes": report["nodes"],
        "method": report["method"],
        "ridge": report["ridge"],
        "M_H": model.M_H,
        "C_H": model.C_H,
        "K_H_range": report["K_H_range"],
        "stiffness_floor": model.stiffness_floor,
        "rms_force_residual": report["rms_force_residual"],
        "relative_force_residual": report["relative_force_residual"],
        "input_range": {"x": list(model.x_range)},
        "output_range": list(model.output_range),
    }


def fit_failed(scenario: Scenario, phase: FitPhase, error: BaseException) -> RunFault:
    """The fault of a fit that could not be made (singular data, a design matrix past its limit)."""
    return RunFault(
        None,
        max(scenario.stop_of(p) for p in scenario.phases if p.name in phase.data),
        f"the fit phase '{phase.name}' failed ({type(error).__name__}: {error})",
    )
