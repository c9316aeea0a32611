"""The C test FMUs of tests/models/c (built by tests/c_fmus.py): they build, pass fmpy's validation, simulate in fmpy
as their equations say (Model Exchange with Euler and CVode, the ball also as Co-Simulation) and keep the FMI 2.0
calling rules (unknown value references, unsupported functions and interface types are errors)."""

from __future__ import annotations

import math
import zipfile
from ctypes import POINTER, c_double
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.validation import validate_fmu

from c_fmus import C_FMUS, CFmuBuildError, build_c_fmu

G, E = 9.81, 0.7
STOP = 3.0
ME_RUN = dict(fmi_type="ModelExchange", step_size=0.01, output_interval=0.01, stop_time=STOP)
SOLVERS = ("Euler", "CVode")
DOUBLES = POINTER(c_double)


def variables(path: Path) -> dict:
    return {v.name: v for v in read_model_description(str(path)).modelVariables}


# ---- building and validation ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", C_FMUS)
def test_the_fmu_holds_its_description_and_binary(c_fmus, name):
    md = read_model_description(str(c_fmus[name]))
    with zipfile.ZipFile(c_fmus[name]) as archive:
        assert sorted(archive.namelist()) == ["binaries/linux64/%s.so" % name, "modelDescription.xml"]
    assert md.modelExchange.modelIdentifier == name
    assert (md.coSimulation is not None) == (name == "bouncing_ball")
    assert not list(c_fmus[name].parent.glob("*.tmp*"))  # the temporary files are gone


@pytest.mark.parametrize("name", C_FMUS)
def test_the_fmu_passes_fmpy_validation(c_fmus, name):
    assert validate_fmu(str(c_fmus[name])) == []
    read_model_description(str(c_fmus[name]), validate=True)


@pytest.mark.parametrize("name", C_FMUS)
def test_every_variable_is_described_and_every_real_has_a_unit(c_fmus, name):
    md = read_model_description(str(c_fmus[name]))
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in units, v.name


def test_the_model_structure(c_fmus):
    ball = read_model_description(str(c_fmus["bouncing_ball"]))
    assert ball.numberOfEventIndicators == 1 and ball.numberOfContinuousStates == 2
    assert [d.variable.name for d in ball.derivatives] == ["der(h)", "der(v)"]
    assert [d.variable.derivative.name for d in ball.derivatives] == ["h", "v"]
    assert [o.variable.name for o in ball.outputs] == ["h", "v", "bounces", "contact"]
    assert not ball.modelExchange.needsCompletedIntegratorStep
    assert ball.coSimulation.canHandleVariableCommunicationStepSize
    clock = read_model_description(str(c_fmus["clock"]))
    assert clock.numberOfEventIndicators == 0 and clock.numberOfContinuousStates == 0
    phase = variables(c_fmus["clock"])["phase"]
    assert phase.type == "Enumeration" and phase.declaredType.name == "Phase"
    assert [(i.name, i.value) for i in phase.declaredType.items] == [("low", "1"), ("high", "2")]
    lag = read_model_description(str(c_fmus["lag"]))
    (y,) = lag.outputs
    assert y.variable.name == "y" and y.dependencies == []  # no direct feedthrough
    kinds = {v.name: (v.type, v.causality, v.variability) for v in lag.modelVariables}
    assert kinds["u"] == ("Real", "input", "continuous")
    assert kinds["hold"] == ("Boolean", "input", "discrete")
    assert kinds["gain_mode"] == ("Integer", "input", "discrete")


def test_an_unknown_model_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown test FMU"):
        build_c_fmu("nope", tmp_path)


def test_a_compiler_error_carries_gccs_message(tmp_path, monkeypatch):
    import c_fmus

    sources = tmp_path / "src"
    sources.mkdir()
    (sources / "lag.xml").write_text((c_fmus.SOURCES / "lag.xml").read_text())
    (sources / "lag.c").write_text("this is not C\n")
    monkeypatch.setattr(c_fmus, "SOURCES", sources)
    with pytest.raises(CFmuBuildError, match="(?s)gcc failed.*error"):
        build_c_fmu("lag", tmp_path / "out")
    assert not (tmp_path / "out" / "lag.fmu").exists()


# ---- bouncing_ball -------------------------------------------------------------------------------------------------


def bounce_times(n: int, h0: float = 1.0, v_min: float = 0.1) -> list[float]:
    """The exact times of the first n bounces (fewer when the ball comes to rest)."""
    t, v, times = math.sqrt(2 * h0 / G), math.sqrt(2 * G * h0), []
    for _ in range(n):
        times.append(t)
        v *= E
        if v < v_min:
            break
        t += 2 * v / G
    return times


def events(result) -> np.ndarray:
    """The indices i where result[i] is the value just after an event (record_events: the time repeats)."""
    return np.flatnonzero(np.diff(result["time"]) == 0) + 1


@pytest.mark.parametrize("solver", SOLVERS)
def test_the_ball_bounces_in_model_exchange(c_fmus, solver):
    r = simulate_fmu(str(c_fmus["bouncing_ball"]), solver=solver, record_events=True, **ME_RUN)
    h, v, bounces = r["h"], r["v"], r["bounces"]
    # before an event the ball may be below the floor by one step's fall (Euler) or the root's tolerance (CVode)
    assert h.min() >= -0.01 * np.abs(v).max() - 1e-9
    after = events(r)
    bounced = after[np.diff(bounces)[after - 1] == 1]
    assert len(bounced) == bounces[-1] >= 8
    for i in bounced:
        assert v[i - 1] < 0 and h[i] == 0.0
        if r["contact"][i]:  # the bounce slower than v_min: at rest
            assert v[i] == 0.0 and -E * v[i - 1] < 0.1
        else:
            assert v[i] == pytest.approx(-E * v[i - 1]) and v[i] >= 0.1
    # away from the events the recorded height is never below the floor
    assert np.all(np.delete(h, bounced - 1) >= 0.0)
    assert np.all(np.diff(bounces) >= 0)
    if solver == "CVode":
        expected = bounce_times(30)
        assert r["time"][bounced[0]] == pytest.approx(expected[0], abs=1e-5)
        assert list(r["time"][bounced]) == pytest.approx(expected, abs=2e-3)  # CVode's errors add up
        assert bounces[-1] == len(expected) == 11  # the 11th bounce is slower than v_min = 0.1
        rest = np.argmax(r["contact"])
        assert r["contact"][-1] and r["time"][rest] == r["time"][bounced[-1]]
        assert np.all(r["h"][rest:] == 0.0) and np.all(r["v"][rest:] == 0.0)
    else:
        # forward Euler gains g*dt per bounce: the ball keeps bouncing at about 0.36 m/s
        assert not r["contact"].any()


def test_the_ball_comes_to_rest_under_euler_with_a_larger_v_min(c_fmus):
    r = simulate_fmu(str(c_fmus["bouncing_ball"]), solver="Euler", start_values={"v_min": 0.5}, **ME_RUN)
    assert r["contact"][-1] and r["h"][-1] == 0.0 and r["v"][-1] == 0.0
    assert r["bounces"][-1] == 9


def test_the_ball_bounces_in_co_simulation(c_fmus):
    r = simulate_fmu(str(c_fmus["bouncing_ball"]), fmi_type="CoSimulation", output_interval=0.01, stop_time=STOP)
    assert r["h"].min() >= 0.0
    changed = np.flatnonzero(np.diff(r["bounces"])) + 1
    assert len(changed) == r["bounces"][-1] == 12
    # forward Euler with 1 ms sub-steps: the first bounce within a step of the exact time, the later ones close
    assert r["time"][changed[0]] == pytest.approx(bounce_times(1)[0], abs=0.011)
    assert list(r["time"][changed[:5]]) == pytest.approx(bounce_times(5), abs=0.05)
    assert r["contact"][-1] and r["h"][-1] == 0.0 and r["v"][-1] == 0.0


def test_the_ball_in_co_simulation_takes_any_step_size(c_fmus, tmp_path):
    """Steps below, at and above the 1 ms sub-step, in one run: the ball ends as in a run of equal steps."""
    path = c_fmus["bouncing_ball"]
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(path), str(tmp_path / "ball")),
        modelIdentifier="bouncing_ball",
        instanceName="ball",
    )
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        t, steps = 0.0, [0.0004, 0.001, 0.0137, 0.05, 0.0003, 0.1] * 20  # 3.3 s
        lowest = 0.0
        for h in steps:
            fmu.doStep(t, h)
            t += h
            lowest = min(lowest, fmu.getReal([vr["h"]])[0])
        assert lowest == 0.0 and fmu.getBoolean([vr["contact"]]) == [True]
        assert fmu.getInteger([vr["bounces"]])[0] in (11, 12, 13)  # 12 with steps of 10 ms
        with pytest.raises(FMICallException):
            fmu.doStep(t + 1.0, 0.01)  # not the FMU's time
        fmu.terminate()
    finally:
        fmu.freeInstance()


# ---- clock ---------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("period, start", [(0.25, 0.0), (0.1, 0.0), (0.25, 1.0)])
def test_the_clock_counts_its_time_events(c_fmus, solver, period, start):
    run = dict(ME_RUN, start_time=start, stop_time=start + STOP)
    r = simulate_fmu(str(c_fmus["clock"]), solver=solver, start_values={"period": period}, record_events=False, **run)
    expected = np.floor((r["time"] - start) / period + 1e-9).astype(int)
    assert np.array_equal(r["ticks"], expected)
    assert r["ticks"][-1] == round(STOP / period)
    assert np.array_equal(r["phase"], 1 + r["ticks"] % 2)  # low (1) first
    assert np.array_equal(r["level"], r["ticks"].astype(float))


def test_the_clock_events_are_recorded_once_each(c_fmus):
    r = simulate_fmu(str(c_fmus["clock"]), solver="Euler", record_events=True, **ME_RUN)
    after = events(r)
    assert list(r["time"][after]) == pytest.approx([0.25 * k for k in range(1, 13)])
    assert list(r["ticks"][after - 1]) == list(range(12)) and list(r["ticks"][after]) == list(range(1, 13))


def test_the_clock_announces_its_next_event_and_catches_up_when_late(c_fmus, tmp_path):
    path = c_fmus["clock"]
    md = read_model_description(str(path))
    fmu = FMU2Model(
        guid=md.guid,
        unzipDirectory=extract(str(path), str(tmp_path / "clock")),
        modelIdentifier="clock",
        instanceName="clock",
    )
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.5)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        assert fmu.newDiscreteStates() == (False, False, False, False, True, 0.75)
        fmu.enterContinuousTimeMode()
        fmu.setTime(1.3)  # three periods late: one tick per call, the last call says it is done
        fmu.enterEventMode()
        infos = [fmu.newDiscreteStates() for _ in range(3)]
        assert [i[0] for i in infos] == [True, True, False] and infos[-1][4:] == (True, 1.5)
        assert fmu.getInteger([1, 2]) == [3, 2] and fmu.getReal([3]) == [3.0]
        fmu.enterContinuousTimeMode()
        assert fmu.completedIntegratorStep() == (False, False)
        fmu.terminate()
    finally:
        fmu.freeInstance()


# ---- lag -----------------------------------------------------------------------------------------------------------


def lag_input() -> np.ndarray:
    """u = 1 from the start, hold from 0.1 s to 0.3 s, gain_mode 2 from 2 s, u stepping to 0 at 2.5 s."""
    rows = [
        (0.0, 1.0, False, 1),
        (0.1, 1.0, True, 1),
        (0.3, 1.0, False, 1),
        (2.0, 1.0, False, 2),
        (2.5, 1.0, False, 2),
        (2.5, 0.0, False, 2),
        (3.0, 0.0, False, 2),
    ]
    return np.array(rows, dtype=[("time", float), ("u", float), ("hold", np.bool_), ("gain_mode", np.int32)])


def lag_exact(t: np.ndarray, T: float = 0.1) -> np.ndarray:
    x_held = 1 - math.exp(-0.1 / T)
    x = np.where(t < 0.1, 1 - np.exp(-t / T), np.where(t < 0.3, x_held, 1 - (1 - x_held) * np.exp(-(t - 0.3) / T)))
    x25 = 1 - (1 - x_held) * math.exp(-2.2 / T)
    x = np.where(t < 2.5, x, x25 * np.exp(-(t - 2.5) / T))
    return x * np.where(t < 2.0, 1, 2)


@pytest.mark.parametrize("solver, tolerance", [("Euler", 0.05), ("CVode", 1e-3)])
def test_the_lag_follows_its_inputs(c_fmus, solver, tolerance):
    r = simulate_fmu(str(c_fmus["lag"]), solver=solver, input=lag_input(), record_events=False, **ME_RUN)
    t, y = r["time"], r["y"]
    assert np.abs(y - lag_exact(t)).max() < tolerance
    held = (t >= 0.1 + 1e-9) & (t <= 0.3 - 1e-9)
    assert np.ptp(y[held]) == 0.0  # frozen while hold
    assert y[t.searchsorted(2.0)] == pytest.approx(2 * y[t.searchsorted(2.0) - 1], rel=0.01)  # gain_mode 2
    # no feedthrough: the step of u at 2.5 s does not move y at once
    r = simulate_fmu(str(c_fmus["lag"]), solver=solver, input=lag_input(), record_events=True, **ME_RUN)
    (at,) = [i for i in events(r) if r["time"][i] == pytest.approx(2.5)]
    assert r["y"][at] == r["y"][at - 1]


def test_the_lag_takes_start_values(c_fmus):
    r = simulate_fmu(
        str(c_fmus["lag"]), solver="CVode", start_values={"x": 2.0, "u": 0.5, "T": 0.5, "gain_mode": 3}, **ME_RUN
    )
    expected = 3 * (0.5 + 1.5 * np.exp(-r["time"] / 0.5))
    assert np.abs(r["y"] - expected).max() < 1e-3


# ---- the FMI 2.0 calling rules -------------------------------------------------------------------------------------


class Logged:
    """fmpy callbacks whose logger keeps the messages."""

    def __init__(self) -> None:
        self.lines: list[tuple[int, str, str]] = []
        self.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self.logger

    def _log(self, env, name, status, category, message) -> None:
        self.lines.append((status, category.decode(), message.decode()))


def model(path: Path, folder: Path, kind=FMU2Model, guid: str | None = None):
    """The FMU at ``path`` extracted into ``folder`` and loaded (not instantiated) as ``kind``."""
    md = read_model_description(str(path))
    return kind(
        guid=guid or md.guid,
        unzipDirectory=extract(str(path), str(folder)),
        modelIdentifier=md.modelExchange.modelIdentifier,
        instanceName="test",
    )


@pytest.mark.parametrize("name", C_FMUS)
def test_version_platform_and_refused_instantiations(c_fmus, tmp_path, name):
    logged = Logged()
    fmu = model(c_fmus[name], tmp_path / "a")
    assert fmu.getVersion() == "2.0" and fmu.getTypesPlatform() == "default"
    fmu.freeLibrary()
    fmu = model(c_fmus[name], tmp_path / "b", guid="{not-the-guid}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(callbacks=logged.callbacks)
    fmu.freeLibrary()
    assert any("wrong GUID" in line for _, _, line in logged.lines)
    if name != "bouncing_ball":
        fmu = model(c_fmus[name], tmp_path / "c", kind=FMU2Slave)
        with pytest.raises(Exception, match="Failed to instantiate"):
            fmu.instantiate(callbacks=logged.callbacks)
        fmu.freeLibrary()
        assert any("does not support Co-Simulation" in line for _, _, line in logged.lines)


@pytest.mark.parametrize("name", C_FMUS)
def test_unknown_references_unsupported_functions_and_wrong_modes_are_errors(c_fmus, tmp_path, name):
    logged = Logged()
    fmu = model(c_fmus[name], tmp_path / name)
    fmu.instantiate(callbacks=logged.callbacks, loggingOn=True)
    vars_ = variables(c_fmus[name])
    try:
        with pytest.raises(FMICallException):
            fmu.getReal([99])
        with pytest.raises(FMICallException):
            fmu.setInteger([99], [1])
        with pytest.raises(FMICallException):
            fmu.getString([0])
        a_real = next(v for v in vars_.values() if v.type == "Real")
        with pytest.raises(FMICallException):
            fmu.getInteger([a_real.valueReference])  # a Real's reference is not an Integer's
        with pytest.raises(FMICallException):
            fmu.getFMUstate()
        with pytest.raises(FMICallException):
            fmu.enterContinuousTimeMode()  # not in Instantiated
        with pytest.raises(FMICallException):
            fmu.setDebugLogging(True, ["noSuchCategory"])
        fmu.setDebugLogging(True, ["logEvents", "logStatusError"])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        calculated = [v for v in vars_.values() if v.initial == "calculated"]
        for v in calculated:
            with pytest.raises(FMICallException):
                fmu.setReal([v.valueReference], [1.0])
        fixed = [v for v in vars_.values() if v.variability == "fixed"]
        with pytest.raises(FMICallException):
            fmu.setReal([fixed[0].valueReference], [1.0])  # a fixed parameter after initialisation
        with pytest.raises(FMICallException):
            fmu.fmi2SetContinuousStates(fmu.component, None, 5)  # in Event Mode, and the wrong size
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        fmu.terminate()
    finally:
        fmu.freeInstance()
    errors = [message for status, category, message in logged.lines if status == 3]
    assert all(category == "logStatusError" for status, category, _ in logged.lines if status == 3)
    assert any("value reference 99" in m for m in errors) and any("not supported" in m for m in errors)
    assert any("not allowed in Instantiated" in m for m in errors)


def test_the_ball_rejects_a_restitution_out_of_range(c_fmus, tmp_path):
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode"):  # (fmpy's own extraction would stay)
        simulate_fmu(
            extract(str(c_fmus["bouncing_ball"]), str(tmp_path / "ball")),
            solver="Euler",
            start_values={"e": 1.5},
            **ME_RUN,
        )


def test_the_lag_accepts_its_inputs_in_continuous_time_mode(c_fmus, tmp_path):
    logged = Logged()
    fmu = model(c_fmus["lag"], tmp_path / "lag")
    fmu.instantiate(callbacks=logged.callbacks)
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        fmu.setTime(0.5)
        fmu.setReal([2], [3.0])  # u
        fmu.setInteger([5], [2])  # gain_mode, leniently outside Event Mode
        dx = np.zeros(1)
        fmu.getDerivatives(dx.ctypes.data_as(DOUBLES), 1)
        assert list(dx) == [30.0]  # (3 - 0)/0.1
        fmu.setBoolean([6], [True])  # hold
        fmu.getDerivatives(dx.ctypes.data_as(DOUBLES), 1)
        assert list(dx) == [0.0]
        x = np.array([0.25])
        fmu.setContinuousStates(x.ctypes.data_as(DOUBLES), 1)
        assert fmu.getReal([4]) == [0.5]  # y = x * gain_mode
        fmu.terminate()
    finally:
        fmu.freeInstance()
    assert not [line for line in logged.lines if line[0] != 0]
