"""The FMI 2.0 co-simulation contract of every FMU, as a careless tool or a fuzzer calls them, from plain C hosts in a
clean environment (tests/host/fmi_check.c): every function in every state, the setters' causality and variability
rules, bad arguments, bad instantiations, a seeded random-sequence fuzz (under valgrind too), load/unload cycles, a
host that embeds Python after loading an FMU, and the log categories.

The expected answers are written here from the standard (FMI 2.0.x, section 4.2.4, "State Machine of Calling Sequence
from Master to Slave", and its footnotes), not from the FMUs' bridge."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from c_hosts import CLEAN_ENV, Fmu, compile_host, unpack
from fmus import binaries

STATES = ["instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated", "error"]
ALIVE = set(STATES)
READABLE = ALIVE - {"instantiated"}
WRITABLE = {"instantiated", "initializationMode", "stepComplete"}
STATUS_KNOWN = {"stepComplete", "stepFailed", "terminated"}
#: FMI 2.0.x, 4.2.4: the states (reachable by a host of these FMUs) in which each function may be called
STANDARD = {
    "fmi2SetDebugLogging": ALIVE,
    "fmi2SetupExperiment": {"instantiated"},
    "fmi2EnterInitializationMode": {"instantiated"},
    "fmi2ExitInitializationMode": {"initializationMode"},
    "fmi2Terminate": {"stepComplete", "stepFailed"},
    "fmi2Reset": ALIVE,
    **{f"fmi2Get{t}": READABLE for t in ("Real", "Integer", "Boolean", "String")},
    **{f"fmi2Set{t}": WRITABLE for t in ("Real", "Integer", "Boolean", "String")},
    **{
        f"fmi2{name}": ALIVE
        for name in (
            "GetFMUstate",
            "SetFMUstate",
            "FreeFMUstate",
            "SerializedFMUstateSize",
            "SerializeFMUstate",
            "DeSerializeFMUstate",
        )
    },
    "fmi2GetDirectionalDerivative": READABLE,
    "fmi2SetRealInputDerivatives": WRITABLE,
    "fmi2GetRealOutputDerivatives": READABLE - {"initializationMode"},
    "fmi2DoStep": {"stepComplete"},
    "fmi2CancelStep": set(),  # stepInProgress only: no step of these FMUs is asynchronous
    **{f"fmi2Get{t}Status": STATUS_KNOWN for t in ("", "Real", "Integer", "Boolean", "String")},
}
#: what the model descriptions rule out: providesDirectionalDerivative, canInterpolateInputs false,
#: maxOutputDerivativeOrder 0, no asynchronous step
UNSUPPORTED = {
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2CancelStep",
}
#: the status kinds the table walk asks: fmi2DoStepStatus and fmi2PendingStatus are never available (fmi2Discard)
ANSWERED_STATUS = {"fmi2GetRealStatus", "fmi2GetBooleanStatus"}
FUNCTIONS = [*STANDARD, "fmi2FreeInstance"]
OK, DISCARD, ERROR, VOID = 0, 2, 3, -1
#: an input or parameter value that makes the first step fail inside the model (reaches 'step failed')
FAILING = {"arm": ("tau[1]", 1e308), "faulty": ("fail_at", 5e-4)}
TYPE = {"Real": "r", "Integer": "i", "Boolean": "b", "String": "s"}
CAUSALITY = {
    "parameter": "p",
    "calculatedParameter": "c",
    "input": "i",
    "output": "o",
    "local": "l",
    "independent": "t",
}
VARIABILITY = {"constant": "k", "fixed": "f", "tunable": "t", "discrete": "d", "continuous": "c"}


def expected_status(state: str, function: str) -> int:
    """What a call with valid arguments must return (fmi_check's table mode)."""
    if function == "fmi2FreeInstance":
        return VOID
    if state not in STANDARD[function] or function in UNSUPPORTED:
        return ERROR
    if function.endswith("Status"):
        return OK if function in ANSWERED_STATUS else DISCARD
    return OK


def spec(fmus: dict[str, Path], path: Path, copies: dict[str, Path] | None = None) -> Path:
    """The spec fmi_check reads: each FMU's folder, identifier and GUID, its variables, how to make a step fail.
    ``copies``: more folders of the FMUs named, whose paths need not be UTF-8 (the original's description is read)."""
    lines = []
    places = [(name, folder, folder) for name, folder in fmus.items()]
    places += [(name, fmus[name], copy) for name, copy in (copies or {}).items()]
    for name, folder, where in places:
        fmu = Fmu(folder)
        lines.append(f"fmu {where} {fmu.identifier} {fmu.md.guid}")
        for v in fmu.md.modelVariables:
            low = v.min if v.min is not None else "-inf"
            high = v.max if v.max is not None else "inf"
            if v.start is None:
                start = "-"
            elif v.type == "Boolean":
                start = "1" if str(v.start).lower() == "true" else "0"
            elif v.type == "String":
                start = v.start or "''"
            else:
                start = v.start
            lines.append(
                f"var {v.valueReference} {TYPE[v.type]} {CAUSALITY[v.causality]} "
                f"{VARIABILITY[v.variability]} {low} {high} {start} {v.name}"
            )
        if name in FAILING:
            variable, value = FAILING[name]
            lines.append(f"fail {fmu.vr(variable)} {value!r}")
        if name == "controller":
            lines.append(f"string {fmu.vr('mode')} bogus")  # refused at initialisation
    path.write_bytes(("\n".join(lines) + "\n").encode("utf-8", "surrogateescape"))  # folders need not be UTF-8
    return path


@pytest.fixture(scope="module")
def fmi_check(tmp_path_factory) -> Path:
    return compile_host("fmi_check", tmp_path_factory.mktemp("fmi_check"))


@pytest.fixture(scope="module")
def checked(fmu_paths, test_fmus, tmp_path_factory) -> dict[str, Path]:
    """The five FMUs and the test FMU that fails on purpose (the same bridge: it reaches 'step failed'), unpacked."""
    return unpack({**fmu_paths, "faulty": test_fmus["faulty"]}, tmp_path_factory.mktemp("checked"))


def run_check(
    fmi_check: Path, mode: str, spec_file: Path, *args: str, tool: tuple[str, ...] = (), timeout: float = 600
) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [*tool, str(fmi_check), mode, str(spec_file), *args],
        capture_output=True,
        text=True,
        env=CLEAN_ENV,
        timeout=timeout,
    )
    assert done.returncode == 0, (done.stdout[-3000:], done.stderr[-3000:])
    return done


def test_every_function_in_every_state_answers_as_the_standards_table(checked, fmi_check, tmp_path):
    rows = run_check(fmi_check, "table", spec(checked, tmp_path / "spec.txt")).stdout.splitlines()
    wrong, seen = [], set()
    for row in rows:
        identifier, state, function, status, logged = row.split()
        seen.add((identifier, state))
        expected = expected_status(state, function)
        if int(status) != expected:
            wrong.append(f"{identifier} {function} in {state}: {status}, the standard says {expected}")
        elif expected == ERROR and logged != "1":
            wrong.append(f"{identifier} {function} in {state}: fmi2Error without a line naming the function")
    assert not wrong, "\n".join(wrong)
    identifiers = {Fmu(folder).identifier: name for name, folder in checked.items()}
    for identifier, name in identifiers.items():
        states = {state for fmu, state in seen if fmu == identifier}
        assert states == (set(STATES) if name in FAILING else set(STATES) - {"stepFailed"}), (name, states)
    assert len(rows) == len(FUNCTIONS) * sum(len(STATES) - (name not in FAILING) for name in checked)


def test_setters_follow_causality_and_variability_and_refuse_bad_values(checked, fmi_check, tmp_path):
    """Parameters until initialisation ends (a tunable one after it too), inputs in every writable state, outputs and
    locals never; NaN, infinite and out-of-range values, and NULL strings, refused with the variable named."""
    five = {name: folder for name, folder in checked.items() if name != "faulty"}
    rows = run_check(fmi_check, "variables", spec(five, tmp_path / "spec.txt")).stdout.splitlines()
    wrong = []
    by_identifier = {fmu.identifier: fmu for fmu in map(Fmu, five.values())}
    for row in rows:
        identifier, state, name, case, status, named = row.split()
        variable = by_identifier[identifier].variables[name]
        settable = variable.causality == "input" or (
            variable.causality == "parameter" and (state != "stepComplete" or variable.variability == "tunable")
        )  # the human's physics (issue 38)
        expected = OK if case == "valid" and settable else ERROR
        if int(status) != expected:
            wrong.append(f"{identifier} {name} ({variable.causality}) {case} in {state}: {status}, expected {expected}")
        elif expected == ERROR and named != "1":
            wrong.append(f"{identifier} {name} {case} in {state}: refused without naming the variable")
    assert not wrong, "\n".join(wrong[:40])
    assert len(rows) > 500


ARGUMENT_OK = {
    "getreal-null-both-n0",
    "dostep-t-within-tolerance",
    "dostep-to-the-stop-time",
    "freefmustate-null",
    "freefmustate-null-pointer",
    "getrealstatus-last-successful-time",
    "freeinstance-twice",
    "deserialize-into-a-live-state",
}
#: refused, but there is no instance to say it through
SILENT = {"call-with-a-foreign-instance", "call-with-null-instance", "call-after-free", "freeinstance-twice"}


def test_bad_arguments_are_refused_with_a_line_and_never_crash(checked, fmi_check, tmp_path):
    rows = run_check(fmi_check, "arguments", spec(checked, tmp_path / "spec.txt")).stdout.splitlines()
    wrong = []
    for row in rows:
        identifier, case, status, logged = row.split()
        expected = OK if case in ARGUMENT_OK else DISCARD if case == "getbooleanstatus-wrong-kind" else ERROR
        if int(status) != expected:
            wrong.append(f"{identifier} {case}: {status}, expected {expected}")
        elif expected == ERROR and case not in SILENT and logged != "1":
            wrong.append(f"{identifier} {case}: refused without a line naming the function")
    assert not wrong, "\n".join(wrong)
    assert len(rows) == len(checked) * 57


def test_instantiation_with_bad_arguments_is_no_instance_and_one_line(checked, fmi_check, tmp_path):
    """And a folder and an instance name that are not UTF-8 work."""
    folder = tmp_path / os.fsdecode(b"caf\xe9#%")
    shutil.copytree(checked["human"], folder)
    rows = run_check(fmi_check, "instantiate", spec(checked, tmp_path / "spec.txt", copies={"human": folder}))
    expected = {
        "valid": ("instance", 0),
        "latin1-name": ("instance", 0),
        "plain-path-resources": ("instance", 0),
        "null-callbacks": ("null", 0),
        "null-logger": ("null", 0),
    }
    lines = rows.stdout.splitlines()
    for row in lines:
        identifier, case, result, errors = row.split()
        assert (result, int(errors)) == expected.get(case, ("null", 1)), row
    assert len(lines) == 13 * (len(checked) + 1)


def test_a_seeded_random_sequence_fuzz_agrees_with_the_standards_state_machine(checked, fmi_check, tmp_path):
    """10,000 sequences of 1-30 calls with random arguments over the five FMUs and the one that fails on purpose (and
    one another's instances, states and serialized bytes), checked against the model of the state machine in
    fmi_check; then a clean run of each repeats the one before the fuzz bit for bit."""
    done = run_check(fmi_check, "fuzz", spec(checked, tmp_path / "spec.txt"), "20261218", "10000", timeout=900)
    summary = next(line for line in done.stdout.splitlines() if line.startswith("fuzz seed"))
    assert "0 mismatches" in summary, done.stdout[-4000:]
    numbers = [
        int(word) for word in summary.replace(",", " ").replace("(", " ").replace(":", " ").split() if word.isdigit()
    ]
    sequences, calls, refused, failures = numbers[1], numbers[2], numbers[3], numbers[4]
    discarded = numbers[5]
    assert sequences == 10_000 and calls > 100_000 and refused > 20_000 and failures > 50 and discarded > 0, summary


def test_the_fuzz_under_valgrind_finds_no_error(checked, fmi_check, tmp_path):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (the README's test command installs it with apt-get as root)")
    log = tmp_path / "valgrind.log"
    five = {name: folder for name, folder in checked.items() if name != "faulty"}
    done = run_check(
        fmi_check,
        "fuzz",
        spec(five, tmp_path / "spec.txt"),
        "7",
        "150",
        timeout=900,
        tool=(valgrind, "--error-exitcode=9", f"--log-file={log}"),
    )
    report = log.read_text()
    assert "0 mismatches" in done.stdout, done.stdout[-3000:]
    assert "ERROR SUMMARY: 0 errors" in report, report[-4000:]


def test_a_thousand_load_unload_cycles_leak_nothing_measurable(checked, fmi_check, tmp_path):
    """The resident set over the second thousand of 2,000 cycles (load, instantiate, step, free, unload): before
    this work each load of the bridge made its bootstrap anew and kept it, 5 KB a cycle (e789618's FMUs). The
    allocator sometimes grows its heap once by 200-256 KB within the second thousand (0.2 KB a cycle, seen on an
    unchanged tree about one run in ten): a leak grows in every sitting, so the process is measured up to three
    times and one sitting below the bound passes."""
    said = []
    for _ in range(3):
        done = run_check(fmi_check, "cycles", spec({"human": checked["human"]}, tmp_path / "spec.txt"), "2000")
        _, n, early, late = done.stdout.split()
        growth = (int(late) - int(early)) / (int(n) / 2)  # KB per cycle, after the first thousand
        said.append(f"{growth:.3f} KB per load/unload cycle ({done.stdout.strip()})")
        if growth < 0.064:
            return
    raise AssertionError("; ".join(said))


def test_four_threads_at_once_and_fifty_instances_give_the_clean_run(checked, fmi_check, tmp_path):
    """Four threads make the process's first instances at once (the bootstrap of the model's package is made then),
    then 50 instances live at once: every run bit for bit the clean run."""
    for name in ("arm", "controller"):
        for _ in range(3):
            done = run_check(fmi_check, "together", spec({name: checked[name]}, tmp_path / f"{name}.txt"), "50")
            assert "together 4 threads, 50 instances: 0 differences" in done.stdout, done.stdout + done.stderr


def test_reset_then_a_rerun_repeats_the_first_run_bit_for_bit(fmu_paths, open_slave):
    """After a run, and after an error, fmi2Reset brings the instance back to the state after fmi2Instantiate."""

    def run(slave) -> list:
        slave.initialize({"substeps": 3})
        trace = []
        for k in range(100):
            slave.set_many({"tau[1]": 0.02 * math.sin(0.1 * k), "f[2]": 0.1})
            trace.append(slave.get("q[1]", "q[2]", "x_dot[1]"))
            slave.step(k * 1e-3, 1e-3)
        return trace

    slave = open_slave(fmu_paths["arm"], "arm")
    first = run(slave)
    slave.fmu.reset()
    assert run(slave) == first
    with pytest.raises(FMICallException):
        slave.step(5.0, 1e-3)  # not the FMU's time: the error state
    slave.fmu.reset()
    assert run(slave) == first


@pytest.fixture(scope="module")
def embedding_host(tmp_path_factory) -> Path:
    """tests/host/embedding_host.c linked against this Python's shared library (it must have one)."""
    library = binaries.building_python()["libpython"]
    if not library:
        pytest.skip("this Python has no shared library to link a host against (build it with --enable-shared)")
    target = tmp_path_factory.mktemp("embedding") / "embedding_host"
    libdir = str(Path(library).parent)
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    subprocess.run(
        [
            binaries.compiler(),
            "-O1",
            "-Wall",
            f"-I{sysconfig.get_paths()['include']}",
            f"-I{binaries.fmi_headers()}",
            str(Path(__file__).parent / "host" / "embedding_host.c"),
            "-o",
            str(target),
            f"-L{libdir}",
            f"-lpython{version}",
            f"-Wl,-rpath,{libdir}",
            "-ldl",
        ],
        check=True,
        capture_output=True,
    )
    return target


def _embedding_run(embedding_host: Path, folder: Path, env: dict) -> subprocess.CompletedProcess:
    fmu = Fmu(folder)
    return subprocess.run(
        [str(embedding_host), str(fmu.folder), fmu.identifier, fmu.md.guid, sys.base_prefix, str(fmu.vr("x_Hd"))],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


def test_a_host_that_embeds_python_after_loading_an_fmu_keeps_a_working_interpreter(checked, embedding_host):
    """The FMU does not start the Python a host links but has not started: the host's start then works (its own
    configuration: site imported), its code runs, and the FMU instantiates in the host's interpreter afterwards, from
    four threads at once too; after the host finalises Python and starts it again, an instance kept from before is
    refused and new ones work."""
    done = _embedding_run(embedding_host, checked["human"], CLEAN_ENV)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert "instance before the host starts Python: no" in lines
    refusal = [line for line in lines if line.startswith("logged [3]") and "has not started it" in line]
    assert len(refusal) == 1 and "PHRI_FMU_START_HOST_PYTHON=1" in refusal[0], lines
    assert "after start: host python works [3.141593] True" in lines
    assert "instances made from four threads at once: 4" in lines  # the bridge loaded and its bootstrap made once
    assert "instance after the host starts Python: yes" in lines and any(line.startswith("stepped:") for line in lines)
    assert "after the FMU: host python works [3.141593] True" in lines and "finalize: 0" in lines
    # finalised, there is no Python to run the model: no instance, one line; started again, the FMU works again
    assert "instance after the host finalises Python: no" in lines
    assert sum("fmi2Instantiate: this process's Python has been finalised" in line for line in lines) == 1
    assert "after a restart: host python works [3.141593] True" in lines
    # an instance kept across the finalisation is refused (its objects went with the first interpreter), then freed
    assert "the kept instance steps after the restart: status 3" in lines
    assert any("fmi2DoStep: the Python this instance was made in has been finalised" in line for line in lines)
    assert any(line.startswith("stepped after the restart:") for line in lines)
    assert "finalize again: 0" in lines and "done" in lines


def test_a_host_that_never_starts_its_python_can_let_the_fmu_start_it(checked, embedding_host):
    done = _embedding_run(embedding_host, checked["human"], {**CLEAN_ENV, "PHRI_FMU_START_HOST_PYTHON": "1"})
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert "instance before the host starts Python: yes" in lines and any(line.startswith("stepped:") for line in lines)
    # the FMU's interpreter is isolated: no site-packages
    assert "in the FMU interpreter: host python works [3.141593] False" in lines and "done" in lines


UNSERVABLE = r"""
import sys, types
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
kind, folder = sys.argv[1], sys.argv[2]
if kind == "free-threaded":
    sys.abiflags = "t"
elif kind == "trace-refs":
    sys.getobjects = lambda *args: []
else:
    sys.implementation = types.SimpleNamespace(name="pypy", cache_tag=sys.implementation.cache_tag)
md = read_model_description(folder + "/modelDescription.xml")
slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="i")
try:
    slave.instantiate()
except Exception as error:
    print("refused:", type(error).__name__)
else:
    print("instantiated")
"""


@pytest.mark.parametrize(
    "kind, says",
    [
        ("free-threaded", "is a free-threaded build"),
        ("trace-refs", "is a build with Py_TRACE_REFS"),
        ("pypy", "is not CPython"),
    ],
)
def test_a_host_python_the_bridge_cannot_serve_is_refused_with_one_line(checked, kind, says, tmp_path):
    """Seen from the bridge, as such a host's sys module tells it (the bridge reads nothing else)."""
    script = tmp_path / "unservable.py"
    script.write_text(UNSERVABLE)
    done = subprocess.run(
        [sys.executable, str(script), kind, str(checked["arm"])], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "refused:" in done.stdout, done.stdout
    errors = [line for line in done.stdout.splitlines() if line.startswith("[ERROR]")]
    assert len(errors) == 1 and says in errors[0] and "stable ABI of CPython 3.11" in errors[0], done.stdout


def test_log_categories_are_declared_and_honoured(fmu_paths, open_slave, capfd):
    from fmpy.fmi2 import fmi2LastSuccessfulTime

    for path in fmu_paths.values():
        declared = {category.name for category in read_model_description(str(path)).logCategories}
        assert {"logStatusWarning", "logStatusError", "logAll"} <= declared
    slave = open_slave(fmu_paths["arm"], "arm", logging=False).initialize()
    slave.step(0.0, 1e-3)
    slave.fmu.getRealStatus(fmi2LastSuccessfulTime)
    with pytest.raises(FMICallException):  # a status the FMU does not have: fmi2Discard, said in debug mode only
        slave.fmu.getStringStatus(1)
    assert capfd.readouterr().out == ""  # logging off: no debug message
    slave.fmu.setDebugLogging(True, ["logStatusDiscard"])
    with pytest.raises(FMICallException):
        slave.fmu.getStringStatus(1)
    assert "fmi2GetStringStatus: fmi2PendingStatus is not available" in capfd.readouterr().out
    slave.fmu.setDebugLogging(False, ["logStatusError"])
    with pytest.raises(FMICallException, match="status 3"):  # refused, silently: errors switched off
        slave.step(7.0, 1e-3)
    assert capfd.readouterr().out == ""
    other = open_slave(fmu_paths["arm"], "other", logging=False).initialize()
    with pytest.raises(FMICallException, match="fmi2SetDebugLogging failed with status 3"):
        other.fmu.setDebugLogging(True, ["logEverything"])
    assert "unknown log category 'logEverything'" in capfd.readouterr().out


def test_log_messages_escape_percent_and_hash(fmu_paths, open_slave, capfd):
    """FMI 2.0's logger takes a printf format ('%' doubled) and reserves '#' for #r17# references ('#' doubled): a
    message with both arrives intact through fmpy's logger, which formats it (a lone '%' would be a conversion)."""
    slave = open_slave(fmu_paths["human"], "human")
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode"):
        slave.initialize({"trajectory": "table", "trajectory_file": "/nowhere/50% #3.csv"})
    logged = capfd.readouterr().out  # fmpy's logger formats the message: '%%' is '%' again, '##' is left to it
    assert "/nowhere/50% ##3.csv" in logged and "50% #3" not in logged


def test_a_string_comes_back_as_it_was_set_utf8_or_not(fmu_paths, open_slave):
    """fmi2String is UTF-8, but a path on Linux is bytes: a String parameter set with bytes that are not UTF-8
    comes back from fmi2GetString byte for byte."""
    import ctypes

    from fmpy.fmi2 import fmi2String, fmi2ValueReference

    slave = open_slave(fmu_paths["human"], "human")
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    vr = (fmi2ValueReference * 1)(slave.vr["trajectory_file"])
    for text in (b"/tmp/traj\xe9.csv", "/tmp/caf\u00e9 #%.csv".encode()):
        assert slave.fmu.fmi2SetString(slave.fmu.component, vr, 1, (fmi2String * 1)(text)) == 0
        out = (fmi2String * 1)()
        assert slave.fmu.fmi2GetString(slave.fmu.component, vr, 1, out) == 0
        assert ctypes.cast(out[0], ctypes.c_char_p).value == text


def test_state_functions_work_in_every_state_they_are_allowed_in(fmu_paths, open_slave):
    """A state saved before initialisation, restored after a run, is the instance before initialisation again (its
    parameters too); a state saved in the error state brings back the error state; round trips are bit for bit."""
    slave = open_slave(fmu_paths["arm"], "arm")
    early = slave.fmu.getFMUstate()  # instantiated: nothing built yet
    slave.initialize({"m2": 1.5})
    for k in range(20):
        slave.set_many({"tau[1]": 0.01 * k})
        slave.step(k * 1e-3, 1e-3)
    late = slave.fmu.getFMUstate()
    after = slave.get("q[1]", "q[2]")
    slave.fmu.setFMUstate(early)
    with pytest.raises(FMICallException):  # instantiated again: no step before initialisation
        slave.step(0.02, 1e-3)
    slave.fmu.setFMUstate(early)
    slave.initialize()  # m2 is its start value again: the run differs from the one with m2 = 1.5
    for k in range(20):
        slave.set_many({"tau[1]": 0.01 * k})
        slave.step(k * 1e-3, 1e-3)
    assert slave.get("q[1]", "q[2]") != after
    slave.fmu.setFMUstate(late)
    assert slave.get("q[1]", "q[2]") == after
    restored = slave.fmu.deSerializeFMUstate(slave.fmu.serializeFMUstate(late))
    slave.fmu.setFMUstate(restored)
    assert slave.get("q[1]", "q[2]") == after and math.isfinite(after[0])
