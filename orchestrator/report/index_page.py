"""index.html of a results folder: the scenario, whether it completed, the metrics table, the fit, the figures and
every run's files, so that a run can be read in a browser. One self-contained page, no script, no network."""

from __future__ import annotations

from html import escape
from pathlib import Path
from typing import Any

from orchestrator.report.metrics import TABLE_ROWS, reductions, safety_line, table_columns

TITLES = {
    "impedance": "impedance control",
    "proposed": "proposed method",
    "proposed_adaptive": "proposed method, adaptive law",
}
CSS = """body{font-family:system-ui,sans-serif;margin:2em auto;max-width:60em;color:#222;line-height:1.4}
h1{font-size:1.5em}h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.5em 0}th,td{padding:.25em .8em;border-bottom:1px solid #e4e4e4}
td.n{text-align:right;font-variant-numeric:tabular-nums}th{text-align:left;background:#f4f4f4}
.bad{color:#a00;font-weight:600}.good{color:#060;font-weight:600}figure{margin:1em 0}img{max-width:100%}
figcaption{font-size:.9em;color:#555}code{font-size:.95em}"""


def _number(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else escape(str(value))


def page(scenario: Any, outcome_phases: list, metrics: dict[str, Any], figures: list[Path], fault: Any) -> str:
    """The HTML of the page (files named relative to the folder it sits in)."""
    parts = [
        f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{escape(scenario.name)} — "
        f"phri-cosim</title><style>{CSS}</style></head><body>",
        f"<h1>{escape(scenario.name)}</h1>",
    ]
    if scenario.description:
        parts.append(f"<p>{escape(scenario.description)}</p>")
    if metrics.get("complete"):
        parts.append("<p class='good'>Complete: every phase ran to its stop time.</p>")
    else:
        said = metrics.get("fault") or str(fault)  # the one record of what ended the run, as every reader says it
        parts.append(f"<p class='bad'>Incomplete: {escape(said)}. The records up to that point are kept.</p>")
    columns = table_columns(metrics)
    if columns:
        units = metrics.get("units", {})
        window = metrics.get("window", ["", ""])
        parts.append(
            f"<h2>Metrics over t in [{_number(window[0])}, {_number(window[1])}] s</h2><table><tr><th></th>"
            + "".join(
                f"<th>{escape(TITLES.get(key, key))}<br><small>phase {escape(values['phase'])}</small></th>"
                for key, values in columns
            )
            + "</tr>"
        )
        for name in TABLE_ROWS:
            cells = [values.get(name) for _, values in columns]
            if all(c is None for c in cells):
                continue
            parts.append(
                f"<tr><th>{escape(name)} ({escape(units.get(name, ''))})</th>"
                + "".join(f"<td class='n'>{'' if c is None else _number(c)}</td>" for c in cells)
                + "</tr>"
            )
        parts.append("</table>")
        for label, value in reductions(metrics):
            parts.append(
                f"<p><b>{escape(label)}</b>: {value:.4f} (1 − rms force of the proposed method over the "
                "impedance control's)</p>"
            )
    line = safety_line(metrics)
    if line is not None:
        parts.append(f"<p class='{'good' if metrics['safety']['within_limits'] else 'bad'}'>{escape(line)}</p>")
    fits = metrics.get("fit", {})
    for name, fit in fits.items():
        if fit.get("model") == "limb":
            what = (
                f"limb model of eq. (8) identified from {fit['samples']:,} samples of {len(fit['runs'])} run(s), "
                f"{escape(fit['method'])}: M_H {fit['M_H']:.4g} kg, C_H {fit['C_H']:.4g} N s/m, K_H(x) "
                f"{fit['K_H_range'][0]:.4g} to {fit['K_H_range'][1]:.4g} N/m ({fit['nodes']} nodes); the force "
                f"residual is {100 * fit['relative_force_residual']:.3g} % of the rms force. Model"
            )
        else:
            what = (
                f"{fit['nodes']} nodes on inputs {escape(', '.join(fit['inputs']))}, {fit['samples']:,} samples "
                f"from {len(fit['runs'])} run(s), {escape(fit['method'])}: MSE {fit['mse']:.3g} m², RMSE "
                f"{1e3 * fit['rmse']:.3g} mm. Network"
            )
        parts.append(
            f"<h2>Fit '{escape(name)}'</h2><p>{what}: <a href='{escape(fit['network'])}'>"
            f"<code>{escape(fit['network'])}</code></a></p>"
        )
    if figures:
        parts.append("<h2>Figures</h2>")
        for figure in figures:
            parts.append(
                f"<figure><img src='{escape(figure.name)}' alt='{escape(figure.stem)}'>"
                f"<figcaption><code>{escape(figure.name)}</code></figcaption></figure>"
            )
    parts.append(
        "<h2>Runs</h2><table><tr><th>phase</th><th>run</th><th class='n'>steps</th><th class='n'>wall s</th>"
        "<th>status</th><th>files</th></tr>"
    )
    for phase in outcome_phases:
        for run_name, result in phase.runs.items():
            stem = f"{phase.name}-{run_name}" if run_name else phase.name
            status = (
                "complete" if result.complete else f"<span class='bad'>incomplete: {escape(str(result.fault))}</span>"
            )
            parts.append(
                f"<tr><td>{escape(phase.name)}</td><td>{escape(run_name or '-')}</td>"
                f"<td class='n'>{result.steps:,}</td><td class='n'>{result.wall_time:.2f}</td><td>{status}</td>"
                f"<td><a href='{escape(stem)}.csv'>{escape(stem)}.csv</a> · <a href='{escape(stem)}.meta.json'>"
                f"meta</a></td></tr>"
            )
    parts.append(
        "</table><p><a href='metrics.json'>metrics.json</a> · each CSV's units are in its "
        "<code>.meta.json</code> (<code>units</code>)</p></body></html>\n"
    )
    return "\n".join(parts)
