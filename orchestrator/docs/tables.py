"""The numbers of the README and the manual, made from fresh runs, never remembered.

Each table or claim of numbers in a page sits between two marks that name the command that makes it::

    <!-- made by: python -m orchestrator docs NAME -->
    | ... |
    <!-- end of: NAME -->

(on one line for a number inside a sentence). ``python -m orchestrator docs`` runs the scenarios and sweeps each
block needs (and the steps of a recipe's own: an edited copy of a model, an SSP export), once each, into a scratch
results folder, and writes every block, and every figure of :data:`~.recipes.FIGURES`, again from what they
gave; ``--check`` writes nothing and lists the blocks whose text the runs no longer give (exit 1); ``--quick`` keeps
to the blocks whose runs take under a minute each, which the test suite checks (``tests/test_docs_numbers.py``), so
that a change that moves a number must move the page in the same commit. The recipes, one per block, are
:mod:`.recipes`.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path
from typing import Any, Callable

from orchestrator.docs.recipe_types import Figure, Recipe, Run, Step, SweepRun
from orchestrator.errors import InputError

COMMAND = "python -m orchestrator docs"
_BLOCK = re.compile(
    r"<!-- made by: python -m orchestrator docs (?P<name>[\w-]+) -->(?P<body>.*?)"
    r"<!-- end of: (?P=name) -->",
    re.S,
)


def pages(root: Path) -> list[Path]:
    """The pages that may hold blocks: the README, the manual's chapters, the scenario files' README."""
    return [root / "README.md", root / "scenarios" / "README.md", *sorted((root / "docs").glob("*.md"))]


def blocks(text: str) -> list[tuple[str, str]]:
    """(name, text) of every block of a page, in order."""
    return [(match["name"], match["body"]) for match in _BLOCK.finditer(text)]


def frame(recipe: Recipe, body: str) -> str:
    """A block's text, between its marks; a table's on lines of its own."""
    head, tail = f"<!-- made by: {COMMAND} {recipe.name} -->", f"<!-- end of: {recipe.name} -->"
    return f"{head}{body}{tail}" if recipe.inline else f"{head}\n{body.strip()}\n{tail}"


def run_all(runs: list[Run | SweepRun | Step], root: Path, say: Callable[[str], None]) -> dict[str, Any]:
    """Each run once, in order (a scenario or sweep that takes another's network comes after it), into ``root``;
    by its key, the :class:`~orchestrator.api.Result` of each scenario, the :class:`~orchestrator.api.SweepResult`
    of each sweep, what each step made."""
    from orchestrator import api
    from orchestrator.scenario import shipped_scenarios

    done: dict[str, Any] = {}
    for run in runs:
        if run.key in done:
            continue
        say(f"docs: running {run.key}")
        if isinstance(run, Step):
            done[run.key] = run.make(root, done)
        elif isinstance(run, SweepRun):
            sweep = api.load_sweep(shipped_scenarios() / run.sweep, results=root)
            done[run.key] = api.run_sweep(sweep, root / f"sweep_{sweep.name}", handle_signals=False)
        else:
            scenario = api.load_scenario(
                shipped_scenarios() / run.scenario, overrides=dict(run.overrides), results=root
            )
            done[run.key] = api.run(scenario, root / scenario.name, handle_signals=False)
    return done


def make(
    root: Path,
    names: list[str] | None = None,
    quick: bool = False,
    check: bool = False,
    say: Callable[[str], None] = print,
    *,
    recipes: dict[str, Recipe],
    figures: dict[str, Figure],
) -> list[str]:
    """Make the blocks of the pages under ``root`` again (``names``: only those, and the figures that go with them;
    ``quick``: only the quick ones) from fresh runs; with ``check``, write nothing. The blocks whose text changed (or
    would change), as ``PAGE: NAME``. ``recipes`` and ``figures``: :data:`.recipes.RECIPES` and
    :data:`.recipes.FIGURES` (given by the caller, so that the maker imports none of what the recipes run)."""
    RECIPES, FIGURES = recipes, figures  # the recipes module's names
    found = {path: path.read_text() for path in pages(root) if path.is_file()}
    present = {name for text in found.values() for name, _ in blocks(text)}
    unknown = sorted(present - set(RECIPES))
    if unknown:
        raise InputError(f"{root}: the pages mark blocks no recipe makes: {', '.join(unknown)}")
    wanted = [
        RECIPES[n]
        for n in RECIPES
        if n in present and (names is None or n in names) and (RECIPES[n].quick or not quick)
    ]
    for name in names or []:
        if name not in RECIPES:
            raise InputError(f"docs: no block named {name!r} (blocks: {', '.join(sorted(RECIPES))})")
    figures = {
        name: figure
        for name, figure in FIGURES.items()
        if (names is None or figure.block in names) and (figure.quick or not quick)
    }
    changed = []
    from orchestrator.process.owners import temporary_prefix, write

    with tempfile.TemporaryDirectory(prefix=temporary_prefix("phri-cosim-")) as scratch:  # a killed one's: removed
        write(Path(scratch))
        runs = [run for recipe in wanted for run in recipe.runs] + [figure.run for figure in figures.values()]
        results = run_all(runs, Path(scratch), say)
        made = {recipe.name: frame(recipe, recipe.render(results)) for recipe in wanted}
        for name, figure in figures.items():  # a figure of the manual: the PNG file a run drew, byte for byte
            drawn, page_figure = (results[figure.run.key].out / figure.drawn).read_bytes(), root / name
            if not page_figure.is_file() or page_figure.read_bytes() != drawn:
                changed.append(name)
                if not check:
                    page_figure.write_bytes(drawn)
    for path, text in found.items():
        new = _BLOCK.sub(lambda m: made.get(m["name"], m.group(0)), text)
        for (name, old), (_, now) in zip(blocks(text), blocks(new)):
            if old != now:
                changed.append(f"{path.relative_to(root)}: {name}")
        if new != text and not check:
            path.write_text(new)
    return changed
