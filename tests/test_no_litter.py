"""What a run leaves in the temporary directory: nothing once it ends, and what a killed one left is removed by the
next command, by the record of the process that made it; a folder of such a name that is not one of ours stays."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.process import owners
from orchestrator.storage import locks

HERE = Path(__file__).parent
REPO = HERE.parent
SMALL = HERE / "scenarios" / "small.yaml"


def test_the_folders_a_gone_process_made_are_removed_and_no_others(tmp_path):
    """A folder named as ours but without a record (a user's phri-cosim-2025-01-backup, or one whose maker was
    killed before it wrote the record) stays; one whose record names a process that is gone goes."""
    me = locks.this_process()
    dead = f"{me.pid} 1 {me.host} {me.boot}"  # this PID with another start time: a process that is gone
    made = {}
    for name, record in (
        ("phri-fmu-recorded", dead),
        ("phri-cosim-live", me.line().strip()),
        ("phri-ssp-mine", None),
        (f"phri-fmu-{me.pid}-1-abc", None),
        (f"phri-fmu-{me.pid}-{me.started}-abc", None),
        ("someone-else", dead),
    ):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "x").write_text("x")
        if record is not None:
            (folder / owners.RECORD).write_text(json.dumps({"holder": record, "target": ""}))
        made[name] = folder
    removed = owners.clean_temporary(tmp_path)
    assert [p.name for p in removed] == ["phri-fmu-recorded"]  # only by its record: never by its name alone
    assert sorted(os.listdir(tmp_path)) == sorted(
        [
            "phri-cosim-live",
            "phri-ssp-mine",
            f"phri-fmu-{me.pid}-1-abc",
            f"phri-fmu-{me.pid}-{me.started}-abc",
            "someone-else",
        ]
    )


def test_a_killed_run_leaves_its_extractions_and_the_next_command_removes_them(tmp_path):
    """SIGKILL while the run steps (its FMUs extracted in the temporary directory, its staging folder made): the
    folders it made stay, as nothing can remove them then; the next command on the machine removes them."""
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    env = {**os.environ, "TMPDIR": str(temporary)}
    long = tmp_path / "long.yaml"
    long.write_text(f"extends: {SMALL}\nname: long\nstop: 60.0\nmetrics: {{window: [0.1, 60.0]}}\n")
    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", str(long), "--out", str(tmp_path / "out"), "--quiet", "--workers", "1"],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

    def extracted() -> bool:
        return any(name.startswith("phri-fmu-") for name in os.listdir(temporary))

    while process.poll() is None and not extracted():
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    left = sorted(name for name in os.listdir(temporary) if name.startswith("phri-"))
    assert left and all(name.startswith(f"phri-fmu-{process.pid}-") for name in left), left
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", "check", str(SMALL)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert [name for name in os.listdir(temporary) if name.startswith("phri-")] == []


def test_the_api_leaves_no_temporary_folder_and_a_killed_kernels_is_removed(tmp_path):
    """A run of the API into a temporary folder: the folder goes with the result; one whose process was killed
    (a notebook's kernel ended by SIGKILL) is named and recorded as that process's, and the next run removes it."""
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    script = (
        "import orchestrator as phri, os, signal\n"
        f"s = phri.load_scenario({str(SMALL)!r}, overrides={{'phases': [{{'name': 'only'}}], 'stop': 0.01, "
        "'metrics': None, 'report': None})\n"
        "r = phri.run(s, workers=1)\nassert r.complete\nos.kill(os.getpid(), signal.SIGKILL)\n"
    )
    killed = subprocess.run(
        [sys.executable, "-c", script],
        cwd=REPO,
        env={**os.environ, "TMPDIR": str(temporary)},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    left = [name for name in os.listdir(temporary) if name.startswith("phri-cosim-")]
    assert len(left) == 1 and owners.read(temporary / left[0]) is not None
    again = script.replace(
        "os.kill(os.getpid(), signal.SIGKILL)\n", f"r.close()\nprint(sorted(os.listdir({str(temporary)!r})))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", again],
        cwd=REPO,
        env={**os.environ, "TMPDIR": str(temporary)},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert [name for name in eval(done.stdout) if name.startswith("phri-")] == []
    assert tempfile.gettempdir() != str(temporary)  # the test's own temporary directory was left as it was
