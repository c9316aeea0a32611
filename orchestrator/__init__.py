"""phri-cosim's orchestrator: the co-simulation master over the FMUs, its scenarios, and its Python API.

    import orchestrator as phri
    result = phri.run(phri.load_scenario("case1"))
    result.metrics_table()

The API's names (:mod:`orchestrator.api`) are imported on first use, so that the command line starts without
loading pandas.
"""

from __future__ import annotations

from typing import Any

_API = ("load_scenario", "check", "run", "open_result", "Result", "Traces", "CheckReport", "load_sweep", "run_sweep",
        "SweepResult")  # fmt: skip
_ERRORS = {"InputError": "errors", "RunFault": "errors", "ScenarioError": "scenario", "StopRequested": "signals",
           "Interrupted": "signals", "TerminatedRun": "signals"}  # fmt: skip

__all__ = [*_API, *_ERRORS]


def __getattr__(name: str) -> Any:
    import importlib

    if name in _API:
        return getattr(importlib.import_module(".api", __name__), name)
    if name in _ERRORS:
        return getattr(importlib.import_module(f".{_ERRORS[name]}", __name__), name)
    raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
