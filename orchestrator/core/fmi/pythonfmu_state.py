"""FMUs built with pythonfmu's or pythonfmu3's own binary: their Python state released before the process exits.

That binary (pythonfmu-export's ``PySlaveInstance.cpp``, pythonfmu 0.7.0 and pythonfmu3 0.3.4) keeps the process's
``PyState`` in a static ``std::shared_ptr``, created at the first instantiation and never released, and resets that
pointer again in a ``__attribute__((destructor))`` function, ``finalizePythonInterpreter``. Its library defines
``STB_GNU_UNIQUE`` symbols, so glibc never unloads it (fmpy's dlclose does nothing) and both run at exit: first the
static pointer's destructor (an exit handler of the library's), then the destructor function (``_dl_fini``), which
resets the pointer already destroyed and releases its control block a second time. That is a use after free, then a
double free or a corrupt heap; pytest aborted at exit (134, "corrupted double-linked list") in some orders of the
tests that run ``tests/models/phri_test_array3.py`` (valgrind: an invalid read in finalizePythonInterpreter of a
block ``exit`` freed). The heap, not the master's C logger, which valgrind finds clean.

So the master calls the library's own exported ``finalizePythonInterpreter`` as it frees an instance, before
``fmi2FreeInstance``/``fmi3FreeInstance`` (while the library is surely loaded): the static pointer is empty from
then on and both exit handlers find nothing to release. Every live instance holds a reference of its own, so
nothing else changes; the next instantiation makes a new state. The library resets the pointer without its lock,
so this module's lock keeps that apart from instantiations in other threads.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

#: what pythonfmu's and pythonfmu3's builders put in an FMU's resources (this project's loader has phri_fmu.cfg)
MARKER = "slavemodule.txt"
#: the function of pythonfmu's binary that empties its static PyState pointer
RELEASE = "finalizePythonInterpreter"
_LOCK = threading.Lock()


def _release_function(fmu: Any) -> Any | None:
    """pythonfmu's ``finalizePythonInterpreter`` in the FMU's library; None for any other FMU."""
    if not (Path(getattr(fmu, "unzipDirectory", "") or ".") / "resources" / MARKER).is_file():
        return None
    return getattr(getattr(fmu, "dll", None), RELEASE, None)


@contextlib.contextmanager
def instantiating(fmu: Any) -> Iterator[None]:
    """Around an instantiation: a pythonfmu FMU's, apart from a release in another thread."""
    if _release_function(fmu) is None:
        yield
        return
    with _LOCK:
        yield


def release(fmu: Any) -> None:
    """Before the instance is freed: empty a pythonfmu library's static PyState pointer (see the module's note)."""
    function = _release_function(fmu)
    if function is not None:
        function.restype, function.argtypes = None, []
        with _LOCK:
            function()
