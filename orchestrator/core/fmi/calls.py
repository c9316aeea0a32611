"""FMI calls without fmpy's per-call wrapper: a getter or setter bound once to fixed buffers, String and Boolean
transfers, the FMU's own function returning its status, and the library handle each is called through."""

from __future__ import annotations

import array
import ctypes
import functools
from pathlib import Path
from typing import Any, Callable

from fmpy.fmi1 import FMICallException

from orchestrator.core.fmi.ports import WARNING


def bound_call(fmu: Any, name: str, references: Any, values: Any) -> Callable[[], int]:
    """An FMI getter or setter of the instance on fixed buffers, as a call without arguments returning the status.

    Every argument is a ctypes object made once and the function has no ``argtypes``: ctypes then passes them as
    they are, where with argtypes it checks and converts each pointer on every call (0.4 µs a call, an eighth of
    the cost of a cheap FMI call from Python)."""
    dll = library(fmu, name)
    if dll is not None:
        function = getattr(dll, name)
        function.argtypes, function.restype = None, ctypes.c_int
    else:
        function = raw_function(fmu, name)  # fmpy's wrapper, which converts the ctypes objects itself
    return functools.partial(function, ctypes.c_void_p(fmu.component), references, ctypes.c_size_t(len(values)), values)


def string_call(fmu: Any, name: str, references: Any) -> tuple[Callable[[], int], list[str]]:
    """fmi2SetString or fmi2GetString on a list of str (UTF-8 in C)."""
    n = len(references)
    values = [""] * n
    pointers = (ctypes.c_char_p * n)()
    function = raw_function(fmu, name)
    component = ctypes.c_void_p(fmu.component)

    def set_strings() -> int:
        pointers[:] = [text.encode("utf-8") for text in values]
        return function(component, references, n, pointers)

    def get_strings() -> int:
        status = function(component, references, n, pointers)
        if status <= WARNING:
            values[:] = ["" if raw is None else raw.decode("utf-8", "replace") for raw in pointers]
        return status

    return (get_strings if name == "fmi2GetString" else set_strings), values


def as_booleans(call: Callable[[], int], values: array.array) -> Callable[[], int]:
    """fmi2GetBoolean, its values made 0 or 1: any other fmi2Boolean an FMU returns is true."""

    def get_booleans() -> int:
        status = call()
        for i, value in enumerate(values):
            if value not in (0, 1):
                values[i] = 1
        return status

    return get_booleans


def raw_function(fmu: Any, name: str) -> Callable[..., int]:
    """The FMU's own function, returning its status, without fmpy's Python wrapper per call (which checks the status
    and logs; the master checks the status itself). fmpy's wrapper where its table is absent."""
    dll = library(fmu, name)
    if dll is not None:
        wrapped = fmu._functions[name]
        function = getattr(dll, name)
        function.argtypes, function.restype = wrapped.argtypes, wrapped.restype
        return function
    wrapped = getattr(fmu, name)

    def checked(*args: Any) -> int:
        try:
            wrapped(*args)
        except FMICallException as error:
            return error.status
        return 0

    return checked


#: what marks an FMU whose model runs Python in this process: this project's loader, or pythonfmu's own binary
PYTHON_FMU_MARKERS = ("phri_fmu.cfg", "slavemodule.txt")


def library(fmu: Any, name: str) -> ctypes.CDLL | None:
    """A fresh handle on the FMU's loaded library for calling ``name`` directly (None where fmpy's table lacks it).

    For an FMU that runs Python, ctypes.PyDLL: it keeps the GIL over the call, where CDLL lets go of it and the FMU's
    Python takes it straight back, two hand-overs per FMI call, slower still in a process with other threads (a Dask
    worker). Any other FMU gets CDLL, which releases the GIL as ctypes always does: such an FMU may run threads that
    call back into Python (the logger), and holding the GIL there could deadlock them."""
    functions, dll = getattr(fmu, "_functions", None), getattr(fmu, "dll", None)
    if not (isinstance(functions, dict) and name in functions and dll is not None):
        return None
    resources = Path(getattr(fmu, "unzipDirectory", "") or ".") / "resources"
    runs_python = any((resources / marker).is_file() for marker in PYTHON_FMU_MARKERS)
    return (ctypes.PyDLL if runs_python else ctypes.CDLL)(None, handle=dll._handle)
