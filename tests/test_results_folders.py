"""A rerun into an existing results folder never leaves a mix of two runs: SIGKILL, SIGINT, a full disk, a second
run at the same time. The waits are on what the run reports (its first progress line), never on the clock."""

from __future__ import annotations

import json
import os
import select
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.errors import InputError
from orchestrator.storage.names import inside

HERE = Path(__file__).parent
SMALL = HERE / "scenarios" / "small.yaml"
REPO = HERE.parent


def _run(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "orchestrator", *args], capture_output=True, text=True, cwd=REPO, timeout=600, **kwargs
    )


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _long(tmp_path: Path, gain: float = 45.0) -> Path:
    """The small scenario over 60 s, with another controller gain: a rerun that differs from the first run."""
    path = tmp_path / "long.yaml"
    path.write_text(
        f"extends: {SMALL}\nname: long\nstop: 60.0\nmetrics: {{window: [0.1, 60.0]}}\n"
        f"fmus:\n  controller: {{parameters: {{K: {gain}}}}}\n"
    )
    return path


def _start_and_wait(scenario: Path, out: Path) -> subprocess.Popen:
    """Start a run (its two training runs in two workers) and return once it reports progress (they are stepping)."""
    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", str(scenario), "--out", str(out), "--workers", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    first = process.stderr.readline()
    assert "% (" in first, first + process.communicate()[1]
    return process


@pytest.fixture
def first_run(tmp_path) -> tuple[Path, dict[str, bytes]]:
    out = tmp_path / "out"
    done = _run(str(SMALL), "--out", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    return out, _snapshot(out)


def _leftovers(parent: Path) -> list[str]:
    return sorted(
        p.name for p in parent.iterdir() if ".staging-" in p.name or ".old-" in p.name or p.name.endswith(".tmp")
    )


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (its workers), from /proc."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _exited(pids: list[int], bound_s: float) -> bool:
    """Whether every process in ``pids`` exits, waiting on their pidfds (readable at exit); ``bound_s`` only keeps a
    regression from hanging the suite."""
    fds = []
    for pid in pids:
        try:
            fds.append(os.pidfd_open(pid))
        except ProcessLookupError:
            pass  # gone already
    try:
        while fds:
            ready, _, _ = select.select(fds, [], [], bound_s)
            if not ready:
                return False
            for fd in ready:
                fds.remove(fd)
                os.close(fd)
        return True
    finally:
        for fd in fds:
            os.close(fd)


def test_sigkill_during_a_rerun_leaves_the_first_run_whole(first_run, tmp_path):
    out, before = first_run
    process = _start_and_wait(_long(tmp_path), out)
    workers = _children(process.pid)
    assert len(workers) >= 2, workers  # the two workers (and multiprocessing's resource tracker)
    process.kill()
    process.wait()
    # an orphaned worker would go on writing into the staging folder for 60 s of simulated time: it exits with its
    # parent instead
    assert _exited(workers, bound_s=120.0), "a worker outlived its killed parent"
    assert _snapshot(out) == before  # every file the first run's, metrics.json's complete:true its own
    assert json.loads((out / "metrics.json").read_text())["complete"] is True
    assert _leftovers(tmp_path) == [f".out.staging-{process.pid}"]  # what a killed process cannot remove
    done = _run(str(SMALL), "--out", str(out), "--quiet")  # the next run in that folder removes it
    assert done.returncode == 0, done.stderr
    assert _leftovers(tmp_path) == []


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_a_rerun_leaves_only_the_new_runs_files(first_run, tmp_path, number):
    out, before = first_run
    process = _start_and_wait(_long(tmp_path), out)
    process.send_signal(number)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 128 + number, stderr  # as a shell reports a process the signal ended
    after = _snapshot(out)
    metrics = json.loads(after["metrics.json"])
    assert metrics["complete"] is False and metrics["scenario"] == "long"
    for name, data in after.items():  # nothing of the first run is left: no old fit, figures or traces
        assert name == ".phri-cosim-results" or before.get(name) != data, name
        if name.endswith(".meta.json"):
            meta = json.loads(data)
            assert meta["scenario"] == "long" and meta["complete"] is False
    assert "fit.npz" not in after and not [n for n in after if n.endswith(".png")]
    assert _leftovers(tmp_path) == []


def test_a_second_run_on_the_same_folder_is_refused_naming_the_first(first_run, tmp_path):
    out, _ = first_run
    process = _start_and_wait(_long(tmp_path), out)
    try:
        done = _run(str(SMALL), "--out", str(out), "--quiet")
        assert done.returncode == 2
        assert done.stderr.strip().splitlines() == [
            f"error: {out.resolve()}: another run writes there now (PID {process.pid}); wait for it to end or choose "
            "another --out"
        ]
    finally:
        process.send_signal(signal.SIGTERM)
        process.communicate(timeout=300)
    assert _leftovers(tmp_path) == []


def test_a_full_disk_leaves_the_first_run_whole_and_no_temporary_file(first_run, tmp_path):
    """A tmpfs just larger than the first run's results, in a private mount namespace (unshare): the rerun's
    writes fail with ENOSPC."""
    unshare = shutil.which("unshare")
    probe = subprocess.run([unshare, "-rm", "true"], capture_output=True) if unshare else None
    if probe is None or probe.returncode != 0:
        pytest.skip("this machine cannot mount a small file system for the test (unshare -rm is not permitted)")
    out, before = first_run
    size = sum(len(v) for v in before.values()) + 96 * 1024
    disk = tmp_path / "disk"
    disk.mkdir()
    script = (
        f"mount -t tmpfs -o size={size} tmpfs {disk} && cp -a {out} {disk}/out && "
        f"{sys.executable} -m orchestrator {SMALL} --out {disk}/out --quiet; echo exit=$?; "
        f"{sys.executable} -c \"import json, pathlib, sys; base = pathlib.Path('{disk}'); "
        "print(json.dumps({str(p.relative_to(base)): p.read_bytes().hex() for p in sorted(base.rglob('*')) "
        'if p.is_file()}))"'
    )
    done = subprocess.run(
        [unshare, "-rm", "sh", "-c", script],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
        env={**os.environ, "TMPDIR": str(tmp_path)},
    )
    lines = done.stdout.strip().splitlines()
    assert "exit=1" in lines, done.stdout + done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "No space left on device" in errors[0], done.stderr
    files = {name: bytes.fromhex(data) for name, data in json.loads(lines[-1]).items()}
    assert {name.removeprefix("out/"): data for name, data in files.items() if name.startswith("out/")} == before
    # no staging folder, no .tmp file, no lock file
    assert [name for name in files if not name.startswith("out/")] == []


def test_no_name_writes_outside_the_folder(tmp_path):
    folder = tmp_path / "results"
    folder.mkdir()
    (tmp_path / "elsewhere").mkdir()
    (folder / "link").symlink_to(tmp_path / "elsewhere")
    for name in ("/etc/passwd", "../x", "a/../../x", "link/x", "", ".", "a\0b"):
        with pytest.raises(ValueError):
            inside(folder, name)
    assert inside(folder, "a/b.csv") == folder.resolve() / "a" / "b.csv"


@pytest.mark.parametrize(
    "command",
    [
        [str(SMALL)],
        ["export-ssp", str(SMALL)],
        ["run-ssp", "PACKAGE"],
        ["bench", "--steps", "10"],
        ["sweep", str(HERE / "sweeps" / "small_sweep.yaml")],
    ],
)
def test_a_folder_that_holds_anything_else_is_never_replaced(command, tmp_path):
    """Results replace their folder whole: a folder with other files in it (a home, /etc) is refused, untouched."""
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "notes.txt").write_text("keep me")
    package = tmp_path / "system.ssp"
    package.write_bytes(b"")
    args = [str(package) if a == "PACKAGE" else a for a in command]
    done = _run(*args, "--out", str(precious))
    assert done.returncode == 2, done.stdout + done.stderr
    marker = ".phri-cosim-sweep" if command[0] == "sweep" else ".phri-cosim-results"
    assert (
        done.stderr.strip().splitlines()
        == [
            f"error: {precious}: exists, is not empty and holds no results of phri-cosim (no {marker}); "
            "results replace their folder whole, so choose a new or empty folder"
        ]
        or "system.ssp" in done.stderr
    )
    assert sorted(p.name for p in precious.iterdir()) == ["notes.txt"]
    assert (precious / "notes.txt").read_text() == "keep me"


def test_a_results_folder_is_replaced_and_an_empty_one_used(first_run, tmp_path):
    out, before = first_run
    assert (out / ".phri-cosim-results").is_file()
    empty = tmp_path / "empty"
    empty.mkdir()
    done = _run(str(SMALL), "--out", str(empty), "--quiet")
    assert done.returncode == 0, done.stderr
    assert (empty / "metrics.json").is_file()


@pytest.mark.parametrize("make", ["text", "folder"])
def test_an_fmu_written_never_replaces_another_file(make, tmp_path):
    from fmus.build import bake_network

    target = tmp_path / "target.fmu"
    if make == "text":
        target.write_text("not an FMU")
    else:
        target.mkdir()
    done = _run("container", str(tmp_path), "--out", str(target))
    assert done.returncode == 2 and "exists and is not an FMU" in done.stderr, done.stderr
    with pytest.raises(ValueError, match="not a name for an FMU file"):
        bake_network(tmp_path / "x.fmu", _a_network(tmp_path), target)
    assert target.is_dir() or target.read_text() == "not an FMU"


def _a_network(folder: Path) -> Path:
    import numpy as np

    from components.rbf import RBFNetwork
    from components.rbf_training import fit_least_squares

    Z = np.random.default_rng(0).uniform(-1, 1, (50, 2))
    return fit_least_squares(RBFNetwork.grid(("f", "x"), (-1, -1), (1, 1), 3), Z, Z[:, 0]).save(folder / "n.npz")


def test_the_lock_file_goes_with_the_lock_and_a_stale_one_is_taken_over(tmp_path):
    from orchestrator.storage.outputs import FolderLock

    target = tmp_path / "out"
    stale = tmp_path / ".out.lock"
    stale.write_text("12345\n")  # what a killed run leaves
    with FolderLock(target) as lock:
        assert lock.path == stale and stale.read_text().split()[0] == str(os.getpid())
        with pytest.raises(InputError, match=f"another run writes there now \\(PID {os.getpid()}\\)"):
            FolderLock(target).__enter__()
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    with FolderLock(target):  # and it can be taken again
        pass


def test_a_disk_full_before_the_lock_is_a_fault_not_bad_input_and_leaves_no_lock(tmp_path):
    """A tmpfs filled to its last block before the command starts: exit 1 (the machine, not the input), one line
    that says so, and no lock file, staging folder or folder of its own left on it."""
    unshare = shutil.which("unshare")
    probe = subprocess.run([unshare, "-rm", "true"], capture_output=True) if unshare else None
    if probe is None or probe.returncode != 0:
        pytest.skip("this machine cannot mount a small file system for the test (unshare -rm is not permitted)")
    disk = tmp_path / "disk"
    disk.mkdir()
    script = (
        f"mount -t tmpfs -o size=256k,nr_inodes=64 tmpfs {disk} && mkdir {disk}/keep && "
        f"(cat /dev/zero > {disk}/keep/filler 2>/dev/null; true) && "
        f"{sys.executable} -m orchestrator {SMALL} --out {disk}/keep/out --quiet; echo exit=$?; "
        f"find {disk} -mindepth 1 | sort"
    )
    done = subprocess.run(
        [unshare, "-rm", "sh", "-c", script],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
        env={**os.environ, "TMPDIR": str(tmp_path)},
    )
    lines = done.stdout.strip().splitlines()
    assert "exit=1" in lines, done.stdout + done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "No space left on device" in errors[0], done.stderr
    assert lines[lines.index("exit=1") + 1 :] == [f"{disk}/keep", f"{disk}/keep/filler"]
