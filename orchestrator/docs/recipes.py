"""The recipes of the pages' blocks of numbers (:mod:`.tables`): which runs each reads and how it writes them.
Numbers as the command line prints them (four significant digits, a force reduction to four places)."""

from __future__ import annotations

import math
import re
from typing import Any

from orchestrator.docs.numbers import number, reduction
from orchestrator.docs.recipe_types import CASES, Figure, Recipe, Run

ABLATION = ("paper_literal", "one_run", "all_inputs", "filter300")
GENERALISATION = (
    "mixed_trajectory",
    "fast_trajectory",
    "stiffer_x2",
    "softer_x0.5",
    "stiffer_x4",
    "softer_x0.25",
    "beyond_range",
)
#: what each generalisation scenario asks of case 1's network (its file says the same)
_GENERALISATION_WHAT = {
    "mixed_trajectory": "30 mm at 3 rad/s + 20 mm at 0.8 rad/s",
    "fast_trajectory": "30 mm at 4 rad/s",
    "stiffer_x2": "case 1, person 2 × stiffer",
    "softer_x0.5": "case 1, person 2 × softer",
    "stiffer_x4": "40 mm at 1.5 rad/s, 4 × stiffer",
    "softer_x0.25": "40 mm at 1.5 rad/s, 4 × softer",
    "beyond_range": "90 mm at 1 rad/s; training intentions within ±80 mm",
}
_WHERE = re.compile(r"^(FMU '[^']+' at t = [^:]+|the run stopped at t = [^:]+)")


def _metrics(results: dict[str, Any], run: Run) -> dict[str, Any]:
    return results[run.key].metrics


def _where(metrics: dict[str, Any], run: str) -> str:
    """Where a run that did not complete stopped: 'FMU 'arm' at t = 0.43 s'."""
    fault = metrics.get("failures", {}).get(run, "")
    found = _WHERE.match(fault)
    return found.group(1) if found else fault


# -- cases 1 and 2 ----------------------------------------------------------------------------------------------


def headline(results: dict[str, Any]) -> str:
    """The README's table: both cases, impedance against proposed."""
    one, two = (_metrics(results, run) for run in CASES)
    rows = [
        ("rms interaction force (N)", "rms_force"),
        ("lag behind the intention (°)", "lag_deg"),
        ("tracking RMSE (mm)", "tracking_rmse"),
    ]
    lines = ["| | case 1 impedance | case 1 proposed | case 2 impedance | case 2 proposed |", "|---|---|---|---|---|"]
    for title, key in rows:
        lines.append(
            f"| {title} | {number(one['impedance'][key])} | {number(one['proposed'][key])} | "
            f"{number(two['impedance'][key])} | {number(two['proposed'][key])} |"
        )
    lines.append(
        f"| force reduction | | {reduction(one['force_reduction'], True)} | | "
        f"{reduction(two['force_reduction'], True)} |"
    )
    return "\n".join(lines)


def headline_claim(results: dict[str, Any]) -> str:
    """'95 % and 94 %, the lag under 0.7°' of the README's sentence."""
    one, two = (_metrics(results, run) for run in CASES)
    lag = math.ceil(10 * max(one["proposed"]["lag_deg"], two["proposed"]["lag_deg"])) / 10
    return f"{100 * one['force_reduction']:.0f} % and {100 * two['force_reduction']:.0f} %, the lag under {lag:g}°"


def cases(results: dict[str, Any]) -> str:
    """Reproducing the paper's table: every metric of both cases, the adaptive variant beside."""
    one, two = (_metrics(results, run) for run in CASES)
    units = one["units"]
    columns = [
        (one, "impedance"),
        (one, "proposed"),
        (one, "proposed_adaptive"),
        (two, "impedance"),
        (two, "proposed"),
        (two, "proposed_adaptive"),
    ]
    lines = [
        "| | case 1 (in-sample) impedance | case 1 proposed | case 1 adaptive | case 2 (out-of-sample) impedance "
        "| case 2 proposed | case 2 adaptive |",
        "|---|---|---|---|---|---|---|",
    ]
    for key in (
        "rms_force",
        "peak_force",
        "peak_power",
        "lag_deg",
        "tracking_rmse",
        "estimation_rmse",
        "outside_fraction",
        "human_work",
    ):
        cells = [number(metrics.get(column, {}).get(key)) for metrics, column in columns]
        lines.append(f"| {key} ({units.get(key, '1')}) | " + " | ".join(cells) + " |")
    cells = [
        "",
        reduction(one["force_reduction"], True),
        reduction(one.get("force_reduction_adaptive")),
        "",
        reduction(two["force_reduction"], True),
        reduction(two.get("force_reduction_adaptive")),
    ]
    lines.append("| force_reduction | " + " | ".join(cells) + " |")
    return "\n".join(lines)


# -- the ablation -----------------------------------------------------------------------------------------------


def _ablation_runs() -> tuple[Run, ...]:
    return tuple(Run(f"ablation/{setting}_case{case}.yaml") for setting in ABLATION for case in (1, 2))


def _cell(metrics: dict[str, Any]) -> str:
    """One setting on one case: what the fit reached when it is the paper's gradient training, and the proposed
    method and its adaptive variant, each its force reduction or where it stopped."""
    parts = []
    fit = metrics.get("fit", {}).get("fit", {})
    if fit.get("method") == "gradient":
        parts.append(f"training reaches MSE {fit['mse']:.2g} m² in {fit['epochs']} epochs")
    for key, title in (("proposed", "predicting"), ("proposed_adaptive", "adaptive")):
        label = "force_reduction" if key == "proposed" else "force_reduction_adaptive"
        if key in metrics and label in metrics:
            run = metrics[key]
            ratio = run["rms_force"] / metrics["impedance"]["rms_force"]
            parts.append(
                f"{title}: **{metrics[label]:.4f}** (rms force {number(run['rms_force'])} N, {ratio:.2g} × the "
                f"impedance force; lag {run['lag_deg']:.2g}°, estimation RMSE {run['estimation_rmse']:.3g} mm)"
            )
        else:
            phase = "predict" if key == "proposed" else "predict_adaptive"
            parts.append(f"{title}: diverges, {_where(metrics, phase)}")
    return "; ".join(parts)


_SETTINGS = {
    "paper_literal": "the paper's literal setting: z = [f, x, ẋ], one training run (case 1's trajectory), gradient "
    "epochs toward MSE 1e-8 (`paper_literal_case*.yaml`)",
    "one_run": "z = [f, x], one training run (`one_run_case*.yaml`)",
    "all_inputs": "z = [f, x, ẋ], the seven runs, 7 × 7 × 7 grid (`all_inputs_case*.yaml`)",
    "filter300": "the project's setting with a 300 rad/s reference filter (`filter300_case*.yaml`)",
}


def ablation(results: dict[str, Any]) -> str:
    """Each setting of the ablation on both cases, against the project's setting."""
    lines = ["| setting | case 1 | case 2 |", "|---|---|---|"]
    for setting in ABLATION:
        cells = [_cell(results[Run(f"ablation/{setting}_case{case}.yaml").key].metrics) for case in (1, 2)]
        lines.append(f"| {_SETTINGS[setting]} | {cells[0]} | {cells[1]} |")
    one, two = (_metrics(results, run) for run in CASES)
    lines.append(
        f"| the project's setting (`case1.yaml`, `case2.yaml`) | {reduction(one['force_reduction'], True)} "
        f"| {reduction(two['force_reduction'], True)} |"
    )
    return "\n".join(lines)


def literal_ratio(results: dict[str, Any]) -> str:
    """How many times the impedance force the paper's literal training leaves (the README's sentence)."""
    metrics = results[Run("ablation/paper_literal_case1.yaml").key].metrics
    return f"{metrics['proposed']['rms_force'] / metrics['impedance']['rms_force']:.2g}"


def baselines(results: dict[str, Any]) -> str:
    """The impedance baselines' rms force the ablation compares against."""
    one, two = (_metrics(results, run) for run in CASES)
    return f"{number(one['impedance']['rms_force'])} N and {number(two['impedance']['rms_force'])} N"


# -- generalisation ---------------------------------------------------------------------------------------------


def generalisation(results: dict[str, Any]) -> str:
    """Case 1's network on trajectories and people no training file names, as trained and adapted online."""
    lines = [
        "| scenario | impedance rms f (N) | impedance lag | proposed rms f (N) | lag | estimation RMSE | "
        "force_reduction | online: rms f (N) | lag | estimation RMSE | force_reduction |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in GENERALISATION:
        metrics = results[Run(f"generalisation/{name}.yaml").key].metrics
        online = metrics.get("cases", {}).get("online", {})
        base, proposed, adapted = metrics["impedance"], metrics["proposed"], online.get("proposed", {})
        lines.append(
            f"| `{name}` ({_GENERALISATION_WHAT[name]}) | {number(base['rms_force'])} | {base['lag_deg']:.2g}° | {number(proposed['rms_force'])} | "
            f"{proposed['lag_deg']:.2g}° | {proposed['estimation_rmse']:.3g} mm | "
            f"{reduction(metrics['force_reduction'])} | {number(adapted.get('rms_force'))} | "
            f"{adapted.get('lag_deg', math.nan):.2g}° | {adapted.get('estimation_rmse', math.nan):.3g} mm | "
            f"{reduction(online.get('force_reduction'), True)} |"
        )
    return "\n".join(lines)


def _generalisation_runs() -> tuple[Run, ...]:
    return (CASES[0], *(Run(f"generalisation/{name}.yaml") for name in GENERALISATION))


# -- faults and progress ----------------------------------------------------------------------------------------


def fault_in_a_step(results: dict[str, Any]) -> str:
    """The ablation's run that fails in a step, as its fault says it (docs/faults.md)."""
    metrics = results[Run("ablation/paper_literal_case1.yaml").key].metrics
    fault = metrics["failures"]["predict_adaptive"]
    head = fault.split(": components.")[0]
    return f"`python -m orchestrator scenarios/ablation/paper_literal_case1.yaml`: `{head}: ...`"


def progress_example(results: dict[str, Any]) -> str:
    """A line of case 1's progress as a log shows it: its steps in all, the runs of every simulate phase."""
    from orchestrator import api
    from orchestrator.scenario import shipped_scenarios

    total = api.total_steps(api.load_scenario(shipped_scenarios() / "case1.yaml"))
    return f"`case1: 40% ({int(0.4 * total):,} of {total:,} steps), 8 s, about 12 s left`"


# -- sweeps: the person's stiffness, the intention's frequency, the limbs with inertia, beyond the range ---------


# -- people as they vary (docs/real-robot.md) ---------------------------------------------------------------------


# -- the identified limb model, edited ----------------------------------------------------------------------------


# -- case 1's Jacobi package in libcosim and Ecos -----------------------------------------------------------------


def _recipes() -> dict[str, Recipe]:
    found = [
        Recipe("headline", CASES, headline, quick=True),
        Recipe("headline-claim", CASES, headline_claim, quick=True, inline=True),
        Recipe("cases", CASES, cases, quick=True),
        Recipe("ablation", (*CASES, *_ablation_runs()), ablation),
        Recipe("ablation-baselines", CASES, baselines, quick=True, inline=True),
        Recipe("literal-ratio", (Run("ablation/paper_literal_case1.yaml"),), literal_ratio, quick=True, inline=True),
        Recipe("generalisation", _generalisation_runs(), generalisation),
        Recipe(
            "fault-in-a-step", (Run("ablation/paper_literal_case1.yaml"),), fault_in_a_step, quick=True, inline=True
        ),
        Recipe("progress-example", (), progress_example, quick=True, inline=True),
    ]
    return {recipe.name: recipe for recipe in found}


#: the blocks of cases 1 and 2, the ablation and the generalisation (the studies' are study_recipes.RECIPES)
RECIPES = _recipes()

#: the manual's figures that a run draws, by their file under the checkout
FIGURES = {
    **{
        f"docs/figures/{name}.png": Figure(CASES[0], f"{name}.png", quick=True, block="cases")
        for name in (
            "fig3_impedance_trajectory",
            "fig4_impedance_force",
            "fig5_proposed_trajectory",
            "fig6_proposed_force",
        )
    },
    "docs/figures/case1_force_comparison.png": Figure(CASES[0], "force_comparison.png", quick=True, block="cases"),
    "docs/figures/case2_force_comparison.png": Figure(CASES[1], "force_comparison.png", quick=True, block="cases"),
    "docs/figures/fig7_case2_tracking.png": Figure(CASES[1], "fig7_case2_tracking.png", quick=True, block="cases"),
}
