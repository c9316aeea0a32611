"""Issue 38: the master paced to a clock (a fake one here: no test reads the wall) and a scenario's events applied
at their communication points, in both algorithms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.core.master import Master, SetupError, System
from orchestrator.core.pacing import SPIN_NS, Pacer, RealTime, behind
from orchestrator.scenario import Connection, ScenarioError, Signal, load
from orchestrator.scenario.types import HOLD, Event


class FakeClock:
    """A clock that moves only when it is read (``read_ns`` a read) or slept on (``oversleep_ns`` past the wish)."""

    def __init__(self, read_ns: int, oversleep_ns: int = 0) -> None:
        self.t, self.read_ns, self.oversleep_ns, self.sleeps = 0, read_ns, oversleep_ns, 0

    def now_ns(self) -> int:
        now = self.t
        self.t += self.read_ns
        return now

    def sleep_ns(self, duration: int) -> None:
        self.sleeps += 1
        self.t += duration + self.oversleep_ns


def _loop(test_fmus, algorithm="gauss-seidel", stop=0.1, **extra) -> System:
    """x' = u, u = −2 x through a feedthrough gain."""
    return System(
        fmus={"integrator": test_fmus["integrator"], "gain": test_fmus["gain"]},
        connections=(Connection.from_text("integrator.x -> gain.u"), Connection.from_text("gain.y -> integrator.u")),
        parameters={"gain": {"k": -2.0}},
        step=0.01,
        stop=stop,
        algorithm=algorithm,
        record=(Signal("integrator", "x"), Signal("gain", "u"), Signal("gain", "y")),
        **extra,
    )


# -- pacing ------------------------------------------------------------------------------------------------------


def test_deadlines_are_absolute_so_late_wakes_do_not_drift():
    # 10 ms a step at x1: each wait sleeps, the OS (fake) wakes 0.6 ms late, inside the spin: every point released
    # at t0 + n·h exactly, after 1000 points as after one
    clock = FakeClock(read_ns=1_000, oversleep_ns=600_000)
    pacer = Pacer(RealTime(1.0), 0.01, 1001, clock)
    pacer.start()
    for n in range(1, 1001):
        assert not pacer.wait(n)
    assert clock.sleeps == 1000
    assert pacer.lateness.max() < 0.002  # ms: a read or two of the fake clock
    assert abs(clock.t - 1000 * 10_000_000) < 10_000
    assert pacer.report()["deadline_misses"] == 0
    assert behind(pacer.report()) is None


def test_a_wake_later_than_the_spin_is_a_miss():
    clock = FakeClock(read_ns=1_000, oversleep_ns=SPIN_NS + 500_000)
    pacer = Pacer(RealTime(1.0), 0.01, 11, clock)
    pacer.start()
    assert all(pacer.wait(n) for n in range(1, 11))
    assert pacer.report()["lateness_ms"]["median"] == pytest.approx(0.5, abs=0.01)


def test_a_master_at_x1000_reports_its_pacing_and_counts_the_misses_the_clock_shows(test_fmus):
    # 0.01 s steps at x1000: 10 µs per step; a clock read costs 15 µs, so every point is reached late, 5 µs more
    # at each: the misses and the lateness are known exactly
    master = Master(_loop(test_fmus, realtime=RealTime(1000.0)))
    master.clock = FakeClock(read_ns=15_000)
    result = master.run()
    assert result.complete
    report = result.realtime
    assert report["factor"] == 1000.0 and report["deadlines"] == 10
    assert report["deadline_misses"] == 10
    late = np.arange(1, 11) * 0.005  # ms
    assert report["lateness_ms"] == {
        "median": pytest.approx(np.median(late)),
        "p99": pytest.approx(np.percentile(late, 99)),
        "max": pytest.approx(0.05),
    }
    assert report["achieved_factor"] < 1000.0
    assert behind(report).startswith("could not keep up with real time x1000: achieved x")


def test_a_paced_run_that_keeps_up_misses_nothing_and_gives_the_same_trace(test_fmus):
    free = Master(_loop(test_fmus)).run()
    master = Master(_loop(test_fmus, realtime=RealTime(1000.0)))
    master.clock = FakeClock(read_ns=1_000)
    paced = master.run()
    assert paced.realtime["deadline_misses"] == 0
    assert paced.realtime["achieved_factor"] == pytest.approx(1000.0, rel=0.05)
    np.testing.assert_array_equal(paced.values, free.values)
    assert free.realtime is None


def test_strict_real_time_is_a_fault_at_the_first_miss(test_fmus):
    master = Master(_loop(test_fmus, realtime=RealTime(1000.0, strict=True)))
    master.clock = FakeClock(read_ns=15_000)
    result = master.run()
    assert not result.complete
    assert str(result.fault).startswith("the run stopped at t = 0.01 s: real time: ")
    assert len(result.time) == 1  # the point before kept


# -- events ------------------------------------------------------------------------------------------------------


def _event(kind, target, start, end=None, value=0.0):
    return Event(kind, Signal(*target.split(".")), start, end, value, f"events[1].{kind}.{target}")


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_an_override_holds_a_connected_input_then_gives_the_connection_back(test_fmus, algorithm):
    free = Master(_loop(test_fmus, algorithm)).run()
    held = Master(_loop(test_fmus, algorithm, events=(_event("override", "gain.u", 0.03, 0.06, HOLD),))).run()
    t, u, x = held.time, held.column("gain.u"), held.column("integrator.x")
    inside = (t >= 0.03 - 1e-12) & (t < 0.06 - 1e-12)
    before = free.column("gain.u")[np.flatnonzero(t < 0.03 - 1e-12)[-1]]
    assert inside.sum() == 3 and np.all(u[inside] == before)  # the last value before T1, over [T1, T2)
    np.testing.assert_array_equal(u[t < 0.03 - 1e-12], free.column("gain.u")[t < 0.03 - 1e-12])
    after = t >= 0.06 - 1e-12
    # the connection's value after (each algorithm reads x at the point, then sets u from it)
    np.testing.assert_array_equal(u[after], x[after])
    assert not np.array_equal(x, free.column("integrator.x"))


def test_an_override_by_a_value_and_a_set_and_a_ramp_of_an_unconnected_input(test_fmus):
    system = System(
        fmus={"integrator": test_fmus["integrator"]},
        connections=(),
        step=0.01,
        stop=0.1,
        record=(Signal("integrator", "x"), Signal("integrator", "u")),
        events=(_event("set", "integrator.u", 0.02, value=1.0), _event("ramp", "integrator.u", 0.05, 0.08, [1.0, 4.0])),
    )
    result = Master(system).run()
    u = result.column("integrator.u")
    np.testing.assert_allclose(u, [0, 0, 1, 1, 1, 1, 2, 3, 4, 4, 4], atol=1e-12)
    np.testing.assert_allclose(result.column("integrator.x")[-1], 1.0 + 0.01 * u[:-1].sum(), rtol=1e-12)
    forced = Master(_loop(test_fmus, events=(_event("override", "integrator.u", 0.0, 0.05, 3.0),))).run()
    assert np.all(forced.column("integrator.x")[:6] == pytest.approx(1.0 + 0.03 * np.arange(6)))


@pytest.mark.parametrize(
    "event, said",
    [
        (("set", "gain.nothing"), "events[1].set.gain.nothing: no variable 'nothing' in gain"),
        (("set", "gain.k"), "events[1].set.gain.k: gain.k is a fixed parameter: it cannot change during a run"),
        (("set", "gain.y"), "events[1].set.gain.y: gain.y is an output, not an input or a tunable parameter"),
        (
            ("set", "gain.u"),
            ("events[1].set.gain.u: gain.u is connected: the connection sets it at every step; use override"),
        ),
        (("override", "gain.k"), "events[1].override.gain.k: gain.k is a fixed parameter"),
    ],
)
def test_an_event_the_fmus_cannot_take_is_one_line(test_fmus, event, said):
    kind, target = event
    with pytest.raises(SetupError) as caught:
        Master(_loop(test_fmus, events=(_event(kind, target, 0.02, 0.05),)))
    assert len(caught.value.problems) == 1 and caught.value.problems[0].startswith(said)


# -- the scenario's keys -----------------------------------------------------------------------------------------

SMALL = Path(__file__).parent / "scenarios" / "small.yaml"


def _with(tmp_path, text: str) -> Path:
    path = tmp_path / "events.yaml"
    path.write_text(f"extends: {SMALL}\nname: small_events\n{text}")
    return path


@pytest.mark.parametrize(
    "text, field, said",
    [
        ("events: [{at: 0.4, set: {human.x_Hd_bias: 1}}]", "events[1].at", "0.4 s is outside the run (0 to 0.4 s"),
        ("events: [{from: 0.1, to: 0.5, override: {'estimator.f[1]': hold}}]", "events[1].to", "must be after 'from'"),
        ("events: [{at: 0.1, set: {robot.x: 1}}]", "events[1].set", "'robot.x': no FMU instance 'robot'"),
        (
            (
                "events: [{from: 0.1, to: 0.2, override: {'estimator.f[1]': hold}},\n"
                "         {from: 0.15, to: 0.3, override: {'estimator.f[1]': 0}}]"
            ),
            "events[2].override.estimator.f[1]",
            "[0.15, 0.3) s overlaps events[1]'s [0.1, 0.2) s override of estimator.f[1]",
        ),
        ("realtime: {factor: 0}", "realtime.factor", ""),
    ],
)
def test_a_scenario_event_or_pacing_that_cannot_be_is_one_line_naming_its_field(tmp_path, text, field, said):
    with pytest.raises(ScenarioError) as caught:
        load(_with(tmp_path, text))
    assert caught.value.field == field and said in str(caught.value) and "\n" not in str(caught.value)


@pytest.mark.parametrize(
    "event, field, said",
    [
        (
            "{at: 0.25, set: {human.x_Hd_bias: 1}}",
            "events[2].at",
            "0.25 s is at or after the stop of phase 'train' (0.2 s)",
        ),
        (
            "{from: 0.1, to: 0.3, override: {'estimator.f[1]': hold}}",
            "events[2].to",
            "0.3 s is after the stop of phase 'train'",
        ),
        (
            "{from: 0.2, to: 0.3, ramp: {controller.x_0: [0, 1]}}",
            "events[2].from",
            "0.2 s is at or after the stop of phase",
        ),
    ],
)
def test_a_scenario_event_a_shorter_phase_never_reaches_is_refused_naming_the_phase(tmp_path, event, field, said):
    # the scenario's events apply to each simulate phase without its own: the training runs stop at 0.2 s here
    shorter = (
        "phases:\n  - name: train\n    stop: 0.2\n    runs: [{name: a}, {name: b}]\n"
        f"events: [{{at: 0.05, set: {{human.x_Hd_bias: 1}}}}, {event}]\n"
    )
    with pytest.raises(ScenarioError) as caught:
        load(_with(tmp_path, shorter))
    message = str(caught.value)
    assert caught.value.field == field and said in message and "\n" not in message
    assert "give the phase events of its own" in message
    own = shorter.replace("    stop: 0.2\n", "    stop: 0.2\n    events: []\n")  # the phase says it has none
    assert load(_with(tmp_path, own)).events


@pytest.mark.parametrize(
    "text, said",
    [
        (
            "events: [{at: 0.2, set: {human.trajectory: walk}}]",
            "events[1].set.human.trajectory: 'walk' is not an intention of 'human' (one of sines, reaches, table)",
        ),
        (
            "events: [{at: 0.2, set: {human.trajectory: table}}]",
            "events[1].set.human.trajectory: 'table' reads its intention from a CSV file: give human's trajectory_file",
        ),
        (
            "fmus: {human: {parameters: {trajectory: walk}}}",
            "parameters of 'human': trajectory: 'walk' is not an intention of 'human'",
        ),
        (
            "fmus: {human: {parameters: {trajectory_file: /nonexistent/intention.csv}}}\n"
            "events: [{at: 0.2, set: {human.trajectory: table}}]",
            "parameters of 'human': trajectory_file: /nonexistent/intention.csv: cannot read",
        ),
    ],
)
def test_a_trajectory_the_limb_does_not_have_is_refused_before_anything_runs(tmp_path, text, said):
    # not at the event, after the training and the fit: the check before the first step says it in one line
    from orchestrator.pipeline.checks import check

    with pytest.raises(SetupError) as caught:
        check(load(_with(tmp_path, text)), tmp_path / "out")
    assert len(caught.value.problems) == 1 and said in caught.value.problems[0]


def test_the_events_and_the_pacing_are_in_the_scenario_and_its_identity(tmp_path):
    plain = load(SMALL)
    changed = load(
        _with(
            tmp_path,
            "realtime: {factor: 50, strict: true}\nevents:\n"
            "  - {from: 0.1, to: 0.2, override: {'estimator.f[1]': hold}}\n"
            "  - {from: 0.1, to: 0.3, ramp: {controller.x_0: [0, 1]}}\n",
        )
    )
    assert plain.events == () and plain.realtime is None
    assert changed.realtime == RealTime(50.0, True)
    assert [e.record() for e in changed.events] == [
        {"from": 0.1, "to": 0.2, "override": {"estimator.f[1]": "hold"}},
        {"from": 0.1, "to": 0.3, "ramp": {"controller.x_0": [0, 1]}},
    ]
    # the run's identity: the snapshot's digest of its inputs (a sweep's row key) moves with an event's value
    from orchestrator.pipeline.provenance import Snapshot

    def digest(scenario):
        return Snapshot(scenario, {}, {}, {}, code={}).inputs

    other = load(
        _with(
            tmp_path,
            "realtime: {factor: 50, strict: true}\nevents:\n"
            "  - {from: 0.1, to: 0.2, override: {'estimator.f[1]': 0.5}}\n"
            "  - {from: 0.1, to: 0.3, ramp: {controller.x_0: [0, 1]}}\n",
        )
    )
    assert len({digest(plain), digest(changed), digest(other)}) == 3


def test_export_ssp_refuses_a_scenario_with_events_in_one_line(tmp_path):
    from orchestrator.interop.ssp import refuse_events

    with pytest.raises(ScenarioError, match=r"^.*events: 1 event\(s\): SSP has no events, so export-ssp cannot "):
        refuse_events(load(_with(tmp_path, "events: [{at: 0.1, set: {human.x_Hd_bias: 1}}]")))


def test_a_paced_scenario_with_an_override_records_both_in_its_meta_and_metrics(tmp_path):
    import json

    from orchestrator import api

    path = _with(
        tmp_path, "realtime: {factor: 1000}\nevents: [{from: 0.2, to: 0.25, override: {'estimator.f[1]': hold}}]\n"
    )
    result = api.run(api.load_scenario(path), tmp_path / "out", progress=False)
    assert result.complete
    meta = json.loads((tmp_path / "out" / "predict.meta.json").read_text())
    assert meta["events"] == [{"from": 0.2, "to": 0.25, "override": {"estimator.f[1]": "hold"}}]
    assert (
        set(meta["realtime"]) == {"factor", "strict", "achieved_factor", "deadline_misses", "deadlines", "lateness_ms"}
        and meta["realtime"]["deadlines"] == 400
    )
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert sorted(metrics["realtime"]) == ["baseline", "predict", "train-a", "train-b"]


def test_the_progress_of_a_paced_run_shows_the_factor_achieved():
    import io

    from orchestrator.progress import Progress

    stream = io.StringIO()
    progress = Progress(10, "paced", stream=stream, step=0.01)
    progress(10)
    progress.close()
    assert "paced: 100% (10 of 10 steps)" in stream.getvalue() and " of real time" in stream.getvalue()
    plain = io.StringIO()
    Progress(10, "plain", stream=plain)(10)
    assert "real time" not in plain.getvalue()


# -- tunable physics (item 3): the human's parameters set during a run -------------------------------------------


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def human_fmu(request, tmp_path_factory):
    from fmus import build

    return build.build("human", tmp_path_factory.mktemp(f"human{request.param}"), fmi=request.param)


def _human(path, parameters, events=()):
    # the arm's inputs at their start values: the force is the intention's and the stiffness's alone
    return System(
        fmus={"human": path},
        connections=(),
        parameters={"human": parameters},
        step=0.01,
        stop=0.3,
        record=(Signal("human", "f_axis"), Signal("human", "x_Hd")),
        events=events,
    )


def test_a_tunable_parameter_set_in_a_run_takes_effect_from_its_point_bit_for_bit(human_fmu):
    # the person's stiffness x3 and their intention's amplitude changed at 0.1 s: from there on the trace is, bit for
    # bit, a run started with the new values (the limb holds no state); before, the run with the old ones
    old = {"stiffness_scale": 1.0, "x_Hd_amplitude[1]": 0.05, "M_H": 0.0}
    new = {"stiffness_scale": 3.0, "x_Hd_amplitude[1]": 0.08, "M_H": 0.5}
    changed = Master(
        _human(human_fmu, old, tuple(_event("set", f"human.{k}", 0.1, value=v) for k, v in new.items()))
    ).run()
    before, after = Master(_human(human_fmu, old)).run(), Master(_human(human_fmu, new)).run()
    t = changed.time
    cut = np.flatnonzero(t >= 0.1 - 1e-12)[0]
    np.testing.assert_array_equal(changed.values[:cut], before.values[:cut])
    np.testing.assert_array_equal(changed.values[cut:], after.values[cut:])
    assert not np.array_equal(before.values[cut:], after.values[cut:])


def test_the_humans_other_parameters_stay_fixed(human_fmu):
    with pytest.raises(SetupError, match="human.length_unit is a fixed parameter"):
        Master(_human(human_fmu, {}, (_event("set", "human.length_unit", 0.1, value=0.2),)))


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def sensor_fmu(request, tmp_path_factory):
    from fmus import build

    return build.build("sensor", tmp_path_factory.mktemp(f"sensor{request.param}"), fmi=request.param)


def _sensed(test_fmus, sensor_path, parameters, events=()):
    # a ramp x = 1 + t into the force input: what the delay shows; the noise on top of it
    return System(
        fmus={"ramp": test_fmus["integrator"], "sensor": sensor_path},
        connections=(Connection.from_text("ramp.x -> sensor.f[1]"),),
        parameters={"ramp": {"u": 1.0}, "sensor": {"sample_period": 0.01, "seed": 7, **parameters}},
        step=0.01,
        stop=0.3,
        record=(Signal("sensor", "f_measured[1]"), Signal("sensor", "f_measured[2]")),
        events=events,
    )


@pytest.mark.parametrize(
    "old, new",
    [
        ({"force_noise_std": 0.5}, {"force_noise_std": 2.0}),
        ({"delay_steps": 5}, {"delay_steps": 2}),
        ({"force_noise_std": 0.1}, {"force_noise_std": 0.0}),
    ],
)
def test_the_sensors_noise_and_delay_retuned_in_a_run_are_a_run_started_so(test_fmus, sensor_fmu, old, new):
    # the generator, the filter and the delay line kept: from the point on, bit for bit the run with the new
    # settings from the start (noise on before and after, or off after; a shorter delay: what the state allows; with
    # a delay, the samples in the line were sensed before the change, so the noise's change shows a delay later)
    events = tuple(_event("set", f"sensor.{k}", 0.1, value=v) for k, v in new.items())
    changed = Master(_sensed(test_fmus, sensor_fmu, old, events)).run()
    before = Master(_sensed(test_fmus, sensor_fmu, old)).run()
    after = Master(_sensed(test_fmus, sensor_fmu, {**old, **new})).run()
    cut = np.flatnonzero(changed.time >= 0.1 - 1e-12)[0]
    np.testing.assert_array_equal(changed.values[:cut], before.values[:cut])
    np.testing.assert_array_equal(changed.values[cut:], after.values[cut:])
    assert not np.array_equal(before.values[cut:], after.values[cut:])


def test_the_sensors_other_parameters_stay_fixed(test_fmus, sensor_fmu):
    with pytest.raises(SetupError, match="sensor.force_bandwidth is a fixed parameter"):
        Master(_sensed(test_fmus, sensor_fmu, {}, (_event("set", "sensor.force_bandwidth", 0.1, value=5.0),)))


def test_a_persons_stiffness_at_rest_and_reaches_are_tunable_too(human_fmu):
    old = {"trajectory": "reaches", "stiffness_at_rest": 300.0, "reach_targets[2]": 0.1}
    new = {"stiffness_at_rest": 900.0, "reach_targets[2]": 0.05}
    changed = Master(
        _human(human_fmu, old, tuple(_event("set", f"human.{k}", 0.1, value=v) for k, v in new.items()))
    ).run()
    after = Master(_human(human_fmu, {**old, **new})).run()
    cut = np.flatnonzero(changed.time >= 0.1 - 1e-12)[0]
    np.testing.assert_array_equal(changed.values[cut:], after.values[cut:])


def test_realtime_on_the_command_line_must_be_a_positive_factor():
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "run", str(SMALL), "--realtime", "0"],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert "argument --realtime: must be a number above 0 and at most 1e6, not '0'" in done.stderr


def test_realtime_on_the_command_line_sets_the_scenarios_factor():
    from orchestrator.commands.runs import load

    assert load(SMALL, Path("results"), {"realtime.factor": 4.0}).realtime == RealTime(4.0, False)


def test_what_an_event_costs_is_measured_from_the_event_on():
    from orchestrator.report.metrics import after_event

    t = np.arange(0, 10, 0.01)
    impedance = np.sin(3 * t)  # the baseline meets the event as it is
    # the proposed method: a tenth of the baseline's force, but from 4 s to 5 s as large as the baseline's
    proposed = np.where((t >= 4) & (t < 5), 1.0, 0.05) * impedance
    found = after_event(t, proposed, impedance, np.ones_like(t), 4.0)
    assert found["peak_force"] == pytest.approx(1.0, abs=1e-3) and found["peak_power"] == found["peak_force"]
    assert found["recovered_after"] == 1.0  # the first 2 s window clear of the bad second starts at 5 s
    # the worst window: half of it the baseline force, half a twentieth of it
    assert found["lowest_reduction"] == pytest.approx(1 - np.sqrt(0.5 + 0.5 * 0.05**2), abs=0.02)
    assert after_event(t, 0.05 * impedance, impedance, np.ones_like(t), 4.0)["recovered_after"] == 0.0
    assert after_event(t, impedance, impedance, np.ones_like(t), 4.0)["recovered_after"] is None
    before = np.where(t < 4, 3.0, 0.05) * impedance  # a peak before the event is not the event's
    assert after_event(t, before, impedance, np.ones_like(t), 4.0)["peak_force"] == pytest.approx(0.05, abs=1e-3)


def test_a_phase_has_events_of_its_own_in_place_of_the_scenarios(tmp_path):
    from orchestrator.pipeline.phases import systems

    scenario = load(
        _with(
            tmp_path,
            "events: [{at: 0.1, set: {human.stiffness_scale: 2}}]\nphases:\n"
            "  - {name: predict, events: [{from: 0.1, to: 0.3, ramp: {human.M_H: [0, 1]}}]}\n"
            "  - {name: baseline, events: []}\n",
        )
    )
    planned = {
        (phase.name, run): system.events
        for phase, run, system in systems(scenario, {}, {"fit": (tmp_path / "fit.npz", ("f", "x"))}, interfaces={})
    }
    assert [e.kind for e in planned[("train", "a")]] == ["set"]
    assert [e.field for e in planned[("predict", "")]] == ["phases.predict.events[1].ramp.human.M_H"]
    assert planned[("baseline", "")] == ()
    with pytest.raises(ScenarioError) as caught:
        load(_with(tmp_path, "phases:\n  - {name: predict, events: [{at: 0.5, set: {human.M_H: 1}}]}\n"))
    assert caught.value.field == "phases.predict.events[1].at"


# -- the intention switching (item 4's third moment): the person changes what they intend mid-run ----------------


def test_the_intention_switches_from_sines_to_reaches_begun_where_it_is_switched_on(human_fmu):
    # trajectory is tunable: set at 0.1 s, the limb keeps the sines until then, blends into reaches begun afresh over
    # switch_blend, and is from then on the reaches of a run started with them, 0.1 s later (their own clock)
    sines = {"trajectory": "sines", "x_Hd_amplitude[1]": 0.12, "x_Hd_omega[1]": 2.6, "switch_blend": 0.05}
    reaches = {"trajectory": "reaches", "reach_targets[1]": -0.05, "reach_targets[2]": 0.1, "reach_pauses[1]": 0.02}
    events = tuple(_event("set", f"human.{k}", 0.1, value=v) for k, v in reversed(reaches.items()))
    switched = Master(_human(human_fmu, sines, events)).run()
    before = Master(_human(human_fmu, sines)).run()
    fresh = Master(_human(human_fmu, {**sines, **reaches})).run()
    t, x_Hd = switched.time, switched.column("human.x_Hd")
    cut = np.flatnonzero(t >= 0.1 - 1e-12)[0]
    np.testing.assert_array_equal(switched.values[:cut], before.values[:cut])
    assert x_Hd[cut] == pytest.approx(before.column("human.x_Hd")[cut], abs=1e-15)  # no step at the switch
    blended = t >= 0.15 - 1e-9
    later = np.interp(t[blended] - 0.1, fresh.time, fresh.column("human.x_Hd"))
    np.testing.assert_allclose(x_Hd[blended], later, atol=1e-12)
    assert np.ptp(np.diff(x_Hd)) < 0.05  # the blend keeps the steps of x_Hd small (a jump of 0.16 m without it)


def test_parameters_valid_together_may_be_set_together_in_a_run(human_fmu):
    # the limb is rebuilt once every parameter of the point is set: a constant law's scale 0 beside a stiffness at
    # rest (which then decides) is a person, though the scale alone would not be
    old = {"stiffness_law": "constant", "stiffness_constant": 300.0}
    new = {"stiffness_scale": 0.0, "stiffness_at_rest": 300.0}
    events = tuple(_event("set", f"human.{k}", 0.1, value=v) for k, v in new.items())
    changed = Master(_human(human_fmu, old, events)).run()
    assert changed.complete, changed.fault


def test_a_saved_state_carries_the_intentions_switches(human_fmu, tmp_path):
    # the switch is state the limb holds from then on: a state saved after it gives it back, one saved before
    # it gives the unswitched person back, in the same instance
    host = _Driven(human_fmu, tmp_path)
    host.start()
    host.steps(10)
    unswitched = host.state("get")
    host.set("trajectory", "reaches")
    host.steps(3)
    switched = host.state("get")
    t_switched = host.t
    after = host.steps(20)
    host.state("set", unswitched)
    host.t = 0.1
    kept = host.steps(23)
    host.state("set", switched)
    host.t = t_switched
    assert host.steps(20) == after
    host.state("set", unswitched)
    host.t = 0.1
    assert host.steps(23) == kept  # the switch made after the unswitched state was saved is gone with it
    assert kept[3:] != after
    # a trajectory the limb cannot be: refused when the limb is next built, and a saved state brings the run back
    host.set("trajectory", "walk")
    with pytest.raises(Exception):
        host.steps(1)
    host.state("set", switched)
    host.t = t_switched
    assert host.steps(20) == after
    host.state("free", unswitched)
    host.state("free", switched)
    host.close()


class _Driven:
    """The human FMU driven directly through fmpy (FMI 2.0 or 3.0), as a host other than the master drives it."""

    def __init__(self, path, tmp_path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        description = read_model_description(path)
        self.refs = {v.name: v.valueReference for v in description.modelVariables}
        self.v2 = description.fmiVersion.startswith("2")
        cls = FMU2Slave if self.v2 else FMU3Slave
        self.slave = cls(
            guid=description.guid,
            unzipDirectory=extract(path, str(tmp_path)),
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName="h",
        )
        self.slave.instantiate()
        if self.v2:
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
        else:
            self.slave.enterInitializationMode(startTime=0.0)
        self.t = 0.0

    def start(self):
        self.slave.exitInitializationMode()

    def set(self, name, value):
        refs = [self.refs[name]]
        if isinstance(value, str):
            self.slave.setString(refs, [value])
        elif self.v2:
            self.slave.setReal(refs, [value])
        else:
            self.slave.setFloat64(refs, [value])

    def read(self, name="x_Hd"):
        refs = [self.refs[name]]
        return (self.slave.getReal(refs) if self.v2 else self.slave.getFloat64(refs))[0]

    def steps(self, n):
        trace = []
        for _ in range(n):
            self.slave.doStep(self.t, 0.01)
            self.t += 0.01
            trace.append(self.read())
        return trace

    def state(self, verb, *arguments):
        return getattr(self.slave, f"{verb}{'FMUstate' if self.v2 else 'FMUState'}")(*arguments)

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def test_a_state_saved_between_two_sets_of_one_point_restores_and_rebuilds_when_needed(human_fmu, tmp_path):
    # a constant law's scale 0 is no person alone; saved then, the state restores, and the pair set again runs
    host = _Driven(human_fmu, tmp_path)
    host.set("stiffness_law", "constant")
    host.start()
    host.steps(3)
    host.set("stiffness_scale", 0.0)
    between = host.state("get")
    host.set("stiffness_at_rest", 300.0)
    went_on = host.steps(5)
    host.state("set", between)  # neither refused nor rebuilt yet
    host.t = 0.03
    host.set("stiffness_at_rest", 300.0)
    assert host.steps(5) == went_on
    host.state("free", between)
    host.close()


def test_a_read_between_two_sets_of_one_point_does_not_change_the_switch(human_fmu, tmp_path):
    # the switch is from what was in force before the point to what is set at it: reaches then sines again at one
    # point is no switch, whether the host reads an output in between or not
    traces = []
    for read_between in (False, True):
        host = _Driven(human_fmu, tmp_path / str(read_between))
        host.set("switch_blend", 0.05)
        host.start()
        host.steps(10)
        host.set("trajectory", "reaches")
        if read_between:
            host.read()
        host.set("trajectory", "sines")
        traces.append(host.steps(10))
        host.close()
    never = _Driven(human_fmu, tmp_path / "never")
    never.set("switch_blend", 0.05)
    never.start()
    never.steps(10)
    assert traces[0] == traces[1] == never.steps(10)
    never.close()
