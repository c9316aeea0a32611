"""What a results folder may replace, what its lock covers, and what survives a crash of the swap: no command
deletes what it did not write, nested targets never break each other, a mount point is refused before the run, the
fallback swap is recoverable at every instant, and everything is on disk before the marker says it is there.

The waits are on what the programs report (a progress line, a staging folder made), never on the clock."""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.errors import InputError, one_line
from orchestrator.storage import locks, manifest, outputs, targets
from orchestrator.storage.outputs import CommitError, OutputFolder

HERE = Path(__file__).parent
SMALL = HERE / "scenarios" / "small.yaml"
REPO = HERE.parent


def _run(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "orchestrator", *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


def _snapshot(folder: Path) -> dict[str, bytes]:
    """Every file of a results folder but the record of the command that last moved it (orchestrator.process.owners), which
    a crash of the swap may leave in it and which is no result; the marker without its run's id (new each run)."""
    files = {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != manifest.OWNER_RECORD
    }
    if manifest.RUN_MARKER in files:
        content = json.loads(files[manifest.RUN_MARKER])
        content.pop("run", None)
        files[manifest.RUN_MARKER] = json.dumps(content).encode()
    return files


def _one_error(done: subprocess.CompletedProcess) -> str:
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: "), done.stdout + done.stderr
    return lines[0]


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """One run of the small scenario, copied by the tests that need a results folder."""
    out = tmp_path_factory.mktemp("first") / "small"
    done = _run(str(SMALL), "--out", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    return out


def _copy(results: Path, where: Path) -> Path:
    shutil.copytree(results, where)
    return where


def _long(folder: Path, name: str = "long") -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(f"extends: {SMALL}\nname: {name}\nstop: 60.0\nmetrics: {{window: [0.1, 60.0]}}\n")
    return path


def _start(scenario: Path, out: Path, *extra: str) -> subprocess.Popen:
    """A run that has begun stepping (its first progress line)."""
    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", str(scenario), "--out", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    first = process.stderr.readline()
    assert "% (" in first, first + process.communicate()[1]
    return process


# -- what a run may replace ----------------------------------------------------------------------------------


def test_an_input_inside_the_target_is_refused_before_anything_runs(results, tmp_path):
    out = _copy(results, tmp_path / "out")
    before = _snapshot(out)
    scenario = out / "x.yaml"  # a scenario kept in its own results folder
    scenario.write_text(f"extends: {SMALL}\nname: x\n")
    error = _one_error(_run(str(scenario), "--out", str(out)))
    assert error == (
        f"error: {out}: holds {scenario}, an input of this command; results replace their folder "
        "whole, so keep inputs outside it or choose another --out"
    )
    scenario.unlink()
    # the scenario it extends, a network another scenario's fit wrote, an intention table
    parent = out / "base.yaml"
    parent.write_text(f"extends: {SMALL}\n")
    child = tmp_path / "child.yaml"
    child.write_text(f"extends: {parent}\nname: child\n")
    assert f"holds {parent}, an input" in _one_error(_run(str(child), "--out", str(out)))
    parent.unlink()
    reuse = tmp_path / "reuse.yaml"
    reuse.write_text(
        f"extends: {SMALL}\nname: reuse\nphases:\n  - {{name: predict, network_from: out/fit}}\n"
        "report: {impedance: null, proposed: predict}\n"
    )
    assert f"holds {out / 'fit.npz'}, an input" in _one_error(
        _run(str(reuse), "--results", str(tmp_path), "--out", str(out))
    )
    table = out / "train-a.csv"
    tabled = tmp_path / "table.yaml"
    tabled.write_text(
        f"extends: {SMALL}\nname: table\nfmus:\n  human: {{parameters: {{trajectory: table, "
        f"trajectory_file: {table}}}}}\n"
    )
    assert f"holds {table}, an input" in _one_error(_run(str(tabled), "--out", str(out)))
    assert _snapshot(out) == before


def test_the_working_directory_and_what_holds_it_are_refused(results, tmp_path):
    out = _copy(results, tmp_path / "out")
    (out / "deeper").mkdir()
    before = _snapshot(out)
    for cwd, target in ((out, "."), (out / "deeper", ".."), (out / "deeper", str(out))):
        error = _one_error(_run(str(SMALL), "--out", target, cwd=cwd))
        assert error.startswith(f"error: {out}") and f"holds the working directory {cwd}" in error, error
    assert _snapshot(out) == before and (out / "deeper").is_dir()


@pytest.mark.parametrize("stranger", ["notes.txt", "sub/.phri-cosim-results", "link"])
def test_an_entry_the_marker_does_not_list_is_named_and_kept(results, tmp_path, stranger):
    out = _copy(results, tmp_path / "out")
    if stranger == "link":
        (out / "link").symlink_to(tmp_path)
    else:
        (out / stranger).parent.mkdir(exist_ok=True)
        (out / stranger).write_text("mine")
    before = _snapshot(out)
    named = stranger.split("/")[0]
    assert _one_error(_run(str(SMALL), "--out", str(out), "--quiet")) == (
        f"error: {out}: holds {named}, which phri-cosim did not write there; results replace their folder whole, "
        "so move it out or choose another --out"
    )
    assert _snapshot(out) == before


def test_an_older_versions_folder_is_replaced_only_if_it_holds_what_it_wrote(results, tmp_path):
    """An older version's marker is a line of text and lists nothing: its folder is replaced if every file in it
    is of a type this program writes."""
    out = _copy(results, tmp_path / "out")
    (out / ".phri-cosim-results").write_text("results of phri-cosim; this folder may be replaced by a rerun\n")
    (out / "mine.yaml").write_text("a scenario")
    assert "holds mine.yaml, which phri-cosim did not write" in _one_error(_run(str(SMALL), "--out", str(out)))
    (out / "mine.yaml").unlink()
    done = _run(str(SMALL), "--out", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    assert manifest.complete(out) and manifest.read(out).about["command"] == "run"


def test_a_run_and_a_sweep_never_replace_each_others_folders(results, tmp_path):
    sweep_folder = tmp_path / "sweep"
    sweep_folder.mkdir()
    (sweep_folder / ".phri-cosim-sweep").write_text(json.dumps({"phri-cosim": "sweep", "entries": {}}))
    (sweep_folder / "sweep.csv").write_text("variant\n")
    assert _one_error(_run(str(SMALL), "--out", str(sweep_folder))) == (
        f"error: {sweep_folder}: holds a sweep's results (.phri-cosim-sweep), which a run never replaces or writes "
        "into; choose another --out"
    )
    legacy = tmp_path / "legacy_sweep"
    legacy.mkdir()
    (legacy / ".phri-cosim-results").write_text("results of phri-cosim (a sweep, resumed in place)\n")
    assert "holds a sweep's results" in _one_error(_run(str(SMALL), "--out", str(legacy)))
    out = _copy(results, tmp_path / "run")
    before = _snapshot(out)
    assert _one_error(_run("sweep", str(HERE / "sweeps" / "small_sweep.yaml"), "--out", str(out))) == (
        f"error: {out}: holds a run's results (.phri-cosim-results), which a sweep never replaces or writes into; "
        "choose another --out"
    )
    assert _snapshot(out) == before


# -- nested targets ----------------------------------------------------------------------------------------------


def test_nested_targets_are_refused_while_either_runs(tmp_path):
    outer = tmp_path / "nest"
    process = _start(_long(tmp_path), outer)
    try:
        inner = _run(str(SMALL), "--out", str(outer / "sub"), "--quiet")
        assert _one_error(inner) == (
            f"error: {outer / 'sub'}: lies in {outer}, the results folder of a command that writes it now (PID "
            f"{process.pid}); wait for it to end or choose another --out"
        )
        staged = outer / f".nest.staging-{process.pid}" / "x" / "y"
        assert f"lies in {staged.parent.parent}, a folder where phri-cosim stages" in _one_error(
            _run(str(SMALL), "--out", str(staged))
        )
        assert not outer.exists() or list(outer.iterdir()) == []  # the refused runs made nothing there
        assert not (tmp_path / f".nest.staging-{process.pid}" / "x").exists()
    finally:
        process.send_signal(signal.SIGTERM)
        process.communicate(timeout=300)
    assert process.returncode == 143 and manifest.complete(outer)

    inner = _start(_long(tmp_path), outer / "sub")
    try:
        for target in (outer, tmp_path / "elsewhere" / ".." / "nest"):
            assert _one_error(_run(str(SMALL), "--out", str(target))) == (
                f"error: {outer}: holds {outer / 'sub'}, the results folder of a command that writes it now (PID "
                f"{inner.pid}); wait for it to end or choose another --out"
            )
    finally:
        inner.send_signal(signal.SIGINT)
        _, stderr = inner.communicate(timeout=300)
    assert inner.returncode == 130, stderr
    assert (
        manifest.complete(outer / "sub")
        and json.loads((outer / "sub" / "metrics.json").read_text())["complete"] is False
    )
    assert sorted(p.name for p in outer.iterdir()) == sorted(
        [*manifest.read(outer).entries, ".phri-cosim-results", "sub"]
    )


def test_a_target_that_changed_during_the_run_stays_and_the_new_results_are_kept_beside_it(tmp_path):
    out = tmp_path / "out"
    with OutputFolder(out) as folder:
        folder.path("a.csv").write_text("new")
        out.mkdir()
        (out / "theirs.txt").write_text("someone else's")
        with pytest.raises(CommitError, match=r"holds no results of phri-cosim .* the new results were kept in "):
            folder.commit()
    kept = tmp_path / f"out.kept-{os.getpid()}"
    assert (out / "theirs.txt").read_text() == "someone else's" and (kept / "a.csv").read_text() == "new"
    assert manifest.complete(kept)


# -- mount points and a second filesystem --------------------------------------------------------------------------


def _unshare() -> str:
    unshare = shutil.which("unshare")
    probe = subprocess.run([unshare, "-rm", "true"], capture_output=True) if unshare else None
    if probe is None or probe.returncode != 0:
        pytest.skip("this machine cannot mount a file system for the test (unshare -rm is not permitted)")
    return unshare


def test_a_mount_point_is_refused_before_the_run_and_a_folder_in_it_works(tmp_path):
    """A tmpfs and a bind mount, in a private mount namespace: the target is refused (exit 2, what to do instead);
    a folder inside the tmpfs, another filesystem than the checkout's, takes two runs (the second replaces the
    first)."""
    unshare = _unshare()
    volume, bound = tmp_path / "volume", tmp_path / "bound"
    volume.mkdir()
    bound.mkdir()
    run = f"{sys.executable} -m orchestrator {SMALL} --quiet --out"
    script = (
        f"mount -t tmpfs tmpfs {volume} && mount --bind {bound} {bound} && "
        f"{run} {volume}; echo exit=$?; {run} {bound}; echo exit=$?; "
        f"{run} {volume}/results >/dev/null; echo exit=$?; {run} {volume}/results >/dev/null; echo exit=$?; "
        f'{sys.executable} -c "from orchestrator.storage import manifest, mounts; import pathlib; '
        f"print(mounts.filesystem_of(pathlib.Path('{volume}/results')), "
        f"manifest.complete(pathlib.Path('{volume}/results')))\""
    )
    done = subprocess.run([unshare, "-rm", "sh", "-c", script], capture_output=True, text=True, cwd=REPO, timeout=600)
    assert done.stdout.split() == ["exit=2", "exit=2", "exit=0", "exit=0", "tmpfs", "True"], done.stdout + done.stderr
    errors = done.stderr.strip().splitlines()
    assert errors == [
        "error: "
        + one_line(  # as the command line prints it: cut at its limit for long paths
            f"{target}: is a mount point (a filesystem or a bind mount of its own), which no rename can replace; "
            f"write into a folder inside it instead (e.g. --out {target / 'results'})"
        )
        for target in (volume, bound)
    ]


# -- the swap, interrupted at every point ------------------------------------------------------------------------

_CRASH = r"""
import os, shutil, sys
from pathlib import Path
from orchestrator.storage import manifest, outputs

target, kill_at, mode = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
count = [0]


def counted(function):
    def call(*args, **kwargs):
        count[0] += 1
        if count[0] == kill_at:
            os._exit(9)  # the power goes, or SIGKILL: nothing after this call happens
        return function(*args, **kwargs)
    return call


with outputs.OutputFolder(target) as folder:
    for i in range(3):
        folder.path(f"trace{i}.csv").write_text("new" * (i + 1))
    folder.path("deeper/fit.json").write_text("{}")
    if mode == "renames":  # a filesystem without an atomic exchange (NFS)
        outputs._exchange = lambda a, b: False
    else:
        outputs._exchange = counted(outputs._exchange)
    os.rename, os.replace, os.fsync = counted(os.rename), counted(os.replace), counted(os.fsync)
    shutil.rmtree = counted(shutil.rmtree)
    folder.commit()
print(count[0])
"""


def _old_results(target: Path) -> dict[str, bytes]:
    shutil.rmtree(target, ignore_errors=True)
    with OutputFolder(target) as folder:
        folder.path("trace0.csv").write_text("old")
        folder.path("old_only.png").write_bytes(b"\x89PNG")
        folder.commit()
    return _snapshot(target)


@pytest.mark.parametrize("mode", ["exchange", "renames"])
def test_a_crash_at_any_point_of_the_swap_leaves_a_whole_folder_or_one_the_next_run_restores(tmp_path, mode):
    target = tmp_path / "out"
    old = _old_results(target)
    whole = subprocess.run(
        [sys.executable, "-c", _CRASH, str(target), "0", mode], capture_output=True, text=True, cwd=REPO, timeout=120
    )
    assert whole.returncode == 0, whole.stderr
    calls = int(whole.stdout)
    new = _snapshot(target)
    assert manifest.complete(target) and new["trace2.csv"] == b"newnewnew" and "old_only.png" not in new
    assert calls >= 8, calls  # the fsyncs of 5 files and 3 folders, the marker's, the renames
    outcomes = set()
    for kill_at in range(1, calls + 1):
        _old_results(target)
        crashed = subprocess.run(
            [sys.executable, "-c", _CRASH, str(target), str(kill_at), mode],
            capture_output=True,
            text=True,
            cwd=REPO,
            timeout=120,
        )
        assert crashed.returncode == 9, crashed.stderr
        if not target.exists():  # between the two renames: the old results wait beside it, whole
            aside = [p for p in tmp_path.iterdir() if ".old-" in p.name]
            assert mode == "renames" and len(aside) == 1 and manifest.complete(aside[0]), kill_at
        else:
            assert manifest.complete(target) and _snapshot(target) in (old, new), kill_at
        with OutputFolder(target):  # the next command on the target: restores, and removes what is left
            pass
        found = _snapshot(target)
        assert manifest.complete(target) and found in (old, new), kill_at
        outcomes.add("old" if found == old else "new")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["out"], kill_at
    assert outcomes == {"old", "new"}


def test_every_file_and_folder_is_on_disk_before_the_swap_and_the_parent_after(tmp_path, monkeypatch):
    synced: list[tuple[int, int]] = []
    real_fsync = os.fsync

    def fsync(fd: int) -> None:
        stat = os.fstat(fd)
        synced.append((stat.st_dev, stat.st_ino))
        real_fsync(fd)

    def identity(path: Path) -> tuple[int, int]:
        stat = path.lstat()
        return stat.st_dev, stat.st_ino

    monkeypatch.setattr(os, "fsync", fsync)
    for mode in ("exchange", "renames"):
        target = tmp_path / mode
        _old_results(target)
        real_exchange, real_rename = outputs._exchange, os.rename
        swapped = []

        def check_staged(staging: Path) -> None:
            staged = [staging, *staging.rglob("*")]
            missing = [p.name for p in staged if identity(p) not in synced]
            assert missing == [] and (staging / ".phri-cosim-results").is_file(), missing
            swapped.append(len(synced))

        def exchange(a, b):
            check_staged(Path(a))
            return real_exchange(a, b) if mode == "exchange" else False

        def rename(a, b):
            if ".staging-" in str(a) and not str(a).endswith(".new"):  # not the staging folder's making
                check_staged(Path(a))
            return real_rename(a, b)

        monkeypatch.setattr(outputs, "_exchange", exchange)
        monkeypatch.setattr(os, "rename", rename)
        with OutputFolder(target) as folder:
            folder.path("a/b/fit.npz").write_bytes(b"npz")
            folder.path("fig.png").write_bytes(b"png")
            folder.commit()
        monkeypatch.setattr(os, "rename", real_rename)
        assert swapped and identity(tmp_path) in synced[swapped[-1] :], mode  # the parent, after the swap


def _failing_rename(*fragments: str):
    """os.rename, failing with EIO for a source whose path holds one of ``fragments``."""
    real_rename = os.rename

    def rename(a, b):
        if any(fragment in str(a) for fragment in fragments):
            raise OSError(errno.EIO, "Input/output error")
        return real_rename(a, b)

    return rename


def test_a_failed_second_rename_puts_the_old_results_back_and_says_where_the_new_are(tmp_path, monkeypatch):
    target = tmp_path / "out"
    old = _old_results(target)
    real_rename = os.rename
    rename = _failing_rename(".staging-")

    monkeypatch.setattr(outputs, "_exchange", lambda a, b: False)
    with OutputFolder(target) as folder:
        monkeypatch.setattr(os, "rename", rename)  # at the commit (not at the trial move of the target before)
        folder.path("trace0.csv").write_text("new")
        staging = folder.staging
        with pytest.raises(CommitError) as raised:
            folder.commit()
    assert str(raised.value) == (
        f"{target}: the new results could not be moved in (Input/output error); the "
        f"previous results are back in place, the new ones in {staging} (removed by the "
        "next run there)"
    )
    assert _snapshot(target) == old and (staging / "trace0.csv").read_text() == "new"

    rename_nothing_back = _failing_rename(".staging-", ".old-")
    monkeypatch.setattr(os, "rename", real_rename)
    with OutputFolder(target) as folder:
        monkeypatch.setattr(os, "rename", rename_nothing_back)
        folder.path("trace0.csv").write_text("newer")
        staging = folder.staging
        with pytest.raises(
            CommitError,
            match=r"they are in .*staging.*, and the previous ones in .*\.old-\d+, which "
            r"the next run on .* puts back",
        ):
            folder.commit()
    monkeypatch.setattr(os, "rename", real_rename)
    assert not target.exists()
    with OutputFolder(target):
        pass
    assert _snapshot(target) == old and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def _dead_holder() -> str:
    """The lock line of a command that is gone: this PID, but another start time (a reused PID)."""
    me = locks.this_process()
    return f"{me.pid} 1 {me.host} {me.boot}"


def _side(folder: Path, target: str, holder: str | None) -> Path:
    """A side folder with a file in it, and, unless ``holder`` is None, the record of the command that made it."""
    folder.mkdir()
    (folder / "x.csv").write_text("left")
    if holder is not None:
        (folder / manifest.OWNER_RECORD).write_text(json.dumps({"holder": holder, "target": target}))
    return folder


def test_only_folders_a_gone_command_left_beside_the_target_are_removed_or_put_back(tmp_path, capsys):
    """A side folder's record says which command made it: one a command that is gone left is removed (or put back,
    for moved-aside results); one without a record (a user's, named like ours), with another target's record, with
    the record of a live command (PID 1, never this program), or with a PID not its name's, is never touched."""
    target = tmp_path / "out"
    old = _old_results(target)
    pid = os.getpid()
    dead, live = (
        _dead_holder(),
        f"1 {locks.process_start(1) or '-'} {locks.this_process().host} {locks.this_process().boot}",
    )
    _side(tmp_path / f".out.staging-{pid}", "out", dead)
    _side(tmp_path / f".out.old-{pid}", "out", dead)
    kept = [
        _side(tmp_path / ".out.old-1", "out", None),
        _side(tmp_path / ".out.staging-1", "out", live),
        _side(tmp_path / ".out.old-7", "other", dead),
        _side(tmp_path / ".out.staging-8", "out", dead),
    ]
    with OutputFolder(target):
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out", *(k.name for k in kept)])
    assert _snapshot(target) == old and all((k / "x.csv").read_text() == "left" for k in kept)
    shutil.rmtree(target)  # a user's '.out.old-1' is never taken for the results a stopped command moved aside
    with OutputFolder(target):
        pass
    assert not target.exists() and (tmp_path / ".out.old-1" / "x.csv").is_file()
    assert "put back" not in capsys.readouterr().err
    old = _old_results(target)
    os.rename(target, tmp_path / f".out.old-{pid}")  # what a crash between the two renames leaves, with its record
    (tmp_path / f".out.old-{pid}" / manifest.OWNER_RECORD).write_text(json.dumps({"holder": dead, "target": "out"}))
    with OutputFolder(target):
        pass
    assert _snapshot(target) == old and not (target / manifest.OWNER_RECORD).exists()
    assert capsys.readouterr().err.strip() == (
        f"note: {target}: put back the results a stopped command had moved aside (.out.old-{pid})"
    )


# -- the lock ----------------------------------------------------------------------------------------------------


def test_a_lock_names_its_owner_and_the_probe_tells_live_from_stale(tmp_path):
    target = tmp_path / "out"
    lock_file = locks.lock_path(target)
    with locks.FolderLock(target):
        owner = locks.parse_holder(lock_file.read_text())
        assert owner == locks.this_process() and owner.alive() is True
        assert locks.held(lock_file) == owner
    assert locks.held(lock_file) is None and not lock_file.exists()
    lock_file.write_text(f"{os.getpid()} 1 {locks.this_process().host} {locks.this_process().boot}\n")
    assert locks.parse_holder(lock_file.read_text()).alive() is False  # this PID, but another start: a reused PID
    assert locks.held(lock_file) is None  # no flock on it: stale whatever it says


def _exclusive(monkeypatch, folder: Path) -> None:
    """The lock as on a network filesystem (NFS, CIFS, sshfs), where it is an exclusive file."""
    monkeypatch.setattr(locks, "is_network_filesystem", lambda path: True)
    monkeypatch.setattr(locks, "filesystem_of", lambda path: "nfs4")
    locks._NOTED.discard(str(folder))


def test_on_a_network_filesystem_the_lock_is_an_exclusive_file_that_says_whose_it_is(tmp_path, monkeypatch, capsys):
    _exclusive(monkeypatch, tmp_path)
    target = tmp_path / "out"
    lock_file = locks.lock_path(target)
    me = locks.this_process()
    with locks.FolderLock(target):
        assert locks.parse_holder(lock_file.read_text()) == me and locks.held(lock_file) == me
        with pytest.raises(InputError, match=rf"another run writes there now \(PID {os.getpid()}\); wait"):
            locks.FolderLock(target).__enter__()
    assert not lock_file.exists() and sorted(os.listdir(tmp_path)) == []
    assert capsys.readouterr().err.strip() == (
        f"note: {tmp_path}: a nfs4 filesystem, where flock holds on one host "
        "only; the results folder's lock is an exclusive lock file instead"
    )
    for stale in (
        f"{os.getpid()} 1 {me.host} {me.boot}",
        f"4194304 - {me.host} {me.boot}",
        f"{os.getpid()} {me.started} {me.host} another-boot",
    ):
        lock_file.write_text(stale + "\n")  # a reused PID, a PID gone, a lock from before a reboot: taken over
        with locks.FolderLock(target):
            assert locks.parse_holder(lock_file.read_text()) == me
    lock_file.write_text(f"{os.getpid()} {me.started} elsewhere {me.boot}\n")
    with pytest.raises(
        InputError,
        match=rf"\(PID {os.getpid()} on elsewhere\); if that run is gone, remove "
        rf"{lock_file}; wait",
    ):
        locks.FolderLock(target).__enter__()
    assert lock_file.read_text().split()[2] == "elsewhere"  # another host's lock is never taken


def test_where_flock_fails_the_lock_says_so_once_and_is_an_exclusive_file(tmp_path, monkeypatch, capsys):
    real_flock = locks.fcntl.flock

    def flock(fd, operation):
        if operation & locks.fcntl.LOCK_EX:
            raise OSError(errno.ENOLCK, "No locks available")
        return real_flock(fd, operation)

    monkeypatch.setattr(locks.fcntl, "flock", flock)
    monkeypatch.setattr(locks, "_NO_FLOCK", set())
    target = tmp_path / "out"
    for _ in range(2):
        with OutputFolder(target) as folder:
            assert locks.parse_holder(locks.lock_path(target).read_text()) == locks.this_process()
            folder.path("a.csv").write_text("a")
            folder.commit()
    assert capsys.readouterr().err.strip() == (
        f"note: {tmp_path}: flock does not work here (No locks available); "
        "the results folder's lock is an exclusive lock file instead"
    )
    assert sorted(os.listdir(tmp_path)) == ["out"]


def test_the_mount_table_tells_network_filesystems_and_mount_points(monkeypatch, tmp_path):
    from orchestrator.storage import mounts

    monkeypatch.setattr(
        mounts,
        "mounts",
        lambda: [("/", "ext4"), ("/srv/share", "nfs4"), ("/srv/share/x y", "tmpfs"), ("/home/u/remote", "fuse.sshfs")],
    )
    assert mounts.filesystem_of(Path("/srv/share/results")) == "nfs4"
    assert mounts.filesystem_of(Path("/srv/share/x y/results")) == "tmpfs"
    assert mounts.filesystem_of(Path("/srv/shared")) == "ext4"
    assert mounts.is_network_filesystem(Path("/home/u/remote/out"))
    assert not mounts.is_network_filesystem(Path("/srv/share/x y"))
    assert mounts._unescape(r"/mnt/with\040space\011tab") == "/mnt/with space\ttab"


def test_a_folder_of_an_overlays_lower_layer_is_refused_before_the_run(tmp_path):
    """A results folder that came with a container image: on overlayfs a directory of the lower layer cannot be
    renamed (EXDEV), which no other check sees; the run is refused before it starts, and a new folder inside works."""
    unshare = _unshare()
    lower, upper, work, merged = (tmp_path / name for name in ("lower", "upper", "work", "merged"))
    for folder in (lower, upper, work, merged):
        folder.mkdir()
    seed = subprocess.run(
        [sys.executable, "-m", "orchestrator", str(SMALL), "--quiet", "--out", str(lower / "res")],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
    )
    assert seed.returncode == 0, seed.stderr
    run = f"{sys.executable} -m orchestrator {SMALL} --quiet --out"
    probe = f"{sys.executable} -c \"import os; os.mkdir('{merged}/p'); os.rename('{merged}/p', '{merged}/q')\""
    script = (
        f"mount -t overlay overlay -o lowerdir={lower},upperdir={upper},workdir={work},redirect_dir=off "
        f"{merged} || exit 97; {run} {merged}/res; echo exit=$?; {run} {merged}/res/results >/dev/null; "
        f"echo exit=$?; {probe} 2>/dev/null; echo new-folders-move=$?"
    )
    done = subprocess.run([unshare, "-rm", "sh", "-c", script], capture_output=True, text=True, cwd=REPO, timeout=600)
    if done.returncode == 97:
        pytest.skip(f"this kernel cannot mount an overlay filesystem here: {done.stderr.strip()[-200:]}")
    errors = done.stderr.strip().splitlines()
    assert errors[0] == (
        f"error: {merged / 'res'}: cannot be renamed (a folder of an overlay filesystem's lower layer, as in a "
        "container image), and results replace their folder by a rename; write them into a new folder"
    )
    # in a user namespace overlayfs renames no folder at all, not even a new one: refused too, before the run
    if done.stdout.split()[-1] == "new-folders-move=0":
        assert done.stdout.split() == ["exit=2", "exit=0", "new-folders-move=0"], done.stdout + done.stderr
        assert len(errors) == 1
    else:
        assert done.stdout.split() == ["exit=2", "exit=2", "new-folders-move=1"], done.stdout + done.stderr
        assert errors[1:] == [
            (
                f"error: {merged / 'res' / 'results'}: folders cannot be renamed there (an overlay filesystem, as in a "
                "container), and results are swapped in by a rename; write them to another filesystem (a volume)"
            )
        ]
    left = [p.relative_to(upper) for p in upper.rglob(".*")]  # no lock, staging or probe folder left behind
    assert sorted(os.listdir(lower)) == ["res"] and left == [], left


def test_a_lock_that_is_a_link_is_refused_and_its_target_untouched(tmp_path):
    precious = tmp_path / "precious.txt"
    precious.write_text("the user's own")
    (tmp_path / ".out.lock").symlink_to(precious)
    assert _one_error(_run(str(SMALL), "--out", str(tmp_path / "out"), "--quiet")) == (
        f"error: {tmp_path / 'out'}: its lock {tmp_path / '.out.lock'} is a symbolic link, not a lock file of "
        "phri-cosim; remove it or choose another --out"
    )
    assert precious.read_text() == "the user's own" and not (tmp_path / "out").exists()


def test_side_folders_belong_to_their_own_target_only(tmp_path, results):
    """'.run.old-1.old-7' is the folder a swap of the target 'run.old-1' left aside, not one of 'run': the next
    command on 'run' neither restores nor removes it; and such names are never targets themselves."""
    other = _copy(results, tmp_path / ".run.old-1.old-4242")
    staging = tmp_path / ".run.old-1.staging-4243"
    staging.mkdir()
    before = _snapshot(other)
    with OutputFolder(tmp_path / "run") as folder:
        folder.path("a.csv").write_text("a")
        folder.commit()
    assert _snapshot(other) == before and staging.is_dir()
    assert sorted(os.listdir(tmp_path / "run")) == [manifest.RUN_MARKER, "a.csv"]
    for name in (".run.old-1.old-4242", ".out.staging-12", ".out.staging-12.new"):
        with pytest.raises(InputError, match="a name phri-cosim keeps for the (old|staging) folder of"):
            outputs.check_target(tmp_path / name)


def test_a_link_loop_or_an_overlong_name_as_target_is_bad_input(tmp_path):
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    assert _one_error(_run(str(SMALL), "--out", str(tmp_path / "loop1"))) == (
        f"error: {tmp_path / 'loop1'}: a loop of symbolic links (choose another --out)"
    )
    assert (tmp_path / "loop1").is_symlink()
    for target in (tmp_path / ("a" * 240), tmp_path / ("b" * 300) / "x"):
        assert "is longer than" in _one_error(_run(str(SMALL), "--out", str(target)))
    assert sorted(os.listdir(tmp_path)) == ["loop1", "loop2"]


def test_a_trial_move_that_cannot_be_undone_says_where_the_folder_is_and_the_next_run_puts_it_back(
    tmp_path, monkeypatch
):
    target = tmp_path / "out"
    old = _old_results(target)
    real_rename = os.rename
    rename = _failing_rename(".old-")

    monkeypatch.setattr(targets, "filesystem_of", lambda path: "overlay")  # where the trial move is made
    monkeypatch.setattr(os, "rename", rename)
    with pytest.raises(
        InputError,
        match=r"a trial move could not be undone \(Input/output error\); the folder is in "
        r".*\.out\.old-\d+, which the next command on .* puts back",
    ):
        with OutputFolder(target):
            pass
    monkeypatch.setattr(os, "rename", real_rename)
    with OutputFolder(target):
        pass
    assert _snapshot(target) == old and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_file_dropped_in_after_the_last_check_is_kept_with_the_previous_results(tmp_path, monkeypatch, capsys):
    target = tmp_path / "out"
    old = _old_results(target)
    real_exchange = outputs._exchange

    def exchange(a, b):  # the user's file arrives between the last check and the swap
        (Path(b) / "notes.txt").write_text("mine")
        return real_exchange(a, b)

    monkeypatch.setattr(outputs, "_exchange", exchange)
    with OutputFolder(target) as folder:
        folder.path("trace0.csv").write_text("new")
        folder.commit()
    previous = tmp_path / f"out.previous-{os.getpid()}"
    assert _snapshot(target)["trace0.csv"] == b"new" and manifest.complete(target)
    assert _snapshot(previous) == {**old, "notes.txt": b"mine"}
    assert capsys.readouterr().err.strip() == (
        f"note: {target}: notes.txt appeared in the previous results while the new ones went in; the previous "
        f"results, with it, are kept in {previous}"
    )


def test_a_swap_that_fails_keeps_the_new_results_beside_the_target(tmp_path, monkeypatch):
    target = tmp_path / "out"
    old = _old_results(target)

    def exchange(a, b):
        raise OSError(errno.EPERM, "Operation not permitted", str(a))

    monkeypatch.setattr(outputs, "_exchange", exchange)
    with OutputFolder(target) as folder:
        folder.path("trace0.csv").write_text("new")
        with pytest.raises(CommitError) as raised:
            folder.commit()
    kept = tmp_path / f"out.kept-{os.getpid()}"
    assert str(raised.value) == (
        f"{target}: the new results could not be moved in (Operation not permitted); the "
        f"previous results are as they were, the new ones in {kept}"
    )
    assert _snapshot(target) == old and manifest.complete(kept) and (kept / "trace0.csv").read_text() == "new"


def test_another_users_folder_in_a_sticky_folder_is_refused_before_the_run(tmp_path, results, monkeypatch):
    sticky = tmp_path / "shared"
    sticky.mkdir()
    sticky.chmod(0o1777)
    target = _copy(results, sticky / "theirs")
    monkeypatch.setattr(os, "geteuid", lambda: target.stat().st_uid + 4242)  # as another, unprivileged user
    with pytest.raises(
        InputError,
        match=r"belongs to another user and lies in a sticky folder \(.*shared\), where "
        r"only its owner can move it",
    ):
        outputs.check_target(target)


def test_folders_kept_beside_the_target_never_take_an_existing_name(tmp_path, monkeypatch, capsys):
    """A PID reused (a container's PID 1 runs every command): 'out.kept-PID' and 'out.previous-PID' from an earlier
    command stay as they are, the new ones get the next free name, and a swap that went in is said to have."""
    target = tmp_path / "out"
    _old_results(target)
    pid = os.getpid()
    for name in (f"out.kept-{pid}", f"out.previous-{pid}"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "earlier.txt").write_text("earlier")
    with OutputFolder(target) as folder:
        folder.path("trace0.csv").write_text("new")
        (target / "notes.txt").write_text("mine")  # the target changed during the run
        with pytest.raises(CommitError, match=rf"the new results were kept in .*out\.kept-{pid}\.1 instead"):
            folder.commit()
    assert (tmp_path / f"out.kept-{pid}.1" / "trace0.csv").read_text() == "new"
    (target / "notes.txt").unlink()

    real_exchange = outputs._exchange

    def exchange(a, b):
        (Path(b) / "notes.txt").write_text("mine, later")
        return real_exchange(a, b)

    monkeypatch.setattr(outputs, "_exchange", exchange)
    with OutputFolder(target) as folder:
        folder.path("trace0.csv").write_text("newer")
        assert folder.commit() == target  # in: the tidying after the swap is no failure of it
    assert (target / "trace0.csv").read_text() == "newer"
    assert (tmp_path / f"out.previous-{pid}.1" / "notes.txt").read_text() == "mine, later"
    assert all(
        (tmp_path / name / "earlier.txt").read_text() == "earlier"
        for name in (f"out.kept-{pid}", f"out.previous-{pid}")
    )


def test_a_target_whose_path_is_not_utf8_is_bad_input(tmp_path):
    target = os.fsencode(tmp_path) + b"/bad\xffname"
    done = subprocess.run(
        [sys.executable, "-m", "orchestrator", str(SMALL), "--out", os.fsdecode(target)],
        capture_output=True,
        cwd=REPO,
        timeout=600,
        env={**os.environ, "LC_ALL": "C.UTF-8"},
    )
    lines = done.stderr.decode().strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].endswith(
        "a path that is not UTF-8 text; the FMUs are given paths inside it (the network file) "
        "as FMI strings, which are UTF-8, so choose another --out"
    )
    assert "\\udcff" in lines[0] or "\\xff" in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_a_file_write_that_is_stopped_leaves_no_temporary_file(tmp_path, monkeypatch):
    """atomic_write (the JSON files, the marker, a container FMU): a signal or a full disk mid-write leaves the
    file as it was and nothing beside it."""
    from orchestrator.storage.results import atomic_write

    path = atomic_write(tmp_path / "metrics.json", "{}\n")

    def fsync(fd: int) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", fsync)
    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, '{"new": true}\n')
    assert path.read_text() == "{}\n" and sorted(os.listdir(tmp_path)) == ["metrics.json"]
