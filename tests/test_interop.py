"""The same system in other FMI tools: the SSP export, libcosim, Ecos, fmpy.ssp, run-ssp, and swapping a component."""

from __future__ import annotations

import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.ssp.ssd import read_ssd, read_ssv

from orchestrator.interop import engines
from orchestrator.interop.ssp import export, read_ssp
from orchestrator.scenario import load
from orchestrator.storage.results import read_csv

HERE = Path(__file__).parent
REPO = HERE.parent
SMALL = HERE / "scenarios" / "small.yaml"


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp")
    ssp_path, reference = export(load(SMALL), out)
    return ssp_path, reference, out / "reference_after_inputs.csv"


def _close(trace: engines.Trace, reference: Path) -> np.ndarray:
    """max |engine − reference| per signal, in units of the signal's range, over every step after the start."""
    names, values = read_csv(reference)
    assert trace.names == names[1:]
    np.testing.assert_allclose(trace.time, values[1:, 0], rtol=0, atol=1e-12)
    span = np.ptp(values[:, 1:], axis=0)
    span[span == 0] = 1.0
    return np.abs(trace.values - values[1:, 1:]).max(axis=0) / span


def test_the_package_validates_against_the_ssp_schemas(package):
    ssp_path, _, _ = package
    ssd = read_ssd(str(ssp_path), validate=True)
    assert [c.name for c in ssd.system.elements] == ["arm", "human", "estimator", "controller"]
    with zipfile.ZipFile(ssp_path) as archive:
        sets = [n for n in archive.namelist() if n.endswith(".ssv")]
        assert "resources/controller.ssv" in sets
        for name in sets:
            (tmp := Path(ssp_path).with_name(Path(name).name)).write_bytes(archive.read(name))
            assert read_ssv(str(tmp), validate=True).name == "initialValues"  # the schema of SSP 1.0 ParameterValues
        assert "resources/PhriEstimator.fmu" in archive.namelist()


def test_the_estimator_in_the_package_carries_its_network(package, tmp_path):
    ssp_path, _, _ = package
    with zipfile.ZipFile(ssp_path) as archive:
        archive.extract("resources/PhriEstimator.fmu", tmp_path)
        assert b"network_file" not in archive.read("resources/estimator.ssv")
    with zipfile.ZipFile(tmp_path / "resources" / "PhriEstimator.fmu") as estimator:
        assert "resources/network.npz" in estimator.namelist()


def test_libcosim_runs_the_package_and_matches_the_reference(package):
    ssp_path, reference, _ = package
    system = read_ssp(ssp_path)
    system.cleanup()
    names = read_csv(reference)[0][1:]
    trace = engines.run_libcosim(ssp_path, names, system.step, system.stop, system.start)
    assert trace.steps == 400
    assert _close(trace, reference).max() < 1e-9


def needs_libtbb() -> None:
    """Ecos loads Debian's libtbb12 when imported; a user who is not root may not have it (the README's test command
    installs it as root): then the Ecos tests are skipped, with this reason in pytest's summary."""
    try:
        import ecospy.EcosSimulation  # noqa: F401
    except OSError as error:
        pytest.skip(
            f"Ecos needs Debian's libtbb12, which this machine lacks ({error}); as root: apt-get install libtbb12"
        )


def test_ecos_runs_the_package_and_matches_the_reference(package):
    """Ecos samples after the new inputs are set: it is compared with the reference sampled the same way."""
    needs_libtbb()
    ssp_path, _, after_inputs = package
    system = read_ssp(ssp_path)
    system.cleanup()
    names = read_csv(after_inputs)[0][1:]
    trace = engines.run_ecos(ssp_path, names, system.step, system.stop, system.start)
    assert _close(trace, after_inputs).max() < 1e-9


def test_both_references_are_one_run(package):
    _, reference, after_inputs = package
    names, before = read_csv(reference)
    _, after = read_csv(after_inputs)
    states = [names.index("arm.x[1]"), names.index("arm.x[2]")]
    np.testing.assert_array_equal(before[:, states], after[:, states])  # the dynamics are the same
    force = names.index("human.f_axis")
    assert np.abs(before[1:, force] - after[1:, force]).max() > 0  # only the sampling of feedthrough differs


def test_fmpy_ssp_reads_the_package_but_cannot_run_it(package, tmp_path, monkeypatch):
    """fmpy.ssp ignores the SSD's parameter bindings and starts every connected input at 0: the controller then
    sees q = (0, 0), a singular arm, and its outputs cannot be computed (fmi2GetReal: fmi2Error, the
    SingularConfigurationError logged) — as far as fmpy's SSP support goes."""
    from fmpy.ssp.simulation import simulate_ssp

    ssp_path, _, _ = package
    # fmpy unpacks the package and its FMUs into temporary folders it removes only when the run ends well: here, in
    # the test's folder
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    with pytest.raises(FMICallException, match="fmi2GetReal failed with status 3"):
        simulate_ssp(str(ssp_path), stop_time=0.01, step_size=1e-3)


def test_run_ssp_gives_the_reference_back(package, tmp_path):
    ssp_path, reference, _ = package
    completed = subprocess.run(
        [sys.executable, "-m", "orchestrator", "run-ssp", str(ssp_path), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )
    assert completed.returncode == 0, completed.stderr
    names, values = read_csv(tmp_path / "small.csv")
    ref_names, ref_values = read_csv(reference)
    common = [n for n in ref_names[1:] if n in names]
    assert len(common) >= 8
    for name in common:
        np.testing.assert_array_equal(values[:, names.index(name)], ref_values[:, ref_names.index(name)])


def test_run_ssp_refuses_a_bad_package(tmp_path):
    bad = tmp_path / "bad.ssp"
    bad.write_text("not a zip")
    completed = subprocess.run(
        [sys.executable, "-m", "orchestrator", "run-ssp", str(bad)], capture_output=True, text=True, cwd=REPO
    )
    assert completed.returncode == 2
    assert "bad.ssp: not an SSP package (not a zip file)" in completed.stderr and "Traceback" not in completed.stderr


def test_a_swap_whose_ports_differ_is_refused_with_the_differences(tmp_path):
    scenario = tmp_path / "swap.yaml"
    scenario.write_text(f"extends: {SMALL}\nname: swap\nfmus:\n  human: {{component: arm}}\n")
    completed = subprocess.run(
        [sys.executable, "-m", "orchestrator", "check", str(scenario)], capture_output=True, text=True, cwd=REPO
    )
    assert completed.returncode == 2, completed.stdout
    line = completed.stderr.strip().splitlines()[0]
    assert "fmus.human: PhriArm.fmu cannot replace PhriHuman.fmu:" in line
    assert "missing outputs f_axis, x_axis, x_dot_axis and 8 more" in line
    assert "inputs, not outputs f[1], f[2]" in line and "outputs, not inputs x[1], x[2], x_dot[1] and 3 more" in line
    assert len(line.replace(str(tmp_path), "DIR")) < 300 and "Traceback" not in completed.stderr


def test_the_full_limb_swaps_in_by_one_line(tmp_path):
    """The full eq. (8) limb with inertia and damping runs the whole small pipeline in place of the default one."""
    scenario = tmp_path / "full.yaml"
    scenario.write_text(f"extends: {SMALL}\nname: full\nfmus:\n  human: {{component: human_full}}\n")
    completed = subprocess.run(
        [sys.executable, "-m", "orchestrator", str(scenario), "--out", str(tmp_path / "out"), "--quiet"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
    )
    assert completed.returncode == 0, completed.stderr
    names, full = read_csv(tmp_path / "out" / "baseline.csv")
    meta = (tmp_path / "out" / "baseline.meta.json").read_text()
    assert "PhriHumanFull.fmu" in meta
    assert np.all(np.isfinite(full))


def test_a_scenario_made_for_jacobi_exports_without_a_caveat():
    from orchestrator.interop.ssp import jacobi_caveat

    assert jacobi_caveat(load(REPO / "scenarios" / "case1_jacobi.yaml")) is None
    assert "scenarios/case1_jacobi.yaml" in jacobi_caveat(load(SMALL))
