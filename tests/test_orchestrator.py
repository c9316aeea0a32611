"""The orchestrator end to end on small scenarios through the real FMUs: files, metrics, figures, faults."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator.pipeline import phases as pipeline
from orchestrator.scenario import ScenarioError, load
from orchestrator.storage.results import read_csv

HERE = Path(__file__).parent
SMALL = HERE / "scenarios" / "small.yaml"
REPO = HERE.parent


def _cli(*args: str, tmpdir: Path | None = None, cwd: Path = REPO) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if tmpdir is not None:
        tmpdir.mkdir(exist_ok=True)
        env["TMPDIR"] = str(tmpdir)  # where fmpy extracts the FMUs
    return subprocess.run(
        [sys.executable, "-m", "orchestrator", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    tmpdir = tmp_path_factory.mktemp("extract")
    completed = _cli(str(SMALL), "--out", str(out), "--quiet", tmpdir=tmpdir)
    return out, completed, tmpdir


def test_small_pipeline_runs_every_phase(small_run):
    out, completed, _ = small_run
    assert completed.returncode == 0, completed.stderr
    for name in (
        "train-a.csv",
        "train-b.csv",
        "fit.npz",
        "fit.json",
        "predict.csv",
        "baseline.csv",
        "predict.meta.json",
        "metrics.json",
        "fig3_impedance_trajectory.png",
        "fig4_impedance_force.png",
        "fig5_proposed_trajectory.png",
        "fig6_proposed_force.png",
        "force_comparison.png",
    ):
        assert (out / name).is_file(), name
    assert not list(out.glob("*.tmp*"))
    assert "force_reduction" in completed.stdout and "rms_force (N)" in completed.stdout  # the summary table


def test_csv_columns_and_time_grid(small_run):
    out, _, _ = small_run
    names, values = read_csv(out / "predict.csv")
    assert names[0] == "time" and "human.f_axis" in names and "estimator.x_hat_Hd" in names
    np.testing.assert_allclose(values[:, 0], np.arange(0, 201) * 0.002, atol=1e-15)  # record_every 2 of 1 ms


def test_metrics_json_has_the_promised_fields(small_run):
    out, _, _ = small_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "small" and metrics["complete"] is True and metrics["window"] == [0.1, 0.4]
    for key in ("rms_force", "peak_force", "lag_deg", "tracking_rmse", "human_work"):
        assert np.isfinite(metrics["impedance"][key]) and np.isfinite(metrics["proposed"][key])
    assert "estimation_rmse" in metrics["proposed"]
    expected = 1 - metrics["proposed"]["rms_force"] / metrics["impedance"]["rms_force"]
    assert metrics["force_reduction"] == pytest.approx(expected)
    assert metrics["fit"]["fit"]["nodes"] == 16 and metrics["fit"]["fit"]["inputs"] == ["f", "x"]
    assert metrics["units"] == {
        "rms_force": "N",
        "peak_force": "N",
        "peak_power": "W",
        "lag_deg": "deg",
        "tracking_rmse": "mm",
        "outside_fraction": "1",
        "peak_force_time": "s",
        "peak_power_time": "s",
        "max_force": "N",
        "max_power": "W",
        "estimation_rmse": "mm",
        "human_work": "mJ",
        "omega": "rad/s",
        "force_reduction": "1",
        "force_reduction_adaptive": "1",
    }
    # the safety check covers every run from its start, against the default limits
    safety = metrics["safety"]
    assert (safety["max_force"], safety["max_power"]) == (140.0, 80.0) and safety["within_limits"] is True
    assert set(safety["runs"]) == {"train-a", "train-b", "predict", "baseline"}
    names, values = read_csv(out / "predict.csv")
    force = np.abs(values[:, names.index("human.f_axis")])
    assert safety["runs"]["predict"]["peak_force"] == pytest.approx(float(force.max()), rel=1e-12)


def test_every_number_has_its_unit(small_run):
    """metrics.json says its units and holds what the console prints; each CSV's .meta.json gives its columns'."""
    from orchestrator.report.metrics import phase_metrics

    out, completed, _ = small_run
    metrics = json.loads((out / "metrics.json").read_text())
    names, values = read_csv(out / "predict.csv")
    column = {n: values[:, i] for i, n in enumerate(names)}
    si = phase_metrics(
        column["time"],
        column["human.f_axis"],
        column["human.x_axis"],
        column["estimator.z_x_dot"],
        column["human.x_Hd"],
        (0.1, 0.4),
        2.0,
        column["estimator.x_hat_Hd"],
    )
    assert metrics["proposed"]["tracking_rmse"] == pytest.approx(1e3 * si["tracking_rmse"], rel=1e-12)  # mm
    assert metrics["proposed"]["human_work"] == pytest.approx(1e3 * si["human_work"], rel=1e-12)  # mJ
    line = next(row for row in completed.stdout.splitlines() if row.startswith("tracking_rmse (mm)"))
    assert f"{metrics['proposed']['tracking_rmse']:.4g}" in line
    units = json.loads((out / "predict.meta.json").read_text())["units"]
    assert list(units) == names
    assert units["time"] == "s" and units["human.f_axis"] == "N" and units["arm.x[1]"] == "m"
    assert units["estimator.z_x_dot"] == "m/s" and units["controller.e[1]"] == "m"


def test_training_and_predicting_wirings_differ_as_they_should(small_run):
    out, _, _ = small_run
    names, baseline = read_csv(out / "baseline.csv")
    _, predict = read_csv(out / "predict.csv")
    column = names.index("estimator.x_hat_Hd")
    meta = json.loads((out / "predict.meta.json").read_text())
    assert meta["parameters"]["controller"]["mode"] == "intention"
    assert meta["parameters"]["estimator"]["network_file"].endswith("fit.npz")
    assert meta["complete"] is True and meta["versions"]["fmpy"]
    # without a network the estimate is the arm's own position; with one it is not
    np.testing.assert_allclose(baseline[:, column], baseline[:, names.index("human.x_axis")], atol=1e-15)
    assert np.abs(predict[:, column] - predict[:, names.index("human.x_axis")]).max() > 1e-5


def test_extraction_folders_are_removed(small_run):
    _, _, tmpdir = small_run
    assert list(tmpdir.iterdir()) == []


def test_runs_are_deterministic(small_run, tmp_path):
    out, _, _ = small_run
    again = tmp_path / "again"
    assert _cli(str(SMALL), "--out", str(again), "--quiet").returncode == 0
    for name in ("train-a.csv", "predict.csv", "baseline.csv", "metrics.json", "fit.json"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


def test_a_fault_in_an_fmu_stops_the_run_and_keeps_the_results(tmp_path):
    completed = _cli(str(HERE / "scenarios" / "bad_mode.yaml"), "--out", str(tmp_path), "--quiet")
    assert completed.returncode == 1
    assert "FMU 'controller' at t = 0 s" in completed.stderr
    assert "mode must be one of impedance, intention, got 'impedence'" in completed.stderr
    assert "Traceback" not in completed.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["complete"] is False
    assert json.loads((tmp_path / "baseline.meta.json").read_text())["complete"] is False
    assert (tmp_path / "train-a.csv").is_file()  # the runs beside and before the fault are kept


def test_an_output_an_fmu_cannot_compute_names_the_fmu_the_time_and_why(tmp_path):
    """fmi2GetReal returns fmi2Error (not NaN outputs and a failed step later): the run stops at the read."""
    completed = _cli(str(HERE / "scenarios" / "leaves_the_spring.yaml"), "--out", str(tmp_path), "--quiet")
    assert completed.returncode == 1
    assert (
        "error: FMU 'human' at t = 0.216 s: getReal returned Error: PhriHuman 'human': error in computing the "
        "outputs at t = 0.216 s: ValueError: human stiffness"
    ) in completed.stderr
    assert "the arm has left the range (-0.1, 0.2142) m" in completed.stderr and "Traceback" not in completed.stderr
    meta = json.loads((tmp_path / "baseline.meta.json").read_text())
    assert meta["complete"] is False and meta["recorded_until"] == pytest.approx(0.214)


def test_a_bad_scenario_is_one_clear_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nstep: 0.001\nstop: 1\nfmus: {arm: {component: arm}}\nconections: []\n")
    completed = _cli(str(bad), "--out", str(tmp_path / "out"))
    assert completed.returncode == 2
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and "conections: unknown key (did you mean 'connections'?)" in lines[0]
    assert str(bad) in lines[0]
    assert not (tmp_path / "out").exists()


def test_check_validates_without_running(tmp_path):
    completed = _cli("check", str(SMALL))
    assert completed.returncode == 0, completed.stderr
    assert "ok (4 simulation(s), 4 phase(s))" in completed.stdout
    assert "unconnected" not in completed.stdout
    system = (REPO / "scenarios" / "system.yaml").read_text()
    open_input = tmp_path / "open.yaml"
    open_input.write_text("\n".join(line for line in system.splitlines() if "x_ddot[1] -> human" not in line))
    completed = _cli("check", str(open_input))
    assert completed.returncode == 0, completed.stderr
    assert "unconnected input (kept at its start value): human.x_ddot[1]" in completed.stdout


def test_extends_merges_mappings_and_phases_by_name():
    scenario = load(HERE / "scenarios" / "bad_mode.yaml")
    assert scenario.name == "bad_mode" and scenario.stop == 0.4
    assert [p.name for p in scenario.phases] == ["train", "fit", "predict", "baseline"]
    assert scenario.phases[3].parameters == {"controller": {"mode": "impedence"}}
    assert len(scenario.connections) == 27


@pytest.mark.parametrize(
    "text, message",
    [
        ("name: x\nstep: -1\nstop: 1\nfmus: {a: {component: arm}}\nconnections: []\n", "step: must be positive"),
        (
            "name: x\nstep: 0.001\nstart: 2\nstop: 1\nfmus: {a: {component: arm}}\nconnections: []\n",
            "stop: must be after start",
        ),
        ("name: x\nstep: 0.3\nstop: 1\nfmus: {a: {component: arm}}\nconnections: []\n", "does not divide"),
        (
            "name: x\nstep: 0.001\nstop: 1\nfmus: {a: {component: robot}}\nconnections: []\n",
            "fmus.a.component: must be one of arm, human, estimator, controller",
        ),
        (
            "name: x\nstep: 0.001\nstop: 1\nfmus: {a: {component: arm}}\nconnections: [a.x -> b.y]\n",
            "no FMU instance 'b'",
        ),
        ("- just\n- a list\n", "a scenario must be a YAML mapping"),
        ("name: [unclosed\n", "not valid YAML at line"),
    ],
)
def test_scenario_errors_name_the_field(tmp_path, text, message):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace("[", r"\[")) as caught:
        load(path)
    assert str(caught.value).startswith(str(path))


def test_the_shipped_scenarios_are_valid():
    # the generalisation scenarios and the sweeps' base need case 1's trained network; sweep files are not scenarios
    paths = [
        p
        for p in sorted((REPO / "scenarios").rglob("*.yaml"))
        if p.parent.name != "generalisation" and not p.name.startswith("sweep_")
    ]
    assert len(paths) >= 12
    for path in paths:
        scenario = load(path)
        pipeline.check(scenario, Path("/nonexistent"), build=True)


def test_the_shipped_sweeps_are_valid():
    from orchestrator.sweep.study import load_sweep

    for name, count in (
        ("sweep_stiffness.yaml", 9),
        ("sweep_frequency.yaml", 9),
        ("sweep_sensing.yaml", 12),
        ("sweep_beyond_range.yaml", 24),
        ("sweep_case1_sensing.yaml", 32),
    ):
        assert len(load_sweep(REPO / "scenarios" / name).variants) == count


def test_a_network_of_another_scenario_is_found_under_the_results_root(tmp_path):
    """generalisation/*.yaml take case 1's network as network_from: case1/fit, from RESULTS/case1/fit.npz, whatever
    the working directory; a missing one names the scenario that makes it and where it was looked for."""
    scenario = REPO / "scenarios" / "generalisation" / "stiffer_x2.yaml"
    with pytest.raises(ScenarioError) as missing:
        load(scenario, results=tmp_path / "empty")
    assert str(missing.value) == (
        f"{scenario}: phases.predict.network_from: run {REPO / 'scenarios' / 'case1.yaml'} first (with the same "
        f"--results): its fit phase 'fit' writes the network this needs, {tmp_path / 'empty' / 'case1' / 'fit.npz'}"
    )
    network = _trained_network(tmp_path / "results" / "case1" / "fit.npz")
    loaded = load(scenario, results=tmp_path / "results")
    assert loaded.phases[-2].network_file == network.resolve() or any(
        p.network_file == network.resolve() for p in loaded.phases
    )
    completed = _cli("check", str(scenario), "--results", str(tmp_path / "results"), cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    (tmp_path / "elsewhere").mkdir()
    completed = _cli("check", str(scenario), cwd=tmp_path / "elsewhere")  # ./results from there holds no case 1
    assert completed.returncode == 2 and "run " in completed.stderr and "case1.yaml first" in completed.stderr


def _trained_network(path: Path) -> Path:
    from components.rbf import RBFNetwork
    from components.rbf_training import fit_least_squares

    Z = np.random.default_rng(0).uniform(-1, 1, (100, 2))
    return fit_least_squares(RBFNetwork.grid(("f", "x"), (-1, -1), (1, 1), 3), Z, Z[:, 0]).save(path)


@pytest.mark.parametrize("signal_number", [2, 15])  # SIGINT (Ctrl-C), SIGTERM
def test_a_signal_stops_the_run_and_keeps_what_was_recorded(tmp_path, signal_number):
    import signal as signals

    long_run = tmp_path / "long.yaml"
    long_run.write_text(f"extends: {SMALL}\nname: long\nstop: 60.0\nmetrics: {{window: [0.1, 60.0]}}\n")
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", str(long_run), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    # without a terminal the run reports its progress on stderr; its first line (at 10 % of the steps, or after
    # 10 s) says the runs are under way: then the signal comes
    first = process.stderr.readline()
    assert first.startswith("long: ") and "% (" in first, first + process.communicate()[1]
    process.send_signal(signal_number)
    stdout, stderr = process.communicate(timeout=120)
    name = signals.Signals(signal_number).name
    assert process.returncode == 128 + signal_number, stderr  # the shell's convention for a death by signal
    assert f"stopped by {name}" in stderr and "Traceback" not in stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is False
    meta = json.loads((out / "train-a.meta.json").read_text())
    assert meta["complete"] is False and f"stopped by {name}" in meta["fault"]
    names, values = read_csv(out / "train-a.csv")
    assert 0.0 < values[-1, 0] < 60.0 and np.all(np.isfinite(values))
    # the steps taken (the last recorded row is among them), not those planned
    assert values[-1, 0] - 1e-9 <= meta["steps"] * meta["step"] < 60.0
    assert not list(out.glob("*.tmp"))


def test_the_results_folder_has_a_page_to_read_it_in_a_browser(small_run):
    from html.parser import HTMLParser

    out, _, _ = small_run
    metrics = json.loads((out / "metrics.json").read_text())

    class Links(HTMLParser):
        def __init__(self):
            super().__init__()
            self.images, self.links = [], []

        def handle_starttag(self, tag, attrs):
            attrs = dict(attrs)
            if tag == "img":
                self.images.append(attrs["src"])
            if tag == "a":
                self.links.append(attrs["href"])

    text = (out / "index.html").read_text()
    page = Links()
    page.feed(text)
    assert sorted(page.images) == sorted(p.name for p in out.glob("*.png")) and len(page.images) == 5
    assert all((out / link).is_file() for link in page.links) and "metrics.json" in page.links
    assert f"{metrics['force_reduction']:.4f}" in text and "tracking_rmse (mm)" in text and "Complete" in text


def test_figure_titles_cite_the_paper_only_where_a_scenario_reproduces_it():
    case1, case2 = load(REPO / "scenarios" / "case1.yaml"), load(REPO / "scenarios" / "case2.yaml")
    assert case1.report.paper_figures["proposed_trajectory"] == "Fig. 5"
    assert case2.report.paper_figures["proposed_trajectory"] == "Fig. 7"
    assert case2.report.paper_figures["impedance_trajectory"] is None
    assert load(SMALL).report.paper_figures == {}


def test_a_limb_with_inertia_stays_bounded_for_60_s_following_the_identified_observer(tmp_path):
    """Issue 14: with the full eq. (8) limb the paper's static estimate diverges; the identified limb model's observer
    keeps the loop bounded and the force small from rest, over 60 s, on an intention no training run had."""
    out = tmp_path / "out"
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "orchestrator",
            str(HERE / "scenarios" / "full_limb_60s.yaml"),
            "--out",
            str(out),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert completed.returncode == 0, completed.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    fit = metrics["fit"]["fit"]
    assert fit["model"] == "limb"
    assert fit["M_H"] == pytest.approx(0.1, rel=0.02) and fit["C_H"] == pytest.approx(0.1, rel=0.05)
    names, values = read_csv(out / "predict.csv")
    column = {n: values[:, i] for i, n in enumerate(names)}
    assert column["time"][-1] == pytest.approx(60.0)
    after_start = column["time"] >= 1.0
    force = np.abs(column["human.f_axis"][after_start])
    error = np.abs(column["estimator.x_hat_Hd"] - column["human.x_Hd"])[after_start]
    assert force.max() < 0.02  # N; the impedance baseline needs about 0.1 N on this intention
    # the start's error (the limb's velocity relative to the intention is not measured) rings down at the limb's
    # own rate C_H/(2 M_H) = 0.5/s: a few millimetres in the first seconds, then nothing grows
    assert error.max() < 1e-2
    late = column["time"] >= 50.0
    assert np.abs(column["estimator.x_hat_Hd"] - column["human.x_Hd"])[late].max() < 1e-5
    assert np.abs(column["human.f_axis"][late]).max() <= force.max()
    assert np.all(column["estimator.outside"] == 0.0)


def _max_rss_kib(arguments: list[str], tmp_path: Path) -> int:
    """The peak resident memory of one orchestrator process (its own, read with wait4)."""
    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", *arguments],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        cwd=REPO,
        env={**os.environ, "TMPDIR": str(tmp_path)},
    )
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    assert process.returncode == 0, process.stderr.read().decode()[-2000:]
    return usage.ru_maxrss


def test_memory_does_not_grow_with_the_length_of_a_run(tmp_path):
    """Issue 15: the trace streams to disk as it is recorded (and the CSV is written from there a chunk at a time),
    so a run ten times as long peaks at the same memory (within 10 %)."""
    peaks = {}
    for stop in (20, 200):
        scenario = tmp_path / f"long_{stop}.yaml"
        scenario.write_text(f"extends: {REPO / 'scenarios' / 'system.yaml'}\nname: long_{stop}\nstop: {stop}\n")
        peaks[stop] = _max_rss_kib([str(scenario), "--out", str(tmp_path / f"out_{stop}"), "--quiet"], tmp_path)
    rows = sum(1 for _ in open(tmp_path / "out_200" / "run.csv"))
    assert rows == 200_001 + 1  # every step of the long run is in its CSV
    assert peaks[200] <= 1.10 * peaks[20], (
        peaks
    )  # measured: 116.5 MB and 116.2 MB (144.8 MB at 200 s while the CSV was written from a mapped trace)
