"""phri-cosim's orchestrator: the co-simulation master over the FMUs, its scenarios, and its Python API.

    import orchestrator as phri
    result = phri.run(phri.load_scenario("case1"))
    result.metrics_table()

The API's names (:mod:`orchestrator.api`) are imported on first use, so that the command line starts without
loading pandas. The module's namespace holds only those names (``__all__``) and ``__version__``: no import of its
own (``dir(orchestrator)`` is what a notebook's completion offers).
"""

_API = (
    "load_scenario",
    "check",
    "run",
    "open_result",
    "Result",
    "Traces",
    "CheckReport",
    "load_sweep",
    "run_sweep",
    "SweepResult",
)
_ERRORS = {
    "InputError": "errors",
    "RunFault": "errors",
    "ScenarioError": "scenario",
    "StopRequested": "process.signals",
    "Interrupted": "process.signals",
    "TerminatedRun": "process.signals",
}

__all__ = [*_API, *_ERRORS]


def __getattr__(name: str) -> object:
    import importlib

    if name in _API:
        return getattr(importlib.import_module(".api", __name__), name)
    if name in _ERRORS:
        return getattr(importlib.import_module(f".{_ERRORS[name]}", __name__), name)
    if name == "__version__":
        return importlib.import_module(".version", __name__).version()
    raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public names and the module's own dunders; not the submodules imported so far, nor the private tables."""
    return sorted({*__all__, "__version__", *(name for name in globals() if name.startswith("__"))})
