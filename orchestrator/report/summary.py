"""The table printed at the end of a run: each phase's runs with their steps, wall time and status, the fit's line,
the metrics table and the safety line."""

from __future__ import annotations

from typing import Any

from orchestrator.errors import one_line
from orchestrator.report.metrics import TABLE_ROWS, reductions, safety_line, table_columns


def fit_summary(record: dict[str, Any]) -> str:
    """One line on what a fit reached (its record in metrics.json)."""
    if record.get("model") == "limb":
        low, high = record["K_H_range"]
        return (
            f"limb model: M_H {record['M_H']:.4g} kg, C_H {record['C_H']:.4g} N s/m, K_H {low:.4g}-{high:.4g} N/m, "
            f"force residual {100 * record['relative_force_residual']:.2g} %"
        )
    return f"{record['method']}, {record['nodes']} nodes, {record['epochs']} epoch(s), MSE {record['mse']:.3g} m²"


def summary(outcome: Any) -> str:
    """The table printed at the end of a run (``outcome``: the pipeline's :class:`~orchestrator.pipeline.phases.Outcome`)."""
    lines = [
        f"results in {outcome.out}",
        "",
        f"{'phase':<22} {'run':<16} {'steps':>8} {'wall s':>8} {'steps/s':>9}  status",
    ]
    for phase in outcome.phases:
        if phase.kind == "fit":
            fit = phase.fit
            lines.append(f"{phase.name:<22} {'(fit)':<16} {fit['samples']:>8} {'':>8} {'':>9}  {fit_summary(fit)}")
            continue
        for run_name, result in phase.runs.items():
            rate = result.steps / result.wall_time if result.wall_time > 0 else float("nan")
            status = "complete" if result.complete else f"INCOMPLETE: {one_line(str(result.fault), 160)}"
            lines.append(
                f"{phase.name:<22} {run_name or '-':<16} {result.steps:>8} {result.wall_time:>8.2f} "
                f"{rate:>9.0f}  {status}"
            )
    metrics = outcome.metrics
    columns = table_columns(metrics)
    if columns:
        width = max(19, 2 + max(len(title) for title, _ in columns))
        lines += [
            "",
            f"metrics over t in [{metrics['window'][0]:g}, {metrics['window'][1]:g}] s",
            f"{'':<20}" + "".join(f"{title:>{width}}" for title, _ in columns),
        ]
        units = metrics.get("units", {})
        for name in TABLE_ROWS:
            cells = [values.get(name) for _, values in columns]
            if all(c is None for c in cells):
                continue
            lines.append(
                f"{name + ' (' + units.get(name, '?') + ')':<20}"
                + "".join(f"{'':>{width}}" if c is None else f"{c:>{width}.4g}" for c in cells)
            )  # the numbers of metrics.json
        for label, value in reductions(metrics):
            lines.append(f"{label}: {value:.4f}")
    line = safety_line(metrics)
    if line is not None:
        lines.append(line)
    return "\n".join(lines)
