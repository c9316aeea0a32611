"""The master alone: Gauss-Seidel and Jacobi against analytic answers, time ticks, connection checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.core.master import Master, RunFault, SetupError, System, communication_time
from orchestrator.scenario import Connection, Signal

_connection = Connection.from_text


def _loop_system(test_fmus, algorithm, k=2.0, step=0.01, stop=1.0, **extra):
    """x' = u, u = −k x through a feedthrough gain: the exact solution is x = e^{−kt}."""
    return System(
        fmus={"integrator": test_fmus["integrator"], "gain": test_fmus["gain"]},
        connections=(_connection("integrator.x -> gain.u"), _connection("gain.y -> integrator.u")),
        parameters={"gain": {"k": -k}},
        step=step,
        stop=stop,
        algorithm=algorithm,
        record=(Signal("integrator", "x"), Signal("gain", "y")),
        **extra,
    )


def test_gauss_seidel_is_explicit_euler_on_the_loop(test_fmus):
    k, h = 2.0, 0.01
    result = Master(_loop_system(test_fmus, "gauss-seidel", k, h)).run()
    assert result.complete
    n = np.arange(len(result.time))
    np.testing.assert_allclose(result.column("integrator.x"), (1 - k * h) ** n, rtol=1e-12)
    # the gain saw x of the same instant: no delay on the feedthrough
    np.testing.assert_allclose(result.column("gain.y"), -k * result.column("integrator.x"), rtol=1e-14)
    assert abs(result.column("integrator.x")[-1] - math.exp(-k)) < 0.03 * math.exp(-k)  # O(h) from e^{−kt}


def test_jacobi_delays_each_feedthrough_by_one_step(test_fmus):
    k, h = 2.0, 0.01
    result = Master(_loop_system(test_fmus, "jacobi", k, h)).run()
    x = result.column("integrator.x")
    expected = [1.0, 1.0 - k * h]  # x_{n+1} = x_n − k h x_{n−1}, x_{−1} = x_0 (the inputs start from x_0)
    while len(expected) < len(x):
        expected.append(expected[-1] - k * h * expected[-2])
    np.testing.assert_allclose(x, expected, rtol=1e-12)
    np.testing.assert_allclose(result.column("gain.y")[1:], -k * x[:-1], rtol=1e-14)  # y_n = −k x_{n−1}
    assert abs(x[-1] - math.exp(-k)) < 0.07 * math.exp(-k)  # the delay costs accuracy: 6 % at h = 0.01


def test_the_order_comes_from_the_connection_graph(test_fmus):
    system = _loop_system(test_fmus, "gauss-seidel")
    system.fmus = {"gain": system.fmus["gain"], "integrator": system.fmus["integrator"]}  # listed the other way
    assert Master(system).order == ["integrator", "gain"]


def test_a_given_order_is_used(test_fmus):
    k, h = 2.0, 0.01
    system = _loop_system(test_fmus, "gauss-seidel", k, h, order=("gain", "integrator"))
    result = Master(system).run()
    # the gain now reads x before the integrator is visited: one step of delay, like Jacobi
    np.testing.assert_allclose(result.column("gain.y")[2:], -k * result.column("integrator.x")[1:-1], rtol=1e-12)


def test_time_is_kept_in_integer_ticks():
    step = 1e-3
    assert communication_time(0.0, step, 10**6) == 1000.0
    accumulated = 0.0
    for _ in range(10**6):
        accumulated += step
    assert accumulated != 1000.0  # what adding the step a million times would give
    assert communication_time(2.5, 0.1, 7) == 2.5 + 7 * 0.1


def test_recorded_times_are_the_communication_points(test_fmus):
    result = Master(_loop_system(test_fmus, "gauss-seidel", step=0.001, stop=0.5, record_every=10)).run()
    assert len(result.time) == 51 and result.time[-1] == 0.5
    np.testing.assert_array_equal(result.time, [communication_time(0.0, 0.001, 10 * i) for i in range(51)])


@pytest.mark.parametrize(
    "connections, message",
    [
        (["integrator.x -> gain.uu", "gain.y -> integrator.u"], "FMU 'gain' has no variable 'uu' (did you mean 'u'?)"),
        (["integrator.x -> gain.y"], "gain.y is an output, not an input"),
        (["integrator.u -> gain.u"], "integrator.u is an input, not an output"),
        (["integrator.x -> gain.u", "gain.y -> gain.u"], "gain.u already has a source"),
        (["integrator.x -> gain.k"], "gain.k is a parameter, not an input"),
        (["integrator.x -> gian.u"], "no FMU instance 'gian' (did you mean 'gain'?)"),
    ],
)
def test_bad_connections_are_refused_before_anything_runs(test_fmus, connections, message):
    system = _loop_system(test_fmus, "gauss-seidel")
    system.connections = tuple(_connection(c) for c in connections)
    with pytest.raises(SetupError) as caught:
        Master(system)
    assert any(message in problem for problem in caught.value.problems), caught.value.problems


def test_a_connection_between_incompatible_types_is_refused(test_fmus):
    system = System(
        fmus={"integrator": test_fmus["integrator"], "faulty": test_fmus["faulty"]},
        connections=(_connection("integrator.x -> faulty.count"),),
    )
    with pytest.raises(SetupError, match="integrator.x is Real but faulty.count is Integer"):
        Master(system)


def test_unconnected_inputs_are_listed(test_fmus):
    system = _loop_system(test_fmus, "gauss-seidel")
    system.connections = (_connection("integrator.x -> gain.u"),)
    system.record = (Signal("integrator", "x"),)
    assert Master(system).unconnected_inputs == ["integrator.u"]


def test_bad_parameters_are_refused(test_fmus):
    system = _loop_system(test_fmus, "gauss-seidel")
    system.parameters = {"gain": {"kk": 1.0, "y": 2.0}, "integrator": {"x0": "one"}}
    with pytest.raises(SetupError) as caught:
        Master(system)
    problems = " | ".join(caught.value.problems)
    assert "FMU 'gain' has no parameter 'kk' (did you mean 'k'?)" in problems
    assert "'y' is an output, it cannot be set" in problems
    assert "'x0' is Real, not str 'one'" in problems


def test_an_algebraic_loop_needs_an_order(test_fmus):
    system = System(
        fmus={"a": test_fmus["gain"], "b": test_fmus["gain"]},
        connections=(_connection("a.y -> b.u"), _connection("b.y -> a.u")),
    )
    with pytest.raises(SetupError, match="algebraic loop through a, b"):
        Master(system)


def test_a_nan_on_a_connection_stops_the_run_and_keeps_the_records(test_fmus):
    # u = +1000 x: x grows by 1001 each step, and the gain's output overflows first
    system = _loop_system(test_fmus, "gauss-seidel", k=-1e3, step=1.0, stop=200.0)
    result = Master(system).run()
    assert not result.complete
    assert isinstance(result.fault, RunFault)
    assert str(result.fault).startswith("FMU 'gain' at t = 102 s: output y is inf")
    assert 0 < len(result.time) < 201 and np.all(np.isfinite(result.values))


@pytest.mark.parametrize(
    "kind, message",
    [
        (
            "exception",
            "doStep returned Discard: PhriTestFaulty 'faulty': error in the step from t = 0.3 s: "
            "RuntimeError: injected fault at t = 0.31 s",
        ),
        ("nan", "output y is nan"),
    ],
)
def test_an_injected_fault_names_the_fmu_the_time_and_the_cause(test_fmus, kind, message):
    system = System(
        fmus={"integrator": test_fmus["integrator"], "faulty": test_fmus["faulty"]},
        connections=(_connection("integrator.x -> faulty.u"), _connection("faulty.y -> integrator.u")),
        parameters={"faulty": {"fail_at": 0.305, "fault_kind": kind}},
        step=0.01,
        stop=1.0,
        record=(Signal("integrator", "x"),),
    )
    result = Master(system).run()
    assert not result.complete
    assert result.fault.instance == "faulty"
    assert message in str(result.fault), str(result.fault)
    # the records up to the fault are kept: the step to 0.31 s failed, or gave the NaN detected at 0.31 s
    assert "at t = 0.3 s" in str(result.fault) if kind == "exception" else "at t = 0.31 s" in str(result.fault)
    assert result.time[-1] == pytest.approx(0.3) and np.all(np.isfinite(result.values))


def test_a_stop_request_ends_the_run_after_the_step(test_fmus):
    calls = []

    def stop():
        calls.append(1)
        return "stopped by SIGTERM" if len(calls) == 5 else None

    result = Master(_loop_system(test_fmus, "gauss-seidel")).run(should_stop=stop)
    assert not result.complete and str(result.fault) == "the run stopped at t = 0.04 s: stopped by SIGTERM"
    assert len(result.time) == 5


@pytest.mark.parametrize("marker, keeps_gil", [("phri_fmu.cfg", True), ("slavemodule.txt", True), (None, False)])
def test_only_fmus_that_run_python_are_called_holding_the_gil(tmp_path, marker, keeps_gil):
    """An FMU whose model is Python (this project's loader, pythonfmu's binary) is called through ctypes.PyDLL, which
    keeps the GIL; any other FMU through CDLL, which releases it, as its own threads may call back into Python."""
    import ctypes
    from types import SimpleNamespace

    from orchestrator.core.fmi.calls import library as _library

    (tmp_path / "resources").mkdir()
    if marker:
        (tmp_path / "resources" / marker).write_text("x")
    process = ctypes.CDLL(None)  # any loaded library will do: only the handle is used
    slave = SimpleNamespace(_functions={"fmi2DoStep": None}, dll=process, unzipDirectory=str(tmp_path))
    library = _library(slave, "fmi2DoStep")
    assert isinstance(library, ctypes.PyDLL) is keeps_gil and isinstance(library, ctypes.CDLL)
    assert _library(slave, "fmi2GetReal") is None  # not in fmpy's table: the caller falls back to fmpy's wrapper


def test_the_bench_s_floor_loops_make_the_master_s_exchange(test_fmus):
    """The floors the bench reports (orchestrator/devtools/floor.py), the models alone and their arithmetic alone, drive the
    FMUs' Python models with the master's Gauss-Seidel exchange: the same values at the last communication point."""
    from orchestrator.devtools.floor import models_alone

    system = _loop_system(test_fmus, "gauss-seidel", step=0.01, stop=0.5)
    floor = models_alone(system, 50)
    assert floor["us_per_step"] > 0 and floor["arithmetic_us_per_step"] > 0
    result = Master(system).run()
    for loop in ("last_outputs", "last_outputs_arithmetic"):
        assert floor[loop]["integrator"]["x"] == result.column("integrator.x")[-2], loop
        assert floor[loop]["gain"]["y"] == result.column("gain.y")[-2], loop
