"""What FMUs log reaches the user as the FMU meant it (issue 36): FMI 2.0's logger is variadic (a printf format and
its values), so the master formats each message in C (orchestrator/core/fmi/native/phri_log_format.c) before Python sees it;
FMI's escapes are undone and variable references named (#r1# in FMI 2.0, #vr# in FMI 3.0). The same text is a fault's
message and what -v prints. The FMU is tests/models/c/feed.c, which discards a step with a formatted message, the way
third-party FMUs do."""

from __future__ import annotations

import ctypes
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from fmpy import extract, simulate_fmu

from orchestrator.core.fmi import log as fmi_log
from orchestrator.core.master import Master, System
from orchestrator.scenario import Connection, Signal

#: what feed.c says when it discards the step from 0.5 s with t_discard = 0.505 s, as its author wrote it
SAID = (
    "[disc] cannot evaluate the model at t = 0.510000 s, beyond t_discard = 0.505000 s (t_discard is 0.505; #50, 100%)"
)


def _discarding(c_fmus, echo: bool = False) -> System:
    return System(
        fmus={"disc": c_fmus["feed"]},
        connections=(),
        step=0.01,
        stop=1.0,
        parameters={"disc": {"t_discard": 0.505}},
        record=(Signal("disc", "y"),),
        echo_log=echo,
    )


def test_a_fault_says_the_fmus_message_with_its_values(c_fmus):
    result = Master(_discarding(c_fmus)).run()
    assert not result.complete and result.fault.instance == "disc" and result.fault.time == 0.5
    assert result.fault.cause == f"doStep returned Discard: {SAID}"


def test_verbose_prints_the_formatted_message(c_fmus, capfd):
    Master(_discarding(c_fmus, echo=True)).run()
    assert f"[disc] Discard: {SAID}\n" in capfd.readouterr().err


def test_the_text_is_what_fmpys_logger_formats_but_for_the_references_it_leaves(c_fmus, capfd, tmp_path):
    """fmpy formats FMI 2.0 messages through its own C proxy (fmpy.logging.addLoggerProxy) and prints them; it leaves
    #r1# and ## as they are. (fmpy's default logger: the proxy keeps one logger for the whole process, so a logger of
    a test's own, given to simulate_fmu, would be called after it is gone.)"""
    with pytest.raises(Exception, match="fmi2"):  # after the discard fmpy asks fmi2GetBooleanStatus, which feed lacks
        # unpacked here: fmpy leaves its own extraction behind when the simulation raises
        simulate_fmu(
            extract(str(c_fmus["feed"]), str(tmp_path / "feed")),
            stop_time=1.0,
            output_interval=0.01,
            start_values={"t_discard": 0.505},
        )
    printed = [line for line in capfd.readouterr().out.splitlines() if "cannot evaluate" in line]
    # fmpy names the instance after the model
    assert printed == [
        "[DISCARD] " + SAID.replace("[disc]", "[feed]").replace("t_discard is", "#r1# is").replace("#50", "##50")
    ]


def test_a_long_message_comes_whole(c_fmus):
    """Longer than fmpy's proxy formats (2,048 characters) and than the C logger's first buffer: whole."""
    name = "d" * 3000
    system = System(
        fmus={name: c_fmus["feed"]}, connections=(), step=0.01, stop=1.0, parameters={name: {"t_discard": 0.505}}
    )
    result = Master(system).run()
    assert result.fault.cause == f"doStep returned Discard: {SAID.replace('[disc]', f'[{name}]')}"


@pytest.mark.parametrize(
    "version, message, text",
    [
        ("2.0", "#r1# and #i13# (##) #r99# # #x#", "t_discard and steps (#) #r99# # #x#"),
        ("3.0", "#1# and #13# (##) #99# #", "t_discard and steps (#) #99# #"),
    ],
)
def test_references_are_named_and_escapes_undone(c_fmus, version, message, text):
    from fmpy import read_model_description

    md = read_model_description(str(c_fmus["feed"]))
    names = fmi_log.references(md)
    if version == "3.0":
        names = {("", vr): name for (_, vr), name in names.items()}
    assert fmi_log.plain_text(message, version, lambda: names) == text


def test_the_chain_of_a_connection_keeps_working_with_the_c_logger(c_fmus):
    """Two instances, each its own route: a message reaches the instance that said it."""
    system = System(
        fmus={"a": c_fmus["feed"], "disc": c_fmus["feed"]},
        connections=(Connection.from_text("a.y -> disc.u"),),
        step=0.01,
        stop=1.0,
        parameters={"disc": {"t_discard": 0.505}},
        record=(Signal("a", "y"),),
    )
    master = Master(system)
    result = master.run()
    assert result.fault.instance == "disc" and result.fault.cause == f"doStep returned Discard: {SAID}"
    assert list(master.instances["a"].messages) == []


def test_a_message_logged_without_its_component_environment_reaches_its_instance(c_fmus, capfd):
    """Some FMUs log with a NULL componentEnvironment instead of the one they were given: the C logger passes such
    a message to the master with the instance name the FMU gave, and it reaches the instance of that name (before,
    it was dropped: 'the FMU logged no message')."""
    system = _discarding(c_fmus, echo=True)
    system.parameters["disc"]["anonymous_log"] = True
    result = Master(system).run()
    assert result.fault.cause == f"doStep returned Discard: {SAID}"
    assert f"[disc] Discard: {SAID}\n" in capfd.readouterr().err
    # two live instances of that name (two runs in one process): neither is guessed, the message is printed
    first = Master(system)
    first.instantiate()
    try:
        result = Master(system).run()
    finally:
        first.free()
    assert result.fault.cause == "doStep returned Discard: the FMU logged no message"
    assert (
        f"[disc] Discard: {SAID} (logged without its componentEnvironment; 2 instances have that name)\n"
        in capfd.readouterr().err
    )


def test_the_feed_fmu_passes_fmpy_validation(c_fmus):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(c_fmus["feed"])) == []


# ---- the C logger's compiled library ------------------------------------------------------------------------------


@pytest.fixture
def fresh_formatter(monkeypatch, tmp_path):
    """The C logger as a process sees it that has not loaded it yet, its cache in the test's folder."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(fmi_log, "_formatter", None)
    monkeypatch.setattr(fmi_log, "_failed_builds", set())
    monkeypatch.setattr(fmi_log, "_noted", False)


def _no_compiler() -> str:
    from fmus import binaries

    raise binaries.BuildError("no C compiler found (set CC, or install gcc: Debian apt-get install gcc)")


def test_a_cached_c_logger_is_used_where_there_is_no_compiler(fresh_formatter, monkeypatch, c_fmus):
    """The cache is named by the source, the headers, the flags and the ABI, not by the compiler: a library built
    once (here, or shipped in a cache) is used on a machine without gcc, where the compiler's version was part of
    the name and no library was ever found."""
    from fmus import binaries

    assert fmi_log.formatter() is not None and fmi_log.library_path().is_file()
    monkeypatch.setattr(fmi_log, "_formatter", None)  # as a new process would start
    monkeypatch.setattr(binaries, "compiler", _no_compiler)
    assert fmi_log.formatter() is not None
    assert Master(_discarding(c_fmus)).run().fault.cause == f"doStep returned Discard: {SAID}"


def test_a_failed_compilation_is_tried_again_not_kept_for_the_process(fresh_formatter, monkeypatch, capfd):
    from fmus import binaries

    compiler = binaries.compiler
    monkeypatch.setattr(binaries, "compiler", _no_compiler)
    assert fmi_log.formatter() is None
    assert (
        "note: FMI 2.0 log messages are shown unformatted (their printf formats): no C compiler"
        in capfd.readouterr().err
    )
    monkeypatch.setattr(binaries, "compiler", compiler)  # gcc installed since
    assert fmi_log.formatter() is not None


def test_compilations_at_once_each_write_a_file_of_their_own_then_rename_it(fresh_formatter, monkeypatch):
    """Three compilations of the same library at once (processes sharing a cache; threads here): each writes its
    own file beside the library and renames it over (before, each wrote the same file, named by the process id)."""
    library = fmi_log.library_path()
    real_run, outputs = subprocess.run, []
    together = threading.Barrier(3)

    def run(command, **options):
        outputs.append(Path(command[command.index("-o") + 1]))
        together.wait(timeout=120)  # all three compile at once (a guard against a hang, not a measure of time)
        return real_run(command, **options)

    monkeypatch.setattr(fmi_log.subprocess, "run", run)
    failures = []

    def compile_it() -> None:
        try:
            fmi_log._compile(library)
        except Exception as error:  # noqa: BLE001 - the test reports any
            failures.append(error)

    threads = [threading.Thread(target=compile_it) for _ in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert failures == [] and len(set(outputs)) == 3 and {p.parent for p in outputs} == {library.parent}
    assert sorted(p.name for p in library.parent.iterdir()) == [library.name]  # no partial file left
    assert ctypes.CDLL(str(library)).phri_log_formatted


class _Writes:
    """A stderr that keeps each write apart, and lets other threads run between two."""

    def __init__(self) -> None:
        self.writes: list[str] = []

    def write(self, text: str) -> int:
        self.writes.append(text)
        time.sleep(0)  # another thread may write now: a line in two writes would be split by its
        return len(text)

    def flush(self) -> None:
        pass


def test_verbose_writes_each_message_whole_whatever_the_threads(monkeypatch):
    """Instances in four threads (sweeps run variants in threads) print 200 messages each: every write is one
    whole line (print wrote the text and the newline apart, and lines of two threads interleaved)."""
    from types import SimpleNamespace

    stream = _Writes()
    monkeypatch.setattr(sys, "stderr", stream)
    together = threading.Barrier(4)

    def say(number: int) -> None:
        slave = SimpleNamespace(name=f"i{number}", messages=[])
        together.wait(timeout=120)  # all at once (a guard against a hang, not a measure of time)
        for count in range(200):
            fmi_log.heard(slave, 1, f"message {count} of i{number}", echo=True)

    threads = [threading.Thread(target=say, args=(n,)) for n in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    expected = {f"[i{n}] Warning: message {c} of i{n}\n" for n in range(4) for c in range(200)}
    assert len(stream.writes) == 800 and set(stream.writes) == expected
