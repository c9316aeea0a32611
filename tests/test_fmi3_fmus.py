"""The components as FMI 3.0 co-simulation FMUs (python -m fmus build --fmi 3): the same numbers as the FMI 2.0 FMUs,
fmpy's validator and simulate_fmu, a plain C FMI 3.0 host in a clean environment (tests/host/fmi3_host.c: two FMUs
and two instances in one process, a reload, 20 runs in 20, valgrind), and the FMI 3.0 contract: which call in which
state, bad arguments, arrays' sizes, what the model description rules out.

The expected answers of the state table are written here from the standard (FMI 3.0.1, section 4.3, co-simulation,
for the states these FMUs have), not from the FMUs' loader."""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from c_hosts import compile_host, unpack
from short_runs import SCENARIOS, metrics_of, run_shortened
from test_portable_fmus import CASES, STEPS, Fmu, H, _inputs, fmpy_run, run_host

#: every function of the FMI 3.0 API (fmi3Functions.h): a host may look up any
FMI3_FUNCTIONS = (
    "fmi3GetVersion fmi3SetDebugLogging fmi3InstantiateModelExchange fmi3InstantiateCoSimulation "
    "fmi3InstantiateScheduledExecution fmi3FreeInstance fmi3EnterInitializationMode fmi3ExitInitializationMode "
    "fmi3EnterEventMode fmi3Terminate fmi3Reset fmi3GetFloat32 fmi3GetFloat64 fmi3GetInt8 fmi3GetUInt8 fmi3GetInt16 "
    "fmi3GetUInt16 fmi3GetInt32 fmi3GetUInt32 fmi3GetInt64 fmi3GetUInt64 fmi3GetBoolean fmi3GetString fmi3GetBinary "
    "fmi3GetClock fmi3SetFloat32 fmi3SetFloat64 fmi3SetInt8 fmi3SetUInt8 fmi3SetInt16 fmi3SetUInt16 fmi3SetInt32 "
    "fmi3SetUInt32 fmi3SetInt64 fmi3SetUInt64 fmi3SetBoolean fmi3SetString fmi3SetBinary fmi3SetClock "
    "fmi3GetNumberOfVariableDependencies fmi3GetVariableDependencies fmi3GetFMUState fmi3SetFMUState "
    "fmi3FreeFMUState fmi3SerializedFMUStateSize fmi3SerializeFMUState fmi3DeserializeFMUState "
    "fmi3GetDirectionalDerivative fmi3GetAdjointDerivative fmi3EnterConfigurationMode fmi3ExitConfigurationMode "
    "fmi3GetIntervalDecimal fmi3GetIntervalFraction fmi3GetShiftDecimal fmi3GetShiftFraction fmi3SetIntervalDecimal "
    "fmi3SetIntervalFraction fmi3SetShiftDecimal fmi3SetShiftFraction fmi3EvaluateDiscreteStates "
    "fmi3UpdateDiscreteStates fmi3EnterContinuousTimeMode fmi3CompletedIntegratorStep fmi3SetTime "
    "fmi3SetContinuousStates fmi3GetContinuousStateDerivatives fmi3GetEventIndicators fmi3GetContinuousStates "
    "fmi3GetNominalsOfContinuousStates fmi3GetNumberOfEventIndicators fmi3GetNumberOfContinuousStates "
    "fmi3EnterStepMode fmi3GetOutputDerivatives fmi3DoStep fmi3ActivateModelPartition"
).split()


@pytest.fixture(scope="session")
def unpacked3(fmu3_paths, tmp_path_factory) -> dict[str, Path]:
    return unpack(fmu3_paths, tmp_path_factory.mktemp("unpacked3"))


@pytest.fixture(scope="session")
def unpacked2(fmu_paths, tmp_path_factory) -> dict[str, Path]:
    return unpack(fmu_paths, tmp_path_factory.mktemp("unpacked2"))


@pytest.fixture(scope="session")
def c_host3(tmp_path_factory) -> Path:
    """The C host of tests/host/fmi3_host.c."""
    return compile_host("fmi3_host", tmp_path_factory.mktemp("host3"))


class Fmu3:
    """An extracted FMI 3.0 FMU: its folder and model description, variables by name, and its elements' names in the
    FMI 2.0 FMU (``x`` of 2 elements is ``x[1]``, ``x[2]`` there)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.md = read_model_description(str(self.folder / "modelDescription.xml"))
        self.identifier = self.md.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in self.md.modelVariables}

    def size(self, name: str) -> int:
        return (
            int(np.prod([int(d.start) for d in self.variables[name].dimensions]))
            if self.variables[name].dimensions
            else 1
        )

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def outputs(self) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Float64"]

    def element_names(self, name: str) -> list[str]:
        return [name] if not self.variables[name].dimensions else [f"{name}[{i + 1}]" for i in range(self.size(name))]


def _arrays(fmu: Fmu3, element_values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Inputs given per element (``x[1]``: a column) as arrays (``x``: rows of its elements)."""
    arrays: dict[str, list] = {}
    for name, column in element_values.items():
        base = name.split("[")[0]
        arrays.setdefault(base, []).append(column)
    return {base: np.column_stack(columns) for base, columns in arrays.items()}


def fmpy3_run(fmu: Fmu3, parameters: dict, inputs: dict[str, np.ndarray]) -> np.ndarray:
    """fmpy_run of test_portable_fmus for the FMI 3.0 FMU: the outputs' elements, in the 2.0 FMU's order."""
    slave = FMU3Slave(
        guid=fmu.md.guid, unzipDirectory=str(fmu.folder), modelIdentifier=fmu.identifier, instanceName="i"
    )
    slave.instantiate(loggingOn=True)
    slave.enterInitializationMode(startTime=0.0, stopTime=1.0)
    for name, value in parameters.items():
        setter = {
            "Float64": slave.setFloat64,
            "Int32": slave.setInt32,
            "Boolean": slave.setBoolean,
            "String": slave.setString,
        }[fmu.variables[name].type]
        setter([fmu.vr(name)], [value])
    slave.exitInitializationMode()
    arrays = _arrays(fmu, inputs)
    in_vr = [fmu.vr(n) for n in arrays]
    out_vr = [fmu.vr(n) for n in fmu.outputs()]
    rows = np.column_stack(list(arrays.values()))
    records = []
    for n, row in enumerate(rows):
        slave.setFloat64(in_vr, list(row))
        records.append(slave.getFloat64(out_vr, nValues=sum(fmu.size(n) for n in fmu.outputs())))
        if n < len(rows) - 1:
            slave.doStep(currentCommunicationPoint=n * H, communicationStepSize=H)
    slave.terminate()
    slave.freeInstance()
    return np.array(records)


def _parameters(name: str, network_file: Path) -> dict:
    component, parameters = CASES[name]
    if component == "estimator":
        parameters = {**parameters, "network_file": str(network_file)}
    return parameters


@pytest.mark.parametrize("case", list(CASES))
def test_each_fmi3_fmu_gives_the_fmi2_fmus_numbers_bit_for_bit(case, unpacked2, unpacked3, network_file):
    name = CASES[case][0]
    parameters = _parameters(case, network_file)
    fmu2, fmu3 = Fmu(unpacked2[name]), Fmu3(unpacked3[name])
    assert [e for n in fmu3.outputs() for e in fmu3.element_names(n)] == fmu2.outputs()
    inputs = _inputs(name)
    np.testing.assert_array_equal(fmpy3_run(fmu3, parameters, inputs), fmpy_run(fmu2, parameters, inputs))


def _set_lines(instance: str, fmu: Fmu3, parameters: dict) -> list[str]:
    lines = []
    for name, value in parameters.items():
        kind = fmu.variables[name].type.lower()
        text = str(int(value)) if kind == "boolean" else (repr(float(value)) if kind == "float64" else str(value))
        lines.append(f"{kind} {instance} {fmu.vr(name)} {text}")
    return lines


@pytest.mark.parametrize("case", ["arm", "human_full", "estimator", "controller_adaptive"])
def test_each_fmi3_fmu_gives_in_a_clean_c_host_what_it_gives_in_fmpy(case, unpacked3, c_host3, network_file, tmp_path):
    name = CASES[case][0]
    parameters = _parameters(case, network_file)
    fmu = Fmu3(unpacked3[name])
    arrays = _arrays(fmu, _inputs(name))
    table = tmp_path / "inputs.txt"
    rows = np.column_stack(list(arrays.values()))
    table.write_text(
        " ".join(f"{fmu.vr(n)}:{fmu.size(n)}" for n in arrays)
        + "\n"
        + "".join(" ".join(repr(float(v)) for v in row) + "\n" for row in rows)
    )
    out = tmp_path / "out.csv"
    script = "\n".join(
        [
            f"load F {fmu.folder} {fmu.identifier}",
            f"instantiate i F {fmu.md.guid}",
            "setup i 0 1",
            *_set_lines("i", fmu, parameters),
            "ready i",
            f"inputs i {table}",
            "record i " + " ".join(f"{fmu.vr(n)}:{fmu.size(n)}" for n in fmu.outputs()),
            f"run 0 {H!r} {len(rows) - 1} {out}",
            "free i",
            "unload F",
            "",
        ]
    )
    done = run_host(c_host3, script, tmp_path)
    assert done.returncode == 0, done.stderr
    in_c = np.loadtxt(out, delimiter=",", ndmin=2)[:, 1:]
    np.testing.assert_array_equal(in_c, fmpy3_run(fmu, parameters, _inputs(name)))
    assert in_c.shape == (STEPS + 1, sum(fmu.size(n) for n in fmu.outputs()))


def _coupled_script(unpacked3: dict[str, Path], out: Path, reload: bool = True) -> str:
    """The arm and the human coupled through whole arrays (x, x_dot, x_ddot one way, f the other), with a second arm
    of another mass fed the same force, in one process; then the arm loaded and run again."""
    arm, human = Fmu3(unpacked3["arm"]), Fmu3(unpacked3["human"])
    lines = [
        f"load arm {arm.folder} {arm.identifier}",
        f"load human {human.folder} {human.identifier}",
        f"instantiate a arm {arm.md.guid}",
        f"instantiate h human {human.md.guid}",
        f"instantiate a2 arm {arm.md.guid}",
        "setup a 0 1",
        "setup h 0 1",
        "setup a2 0 1",
        f"float64 a2 {arm.vr('m2')} 2.0",
        "ready a",
        "ready h",
        "ready a2",
    ]
    for port in ("x", "x_dot", "x_ddot"):
        lines.append(f"connect a {arm.vr(port)} h {human.vr(port)} 2")
    lines += [
        f"connect h {human.vr('f')} a {arm.vr('f')} 2",
        f"connect h {human.vr('f')} a2 {arm.vr('f')} 2",
        f"record a {arm.vr('q')}:2",
        f"record a2 {arm.vr('q')}:2",
        f"record h {human.vr('f')}:2",
        f"run 0 {H!r} 100 {out}",
        "free a",
        "free h",
        "free a2",
        "unload arm",
        "unload human",
    ]
    if reload:
        lines += [
            f"load again {arm.folder} {arm.identifier}",
            f"instantiate a3 again {arm.md.guid}",
            "setup a3 0 1",
            "ready a3",
            f"record a3 {arm.vr('q')}:2",
            f"run 0 {H!r} 100 {out}.again",
            "free a3",
            "unload again",
        ]
    return "\n".join(lines) + "\n"


def test_two_fmi3_fmus_and_two_instances_coupled_by_arrays_in_a_clean_c_host(unpacked3, c_host3, tmp_path):
    out = tmp_path / "coupled.csv"
    done = run_host(c_host3, _coupled_script(unpacked3, out), tmp_path)
    assert done.returncode == 0, done.stderr
    coupled = np.loadtxt(out, delimiter=",")
    assert np.abs(coupled[-1, 5:7]).max() > 1e-3  # the human pushes
    assert np.abs(coupled[-1, 1:3] - coupled[-1, 3:5]).max() > 1e-6  # the heavier arm moves otherwise
    assert np.isfinite(np.loadtxt(f"{out}.again", delimiter=",")).all()


def test_the_fmi3_c_host_exits_cleanly_twenty_times_in_twenty(unpacked3, c_host3, tmp_path):
    script = _coupled_script(unpacked3, tmp_path / "run.csv")
    assert [run_host(c_host3, script, tmp_path).returncode for _ in range(20)] == [0] * 20


def test_valgrind_finds_no_invalid_access_in_the_fmi3_host(unpacked3, c_host3, tmp_path):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (the README's test command installs it with apt-get as root)")
    log = tmp_path / "valgrind.log"
    done = run_host(
        c_host3,
        _coupled_script(unpacked3, tmp_path / "run.csv"),
        tmp_path,
        tool=[valgrind, "--error-exitcode=9", f"--log-file={log}"],
    )
    report = log.read_text()
    assert done.returncode == 0, report[-3000:] + done.stderr[-2000:]
    assert "ERROR SUMMARY: 0 errors" in report


def test_the_fmi3_binary_references_no_python_symbol_and_exports_the_fmi3_api(unpacked3):
    for name, folder in unpacked3.items():
        fmu = Fmu3(folder)
        binary = folder / "binaries" / "x86_64-linux" / f"{fmu.identifier}.so"
        undefined, defined = (
            subprocess.run(
                ["nm", "-D", kind, "--format=just-symbols", str(binary)], capture_output=True, text=True, check=True
            ).stdout.split()
            for kind in ("--undefined-only", "--defined-only")
        )
        assert undefined and not [s for s in undefined if s.startswith(("Py", "_Py"))], name
        assert sorted(defined) == sorted(FMI3_FUNCTIONS), name


def test_fmpy_validates_and_simulates_each_fmi3_fmu(fmu3_paths):
    for name, path in fmu3_paths.items():
        assert validate_fmu(str(path)) == [], name
        result = simulate_fmu(str(path), stop_time=0.01, output_interval=1e-3, validate=True)
        assert len(result) == 11 and np.isfinite(result["time"]).all(), name


def test_fmi3_model_description_has_arrays_units_display_units_and_dependencies(fmu3_paths):
    md = read_model_description(str(fmu3_paths["arm"]))
    variables = {v.name: v for v in md.modelVariables}
    assert variables["time"].causality == "independent" and variables["time"].valueReference == 0
    assert [d.start for d in variables["q"].dimensions] == [2] and variables["q"].unit == "rad"
    assert variables["q"].displayUnit == "deg"
    units = {u.name: u for u in md.unitDefinitions}
    assert [(d.name, d.factor) for d in units["rad"].displayUnits] == [("deg", 180 / np.pi)]
    assert variables["substeps"].type == "Int32" and (variables["substeps"].min, variables["substeps"].max) == (
        "1",
        "1000",
    )
    assert variables["q0"].start == "0.5235987755982988 0.5235987755982988"  # exact (repr), as the 2.0 FMU's
    human = read_model_description(str(fmu3_paths["human"]))
    dependencies = {u.variable.name: [d.name for d in u.dependencies] for u in human.outputs}
    # whole arrays: f's elements depend on x, x_dot and x_ddot's (the 2.0 FMU's element dependencies, folded)
    assert dependencies["f"] == ["x", "x_dot", "x_ddot"] and dependencies["x_axis"] == ["x"]
    assert dependencies["x_Hd"] == []


# -- the FMI 3.0 contract --------------------------------------------------------------------------------------------

OK, DISCARD, ERROR = 0, 2, 3
STATES3 = ["instantiated", "initializationMode", "stepMode", "stepDiscarded", "terminated", "error"]
ALIVE3 = set(STATES3)
READABLE3 = ALIVE3 - {"instantiated"}
WRITABLE3 = {"instantiated", "initializationMode", "stepMode"}
#: FMI 3.0.1, 4.3 (co-simulation), for the states these FMUs reach; stepDiscarded is Step Mode after fmi3DoStep
#: returned fmi3Discard with terminateSimulation true (the importer may read values and must terminate)
STANDARD3 = {
    "fmi3SetDebugLogging": ALIVE3,
    "fmi3EnterInitializationMode": {"instantiated"},
    "fmi3ExitInitializationMode": {"initializationMode"},
    "fmi3Terminate": {"stepMode", "stepDiscarded"},
    "fmi3Reset": ALIVE3,
    # in Instantiated the getters read start values (2.3.2): the arm's substeps (a parameter), not its output x
    "fmi3GetFloat64": READABLE3,
    "fmi3GetInt32": ALIVE3,
    "fmi3SetFloat64": WRITABLE3,
    "fmi3GetFMUState": ALIVE3,
    "fmi3DoStep": {"stepMode"},
    # what the model description rules out (hasEventMode, no structural parameters, no derivatives, no clocks,
    # co-simulation only): fmi3Error in every state
    **{
        name: set()
        for name in (
            "fmi3EnterEventMode",
            "fmi3EnterStepMode",
            "fmi3EnterConfigurationMode",
            "fmi3GetOutputDerivatives",
            "fmi3GetDirectionalDerivative",
            "fmi3UpdateDiscreteStates",
            "fmi3SetTime",
            "fmi3GetClock",
            "fmi3GetNumberOfVariableDependencies",
        )
    },
}


class Raw3:
    """The FMU's FMI 3.0 functions as ctypes calls that return the status (fmpy's, unwrapped), instances made with a
    logger that keeps every line."""

    def __init__(self, folder: Path) -> None:
        self.fmu = Fmu3(folder)
        self.slave = FMU3Slave(
            guid=self.fmu.md.guid, unzipDirectory=str(folder), modelIdentifier=self.fmu.identifier, instanceName="raw"
        )
        self.lines: list[tuple[int, str]] = []
        from fmpy.fmi3 import fmi3IntermediateUpdateCallback, fmi3LogMessageCallback

        self._log = fmi3LogMessageCallback(
            lambda env, status, category, message: self.lines.append((status, message.decode()))
        )
        self._no_update = fmi3IntermediateUpdateCallback()

    def __getattr__(self, name: str):
        return self.slave._functions[name]

    def instantiate(
        self, event_mode: bool = False, required: tuple[int, ...] = (), logging: bool = True, token: bytes | None = None
    ) -> int | None:
        vrs = (ctypes.c_uint32 * max(1, len(required)))(*required)
        resources = (str(self.fmu.folder / "resources") + "/").encode()
        return self.fmi3InstantiateCoSimulation(
            b"i",
            token or self.fmu.md.guid.encode(),
            resources,
            False,
            logging,
            event_mode,
            False,
            vrs,
            len(required),
            None,
            self._log,
            self._no_update,
        )

    def floats(self, values):
        return (ctypes.c_double * len(values))(*values)

    def vrs(self, *names_or_vrs):
        return (ctypes.c_uint32 * len(names_or_vrs))(
            *[self.fmu.vr(v) if isinstance(v, str) else v for v in names_or_vrs]
        )

    def step(self, instance, t: float, h: float = 1e-3) -> tuple[int, bool, float]:
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        status = self.fmi3DoStep(instance, t, h, True, *[ctypes.byref(f) for f in flags], ctypes.byref(last))
        return status, flags[1].value, last.value

    def errors(self) -> list[str]:
        return [message for status, message in self.lines if status >= ERROR]


@pytest.fixture(scope="module")
def raw_arm(unpacked3) -> Raw3:
    return Raw3(unpacked3["arm"])


def _reach(raw: Raw3, state: str):
    """A new instance of the arm, driven to ``state``."""
    instance = raw.instantiate()
    assert instance
    if state == "instantiated":
        return instance
    assert raw.fmi3EnterInitializationMode(instance, False, 0.0, 0.0, True, 1.0) == OK
    if state == "initializationMode":
        return instance
    assert raw.fmi3ExitInitializationMode(instance) == OK
    if state == "stepDiscarded":
        assert raw.fmi3SetFloat64(instance, raw.vrs("tau"), 1, raw.floats([1e308, 0.0]), 2) == OK
        assert raw.step(instance, 0.0)[:2] == (DISCARD, True)
    elif state == "terminated":
        assert raw.fmi3Terminate(instance) == OK
    elif state == "error":
        assert raw.fmi3EnterEventMode(instance) == ERROR
    return instance


def _call(raw: Raw3, instance, function: str) -> int:
    """``function`` with valid arguments."""
    out = raw.floats([0.0, 0.0])
    number = ctypes.c_int32()
    state = ctypes.c_void_p()
    calls = {
        "fmi3SetDebugLogging": lambda: raw.fmi3SetDebugLogging(instance, True, 0, None),
        "fmi3EnterInitializationMode": lambda: raw.fmi3EnterInitializationMode(instance, False, 0.0, 0.0, False, 0.0),
        "fmi3ExitInitializationMode": lambda: raw.fmi3ExitInitializationMode(instance),
        "fmi3Terminate": lambda: raw.fmi3Terminate(instance),
        "fmi3Reset": lambda: raw.fmi3Reset(instance),
        "fmi3GetFloat64": lambda: raw.fmi3GetFloat64(instance, raw.vrs("x"), 1, out, 2),
        "fmi3GetInt32": lambda: raw.fmi3GetInt32(instance, raw.vrs("substeps"), 1, ctypes.byref(number), 1),
        "fmi3SetFloat64": lambda: raw.fmi3SetFloat64(instance, raw.vrs("tau"), 1, raw.floats([0.01, 0.0]), 2),
        "fmi3GetFMUState": lambda: raw.fmi3GetFMUState(instance, ctypes.byref(state)),
        "fmi3DoStep": lambda: raw.step(instance, 0.0)[0],
        "fmi3EnterEventMode": lambda: raw.fmi3EnterEventMode(instance),
        "fmi3EnterStepMode": lambda: raw.fmi3EnterStepMode(instance),
        "fmi3EnterConfigurationMode": lambda: raw.fmi3EnterConfigurationMode(instance),
        "fmi3GetOutputDerivatives": lambda: raw.fmi3GetOutputDerivatives(
            instance, raw.vrs("x"), 1, (ctypes.c_int32 * 1)(1), out, 2
        ),
        "fmi3GetDirectionalDerivative": lambda: raw.fmi3GetDirectionalDerivative(
            instance, raw.vrs("x"), 1, raw.vrs("tau"), 1, raw.floats([1.0, 0.0]), 2, out, 2
        ),
        "fmi3UpdateDiscreteStates": lambda: raw.fmi3UpdateDiscreteStates(
            instance, *[ctypes.byref(ctypes.c_bool()) for _ in range(5)], ctypes.byref(ctypes.c_double())
        ),
        "fmi3SetTime": lambda: raw.fmi3SetTime(instance, 0.0),
        "fmi3GetClock": lambda: raw.fmi3GetClock(instance, raw.vrs("x"), 1, (ctypes.c_bool * 1)()),
        "fmi3GetNumberOfVariableDependencies": lambda: raw.fmi3GetNumberOfVariableDependencies(
            instance, raw.fmu.vr("x"), ctypes.byref(ctypes.c_size_t())
        ),
    }
    status = calls[function]()
    if function == "fmi3GetFMUState" and status == OK:
        raw.fmi3FreeFMUState(instance, ctypes.byref(state))
    return status


@pytest.mark.parametrize("state", STATES3)
def test_every_fmi3_call_in_every_state_answers_as_the_standard_says(raw_arm, state):
    wrong = []
    for function, allowed in STANDARD3.items():
        instance = _reach(raw_arm, state)
        raw_arm.lines.clear()
        status = _call(raw_arm, instance, function)
        expected = OK if state in allowed else ERROR
        errors = raw_arm.errors()
        if status != expected or (expected == ERROR and (len(errors) != 1 or not errors[0].startswith(function))):
            wrong.append((function, status, expected, errors))
        raw_arm.fmi3FreeInstance(instance)
    assert wrong == []


def test_fmi3_bad_arguments_are_one_line_each_and_fmi3error(raw_arm):
    raw = raw_arm
    cases = {
        "argument valueReferences is NULL": lambda i: raw.fmi3GetFloat64(i, None, 1, raw.floats([0.0, 0.0]), 2),
        "argument values is NULL": lambda i: raw.fmi3SetFloat64(i, raw.vrs("tau"), 1, None, 2),
        "nValues is 3, but the 1 variables have 2 values": lambda i: raw.fmi3GetFloat64(
            i, raw.vrs("x"), 1, raw.floats([0.0] * 3), 3
        ),
        "(substeps) is of type Int32, not Float64": lambda i: raw.fmi3GetFloat64(
            i, raw.vrs("substeps"), 1, raw.floats([0.0]), 1
        ),
        "(x) is of type Float64, not Int32": lambda i: raw.fmi3GetInt32(i, raw.vrs("x"), 1, (ctypes.c_int32 * 2)(), 2),
        "value reference 999 (valueReferences[0]) is not a variable": lambda i: raw.fmi3GetFloat64(
            i, raw.vrs(999), 1, raw.floats([0.0]), 1
        ),
        "(x) is of type Float64, not Float32": lambda i: raw.fmi3GetFloat32(
            i, raw.vrs("x"), 1, (ctypes.c_float * 2)(), 2
        ),
        "tau[1] is nan: a Float64 must be finite": lambda i: raw.fmi3SetFloat64(
            i, raw.vrs("tau"), 1, raw.floats([float("nan"), 0.0]), 2
        ),
        "time is the independent variable": lambda i: raw.fmi3SetFloat64(i, raw.vrs("time"), 1, raw.floats([1.0]), 1),
        "parameter m1 cannot be set in state 'Step Mode': it is a fixed parameter: set it before "
        "fmi3ExitInitializationMode": lambda i: raw.fmi3SetFloat64(i, raw.vrs("m1"), 1, raw.floats([2.0]), 1),
        "argument terminateSimulation is NULL": lambda i: raw.fmi3DoStep(
            i,
            0.0,
            1e-3,
            True,
            ctypes.byref(ctypes.c_bool()),
            None,
            ctypes.byref(ctypes.c_bool()),
            ctypes.byref(ctypes.c_double()),
        ),
        "communicationStepSize -0.001 must be positive": lambda i: raw.step(i, 0.0, -1e-3)[0],
        "is not the FMU's time": lambda i: raw.step(i, 0.5)[0],
    }
    wrong = []
    for expected, call in cases.items():
        instance = _reach(raw, "stepMode")
        raw.lines.clear()
        status = call(instance)
        errors = raw.errors()
        if status != ERROR or len(errors) != 1 or expected not in errors[0] or not errors[0].startswith("fmi3"):
            wrong.append((expected, status, errors))
        raw.fmi3FreeInstance(instance)
    assert wrong == []


def test_fmi3_time_and_whole_arrays_read_in_one_call(raw_arm):
    raw = raw_arm
    instance = _reach(raw, "stepMode")
    for n in range(3):
        assert raw.step(instance, n * 1e-3) == (OK, False, (n + 1) * 1e-3)
    values = raw.floats([0.0] * 5)
    assert raw.fmi3GetFloat64(instance, raw.vrs("time", "q", "x"), 3, values, 5) == OK
    q = raw.floats([0.0, 0.0])
    assert raw.fmi3GetFloat64(instance, raw.vrs("q"), 1, q, 2) == OK
    assert values[0] == 3e-3 and list(values[1:3]) == list(q)
    # time twice: four values, the same list again too (its plan kept), and three refused without a write past them
    twice = raw.vrs("time", "q", "time")
    for _ in range(2):
        values = raw.floats([-1.0] * 5)
        assert raw.fmi3GetFloat64(instance, twice, 3, values, 4) == OK
        assert list(values) == [3e-3, *q, 3e-3, -1.0]
    raw.lines.clear()
    values = raw.floats([-1.0] * 4)
    assert raw.fmi3GetFloat64(instance, twice, 3, values, 3) == ERROR and list(values) == [-1.0] * 4
    assert "nValues is 3, but the 3 variables have 4 values" in raw.errors()[0]
    raw.fmi3FreeInstance(instance)


def test_a_discarded_fmi3_step_says_terminate_and_refuses_the_next(raw_arm):
    raw = raw_arm
    instance = _reach(raw, "stepMode")
    assert raw.step(instance, 0.0) == (OK, False, 1e-3)
    assert raw.fmi3SetFloat64(instance, raw.vrs("tau"), 1, raw.floats([1e308, 0.0]), 2) == OK
    raw.lines.clear()
    assert raw.step(instance, 1e-3) == (DISCARD, True, 1e-3)  # the last successful time: the step's start
    # why, said with the status returned (FMI 3.0, 2.3.1)
    assert [status for status, m in raw.lines if "error in the step from t = 0.001 s" in m] == [DISCARD]
    raw.lines.clear()
    assert raw.step(instance, 1e-3)[0] == ERROR and "cannot go on" in raw.errors()[0]
    assert raw.fmi3Reset(instance) == OK  # and a reset instance starts again
    assert raw.fmi3EnterInitializationMode(instance, False, 0.0, 0.0, False, 0.0) == OK
    assert raw.fmi3ExitInitializationMode(instance) == OK and raw.step(instance, 0.0)[0] == OK
    raw.fmi3FreeInstance(instance)


def test_fmi3_instances_that_cannot_be_are_null_after_one_line(raw_arm):
    raw = raw_arm
    from fmpy.fmi3 import fmi3LogMessageCallback  # noqa: F401

    for make, expected in (
        (lambda: raw.instantiate(event_mode=True), "eventModeUsed is true"),
        (lambda: raw.instantiate(required=(raw.fmu.vr("x"),)), "providesIntermediateUpdate"),
        (
            lambda: raw.fmi3InstantiateModelExchange(b"m", raw.fmu.md.guid.encode(), b"/", False, True, None, raw._log),
            "co-simulation only",
        ),
        (lambda: raw.instantiate(token=b"not-the-token"), "is not this FMU's"),
    ):
        raw.lines.clear()
        assert not make()
        assert len(raw.errors()) == 1 and expected in raw.errors()[0] and raw.errors()[0].startswith("fmi3"), raw.lines


def test_a_careless_fmi3_host_gets_fmi3error_never_a_crash(raw_arm):
    raw = raw_arm
    instance = _reach(raw, "stepMode")
    raw.fmi3FreeInstance(instance)
    raw.fmi3FreeInstance(instance)  # a second free: nothing
    foreign = ctypes.create_string_buffer(256)
    for target in (instance, ctypes.addressof(foreign), None):
        assert raw.fmi3GetFloat64(target, raw.vrs("x"), 1, raw.floats([0.0, 0.0]), 2) == ERROR
        assert raw.step(target, 0.0)[0] == ERROR


def test_fmi3_fmu_state_restores_and_serializes(raw_arm):
    raw = raw_arm
    instance = _reach(raw, "stepMode")
    assert raw.fmi3SetFloat64(instance, raw.vrs("tau"), 1, raw.floats([0.05, -0.02]), 2) == OK
    for n in range(5):
        assert raw.step(instance, n * 1e-3)[0] == OK
    saved = ctypes.c_void_p()
    assert raw.fmi3GetFMUState(instance, ctypes.byref(saved)) == OK
    size = ctypes.c_size_t()
    assert raw.fmi3SerializedFMUStateSize(instance, saved, ctypes.byref(size)) == OK
    data = (ctypes.c_uint8 * size.value)()
    assert raw.fmi3SerializeFMUState(instance, saved, data, size.value) == OK

    def q_after_five_more(start: float) -> list[float]:
        for n in range(5):
            assert raw.step(instance, start + n * 1e-3)[0] == OK
        q = raw.floats([0.0, 0.0])
        assert raw.fmi3GetFloat64(instance, raw.vrs("q"), 1, q, 2) == OK
        return list(q)

    first = q_after_five_more(5e-3)
    assert raw.fmi3SetFMUState(instance, saved) == OK
    assert q_after_five_more(5e-3) == first
    restored = ctypes.c_void_p()
    assert raw.fmi3DeserializeFMUState(instance, data, size.value, ctypes.byref(restored)) == OK
    assert raw.fmi3SetFMUState(instance, restored) == OK
    assert q_after_five_more(5e-3) == first
    for state in (saved, restored):
        assert raw.fmi3FreeFMUState(instance, ctypes.byref(state)) == OK
    raw.fmi3FreeInstance(instance)


# -- case 1 and case 2 with every component an FMI 3.0 FMU -----------------------------------------------------------

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_the_cases_with_fmi3_fmus_give_the_fmi2_metrics_and_traces_bit_for_bit(case, tmp_path):
    """scenarios/<case>_fmi3.yaml against <case>.yaml, both shortened to 1.5 s (the whole runs are docs/fmus.md's:
    the same metrics to every printed digit)."""
    import json

    outcomes = {}
    for name in (case, f"{case}_fmi3"):
        out = tmp_path / name
        done = run_shortened(SCENARIOS / f"{name}.yaml", out, 1.5, (0.5, 1.5))
        assert done.returncode == 0, done.stderr
        metrics = metrics_of(out)
        assert metrics.pop("scenario") == name
        outcomes[name] = (metrics, (out / "predict.csv").read_bytes(), (out / "fit.npz").read_bytes())
    metas = [json.loads((tmp_path / name / "predict.meta.json").read_text()) for name in outcomes]
    assert {fmu["fmi_version"] for fmu in metas[1]["fmus"].values()} == {"3.0"}, metas[1]["fmus"]
    assert outcomes[case] == outcomes[f"{case}_fmi3"]


# -- what the other engines do with them: why the SSP export refuses FMI 3.0 (docs/fmus.md, "FMI 3.0") ---------------


def _engine(code: str, tmp_path: Path) -> subprocess.CompletedProcess:
    import sys

    # the engines' own temporary folders (Ecos leaves its unpacked packages) in the test's folder
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
        env={**os.environ, "TMPDIR": str(tmp_path)},
    )


def test_ecos_reads_an_fmi3_array_as_one_value_which_the_fmu_refuses(fmu3_paths, tmp_path):
    done = _engine(
        f"""
from ecospy.EcosSimulationStructure import EcosSimulationStructure
from ecospy.EcosSimulation import EcosSimulation
from ecospy import lib
lib.EcosLib.set_log_level("debug")  # the FMU's lines reach Ecos's log at debug level
structure = EcosSimulationStructure()
structure.add_model("arm", {str(fmu3_paths["arm"])!r})
simulation = EcosSimulation(structure=structure, step_size=1e-3)
simulation.init()
simulation.step(1)
print("x", simulation.get_real("arm::x"))
try:
    simulation.get_real("arm::x[1]")
except Exception as error:
    print("element", error)
simulation.terminate()
""",
        tmp_path,
    )
    output = done.stdout + done.stderr
    # Ecos instantiates with loggingOn false, so the FMU refuses fmi3GetFloat64 (nValues 1 for 2 values) without a
    # line (FMI 3.0.1, 2.3.1); Ecos ignores the fmi3Error and shows 0, where the arm's x[1] is 0.2732 m
    assert "\nx 0.0\n" in output, output[-3000:]
    assert "element No real property arm::x[1] found" in output, output[-3000:]


def test_libcosim_cannot_load_an_fmi3_fmu(fmu3_paths, tmp_path):
    """libcosimpy (libcosim, FMI Library) ends the process loading any FMI 3.0 FMU, this project's or not."""
    done = _engine(
        f"""
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimSlave import CosimLocalSlave
execution = CosimExecution.from_step_size(step_size=int(1e6))
slave = CosimLocalSlave(fmu_path={str(fmu3_paths["arm"])!r}, instance_name="arm")
print("added", execution.add_local_slave(local_slave=slave))
""",
        tmp_path,
    )
    assert done.returncode != 0 and "added" not in done.stdout, (done.returncode, done.stdout[-2000:])


def test_a_seeded_random_sequence_of_fmi3_calls_answers_as_a_model_of_the_standard(raw_arm):
    """Random calls, valid or not, on one instance at a time, each checked against a small model of the FMI 3.0
    state machine written here; an error leaves the model in 'error', from which reset (or free) leads on."""
    import random

    raw = raw_arm
    rng = random.Random(23)
    transitions = {
        "fmi3EnterInitializationMode": "initializationMode",
        "fmi3ExitInitializationMode": "stepMode",
        "fmi3Terminate": "terminated",
        "fmi3Reset": "instantiated",
    }
    bad = {
        "fmi3GetFloat64": lambda i: raw.fmi3GetFloat64(i, raw.vrs("x"), 1, raw.floats([0.0] * 3), 3),
        "fmi3SetFloat64": lambda i: raw.fmi3SetFloat64(i, raw.vrs("tau"), 1, raw.floats([float("inf"), 0.0]), 2),
        "fmi3DoStep": lambda i: raw.step(i, 123.0)[0],
        "fmi3GetInt32": lambda i: raw.fmi3GetInt32(i, raw.vrs(12345), 1, (ctypes.c_int32 * 1)(), 1),
    }
    functions = list(STANDARD3)
    calls = disagreements = 0
    for _ in range(40):
        instance, state, time = raw.instantiate(), "instantiated", 0.0
        for _ in range(rng.randint(5, 40)):
            function = rng.choice(functions)
            invalid = function in bad and rng.random() < 0.3
            if function == "fmi3DoStep" and not invalid:
                status = raw.step(instance, time)[0]
            else:
                status = bad[function](instance) if invalid else _call(raw, instance, function)
            allowed = state in STANDARD3[function] and not invalid
            expected = OK if allowed else ERROR
            calls += 1
            if status != expected:
                disagreements += 1
            if not allowed:
                state = "error"
            elif function in transitions:
                state, time = transitions[function], 0.0 if function == "fmi3Reset" else time
            elif function == "fmi3DoStep":
                time += 1e-3
        raw.fmi3FreeInstance(instance)
    assert calls > 500 and disagreements == 0


def test_fmi3_lines_keep_the_hosts_text_and_escape_hash_as_fmi3_says(unpacked3):
    """A file name in a line is said as it is ('%' single, no word of it rewritten), with '#' doubled: FMI 3.0
    (2.3.1) reserves '#' for value references, '##' being a '#'."""
    raw = Raw3(unpacked3["estimator"])
    instance = raw.instantiate()
    name = "/nowhere/a#b%d fmi2SetupExperiment.npz"
    assert raw.fmi3EnterInitializationMode(instance, False, 0.0, 0.0, False, 0.0) == OK
    assert raw.fmi3SetString(instance, raw.vrs("network_file"), 1, (ctypes.c_char_p * 1)(name.encode()), 1) == OK
    raw.lines.clear()
    assert raw.fmi3ExitInitializationMode(instance) == ERROR
    assert any("/nowhere/a##b%d fmi2SetupExperiment.npz" in line for line in raw.errors()), raw.lines
    raw.fmi3FreeInstance(instance)


@pytest.mark.parametrize(
    "line", ["18 r 3 25 26 x_ddot", "18 r 2 25 -26 x_ddot", "18 r 2 25 26", "18 q 2 25 26 x_ddot", "18 r 0 x_ddot", "9"]
)
def test_a_malformed_variable_map_is_one_line_and_no_instance(unpacked3, tmp_path, line):
    import shutil as files

    folder = tmp_path / "arm"
    files.copytree(unpacked3["arm"], folder)
    map_file = folder / "resources" / "phri_fmu3.map"
    lines = [x for x in map_file.read_text().splitlines() if not x.startswith("18 ")]
    map_file.write_text("\n".join([*lines, line]))  # the last line without its newline, as a hand edit leaves it
    raw = Raw3(folder)
    assert not raw.instantiate()
    assert len(raw.errors()) == 1 and "phri_fmu3.map: line" in raw.errors()[0], raw.lines


def test_a_path_over_an_inherited_fmi3_component_drops_its_version(fmu3_paths, tmp_path):
    from orchestrator.scenario import load

    swap = tmp_path / "swap.yaml"
    swap.write_text(
        f"extends: {REPO / 'scenarios' / 'case1_fmi3.yaml'}\nname: swap\nfmus:\n  arm: {{path: {fmu3_paths['arm']}}}\n"
    )
    loaded = load(swap)
    assert loaded.fmus["arm"].component is None and loaded.fmus["arm"].path == fmu3_paths["arm"].resolve()
    assert loaded.fmus["human"].fmi == 3


def test_a_sweep_over_the_fmi_version_builds_both_before_its_variants_run(tmp_path):
    from orchestrator.sweep.study import check, distinct_fmus, load_sweep

    sweep_file = tmp_path / "sweep.yaml"
    sweep_file.write_text(
        f"name: versions\nbase: {REPO / 'tests' / 'scenarios' / 'small.yaml'}\n"
        "metric: force_reduction\ngrid:\n  fmi:\n    targets: [fmus.arm.fmi, fmus.human.fmi]\n"
        "    values: [2, 3]\n"
    )
    variants = distinct_fmus(check(load_sweep(sweep_file, tmp_path / "results")))
    assert sorted(v.fmus["arm"].fmi for v in variants) == [2, 3]


@pytest.mark.parametrize("then", ["a refused call", "a free"])
def test_a_logger_that_calls_back_during_a_discarded_fmi3_step(unpacked3, then):
    """The lines of a step are said once its status is known; a logger that then calls the FMU (refused: said at
    once, with fmi3Error) or frees the instance leaves nothing half-done."""
    raw = Raw3(unpacked3["arm"])
    from fmpy.fmi3 import fmi3LogMessageCallback

    heard: list[tuple[int, str]] = []
    state = {"instance": None}

    def careless(environment, status, category, message) -> None:
        heard.append((status, message.decode()))
        if state["instance"] and "error in the step" in message.decode():
            instance, state["instance"] = state["instance"], None
            if then == "a free":
                raw.fmi3FreeInstance(instance)
            else:
                assert raw.fmi3GetFloat64(instance, raw.vrs("q"), 1, raw.floats([0.0]), 1) == ERROR

    raw._log = fmi3LogMessageCallback(careless)
    instance = _reach(raw, "stepMode")
    assert raw.fmi3SetFloat64(instance, raw.vrs("tau"), 1, raw.floats([1e308, 0.0]), 2) == OK
    state["instance"] = instance
    status, terminate, _ = raw.step(instance, 0.0)
    assert status == DISCARD and terminate
    assert [s for s, m in heard if "error in the step" in m] == [DISCARD]
    if then == "a free":
        assert raw.fmi3GetFloat64(instance, raw.vrs("q"), 1, raw.floats([0.0, 0.0]), 2) == ERROR  # gone
    else:
        assert [s for s, m in heard if "nValues is 1" in m] == [ERROR]
        raw.fmi3FreeInstance(instance)


def test_the_fmi3_loaders_own_lines_escape_hash(unpacked3, tmp_path):
    raw = Raw3(unpacked3["arm"])
    missing = tmp_path / "a#1" / "resources"
    missing.mkdir(parents=True)
    assert not raw.fmi3InstantiateCoSimulation(
        b"i",
        raw.fmu.md.guid.encode(),
        (str(missing) + "/").encode(),
        False,
        True,
        False,
        False,
        None,
        0,
        None,
        raw._log,
        raw._no_update,
    )
    assert len(raw.errors()) == 1 and "a##1" in raw.errors()[0] and "a#1/" not in raw.errors()[0], raw.lines
