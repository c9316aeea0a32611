"""The recipes of the pages' blocks of numbers (:mod:`.tables`): which runs each reads and how it writes them.
Numbers as the command line prints them (four significant digits, a force reduction to four places)."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from orchestrator.docs.recipe_types import Figure, Recipe, Run, Step, SweepRun

CASES = (Run("case1.yaml"), Run("case2.yaml"))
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


def _n(value: float | None) -> str:
    return "" if value is None else f"{value:.4g}"


def _reduction(value: float | None, bold: bool = False) -> str:
    return "" if value is None else (f"**{value:.4f}**" if bold else f"{value:.4f}")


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
            f"| {title} | {_n(one['impedance'][key])} | {_n(one['proposed'][key])} | "
            f"{_n(two['impedance'][key])} | {_n(two['proposed'][key])} |"
        )
    lines.append(
        f"| force reduction | | {_reduction(one['force_reduction'], True)} | | "
        f"{_reduction(two['force_reduction'], True)} |"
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
        cells = [_n(metrics.get(column, {}).get(key)) for metrics, column in columns]
        lines.append(f"| {key} ({units.get(key, '1')}) | " + " | ".join(cells) + " |")
    cells = [
        "",
        _reduction(one["force_reduction"], True),
        _reduction(one.get("force_reduction_adaptive")),
        "",
        _reduction(two["force_reduction"], True),
        _reduction(two.get("force_reduction_adaptive")),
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
                f"{title}: **{metrics[label]:.4f}** (rms force {_n(run['rms_force'])} N, {ratio:.2g} × the "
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
        f"| the project's setting (`case1.yaml`, `case2.yaml`) | {_reduction(one['force_reduction'], True)} "
        f"| {_reduction(two['force_reduction'], True)} |"
    )
    return "\n".join(lines)


def literal_ratio(results: dict[str, Any]) -> str:
    """How many times the impedance force the paper's literal training leaves (the README's sentence)."""
    metrics = results[Run("ablation/paper_literal_case1.yaml").key].metrics
    return f"{metrics['proposed']['rms_force'] / metrics['impedance']['rms_force']:.2g}"


def baselines(results: dict[str, Any]) -> str:
    """The impedance baselines' rms force the ablation compares against."""
    one, two = (_metrics(results, run) for run in CASES)
    return f"{_n(one['impedance']['rms_force'])} N and {_n(two['impedance']['rms_force'])} N"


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
            f"| `{name}` ({_GENERALISATION_WHAT[name]}) | {_n(base['rms_force'])} | {base['lag_deg']:.2g}° | {_n(proposed['rms_force'])} | "
            f"{proposed['lag_deg']:.2g}° | {proposed['estimation_rmse']:.3g} mm | "
            f"{_reduction(metrics['force_reduction'])} | {_n(adapted.get('rms_force'))} | "
            f"{adapted.get('lag_deg', math.nan):.2g}° | {adapted.get('estimation_rmse', math.nan):.3g} mm | "
            f"{_reduction(online.get('force_reduction'), True)} |"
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


def _sweep_rows(results: dict[str, Any], sweep: str) -> list[dict[str, Any]]:
    return results[SweepRun(sweep).key].rows


def _failed(row: dict[str, Any], columns: int) -> str | None:
    """The cells of a variant that did not complete: its status and error, the rest empty."""
    if row.get("status") == "complete":
        return None
    return f"{row.get('status')}: {row.get('error', '')}".replace("|", "/") + " |" * (columns - 1)


def _one_case_sweep(title: str, sweep: str, parameter: str) -> Callable[[dict[str, Any]], str]:
    """A sweep of case 1's predicting run and baseline against one parameter (sweep_base.yaml's phases)."""

    def render(results: dict[str, Any]) -> str:
        lines = [
            (
                f"| {title} | impedance rms f (N) | impedance lag | proposed rms f (N) | proposed lag | "
                "estimation RMSE (mm) | force_reduction |"
            ),
            "|---|---|---|---|---|---|---|",
        ]
        for row in _sweep_rows(results, sweep):
            cells = _failed(row, 6) or (
                f"{_n(row['impedance.rms_force'])} | {_n(row['impedance.lag_deg'])}° | "
                f"{_n(row['proposed.rms_force'])} | {_n(row['proposed.lag_deg'])}° | "
                f"{_n(row['proposed.estimation_rmse'])} | {_reduction(row['force_reduction'])}"
            )
            lines.append(f"| {row[parameter]:g} | {cells} |")
        return "\n".join(lines)

    return render


def full_limb(results: dict[str, Any]) -> str:
    """The limbs of sweep_full_limb.yaml: each identified once, then case 1's and case 2's intentions."""
    sweep = results[SweepRun("sweep_full_limb.yaml").key]
    lines = [
        (
            "| M_H (kg) | C_H (N s/m) | identified M̂_H, Ĉ_H | case 1: impedance rms f (N) | proposed rms f (N) | "
            "lag | force_reduction | case 2: impedance rms f (N) | proposed rms f (N) | lag | force_reduction | "
            "peak force, power (every run) |"
        ),
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in sweep.rows:
        cells = _failed(row, 10)
        if cells is None:
            limb = sweep.variant(row["variant"]).metrics["fit"]["fit"]
            two = "cases.case2."
            cells = (
                f"{_n(limb['M_H'])}, {_n(limb['C_H'])} | {_n(row['impedance.rms_force'])} | "
                f"{_n(row['proposed.rms_force'])} | {_n(row['proposed.lag_deg'])}° | "
                f"{_reduction(row['force_reduction'], True)} | {_n(row[two + 'impedance.rms_force'])} | "
                f"{_n(row[two + 'proposed.rms_force'])} | {_n(row[two + 'proposed.lag_deg'])}° | "
                f"{_reduction(row[two + 'force_reduction'], True)} | {_n(row['safety.peak_force'])} N, "
                f"{_n(row['safety.peak_power'])} W"
            )
        lines.append(f"| {row['M_H']:g} | {row['C_H']:g} | {cells} |")
    return "\n".join(lines)


def beyond_range(results: dict[str, Any]) -> str:
    """sweep_beyond_range.yaml: case 1's network past its trained amplitudes, other people, as trained and adapted."""
    lines = [
        ("| person (stiffness ×) | intention | ω (rad/s) | as trained | adapted | adapted: lag | estimation RMSE |"),
        "|---|---|---|---|---|---|---|",
    ]
    for row in _sweep_rows(results, "sweep_beyond_range.yaml"):
        online = "cases.online."
        cells = _failed(row, 4) or (
            f"{_reduction(row['force_reduction'])} | "
            f"{_reduction(row[online + 'force_reduction'], True)} | "
            f"{_n(row[online + 'proposed.lag_deg'])}° | "
            f"{_n(row[online + 'proposed.estimation_rmse'])} mm"
        )
        lines.append(
            f"| {row['stiffness_scale']:g} | {1000 * row['amplitude_m']:g} mm | {row['omega_rad_s']:g} | {cells} |"
        )
    return "\n".join(lines)


# -- people as they vary (docs/real-robot.md) ---------------------------------------------------------------------


def _people(sweep: str) -> Callable[[dict[str, Any]], str]:
    """A sweep of people (stiffness at rest, mass, damping), each trained on their own data (person*.yaml): both
    held-out intentions against impedance control, and the safety check's peaks of every run."""

    def render(results: dict[str, Any]) -> str:
        lines = [
            (
                "| stiffness (N/m) | mass (kg) | damping (N s/m) | reaches: impedance rms f (N) | proposed rms f (N) | "
                "force reduction | lag | sines: impedance rms f (N) | proposed rms f (N) | force reduction | lag | "
                "peak force (N) | peak power (W) |"
            ),
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        rows = sorted(_sweep_rows(results, sweep), key=lambda r: (r["stiffness_N_m"], r["mass_kg"], r["damping_N_s_m"]))
        for row in rows:
            sines = "cases.sines."
            cells = _failed(row, 10) or (
                f"{_n(row['impedance.rms_force'])} | {_n(row['proposed.rms_force'])} | "
                f"{_reduction(row['force_reduction'])} | {row['proposed.lag_deg']:.3f}° | "
                f"{_n(row[sines + 'impedance.rms_force'])} | {_n(row[sines + 'proposed.rms_force'])} | "
                f"{_reduction(row[sines + 'force_reduction'])} | {row[sines + 'proposed.lag_deg']:.3f}° | "
                f"{_n(row['safety.peak_force'])} | {_n(row['safety.peak_power'])}"
            )
            lines.append(
                f"| {row['stiffness_N_m']:.0f} | {row['mass_kg']:.2f} | {row['damping_N_s_m']:.1f} | {cells} |"
            )
        return "\n".join(lines)

    return render


# -- the identified limb model, edited ----------------------------------------------------------------------------

#: the rows of the table: a title, and its edits, each (M̂_H, Ĉ_H, K̂_H) as factors of the identified model's
_LIMB_EDITS = (
    ("as identified", ((1, 1, 1),)),
    ("M̂_H × 0.5, × 2, × 3", ((0.5, 1, 1), (2, 1, 1), (3, 1, 1))),
    ("Ĉ_H × 0, × 3", ((1, 0, 1), (1, 3, 1))),
    ("K̂_H × 0.8, × 1.25", ((1, 1, 0.8), (1, 1, 1.25))),
    ("M̂_H = 0 (Ĉ_H right)", ((0, 1, 1),)),
    ("M̂_H = Ĉ_H = 0 (the paper's static map)", ((0, 0, 1),)),
)
_FULL_LIMB = Run("case1_full_limb.yaml")


def _edit_name(edit: tuple[float, float, float]) -> str:
    return "limb_edit_M{:g}_C{:g}_K{:g}".format(*edit)


def _edited_limb_models(root: Path, results: dict[str, Any]) -> dict[tuple[float, float, float], Any]:
    """Copies of the limb model case1_full_limb.yaml identified, each with M̂_H, Ĉ_H or K̂_H(x) scaled (the stiffness
    network's weights and floor alike, so K̂_H(x) is scaled everywhere), written with the model's own save; then that
    scenario's predicting phase alone with each copy as its network file: their results by edit."""
    import dataclasses

    from components.limb_model import LimbModel
    from orchestrator import api
    from orchestrator.scenario import read_raw, shipped_scenarios

    identified = LimbModel.load(results[_FULL_LIMB.key].out / "fit.npz")
    scenario_file = shipped_scenarios() / _FULL_LIMB.scenario
    predict = next(p for p in read_raw(scenario_file)[0]["phases"] if p["name"] == "predict")
    made = {}
    for edit in (edit for _, edits in _LIMB_EDITS for edit in edits):
        mass, damping, stiffness = edit
        network = identified.stiffness
        scaled = dataclasses.replace(network, weights=tuple(stiffness * w for w in network.weights))
        model = dataclasses.replace(
            identified,
            M_H=identified.M_H * mass,
            C_H=identified.C_H * damping,
            stiffness=scaled,
            stiffness_floor=identified.stiffness_floor * stiffness,
        )
        name = _edit_name(edit)
        path = model.save(root / "limb_model_edits" / f"{name}.npz")
        phase = {key: value for key, value in predict.items() if key != "network_from"} | {"network": str(path)}
        overrides = {"name": name, "phases": [phase], "report": {"impedance": None, "proposed": "predict"}}
        scenario = api.load_scenario(scenario_file, overrides=overrides, results=root)
        made[edit] = api.run(scenario, root / name, handle_signals=False)
    return made


_LIMB_EDITS_STEP = Step("limb-model-edits", _edited_limb_models)


def limb_model_edits(results: dict[str, Any]) -> str:
    """The observer's model as identified and edited, on case 1's intention with the default limb."""
    made = results[_LIMB_EDITS_STEP.key]
    lines = ["| the observer's model | rms force (N) | lag | estimation RMSE |", "|---|---|---|---|"]
    for title, edits in _LIMB_EDITS:
        runs = [made[edit].metrics.get("proposed", {}) for edit in edits]
        if any(not made[edit].complete for edit in edits):
            faults = "; ".join(made[edit].fault or "" for edit in edits if not made[edit].complete)
            lines.append(f"| {title} | does not run to its end: {faults} | | |")
            continue
        lines.append(
            f"| {title} | {', '.join(_n(run['rms_force']) for run in runs)} | "
            f"{', '.join(_n(run['lag_deg']) + '°' for run in runs)} | "
            f"{', '.join(_n(run['estimation_rmse']) for run in runs)} mm |"
        )
    return "\n".join(lines)


# -- case 1's Jacobi package in libcosim and Ecos -----------------------------------------------------------------


def _exported_and_compared(root: Path, results: dict[str, Any]) -> dict[str, Any]:
    """`export-ssp scenarios/case1_jacobi.yaml` (its training included), then `compare-engines` on the package;
    the comparison's rows and the engines' versions."""
    from importlib.metadata import version

    from orchestrator import api
    from orchestrator.interop.engines import compare
    from orchestrator.interop.ssp import export
    from orchestrator.scenario import shipped_scenarios

    scenario = api.load_scenario(shipped_scenarios() / "case1_jacobi.yaml", results=root)
    ssp, _ = export(scenario, root / "case1-ssp")
    return {"rows": compare(ssp.parent), "libcosim": version("libcosimpy"), "ecos": version("ecospy")}


_ENGINES = Step("engines", _exported_and_compared)


def engines(results: dict[str, Any]) -> str:
    """Each engine's worst deviation from this master's Jacobi trace (the stepping's wall time is the machine's)."""
    made = results[_ENGINES.key]
    titles = {
        "libcosim": f"libcosim {made['libcosim']} (`libcosimpy`), against `reference.csv`",
        "ecos": f"Ecos {made['ecos']} (`ecospy`), against `reference_after_inputs.csv`",
    }
    lines = [
        (
            "| engine | worst deviation from this master's trace, over every recorded signal (in units of the "
            "signal's range) | steps | Integer and Boolean signals that differ |"
        ),
        "|---|---|---|---|",
    ]
    for engine, deviation, _, steps, unequal in made["rows"]:
        lines.append(f"| {titles[engine]} | {deviation:.3g} | {steps:,} | {unequal} |")
    return "\n".join(lines)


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
        Recipe(
            "sweep-stiffness",
            (CASES[0], SweepRun("sweep_stiffness.yaml")),
            _one_case_sweep("stiffness scale", "sweep_stiffness.yaml", "stiffness_scale"),
        ),
        Recipe(
            "sweep-frequency",
            (CASES[0], SweepRun("sweep_frequency.yaml")),
            _one_case_sweep("ω (rad/s)", "sweep_frequency.yaml", "omega"),
        ),
        Recipe("full-limb", (SweepRun("sweep_full_limb.yaml"),), full_limb),
        Recipe("limb-model-edits", (_FULL_LIMB, _LIMB_EDITS_STEP), limb_model_edits),
        Recipe("beyond-range", (CASES[0], SweepRun("sweep_beyond_range.yaml")), beyond_range),
        Recipe("engines", (_ENGINES,), engines),
        Recipe(
            "people-corners-today",
            (SweepRun("human_scale/sweep_corners_today.yaml"),),
            _people("human_scale/sweep_corners_today.yaml"),
        ),
        Recipe(
            "people-corners", (SweepRun("human_scale/sweep_corners.yaml"),), _people("human_scale/sweep_corners.yaml")
        ),
        Recipe(
            "people-population",
            (SweepRun("human_scale/sweep_population.yaml"),),
            _people("human_scale/sweep_population.yaml"),
        ),
    ]
    return {recipe.name: recipe for recipe in found}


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
    "docs/figures/sweep_stiffness.png": Figure(
        SweepRun("sweep_stiffness.yaml"), "stiffness_stiffness_scale.png", block="sweep-stiffness"
    ),
    "docs/figures/sweep_frequency.png": Figure(
        SweepRun("sweep_frequency.yaml"), "frequency_omega.png", block="sweep-frequency"
    ),
    "docs/figures/sweep_full_limb_M_H.png": Figure(
        SweepRun("sweep_full_limb.yaml"), "full_limb_M_H.png", block="full-limb"
    ),
    "docs/figures/population_stiffness_N_m.png": Figure(
        SweepRun("human_scale/sweep_population.yaml"), "population_stiffness_N_m.png", block="people-population"
    ),
    "docs/figures/case1_full_limb_force_comparison.png": Figure(
        _FULL_LIMB, "force_comparison.png", block="limb-model-edits"
    ),
}
