"""The README and the manual in docs/: every relative link leads to a file (and a heading) that exists, every block
marked runnable (``<!-- runnable -->`` on the line before it) runs, and the README stays a page to start from."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).parent.parent
PAGES = [REPO / "README.md", REPO / "scenarios" / "README.md", *sorted((REPO / "docs").glob("*.md"))]
RUNNABLE = "<!-- runnable -->"
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def _prose(text: str) -> list[str]:
    """The lines outside fenced code blocks, with inline code removed."""
    lines, fenced = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
            continue
        if not fenced:
            lines.append(re.sub(r"`[^`]*`", "", line))
    return lines


def _anchors(page: Path) -> set[str]:
    """GitHub's anchors of a page's headings: lower case, punctuation dropped, spaces as '-'."""
    return {
        re.sub(r"[^\w\- ]", "", line.lstrip("#").strip().lower()).replace(" ", "-")
        for line in _prose(page.read_text())
        if re.match(r"^#{1,6} ", line)
    }


def _blocks(page: Path) -> list[tuple[str, str]]:
    """(language, code) of every fenced block marked runnable."""
    found, lines = [], page.read_text().splitlines()
    for i, line in enumerate(lines):
        if line.strip() == RUNNABLE:
            assert lines[i + 1].startswith("```"), f"{page.name}: line {i + 2} must open the runnable block"
            end = next(j for j in range(i + 2, len(lines)) if lines[j].startswith("```"))
            found.append((lines[i + 1][3:].strip(), "\n".join(lines[i + 2 : end])))
    return found


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_leads_to_a_file_and_heading_that_exist(page):
    broken = []
    for line in _prose(page.read_text()):
        for target in LINK.findall(line):
            if re.match(r"^[a-z]+:", target):
                continue  # https:, mailto:
            path, _, anchor = target.partition("#")
            file = (page.parent / path).resolve() if path else page
            if not file.exists():
                broken.append(f"{target}: no such file")
            elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
                broken.append(f"{target}: {file.name} has no heading '#{anchor}'")
    assert broken == []


RUNS = [(page, i, language, code) for page in PAGES for i, (language, code) in enumerate(_blocks(page))]


@pytest.mark.parametrize(
    "page, index, language, code", RUNS, ids=[f"{p.relative_to(REPO)}[{i}]" for p, i, _, _ in RUNS]
)
def test_every_block_marked_runnable_runs(page, index, language, code, tmp_path):
    """In an empty folder, with this interpreter's environment first on PATH (`python` is the project's); a Python
    block as a notebook's cell or `python -c` runs it (tests/test_api.py runs the README's as a script file)."""
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    command = [sys.executable, "-c", code] if language == "python" else ["bash", "-euo", "pipefail", "-c", code]
    done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, (
        f"{page.name}, runnable block {index + 1}:\n{done.stdout[-1500:]}\n{done.stderr[-3000:]}"
    )


def test_the_readme_is_a_page_to_start_from():
    text = (REPO / "README.md").read_text()
    assert len(text.splitlines()) < 250
    assert "<!-- test-command -->" in text and RUNNABLE in text
    chapters = {
        target.partition("#")[0]
        for line in _prose(text)
        for target in LINK.findall(line)
        if target.startswith("docs/") and target.endswith(".md")
    }
    assert chapters == {f"docs/{p.name}" for p in (REPO / "docs").glob("*.md")}  # every chapter, from the README
