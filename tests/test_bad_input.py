"""Bad input: one clear line per problem on stderr, naming the file and the culprit, exit code 2, no traceback,
and nothing in the output folder overwritten. The corpus is tests/bad_inputs/."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import warnings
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
    "fmu_fmi1.yaml": "fmi1.fmu: FMI 1.0; this master runs FMI 2.0 and 3.0 FMUs",
    # FMI 3.0 FMUs of a user's own: a Model Exchange one integrated on a grid that does not divide the step, and a
    # description that would exhaust memory
    "fmu_model_exchange_only3.yaml": "fmus.a.solver.step: 0.0003 s does not divide the communication step 0.001 s "
    "into whole steps",
    "fmi_version_unknown.yaml": "fmus.arm.fmi: must be at most 3, not 4",
    "fmi_version_of_a_file.yaml": "fmus.arm.fmi: names the FMI version a component is built for; an FMU file says its own",
    "fmu_array_huge3.yaml": "fmus.a: array u has 100000000 elements; this master takes arrays of 1 to 100,000",
    "fmu_model_exchange_only.yaml": "fmus.arm.run_as: model_exchange_only.fmu has no co-simulation interface (Model "
    "Exchange only); give run_as: model-exchange",
    "fmu_no_binary.yaml": "no_binary.fmu: no binary for this platform (binaries/linux64/PhriArm.so is missing)",
    "fmu_zip_slip.yaml": "zip_slip.fmu: archive entry '../evil.py' climbs out of its folder with '..'; refused, "
    "nothing extracted",
    # an FMU archive is untrusted input: refused before anything is extracted
    "fmu_absolute_entry.yaml": "absolute_entry.fmu: archive entry '/tmp/evil.py' is an absolute path; refused",
    "fmu_symlink.yaml": "symlink.fmu: archive entry 'resources/link' is a symbolic link; refused, nothing extracted",
    # the total holds the FMU the bomb is made of besides its 3840 MiB entry
    "fmu_bomb.yaml": "MiB uncompressed (entry 'resources/zeros.bin' alone 3840 MiB), more than 1024 MiB "
    "(limits.max_fmu_bytes); refused, nothing extracted",
    "fmu_too_many_entries.yaml": "entries, more than 10 (limits.max_fmu_entries); refused, nothing extracted",
    "fmu_limit_lowered.yaml": "more than 1000 bytes (limits.max_fmu_bytes); refused, nothing extracted",
    "fmu_two_descriptions.yaml": "two_descriptions.fmu: archive entry 'modelDescription.xml' is given twice",
    "fmu_file_and_folder.yaml": "file_and_folder.fmu: archive entry 'resources' is both a file and a folder",
    "fmu_not_the_schema.yaml": "not_the_schema.fmu: modelDescription.xml is not valid FMI 2.0 (",
    "fmu_bad_crc.yaml": "bad_crc.fmu: archive entry 'resources/data.bin' is corrupt (Bad CRC-32",
    "fmu_unknown_compression.yaml": "unknown_compression.fmu: archive entry 'resources/data.bin' cannot be read here",
    "fmu_identifier_path.yaml": "identifier_path.fmu: modelIdentifier '/tmp/elsewhere/PhriArm' is not a C identifier",
    # names that would write outside the results folder
    "phase_name_absolute.yaml": "phases[5].name: must be a name of letters, digits, '-', '_' and '.' only",
    "phase_name_dotdot.yaml": "phases[5].name: must be a name of letters, digits",
    "run_name_escape.yaml": "phases.train.runs[1].name: must be a name of letters, digits",
    "scenario_name_dotdot.yaml": "name: must be a name of letters, digits, '-', '_' and '.' only, not starting with '.'",
    "scenario_name_dot.yaml": "name: must be a name of letters, digits",
    "phase_name_nul.yaml": "phases[5].name: must be a name of letters, digits",
    "phase_name_long.yaml": "at most 64 characters, not 'pppppppppp",
    "figure_name_escape.yaml": "report.figures.impedance_force: must be a PNG file name",
    # two of a run's files, or two figures, in one place: one would overwrite the other
    "run_file_clash.yaml": "phases.train-a: phase 'train-a' would write train-a.csv, as run 'a' of phase 'train' does",
    "figure_file_clash.yaml": "report.figures.impedance_force: 'a.png' is also the file of impedance_trajectory",
    # a fit the machine cannot hold, or whose Gaussians underflow
    "fit_file_clash.yaml": "phases.metrics: fit phase 'metrics' would write metrics.json, as the scenario itself does",
    "fit_nodes_huge.yaml": "phases.fit.nodes_per_input: 100000 per input over 2 inputs are 1e+10 Gaussians, more than",
    "fit_width_tiny.yaml": "phases.fit.width_scale: must be at least 1e-06, not 1e-300",
    # what would exhaust memory, disk or time
    "tiny_step.yaml": "step: 2e+13 steps of 1e-12 s from 0 to 20 s are more than the limit of 1e+08 steps per run",
    "huge_stop.yaml": "step: 1e+12 steps of 0.001 s from 0 to 1e+09 s are more than the limit",
    "stop_1e308.yaml": "step: inf steps of 0.001 s from 0 to 1e+308 s are more than the limit",
    "substeps_out_of_range.yaml": "'substeps' must be from 1 to 1000 (the FMU's declared range), not 99999999999",
    "alias_bomb.yaml": "line 4: YAML aliases (*a) are not accepted",
    "huge_file.yaml": "huge_file.yaml: is 50.0 MiB; a scenario or sweep file may be at most 1 MiB",
    "deep_nesting.yaml": "nests deeper than 32 levels",
    "too_many_recorded_values.yaml": "more than the limit 1e+03 (limits.max_recorded_values)",
    "unknown_limit.yaml": "limits.max_stepz: unknown key (did you mean 'max_steps'?)",
    # what raised before
    "huge_integer.yaml": "step: is too large (<a 400-digit number>)",
    "record_every_huge.yaml": "record_every: must be at most 2147483647, not 1000000000000",
    "metrics_window_after_stop.yaml": "metrics.window: [30, 40] s is not inside the runs of phase 'baseline' (0 to 0.4 s)",
    "fit_skip_too_long.yaml": "phases.fit.skip: 10 s leaves nothing of the 0.4 s runs of phase 'train'",
    "fmu_broken_binary.yaml": "elf32.fmu: binaries/linux64/PhriArm.so is a 32-bit library",
    "binary_garbage.yaml": "binary_garbage.yaml: not a text file (byte 0x",
    "symlink_loop.yaml": "symlink_loop.yaml: cannot read the file (Too many levels of symbolic links)",
    "list_key.yaml": "line 3: a key must be text, not a sequence",
    # what misled
    "fmu_is_a_folder.yaml": "is a folder, not an FMU file",
    "network_is_a_folder.yaml": "phases.predict.network: ",
    "phase_stop_negative.yaml": "phases.baseline.stop: must be after start (0), not -5",
    "missing_trajectory_table.yaml": "trajectory_file: no_such_intention.csv not found (a relative path is taken from",
    # the limb model, the online adaptation, the bounds and the safety check
    "fit_model_unknown.yaml": "phases.fit.model: must be one of network, limb, not 'limbs'",
    "fit_limb_missing_derivatives.yaml": "phases.fit.target_derivatives: a limb fit needs the intention's velocity and acceleration",
    "fit_limb_missing_input.yaml": "phases.fit.inputs: a limb fit needs the signals f, x, x_dot, x_ddot; missing x_dot, x_ddot",
    "fit_limb_not_recorded.yaml": "phases.fit.inputs.x_dot: human.x_dot_axis is not recorded: add it to 'record'",
    "fit_network_with_x_ddot.yaml": "phases.fit.inputs.x_ddot: unknown network input",
    "report_case_unknown_phase.yaml": "report.cases.online.proposed: no simulate phase 'predict_onlien' (did you mean 'predict'?)",
    "safety_limit_negative.yaml": "metrics.safety.max_force: must be positive, not -1",
    "adapt_gain_negative.yaml": "parameters of 'estimator': adapt_gain: 'adapt_gain' must be at least 0 (the FMU's declared range), not -5.0",
    "reference_speed_negative.yaml": "'max_reference_speed' must be at least 0 (the FMU's declared range), not -1.0",
}
#: made by the fixture, not kept in the corpus: a 50 MB file, bytes that are no text, a link to itself
GENERATED = ("huge_file.yaml", "binary_garbage.yaml", "symlink_loop.yaml")

SWEEP_CASES = {
    "grid_too_large.yaml": "grid: 1e+06 combinations are more than the limit of 100000 variants (limits.max_variants)",
    "random_too_many.yaml": "random.samples: 1e+09 samples are more than the limit of 100000 variants",
    "empty_choice.yaml": "random.parameters.mode.choice: must be a non-empty list",
    "negative_loguniform.yaml": "random.parameters.k.loguniform: the bounds must be positive, not [-1, 10]",
    "bad_index.yaml": "grid.q.targets: 'fmus.arm.parameters.q0[abc]': 'q0[...]' needs a whole number from 1 in the brackets",
    "distribution_not_a_mapping.yaml": "random.parameters.k: must be a mapping (targets and exactly one distribution), not list",
    "variant_name_escape.yaml": "grid: must be a name of letters, digits",
    "sweep_name_escape.yaml": "name: must be a name of letters, digits",
    # a parameter's column would clash in sweep.csv, or its target is another's
    "parameter_named_status.yaml": "grid.status: 'status' is a column of sweep.csv itself (variant, status, error;",
    "parameter_named_metric.yaml": "grid.proposed.rms_force: 'proposed.rms_force' is the name of a metric's column",
    "shared_target.yaml": "grid.K_again.targets: 'fmus.controller.parameters.K' is also a target of 'K'",
    "uniform_beyond_floats.yaml": "random.parameters.K.uniform: cannot draw from [-1e+308, 1e+308] (",
    "target_extends.yaml": "grid.system.targets: 'extends': cannot be set: the file it names is merged in before",
    # the sweep's own field named, not the base scenario it is right about
    "phases_unknown.yaml": "phases: the base scenario small.yaml has no phase 'predcit' (did you mean 'predict'?)",
    "phases_without_their_fit.yaml": "phases: phase 'predict' reads phase 'fit' of small.yaml: name it too",
    "phases_empty.yaml": "phases: must be a non-empty list",
    "target_prefix_of_another.yaml": "grid.typo: with stop_s=0.4, typo=0.3 the base small.yaml is refused: sto: "
    "unknown key",
    "target_spelt_twice.yaml": "grid.b.targets: 'phases.train.runs.a.parameters.human.x_Hd_omega[01]' is also a "
    "target of 'a'",
    "target_misspelt.yaml": "grid.stop_time: with stop_time=0.3 the base small.yaml is refused: stpo: unknown key "
    "(did you mean 'stop'?)",
}


def _broken_fmi3_fmus(good_fmu: Path, folder: Path) -> None:
    """Copies of a good FMI 3.0 FMU that the master refuses: Model Exchange only, an array of 10^8 elements."""
    with zipfile.ZipFile(good_fmu) as good:
        items = [(i, good.read(i.filename)) for i in good.infolist()]
    description = next(data for i, data in items if i.filename == "modelDescription.xml").decode()
    start = description.index("<CoSimulation")
    end = description.index("/>", start) + 2
    variants = {
        "model_exchange_only3.fmu": description[:start]
        + '<ModelExchange modelIdentifier="PhriTestArray3"/>'
        + description[end:],
        "array_huge3.fmu": description.replace('<Dimension start="3"/>', '<Dimension start="100000000"/>', 1),
    }
    for name, md in variants.items():
        with zipfile.ZipFile(folder / name, "w") as out:
            for info, data in items:
                out.writestr(info, md.encode() if info.filename == "modelDescription.xml" else data)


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
                out.writestr(
                    info, md.encode() if (md is not None and info.filename == "modelDescription.xml") else data
                )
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
    variant("absolute_entry.fmu", extra={"/tmp/evil.py": "print('escaped')"})
    link = zipfile.ZipInfo("resources/link")
    link.create_system, link.external_attr = 3, (stat.S_IFLNK | 0o777) << 16
    variant("symlink.fmu", extra={link: "/etc"})
    with warnings.catch_warnings():  # zipfile warns of the duplicate it is asked to write
        warnings.simplefilter("ignore")
        variant("two_descriptions.fmu", extra={"modelDescription.xml": description})
    variant("file_and_folder.fmu", extra={"resources": "a file where a folder is"})
    variant("not_the_schema.fmu", md=description.replace('guid="', 'guide="'))
    entries = {f"resources/extra{i}.txt": "x" for i in range(10)}
    variant("too_many_entries.fmu", extra=entries)
    _declared_size(folder / "bomb.fmu", items, "resources/zeros.bin", 3840 << 20)
    variant(
        "identifier_path.fmu",
        md=description.replace('modelIdentifier="PhriArm"', 'modelIdentifier="/tmp/elsewhere/PhriArm"'),
    )
    _patched(folder / "bad_crc.fmu", items, lambda data, at: data[:at] + b"X" + data[at + 1 :])
    _patched(folder / "unknown_compression.fmu", items, _method_9)
    binary = "binaries/linux64/PhriArm.so"
    elf = next(data for info, data in items if info.filename == binary)
    with zipfile.ZipFile(folder / "elf32.fmu", "w") as out:  # a valid archive whose library is 32-bit (ELF class 1)
        for info, data in items:
            out.writestr(info, elf[:4] + b"\x01" + elf[5:] if info.filename == binary else data)


def _declared_size(path: Path, items: list, name: str, size: int) -> None:
    """The good FMU with one more stored entry whose central directory declares ``size`` bytes: a zip bomb's
    header, without the bomb (the check reads the declared sizes; zipfile never extracts more than them)."""
    with zipfile.ZipFile(path, "w") as out:
        for info, data in items:
            out.writestr(info, data)
        out.writestr(zipfile.ZipInfo(name), b"\0" * 64)
    data = bytearray(path.read_bytes())
    record = data.rindex(b"PK\x01\x02")  # the last central directory record: the entry just written
    data[record + 24 : record + 28] = size.to_bytes(4, "little")  # its uncompressed size
    path.write_bytes(bytes(data))


MARKER = b"phri-cosim test data"


def _patched(path: Path, items: list, patch) -> None:
    """The good FMU with one more stored entry, resources/data.bin, whose bytes ``patch(archive, offset of the
    entry's data)`` then changes."""
    with zipfile.ZipFile(path, "w") as out:
        for info, data in items:
            out.writestr(info, data)
        out.writestr(zipfile.ZipInfo("resources/data.bin"), MARKER)
    data = path.read_bytes()
    path.write_bytes(patch(data, data.index(MARKER)))


def _method_9(data: bytes, at: int) -> bytes:
    """The entry's compression method in its local header and its central directory record made 9 (Deflate64,
    which Python's zipfile cannot read)."""
    local = data.rindex(b"PK\x03\x04", 0, at)
    central = data.rindex(b"PK\x01\x02")
    data = data[: local + 8] + b"\x09\x00" + data[local + 10 :]
    return data[: central + 10] + b"\x09\x00" + data[central + 12 :]


@pytest.fixture(scope="module")
def corpus(tmp_path_factory, fmu_paths, fmi3_fmus):
    """The corpus copied next to the broken FMUs and networks it names, and the cases made here."""
    folder = tmp_path_factory.mktemp("bad")
    for file in CORPUS.iterdir():
        if file.is_dir():
            continue
        shutil.copy(file, folder / file.name)
        if file.suffix == ".yaml":  # the copies extend the small scenario where it is
            text = file.read_text().replace(
                "extends: ../scenarios/small.yaml", f"extends: {HERE / 'scenarios' / 'small.yaml'}"
            )
            (folder / file.name).write_text(text)
    _broken_fmus(fmu_paths["arm"], folder / "fmus")
    _broken_fmi3_fmus(fmi3_fmus["array3"], folder / "fmus")
    rng = np.random.default_rng(0)
    Z = rng.uniform(-1, 1, (200, 2))
    good = fit_least_squares(RBFNetwork.grid(("f", "x"), (-1, -1), (1, 1), 3), Z, Z[:, 0]).save(folder / "fx.npz")
    data = good.read_bytes()
    (folder / "truncated_network.npz").write_bytes(data[: len(data) // 3])
    text = (
        (folder / "network_truncated.yaml")
        .read_text()
        .replace("../../tests/bad_inputs/truncated_network.npz", str(folder / "truncated_network.npz"))
    )
    (folder / "network_truncated.yaml").write_text(text)
    text = (folder / "network_other_inputs.yaml").read_text().replace("NETWORK_FX", str(good))
    (folder / "network_other_inputs.yaml").write_text(text)
    with open(folder / "huge_file.yaml", "wb") as stream:  # 50 MB: refused before it is read
        stream.write(b"name: x\n" + b"# padding\n" * (5 * 2**20))
    (folder / "binary_garbage.yaml").write_bytes(bytes(np.random.default_rng(3).integers(0, 256, 4096, dtype=np.uint8)))
    (folder / "symlink_loop.yaml").symlink_to(folder / "symlink_loop.yaml")
    return folder


def run_cli(*args: str) -> tuple[int, list[str], str]:
    """The command line in this process: exit code, stderr lines, stdout."""
    import contextlib
    import io

    from orchestrator.cli import main

    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(list(args))
        except SystemExit as exit:  # argparse's own exit
            code = exit.code
    return code, err.getvalue().strip().splitlines(), out.getvalue()


def _assert_one_clear_line(code: int, lines: list[str], source: Path, expected: str) -> None:
    assert code == 2, lines
    assert lines and all(line.startswith(f"error: {source}") for line in lines), lines
    assert any(expected in line for line in lines), (expected, lines)
    # short in its own words: the folder the files sit in is the user's (pytest-of-USER), its length not the message's
    assert all(len(line.replace(str(source.parent), "DIR")) < 300 for line in lines), lines
    assert not any("Traceback" in line for line in lines)


def test_the_corpus_is_complete():
    assert sorted(set(CASES) - set(GENERATED)) == sorted(p.name for p in CORPUS.glob("*.yaml"))
    assert sorted(SWEEP_CASES) == sorted(p.name for p in (CORPUS / "sweeps").glob("*.yaml"))


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_is_one_clear_line_and_writes_nothing(corpus, name, tmp_path):
    out = tmp_path / "out"  # the results of an earlier run
    out.mkdir()
    (out / ".phri-cosim-results").write_text("")
    (out / "metrics.json").write_text("from an earlier run")
    scenario = corpus / name
    code, lines, _ = run_cli(str(scenario), "--out", str(out), "--quiet")
    _assert_one_clear_line(code, lines, scenario, CASES[name])
    assert sorted(p.name for p in out.iterdir()) == [".phri-cosim-results", "metrics.json"]
    assert (out / "metrics.json").read_text() == "from an earlier run"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder, no lock: nothing was begun
    assert not Path("/tmp/phri-escape").exists() and not (REPO.parent / "phri-escape").exists()


@pytest.mark.parametrize("name", sorted(CASES))
def test_check_finds_what_run_refuses(corpus, name):
    scenario = corpus / name
    code, lines, _ = run_cli("check", str(scenario))
    _assert_one_clear_line(code, lines, scenario, CASES[name])


@pytest.mark.parametrize("name", sorted(SWEEP_CASES))
def test_a_bad_sweep_is_one_clear_line_and_writes_nothing(name, tmp_path):
    sweep = CORPUS / "sweeps" / name
    code, lines, _ = run_cli("sweep", str(sweep), "--out", str(tmp_path / "out"), "--quiet")
    _assert_one_clear_line(code, lines, sweep, SWEEP_CASES[name])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "args, expected",
    [
        (["--workers", "0"], "argument --workers: must be a whole number of at least 1, not 0"),
        (["--workers", "-3"], "argument --workers: must be a whole number of at least 1, not -3"),
        (["--out", "FILE"], "exists and is not a folder (choose another --out)"),
        (["--out", "/proc/phri-cosim"], "/proc/phri-cosim: results cannot go under /proc (a system folder)"),
    ],
)
def test_bad_command_line_arguments_are_one_line(args, expected, tmp_path):
    existing = tmp_path / "a-file"
    existing.write_text("not a folder")
    args = [str(existing) if a == "FILE" else a for a in args]
    code, lines, _ = run_cli(str(HERE / "scenarios" / "small.yaml"), "--quiet", *args)
    assert code == 2 and len(lines) == 1 and expected in lines[0], lines
    assert len(lines[0].replace(str(tmp_path), "DIR")) < 300, lines
    assert existing.read_text() == "not a folder"


@pytest.mark.parametrize(
    "command",
    [
        ["compare-engines"],
        ["run-ssp"],
        ["container"],
        ["check"],
        ["export-ssp"],
        ["sweep"],
        ["bench", "--steps", "0", "--out"],
    ],
)
def test_every_command_refuses_a_missing_input_in_one_line(command, tmp_path):
    missing = tmp_path / "absent"
    args = [*command, str(missing)] + (
        ["--out", str(tmp_path / "out")] if command[0] in ("export-ssp", "sweep") else []
    )
    code, lines, _ = run_cli(*args)
    assert code == 2 and len(lines) == 1 and len(lines[0].replace(str(tmp_path), "DIR")) < 300, lines
    assert "absent" in lines[0] or "--steps" in lines[0], lines
    assert not (tmp_path / "out").exists()


def test_compare_engines_without_the_interop_extra_says_what_to_install(tmp_path):
    """libcosimpy made unimportable (a package of that name that refuses to load) in a fresh interpreter."""
    (tmp_path / "libcosimpy").mkdir()
    (tmp_path / "libcosimpy" / "__init__.py").write_text("raise ImportError('not installed here')\n")
    folder = tmp_path / "package"
    folder.mkdir()
    for name in ("system.ssp", "reference.csv", "reference_after_inputs.csv"):
        (folder / name).write_text("")
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "compare-engines", str(folder)],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "error: libcosim is not installed: pip install -e '.[interop]' (libcosimpy)"
    ]


def test_the_module_entry_point_exits_with_the_same_codes(corpus, tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", str(corpus / "zero_step.yaml"), "--quiet", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


def test_check_reports_every_problem_it_finds(corpus):
    scenario = corpus / "many.yaml"
    scenario.write_text(
        "name: x\nstep: 0.001\nstop: 0.01\nfmus:\n  arm: {component: arm, parameters: {mm: 1.0}}\n"
        "  human: {component: human}\nconnections:\n  - arm.x[1] -> human.f[1]\n  - arm.xx[2] -> human.x[2]\n"
    )
    code, lines, _ = run_cli("check", str(scenario))
    assert code == 2
    assert len(lines) == 3, lines
    assert "human.f[1] is an output" in lines[0] and "no variable 'xx[2]'" in lines[1] and "'mm'" in lines[2]


NAME_FORMS = ["/tmp/phri-abs", "../phri-up", "a/b", "a\0b", "n" * 65, ".hidden", "", "é"]


def _scenario_with(kind: str, name: str) -> dict:
    from orchestrator.scenario import read_raw

    raw, _ = read_raw(HERE / "scenarios" / "small.yaml")
    if kind == "scenario":
        raw["name"] = name
    elif kind == "phase":
        raw["phases"][3]["name"] = name
        raw["report"]["impedance"] = name
    elif kind == "run":
        raw["phases"][0]["runs"][0]["name"] = name
    elif kind == "figure":
        raw["report"]["figures"] = {"impedance_force": name + ".png"}
    return raw


@pytest.mark.parametrize("kind", ["scenario", "phase", "run", "figure"])
@pytest.mark.parametrize(
    "name", NAME_FORMS, ids=["absolute", "dotdot", "separator", "nul", "long", "hidden", "empty", "non-ascii"]
)
def test_every_kind_of_name_refuses_every_kind_of_escape(kind, name):
    from orchestrator.scenario import ScenarioError, from_raw

    with pytest.raises(ScenarioError, match="must be a name of letters|must be a PNG file name|must be a non-empty"):
        from_raw(HERE / "scenarios" / "small.yaml", _scenario_with(kind, name), ())


@pytest.mark.parametrize("field", ["name", "parameter"])
@pytest.mark.parametrize("name", NAME_FORMS[:6], ids=["absolute", "dotdot", "separator", "nul", "long", "hidden"])
def test_sweep_names_refuse_every_kind_of_escape(field, name, tmp_path):
    import yaml

    from orchestrator.scenario import ScenarioError
    from orchestrator.sweep.study import load_sweep

    sweep = {
        "name": name if field == "name" else "s",
        "base": str(HERE / "scenarios" / "small.yaml"),
        "metric": "force_reduction",
        "grid": {
            (name if field == "parameter" else "k"): {"targets": "fmus.controller.parameters.K", "values": [40, 50]}
        },
    }
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep))
    with pytest.raises(ScenarioError, match="must be a name of letters"):
        load_sweep(path)


def test_an_internal_error_is_one_line_and_a_log_file(monkeypatch, capsys):
    from orchestrator import cli

    def broken(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setitem(cli.HANDLERS, "check", broken)
    assert cli.main(["check", "anything.yaml"]) == 3
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: internal error (ZeroDivisionError: a bug); please report")
    log = Path(lines[0].rsplit(" ", 1)[-1])
    assert "Traceback" in log.read_text() and "ZeroDivisionError" in log.read_text()
    log.unlink()
