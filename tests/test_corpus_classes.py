"""The classes of cases of issue 36's two outside corpora that held before and still must, as tests of our own on
small C models of the same kinds (tests/models/c) and the FMI 3.0 test FMU. The classes that failed have their own
files: FMI 2.0 messages (test_fmu_logs.py), loops by output and solved (test_loops.py), any variable recorded
(test_recordable.py), FMI 3.0 Model Exchange (test_fmi3_me.py), start values (test_start_values.py), FMI 3.0's log
and getters in Instantiated (test_fmi3_letter.py).

- a stiff chemical system (Robertson's) integrated with CVode, alone: fmpy's trace bit for bit, its mass kept;
- a relay that chatters, 2.5 state events in each communication step: fmpy's trace bit for bit, CVode and Euler;
- time events closer than a communication step, off its grid: each one ticks, as fmpy's;
- FMI 3.0 arrays sized by a structural parameter: its start value sizes them, and it cannot be set.
"""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from orchestrator.core.master import Master, SetupError, System
from orchestrator.scenario import Connection, Integration, Signal


def _alone(path, names, step, stop, method="cvode", parameters=None) -> System:
    return System(
        fmus={"m": path},
        connections=(),
        step=step,
        stop=stop,
        record=tuple(Signal("m", n) for n in names),
        integration={"m": Integration(method)},
        parameters={"m": parameters or {}},
    )


def _same_as_fmpy(result, path, names, step, stop, solver="CVode", **extra) -> None:
    reference = simulate_fmu(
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
    np.testing.assert_array_equal(result.time, reference["time"])
    for name in names:
        np.testing.assert_array_equal(result.column(f"m.{name}"), reference[name].astype(float), err_msg=name)


def test_a_stiff_chemical_system_with_cvode_is_fmpys_and_keeps_its_mass(c_fmus):
    names = ("y1", "y2", "y3", "total")
    result = Master(_alone(c_fmus["robertson"], names, 0.01, 1.0)).run()
    assert result.complete, result.fault
    _same_as_fmpy(result, c_fmus["robertson"], names, 0.01, 1.0)
    assert np.abs(result.column("m.total") - 1.0).max() < 1e-12
    assert 0.96 < result.column("m.y1")[-1] < 0.97 and result.column("m.y2").max() < 4e-5  # y2's fast transient


@pytest.mark.parametrize("method, solver", [("cvode", "CVode"), ("euler", "Euler")])
def test_a_relay_that_switches_two_and_a_half_times_a_step_is_fmpys(c_fmus, method, solver):
    names, step, stop = ("x", "r", "switches"), 1e-3, 0.02
    result = Master(_alone(c_fmus["relay"], names, step, stop, method)).run()
    assert result.complete, result.fault
    _same_as_fmpy(result, c_fmus["relay"], names, step, stop, solver)
    if method == "cvode":  # every switch found: (t - eps)/(2 eps) + 1 of them by t, the band kept
        assert result.column("m.switches")[-1] == 50 and np.abs(result.column("m.x")).max() <= 2e-4 * (1 + 1e-9)


def test_time_events_closer_than_a_step_and_off_its_grid_each_tick(c_fmus):
    period, step, stop = 3.3e-7, 1e-5, 2e-4
    result = Master(_alone(c_fmus["clock"], ("ticks",), step, stop, parameters={"period": period})).run()
    assert result.complete, result.fault
    np.testing.assert_array_equal(result.column("m.ticks"), np.floor(result.time / period + 1e-9))
    _same_as_fmpy(result, c_fmus["clock"], ("ticks",), step, stop, start_values={"period": period})


def _sized_by_a_structural_parameter(array3, folder):
    """The FMI 3.0 test FMU with u and y sized by a structural parameter n (start 3), not by a number."""
    with zipfile.ZipFile(array3) as source:
        items = [(info, source.read(info)) for info in source.infolist()]
    description = next(data for info, data in items if info.filename == "modelDescription.xml").decode()
    description = description.replace('<Dimension start="3"/>', '<Dimension valueReference="99"/>')
    first = description.index("<Float64")
    description = (
        description[:first] + '<UInt64 name="n" valueReference="99" causality="structuralParameter" '
        'variability="fixed" start="3"/>\n' + description[first:]
    )
    path = folder / "sized.fmu"
    with zipfile.ZipFile(path, "w") as out:
        for info, data in items:
            out.writestr(info, description.encode() if info.filename == "modelDescription.xml" else data)
    return path


def test_fmi3_arrays_sized_by_a_structural_parameter_take_its_start_value(fmi3_fmus, tmp_path):
    sized = _sized_by_a_structural_parameter(fmi3_fmus["array3"], tmp_path)
    system = System(
        fmus={"a": sized, "b": fmi3_fmus["array3"]},
        connections=(Connection.from_text("a.y -> b.u"),),
        parameters={"a": {"u": [1.0, 2.0, 3.0]}},
        step=0.01,
        stop=0.05,
        record=(Signal("b", "y"),),
    )
    result = Master(system).run()
    assert result.complete, result.fault
    assert result.names == ["b.y[1]", "b.y[2]", "b.y[3]"]
    np.testing.assert_array_equal(result.values[-1], [4.0, 8.0, 12.0])  # k·(k·u), a step behind: a's y at its start
    with pytest.raises(SetupError, match=r"'n' is a structuralParameter, it cannot be set"):
        Master(System(fmus={"a": sized}, connections=(), parameters={"a": {"n": 4}}))
