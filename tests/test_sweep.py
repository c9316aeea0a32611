"""Sweeps on dask.distributed: a real scheduler and worker on loopback, failures recorded, resumption, identity."""

from __future__ import annotations

import csv
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.scenario import ScenarioError, load
from orchestrator.storage.results import read_csv
from orchestrator.sweep.study import load_sweep, variant_overrides

HERE = Path(__file__).parent
REPO = HERE.parent
SMALL_SWEEP = HERE / "sweeps" / "small_sweep.yaml"
DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """A `dask scheduler` and one `dask worker` on loopback, as separate processes."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path_factory.mktemp("dask")
    # their scratch space (dask-scratch-space) in the fixture's folder, not the temporary directory
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False", "DASK_TEMPORARY_DIRECTORY": str(logs)}
    scheduler_process = subprocess.Popen(
        [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stdout=open(logs / "scheduler.log", "w"),
        stderr=subprocess.STDOUT,
        env=env,
    )
    worker_process = None
    try:
        # ready when it says so in its log ("Scheduler at: tcp://..."); failed if it exits first
        while "Scheduler at:" not in (logs / "scheduler.log").read_text():
            if scheduler_process.poll() is not None:
                pytest.fail("the dask scheduler did not start: " + (logs / "scheduler.log").read_text()[-500:])
            time.sleep(0.05)
        worker_process = subprocess.Popen(
            [
                str(DASK),
                "worker",
                address,
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-dashboard",
                "--local-directory",
                str(logs),
            ],
            stdout=open(logs / "worker.log", "w"),
            stderr=subprocess.STDOUT,
            env=env,
            cwd=REPO,
        )
        # ready when the scheduler has it ("Registered to: tcp://..." in its log); failed if it exits first
        while "Registered to:" not in (logs / "worker.log").read_text():
            if worker_process.poll() is not None:
                pytest.fail("the dask worker did not start: " + (logs / "worker.log").read_text()[-500:])
            time.sleep(0.05)
        yield address
    finally:
        for process in (worker_process, scheduler_process):
            if process is not None:
                process.terminate()
                try:
                    process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    process.kill()


def _sweep(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "orchestrator", "sweep", *args, "--quiet"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
    )


def test_a_sweep_runs_on_an_existing_cluster_and_records_failures(scheduler, tmp_path):
    completed = _sweep(str(SMALL_SWEEP), "--out", str(tmp_path), "--scheduler", scheduler)
    assert completed.returncode == 1, completed.stderr[-2000:]  # variants failed: said, and the exit code says so
    assert completed.stderr.strip().splitlines()[-1] == (
        f"error: 2 of 4 variants failed (v0001, v0003); their errors are in {tmp_path / 'sweep.csv'} and their "
        f"results under {tmp_path / 'variants'}"
    )
    rows = list(csv.DictReader((tmp_path / "sweep.csv").open()))
    assert [(r["K"], r["mode"]) for r in rows] == [
        ("30.0", "intention"),
        ("30.0", "bogus"),
        ("50.0", "intention"),
        ("50.0", "bogus"),
    ]
    good = [r for r in rows if r["mode"] == "intention"]
    bad = [r for r in rows if r["mode"] == "bogus"]
    assert all(r["status"] == "complete" and float(r["force_reduction"]) > 0 for r in good)
    assert all(
        r["status"] == "failed" and "mode must be one of impedance, intention, got 'bogus'" in r["error"] for r in bad
    )
    for row in bad:  # the row says what the variant's own results say: one record of the fault
        assert (
            row["error"] == json.loads((tmp_path / "variants" / row["variant"] / "metrics.json").read_text())["fault"]
        )
    assert (tmp_path / "small_sweep_K.png").is_file()
    timing = json.loads((tmp_path / "sweep.json").read_text())
    assert timing["workers"] == 1 and timing["variants_run"] == 4
    assert timing["run_tasks"] == 0  # one worker: a variant runs its runs itself
    assert 0.0 < timing["worker_setup_s"] < timing["seconds"]  # the worker prepared once, inside the sweep's time

    # started again with the same --out, only the failed variants run again
    again = _sweep(str(SMALL_SWEEP), "--out", str(tmp_path), "--scheduler", scheduler)
    assert again.returncode == 1
    timing = json.loads((tmp_path / "sweep.json").read_text())
    assert (timing["variants_skipped"], timing["variants_run"]) == (2, 2)
    assert list(csv.DictReader((tmp_path / "sweep.csv").open())) == rows

    # a grid value changed (K 50 -> 45): the variants it made are new, run, and their rows say the new value
    changed = tmp_path.parent / "changed_sweep.yaml"
    changed.write_text(
        SMALL_SWEEP.read_text()
        .replace("values: [30.0, 50.0]", "values: [30.0, 45.0]")
        .replace("base: ../scenarios/small.yaml", f"base: {HERE / 'scenarios' / 'small.yaml'}")
    )
    again = _sweep(str(changed), "--out", str(tmp_path), "--scheduler", scheduler)
    assert again.returncode == 1
    timing = json.loads((tmp_path / "sweep.json").read_text())
    assert (timing["variants_skipped"], timing["variants_run"]) == (1, 3)
    rows = list(csv.DictReader((tmp_path / "sweep.csv").open()))
    assert [(r["K"], r["status"]) for r in rows] == [
        ("30.0", "complete"),
        ("30.0", "failed"),
        ("45.0", "complete"),
        ("45.0", "failed"),
    ]
    assert json.loads((tmp_path / "variants" / "v0002" / "metrics.json").read_text())["complete"] is True

    # the Python API on the same folder: it resumes as the command line does, and gives the table as a DataFrame
    import pandas

    import orchestrator as phri

    result = phri.run_sweep(phri.load_sweep(changed), tmp_path, scheduler=scheduler)
    assert json.loads((tmp_path / "sweep.json").read_text())["variants_skipped"] == 2
    table = result.table
    written = pandas.read_csv(tmp_path / "sweep.csv")
    assert list(table["variant"]) == list(written["variant"]) == ["v0000", "v0001", "v0002", "v0003"]
    assert list(table["status"]) == list(written["status"]) and list(table["K"]) == [30.0, 30.0, 45.0, 45.0]
    assert table["force_reduction"].tolist()[::2] == pytest.approx(written["force_reduction"].tolist()[::2])
    assert table.attrs["units"]["proposed.rms_force"] == "N" and table.attrs["units"]["force_reduction"] == "1"
    assert not result.complete and [r["variant"] for r in result.failed] == ["v0001", "v0003"]
    assert result.variant("v0002").metrics["complete"] is True
    assert result.figures == [tmp_path / "small_sweep_K.png"]  # the sweep keeps its name


def test_a_row_is_reused_only_under_the_same_key_and_the_sweep_says_why_not(tmp_path, monkeypatch):
    """A row's key is its variant's snapshot (the merged scenario, every file it reads by content) and the code's
    identity: any change of a value, a file or the code runs the variant again, for the reason said."""
    from orchestrator.pipeline import provenance
    from orchestrator.storage.outputs import OutputFolder
    from orchestrator.storage.results import write_json
    from orchestrator.sweep.study import (
        CODE_CHANGED,
        FAILED,
        FILES_CHANGED,
        INPUTS_CHANGED,
        KEY,
        NEW,
        check,
        reuse_problem,
        snapshots,
    )

    table = tmp_path / "intention.csv"
    table.write_text("time,x_Hd\n0,0\n1,0.01\n")
    fmu = tmp_path / "arm.fmu"
    fmu.write_bytes(b"one")
    base = tmp_path / "base.yaml"
    base_text = (
        f"extends: {HERE / 'scenarios' / 'small.yaml'}\nname: base\nfmus:\n  arm: {{path: {fmu}}}\n"
        f"  human: {{parameters: {{trajectory: table, trajectory_file: {table}}}}}\n"
    )
    base.write_text(base_text)
    spec = tmp_path / "s.yaml"
    spec.write_text(
        f"name: s\nbase: {base}\nmetric: force_reduction\n"
        "grid:\n  K: {targets: [fmus.controller.parameters.K], values: [30.0, 50.0]}\n"
    )

    def keys() -> list[dict[str, str]]:
        sweep = load_sweep(spec)
        return [snapshot.key() for snapshot in snapshots(check(sweep))]

    first = keys()
    assert first[0] != first[1] and keys() == first  # each variant its own, and the same when nothing changed
    for change in (
        lambda: fmu.write_bytes(b"two"),
        lambda: table.write_text("time,x_Hd\n0,0\n1,0.02\n"),
        lambda: base.write_text(base_text + "step: 0.001\n"),
    ):  # an FMU rebuilt, a table, the base
        change()
        assert all(new["inputs"] != old["inputs"] and new["code"] == old["code"] for new, old in zip(keys(), first))
    fmu.write_bytes(b"one")
    table.write_text("time,x_Hd\n0,0\n1,0.01\n")
    base.write_text(base_text)
    spec.write_text(spec.read_text().replace("50.0", "45.0"))  # one value: only its variant changes
    changed = keys()
    assert changed[0] == first[0] and changed[1] != first[1]

    folder = tmp_path / "sweep" / "variants" / "v0001"
    folder.parent.mkdir(parents=True)

    def row_there(status: str, key: dict[str, str]) -> None:
        with OutputFolder(folder) as out:
            write_json(out.path("metrics.json"), {"complete": status == "complete"})
            write_json(out.path("row.json"), {"variant": "v0001", "K": 45.0, "status": status, KEY: key})
            out.commit()

    key = changed[1]
    assert reuse_problem(folder, 1, key) == NEW
    row_there("complete", key)
    assert reuse_problem(folder, 1, key) is None and reuse_problem(folder, 0, changed[0]) == NEW
    row_there("failed", key)
    assert reuse_problem(folder, 1, key) == FAILED
    row_there("complete", {**key, "inputs": first[1]["inputs"]})
    assert reuse_problem(folder, 1, key) == INPUTS_CHANGED
    row_there("complete", key)
    (folder / "metrics.json").write_text((folder / "metrics.json").read_text().replace("true", "TRUE"))
    assert reuse_problem(folder, 1, key) == FILES_CHANGED  # the same size, another content
    row_there("complete", key)
    identity = {**provenance.code_identity(), "digest": "another"}  # metrics.py or the fit edited
    monkeypatch.setattr(provenance, "code_identity", lambda: identity)
    assert keys()[1]["code"] == "another" and reuse_problem(folder, 1, keys()[1]) == CODE_CHANGED


LONG_SWEEP = """name: long_sweep
base: {base}
metric: force_reduction
phases: [train]
grid:
  K: {{targets: [fmus.controller.parameters.K], values: [30.0, 40.0, 50.0]}}
"""


@pytest.mark.parametrize("number", [2, 15])  # SIGINT to the whole group (a terminal's Ctrl-C), SIGTERM to the sweep
def test_a_signal_stops_the_sweep_keeps_its_rows_and_leaves_nothing_behind(tmp_path, number):
    import signal

    from orchestrator.storage import manifest

    base = tmp_path / "long.yaml"  # a minute a run: only the signal ends the variant
    base.write_text(
        f"extends: {HERE / 'scenarios' / 'small.yaml'}\nname: long\nstop: 60.0\nrecord_every: 1\n"
        "metrics: {window: [0.1, 60.0]}\n"
    )
    spec = tmp_path / "long_sweep.yaml"
    spec.write_text(LONG_SWEEP.format(base=base))
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", "sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
        start_new_session=True,
    )
    variants = out / "variants"

    def stepping() -> bool:  # the first variant's runs have taken steps: their traces have reached its staging folder
        try:
            staging = [p for p in variants.iterdir() if p.name.startswith(".v0000.staging-")]
            return any(
                p.is_file() and p.stat().st_size > 0 and p.name != manifest.OWNER_RECORD
                for folder in staging
                for p in folder.rglob("*")
            )
        except OSError:  # not made yet, or changing under the look
            return False

    while process.poll() is None and not stepping():
        pass
    assert process.poll() is None, process.communicate()[1]
    if number == signal.SIGINT:
        os.killpg(process.pid, number)
    else:
        process.send_signal(number)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 128 + number, stderr
    assert "Traceback" not in stderr, stderr
    name = signal.Signals(number).name
    assert stderr.strip().splitlines()[-1] == (
        f"error: stopped by {name}: 3 variant(s) stopped or not run, kept as such in {out / 'sweep.csv'}; the same "
        "command resumes the sweep"
    )
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert [r["status"] for r in rows] == ["stopped", "not run", "not run"]
    assert "stopped with the sweep" in rows[0]["error"]
    kept = variants / "v0000"  # what the stopped variant recorded, marked incomplete
    assert manifest.complete(kept) and json.loads((kept / "metrics.json").read_text())["complete"] is False
    assert json.loads((kept / "row.json").read_text())["status"] == "stopped"
    assert sorted(p.name for p in variants.iterdir()) == ["v0000"]  # no staging folder, no lock
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert manifest.read(out).kind == "sweep"


def test_a_variant_gives_what_it_gives_alone(tmp_path):
    """The sweep's variant equals the same scenario run on its own (here with the local cluster)."""
    sweep = load_sweep(SMALL_SWEEP)
    completed = _sweep(str(SMALL_SWEEP), "--out", str(tmp_path / "sweep"), "--workers", "2")
    assert completed.returncode == 1, completed.stderr[-2000:]  # its bogus variants fail
    from orchestrator.pipeline import phases as pipeline

    alone = pipeline.run(load(sweep.base, variant_overrides(sweep, sweep.variants[2])), tmp_path / "alone", workers=1)
    # with two workers the runs that go side by side were tasks of their own (the workers share runs, not
    # variants): per variant, training runs a and b with the baseline; the predicting run, alone after the fit, not
    assert json.loads((tmp_path / "sweep" / "sweep.json").read_text())["run_tasks"] == len(sweep.variants) * 3
    variant = json.loads((tmp_path / "sweep" / "variants" / "v0002" / "metrics.json").read_text())
    assert variant == alone.metrics
    assert (tmp_path / "sweep" / "variants" / "v0002" / "predict.csv").read_bytes() == (
        tmp_path / "alone" / "predict.csv"
    ).read_bytes()


def test_a_bad_sweep_file_is_one_clear_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        f"name: x\nbase: {HERE / 'scenarios' / 'small.yaml'}\nmetric: force_reduction\n"
        "grid:\n  K: {targets: [fmus.controller.parameters.K], values: [1.0]}\nseed: 3\n"
    )
    completed = _sweep(str(bad), "--out", str(tmp_path / "out"))
    assert completed.returncode == 2
    assert "seed: unknown key" in completed.stderr and "Traceback" not in completed.stderr
    wrong_target = tmp_path / "target.yaml"
    wrong_target.write_text(
        f"name: x\nbase: {HERE / 'scenarios' / 'small.yaml'}\nmetric: force_reduction\n"
        "grid:\n  K: {targets: [phases.predcit.parameters.controller.K], values: [1.0]}\n"
    )
    completed = _sweep(str(wrong_target), "--out", str(tmp_path / "out"))
    assert completed.returncode == 2 and "no phase 'predcit' (did you mean 'predict'?)" in completed.stderr


def test_random_samples_are_reproducible(tmp_path):
    spec = tmp_path / "random.yaml"
    spec.write_text(
        f"name: r\nbase: {HERE / 'scenarios' / 'small.yaml'}\nmetric: force_reduction\nrandom:\n"
        "  samples: 5\n  seed: 7\n  parameters:\n"
        "    K: {targets: [fmus.controller.parameters.K], uniform: [20.0, 80.0]}\n"
    )
    first, second = load_sweep(spec), load_sweep(spec)
    assert first.variants == second.variants and len(first.variants) == 5
    assert all(20.0 <= v["K"] <= 80.0 for v in first.variants)
    with pytest.raises(ScenarioError, match="random.seed"):
        spec.write_text(spec.read_text().replace("seed: 7", "seed: seven"))
        load_sweep(spec)


def test_a_row_holds_every_case_and_the_safety_verdict():
    from orchestrator.sweep.study import flat as _flat

    metrics = {
        "scenario": "s",
        "complete": True,
        "window": [5, 20],
        "force_reduction": 0.96,
        "impedance": {"phase": "b", "rms_force": 0.09},
        "proposed": {"phase": "p", "rms_force": 0.003},
        "cases": {
            "case2": {"impedance": {"rms_force": 0.03}, "proposed": {"rms_force": 0.0014}, "force_reduction": 0.955}
        },
        "safety": {
            "max_force": 140.0,
            "max_power": 80.0,
            "within_limits": True,
            "runs": {"p": {"peak_force": 1.0, "peak_power": 0.2}, "b": {"peak_force": 0.2, "peak_power": 0.3}},
        },
        "fit": {"fit": {"M_H": 0.05}},
    }
    assert _flat(metrics) == {
        "force_reduction": 0.96,
        "impedance.rms_force": 0.09,
        "proposed.rms_force": 0.003,
        "cases.case2.impedance.rms_force": 0.03,
        "cases.case2.proposed.rms_force": 0.0014,
        "cases.case2.force_reduction": 0.955,
        "safety.within_limits": True,
        "safety.peak_force": 1.0,
        "safety.peak_power": 0.3,
    }


def _batch_with_a_broken_run(out: str) -> tuple[str, bool]:
    """A dask task, as a variant is one: a batch of two runs on the cluster, the second of which cannot start."""
    from dataclasses import replace

    from orchestrator.pipeline import phases as pipeline
    from orchestrator.pipeline.cluster_pool import ClusterPool
    from orchestrator.pipeline.parallel import run_all

    scenario = load(HERE / "scenarios" / "small.yaml")
    files = pipeline.fmu_files(scenario)
    planned = pipeline.systems(scenario, files, pipeline.planned_networks(scenario, Path(out)))
    good = replace(next(system for phase, _, system in planned if phase.name == "baseline"), stop=10.0)
    broken = replace(good, fmus={**good.fmus, "arm": Path(out) / "missing.fmu"})
    pool = ClusterPool()
    assert pool.workers == 2
    try:
        run_all([good, broken], [None, None], pool, csv_files=[Path(out) / "good.csv", Path(out) / "broken.csv"])
    except Exception as error:  # noqa: BLE001 - what the variant would record
        # the good run must be over, its file whole, when the error reaches the variant
        return f"{type(error).__name__}: {error}", (Path(out) / "good.csv").is_file()
    return "no error", False


def test_a_run_that_fails_in_its_task_fails_the_variant_after_the_others_end(tmp_path):
    """A variant's runs as cluster tasks: one that raises makes the variant's error (its row), and the variant
    waits for the other runs before it goes on (its staging folder is removed next, and they write into it)."""
    import dask
    from dask.distributed import Client, LocalCluster

    # the scheduler's scratch space (dask-scratch-space) in the test's folder too, not the temporary directory
    with (
        dask.config.set({"distributed.scheduler.worker-saturation": 1.0, "temporary-directory": str(tmp_path)}),
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0", local_directory=str(tmp_path)
        ) as cluster,
        Client(cluster) as client,
    ):  # as the sweep's cluster: each run goes to a free worker
        error, good_run_ended = client.submit(_batch_with_a_broken_run, str(tmp_path), pure=False).result()
    assert "missing.fmu" in error, error
    assert good_run_ended
    names, values = read_csv(tmp_path / "good.csv")
    assert names[0] == "time" and values[-1, 0] == pytest.approx(10.0)
    assert not (tmp_path / "broken.csv").exists()


def test_a_scheduler_that_is_no_address_is_bad_input_and_makes_nothing(tmp_path):
    completed = _sweep(str(SMALL_SWEEP), "--out", str(tmp_path / "new" / "out"), "--scheduler", "not a url")
    assert completed.returncode == 2 and completed.stderr.strip().splitlines() == [
        (
            "error: --scheduler: 'not a url' is not a scheduler's address (missing port number in address 'not a "
            "url'); e.g. tcp://HOST:8786"
        )
    ]
    assert list(tmp_path.iterdir()) == []


def test_the_sweep_figure_of_runs_without_the_two_controllers_phases_is_drawn(tmp_path):
    """A sweep of a scenario with no impedance and no proposed phase (a plain system) has no force to draw on a log
    axis: the figure says so, where it used to end the sweep in an internal error."""
    from orchestrator.report import plots

    rows = [{"k": 0.5}, {"k": 2.0}, {"k": 3e9, "rms_force": float("nan")}]
    path = plots.sweep(tmp_path / "k.png", "swt: rms_force", "k", rows, "rms_force", "N")
    assert path.is_file() and path.stat().st_size > 0


def test_a_users_text_with_dollars_is_drawn_as_written(tmp_path):
    """matplotlib reads '$...$' as mathematics: a metric or a figure reference such as '$\\foo{$' failed the whole
    figure, after every run (an internal error that lost them)."""
    from orchestrator.report import plots

    rows = [{"k": 0.5, "$\\foo{$": 1.0, "mode": "a$b"}, {"k": 2.0, "$\\foo{$": 2.0, "mode": "a$b"}]
    path = plots.sweep(tmp_path / "k.png", "swt: $\\foo{$", "k", rows, "$\\foo{$", "N", others=("mode",))
    assert path.is_file() and path.stat().st_size > 0
    title = plots.title_for("pf", "interaction force", "Fig. $\\foo{$")
    time = [0.0, 0.5, 1.0]
    path = plots.force(tmp_path / "f.png", title, [("impedance", "impedance control", time, [0.0, 0.1, 0.0])])
    assert path.is_file() and path.stat().st_size > 0


def test_a_population_with_a_choice_of_words_is_drawn_over_its_numeric_parameters(tmp_path):
    """A random sweep whose first parameter is a choice of words (no axis): the population figure is drawn over the
    numeric ones, or per parameter where fewer than two are numeric, never an internal error after every run."""
    from orchestrator.sweep.study import plot

    def sweep_file(name: str, extra: str) -> Path:
        path = tmp_path / f"{name}.yaml"
        path.write_text(
            f"name: {name}\nbase: {HERE / 'scenarios' / 'small.yaml'}\nmetric: force_reduction\n"
            "random:\n  samples: 3\n  seed: 1\n  parameters:\n"
            "    mode: {targets: [fmus.controller.parameters.mode], choice: [intention, impedance]}\n"
            "    K: {targets: [fmus.controller.parameters.K], loguniform: [10.0, 100.0]}\n" + extra
        )
        return path

    rows = [
        {
            "status": "complete",
            "mode": mode,
            "K": k,
            "D": 2.0 * k,
            "force_reduction": 0.5,
            "proposed.rms_force": 0.1,
            "impedance.rms_force": 0.2,
        }
        for mode, k in (("intention", 10.0), ("impedance", 40.0), ("intention", 99.0))
    ]
    one = load_sweep(sweep_file("one", ""))
    assert [p.name for p in plot(tmp_path / "one", one, rows)] == ["one_K.png"]
    two = load_sweep(sweep_file("two", "    D: {targets: [fmus.controller.parameters.D], uniform: [1.0, 300.0]}\n"))
    assert [p.name for p in plot(tmp_path / "two", two, rows)] == ["two_K.png"]


def test_a_population_figure_without_safety_peaks_on_a_log_axis_is_drawn(tmp_path):
    """No safety check (a scenario without force or velocity to check) and a first parameter over a decade: the
    peaks' panel is empty, not an error from a log axis with no data."""
    from orchestrator.report import plots

    rows = [{"a": 150.0, "b": 1.0, "force_reduction": float("nan")}, {"a": 600.0, "b": 2.0, "force_reduction": 0.9}]
    path = plots.population(tmp_path / "p.png", "p", rows, ["a", "b"], "force_reduction")
    assert path.is_file() and path.stat().st_size > 0


def test_check_takes_every_shipped_sweep_file(tmp_path):
    """``check`` of a sweep file: the base, every variant's values at every target, a sample of variants' runs; every
    sweep that ships passes (given case 1's network, which the small scenario's fit stands in for: same inputs)."""
    import orchestrator as phri
    from orchestrator.sweep.study import check_before_running, is_sweep_file

    results = tmp_path / "results"
    phri.run(phri.load_scenario(HERE / "scenarios" / "small.yaml"), results / "case1", workers=1).close()
    shipped = [path for path in sorted((REPO / "scenarios").glob("sweep_*.yaml")) if is_sweep_file(path)]
    assert len(shipped) >= 6
    for path in shipped:
        simulations, checked = check_before_running(load_sweep(path, results))
        assert simulations >= 1 and checked[0] == "v0000", path
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "orchestrator",
            "check",
            str(REPO / "scenarios" / "sweep_stiffness.yaml"),
            "--results",
            str(results),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "sweep_stiffness.yaml: ok (base sweep_base.yaml: " in done.stdout and "v0008 checked" in done.stdout


def test_check_of_a_sweep_file_names_the_sweep_files_field(tmp_path):
    from orchestrator.sweep.study import check_before_running

    with pytest.raises(ScenarioError) as error:  # the base's own problem: no case 1 network in these results
        check_before_running(load_sweep(REPO / "scenarios" / "sweep_stiffness.yaml", tmp_path / "results"))
    assert error.value.field == "base" and "sweep_base.yaml: phases.predict.network_from: run " in str(error.value)
    (tmp_path / "bad.yaml").write_text(
        f"name: bad\nbase: {HERE / 'scenarios' / 'small.yaml'}\nmetric: force_reduction\n"
        "grid:\n  K:\n    targets: [fmus.controller.parameters.K_gain]\n"
        "    values: [30.0, 50.0]\n"
    )
    with pytest.raises(ScenarioError) as error:  # a parameter no FMU has: found when the variants' runs are checked
        check_before_running(load_sweep(tmp_path / "bad.yaml"))
    assert error.value.field == "grid.K" and "K_gain" in error.value.message and "\n" not in str(error.value)
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "check", str(tmp_path / "bad.yaml")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2 and done.stderr.startswith(f"error: {tmp_path / 'bad.yaml'}: grid.K: with K=30")
    assert len(done.stderr.splitlines()) == 1, done.stderr


@pytest.mark.parametrize("others", [["mass_kg"], ["mass_kg", "damping_N_s_m"]])
def test_a_grid_sweeps_figure_keeps_its_legends_inside_it(tmp_path, monkeypatch, others):
    """A grid of three parameters (the corners of a population): each figure against one of them had a legend of every
    other combination, twice over, that ran off the figure's right edge."""
    import itertools

    from orchestrator.report import plots

    drawn = []
    real_save = plots._save
    monkeypatch.setattr(plots, "_save", lambda figure, path: drawn.append(figure) or real_save(figure, path))
    rows = [
        {
            "stiffness_N_m": k,
            "mass_kg": m,
            "damping_N_s_m": c,
            "impedance.rms_force": 2.0 + k / 300,
            "proposed.rms_force": 0.1 * k / 150 + c / 300,
            "force_reduction": 0.96 - k / 6000 - c / 1000,
        }
        for k, m, c in itertools.product([150.0, 600.0], [0.8, 2.5], [5.0, 30.0])
    ]
    plots.sweep(tmp_path / "k.png", "corners: force_reduction", "stiffness_N_m", rows, "force_reduction", "1", others)
    (figure,) = drawn
    renderer = figure.canvas.get_renderer()
    legends = [axes.get_legend() for axes in figure.axes if axes.get_legend() is not None]
    assert len(legends) == 2
    for legend in legends:
        box = legend.get_window_extent(renderer)
        assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= figure.bbox.x1 and box.y1 <= figure.bbox.y1, box
