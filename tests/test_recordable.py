"""Any variable an FMU exposes can be recorded, with its unit (issue 36): FMI lets a master read any variable, and
FMUs exported from Modelica tools expose most of their signals as locals. On tests/models/c/feed.c: the local state x
and its alias position, the calculated parameter rate = 1/T, the Integer local steps, a parameter and an unconnected
input; x's unit is its declared type's (Position: m). ``check --recordable`` lists what can be recorded."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from orchestrator.core.master import Master, System
from orchestrator.scenario import Signal

RECORDED = ("m.y", "m.x", "m.position", "m.rate", "m.steps", "m.k", "m.v")


def _system(c_fmus) -> System:
    return System(
        fmus={"m": c_fmus["feed"]},
        connections=(),
        step=0.01,
        stop=0.2,
        parameters={"m": {"T": 0.05, "k": 3.0, "v": 0.25}},
        record=tuple(Signal(*name.split(".")) for name in RECORDED),
    )


def test_locals_aliases_and_calculated_parameters_are_recorded(c_fmus):
    result = Master(_system(c_fmus)).run()
    assert result.complete, result.fault
    y, x, position, rate, steps, k, v = result.values.T
    np.testing.assert_array_equal(x, y)  # the state, also the output y
    np.testing.assert_array_equal(position, x)  # an alias: the same value reference
    assert set(rate) == {20.0} and set(k) == {3.0} and set(v) == {0.25}
    np.testing.assert_array_equal(steps, np.arange(len(steps)))
    assert result.types == ["Real", "Real", "Real", "Real", "Integer", "Real", "Real"]


def test_a_recorded_local_costs_no_read_where_no_row_is_recorded(c_fmus):
    system = _system(c_fmus)
    system.record_every = 5
    result = Master(system).run()
    assert len(result.time) == 5 and list(result.column("m.steps")) == [0, 5, 10, 15, 20]


def test_a_scenario_records_them_with_their_units(c_fmus, tmp_path):
    import orchestrator as phri

    scenario = tmp_path / "probe.yaml"
    scenario.write_text(f"""\
name: probe
step: 0.01
stop: 0.2
fmus:
  m: {{path: {c_fmus["feed"]}, parameters: {{T: 0.05}}}}
connections: []
record: [{", ".join(RECORDED)}]
""")
    loaded = phri.load_scenario(scenario)
    report = phri.check(loaded)
    assert "m.x (local, m)" in report.recordable and "m.position (local, m)" in report.recordable
    assert "m.rate (calculatedParameter, 1/s)" in report.recordable and "m.steps (local)" in report.recordable
    with phri.run(loaded, workers=1) as result:
        units = result.traces["run"].attrs["units"]
    assert {name: units[name] for name in RECORDED} == {
        "m.y": "m",
        "m.x": "m",
        "m.position": "m",
        "m.rate": "1/s",
        "m.steps": "1",
        "m.k": "1",
        "m.v": "m",
    }
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "check", str(scenario), "--recordable"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert "  recordable: m.position (local, m)\n" in done.stdout and "  recordable: m.z (output, m)\n" in done.stdout
    plain = subprocess.run(
        [sys.executable, "-m", "orchestrator", "check", str(scenario)], capture_output=True, text=True
    )
    assert "recordable" not in plain.stdout  # check says as much as before unless asked


def test_an_fmi3_alias_is_recorded_by_its_name(fmi3_fmus, tmp_path):
    """FMI 3.0 declares an alias as an <Alias> of its variable: y, also named gain_out, recorded by either name."""
    import zipfile

    with zipfile.ZipFile(fmi3_fmus["array3"]) as source:
        items = [(info, source.read(info)) for info in source.infolist()]
    description = next(data for info, data in items if info.filename == "modelDescription.xml").decode()
    start = description.index('<Float64 name="y"')
    end = description.index("</Float64>", start)
    description = description[:end] + '<Alias name="gain_out"/>' + description[end:]
    aliased = tmp_path / "aliased.fmu"
    with zipfile.ZipFile(aliased, "w") as out:
        for info, data in items:
            out.writestr(info, description.encode() if info.filename == "modelDescription.xml" else data)
    system = System(
        fmus={"a": aliased},
        connections=(),
        step=0.01,
        stop=0.05,
        parameters={"a": {"u": [1.0, 2.0, 3.0]}},
        record=(Signal("a", "y"), Signal("a", "gain_out")),
    )
    result = Master(system).run()
    assert result.complete, result.fault
    assert result.names == ["a.y[1]", "a.y[2]", "a.y[3]", "a.gain_out[1]", "a.gain_out[2]", "a.gain_out[3]"]
    np.testing.assert_array_equal(result.values[:, 3:], result.values[:, :3])
    np.testing.assert_array_equal(result.values[-1, :3], [2.0, 4.0, 6.0])
