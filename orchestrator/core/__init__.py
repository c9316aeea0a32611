"""The engine: a fixed-step co-simulation master over FMUs (libcosim's ``execution``, ``algorithm``, ``observer``
and ``system_structure``), and, in :mod:`orchestrator.core.fmi`, the FMUs behind one slave interface.

It knows FMUs, ports, connections, signals and events, never files of this project's own: it imports nothing of
the scenario, storage, pipeline or report layers, nor ``components``, ``fmus``, pydantic, PyYAML, pandas,
matplotlib or dask (the import contracts in ``pyproject.toml`` hold it to that; ``docs/development.md`` draws
the layers).
"""
