"""Worker processes started without running the user's script again.

multiprocessing's 'spawn' (and Dask's nannies, which use it) tells each new interpreter how to import the parent's
``__main__``: a script file (``python example.py``) is run again there, as ``__mp_main__``. A script without an
``if __name__ == "__main__":`` guard then calls ``phri.run`` inside a worker that is still starting, which
multiprocessing refuses (every worker fails, and the pool breaks). The workers run the orchestrator's code only
(their tasks are the project's functions, their data the project's types), so they need nothing of the user's
``__main__``: while they are started, ``sys.modules["__main__"]`` is a stand-in that names neither a file nor a
module, and the workers import none.

``python -m orchestrator`` and a notebook are unchanged: the first's ``__main__`` is guarded, the second's is not a
file.
"""

from __future__ import annotations

import sys
import types
from contextlib import contextmanager
from typing import Iterator


@contextmanager
def main_not_imported_by_workers() -> Iterator[None]:
    """Around the start of worker processes (in the thread that starts them): they do not import ``__main__``.

    The stand-in is there only while processes start (a few milliseconds each); ``__main__`` itself is untouched."""
    main = sys.modules.get("__main__")
    if main is None or (getattr(main, "__spec__", None) is None and getattr(main, "__file__", None) is None):
        yield  # nothing a worker would import (a notebook, an interactive interpreter)
        return
    sys.modules["__main__"] = types.ModuleType("__main__")  # __spec__ None, no __file__: spawn sends no main
    try:
        yield
    finally:
        sys.modules["__main__"] = main
