"""The declaration's validation said as the loader says it: the field as written, what is wrong, a close match;
the cases an outside review found where the declaration first said less, or took what the old checks refused."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from orchestrator.scenario import ScenarioError, from_raw, read_raw
from orchestrator.sweep.study import load_sweep

HERE = Path(__file__).parent
SMALL = HERE / "scenarios" / "small.yaml"


def _refused(change) -> str:
    raw, sources = read_raw(SMALL)
    raw = copy.deepcopy(raw)
    change(raw)
    with pytest.raises(ScenarioError) as error:
        from_raw(SMALL, raw, sources)
    return f"{error.value.field}: {error.value.message}"


CASES = {
    # a misspelt key with no value is still a misspelt key, at every level
    "null_top_key": (lambda r: r.update(record_evry=None), "record_evry: unknown key (did you mean 'record_every'?)"),
    "null_metrics_key": (
        lambda r: r["metrics"].update(windw=None),
        "metrics.windw: unknown key (did you mean 'window'?)",
    ),
    "null_fmu_key": (
        lambda r: r["fmus"]["arm"].update(paramters=None),
        "fmus.arm.paramters: unknown key (did you mean 'parameters'?)",
    ),
    # null is absent only where a key may be left out with no value; elsewhere the wrong type, as before
    "null_required": (lambda r: r.update(step=None), "step: missing (required)"),
    "null_with_a_default": (lambda r: r.update(start=None), "start: must be a number, not None"),
    "null_kind": (
        lambda r: r["phases"][0].update(kind=None),
        "phases.train.kind: must be one of simulate, fit, not None",
    ),
    "number_kind": (lambda r: r["phases"][0].update(kind=0), "phases.train.kind: must be one of simulate, fit, not 0"),
    # keys that are not text read as their text
    "int_key": (lambda r: r["metrics"].update({5: 1}), "metrics.5: unknown key"),
    "bool_figure_key": (lambda r: r.update(report={"figures": {True: "a.png"}}), "report.figures.1: unknown key"),
    # a huge whole number is quoted short, never printed or turned into a string of thousands of digits
    "huge_record_every": (
        lambda r: r.update(record_every=10**5000),
        "record_every: must be at most 2147483647, not <a int>",
    ),
    "nan_tolerance": (
        lambda r: r["fmus"]["arm"].update(solver={"tolerance": float("nan")}),
        "fmus.arm.solver.tolerance: must be finite, not nan",
    ),
    # what Python's regular expressions and pydantic's disagree on is refused in one line
    "combining_mark_instance": (
        lambda r: r.update(connections=["arm\u0301.x[1] -> human.x[1]"]),
        "connections[1]: must read 'source.output -> target.input', not 'arm",
    ),
    "a_signal_that_is_no_text": (lambda r: r.update(record=[5]), "record[1]: must be 'instance.variable', not 5"),
    "a_vector_item": (
        lambda r: r["fmus"]["human"].update(parameters={"x_Hd_amplitude": [0.1, [1, "a"]]}),
        "fmus.human.parameters.x_Hd_amplitude[2]: must be a number, string, boolean or list of numbers",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_declared_field_is_said_as_the_loader_says_it(name):
    change, expected = CASES[name]
    assert _refused(change).startswith(expected)


def test_a_sweep_files_misspelt_key_with_no_value_is_refused(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        f"name: s\nbase: {SMALL}\nmetric: force_reduction\ndescripton:\n"
        "grid:\n  K: {targets: [fmus.controller.parameters.K], values: [1.0]}\n"
    )
    with pytest.raises(ScenarioError, match=r"descripton: unknown key \(did you mean 'description'\?\)"):
        load_sweep(sweep)


def test_numbers_read_as_yaml_1_2_and_json_schema_read_them(tmp_path):
    """An editor's schema check reads 1e-6 as a number and 2.0 as a whole number: so does the loader (PyYAML's
    YAML 1.1 read 1e-6 as text; pydantic's strict mode refused 2.0)."""
    from orchestrator.scenario import load, read_yaml

    numbers = tmp_path / "numbers_only.yaml"
    numbers.write_text("a: 1e-10\nb: -2.5E+3\nc: .5e3\nd: 10\ne: 1.5\nf: 1e\ng: e5\nh: '1e-10'\ni: ._e5\n")
    assert read_yaml(numbers) == {
        "a": 1e-10,
        "b": -2500.0,
        "c": 500.0,
        "d": 10,
        "e": 1.5,
        "f": "1e",
        "g": "e5",
        "h": "1e-10",
        "i": "._e5",
    }
    scenario = tmp_path / "numbers.yaml"
    scenario.write_text(f"extends: {SMALL}\nname: numbers\nrecord_every: 2.0\nlimits: {{max_steps: 1e6}}\n")
    loaded = load(scenario)
    assert loaded.record_every == 2 and type(loaded.record_every) is int and loaded.limits.max_steps == 10**6
    scenario.write_text(f"extends: {SMALL}\nname: numbers\nrecord_every: 2.5\n")
    with pytest.raises(ScenarioError, match="record_every: must be a whole number, not 2.5"):
        load(scenario)


def test_a_base_that_needs_the_sweeps_values_is_not_blamed_for_them(tmp_path):
    """A base whose own value is a placeholder every variant replaces: a variant's problem names the sweep's
    parameter, not the placeholder the base would have alone."""
    from orchestrator.sweep.study import check

    base = tmp_path / "base.yaml"
    base.write_text(
        f"extends: {SMALL}\nname: template\nphases:\n  - {{name: fit, kind: fit, data: [train], "
        "inputs: {f: estimator.z_f, x: estimator.z_x}, target: human.x_Hd, nodes_per_input: 1}\n"
    )
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        "name: template\nbase: base.yaml\nmetric: force_reduction\n"
        "grid:\n  nodes: {targets: [phases.fit.nodes_per_input], values: [3, 1000]}\n"
    )
    with pytest.raises(
        ScenarioError,
        match=r"grid\.nodes: with nodes=1000 the base base\.yaml is refused: "
        r"phases\.fit\.nodes_per_input: 1000 per input over 2 inputs",
    ):
        check(load_sweep(sweep))
    sweep.write_text(sweep.read_text().replace("[3, 1000]", "[3, 5]"))
    assert len(check(load_sweep(sweep))) == 2
