"""FMUs the project does not ship as components, through the master: ports of every FMI 2.0 type, Model Exchange
FMUs integrated between communication points (compared with fmpy's simulate_fmu of the same FMU), the choice of
interface for an FMU that has both, and the checks of types at load."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from orchestrator.core.master import Master, RunFault, SetupError, System
from orchestrator.scenario import Connection, Integration, Signal

_connection = Connection.from_text


def _signals(*names: str) -> tuple[Signal, ...]:
    return tuple(Signal(*name.split(".", 1)) for name in names)


# ---- every FMI 2.0 type --------------------------------------------------------------------------------------------

TYPED = ("ctr.count -> gate.u", "ctr.odd -> gate.enable", "ctr.count -> gate.mode", "ctr.label -> gate.tag")


def _typed_system(typed_fmus, algorithm: str, every: int = 1) -> System:
    return System(
        fmus={"ctr": typed_fmus["counter"], "gate": typed_fmus["gate"]},
        connections=tuple(_connection(c) for c in TYPED),
        step=0.01,
        stop=0.2,
        algorithm=algorithm,
        parameters={"ctr": {"every": every, "prefix": "step "}},
        record=_signals(
            "ctr.count", "ctr.odd", "ctr.label", "gate.y", "gate.total", "gate.seen", "gate.mode_seen", "gate.enable"
        ),
    )


def _gate(count: int) -> float:
    """The gate's y for a count that fed u (Integer → Real), mode and, through odd, enable."""
    return float(count * count) if count % 2 else 0.0


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_an_integer_counter_drives_a_boolean_gated_real_fmu(typed_fmus, algorithm):
    result = Master(_typed_system(typed_fmus, algorithm, every=2)).run()
    assert result.complete, result.fault
    n = np.arange(len(result.time))
    count = n // 2
    np.testing.assert_array_equal(result.column("ctr.count"), count)
    np.testing.assert_array_equal(result.column("ctr.odd"), count % 2)
    assert result.texts("ctr.label") == [f"step {c}" for c in count]
    # Gauss-Seidel: the gate sees this point's count; Jacobi: the previous point's (one step of delay)
    seen = count if algorithm == "gauss-seidel" else np.concatenate([[0], count[:-1]])
    np.testing.assert_array_equal(result.column("gate.y"), [_gate(c) for c in seen])
    np.testing.assert_array_equal(result.column("gate.mode_seen"), seen)
    np.testing.assert_array_equal(result.column("gate.enable"), count % 2)  # an input: the value just set
    assert result.texts("gate.seen") == [f"step {c}" for c in seen]
    # either way a step integrates the inputs set at its start: this point's count
    total = np.concatenate([[0.0], np.cumsum([0.01 * _gate(c) for c in count[:-1]])])
    np.testing.assert_allclose(result.column("gate.total"), total, rtol=1e-12, atol=1e-15)
    assert result.types == ["Integer", "Boolean", "String", "Real", "Real", "String", "Integer", "Boolean"]


@pytest.mark.parametrize(
    "connection, message",
    [
        ("gate.y -> gate.mode", "gate.y is Real but gate.mode is Integer: Real does not convert to Integer"),
        ("ctr.odd -> gate.mode", "ctr.odd is Boolean but gate.mode is Integer: Boolean does not convert to Integer"),
        ("ctr.count -> gate.enable", "ctr.count is Integer but gate.enable is Boolean"),
        ("ctr.label -> gate.u", "ctr.label is String but gate.u is Real: String does not convert to Real"),
        ("ctr.level -> gate.tag", "ctr.level is Real but gate.tag is String"),
    ],
)
def test_a_connection_between_types_that_do_not_convert_is_refused(typed_fmus, connection, message):
    system = System(
        fmus={"ctr": typed_fmus["counter"], "gate": typed_fmus["gate"]}, connections=(_connection(connection),)
    )
    with pytest.raises(SetupError) as caught:
        Master(system)
    assert any(f"connections[1] '{connection}'" in p and message in p for p in caught.value.problems), caught.value


def test_an_enumeration_feeds_an_integer_and_a_real(c_fmus, typed_fmus):
    system = System(
        fmus={"clock": c_fmus["clock"], "gate": typed_fmus["gate"]},
        step=0.05,
        stop=1.0,
        connections=(_connection("clock.phase -> gate.mode"), _connection("clock.phase -> gate.u")),
        record=_signals("clock.phase", "gate.y"),
    )
    result = Master(system).run()
    assert result.complete, result.fault
    phase = result.column("clock.phase")
    np.testing.assert_array_equal(result.column("gate.y"), phase * phase)
    assert result.items == {"clock.phase": {1: "low", 2: "high"}}


def test_parameters_of_every_type_are_checked(typed_fmus):
    system = _typed_system(typed_fmus, "gauss-seidel")
    system.parameters = {"ctr": {"every": 2.5, "prefix": 3}, "gate": {"enable": 1, "mode": "two", "tag": "ok"}}
    with pytest.raises(SetupError) as caught:
        Master(system)
    problems = " | ".join(caught.value.problems)
    assert "'every' is Integer, not float 2.5" in problems
    assert "'prefix' is String, not int 3" in problems
    assert "'enable' is Boolean, not int 1" in problems
    assert "'mode' is Integer, not str 'two'" in problems
    assert "'every' must be at least 1" in _problems(typed_fmus, {"ctr": {"every": 0}})


def _problems(typed_fmus, parameters) -> str:
    system = _typed_system(typed_fmus, "gauss-seidel")
    system.parameters = parameters
    with pytest.raises(SetupError) as caught:
        Master(system)
    return " | ".join(caught.value.problems)


def test_start_values_of_typed_inputs_reach_the_fmu(typed_fmus):
    system = System(
        fmus={"gate": typed_fmus["gate"]},
        connections=(),
        step=0.1,
        stop=0.2,
        parameters={"gate": {"enable": True, "mode": 3, "tag": "held", "u": 2.0}},
        record=_signals("gate.y", "gate.seen", "gate.mode_seen"),
    )
    result = Master(system).run()
    np.testing.assert_array_equal(result.column("gate.y"), 6.0)
    assert set(result.texts("gate.seen")) == {"held"}


# ---- Model Exchange ------------------------------------------------------------------------------------------------


def _alone(
    path: Path,
    stop: float,
    step: float,
    record: tuple[str, ...],
    instance: str = "m",
    integration: Integration | None = None,
    parameters: dict | None = None,
    **extra,
) -> System:
    return System(
        fmus={instance: path},
        connections=(),
        step=step,
        stop=stop,
        record=_signals(*(f"{instance}.{name}" for name in record)),
        integration={} if integration is None else {instance: integration},
        parameters={} if parameters is None else {instance: parameters},
        **extra,
    )


def _fmpy(path: Path, solver: str, stop: float, step: float, names: tuple[str, ...], **extra) -> np.ndarray:
    return simulate_fmu(
        str(path),
        fmi_type="ModelExchange",
        solver=solver,
        step_size=step,
        output_interval=step,
        stop_time=stop,
        output=list(names),
        record_events=False,
        **extra,
    )


@pytest.mark.parametrize("method", ["euler", "cvode"])
def test_a_bouncing_ball_gives_fmpy_s_trace_bit_for_bit(c_fmus, method):
    names, stop, step = ("h", "v", "bounces", "contact"), 3.0, 0.01
    system = _alone(
        c_fmus["bouncing_ball"], stop, step, names, run_as={"m": "model-exchange"}, integration=Integration(method)
    )
    result = Master(system).run()
    assert result.complete, result.fault
    reference = _fmpy(c_fmus["bouncing_ball"], {"euler": "Euler", "cvode": "CVode"}[method], stop, step, names)
    np.testing.assert_array_equal(result.time, reference["time"])
    for name in names:
        np.testing.assert_array_equal(result.column(f"m.{name}"), reference[name].astype(float), err_msg=name)
    assert result.column("m.bounces")[-1] >= 5  # the state events were found and handled


def test_time_events_tick_exactly(c_fmus):
    result = Master(_alone(c_fmus["clock"], 2.0, 0.01, ("ticks", "phase", "level"), parameters={"period": 0.3})).run()
    assert result.complete, result.fault
    expected = np.floor(result.time / 0.3 + 1e-9)  # a tick at each multiple of the period, the point included
    np.testing.assert_array_equal(result.column("m.ticks"), expected)
    np.testing.assert_array_equal(result.column("m.phase"), 1 + expected % 2)
    reference = _fmpy(c_fmus["clock"], "CVode", 2.0, 0.01, ("ticks",), start_values={"period": 0.3})
    np.testing.assert_array_equal(result.column("m.ticks"), reference["ticks"])


@pytest.mark.parametrize("method", ["euler", "cvode"])
def test_inputs_are_held_over_a_step_and_discrete_ones_set_in_event_mode(c_fmus, typed_fmus, method):
    """The counter's level (a staircase) drives a lag; its odd flag holds the lag, its count sets the lag's gain."""
    h, T = 0.01, 0.1
    system = System(
        fmus={"ctr": typed_fmus["counter"], "lag": c_fmus["lag"]},
        step=h,
        stop=0.5,
        connections=(
            _connection("ctr.level -> lag.u"),
            _connection("ctr.odd -> lag.hold"),
            _connection("ctr.count -> lag.gain_mode"),
        ),
        parameters={"ctr": {"every": 5}, "lag": {"T": T, "strict_modes": True}},
        integration={"lag": Integration(method)},
        record=_signals("ctr.count", "lag.y"),
    )
    result = Master(system).run()
    assert result.complete, result.fault
    count = result.column("ctr.count")
    x, expected = 0.0, []
    for c in count:
        expected.append(x * c)  # y = gain_mode x
        if c % 2 == 0:  # not held: the exact response to an input held over the step, or one Euler step
            x = x + h * (c - x) / T if method == "euler" else c + (x - c) * math.exp(-h / T)
    y = result.column("lag.y")
    if method == "euler":
        np.testing.assert_allclose(y, expected, rtol=1e-12, atol=1e-15)
    else:
        np.testing.assert_allclose(y, expected, rtol=2e-4, atol=2e-4)
    assert np.any(np.diff(y[count % 2 == 1]) == 0)  # held: x does not move


def test_euler_substeps_divide_the_communication_step(c_fmus):
    system = _alone(c_fmus["lag"], 0.1, 0.01, ("y",), integration=Integration("euler", step=0.003))
    with pytest.raises(SetupError, match=r"fmus.m.solver.step: 0.003 s does not divide the communication step 0.01 s"):
        Master(system)
    fine = Master(
        _alone(c_fmus["lag"], 0.1, 0.01, ("y",), integration=Integration("euler", step=0.001), parameters={"u": 1.0})
    ).run()
    coarse = Master(
        _alone(c_fmus["lag"], 0.1, 0.01, ("y",), integration=Integration("euler"), parameters={"u": 1.0})
    ).run()
    exact = 1 - np.exp(-fine.time / 0.1)
    assert np.max(np.abs(fine.column("m.y") - exact)) < np.max(np.abs(coarse.column("m.y") - exact)) / 5


def test_an_fmu_with_both_interfaces_runs_as_co_simulation_unless_told(c_fmus):
    ball = c_fmus["bouncing_ball"]
    assert Master(_alone(ball, 1.0, 0.01, ("h",))).instances["m"].interface == "co-simulation"
    master = Master(_alone(ball, 1.0, 0.01, ("h",), run_as={"m": "model-exchange"}))
    assert master.instances["m"].interface == "model-exchange"
    with pytest.raises(SetupError, match="fmus.m.run_as: lag.fmu has no co-simulation interface"):
        Master(_alone(c_fmus["lag"], 1.0, 0.01, ("y",), run_as={"m": "co-simulation"}))
    with pytest.raises(SetupError, match="fmus.m.solver: integrates a Model Exchange FMU"):
        Master(_alone(ball, 1.0, 0.01, ("h",), integration=Integration("euler")))


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")  # the model overflows on purpose
def test_a_model_exchange_fault_names_the_fmu_the_time_and_the_variable(c_fmus):
    result = Master(
        _alone(
            c_fmus["bouncing_ball"],
            10.0,
            1.0,
            ("h", "v"),
            run_as={"m": "model-exchange"},
            integration=Integration("euler"),
            parameters={"g": 1.7e308},
        )
    ).run()
    assert not result.complete
    assert result.fault.instance == "m" and result.fault.time > 0.0
    assert re.search(r"at t = \S+ s: output [hv] is (-?inf|nan)", str(result.fault)), result.fault
    assert len(result.time) >= 2  # the records up to the fault are kept


# ---- through the command line: CSV columns keep their type ---------------------------------------------------------


def test_the_csv_keeps_each_column_s_type_and_meta_json_names_them(c_fmus, typed_fmus, tmp_path):
    scenario = tmp_path / "typed.yaml"
    scenario.write_text(f"""\
name: typed
step: 0.05
stop: 0.5
fmus:
  ctr: {{path: {typed_fmus["counter"]}, parameters: {{prefix: 'say "'}}}}
  clock: {{path: {c_fmus["clock"]}, solver: {{method: euler}}}}
  ball: {{path: {c_fmus["bouncing_ball"]}, run_as: model-exchange, solver: {{method: cvode, tolerance: 1.0e-6}}}}
connections: []
record: [ctr.count, ctr.odd, ctr.label, clock.phase, ball.h]
""")
    done = _cli(str(scenario), "--out", str(tmp_path / "out"), quiet=False)
    assert done.returncode == 0, done.stderr
    lines = (tmp_path / "out" / "run.csv").read_text().splitlines()
    assert lines[0] == "time,ctr.count,ctr.odd,ctr.label,clock.phase,ball.h"
    assert lines[2].startswith('0.05,1,1,"say ""1",1,')
    meta = json.loads((tmp_path / "out" / "run.meta.json").read_text())
    assert meta["types"] == {
        "ctr.count": "Integer",
        "ctr.odd": "Boolean",
        "ctr.label": "String",
        "clock.phase": "Enumeration",
    }
    assert meta["enumerations"] == {"clock.phase": {"1": "low", "2": "high"}}
    assert meta["fmus"]["ball"]["interface"] == "model-exchange"
    from orchestrator.storage.results import read_csv

    names, values = read_csv(tmp_path / "out" / "run.csv")
    assert names[3] == "ctr.label" and np.isnan(values[:, 3]).all() and values[-1, 1] == 10


def test_a_refused_fmu_is_not_extracted(tmp_path, typed_fmus, monkeypatch):
    import zipfile

    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(typed_fmus["gate"]) as good, zipfile.ZipFile(bad, "w") as out:
        for info in good.infolist():
            out.writestr(info, good.read(info.filename))
        out.writestr("../escape.txt", "x")
    scratch = _own_temporary_folder(tmp_path, monkeypatch)
    with pytest.raises(SetupError, match="climbs out of its folder"):
        Master(System(fmus={"gate": bad}, connections=()))
    assert not list(scratch.glob("phri-fmu-*"))  # no extraction made
    assert not (tmp_path.parent / "escape.txt").exists()
    with pytest.raises(RunFault):
        raise RunFault("gate", 0.0, "the type is importable from the master")


# ---- the SSP export: Integer and Boolean connections and start values in libcosim and Ecos -------------------------


def _typed_scenario(folder: Path, typed_fmus, connections: list[str], extra: str = "") -> Path:
    scenario = folder / "typed_ssp.yaml"
    scenario.write_text(f"""\
name: typed_ssp
step: 0.01
stop: 0.3
algorithm: jacobi
fmus:
  ctr: {{path: {typed_fmus["counter"]}, parameters: {{every: 3, prefix: "c"}}}}
  gate: {{path: {typed_fmus["gate"]}, parameters: {{tag: hello, u: 1.5}}}}
{extra}connections: [{", ".join(connections)}]
record: [ctr.count, ctr.odd, gate.y, gate.total, gate.mode_seen]
""")
    return scenario


def _cli(*args: str, quiet: bool = True) -> subprocess.CompletedProcess:
    """The command line in a process of its own (``check`` takes no ``--quiet``)."""
    command = [sys.executable, "-m", "orchestrator", *args] + (["--quiet"] if quiet else [])
    return subprocess.run(command, capture_output=True, text=True)


def test_libcosim_and_ecos_run_integer_and_boolean_connections_and_start_values(typed_fmus, tmp_path):
    from test_interop import needs_libtbb

    needs_libtbb()
    scenario = _typed_scenario(tmp_path, typed_fmus, ["ctr.odd -> gate.enable", "ctr.count -> gate.mode"])
    scenario.write_text(scenario.read_text().replace("record: [", "record: [ctr.label, "))  # a String: not compared
    exported = _cli("export-ssp", str(scenario), "--out", str(tmp_path / "ssp"))
    assert exported.returncode == 0, exported.stderr
    compared = _cli("compare-engines", str(tmp_path / "ssp"))
    assert compared.returncode == 0, compared.stdout + compared.stderr
    rows = {line.split()[0]: line.split() for line in compared.stdout.splitlines()[1:]}
    for engine in ("libcosim", "ecos"):  # Real within 1e-9 of range, Integer and Boolean equal
        assert float(rows[engine][1]) < 1e-9 and rows[engine][-1] == "0", rows
    from orchestrator.storage.results import read_csv

    names, values = read_csv(tmp_path / "ssp" / "reference.csv")
    assert values[:, names.index("gate.y")].max() > 0  # the gate opened: the Boolean and Integer really travelled


@pytest.mark.parametrize(
    "connections, extra, message",
    [
        (
            ["ctr.count -> gate.u"],
            "",
            "connection 'ctr.count -> gate.u': Integer to Real; libcosim connects variables of one type only",
        ),
        (["ctr.label -> gate.tag"], "", "ctr.label is String; the package carries Real, Integer, Boolean connections"),
    ],
)
def test_what_the_engines_cannot_run_is_refused_by_the_export_in_one_line(
    typed_fmus, tmp_path, connections, extra, message
):
    scenario = _typed_scenario(tmp_path, typed_fmus, connections, extra)
    exported = _cli("export-ssp", str(scenario), "--out", str(tmp_path / "ssp"))
    assert exported.returncode == 2
    lines = exported.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {scenario}") and message in lines[0], lines
    assert not (tmp_path / "ssp").exists()


def test_a_model_exchange_instance_is_refused_by_the_export(c_fmus, tmp_path):
    scenario = tmp_path / "me.yaml"
    scenario.write_text(
        f"name: me\nstep: 0.01\nstop: 0.1\nfmus:\n  ball: {{path: {c_fmus['bouncing_ball']}, "
        f"run_as: model-exchange}}\nconnections: []\nrecord: [ball.h]\n"
    )
    exported = _cli("export-ssp", str(scenario), "--out", str(tmp_path / "ssp"))
    assert exported.returncode == 2
    assert (
        "fmus.ball: runs as Model Exchange in this scenario; libcosim and Ecos run co-simulation FMUs only"
        in exported.stderr
    )


def test_the_worked_example_of_the_scenarios_readme_runs(c_fmus, typed_fmus, tmp_path):
    text = (Path(__file__).parent.parent / "scenarios" / "README.md").read_text()
    section = text[text.index("## FMUs of your own") :]
    example = section[section.index("```yaml") + len("```yaml") : section.index("```", section.index("```yaml") + 7)]
    example = example.replace("bouncing_ball.fmu", str(c_fmus["bouncing_ball"])).replace(
        "PhriTestCounter.fmu", str(typed_fmus["counter"])
    )
    (tmp_path / "ball.yaml").write_text(example)
    done = _cli(str(tmp_path / "ball.yaml"), "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    header, *rows = (tmp_path / "out" / "run.csv").read_text().splitlines()
    assert header == "time,ball.h,ball.v,ball.bounces,ball.contact,ctr.label"
    assert int(rows[-1].split(",")[3]) >= 5 and rows[-1].endswith('"t=30"')


def test_the_metrics_read_real_signals_only(typed_fmus, tmp_path):
    scenario = tmp_path / "metrics.yaml"
    scenario.write_text(f"""\
name: metrics
step: 0.01
stop: 1.0
fmus:
  ctr: {{path: {typed_fmus["counter"]}}}
connections: []
record: [ctr.count, ctr.level]
metrics: {{window: [0.1, 1.0], force: ctr.count, position: ctr.level, velocity: ctr.level, intention: ctr.level}}
""")
    done = _cli("check", str(scenario), quiet=False)
    assert done.returncode == 2
    assert (
        done.stderr.strip() == f"error: {scenario}: metrics.force: ctr.count is Integer; the metrics read Real signals"
    )


def test_a_typed_co_simulation_fmu_alone_gives_fmpy_s_trace(typed_fmus):
    names = ("count", "odd", "level")
    system = System(
        fmus={"ctr": typed_fmus["counter"]},
        connections=(),
        step=0.01,
        stop=0.5,
        parameters={"ctr": {"every": 3}},
        record=_signals(*(f"ctr.{n}" for n in names)),
    )
    result = Master(system).run()
    reference = simulate_fmu(
        str(typed_fmus["counter"]),
        step_size=0.01,
        output_interval=0.01,
        stop_time=0.5,
        start_values={"every": 3},
        output=list(names),
    )
    np.testing.assert_array_equal(result.time, reference["time"])
    for name in names:
        np.testing.assert_array_equal(result.column(f"ctr.{name}"), reference[name].astype(float), err_msg=name)


@pytest.mark.parametrize("start, step", [(1e6, 1e-3), (1e7, 1e-3), (1e5, 1e-5)])
def test_model_exchange_integrates_at_large_times(c_fmus, start, step):
    """Times a billion steps from zero: a relative tolerance would take each step for no step at all."""
    system = System(
        fmus={"m": c_fmus["lag"]},
        connections=(),
        step=step,
        start=start,
        stop=start + 100 * step,
        parameters={"m": {"u": 1.0, "T": 20 * step}},
        integration={"m": Integration("euler")},
        record=_signals("m.y"),
    )
    y = Master(system).run().column("m.y")
    expected = 1 - (1 - 1 / 20) ** np.arange(len(y))  # Euler on x' = (1 - x)/T with h = T/20
    np.testing.assert_allclose(y, expected, rtol=1e-6, atol=1e-9)


def test_euler_steps_are_limited_like_the_run_s_steps(c_fmus):
    system = _alone(c_fmus["lag"], 1.0, 0.01, ("y",), integration=Integration("euler", step=1e-300))
    with pytest.raises(
        SetupError,
        match=r"fmus.m.solver.step: 1e-300 s makes 1e\+298 Euler steps per communication "
        r"step and 1e\+300 in the run, more than 1e\+05 per step",
    ):
        Master(system)
    system = _alone(c_fmus["lag"], 10.0, 0.01, ("y",), integration=Integration("euler", step=1e-6), max_steps=10**6)
    with pytest.raises(SetupError, match=r"1e\+07 in the run, more than 1e\+05 per step or 1e\+06 in all"):
        Master(system)


def _own_temporary_folder(tmp_path: Path, monkeypatch) -> Path:
    """This test's temporary folder for the master's extractions: other processes on the machine (a run, a CI beside
    it) extract FMUs into the shared one meanwhile."""
    scratch = tmp_path / "temporary"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    return scratch


def test_a_binary_that_cannot_be_loaded_is_a_fault_naming_the_fmu(typed_fmus, tmp_path, monkeypatch):
    import zipfile

    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(typed_fmus["gate"]) as good, zipfile.ZipFile(broken, "w") as out:
        bridge = good.read("binaries/linux64/phri_fmu_bridge.so")  # a shared library with no fmi2 function in it
        for info in good.infolist():
            data = good.read(info.filename)
            out.writestr(info, bridge if info.filename == "binaries/linux64/PhriTestGate.so" else data)
    scratch = _own_temporary_folder(tmp_path, monkeypatch)
    result = Master(System(fmus={"gate": broken}, connections=(), step=0.1, stop=0.2)).run()
    assert not result.complete and result.fault.instance == "gate" and result.fault.time == 0.0
    assert "the FMU's binary cannot be used here" in str(result.fault)
    assert not list(scratch.glob("phri-fmu-*"))  # its extraction removed


def test_the_string_table_holds_the_recorded_texts_only(typed_fmus):
    system = _typed_system(typed_fmus, "gauss-seidel")
    system.record = _signals("gate.y")
    result = Master(system).run()
    assert result.complete and result.strings == []
    system.record = _signals("ctr.label", "gate.y")
    system.record_every = 5
    result = Master(system).run()
    assert result.strings == [f"step {n}" for n in range(0, 21, 5)]


@pytest.mark.parametrize("start", [0.0, 1e6])
def test_time_events_at_large_times_tick_on_time(c_fmus, start):
    system = _alone(c_fmus["clock"], 0.0, 0.01, ("ticks",), parameters={"period": 0.05}, start=start)
    system.stop = start + 1.0
    ticks = Master(system).run().column("m.ticks")
    np.testing.assert_array_equal(ticks, np.floor(np.arange(len(ticks)) / 5 + 1e-9))


def test_a_component_is_swapped_for_an_fmu_file_over_an_inherited_scenario(fmu_paths, typed_fmus, tmp_path):
    """scenarios/README's swap: a path given over an inherited component replaces it, and the interface check
    says in one line what an FMU that cannot stand in lacks."""
    import shutil

    shutil.copy(fmu_paths["human"], tmp_path / "my_limb.fmu")
    case1 = Path(__file__).parent.parent / "scenarios" / "case1.yaml"
    swap = tmp_path / "swap.yaml"
    swap.write_text(f"extends: {case1}\nname: case1_my_limb\nfmus:\n  human: {{path: my_limb.fmu, interface: human}}\n")
    done = _cli("check", str(swap), quiet=False)
    assert done.returncode == 0, done.stderr
    shutil.copy(typed_fmus["counter"], tmp_path / "my_limb.fmu")
    done = _cli("check", str(swap), quiet=False)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "fmus.human: my_limb.fmu cannot replace PhriHuman.fmu: missing inputs" in lines[0], lines
