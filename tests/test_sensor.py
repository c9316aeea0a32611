"""The sensors (components/sensor.py) against what each effect is: off by default (the input itself), white noise of
its σ (checked with tolerances from the sample size), a first-order low-pass's gain, quantisation, encoders through
eqs. (1)-(2), a delay of whole steps, and a state that repeats a run bit for bit."""

from __future__ import annotations

import math
import random

import pytest

from components import arm
from components.sensor import Measurement, Sensor, SensorSettings, low_pass_gain, quantised
from short_runs import SCENARIOS, metrics_of, run_shortened

H = 1e-3
Q0 = arm.PAPER_Q0


def _inputs(k: int) -> tuple:
    """A plausible motion at step k: joints swinging near q0, the force a slow sine."""
    t = k * H
    q = (Q0[0] + 0.1 * math.sin(2 * t), Q0[1] + 0.08 * math.sin(3 * t + 1))
    q_dot = (0.2 * math.cos(2 * t), 0.24 * math.cos(3 * t + 1))
    f = (0.3 * math.sin(5 * t), -0.2 * math.cos(4 * t))
    return f, q, q_dot, arm.forward_kinematics(q), arm.end_effector_velocity(q, q_dot)


def _run(sensor: Sensor, steps: int, start: int = 0) -> list[Measurement]:
    out = []
    for k in range(start, start + steps):
        inputs = _inputs(k)
        out.append(sensor.measure(*inputs))
        assert sensor.measure(*inputs) == out[-1]  # the same for a second read of the same step
        sensor.advance(*inputs)
    return out


def test_with_every_effect_off_the_measurement_is_the_input_bit_for_bit():
    for k, m in enumerate(_run(Sensor(), 500)):
        f, q, q_dot, x, x_dot = _inputs(k)
        assert (m.f, m.q, m.q_dot, m.x, m.x_dot) == (f, q, q_dot, tuple(x), tuple(x_dot))


def test_the_force_noise_has_its_standard_deviation_and_no_mean():
    sigma, n = 0.05, 40_000
    sensor = Sensor(SensorSettings(force_noise_std=sigma, seed=7))
    errors = []
    for _ in range(n):
        zero = ((0.0, 0.0), Q0, (0.0, 0.0), arm.forward_kinematics(Q0), (0.0, 0.0))
        errors.extend(sensor.measure(*zero).f)
        sensor.advance(*zero)
    count = len(errors)
    mean = sum(errors) / count
    std = math.sqrt(sum((e - mean) ** 2 for e in errors) / (count - 1))
    # five standard errors: of the mean σ/√N, of the sample standard deviation about σ/√(2N)
    assert abs(mean) < 5 * sigma / math.sqrt(count)
    assert abs(std - sigma) < 5 * sigma / math.sqrt(2 * count)


def test_the_same_seed_gives_the_same_noise_and_another_seed_other_noise():
    settings = SensorSettings(force_noise_std=0.05, seed=3)
    a, b = _run(Sensor(settings), 200), _run(Sensor(settings), 200)
    c = _run(Sensor(SensorSettings(force_noise_std=0.05, seed=4)), 200)
    assert a == b and a != c


def test_a_restored_state_repeats_the_run_bit_for_bit():
    settings = SensorSettings(
        force_noise_std=0.05, force_bandwidth=30.0, force_resolution=1e-3, encoder_counts=2**16, delay_steps=3, seed=11
    )
    sensor = Sensor(settings)
    _run(sensor, 100)
    saved = sensor.state()
    import json

    saved = json.loads(json.dumps(saved))  # as an FMU's serialized state carries it
    first = _run(sensor, 150, start=100)
    other = Sensor(settings)
    other.restore(saved)
    assert _run(other, 150, start=100) == first


@pytest.mark.parametrize("bandwidth", [5.0, 20.0, 50.0])
def test_the_low_pass_has_its_gain_and_minus_3_db_at_its_bandwidth(bandwidth):
    """A sine at the bandwidth, after the transient: the exact gain of the discrete filter, |α / (1 − (1−α) z⁻¹)|
    at z = e^{jωh}, which is the continuous filter's 1/√2 to second order in ωh (measured: (ωh)²/24)."""
    sensor = Sensor(SensorSettings(force_bandwidth=bandwidth))
    omega, steps = 2 * math.pi * bandwidth, int(20 / bandwidth / H)
    peak = 0.0
    for k in range(steps):
        f = (math.sin(omega * k * H), 0.0)
        inputs = (f, Q0, (0.0, 0.0), arm.forward_kinematics(Q0), (0.0, 0.0))
        if k > steps // 2:
            peak = max(peak, abs(sensor.measure(*inputs).f[0]))
        sensor.advance(*inputs)
    alpha = low_pass_gain(bandwidth, H)
    z = complex(math.cos(omega * H), -math.sin(omega * H))
    exact = abs(alpha / (1 - (1 - alpha) * z))
    assert peak == pytest.approx(exact, rel=2 * (1 - math.cos(omega * H / 2)) + 1e-3)  # the sampled peak
    assert exact == pytest.approx(1 / math.sqrt(2), rel=(omega * H) ** 2 / 12)


def test_the_force_is_quantised_to_its_resolution():
    sensor = Sensor(SensorSettings(force_resolution=0.01))
    rng = random.Random(5)
    for _ in range(200):
        f = (rng.uniform(-1, 1), rng.uniform(-1, 1))
        m = sensor.measure(f, Q0, (0.0, 0.0), arm.forward_kinematics(Q0), (0.0, 0.0))
        for read, true in zip(m.f, f):
            assert abs(read - true) <= 0.005 + 1e-12 and abs(read / 0.01 - round(read / 0.01)) < 1e-9
    assert quantised(0.015, 0.01) == pytest.approx(0.02) and quantised(0.3, 0.0) == 0.3


def test_encoders_quantise_the_joints_and_the_end_effector_follows_by_eqs_1_and_2():
    counts = 2**12
    step = 2 * math.pi / counts
    sensor = Sensor(SensorSettings(encoder_counts=counts))
    for k, m in enumerate(_run(sensor, 300)):
        f, q, q_dot, x, x_dot = _inputs(k)
        assert all(abs(a - b) <= step / 2 + 1e-15 for a, b in zip(m.q, q))
        assert all(abs(a / step - round(a / step)) < 1e-9 for a in m.q)
        assert m.x == tuple(arm.forward_kinematics(m.q)) and m.x_dot == tuple(arm.end_effector_velocity(m.q, q_dot))
        # the position error is at most |J| times half a count (the Jacobian's row sums bound it)
        J = arm.jacobian(q)
        for row, (a, b) in zip(J, zip(m.x, x)):
            assert abs(a - b) <= (abs(row[0]) + abs(row[1])) * step / 2 * 1.01


def test_the_delay_is_whole_steps():
    delay = 4
    plain = _run(Sensor(SensorSettings(force_noise_std=0.01, seed=2)), 100)
    late = _run(Sensor(SensorSettings(force_noise_std=0.01, seed=2, delay_steps=delay)), 100)
    assert late[delay:] == plain[:-delay]
    assert all(m == plain[0] for m in late[:delay])  # before it has a sample that old: the first one


def test_settings_that_cannot_be_are_refused():
    for bad in ({"force_noise_std": -1.0}, {"force_bandwidth": math.nan}, {"delay_steps": -1}, {"encoder_counts": -4}):
        with pytest.raises(ValueError):
            SensorSettings(**bad)


# -- the sensor FMU (fmus/phri_sensor.py) -----------------------------------------------------------------------------

SETTINGS = {
    "force_noise_std": 0.05,
    "force_bandwidth": 100.0,
    "force_resolution": 0.002,
    "encoder_counts": 65536,
    "delay_steps": 2,
    "seed": 5,
}
PORTS = ("f", "q", "q_dot", "x", "x_dot")


def _ports(opened) -> tuple[list[int], list[int]]:
    """The value references of the sensor FMU's inputs and of its measured outputs, in PORTS order."""
    return (
        [opened.vr[f"{p}[{i}]"] for p in PORTS for i in (1, 2)],
        [opened.vr[f"{p}_measured[{i}]"] for p in PORTS for i in (1, 2)],
    )


def _sensor_fmu(open_slave, path):
    """The sensor FMU initialised with SETTINGS: its fmpy FMU2Slave and the value references of _ports."""
    opened = open_slave(path, "s").initialize(SETTINGS)
    return (opened.fmu, *_ports(opened))


def _fmu_run(slave, inputs, outputs, steps: int, start: int = 0) -> list[list[float]]:
    rows = []
    for k in range(start, start + steps):
        slave.setReal(inputs, [v for port in _inputs(k) for v in port])
        rows.append(slave.getReal(outputs))
        slave.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
    return rows


def test_the_sensor_fmu_gives_the_components_measurements_bit_for_bit(fmu_paths, open_slave):
    slave, inputs, outputs = _sensor_fmu(open_slave, fmu_paths["sensor"])
    settings = SensorSettings(**SETTINGS)
    expected = [m.values() for m in _run(Sensor(settings, H), 300)]
    assert _fmu_run(slave, inputs, outputs, 300) == expected


def test_the_sensor_fmus_saved_state_repeats_its_noise_bit_for_bit(fmu_paths, open_slave):
    slave, inputs, outputs = _sensor_fmu(open_slave, fmu_paths["sensor"])
    _fmu_run(slave, inputs, outputs, 50)
    state = slave.serializeFMUstate(slave.getFMUstate())
    first = _fmu_run(slave, inputs, outputs, 80, start=50)
    slave.setFMUstate(slave.deSerializeFMUstate(state))
    assert _fmu_run(slave, inputs, outputs, 80, start=50) == first


def test_the_sensor_fmu_stepped_off_its_sample_period_says_so_and_discards_the_step(fmu_paths, open_slave):
    from fmpy.fmi1 import FMICallException

    messages = []
    slave, inputs, outputs = _sensor_fmu(open_slave, fmu_paths["sensor"])
    slave.setReal(inputs, [v for port in _inputs(0) for v in port])
    slave.getReal(outputs)
    try:
        slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=2e-3)
    except FMICallException as error:
        messages.append(str(error))
    assert messages and "discard" in messages[0]


def test_case1_through_the_sensors_with_every_effect_off_is_case1_to_every_digit(tmp_path):
    """scenarios/case1_sensed.yaml with its sensor's parameters 0, against case1.yaml, both shortened to 1.5 s."""
    off = "{force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 0}"
    runs = {"case1": "", "case1_sensed": f"fmus:\n  sensor: {{parameters: {off}}}\n"}
    outcomes = {}
    for name, extra in runs.items():
        out = tmp_path / name
        done = run_shortened(SCENARIOS / f"{name}.yaml", out, 1.5, (0.5, 1.5), extra, name="short")
        assert done.returncode == 0, done.stderr
        outcomes[name] = (metrics_of(out), (out / "predict.csv").read_bytes())
    assert outcomes["case1"] == outcomes["case1_sensed"]


def test_the_human_scale_reaches_are_followed_without_sensing(tmp_path):
    """scenarios/human_scale/reach.yaml on 2 s: complete, and the proposed method needs a tenth of the impedance
    baseline's force or less (measured on the whole 20 s run: 0.933)."""
    done = run_shortened(SCENARIOS / "human_scale" / "reach.yaml", tmp_path / "out", 2.0, (0.5, 2.0), name="short")
    assert done.returncode == 0, done.stderr
    metrics = metrics_of(tmp_path / "out")
    assert metrics["force_reduction"] >= 0.9, metrics["force_reduction"]


def test_a_delayed_force_at_human_scale_is_stable_with_the_limbs_mass_carried_and_not_without(tmp_path):
    """human_scale/reach_sensed.yaml with only its 2-sample delay on, on 1.5 s: with the limb's 1.5 kg carried by the
    arm it completes and keeps its force reduction; computed from the arm's last acceleration it diverges (the
    explicit coupling of two masses, system.yaml)."""
    delayed = (
        "fmus:\n  sensor: {parameters: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 0, "
        "delay_steps: 2}}\n"
    )
    codes = {}
    for name, extra in (("carried", ""), ("explicit", "  arm: {parameters: {carried_mass: 0.0}}\n")):
        done = run_shortened(
            SCENARIOS / "human_scale" / "reach_sensed.yaml",
            tmp_path / name,
            1.5,
            (0.5, 1.5),
            delayed + extra,
            name=name,
        )
        codes[name] = done.returncode
        if name == "carried":
            assert done.returncode == 0, done.stderr
            assert metrics_of(tmp_path / name)["force_reduction"] >= 0.9
    assert codes["explicit"] == 1  # a fault of the run: the arm leaves the person's spring range


def test_a_state_saved_in_initialisation_before_any_read_restores_a_fresh_run(fmu_paths, open_slave):
    """FMU states saved in initialisation mode, before the models were built: restoring one after a run rebuilds
    them from its parameters (the noise's generator, the filter, the delay line start again)."""
    opened = open_slave(fmu_paths["sensor"], "s")
    slave, (inputs, outputs) = opened.fmu, _ports(opened)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for name, value in SETTINGS.items():
        opened.set(name, value)
    saved = slave.getFMUstate()
    slave.exitInitializationMode()
    first = _fmu_run(slave, inputs, outputs, 60)
    slave.setFMUstate(saved)
    slave.exitInitializationMode()
    assert _fmu_run(slave, inputs, outputs, 60) == first
    slave.freeFMUstate(saved)


def test_the_position_observer_carries_the_position_between_counts_and_follows_the_reading():
    """components.estimation.PositionObserver: off (0 Hz) the reading itself; on exact readings the truth to O(h²);
    on encoder counts no step of a count (the velocity carries it) and within a count of the truth."""
    from components.estimation import PositionObserver

    h, count = 1e-3, 2.7e-5
    truth = [(0.1 * math.sin(2 * k * h), 0.2 * math.cos(2 * k * h)) for k in range(3000)]
    off = PositionObserver(0.0)
    exact, counted = PositionObserver(5.0), PositionObserver(5.0)
    worst_exact = worst_counted = worst_jump = 0.0
    previous = None
    for s, v in truth:
        assert off.estimate(s, v) == s
        reading = quantised(s, count)
        e, c = exact.estimate(s, v), counted.estimate(reading, v)
        worst_exact, worst_counted = max(worst_exact, abs(e - s)), max(worst_counted, abs(c - s))
        if previous is not None:
            worst_jump = max(worst_jump, abs(c - previous - h * v))
        previous = c
        exact.commit(s, v, h)
        counted.commit(reading, v, h)
    # the prediction's error, ½ h² |s̈| per step (s̈ ≤ 0.4 m/s²), held by the correction's gain per step β: ½ h² |s̈| / β
    beta = 1.0 - math.exp(-2.0 * math.pi * 5.0 * h)
    assert worst_exact < 1.05 * 0.5 * h * h * 0.4 / beta
    assert worst_counted < count  # within a count of the truth
    assert worst_jump < 0.05 * count  # the reading's steps of a count do not come through
    restored = PositionObserver(5.0)
    restored.restore(counted.state())
    assert restored.estimate(0.01, 0.1) == counted.estimate(0.01, 0.1)


def test_the_position_observer_holds_the_force_reduction_through_the_encoders(tmp_path):
    """human_scale/reach_sensed.yaml with only its 2^16-count encoders, on 2 s: the estimate stepping with each count
    loses most of the force reduction; observed between counts (reach_sensed_observed.yaml) it keeps it (measured:
    0.665 and 0.941; 0.9415 without sensing)."""
    encoders_only = (
        "fmus:\n  sensor: {parameters: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 65536, "
        "delay_steps: 0}}\n"
    )
    reductions = {}
    for name in ("reach_sensed", "reach_sensed_observed"):
        done = run_shortened(
            SCENARIOS / "human_scale" / f"{name}.yaml", tmp_path / name, 2.0, (0.5, 2.0), encoders_only, name=name
        )
        assert done.returncode == 0, done.stderr
        reductions[name] = metrics_of(tmp_path / name)["force_reduction"]
    assert reductions["reach_sensed"] < 0.8 and reductions["reach_sensed_observed"] >= 0.9, reductions
