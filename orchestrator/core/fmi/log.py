"""What an FMU logs, as the text its author meant: kept for the faults that name it, printed with ``-v``.

FMI 2.0's logger is variadic, a printf format followed by its values; Python's ctypes callbacks receive only the
format. The master therefore gives each FMI 2.0 instance a small C logger (``native/phri_log_format.c``, compiled
once into the user's cache, as fmpy's ``addLoggerProxy`` does for its own logger) that formats the message with the
FMU's values and hands the text, routed by the instance's ``componentEnvironment``, to the Python logger here.

Then FMI's own escapes (FMI 2.0.4 2.1.5, FMI 3.0.1 2.3.1): ``##`` is a ``#``, and a variable reference is its name,
``#r17#`` in FMI 2.0 (the letter is the type: r, i, b, s) and ``#17#`` in FMI 3.0 (an array by its name); a lone ``#``
or a reference to no variable stays as it is.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import re
import subprocess
import sys
import sysconfig
import tempfile
import threading
import weakref
from pathlib import Path
from typing import Any, Callable

import fmpy
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
SOURCE = Path(__file__).resolve().parent / "native" / "phri_log_format.c"
#: the FMI headers the C logger includes (fmpy's), which its compiled library depends on
HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: the C logger's call of the master's: the formatted text (environment, instance name, status, category, text)
TextLogger = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
#: FMI type → the letter of a reference to a variable of it (FMI 2.0; an Enumeration is an fmi2Integer)
REFERENCE_LETTER = {"Real": "r", "Integer": "i", "Enumeration": "i", "Boolean": "b", "String": "s"}
_REFERENCE = {"2.0": re.compile(r"##|#([ribs])(\d+)#"), "3.0": re.compile(r"##|#()(\d+)#")}


class Route(ctypes.Structure):
    """An instance's componentEnvironment, read by the C logger: where its messages go."""

    _fields_ = [("to", TextLogger), ("environment", ctypes.c_void_p)]


#: the C logger once loaded (None until then); a failure is not kept, so a later call tries again
_formatter: Any | None = None
_formatter_lock = threading.Lock()
#: the libraries whose compilation failed in this process: not compiled again here (one another process builds
#: meanwhile is still used)
_failed_builds: set[Path] = set()
_noted = False
#: what -v prints, one message at a time
_echo_lock = threading.Lock()


def formatter() -> Any | None:
    """The C logger, compiled on first use into the cache (``$XDG_CACHE_HOME/phri-cosim/native/log-<key>``, the key
    naming what the library depends on: :func:`library_path`); None, after one note, where it can neither be found
    there nor compiled (no C compiler): the messages are then their formats, as fmpy's loggers without their proxy
    show them. A failure is not remembered: the next instance tries again (a compiler installed since, or a library
    another process built)."""
    global _formatter, _noted
    if _formatter is not None:
        return _formatter
    from fmus.binaries import BuildError

    with _formatter_lock:  # one compilation per process at a time; the others wait for its library
        if _formatter is None:
            try:
                _formatter = _load()
            except (BuildError, OSError) as error:
                if not _noted:
                    _noted = True
                    print(
                        f"note: FMI 2.0 log messages are shown unformatted (their printf formats): {error}",
                        file=sys.stderr,
                    )
        return _formatter


def library_path() -> Path:
    """Where the compiled C logger is kept: named by its source, the FMI headers it includes, the flags and the
    platform's ABI, not by the compiler, so that a library built once is used where no compiler is."""
    from fmus import binaries

    headers = binaries.fmi_headers()
    digest = hashlib.sha256(SOURCE.read_bytes())
    for header in HEADERS:
        digest.update(header.encode() + b"\0" + (headers / header).read_bytes())
    abi = sysconfig.get_config_var("SOABI") or f"{sys.implementation.cache_tag}-{platform.machine()}-{sys.platform}"
    digest.update("\0".join([*binaries.FLAGS, abi]).encode())
    return binaries.cache_folder() / "native" / f"log-{digest.hexdigest()[:16]}" / "phri_log_format.so"


def _load() -> Any:
    from fmus.binaries import BuildError

    library = library_path()
    if not library.is_file():
        if library in _failed_builds:
            raise BuildError(f"compiling {SOURCE.name} failed before in this process")
        _compile(library)
    loaded = ctypes.CDLL(str(library))
    loaded.phri_log_set_fallback.argtypes, loaded.phri_log_set_fallback.restype = [TextLogger], None
    loaded.phri_log_set_fallback(_UNROUTED)
    return ctypes.cast(loaded.phri_log_formatted, fmi2CallbackLoggerTYPE)


def _compile(library: Path) -> None:
    """Compile the C logger into ``library``: under a name of its own in the same folder, then renamed, so that
    processes compiling at once each write their own file and a reader only ever finds a whole one."""
    from fmus import binaries

    cc, headers = binaries.compiler(), binaries.fmi_headers()
    library.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{library.stem}-", suffix=".so.partial", dir=library.parent)
    os.close(handle)
    partial = Path(name)
    try:
        done = subprocess.run(
            [cc, *binaries.FLAGS, f"-I{headers}", str(SOURCE), "-o", str(partial)],
            capture_output=True,
            text=True,
            check=False,
        )
        if done.returncode != 0:
            _failed_builds.add(library)
            raise binaries.BuildError(f"compiling {SOURCE.name} failed: {done.stderr.strip()[:300]}")
        os.replace(partial, library)
    finally:
        partial.unlink(missing_ok=True)


def references(md: Any) -> dict[tuple[str, int], str]:
    """(type letter, value reference) → the variable's name (FMI 3.0: letter ''), the first name of aliases."""
    found: dict[tuple[str, int], str] = {}
    three = md.fmiVersion == "3.0"
    for v in md.modelVariables:
        found.setdefault(("" if three else REFERENCE_LETTER.get(v.type, "?"), v.valueReference), v.name)
    return found


def plain_text(message: str, version: str, names: Callable[[], dict[tuple[str, int], str]]) -> str:
    """A message with FMI's escapes undone and its variable references named (``names`` is asked only when the
    message has a ``#``)."""
    if "#" not in message:
        return message
    known = names()

    def named(match: re.Match) -> str:
        if match.group() == "##":
            return "#"
        return known.get((match.group(1), int(match.group(2))), match.group())

    return _REFERENCE[version].sub(named, message)


def heard(slave: Any, status: int, text: str, echo: bool) -> None:
    """A message an FMU logged: kept when it tells of a failure (shown when the instance fails), printed with
    ``echo``."""
    if echo:
        _echo(f"[{slave.name}] {_kind(status)}: {text.strip()}")
    if status >= 2:  # Discard, Error, Fatal: keep what the FMU said
        slave.messages.append(text.strip().splitlines()[0] if text.strip() else STATUS[status])


def _kind(status: int) -> str:
    return STATUS[status] if 0 <= status < len(STATUS) else str(status)


def _echo(line: str) -> None:
    with _echo_lock:  # a message whole, in one write: instances in other threads print theirs between lines
        sys.stderr.write(f"{line}\n")
        sys.stderr.flush()


#: the instances whose messages come through the C logger, for a message without its componentEnvironment (a lock:
#: instances of other threads are added meanwhile)
_routed: weakref.WeakSet = weakref.WeakSet()
_routed_lock = threading.Lock()


def _live() -> list[Any]:
    with _routed_lock:
        return [slave for slave in _routed if slave.fmu is not None]


def _unrouted(environment: Any, name: bytes | None, status: int, category: bytes | None, message: bytes | None) -> None:
    """A message an FMU logged with a NULL componentEnvironment: the instance of that name, where one alive has it;
    else printed with the name the FMU gave (a failure always; anything else where some instance echoes)."""
    said = name.decode("utf-8", "replace") if name else None
    live = _live()
    alive = [slave for slave in live if slave.name == said]
    if len(alive) == 1:
        alive[0].callbacks.log_text(environment, name, status, category, message)
        return
    if status >= 2 or any(slave.callbacks.echo for slave in live):
        models = {slave.md.guid for slave in alive}  # the references named where every candidate is one model
        names = (lambda: references(alive[0].md)) if len(models) == 1 else dict
        text = plain_text(message.decode("utf-8", "replace") if message else "", "2.0", names)
        whose = f"{len(alive)} instances have that name" if alive else "no instance has that name"
        _echo(f"[{said or '?'}] {_kind(status)}: {text.strip()} (logged without its componentEnvironment; {whose})")


_UNROUTED = TextLogger(_unrouted)  # alive as long as the process: the C logger keeps it


def callbacks2(slave: Any, echo: bool = False) -> fmi2CallbackFunctions:
    """FMI 2.0 callbacks whose logger formats each message in C and passes its text to :func:`heard`; the route
    and the Python logger are kept on the returned structure, which the slave keeps as long as its instance."""
    names = functools.lru_cache(maxsize=1)(lambda: references(slave.md))
    proxy = formatter()

    def log_text(environment, name, status, category, message) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        if proxy is None:  # the format itself: '%%' is '%'
            text = text.replace("%%", "%")
        heard(slave, status, plain_text(text, "2.0", names), echo)

    callbacks = fmi2CallbackFunctions()
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)  # fmpy's own, as its defaults use
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    if proxy is None:
        callbacks.logger = fmi2CallbackLoggerTYPE(log_text)
        return callbacks
    route = Route(TextLogger(log_text), None)
    callbacks.logger = proxy
    callbacks.componentEnvironment = ctypes.cast(ctypes.pointer(route), ctypes.c_void_p)
    callbacks._route = route  # alive as long as the callbacks
    callbacks.log_text, callbacks.echo = log_text, echo  # for a message the FMU logs without its environment
    with _routed_lock:
        _routed.add(slave)
    return callbacks


def callback3(slave: Any, echo: bool) -> Any:
    """FMI 3.0's logMessage callback: its messages are plain text (no printf format), FMI's escapes undone as in
    2.0."""
    from fmpy.fmi3 import fmi3LogMessageCallback

    names = functools.lru_cache(maxsize=1)(lambda: references(slave.md))

    def log(environment, status, category, message) -> None:
        heard(slave, status, plain_text(message.decode("utf-8", "replace") if message else "", "3.0", names), echo)

    return fmi3LogMessageCallback(log)
