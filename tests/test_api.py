"""The Python API (orchestrator.api): a scenario loaded with overrides, checked, run into a temporary or a kept
folder, its results as pandas tables with units; the same one-line errors as the command line, as exceptions."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas
import pytest

import orchestrator as phri
from orchestrator.errors import InputError
from orchestrator.scenario import ScenarioError

HERE = Path(__file__).parent
SMALL = HERE / "scenarios" / "small.yaml"


@pytest.fixture(scope="module")
def small_result(tmp_path_factory):
    """The small scenario with a stiffer human, run once into a kept folder."""
    scenario = phri.load_scenario(SMALL, overrides={"fmus": {"human": {"parameters": {"stiffness_scale": 2.0}}}})
    return phri.run(scenario, tmp_path_factory.mktemp("api") / "small", workers=1)


def test_overrides_by_dotted_path_and_as_nested_mappings_are_one(tmp_path):
    dotted = phri.load_scenario(
        SMALL, overrides={"fmus.human.parameters.stiffness_scale": 2.0, "phases.train.stop": 0.3}
    )
    nested = phri.load_scenario(
        SMALL, overrides={"fmus": {"human": {"parameters": {"stiffness_scale": 2.0}}}, "phases.train.stop": 0.3}
    )
    assert dotted == nested
    assert dotted.fmus["human"].parameters["stiffness_scale"] == 2.0
    assert next(p for p in dotted.phases if p.name == "train").stop == 0.3
    assert phri.load_scenario("case1").name == "case1"  # a shipped scenario by its name


def test_bad_input_raises_the_command_lines_one_line_error(tmp_path):
    with pytest.raises(ScenarioError) as error:
        phri.load_scenario(SMALL, overrides={"step": "fast"})
    assert str(error.value) == f"{SMALL}: step: must be a number, not 'fast'"
    assert (error.value.path, error.value.field) == (str(SMALL), "step")
    with pytest.raises(ScenarioError, match=r"stpo: unknown key \(did you mean 'stop'\?\)"):
        phri.load_scenario(SMALL, overrides={"stpo": 1.0})
    with pytest.raises(ScenarioError, match="no phase 'predcit'"):
        phri.load_scenario(SMALL, overrides={"phases.predcit.stop": 1.0})
    scenario = phri.load_scenario(SMALL, overrides={"fmus.controller.parameters.Kp": 1.0})
    with pytest.raises(InputError, match="FMU 'controller' has no parameter 'Kp'"):
        phri.check(scenario)  # what only the FMU knows: found by check, before anything runs
    with pytest.raises(InputError, match="not a results folder"):
        phri.open_result(tmp_path)


def test_check_reports_the_simulations_and_unconnected_inputs():
    report = phri.check(phri.load_scenario(SMALL))
    assert report.simulations == 4 and report.phases == 4 and report.unconnected_inputs == ()


def test_a_run_gives_metrics_with_units_and_traces_as_dataframes(small_result):
    result = small_result
    assert result.complete and result.fault is None
    assert result.metrics == json.loads((result.out / "metrics.json").read_text())
    assert result.units["rms_force"] == "N" and result.units["tracking_rmse"] == "mm"
    assert 0 < result.metrics["force_reduction"] < 1
    table = result.metrics_table()
    assert list(table.columns) == ["unit", "impedance", "proposed"]
    assert table.loc["rms_force", "proposed"] == result.metrics["proposed"]["rms_force"]
    assert table.loc["lag_deg", "unit"] == "deg"
    assert sorted(result.traces) == ["baseline", "predict", "train-a", "train-b"]
    trace = result.traces["predict"]
    assert isinstance(trace, pandas.DataFrame) and trace.index.name == "time"
    assert trace.attrs["units"]["human.f_axis"] == "N" and trace.attrs["units"]["arm.x[1]"] == "m"
    assert trace.attrs["phase"] == "predict" and trace.attrs["complete"] is True
    assert trace.index[-1] == pytest.approx(0.4) and len(trace) == 201  # 400 steps, every second one recorded
    assert [p.name for p in result.figures] == sorted(p.name for p in result.out.glob("*.png")) != []
    with pytest.raises(KeyError, match="no run 'predcit'"):
        result.traces["predcit"]


def test_a_result_read_back_from_its_folder_is_the_same(small_result):
    again = phri.open_result(small_result.out)
    assert again.metrics == small_result.metrics and again.complete
    pandas.testing.assert_frame_equal(again.traces["baseline"], small_result.traces["baseline"])
    assert again.figures == small_result.figures
    assert "rms_force" in small_result.summary()
    with pytest.raises(ValueError, match="metrics_table"):
        again.summary()  # the timings are the run's own


def test_without_out_the_results_live_in_a_temporary_folder_until_closed():
    scenario = phri.load_scenario(
        SMALL, overrides={"phases": [{"name": "only"}], "stop": 0.05, "metrics": None, "report": None}
    )
    with phri.run(scenario) as result:
        folder = result.out
        assert folder.is_dir() and result.complete and list(result.traces) == ["only"]
    assert not folder.exists()


def test_a_fault_does_not_raise_it_is_in_the_result(tmp_path):
    """A run that faults keeps what it recorded, marked incomplete, and names the FMU and the time."""
    scenario = phri.load_scenario(HERE / "scenarios" / "leaves_the_spring.yaml")
    result = phri.run(scenario, tmp_path / "out", workers=1)
    assert not result.complete
    assert "FMU '" in result.fault and "t = " in result.fault
    assert phri.open_result(tmp_path / "out").fault == result.fault


def test_the_command_line_runs_through_the_api(small_result, tmp_path):
    """The same scenario from the command line writes the same metrics (one path, not two)."""
    override = tmp_path / "stiffer.yaml"
    override.write_text(f"extends: {SMALL}\nname: small\nfmus:\n  human: {{parameters: {{stiffness_scale: 2.0}}}}\n")
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "orchestrator",
            str(override),
            "--out",
            str(tmp_path / "cli"),
            "--quiet",
            "--workers",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    cli = phri.open_result(tmp_path / "cli")
    assert {k: v for k, v in cli.metrics.items() if k != "scenario"} == {
        k: v for k, v in small_result.metrics.items() if k != "scenario"
    }


def test_a_trace_keeps_each_columns_type(tmp_path):
    """A String column stays text (never a number or a missing value), Integer and Boolean ones whole numbers
    and booleans, a Real one's nan a NaN."""
    from orchestrator.api import read_trace

    (tmp_path / "run.csv").write_text(
        'time,c.label,c.count,c.odd,c.x\n0.0,"1e0",1,1,nan\n0.1,"NA",2,0,0.5\n0.2,"nan",3,1,-inf\n'
    )
    (tmp_path / "run.meta.json").write_text(
        json.dumps(
            {
                "phase": "run",
                "run": "",
                "complete": True,
                "fault": None,
                "units": {"time": "s", "c.x": "m"},
                "types": {"c.label": "String", "c.count": "Integer", "c.odd": "Boolean"},
            }
        )
    )
    trace = read_trace(tmp_path / "run.csv")
    assert trace["c.label"].tolist() == ["1e0", "NA", "nan"]
    assert trace["c.count"].dtype == "int64" and trace["c.odd"].tolist() == [True, False, True]
    assert pandas.isna(trace["c.x"].iloc[0]) and trace["c.x"].iloc[2] == float("-inf")
    assert trace.attrs["units"] == {"c.label": "1", "c.count": "1", "c.odd": "1", "c.x": "m"}


def test_the_traces_outlive_the_result_and_say_so_once_closed():
    import gc

    scenario = phri.load_scenario(
        SMALL, overrides={"phases": [{"name": "only"}], "stop": 0.05, "metrics": None, "report": None}
    )
    traces = phri.run(scenario).traces  # the result itself is gone at once
    gc.collect()
    assert len(traces["only"]) > 1  # its temporary folder lives as long as its traces
    with phri.run(scenario) as result:
        kept = result.traces
    with pytest.raises(InputError, match="the results folder is gone"):
        kept["only"]


def _marked(folder: Path, files: dict[str, str]) -> Path:
    """A results folder of these files, listed in a marker as a run lists them."""
    from orchestrator.storage import manifest

    folder.mkdir(exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text)
    manifest.write(folder, "run", {"run": "odd"})
    return folder


def test_odd_results_folders_and_overrides_are_the_projects_errors(tmp_path):
    (tmp_path / "metrics.json").write_text("{}")
    with pytest.raises(InputError, match=r"not a finished run's folder \(no .phri-cosim-results"):
        phri.open_result(tmp_path)  # no marker: a run still going, or not phri-cosim's
    with pytest.raises(InputError, match="not a file phri-cosim wrote"):
        phri.open_result(_marked(tmp_path / "a", {"metrics.json": "[1, 2]"}))
    with pytest.raises(InputError, match="not a file phri-cosim wrote"):
        phri.open_result(_marked(tmp_path / "b", {"metrics.json": "{"}))
    odd = phri.open_result(_marked(tmp_path / "c", {"metrics.json": "{}", "run.meta.json": "", "run.csv": ""}))
    assert odd.fault == "incomplete (metrics.json names no fault)"
    with pytest.raises(InputError, match="run.meta.json: not a file phri-cosim wrote"):
        odd.traces["run"]
    # an empty mapping is set as it is; a path given to an FMU replaces its component, as extends does
    emptied = phri.load_scenario(SMALL, overrides={"phases.predict.parameters": {}})
    assert next(p for p in emptied.phases if p.name == "predict").parameters == {}
    swapped = phri.load_scenario(SMALL, overrides={"fmus.arm": {"path": "elsewhere.fmu"}})
    assert swapped.fmus["arm"].component is None and swapped.fmus["arm"].path.name == "elsewhere.fmu"


def test_a_notebooks_values_are_read_as_yaml_would_give_them(tmp_path):
    import numpy as np

    scenario = phri.load_scenario(
        SMALL,
        overrides={
            "record_every": np.int64(2),
            "metrics.window": (0.1, np.array(0.3)),
            "fmus.controller.parameters.K": np.float32(30.0),
            "fmus.human.path": tmp_path / "own.fmu",
        },
    )
    assert scenario.record_every == 2 and list(scenario.metrics.window) == [0.1, 0.3]
    assert scenario.fmus["human"].path == tmp_path / "own.fmu"
    with pytest.raises(ScenarioError, match="extends: cannot be set: the file it names is merged in before"):
        phri.load_scenario(SMALL, overrides={"extends": "other.yaml"})


def test_workers_and_should_stop_are_checked_as_the_command_line_checks_them(tmp_path):
    scenario = phri.load_scenario(SMALL)
    for workers in (0, -1, 1.5, "2", True):
        with pytest.raises(InputError, match="workers: must be a whole number of at least 1"):
            phri.run(scenario, tmp_path / "out", workers=workers)
    with pytest.raises(TypeError, match="expected a Scenario from load_scenario"):
        phri.check(str(SMALL))
    # True is a reason: a stop before any step leaves nothing, said as the project's StopRequested
    with pytest.raises(phri.StopRequested, match="stopped by should_stop"):
        phri.run(scenario, tmp_path / "stopped", workers=1, should_stop=lambda: True)
    assert not (tmp_path / "stopped").exists() and not (tmp_path / "out").exists()


def test_a_fit_that_cannot_be_made_is_a_fault_and_keeps_the_runs(tmp_path, monkeypatch):
    """A design matrix past its limit (or singular data) ends the pipeline as a fault, not as an internal error that
    loses the training runs."""
    from orchestrator.core import limits

    monkeypatch.setattr(limits, "MAX_DESIGN_VALUES", 10)
    result = phri.run(phri.load_scenario(SMALL), tmp_path / "out", workers=1)
    assert not result.complete and "the fit phase 'fit' failed" in result.fault and "design matrix" in result.fault
    assert (tmp_path / "out" / "train-a.csv").is_file() and (tmp_path / "out" / "train-b.csv").is_file()
    assert not (tmp_path / "out" / "predict.csv").exists()


def test_the_package_says_its_version_and_offers_only_its_public_names():
    import tomllib

    phri.run  # an API name used: its module is imported, and stays out of dir()
    project = tomllib.loads((HERE.parent / "pyproject.toml").read_text())["project"]
    assert phri.__version__ == project["version"]
    public = [name for name in dir(phri) if not name.startswith("__")]
    assert public == sorted(phri.__all__)
    for name in public:
        getattr(phri, name)  # each one it offers is there


def test_the_default_progress_is_shown_where_a_person_watches(monkeypatch):
    import io

    from orchestrator import progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    assert not progress.in_jupyter_kernel()  # pytest is no kernel
    assert not progress.watched(io.StringIO())  # a log, a pipe
    assert progress.watched(Terminal())
    bar = progress.Progress(100, "small", stream=Terminal())
    assert bar.bar is not None  # tqdm's bar, not lines
    bar.close()
    monkeypatch.setattr(progress, "in_jupyter_kernel", lambda: True)
    assert progress.watched(io.StringIO())  # a notebook's stderr is no terminal, but a person reads it


def test_the_readmes_example_runs_as_a_script_without_a_main_guard(tmp_path):
    """``python example.py`` of the README's block as a user pastes it (on the small scenario, in two workers): the
    workers do not run the script again (orchestrator.process.spawning), so no guard is needed."""
    readme = (HERE.parent / "README.md").read_text()
    block = readme.split("## In Python", 1)[1].split("<!-- runnable -->\n```python\n", 1)[1].split("```", 1)[0]
    script = block.replace('"case1"', repr(str(SMALL))).replace("phri.run(scenario)", "phri.run(scenario, workers=2)")
    assert script.count(repr(str(SMALL))) == 1 and "workers=2" in script and "__main__" not in script
    (tmp_path / "example.py").write_text(script)
    (tmp_path / "tmp").mkdir()
    done = subprocess.run(
        [sys.executable, "example.py"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "TMPDIR": str(tmp_path / "tmp")},
    )
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr[-3000:]
    assert "rms_force" in done.stdout
    assert os.listdir(tmp_path / "tmp") == []  # the temporary results folder went with the script
