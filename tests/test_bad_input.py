"""Bad input: one clear line per problem on stderr, naming the file and the culprit, exit code 2, no traceback,
and nothing in the output folder overwritten. The corpus is tests/bad_inputs/."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from components.rbf import RBFNetwork
from components.rbf_training import fit_least_squares

HERE = Path(__file__).parent
CORPUS = HERE / "bad_inputs"
REPO = HERE.parent

CASES = {
    "not_yaml.yaml": "not valid YAML at line",
    "not_a_mapping.yaml": "a scenario must be a YAML mapping, not list",
    "misspelt_key.yaml": "stpo: unknown key (did you mean 'stop'?)",
    "wrong_type.yaml": "step: must be a number, not 'fast'",
    "missing_stop.yaml": "stop: missing (required)",
    "zero_step.yaml": "step: must be positive, not 0",
    "negative_step.yaml": "step: must be positive, not -0.001",
    "stop_before_start.yaml": "stop: must be after start (1), not 0.5",
    "step_not_dividing.yaml": "step: step 0.003 does not divide the interval [0.0, 0.4]",
    "nan_parameter.yaml": "fmus.controller.parameters.K: must be finite, not nan",
    "infinite_parameter.yaml": "fmus.controller.parameters.K: must be finite, not inf",
    "duplicate_instance.yaml": "arm: given twice (lines 5 and 6)",
    "unknown_instance.yaml": "no FMU instance 'humna' (did you mean 'human'?)",
    "unknown_variable.yaml": "FMU 'arm' has no variable 'xx[1]' (did you mean 'x[1]'?)",
    "output_to_output.yaml": "human.f[1] is an output, not an input",
    "input_to_input.yaml": "arm.tau[1] is an input, not an output",
    "two_sources.yaml": "human.x[1] already has a source (arm.x[1] -> human.x[1])",
    "incompatible_types.yaml": "est.inputs is a parameter, not an input",
    "unknown_parameter.yaml": "FMU 'controller' has no parameter 'Kp' (did you mean 'K'?)",
    "parameter_wrong_type.yaml": "'K' is Real, not str 'fifty'",
    "missing_network.yaml": "phases.predict.network:",
    "phase_needs_missing_result.yaml": "phases.predict.network_from: no earlier fit phase 'fitt' gives a network (did you mean 'fit'?)",
    "network_corrupt.yaml": "corrupt_network.npz: not a network file",
    "network_truncated.yaml": "truncated_network.npz: not a network file (corrupt or truncated",
    "network_other_inputs.yaml": "network trained for inputs ['f', 'x'], but the estimator is configured for ['f', 'x', 'x_dot']",
    "fmu_missing.yaml": "absent.fmu: FMU file not found",
    "fmu_not_zip.yaml": "not_zip.fmu: not an FMU (not a zip archive)",
    "fmu_no_model_description.yaml": "no_model_description.fmu: not an FMU (no modelDescription.xml in the archive)",
    "fmu_invalid_model_description.yaml": "invalid_model_description.fmu: invalid modelDescription.xml",
    "fmu_fmi1.yaml": "fmi1.fmu: FMI 1.0; this master runs FMI 2.0 co-simulation FMUs",
    "fmu_model_exchange_only.yaml": "model_exchange_only.fmu: no co-simulation interface (model exchange only)",
    "fmu_no_binary.yaml": "no_binary.fmu: no binary for this platform (binaries/linux64/PhriArm.so is missing)",
    "fmu_zip_slip.yaml": "zip_slip.fmu: archive entry '../evil.py' would extract outside its folder; refused",
}  # fmt: skip


def _broken_fmus(arm_fmu: Path, folder: Path) -> None:
    """Broken copies of a good FMU, one per way an FMU file can be wrong."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "not_zip.fmu").write_text("not a zip")
    with zipfile.ZipFile(arm_fmu) as good:
        items = [(i, good.read(i.filename)) for i in good.infolist()]
    description = next(data for i, data in items if i.filename == "modelDescription.xml").decode()

    def variant(name: str, keep=lambda n: True, md: str | None = None, extra: dict | None = None) -> None:
        with zipfile.ZipFile(folder / name, "w") as out:
            for info, data in items:
                if not keep(info.filename):
                    continue
                out.writestr(info, md.encode() if (md is not None and info.filename == "modelDescription.xml") else data)
            for arcname, data in (extra or {}).items():
                out.writestr(arcname, data)

    variant("no_model_description.fmu", keep=lambda n: n != "modelDescription.xml")
    variant("invalid_model_description.fmu", md=description[: len(description) // 2])
    variant("fmi1.fmu", md=description.replace('fmiVersion="2.0"', 'fmiVersion="1.0"'))
    start = description.index("<CoSimulation")
    end = description.index("/>", start) + 2
    model_exchange = description[:start] + '<ModelExchange modelIdentifier="PhriArm"/>' + description[end:]
    variant("model_exchange_only.fmu", md=model_exchange)
    variant("no_binary.fmu", keep=lambda n: not n.startswith("binaries/linux64/"))
    variant("zip_slip.fmu", extra={"../evil.py": "print('escaped')"})


@pytest.fixture(scope="module")
def corpus(tmp_path_factory, fmu_paths):
    """The corpus copied next to the broken FMUs and networks it names."""
    folder = tmp_path_factory.mktemp("bad")
    for file in CORPUS.iterdir():
        shutil.copy(file, folder / file.name)
        if file.suffix == ".yaml":  # the copies extend the small scenario where it is
            text = file.read_text().replace("extends: ../scenarios/small.yaml", f"extends: {HERE / 'scenarios' / 'small.yaml'}")
            (folder / file.name).write_text(text)
    _broken_fmus(fmu_paths["arm"], folder / "fmus")
    rng = np.random.default_rng(0)
    Z = rng.uniform(-1, 1, (200, 2))
    good = fit_least_squares(RBFNetwork.grid(("f", "x"), (-1, -1), (1, 1), 3), Z, Z[:, 0]).save(folder / "fx.npz")
    data = good.read_bytes()
    (folder / "truncated_network.npz").write_bytes(data[: len(data) // 3])
    text = (folder / "network_truncated.yaml").read_text().replace("../../tests/bad_inputs/truncated_network.npz",
                                                                   str(folder / "truncated_network.npz"))  # fmt: skip
    (folder / "network_truncated.yaml").write_text(text)
    text = (folder / "network_other_inputs.yaml").read_text().replace("NETWORK_FX", str(good))
    (folder / "network_other_inputs.yaml").write_text(text)
    return folder


def test_the_corpus_is_complete():
    assert sorted(CASES) == sorted(p.name for p in CORPUS.glob("*.yaml"))


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_is_one_clear_line_and_writes_nothing(corpus, name, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text("from an earlier run")
    scenario = corpus / name
    completed = subprocess.run([sys.executable, "-m", "orchestrator", str(scenario), "--out", str(out), "--quiet"],
                               capture_output=True, text=True, cwd=REPO, timeout=300)  # fmt: skip
    assert completed.returncode == 2, completed.stdout + completed.stderr
    lines = completed.stderr.strip().splitlines()
    assert lines and all(line.startswith(f"error: {scenario}") for line in lines), lines
    assert any(CASES[name] in line for line in lines), lines
    assert "Traceback" not in completed.stderr
    assert [p.name for p in out.iterdir()] == ["metrics.json"]
    assert (out / "metrics.json").read_text() == "from an earlier run"


def test_check_reports_every_problem_it_finds(corpus):
    scenario = corpus / "many.yaml"
    scenario.write_text(
        "name: x\nstep: 0.001\nstop: 0.01\nfmus:\n  arm: {component: arm, parameters: {mm: 1.0}}\n"
        "  human: {component: human}\nconnections:\n  - arm.x[1] -> human.f[1]\n  - arm.xx[2] -> human.x[2]\n"
    )
    completed = subprocess.run([sys.executable, "-m", "orchestrator", "check", str(scenario)], capture_output=True,
                               text=True, cwd=REPO)  # fmt: skip
    assert completed.returncode == 2
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 3, lines
    assert "human.f[1] is an output" in lines[0] and "no variable 'xx[2]'" in lines[1] and "'mm'" in lines[2]
