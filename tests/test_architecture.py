"""The house's layers (issue 35), held against the code: the import contracts of pyproject.toml (import-linter),
no import cycle among the project's modules, the engine that loads nothing of the file layer or the heavy
libraries, the linter, and the top of ``orchestrator/`` that holds the application alone."""

from __future__ import annotations

import functools
import json
import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parent.parent
#: the longest chain of imports between the project's modules today (issue 35 asks for 12; see docs/development.md)
LONGEST_CHAIN = 19
#: what the engine must not load (issue 35, item 2)
NOT_IN_THE_ENGINE = (
    "components",
    "fmus",
    "pydantic",
    "yaml",
    "pandas",
    "matplotlib",
    "dask",
    "distributed",
    "orchestrator.scenario",
    "orchestrator.storage",
    "orchestrator.pipeline",
    "orchestrator.report",
)


def _tool(name: str) -> str:
    """A console script installed beside this interpreter (the README's install puts them in .venv/bin)."""
    path = Path(sys.executable).with_name(name)
    assert path.is_file(), f"{name} is not installed beside {sys.executable}: pip install -e '.[test]'"
    return str(path)


@functools.cache
def _graph() -> dict[str, set[str]]:
    graph = grimp.build_graph("orchestrator", "components", "fmus", include_external_packages=False)
    return {module: set(graph.find_modules_directly_imported_by(module)) for module in graph.modules}


def test_the_import_contracts_hold():
    done = subprocess.run([_tool("lint-imports"), "--no-cache"], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "0 broken" in done.stdout


def test_a_contract_would_catch_an_engine_that_imports_the_scenario_layer(tmp_path):
    """The contract is not one that cannot fail: a copy of the tree whose master imports the scenario is refused."""
    copy = tmp_path / "tree"
    for part in ("orchestrator", "components", "fmus"):
        shutil.copytree(ROOT / part, copy / part, ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "pyproject.toml").write_text((ROOT / "pyproject.toml").read_text())
    master = copy / "orchestrator" / "core" / "master.py"
    master.write_text(
        master.read_text() + "\n\ndef _bad():\n    from orchestrator.scenario import load  # noqa: F401\n"
    )
    done = subprocess.run(
        [_tool("lint-imports"), "--no-cache"],
        cwd=copy,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(copy), "PATH": "/usr/bin:/bin"},
    )
    assert done.returncode != 0, done.stdout[-2000:]
    assert "orchestrator.core.master -> orchestrator.scenario" in done.stdout


def test_no_import_cycle_and_the_chain_does_not_grow():
    graph = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def strong(module: str) -> None:  # Tarjan's strongly connected components
        index[module] = low[module] = len(index)
        stack.append(module)
        for other in graph[module]:
            if other not in index:
                strong(other)
                low[module] = min(low[module], low[other])
            elif other in stack:
                low[module] = min(low[module], index[other])
        if low[module] == index[module]:
            component = []
            while True:
                top = stack.pop()
                component.append(top)
                if top == module:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for module in sorted(graph):
        if module not in index:
            strong(module)
    assert cycles == [], f"import cycles (imports inside functions counted): {cycles}"

    @functools.cache
    def longest(module: str) -> tuple[str, ...]:
        return max(((module, *longest(other)) for other in graph[module]), key=len, default=(module,))

    chain = max((longest(module) for module in graph), key=len)
    assert len(chain) <= LONGEST_CHAIN, " -> ".join(chain)


def test_the_engine_loads_nothing_of_the_file_layer_nor_the_heavy_libraries():
    program = (
        "import json, pkgutil, sys, importlib, orchestrator.core\n"
        "for info in pkgutil.walk_packages(orchestrator.core.__path__, 'orchestrator.core.'):\n"
        "    importlib.import_module(info.name)\n"
        "print(json.dumps(sorted(sys.modules)))"
    )
    done = subprocess.run([sys.executable, "-c", program], cwd=ROOT, capture_output=True, text=True, check=True)
    loaded = json.loads(done.stdout)
    assert "orchestrator.core.master" in loaded and "fmpy" in loaded
    found = [name for name in loaded if name.split(".")[0] in NOT_IN_THE_ENGINE or name.startswith(NOT_IN_THE_ENGINE)]
    assert found == []


def test_ruff_check_passes():
    done = subprocess.run([_tool("ruff"), "check", "--no-cache", "."], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-1000:]


def test_ruff_format_leaves_every_file_as_it_is():
    done = subprocess.run(
        [_tool("ruff"), "format", "--check", "--no-cache", "."], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-1000:]


def test_mypy_passes_on_the_engine():
    done = subprocess.run([_tool("mypy")], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-1000:]


def test_every_package_of_the_tree_is_in_the_wheel():
    """pyproject.toml lists the packages (the shipped scenarios map to a folder of their own): a package folder that
    is not listed is missing from a wheel, where an editable install still finds it."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for top in ("orchestrator", "components", "fmus")
        for init in (ROOT / top).rglob("__init__.py")
    }
    assert found - listed == set(), sorted(found - listed)


def test_the_top_of_the_orchestrator_holds_the_application_alone():
    top = sorted(path.name for path in (ROOT / "orchestrator").glob("*.py"))
    assert len(top) <= 12, top
    assert set(top) <= {
        "__init__.py",
        "__main__.py",
        "api.py",
        "cli.py",
        "launch.py",
        "progress.py",
        "errors.py",
        "version.py",
        "metrics.py",
        "results.py",
    }, top  # metrics: the manual's old name, kept


def test_the_manuals_old_import_of_the_metrics_still_works():
    done = subprocess.run(
        [sys.executable, "-c", "from orchestrator.metrics import after_event; print(after_event.__module__)"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    assert done.stdout.strip() == "orchestrator.report.metrics"


@pytest.mark.parametrize(
    "package",
    [
        "core",
        "core/fmi",
        "process",
        "storage",
        "scenario",
        "report",
        "pipeline",
        "sweep",
        "interop",
        "devtools",
        "docs",
    ],
)
def test_each_package_says_what_it_holds(package):
    import ast

    init = ROOT / "orchestrator" / package / "__init__.py"
    assert ast.get_docstring(ast.parse(init.read_text())), f"{init} has no docstring"
