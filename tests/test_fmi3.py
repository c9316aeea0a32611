"""The master with FMI 3.0 co-simulation FMUs of a user's own, alone and beside FMI 2.0 ones: arrays as their
elements or whole, the FMI 3.0 types, what is refused, faults."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.core.master import Master, System
from orchestrator.errors import SetupError
from orchestrator.scenario import Connection, Signal

H = 0.01


_connection = Connection.from_text


def _signal(text: str) -> Signal:
    return Signal(*text.split(".", 1))


def _system(
    fmus: dict, connections: list[str], record: list[str], parameters: dict | None = None, steps: int = 10, **extra
) -> System:
    return System(
        fmus=fmus,
        connections=tuple(map(_connection, connections)),
        parameters=parameters or {},
        step=H,
        stop=steps * H,
        record=tuple(map(_signal, record)),
        **extra,
    )


def _problems(system: System) -> list[str]:
    with pytest.raises(SetupError) as refused:
        Master(system)
    return refused.value.problems


def test_fmi3_arrays_run_whole_and_by_element_beside_fmi2(fmi3_fmus, test_fmus):
    """a (FMI 3.0) feeds its whole array y to b's u; b's y[1] feeds an FMI 2.0 gain; a's Int32 count feeds b's Int32
    offset; a's u is given as a list (its elements' start values). Every value is the test FMU's rule."""
    system = _system(
        {"a": fmi3_fmus["array3"], "b": fmi3_fmus["array3"], "g": test_fmus["gain"]},
        ["a.y -> b.u", "b.y[1] -> g.u", "a.count -> b.offset"],
        ["a.y", "b.y", "g.y", "a.count", "a.big", "b.total", "b.positive"],
        {"a": {"u": [1.0, 0.0, 3.0]}, "g": {"k": 3.0}},
    )
    result = Master(system).run()
    assert result.complete, result.fault
    assert [name for name in result.names if name.startswith(("a.y", "b.y"))] == [
        "a.y[1]",
        "a.y[2]",
        "a.y[3]",
        "b.y[1]",
        "b.y[2]",
        "b.y[3]",
    ]
    a_y = np.column_stack([result.column(f"a.y[{i}]") for i in (1, 2, 3)])
    b_y = np.column_stack([result.column(f"b.y[{i}]") for i in (1, 2, 3)])
    np.testing.assert_array_equal(a_y, np.tile([2.0, 0.0, 6.0], (len(a_y), 1)))  # k·u from the start
    np.testing.assert_array_equal(b_y[1:], 2.0 * a_y[:-1])  # after each step: k·u of the inputs it was given
    np.testing.assert_array_equal(result.column("g.y"), 3.0 * b_y[:, 0])  # the FMI 2.0 gain, no delay
    count = result.column("a.count")
    np.testing.assert_array_equal(count, np.arange(len(count)))
    np.testing.assert_array_equal(result.column("a.big"), 5_000_000_000 + count)  # an Int64 beyond 32 bits
    total = np.cumsum([0.0] + [H * (b_y[n].sum() + count[n]) for n in range(len(count) - 1)])
    np.testing.assert_allclose(result.column("b.total"), total, rtol=1e-12)
    np.testing.assert_array_equal(result.column("b.positive"), total > 0)


def test_an_array_connection_checks_the_sizes(fmi3_fmus, test_fmus):
    system = _system({"a": fmi3_fmus["array3"], "g": test_fmus["gain"]}, ["a.y -> g.u"], [])
    assert _problems(system) == ["connections[1] 'a.y -> g.u': a.y has 3 elements but g.u has 1"]


def test_an_integer_feeds_an_integer_only_where_its_values_fit(fmi3_fmus, typed_fmus):
    fmus = {"a": fmi3_fmus["array3"], "gate": typed_fmus["gate"]}
    assert Master(_system(fmus, ["a.count -> gate.mode"], ["gate.mode_seen"])).run().complete  # Int32 → Integer
    assert _problems(_system(fmus, ["a.big -> gate.mode"], [])) == [
        "connections[1] 'a.big -> gate.mode': a.big is Int64 but gate.mode is Integer: Int64's values do not all fit "
        "an FMI 2.0 Integer"
    ]


def test_a_parameter_of_an_fmi3_integer_is_checked_against_its_type(fmi3_fmus):
    system = _system({"a": fmi3_fmus["array3"]}, [], ["a.count"], {"a": {"offset": 2**40}})
    assert _problems(system) == [
        f"parameters of 'a': offset: 'offset' is an FMI Int32, from {-(2**31)} to {2**31 - 1}, not {2**40}"
    ]


def test_a_failing_fmi3_step_ends_the_run_naming_the_fmu_and_the_time(fmi3_fmus):
    system = _system({"a": fmi3_fmus["array3"]}, [], ["a.count"], {"a": {"fail_at": 4.5 * H}})
    result = Master(system).run()
    assert not result.complete
    assert result.fault.instance == "a" and result.fault.time == pytest.approx(5 * H)
    assert "doStep returned Discard" in str(result.fault) and "fails at t = 0.05 s, as asked" in str(result.fault)
    np.testing.assert_array_equal(result.column("a.count"), np.arange(6))  # the records up to the fault kept


def test_model_exchange_of_an_fmi3_fmu_without_it_is_refused_in_one_line(fmi3_fmus):
    """FMI 3.0 Model Exchange runs (tests/test_fmi3_me.py); this FMU has no Model Exchange interface."""
    system = _system({"a": fmi3_fmus["array3"]}, [], [], run_as={"a": "model-exchange"})
    assert _problems(system) == [
        "fmus.a.run_as: PhriTestArray3.fmu has no model exchange interface (co-simulation only)"
    ]


def test_a_scenario_runs_an_fmi3_fmu_from_the_command_line_and_the_export_refuses_it(fmi3_fmus, tmp_path):
    """A whole array recorded is its elements' columns; meta.json names the FMI version; the SSP export, which writes
    packages of FMI 2.0 FMUs, refuses the FMU in one line (exit 2)."""
    import json
    import subprocess
    import sys

    scenario = tmp_path / "fmi3.yaml"
    scenario.write_text(
        f"name: fmi3\nstep: 0.01\nstop: 0.05\nfmus:\n  a: {{path: {fmi3_fmus['array3']}, "
        f"parameters: {{u: [1.0, 0.0, 3.0], offset: 1}}}}\nconnections: []\nrecord: [a.y, a.total]\n"
    )
    run = [sys.executable, "-m", "orchestrator"]
    done = subprocess.run(
        [*run, str(scenario), "--out", str(tmp_path / "out"), "--quiet"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    lines = (tmp_path / "out" / "run.csv").read_text().splitlines()
    assert lines[0] == "time,a.y[1],a.y[2],a.y[3],a.total" and lines[1] == "0.0,2.0,0.0,6.0,0.0"
    meta = json.loads((tmp_path / "out" / "run.meta.json").read_text())
    assert meta["fmus"]["a"]["fmi_version"] == "3.0"
    exported = subprocess.run(
        [*run, "export-ssp", str(scenario), "--out", str(tmp_path / "ssp"), "--quiet"], capture_output=True, text=True
    )
    assert exported.returncode == 2 and exported.stderr.count("\n") == 1
    assert "fmus.a: an FMI 3.0 FMU; the export writes packages of FMI 2.0 FMUs" in exported.stderr
    assert "libcosim cannot load an FMI 3.0 FMU; Ecos reads an array as one value" in exported.stderr


def test_a_whole_fmi2_vector_connects_and_records_as_its_elements(fmu_paths):
    """The same rule for an FMI 2.0 FMU's structured names: arm.x stands for arm.x[1] and arm.x[2]."""
    from orchestrator.core.values import elements

    system = _system(
        {"arm": fmu_paths["arm"], "human": fmu_paths["human"]},
        ["arm.x -> human.x", "arm.x_dot -> human.x_dot", "human.f -> arm.f"],
        ["arm.x"],
    )
    master = Master(system)
    assert [c.target.variable for c in master.system.connections][:2] == ["x[1]", "x[2]"]
    assert [str(s) for s in master.system.record] == ["arm.x[1]", "arm.x[2]"]
    ports = master.instances["arm"].ports
    assert elements(ports, "q") == ["q[1]", "q[2]"] and elements(ports, "x[1]") == ["x[1]"]
    assert elements(ports, "no") == []
    assert Master(system).run().complete


def test_a_list_of_the_wrong_length_for_an_array_is_one_line(fmi3_fmus):
    system = _system({"a": fmi3_fmus["array3"]}, [], [], {"a": {"u": [1.0, 2.0]}})
    assert _problems(system) == ["parameters of 'a': u: has 3 elements (u[1] … u[3]), the list 2 values"]


def test_an_input_array_connected_in_part_keeps_the_start_values_given_for_the_rest(fmi3_fmus, test_fmus):
    system = _system(
        {"g": test_fmus["gain"], "a": fmi3_fmus["array3"]},
        ["g.y -> a.u[2]"],
        ["a.y"],
        {"a": {"u": [1.0, 0.0, 3.0]}, "g": {"k": 0.0}},
    )
    result = Master(system).run()
    assert result.complete, result.fault
    np.testing.assert_array_equal(result.column("a.y[1]"), 2.0)  # u[1] = 1 and u[3] = 3 as given, u[2] = g.y = 0
    np.testing.assert_array_equal(result.column("a.y[2]"), 0.0)
    np.testing.assert_array_equal(result.column("a.y[3]"), 6.0)


def test_a_wrong_whole_connection_is_one_line_with_the_scenario_s_own_index(fmu_paths):
    fmus = {"arm": fmu_paths["arm"], "human": fmu_paths["human"]}
    assert _problems(_system(fmus, ["arm.x -> human.x", "arm.x_dot -> human.x_dot", "human.f -> arm.fx"], [])) == [
        "connections[3] 'human.f -> arm.fx': FMU 'arm' has no variable 'fx' (did you mean 'x'?)"
    ]
    assert _problems(_system(fmus, ["arm.x -> human.f"], [])) == [
        "connections[1] 'arm.x -> human.f': human.f[1] is an output, not an input"
    ]
    assert _problems(_system(fmus, ["arm.x -> human.xx"], [])) == [
        "connections[1] 'arm.x -> human.xx': FMU 'human' has no variable 'xx' (did you mean 'x'?)"
    ]


def test_an_array_s_value_is_a_list_of_its_shape(fmi3_fmus):
    fmus = {"a": fmi3_fmus["array3"]}
    assert _problems(_system(fmus, [], [], {"a": {"u": 5.0}})) == [
        "parameters of 'a': u: is an array of 3 (u[1] … u[3]): give a list"
    ]
    assert _problems(_system(fmus, [], [], {"a": {"u": [[1.0], [2.0, 3.0]]}})) == [
        "parameters of 'a': u: is 3; the nested list is not (give it row by row, or flat)"
    ]


def test_the_fmi3_example_of_the_scenarios_readme_runs(fmi3_fmus, test_fmus, tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    text = (Path(__file__).parent.parent / "scenarios" / "README.md").read_text()
    start = text.index("```yaml fmi3") + len("```yaml fmi3")
    example = text[start : text.index("```", start)]
    example = example.replace("PhriTestArray3.fmu", str(fmi3_fmus["array3"])).replace(
        "PhriTestGain.fmu", str(test_fmus["gain"])
    )
    (tmp_path / "arrays.yaml").write_text(example)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "orchestrator",
            str(tmp_path / "arrays.yaml"),
            "--out",
            str(tmp_path / "out"),
            "--quiet",
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    header, *rows = (tmp_path / "out" / "run.csv").read_text().splitlines()
    assert header == "time,a.y[1],a.y[2],a.y[3],b.y[1],b.y[2],b.y[3],g.y,b.total,a.big"
    last = rows[-1].split(",")
    assert last[1:7] == ["2.0", "0.0", "6.0", "1.0", "0.0", "3.0"] and last[7] == "9.0"  # b.y = 0.5 a.y; g.y = 3 b.y[3]
    assert last[9] == "5000000050"


#: run in a fresh process: the FMU through the master, then the words of the library's static PyState pointer
_PYSTATE_PROBE = """
import ctypes, subprocess, sys
from orchestrator.core.fmi.archive import extraction, keep_extractions
from orchestrator.core.master import Master, System
keep_extractions()  # the library's file stays where the master loaded it from, for nm
path = sys.argv[1]
assert Master(System(fmus={"a": path, "b": path}, connections=(), step=0.01, stop=0.02)).run().complete
library = f"{extraction(path)[0]}/binaries/x86_64-linux/PhriTestArray3.so"
found = {}
for line in subprocess.run(["nm", "-C", "--defined-only", library], capture_output=True, text=True).stdout.splitlines():
    address, _, name = line.split(" ", 2)
    found[name] = int(address, 16)
loaded = ctypes.CDLL(library)  # the library the master loaded: the same file, the same handle
base = ctypes.cast(loaded.finalizePythonInterpreter, ctypes.c_void_p).value - found["finalizePythonInterpreter"]
words = (ctypes.c_void_p * 2).from_address(base + found["(anonymous namespace)::pyState"])
print(words[0] or 0, words[1] or 0)
"""


def test_a_pythonfmu3_fmus_python_state_is_released_before_the_process_exits(fmi3_fmus):
    """pythonfmu3's binary releases its static PyState pointer twice at exit (its static destructor, then its
    destructor function), which corrupted the heap and aborted pytest (134) in some orders of the tests. Once the
    master has freed the instances the pointer is empty (orchestrator/core/fmi/pythonfmu_state.py), so there is nothing to
    release twice; and the process exits cleanly."""
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", _PYSTATE_PROBE, str(fmi3_fmus["array3"])], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["0", "0"]  # the shared_ptr's object and control block: none
