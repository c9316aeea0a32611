"""The FMUs outside this project: in a plain C host (dlopen RTLD_NOW | RTLD_LOCAL, a clean environment, nothing
preloaded, no Python of its own), several at once, unloaded and loaded again, under valgrind, and in a fresh venv that
has only fmpy."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from c_hosts import CLEAN_ENV, Fmu, compile_host, unpack
from components import arm
from components.axis import InteractionAxis
from fmus import binaries

H = 1e-3
STEPS = 200
Q0 = arm.PAPER_Q0
AXIS = InteractionAxis.tangent_at(arm.forward_kinematics(Q0))
#: every function of FMI 2.0 co-simulation a host may look up
FMI2_CS_FUNCTIONS = (
    "fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance fmi2SetupExperiment "
    "fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset fmi2GetReal fmi2GetInteger "
    "fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean fmi2SetString fmi2GetFMUstate "
    "fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate "
    "fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep "
    "fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus"
).split()


@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> Path:
    """The C host of tests/host/fmi_host.c."""
    return compile_host("fmi_host", tmp_path_factory.mktemp("host"))


@pytest.fixture(scope="session")
def unpacked(fmu_paths, tmp_path_factory) -> dict[str, Path]:
    """Each FMU extracted into a folder of its own, as a host does."""
    return unpack(fmu_paths, tmp_path_factory.mktemp("unpacked"))


def _set_lines(instance: str, fmu: Fmu, parameters: dict) -> list[str]:
    lines = []
    for name, value in parameters.items():
        kind = fmu.variables[name].type.lower()
        text = str(int(value)) if kind == "boolean" else (repr(float(value)) if kind == "real" else str(value))
        lines.append(f"{kind} {instance} {fmu.vr(name)} {text}")
    return lines


def run_host(
    c_host: Path, script: str, tmp_path: Path, env: dict | None = None, tool: list[str] = ()
) -> subprocess.CompletedProcess:
    path = tmp_path / f"script-{abs(hash(script))}.txt"
    path.write_text(script)
    return subprocess.run(
        [*tool, str(c_host), str(path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=CLEAN_ENV if env is None else env,
        timeout=600,
    )


def host_run(
    c_host: Path, fmu: Fmu, parameters: dict, inputs: dict[str, np.ndarray], tmp_path: Path, env: dict | None = None
) -> np.ndarray:
    """One instance in the C host: parameters, then per step the inputs set, the Real outputs recorded, a step."""
    table = tmp_path / f"inputs-{fmu.identifier}.txt"
    names = list(inputs)
    rows = np.column_stack([inputs[n] for n in names])
    table.write_text(
        " ".join(str(fmu.vr(n)) for n in names)
        + "\n"
        + "".join(" ".join(repr(float(v)) for v in row) + "\n" for row in rows)
    )
    out = tmp_path / f"out-{fmu.identifier}.csv"
    script = "\n".join(
        [
            f"load F {fmu.folder} {fmu.identifier}",
            f"instantiate i F {fmu.md.guid}",
            "setup i 0 1",
            *_set_lines("i", fmu, parameters),
            "ready i",
            f"inputs i {table}",
            "record i " + " ".join(str(fmu.vr(n)) for n in fmu.outputs()),
            f"run 0 {H!r} {len(rows) - 1} {out}",
            "free i",
            "unload F",
            "",
        ]
    )
    done = run_host(c_host, script, tmp_path, env)
    assert done.returncode == 0, done.stderr
    return np.loadtxt(out, delimiter=",", ndmin=2)[:, 1:]


def fmpy_run(fmu: Fmu, parameters: dict, inputs: dict[str, np.ndarray]) -> np.ndarray:
    """The same in this process through fmpy."""
    slave = FMU2Slave(
        guid=fmu.md.guid, unzipDirectory=str(fmu.folder), modelIdentifier=fmu.identifier, instanceName="i"
    )
    slave.instantiate(loggingOn=True)
    slave.setupExperiment(startTime=0.0, stopTime=1.0)
    slave.enterInitializationMode()
    for name, value in parameters.items():
        setter = {
            "Real": slave.setReal,
            "Integer": slave.setInteger,
            "Boolean": slave.setBoolean,
            "String": slave.setString,
        }[fmu.variables[name].type]
        setter([fmu.vr(name)], [value])
    slave.exitInitializationMode()
    in_vr = [fmu.vr(n) for n in inputs]
    out_vr = [fmu.vr(n) for n in fmu.outputs()]
    rows = np.column_stack(list(inputs.values()))
    records = []
    for n, row in enumerate(rows):
        slave.setReal(in_vr, list(row))
        records.append(slave.getReal(out_vr))
        if n < len(rows) - 1:
            slave.doStep(currentCommunicationPoint=n * H, communicationStepSize=H)
    slave.terminate()
    slave.freeInstance()
    return np.array(records)


def _inputs(name: str) -> dict[str, np.ndarray]:
    """Plausible inputs of each FMU over STEPS steps: the arm near q0, the human's partner along the axis."""
    t = np.arange(STEPS + 1) * H
    s, s_dot, s_ddot = 0.03 * np.sin(3 * t), 0.09 * np.cos(3 * t), -0.27 * np.sin(3 * t)
    points = np.array([AXIS.point(v) for v in s])
    along = np.array(AXIS.direction)
    force = 0.2 * np.cos(2 * t) + 0.05
    if name == "arm":
        return {
            "tau[1]": 0.02 * np.sin(4 * t),
            "tau[2]": -0.01 * np.cos(5 * t),
            "f[1]": force * along[0],
            "f[2]": force * along[1],
        }
    if name in ("human", "human_full"):
        return {
            "x[1]": points[:, 0],
            "x[2]": points[:, 1],
            "x_dot[1]": s_dot * along[0],
            "x_dot[2]": s_dot * along[1],
            "x_ddot[1]": s_ddot * along[0],
            "x_ddot[2]": s_ddot * along[1],
        }
    if name == "estimator":
        return {
            "f[1]": force * along[0],
            "f[2]": force * along[1],
            "x[1]": points[:, 0],
            "x[2]": points[:, 1],
            "x_dot[1]": s_dot * along[0],
            "x_dot[2]": s_dot * along[1],
        }
    if name == "sensor":
        q = np.column_stack([Q0[0] + 0.05 * np.sin(2 * t), Q0[1] + 0.04 * np.sin(3 * t)])
        q_dot = np.column_stack([0.1 * np.cos(2 * t), 0.12 * np.cos(3 * t)])
        x = np.array([arm.forward_kinematics(qi) for qi in q])
        x_dot = np.array([arm.end_effector_velocity(qi, wi) for qi, wi in zip(q, q_dot)])
        return {
            "f[1]": force * along[0],
            "f[2]": force * along[1],
            "q[1]": q[:, 0],
            "q[2]": q[:, 1],
            "q_dot[1]": q_dot[:, 0],
            "q_dot[2]": q_dot[:, 1],
            "x[1]": x[:, 0],
            "x[2]": x[:, 1],
            "x_dot[1]": x_dot[:, 0],
            "x_dot[2]": x_dot[:, 1],
        }
    q = np.column_stack([Q0[0] + 0.05 * np.sin(2 * t), Q0[1] + 0.04 * np.sin(3 * t)])
    q_dot = np.column_stack([0.1 * np.cos(2 * t), 0.12 * np.cos(3 * t)])
    x = np.array([arm.forward_kinematics(qi) for qi in q])
    x_dot = np.array([arm.end_effector_velocity(qi, wi) for qi, wi in zip(q, q_dot)])
    return {
        "q[1]": q[:, 0],
        "q[2]": q[:, 1],
        "q_dot[1]": q_dot[:, 0],
        "q_dot[2]": q_dot[:, 1],
        "x[1]": x[:, 0],
        "x[2]": x[:, 1],
        "x_dot[1]": x_dot[:, 0],
        "x_dot[2]": x_dot[:, 1],
        "f[1]": force * along[0],
        "f[2]": force * along[1],
        "x_hat_Hd": s,
    }


CASES = {
    "arm": ("arm", {"m2": 1.2, "substeps": 4}),
    "human": ("human", {"stiffness_scale": 1.5}),
    "human_full": ("human_full", {"M_H": 0.05, "C_H": 0.3}),
    "estimator": ("estimator", {"inputs": "f,x"}),
    "controller_impedance": ("controller", {"mode": "impedance"}),
    "controller_intention": ("controller", {"mode": "intention", "filter_omega": 500.0}),
    "controller_adaptive": ("controller", {"mode": "intention", "adaptive": True, "Gamma": 0.5}),
    "sensor": (
        "sensor",
        {
            "force_noise_std": 0.05,
            "force_bandwidth": 100.0,
            "force_resolution": 0.002,
            "encoder_counts": 65536,
            "delay_steps": 2,
            "seed": 5,
        },
    ),
}


def test_the_binary_references_no_python_symbol_and_exports_fmi(unpacked):
    for name, folder in unpacked.items():
        fmu = Fmu(folder)
        binary = folder / "binaries" / "linux64" / f"{fmu.identifier}.so"
        undefined, defined = (
            subprocess.run(
                ["nm", "-D", kind, "--format=just-symbols", str(binary)], capture_output=True, text=True, check=True
            ).stdout.split()
            for kind in ("--undefined-only", "--defined-only")
        )
        assert undefined and not [s for s in undefined if s.startswith(("Py", "_Py"))], name
        assert sorted(defined) == sorted(FMI2_CS_FUNCTIONS), name  # the FMI functions, nothing else


@pytest.mark.parametrize("case", list(CASES))
def test_each_fmu_gives_in_a_c_host_what_it_gives_in_fmpy(case, unpacked, c_host, network_file, tmp_path):
    """Same FMU, same inputs, a plain C host in a clean environment and fmpy here: 1e-12 relative."""
    name, parameters = CASES[case]
    if name == "estimator":
        parameters = {**parameters, "network_file": str(network_file)}
    fmu = Fmu(unpacked[name])
    inputs = _inputs(name)
    in_c = host_run(c_host, fmu, parameters, inputs, tmp_path)
    here = fmpy_run(fmu, parameters, inputs)
    assert in_c.shape == here.shape == (STEPS + 1, len(fmu.outputs()))
    scale = np.abs(here).max(axis=0)
    np.testing.assert_allclose(in_c, here, rtol=1e-12, atol=1e-15)
    assert np.all(scale[np.abs(here).max(axis=0) > 0] > 0)
    assert np.isfinite(in_c).all() and np.abs(in_c).max() > 0


def _all_fmus_script(unpacked: dict[str, Path], out: Path, reload: bool = True) -> str:
    """Every FMU loaded at once, two instances of the arm, all stepped together, freed, unloaded; then the arm loaded
    and run again."""
    lines = []
    fmus = {name: Fmu(folder) for name, folder in unpacked.items()}
    for name, fmu in fmus.items():
        lines.append(f"load {name} {fmu.folder} {fmu.identifier}")
    for name, fmu in fmus.items():
        lines.append(f"instantiate {name}1 {name} {fmu.md.guid}")
    arm_fmu = fmus["arm"]
    lines.append(f"instantiate arm2 arm {arm_fmu.md.guid}")
    for instance in [f"{n}1" for n in fmus] + ["arm2"]:
        lines.append(f"setup {instance} 0 1")
    lines += _set_lines("arm2", arm_fmu, {"m2": 2.0})
    for instance in [f"{n}1" for n in fmus] + ["arm2"]:
        lines.append(f"ready {instance}")
    lines.append(f"real arm1 {arm_fmu.vr('tau[1]')} 0.05")
    lines.append(f"real arm2 {arm_fmu.vr('tau[1]')} 0.05")
    lines.append(f"record arm1 {arm_fmu.vr('q[1]')} {arm_fmu.vr('q[2]')}")
    lines.append(f"record arm2 {arm_fmu.vr('q[1]')} {arm_fmu.vr('q[2]')}")
    lines.append(f"run 0 {H!r} 100 {out}")
    for instance in [f"{n}1" for n in fmus] + ["arm2"]:
        lines.append(f"free {instance}")
    for name in fmus:
        lines.append(f"unload {name}")
    if reload:
        lines += [
            f"load again {arm_fmu.folder} {arm_fmu.identifier}",
            f"instantiate arm3 again {arm_fmu.md.guid}",
            "setup arm3 0 1",
            "ready arm3",
            f"real arm3 {arm_fmu.vr('tau[1]')} 0.05",
            f"record arm3 {arm_fmu.vr('q[1]')} {arm_fmu.vr('q[2]')}",
            f"run 0 {H!r} 100 {out}.again",
            "free arm3",
            "unload again",
        ]
    return "\n".join(lines) + "\n"


def test_every_fmu_at_once_two_instances_and_a_reload_in_a_c_host(unpacked, c_host, tmp_path):
    out = tmp_path / "together.csv"
    done = run_host(c_host, _all_fmus_script(unpacked, out), tmp_path)
    assert done.returncode == 0, done.stderr
    together = np.loadtxt(out, delimiter=",")
    again = np.loadtxt(f"{out}.again", delimiter=",")
    # arm1 (paper arm) and arm2 (m2 = 2 kg) are independent; the reloaded arm gives arm1's numbers exactly
    assert np.abs(together[-1, 1:3] - together[-1, 3:5]).max() > 1e-6
    np.testing.assert_array_equal(again[:, 1:3], together[:, 1:3])


def test_the_c_host_exits_cleanly_twenty_times_in_twenty(unpacked, c_host, tmp_path):
    script = _all_fmus_script(unpacked, tmp_path / "run.csv")
    codes = [run_host(c_host, script, tmp_path).returncode for _ in range(20)]
    assert codes == [0] * 20


def test_valgrind_finds_no_invalid_access(unpacked, c_host, tmp_path):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (the README's test command installs it with apt-get as root)")
    log = tmp_path / "valgrind.log"
    done = run_host(
        c_host,
        _all_fmus_script(unpacked, tmp_path / "run.csv", reload=True),
        tmp_path,
        tool=[valgrind, "--error-exitcode=9", f"--log-file={log}"],
    )
    report = log.read_text()
    assert done.returncode == 0, report[-3000:] + done.stderr[-2000:]
    assert "Invalid read" not in report and "Invalid write" not in report and "Invalid free" not in report
    assert "ERROR SUMMARY: 0 errors" in report


def test_a_python_that_cannot_be_found_is_one_logged_line_and_no_instance(unpacked, c_host, tmp_path):
    fmu = Fmu(unpacked["human"])
    script = f"load F {fmu.folder} {fmu.identifier}\nexpect-no-instance h F {fmu.md.guid}\nunload F\n"
    done = run_host(c_host, script, tmp_path, env={**CLEAN_ENV, "PHRI_FMU_PYTHON": "/nowhere/libpython3.11.so.1.0"})
    assert done.returncode == 0, done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("[3 ")]
    assert len(errors) == 1, done.stderr
    assert "no usable Python 3.11" in errors[0] and "/nowhere/libpython3.11.so.1.0" in errors[0]
    assert "Set PHRI_FMU_PYTHON" in errors[0]


def test_the_fmus_record_no_path_of_the_build_machine(unpacked):
    """A path recorded at build could name, on another machine, a file another user can create there."""
    for name, folder in unpacked.items():
        config = (folder / "resources" / "phri_fmu.cfg").read_text()
        entries = dict(line.split("=", 1) for line in config.splitlines() if line and not line.startswith("#"))
        assert set(entries) == {"python_version", "package", "module", "class", "guid"}, name
        assert not any("/" in value for value in entries.values()), config
        loader = (folder / "binaries" / "linux64" / f"{Fmu(folder).identifier}.so").read_bytes()
        assert sys.base_prefix.encode() not in loader and str(Path.home()).encode() + b"/" not in loader, name


def _machine_python() -> str:
    """The system's libpython3.11 as the dynamic loader finds it (Debian's package libpython3.11)."""
    listing = subprocess.run(["/sbin/ldconfig", "-p"], capture_output=True, text=True).stdout
    found = [line.split("=>")[-1].strip() for line in listing.splitlines() if "libpython3.11.so.1.0 " in line]
    if not found:
        if os.geteuid() == 0:
            pytest.fail("the system's libpython3.11 is missing: the README's test command installs it as root")
        pytest.skip(
            "the system's libpython3.11 is missing (the README's test command installs it with apt-get as root)"
        )
    return found[0]


def test_a_clean_host_runs_the_fmus_on_the_machines_own_python(unpacked, c_host, tmp_path):
    """Nothing set, nothing recorded: the libpython3.11 on the dynamic loader's search path, with the standard
    library of its prefix (/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0 → /usr)."""
    _machine_python()
    fmu = Fmu(unpacked["human"])
    inputs = _inputs("human")
    expected = fmpy_run(fmu, {}, inputs)
    np.testing.assert_allclose(host_run(c_host, fmu, {}, inputs, tmp_path), expected, rtol=1e-12, atol=1e-15)


def test_phri_fmu_python_names_a_library_in_any_folder_or_a_prefix(unpacked, c_host, tmp_path):
    """The library itself, its prefix, or a copy of it in a folder not called lib (the prefix is the first folder
    above it with lib/python3.11/os.py); a copy with no standard library above it is one line naming
    PHRI_FMU_PYTHONHOME, which then makes it run."""
    here = binaries.building_python()
    library = here["libpython"] or _machine_python()
    prefix = here["python_home"] if here["libpython"] else "/usr"
    stdlib = Path(prefix) / "lib" / "python3.11"
    fmu = Fmu(unpacked["human"])
    inputs = _inputs("human")
    expected = fmpy_run(fmu, {}, inputs)
    anywhere = tmp_path / "py"
    (anywhere / "lib").mkdir(parents=True)
    (anywhere / "lib" / "python3.11").symlink_to(stdlib)
    shutil.copy(library, anywhere / "libpython3.11.so.1.0")  # beside lib/, not in it
    for named in (library, prefix, str(anywhere / "libpython3.11.so.1.0")):
        env = {**CLEAN_ENV, "PHRI_FMU_PYTHON": named}
        np.testing.assert_allclose(host_run(c_host, fmu, {}, inputs, tmp_path, env), expected, rtol=1e-12, atol=1e-15)
    lonely = tmp_path / "lonely"
    lonely.mkdir()
    shutil.copy(library, lonely / "libpython3.11.so.1.0")
    env = {**CLEAN_ENV, "PHRI_FMU_PYTHON": str(lonely / "libpython3.11.so.1.0")}
    script = f"load F {fmu.folder} {fmu.identifier}\nexpect-no-instance h F {fmu.md.guid}\nunload F\n"
    done = run_host(c_host, script, tmp_path, env=env)
    assert done.returncode == 0, done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("[3 ")]
    assert len(errors) == 1 and "holds a standard library" in errors[0] and "PHRI_FMU_PYTHONHOME" in errors[0], errors
    env["PHRI_FMU_PYTHONHOME"] = prefix
    np.testing.assert_allclose(host_run(c_host, fmu, {}, inputs, tmp_path, env), expected, rtol=1e-12, atol=1e-15)


FRESH_VENV_CHECK = r'''
"""Run in a venv that has fmpy and nothing of phri-cosim: two FMUs and two instances of one at once, from two
threads, unloaded and loaded again; no module of one FMU in another, none on the top level."""
import json, sys, threading
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

arm_path, controller_path = sys.argv[1], sys.argv[2]
try:
    import components  # noqa: F401
    sys.exit("the project is importable here")
except ImportError:
    pass

def open_fmu(path, name):
    md = read_model_description(path)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave, {v.name: v.valueReference for v in md.modelVariables}

def run_arm(slave, vr, steps, out, key):
    slave.setReal([vr["tau[1]"]], [0.05])
    for n in range(steps):
        slave.doStep(n * 1e-3, 1e-3)
    out[key] = slave.getReal([vr["q[1]"], vr["q[2]"]])

results = {}
arm1, arm_vr = open_fmu(arm_path, "arm1")
arm2, _ = open_fmu(arm_path, "arm2")
controller, controller_vr = open_fmu(controller_path, "ctrl")
threads = [threading.Thread(target=run_arm, args=(arm1, arm_vr, 300, results, "thread1")),
           threading.Thread(target=run_arm, args=(arm2, arm_vr, 300, results, "thread2"))]
for thread in threads:
    thread.start()
for thread in threads:
    thread.join()
results["controller_tau"] = controller.getReal([controller_vr["tau[1]"], controller_vr["tau[2]"]])
for slave in (arm1, arm2, controller):
    slave.terminate()
    slave.freeInstance()
again, _ = open_fmu(arm_path, "again")
run_arm(again, arm_vr, 300, results, "reloaded")
again.terminate()
again.freeInstance()
results["top_level"] = sorted(m for m in sys.modules if m.split(".")[0] in ("components", "phri_fmu_base", "phri_fmu_ports", "phri_fmu_access", "phri_fmu_state", "phri_fmu_errors", "phri_fmu_units", "description2", "pythonfmu"))
results["packages"] = sorted({m.split(".")[0] for m in sys.modules
                              if m.startswith("_phri_") and not m.startswith("_phri_fmu_bootstrap")})
results["numpy_in_fmu"] = sorted(m for m in sys.modules if m.startswith("_phri_") and "numpy" in m)
print(json.dumps(results))
'''


@pytest.fixture(scope="session")
def fresh_venv(tmp_path_factory) -> Path:
    """A new virtual environment with fmpy only (installed by pip from the package index or its cache)."""
    folder = tmp_path_factory.mktemp("venv-fmpy")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True)
    python = folder / "bin" / "python"
    done = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "fmpy"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return python


def test_fmus_in_a_fresh_venv_with_only_fmpy(fmu_paths, fresh_venv, tmp_path):
    script = tmp_path / "check.py"
    script.write_text(FRESH_VENV_CHECK)
    done = subprocess.run(
        [str(fresh_venv), str(script), str(fmu_paths["arm"]), str(fmu_paths["controller"])],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
        env={"PATH": os.environ["PATH"]},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    import json

    results = json.loads(done.stdout.strip().splitlines()[-1])
    assert results["thread1"] == results["thread2"] == results["reloaded"]
    assert all(math.isfinite(v) for v in results["controller_tau"])
    assert results["top_level"] == []
    assert len(results["packages"]) == 2 and results["numpy_in_fmu"] == []


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    """The small scenario's predicting wiring as an SSP package, with its Jacobi reference traces."""
    from orchestrator.interop.ssp import export
    from orchestrator.scenario import load

    out = tmp_path_factory.mktemp("exported")
    export(load(Path(__file__).parent / "scenarios" / "small.yaml"), out)
    return out


def test_the_container_of_the_exported_package_runs_in_a_c_host_as_the_jacobi_master(exported, c_host, tmp_path):
    """`python -m orchestrator container` combines the four FMUs, with the package's parameter sets, into one FMU
    (fmu-manipulation-toolbox); in the C host it gives the orchestrator's Jacobi trace (reference.csv)."""
    target = tmp_path / "system-container.fmu"
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "container", str(exported), "--out", str(target)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"wrote {target}"
    with zipfile.ZipFile(target) as archive:
        archive.extractall(tmp_path / "container")
    container = Fmu(tmp_path / "container")
    header = (exported / "reference.csv").read_text().splitlines()[0].split(",")
    reference = np.loadtxt(exported / "reference.csv", delimiter=",", skiprows=1)
    assert [v for v in container.outputs()] == header[1:]
    out = tmp_path / "container.csv"
    steps = len(reference) - 1
    step = float(reference[1, 0] - reference[0, 0])
    script = "\n".join(
        [
            f"load C {container.folder} {container.identifier}",
            f"instantiate c C {container.md.guid}",
            f"setup c 0 {float(reference[-1, 0])!r}",
            "ready c",
            "record c " + " ".join(str(container.vr(n)) for n in header[1:]),
            f"run 0 {step!r} {steps} {out}",
            "free c",
            "unload C",
            "",
        ]
    )
    ran = run_host(c_host, script, tmp_path)
    assert ran.returncode == 0, ran.stderr
    trace = np.loadtxt(out, delimiter=",")
    np.testing.assert_allclose(trace[:, 0], reference[:, 0], rtol=0, atol=1e-12)
    span = np.ptp(reference[:, 1:], axis=0)
    span[span == 0] = 1.0
    assert (np.abs(trace[:, 1:] - reference[:, 1:]).max(axis=0) / span).max() <= 1e-12
    assert np.abs(reference[:, 1:]).max() > 0


def test_a_container_written_into_its_export_folder_is_listed_there_and_the_export_reruns(exported, tmp_path):
    """The default target is the export's folder, a results folder: the container is written under its lock and
    listed in its marker, so that the next export replaces the folder with it (not refused as a stranger's file)."""
    from orchestrator.storage import manifest

    folder = shutil.copytree(exported, tmp_path / "exported")
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "container", str(folder)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert manifest.complete(folder) and "container.fmu" in manifest.read(folder).entries
    again = subprocess.run(
        [
            sys.executable,
            "-m",
            "orchestrator",
            "export-ssp",
            str(Path(__file__).parent / "scenarios" / "small.yaml"),
            "--out",
            str(folder),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert again.returncode == 0, again.stderr
    assert (folder / "system.ssp").is_file() and not (folder / "container.fmu").exists()


def test_the_container_waits_for_no_export_it_would_race(exported, tmp_path):
    """While a command writes the export's folder (its lock held), the container is refused, not built from a
    package about to be replaced."""
    from orchestrator.storage.locks import FolderLock

    folder = shutil.copytree(exported, tmp_path / "exported")
    with FolderLock(folder):
        done = subprocess.run(
            [sys.executable, "-m", "orchestrator", "container", str(folder)],
            capture_output=True,
            text=True,
            timeout=300,
        )
    assert done.returncode == 2 and done.stderr.strip().splitlines() == [
        (
            f"error: {folder}: another run writes there now (PID {os.getpid()}); wait for it to end or choose another "
            "--out"
        )
    ]
    assert not (folder / "container.fmu").exists()


def test_the_container_command_without_a_package_is_one_line(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "container", str(tmp_path / "absent")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [f"error: {tmp_path / 'absent' / 'system.ssp'}: SSP file not found"]
