"""FMI 3.0 Model Exchange FMUs run as the 2.0 ones do (issue 36): integrated between communication points with
fmpy's CVode or Euler, state and time events handled, inputs held over a step and discrete ones set in Event Mode,
beside FMI 2.0 FMUs; alone, the trace is the one fmpy's simulate_fmu gives with its FMU3Model loop, bit for bit. The
FMU is tests/models/c/ball3.c (on tests/models/c/fmu3_common.h): a bouncing ball under a ticking clock, which refuses a
discrete input set in Continuous-Time Mode, as FMI 3.0 says."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

from orchestrator.core.master import Master, System
from orchestrator.scenario import Connection, Integration, Signal

NAMES = ("h", "v", "bounces", "contact", "ticks")


def _alone(path, method: str, stop: float = 3.0, step: float = 0.01, **extra) -> System:
    return System(
        fmus={"m": path},
        connections=(),
        step=step,
        stop=stop,
        record=tuple(Signal("m", name) for name in NAMES),
        integration={"m": Integration(method)},
        **extra,
    )


@pytest.mark.parametrize("method", ["euler", "cvode"])
def test_an_fmi3_ball_gives_fmpys_fmu3model_trace_bit_for_bit(c_fmus, method):
    master = Master(_alone(c_fmus["ball3"], method))
    assert master.instances["m"].interface == "model-exchange" and master.instances["m"].md.fmiVersion == "3.0"
    result = master.run()
    assert result.complete, result.fault
    reference = simulate_fmu(
        str(c_fmus["ball3"]),
        fmi_type="ModelExchange",
        solver={"euler": "Euler"}.get(method, "CVode"),
        step_size=0.01,
        output_interval=0.01,
        stop_time=3.0,
        output=list(NAMES),
        record_events=False,
    )
    np.testing.assert_array_equal(result.time, reference["time"])
    for name in NAMES:
        np.testing.assert_array_equal(result.column(f"m.{name}"), reference[name].astype(float), err_msg=name)
    assert result.column("m.bounces")[-1] >= 8  # the state events were found and handled


def test_its_time_events_tick_exactly(c_fmus):
    result = Master(_alone(c_fmus["ball3"], "cvode", stop=2.0, parameters={"m": {"period": 0.3}})).run()
    assert result.complete, result.fault
    np.testing.assert_array_equal(result.column("m.ticks"), np.floor(result.time / 0.3 + 1e-9))


@pytest.mark.parametrize("method", ["euler", "cvode"])
def test_inputs_from_fmi2_fmus_held_and_the_discrete_one_set_in_event_mode(c_fmus, typed_fmus, method):
    """feed.z = 9.81 lifts the ball against gravity (it hovers); the counter's count drives the discrete level,
    which ball3 refuses outside Event Mode."""
    system = System(
        fmus={"ctr": typed_fmus["counter"], "lift": c_fmus["feed"], "m": c_fmus["ball3"]},
        step=0.01,
        stop=0.3,
        connections=tuple(map(Connection.from_text, ("ctr.count -> m.level", "lift.z -> m.lift"))),
        parameters={"ctr": {"every": 3}, "lift": {"k": 0.0, "c": 9.81}},
        integration={"m": Integration(method)},
        record=(Signal("ctr", "count"), Signal("m", "shown"), Signal("m", "h"), Signal("m", "v")),
    )
    result = Master(system).run()
    assert result.complete, result.fault
    count, shown, h, v = result.values.T
    np.testing.assert_array_equal(shown, count)  # the level of the same point, through an event iteration
    assert count[-1] == 10 and set(h) == {1.0} and set(v) == {0.0}


def test_a_refused_call_of_an_fmi3_model_exchange_fmu_is_a_fault_with_its_message(c_fmus):
    result = Master(_alone(c_fmus["ball3"], "euler", parameters={"m": {"period": -1.0}})).run()
    assert not result.complete and result.fault.instance == "m" and result.fault.time == 0.0
    assert result.fault.cause == (
        "exitInitializationMode returned Error: e = 0.7 must be in [0, 1], v_min = 0.1 at "
        "least 0 and period = -1 a finite number > 0"
    )


def test_a_scenario_runs_it_and_meta_json_says_so(c_fmus, tmp_path):
    import orchestrator as phri

    scenario = tmp_path / "ball3.yaml"
    scenario.write_text(f"""\
name: ball3
step: 0.01
stop: 0.5
fmus:
  ball: {{path: {c_fmus["ball3"]}, solver: {{method: euler}}}}
connections: []
record: [ball.h, ball.ticks, ball.z]
""")
    with phri.run(phri.load_scenario(scenario), workers=1) as result:
        trace = result.traces["run"]
        assert trace.attrs["complete"] and trace.attrs["units"]["ball.h"] == "m"
        assert list(trace["ball.ticks"])[-1] == 2
    import json

    with phri.run(phri.load_scenario(scenario), out=tmp_path / "out", workers=1):
        meta = json.loads((tmp_path / "out" / "run.meta.json").read_text())
    assert meta["fmus"]["ball"]["interface"] == "model-exchange" and meta["fmus"]["ball"]["fmi_version"] == "3.0"
