"""Signals and faults at every stage of a command: worker start-up, a fit, an export, a run-ssp's start, and a run
that fails beside others. Each ends with its documented exit code (130 for SIGINT, 143 for SIGTERM, 1 for a
fault), one line, no traceback, and no lock or staging folder left; what was written is kept and marked incomplete.

The signals are sent when the program reports the stage (a line it prints, a child process it made), never after a
delay."""

from __future__ import annotations

import html
import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator.storage import manifest
from orchestrator.storage.locks import FolderLock
from orchestrator.storage.results import read_csv

HERE = Path(__file__).parent
SMALL = HERE / "scenarios" / "small.yaml"
REPO = HERE.parent


def _command(*args: str) -> list[str]:
    return [sys.executable, "-m", "orchestrator", *args]


def _leftovers(folder: Path) -> list[str]:
    """What a command may not leave beside its target: a lock, a staging or an old folder, a kept copy."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".") or ".kept-" in p.name)


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _wait_for_line(process: subprocess.Popen, starts: str) -> list[str]:
    """The lines on the process's stderr up to one that starts with ``starts`` (the stage it reports)."""
    lines = []
    while True:
        line = process.stderr.readline()
        assert line, "".join(lines) + process.communicate()[1]
        lines.append(line)
        if line.startswith(starts):
            return lines


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _maps(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return ""


# the moments of a command's start, each as the system shows it: the first process it starts (while it loads,
# fmpy asks ldconfig for the C library), the first extension modules of numpy and of scipy mapped in (a Ctrl-C
# inside an extension's import comes out as ImportError, or is lost in a callback of the import machinery), and
# its first worker process (spawned, its imports under way)
MOMENTS = {
    "loading": lambda pid: bool(_children(pid)),
    "numpy loads": lambda pid: "/numpy/" in _maps(pid),
    "scipy loads": lambda pid: "/scipy/" in _maps(pid),
    "workers start": lambda pid: any("multiprocessing.spawn" in _cmdline(c) for c in _children(pid)),
}


@pytest.mark.parametrize("moment", MOMENTS)
def test_ctrl_c_while_the_command_loads_or_its_workers_start_is_exit_130_and_leaves_nothing(tmp_path, moment):
    out = tmp_path / "out"
    # its own session: the signal goes to the whole group, as a terminal's Ctrl-C does
    process = subprocess.Popen(
        _command(str(SMALL), "--out", str(out), "--workers", "2"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
        start_new_session=True,
    )
    while process.poll() is None and not MOMENTS[moment](process.pid):
        pass
    assert process.poll() is None, process.communicate()[1]
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    assert stderr.strip().splitlines()[-1].startswith("error: "), stderr
    assert "stopped by SIGINT" in stderr, stderr
    assert _leftovers(tmp_path) == []
    # nothing, or what was recorded, marked incomplete
    assert not out.exists() or (
        manifest.complete(out) and json.loads((out / "metrics.json").read_text())["complete"] is False
    )


LONG_FIT = """extends: {small}
name: long_fit
phases:
  - name: fit  # replaces the small scenario's fit phase whole
    kind: fit
    data: [train]
    inputs: {{f: estimator.z_f, x: estimator.z_x}}
    target: human.x_Hd
    nodes_per_input: 4
    method: gradient
    epochs: 100000000
    target_mse: 1.0e-300
"""


def test_sigterm_during_a_fit_ends_it_and_marks_the_results_incomplete(tmp_path):
    scenario = tmp_path / "long_fit.yaml"  # the fit's gradient epochs would take an hour: only the signal ends it
    scenario.write_text(LONG_FIT.format(small=SMALL))
    out = tmp_path / "out"
    process = subprocess.Popen(
        _command(str(scenario), "--out", str(out), "-v", "--workers", "1"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    _wait_for_line(process, "phase train:")  # the training is over: the fit begins (or is about to)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 143, stderr
    when = re.search(r"stopped by SIGTERM (before|during) the fit phase 'fit'", stderr)
    assert when, stderr
    assert "Traceback" not in stderr
    assert json.loads((out / "metrics.json").read_text())["complete"] is False
    assert manifest.complete(out)
    if when[1] == "during":  # the network as far as it got, kept
        assert json.loads((out / "fit.json").read_text())["epochs"] < 100_000_000
        assert (out / "fit.npz").stat().st_size > 0
    assert not (out / "predict.csv").exists()  # the phases after the fit never began
    assert _leftovers(tmp_path) == []


def test_a_stop_asked_during_the_fit_ends_its_epochs_and_the_phases_after_it(tmp_path, monkeypatch):
    """The same in one process, the stop asked for once the fit has begun: exactly the 'during' path."""
    from components import rbf_training
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.scenario import load

    scenario_file = tmp_path / "long_fit.yaml"
    scenario_file.write_text(LONG_FIT.format(small=SMALL))
    fitting = []
    train_gradient = rbf_training.train_gradient

    def watched(*args, **kwargs):
        fitting.append(True)
        return train_gradient(*args, **kwargs)

    monkeypatch.setattr(rbf_training, "train_gradient", watched)
    epochs_asked = []

    def should_stop():
        if fitting:
            epochs_asked.append(True)
            return "stopped by SIGTERM" if len(epochs_asked) > 3 else None
        return None

    outcome = pipeline.run(load(scenario_file), tmp_path / "out", should_stop=should_stop, workers=1, figures=False)
    assert not outcome.complete and str(outcome.fault).endswith("stopped by SIGTERM during the fit phase 'fit'")
    fit = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert fit["epochs"] <= 4  # it ended at the epoch the stop was asked
    assert [p.name for p in outcome.phases] == ["train", "baseline", "fit"] or "predict" not in [
        p.name for p in outcome.phases
    ]
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["complete"] is False


def test_sigterm_during_an_export_writes_nothing(tmp_path):
    out = tmp_path / "ssp"
    process = subprocess.Popen(
        _command("export-ssp", str(SMALL), "--out", str(out)),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    _wait_for_line(process, "export small: ")  # its first progress line: the training runs are under way
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 143, stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("error: stopped by SIGTERM") and "nothing was written" in last, stderr
    assert "Traceback" not in stderr
    assert not out.exists() and _leftovers(tmp_path) == []


def test_run_ssp_takes_the_lock_before_it_simulates(tmp_path):
    package = tmp_path / "ssp"
    done = subprocess.run(
        _command("export-ssp", str(SMALL), "--out", str(package), "--quiet"),
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    # the small scenario is Gauss-Seidel's: said before its training that the package runs under jacobi
    assert done.stderr.splitlines() == [
        f"note: {SMALL}: algorithm: gauss-seidel, but the package runs under jacobi (libcosim, Ecos), with a step of "
        "delay on each feedthrough connection, and a loop tuned without it may diverge; scenarios/case1_jacobi.yaml "
        "is case 1 made for jacobi"
    ]
    out = tmp_path / "out"
    with FolderLock(out):  # another command writes there
        refused = subprocess.run(
            _command("run-ssp", str(package / "system.ssp"), "--out", str(out)),
            capture_output=True,
            text=True,
            cwd=REPO,
            timeout=600,
        )
    # one line, and no progress line before it: nothing was simulated
    assert refused.returncode == 2, refused.stderr
    assert refused.stderr.strip().splitlines() == [
        f"error: {out}: another run writes there now (PID {os.getpid()}); wait for it to end or choose another --out"
    ]
    assert not out.exists() and _leftovers(tmp_path) == []


SIBLINGS = """extends: {small}
name: siblings
phases:
  - name: train  # replaces the small scenario's training phase whole
    runs:
      - name: a
      - name: b
        parameters: {{controller: {{mode: impedence}}}}
      - name: c
"""


def test_a_failed_run_never_cuts_its_siblings_short_and_the_workers_do_not_matter(tmp_path):
    """Run b of the training fails at t = 0; runs a and c beside it complete on their own (they used to be stopped
    for it, at a time that depended on the workers), the outcome names every failure, the pipeline stops after the
    phase, and 1 and 2 workers give every file alike."""
    scenario = tmp_path / "siblings.yaml"
    scenario.write_text(SIBLINGS.format(small=SMALL))
    files = {}
    for workers in ("1", "2"):
        out = tmp_path / f"out{workers}"
        done = subprocess.run(
            _command(str(scenario), "--out", str(out), "--quiet", "--workers", workers),
            capture_output=True,
            text=True,
            cwd=REPO,
            timeout=600,
        )
        assert done.returncode == 1, done.stderr
        assert "FMU 'controller' at t = 0 s" in done.stderr and "impedence" in done.stderr  # the cause
        for run in ("train-a", "train-c"):
            assert json.loads((out / f"{run}.meta.json").read_text())["complete"] is True
            _, values = read_csv(out / f"{run}.csv")
            assert values[-1, 0] == pytest.approx(0.4) and np.all(np.isfinite(values))
        metrics = json.loads((out / "metrics.json").read_text())
        assert metrics["complete"] is False and list(metrics["failures"]) == ["train-b"]
        assert metrics["fault"] == metrics["failures"]["train-b"] and metrics["fault"] in done.stderr
        assert not (out / "fit.npz").exists()  # the pipeline stops after the phase that failed
        # every file but the marker (its run's id) and index.html (its runs' wall times)
        files[workers] = {
            p.name: p.read_bytes() for p in out.iterdir() if p.name not in (".phri-cosim-results", "index.html")
        }
        assert html.escape(metrics["fault"]) in (out / "index.html").read_text()
    assert files["1"] == files["2"]
    assert _leftovers(tmp_path) == []


def test_a_stop_before_the_first_step_leaves_the_previous_results_as_they_were(tmp_path):
    """A signal that comes before any run took a step: the complete results there stay, not replaced by empty runs
    marked incomplete (the run, and run-ssp)."""
    from orchestrator.interop.ssp import export, run_ssp
    from orchestrator.pipeline import phases as pipeline
    from orchestrator.scenario import load

    scenario = load(SMALL)
    out = tmp_path / "out"
    pipeline.run(scenario, out, workers=1, figures=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(pipeline.StoppedBeforeStart, match="stopped by SIGINT"):
        pipeline.run(scenario, out, should_stop=lambda: "stopped by SIGINT", workers=1, figures=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert _leftovers(tmp_path) == []

    package, _ = export(scenario, tmp_path / "ssp")
    ran = tmp_path / "ran"
    run_ssp(package, ran)
    before = {p.name: p.read_bytes() for p in ran.iterdir()}
    with pytest.raises(pipeline.StoppedBeforeStart):
        run_ssp(package, ran, should_stop=lambda: "stopped by SIGTERM")
    assert {p.name: p.read_bytes() for p in ran.iterdir()} == before
    assert _leftovers(tmp_path) == []


def test_a_command_started_with_sigint_ignored_keeps_ignoring_it(tmp_path):
    """A shell's background job starts with SIGINT ignored, so that a Ctrl-C at the terminal does not reach it:
    the run neither stops nor catches it."""
    out = tmp_path / "out"
    process = subprocess.Popen(
        _command(str(SMALL), "--out", str(out), "--workers", "1"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    _wait_for_line(process, "small: ")  # under way
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, stderr
    assert json.loads((out / "metrics.json").read_text())["complete"] is True


LOST_IN_A_CALLBACK = """
import signal, sys, weakref
from orchestrator import launch
signal.signal(signal.SIGALRM, launch._deliver_pending)
sys.unraisablehook = launch._signal_again


class Referent:
    pass


def callback(reference):  # as the import machinery's weakref callbacks are: where an exception cannot go on
    raise KeyboardInterrupt


referent = Referent()
reference = weakref.ref(referent, callback)
try:
    del referent
    for _ in range(10**8):
        pass
    print("lost")
except KeyboardInterrupt:
    print("raised again, where it can go on")
"""


def test_a_signal_lost_in_a_callback_is_raised_again():
    done = subprocess.run(
        [sys.executable, "-c", LOST_IN_A_CALLBACK], capture_output=True, text=True, cwd=REPO, timeout=120
    )
    assert done.stdout.strip() == "raised again, where it can go on" and done.stderr == "", done.stdout + done.stderr


def test_a_second_signal_ends_the_command_at_once():
    from orchestrator.process.signals import Terminated, stop_on_signals

    for number, raised in ((signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)):
        with stop_on_signals() as stop:
            signal.raise_signal(number)
            assert stop.number == number and stop.reason == f"stopped by {signal.Signals(number).name}"
            with pytest.raises(raised):
                signal.raise_signal(number)


def test_init_stopped_on_the_way_writes_nothing(tmp_path, monkeypatch):
    from orchestrator import cli

    real_read_bytes = Path.read_bytes
    written = []

    def read_bytes(self):  # each shipped file is read as its copy is written
        if len(written) == 5:
            raise KeyboardInterrupt  # Ctrl-C at the sixth file
        written.append(self)
        return real_read_bytes(self)

    monkeypatch.setattr(Path, "read_bytes", read_bytes)
    assert cli.main(["init", str(tmp_path / "here")]) == 130
    assert written and not (tmp_path / "here").exists()


def test_the_engines_end_between_two_steps_when_a_stop_is_asked(tmp_path):
    """compare-engines: a signal never lands in the FMUs' code (it made their step fail and read as a deviation):
    the engines' loops end between two steps."""
    from orchestrator.interop.engines import compare
    from orchestrator.interop.ssp import export
    from orchestrator.process.signals import StopRequested
    from orchestrator.scenario import load

    export(load(SMALL), tmp_path / "ssp")
    asked = []

    def should_stop():
        asked.append(True)
        return "stopped by SIGTERM" if len(asked) > 10 else None

    with pytest.raises(StopRequested, match="stopped by SIGTERM during the engines' runs"):
        compare(tmp_path / "ssp", should_stop=should_stop)
    assert len(asked) == 11


def test_a_signal_during_the_imports_is_raised_after_them():
    """Raised inside an extension module's import a KeyboardInterrupt comes out as an ImportError that libraries
    catch as 'not installed' (the signal lost): deferred() records it and raises it at the block's end."""
    from orchestrator.process.signals import Terminated, deferred

    for number, raised in ((signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)):
        previous = signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(Terminated()))
        reached = []
        try:
            with pytest.raises(raised):
                with deferred():
                    signal.raise_signal(number)
                    reached.append("the rest of the imports")
        finally:
            signal.signal(signal.SIGTERM, previous)
        assert reached == ["the rest of the imports"]


def test_init_never_writes_through_a_link_nor_removes_what_was_there(tmp_path):
    from orchestrator import cli

    scenarios = tmp_path / "here" / "scenarios"
    scenarios.mkdir(parents=True)
    (scenarios / "case1.yaml").symlink_to(tmp_path / "elsewhere")  # a link that leads nowhere yet
    assert cli.main(["init", str(tmp_path / "here")]) == 2
    assert (scenarios / "case1.yaml").is_symlink() and not (tmp_path / "elsewhere").exists()
    (scenarios / "case1.yaml").unlink()
    (scenarios / "generalisation").write_text("a file where a folder goes")
    assert cli.main(["init", str(tmp_path / "here")]) == 2
    assert sorted(p.name for p in scenarios.iterdir()) == ["generalisation"]


LONG_PAIR = """extends: {small}
name: long_pair
stop: 60.0
phases:
  - name: train
    runs: [{{name: a}}, {{name: b}}]
metrics: null
report: null
"""


@pytest.mark.parametrize("signals", [1, 2])
def test_ctrl_c_of_an_api_run_with_workers_stops_them_at_once_and_keeps_what_they_computed(tmp_path, signals):
    """A notebook's interrupt (SIGINT to the process) while two workers run a minute each: one signal stops both
    at their next step, the runs so far are kept, marked incomplete with the signal as the fault, and
    Interrupted carries the result; a second one ends the run at once and keeps nothing. Either way no worker
    is left to write anything once run() has returned."""
    import multiprocessing

    import orchestrator as phri

    spec = tmp_path / "long_pair.yaml"
    spec.write_text(LONG_PAIR.format(small=SMALL))
    scenario = phri.load_scenario(spec)
    sent = []

    def progress(steps: int) -> None:  # asked in the main thread between the workers' reports
        if steps > 0 and len(sent) < signals:
            sent.append(steps)
            os.kill(os.getpid(), signal.SIGINT)

    out = tmp_path / "out"
    if signals == 1:
        with pytest.raises(phri.Interrupted) as stopped:
            phri.run(scenario, out, progress=progress, workers=2)
        result = stopped.value.result
        assert "stopped by SIGINT" in str(stopped.value) and str(out) in str(stopped.value)
        assert not result.complete and "stopped by SIGINT" in result.fault
        ends = [result.traces[run].index[-1] for run in ("train-a", "train-b")]
        assert all(result.traces[run].attrs["complete"] is False for run in ("train-a", "train-b"))
        assert max(ends) > 0 and max(ends) < 30.0  # both stopped, long before their stop time
        assert phri.open_result(out).fault == result.fault
    else:
        with pytest.raises(KeyboardInterrupt) as ended:
            phri.run(scenario, out, progress=progress, workers=2)
        assert not isinstance(ended.value, phri.Interrupted)
        assert not out.exists() and _leftovers(tmp_path) == []
    assert multiprocessing.active_children() == []
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is the caller's again


@pytest.mark.parametrize("setting", ["paper_literal", "one_run", "all_inputs", "filter300"])
def test_the_ablation_gives_every_file_alike_with_one_worker_and_two(setting, tmp_path):
    """Each ablation scenario of a setting, both cases, cut to 1 s: its runs, some of which diverge, give the same
    files with one worker as with two (a failing run once cut its siblings short at a moment the workers decided)."""
    import orchestrator as phri

    failures = []
    for case in (1, 2):
        path = REPO / "scenarios" / "ablation" / f"{setting}_case{case}.yaml"
        files = {}
        for workers in (1, 2):
            scenario = phri.load_scenario(path, overrides={"stop": 1.0, "metrics.window": [0.5, 1.0]})
            result = phri.run(scenario, tmp_path / f"case{case}-{workers}", workers=workers)
            failures += list(result.metrics.get("failures", {}))
            # every file but the marker (its run's id) and index.html (wall times), the folder's own path left out
            files[workers] = {
                p.name: p.read_bytes().replace(str(result.out).encode(), b"OUT")
                for p in result.out.iterdir()
                if p.name not in (".phri-cosim-results", "index.html")
            }
        assert files[1].keys() == files[2].keys()
        assert [name for name in files[1] if files[1][name] != files[2][name]] == []
    if setting in ("paper_literal", "all_inputs"):  # the class: a run that fails beside others that do not
        assert failures, "the shortened ablation no longer has a failing run: choose another stop"


def _one_record(out: Path, said: str) -> str:
    """The fault every reader of a results folder shows: metrics.json's, which the line the command printed,
    index.html and the API (open_result) must all say as it is."""
    import orchestrator as phri

    fault = json.loads((out / "metrics.json").read_text())["fault"]
    assert fault in said and html.escape(fault) in (out / "index.html").read_text()
    assert phri.open_result(out).fault == fault
    return fault


def test_a_fault_a_failed_fit_and_a_stop_are_said_in_the_same_words_everywhere(tmp_path, monkeypatch):
    """One record of what ended a run (metrics.json's fault): a fault in one run of several, a fit that could not
    be made, and a run stopped by the caller, each read by the command line, index.html and the API alike."""
    import orchestrator as phri
    from orchestrator.core import limits

    scenario = tmp_path / "siblings.yaml"
    scenario.write_text(SIBLINGS.format(small=SMALL))
    done = subprocess.run(
        _command(str(scenario), "--out", str(tmp_path / "run"), "--quiet", "--workers", "1"),
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
    )
    assert "FMU 'controller' at t = 0 s" in _one_record(tmp_path / "run", done.stderr.strip().splitlines()[-1])

    monkeypatch.setattr(limits, "MAX_DESIGN_VALUES", 10)  # the fit's design matrix past its limit
    failed = phri.run(phri.load_scenario(SMALL), tmp_path / "fit", workers=1)
    assert "the fit phase 'fit' failed" in _one_record(tmp_path / "fit", failed.fault)
    monkeypatch.undo()

    stopped = phri.run(
        phri.load_scenario(SMALL),
        tmp_path / "stop",
        workers=1,
        should_stop=lambda: "asked to stop" if (tmp_path / "stop.flag").exists() else None,
        progress=lambda steps: (tmp_path / "stop.flag").touch() if steps else None,
    )
    assert _one_record(tmp_path / "stop", stopped.fault).endswith("asked to stop")
