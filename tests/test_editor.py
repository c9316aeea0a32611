"""Issue 37: what an editor shows of the shipped schemas, asked of the real client's server: yaml-language-server
(what VS Code's YAML extension runs), installed from npm by the README's test command (``npm ci --prefix
tests/lsp``; this module installs it too where npm is there and it is not). Every shipped file: no diagnostic;
a file with one mistake: a diagnostic on the mistake's line, in the loader's words; completion and hover inside
``parameters:`` from the FMUs' own declarations."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from language_server import LanguageServer

REPO = Path(__file__).parent.parent
SCENARIOS = REPO / "scenarios"
LSP = Path(__file__).parent / "lsp"
SERVER = LSP / "node_modules" / "yaml-language-server" / "bin" / "yaml-language-server"
SHIPPED = sorted(p for p in SCENARIOS.rglob("*.yaml"))


@pytest.fixture(scope="module")
def server():
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed: the README's test command installs it (apt-get install nodejs npm)")
    if not SERVER.is_file():
        npm = shutil.which("npm")
        if npm is None:
            pytest.skip("npm is not installed, so yaml-language-server cannot be: apt-get install npm")
        subprocess.run([npm, "ci", "--silent", "--prefix", str(LSP)], check=True, capture_output=True, timeout=600)
    language_server = LanguageServer([node, str(SERVER), "--stdio"], REPO)
    yield language_server
    language_server.shutdown()


def _said(diagnostics: list[dict]) -> list[str]:
    return [f"line {d['range']['start']['line'] + 1}: {d['message']}" for d in diagnostics]


def test_every_shipped_file_has_no_diagnostic(server):
    found = {str(path.relative_to(REPO)): _said(server.open(path)) for path in SHIPPED}
    assert {name: said for name, said in found.items() if said} == {}
    assert len(found) > 40


# -- one mistake each: (the file it is made in, the text replaced, its replacement, what the message says) --------
MISTAKES = [
    ("system.yaml", "stop: 20.0", "stpo: 20.0", "stpo"),
    ("system.yaml", "      M_d: 0.1", "      M_dd: 0.1", "M_dd"),  # fmus.controller.parameters
    ("system.yaml", "      K: 50.0", "      K: -50.0", "minimum"),
    ("case1.yaml", "adaptive: true, Gamma", "adaptiv: true, Gamma", "adaptiv"),  # phases[].parameters (extends)
    ("training.yaml", "human: {x_Hd_amplitude: [0.04,", "human: {x_Hd_amplitud: [0.04,", "x_Hd_amplitud"),  # runs[]
    ("training.yaml", "x_Hd_amplitude: [0.04, 0.025, 0, 0]", "x_Hd_amplitude: [0.04, 0.025, 0, 0, 0]", "4"),
    (
        "human_scale/person.yaml",
        "human: {parameters: {engage_time: 1.0}}",
        "human: {parameters: {engage_tim: 1.0}}",
        "engage_tim",
    ),  # fmus.NAME.parameters of a file that extends
    ("human_scale/training.yaml", "kind: fit", "kind: train", "a phase's kind is one of 'simulate', 'fit'"),
    ("system.yaml", "arm.x[1] -> human.x[1]", "arm.x[1] => human.x[1]", "must read 'source.output -> target.input'"),
    ("system.yaml", "name: system", "name: sys/tem", "must be a name of"),
    (
        "sweep_stiffness.yaml",
        "phases.predict.parameters.human.stiffness_scale,",
        "phases.predict.parameters.human.stifness_scale,",
        "dotted path",
    ),
    (
        "sweep_stiffness.yaml",
        "metric: force_reduction",
        "metric: force_reduction\nrandom: {samples: 2, seed: 1, parameters: {k: {targets: stop, uniform: [1, 2]}}}",
        "exactly one of 'grid' and 'random'",
    ),
    ("sweep_stiffness.yaml", "grid:\n  stiffness_scale:", "grids:\n  stiffness_scale:", "grids"),
]


MISSPELT_REQUIRED = {"stpo", "grids"}


@pytest.mark.parametrize("name, old, new, said", MISTAKES, ids=[f"{m[0]}:{m[3][:24]}" for m in MISTAKES])
def test_a_file_with_one_mistake_gets_one_diagnostic_on_its_line_in_the_loaders_words(server, name, old, new, said):
    path = SCENARIOS / name
    text = path.read_text()
    assert text.count(old) >= 1, f"{name} no longer holds {old!r}"
    changed = text.replace(old, new, 1)
    line = os.path.commonprefix([text, changed]).count("\n")  # the line where the mistake begins
    found = server.open(path.with_name(f"_mistake_{path.name}"), changed)
    expected = 2 if said in MISSPELT_REQUIRED else 1  # a required key misspelt is also missing
    assert len(found) == expected, f"{len(found)} diagnostics for {new!r} in {name}: {_said(found)}"
    assert any(d["range"]["start"]["line"] <= line <= d["range"]["end"]["line"] for d in found), _said(found)
    assert any(said in d["message"] for d in found), _said(found)


MINE = """# yaml-language-server: $schema=scenario.schema.json
extends: case1.yaml
name: mine
fmus:
  controller:
    parameters:
      K: 40.0
      {cursor_fmus}
phases:
  - name: predict
    parameters:
      human:
        M_H: 0.5
        {cursor_phase}
    runs:
      - name: one
        parameters:
          human:
            {cursor_run}
  - name: fit
    kind: fit
    data: [train]
    inputs: {{f: estimator.z_f, x: estimator.z_x}}
    target: human.x_Hd
    ridge: 1.0e-6
"""


def _position(text: str, marker: str) -> tuple[str, int, int]:
    """The text without the markers, and where ``marker`` stood (line, character)."""
    before = text.split(marker)[0]
    line = before.count("\n")
    plain = text.replace(marker, "")
    for other in ("{cursor_fmus}", "{cursor_phase}", "{cursor_run}"):
        plain = plain.replace(other, "")
    return plain.replace("{{", "{").replace("}}", "}"), line, len(before.rsplit("\n", 1)[-1])


@pytest.mark.parametrize(
    "marker, offered, other",
    [
        ("{cursor_fmus}", {"mode", "M_d", "C_d", "filter_omega"}, "stiffness_scale"),  # fmus.controller, no component
        ("{cursor_phase}", {"stiffness_scale", "trajectory", "switch_blend", "x_Hd_amplitude"}, "filter_omega"),
        ("{cursor_run}", {"stiffness_at_rest", "reach_targets", "C_H"}, "mode"),
    ],
)
def test_completion_inside_parameters_offers_the_components_own_variables(server, marker, offered, other):
    text, line, character = _position(MINE, marker)
    items = server.completion(SCENARIOS / "mine.yaml", text, line, character)
    labels = {item["label"] for item in items}
    assert offered <= labels, sorted(labels)[:20]
    assert other not in labels  # another component's variable
    documented = {item["label"]: str(item.get("documentation", "")) for item in items}
    some = sorted(offered)[0]
    assert documented[some], f"completion of {some} says nothing of it"


def test_hover_shows_a_parameters_description_unit_and_default_once(server):
    text, _, _ = _position(MINE, "{cursor_fmus}")
    lines = text.splitlines()
    where = next(k for k, line in enumerate(lines) if line.strip().startswith("M_H:"))
    said = server.hover(SCENARIOS / "mine.yaml", text, where, lines[where].index("M_H") + 1)
    assert "inertia of the limb" in said and "unit kg" in said and "default 0" in said, said
    assert "||" not in said
    ridge = next(k for k, line in enumerate(lines) if line.strip().startswith("ridge:"))
    said = server.hover(SCENARIOS / "mine.yaml", text, ridge, lines[ridge].index("ridge") + 1)
    assert "default: `" in said and "||" not in said, said
    name = next(k for k, line in enumerate(lines) if line.startswith("name:"))
    said = server.hover(SCENARIOS / "mine.yaml", text, name, 1)
    assert "||" not in said and said.count("#### ") <= 1, said


#: files the loader takes as they are, written as people write them: no diagnostic either
VALID = [
    ("case1.yaml", "controller: {mode: intention, adaptive: true,", "controller: {mode: intention, adaptive: yes,"),
    ("case1.yaml", "      controller: {mode: impedance}", "      controller:\n        # mode: impedance"),
    ("sweep_stiffness.yaml", "metric: force_reduction", "metric: force_reduction\nrandom:"),
    ("case1.yaml", "  - name: baseline\n", "  - name: baseline\n    kind: simulate\n"),
]


@pytest.mark.parametrize("name, old, new", VALID, ids=[f"{v[0]}:{v[2].strip()[:30]}" for v in VALID])
def test_a_file_the_loader_takes_gets_no_diagnostic(server, name, old, new, tmp_path):
    from orchestrator.scenario import load
    from orchestrator.sweep.file import load_sweep

    path = SCENARIOS / name
    text = path.read_text()
    assert old in text, f"{name} no longer holds {old!r}"
    changed = text.replace(old, new, 1)
    copy = path.with_name(f"_valid_{path.name}")
    copy.write_text(changed)
    try:  # the loader's word first
        load_sweep(copy, tmp_path) if "base:" in changed else load(copy)
    finally:
        copy.unlink()
    assert _said(server.open(path.with_name(f"_valid_{path.name}"), changed)) == []
