"""The numbers of the README and the manual are made, not remembered: each table of numbers is a block a recipe
makes from fresh runs (orchestrator.docs.tables) or names where its numbers come from; the quick blocks are what
a fresh run gives; every command line the pages show parses."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from orchestrator.docs import recipes, study_recipes
from orchestrator.docs import tables as docs_tables

RECIPES = {**recipes.RECIPES, **study_recipes.RECIPES}
FIGURES = {**recipes.FIGURES, **study_recipes.FIGURES}

REPO = Path(__file__).parent.parent
PAGES = docs_tables.pages(REPO)
SOURCE = re.compile(r"<!-- numbers from: .+ -->")
#: a cell that is a measured number: 0.07331, **0.9524**, −1.7, 15.3°, 2.93 mm, 1.2e-8, 65.0 µs (not a version or a count
#: in a sentence)
NUMBER = re.compile(r"^\**[−-]?\d[\d,]*\.\d+(e[−-]?\d+)?\**\s*(°|%|mm|N|W|s|ms|µs|m|kg|×)?\**$")


def _tables(text: str) -> list[tuple[int, list[str]]]:
    """(first line, lines) of every Markdown table outside fenced code, and outside made blocks."""
    inside_block = docs_tables._BLOCK.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    tables, current, start, fenced = [], [], 0, False
    for number, line in enumerate(inside_block.splitlines(), 1):
        fenced ^= line.startswith("```")
        if not fenced and line.startswith("|"):
            if not current:
                start = number
            current.append(line)
        elif current:
            tables.append((start, current))
            current = []
    if current:
        tables.append((start, current))
    return tables


def test_every_block_has_a_recipe_and_every_recipe_a_block():
    marked = [name for page in PAGES for name, _ in docs_tables.blocks(page.read_text())]
    assert sorted(set(marked)) == sorted(RECIPES)
    assert len(marked) == len(set(marked)), "a block marked twice"


#: pages whose tables another branch is making now, skipped here until it lands (then removed from this list)
PENDING: dict[str, str] = {}


def _with_pending(pages: list[Path]) -> list:
    return [
        pytest.param(page, marks=pytest.mark.skip(reason=PENDING[str(page.relative_to(REPO))]))
        if str(page.relative_to(REPO)) in PENDING
        else page
        for page in pages
    ]


@pytest.mark.parametrize("page", _with_pending(PAGES), ids=lambda p: str(p.relative_to(REPO)))
def test_every_table_of_numbers_is_made_or_says_where_its_numbers_come_from(page):
    """Outside a made block, a table with numbers in it must follow a line `<!-- numbers from: COMMAND -->` (the
    port tables `python -m fmus ports` prints, a study's sweep, the bench): nothing is copied from a run by hand."""
    lines = page.read_text().splitlines()
    unsaid = []
    for start, table in _tables(page.read_text()):
        if not any(NUMBER.match(cell.strip()) for row in table[2:] for cell in row.split("|")):
            continue
        above = [line for line in lines[max(0, start - 4) : start - 1] if line.strip()]
        if not any(SOURCE.fullmatch(line.strip()) for line in above):
            unsaid.append(f"line {start}: {table[0][:60]}")
    assert unsaid == []


def _command_lines(text: str) -> list[str]:
    """Every command line of the orchestrator a page shows, in code spans and blocks, without its prompt."""
    found = []
    for code in re.findall(r"`([^`\n]+)`", text) + re.findall(r"```[a-z]*\n(.*?)```", text, re.S):
        for line in code.splitlines():
            line = line.split("  #")[0].strip()
            match = re.search(r"(?:python3? -m orchestrator|phri-cosim)\s+(.*)$", line)
            if match:
                found.append(match.group(1).split(" && ")[0].split(" | ")[0].strip())
    return found


def test_every_command_line_the_pages_show_parses():
    """Concrete commands (no placeholder in capitals, no [optional] part): the command line accepts each."""
    from orchestrator.cli import COMMANDS, parser

    refused = []
    for page in PAGES:
        for line in _command_lines(page.read_text()):
            if re.search(r"\b[A-Z]{2,}\b|\[|\.\.\.|<|\{", line):
                continue  # a usage line, not an example
            words = shlex.split(line)
            if len(words) < 2:
                continue  # a command named in a sentence ("`python -m orchestrator sweep`"), not an example
            if words and words[0] not in COMMANDS and not words[0].startswith("-"):
                words.insert(0, "run")
            try:
                parser().parse_args(words)
            except SystemExit as stop:
                if stop.code != 0:
                    refused.append(f"{page.relative_to(REPO)}: {line}")
    assert refused == []


def test_the_quick_blocks_are_what_fresh_runs_give():
    """Cases 1 and 2, the paper's literal ablation and the steps of case 1, run afresh: every quick block's text,
    and every figure of theirs, is what the runs give now."""
    assert docs_tables.make(REPO, quick=True, check=True, say=lambda line: None, recipes=RECIPES, figures=FIGURES) == []


PORTS_BLOCK = re.compile(
    r"<!-- numbers from: python -m fmus ports (?:--fmi (?P<fmi>[23]) )?(?P<name>\w+) -->\n(?P<table>(?:.+\n)+?\n(?:\|.*\n)+)"
)


def test_the_port_tables_are_what_the_fmus_declare(fmu_paths, fmu3_paths):
    """docs/fmus.md's tables of every FMU's variables are `python -m fmus ports`'s output for today's FMUs: a port
    added, a description or a variability changed without the page made again fails here."""
    from fmus.__main__ import port_table

    page = REPO / "docs" / "fmus.md"
    stale = []
    blocks = list(PORTS_BLOCK.finditer(page.read_text()))
    assert len(blocks) >= 2 * 6, "docs/fmus.md lost its port tables"
    for block in blocks:
        paths = fmu3_paths if block["fmi"] == "3" else fmu_paths
        if block["table"].rstrip("\n") != port_table(block["name"], paths[block["name"]]).rstrip("\n"):
            stale.append(f"{block['name']} (FMI {block['fmi'] or 2})")
    assert stale == [], f"docs/fmus.md's port tables are stale: {stale}; run python -m fmus ports and paste them"
