"""The recipes of the studies' blocks (:mod:`.recipes` names them): the sweeps over the person's stiffness, the
intention's frequency, the limbs with inertia and beyond the trained range; the people as they vary; the
identified limb model, edited; case 1's Jacobi package in libcosim and Ecos."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from orchestrator.docs.numbers import number, reduction
from orchestrator.docs.recipe_types import CASES, Figure, Recipe, Run, Step, SweepRun


def _sweep_rows(results: dict[str, Any], sweep: str) -> list[dict[str, Any]]:
    return results[SweepRun(sweep).key].rows


def _failed(row: dict[str, Any], columns: int) -> str | None:
    """The cells of a variant that did not complete: its status and error, the rest empty."""
    if row.get("status") == "complete":
        return None
    return f"{row.get('status')}: {row.get('error', '')}".replace("|", "/") + " |" * (columns - 1)


def one_case_sweep(title: str, sweep: str, parameter: str) -> Callable[[dict[str, Any]], str]:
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
                f"{number(row['impedance.rms_force'])} | {number(row['impedance.lag_deg'])}° | "
                f"{number(row['proposed.rms_force'])} | {number(row['proposed.lag_deg'])}° | "
                f"{number(row['proposed.estimation_rmse'])} | {reduction(row['force_reduction'])}"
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
                f"{number(limb['M_H'])}, {number(limb['C_H'])} | {number(row['impedance.rms_force'])} | "
                f"{number(row['proposed.rms_force'])} | {number(row['proposed.lag_deg'])}° | "
                f"{reduction(row['force_reduction'], True)} | {number(row[two + 'impedance.rms_force'])} | "
                f"{number(row[two + 'proposed.rms_force'])} | {number(row[two + 'proposed.lag_deg'])}° | "
                f"{reduction(row[two + 'force_reduction'], True)} | {number(row['safety.peak_force'])} N, "
                f"{number(row['safety.peak_power'])} W"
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
            f"{reduction(row['force_reduction'])} | "
            f"{reduction(row[online + 'force_reduction'], True)} | "
            f"{number(row[online + 'proposed.lag_deg'])}° | "
            f"{number(row[online + 'proposed.estimation_rmse'])} mm"
        )
        lines.append(
            f"| {row['stiffness_scale']:g} | {1000 * row['amplitude_m']:g} mm | {row['omega_rad_s']:g} | {cells} |"
        )
    return "\n".join(lines)


def people(sweep: str) -> Callable[[dict[str, Any]], str]:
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
                f"{number(row['impedance.rms_force'])} | {number(row['proposed.rms_force'])} | "
                f"{reduction(row['force_reduction'])} | {row['proposed.lag_deg']:.3f}° | "
                f"{number(row[sines + 'impedance.rms_force'])} | {number(row[sines + 'proposed.rms_force'])} | "
                f"{reduction(row[sines + 'force_reduction'])} | {row[sines + 'proposed.lag_deg']:.3f}° | "
                f"{number(row['safety.peak_force'])} | {number(row['safety.peak_power'])}"
            )
            lines.append(
                f"| {row['stiffness_N_m']:.0f} | {row['mass_kg']:.2f} | {row['damping_N_s_m']:.1f} | {cells} |"
            )
        return "\n".join(lines)

    return render


#: the rows of the table: a title, and its edits, each (M̂_H, Ĉ_H, K̂_H) as factors of the identified model's
_LIMB_EDITS = (
    ("as identified", ((1, 1, 1),)),
    ("M̂_H × 0.5, × 2, × 3", ((0.5, 1, 1), (2, 1, 1), (3, 1, 1))),
    ("Ĉ_H × 0, × 3", ((1, 0, 1), (1, 3, 1))),
    ("K̂_H × 0.8, × 1.25", ((1, 1, 0.8), (1, 1, 1.25))),
    ("M̂_H = 0 (Ĉ_H right)", ((0, 1, 1),)),
    ("M̂_H = Ĉ_H = 0 (the paper's static map)", ((0, 0, 1),)),
)


FULL_LIMB = Run("case1_full_limb.yaml")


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

    identified = LimbModel.load(results[FULL_LIMB.key].out / "fit.npz")
    scenario_file = shipped_scenarios() / FULL_LIMB.scenario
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


LIMB_EDITS_STEP = Step("limb-model-edits", _edited_limb_models)


def limb_model_edits(results: dict[str, Any]) -> str:
    """The observer's model as identified and edited, on case 1's intention with the default limb."""
    made = results[LIMB_EDITS_STEP.key]
    lines = ["| the observer's model | rms force (N) | lag | estimation RMSE |", "|---|---|---|---|"]
    for title, edits in _LIMB_EDITS:
        runs = [made[edit].metrics.get("proposed", {}) for edit in edits]
        if any(not made[edit].complete for edit in edits):
            faults = "; ".join(made[edit].fault or "" for edit in edits if not made[edit].complete)
            lines.append(f"| {title} | does not run to its end: {faults} | | |")
            continue
        lines.append(
            f"| {title} | {', '.join(number(run['rms_force']) for run in runs)} | "
            f"{', '.join(number(run['lag_deg']) + '°' for run in runs)} | "
            f"{', '.join(number(run['estimation_rmse']) for run in runs)} mm |"
        )
    return "\n".join(lines)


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


ENGINES_STEP = Step("engines", _exported_and_compared)


def engines(results: dict[str, Any]) -> str:
    """Each engine's worst deviation from this master's Jacobi trace (the stepping's wall time is the machine's)."""
    made = results[ENGINES_STEP.key]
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
        Recipe(
            "sweep-stiffness",
            (CASES[0], SweepRun("sweep_stiffness.yaml")),
            one_case_sweep("stiffness scale", "sweep_stiffness.yaml", "stiffness_scale"),
        ),
        Recipe(
            "sweep-frequency",
            (CASES[0], SweepRun("sweep_frequency.yaml")),
            one_case_sweep("ω (rad/s)", "sweep_frequency.yaml", "omega"),
        ),
        Recipe("full-limb", (SweepRun("sweep_full_limb.yaml"),), full_limb),
        Recipe("limb-model-edits", (FULL_LIMB, LIMB_EDITS_STEP), limb_model_edits),
        Recipe("beyond-range", (CASES[0], SweepRun("sweep_beyond_range.yaml")), beyond_range),
        Recipe("engines", (ENGINES_STEP,), engines),
        Recipe(
            "people-corners-today",
            (SweepRun("human_scale/sweep_corners_today.yaml"),),
            people("human_scale/sweep_corners_today.yaml"),
        ),
        Recipe(
            "people-corners", (SweepRun("human_scale/sweep_corners.yaml"),), people("human_scale/sweep_corners.yaml")
        ),
        Recipe(
            "people-population",
            (SweepRun("human_scale/sweep_population.yaml"),),
            people("human_scale/sweep_population.yaml"),
        ),
    ]
    return {recipe.name: recipe for recipe in found}


#: the studies' blocks (beside recipes.RECIPES: ``phri-cosim docs`` and the tests take both)
RECIPES = _recipes()

#: the manual's figures that a study draws, by their file under the checkout
FIGURES = {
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
        FULL_LIMB, "force_comparison.png", block="limb-model-edits"
    ),
}
