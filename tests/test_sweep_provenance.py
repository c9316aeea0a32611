"""A sweep's variants run from what the sweep read, on any worker: a worker in another directory, a base scenario
edited while the sweep runs, a worker that runs other code, a scheduler lost mid-sweep."""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import orchestrator as phri
from orchestrator.pipeline import provenance
from orchestrator.storage import manifest

HERE = Path(__file__).parent
REPO = HERE.parent
DASK = Path(sys.executable).with_name("dask")
SMALL = HERE / "scenarios" / "small.yaml"


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Cluster:
    """A `dask scheduler` on loopback and the `dask worker` processes started for it, each in a folder and with an
    environment of its own; every process ended at the close."""

    def __init__(self, logs: Path) -> None:
        self.logs, self.processes = logs, []
        self.address = f"tcp://127.0.0.1:{_free_port()}"
        self.scheduler = self._start(
            "scheduler",
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", self.address.rsplit(":", 1)[1], "--no-dashboard"],
            "Scheduler at:",
        )

    def _start(self, name: str, command: list[str], ready: str, cwd: Path = REPO, env: dict | None = None):
        log = self.logs / f"{name}.log"
        process = subprocess.Popen(
            command,
            stdout=open(log, "w"),
            stderr=subprocess.STDOUT,
            cwd=cwd,
            env={
                **os.environ,
                "DASK_DISTRIBUTED__WORKER__DAEMON": "False",
                # its scratch space (dask-scratch-space) in the test's folder
                "DASK_TEMPORARY_DIRECTORY": str(self.logs),
                **(env or {}),
            },
        )
        self.processes.append(process)
        while ready not in log.read_text():  # ready when it says so in its log; failed if it exits first
            if process.poll() is not None:
                pytest.fail(f"dask {name} did not start: {log.read_text()[-800:]}")
            time.sleep(0.05)
        return process

    def worker(self, name: str, cwd: Path = REPO, env: dict | None = None) -> str:
        """A worker in ``cwd``; its address."""
        self._start(
            name,
            [
                str(DASK),
                "worker",
                self.address,
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-dashboard",
                "--name",
                name,
                "--local-directory",
                str(self.logs / name),
            ],
            "Registered to:",
            cwd,
            env,
        )
        text = (self.logs / f"{name}.log").read_text()
        return text.split("Start worker at:", 1)[1].split()[0]

    def close(self) -> None:
        for process in reversed(self.processes):
            if process.poll() is None:
                process.terminate()
                try:
                    process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    process.kill()


@pytest.fixture
def cluster(tmp_path):
    started = Cluster(tmp_path)
    try:
        yield started
    finally:
        started.close()


def _sweep(spec: Path, out: Path, scheduler: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "orchestrator",
            "sweep",
            str(spec),
            "--out",
            str(out),
            "--scheduler",
            scheduler,
            "--quiet",
        ],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


TABLE = "time,x_Hd\n0,0\n0.2,0.02\n0.4,0.01\n"


def test_a_worker_in_another_directory_reads_the_sweeps_files_not_its_own(cluster, tmp_path):
    """A relative intention table is the client's file: the worker, in another folder (where a file of that name
    says something else), runs the variant as the scenario alone gives it."""
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir(), there.mkdir()
    (here / "intention.csv").write_text(TABLE)
    (there / "intention.csv").write_text("time,x_Hd\n0,0.5\n0.4,0.5\n")  # what the worker would read by the path
    (here / "base.yaml").write_text(
        f"extends: {SMALL}\nname: base\nfmus:\n  human:\n    parameters: "
        "{trajectory: table, trajectory_file: intention.csv}\n"
    )
    (here / "s.yaml").write_text(
        "name: s\nbase: base.yaml\nmetric: force_reduction\n"
        "grid:\n  K: {targets: [fmus.controller.parameters.K], values: [30.0]}\n"
    )
    cluster.worker("elsewhere", cwd=there)
    done = _sweep(here / "s.yaml", here / "out", cluster.address, here)
    assert done.returncode == 0, done.stderr[-2000:]
    row = next(csv.DictReader((here / "out" / "sweep.csv").open()))
    alone = subprocess.run(
        [
            sys.executable,
            "-c",
            "import json, orchestrator as phri; s = phri.load_scenario("
            "'base.yaml', overrides={'fmus.controller.parameters.K': 30.0}); "
            "print(json.dumps(phri.run(s, workers=1).metrics))",
        ],
        capture_output=True,
        text=True,
        cwd=here,
        timeout=600,
    )
    assert alone.returncode == 0, alone.stderr[-2000:]
    metrics = json.loads(alone.stdout)
    assert float(row["proposed.rms_force"]) == metrics["proposed"]["rms_force"] > 0
    meta = json.loads((here / "out" / "variants" / "v0000" / "train-a.meta.json").read_text())
    assert meta["parameters"]["human"]["trajectory_file"] == str(here / "intention.csv")  # the client's file
    table_sha = provenance.hashlib.sha256(TABLE.encode()).hexdigest()
    assert meta["provenance"]["files"][str(here / "intention.csv")] == table_sha
    assert meta["provenance"]["code"]["digest"] == provenance.code_digest()


def _other_code(tmp_path: Path) -> Path:
    """A copy of the project's code with one line changed (a comment in the metrics), as a worker from another
    checkout would run."""
    copy = tmp_path / "other"
    for package in provenance.PACKAGES:
        shutil.copytree(REPO / package, copy / package, ignore=shutil.ignore_patterns("__pycache__"))
    with open(copy / "orchestrator" / "report" / "metrics.py", "a") as stream:
        stream.write("# another copy\n")
    return copy


def test_a_worker_that_runs_other_code_is_refused_and_runs_no_variant(cluster, tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(
        f"name: s\nbase: {SMALL}\nmetric: force_reduction\nphases: [train]\n"
        "grid:\n  K: {targets: [fmus.controller.parameters.K], values: [30.0, 50.0]}\n"
    )
    foreign = cluster.worker("foreign", env={"PYTHONPATH": str(_other_code(tmp_path))})
    done = _sweep(spec, tmp_path / "alone", cluster.address, tmp_path)  # only the foreign worker: nothing runs
    assert done.returncode == 1, done.stderr[-2000:]
    notes = [line for line in done.stderr.splitlines() if "runs other code" in line]
    assert len(notes) == 1 and notes[0].startswith(f"note: worker {foreign} runs other code (phri-cosim ")
    rows = list(csv.DictReader((tmp_path / "alone" / "sweep.csv").open()))
    assert [r["status"] for r in rows] == ["error", "error"]
    assert all(r["error"].startswith(f"refused: worker {foreign} runs other code") for r in rows)
    assert not (tmp_path / "alone" / "variants").exists()

    cluster.worker("ours")
    done = _sweep(spec, tmp_path / "out", cluster.address, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert sum("runs other code" in line for line in done.stderr.splitlines()) == 1
    for variant in ("v0000", "v0001"):
        meta = json.loads((tmp_path / "out" / "variants" / variant / "train-a.meta.json").read_text())
        assert meta["provenance"]["code"]["digest"] == provenance.code_digest()
    timing = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert (timing["workers"], timing["workers_refused"]) == (1, 1)


def test_a_lost_scheduler_keeps_the_rows_back_and_marks_the_others(cluster, tmp_path):
    """The scheduler killed while the second variant runs: one line, exit 1, no traceback; sweep.csv holds the
    first variant's row and the others marked lost; no variant folder without its metrics; the next sweep on
    the folder runs them."""
    base = tmp_path / "long.yaml"
    base.write_text(f"extends: {SMALL}\nname: long\nstop: 4.0\nmetrics: {{window: [0.1, 4.0]}}\n")
    spec = tmp_path / "s.yaml"
    spec.write_text(
        f"name: s\nbase: {base}\nmetric: force_reduction\nphases: [train]\n"
        "grid:\n  K: {targets: [fmus.controller.parameters.K], values: [30.0, 40.0, 50.0]}\n"
    )
    cluster.worker("w")
    out = tmp_path / "out"
    sweep = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "orchestrator",
            "sweep",
            str(spec),
            "--out",
            str(out),
            "--scheduler",
            cluster.address,
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    variants = out / "variants"

    def one_done_one_running() -> bool:  # a variant committed, another's staging folder made
        try:
            names = [p.name for p in variants.iterdir()]
        except OSError:
            return False
        return any(not n.startswith(".") and manifest.read(variants / n) is not None for n in names) and any(
            ".staging-" in n for n in names
        )

    while sweep.poll() is None and not one_done_one_running():
        time.sleep(0.02)
    assert sweep.poll() is None, sweep.communicate()[1]
    cluster.scheduler.send_signal(signal.SIGKILL)
    _, stderr = sweep.communicate(timeout=300)
    assert sweep.returncode == 1, stderr
    lines = stderr.strip().splitlines()
    assert "Traceback" not in stderr and len(lines) == 1, stderr
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    lost = [r["variant"] for r in rows if r["status"] == "lost"]
    assert lost and lines[0].startswith(f"error: {len(lost)} variant(s) lost with the cluster (")
    assert all(r["status"] in ("complete", "lost") for r in rows) and "complete" in [r["status"] for r in rows]
    for row in rows:  # a lost variant committed nothing; a complete one, its whole folder with its metrics
        folder = variants / row["variant"]
        assert folder.is_dir() == (row["status"] == "complete"), row
        if folder.is_dir():
            assert manifest.complete(folder) and (folder / "metrics.json").is_file(), folder


def test_a_base_edited_during_the_sweep_changes_nothing_it_runs(tmp_path, monkeypatch):
    """The variants run what the sweep read when it began; resumed with the edited base, they run again, and the
    sweep says why."""
    from orchestrator.sweep import study as sweeps

    base = tmp_path / "base.yaml"
    base.write_text(f"extends: {SMALL}\nname: base\n")
    spec = tmp_path / "s.yaml"
    spec.write_text(
        f"name: s\nbase: {base}\nmetric: force_reduction\n"
        "grid:\n  K: {targets: [fmus.controller.parameters.K], values: [30.0]}\n"
    )
    taken = sweeps.snapshots

    def then_edited(scenarios):
        snapshots = taken(scenarios)
        base.write_text(base.read_text() + "fmus: {human: {parameters: {stiffness_scale: 3.0}}}\n")
        return snapshots

    monkeypatch.setattr(sweeps, "snapshots", then_edited)
    first = phri.run_sweep(phri.load_sweep(spec), tmp_path / "out", workers=1).rows[0]
    monkeypatch.setattr(sweeps, "snapshots", taken)
    alone = phri.run(phri.load_scenario(SMALL, overrides={"fmus.controller.parameters.K": 30.0}), workers=1)
    assert first["status"] == "complete" and first["proposed.rms_force"] == alone.metrics["proposed"]["rms_force"]
    again = phri.run_sweep(phri.load_sweep(spec), tmp_path / "out", workers=1).rows[0]
    timing = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert timing["reused"] == 0 and timing["not_reused"] == {"inputs changed": 1}
    assert again["proposed.rms_force"] != first["proposed.rms_force"]
