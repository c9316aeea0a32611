"""Shared fixtures: the four FMUs built once per test session, and a small fmpy wrapper to drive one; and the
session's own temporary directory, which every test and every process a test starts uses (TMPDIR), and which
must hold nothing of the project's when the session ends."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

# before anything asks where temporary files go (pytest's tmp_path among them): a folder of this session's own, so
# that what the session leaves there is counted alone, whatever else runs on the machine
_REAL_TEMPORARY = tempfile.gettempdir()
SESSION_TEMPORARY = tempfile.mkdtemp(prefix="phri-tests-", dir=_REAL_TEMPORARY)
os.environ["TMPDIR"] = SESSION_TEMPORARY
tempfile.tempdir = None

import signal

# A shell without job control starts a background command with SIGINT ignored ('pytest &', nohup), and Python then
# keeps it ignored: the tests start from the state a terminal gives, where Ctrl-C raises KeyboardInterrupt
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from components import human, rbf_training
from fmus import build


@pytest.fixture(scope="session")
def fmu_paths(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("fmus")
    return {name: build.build(name, out) for name in build.FMU_SPECS}


@pytest.fixture(scope="session")
def fmu3_paths(tmp_path_factory) -> dict[str, Path]:
    """The product's components as FMI 3.0 FMUs (python -m fmus build --fmi 3)."""
    out = tmp_path_factory.mktemp("fmus3")
    return {name: build.build(name, out, fmi=3) for name in build.FMU_SPECS}


@pytest.fixture(scope="session")
def network_file(tmp_path_factory) -> Path:
    """A network trained on the paper's human: x_Hd = x − f/K_H(x), inputs (f, x)."""
    rng = np.random.default_rng(1)
    K = human.PaperSineStiffness()
    f, x = rng.uniform(-0.6, 0.6, 3000), rng.uniform(-0.07, 0.07, 3000)
    y = np.array([human.static_intention(fi, xi, K) for fi, xi in zip(f, x)])
    Z = np.column_stack([f, x])
    net = rbf_training.fit_least_squares(rbf_training.grid_for_data(("f", "x"), Z, 9, width_scale=0.8), Z, y)
    return net.save(tmp_path_factory.mktemp("network") / "network.npz")


TEST_FMUS = Path(__file__).parent / "models"


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory) -> dict[str, Path]:
    """Tiny FMUs with known answers (an integrator, a gain) and one that fails on purpose, for testing the master."""
    out = tmp_path_factory.mktemp("test_fmus")
    return {name: build.build_fmu(TEST_FMUS / f"phri_test_{name}.py", out) for name in ("integrator", "gain", "faulty")}


@pytest.fixture(scope="session")
def typed_fmus(tmp_path_factory) -> dict[str, Path]:
    """FMUs with ports of every FMI 2.0 type: a counter (Integer, Boolean, String, Real outputs) and a gate (Real,
    Boolean, Integer and String inputs)."""
    out = tmp_path_factory.mktemp("typed_fmus")
    return {name: build.build_fmu(TEST_FMUS / f"phri_test_{name}.py", out) for name in ("counter", "gate")}


@pytest.fixture(scope="session")
def fmi3_fmus(tmp_path_factory) -> dict[str, Path]:
    """FMI 3.0 co-simulation FMUs of a user's own, built with pythonfmu3: an array gain
    (tests/models/phri_test_array3.py)."""
    from pythonfmu3.builder import FmuBuilder

    out = tmp_path_factory.mktemp("fmi3_fmus")
    return {"array3": Path(FmuBuilder.build_FMU(TEST_FMUS / "phri_test_array3.py", dest=out))}


@pytest.fixture(scope="session")
def c_fmus(tmp_path_factory) -> dict[str, Path]:
    """FMUs written in C (tests/models/c), built here: a bouncing ball (Model Exchange and co-simulation), a clock
    with time events and an Enumeration, a first-order lag with Real, Boolean and Integer inputs (Model Exchange),
    and the co-simulation models of tests/c_fmus.py's CS_FMUS and LOOP_FMUS."""
    from c_fmus import ALL_C_FMUS, build_c_fmu

    out = tmp_path_factory.mktemp("c_fmus")
    return {name: build_c_fmu(name, out) for name in ALL_C_FMUS}


class Slave:
    """One FMU instance through fmpy's FMU2Slave, addressed by variable names."""

    def __init__(self, path: Path, instance_name: str, logging: bool = True) -> None:
        self.description = read_model_description(str(path))
        self.directory = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.types = {v.name: v.type for v in self.description.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.description.guid,
            unzipDirectory=self.directory,
            modelIdentifier=self.description.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate(loggingOn=logging)

    def initialize(self, parameters: dict | None = None, start_time: float = 0.0) -> "Slave":
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        for name, value in (parameters or {}).items():
            self.set(name, value)
        self.fmu.exitInitializationMode()
        return self

    def set(self, name: str, value) -> None:
        kind = self.types[name]
        setter = {
            "Real": self.fmu.setReal,
            "Integer": self.fmu.setInteger,
            "Boolean": self.fmu.setBoolean,
            "String": self.fmu.setString,
        }[kind]
        setter([self.vr[name]], [value])

    def set_many(self, values: dict[str, float]) -> None:
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def step(self, t: float, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:
            pass  # an instance that failed may refuse to terminate; it is freed all the same
        self.fmu.freeInstance()
        shutil.rmtree(self.directory, ignore_errors=True)


@pytest.fixture
def open_slave():
    """Open FMU instances for a test; all are closed and their folders removed afterwards."""
    opened: list[Slave] = []

    def _open(path: Path, instance_name: str = "instance", logging: bool = True) -> Slave:
        slave = Slave(path, instance_name, logging)
        opened.append(slave)
        return slave

    yield _open
    for slave in opened:
        slave.close()


@pytest.fixture(scope="session", autouse=True)
def no_litter():
    """At the end of the session: after the clean-up that any next command does (the folders of killed processes,
    by their makers' records), the session's temporary directory holds nothing but pytest's own folder: no
    results, extraction, staging or API folder of the project's was left by a test or a process it started. The
    directory then goes, unless a test failed (its folders are kept to look at)."""
    yield
    import gc

    from orchestrator.core.fmi.archive import release_extractions
    from orchestrator.process.owners import clean_temporary

    gc.collect()  # the API's temporary folders of results no test holds any more
    release_extractions()  # what this process kept for its runs (its exit would remove them)
    clean_temporary(Path(SESSION_TEMPORARY))
    left = sorted(name for name in os.listdir(SESSION_TEMPORARY) if not name.startswith("pytest-of-"))
    assert left == [], f"the tests left {len(left)} entries in {SESSION_TEMPORARY}: {left[:10]}"


def pytest_sessionfinish(session, exitstatus):
    if exitstatus == 0:
        shutil.rmtree(SESSION_TEMPORARY, ignore_errors=True)


#: the tests' tiers (pyproject.toml declares the markers; --strict-markers refuses any other): each test gets the
#: markers of what it needs, found from its fixtures and its module, so that a new test is marked as it is written
_C_HOST_FIXTURES = {"c_host", "c_host3", "fmi_check", "embedding_host"}
_INTEROP_MODULES = {"test_interop"}
_DASK_MODULES = {"test_sweep", "test_sweep_provenance"}
#: tests whose call took more than 0.75 s in a full run (`python -m pytest --durations=0`, see docs/development.md)
_SLOW = Path(__file__).with_name("slow_tests.txt")


def pytest_collection_modifyitems(config, items):
    slow = {line.strip() for line in _SLOW.read_text().splitlines() if line.strip() and not line.startswith("#")}
    for item in items:
        name, module = item.name.lower(), item.module.__name__
        fixtures = set(getattr(item, "fixturenames", ()))
        if "valgrind" in name:
            item.add_marker(pytest.mark.valgrind)
        if fixtures & _C_HOST_FIXTURES:
            item.add_marker(pytest.mark.c_host)
        if module in _INTEROP_MODULES or "libcosim" in name or "ecos" in name:
            item.add_marker(pytest.mark.interop)
        if module in _DASK_MODULES:
            item.add_marker(pytest.mark.dask)
        if item.nodeid.split("[")[0] in slow or item.nodeid in slow:
            item.add_marker(pytest.mark.slow)


@pytest.fixture(autouse=True)
def signals_as_they_were(request):
    """Every test leaves this process's signals as it found them: the main thread's mask, and the handlers of the
    signals the orchestrator takes. A test that left SIGINT blocked made a later test's Ctrl-C vanish, and the
    subprocesses of later tests inherit both."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    taken = (signal.SIGINT, signal.SIGTERM, signal.SIGALRM)
    before = (signal.pthread_sigmask(signal.SIG_BLOCK, []), [signal.getsignal(s) for s in taken])
    yield
    after = (signal.pthread_sigmask(signal.SIG_BLOCK, []), [signal.getsignal(s) for s in taken])
    assert after == before, f"{request.node.nodeid} left the signals as {after}, found them as {before}"
