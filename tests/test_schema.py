"""The JSON Schemas of scenario and sweep files: written from the declaration the loader validates with, shipped
current, every shipped file valid against them (with the jsonschema package) and pointing an editor at them, and
the schema and the loader agreeing on the bad-input corpus' mistakes of one field."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml

from orchestrator.scenario import ScenarioError, from_raw, read_raw
from orchestrator.scenario import json_schema as schema
from orchestrator.scenario.parameters_schema import definition_name

REPO = Path(__file__).parent.parent
SCENARIOS = REPO / "scenarios"
CORPUS = Path(__file__).parent / "bad_inputs"
SHIPPED = sorted(SCENARIOS.rglob("*.yaml"))


def _is_sweep(path: Path) -> bool:
    return "base" in yaml.safe_load(path.read_text())


def _validator(kind: str) -> jsonschema.Draft202012Validator:
    document = json.loads(
        (SCENARIOS / (schema.SWEEP_SCHEMA if kind == "sweep" else schema.SCENARIO_SCHEMA)).read_text()
    )
    jsonschema.Draft202012Validator.check_schema(document)
    return jsonschema.Draft202012Validator(document)


def test_the_shipped_schemas_and_keys_tables_are_the_declarations_own(tmp_path):
    """`phri-cosim schema` writes what scenarios/ ships, and scenarios/README.md's tables are rendered from it:
    a change to the declaration that is not regenerated fails here."""
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "schema", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    for name in (schema.SCENARIO_SCHEMA, schema.SWEEP_SCHEMA):
        assert (tmp_path / name).read_text() == (SCENARIOS / name).read_text(), (
            f"scenarios/{name} is stale: run phri-cosim schema --out scenarios --readme scenarios/README.md"
        )
    readme = (SCENARIOS / "README.md").read_text()
    assert schema.rendered_readme(readme) == readme, "scenarios/README.md's tables of keys are stale"
    assert "| `phases[].nodes_per_input` | whole number ≥ 2" in readme  # the table holds the declared ranges


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(SCENARIOS)))
def test_every_shipped_file_is_valid_and_points_its_editor_at_the_schema(path):
    kind = "sweep" if _is_sweep(path) else "scenario"
    errors = [
        f"{list(e.absolute_path)}: {e.message}" for e in _validator(kind).iter_errors(yaml.safe_load(path.read_text()))
    ]
    assert errors == []
    hint = path.read_text().splitlines()[0]
    assert hint.startswith(schema.HINT)
    assert (path.parent / hint.removeprefix(schema.HINT)).resolve() == SCENARIOS / f"{kind}.schema.json"


#: mistakes of one field the schema sees as the loader does (the others need the FMUs, the files or the whole
#: scenario: a missing network, a window outside its runs; and JSON has no NaN to refuse)
ONE_FIELD = [
    "misspelt_key.yaml",
    "wrong_type.yaml",
    "zero_step.yaml",
    "negative_step.yaml",
    "unknown_limit.yaml",
    "record_every_huge.yaml",
    "fit_model_unknown.yaml",
    "fmi_version_unknown.yaml",
    "phase_name_dotdot.yaml",
    "scenario_name_dot.yaml",
    "figure_name_escape.yaml",
    "safety_limit_negative.yaml",
    "run_name_escape.yaml",
    "phase_name_long.yaml",
]


@pytest.mark.parametrize("name", ONE_FIELD)
def test_the_schema_refuses_what_the_loader_refuses_field_by_field(name):
    path = CORPUS / name
    raw, sources = read_raw(path)
    with pytest.raises(ScenarioError) as refused:
        from_raw(path, raw, sources)
    document = yaml.safe_load(path.read_text())
    errors = list(_validator("scenario").iter_errors(document))
    assert errors, f"the schema takes {name}, which the loader refuses: {refused.value}"
    last = refused.value.field.split(".")[-1].split("[")[0]  # the same field the loader names
    assert any(last in [str(p) for p in e.absolute_path] or last in e.message for e in errors), (
        refused.value.field,
        [e.message for e in errors],
    )


def test_the_schema_command_refuses_an_out_that_is_a_file(tmp_path):
    (tmp_path / "file").write_text("")
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "schema", "--out", str(tmp_path / "file")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "is not a folder" in done.stderr


def _fmus_errors(fmus: dict) -> list[tuple[str, str]]:
    """The schema's errors for a scenario whose ``fmus`` is this, each (where, message)."""
    document = {"name": "p", "step": 0.001, "stop": 1.0, "fmus": fmus, "connections": [], "phases": [{"name": "run"}]}
    return [
        ("/".join(str(p) for p in error.absolute_path), error.message)
        for error in _validator("scenario").iter_errors(document)
    ]


def test_a_components_parameters_are_the_ones_its_fmu_declares():
    """Inside `fmus: NAME: parameters:` the editor knows the component's FMU: a misspelt name, a value outside the
    declared range and a list of the wrong length are each an error there; the right ones are not."""
    assert (
        _fmus_errors(
            {
                "human": {
                    "component": "human",
                    "parameters": {"stiffness_scale": 2.0, "M_H": 1.5, "x_Hd_amplitude": [0.1, 0, 0, 0]},
                }
            }
        )
        == []
    )
    errors = _fmus_errors({"human": {"component": "human", "parameters": {"stifness_scale": 2.0}}})
    assert [where for where, _ in errors] == ["fmus/human/parameters"] and "stifness_scale" in errors[0][1]
    assert [where for where, _ in _fmus_errors({"h": {"component": "human", "parameters": {"M_H": -1.0}}})] == [
        "fmus/h/parameters/M_H"
    ]
    assert [
        where for where, _ in _fmus_errors({"h": {"component": "human", "parameters": {"x_Hd_amplitude": [0.1, 0.2]}}})
    ] == ["fmus/h/parameters/x_Hd_amplitude"]
    # an FMU file's parameters are its own: nothing known of them here
    assert _fmus_errors({"other": {"path": "other.fmu", "parameters": {"anything": 1}}}) == []


def test_the_schemas_parameters_are_every_settable_variable_of_each_fmu_with_its_unit_and_default(fmu_paths):
    from fmpy import read_model_description

    definitions = json.loads((SCENARIOS / schema.SCENARIO_SCHEMA).read_text())["$defs"]
    for component, path in fmu_paths.items():
        declared = {
            v.name: v
            for v in read_model_description(str(path)).modelVariables
            if v.causality in ("parameter", "input") and v.variability != "constant"
        }
        properties = definitions[definition_name(component)]["properties"]
        assert set(declared) <= set(properties), component
        for name, variable in declared.items():
            described = properties[name]["description"]
            assert (variable.description or name) in described and "default" in described, (component, name)
            if variable.unit:
                assert f"unit {variable.unit}" in described, (component, name)
