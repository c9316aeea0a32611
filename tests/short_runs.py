"""What the tests that run a shipped scenario shortened share: the scenario extended with a shorter stop, a metrics
window inside it and any more YAML, run from the command line into a folder of its own."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = REPO / "scenarios"


def run_shortened(
    scenario: Path, out: Path, stop: float, window: tuple[float, float], extra: str = "", name: str | None = None
) -> subprocess.CompletedProcess:
    """``python -m orchestrator`` on ``scenario`` cut to ``stop`` seconds, its metrics over ``window``, ``extra``
    YAML after (and ``name`` for the run's scenario, if given), into ``out``; the scenario file is ``out``.yaml."""
    short = out.with_suffix(".yaml")
    short.write_text(
        f"extends: {scenario}\n"
        + (f"name: {name}\n" if name else "")
        + f"stop: {stop}\nmetrics: {{window: [{window[0]}, {window[1]}]}}\n{extra}"
    )
    return subprocess.run(
        [sys.executable, "-m", "orchestrator", str(short), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
    )


def metrics_of(out: Path) -> dict:
    """The run's metrics.json."""
    return json.loads((out / "metrics.json").read_text())
